/* test.h - the tiny test framework of the spikerecon test runner.
   Each tests/test_*.c file defines `void test_<part>(void)` made of CHECK()s;
   tests/test_main.c calls them and prints "N passed, N failed". */
#ifndef SPKR_TEST_H
#define SPKR_TEST_H
#include <stdio.h>
#include <math.h>
#include "../spikerecon.h"

extern int spkr_test_passed, spkr_test_failed;
extern const char *spkr_test_data_dir; /* NULL unless DATA=... was given */

/* One assertion: counts, and prints the failing expression with its place. */
#define CHECK(cond) do { if (cond) spkr_test_passed++; else { spkr_test_failed++; \
    fprintf(stderr, "FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond); } } while (0)
/* Like CHECK, with a printf-style explanation of the values involved. */
#define CHECKF(cond, ...) do { if (cond) spkr_test_passed++; else { spkr_test_failed++; \
    fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond); fprintf(stderr, __VA_ARGS__); \
    fputc('\n', stderr); } } while (0)
#define CHECK_OK(expr) do { spkr_result check_r_ = (expr); CHECKF(check_r_ == SPKR_OK, "%s", spkr_result_string(check_r_)); } while (0)

#endif
