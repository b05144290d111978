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
VERSION := $(shell sed -n 's/^\#define SPKR_VERSION_STRING "\(.*\)"$$/\1/p' $(HDR))

# The tool's `camera` command needs hidapi (Debian libhidapi-dev): built in
# when hidapi is found, or with CAMERA=1; CAMERA=0 builds the tool without it.
ifndef HIDAPI_CFLAGS
HIDAPI_CFLAGS := $(shell pkg-config --cflags hidapi-hidraw 2>/dev/null || echo -I/usr/include/hidapi)
endif
ifndef HIDAPI_LIBS
HIDAPI_LIBS := $(shell pkg-config --libs hidapi-hidraw 2>/dev/null || echo -lhidapi-hidraw)
endif
ifndef CAMERA
CAMERA := $(shell { pkg-config --exists hidapi-hidraw 2>/dev/null || [ -f /usr/include/hidapi/hidapi.h ]; } && echo 1 || echo 0)
endif
ifeq ($(CAMERA),1)
CLI_SRC += examples/cmd_camera.c examples/camera_io.c
CLI_CAMERA_FLAGS = -DSPIKERECON_WITH_HIDAPI -DSPKR_CLI_CAMERA $(HIDAPI_CFLAGS)
CLI_CAMERA_LIBS  = $(HIDAPI_LIBS)
endif
CLI_HDRS = examples/cli.h examples/camera_io.h

# make install: PREFIX (/usr/local) and the directories under it; DESTDIR
# is prepended to each (a staging root for packages and tests).
PREFIX       ?= /usr/local
BINDIR       ?= $(PREFIX)/bin
INCLUDEDIR   ?= $(PREFIX)/include
PKGCONFIGDIR ?= $(PREFIX)/share/pkgconfig
MANDIR       ?= $(PREFIX)/share/man
INSTALLED     = $(INCLUDEDIR)/spikerecon.h $(BINDIR)/spikerecon $(PKGCONFIGDIR)/spikerecon.pc \
                $(MANDIR)/man1/spikerecon.1

.PHONY: all test test-data demo deps clean help help-check compile-matrix bench-decode bench bench-smoke bench-memory \
        bench-eval bench-noise bench-stages simd-check mutants install uninstall figures

# Every target a user runs has a description after `##` on its rule line;
# `make help` prints them (from every makefile read), and help-check (part of
# `make test`) fails when a .PHONY target has none.
all: $(BUILD)/spikerecon $(BUILD)/minimal ## build build/spikerecon (the tool) and build/minimal

$(BUILD)/minimal: examples/minimal.c $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(ALL_CFLAGS) $< -o $@ $(LDLIBS)

HELP_AWK = awk -F':.*\#\# ' '/^[a-zA-Z][-a-zA-Z0-9_]*:.*\#\# / { printf "  make %-16s %s\n", $$1, $$2 }'
PHONY_AWK = awk '/^\.PHONY:/ { p = 1; sub(/^\.PHONY:/, "") } p { l = $$0; c = sub(/\\$$/, "", l); print l; if (!c) p = 0 }'
help: ## this list: every target with what it does
	@echo "spikerecon $(VERSION): make [TARGET] [VAR=value]"
	@$(HELP_AWK) $(MAKEFILE_LIST)
	@echo "variables: DATA=$(DATA) PREFIX=$(PREFIX) DESTDIR= CAMERA=$(CAMERA) CC=$(CC) EXTRA_CFLAGS="

help-check: ## fail when a .PHONY target has no description for make help
	@documented="$$($(HELP_AWK) $(MAKEFILE_LIST) | awk '{ print $$2 }')"; missing=""; \
	for t in $$($(PHONY_AWK) $(MAKEFILE_LIST)); do \
	  echo "$$documented" | grep -qx -- "$$t" || missing="$$missing $$t"; done; \
	if [ -n "$$missing" ]; then echo "help-check: no description (## on the rule line) for:$$missing"; exit 1; fi; \
	echo "help-check: $$(echo "$$documented" | wc -l) targets described"

# stb_image / stb_image_write (Debian libstb-dev) for the examples and tests.
# Installs it when missing and allowed to, otherwise says what to install.
deps: $(BUILD)/.deps ## install stb_image (Debian libstb-dev) when missing and allowed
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

# a stamp per CAMERA value: changing CAMERA rebuilds the tool
$(BUILD)/.camera-$(CAMERA):
	@mkdir -p $(BUILD)
	@rm -f $(BUILD)/.camera-*
	@touch $@

