/* test_filter.c - tests of section "filter" (filled in as the section lands). */
#include "test.h"

void test_filter(void) {}

void test_filter_data(void) {}
