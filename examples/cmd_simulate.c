/* cmd_simulate.c - `spikerecon simulate IMAGE -o OUT.dat`: spikes of a still
   image moved under a simulated sensor, with optional ground-truth frames.
   Frames are written as they are made (to a temporary, renamed at the end
   with the ground truth), so memory does not grow with --frames. */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64
#include "cli.h"
#include <errno.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SIM_MAX_GT 256

/* The names of the ground-truth files, PREFIX<poll>.png, as a pattern
   (a % of the prefix is a literal %). malloc'd. */
static char *gt_pattern(const char *prefix) {
    size_t len = strlen(prefix), k, n = 0;
    char *p = (char *)malloc(2 * len + sizeof("%d.png"));
    if (!p) return NULL;
    for (k = 0; k < len; k++) {
        if (prefix[k] == '%') p[n++] = '%';
        p[n++] = prefix[k];
    }
    memcpy(p + n, "%d.png", sizeof("%d.png"));
    return p;
}

/* Writes the ground truth of each poll (temporaries, kept by cli_finish). */
static int write_ground_truth(const spkr_sim *sim, const char *pattern, const int *polls, int count) {
    size_t n = (size_t)sim->width * (size_t)sim->height, k;
    float *gt = (float *)malloc(n * sizeof(float));
    unsigned char *g8 = (unsigned char *)malloc(n);
    int i, status = CLI_OK;
    spkr_result r;
    static cli_out o;
    if (!gt || !g8) status = cli_data_error("simulate: out of memory");
    for (i = 0; i < count && status == CLI_OK; i++) {
        if ((r = spkr_sim_ground_truth(sim, polls[i], gt)) != SPKR_OK) {
            status = cli_data_error("simulate: ground truth of poll %d: %s", polls[i], spkr_result_string(r));
            break;
        }
        for (k = 0; k < n; k++) g8[k] = (unsigned char)(gt[k] + 0.5f);
        if ((status = cli_out_open(&o, pattern, polls[i])) == CLI_OK) status = cli_write_png(&o, g8, sim->width, sim->height, 1);
    }
    free(gt);
    free(g8);
    return status;
}

typedef struct sim_args {
    const char *image, *out, *gt_prefix;
    spkr_sim_desc d;
    spkr_orientation orientation;   /* --flip */
    int frames;
    int gt_polls[SIM_MAX_GT], gt_count;
} sim_args;

static int sim_image(void *user, const char *arg) {
    return cli_only_one("simulate", "IMAGE", &((sim_args *)user)->image, arg);
}

/* --rot: degrees on the command line, radians in the desc */
static int sim_parse_rotation(const cli_option *opt, const char *value, void *target) {
    double deg;
    if (!cli_parse_double(opt->name, value, opt->lo, opt->hi, &deg)) return 0;
    ((sim_args *)target)->d.motion.rotation = deg * 3.14159265358979323846 / 180.0;
    return 1;
}

static int sim_parse_gt_at(const cli_option *opt, const char *value, void *target) {
    sim_args *a = (sim_args *)target;
    a->gt_count = cli_parse_int_list(opt->name, value, a->gt_polls, SIM_MAX_GT, (long)opt->hi);
    return a->gt_count >= 0;
}

