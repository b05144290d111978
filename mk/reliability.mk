# mk/reliability.mk - fuzzing, sanitizers and valgrind (issue 6).
# Included by the main Makefile; docs/reliability.md explains each target.
#   make fuzz FUZZ_SECONDS=N   every harness N seconds (clang, libFuzzer + ASan/UBSan)
#   make fuzz-smoke            every harness FUZZ_SMOKE_SECONDS, then the corpus replay
#   make fuzz-replay           the committed corpus through gcc-built replay mains (ASan/UBSan)
#   make sanitize              the test runner, the image checks (cli_image_check) and CLI tests under ASan/UBSan
#   make valgrind              memcheck of build/spikerecon: info, simulate, reconstruct (files and stdin)

FUZZ_HARNESSES    = decode push rowtag recon flo framer image
FUZZ_CC          ?= clang
FUZZ_SECONDS     ?= 60
FUZZ_SMOKE_SECONDS ?= 20
FUZZ_MAX_LEN     ?= 4096
FUZZ_ARGS        ?=
FUZZ_NICE        ?= nice -n 10
SAN_FLAGS         = -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
# the fuzz and replay builds also trap float division by zero: the library
# never divides by zero (tests may, to make a NaN on purpose)
FUZZ_SAN_FLAGS    = $(SAN_FLAGS) -fsanitize=float-divide-by-zero
FUZZ_FLAGS        = -g -O1 -DSPKR_DEBUG -fsanitize=fuzzer $(FUZZ_SAN_FLAGS)
FUZZ_DEPS         = fuzz/fuzz_common.h $(HDR)
# per harness: recon spends most of its time in loops over spikes, where
# comparison tracing (CMP-guided mutation, of no use for spike bits) would
# take 60% of the time; its inputs are at most 530 bytes.
FUZZ_EXTRA_recon  = -fno-sanitize-coverage=trace-cmp
FUZZ_LEN_recon    = 600
# image: the tool's image code with stb_image (PNG only, as the tool builds it)
FUZZ_EXTRA_image  = $(STB_INC)
REPLAY_EXTRA_image = $(STB_INC)
SAN_ENV           = ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
VALGRIND         ?= valgrind
VALGRIND_FLAGS    = --error-exitcode=1 --leak-check=full --errors-for-leak-kinds=definite,indirect -q
VALGRIND_FLAGS_ERR = --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite,indirect -q

.PHONY: fuzz fuzz-build fuzz-smoke fuzz-replay sanitize valgrind

# --- libFuzzer builds: build/fuzz/fuzz_<harness> ---------------------------
$(BUILD)/fuzz/fuzz_%: fuzz/fuzz_%.c $(FUZZ_DEPS)
	@mkdir -p $(BUILD)/fuzz
	$(FUZZ_CC) $(WARN) -ffp-contract=off $(FUZZ_FLAGS) $(FUZZ_EXTRA_$*) $< -o $@ $(LDLIBS)

$(BUILD)/fuzz/fuzz_image $(BUILD)/replay_image: examples/cli_image.c examples/cli.h examples/stb_impl.c $(BUILD)/.deps

fuzz-build: $(addprefix $(BUILD)/fuzz/fuzz_,$(FUZZ_HARNESSES)) ## build the libFuzzer harnesses (clang)

# One process at a time (niced); new inputs go to build/fuzz/corpus-<harness>, the
# committed seeds in fuzz/corpus/<harness> are only read. Findings are written
# as build/fuzz/<harness>-crash-*; copy them to fuzz/corpus/<harness>/ once fixed.
fuzz: fuzz-build ## every harness FUZZ_SECONDS (60) with ASan and UBSan
	@set -e; for h in $(FUZZ_HARNESSES); do \
	  mkdir -p $(BUILD)/fuzz/corpus-$$h; \
	  echo "fuzz: $$h for $(FUZZ_SECONDS) s"; \
	  len=$(FUZZ_MAX_LEN); [ $$h = recon ] && len=$(FUZZ_LEN_recon); \
	  dict=fuzz/spkr.dict; [ -f fuzz/$$h.dict ] && dict=fuzz/$$h.dict; \
	  $(SAN_ENV) $(FUZZ_NICE) $(BUILD)/fuzz/fuzz_$$h -max_total_time=$(FUZZ_SECONDS) -max_len=$$len \
	    -dict=$$dict -artifact_prefix=$(BUILD)/fuzz/$$h- -print_final_stats=1 $(FUZZ_ARGS) \
	    $(BUILD)/fuzz/corpus-$$h fuzz/corpus/$$h 2>&1 | tee $(BUILD)/fuzz/$$h.log | grep -E '^(#[0-9]+.*DONE|stat::number_of_executed_units|==[0-9]+==ERROR|SUMMARY)' || true; \
	  if grep -qE '^==[0-9]+==ERROR|check failed|runtime error|deadly signal|Test unit written' $(BUILD)/fuzz/$$h.log; then \
	    echo "fuzz: $$h found a problem, see $(BUILD)/fuzz/$$h.log"; exit 1; fi; \
	done

