__attribute__((weak)) void test_stream(void); __attribute__((weak)) void test_stream(void) {}
__attribute__((weak)) void test_sim(void); __attribute__((weak)) void test_sim(void) {}
__attribute__((weak)) void test_infer(void); __attribute__((weak)) void test_infer(void) {}
__attribute__((weak)) void test_flow(void); __attribute__((weak)) void test_flow(void) {}
__attribute__((weak)) void test_filter(void); __attribute__((weak)) void test_filter(void) {}
__attribute__((weak)) void test_stress(void); __attribute__((weak)) void test_stress(void) {}
__attribute__((weak)) void test_infer_data(void); __attribute__((weak)) void test_infer_data(void) {}
__attribute__((weak)) void test_filter_data(void); __attribute__((weak)) void test_filter_data(void) {}
