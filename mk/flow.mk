# mk/flow.mk - optical flow (section 5): benchmark and a flow-only test runner.
#   make bench-flow   timing and EPE table (with OpenCV DIS / Farneback side by side when installed)
#   make test-flow    the flow tests alone

# OpenCV through pkg-config (opencv4.pc comes with libopencv-dev), else the
# Debian -dev packages of the three modules used (core, imgproc, video).
OPENCV_HDR = /usr/include/opencv4/opencv2/video/tracking.hpp
OPENCV_FOUND = pkg-config --exists opencv4 2>/dev/null || [ -f $(OPENCV_HDR) ]
OPENCV_CFLAGS = $$(pkg-config --cflags opencv4 2>/dev/null || echo -I/usr/include/opencv4)
OPENCV_LIBS = $$(pkg-config --libs opencv4 2>/dev/null || echo -lopencv_video -lopencv_imgproc -lopencv_core)

.PHONY: bench-flow test-flow opencv-deps

# OpenCV (C++) for the comparison columns: installs libopencv-video-dev when
# missing and root, otherwise says how; the benchmark runs without it.
opencv-deps: ## install OpenCV for bench-flow's comparison columns when root
	@if ! ($(OPENCV_FOUND)); then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "OpenCV not found: installing libopencv-video-dev"; \
	    (apt-get install -y libopencv-video-dev || (apt-get update && apt-get install -y libopencv-video-dev)) >/dev/null || \
	      echo "warning: could not install libopencv-video-dev; benchmarking without OpenCV"; \
	  else \
	    echo "note: OpenCV not found; for the comparison run 'sudo apt-get install libopencv-video-dev'"; \
	  fi; \
	fi

$(BUILD)/bench_flow_cv.o: bench/bench_flow_opencv.cpp
	@mkdir -p $(BUILD)
	$(CXX) -O2 -std=c++11 $(OPENCV_CFLAGS) -c $< -o $@

$(BUILD)/bench_flow: bench/bench_flow.c tests/flow_cases.h bench/bench_util.h $(HDR) $(BUILD)/stb_impl.o
	@if $(OPENCV_FOUND); then \
	  $(MAKE) --no-print-directory $(BUILD)/bench_flow_cv.o && \
	  echo "$(CC) $(ALL_CFLAGS) $(STB_INC) -DBENCH_WITH_OPENCV bench/bench_flow.c $(BUILD)/stb_impl.o $(BUILD)/bench_flow_cv.o -o $@" && \
	  $(CC) $(ALL_CFLAGS) $(STB_INC) -DBENCH_WITH_OPENCV bench/bench_flow.c $(BUILD)/stb_impl.o $(BUILD)/bench_flow_cv.o -o $@ \
	    $(OPENCV_LIBS) -lstdc++ $(LDLIBS); \
	else \
	  echo "$(CC) $(ALL_CFLAGS) $(STB_INC) bench/bench_flow.c $(BUILD)/stb_impl.o -o $@"; \
	  $(CC) $(ALL_CFLAGS) $(STB_INC) bench/bench_flow.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS); \
	fi

bench-flow: opencv-deps ## flow timing and end-point errors (with OpenCV side by side)
	@rm -f $(BUILD)/bench_flow
	@$(MAKE) --no-print-directory $(BUILD)/bench_flow
	$(BUILD)/bench_flow $(if $(wildcard $(DATA)/reds),--data $(DATA))

# The flow tests alone.
test-flow: $(BUILD)/test_runner $(BUILD)/spikerecon ## the flow tests alone
	$(BUILD)/test_runner --filter flow/
	sh tests/cli_flow_test.sh $(BUILD)/spikerecon
