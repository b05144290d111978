# spikerecon - build, test and demo. `make help` lists the targets.
CC      ?= cc
CXX     ?= c++
OPT     ?= -O2 -g
WARN    := -std=c99 -Wall -Wextra -pedantic -Wshadow -Wstrict-prototypes
# -ffp-contract=off: no fused multiply-add, so float results match the
# scalar reference on every compiler and machine (the simulator promises this).
CFLAGS  ?= $(OPT)
ALL_CFLAGS = $(WARN) -ffp-contract=off $(CFLAGS) $(EXTRA_CFLAGS)
LDLIBS  = -lm -pthread
STB_DIR ?= /usr/include/stb
STB_INC = -isystem $(STB_DIR)
DATA    ?= ../shared/data
BUILD   := build

CLI_SRC = examples/spikerecon.c examples/cli.c examples/cli_image.c examples/cmd_info.c examples/cmd_simulate.c \
          examples/cmd_reconstruct.c examples/cmd_flow.c examples/cmd_demo.c examples/cmd_eval.c examples/cli_dataset.c \
          examples/cmd_reconstruct_batch.c
TEST_SRC = $(sort $(wildcard tests/test_*.c))
HDR     = spikerecon.h

.PHONY: all test test-data demo deps clean help examples compile-matrix bench-decode bench bench-smoke bench-memory bench-eval simd-check mutants

all: $(BUILD)/spikerecon $(BUILD)/minimal

$(BUILD)/minimal: examples/minimal.c $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(ALL_CFLAGS) $< -o $@ $(LDLIBS)

help:
	@echo "make            build build/spikerecon (the command-line tool)"
	@echo "make test       build and run the unit tests (needs only this repo)"
	@echo "make test-data  also check the shared data files: make test-data DATA=../shared/data"
	@echo "make demo       simulate a moving scene, reconstruct it, write build/demo.png"
	@echo "make bench-decode  decoding throughput (MB/s, frames/s)"

# stb_image / stb_image_write (Debian libstb-dev) for the examples and tests.
# Installs it when missing and allowed to, otherwise says what to install.
deps: $(BUILD)/.deps
$(BUILD)/.deps:
	@mkdir -p $(BUILD)
	@if [ ! -f $(STB_DIR)/stb_image.h ] || [ ! -f $(STB_DIR)/stb_image_write.h ]; then \
	  echo "stb_image.h / stb_image_write.h not found in $(STB_DIR)"; \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing the Debian package libstb-dev"; \
	    (apt-get install -y libstb-dev || (apt-get update && apt-get install -y libstb-dev)) >/dev/null || exit 1; \
	  elif command -v sudo >/dev/null && sudo -n true 2>/dev/null; then \
	    echo "installing the Debian package libstb-dev (sudo)"; \
	    (sudo apt-get install -y libstb-dev || (sudo apt-get update && sudo apt-get install -y libstb-dev)) >/dev/null || exit 1; \
	  fi; \
	  if [ ! -f $(STB_DIR)/stb_image.h ] || [ ! -f $(STB_DIR)/stb_image_write.h ]; then \
	    echo "error: please install stb: 'sudo apt-get install libstb-dev' (Debian/Ubuntu),"; \
	    echo "       or pass STB_DIR=/path/to/dir/with/stb_image.h"; exit 1; \
	  fi; \
	fi
	@touch $@

# stb's implementation in a file of its own, compiled without our warning set
$(BUILD)/stb_impl.o: examples/stb_impl.c $(BUILD)/.deps
	$(CC) $(OPT) $(STB_INC) -c $< -o $@

$(BUILD)/spikerecon: $(CLI_SRC) examples/cli.h examples/cli_dataset.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) $(CLI_SRC) $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

# SPKR_DEBUG: the tests also check the library's hot-path invariants
$(BUILD)/test_runner: $(TEST_SRC) tests/test.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) -DSPKR_DEBUG $(STB_INC) $(TEST_SRC) $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

test: $(BUILD)/test_runner $(BUILD)/spikerecon $(BUILD)/minimal $(BUILD)/spikerecon_hooked $(BUILD)/cli_image_check \
      compile-matrix simd-check
	$(BUILD)/test_runner
	$(BUILD)/cli_image_check
	sh tests/cli_test.sh $(BUILD)/spikerecon
	sh tests/write_fail_test.sh $(BUILD)/spikerecon_hooked

# The tool's image files, case by case (tests/cli_image_check.c).
$(BUILD)/cli_image_check: tests/cli_image_check.c examples/cli_image.c examples/cli.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) tests/cli_image_check.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

