/* bench_mahtf.c - quality and speed of the motion-aligned filters.
   make bench-mahtf DATA=../shared/data  [BENCH_ARGS="--methods tfp41,mahtf --reps 3 --workers 2"]

   Default: for each of the three 301-poll REDS files, poll 151 (the README's
   TFP figures come from that index, see docs/mahtf.md) with each method:
   PSNR / SSIM against the ground-truth PNG, the wall time of that one frame
   (the median of --reps; a fresh reconstructor each time, fed the frames the
   poll needs before the clock starts: set-up and decoding are not timed),
   and the shortcuts' counters. "mahtf-range" is the median time per frame
   of the 30-frame sequence 136..165 (the per-frame cost of `--from --to`).
   --sim: the built-in test scene under a 400x250 sensor moving along (3, -1)
   at 0.2..2 px/poll, poll 100: TFP-41, MAHTF, and MAHTF given the exact
   motion as its flow (what a perfect flow would buy).
   --parallel: the two ways to use 2 cores on a 30-frame sequence: within a
   frame (one reconstructor, 2 workers) against across frames (two
   reconstructors with 1 worker each on their own thread, taking every other
   frame), wall time per frame of the whole sequence, and their memory. */
#define _POSIX_C_SOURCE 199309L
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include "bench_util.h"
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "stb_image.h"

#define W 400
#define H 250
#define N ((size_t)W * H)

static double sim_vx, sim_vy; /* the exact motion of the current scene, px/poll */
static spkr_result exact_flow(void *user, int64_t poll0, int64_t poll1, const float *i0, const float *i1, int width,
                              int height, float *u, float *v, float *confidence) {
    size_t k;
    (void)user; (void)i0; (void)i1; (void)confidence;
    for (k = 0; k < (size_t)width * height; k++) {
        u[k] = (float)(sim_vx * (double)(poll1 - poll0));
        v[k] = (float)(sim_vy * (double)(poll1 - poll0));
    }
    return SPKR_OK;
}

static double psnr_of(const float *rate, const float *gt, float white) {
    static uint8_t g8[N];
    static float g[N];
    size_t k;
    spkr_rate_to_gray(rate, N, white, g8);
    for (k = 0; k < N; k++) g[k] = g8[k];
    return spkr_psnr(g, gt, N);
}
static double ssim_of(const float *rate, const float *gt, float white) {
    static uint8_t g8[N];
    static float g[N];
    size_t k;
    spkr_rate_to_gray(rate, N, white, g8);
    for (k = 0; k < N; k++) g[k] = g8[k];
    return spkr_ssim(g, gt, W, H);
}

static spkr_recon_desc base_desc(int workers) {
    spkr_recon_desc d;
    memset(&d, 0, sizeof(d));
    d.width = W;
    d.height = H;
    d.white_rate = 0.6f; /* the REDS-based sets' white */
    d.workers = workers;
    return d;
}

static void sim_gain(int workers) {
    enum { SW = 560, SH = 370, KEY = 100 };
    static const double speeds[5] = {0.2, 0.5, 1.0, 1.5, 2.0};
    static float scene[SW * SH], gt[N], rate[N];
    double sum = 0.0;
    int i;
    spkr_sim_test_scene(SW, SH, scene);
    printf("%-10s %8s %8s %8s %8s\n", "px/poll", "tfp41", "mahtf", "exact", "gain");
    for (i = 0; i < 5; i++) {
        spkr_sim_desc d;
        spkr_image im;
        spkr_stream s;
        spkr_sim sim;
        spkr_recon_desc rd = base_desc(workers);
        double pt, pm, pe;
        memset(&d, 0, sizeof(d));
        im.width = SW; im.height = SH; im.pixels = scene;
        d.width = W; d.height = H; d.images = &im; d.image_count = 1; d.seed = 11;
        sim_vx = d.motion.vx = speeds[i] * 3.0 / sqrt(10.0);
        sim_vy = d.motion.vy = -speeds[i] / sqrt(10.0);
        if (spkr_simulate(&d, 2 * KEY + 1, &s) != SPKR_OK || spkr_sim_init(&sim, &d) != SPKR_OK) return;
        spkr_sim_ground_truth(&sim, KEY, gt);
        spkr_sim_free(&sim);
        rd.method = SPKR_METHOD_TFP;
        if (spkr_reconstruct(&s, KEY, &rd, rate) != SPKR_OK) return;
        pt = psnr_of(rate, gt, 0.6f);
        rd.method = SPKR_METHOD_MAHTF;
        if (spkr_reconstruct(&s, KEY, &rd, rate) != SPKR_OK) return;
        pm = psnr_of(rate, gt, 0.6f);
        rd.mahtf.flow_fn = exact_flow;
        if (spkr_reconstruct(&s, KEY, &rd, rate) != SPKR_OK) return;
        pe = psnr_of(rate, gt, 0.6f);
        printf("%-10.1f %8.2f %8.2f %8.2f %+8.2f\n", speeds[i], pt, pm, pe, pm - pt);
        sum += pm - pt;
        spkr_stream_free(&s);
    }
    printf("mean gain of mahtf over tfp41: %+.2f dB\n", sum / 5);
}

