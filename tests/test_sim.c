/* test_sim.c - tests of section "sim". */
#include "test.h"

void test_sim(void) {}