#define SIM(field) offsetof(sim_args, field)
static const cli_option sim_options[] = {
    {"-o", NULL, "OUT.dat", "the spike file written", CLI_OPT_STRING, SIM(out), 0, 0, NULL, NULL},
    {"--frames", NULL, "N", "polls simulated (100)", CLI_OPT_INT, SIM(frames), 1, CLI_MAX_POLL, NULL, NULL},
    {"-W", NULL, "W", "sensor width (the image's)", CLI_OPT_INT, SIM(d.width), 1, 16384, NULL, NULL},
    {"-H", NULL, "H", "sensor height (the image's)", CLI_OPT_INT, SIM(d.height), 1, 16384, NULL, NULL},
    {"--flip", NULL, NULL, "how the rows are stored (vertical, the default: the PKU layout)",
     CLI_OPT_CHOICE, SIM(orientation), 0, 0, cli_flip_choices, NULL},
    {"--vx", NULL, "PX", "horizontal motion, pixels per poll (0)", CLI_OPT_DOUBLE, SIM(d.motion.vx), -1e4, 1e4, NULL, NULL},
    {"--vy", NULL, "PX", "vertical motion, pixels per poll (0)", CLI_OPT_DOUBLE, SIM(d.motion.vy), -1e4, 1e4, NULL, NULL},
    {"--rot", NULL, "DEG", "rotation, degrees per poll (0)", CLI_OPT_CALL, 0, -360, 360, NULL, sim_parse_rotation},
    {"--zoom", NULL, "REL", "zoom, relative scale change per poll (0)", CLI_OPT_DOUBLE, SIM(d.motion.zoom), -0.5, 0.5, NULL,
     NULL},
    {"--rate", NULL, "R", "spikes per poll of white (0.6)", CLI_OPT_FLOAT, SIM(d.rate), 1e-6, 1, NULL, NULL},
    {"--photons", NULL, "P", "photons per threshold: Poisson photon noise (0: none)",
     CLI_OPT_FLOAT, SIM(d.photons), 0, 1e6, NULL, NULL},
    {"--dark", NULL, "D", "dark current, thresholds per poll (0)", CLI_OPT_FLOAT, SIM(d.dark), 0, 1, NULL, NULL},
    {"--gain-spread", NULL, "G", "per-pixel gain, relative standard deviation (0)",
     CLI_OPT_FLOAT, SIM(d.gain_spread), 0, 1, NULL, NULL},
    {"--threshold-spread", NULL, "S", "per-pixel threshold, relative standard deviation (0)",
     CLI_OPT_FLOAT, SIM(d.threshold_spread), 0, 0.5, NULL, NULL},
    {"--hot", NULL, "F", "fraction of pixels that fire at every poll (0)",
     CLI_OPT_FLOAT, SIM(d.hot_fraction), 0, 1, NULL, NULL},
    {"--flicker", NULL, "D", "a lamp's flicker: the light times 1 + D sin(2 pi poll / period), 0..1 (0: none)",
     CLI_OPT_FLOAT, SIM(d.flicker), 0, 1, NULL, NULL},
    {"--flicker-period", NULL, "P", "the flicker's period, polls (200: 100 Hz at 20 kHz)",
     CLI_OPT_FLOAT, SIM(d.flicker_period), 2, 1e9, NULL, NULL},
    {"--seed", NULL, "S", "random seed, 0..18446744073709551615 (0)", CLI_OPT_U64, SIM(d.seed), 0, 0, NULL, NULL},
    {"--gt-at", NULL, "LIST", "polls whose ground truth is written, like 10,20,30 (at most " CLI_NUMBER(SIM_MAX_GT)
     ", none twice, below --frames)", CLI_OPT_CALL, 0, 0, CLI_MAX_POLL, NULL, sim_parse_gt_at},
    {"--gt-prefix", NULL, "P", "names of the ground truth: P<poll>.png (gt_)", CLI_OPT_STRING, SIM(gt_prefix), 0, 0, NULL,
     NULL},
};
static const cli_group sim_group = {"options", sim_options, CLI_COUNT(sim_options)};

const cli_command cli_cmd_simulate = {
    "simulate",
    "IMAGE -o OUT.dat [options]",
    "spikes of a still image moved under a simulated sensor, with ground-truth frames",
    NULL,
    {&sim_group, NULL},
    sim_image,
};

