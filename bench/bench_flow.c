/* bench_flow.c - `make bench-flow`: milliseconds per pair (one thread;
   median, min and max of repeated runs) and end-point error (10 px border
   excluded) of spikerecon's flow, each with Gaussian noise sigma 4 on 0..255:
   at 400x250, the anchor cases (docs/anchors.md)
     T  translation (2.5, -1.25)
     A  translation (3, 1.5) + 1 degree rotation + 0.5% zoom
     Z  zero motion
     L  large affine: translation (5, -2.5) + 2.5 degrees + 2% zoom
   and spike-derived frames (simulator + TFP, known translation);
   at 512x512, images with flat regions under motions A and L: a drawn scene
   (flat ellipses and a bar, one textured disc: tests/flow_cases.h) and, with
   --data DIR (default ../shared/data when it is there), the natural REDS
   ground-truth frames (a 250x250 centre square scaled to 600x600, frame 1
   warped from it by the motion, both cut to their centre 512x512).
   With OpenCV (BENCH_WITH_OPENCV) DIS and Farneback run on the same frames in
   the same run, and the ratios ours/DIS medium are printed, with, per
   setting of ours, the cases where it has at most DIS medium's EPE and time. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include "../tests/flow_cases.h"
#include "bench_util.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <stb_image.h>
#define STB_IMAGE_RESIZE_IMPLEMENTATION
#define STBIR_DEFAULT_FILTER_UPSAMPLE STBIR_FILTER_CATMULLROM
#include <stb_image_resize.h>

#ifdef BENCH_WITH_OPENCV
void bench_cv_init(void);
int bench_cv_flow(int method, const float *a, const float *b, int w, int h, float *u, float *v);
#endif

#define REPEAT 15
#define MAX_CASES 16
#define MAX_METHODS 12
#define NOISE_SIGMA 4.0
#define CASES_PER_TABLE 5
#define BIG 512           /* side of the natural and flat-region cases */
#define NATURAL_CANVAS 600 /* the natural frames are cut from this (room for the motion L at the corners) */

static const fc_motion motion_t = {2.5, -1.25, 0, 0}, motion_a = {3, 1.5, 1, 0.005}, motion_z = {0, 0, 0, 0},
                       motion_l = {5, -2.5, 2.5, 0.02};

typedef struct bcase { char name[40]; int w, h; float *a, *b, *gu, *gv; } bcase;

typedef struct method {
    const char *name;
    int cv;                /* OpenCV method + 1, or 0 for ours */
    spkr_flow_desc desc;
    int reuse_reference;   /* i0 pyramid kept between calls */
} method;

typedef struct result { double med, min, max, epe; int ok; } result;

static result run(const method *m, spkr_flow_workspace *ws, const bcase *c, float *u, float *v) {
    double t[REPEAT];
    bench_stats st;
    result r;
    int k;
    memset(&r, 0, sizeof(r));
    if (spkr_flow_workspace_init(ws, c->w, c->h, &m->desc) != SPKR_OK) return r;
    if (m->reuse_reference && spkr_flow_set_reference(ws, c->a, &m->desc) != SPKR_OK) goto done;
    for (k = 0; k < REPEAT; k++) {
        double t0 = bench_now();
        int ok;
        if (m->cv) {
#ifdef BENCH_WITH_OPENCV
            ok = bench_cv_flow(m->cv - 1, c->a, c->b, c->w, c->h, u, v) == 0;
#else
            ok = 0;
#endif
        } else {
            ok = spkr_flow_ws(ws, m->reuse_reference ? NULL : c->a, c->b, &m->desc, u, v, NULL) == SPKR_OK;
        }
        t[k] = (bench_now() - t0) * 1e3;
        if (!ok) goto done;
    }
    st = bench_summarise(t, REPEAT);
    r.med = st.median;
    r.min = st.min;
    r.max = st.max;
    r.epe = fc_epe(u, v, c->gu, c->gv, c->w, c->h, 10);
    r.ok = 1;
done:
    spkr_flow_workspace_free(ws);
    return r;
}

