/* cmd_simulate.c - `spikerecon simulate IMAGE -o OUT.dat`: spikes of a still
   image moved under a simulated sensor, with optional ground-truth frames. */
#include "cli.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SIM_MAX_GT 256

static int write_ground_truth(const spkr_sim *sim, const char *prefix, const int *polls, int count, char *written, size_t wsize) {
    size_t n = (size_t)sim->width * (size_t)sim->height, k;
    float *gt = (float *)malloc(n * sizeof(float));
    unsigned char *g8 = (unsigned char *)malloc(n);
    int i, status = CLI_OK;
    size_t used = 0;
    written[0] = 0;
    if (!gt || !g8) status = cli_data_error("simulate: out of memory");
    for (i = 0; i < count && status == CLI_OK; i++) {
        char path[4096];
        if (snprintf(path, sizeof(path), "%s%d.png", prefix, polls[i]) >= (int)sizeof(path)) {
            status = cli_usage_error("--gt-prefix: path too long");
            break;
        }
        spkr_sim_ground_truth(sim, polls[i], gt);
        for (k = 0; k < n; k++) g8[k] = (unsigned char)(gt[k] + 0.5f);
        if (cli_write_png_atomic(path, g8, sim->width, sim->height, 1) != 0) {
            status = cli_data_error("%s: cannot write ground truth", path);
            break;
        }
        if (used + strlen(path) + 2 < wsize) { /* remember for clean-up on a later failure */
            memcpy(written + used, path, strlen(path) + 1);
            used += strlen(path) + 1;
            written[used] = 0;
        }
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
    spkr_stream s;
    spkr_format fmt;
    spkr_result r;
    int frames = 100, i, status = CLI_OK, gt_polls[SIM_MAX_GT], gt_count = 0, w = 0, h = 0, t;
    double v;
    char err[512];
    static char written[65536];
    float *pixels;
    memset(&d, 0, sizeof(d));
    memset(&fmt, 0, sizeof(fmt));
    fmt.orientation = SPKR_ORIENT_FLIP_VERTICAL;
    for (i = 0; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        int ok = 1, takes = 1;
        if ((!strcmp(a, "-o") || !strcmp(a, "--gt-prefix")) && !val) return cli_usage_error("%s needs a value", a);
        if (!strcmp(a, "-o")) out = val;
        else if (!strcmp(a, "--frames")) ok = cli_parse_int(a, val, 1, 1 << 24, &frames);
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
        else if (!strcmp(a, "--seed")) { ok = cli_parse_double(a, val, 0, 9007199254740992.0, &v); d.seed = (uint64_t)v; }
        else if (!strcmp(a, "--gt-at")) { gt_count = cli_parse_int_list(a, val, gt_polls, SIM_MAX_GT); ok = gt_count >= 0; }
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
                               "--zoom REL --rate R --photons P --dark D --seed S --gt-at LIST --gt-prefix P]");
    for (i = 0; i < gt_count; i++)
        if (gt_polls[i] >= frames) return cli_usage_error("--gt-at: poll %d is not below --frames %d", gt_polls[i], frames);
    pixels = cli_load_gray(image, &w, &h, err, sizeof(err));
    if (!pixels) return cli_data_error("%s", err);
    im.width = w; im.height = h; im.pixels = pixels;
    d.images = &im;
    d.image_count = 1;
    if (d.width == 0) d.width = w;
    if (d.height == 0) d.height = h;
    if (((long)d.width * d.height) % 8 != 0) {
        free(pixels);
        return cli_usage_error("simulate: sensor %dx%d: width*height must be a multiple of 8 for a .dat file (set -W/-H)",
                               d.width, d.height);
    }
    r = spkr_sim_init(&sim, &d);
    if (r != SPKR_OK) { free(pixels); return cli_usage_error("simulate: %s", spkr_result_string(r)); }
    r = spkr_stream_init(&s, sim.width, sim.height, NULL);
    if (r == SPKR_OK) r = spkr_stream_reserve(&s, frames);
    for (t = 0; t < frames && r == SPKR_OK; t++) {
        r = spkr_sim_step(&sim, s.bits + (size_t)t * s.frame_bytes);
        s.frames += r == SPKR_OK;
        if (frames >= 1000 && t % 1000 == 999) fprintf(stderr, "\rsimulate: %d / %d polls", t + 1, frames);
    }
    if (frames >= 1000) fputc('\n', stderr);
    if (r != SPKR_OK) status = cli_data_error("simulate: %s", spkr_result_string(r));
    if (status == CLI_OK) status = write_ground_truth(&sim, gt_prefix, gt_polls, gt_count, written, sizeof(written));
    if (status == CLI_OK && (r = spkr_encode_file(out, &s, &fmt, 0, -1)) != SPKR_OK)
        status = cli_data_error("%s: cannot write: %s", out, spkr_result_string(r));
    if (status != CLI_OK) { /* leave nothing half done behind */
        const char *p;
        for (p = written; *p; p += strlen(p) + 1) remove(p);
    } else {
        fprintf(stderr, "simulate: wrote %s: %d frames of %dx%d\n", out, s.frames, s.width, s.height);
    }
    spkr_stream_free(&s);
    spkr_sim_free(&sim);
    free(pixels);
    return status;
}
