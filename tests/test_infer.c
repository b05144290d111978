/* test_infer.c - tests of section "infer". */
#include "test.h"

void test_infer(void) {}

void test_infer_data(void) {}