static void free_case(bcase *c) {
    free(c->a); free(c->b); free(c->gu); free(c->gv);
    c->a = c->b = c->gu = c->gv = NULL;
}

/* A case's four planes (on failure none is left allocated). */
static int make_case(bcase *c, const char *name, int w, int h) {
    size_t n = (size_t)w * h;
    snprintf(c->name, sizeof(c->name), "%s", name);
    c->w = w;
    c->h = h;
    c->a = (float *)malloc(n * sizeof(float)); c->b = (float *)malloc(n * sizeof(float));
    c->gu = (float *)malloc(n * sizeof(float)); c->gv = (float *)malloc(n * sizeof(float));
    if (c->a && c->b && c->gu && c->gv) return 1;
    free_case(c);
    return 0;
}

/* A pair of a drawn scene (flow_cases.h) under motion m. */
static int make_drawn_case(bcase *c, const char *name, fc_scene_fn scene, const fc_motion *m, int w, int h,
                           uint64_t seed) {
    if (!make_case(c, name, w, h)) return 0;
    fc_render_scene(scene, m, w, h, 0, NOISE_SIGMA, seed, c->a);
    fc_render_scene(scene, m, w, h, 1, NOISE_SIGMA, seed, c->b);
    fc_truth(m, w, h, c->gu, c->gv);
    return 1;
}

/* Spike-derived pair: the textured scene moves (vx, vy) px per poll under the
   simulated sensor; TFP frames (window `win` polls) centred on polls t0 and
   t0 + dt, in gray levels (255 * rate / 0.6). Ground truth: dt * (vx, vy). */
static int make_spike_case(bcase *c, int win, int dt) {
    const int w = 400, h = 250;
    size_t n = (size_t)w * h, i;
    float *scene = (float *)malloc(n * sizeof(float)), *rate = (float *)malloc(n * sizeof(float));
    spkr_image img;
    spkr_sim_desc sd;
    spkr_stream s;
    spkr_tfp_desc td;
    const double vx = 0.05, vy = -0.025; /* px per poll */
    int t0 = win, ok, simulated;
    char name[40];
    snprintf(name, sizeof(name), "spike TFP%d dt=%d", win, dt);
    if (!scene || !rate || !make_case(c, name, w, h)) { free(scene); free(rate); return 0; }
    fc_render(&motion_z, w, h, 0, 0, 0, scene);
    img.width = w; img.height = h; img.pixels = scene;
    memset(&sd, 0, sizeof(sd));
    sd.images = &img;
    sd.image_count = 1;
    sd.motion.vx = vx;
    sd.motion.vy = vy;
    sd.seed = 1;
    ok = simulated = spkr_simulate(&sd, t0 + dt + win, &s) == SPKR_OK;
    memset(&td, 0, sizeof(td));
    td.window = win;
    ok = ok && spkr_tfp(&s, t0, &td, rate) == SPKR_OK;
    for (i = 0; ok && i < n; i++) c->a[i] = 255.0f * rate[i] / 0.6f;
    ok = ok && spkr_tfp(&s, t0 + dt, &td, rate) == SPKR_OK;
    for (i = 0; ok && i < n; i++) c->b[i] = 255.0f * rate[i] / 0.6f;
    for (i = 0; i < n; i++) { c->gu[i] = (float)(vx * dt); c->gv[i] = (float)(vy * dt); }
    if (simulated) spkr_stream_free(&s);
    if (!ok) free_case(c);
    free(scene);
    free(rate);
    return ok;
}

/* A natural pair: the gray PNG at `path` (at least 250x250), its centre
   250x250 square scaled to a NATURAL_CANVAS square (Catmull-Rom); frame 1 is
   the canvas warped bilinearly by the motion about the canvas centre (it is
   defined up to 44 px past the cut, more than L moves a corner); both are
   cut to their centre BIG x BIG and get noise. The truth of the cut is that
   of the motion about its centre, the same point. */
