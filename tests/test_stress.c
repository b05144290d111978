/* test_stress.c - tests of section "stress" (filled in as the section lands). */
#include "test.h"

void test_stress(void) {}