int cmd_simulate(int argc, char **argv) {
    static sim_args a;
    void *targets[] = {&a};
    const char *image, *out;
    spkr_sim_desc d;
    spkr_image im;
    spkr_sim sim;
    spkr_format fmt;
    spkr_result r;
    static cli_out o;
    static cli_files files;
    int frames, i, status = CLI_OK, *gt_polls = a.gt_polls, gt_count, w = 0, h = 0, t, have_sim = 0;
    char err[512], *gt_names = NULL;
    float *pixels = NULL;
    uint8_t *upright = NULL, *stored = NULL;
    size_t stored_bytes = 0;
    memset(&a, 0, sizeof(a));
    a.gt_prefix = "gt_";
    a.frames = 100;
    a.orientation = SPKR_ORIENT_FLIP_VERTICAL;
    if (!cli_parse(&cli_cmd_simulate, argc, argv, targets, &a, &status)) return status;
    if (!a.image || !a.out) return cli_usage(&cli_cmd_simulate);
    image = a.image;
    out = a.out;
    d = a.d;
    frames = a.frames;
    gt_count = a.gt_count;
    memset(&fmt, 0, sizeof(fmt));
    fmt.orientation = a.orientation;
    for (i = 0; i < gt_count; i++)
        if (gt_polls[i] >= frames) return cli_usage_error("--gt-at: poll %d is not below --frames %d", gt_polls[i], frames);
    if (!(gt_names = gt_pattern(a.gt_prefix))) return cli_data_error("simulate: out of memory");
    /* nothing the user gave is replaced, and no output is written twice */
    cli_files_init(&files);
    cli_files_input(&files, "the input image", image);
    cli_files_output(&files, "-o", out, -1, 0, 1);
    for (i = 0; i < gt_count; i++) cli_files_output(&files, "--gt-prefix", gt_names, gt_polls[i], 0, 1);
    if ((status = cli_files_check(&files)) != CLI_OK) goto done;
    if (!(pixels = cli_load_gray(image, &w, &h, err, sizeof(err)))) { status = cli_data_error("%s", err); goto done; }
    im.width = w; im.height = h; im.pixels = pixels;
    d.images = &im;
    d.image_count = 1;
    if (d.width == 0) d.width = w;
    if (d.height == 0) d.height = h;
    if ((r = spkr_sim_init(&sim, &d)) != SPKR_OK) {
        status = cli_usage_error("simulate: sensor %dx%d: %s", d.width, d.height, spkr_result_string(r));
        goto done;
    }
    have_sim = 1;
    fmt.width = sim.width;
    fmt.height = sim.height;
    if ((r = spkr_format_frame_bytes(&fmt, &stored_bytes)) != SPKR_OK) {
        status = cli_usage_error("simulate: %dx%d: %s", sim.width, sim.height, spkr_result_string(r));
        goto done;
    }
    upright = (uint8_t *)malloc(((size_t)sim.width * (size_t)sim.height + 7u) / 8u);
    stored = (uint8_t *)malloc(stored_bytes);
    if (!upright || !stored) { status = cli_data_error("simulate: out of memory"); goto done; }
    if ((status = cli_out_open(&o, out, -1)) != CLI_OK) goto done;
    /* the ground truth first: a bad --gt-prefix fails before the long part */
    if ((status = write_ground_truth(&sim, gt_names, gt_polls, gt_count)) != CLI_OK) goto done;
    for (t = 0; t < frames && status == CLI_OK; t++) {
        if (cli_interrupted()) { status = cli_data_error("simulate: interrupted"); break; }
        if ((r = spkr_sim_step(&sim, upright)) != SPKR_OK || (r = spkr_encode_frame(&fmt, upright, stored)) != SPKR_OK) {
            status = cli_data_error("simulate: poll %d: %s", t, spkr_result_string(r));
            break;
        }
        status = cli_out_write(&o, stored, stored_bytes);
        if (frames >= 1000 && (t % 1000 == 999 || t == frames - 1)) cli_progress("simulate: %d / %d polls", t + 1, frames);
    }
    cli_progress_end();
    if (status == CLI_OK) status = cli_out_close(&o);
    status = cli_finish(status); /* every file in place, or none */
    if (status == CLI_OK) cli_note("simulate: wrote %s: %d frames of %dx%d", out, frames, sim.width, sim.height);
done:
    if (have_sim) spkr_sim_free(&sim);
    free(upright);
    free(stored);
    free(pixels);
    free(gt_names);
    return status; /* main() removes the temporaries of a failure (cli_finish) */
}
