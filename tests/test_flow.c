/* test_flow.c - tests of section 5, optical flow: accuracy on textured pairs
   with exact ground truth, numerical stability on hostile images, warm start
   and workspace reuse, the bilinear warp, .flo files and the colour wheel.
   Spike-derived pairs: TFP frames of the simulator with a known translation. */
#include "test.h"
#include "flow_cases.h"
#include <stdlib.h>
#include <string.h>

typedef struct flow_pair {
    int w, h;
    float *a, *b, *gu, *gv, *u, *v, *c;
} flow_pair;

static int pair_alloc(flow_pair *p, int w, int h) {
    size_t n = (size_t)w * h;
    p->w = w;
    p->h = h;
    p->a = (float *)calloc(n, sizeof(float)); p->b = (float *)calloc(n, sizeof(float));
    p->gu = (float *)calloc(n, sizeof(float)); p->gv = (float *)calloc(n, sizeof(float));
    p->u = (float *)calloc(n, sizeof(float)); p->v = (float *)calloc(n, sizeof(float));
    p->c = (float *)calloc(n, sizeof(float));
    return p->a && p->b && p->gu && p->gv && p->u && p->v && p->c;
}
static void pair_free(flow_pair *p) {
    free(p->a); free(p->b); free(p->gu); free(p->gv); free(p->u); free(p->v); free(p->c);
}
static int all_finite(const float *x, size_t n) {
    size_t i;
    for (i = 0; i < n; i++) if (!(x[i] == x[i]) || x[i] - x[i] != 0) return 0;
    return 1;
}
static int in_unit(const float *x, size_t n) {
    size_t i;
    for (i = 0; i < n; i++) if (!(x[i] >= 0 && x[i] <= 1)) return 0;
    return 1;
}

/* Accuracy with exact ground truth (160x100, default settings). Bounds are
   about 1.4 times the measured EPE (SPKR_FLOW_VERBOSE=1 prints it) and at
   most a fifth of the EPE of a zero flow for the moving cases. */
typedef struct accuracy_case { const char *name; fc_motion m; double bound[3]; } accuracy_case;
static const accuracy_case accuracy_cases[] = {
    {"subpixel translation", {1.3, -0.7, 0, 0}, {0.035, 0.055, 0.075}},
    {"rotation 2 deg", {0, 0, 2.0, 0}, {0.08, 0.12, 0.17}},
    {"zoom 2%", {0, 0, 0, 0.02}, {0.05, 0.09, 0.13}},
    {"zero motion", {0, 0, 0, 0}, {0.005, 0.04, 0.065}},
};
static void flow_accuracy(const accuracy_case *ac) {
    static const double sigmas[3] = {0, 4, 8};
    flow_pair p;
    spkr_flow_desc d;
    int s;
    memset(&d, 0, sizeof(d));
    REQUIRE_ELSE(pair_alloc(&p, 160, 100), pair_free(&p));
    fc_truth(&ac->m, p.w, p.h, p.gu, p.gv);
    for (s = 0; s < 3; s++) {
        double epe, zero_epe;
        fc_render(&ac->m, p.w, p.h, 0, sigmas[s], 7u + (uint64_t)s, p.a);
        fc_render(&ac->m, p.w, p.h, 1, sigmas[s], 7u + (uint64_t)s, p.b);
        CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, NULL));
        epe = fc_epe(p.u, p.v, p.gu, p.gv, p.w, p.h, 10);
        memset(p.c, 0, sizeof(float) * (size_t)p.w * p.h);
        zero_epe = fc_epe(p.c, p.c, p.gu, p.gv, p.w, p.h, 10);
        if (getenv("SPKR_FLOW_VERBOSE")) fprintf(stderr, "  %-22s noise %.0f EPE %.4f (zero flow %.4f)\n", ac->name, sigmas[s], epe, zero_epe);
        CHECKF(epe <= ac->bound[s], "%s, noise %.0f: EPE %.4f > %.3f", ac->name, sigmas[s], epe, ac->bound[s]);
        if (zero_epe > 0) CHECKF(epe < 0.2 * zero_epe, "%s: EPE %.4f vs zero flow %.4f", ac->name, epe, zero_epe);
    }
    pair_free(&p);
}
static void flow_accuracy_translation(void) { flow_accuracy(&accuracy_cases[0]); }

/* The finest level's last warp (final_sweeps) must pay on the translation
   of bench_flow's case T, (2.5, -1.25) px at 400x250: its EPE under 0.93
   times the EPE without it, for noise sigma 0 and 4 (measured 0.66 and
   0.85 of it; SPKR_FLOW_VERBOSE=1 prints both). */
