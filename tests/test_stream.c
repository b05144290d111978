/* test_stream.c - tests of section "stream". */
#include "test.h"

void test_stream(void) {}
