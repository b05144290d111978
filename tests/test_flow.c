/* test_flow.c - tests of section "flow" (filled in as the section lands). */
#include "test.h"

void test_flow(void) {}
