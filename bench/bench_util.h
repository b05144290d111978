/* bench_util.h - timing and order statistics shared by the benchmark programs. */
#ifndef SPKR_BENCH_UTIL_H
#define SPKR_BENCH_UTIL_H
#include <stdlib.h>
#include <time.h>

/* Monotonic wall clock in seconds. */
static double bench_now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static int bench_cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Median, min and max of n samples (sorts them). */
typedef struct bench_stats { double median, min, max; } bench_stats;
static bench_stats bench_summarise(double *samples, int n) {
    bench_stats r;
    qsort(samples, (size_t)n, sizeof(double), bench_cmp_double);
    r.median = n % 2 ? samples[n / 2] : 0.5 * (samples[n / 2 - 1] + samples[n / 2]);
    r.min = samples[0];
    r.max = samples[n - 1];
    return r;
}
#endif