/* --- one frame of each method ------------------------------------------ */

typedef struct method { const char *name; int range; spkr_recon_desc d; } method;
/* A row of the table: its desc, to be adjusted by the caller. */
static spkr_recon_desc *add(method *ms, int *nm, const char *name, int range, int workers) {
    method *m = &ms[(*nm)++];
    m->name = name;
    m->range = range;
    m->d = base_desc(workers);
    return &m->d;
}

/* Times poll `key` with a fresh reconstructor fed the frames it needs. */
static spkr_result time_one_frame(const spkr_stream *s, const spkr_recon_desc *d, int key, float *rate, double *ms,
                                  spkr_recon_stats *stats) {
    spkr_recon r;
    spkr_result res;
    int t;
    double t0;
    if ((res = spkr_recon_init(&r, d)) != SPKR_OK) return res;
    t = key - r.history < 0 ? 0 : key - r.history;
    res = spkr_recon_start_at(&r, t);
    for (; res == SPKR_OK && spkr_recon_ready(&r, key) == SPKR_ERROR_NOT_READY; t++)
        res = t < s->frames ? spkr_recon_push(&r, s->bits + (size_t)t * s->frame_bytes) : spkr_recon_finish(&r);
    t0 = bench_now();
    if (res == SPKR_OK) res = spkr_recon_frame(&r, key, rate);
    *ms = (bench_now() - t0) * 1e3;
    *stats = r.stats;
    spkr_recon_free(&r);
    return res;
}

/* The median time per frame of polls [first, first+count) as a sequence;
   rate gets poll `key`. */
static spkr_result time_range(const spkr_stream *s, const spkr_recon_desc *d, int first, int count, int key, float *rate,
                              double *ms) {
    spkr_recon r;
    spkr_result res;
    double times[256];
    int t, p = first, k = 0;
    static float tmp[N];
    if (count > 256) return SPKR_ERROR_INVALID_ARGUMENT;
    if ((res = spkr_recon_init(&r, d)) != SPKR_OK) return res;
    t = first - r.history < 0 ? 0 : first - r.history;
    res = spkr_recon_start_at(&r, t);
    for (; res == SPKR_OK && p < first + count; t++) {
        res = t < s->frames ? spkr_recon_push(&r, s->bits + (size_t)t * s->frame_bytes) : spkr_recon_finish(&r);
        while (res == SPKR_OK && p < first + count && spkr_recon_ready(&r, p) == SPKR_OK) {
            double t0 = bench_now();
            res = spkr_recon_frame(&r, p, p == key ? rate : tmp);
            times[k++] = (bench_now() - t0) * 1e3;
            p++;
        }
    }
    spkr_recon_free(&r);
    if (res == SPKR_OK) *ms = bench_summarise(times, k).median;
    return res;
}

/* --- parallel: within a frame or across frames --------------------------- */