fuzz-smoke: ## every harness FUZZ_SMOKE_SECONDS (20), then fuzz-replay
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=$(FUZZ_SMOKE_SECONDS)
	@$(MAKE) --no-print-directory fuzz-replay

# --- replay mains: gcc (any C compiler), no libFuzzer -----------------------
$(BUILD)/replay_%: fuzz/fuzz_%.c fuzz/replay_main.c $(FUZZ_DEPS)
	@mkdir -p $(BUILD)
	$(CC) $(ALL_CFLAGS) -DSPKR_DEBUG $(FUZZ_SAN_FLAGS) $(REPLAY_EXTRA_$*) fuzz/replay_main.c $< -o $@ $(LDLIBS)

fuzz-replay: $(addprefix $(BUILD)/replay_,$(FUZZ_HARNESSES)) ## the committed corpus through gcc-built replays (ASan, UBSan)
	@set -e; for h in $(FUZZ_HARNESSES); do \
	  printf '%-8s ' $$h; $(SAN_ENV) $(BUILD)/replay_$$h fuzz/corpus/$$h; done

# --- the test suite under ASan/UBSan: build/san/ ----------------------------
SAN_BUILD = $(BUILD)/san
$(SAN_BUILD)/test_runner: $(TEST_SRC) tests/test.h $(HDR) $(BUILD)/stb_impl.o
	@mkdir -p $(SAN_BUILD)
	$(CC) $(ALL_CFLAGS) -DSPKR_DEBUG $(SAN_FLAGS) $(STB_INC) $(TEST_SRC) $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

$(SAN_BUILD)/spikerecon: $(CLI_SRC) $(CLI_HDRS) $(HDR) $(BUILD)/stb_impl.o $(BUILD)/.camera-$(CAMERA)
	@mkdir -p $(SAN_BUILD)
	$(CC) $(ALL_CFLAGS) $(CLI_CAMERA_FLAGS) $(SAN_FLAGS) $(STB_INC) $(CLI_SRC) $(BUILD)/stb_impl.o -o $@ $(CLI_CAMERA_LIBS) $(LDLIBS)

$(SAN_BUILD)/cli_image_check: tests/cli_image_check.c examples/cli_image.c examples/cli.h $(HDR) $(BUILD)/stb_impl.o
	@mkdir -p $(SAN_BUILD)
	$(CC) $(ALL_CFLAGS) $(SAN_FLAGS) $(STB_INC) tests/cli_image_check.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

sanitize: $(SAN_BUILD)/test_runner $(SAN_BUILD)/spikerecon $(SAN_BUILD)/cli_image_check ## the test suite and CLI tests under ASan and UBSan
	$(SAN_ENV) $(SAN_BUILD)/test_runner
	$(SAN_ENV) $(SAN_BUILD)/cli_image_check
	@# cli_test.sh also runs the parts' tests/cli_*_test.sh (cli_bad_input_test.sh among them)
	$(SAN_ENV) sh tests/cli_test.sh $(SAN_BUILD)/spikerecon

