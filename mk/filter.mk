# Section 6 (temporal filtering, MAHTF): benchmark and golden images.
.PHONY: bench-mahtf golden

# make bench-mahtf DATA=../shared/data [BENCH_ARGS="--methods mahtf,tfp41 --reps 3"]
$(BUILD)/bench_mahtf: bench/bench_mahtf.c bench/bench_util.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) bench/bench_mahtf.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

bench-mahtf: $(BUILD)/bench_mahtf ## MAHTF on the shared REDS files (DATA, BENCH_ARGS)
	$(BUILD)/bench_mahtf --data $(DATA) $(BENCH_ARGS)

# Regenerates the golden images of tests/test_filter.c (only on purpose).
$(BUILD)/golden_gen: tests/golden_gen.c tests/filter_scenes.h $(HDR) $(BUILD)/stb_impl.o
	$(CC) $(ALL_CFLAGS) $(STB_INC) tests/golden_gen.c $(BUILD)/stb_impl.o -o $@ $(LDLIBS)

golden: $(BUILD)/golden_gen ## regenerate tests/golden/ (review the diff)
	$(BUILD)/golden_gen tests/golden
