/* cmd_info.c - `spikerecon info FILE`: what a spike file holds. */
#include "cli.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int cmd_info(int argc, char **argv) {
    cli_stream_options so;
    const char *path = NULL;
    spkr_stream s;
    int i, status = CLI_OK, hot = 0, dead = 0, t;
    size_t n, k;
    uint32_t *count;
    uint64_t total = 0;
    cli_stream_options_default(&so);
    for (i = 0; i < argc; i++) {
        if (cli_parse_stream_option(argc, argv, &i, &so, &status)) { if (status) return status; continue; }
        if (argv[i][0] == '-' && argv[i][1]) return cli_usage_error("info: unknown option '%s'", argv[i]);
        if (path) return cli_usage_error("info: one FILE only ('%s' and '%s')", path, argv[i]);
        path = argv[i];
    }
    if (!path) return cli_usage_error("usage: spikerecon info FILE [-W 400 -H 250] [--flip vertical|none|rot180]");
    if ((status = cli_load_stream(path, &so.format, so.keep_whole_frames, &s)) != CLI_OK) return status;
    n = (size_t)s.width * (size_t)s.height;
    count = (uint32_t *)calloc(n, sizeof(uint32_t));
    if (!count) { spkr_stream_free(&s); return cli_data_error("%s: out of memory", path); }
    for (t = 0; t < s.frames; t++)
        for (k = 0; k < n; k++) count[k] += (uint32_t)((s.bits[(size_t)t * s.frame_bytes + k / 8] >> (k % 8)) & 1);
    for (k = 0; k < n; k++) {
        total += count[k];
        if (count[k] == 0) dead++;
        else if (count[k] > 0.95 * s.frames) hot++;
    }
    printf("file          %s\n", path);
    printf("size          %d x %d pixels, %d frames (polls)\n", s.width, s.height, s.frames);
    printf("duration      %.3f ms at 20 kHz, %.3f ms at 40 kHz\n", s.frames / 20.0, s.frames / 40.0);
    printf("mean rate     %.4f spikes per poll\n", (double)total / ((double)n * s.frames));
    printf("auto white    %.4f spikes per poll (99.5th percentile of pixel rates)\n", spkr_auto_white_rate(&s));
    printf("hot pixels    %d (fire at more than 95%% of polls)\n", hot);
    printf("dead pixels   %d (no spike at all)\n", dead);
    free(count);
    spkr_stream_free(&s);
    return CLI_OK;
}
