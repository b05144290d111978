/* bench_mahtf.c - quality and speed of the temporal filters on the REDS files.
   make bench-mahtf DATA=../shared/data  [BENCH_ARGS="--methods tfp41,mahtf --reps 3"]
   For each of the three 301-poll REDS files: reconstructs poll 151 (the README's
   TFP figures are reproduced with this index, see docs/mahtf.md) with each
   method and prints PSNR / SSIM against the ground-truth PNG and the time of
   one frame on one core (processor time, the median of --reps runs; it
   excludes the decoding and the context set-up, which a range amortises).
   "tfi45" times spkr_tfi_range over the 45 polls key-22..key+22 (what an
   isolated MAHTF frame needs); its PSNR is that of the key poll.
   "mahtf-range" times the key poll after polls key-3..key-1 were reconstructed
   with the same context: the per-frame cost of `--from A --to B --step 1`. */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "stb_image.h"

/* Simulated scenes: the built-in test scene under a 400x250 sensor, moving
   along (3, -1) at 0.2..2 px/poll; at poll 100: TFP-41, MAHTF with the
   built-in flow, and MAHTF given the exact motion as its flow (what a perfect
   flow would buy). */
static double sim_vx, sim_vy; /* the exact motion of the current scene, px/poll */
static spkr_result exact_flow(void *user, int poll0, int poll1, const float *i0, const float *i1, int width, int height,
                              float *u, float *v, float *confidence) {
    size_t k;
    (void)user; (void)i0; (void)i1; (void)confidence;
    for (k = 0; k < (size_t)width * height; k++) {
        u[k] = (float)(sim_vx * (poll1 - poll0));
        v[k] = (float)(sim_vy * (poll1 - poll0));
    }
    return SPKR_OK;
}

static double psnr_of(const float *rate, const float *gt, size_t n) {
    static uint8_t g8[400 * 250];
    static float g[400 * 250];
    size_t k;
    spkr_rate_to_gray(rate, n, 0.6f, g8);
    for (k = 0; k < n; k++) g[k] = g8[k];
    return spkr_psnr(g, gt, n);
}

static void sim_gain(void) {
    enum { W = 400, H = 250, SW = 560, SH = 370, KEY = 100 };
    static const double speeds[5] = {0.2, 0.5, 1.0, 1.5, 2.0};
    static float scene[SW * SH], gt[W * H], rate[W * H];
    double sum = 0.0;
    int i;
    spkr_sim_test_scene(SW, SH, scene);
    printf("%-10s %8s %8s %8s %8s\n", "px/poll", "tfp41", "mahtf", "exact", "gain");
    for (i = 0; i < 5; i++) {
        spkr_sim_desc d;
        spkr_image im;
        spkr_stream s;
        spkr_sim sim;
        spkr_mahtf_desc md;
        double pt, pm, pe;
        memset(&d, 0, sizeof(d)); memset(&md, 0, sizeof(md));
        im.width = SW; im.height = SH; im.pixels = scene;
        d.width = W; d.height = H; d.images = &im; d.image_count = 1; d.seed = 11;
        sim_vx = d.motion.vx = speeds[i] * 3.0 / sqrt(10.0);
        sim_vy = d.motion.vy = -speeds[i] / sqrt(10.0);
        if (spkr_simulate(&d, 2 * KEY + 1, &s) != SPKR_OK || spkr_sim_init(&sim, &d) != SPKR_OK) return;
        spkr_sim_ground_truth(&sim, KEY, gt);
        spkr_sim_free(&sim);
        spkr_tfp(&s, KEY, 41, rate);
        pt = psnr_of(rate, gt, W * H);
        spkr_mahtf(&s, KEY, &md, rate);
        pm = psnr_of(rate, gt, W * H);
        md.flow_fn = exact_flow;
        spkr_mahtf(&s, KEY, &md, rate);
        pe = psnr_of(rate, gt, W * H);
        printf("%-10.1f %8.2f %8.2f %8.2f %+8.2f\n", speeds[i], pt, pm, pe, pm - pt);
        sum += pm - pt;
        spkr_stream_free(&s);
    }
    printf("mean gain of mahtf over tfp41: %+.2f dB\n", sum / 5);
}