# --- valgrind memcheck of the command-line tool ----------------------------
# A 16x16 gray gradient as a binary PGM (the tool's own reader), simulated for
# 60 polls, then described and reconstructed (TFI, TFP, multi-cycle TFI with a
# ground truth, a range, MAHTF one poll and a range; a MAHTF range through
# stdin with two workers, a y4m video to a file and to stdout, info through
# stdin); flow between two reconstructions; a noisy moving simulation with
# ground truth; and error paths (two through stdin: a truncated stream and a
# video past the end; truncated images; a stream past --max-frames; an output
# over an input), which must exit 2 (1) without a valgrind error or leak.
VG_DIR = $(BUILD)/valgrind
valgrind: $(BUILD)/spikerecon ## memcheck of the tool's commands and error paths
	@mkdir -p $(VG_DIR)
	@rm -f $(VG_DIR)/*
	@{ printf 'P5\n16 16\n255\n'; i=0; while [ $$i -lt 256 ]; do printf "\\$$(printf '%03o' $$i)"; i=$$((i+1)); done; } > $(VG_DIR)/scene.pgm
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon simulate $(VG_DIR)/scene.pgm -o $(VG_DIR)/s.dat --frames 60 --seed 7
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon info $(VG_DIR)/s.dat -W 16 -H 16
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct $(VG_DIR)/s.dat -W 16 -H 16 --method tfi --at 30 -o $(VG_DIR)/tfi.png
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct $(VG_DIR)/s.dat -W 16 -H 16 --method tfp --at 30 -o $(VG_DIR)/tfp.png
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct $(VG_DIR)/s.dat -W 16 -H 16 --method tfi --tfi-m 3 --at 20 -o $(VG_DIR)/gt.png --gt $(VG_DIR)/scene.pgm
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct $(VG_DIR)/s.dat -W 16 -H 16 --method tfp --from 0 --to 50 --step 10 -o $(VG_DIR)/f%02d.png
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct $(VG_DIR)/s.dat -W 16 -H 16 --method mahtf --at 30 -o $(VG_DIR)/mahtf.png
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct $(VG_DIR)/s.dat -W 16 -H 16 --method mahtf --preset fast --from 20 --to 40 --step 10 -o $(VG_DIR)/m%02d.png
	@# streaming: a range through stdin (read and discard, then the reconstructor), a y4m video, info through stdin
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct - -W 16 -H 16 --method mahtf --workers 2 --from 25 --to 35 --step 5 -o $(VG_DIR)/p%02d.png < $(VG_DIR)/s.dat
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct $(VG_DIR)/s.dat -W 16 -H 16 --method tfi --rate 0.6 --from 0 --to 59 -o $(VG_DIR)/v.y4m
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon reconstruct - -W 16 -H 16 --method stf --from 50 --to 59 -o - < $(VG_DIR)/s.dat > $(VG_DIR)/v2.y4m
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon info - -W 16 -H 16 < $(VG_DIR)/s.dat
	@# the camera command (hidapi builds): a replay recorded while a MAHTF preview thread drops frames
	if [ "$(CAMERA)" = 1 ]; then $(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon camera --replay $(VG_DIR)/s.dat -W 16 -H 16 \
	  --row-tags 0 --record $(VG_DIR)/cam.dat --preview $(VG_DIR)/cam.png --preview-ms 0 --queue 4 --method mahtf --rate 0.6 && \
	  cmp $(VG_DIR)/s.dat $(VG_DIR)/cam.dat; fi
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon flow $(VG_DIR)/tfi.png $(VG_DIR)/tfp.png -o $(VG_DIR)/f.flo --vis $(VG_DIR)/f.png
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon simulate $(VG_DIR)/scene.pgm -o $(VG_DIR)/n.dat --frames 20 --photons 5 --dark 0.1 --hot 0.1 --vx 0.3 --rot 2 --gt-at 1,2 --gt-prefix $(VG_DIR)/gt_
	@# error paths: status 2 from the tool, 99 would be a valgrind error
	head -c 100 $(VG_DIR)/s.dat > $(VG_DIR)/cut.dat
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon info $(VG_DIR)/cut.dat -W 16 -H 16; test $$? -eq 2
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon reconstruct - -W 16 -H 16 --method tfp --from 0 --to 2 -o $(VG_DIR)/c%d.png < $(VG_DIR)/cut.dat; test $$? -eq 2
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon reconstruct - -W 16 -H 16 --method tfp --from 40 --to 70 -o $(VG_DIR)/e.y4m < $(VG_DIR)/s.dat; test $$? -eq 2
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon reconstruct $(VG_DIR)/s.dat -W 16 -H 16 --at 5 -o $(VG_DIR)/no/x.png; test $$? -eq 2
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon simulate $(VG_DIR)/scene.pgm -o $(VG_DIR)/no/s.dat --gt-at 1,2 --gt-prefix $(VG_DIR)/gt2_; test $$? -eq 2
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon simulate $(VG_DIR)/missing.pgm -o $(VG_DIR)/m.dat; test $$? -eq 2
	@# hostile images (issue 11): a truncated PGM and PNG, refused without reading past them; a PPM read
	head -c 200 $(VG_DIR)/scene.pgm > $(VG_DIR)/cut.pgm
	head -c 60 $(VG_DIR)/tfi.png > $(VG_DIR)/cut.png
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon simulate $(VG_DIR)/cut.pgm -o $(VG_DIR)/t.dat; test $$? -eq 2
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon flow $(VG_DIR)/tfi.png $(VG_DIR)/cut.png -o $(VG_DIR)/t.flo; test $$? -eq 2
	{ printf 'P6\n16 16\n255\n'; head -c 768 $(VG_DIR)/s.dat; } > $(VG_DIR)/rgb.ppm
	$(VALGRIND) $(VALGRIND_FLAGS) $(BUILD)/spikerecon simulate $(VG_DIR)/rgb.ppm -o $(VG_DIR)/rgb.dat --frames 5 --gt-at 2 --gt-prefix $(VG_DIR)/rgb_
	@# a stream past --max-frames; an output that is an input (refused before any work)
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon info /dev/zero -W 8 -H 1 --max-frames 1000; test $$? -eq 2
	$(VALGRIND) $(VALGRIND_FLAGS_ERR) $(BUILD)/spikerecon flow $(VG_DIR)/tfi.png $(VG_DIR)/tfp.png -o $(VG_DIR)/tfi.png; test $$? -eq 1
	test -z "$$(ls -A $(VG_DIR) | grep -E '^(c[0-9]+\.png|e\.y4m|t\.dat|t\.flo|.*\.tmp)$$')" || { echo "valgrind: a failed run left files behind"; exit 1; }
	@echo "valgrind: no errors, no leaks"
