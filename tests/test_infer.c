/* test_infer.c - section 4: TFI, multi-cycle TFI, TFP and gray conversion on
   streams with known answers; and (with --data) the shared REDS files. */
#include "test.h"
#include <stdlib.h>
#include <string.h>
#include <stb_image.h>

/* A 8x1 stream of `frames` polls; pixel k fires at the polls listed for it. */
static void stream_with_spikes(spkr_stream *s, int frames, const int *polls0, int n0, int period1, int phase1) {
    int t, i;
    CHECK_OK(spkr_stream_init(s, 8, 1, NULL));
    for (t = 0; t < frames; t++) CHECK_OK(spkr_stream_append(s, NULL));
    for (i = 0; i < n0; i++) s->bits[(size_t)polls0[i] * s->frame_bytes] |= 1u;      /* pixel 0: the list */
    for (t = phase1; t < frames; t += period1) s->bits[(size_t)t * s->frame_bytes] |= 2u; /* pixel 1: periodic */
    for (t = 0; t < frames; t++) s->bits[(size_t)t * s->frame_bytes] |= 4u;             /* pixel 2: every poll */
}

static void known_answers(void) {
    static const int irregular[] = {5, 8, 20, 21, 40};
    spkr_stream s;
    float r[8];
    stream_with_spikes(&s, 60, irregular, 5, 4, 2);
    /* TFI, eq. 8: P = last spike before t, N = first at or after t */
    CHECK_OK(spkr_tfi(&s, 10, 1, 40, r));
    CHECK(fabsf(r[0] - 1.0f / 12.0f) < 1e-6f); /* P 8, N 20 */
    CHECK(fabsf(r[1] - 0.25f) < 1e-6f);
    CHECK(fabsf(r[2] - 1.0f) < 1e-6f);
    CHECK(r[3] == 0.0f); /* never fires */
    CHECK_OK(spkr_tfi(&s, 20, 1, 40, r));
    CHECK(fabsf(r[0] - 1.0f / 12.0f) < 1e-6f); /* N = 20 itself (k >= t), P = 8 */
    CHECK_OK(spkr_tfi(&s, 21, 1, 40, r));
    CHECK(fabsf(r[0] - 1.0f) < 1e-6f); /* P 20, N 21 */
    /* eq. 9, m = 2: spikes 8, 20 before... P(2) = 5 is the 2nd before t = 10? before 10: 8, 5 -> P = 5; at/after: 20, 21 -> N = 21 */
    CHECK_OK(spkr_tfi(&s, 10, 2, 40, r));
    CHECK(fabsf(r[0] - 3.0f / 16.0f) < 1e-6f);
    CHECK(fabsf(r[1] - 0.25f) < 1e-6f);
    /* a search window too short to find both sides falls back to the spikes found */
    CHECK_OK(spkr_tfi(&s, 30, 1, 8, r)); /* searched 22..37: no spike */
    CHECK(r[0] == 0.0f);
    CHECK_OK(spkr_tfi(&s, 30, 1, 10, r)); /* searched 20..39: 21 is the one spike before t, none after */
    CHECK(fabsf(r[0] - 1.0f / 20.0f) < 1e-6f);
    CHECK_OK(spkr_tfi(&s, 30, 2, 10, r)); /* m = 2 takes 21 and 20 before t, none after */
    CHECK(fabsf(r[0] - 1.0f) < 1e-6f);  /* (2-1) / (21-20) */
    CHECK_OK(spkr_tfi(&s, 35, 1, 10, r)); /* searched 25..44: only 40 */
    CHECK(fabsf(r[0] - 1.0f / 20.0f) < 1e-6f); /* one spike: 1 / (2*search) */
    /* TFP: window count over polls [t - L/2, t - L/2 + L) */
    CHECK_OK(spkr_tfp(&s, 20, 41, r));         /* polls 0..40: 5 spikes of pixel 0 */
    CHECK(fabsf(r[0] - 5.0f / 41.0f) < 1e-6f);
    CHECK(fabsf(r[2] - 1.0f) < 1e-6f);
    CHECK_OK(spkr_tfp(&s, 20, 8, r));          /* polls 16..23: 20, 21 */
    CHECK(fabsf(r[0] - 0.25f) < 1e-6f);
    CHECK(fabsf(r[1] - 0.25f) < 1e-6f);        /* 18, 22 */
    CHECK_OK(spkr_tfp(&s, 2, 41, r));          /* clipped to polls 0..22 */
    CHECK(fabsf(r[0] - 4.0f / 23.0f) < 1e-6f);
    CHECK_OK(spkr_tfp(&s, 0, 1, r));
    CHECK(r[0] == 0.0f && r[2] == 1.0f);
    /* bad calls */
    CHECK(spkr_tfp(&s, 60, 41, r) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_tfp(&s, -1, 41, r) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_tfi(&s, 60, 1, 40, r) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_tfi(&s, 10, -1, 40, r) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_tfp(&s, 10, 41, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    spkr_stream_free(&s);
}

static void gray_conversion(void) {
    float r[6] = {0.0f, 0.15f, 0.6f, 0.9f, -0.1f, 0.0f};
    uint8_t g[6];
    r[5] = (float)NAN;
    spkr_rate_to_gray(r, 6, 0.6f, g);
    CHECK(g[0] == 0 && g[1] == 64 && g[2] == 255 && g[3] == 255 && g[4] == 0 && g[5] == 0);
    spkr_rate_to_gray(r, 2, 0.0f, g); /* an unusable white rate falls back to 1 */
    CHECK(g[1] == 38);
}

/* On a simulated static scene, longer windows are better, and the automatic
   exposure finds the white level. */
static void simulated(void) {
    enum { W = 64, H = 48, N = W * H };
    float img[N], rate[N], rec[N];
    uint8_t g[N];
    spkr_image im = {W, H, img};
    spkr_sim_desc d;
    spkr_stream s;
    double p13, p41, p_tfi;
    size_t k;
    float white;
    spkr_sim_test_scene(W, H, img);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.rate = 0.3f; d.seed = 9;
    CHECK_OK(spkr_simulate(&d, 200, &s));
    CHECK_OK(spkr_tfp(&s, 100, 13, rate));
    spkr_rate_to_gray(rate, N, 0.3f, g);
    for (k = 0; k < N; k++) rec[k] = g[k];
    p13 = spkr_psnr(rec, img, N);
    CHECK_OK(spkr_tfp(&s, 100, 161, rate));
    spkr_rate_to_gray(rate, N, 0.3f, g);
    for (k = 0; k < N; k++) rec[k] = g[k];
    p41 = spkr_psnr(rec, img, N);
    CHECK_OK(spkr_tfi(&s, 100, 1, 40, rate));
    spkr_rate_to_gray(rate, N, 0.3f, g);
    for (k = 0; k < N; k++) rec[k] = g[k];
    p_tfi = spkr_psnr(rec, img, N);
    CHECKF(p41 > p13 + 4.0 && p41 > 30.0, "static scene: TFP-161 %.2f dB, TFP-13 %.2f dB", p41, p13);
    CHECKF(p_tfi > 14.0 && p_tfi < p41, "static scene: TFI %.2f dB", p_tfi);
    /* the brightest scene pixels are 240: white = 0.3 * 255/240-ish percentile */
    white = spkr_auto_white_rate(&s);
    CHECKF(white > 0.26f && white < 0.31f, "auto white %.4f for a 0.3 white rate", white);
    spkr_stream_free(&s);
}

/* The per-poll definition of TFI written out plainly (the library computes
   it in sweeps): the reference the range function must match bit for bit. */
static float tfi_reference(const spkr_stream *s, int k, int t, int m, int search) {
    int lo = t - search < 0 ? 0 : t - search, hi = t + search - 1 >= s->frames ? s->frames - 1 : t + search - 1;
    int before = 0, after = 0, first = -1, last = -1, q;
    for (q = t - 1; q >= lo && before < m; q--)
        if (spkr_spike(s, k % s->width, k / s->width, q)) { before++; first = q; }
    for (q = t; q <= hi && after < m; q++)
        if (spkr_spike(s, k % s->width, k / s->width, q)) { after++; last = q; }
    if (before + after >= 2) {
        if (first < 0) for (q = t; q <= hi; q++) if (spkr_spike(s, k % s->width, k / s->width, q)) { first = q; break; }
        if (last < 0) for (q = t - 1; q >= lo; q--) if (spkr_spike(s, k % s->width, k / s->width, q)) { last = q; break; }
        return (float)(before + after - 1) / (float)(last - first);
    }
    return before + after == 1 ? 1.0f / (float)(2 * search) : 0.0f;
}

/* spkr_tfi_range against per-poll spkr_tfi and the plain definition, exactly,
   for m = 1..5, several search radii and ranges touching both stream ends. */
static void tfi_range_matches(void) {
    static const int searches[5] = {1, 3, 8, 40, 0};
    spkr_stream s[3];
    int si, mi, ri, t, fails = 0, checked = 0;
    uint64_t h = 12345u;
    /* a random 13x7 stream (91 pixels: the last byte is partial) of mixed
       densities per pixel; a simulated 40x30 scene; a dark 64x40 stream */
    CHECK_OK(spkr_stream_init(&s[0], 13, 7, NULL));
    for (t = 0; t < 120; t++) {
        int k;
        CHECK_OK(spkr_stream_append(&s[0], NULL));
        for (k = 0; k < 91; k++) {
            unsigned dens = (unsigned)(k * 37 % 101); /* percent of polls that fire */
            h = h * 6364136223846793005ull + 1442695040888963407ull;
            if ((unsigned)(h >> 33) % 100u < dens) s[0].bits[(size_t)t * s[0].frame_bytes + (size_t)(k >> 3)] |= (uint8_t)(1u << (k & 7));
        }
    }
    {
        enum { W = 40, H = 30 };
        static float img[W * H];
        spkr_image im;
        spkr_sim_desc d;
        spkr_sim_test_scene(W, H, img);
        im.width = W; im.height = H; im.pixels = img;
        memset(&d, 0, sizeof(d));
        d.images = &im; d.image_count = 1; d.rate = 0.4f; d.seed = 3; d.motion.vx = 0.3; d.photons = 20.0f;
        CHECK_OK(spkr_simulate(&d, 150, &s[1]));
        d.width = 64; d.height = 40; d.rate = 0.03f; d.seed = 4;
        CHECK_OK(spkr_simulate(&d, 200, &s[2]));
    }
    for (si = 0; si < 3; si++) {
        size_t n = (size_t)s[si].width * (size_t)s[si].height, k;
        int frames = s[si].frames;
        /* ranges: the whole stream, one poll at each end, a middle stretch, both ends */
        int ranges[5][2] = {{0, 0}, {0, 1}, {0, 0}, {0, 0}, {0, 0}};
        float *all, *one;
        ranges[0][1] = frames;
        ranges[2][0] = frames - 1; ranges[2][1] = 1;
        ranges[3][0] = frames / 3; ranges[3][1] = frames / 4;
        ranges[4][0] = 2; ranges[4][1] = frames - 5;
        all = (float *)malloc(n * (size_t)frames * sizeof(float));
        one = (float *)malloc(n * sizeof(float));
        for (mi = 1; mi <= 5; mi++)
            for (ri = 0; ri < 5; ri++) {
                int search = searches[(mi + ri + si) % 5], t0 = ranges[ri][0], cnt = ranges[ri][1];
                CHECK_OK(spkr_tfi_range(&s[si], t0, cnt, mi, search, all));
                for (t = t0; t < t0 + cnt; t++) {
                    const float *fr = all + (size_t)(t - t0) * n;
                    CHECK_OK(spkr_tfi(&s[si], t, mi, search, one));
                    for (k = 0; k < n; k++) {
                        float ref = tfi_reference(&s[si], (int)k, t, mi, search ? search : 40);
                        checked++;
                        if (memcmp(&fr[k], &one[k], sizeof(float)) != 0 || memcmp(&fr[k], &ref, sizeof(float)) != 0) {
                            if (fails++ < 5)
                                fprintf(stderr, "tfi_range stream %d m %d search %d poll %d pixel %d: %g, tfi %g, definition %g\n",
                                        si, mi, search, t, (int)k, fr[k], one[k], ref);
                        }
                    }
                }
            }
        /* bad calls: outside the stream, empty range */
        CHECK(spkr_tfi_range(&s[si], frames - 2, 3, 1, 40, all) == SPKR_ERROR_OUT_OF_RANGE);
        CHECK(spkr_tfi_range(&s[si], -1, 2, 1, 40, all) == SPKR_ERROR_OUT_OF_RANGE);
        CHECK(spkr_tfi_range(&s[si], 0, 0, 1, 40, all) == SPKR_ERROR_INVALID_ARGUMENT);
        CHECK(spkr_tfi_range(&s[si], 0, 1, 1, 40, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
        free(all); free(one);
        spkr_stream_free(&s[si]);
    }
    CHECKF(fails == 0 && checked > 100000, "tfi_range: %d of %d values differ", fails, checked);
}

/* Section 8: PSNR and SSIM on known cases, and SSIM's scratch through an allocator. */
typedef struct eval_alloc { int live, fail; } eval_alloc;
static void *eval_alloc_fn(size_t size, void *user) {
    eval_alloc *e = (eval_alloc *)user;
    if (e->fail) return NULL;
    e->live++;
    return malloc(size);
}
static void eval_free_fn(void *p, void *user) { ((eval_alloc *)user)->live--; free(p); }

static void evaluation(void) {
    enum { W = 32, H = 24, N = W * H };
    float a[N], b[N], c[N];
    eval_alloc ea = {0, 0};
    spkr_allocator al;
    int k;
    spkr_sim_test_scene(W, H, a);
    for (k = 0; k < N; k++) { b[k] = a[k] + 1.0f; c[k] = 255.0f - a[k]; }
    CHECK(fabs(spkr_psnr(a, b, N) - 10.0 * log10(255.0 * 255.0)) < 1e-3); /* MSE 1 (up to float rounding of a + 1) */
    CHECK(fabs(spkr_ssim(a, a, W, H) - 1.0) < 1e-9);
    CHECK(spkr_ssim(a, b, W, H) > 0.99 && spkr_ssim(a, c, W, H) < 0.0); /* an inverted image correlates negatively */
    al.alloc_fn = eval_alloc_fn; al.free_fn = eval_free_fn; al.user = &ea;
    CHECK(fabs(spkr_ssim_alloc(a, b, W, H, &al) - spkr_ssim(a, b, W, H)) < 1e-12 && ea.live == 0);
    ea.fail = 1;
    CHECK(spkr_ssim_alloc(a, b, W, H, &al) == 0.0 && ea.live == 0);
    CHECK(fabs(spkr_ssim(a, a, 5, 3) - 1.0) < 1e-9); /* smaller than the window: clipped */
}

void test_infer(void) {
    evaluation();
    known_answers();
    gray_conversion();
    simulated();
    tfi_range_matches();
    CHECK(fabs(spkr_psnr((const float[]){1, 2, 3}, (const float[]){1, 2, 3}, 3) - 100.0) < 1e-9);
}

/* --- with --data: the shared files --------------------------------------- */

static float *load_png(const char *path, int *w, int *h) {
    int c, k;
    unsigned char *p = stbi_load(path, w, h, &c, 1);
    float *f;
    if (!p) return NULL;
    f = (float *)malloc(sizeof(float) * (size_t)(*w) * (*h));
    for (k = 0; k < (*w) * (*h); k++) f[k] = p[k];
    stbi_image_free(p);
    return f;
}

void test_infer_data(void) {
    /* TFP PSNRs listed in ../shared/data/README.md (rate 0.6, frame 151) */
    static const struct { const char *name; double psnr[4]; } files[] = {
        {"200_part1", {25.38, 29.05, 31.55, 29.78}},
        {"200_part3", {25.23, 28.40, 28.81, 26.27}},
        {"203_part2", {24.30, 25.69, 23.47, 20.62}},
    };
    static const int windows[4] = {13, 21, 41, 81};
    char path[1024];
    size_t f;
    int wi;
    for (f = 0; f < sizeof(files) / sizeof(files[0]); f++) {
        spkr_decode_desc dd;
        spkr_stream s;
        int gw, gh;
        float *gt, rate[400 * 250], rec[400 * 250];
        uint8_t g[400 * 250];
        memset(&dd, 0, sizeof(dd));
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.dat", spkr_test_data_dir, files[f].name);
        CHECK_OK(spkr_decode_file(path, &dd, &s, NULL));
        CHECK(s.frames == 301 && s.width == 400 && s.height == 250);
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.png", spkr_test_data_dir, files[f].name);
        gt = load_png(path, &gw, &gh);
        CHECKF(gt != NULL && gw == 400 && gh == 250, "%s", path);
        if (!gt || s.frames != 301) { spkr_stream_free(&s); free(gt); continue; }
        for (wi = 0; wi < 4; wi++) {
            size_t k;
            double p;
            CHECK_OK(spkr_tfp(&s, 151, windows[wi], rate));
            spkr_rate_to_gray(rate, 400 * 250, 0.6f, g);
            for (k = 0; k < 400 * 250; k++) rec[k] = g[k];
            p = spkr_psnr(rec, gt, 400 * 250);
            CHECKF(fabs(p - files[f].psnr[wi]) < 0.2, "%s TFP-%d: %.2f dB, README %.2f", files[f].name, windows[wi], p,
                   files[f].psnr[wi]);
        }
        free(gt);
        spkr_stream_free(&s);
    }
    { /* the real capture: 248x250, 200 frames, dark (rate about 0.03) */
        spkr_decode_desc dd;
        spkr_stream s;
        float white;
        memset(&dd, 0, sizeof(dd));
        dd.format.width = 248;
        snprintf(path, sizeof(path), "%s/real/uhsr_helicopter_248x250_200f.dat", spkr_test_data_dir);
        CHECK_OK(spkr_decode_file(path, &dd, &s, NULL));
        CHECK(s.frames == 200);
        white = spkr_auto_white_rate(&s);
        CHECKF(white > 0.01f && white < 0.5f, "real capture auto white %.4f", white);
        spkr_stream_free(&s);
    }
}