/* processor time of this (single-threaded) process: one core, not disturbed
   by the other jobs sharing the machine */
static double now_ms(void) { return (double)clock() * 1000.0 / CLOCKS_PER_SEC; }

typedef struct method { const char *name; int kind; int tfp_window; spkr_mahtf_desc d; } method;

int main(int argc, char **argv) {
    const char *data = "../shared/data", *only = NULL;
    const char *files[3] = {"200_part1", "200_part3", "203_part2"};
    int reps = 1, key = 151, a, f, m, nm = 0;
    method ms[16];
    double sum_psnr[16] = {0}, sum_ssim[16] = {0}, sum_ms[16] = {0};
    memset(ms, 0, sizeof(ms));
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--data") && a + 1 < argc) data = argv[++a];
        else if (!strcmp(argv[a], "--reps") && a + 1 < argc) reps = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--key") && a + 1 < argc) key = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--methods") && a + 1 < argc) only = argv[++a];
        else if (!strcmp(argv[a], "--sim")) { sim_gain(); return 0; }
        else { fprintf(stderr, "usage: %s [--data DIR] [--reps N] [--key K] [--methods a,b] [--sim]\n", argv[0]); return 1; }
    }
    if (reps < 1) reps = 1;
    if (reps > 101) reps = 101; /* the size of the median buffer */
    ms[nm].name = "tfp41"; ms[nm].kind = 0; ms[nm].tfp_window = 41; nm++;
    ms[nm].name = "tfi"; ms[nm].kind = 2; nm++;
    ms[nm].name = "stf"; ms[nm].kind = 1; ms[nm].d.method = SPKR_MAHTF_STF_ONLY; nm++;
    ms[nm].name = "ltf"; ms[nm].kind = 1; ms[nm].d.method = SPKR_MAHTF_LTF_ONLY; nm++;
    ms[nm].name = "mahtf"; ms[nm].kind = 1; nm++;
    ms[nm].name = "mahtf-full"; ms[nm].kind = 1; ms[nm].d.force_full = 1; nm++;
    ms[nm].name = "mahtf-norefine"; ms[nm].kind = 1; ms[nm].d.no_refine = 1; nm++;
    ms[nm].name = "mahtf-spikes"; ms[nm].kind = 1; ms[nm].d.prelim = SPKR_PRELIM_SPIKES; nm++;
    ms[nm].name = "mahtf-range"; ms[nm].kind = 3; nm++;
    ms[nm].name = "mahtf-w80"; ms[nm].kind = 1; ms[nm].d.window = 80; nm++;
    ms[nm].name = "tfi45"; ms[nm].kind = 4; nm++;
    printf("%-10s %-15s %8s %7s %9s  %s\n", "file", "method", "PSNR", "SSIM", "ms/frame", "flows static refine-skipped");
    for (f = 0; f < 3; f++) {
        char path[1024];
        spkr_stream s;
        spkr_decode_desc dd;
        int gw, gh, gc;
        unsigned char *gt8;
        float *gt, *rate, *gray;
        size_t n, k;
        memset(&dd, 0, sizeof(dd));
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.dat", data, files[f]);
        if (spkr_decode_file(path, &dd, &s, NULL) != SPKR_OK) { fprintf(stderr, "cannot read %s\n", path); return 2; }
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.png", data, files[f]);
        gt8 = stbi_load(path, &gw, &gh, &gc, 1);
        if (!gt8 || gw != s.width || gh != s.height) { fprintf(stderr, "cannot read %s\n", path); return 2; }
        n = (size_t)gw * gh;
        gt = (float *)malloc(n * sizeof(float)); rate = (float *)malloc(45 * n * sizeof(float)); gray = (float *)malloc(n * sizeof(float));
        for (k = 0; k < n; k++) gt[k] = gt8[k];
        for (m = 0; m < nm; m++) {
            double best, p, q, times[101];
            int rep, i, j;
            uint8_t *g8 = (uint8_t *)malloc(n);
            spkr_mahtf_ctx ctx;
            spkr_mahtf_stats st;
            memset(&st, 0, sizeof(st));
            if (only && !strstr(only, ms[m].name)) { free(g8); continue; }
            if (only) { /* exact name match within the list */
                const char *hit = strstr(only, ms[m].name);
                size_t L = strlen(ms[m].name);
                int okm = 0;
                while (hit) {
                    if ((hit == only || hit[-1] == ',') && (hit[L] == ',' || hit[L] == 0)) { okm = 1; break; }
                    hit = strstr(hit + 1, ms[m].name);
                }
                if (!okm) { free(g8); continue; }
            }
            for (rep = 0; rep < reps; rep++) {
                double t0, t;
                spkr_result r;
                /* a fresh context each rep: a frame from scratch (set-up not timed) */
                if (ms[m].kind >= 1 && ms[m].kind != 2 && ms[m].kind != 4 && spkr_mahtf_init(&ctx, &s, &ms[m].d) != SPKR_OK) {
                    fprintf(stderr, "init failed\n");
                    return 2;
                }
                if (ms[m].kind == 3) { /* a range with step 1: the frames before the key warm the cache */
                    int kk;
                    for (kk = key - 3; kk < key; kk++)
                        if (spkr_mahtf_frame(&ctx, kk, rate) != SPKR_OK) return 2;
                }
                t0 = now_ms();
                r = ms[m].kind == 0 ? spkr_tfp(&s, key, ms[m].tfp_window, rate)
                  : ms[m].kind == 2 ? spkr_tfi(&s, key, 0, 0, rate)
                  : ms[m].kind == 4 ? spkr_tfi_range(&s, key - 22, 45, 0, 0, rate)
                  : spkr_mahtf_frame(&ctx, key, rate); /* kinds 1 and 3 */
                t = now_ms() - t0;
                if (r != SPKR_OK) { fprintf(stderr, "%s: %s\n", ms[m].name, spkr_result_string(r)); return 2; }
                if (ms[m].kind == 1 || ms[m].kind == 3) { st = ctx.stats; spkr_mahtf_free(&ctx); }
                times[rep] = t;
            }
            for (i = 1; i < reps; i++) /* median: sort the times */
                for (j = i; j > 0 && times[j] < times[j - 1]; j--) { double x = times[j]; times[j] = times[j - 1]; times[j - 1] = x; }
            best = times[reps / 2];
            if (ms[m].kind == 4) memmove(rate, rate + 22 * n, n * sizeof(float)); /* the key poll */
            spkr_rate_to_gray(rate, n, 0.6f, g8);
            for (k = 0; k < n; k++) gray[k] = g8[k];
            p = spkr_psnr(gray, gt, n); q = spkr_ssim(gray, gt, gw, gh);
            printf("%-10s %-15s %8.2f %7.4f %9.1f  %d %d %d\n", files[f], ms[m].name, p, q, best, st.flows, st.is_static,
                   st.refine_skipped);
            fflush(stdout);
            sum_psnr[m] += p; sum_ssim[m] += q; sum_ms[m] += best;
            free(g8);
        }
        free(gt); free(rate); free(gray); stbi_image_free(gt8);
        spkr_stream_free(&s);
    }
    for (m = 0; m < nm; m++)
        if (sum_ms[m] > 0.0 || sum_psnr[m] > 0.0)
            printf("%-10s %-15s %8.2f %7.4f %9.1f\n", "mean", ms[m].name, sum_psnr[m] / 3, sum_ssim[m] / 3, sum_ms[m] / 3);
    return 0;
}