static int make_natural_case(bcase *c, const char *name, const char *path, const fc_motion *m, uint64_t seed) {
    const int cw = NATURAL_CANVAS, off = (NATURAL_CANVAS - BIG) / 2;
    size_t cn = (size_t)cw * cw;
    int w, h, comp, x, y, ok = 0;
    unsigned char *png = stbi_load(path, &w, &h, &comp, 1);
    float *src = NULL, *canvas = (float *)malloc(cn * sizeof(float)), *moved = (float *)malloc(cn * sizeof(float));
    float *du = (float *)malloc(cn * sizeof(float)), *dv = (float *)malloc(cn * sizeof(float));
    if (!png || w < 250 || h < 250 || !canvas || !moved || !du || !dv || !make_case(c, name, BIG, BIG)) goto done;
    src = (float *)malloc((size_t)250 * 250 * sizeof(float));
    if (!src) goto done;
    for (y = 0; y < 250; y++)
        for (x = 0; x < 250; x++) src[(size_t)y * 250 + x] = png[(size_t)(y + (h - 250) / 2) * w + x + (w - 250) / 2];
    if (!stbir_resize_float(src, 250, 250, 0, canvas, cw, cw, 0, 1)) goto done;
    /* frame 1 at q = frame 0 at motion^-1(q): a warp by (motion^-1(q) - q) */
    for (y = 0; y < cw; y++)
        for (x = 0; x < cw; x++) {
            double px, py;
            fc_inverse(m, cw, cw, x, y, &px, &py);
            du[(size_t)y * cw + x] = (float)(px - x);
            dv[(size_t)y * cw + x] = (float)(py - y);
        }
    if (spkr_warp_bilinear(canvas, cw, cw, du, dv, moved, NULL) != SPKR_OK) goto done;
    for (y = 0; y < BIG; y++)
        for (x = 0; x < BIG; x++) {
            size_t p = (size_t)y * BIG + x, q = (size_t)(y + off) * cw + (size_t)(x + off);
            c->a[p] = canvas[q];
            c->b[p] = moved[q];
        }
    fc_add_noise(c->a, (size_t)BIG * BIG, NOISE_SIGMA, seed, 0);
    fc_add_noise(c->b, (size_t)BIG * BIG, NOISE_SIGMA, seed, 1);
    fc_truth(m, BIG, BIG, c->gu, c->gv);
    ok = 1;
done:
    if (!ok) free_case(c); /* a no-op when make_case was not reached or failed */
    if (png) stbi_image_free(png);
    free(src); free(canvas); free(moved); free(du); free(dv);
    return ok;
}

static void print_table(const method *methods, int nm, const bcase *cases, int c0, int c1, result res[][MAX_CASES]) {
    int i, j;
    printf("\n%-30s", "method");
    for (j = c0; j < c1; j++) printf(" | %-27s", cases[j].name);
    printf("\n");
    for (i = 0; i < nm; i++) {
        printf("%-30s", methods[i].name);
        for (j = c0; j < c1; j++)
            if (res[i][j].ok) printf(" | %5.2f [%5.2f-%6.2f] %6.4f", res[i][j].med, res[i][j].min, res[i][j].max, res[i][j].epe);
            else printf(" | %-27s", "failed");
        printf("\n");
    }
}

