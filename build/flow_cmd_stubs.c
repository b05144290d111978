int cli_usage_error(const char *fmt, ...); __attribute__((weak)) int cmd_info(int c, char **v);
__attribute__((weak)) int cmd_info(int c, char **v) { (void)c; (void)v; return cli_usage_error("not in this build"); }
int cli_usage_error(const char *fmt, ...); __attribute__((weak)) int cmd_simulate(int c, char **v);
__attribute__((weak)) int cmd_simulate(int c, char **v) { (void)c; (void)v; return cli_usage_error("not in this build"); }
int cli_usage_error(const char *fmt, ...); __attribute__((weak)) int cmd_reconstruct(int c, char **v);
__attribute__((weak)) int cmd_reconstruct(int c, char **v) { (void)c; (void)v; return cli_usage_error("not in this build"); }
int cli_usage_error(const char *fmt, ...); __attribute__((weak)) int cmd_demo(int c, char **v);
__attribute__((weak)) int cmd_demo(int c, char **v) { (void)c; (void)v; return cli_usage_error("not in this build"); }
