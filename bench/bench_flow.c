/* bench_flow.c - `make bench-flow`: milliseconds per 400x250 pair (one thread;
   median, min and max of repeated runs) and end-point error (10 px border
   excluded) of spikerecon's flow on the anchor cases (docs/anchors.md):
     T  translation (2.5, -1.25)
     A  translation (3, 1.5) + 1 degree rotation + 0.5% zoom
     Z  zero motion
   each with Gaussian noise sigma 4 on 0..255, and on spike-derived frames
   (simulator + TFP, known translation) when the simulator is in the build.
   With OpenCV (BENCH_WITH_OPENCV) DIS and Farneback run on the same frames in
   the same run, and the ratios ours/theirs are printed. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include "../tests/flow_cases.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef BENCH_WITH_OPENCV
void bench_cv_init(void);
int bench_cv_flow(int method, const float *a, const float *b, int w, int h, float *u, float *v);
#endif

#define W 400
#define H 250
#define REPEAT 15
#define MAX_CASES 5

typedef struct bcase { char name[40]; float *a, *b, *gu, *gv; } bcase;

static double now_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e3 + (double)t.tv_nsec * 1e-6;
}
static int cmp_double(const void *x, const void *y) {
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : a > b;
}

typedef struct method {
    const char *name;
    int cv;                /* OpenCV method + 1, or 0 for ours */
    spkr_flow_desc desc;
    int reuse_reference;   /* i0 pyramid kept between calls */
} method;

typedef struct result { double med, min, max, epe; int ok; } result;

static result run(const method *m, spkr_flow_workspace *ws, const bcase *c, float *u, float *v) {
    double t[REPEAT];
    result r;
    int k;
    memset(&r, 0, sizeof(r));
    if (m->reuse_reference && spkr_flow_set_reference(ws, c->a, &m->desc) != SPKR_OK) return r;
    for (k = 0; k < REPEAT; k++) {
        double t0 = now_ms();
        int ok;
        if (m->cv) {
#ifdef BENCH_WITH_OPENCV
            ok = bench_cv_flow(m->cv - 1, c->a, c->b, W, H, u, v) == 0;
#else
            ok = 0;
#endif
        } else {
            ok = spkr_flow_ws(ws, m->reuse_reference ? NULL : c->a, c->b, &m->desc, u, v, NULL) == SPKR_OK;
        }
        t[k] = now_ms() - t0;
        if (!ok) return r;
    }
    qsort(t, REPEAT, sizeof(double), cmp_double);
    r.med = t[REPEAT / 2];
    r.min = t[0];
    r.max = t[REPEAT - 1];
    r.epe = fc_epe(u, v, c->gu, c->gv, W, H, 10);
    r.ok = 1;
    return r;
}

static int make_case(bcase *c, const char *name) {
    size_t n = (size_t)W * H;
    snprintf(c->name, sizeof(c->name), "%s", name);
    c->a = (float *)malloc(n * sizeof(float)); c->b = (float *)malloc(n * sizeof(float));
    c->gu = (float *)malloc(n * sizeof(float)); c->gv = (float *)malloc(n * sizeof(float));
    return c->a && c->b && c->gu && c->gv;
}

/* Spike-derived pair: the textured scene moves (vx, vy) px per poll under the
   simulated sensor; TFP frames (window `win` polls) centred on polls t0 and
   t0 + dt, in gray levels (255 * rate / 0.6). Ground truth: dt * (vx, vy). */
static int make_spike_case(bcase *c, int win, int dt) {
    size_t n = (size_t)W * H, i;
    float *scene = (float *)malloc(n * sizeof(float)), *rate = (float *)malloc(n * sizeof(float));
    fc_motion still = {0, 0, 0, 0};
    spkr_image img;
    spkr_sim_desc sd;
    spkr_stream s;
    spkr_tfp_desc td;
    const double vx = 0.05, vy = -0.025; /* px per poll */
    int t0 = win, ok;
    char name[40];
    snprintf(name, sizeof(name), "spike TFP%d dt=%d", win, dt);
    if (!scene || !rate || !make_case(c, name)) return 0;
    fc_render(&still, W, H, 0, 0, 0, scene);
    img.width = W; img.height = H; img.pixels = scene;
    memset(&sd, 0, sizeof(sd));
    sd.images = &img;
    sd.image_count = 1;
    sd.motion.vx = vx;
    sd.motion.vy = vy;
    sd.seed = 1;
    ok = spkr_simulate(&sd, t0 + dt + win, &s) == SPKR_OK;
    td.window = win;
    ok = ok && spkr_tfp(&s, t0, &td, rate) == SPKR_OK;
    for (i = 0; ok && i < n; i++) c->a[i] = 255.0f * rate[i] / 0.6f;
    ok = ok && spkr_tfp(&s, t0 + dt, &td, rate) == SPKR_OK;
    for (i = 0; ok && i < n; i++) c->b[i] = 255.0f * rate[i] / 0.6f;
    for (i = 0; i < n; i++) { c->gu[i] = (float)(vx * dt); c->gv[i] = (float)(vy * dt); }
    if (ok) spkr_stream_free(&s);
    free(scene);
    free(rate);
    return ok;
}