static void flow_accuracy_final_warp(void) {
    static const double sigmas[2] = {0, 4};
    static const fc_motion m = {2.5, -1.25, 0, 0};
    flow_pair p;
    spkr_flow_desc d;
    int s;
    memset(&d, 0, sizeof(d));
    REQUIRE_ELSE(pair_alloc(&p, 400, 250), pair_free(&p));
    fc_truth(&m, p.w, p.h, p.gu, p.gv);
    for (s = 0; s < 2; s++) {
        double with, without;
        fc_render(&m, p.w, p.h, 0, sigmas[s], 31u + (uint64_t)s, p.a);
        fc_render(&m, p.w, p.h, 1, sigmas[s], 31u + (uint64_t)s, p.b);
        d.final_sweeps = 0;
        CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, NULL));
        with = fc_epe(p.u, p.v, p.gu, p.gv, p.w, p.h, 10);
        d.final_sweeps = -1;
        CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, NULL));
        without = fc_epe(p.u, p.v, p.gu, p.gv, p.w, p.h, 10);
        if (getenv("SPKR_FLOW_VERBOSE")) fprintf(stderr, "  noise %.0f: EPE %.4f, without the final warp %.4f\n", sigmas[s], with, without);
        CHECKF(with < 0.93 * without, "noise %.0f: EPE %.4f, without the final warp %.4f", sigmas[s], with, without);
    }
    pair_free(&p);
}
static void flow_accuracy_rotation(void) { flow_accuracy(&accuracy_cases[1]); }
static void flow_accuracy_zoom(void) { flow_accuracy(&accuracy_cases[2]); }
static void flow_accuracy_zero(void) { flow_accuracy(&accuracy_cases[3]); }

/* Harder motions and scenes (the cases of bench/bench_flow.c), noise sigma 4,
   default settings: a large affine motion of the textured scene, translation
   (5, -2.5) + 2.5 degrees + 2% zoom (up to 17 px at 400x250), and a 512x512
   scene of flat regions (tests/flow_cases.h) under the anchor motion A and
   under that large motion. The flat areas reaching the borders carry no
   texture, so their flow comes from the smoothness term alone: the bounds
   are about 1.3 times the measured EPE (SPKR_FLOW_VERBOSE=1 prints it:
   0.088, 1.03 and 2.93 px) and each EPE must stay under half of a zero
   flow's (7.53, 4.51 and 10.25 px). On the flat scene the flat-region prior
   (flat_epsilon) must pay: under 0.85 times the EPE without it (1.56 and
   4.36 px). */
typedef struct hard_case { const char *name; fc_scene_fn scene; fc_motion m; int w, h; double bound; int flat; } hard_case;
static const hard_case hard_cases[] = {
    {"large affine", fc_scene, {5, -2.5, 2.5, 0.02}, 400, 250, 0.115, 0},
    {"flat regions, motion A", fc_scene_flat, {3, 1.5, 1, 0.005}, 512, 512, 1.35, 1},
    {"flat regions, large affine", fc_scene_flat, {5, -2.5, 2.5, 0.02}, 512, 512, 3.85, 1},
};
static void flow_accuracy_hard(const hard_case *hc) {
    flow_pair p;
    spkr_flow_desc d;
    double epe, zero_epe;
    memset(&d, 0, sizeof(d));
    REQUIRE_ELSE(pair_alloc(&p, hc->w, hc->h), pair_free(&p));
    fc_truth(&hc->m, p.w, p.h, p.gu, p.gv);
    fc_render_scene(hc->scene, &hc->m, p.w, p.h, 0, 4.0, 21, p.a);
    fc_render_scene(hc->scene, &hc->m, p.w, p.h, 1, 4.0, 21, p.b);
    CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, NULL));
    epe = fc_epe(p.u, p.v, p.gu, p.gv, p.w, p.h, 10);
    zero_epe = fc_epe(p.c, p.c, p.gu, p.gv, p.w, p.h, 10); /* p.c is all zeros */
    if (getenv("SPKR_FLOW_VERBOSE")) fprintf(stderr, "  %-26s EPE %.4f (zero flow %.4f)\n", hc->name, epe, zero_epe);
    CHECKF(epe <= hc->bound, "%s: EPE %.4f > %.3f", hc->name, epe, hc->bound);
    CHECKF(epe < zero_epe / 2.0, "%s: EPE %.4f vs zero flow %.4f", hc->name, epe, zero_epe);
    if (hc->flat) {
        double plain_epe;
        d.flat_epsilon = -1; /* the plain TV-like prior everywhere */
        CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, NULL));
        plain_epe = fc_epe(p.u, p.v, p.gu, p.gv, p.w, p.h, 10);
        if (getenv("SPKR_FLOW_VERBOSE")) fprintf(stderr, "  %-26s EPE %.4f without the flat prior\n", hc->name, plain_epe);
        CHECKF(epe < 0.85 * plain_epe, "%s: EPE %.4f, without the flat prior %.4f", hc->name, epe, plain_epe);
    }
    pair_free(&p);
}
static void flow_accuracy_large_affine(void) { flow_accuracy_hard(&hard_cases[0]); }
static void flow_accuracy_flat_regions(void) { flow_accuracy_hard(&hard_cases[1]); }
static void flow_accuracy_flat_regions_large(void) { flow_accuracy_hard(&hard_cases[2]); }

