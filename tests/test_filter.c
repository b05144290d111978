/* test_filter.c - tests of section 6 (temporal filtering: STF, LTF, MAHTF).
   Unit part: golden images of small simulated scenes (tests/golden, made by
   `make golden`), and properties (static, constant, moving, stream ends,
   cache exactness, shortcuts, cancellation). Data part: quality floors on
   the shared REDS files. */
#include "test.h"
#include "filter_scenes.h"
#include <stdlib.h>
#include <string.h>
#include "stb_image.h"

#define N_PIX ((size_t)FS_W * FS_H)

/* Golden tolerance: the float pipeline is deterministic (-ffp-contract=off),
   but another compiler or libm may round a few values differently, which can
   move a gray level by one and, through the flow, a little more. So: every
   pixel within 3 gray levels AND PSNR against the golden >= 45 dB. A wrong
   method misses this by far (checked below). */
#define GOLDEN_MAX_ABS 3
#define GOLDEN_MIN_PSNR 45.0

static int golden_match(const uint8_t *a, const uint8_t *b, int *max_abs, double *psnr) {
    size_t k;
    int m = 0;
    for (k = 0; k < N_PIX; k++) { int d = abs((int)a[k] - (int)b[k]); if (d > m) m = d; }
    *max_abs = m;
    *psnr = spkr_psnr_u8(a, b, N_PIX);
    return m <= GOLDEN_MAX_ABS && *psnr >= GOLDEN_MIN_PSNR;
}

static double psnr_rate(const float *rate, const float *gt) {
    static float g[N_PIX];
    static uint8_t g8[N_PIX];
    size_t k;
    spkr_rate_to_gray(rate, N_PIX, 0.6f, g8);
    for (k = 0; k < N_PIX; k++) g[k] = g8[k];
    return spkr_psnr(g, gt, N_PIX);
}

static int all_finite_unit(const float *r, size_t n) {
    size_t k;
    for (k = 0; k < n; k++) if (!(r[k] >= 0.0f && r[k] <= 1.0f)) return 0;
    return 1;
}

static int cancel_at_2(void *user, int done, int total) { (void)user; (void)total; return done >= 2; }

/* The committed PNG is the one listed in the checksum table (both come from `make golden`). */
static int golden_in_table(const char *scene, const char *method, const uint8_t *pixels) {
    FILE *f = fopen("tests/golden/checksums.txt", "r");
    char line[256], sc[64], me[64];
    unsigned w, h, sum;
    int found = 0;
    if (!f) return 0;
    while (fgets(line, sizeof(line), f))
        if (sscanf(line, "%63s %63s %u %u %x", sc, me, &w, &h, &sum) == 5 && !strcmp(sc, scene) && !strcmp(me, method))
            found = w == FS_W && h == FS_H && sum == fs_fnv1a(pixels, N_PIX);
    fclose(f);
    return found;
}

static void test_goldens(float *tex, float *gt, float *rate) {
    static uint8_t gray[N_PIX], other[N_PIX];
    int sc, m;
    for (sc = 0; sc < FS_SCENES; sc++) {
        spkr_stream s;
        spkr_motion mo;
        if (sc == FS_CONSTANT) continue;
        CHECK_OK(fs_make((fs_scene)sc, tex, &s, gt, &mo));
        for (m = 0; m < FS_METHODS; m++) {
            char path[256];
            int w = 0, h = 0, c = 0, max_abs = 0;
            double p = 0.0;
            uint8_t *golden;
            snprintf(path, sizeof(path), "tests/golden/%s_%s.png", fs_scene_names[sc], fs_method_names[m]);
            golden = stbi_load(path, &w, &h, &c, 1);
            CHECKF(golden != NULL && w == FS_W && h == FS_H, "cannot read %s (run from the repository root)", path);
            if (!golden) continue;
            CHECKF(golden_in_table(fs_scene_names[sc], fs_method_names[m], golden),
                   "%s does not match tests/golden/checksums.txt", path);
            CHECK_OK(fs_reconstruct(&s, (fs_method)m, rate, gray));
            CHECKF(golden_match(gray, golden, &max_abs, &p), "%s: max |diff| %d, PSNR %.2f dB vs the golden", path,
                   max_abs, p);
            /* the comparison can fail: TFP-41 output against the MAHTF golden of a moving scene */
            if (sc == FS_MOVING && m == FS_MAHTF) {
                CHECK_OK(fs_reconstruct(&s, FS_TFP, rate, other));
                CHECKF(!golden_match(other, golden, &max_abs, &p), "tfp passes as mahtf: %d %.2f", max_abs, p);
            }
            stbi_image_free(golden);
        }
        spkr_stream_free(&s);
    }
}

