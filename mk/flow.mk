# mk/flow.mk - optical flow (section 5): benchmark and a flow-only test runner.
#   make bench-flow   timing and EPE table (with OpenCV DIS / Farneback side by side when installed)
#   make test-flow    the flow tests alone (links stubs for parts not on this branch yet)

# OpenCV through pkg-config (opencv4.pc comes with libopencv-dev), else the
# Debian -dev packages of the three modules used (core, imgproc, video).
OPENCV_HDR = /usr/include/opencv4/opencv2/video/tracking.hpp
OPENCV_FOUND = pkg-config --exists opencv4 2>/dev/null || [ -f $(OPENCV_HDR) ]
OPENCV_CFLAGS = $$(pkg-config --cflags opencv4 2>/dev/null || echo -I/usr/include/opencv4)
OPENCV_LIBS = $$(pkg-config --libs opencv4 2>/dev/null || echo -lopencv_video -lopencv_imgproc -lopencv_core)

.PHONY: bench-flow test-flow opencv-deps

# OpenCV (C++) for the comparison columns: installs libopencv-video-dev when
# missing and root, otherwise says how; the benchmark runs without it.
opencv-deps:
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

# Spike-derived pairs need the simulator (section 3): on when the header defines spkr_simulate.
BENCH_SIM = $$([ $$(grep -c '^SPKRDEF spkr_result spkr_simulate(' $(HDR)) -ge 2 ] && echo -DBENCH_WITH_SIM)

$(BUILD)/bench_flow: bench/bench_flow.c tests/flow_cases.h $(HDR)
	@mkdir -p $(BUILD)
	@if $(OPENCV_FOUND); then \
	  $(MAKE) --no-print-directory $(BUILD)/bench_flow_cv.o && \
	  echo "$(CC) $(ALL_CFLAGS) $(BENCH_SIM) -DBENCH_WITH_OPENCV bench/bench_flow.c $(BUILD)/bench_flow_cv.o -o $@" && \
	  $(CC) $(ALL_CFLAGS) $(BENCH_SIM) -DBENCH_WITH_OPENCV bench/bench_flow.c $(BUILD)/bench_flow_cv.o -o $@ \
	    $(OPENCV_LIBS) -lstdc++ $(LDLIBS); \
	else \
	  echo "$(CC) $(ALL_CFLAGS) $(BENCH_SIM) bench/bench_flow.c -o $@"; \
	  $(CC) $(ALL_CFLAGS) $(BENCH_SIM) bench/bench_flow.c -o $@ $(LDLIBS); \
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


# The tool with only the flow command (weak stubs for the commands of other
# branches), for tests/cli_flow_test.sh on this branch alone.
$(BUILD)/flow_cmd_stubs.c:
	@mkdir -p $(BUILD)
	@for c in info simulate reconstruct demo; do \
	  echo "int cli_usage_error(const char *fmt, ...); __attribute__((weak)) int cmd_$$c(int c, char **v);"; \
	  echo "__attribute__((weak)) int cmd_$$c(int c, char **v) { (void)c; (void)v; return cli_usage_error(\"not in this build\"); }"; \
	done > $@

$(BUILD)/spikerecon_flow: examples/spikerecon.c examples/cli.c examples/cmd_flow.c examples/cli.h $(HDR) $(BUILD)/stb_impl.o $(BUILD)/flow_cmd_stubs.c
	$(CC) $(ALL_CFLAGS) $(STB_INC) examples/spikerecon.c examples/cli.c examples/cmd_flow.c $(wildcard examples/cmd_info.c examples/cmd_simulate.c examples/cmd_reconstruct.c examples/cmd_demo.c) \
	  $(BUILD)/flow_cmd_stubs.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

test-flow: $(BUILD)/test_flow_runner $(BUILD)/spikerecon_flow
	$(BUILD)/test_flow_runner --only flow
	sh tests/cli_flow_test.sh $(BUILD)/spikerecon_flow