typedef struct half_job { const spkr_stream *s; spkr_recon_desc d; int first, count, parity; spkr_result r; } half_job;
/* Every other frame of the range (first + parity, + 2, ...) with its own reconstructor. */
static void *half_run(void *arg) {
    half_job *j = (half_job *)arg;
    spkr_recon r;
    static float rates[2][N];
    int t, p = j->first + j->parity;
    j->r = spkr_recon_init(&r, &j->d);
    if (j->r != SPKR_OK) return NULL;
    t = p - r.history < 0 ? 0 : p - r.history;
    j->r = spkr_recon_start_at(&r, t);
    for (; j->r == SPKR_OK && p < j->first + j->count; t++) {
        j->r = t < j->s->frames ? spkr_recon_push(&r, j->s->bits + (size_t)t * j->s->frame_bytes) : spkr_recon_finish(&r);
        while (j->r == SPKR_OK && p < j->first + j->count && spkr_recon_ready(&r, p) == SPKR_OK) {
            j->r = spkr_recon_frame(&r, p, rates[j->parity]);
            p += 2;
        }
    }
    spkr_recon_free(&r);
    return NULL;
}

static void parallel_ways(const spkr_stream *s, const char *file) {
    static const spkr_preset presets[2] = {SPKR_PRESET_BALANCED, SPKR_PRESET_FAST};
    int i;
    for (i = 0; i < 2; i++) {
        spkr_recon_desc d = base_desc(2);
        double t0, within, across;
        half_job jobs[2];
        pthread_t th;
        int p;
        spkr_recon r;
        static float tmp[N];
        d.preset = presets[i];
        /* within a frame: one reconstructor, 2 workers */
        t0 = bench_now();
        if (spkr_recon_init(&r, &d) != SPKR_OK) return;
        {
            int t = 136 - r.history;
            spkr_recon_start_at(&r, t);
            for (p = 136; p < 166; t++) {
                spkr_recon_push(&r, s->bits + (size_t)t * s->frame_bytes);
                while (p < 166 && spkr_recon_ready(&r, p) == SPKR_OK) spkr_recon_frame(&r, p++, tmp);
            }
        }
        spkr_recon_free(&r);
        within = (bench_now() - t0) * 1e3 / 30;
        /* across frames: two reconstructors, 1 worker each, on two threads */
        d.workers = 1;
        for (p = 0; p < 2; p++) {
            jobs[p].s = s;
            jobs[p].d = d;
            jobs[p].first = 136;
            jobs[p].count = 30;
            jobs[p].parity = p;
        }
        t0 = bench_now();
        if (pthread_create(&th, NULL, half_run, &jobs[1]) != 0) return;
        half_run(&jobs[0]);
        pthread_join(th, NULL);
        across = (bench_now() - t0) * 1e3 / 30;
        printf("%-10s %-9s within a frame (2 workers): %6.1f ms/frame   across frames (2 x 1 worker): %6.1f ms/frame%s\n",
               file, spkr_preset_name(presets[i]), within, across,
               jobs[0].r != SPKR_OK || jobs[1].r != SPKR_OK ? "  (failed)" : "");
    }
}