/* Full resolution and more warps must also hold the bound. */
static void flow_accuracy_full_resolution(void) {
    flow_pair p;
    spkr_flow_desc d;
    double epe;
    memset(&d, 0, sizeof(d));
    REQUIRE_ELSE(pair_alloc(&p, 160, 100), pair_free(&p));
    d.finest_level = -1;
    d.warps = 2;
    fc_truth(&accuracy_cases[0].m, p.w, p.h, p.gu, p.gv);
    fc_render(&accuracy_cases[0].m, p.w, p.h, 0, 4, 3, p.a);
    fc_render(&accuracy_cases[0].m, p.w, p.h, 1, 4, 3, p.b);
    CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, NULL));
    epe = fc_epe(p.u, p.v, p.gu, p.gv, p.w, p.h, 10);
    CHECKF(epe < 0.06, "full resolution EPE %.4f", epe);
    pair_free(&p);
}

/* The pair of the workspace cases: (2.5, -1.25) px, noise 4. */
static int reuse_pair(flow_pair *p) {
    fc_motion m = {2.5, -1.25, 0, 0};
    if (!pair_alloc(p, 160, 100)) { pair_free(p); return 0; }
    fc_render(&m, p->w, p->h, 0, 4, 11, p->a);
    fc_render(&m, p->w, p->h, 1, 4, 11, p->b);
    fc_truth(&m, p->w, p->h, p->gu, p->gv);
    return 1;
}

/* A workspace gives the bits of the one-shot call, the same bits twice (no
   hidden state), and a confidence in [0, 1] that is 0 where the match
   leaves the frame. */
static void flow_workspace_deterministic(void) {
    flow_pair p;
    spkr_flow_desc d;
    spkr_flow_workspace ws;
    size_t n, i;
    float *u2, *v2;
    double cin = 0, cout = 0;
    long nin = 0, nout = 0;
    int x, y, same = 1;
    memset(&d, 0, sizeof(d));
    REQUIRE(reuse_pair(&p));
    n = (size_t)p.w * p.h;
    u2 = (float *)malloc(n * sizeof(float));
    v2 = (float *)malloc(n * sizeof(float));
    REQUIRE_ELSE(u2 && v2, free(u2); free(v2); pair_free(&p));
    REQUIRE_OK_ELSE(spkr_flow_workspace_init(&ws, p.w, p.h, NULL), free(u2); free(v2); pair_free(&p));
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, p.u, p.v, p.c));
    CHECK(in_unit(p.c, n));
    /* the pixels whose match leaves the frame (right 3 columns, top 2 rows) get 0 */
    for (y = 0; y < p.h; y++)
        for (x = 0; x < p.w; x++) {
            size_t q = (size_t)y * p.w + x;
            if (x >= p.w - 2 || y < 1) { cout += p.c[q]; nout++; }
            else if (x > 10 && x < p.w - 10 && y > 10 && y < p.h - 10) { cin += p.c[q]; nin++; }
        }
    CHECKF(cout / nout < 0.05, "out-of-frame confidence %.3f", cout / nout);
    CHECKF(cin / nin > 0.7, "interior confidence %.3f", cin / nin);
    /* same call again: bit-identical (no hidden state) */
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, u2, v2, NULL));
    for (i = 0; i < n; i++) same &= u2[i] == p.u[i] && v2[i] == p.v[i];
    CHECK(same);
    /* the one-shot function: the same bits */
    CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, u2, v2, NULL));
    for (i = 0, same = 1; i < n; i++) same &= u2[i] == p.u[i] && v2[i] == p.v[i];
    CHECK(same);
    spkr_flow_workspace_free(&ws);
    spkr_flow_workspace_free(&ws); /* twice is harmless */
    free(u2);
    free(v2);
    pair_free(&p);
}