int main(void) {
    static const fc_motion motions[3] = {{2.5, -1.25, 0, 0}, {3, 1.5, 1, 0.005}, {0, 0, 0, 0}};
    static const char *names[3] = {"T", "A", "Z"};
    bcase cases[MAX_CASES];
    method methods[12];
    int nc = 0, nm = 0, i, j, ours = 0;
    float *u = (float *)malloc(sizeof(float) * W * H), *v = (float *)malloc(sizeof(float) * W * H);
    spkr_flow_workspace ws;
    spkr_flow_desc ws_desc;
    result res[12][MAX_CASES];
    memset(&ws_desc, 0, sizeof(ws_desc));
    ws_desc.finest_level = -1; /* sized for the finest level any method below solves (full-res) */
    if (!u || !v || spkr_flow_workspace_init(&ws, W, H, &ws_desc) != SPKR_OK) return 1;
    for (i = 0; i < 3; i++) {
        if (!make_case(&cases[nc], names[i])) return 1;
        fc_render(&motions[i], W, H, 0, 4.0, 100u + (uint64_t)i, cases[nc].a);
        fc_render(&motions[i], W, H, 1, 4.0, 100u + (uint64_t)i, cases[nc].b);
        fc_truth(&motions[i], W, H, cases[nc].gu, cases[nc].gv);
        nc++;
    }
    if (make_spike_case(&cases[nc], 8, 40)) nc++;
    if (make_spike_case(&cases[nc], 32, 40)) nc++;
    memset(methods, 0, sizeof(methods));
    methods[nm].name = "spikerecon default"; nm++;
    methods[nm].name = "spikerecon fast (it 10)"; methods[nm].desc.iterations = 10; nm++;
    methods[nm].name = "spikerecon 2 warps"; methods[nm].desc.warps = 2; nm++;
    methods[nm].name = "spikerecon full-res"; methods[nm].desc.finest_level = -1; methods[nm].desc.warps = 2; nm++;
    methods[nm].name = "spikerecon default, ref kept"; methods[nm].reuse_reference = 1; nm++;
#ifdef BENCH_WITH_OPENCV
    bench_cv_init();
    methods[nm].name = "OpenCV DIS ultrafast"; methods[nm].cv = 1; nm++;
    methods[nm].name = "OpenCV DIS fast"; methods[nm].cv = 2; nm++;
    methods[nm].name = "OpenCV DIS medium"; methods[nm].cv = 3; nm++;
    methods[nm].name = "OpenCV Farneback"; methods[nm].cv = 4; nm++;
#endif
    printf("optical flow, %dx%d, one thread, %d runs per pair (ms: median [min-max]), EPE px (10 px border excluded)\n",
           W, H, REPEAT);
#ifndef BENCH_WITH_OPENCV
    printf("OpenCV comparison: not built (install it with: sudo apt-get install libopencv-video-dev)\n");
#endif
    printf("%-30s", "method");
    for (j = 0; j < nc; j++) printf(" | %-27s", cases[j].name);
    printf("\n");
    for (i = 0; i < nm; i++) {
        printf("%-30s", methods[i].name);
        for (j = 0; j < nc; j++) {
            res[i][j] = run(&methods[i], &ws, &cases[j], u, v);
            if (res[i][j].ok) printf(" | %5.2f [%5.2f-%6.2f] %6.4f", res[i][j].med, res[i][j].min, res[i][j].max, res[i][j].epe);
            else printf(" | %-27s", "failed");
        }
        printf("\n");
        fflush(stdout);
    }
    for (i = 0; i < nm; i++) {
        if (!methods[i].cv) continue;
        if (i == 0 || !methods[i - 1].cv) printf("ratios, spikerecon default / OpenCV (same frames, same run):\n");
        printf("default / %-20s", methods[i].name + 7); /* drop "OpenCV " */
        for (j = 0; j < nc; j++)
            if (res[i][j].ok && res[ours][j].ok)
                printf(" | ms x%5.2f EPE x%5.2f        ", res[ours][j].med / res[i][j].med, res[ours][j].epe / res[i][j].epe);
        printf("\n");
    }
    spkr_flow_workspace_free(&ws);
    return 0;
}
