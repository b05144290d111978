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

void test_infer(void) {
    known_answers();
    gray_conversion();
    simulated();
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
