/* cmd_info.c - `spikerecon info FILE`: what a spike file holds. The file (or
   stdin, `-`) is read frame by frame into a census of per-pixel spike counts:
   constant memory whatever its length, and at most --max-frames frames.
   Without -W/-H a data set's config.yaml may give the size; a size
   implausible for the data is warned about, and `info --guess-size FILE`
   ranks the candidate sizes. */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64
#include "cli_dataset.h"
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int add_frame(void *user, const uint8_t *bits, int64_t index) {
    (void)index;
    spkr_census_add((spkr_census *)user, bits);
    return 0;
}

/* info --guess-size FILE: the candidates, most plausible first. */
static int guess_size(const char *path) {
    spkr_size_candidate c[10];
    int count = 0, i, status;
    size_t got = 0;
    uint64_t bytes = 0;
    if ((status = cli_size_guess(path, c, 10, &count, &got, &bytes)) != CLI_OK) return status;
    printf("file          %s (%llu bytes, the first %zu read)\n", path, (unsigned long long)bytes, got);
    if (count == 0) {
        printf("no candidate: no known size, and no size of at least 16x16 whose frames divide the file, with enough "
               "frames in the bytes read (64, or as many as 400x250 frames fit)\n");
        return fflush(stdout) != 0 || ferror(stdout) ? cli_data_error("stdout: cannot write") : CLI_OK;
    }
    printf("rank  size          score  spatial  contrast  frames  note\n");
    for (i = 0; i < count; i++) {
        char size[32];
        snprintf(size, sizeof(size), "%dx%d", c[i].width, c[i].height);
        printf("%4d  %-11s  %6.4f  %7.4f  %8.4f  %6d  %s%s\n", i + 1, size, c[i].score, c[i].spatial, c[i].contrast,
               c[i].frames, c[i].known ? "known camera size" : "",
               c[i].repeats ? (c[i].known ? ", frames stacked" : "frames stacked") : "");
    }
    return fflush(stdout) != 0 || ferror(stdout) ? cli_data_error("stdout: cannot write") : CLI_OK;
}

typedef struct info_args {
    const char *path;
    int guess;                  /* --guess-size */
} info_args;

static int info_file(void *user, const char *arg) {
    return cli_only_one("info", "FILE", &((info_args *)user)->path, arg);
}

static const cli_option info_options[] = {
    {"--guess-size", NULL, NULL, "the candidate frame sizes of FILE, most plausible first", CLI_OPT_FLAG,
     offsetof(info_args, guess), 0, 0, NULL, NULL},
};
static const cli_group info_group = {"options", info_options, CLI_COUNT(info_options)};

const cli_command cli_cmd_info = {
    "info",
    "FILE|- [options]\n--guess-size FILE",
    "what a spike file holds: size, frames, mean rate, automatic white, hot and dead pixels",
    "without -W/-H a data set's config.yaml may give the size; a size implausible for the data is warned about\n",
    {&info_group, &cli_stream_format_group, &cli_stream_read_group, NULL},
    info_file,
};

int cmd_info(int argc, char **argv) {
    cli_stream_options so;
    info_args args = {NULL, 0};
    void *targets[] = {&args, &so, &so};
    const char *path;
    cli_input in;
    spkr_census census;
    spkr_census_summary sum;
    spkr_stream_desc sd;
    spkr_result r;
    int status = CLI_OK, guess;
    cli_stream_options_default(&so);
    if (!cli_parse(&cli_cmd_info, argc, argv, targets, &args, &status)) return status;
    if (!args.path) return cli_usage(&cli_cmd_info);
    path = args.path;
    guess = args.guess;
    if (guess) return guess_size(path);
    if ((status = cli_dataset_size(&so, path, 0)) != CLI_OK) return status;
    if ((status = cli_input_open(&in, path, &so)) != CLI_OK) return status;
    if (in.regular && in.frames > so.max_frames) { /* known from its size: refused before reading */
        cli_input_close(&in);
        return cli_input_too_long(&in);
    }
    memset(&sd, 0, sizeof(sd));
    sd.width = so.format.width;
    sd.height = so.format.height;
    if ((r = spkr_census_init(&census, &sd)) != SPKR_OK) {
        cli_input_close(&in);
        return cli_data_error("%s: %s", in.name, spkr_result_string(r));
    }
    status = cli_input_stream(&in, 0, add_frame, &census);
    if (status == CLI_OK && (r = spkr_census_summary_of(&census, &sum)) != SPKR_OK)
        status = cli_data_error("%s: %s", in.name, spkr_result_string(r));
    if (status == CLI_OK) { /* every line at once, after the whole stream checked out */
        double frames = (double)sum.frames;
        printf("file          %s\n", in.is_stdin ? "- (stdin)" : path);
        printf("size          %d x %d pixels, %lld frames (polls)\n", sd.width, sd.height, (long long)sum.frames);
        printf("duration      %.3f ms at 20 kHz, %.3f ms at 40 kHz\n", frames / 20.0, frames / 40.0);
        printf("mean rate     %.4f spikes per poll\n", sum.mean_rate);
        printf("auto white    %.4f spikes per poll (99.5th percentile of pixel rates)\n", sum.white_rate);
        printf("hot pixels    %lld (fire at more than 95%% of polls)\n", (long long)sum.hot_pixels);
        printf("dead pixels   %lld (no spike at all)\n", (long long)sum.dead_pixels); /* flushed and checked by cli_finish */
        if (status == CLI_OK) cli_size_warning(path, &so); /* a note on stderr; the data itself decoded fine */
    }
    spkr_census_free(&census);
    cli_input_close(&in);
    return status;
}