# The tool with tests/write_hook.c: its output module's system calls fail on
# request (SPKR_TEST_IO), for tests/write_fail_test.sh.
$(BUILD)/spikerecon_hooked: $(CLI_SRC) examples/cli.h tests/write_hook.c $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) $(CLI_SRC) tests/write_hook.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

# The SIMD paths (SSE2 on x86-64) and the scalar code give the same bits.
simd-check: $(BUILD)/simd_check $(BUILD)/simd_check_scalar
	$(BUILD)/simd_check > $(BUILD)/simd.txt
	$(BUILD)/simd_check_scalar > $(BUILD)/scalar.txt
	@cmp -s $(BUILD)/simd.txt $(BUILD)/scalar.txt || { diff $(BUILD)/simd.txt $(BUILD)/scalar.txt; echo "simd-check: SIMD and scalar results differ"; exit 1; }
	@echo "simd-check: $$(wc -l < $(BUILD)/simd.txt) reconstructions, SIMD and scalar identical"
$(BUILD)/simd_check: tests/simd_check.c $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(ALL_CFLAGS) $< -o $@ $(LDLIBS)
$(BUILD)/simd_check_scalar: tests/simd_check.c $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(ALL_CFLAGS) -DSPKR_NO_SIMD $< -o $@ $(LDLIBS)

test-data: $(BUILD)/test_runner $(BUILD)/spikerecon
	$(BUILD)/test_runner --data $(DATA)
	sh tests/cli_data_test.sh $(BUILD)/spikerecon $(DATA)

# The header must compile as C99, as C++, static, and without stdio.
compile-matrix: $(BUILD)/.matrix
$(BUILD)/.matrix: $(HDR) tests/compile_check.c
	@mkdir -p $(BUILD)
	$(CC) $(WARN) -Werror -c tests/compile_check.c -o $(BUILD)/cc_c99.o
	$(CC) $(WARN) -Werror -DSPIKERECON_STATIC -c tests/compile_check.c -o $(BUILD)/cc_static.o
	$(CC) $(WARN) -Werror -DSPKR_NO_STDIO -c tests/compile_check.c -o $(BUILD)/cc_nostdio.o
	$(CXX) -x c++ -std=c++11 -Wall -Wextra -pedantic -Werror -c tests/compile_check.c -o $(BUILD)/cc_cpp.o
	@touch $@

demo: $(BUILD)/spikerecon
	$(BUILD)/spikerecon demo -o $(BUILD)/demo.png

clean:
	rm -rf $(BUILD)

# parts with make rules of their own (flow benchmark, fuzzing, ...)
-include mk/*.mk

$(BUILD)/bench_decode: bench/bench_decode.c bench/bench_util.h $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(ALL_CFLAGS) -O2 $< -o $@ $(LDLIBS)

bench-decode: $(BUILD)/bench_decode
	$(BUILD)/bench_decode

# Run time against error, every method and preset (docs/benchmarks.md).
# make bench [DATA=../shared/data] [BENCH_OUT=docs]; make bench-smoke (reduced, < 2 min)
BENCH_OUT ?= $(BUILD)
BENCH_DATA = $(if $(wildcard $(DATA)/reds),--data $(DATA))
$(BUILD)/bench: bench/bench.c bench/bench_util.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) bench/bench.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

bench: $(BUILD)/bench
	$(BUILD)/bench $(BENCH_DATA) --csv $(BENCH_OUT)/bench.csv --svg $(BENCH_OUT)/bench.svg --png $(BENCH_OUT)/bench.png > $(BENCH_OUT)/bench.txt
	@cat $(BENCH_OUT)/bench.txt

bench-smoke: $(BUILD)/bench
	$(BUILD)/bench --smoke $(BENCH_DATA) --csv $(BUILD)/bench-smoke.csv --svg $(BUILD)/bench-smoke.svg --png $(BUILD)/bench-smoke.png

# Peak memory and wall time on 20,000-poll recordings (docs/benchmarks.md); about 5 minutes.
bench-memory: $(BUILD)/spikerecon
	sh bench/memory.sh $(BUILD)/spikerecon $(BUILD)/memory

# eval -j 2 against -j 1 on 8 simulated files (docs/datasets.md); about a minute.
bench-eval: $(BUILD)/spikerecon
	sh bench/eval_jobs.sh $(BUILD)/spikerecon $(BUILD)/bench-eval

# Mutation run: every mutant of tests/mutants.txt alone, then the suite (about 1-2 minutes each).
mutants:
	sh tests/mutants.sh tests/mutants.txt $(DATA)
