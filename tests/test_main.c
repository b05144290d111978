/* test_main.c - the one test runner (see test.h):
       build/test_runner                   every unit case
       build/test_runner --list            the case names
       build/test_runner --filter TEXT     the cases whose name contains TEXT
       build/test_runner --data DIR        the cases that read the shared data in DIR
   Prints each failing check, then one line per case, then the totals; the
   status is 1 when a case failed (or a filter matched nothing). */
#define SPIKERECON_IMPLEMENTATION
#include "test.h"
#include <stdarg.h>
#include <string.h>

const char *spkr_test_data_dir;
int spkr_test_checks, spkr_test_failures;

void spkr_test_fail(const char *file, int line, const char *expr, const char *fmt, ...) {
    spkr_test_failures++;
    fprintf(stderr, "FAIL %s:%d: %s", file, line, expr);
    if (fmt) {
        va_list ap;
        va_start(ap, fmt);
        fputs(": ", stderr);
        vfprintf(stderr, fmt, ap);
        va_end(ap);
    }
    fputc('\n', stderr);
}

extern const test_case test_stream_cases[], test_sim_cases[], test_infer_cases[], test_flow_cases[],
    test_filter_cases[], test_recon_cases[], test_camera_cases[], test_stress_cases[];
static const test_case *const tables[] = {test_stream_cases, test_sim_cases,  test_infer_cases,  test_flow_cases,
                                          test_filter_cases, test_recon_cases, test_camera_cases, test_stress_cases};

int main(int argc, char **argv) {
    const char *filter = NULL;
    int a, list = 0, cases = 0, failed = 0, checks = 0;
    size_t t;
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--data") && a + 1 < argc) spkr_test_data_dir = argv[++a];
        else if (!strcmp(argv[a], "--filter") && a + 1 < argc) filter = argv[++a];
        else if (!strcmp(argv[a], "--list")) list = 1;
        else {
            fprintf(stderr, "usage: %s [--list] [--filter TEXT] [--data DIR]\n", argv[0]);
            return 1;
        }
    }
    for (t = 0; t < sizeof(tables) / sizeof(tables[0]); t++) {
        const test_case *c;
        for (c = tables[t]; c->name; c++) {
            if (filter && !strstr(c->name, filter)) continue;
            if (list) {
                printf("%s%s\n", c->name, c->needs_data ? "  (--data)" : "");
                continue;
            }
            if (c->needs_data != (spkr_test_data_dir != NULL)) continue;
            spkr_test_checks = spkr_test_failures = 0;
            c->run();
            cases++;
            checks += spkr_test_checks;
            if (spkr_test_failures) failed++;
            fprintf(stderr, "%-4s %s (%d checks%s)\n", spkr_test_failures ? "FAIL" : "ok", c->name, spkr_test_checks,
                    spkr_test_failures ? ", failed" : "");
        }
    }
    if (list) return 0;
    fflush(stderr);
    printf("%d cases, %d checks: %d cases passed, %d failed\n", cases, checks, cases - failed, failed);
    if (cases == 0) {
        fprintf(stderr, "no case matched%s%s\n", filter ? " the filter " : "", filter ? filter : "");
        return 1;
    }
    return failed ? 1 : 0;
}
