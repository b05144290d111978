/* test_recon.c - the streaming reconstructor (section 7). */
#include "test.h"

const test_case test_recon_cases[] = {{NULL, NULL, 0}};
