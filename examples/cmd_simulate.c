/* cmd_simulate.c - `spikerecon simulate IMAGE -o OUT.dat`: spikes of a still
   image moved under a simulated sensor, with optional ground-truth frames.
   Frames are written as they are made (to a temporary, renamed at the end
   with the ground truth), so memory does not grow with --frames. */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64
#include "cli.h"
#include <errno.h>
#include <math.h>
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

int cmd_simulate(int argc, char **argv) {
    const char *image = NULL, *out = NULL, *gt_prefix = "gt_";
    spkr_sim_desc d;
    spkr_image im;
    spkr_sim sim;
    spkr_format fmt;
    spkr_result r;
    static cli_out o;
    static cli_files files;
    int frames = 100, i, status = CLI_OK, gt_polls[SIM_MAX_GT], gt_count = 0, w = 0, h = 0, t, have_sim = 0;
    double v;
    char err[512], *gt_names = NULL;
    float *pixels = NULL;
    uint8_t *upright = NULL, *stored = NULL;
    size_t stored_bytes = 0;
    memset(&d, 0, sizeof(d));
    memset(&fmt, 0, sizeof(fmt));
    fmt.orientation = SPKR_ORIENT_FLIP_VERTICAL;
    for (i = 0; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        int ok = 1, takes = 1;
        if (cli_parse_quiet_option(a)) continue;
        if ((!strcmp(a, "-o") || !strcmp(a, "--gt-prefix")) && !val) return cli_usage_error("%s needs a value", a);
        if (!strcmp(a, "-o")) out = val;
        else if (!strcmp(a, "--frames")) ok = cli_parse_int(a, val, 1, CLI_MAX_POLL, &frames);
        else if (!strcmp(a, "-W")) ok = cli_parse_int(a, val, 1, 16384, &d.width);
        else if (!strcmp(a, "-H")) ok = cli_parse_int(a, val, 1, 16384, &d.height);
        else if (!strcmp(a, "--vx")) ok = cli_parse_double(a, val, -1e4, 1e4, &d.motion.vx);
        else if (!strcmp(a, "--vy")) ok = cli_parse_double(a, val, -1e4, 1e4, &d.motion.vy);
        else if (!strcmp(a, "--rot")) { ok = cli_parse_double(a, val, -360, 360, &v); d.motion.rotation = v * 3.14159265358979323846 / 180.0; }
        else if (!strcmp(a, "--zoom")) ok = cli_parse_double(a, val, -0.5, 0.5, &d.motion.zoom);
        else if (!strcmp(a, "--rate")) { ok = cli_parse_double(a, val, 1e-6, 1, &v); d.rate = (float)v; }
        else if (!strcmp(a, "--photons")) { ok = cli_parse_double(a, val, 0, 1e6, &v); d.photons = (float)v; }
        else if (!strcmp(a, "--dark")) { ok = cli_parse_double(a, val, 0, 1, &v); d.dark = (float)v; }
        else if (!strcmp(a, "--gain-spread")) { ok = cli_parse_double(a, val, 0, 1, &v); d.gain_spread = (float)v; }
        else if (!strcmp(a, "--threshold-spread")) { ok = cli_parse_double(a, val, 0, 0.5, &v); d.threshold_spread = (float)v; }
        else if (!strcmp(a, "--hot")) { ok = cli_parse_double(a, val, 0, 1, &v); d.hot_fraction = (float)v; }
        else if (!strcmp(a, "--seed")) ok = cli_parse_u64(a, val, &d.seed);
        else if (!strcmp(a, "--gt-at")) { gt_count = cli_parse_int_list(a, val, gt_polls, SIM_MAX_GT, CLI_MAX_POLL); ok = gt_count >= 0; }
        else if (!strcmp(a, "--gt-prefix")) gt_prefix = val;
        else if (!strcmp(a, "--flip")) ok = cli_parse_flip(val, &fmt.orientation);
        else if (a[0] == '-' && a[1]) return cli_usage_error("simulate: unknown option '%s'", a);
        else {
            takes = 0;
            if (image) return cli_usage_error("simulate: one IMAGE only ('%s' and '%s')", image, a);
            image = a;
        }
        if (!ok) return CLI_USAGE; /* the parser said why */
        i += takes;
    }
    if (!image || !out)
        return cli_usage_error("usage: spikerecon simulate IMAGE -o OUT.dat [--frames N --vx PX --vy PX --rot DEG "
                               "--zoom REL --rate R --photons P --dark D --seed S --gt-at LIST --gt-prefix P] "
                               "(--frames 1..2147483647, --gt-at at most %d polls, --seed 0..2^64-1)", SIM_MAX_GT);
    for (i = 0; i < gt_count; i++)
        if (gt_polls[i] >= frames) return cli_usage_error("--gt-at: poll %d is not below --frames %d", gt_polls[i], frames);
    if (!(gt_names = gt_pattern(gt_prefix))) return cli_data_error("simulate: out of memory");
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
