/* test.h - the tiny test framework of the spikerecon test runner.

   Every tests/test_<part>.c file defines named test cases and a table of them:
       static void stream_round_trip(void) { ... CHECK(...); REQUIRE(...); ... }
       const test_case test_stream_cases[] = {
           {"stream/round_trip", stream_round_trip, 0},
           {"stream/data/reds", stream_reds, 1},      -- 1: needs --data DIR
           {NULL, NULL, 0}};
   tests/test_main.c lists the tables. `build/test_runner --list` prints the
   names, `--filter TEXT` runs the cases whose name contains TEXT, `--data DIR`
   runs the cases that need the shared data files (and only those).

   CHECK(cond) counts a failure and goes on; REQUIRE(cond) counts a failure
   and ends the case at once (a precondition: what follows would only fail
   for the same reason, or crash). A case passes when none of its checks
   failed. */
#ifndef SPKR_TEST_H
#define SPKR_TEST_H
#include <stdio.h>
#include <math.h>
#include "../spikerecon.h"

typedef struct test_case {
    const char *name;      /* "part/what", unique */
    void (*run)(void);
    int needs_data;        /* runs only with --data DIR */
} test_case;

extern const char *spkr_test_data_dir; /* the --data DIR, or NULL */
extern int spkr_test_checks, spkr_test_failures; /* of the case running */

void spkr_test_fail(const char *file, int line, const char *expr, const char *fmt, ...);

/* One assertion: counts, and prints the failing expression with its place. */
#define CHECK(cond) do { spkr_test_checks++; if (!(cond)) spkr_test_fail(__FILE__, __LINE__, #cond, NULL); } while (0)
/* Like CHECK, with a printf-style explanation of the values involved. */
#define CHECKF(cond, ...) do { spkr_test_checks++; if (!(cond)) spkr_test_fail(__FILE__, __LINE__, #cond, __VA_ARGS__); } while (0)
#define CHECK_OK(expr) do { spkr_result check_r_ = (expr); \
    CHECKF(check_r_ == SPKR_OK, "%s", spkr_result_string(check_r_)); } while (0)
/* The same, ending the case when it fails. */
#define REQUIRE(cond) do { spkr_test_checks++; if (!(cond)) { spkr_test_fail(__FILE__, __LINE__, #cond, NULL); return; } } while (0)
#define REQUIREF(cond, ...) do { spkr_test_checks++; if (!(cond)) { spkr_test_fail(__FILE__, __LINE__, #cond, __VA_ARGS__); return; } } while (0)
#define REQUIRE_OK(expr) do { spkr_result check_r_ = (expr); \
    REQUIREF(check_r_ == SPKR_OK, "%s", spkr_result_string(check_r_)); } while (0)
/* REQUIRE and REQUIRE_OK that first release what the case holds. */
#define REQUIRE_ELSE(cond, cleanup) do { spkr_test_checks++; if (!(cond)) { \
    spkr_test_fail(__FILE__, __LINE__, #cond, NULL); cleanup; return; } } while (0)
#define REQUIRE_OK_ELSE(expr, cleanup) do { spkr_result req_r_ = (expr); spkr_test_checks++; if (req_r_ != SPKR_OK) { \
    spkr_test_fail(__FILE__, __LINE__, #expr, "%s", spkr_result_string(req_r_)); cleanup; return; } } while (0)

/* An empty stream of w x h pixels (the default allocator). */
static inline spkr_result stream_new(spkr_stream *s, int w, int h) {
    spkr_stream_desc d = {0};
    d.width = w;
    d.height = h;
    return spkr_stream_init(s, &d);
}

#endif