/* A kept reference gives the same bits as passing i0 again; a reference
   built with other settings is refused. */
static void flow_workspace_reference(void) {
    flow_pair p;
    spkr_flow_desc d;
    spkr_flow_workspace ws;
    size_t n, i;
    float *u2, *v2;
    int same = 1;
    memset(&d, 0, sizeof(d));
    REQUIRE(reuse_pair(&p));
    n = (size_t)p.w * p.h;
    u2 = (float *)malloc(n * sizeof(float));
    v2 = (float *)malloc(n * sizeof(float));
    REQUIRE_ELSE(u2 && v2, free(u2); free(v2); pair_free(&p));
    REQUIRE_OK_ELSE(spkr_flow_workspace_init(&ws, p.w, p.h, &d), free(u2); free(v2); pair_free(&p));
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, p.u, p.v, NULL));
    CHECK_OK(spkr_flow_set_reference(&ws, p.a, &d));
    CHECK_OK(spkr_flow_ws(&ws, NULL, p.b, &d, u2, v2, NULL));
    for (i = 0; i < n; i++) same &= u2[i] == p.u[i] && v2[i] == p.v[i];
    CHECK(same);
    d.presmooth = 1.5f;
    CHECK(spkr_flow_ws(&ws, NULL, p.b, &d, u2, v2, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    spkr_flow_workspace_free(&ws);
    free(u2);
    free(v2);
    pair_free(&p);
}

/* A warm start from the truth stays at least as good as a cold start; a
   single full-resolution level warm started from the truth stays there. */
static void flow_workspace_warm_start(void) {
    flow_pair p;
    spkr_flow_desc d, init;
    spkr_flow_workspace ws;
    size_t n;
    float *u2, *v2;
    double epe_cold, epe_warm;
    memset(&d, 0, sizeof(d));
    memset(&init, 0, sizeof(init));
    init.finest_level = -1; /* the single-level solve below is at full resolution */
    REQUIRE(reuse_pair(&p));
    n = (size_t)p.w * p.h;
    u2 = (float *)malloc(n * sizeof(float));
    v2 = (float *)malloc(n * sizeof(float));
    REQUIRE_ELSE(u2 && v2, free(u2); free(v2); pair_free(&p));
    REQUIRE_OK_ELSE(spkr_flow_workspace_init(&ws, p.w, p.h, &init), free(u2); free(v2); pair_free(&p));
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, p.u, p.v, NULL));
    epe_cold = fc_epe(p.u, p.v, p.gu, p.gv, p.w, p.h, 10);
    d.use_initial = 1;
    memcpy(u2, p.gu, n * sizeof(float));
    memcpy(v2, p.gv, n * sizeof(float));
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, u2, v2, NULL));
    epe_warm = fc_epe(u2, v2, p.gu, p.gv, p.w, p.h, 10);
    /* (the solve is not run to convergence, so warm and cold differ by a few 0.01 px) */
    CHECKF(epe_warm <= epe_cold + 0.02 && epe_warm < 0.06, "warm %.4f cold %.4f", epe_warm, epe_cold);
    d.levels = 1;
    d.finest_level = -1;
    memcpy(u2, p.gu, n * sizeof(float));
    memcpy(v2, p.gv, n * sizeof(float));
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, u2, v2, NULL));
    epe_warm = fc_epe(u2, v2, p.gu, p.gv, p.w, p.h, 10);
    CHECKF(epe_warm < 0.08, "single-level warm start %.4f", epe_warm);
    spkr_flow_workspace_free(&ws);
    free(u2);
    free(v2);
    pair_free(&p);
}

/* Forward-backward confidence: still in [0,1], interior trusted. */
static void flow_workspace_fb_confidence(void) {
    flow_pair p;
    spkr_flow_desc d;
    spkr_flow_workspace ws;
    memset(&d, 0, sizeof(d));
    d.confidence_fb = 1;
    REQUIRE(reuse_pair(&p));
    REQUIRE_OK_ELSE(spkr_flow_workspace_init(&ws, p.w, p.h, &d), pair_free(&p));
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, p.u, p.v, p.c));
    CHECK(in_unit(p.c, (size_t)p.w * p.h));
    CHECKF(p.c[50 * p.w + 80] > 0.5f, "fb confidence %.3f", p.c[50 * p.w + 80]);
    spkr_flow_workspace_free(&ws);
    pair_free(&p);
}