$(BUILD)/spikerecon: $(CLI_SRC) $(CLI_HDRS) examples/cli_dataset.h $(HDR) $(BUILD)/stb_impl.o $(BUILD)/.camera-$(CAMERA)
	$(CC) $(ALL_CFLAGS) $(CLI_CAMERA_FLAGS) $(STB_INC) $(CLI_SRC) $(BUILD)/stb_impl.o -o $@ $(CLI_CAMERA_LIBS) $(LDLIBS)

# SPKR_DEBUG: the tests also check the library's hot-path invariants
$(BUILD)/test_runner: $(TEST_SRC) tests/test.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) -DSPKR_DEBUG $(STB_INC) $(TEST_SRC) $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

# make help reads a target's description from its rule line: the prerequisites go in a variable
TEST_PREREQS = $(BUILD)/test_runner $(BUILD)/spikerecon $(BUILD)/minimal $(BUILD)/spikerecon_hooked $(BUILD)/cli_image_check \
               $(BUILD)/cli_jobs_check \
               compile-matrix simd-check help-check
test: $(TEST_PREREQS) ## build and run the test suite (needs only this repo)
	$(BUILD)/test_runner
	$(BUILD)/cli_image_check
	$(BUILD)/cli_jobs_check $(BUILD)
	sh tests/cli_test.sh $(BUILD)/spikerecon
	sh tests/write_fail_test.sh $(BUILD)/spikerecon_hooked
	sh tests/doc_code_test.sh
	sh tests/api_doc_test.sh
	sh tests/install_test.sh

# The tool's image files, case by case (tests/cli_image_check.c).
$(BUILD)/cli_image_check: tests/cli_image_check.c examples/cli_image.c examples/cli.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) tests/cli_image_check.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

# The job runner of -j N (tests/cli_jobs_check.c).
$(BUILD)/cli_jobs_check: tests/cli_jobs_check.c examples/cli.c examples/cli_image.c examples/cli.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) tests/cli_jobs_check.c examples/cli.c examples/cli_image.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

# The tool with tests/write_hook.c: its output module's system calls fail on
# request (SPKR_TEST_IO), for tests/write_fail_test.sh.
$(BUILD)/spikerecon_hooked: $(CLI_SRC) $(CLI_HDRS) tests/write_hook.c $(HDR) $(BUILD)/stb_impl.o $(BUILD)/.camera-$(CAMERA)
	$(CC) $(ALL_CFLAGS) $(CLI_CAMERA_FLAGS) $(STB_INC) $(CLI_SRC) tests/write_hook.c $(BUILD)/stb_impl.o -o $@ $(CLI_CAMERA_LIBS) $(LDLIBS)

# The SIMD paths (SSE2 on x86-64) and the scalar code give the same bits.
simd-check: $(BUILD)/simd_check $(BUILD)/simd_check_scalar ## the SIMD (SSE2) and scalar code give the same bits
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

test-data: $(BUILD)/test_runner $(BUILD)/spikerecon ## check the shared data files too (DATA=../shared/data)
	$(BUILD)/test_runner --data $(DATA)
	sh tests/cli_data_test.sh $(BUILD)/spikerecon $(DATA)
	sh tests/doc_figures_test.sh $(BUILD)/spikerecon $(DATA)

# The header must compile as C99, as C++, static, and without stdio.
compile-matrix: $(BUILD)/.matrix ## the header as C99, C++, static and without stdio (-Werror)
$(BUILD)/.matrix: $(HDR) tests/compile_check.c
	@mkdir -p $(BUILD)
	$(CC) $(WARN) -Werror -c tests/compile_check.c -o $(BUILD)/cc_c99.o
	$(CC) $(WARN) -Werror -DSPIKERECON_STATIC -c tests/compile_check.c -o $(BUILD)/cc_static.o
	$(CC) $(WARN) -Werror -DSPKR_NO_STDIO -c tests/compile_check.c -o $(BUILD)/cc_nostdio.o
	$(CXX) -x c++ -std=c++11 -Wall -Wextra -pedantic -Werror -c tests/compile_check.c -o $(BUILD)/cc_cpp.o
	@touch $@

demo: $(BUILD)/spikerecon ## simulate a moving scene, reconstruct it, write build/demo.png, print PSNR
	$(BUILD)/spikerecon demo -o $(BUILD)/demo.png

clean: ## remove build/
	rm -rf $(BUILD)

