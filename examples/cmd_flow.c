/* cmd_flow.c - `spikerecon flow`: optical flow between two images. */
#include "cli.h"

int cmd_flow(int argc, char **argv) {
    (void)argc; (void)argv;
    return cli_usage_error("flow: the optical flow section is not in this build yet");
}