/* Presets fill only the fields left at zero. */
static void presets(void) {
    spkr_mahtf_desc d, rd;
    memset(&d, 0, sizeof(d));
    d.preset = SPKR_PRESET_FAST;
    CHECK_OK(spkr_mahtf_resolve(&d, &rd));
    CHECK(rd.window == 24 && rd.ltf_radius == 1 && rd.flow.iterations == 10);
    d.preset = SPKR_PRESET_QUALITY;
    CHECK_OK(spkr_mahtf_resolve(&d, &rd));
    CHECK(rd.window == 64 && rd.ltf_radius == 4 && rd.interp == SPKR_INTERP_BICUBIC);
    d.window = 32; d.interp = SPKR_INTERP_BILINEAR; /* explicit fields win */
    CHECK_OK(spkr_mahtf_resolve(&d, &rd));
    CHECK(rd.window == 32 && rd.interp == SPKR_INTERP_BILINEAR);
    d.preset = SPKR_PRESET_BALANCED; d.window = 0;
    CHECK_OK(spkr_mahtf_resolve(&d, &rd));
    CHECK(rd.window == 40 && rd.ltf_radius == 2);
    d.preset = (spkr_mahtf_preset)7;
    CHECK(spkr_mahtf_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
}

void test_filter(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX], rate2[N_PIX];
    spkr_mahtf_desc d, rd;
    spkr_mahtf_ctx ctx;
    spkr_stream s;
    spkr_motion mo;
    size_t k;
    double p_tfp, p_m, p_full;

    presets();
    /* defaults: the paper's parameters; invalid options refused */
    memset(&d, 0, sizeof(d));
    CHECK_OK(spkr_mahtf_resolve(&d, &rd));
    CHECK(rd.method == SPKR_MAHTF_FULL && rd.window == 40 && rd.stf_radius == 6 && rd.ltf_interval == 8 &&
          rd.ltf_radius == 2 && rd.local_window == 25 && rd.block == 8 && rd.ridge == 10.0f);
    d.method = (spkr_mahtf_method)42;
    CHECK(spkr_mahtf_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    memset(&d, 0, sizeof(d));
    d.ridge = -1.0f;
    CHECK(spkr_mahtf_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    memset(&d, 0, sizeof(d));
    d.ltf_radius = 9;
    CHECK(spkr_mahtf_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);

    test_goldens(tex, gt, rate);

    /* constant scene: a constant image of the right level (128 -> 0.6*128/255 spikes/poll) */
    memset(&d, 0, sizeof(d));
    CHECK_OK(fs_make(FS_CONSTANT, tex, &s, gt, &mo));
    CHECK_OK(spkr_mahtf(&s, FS_KEY, &d, rate));
    {
        float lo = 1.0f, hi = 0.0f, want = 0.6f * 128.0f / 255.0f;
        double mean = 0.0;
        for (k = 0; k < N_PIX; k++) { lo = rate[k] < lo ? rate[k] : lo; hi = rate[k] > hi ? rate[k] : hi; mean += rate[k]; }
        mean /= (double)N_PIX;
        /* 0.004 spikes/poll = 1.7 gray levels; the spread bound 0.02 = 8.5 gray levels peak to peak */
        CHECKF(fabs(mean - want) < 0.004, "mean %.4f want %.4f", mean, want);
        CHECKF(hi - lo < 0.02f, "constant scene spread %.4f..%.4f", lo, hi);
    }
    spkr_stream_free(&s);

    /* static textured scene: at least the quality of a long TFP window; the
       static shortcut fires, and forcing the full path changes little */
    CHECK_OK(fs_make(FS_STATIC, tex, &s, gt, &mo));
    CHECK_OK(spkr_tfp(&s, FS_KEY, 41, rate));
    p_tfp = psnr_rate(rate, gt);
    CHECK_OK(spkr_mahtf_init(&ctx, &s, &d));
    CHECK_OK(spkr_mahtf_frame(&ctx, FS_KEY, rate));
    p_m = psnr_rate(rate, gt);
    CHECKF(p_m >= p_tfp, "static: mahtf %.2f dB < tfp41 %.2f dB", p_m, p_tfp);
    CHECKF(ctx.stats.is_static == 1 && ctx.stats.flows == 1, "static shortcut: static %d flows %d", ctx.stats.is_static,
           ctx.stats.flows);
    CHECK(all_finite_unit(rate, N_PIX));
    spkr_mahtf_free(&ctx);
    d.force_full = 1;
    CHECK_OK(spkr_mahtf_init(&ctx, &s, &d));
    CHECK_OK(spkr_mahtf_frame(&ctx, FS_KEY, rate2));
    p_full = psnr_rate(rate2, gt);
    CHECKF(ctx.stats.is_static == 0 && ctx.stats.flows >= 4, "force_full: static %d flows %d", ctx.stats.is_static,
           ctx.stats.flows);
    /* the flow of a static scene is noise: skipping it must not cost quality */
    CHECKF(p_m >= p_full - 0.2, "static shortcut %.2f dB vs full path %.2f dB", p_m, p_full);
    spkr_mahtf_free(&ctx);
    memset(&d, 0, sizeof(d));

    /* stream ends: the window shrinks, results stay finite */
    CHECK_OK(spkr_mahtf_init(&ctx, &s, &d));
    CHECK_OK(spkr_mahtf_frame(&ctx, 0, rate));
    CHECK(ctx.stats.taps == 3 && all_finite_unit(rate, N_PIX));
    CHECK_OK(spkr_mahtf_frame(&ctx, FS_FRAMES - 1, rate));
    CHECK(ctx.stats.taps == 3 && all_finite_unit(rate, N_PIX));
    CHECK(spkr_mahtf_frame(&ctx, FS_FRAMES, rate) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_mahtf_frame(&ctx, -1, rate) == SPKR_ERROR_OUT_OF_RANGE);
    spkr_mahtf_free(&ctx);
    /* cancellation through the progress callback */
    d.progress = cancel_at_2;
    CHECK(spkr_mahtf(&s, FS_KEY, &d, rate) == SPKR_ERROR_CANCELLED);
    memset(&d, 0, sizeof(d));
    spkr_stream_free(&s);

    /* moving scene: exact flows (flow provider) and the built-in flow both beat
       TFP-41 by a wide margin; the cache of a range gives exactly the one-shot result */
    CHECK_OK(fs_make(FS_MOVING, tex, &s, gt, &mo));
    CHECK_OK(spkr_tfp(&s, FS_KEY, 41, rate));
    p_tfp = psnr_rate(rate, gt);
    d.flow_fn = fs_exact_flow; d.flow_user = &mo;
    CHECK_OK(spkr_mahtf(&s, FS_KEY, &d, rate));
    p_m = psnr_rate(rate, gt);
    CHECKF(p_m >= p_tfp + 6.0, "moving, exact flow: mahtf %.2f dB vs tfp41 %.2f dB", p_m, p_tfp);
    memset(&d, 0, sizeof(d));
    CHECK_OK(spkr_mahtf_init(&ctx, &s, &d));
    CHECK_OK(spkr_mahtf_frame(&ctx, FS_KEY - 1, rate));
    CHECK_OK(spkr_mahtf_frame(&ctx, FS_KEY, rate));
    CHECK(ctx.stats.prelim_cached > ctx.stats.prelim_computed && ctx.stats.is_static == 0);
    p_m = psnr_rate(rate, gt);
    CHECKF(p_m >= p_tfp + 4.0, "moving, built-in flow: mahtf %.2f dB vs tfp41 %.2f dB", p_m, p_tfp);
    spkr_mahtf_free(&ctx);
    CHECK_OK(spkr_mahtf(&s, FS_KEY, &d, rate2));
    CHECK(memcmp(rate, rate2, sizeof(rate)) == 0);
    /* with exact motion, full MAHTF beats both of its ablations (with the
       built-in flow on this small, fast scene it does not: docs/mahtf.md) */
    {
        double p_stf, p_ltf, p_ex;
        d.flow_fn = fs_exact_flow; d.flow_user = &mo;
        CHECK_OK(spkr_mahtf(&s, FS_KEY, &d, rate2));
        p_ex = psnr_rate(rate2, gt);
        d.method = SPKR_MAHTF_STF_ONLY;
        CHECK_OK(spkr_mahtf(&s, FS_KEY, &d, rate2));
        p_stf = psnr_rate(rate2, gt);
        d.method = SPKR_MAHTF_LTF_ONLY;
        CHECK_OK(spkr_mahtf(&s, FS_KEY, &d, rate2));
        p_ltf = psnr_rate(rate2, gt);
        CHECKF(p_ex > p_stf && p_ex > p_ltf, "exact flow: mahtf %.2f stf %.2f ltf %.2f", p_ex, p_stf, p_ltf);
    }
    memset(&d, 0, sizeof(d));
    spkr_stream_free(&s);

    /* black stream: no spike at all gives 0 everywhere, no NaN from the weight fit */
    CHECK_OK(spkr_stream_init(&s, FS_W, FS_H, NULL));
    for (k = 0; k < 60; k++) CHECK_OK(spkr_stream_append(&s, NULL));
    d.force_full = 1;
    CHECK_OK(spkr_mahtf(&s, 30, &d, rate));
    {
        float mx = 0.0f;
        for (k = 0; k < N_PIX; k++) mx = rate[k] > mx || rate[k] != rate[k] ? (rate[k] != rate[k] ? 9.0f : rate[k]) : mx;
        CHECKF(mx == 0.0f, "black stream gives %g", mx);
    }
    spkr_stream_free(&s);
}

/* Quality floors at poll 151 of the 301-poll REDS files (the README's TFP
   figures come from that index: TFP-41 gives 31.53 dB on 200_part1 against the
   README's 31.55, poll 150 gives 31.59). Each floor is at least 1 dB above the
   best TFP window of the README (32.55, 29.81, 26.69 dB) and was raised to
   0.5 dB under the measured MAHTF figure (docs/mahtf.md); floors only go up. */
void test_filter_data(void) {
    static const char *const files[3] = {"200_part1", "200_part3", "203_part2"};
    static const double floors[3] = {36.9, 34.7, 30.0};
    int f;
    for (f = 0; f < 3; f++) {
        char path[1024];
        spkr_stream s;
        spkr_decode_desc dd;
        spkr_mahtf_desc d;
        int w, h, c;
        unsigned char *gt8;
        float *rate, *gray, *gt;
        uint8_t *g8;
        size_t n, k;
        double p;
        memset(&dd, 0, sizeof(dd));
        memset(&d, 0, sizeof(d));
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.dat", spkr_test_data_dir, files[f]);
        if (spkr_decode_file(path, &dd, &s, NULL) != SPKR_OK) { CHECKF(0, "cannot read %s", path); continue; }
        snprintf(path, sizeof(path), "%s/reds/%s_key_id151.png", spkr_test_data_dir, files[f]);
        gt8 = stbi_load(path, &w, &h, &c, 1);
        CHECKF(gt8 && w == s.width && h == s.height, "cannot read %s", path);
        if (!gt8) { spkr_stream_free(&s); continue; }
        n = (size_t)w * h;
        rate = (float *)malloc(n * sizeof(float)); gray = (float *)malloc(n * sizeof(float));
        gt = (float *)malloc(n * sizeof(float)); g8 = (uint8_t *)malloc(n);
        CHECK_OK(spkr_mahtf(&s, 151, &d, rate));
        spkr_rate_to_gray(rate, n, 0.6f, g8);
        for (k = 0; k < n; k++) { gray[k] = g8[k]; gt[k] = gt8[k]; }
        p = spkr_psnr(gray, gt, n);
        CHECKF(p >= floors[f], "%s: MAHTF %.2f dB under the floor %.2f dB", files[f], p, floors[f]);
        free(rate); free(gray); free(gt); free(g8);
        stbi_image_free(gt8);
        spkr_stream_free(&s);
    }
}