# parts with make rules of their own (flow benchmark, fuzzing, ...)
-include mk/*.mk

$(BUILD)/bench_decode: bench/bench_decode.c bench/bench_util.h $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(ALL_CFLAGS) -O2 $< -o $@ $(LDLIBS)

bench-decode: $(BUILD)/bench_decode ## decoding throughput (GB/s, frames/s)
	$(BUILD)/bench_decode

# Run time against error, every method and preset (docs/benchmarks.md).
# make bench [DATA=../shared/data] [BENCH_OUT=docs]; make bench-smoke (reduced, < 2 min)
BENCH_OUT ?= $(BUILD)
BENCH_DATA = $(if $(wildcard $(DATA)/reds),--data $(DATA))
$(BUILD)/bench: bench/bench.c bench/bench_util.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) bench/bench.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

bench: $(BUILD)/bench ## run time against error of every method and preset (DATA, BENCH_OUT)
	$(BUILD)/bench $(BENCH_DATA) --csv $(BENCH_OUT)/bench.csv --svg $(BENCH_OUT)/bench.svg --png $(BENCH_OUT)/bench.png > $(BENCH_OUT)/bench.txt
	@cat $(BENCH_OUT)/bench.txt

bench-smoke: $(BUILD)/bench ## the benchmark on a reduced suite (< 2 min)
	$(BUILD)/bench --smoke $(BENCH_DATA) --csv $(BUILD)/bench-smoke.csv --svg $(BUILD)/bench-smoke.svg --png $(BUILD)/bench-smoke.png

# Each adaptive stage of MAHTF alone and together, per preset: PSNR (docs/mahtf.md, "Defaults of the presets").
bench-stages: $(BUILD)/bench ## PSNR of each adaptive MAHTF stage per preset (STAGES=fast|balanced|quality|all)
	$(BUILD)/bench $(BENCH_DATA) --stages $(or $(STAGES),all)

# The noise model of the filters against the ground truth (docs/mahtf.md, "Noise model").
$(BUILD)/bench_noise: bench/bench_noise.c $(HDR)
	@mkdir -p $(BUILD)
	$(CC) $(ALL_CFLAGS) $< -o $@ $(LDLIBS)
bench-noise: $(BUILD)/bench_noise ## the noise model against the ground truth, docs/noise.svg
	$(BUILD)/bench_noise --svg $(BENCH_OUT)/noise.svg

# Peak memory and wall time on 20,000-poll recordings (docs/benchmarks.md); about 5 minutes.
bench-memory: $(BUILD)/spikerecon ## peak memory and time on 20,000-poll recordings (about 5 min)
	sh bench/memory.sh $(BUILD)/spikerecon $(BUILD)/memory

# eval -j 2 against -j 1 on 8 simulated files (docs/datasets.md); about a minute.
bench-eval: $(BUILD)/spikerecon ## eval -j 2 against -j 1 on 8 simulated files (about a minute; EVAL_METHODS=mahtf:quality)
	sh bench/eval_jobs.sh $(BUILD)/spikerecon $(BUILD)/bench-eval $(EVAL_METHODS)

# Mutation run: every mutant of tests/mutants.txt alone, then the suite (about 1-2 minutes each).
mutants: ## apply each bug of tests/mutants.txt, report survivors (about an hour)
	sh tests/mutants.sh tests/mutants.txt $(DATA)

# Installs the header, the pkg-config file, the tool and its manual page;
# uninstall removes exactly those four files (not the directories).
install: $(BUILD)/spikerecon ## install header, spikerecon.pc, tool, man page (PREFIX, DESTDIR)
	install -d $(DESTDIR)$(INCLUDEDIR) $(DESTDIR)$(BINDIR) $(DESTDIR)$(PKGCONFIGDIR) $(DESTDIR)$(MANDIR)/man1
	install -m 644 $(HDR) $(DESTDIR)$(INCLUDEDIR)/spikerecon.h
	install -m 755 $(BUILD)/spikerecon $(DESTDIR)$(BINDIR)/spikerecon
	install -m 644 docs/spikerecon.1 $(DESTDIR)$(MANDIR)/man1/spikerecon.1
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@INCLUDEDIR@|$(INCLUDEDIR)|' -e 's|@VERSION@|$(VERSION)|' \
	  spikerecon.pc.in > $(BUILD)/spikerecon.pc
	install -m 644 $(BUILD)/spikerecon.pc $(DESTDIR)$(PKGCONFIGDIR)/spikerecon.pc

uninstall: ## remove what make install put (same PREFIX, DESTDIR)
	rm -f $(addprefix $(DESTDIR),$(INSTALLED))

# The pictures of docs/ (README, docs/reconstructor.md): the methods side by
# side on a REDS file with its ground truth and on the real capture.
$(BUILD)/montage: tools/montage.c $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) $< $(BUILD)/stb_impl.o -o $@ -lm

figures: $(BUILD)/spikerecon $(BUILD)/montage ## the methods side by side on REDS and real data, into docs/ (DATA)
	sh tools/figures.sh $(BUILD)/spikerecon $(BUILD)/montage $(DATA) docs
