/* test_main.c - the one test runner: `build/test_runner` runs the unit tests,
   `build/test_runner --data DIR` also checks the shared spike files in DIR
   (../shared/data). Every test part is a function of its own file. */
#define SPIKERECON_IMPLEMENTATION
#include "test.h"
#include <string.h>

int spkr_test_passed, spkr_test_failed;
const char *spkr_test_data_dir;

void test_stream(void);
void test_sim(void);
void test_infer(void);
void test_flow(void);
void test_filter(void);
void test_camera(void);
void test_stress(void);
void test_infer_data(void);
void test_filter_data(void);

typedef struct test_part { const char *name; void (*run)(void); int needs_data; } test_part;

static const test_part parts[] = {
    {"stream", test_stream, 0},
    {"sim", test_sim, 0},
    {"infer", test_infer, 0},
    {"flow", test_flow, 0},
    {"filter", test_filter, 0},
    {"camera", test_camera, 0},
    {"stress", test_stress, 0},
    {"infer_data", test_infer_data, 1},
    {"filter_data", test_filter_data, 1},
};

int main(int argc, char **argv) {
    size_t i;
    const char *only = NULL;
    int a;
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--data") && a + 1 < argc) spkr_test_data_dir = argv[++a];
        else if (!strcmp(argv[a], "--only") && a + 1 < argc) only = argv[++a];
        else { fprintf(stderr, "usage: %s [--data DIR] [--only PART]\n", argv[0]); return 1; }
    }
    for (i = 0; i < sizeof(parts) / sizeof(parts[0]); i++) {
        int before_fail = spkr_test_failed, before_pass = spkr_test_passed;
        if (parts[i].needs_data != (spkr_test_data_dir != NULL)) continue;
        if (only && strcmp(only, parts[i].name)) continue;
        parts[i].run();
        fprintf(stderr, "[%s] checks: %d passed, %d failed\n", parts[i].name, spkr_test_passed - before_pass,
                spkr_test_failed - before_fail);
    }
    fflush(stderr);
    printf("%d passed, %d failed\n", spkr_test_passed, spkr_test_failed);
    return spkr_test_failed ? 1 : 0;
}
