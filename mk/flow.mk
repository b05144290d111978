# mk/flow.mk - optical flow (section 5): benchmark and a flow-only test runner.
#   make bench-flow   timing and EPE table (with OpenCV DIS / Farneback side by side when installed)
#   make test-flow    the flow tests alone (links stubs for parts not on this branch yet)

OPENCV_OK := $(shell pkg-config --exists opencv4 2>/dev/null && echo 1)

.PHONY: bench-flow test-flow opencv-deps

# OpenCV (C++) for the comparison columns: installs libopencv-video-dev when
# missing and root, otherwise says how; the benchmark runs without it.
opencv-deps:
	@if ! pkg-config --exists opencv4 2>/dev/null; then \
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
	$(CXX) -O2 -std=c++11 $$(pkg-config --cflags opencv4) -c $< -o $@

$(BUILD)/bench_flow: bench/bench_flow.c tests/flow_cases.h $(HDR)
	@mkdir -p $(BUILD)
	@if pkg-config --exists opencv4 2>/dev/null; then \
	  $(MAKE) --no-print-directory $(BUILD)/bench_flow_cv.o && \
	  echo "$(CC) $(ALL_CFLAGS) -DBENCH_WITH_OPENCV bench/bench_flow.c $(BUILD)/bench_flow_cv.o -o $@" && \
	  $(CC) $(ALL_CFLAGS) -DBENCH_WITH_OPENCV bench/bench_flow.c $(BUILD)/bench_flow_cv.o -o $@ \
	    $$(pkg-config --libs opencv4) -lstdc++ $(LDLIBS); \
	else \
	  echo "$(CC) $(ALL_CFLAGS) bench/bench_flow.c -o $@"; \
	  $(CC) $(ALL_CFLAGS) bench/bench_flow.c -o $@ $(LDLIBS); \
	fi

bench-flow: opencv-deps
	@rm -f $(BUILD)/bench_flow
	@$(MAKE) --no-print-directory $(BUILD)/bench_flow
	$(BUILD)/bench_flow

# Weak empty test parts stand in for the parts of other branches, so the flow
# tests run on this branch alone; real definitions override them.
$(BUILD)/flow_test_stubs.c:
	@mkdir -p $(BUILD)
	@for t in stream sim infer flow filter stress infer_data filter_data; do \
	  echo "__attribute__((weak)) void test_$$t(void); __attribute__((weak)) void test_$$t(void) {}"; done > $@

$(BUILD)/test_flow_runner: $(TEST_SRC) tests/test.h tests/flow_cases.h $(HDR) $(BUILD)/stb_impl.o $(BUILD)/flow_test_stubs.c
	$(CC) $(ALL_CFLAGS) -Wno-missing-prototypes $(STB_INC) $(TEST_SRC) $(BUILD)/flow_test_stubs.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

test-flow: $(BUILD)/test_flow_runner
	$(BUILD)/test_flow_runner --only flow