int main(int argc, char **argv) {
    static const char *natural[3] = {"200_part1", "200_part3", "203_part2"};
    const char *data = "../shared/data";
    bcase cases[MAX_CASES];
    method methods[MAX_METHODS];
    int nc = 0, nm = 0, i, j, k, dis_medium = -1;
    float *u = (float *)malloc(sizeof(float) * BIG * BIG), *v = (float *)malloc(sizeof(float) * BIG * BIG);
    spkr_flow_workspace ws;
    static result res[MAX_METHODS][MAX_CASES];
    struct stat st;
    for (i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--data") == 0 && i + 1 < argc) data = argv[++i];
        else { fprintf(stderr, "usage: bench_flow [--data DIR]\n"); return 2; }
    }
    if (!u || !v) return 1;
    memset(cases, 0, sizeof(cases)); /* free_case on a case never made is a no-op */
    if (!make_drawn_case(&cases[nc++], "T", fc_scene, &motion_t, 400, 250, 100)) return 1;
    if (!make_drawn_case(&cases[nc++], "A", fc_scene, &motion_a, 400, 250, 101)) return 1;
    if (!make_drawn_case(&cases[nc++], "Z", fc_scene, &motion_z, 400, 250, 102)) return 1;
    if (!make_drawn_case(&cases[nc++], "L (large affine)", fc_scene, &motion_l, 400, 250, 103)) return 1;
    if (make_spike_case(&cases[nc], 8, 40)) nc++;
    if (make_spike_case(&cases[nc], 32, 40)) nc++;
    if (!make_drawn_case(&cases[nc++], "flat regions 512 A", fc_scene_flat, &motion_a, BIG, BIG, 104)) return 1;
    if (!make_drawn_case(&cases[nc++], "flat regions 512 L", fc_scene_flat, &motion_l, BIG, BIG, 105)) return 1;
    for (k = 0; k < 3; k++) {
        char path[1024], name[40];
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.png", data, natural[k]);
        if (stat(path, &st) != 0) {
            if (k == 0) printf("natural images: %s not found (--data DIR: the shared data)\n", path);
            break;
        }
        snprintf(name, sizeof(name), "%s 512 A", natural[k]);
        if (make_natural_case(&cases[nc], name, path, &motion_a, 200u + (uint64_t)k)) nc++;
        else fprintf(stderr, "bench_flow: could not make a case of %s\n", path);
        snprintf(name, sizeof(name), "%s 512 L", natural[k]);
        if (make_natural_case(&cases[nc], name, path, &motion_l, 210u + (uint64_t)k)) nc++;
        else fprintf(stderr, "bench_flow: could not make a case of %s\n", path);
    }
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
    dis_medium = nm;
    methods[nm].name = "OpenCV DIS medium"; methods[nm].cv = 3; nm++;
    methods[nm].name = "OpenCV Farneback"; methods[nm].cv = 4; nm++;
#endif
    printf("optical flow, one thread, %d runs per pair (ms: median [min-max]), EPE px (10 px border excluded),\n"
           "noise sigma %.0f; cases 1-6 at 400x250, the rest at %dx%d\n", REPEAT, NOISE_SIGMA, BIG, BIG);
#ifndef BENCH_WITH_OPENCV
    printf("OpenCV comparison: not built (install it with: sudo apt-get install libopencv-video-dev)\n");
#endif
    for (i = 0; i < nm; i++)
        for (j = 0; j < nc; j++) res[i][j] = run(&methods[i], &ws, &cases[j], u, v);
    for (j = 0; j < nc; j += CASES_PER_TABLE)
        print_table(methods, nm, cases, j, j + CASES_PER_TABLE < nc ? j + CASES_PER_TABLE : nc, res);
    if (dis_medium >= 0) {
        printf("\nagainst OpenCV DIS medium (same frames, same run): ms ratio, EPE ratio (ours / DIS medium)\n");
        for (j = 0; j < nc; j++) {
            printf("%-22s", cases[j].name);
            for (i = 0; i < nm; i++)
                if (!methods[i].cv && res[i][j].ok && res[dis_medium][j].ok)
                    printf(" | %-12.12s ms x%5.2f EPE x%5.2f", methods[i].name + 11, res[i][j].med / res[dis_medium][j].med,
                           res[i][j].epe / res[dis_medium][j].epe);
            printf("\n");
        }
        printf("cases with at most DIS medium's EPE and ms, of %d:", nc);
        for (i = 0; i < nm; i++) {
            int wins = 0;
            if (methods[i].cv) continue;
            for (j = 0; j < nc; j++)
                wins += res[i][j].ok && res[dis_medium][j].ok && res[i][j].epe <= res[dis_medium][j].epe &&
                        res[i][j].med <= res[dis_medium][j].med;
            printf("  %s %d", methods[i].name + 11, wins);
        }
        printf("\n");
    }
    for (j = 0; j < nc; j++) free_case(&cases[j]);
    free(u);
    free(v);
    return 0;
}