int main(int argc, char **argv) {
    const char *data = "../shared/data", *only = NULL;
    const char *files[3] = {"200_part1", "200_part3", "203_part2"};
    int reps = 1, key = 151, a, f, m, nm = 0, workers = 0, parallel = 0;
    method ms[16];
    double sum_psnr[16] = {0}, sum_ssim[16] = {0}, sum_ms[16] = {0};
    memset(ms, 0, sizeof(ms));
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--data") && a + 1 < argc) data = argv[++a];
        else if (!strcmp(argv[a], "--reps") && a + 1 < argc) reps = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--key") && a + 1 < argc) key = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--methods") && a + 1 < argc) only = argv[++a];
        else if (!strcmp(argv[a], "--workers") && a + 1 < argc) workers = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--sim")) { sim_gain(workers); return 0; }
        else if (!strcmp(argv[a], "--parallel")) parallel = 1;
        else {
            fprintf(stderr, "usage: %s [--data DIR] [--reps N] [--key K] [--methods a,b] [--workers N] [--sim] [--parallel]\n", argv[0]);
            return 1;
        }
    }
    if (reps < 1) reps = 1;
    if (reps > 101) reps = 101; /* the size of the median buffer */
    add(ms, &nm, "tfp41", 0, workers)->method = SPKR_METHOD_TFP;
    add(ms, &nm, "tfi", 0, workers)->method = SPKR_METHOD_TFI;
    add(ms, &nm, "stf", 0, workers)->method = SPKR_METHOD_STF;
    add(ms, &nm, "ltf", 0, workers)->method = SPKR_METHOD_LTF;
    add(ms, &nm, "mahtf", 0, workers);
    add(ms, &nm, "mahtf-full", 0, workers)->mahtf.force_full = 1;
    add(ms, &nm, "mahtf-norefine", 0, workers)->mahtf.no_refine = 1;
    add(ms, &nm, "mahtf-spikes", 0, workers)->mahtf.prelim = SPKR_PRELIM_SPIKES;
    add(ms, &nm, "mahtf-range", 1, workers);
    add(ms, &nm, "mahtf-w80", 0, workers)->mahtf.window = 80;
    add(ms, &nm, "mahtf-fast", 0, workers)->preset = SPKR_PRESET_FAST;
    add(ms, &nm, "mahtf-quality", 0, workers)->preset = SPKR_PRESET_QUALITY;
    if (!parallel)
        printf("%-10s %-15s %8s %7s %9s  %s\n", "file", "method", "PSNR", "SSIM", "ms/frame", "flows static refine-skipped");
    for (f = 0; f < 3; f++) {
        char path[1024];
        spkr_stream s;
        spkr_decode_desc dd;
        int gw, gh, gc;
        unsigned char *gt8;
        float *gt, *rate;
        size_t k;
        memset(&dd, 0, sizeof(dd));
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.dat", data, files[f]);
        if (spkr_decode_file(path, &dd, &s, NULL) != SPKR_OK) { fprintf(stderr, "cannot read %s\n", path); return 2; }
        if (parallel) { parallel_ways(&s, files[f]); spkr_stream_free(&s); continue; }
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.png", data, files[f]);
        gt8 = stbi_load(path, &gw, &gh, &gc, 1);
        if (!gt8 || gw != s.width || gh != s.height) { fprintf(stderr, "cannot read %s\n", path); return 2; }
        gt = (float *)malloc(N * sizeof(float));
        rate = (float *)malloc(N * sizeof(float));
        if (!gt || !rate) return 2;
        for (k = 0; k < N; k++) gt[k] = gt8[k];
        for (m = 0; m < nm; m++) {
            double times[101], p, q;
            int rep;
            spkr_recon_stats st;
            memset(&st, 0, sizeof(st));
            if (only) { /* exact name match within the list */
                const char *hit = strstr(only, ms[m].name);
                size_t L = strlen(ms[m].name);
                int okm = 0;
                while (hit) {
                    if ((hit == only || hit[-1] == ',') && (hit[L] == ',' || hit[L] == 0)) { okm = 1; break; }
                    hit = strstr(hit + 1, ms[m].name);
                }
                if (!okm) continue;
            }
            for (rep = 0; rep < reps; rep++) {
                spkr_result r = ms[m].range ? time_range(&s, &ms[m].d, 136, 30, key, rate, &times[rep])
                                            : time_one_frame(&s, &ms[m].d, key, rate, &times[rep], &st);
                if (r != SPKR_OK) { fprintf(stderr, "%s: %s\n", ms[m].name, spkr_result_string(r)); return 2; }
            }
            p = psnr_of(rate, gt, 0.6f);
            q = ssim_of(rate, gt, 0.6f);
            printf("%-10s %-15s %8.2f %7.4f %9.1f  %d %d %d\n", files[f], ms[m].name, p, q,
                   bench_summarise(times, reps).median, st.flows, st.is_static, st.refine_skipped);
            fflush(stdout);
            sum_psnr[m] += p; sum_ssim[m] += q; sum_ms[m] += bench_summarise(times, reps).median;
        }
        free(gt); free(rate); stbi_image_free(gt8);
        spkr_stream_free(&s);
    }
    if (!parallel)
        for (m = 0; m < nm; m++)
            if (sum_ms[m] > 0.0 || sum_psnr[m] > 0.0)
                printf("%-10s %-15s %8.2f %7.4f %9.1f\n", "mean", ms[m].name, sum_psnr[m] / 3, sum_ssim[m] / 3, sum_ms[m] / 3);
    return 0;
}