/* The workspace is sized at init for what its desc asks: a later call that
   needs a finer level or the forward-backward check is refused, outputs
   untouched; coarser levels and no check are fine. */
static void flow_workspace_limits(void) {
    flow_pair p;
    spkr_flow_desc d;
    spkr_flow_workspace ws;
    memset(&d, 0, sizeof(d));
    REQUIRE(reuse_pair(&p));
    REQUIRE_OK_ELSE(spkr_flow_workspace_init(&ws, p.w, p.h, NULL), pair_free(&p));
    p.u[0] = 7.0f;
    d.finest_level = -1; /* 160x100 defaults to half resolution */
    CHECK(spkr_flow_ws(&ws, p.a, p.b, &d, p.u, p.v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_flow_set_reference(&ws, p.a, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    d.finest_level = 0;
    d.confidence_fb = 1;
    CHECK(spkr_flow_ws(&ws, p.a, p.b, &d, p.u, p.v, p.c) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(p.u[0] == 7.0f);
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, p.u, p.v, NULL)); /* no confidence asked: no backward solve */
    d.confidence_fb = 0;
    d.finest_level = 2; /* coarser than the init's */
    CHECK_OK(spkr_flow_ws(&ws, p.a, p.b, &d, p.u, p.v, p.c));
    CHECK(in_unit(p.c, (size_t)p.w * p.h));
    spkr_flow_workspace_free(&ws);
    /* bad init arguments */
    d.finest_level = -2;
    CHECK(spkr_flow_workspace_init(&ws, p.w, p.h, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_flow_workspace_init(&ws, 0, p.h, NULL) == SPKR_ERROR_BAD_DIMENSIONS);
    CHECK(spkr_flow_workspace_init(NULL, p.w, p.h, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    pair_free(&p);
}

/* Finite output for every finite input. */
static void flow_stability_hostile(void) {
    static const int sizes[][2] = {{1, 1}, {2, 7}, {7, 2}, {1, 30}, {33, 1}, {3, 3}, {64, 48}};
    flow_pair p;
    spkr_flow_desc d;
    size_t k, i, n;
    int kind;
    uint64_t seed = 99;
    for (k = 0; k < sizeof(sizes) / sizeof(sizes[0]); k++) {
        REQUIRE_ELSE(pair_alloc(&p, sizes[k][0], sizes[k][1]), pair_free(&p));
        n = (size_t)p.w * p.h;
        for (kind = 0; kind < 7; kind++) {
            int ok;
            memset(&d, 0, sizeof(d));
            d.confidence_fb = kind & 1;
            for (i = 0; i < n; i++) {
                double r = fc_uniform(&seed);
                switch (kind) {
                case 0: p.a[i] = p.b[i] = 0; break;                                  /* all zero */
                case 1: p.a[i] = p.b[i] = 128; break;                                /* flat */
                case 2: p.a[i] = 255; p.b[i] = r < 0.5 ? 255.0f : 0.0f; break;       /* saturated */
                case 3: p.a[i] = (float)(255 * r); p.b[i] = (float)(255 * fc_uniform(&seed)); break; /* noise */
                case 4: p.a[i] = (float)(1e30 * r); p.b[i] = -1e30f; break;          /* absurd levels */
                case 5: p.a[i] = (float)(i % 5) * 60; p.b[i] = (float)((i + 3) % 5) * 60; break;
                default: p.a[i] = 1e-30f * (float)r; p.b[i] = 0; break;               /* tiny */
                }
            }
            if (kind == 6) { d.use_initial = 1; for (i = 0; i < n; i++) { p.u[i] = 1e30f; p.v[i] = -1e30f; } }
            ok = spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, p.c) == SPKR_OK;
            CHECKF(ok && all_finite(p.u, n) && all_finite(p.v, n) && in_unit(p.c, n), "%dx%d kind %d", p.w, p.h, kind);
        }
        pair_free(&p);
    }
}

/* Motion far beyond the pyramid's reach: finite, no failure. */
static void flow_stability_beyond_pyramid(void) {
    flow_pair p;
    spkr_flow_desc d;
    fc_motion m = {40, -25, 0, 0};
    size_t n;
    REQUIRE_ELSE(pair_alloc(&p, 96, 64), pair_free(&p));
    memset(&d, 0, sizeof(d));
    n = (size_t)p.w * p.h;
    fc_render(&m, p.w, p.h, 0, 4, 5, p.a);
    fc_render(&m, p.w, p.h, 1, 4, 5, p.b);
    d.levels = 2;
    CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, p.c));
    CHECK(all_finite(p.u, n) && all_finite(p.v, n) && in_unit(p.c, n));
    pair_free(&p);
}

/* Invalid arguments, outputs untouched. */
static void flow_invalid_arguments(void) {
    float a[4] = {0, 1, 2, 3}, u[4] = {7, 7, 7, 7}, v[4];
    spkr_flow_desc d;
    memset(&d, 0, sizeof(d));
    CHECK(spkr_flow(NULL, a, 2, 2, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_flow(a, a, 0, 2, &d, u, v, NULL) == SPKR_ERROR_BAD_DIMENSIONS);
    CHECK(spkr_flow(a, a, 2, 2, NULL, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    d.warps = -1;
    CHECK(spkr_flow(a, a, 2, 2, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    d.warps = 0;
    d.smoothness = -1;
    CHECK(spkr_flow(a, a, 2, 2, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(u[0] == 7 && u[3] == 7);
    d.smoothness = 0;
    d.flat_epsilon = NAN;
    CHECK(spkr_flow(a, a, 2, 2, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    d.flat_epsilon = 2e6f;
    CHECK(spkr_flow(a, a, 2, 2, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(u[0] == 7 && u[3] == 7);
    d.flat_epsilon = 0;
    d.final_sweeps = 100001;
    CHECK(spkr_flow(a, a, 2, 2, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(u[0] == 7 && u[3] == 7);
    d.final_sweeps = 0;
    {   /* non-finite images, and a non-finite warm start, are refused (they would spread everywhere) */
        float bad[4] = {0, 1, 2, 3}, specials[3];
        spkr_flow_workspace ws;
        int i;
        specials[0] = (float)NAN; specials[1] = (float)INFINITY; specials[2] = -(float)INFINITY;
        REQUIRE_OK(spkr_flow_workspace_init(&ws, 2, 2, &d));
        for (i = 0; i < 3; i++) {
            bad[2] = specials[i];
            CHECK(spkr_flow(bad, a, 2, 2, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
            CHECK(spkr_flow(a, bad, 2, 2, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
            CHECK(spkr_flow_set_reference(&ws, bad, &d) == SPKR_ERROR_INVALID_ARGUMENT);
            d.use_initial = 1;
            u[0] = u[1] = u[2] = u[3] = 0.0f;
            v[0] = v[1] = v[3] = 0.0f;
            v[2] = specials[i];
            CHECK(spkr_flow_ws(&ws, a, a, &d, u, v, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
            d.use_initial = 0;
        }
        CHECK(u[0] == 0 && u[3] == 0);
        CHECK_OK(spkr_flow_ws(&ws, a, a, &d, u, v, NULL)); /* the workspace is still usable */
        spkr_flow_workspace_free(&ws);
    }
}

static void test_flow_warp(void) {
    float src[12], u[12], v[12], dst[12];
    uint8_t valid[12];
    int i, ok = 1;
    for (i = 0; i < 12; i++) { src[i] = (float)(i * i); u[i] = 1; v[i] = 0; } /* 4x3, asymmetric */
    CHECK_OK(spkr_warp_bilinear(src, 4, 3, u, v, dst, valid));
    for (i = 0; i < 12; i++) {
        if (i % 4 < 3) ok &= dst[i] == src[i + 1] && valid[i] == 1;
        else ok &= dst[i] == src[i] && valid[i] == 0; /* clamped, marked */
    }
    CHECK(ok);
    for (i = 0; i < 12; i++) { u[i] = 0.25f; v[i] = 0.5f; }
    u[5] = 0.0f / 0.0f; /* NaN counts as outside */
    CHECK_OK(spkr_warp_bilinear(src, 4, 3, u, v, dst, valid));
    CHECK(fabsf(dst[0] - (0.75f * 0.5f * (0 + 16) + 0.25f * 0.5f * (1 + 25))) < 1e-4f);
    CHECK(valid[5] == 0 && all_finite(dst, 12));
    CHECK(spkr_warp_bilinear(NULL, 4, 3, u, v, dst, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
}

static void test_flow_flo(void) {
    float u[6] = {0.5f, -1, 2, 3.25f, -4, 5}, v[6] = {1, 2, 3, 4, 5, -6.5f}, u2[6], v2[6];
    uint8_t buf[64], bad[64];
    size_t size;
    int w, h, i, ok = 1;
    CHECK_OK(spkr_flo_size(3, 2, &size));
    CHECK(size == 12 + 48);
    CHECK_OK(spkr_flo_encode(u, v, 3, 2, buf, sizeof(buf)));
    CHECK(buf[0] == 'P' && buf[1] == 'I' && buf[2] == 'E' && buf[3] == 'H'); /* 202021.25 little-endian */
    CHECK(buf[4] == 3 && buf[8] == 2);
    CHECK_OK(spkr_flo_info(buf, size, &w, &h));
    CHECK(w == 3 && h == 2);
    CHECK_OK(spkr_flo_decode(buf, size, u2, v2, 6));
    for (i = 0; i < 6; i++) ok &= u2[i] == u[i] && v2[i] == v[i];
    CHECK(ok);
    CHECK(spkr_flo_decode(buf, size, u2, v2, 5) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_flo_encode(u, v, 3, 2, buf, size - 1) == SPKR_ERROR_INVALID_ARGUMENT);
    for (i = 0; i < (int)size; i++) CHECK(spkr_flo_info(buf, (size_t)i, &w, &h) != SPKR_OK); /* truncation */
    memcpy(bad, buf, size);
    bad[0] = 'X';
    CHECK(spkr_flo_info(bad, size, &w, &h) == SPKR_ERROR_UNSUPPORTED);
    memcpy(bad, buf, size);
    bad[4] = bad[5] = bad[6] = bad[7] = 0xff; /* width -1 */
    CHECK(spkr_flo_info(bad, size, &w, &h) != SPKR_OK);
    bad[4] = 0; bad[5] = 0; bad[6] = 0; bad[7] = 0x40; /* width 2^30 */
    CHECK(spkr_flo_info(bad, size, &w, &h) == SPKR_ERROR_TOO_BIG);
    bad[7] = 0; /* width 0 */
    CHECK(spkr_flo_info(bad, size, &w, &h) == SPKR_ERROR_BAD_DIMENSIONS);
    memcpy(bad, buf, size);
    bad[4] = 0xff; bad[5] = 0x3f; bad[8] = 0xff; bad[9] = 0x3f; /* 16383 x 16383: too many pixels */
    CHECK(spkr_flo_info(bad, size, &w, &h) == SPKR_ERROR_TOO_BIG);
#ifndef SPKR_NO_STDIO
    {
        const char *path = "build/test_flow.flo";
        float *fu = NULL, *fv = NULL;
        FILE *f;
        remove(path); /* the writer never replaces a file */
        CHECK_OK(spkr_flo_save_file(path, u, v, 3, 2));
        CHECK_OK(spkr_flo_load_file(path, NULL, &fu, &fv, &w, &h));
        CHECK(w == 3 && h == 2 && fu && fv && fu[3] == 3.25f && fv[5] == -6.5f);
        free(fu);
        free(fv);
        f = fopen(path, "wb"); /* truncated file */
        if (f) { fwrite(buf, 1, size - 3, f); fclose(f); }
        fu = fv = NULL;
        CHECK(spkr_flo_load_file(path, NULL, &fu, &fv, &w, &h) == SPKR_ERROR_TRUNCATED && !fu && !fv);
        f = fopen(path, "wb"); /* huge claimed size, tiny file */
        if (f) { memcpy(bad, buf, 12); bad[4] = 0; bad[5] = 0x20; bad[8] = 0; bad[9] = 0x20; fwrite(bad, 1, 20, f); fclose(f); }
        CHECK(spkr_flo_load_file(path, NULL, &fu, &fv, &w, &h) != SPKR_OK);
        remove(path);
        CHECK(spkr_flo_load_file("build/no/such.flo", NULL, &fu, &fv, &w, &h) == SPKR_ERROR_IO);
    }
#endif
}

static void test_flow_colours(void) {
    float u[5] = {0, 1, 0, -1, 0.0f / 0.0f}, v[5] = {0, 0, -1, 0, 0};
    uint8_t rgb[15];
    CHECK_OK(spkr_flow_to_rgb(u, v, 5, 1, 1.0f, rgb));
    CHECK(rgb[0] == 255 && rgb[1] == 255 && rgb[2] == 255);         /* zero: white */
    CHECK(rgb[3] == 255 && rgb[4] < 40 && rgb[5] < 40);             /* right: red */
    CHECK(rgb[6] < 120 && rgb[7] < 40 && rgb[8] == 255);            /* up: blue (towards magenta) */
    CHECK(rgb[9] < 40 && rgb[10] > 150 && rgb[11] == 255);          /* left: cyan-blue */
    CHECK(rgb[12] == 0 && rgb[13] == 0 && rgb[14] == 0);            /* unknown: black */
    CHECK_OK(spkr_flow_to_rgb(u, v, 4, 1, 0, rgb));                 /* automatic range */
    CHECK(rgb[3] == 255 && rgb[4] < 40);
}

/* Spike-derived pairs: the scene moves (0.05, -0.025) px per poll under the
   simulated sensor; TFP frames 40 polls apart, windows of 8 and 32 polls. */
static void test_flow_spikes(void) {
    static const int windows[2] = {8, 32};
    static const double bounds[2] = {0.16, 0.07};
    fc_motion still = {0, 0, 0, 0};
    flow_pair p;
    spkr_flow_desc d;
    spkr_sim_desc sd;
    spkr_stream s;
    spkr_image img;
    size_t i, n;
    int k;
    REQUIRE_ELSE(pair_alloc(&p, 160, 100), pair_free(&p));
    n = (size_t)p.w * p.h;
    fc_render(&still, p.w, p.h, 0, 0, 0, p.gu); /* the scene */
    img.width = p.w; img.height = p.h; img.pixels = p.gu;
    memset(&sd, 0, sizeof(sd));
    sd.images = &img;
    sd.image_count = 1;
    sd.motion.vx = 0.05;
    sd.motion.vy = -0.025;
    sd.seed = 3;
    memset(&d, 0, sizeof(d));
    REQUIRE_OK_ELSE(spkr_simulate(&sd, 32 + 40 + 32, &s), pair_free(&p));
    for (k = 0; k < 2; k++) {
        double epe;
        spkr_tfp_desc td;
        td.window = windows[k];
        CHECK_OK(spkr_tfp(&s, 32, &td, p.c));
        for (i = 0; i < n; i++) p.a[i] = 255.0f * p.c[i] / 0.6f;
        CHECK_OK(spkr_tfp(&s, 32 + 40, &td, p.c));
        for (i = 0; i < n; i++) p.b[i] = 255.0f * p.c[i] / 0.6f;
        CHECK_OK(spkr_flow(p.a, p.b, p.w, p.h, &d, p.u, p.v, NULL));
        for (i = 0; i < n; i++) { p.gu[i] = 2.0f; p.gv[i] = -1.0f; }
        epe = fc_epe(p.u, p.v, p.gu, p.gv, p.w, p.h, 10);
        if (getenv("SPKR_FLOW_VERBOSE")) fprintf(stderr, "  spike TFP%d EPE %.4f\n", windows[k], epe);
        CHECKF(epe < bounds[k], "spike TFP%d: EPE %.4f >= %.2f", windows[k], epe, bounds[k]);
        fc_render(&still, p.w, p.h, 0, 0, 0, p.gu);
    }
    spkr_stream_free(&s);
    pair_free(&p);
}

const test_case test_flow_cases[] = {
    {"flow/accuracy/translation", flow_accuracy_translation, 0},
    {"flow/accuracy/rotation", flow_accuracy_rotation, 0},
    {"flow/accuracy/zoom", flow_accuracy_zoom, 0},
    {"flow/accuracy/zero", flow_accuracy_zero, 0},
    {"flow/accuracy/full_resolution", flow_accuracy_full_resolution, 0},
    {"flow/accuracy/final_warp", flow_accuracy_final_warp, 0},
    {"flow/accuracy/large_affine", flow_accuracy_large_affine, 0},
    {"flow/accuracy/flat_regions", flow_accuracy_flat_regions, 0},
    {"flow/accuracy/flat_regions_large", flow_accuracy_flat_regions_large, 0},
    {"flow/workspace/deterministic", flow_workspace_deterministic, 0},
    {"flow/workspace/reference", flow_workspace_reference, 0},
    {"flow/workspace/warm_start", flow_workspace_warm_start, 0},
    {"flow/workspace/fb_confidence", flow_workspace_fb_confidence, 0},
    {"flow/workspace/limits", flow_workspace_limits, 0},
    {"flow/stability/hostile_images", flow_stability_hostile, 0},
    {"flow/stability/beyond_pyramid", flow_stability_beyond_pyramid, 0},
    {"flow/invalid_arguments", flow_invalid_arguments, 0},
    {"flow/warp", test_flow_warp, 0},
    {"flow/flo", test_flow_flo, 0},
    {"flow/colours", test_flow_colours, 0},
    {"flow/spikes", test_flow_spikes, 0},
    {NULL, NULL, 0}};
