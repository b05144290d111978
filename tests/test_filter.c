/* test_filter.c - tests of section 6 (temporal filtering: STF, LTF, MAHTF)
   through the reconstructor of section 7. Unit part: golden images of small
   simulated scenes (tests/golden, made by `make golden`), and properties
   (static, constant, moving, stream ends, cache exactness, shortcuts,
   cancellation, occlusion), and the LTF weight fit itself. Data part:
   quality floors on the shared REDS files.

   This file has a private copy of the implementation (SPIKERECON_STATIC):
   the weight fit spkr__ltf_fit is a static function, tested directly. */
#define SPIKERECON_STATIC
#define SPIKERECON_IMPLEMENTATION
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

/* The largest |a[k] - b[k]| over n rates (spikes per poll). */
static float largest_change(const float *a, const float *b, size_t n) {
    float worst = 0.0f;
    size_t k;
    for (k = 0; k < n; k++)
        if (fabsf(a[k] - b[k]) > worst) worst = fabsf(a[k] - b[k]);
    return worst;
}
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

/* Feeds stream s frame by frame to a reconstructor made from d and
   reconstructs polls[0..n) (increasing) as soon as each is ready, into
   rates + i * W*H, with the reconstructor's stats of each in stats[i] (both
   may be NULL); the stream is finished after its last frame. */
static spkr_result stream_polls(const spkr_stream *s, const spkr_recon_desc *d, const int *polls, int n, float *rates,
                                spkr_recon_stats *stats) {
    static float scratch[N_PIX * 4];
    spkr_recon r;
    spkr_recon_desc rd = *d;
    spkr_result res;
    size_t np = (size_t)s->width * (size_t)s->height;
    int t = 0, i = 0;
    rd.width = s->width;
    rd.height = s->height;
    if ((res = spkr_recon_init(&r, &rd)) != SPKR_OK) return res;
    while (res == SPKR_OK && i < n) {
        spkr_result ready = spkr_recon_ready(&r, polls[i]);
        if (ready == SPKR_OK) {
            res = spkr_recon_frame(&r, polls[i], rates ? rates + (size_t)i * np : scratch);
            if (stats) stats[i] = r.stats;
            i++;
        } else if (ready != SPKR_ERROR_NOT_READY) {
            res = ready;
        } else if (t < s->frames) {
            res = spkr_recon_push(&r, s->bits + (size_t)t++ * s->frame_bytes);
        } else {
            res = spkr_recon_finish(&r);
        }
    }
    spkr_recon_free(&r);
    return res;
}

/* --- the desc: defaults, presets, names ---------------------------------- */

static spkr_recon_desc sized_desc(void) {
    spkr_recon_desc d;
    memset(&d, 0, sizeof(d));
    d.width = FS_W;
    d.height = FS_H;
    return d;
}

/* Defaults: MAHTF with the paper's parameters; invalid options refused. */
static void resolve_defaults(void) {
    spkr_recon_desc d = sized_desc(), rd;
    REQUIRE_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.method == SPKR_METHOD_MAHTF && rd.preset == SPKR_PRESET_BALANCED);
    CHECK(rd.mahtf.window == 40 && rd.mahtf.stf_radius == 6 && rd.mahtf.ltf_interval == 8 && rd.mahtf.ltf_radius == 2 &&
          rd.mahtf.local_window == 25 && rd.mahtf.block == 8 && rd.mahtf.ridge == 10.0f);
    CHECK(rd.tfi.cycles == 1 && rd.tfi.search == 40 && rd.tfp.window == 41);
    CHECK(rd.white_rate == 0.0f && rd.workers >= 1 && rd.width == FS_W && rd.height == FS_H);
    d.method = (spkr_method)42;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d = sized_desc();
    d.mahtf.ridge = -1.0f;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d = sized_desc();
    d.mahtf.ltf_radius = 9;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d = sized_desc();
    d.white_rate = 1.5f;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d = sized_desc();
    d.width = 0;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_BAD_DIMENSIONS);
    CHECK(spkr_recon_resolve(NULL, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
}

/* Presets fill only the fields left at zero. */
static void resolve_presets(void) {
    spkr_recon_desc d = sized_desc(), rd;
    d.preset = SPKR_PRESET_FAST;
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.window == 24 && rd.mahtf.ltf_radius == 1 && rd.mahtf.flow.iterations == 10);
    /* the adaptive stages (docs/mahtf.md, "Defaults of the presets"): only the denoising in fast */
    CHECK(rd.mahtf.interp == SPKR_INTERP_BILINEAR && rd.mahtf.denoise == 1.0f && rd.mahtf.refine < 0 &&
          rd.mahtf.static_average < 0);
    d.preset = SPKR_PRESET_BALANCED;
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.interp == SPKR_INTERP_BILINEAR && rd.mahtf.denoise == 1.0f && rd.mahtf.refine < 0 &&
          rd.mahtf.static_average > 0);
    d.preset = SPKR_PRESET_QUALITY;
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.window == 64 && rd.mahtf.ltf_radius == 4 && rd.mahtf.interp == SPKR_INTERP_BICUBIC);
    CHECK(rd.mahtf.denoise == 1.0f && rd.mahtf.refine > 0 && rd.mahtf.static_average > 0);
    d.mahtf.window = 32; d.mahtf.interp = SPKR_INTERP_BILINEAR; /* explicit fields win */
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.window == 32 && rd.mahtf.interp == SPKR_INTERP_BILINEAR);
    d.preset = SPKR_PRESET_BALANCED; d.mahtf.window = 0;
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.window == 40 && rd.mahtf.ltf_radius == 2);
    d.preset = (spkr_preset)7;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
}

/* Method and preset names: the goldens' names, and back. */
static void names(void) {
    int m;
    spkr_method pm;
    spkr_preset pp;
    for (m = 0; m < FS_METHODS; m++) {
        const char *name = spkr_method_name(fs_methods[m]);
        CHECKF(name && !strcmp(name, fs_method_names[m]), "method %d: %s", m, name ? name : "(null)");
        CHECK(spkr_method_parse(fs_method_names[m], &pm) == SPKR_OK && pm == fs_methods[m]);
    }
    CHECK(spkr_method_name(SPKR_METHOD_DEFAULT) && !strcmp(spkr_method_name(SPKR_METHOD_DEFAULT), "mahtf"));
    CHECK(spkr_method_name(SPKR_METHOD_COUNT) == NULL && spkr_method_name((spkr_method)-1) == NULL);
    CHECK(spkr_method_parse("MAHTF", &pm) == SPKR_ERROR_INVALID_ARGUMENT && spkr_method_parse(NULL, &pm) != SPKR_OK);
    CHECK(spkr_preset_parse("fast", &pp) == SPKR_OK && pp == SPKR_PRESET_FAST);
    CHECK(spkr_preset_parse("quality", &pp) == SPKR_OK && pp == SPKR_PRESET_QUALITY);
    CHECK(spkr_preset_parse("balanced", &pp) == SPKR_OK && pp == SPKR_PRESET_BALANCED);
    CHECK(spkr_preset_name(SPKR_PRESET_DEFAULT) && !strcmp(spkr_preset_name(SPKR_PRESET_DEFAULT), "balanced"));
    CHECK(spkr_preset_name(SPKR_PRESET_FAST) && !strcmp(spkr_preset_name(SPKR_PRESET_FAST), "fast"));
    CHECK(spkr_preset_name(SPKR_PRESET_COUNT) == NULL && spkr_preset_parse("slow", &pp) == SPKR_ERROR_INVALID_ARGUMENT);
}

/* --- goldens -------------------------------------------------------------- */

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

/* Poll FS_KEY of one scene by one method against its golden. The goldens
   were regenerated when every method moved into the reconstructor: the
   motion estimates now use the given white rate 0.6 (before: the stream's
   automatic exposure, 0.29 for the moving scene, 0.52 for the rotating one),
   and the preliminary TFI frames of polls whose search window reaches a
   stream end follow the new stream-end rule (static LTF/MAHTF: 5 pixels moved
   by one level). TFI and TFP goldens are unchanged (their key poll is
   interior). Tolerances unchanged. The three MAHTF goldens and static_ltf
   were regenerated when the balanced preset (the goldens' desc) took the
   denoising stage and static frames the plain average of their taps
   (docs/mahtf.md, "Defaults of the presets"); the STF goldens and the
   moving LTF ones did not change. The moving and rotating STF, LTF and
   MAHTF goldens were regenerated when the flow took its flat-region prior
   (flat_epsilon; against the truth, `make golden` prints it: moving STF
   23.49 -> 23.74, LTF 20.26 -> 21.87, MAHTF 20.50 -> 22.16 dB; rotating
   STF 32.57 -> 32.54, LTF 28.53 -> 28.59, MAHTF 30.89 -> 31.01). */
static void golden(fs_scene sc, fs_method m) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX];
    static uint8_t gray[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    char path[256];
    int w = 0, h = 0, c = 0, max_abs = 0;
    double p = 0.0;
    uint8_t *gold;
    snprintf(path, sizeof(path), "tests/golden/%s_%s.png", fs_scene_names[sc], fs_method_names[m]);
    gold = stbi_load(path, &w, &h, &c, 1);
    CHECKF(gold != NULL && w == FS_W && h == FS_H, "cannot read %s (run from the repository root)", path);
    if (!gold) return;
    CHECKF(golden_in_table(fs_scene_names[sc], fs_method_names[m], gold), "%s does not match tests/golden/checksums.txt", path);
    REQUIRE_OK_ELSE(fs_make(sc, tex, &s, gt, &mo), stbi_image_free(gold));
    CHECK_OK(fs_reconstruct(&s, m, rate, gray));
    CHECKF(golden_match(gray, gold, &max_abs, &p), "%s: max |diff| %d, PSNR %.2f dB vs the golden", path, max_abs, p);
    stbi_image_free(gold);
    spkr_stream_free(&s);
}
static void golden_static_tfi(void) { golden(FS_STATIC, FS_TFI); }
static void golden_static_tfp(void) { golden(FS_STATIC, FS_TFP); }
static void golden_static_stf(void) { golden(FS_STATIC, FS_STF); }
static void golden_static_ltf(void) { golden(FS_STATIC, FS_LTF); }
static void golden_static_mahtf(void) { golden(FS_STATIC, FS_MAHTF); }
static void golden_moving_tfi(void) { golden(FS_MOVING, FS_TFI); }
static void golden_moving_tfp(void) { golden(FS_MOVING, FS_TFP); }
static void golden_moving_stf(void) { golden(FS_MOVING, FS_STF); }
static void golden_moving_ltf(void) { golden(FS_MOVING, FS_LTF); }
static void golden_moving_mahtf(void) { golden(FS_MOVING, FS_MAHTF); }
static void golden_rotating_tfi(void) { golden(FS_ROTATING, FS_TFI); }
static void golden_rotating_tfp(void) { golden(FS_ROTATING, FS_TFP); }
static void golden_rotating_stf(void) { golden(FS_ROTATING, FS_STF); }
static void golden_rotating_ltf(void) { golden(FS_ROTATING, FS_LTF); }
static void golden_rotating_mahtf(void) { golden(FS_ROTATING, FS_MAHTF); }

/* The comparison can fail: TFP-41 output against the MAHTF golden of a moving scene. */
static void golden_can_fail(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX];
    static uint8_t other[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    int w = 0, h = 0, c = 0, max_abs = 0;
    double p = 0.0;
    uint8_t *gold = stbi_load("tests/golden/moving_mahtf.png", &w, &h, &c, 1);
    REQUIRE(gold != NULL && w == FS_W && h == FS_H);
    REQUIRE_OK_ELSE(fs_make(FS_MOVING, tex, &s, gt, &mo), stbi_image_free(gold));
    CHECK_OK(fs_reconstruct(&s, FS_TFP, rate, other));
    CHECKF(!golden_match(other, gold, &max_abs, &p), "tfp passes as mahtf: %d %.2f", max_abs, p);
    stbi_image_free(gold);
    spkr_stream_free(&s);
}

/* --- properties of the reconstructions ----------------------------------- */

/* Constant scene: a constant image of the right level (128 -> 0.6*128/255 spikes/poll). */
static void constant_scene(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    float lo = 1.0f, hi = 0.0f, want = 0.6f * 128.0f / 255.0f;
    double mean = 0.0;
    size_t k;
    REQUIRE_OK(fs_make(FS_CONSTANT, tex, &s, gt, &mo));
    REQUIRE_OK_ELSE(fs_reconstruct_desc(&s, &d, rate, NULL), spkr_stream_free(&s));
    for (k = 0; k < N_PIX; k++) { lo = rate[k] < lo ? rate[k] : lo; hi = rate[k] > hi ? rate[k] : hi; mean += rate[k]; }
    mean /= (double)N_PIX;
    /* 0.004 spikes/poll = 1.7 gray levels; the spread bound 0.02 = 8.5 gray levels peak to peak */
    CHECKF(fabs(mean - want) < 0.004, "mean %.4f want %.4f", mean, want);
    CHECKF(hi - lo < 0.02f, "constant scene spread %.4f..%.4f", lo, hi);
    spkr_stream_free(&s);
}

/* Static textured scene: at least the quality of a long TFP window; the
   static shortcut fires, and forcing the full path changes little. */
static void static_scene(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX], rate2[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF), dt = fs_desc(FS_TFP);
    spkr_recon_stats st, st_full;
    int key = FS_KEY;
    double p_tfp, p_m, p_full;
    REQUIRE_OK(fs_make(FS_STATIC, tex, &s, gt, &mo));
    CHECK_OK(fs_reconstruct_desc(&s, &dt, rate, NULL));
    p_tfp = psnr_rate(rate, gt);
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, rate, &st), spkr_stream_free(&s));
    p_m = psnr_rate(rate, gt);
    CHECKF(p_m >= p_tfp, "static: mahtf %.2f dB < tfp41 %.2f dB", p_m, p_tfp);
    CHECKF(st.is_static == 1 && st.flows == 1, "static shortcut: static %d flows %d", st.is_static, st.flows);
    CHECK(all_finite_unit(rate, N_PIX));
    d.mahtf.force_full = 1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, rate2, &st_full), spkr_stream_free(&s));
    p_full = psnr_rate(rate2, gt);
    CHECKF(st_full.is_static == 0 && st_full.flows >= 4, "force_full: static %d flows %d", st_full.is_static, st_full.flows);
    /* the flow of a static scene is noise: skipping it must not cost quality */
    CHECKF(p_m >= p_full - 0.2, "static shortcut %.2f dB vs full path %.2f dB", p_m, p_full);
    spkr_stream_free(&s);
}

/* Stream ends: the window shrinks (taps whose centre is outside the stream
   are left out), results stay finite; polls outside the stream are refused. */
static void stream_ends(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rates[2 * N_PIX];
    static const int ends[2] = {0, FS_FRAMES - 1};
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st[2];
    spkr_recon r;
    int t;
    REQUIRE_OK(fs_make(FS_STATIC, tex, &s, gt, &mo));
    REQUIRE_OK_ELSE(stream_polls(&s, &d, ends, 2, rates, st), spkr_stream_free(&s));
    CHECK(st[0].taps == 3 && all_finite_unit(rates, N_PIX));
    CHECK(st[1].taps == 3 && all_finite_unit(rates + N_PIX, N_PIX));
    CHECK(spkr_reconstruct(&s, FS_FRAMES, &d, rates) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_reconstruct(&s, -1, &d, rates) == SPKR_ERROR_OUT_OF_RANGE);
    /* the same after the whole stream went through a reconstructor */
    d.width = FS_W;
    d.height = FS_H;
    REQUIRE_OK_ELSE(spkr_recon_init(&r, &d), spkr_stream_free(&s));
    for (t = 0; t < s.frames; t++) CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
    CHECK(spkr_recon_ready(&r, FS_FRAMES - 1) == SPKR_ERROR_NOT_READY); /* its window may reach further */
    CHECK_OK(spkr_recon_finish(&r));
    CHECK_OK(spkr_recon_ready(&r, FS_FRAMES - 1));
    CHECK(spkr_recon_frame(&r, FS_FRAMES, rates) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_recon_frame(&r, -1, rates) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_recon_push(&r, s.bits) == SPKR_ERROR_INVALID_ARGUMENT); /* finished */
    spkr_recon_free(&r);
    spkr_stream_free(&s);
}

/* Cancellation through the progress callback. */
static void cancellation(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    REQUIRE_OK(fs_make(FS_STATIC, tex, &s, gt, &mo));
    d.progress = cancel_at_2;
    CHECK(fs_reconstruct_desc(&s, &d, rate, NULL) == SPKR_ERROR_CANCELLED);
    spkr_stream_free(&s);
}

/* Moving scene: exact flows (flow provider) beat TFP-41 by a wide margin. */
static void moving_exact_flow(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF), dt = fs_desc(FS_TFP);
    double p_tfp, p_m;
    REQUIRE_OK(fs_make(FS_MOVING, tex, &s, gt, &mo));
    CHECK_OK(fs_reconstruct_desc(&s, &dt, rate, NULL));
    p_tfp = psnr_rate(rate, gt);
    d.mahtf.flow_fn = fs_exact_flow;
    d.mahtf.flow_user = &mo;
    CHECK_OK(fs_reconstruct_desc(&s, &d, rate, NULL));
    p_m = psnr_rate(rate, gt);
    CHECKF(p_m >= p_tfp + 6.0, "moving, exact flow: mahtf %.2f dB vs tfp41 %.2f dB", p_m, p_tfp);
    spkr_stream_free(&s);
}

/* Moving scene, built-in flow: beats TFP-41; reconstructing the poll after
   another one reuses the cached preliminary frames and gives exactly the
   one-shot result. */
static void moving_builtin_flow(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rates[2 * N_PIX], rate2[N_PIX];
    static const int polls[2] = {FS_KEY - 1, FS_KEY};
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF), dt = fs_desc(FS_TFP);
    spkr_recon_stats st[2];
    double p_tfp, p_m;
    REQUIRE_OK(fs_make(FS_MOVING, tex, &s, gt, &mo));
    CHECK_OK(fs_reconstruct_desc(&s, &dt, rate2, NULL));
    p_tfp = psnr_rate(rate2, gt);
    REQUIRE_OK_ELSE(stream_polls(&s, &d, polls, 2, rates, st), spkr_stream_free(&s));
    CHECK(st[1].prelim_cached > st[1].prelim_computed && st[1].is_static == 0);
    p_m = psnr_rate(rates + N_PIX, gt);
    CHECKF(p_m >= p_tfp + 4.0, "moving, built-in flow: mahtf %.2f dB vs tfp41 %.2f dB", p_m, p_tfp);
    CHECK_OK(fs_reconstruct_desc(&s, &d, rate2, NULL));
    CHECK(memcmp(rates + N_PIX, rate2, sizeof(rate2)) == 0);
    spkr_stream_free(&s);
}

/* With exact motion, full MAHTF beats both of its ablations (with the
   built-in flow on this small, fast scene it does not: docs/mahtf.md). */
static void moving_ablations(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    double p_stf, p_ltf, p_ex;
    REQUIRE_OK(fs_make(FS_MOVING, tex, &s, gt, &mo));
    d.mahtf.flow_fn = fs_exact_flow;
    d.mahtf.flow_user = &mo;
    CHECK_OK(fs_reconstruct_desc(&s, &d, rate, NULL));
    p_ex = psnr_rate(rate, gt);
    d.method = SPKR_METHOD_STF;
    CHECK_OK(fs_reconstruct_desc(&s, &d, rate, NULL));
    p_stf = psnr_rate(rate, gt);
    d.method = SPKR_METHOD_LTF;
    CHECK_OK(fs_reconstruct_desc(&s, &d, rate, NULL));
    p_ltf = psnr_rate(rate, gt);
    CHECKF(p_ex > p_stf && p_ex > p_ltf, "exact flow: mahtf %.2f stf %.2f ltf %.2f", p_ex, p_stf, p_ltf);
    spkr_stream_free(&s);
}

/* A static textured background with a square of `side` px moving (speed,
   speed / 2) px per poll across it, bright or (textured) another part of the
   texture moving with it: one image per poll (the simulator shows image i at
   poll i). gt gets the key's image. */
#define SO_FRAMES FS_FRAMES
static spkr_result object_scene(int side, double speed, int textured, spkr_stream *s, float *gt, uint8_t *in_object) {
    static float tex[FS_TEX * FS_TEX];
    spkr_image *ims = (spkr_image *)malloc(sizeof(spkr_image) * SO_FRAMES);
    float *px = (float *)malloc(sizeof(float) * N_PIX * SO_FRAMES);
    spkr_sim_desc d;
    spkr_result r;
    int t, x, y;
    if (!ims || !px) { free(ims); free(px); return SPKR_ERROR_OUT_OF_MEMORY; }
    fs_texture(tex);
    for (t = 0; t < SO_FRAMES; t++) {
        float *im = px + (size_t)t * N_PIX;
        double ox = 18.0 - 0.5 * side + speed * (t - FS_KEY), oy = 24.0 - 0.5 * side + 0.5 * speed * (t - FS_KEY);
        for (y = 0; y < FS_H; y++)
            for (x = 0; x < FS_W; x++) {
                /* anti-aliased square: coverage of the pixel by [ox, ox+side) x [oy, oy+side) */
                double cx = fmin(x + 1.0, ox + side) - fmax((double)x, ox), cy = fmin(y + 1.0, oy + side) - fmax((double)y, oy);
                double cover = (cx > 0 ? cx : 0) * (cy > 0 ? cy : 0);
                double obj = 245.0;
                if (textured) { /* the texture 60 px away, carried along (bilinear at the object's offset) */
                    double tx = x - ox + 60.0, ty = y - oy + 60.0, fx = tx - floor(tx), fy = ty - floor(ty);
                    const float *t0 = tex + (int)floor(ty) * FS_TEX + (int)floor(tx);
                    obj = (1 - fy) * ((1 - fx) * t0[0] + fx * t0[1]) + fy * ((1 - fx) * t0[FS_TEX] + fx * t0[FS_TEX + 1]);
                }
                im[y * FS_W + x] = (float)((1.0 - cover) * tex[(y + 40) * FS_TEX + x + 40] + cover * obj);
                if (t == FS_KEY) in_object[y * FS_W + x] = cover > 0.0;
            }
        ims[t].width = FS_W; ims[t].height = FS_H; ims[t].pixels = im;
    }
    memcpy(gt, px + (size_t)FS_KEY * N_PIX, sizeof(float) * N_PIX);
    memset(&d, 0, sizeof(d));
    d.images = ims; d.image_count = SO_FRAMES; d.polls_per_image = 1; d.seed = 21;
    r = spkr_simulate(&d, SO_FRAMES, s);
    free(ims);
    free(px);
    return r;
}
static double object_error(const float *rate, const float *gt, const uint8_t *in_object) {
    double e = 0.0;
    size_t k, n = 0;
    for (k = 0; k < N_PIX; k++)
        if (in_object[k]) { e += fabs(255.0 * rate[k] / FS_WHITE - gt[k]); n++; }
    return n ? e / n : 0.0;
}

/* A moving object on a static background is not a static scene: the
   shortcut must not fire, and the object comes out as well as with the static
   shortcut off. A small fast object (9% of the pixels): the coarse flow
   between the first and last knots smooths it away, its residual does not.
   A larger slow textured one (about 25%; its residual is within the noise
   of the coarse frames): the flow sees it move. Refinement is off in
   every run (its small-motion test is the subject of its own work). */
static void shortcut_moving_object(int side, double speed, int textured, size_t min_pixels, size_t max_pixels) {
    static float gt[N_PIX], rate[N_PIX], rate_full[N_PIX];
    static uint8_t in_object[N_PIX];
    spkr_stream s;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st, st_full;
    int key = FS_KEY;
    size_t n_in = 0, k;
    double e, e_full;
    REQUIRE_OK(object_scene(side, speed, textured, &s, gt, in_object));
    d.mahtf.no_refine = 1;
    for (k = 0; k < N_PIX; k++) n_in += in_object[k];
    CHECKF(n_in >= min_pixels && n_in <= max_pixels, "object of %zu pixels", n_in);
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, rate, &st), spkr_stream_free(&s));
    d.mahtf.force_full = 1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, rate_full, &st_full), spkr_stream_free(&s));
    e = object_error(rate, gt, in_object);
    e_full = object_error(rate_full, gt, in_object);
    CHECKF(st.is_static == 0, "a moving object on %zu of %zu pixels taken for a static scene", n_in, N_PIX);
    CHECKF(e <= e_full + 1.0, "object: %.2f gray levels off with the shortcuts, %.2f without", e, e_full);
    spkr_stream_free(&s);
}
static void shortcut_small_fast_object(void) { shortcut_moving_object(16, 0.6, 0, N_PIX / 14, N_PIX / 8); }
static void shortcut_large_slow_object(void) { shortcut_moving_object(28, 0.15, 0, N_PIX / 5, N_PIX / 3); }

/* At the sensor's size the static test works on frames reduced 4x (its own
   code path): a static textured scene is static, the same scene with a 40 px
   bright square crossing it (2.6% of the pixels, 1.2 px per poll) is not. */
#define FULL_W 400
#define FULL_H 250
static spkr_result full_size_scene(int with_object, spkr_stream *s) {
    enum { FRAMES = 90 };
    spkr_image *ims = (spkr_image *)malloc(sizeof(spkr_image) * FRAMES);
    float *px = (float *)malloc(sizeof(float) * FULL_W * FULL_H * (with_object ? FRAMES : 1));
    spkr_sim_desc d;
    spkr_result r;
    int t, x, y, nt = with_object ? FRAMES : 1;
    if (!ims || !px) { free(ims); free(px); return SPKR_ERROR_OUT_OF_MEMORY; }
    for (t = 0; t < nt; t++) {
        float *im = px + (size_t)t * FULL_W * FULL_H;
        double ox = 150.0 + 1.2 * (t - FRAMES / 2), oy = 100.0 + 0.6 * (t - FRAMES / 2);
        for (y = 0; y < FULL_H; y++)
            for (x = 0; x < FULL_W; x++) {
                double g = 40.0 + 100.0 * x / FULL_W + 35.0 * sin(x * 0.45) * cos(y * 0.23) + 20.0 * sin((x + 2 * y) * 0.9);
                if (with_object && x >= ox && x < ox + 40 && y >= oy && y < oy + 40) g = 245.0;
                im[(size_t)y * FULL_W + x] = (float)g;
            }
        ims[t].width = FULL_W; ims[t].height = FULL_H; ims[t].pixels = im;
    }
    memset(&d, 0, sizeof(d));
    d.images = ims; d.image_count = nt; d.polls_per_image = 1; d.seed = 23;
    r = spkr_simulate(&d, FRAMES, s);
    free(ims);
    free(px);
    return r;
}
static void shortcut_full_size(void) {
    static float rate[FULL_W * FULL_H];
    spkr_stream s;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon r;
    int pass, t;
    d.width = FULL_W;
    d.height = FULL_H;
    d.mahtf.no_refine = 1;
    for (pass = 0; pass < 2; pass++) {
        REQUIRE_OK(full_size_scene(pass, &s));
        REQUIRE_OK_ELSE(spkr_recon_init(&r, &d), spkr_stream_free(&s));
        for (t = 0; t < s.frames; t++) CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
        CHECK_OK(spkr_recon_finish(&r));
        CHECK_OK(spkr_recon_frame(&r, 45, rate));
        CHECKF(r.stats.is_static == !pass, "%s scene: static %d", pass ? "a moving object on a static" : "a static",
               r.stats.is_static);
        spkr_recon_free(&r);
        spkr_stream_free(&s);
    }
}

/* A smooth scene (soft blobs, no edge) moving slowly as a whole, (0.1, 0.05)
   px per poll, 3.6 px over the window: its coarse frames differ by less
   than their noise, so only the flow can see the motion; the shortcut must
   not fire, and the result is as good as with it off. */
static void shortcut_smooth_slow_motion(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], rate[N_PIX], rate_full[N_PIX];
    spkr_sim_desc sd;
    spkr_image im;
    spkr_sim sim;
    spkr_stream s;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st, st_full;
    int key = FS_KEY, x, y;
    double p, p_full;
    for (y = 0; y < FS_TEX; y++)
        for (x = 0; x < FS_TEX; x++)
            tex[y * FS_TEX + x] = (float)(120.0 + 60.0 * sin(x * 0.11) * cos(y * 0.09) + 30.0 * sin((x + y) * 0.05));
    memset(&sd, 0, sizeof(sd));
    im.width = FS_TEX; im.height = FS_TEX; im.pixels = tex;
    sd.width = FS_W; sd.height = FS_H; sd.images = &im; sd.image_count = 1; sd.seed = 9;
    sd.motion.vx = 0.1; sd.motion.vy = 0.05;
    REQUIRE_OK(spkr_simulate(&sd, FS_FRAMES, &s));
    REQUIRE_OK_ELSE(spkr_sim_init(&sim, &sd), spkr_stream_free(&s));
    CHECK_OK(spkr_sim_ground_truth(&sim, FS_KEY, gt));
    spkr_sim_free(&sim);
    d.mahtf.no_refine = 1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, rate, &st), spkr_stream_free(&s));
    d.mahtf.force_full = 1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, rate_full, &st_full), spkr_stream_free(&s));
    p = psnr_rate(rate, gt);
    p_full = psnr_rate(rate_full, gt);
    CHECKF(st.is_static == 0, "a smooth scene moving 3.6 px over the window taken for a static one");
    CHECKF(p >= p_full - 0.2, "smooth slow motion: %.2f dB with the shortcuts, %.2f without", p, p_full);
    spkr_stream_free(&s);
}

/* Black stream: no spike at all gives 0 everywhere, no NaN from the weight fit. */
static void black_stream(void) {
    static float rate[N_PIX];
    spkr_stream s;
    spkr_stream_desc sd;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    float mx = 0.0f;
    size_t k;
    memset(&sd, 0, sizeof(sd));
    sd.width = FS_W;
    sd.height = FS_H;
    REQUIRE_OK(spkr_stream_init(&s, &sd));
    for (k = 0; k < 60; k++) CHECK_OK(spkr_stream_append(&s, NULL));
    d.mahtf.force_full = 1;
    CHECK_OK(spkr_reconstruct(&s, 30, &d, rate));
    for (k = 0; k < N_PIX; k++) mx = rate[k] > mx || rate[k] != rate[k] ? (rate[k] != rate[k] ? 9.0f : rate[k]) : mx;
    CHECKF(mx == 0.0f, "black stream gives %g", mx);
    spkr_stream_free(&s);
}

/* --- occlusion ------------------------------------------------------------ */

/* A scene moving at a known velocity (exact motion from a flow provider),
   where in the frames of one LTF tap only (the STF support of tap +2) a
   bright square covers a dark patch: the key poll shows the patch, so a
   filter that averaged that tap in would brighten it. The per-pixel
   occlusion check must drop the tap there. The weights are made nearly
   uniform (ridge 1000 noise variances), so that the block weight fit
   cannot reject the tap for the check, and taps are 20 polls apart (the
   STF supports, +-6 polls, do not overlap). Measured (mean |error| against
   the ground truth inside the square's area, gray levels): stream without
   the square 0.04; with it, occlusion on 1.10, off 24.3; the default ridge,
   on 0.50. */
enum { OC_TEX = 160, OC_FRAMES = 200, OC_KEY = 100, OC_T = 20, OC_RS = 6, OC_SIDE = 8 };
typedef struct occ_result { double in, out; int n_in; } occ_result;
static spkr_result occ_run(const spkr_stream *s, const spkr_recon_desc *d, const float *gt, const float *gt_square,
                           occ_result *res) {
    static float rate[N_PIX];
    size_t k;
    int n_out = 0;
    spkr_result r = spkr_reconstruct(s, OC_KEY, d, rate);
    memset(res, 0, sizeof(*res));
    if (r != SPKR_OK) return r;
    for (k = 0; k < N_PIX; k++) {
        double e = fabs(255.0 * rate[k] / FS_WHITE - gt[k]);
        /* the square's area in the key's coordinates: where the two truths differ */
        if (gt_square[k] != gt[k]) { res->in += e; res->n_in++; }
        else { res->out += e; n_out++; }
    }
    if (res->n_in) res->in /= res->n_in;
    if (n_out) res->out /= n_out;
    return SPKR_OK;
}
static void occlusion(void) {
    static float clean[OC_TEX * OC_TEX], square[OC_TEX * OC_TEX], gt[N_PIX], gt_square[N_PIX];
    spkr_image im;
    spkr_sim_desc sd;
    spkr_sim sim;
    spkr_stream a, b, s;
    spkr_stream_desc desc;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_motion mo;
    occ_result r_clean, r_on, r_off, r_default;
    int x, y, t, cx, cy, b0 = OC_KEY + 2 * OC_T - OC_RS, b1 = OC_KEY + 2 * OC_T + OC_RS, differ = 0;
    mo.vx = 0.2; mo.vy = -0.1; mo.rotation = 0.0; mo.zoom = 0.0;
    for (y = 0; y < OC_TEX; y++)
        for (x = 0; x < OC_TEX; x++)
            clean[y * OC_TEX + x] = 40.0f + 100.0f * (float)x / OC_TEX + 35.0f * sinf((float)x * 0.45f) * cosf((float)y * 0.23f) +
                                    20.0f * sinf((float)(x + 2 * y) * 0.9f);
    /* the sensor centre sees the texture centre moved by v * poll: at the key, (cx, cy) */
    cx = OC_TEX / 2 - (int)(mo.vx * OC_KEY + (mo.vx > 0 ? 0.5 : -0.5));
    cy = OC_TEX / 2 - (int)(mo.vy * OC_KEY + (mo.vy > 0 ? 0.5 : -0.5));
    for (y = cy - 10; y < cy + 10; y++)
        for (x = cx - 10; x < cx + 10; x++) clean[y * OC_TEX + x] = 15.0f; /* a dark patch */
    memcpy(square, clean, sizeof(square));
    for (y = cy - OC_SIDE / 2; y < cy + OC_SIDE / 2; y++)
        for (x = cx - OC_SIDE / 2; x < cx + OC_SIDE / 2; x++) square[y * OC_TEX + x] = 250.0f;
    memset(&sd, 0, sizeof(sd));
    im.width = OC_TEX; im.height = OC_TEX; im.pixels = clean;
    sd.width = FS_W; sd.height = FS_H; sd.images = &im; sd.image_count = 1; sd.seed = 5; sd.motion = mo;
    REQUIRE_OK(spkr_simulate(&sd, OC_FRAMES, &a));
    REQUIRE_OK_ELSE(spkr_sim_init(&sim, &sd), spkr_stream_free(&a));
    CHECK_OK(spkr_sim_ground_truth(&sim, OC_KEY, gt));
    spkr_sim_free(&sim);
    im.pixels = square;
    REQUIRE_OK_ELSE(spkr_simulate(&sd, OC_FRAMES, &b), spkr_stream_free(&a));
    REQUIRE_OK_ELSE(spkr_sim_init(&sim, &sd), spkr_stream_free(&a); spkr_stream_free(&b));
    CHECK_OK(spkr_sim_ground_truth(&sim, OC_KEY, gt_square));
    spkr_sim_free(&sim);
    /* the stream: the clean scene, but the square's frames over tap +2's STF support */
    memset(&desc, 0, sizeof(desc));
    desc.width = FS_W; desc.height = FS_H;
    REQUIRE_OK_ELSE(spkr_stream_init(&s, &desc), spkr_stream_free(&a); spkr_stream_free(&b));
    for (t = 0; t < OC_FRAMES; t++) {
        const spkr_stream *from = t >= b0 && t <= b1 ? &b : &a;
        CHECK_OK(spkr_stream_append(&s, from->bits + (size_t)t * a.frame_bytes));
        differ += memcmp(a.bits + (size_t)t * a.frame_bytes, b.bits + (size_t)t * a.frame_bytes, a.frame_bytes) != 0;
    }
    CHECK(differ > 0);
    d.mahtf.flow_fn = fs_exact_flow;
    d.mahtf.flow_user = &mo;
    d.mahtf.ltf_interval = OC_T;
    d.mahtf.ltf_radius = 2;
    d.mahtf.stf_radius = OC_RS;
    d.mahtf.ridge = 1000.0f;
    CHECK_OK(occ_run(&a, &d, gt, gt_square, &r_clean));
    CHECK_OK(occ_run(&s, &d, gt, gt_square, &r_on));
    d.mahtf.occlusion = -1.0f; /* --occlusion off */
    CHECK_OK(occ_run(&s, &d, gt, gt_square, &r_off));
    d.mahtf.occlusion = 0.0f;
    d.mahtf.ridge = 0.0f; /* the default weight fit: the check still keeps the square out */
    CHECK_OK(occ_run(&s, &d, gt, gt_square, &r_default));
    CHECKF(r_on.n_in >= 48 && r_on.n_in <= 100, "square area %d pixels", r_on.n_in);
    CHECKF(r_on.in <= r_clean.in + 3.0, "occlusion on: %.2f gray levels off inside the square, %.2f without the square",
           r_on.in, r_clean.in);
    CHECKF(r_off.in >= r_clean.in + 12.0, "occlusion off: %.2f gray levels off inside the square, %.2f without the square",
           r_off.in, r_clean.in);
    CHECKF(r_default.in <= r_clean.in + 3.0, "default ridge, occlusion on: %.2f inside the square, %.2f without it",
           r_default.in, r_clean.in);
    /* elsewhere the square changes (almost) nothing */
    CHECKF(fabs(r_on.out - r_clean.out) < 0.5 && fabs(r_off.out - r_clean.out) < 0.5, "outside the square: %.2f, %.2f, %.2f",
           r_clean.out, r_on.out, r_off.out);
    spkr_stream_free(&s);
    spkr_stream_free(&a);
    spkr_stream_free(&b);
}

/* The denoising stage (step 6): it runs in MAHTF's balanced preset, the
   default (stats; fast has it off: filter/resolve/presets), brings
   the constant scene closer to the truth (what is left there is noise), is
   off with a negative strength, and leaves the STF method alone (the same
   bits with or without it). */
static void denoise_stage(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], on[N_PIX], off[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF), ds = fs_desc(FS_STF);
    spkr_recon_stats st_on, st_off;
    int key = FS_KEY;
    double p_on, p_off;
    REQUIRE_OK(fs_make(FS_CONSTANT, tex, &s, gt, &mo));
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, on, &st_on), spkr_stream_free(&s));
    d.mahtf.denoise = -1.0f;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, off, &st_off), spkr_stream_free(&s));
    p_on = psnr_rate(on, gt);
    p_off = psnr_rate(off, gt);
    CHECKF(st_on.denoised == 1 && st_on.noise_bins > 0 && st_off.denoised == 0, "denoised %d (%d bins) / %d",
           st_on.denoised, st_on.noise_bins, st_off.denoised);
    /* measured 63.05 against 49.74 dB */
    CHECKF(p_on > p_off + 5.0, "constant: denoised %.2f dB, not denoised %.2f dB", p_on, p_off);
    CHECK(all_finite_unit(on, N_PIX));
    CHECK_OK(fs_reconstruct_desc(&s, &ds, on, NULL));
    ds.mahtf.denoise = -1.0f;
    CHECK_OK(fs_reconstruct_desc(&s, &ds, off, NULL));
    CHECK(memcmp(on, off, sizeof(on)) == 0);
    spkr_stream_free(&s);
}

/* The refinement test (refine = 1): on the moving scene the coarse flow
   leaves residuals above the noise the model measured, so it refines, and
   that brings the frame closer to the truth; refine = -1 never refines and,
   with the denoising off too, measures no noise model (nothing uses it). */
static void refine_test(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], on[N_PIX], off[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st_on, st_off;
    int key = FS_KEY;
    double p_on, p_off;
    REQUIRE_OK(fs_make(FS_MOVING, tex, &s, gt, &mo));
    d.mahtf.denoise = -1.0f;
    d.mahtf.interp = SPKR_INTERP_BILINEAR;
    d.mahtf.refine = 1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, on, &st_on), spkr_stream_free(&s));
    d.mahtf.refine = -1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, off, &st_off), spkr_stream_free(&s));
    p_on = psnr_rate(on, gt);
    p_off = psnr_rate(off, gt);
    CHECKF(st_on.refined == 1 && st_on.noise_bins > 0 && st_on.refine_ratio > 0.0f, "refine 1: refined %d, %d bins, ratio %.2f",
           st_on.refined, st_on.noise_bins, st_on.refine_ratio);
    CHECKF(st_off.refined == 0 && st_off.noise_bins == 0, "refine -1: refined %d, %d bins", st_off.refined, st_off.noise_bins);
    /* measured 24.56 against 20.61 dB */
    CHECKF(p_on > p_off + 2.0, "moving: refined %.2f dB, not refined %.2f dB", p_on, p_off);
    spkr_stream_free(&s);
}

/* A frame without motion samples at pixel centres, where bicubic and
   bilinear give the sample itself: the gather then uses the cheaper one, so
   both settings must give the same bits on the static scene. */
static void still_frame_sampler(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], cubic[N_PIX], linear[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st;
    int key = FS_KEY;
    REQUIRE_OK(fs_make(FS_STATIC, tex, &s, gt, &mo));
    d.mahtf.interp = SPKR_INTERP_BICUBIC;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, cubic, &st), spkr_stream_free(&s));
    CHECK(st.is_static == 1);
    d.mahtf.interp = SPKR_INTERP_BILINEAR;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, linear, &st), spkr_stream_free(&s));
    CHECK(memcmp(cubic, linear, sizeof(cubic)) == 0);
    spkr_stream_free(&s);
}

/* The shortcuts of a frame without motion against the paths they skip, on
   the static scene (MAHTF, plain average): the gather at pixel centres reads
   each rate directly and sums the weights once (the same bits as sampling
   bilinearly); the plain average skips the blend between blocks of equal
   weights (equal up to the blend's rounding of 1/nt). */
static void still_frame_shortcuts(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], fast[N_PIX], general[N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st;
    int key = FS_KEY, mode;
    REQUIRE_OK(fs_make(FS_STATIC, tex, &s, gt, &mo));
    d.mahtf.static_average = 1;
    spkr__debug_general_paths = 0;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, fast, &st), spkr_stream_free(&s));
    CHECK(st.is_static == 1);
    for (mode = 1; mode <= 3; mode++) {
        float worst;
        spkr__debug_general_paths = mode;
        REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, general, &st),
                        (spkr__debug_general_paths = 0, spkr_stream_free(&s)));
        worst = largest_change(fast, general, N_PIX);
        if (mode == 1) CHECKF(memcmp(fast, general, sizeof(fast)) == 0, "still gather: largest change %g", worst);
        else CHECKF(worst <= 1e-6f, "mode %d: largest change %g spikes per poll", mode, worst); /* 1 gray ~ 2e-3 */
    }
    spkr__debug_general_paths = 0;
    spkr_stream_free(&s);
}

/* A frame that moves in part only (spkr_mahtf_desc.static_regions): a
   24x24 checkerboard moving (0.4, 0.2) px per poll over a still 256x160 scene
   (one image per poll, so the truth is exact). With the regions on, poll 60
   flows and samples its moving part only (stats.pixels_static > 0), the
   same for 1 and 2 workers, its still part the same bits as sampling it
   along its (zero) trajectories; its PSNR is at least 1 dB above the regions
   off (then the global static test takes the whole frame as static) and
   within 0.1 dB of the whole frame's every flow (no shortcuts). */
enum { PS_W = 256, PS_H = 160, PS_POLLS = 121, PS_KEY = 60, PS_OBJ = 24 };
static float ps_sample(const float *img, int w, int h, double x, double y) {
    int x0 = (int)x, y0 = (int)y, x1 = x0 + 1 < w ? x0 + 1 : x0, y1 = y0 + 1 < h ? y0 + 1 : y0;
    double fx = x - x0, fy = y - y0;
    return (float)((img[(size_t)y0 * w + x0] * (1 - fx) + img[(size_t)y0 * w + x1] * fx) * (1 - fy) +
                   (img[(size_t)y1 * w + x0] * (1 - fx) + img[(size_t)y1 * w + x1] * fx) * fy);
}
/* The spikes of a sequence of w x h images, one per poll (so the truth is
   exact), white at `rate` spikes per poll, `photons` per threshold (0: no
   photon noise), and the truth at poll `key` into gt. On failure nothing is
   left allocated. */
static spkr_result simulate_sequence(const float *seq, int w, int h, int polls, uint64_t seed, float rate, float photons,
                                     int key, spkr_stream *s, float *gt) {
    spkr_image *ims = (spkr_image *)malloc(sizeof(spkr_image) * (size_t)polls);
    spkr_sim_desc sd;
    spkr_sim sim;
    spkr_result r;
    int p;
    if (!ims) return SPKR_ERROR_OUT_OF_MEMORY;
    for (p = 0; p < polls; p++) { ims[p].width = w; ims[p].height = h; ims[p].pixels = seq + (size_t)p * w * h; }
    memset(&sd, 0, sizeof(sd));
    sd.images = ims; sd.image_count = polls; sd.polls_per_image = 1; sd.rate = rate; sd.seed = seed; sd.photons = photons;
    r = spkr_simulate(&sd, polls, s);
    if (r == SPKR_OK && (r = spkr_sim_init(&sim, &sd)) != SPKR_OK) spkr_stream_free(s);
    if (r == SPKR_OK) {
        spkr_sim_ground_truth(&sim, key, gt);
        spkr_sim_free(&sim);
    }
    free(ims);
    return r;
}
/* simulate_sequence at white 0.6 without photon noise. */
static spkr_result simulate_per_poll(const float *seq, int w, int h, int polls, uint64_t seed, int key, spkr_stream *s,
                                     float *gt) {
    return simulate_sequence(seq, w, h, polls, seed, 0.6f, 0.0f, key, s, gt);
}
/* `polls` images of w x h into seq: an s x s object (obj, sampled
   bilinearly) at (ox + vx p, oy + vy p) in image p over the still bg. */
static void object_over_still(float *seq, int w, int h, int polls, const float *bg, const float *obj, int s, double ox,
                              double oy, double vx, double vy) {
    int p, x, y;
    for (p = 0; p < polls; p++) {
        float *im = seq + (size_t)p * w * h;
        double px = ox + vx * p, py = oy + vy * p;
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                double lx = x - px, ly = y - py;
                im[(size_t)y * w + x] = lx >= 0 && ly >= 0 && lx < s - 1 && ly < s - 1 ? ps_sample(obj, s, s, lx, ly)
                                                                                    : bg[(size_t)y * w + x];
            }
    }
}
/* The spikes of a still image `img` (iw x ih) panned under a w x h sensor at
   (vx, vy) px per poll (the simulator's motion), white `rate`, `photons` per
   threshold (0: none), seed 2026. */
static spkr_result simulate_pan(const float *img, int iw, int ih, int w, int h, double vx, double vy, float rate,
                                float photons, int polls, spkr_stream *s) {
    spkr_image im;
    spkr_sim_desc sd;
    im.width = iw; im.height = ih; im.pixels = img;
    memset(&sd, 0, sizeof(sd));
    sd.images = &im; sd.image_count = 1; sd.width = w; sd.height = h;
    sd.motion.vx = vx; sd.motion.vy = vy; sd.rate = rate; sd.photons = photons; sd.seed = 2026;
    return spkr_simulate(&sd, polls, s);
}
/* PSNR of n rates (white 0.6) against gray levels, as the tool writes them (8 bits). */
static double rates_psnr(const float *rate, const float *gt, size_t n) {
    uint8_t *g8 = (uint8_t *)malloc(n);
    float *g = (float *)malloc(n * sizeof(float));
    double r = -1.0;
    size_t k;
    if (g8 && g) {
        spkr_rate_to_gray(rate, n, 0.6f, g8);
        for (k = 0; k < n; k++) g[k] = g8[k];
        r = spkr_psnr(g, gt, n);
    }
    free(g8);
    free(g);
    return r;
}
static double ps_psnr(const float *rate, const float *gt) { return rates_psnr(rate, gt, (size_t)PS_W * PS_H); }
static void partly_static_frame(void) {
    static float bg[PS_W * PS_H], obj[PS_OBJ * PS_OBJ], on[PS_W * PS_H], off[PS_W * PS_H], other[PS_W * PS_H];
    static float gt[PS_W * PS_H];
    float *seq = (float *)malloc(sizeof(float) * PS_W * PS_H * PS_POLLS);
    spkr_stream s;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st_on, st_off, st;
    int key = PS_KEY, k;
    double p_on, p_off;
    REQUIRE(seq != NULL);
    spkr_sim_test_scene(PS_W, PS_H, bg);
    for (k = 0; k < PS_OBJ * PS_OBJ; k++) obj[k] = ((k % PS_OBJ) / 6 + (k / PS_OBJ) / 6) % 2 ? 225.0f : 30.0f; /* a checkerboard */
    object_over_still(seq, PS_W, PS_H, PS_POLLS, bg, obj, PS_OBJ, 70, 50, 0.4, 0.2);
    REQUIRE_OK_ELSE(simulate_per_poll(seq, PS_W, PS_H, PS_POLLS, 7, PS_KEY, &s, gt), free(seq));
    free(seq);
    d.workers = 1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, on, &st_on), spkr_stream_free(&s));
    CHECKF(st_on.pixels_static > 0 && st_on.pixels_static < PS_W * PS_H && st_on.moving_parts == 1,
           "pixels_static %d, moving_parts %d", st_on.pixels_static, st_on.moving_parts);
    CHECK(st_on.is_static == 0);
    d.workers = 2;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, other, &st), spkr_stream_free(&s));
    CHECK(memcmp(on, other, sizeof(on)) == 0 && st.pixels_static == st_on.pixels_static);
    spkr__debug_general_paths = 1; /* the still part sampled along its trajectories, which are zero there */
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, other, &st), (spkr__debug_general_paths = 0, spkr_stream_free(&s)));
    spkr__debug_general_paths = 0;
    CHECK(memcmp(on, other, sizeof(on)) == 0);
    d.mahtf.static_regions = -1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, off, &st_off), spkr_stream_free(&s));
    CHECK(st_off.pixels_static == 0 && st_off.moving_parts == 0);
    p_on = ps_psnr(on, gt);
    p_off = ps_psnr(off, gt);
    d.mahtf.static_regions = 0;
    d.mahtf.force_full = 1;
    d.mahtf.no_refine = 1;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, other, &st), spkr_stream_free(&s));
    if (getenv("SPKR_TEST_VERBOSE"))
        fprintf(stderr, "  regions on %.2f dB, off %.2f, whole frame %.2f\n", p_on, p_off, ps_psnr(other, gt));
    /* measured: 31.59 dB on, 28.02 off (the object is 1.4% of the frame: the global test calls the frame
       static), 31.43 with every flow of the whole frame (no shortcut, no refinement) */
    CHECKF(p_on >= p_off + 1.0, "regions on %.2f dB, off %.2f dB", p_on, p_off);
    CHECKF(p_on >= ps_psnr(other, gt) - 0.1, "regions on %.2f dB, whole frame %.2f dB", p_on, ps_psnr(other, gt));
    spkr_stream_free(&s);
}

/* The decision map (spkr_recon_decision_map) of poll `key` made with desc d
   (its size taken from the stream), the frame into rate: *before is the map's
   result before any frame; returns the result after the frame. */
static spkr_result map_of_poll(const spkr_stream *s, spkr_recon_desc d, int key, float *rate, uint8_t *rgb,
                               spkr_recon_stats *st, spkr_result *before) {
    spkr_recon r;
    spkr_result res;
    int t = 0;
    d.width = s->width;
    d.height = s->height;
    if ((res = spkr_recon_init(&r, &d)) != SPKR_OK) return res;
    *before = spkr_recon_decision_map(&r, rgb);
    while (res == SPKR_OK && spkr_recon_ready(&r, key) == SPKR_ERROR_NOT_READY)
        res = t < s->frames ? spkr_recon_push(&r, s->bits + (size_t)t++ * s->frame_bytes) : spkr_recon_finish(&r);
    if (res == SPKR_OK) res = spkr_recon_frame(&r, key, rate);
    *st = r.stats;
    if (res == SPKR_OK) res = spkr_recon_decision_map(&r, rgb);
    spkr_recon_free(&r);
    return res;
}
/* The same of poll FS_KEY with a method's fs_desc. */
static spkr_result map_of_key(const spkr_stream *s, fs_method method, uint8_t *rgb, spkr_recon_stats *st,
                              spkr_result *before) {
    static float rate[N_PIX];
    return map_of_poll(s, fs_desc(method), FS_KEY, rate, rgb, st, before);
}

/* The still ground of a partly static frame takes the plain average of its
   taps, as a static frame of balanced does: away from the object, the frame
   equals the one the static shortcut makes of the same scene with the
   object held still, bit for bit (the denoising is off: its noise level is
   calibrated on the whole frame). That static frame fitted (static_average
   -1) differs there. In fast too, whose static frames are fitted: its
   ground is the averaged static frame's (static_average 1). The object
   (24 px) passes over [70, 142) x [50, 98) in its 121 polls; the part at
   poll 60 is within [48, 160) x [32, 112) (tiles of 16 px, one more each
   side); the pixels compared are outside both. The fit's box passes run on
   what the part reads (spkr__ltf_region): the frame is that of the passes
   on the whole frame, up to their rounding. */
static void partly_static_ground(void) {
    static float bg[PS_W * PS_H], obj[PS_OBJ * PS_OBJ], moving[PS_W * PS_H], still[PS_W * PS_H], fitted[PS_W * PS_H];
    static float fast_moving[PS_W * PS_H], fast_still[PS_W * PS_H], part_only[PS_W * PS_H], gt[PS_W * PS_H];
    float *seq = (float *)malloc(sizeof(float) * PS_W * PS_H * PS_POLLS);
    spkr_stream s_moving, s_still;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st_moving, st_still, st_fast, st;
    int key = PS_KEY, k, x, y, compared = 0, equal = 0, differ = 0, fast_equal = 0, pass;
    REQUIRE(seq != NULL);
    spkr_sim_test_scene(PS_W, PS_H, bg);
    for (k = 0; k < PS_OBJ * PS_OBJ; k++) obj[k] = ((k % PS_OBJ) / 6 + (k / PS_OBJ) / 6) % 2 ? 225.0f : 30.0f;
    object_over_still(seq, PS_W, PS_H, PS_POLLS, bg, obj, PS_OBJ, 70, 50, 0.4, 0.2);
    REQUIRE_OK_ELSE(simulate_per_poll(seq, PS_W, PS_H, PS_POLLS, 7, PS_KEY, &s_moving, gt), free(seq));
    object_over_still(seq, PS_W, PS_H, PS_POLLS, bg, obj, PS_OBJ, 70, 50, 0.0, 0.0);
    REQUIRE_OK_ELSE(simulate_per_poll(seq, PS_W, PS_H, PS_POLLS, 7, PS_KEY, &s_still, gt),
                    (free(seq), spkr_stream_free(&s_moving)));
    free(seq);
    d.workers = 1;
    d.mahtf.denoise = -1.0f;
    REQUIRE_OK_ELSE(stream_polls(&s_moving, &d, &key, 1, moving, &st_moving),
                    (spkr_stream_free(&s_moving), spkr_stream_free(&s_still)));
    REQUIRE_OK_ELSE(stream_polls(&s_still, &d, &key, 1, still, &st_still),
                    (spkr_stream_free(&s_moving), spkr_stream_free(&s_still)));
    /* the fit's box passes on the whole frame, not on what the part reads: the same boxes, summed
       from another first row (rounding apart); also with an occlusion check so tight (0.1 noise
       deviations) that most masks are fractional, so that every mask's box counts */
    for (pass = 0; pass < 2; pass++) {
        float worst;
        spkr_recon_desc dp = d;
        if (pass == 1) dp.mahtf.occlusion = 0.1f;
        REQUIRE_OK_ELSE(stream_polls(&s_moving, &dp, &key, 1, part_only, &st),
                        (spkr_stream_free(&s_moving), spkr_stream_free(&s_still)));
        spkr__debug_general_paths = 4;
        REQUIRE_OK_ELSE(stream_polls(&s_moving, &dp, &key, 1, fitted, &st),
                        (spkr__debug_general_paths = 0, spkr_stream_free(&s_moving), spkr_stream_free(&s_still)));
        spkr__debug_general_paths = 0;
        worst = largest_change(fitted, part_only, (size_t)PS_W * PS_H);
        if (getenv("SPKR_TEST_VERBOSE"))
            fprintf(stderr, "  box passes on the part against the whole frame, occlusion %g: %g spikes/poll apart\n",
                    pass ? 0.1 : 3.0, (double)worst);
        CHECKF(worst <= 1e-6f, "box passes on the part against the whole frame: %g spikes/poll apart", (double)worst);
    }
    d.mahtf.static_average = -1; /* the static frame fitted: the comparison below tells fitted from plain */
    REQUIRE_OK_ELSE(stream_polls(&s_still, &d, &key, 1, fitted, &st),
                    (spkr_stream_free(&s_moving), spkr_stream_free(&s_still)));
    CHECK(st.is_static == 1);
    d.preset = SPKR_PRESET_FAST; /* fast fits its static frames, but not the still ground of a partly static one */
    d.mahtf.static_average = 0;
    REQUIRE_OK_ELSE(stream_polls(&s_moving, &d, &key, 1, fast_moving, &st_fast),
                    (spkr_stream_free(&s_moving), spkr_stream_free(&s_still)));
    d.mahtf.static_average = 1;
    REQUIRE_OK_ELSE(stream_polls(&s_still, &d, &key, 1, fast_still, &st),
                    (spkr_stream_free(&s_moving), spkr_stream_free(&s_still)));
    CHECKF(st_moving.pixels_static > 0 && !st_moving.is_static, "moving: pixels_static %d, static %d",
           st_moving.pixels_static, st_moving.is_static);
    CHECKF(PS_W * PS_H - st_moving.pixels_static <= (160 - 48) * (112 - 32), "a part of %d px",
           PS_W * PS_H - st_moving.pixels_static);
    CHECK(st_still.is_static == 1);
    for (y = 0; y < PS_H; y++)
        for (x = 0; x < PS_W; x++) {
            size_t z = (size_t)y * PS_W + x;
            if (x >= 48 && x < 160 && y >= 32 && y < 112) continue;
            compared++;
            equal += moving[z] == still[z];
            differ += fitted[z] != still[z];
            fast_equal += fast_moving[z] == fast_still[z];
        }
    if (getenv("SPKR_TEST_VERBOSE"))
        fprintf(stderr, "  ground: %d of %d pixels as the static frame's, %d differ with fitted weights\n", equal, compared,
                differ);
    CHECKF(equal == compared, "%d of %d ground pixels as the static frame's", equal, compared);
    CHECKF(differ > compared / 2, "fitted weights: %d of %d ground pixels differ", differ, compared);
    { /* the decision map: the ground gray (the plain average), fitted weights (yellow) in the part only */
        static uint8_t rgb[3 * PS_W * PS_H];
        spkr_recon_desc dm = fs_desc(FS_MAHTF);
        int yellow_out = 0, yellow_in = 0;
        spkr_result res, before;
        dm.workers = 1;
        res = map_of_poll(&s_moving, dm, key, part_only, rgb, &st, &before);
        CHECK_OK(res);
        for (y = 0; res == SPKR_OK && y < PS_H; y++)
            for (x = 0; x < PS_W; x++) {
                const uint8_t *o = rgb + 3 * ((size_t)y * PS_W + x);
                int yellow = (o[0] == 235 || o[0] == 117) && (o[1] == 200 || o[1] == 100) && (o[2] == 20 || o[2] == 10);
                if (x >= 48 && x < 160 && y >= 32 && y < 112) yellow_in += yellow;
                else yellow_out += yellow;
            }
        CHECKF(yellow_out == 0 && yellow_in > 0, "decision map: %d fitted pixels on the ground, %d in the part", yellow_out,
               yellow_in);
    }
    CHECKF(st_fast.pixels_static > 0 && !st_fast.is_static, "fast: pixels_static %d", st_fast.pixels_static);
    CHECKF(fast_equal == compared, "fast: %d of %d ground pixels as the averaged static frame's", fast_equal, compared);
    spkr_stream_free(&s_moving);
    spkr_stream_free(&s_still);
}

/* The scene of `build/bench --regions`: a 64x64 object (the test scene,
   inverted) moving (0.5, 0.25) px per poll over the still test scene,
   400x250, fast preset, 6 keys. Each key moves in part only, and the part
   is about the object's path: the flow spreads the object's motion over the
   still ground around it, which the zero-motion check of spkr__moving_part
   leaves out. The static test's flow keeps the TV-like prior (with the
   flow's flat-region prior, flat_epsilon 0.1, set here to show it, the
   spread was wider: before that check, bench 8 of 30 frames in part
   against 23). */
static void partly_static_object(void) {
    enum { W = 400, H = 250, POLLS = 121, S = 64, KEYS = 6 };
    static float bg[W * H], obj[S * S], gt[W * H];
    static const int keys[KEYS] = {45, 51, 57, 63, 69, 75};
    float *seq = (float *)malloc(sizeof(float) * W * H * POLLS), *out = (float *)malloc(sizeof(float) * W * H * KEYS);
    spkr_stream s;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st[KEYS];
    int k, flat, parts[2] = {0, 0}, largest[2] = {0, 0};
    REQUIRE_ELSE(seq && out, (free(seq), free(out)));
    spkr_sim_test_scene(W, H, bg);
    spkr_sim_test_scene(S, S, obj);
    for (k = 0; k < S * S; k++) obj[k] = 255.0f - obj[k];
    object_over_still(seq, W, H, POLLS, bg, obj, S, 60, 80, 0.5, 0.25);
    REQUIRE_OK_ELSE(simulate_per_poll(seq, W, H, POLLS, 2026, keys[0], &s, gt), (free(seq), free(out)));
    free(seq);
    d.preset = SPKR_PRESET_FAST;
    for (flat = 0; flat < 2; flat++) {
        d.mahtf.flow.flat_epsilon = flat ? 0.1f : 0.0f;
        REQUIRE_OK_ELSE(stream_polls(&s, &d, keys, KEYS, out, st), (free(out), spkr_stream_free(&s)));
        for (k = 0; k < KEYS; k++) {
            parts[flat] += st[k].pixels_static > 0 && !st[k].is_static;
            if (st[k].pixels_static > 0 && W * H - st[k].pixels_static > largest[flat]) largest[flat] = W * H - st[k].pixels_static;
        }
    }
    if (getenv("SPKR_TEST_VERBOSE"))
        fprintf(stderr, "  keys in part: %d of %d, largest part %d px (static test with the flat-region prior: %d, %d px)\n",
                parts[0], KEYS, largest[0], parts[1], largest[1]);
    CHECKF(parts[0] == KEYS, "%d of %d keys in part", parts[0], KEYS);
    /* The object's path over the static test's span (16 polls: 72x68 px) covers at most 6x6 tiles
       of 16 px, and the part adds one tile on each side: 8x8 tiles. Measured 10752-14336 px; without
       the zero-motion check, the motion the flow spreads around the object made it 21-37 thousand. */
    CHECKF(largest[0] <= 8 * 8 * 16 * 16, "largest part %d px", largest[0]);
    free(out);
    spkr_stream_free(&s);
}

/* The moving tiles as parts (spkr__tiles_parts) on a 25 x 16 grid of a
   400 x 250 frame (the last column and row of tiles reach the frame's
   edge): two tiles far apart are two parts, in order of x0; closer than the
   gap g (or within the reach added to it) they are one, their bounding box
   (a gap of exactly g keeps them apart);
   runs on adjacent rows are one; the parts come in order of x0; more than
   SPKR__MAX_PARTS parts, or more runs than there is room for (3, and
   SPKR__MAX_RUNS on a 160 x 160 grid, every other tile), are one box. */
static int tp_run(spkr__mahtf *m, uint8_t *grid, int tw, int th, int g, spkr__rect *rects, const int *tiles, int n) {
    int i;
    memset(grid, 0, (size_t)tw * th);
    for (i = 0; i < n; i++) grid[tiles[2 * i + 1] * tw + tiles[2 * i]] = 2;
    return spkr__tiles_parts(m, grid, tw, th, g, rects, SPKR__MAX_RUNS);
}
static int rect_is(const spkr__rect *r, int x0, int y0, int x1, int y1) {
    return r->x0 == x0 && r->y0 == y0 && r->x1 == x1 && r->y1 == y1;
}
static void moving_tiles_parts(void) {
    enum { TW = 25, TH = 16, BIG = 160 };
    static spkr__mahtf m;
    static uint8_t grid[BIG * BIG];
    static spkr__rect rects[BIG * BIG];
    static const int far[] = {20, 12, 0, 0}, near[] = {5, 5, 9, 5}, apart[] = {5, 5, 12, 5}, rows[] = {3, 3, 4, 3, 4, 4};
    static const int nine[] = {0, 0, 6, 0, 12, 0, 18, 0, 24, 0, 0, 8, 6, 8, 12, 8, 18, 8};
    int n, x, y;
    memset(&m, 0, sizeof(m));
    m.width = 400; m.height = 250;
    n = tp_run(&m, grid, TW, TH, 32, rects, far, 2);
    CHECKF(n == 2 && rect_is(&rects[0], 0, 0, 32, 32) && rect_is(&rects[1], 304, 176, 352, 224),
           "far: %d parts, (%d %d %d %d)", n, rects[0].x0, rects[0].y0, rects[0].x1, rects[0].y1);
    n = tp_run(&m, grid, TW, TH, 32 + 400, rects, far, 2); /* a reach over the gap */
    CHECKF(n == 1 && rect_is(&rects[0], 0, 0, 352, 224), "far, reach: %d parts", n);
    n = tp_run(&m, grid, TW, TH, 32, rects, near, 2); /* parts [64, 112) and [128, 176): a gap of 16 */
    CHECKF(n == 1 && rect_is(&rects[0], 64, 64, 176, 112), "near: %d parts", n);
    n = tp_run(&m, grid, TW, TH, 32, rects, apart, 2); /* [64, 112) and [176, 224): a gap of 64 */
    CHECKF(n == 2 && rects[0].x1 == 112 && rects[1].x0 == 176, "apart: %d parts", n);
    n = tp_run(&m, grid, TW, TH, 65, rects, apart, 2); /* the gap under g */
    CHECKF(n == 1, "apart, g 65: %d parts", n);
    n = tp_run(&m, grid, TW, TH, 64, rects, apart, 2); /* a gap of g: apart */
    CHECKF(n == 2, "apart, g 64: %d parts", n);
    n = tp_run(&m, grid, TW, TH, 32, rects, rows, 3); /* a run of two tiles and one below: one part */
    CHECKF(n == 1 && rect_is(&rects[0], 32, 32, 96, 96), "rows: %d parts", n);
    n = tp_run(&m, grid, TW, TH, 32, rects, nine, 9); /* 10 parts: past SPKR__MAX_PARTS */
    CHECKF(SPKR__MAX_PARTS < 10 && n == 1 && rect_is(&rects[0], 0, 0, 400, 160), "ten apart: %d parts", n);
    n = tp_run(&m, grid, TW, TH, 32, rects, nine, 8); /* 8: as many as SPKR__MAX_PARTS */
    CHECKF(n == 8, "eight apart: %d parts", n);
    for (x = 1; x < n; x++) CHECKF(rects[x - 1].x0 <= rects[x].x0, "eight apart: part %d at x %d after %d", x, rects[x].x0, rects[x - 1].x0);
    n = tp_run(&m, grid, TW, TH, 32, rects, NULL, 0);
    CHECK(n == 0);
    n = tp_run(&m, grid, TW, TH, 32, rects, nine, 5); /* 5 parts apart in row 0 */
    CHECKF(n == 5, "five apart: %d parts", n);
    n = spkr__tiles_parts(&m, grid, TW, TH, 32, rects, 3); /* room for 3 runs: one box */
    CHECKF(n == 1 && rect_is(&rects[0], 0, 0, 400, 32), "five apart, room for 3 runs: %d parts", n);
    m.width = BIG * 16; m.height = BIG * 16;
    memset(grid, 0, sizeof(grid));
    for (y = 0; y < BIG; y++)
        for (x = (y % 2); x < BIG; x += 2) grid[y * BIG + x] = 2; /* 12800 runs of one tile */
    n = spkr__tiles_parts(&m, grid, BIG, BIG, 0, rects, SPKR__MAX_RUNS); /* g 0: no two would merge */
    CHECKF(n == 1 && rect_is(&rects[0], 0, 0, BIG * 16, BIG * 16), "past SPKR__MAX_RUNS: %d parts", n);
}

/* Two small objects far apart (24x24 checkerboards, 320x200 test scene,
   moving (0.4, 0.2) and (-0.3, 0.25) px per poll): their parts are two
   (stats.pixels_static leaves less than their bounding box, which would
   pass half the frame), the same for 1 and 2 workers and with the still
   part sampled along its zero trajectories; the decision map outlines both
   and nothing midway, and both are fitted (its blocks' colours, not the
   still ground's gray); the PSNR is within 0.1 dB of the whole frame's
   every flow. Balanced, and quality, which refines the motion here (on
   the parts alone). */
static void two_moving_parts(void) {
    enum { W = 320, H = 200, POLLS = 121, KEY = 60, S = 24 };
    static float bg[W * H], obj[S * S], on[W * H], other[W * H], gt[W * H];
    static uint8_t rgb[3 * W * H];
    float *seq = (float *)malloc(sizeof(float) * W * H * POLLS);
    spkr_stream s;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st_on, st;
    spkr_result before;
    int key = KEY, k, x, y, pr;
    double p_on, p_all;
    REQUIRE(seq != NULL);
    spkr_sim_test_scene(W, H, bg);
    for (k = 0; k < S * S; k++) obj[k] = ((k % S) / 6 + (k / S) / 6) % 2 ? 225.0f : 30.0f;
    object_over_still(seq, W, H, POLLS, bg, obj, S, 40 - 0.4 * KEY, 30 - 0.2 * KEY, 0.4, 0.2); /* at (40, 30) at the key */
    for (k = 0; k < POLLS; k++) /* the second over the first's frames: at (250, 120) at the key */
        object_over_still(seq + (size_t)k * W * H, W, H, 1, seq + (size_t)k * W * H, obj, S, 250 - 0.3 * (k - KEY),
                          120 + 0.25 * (k - KEY), 0, 0);
    REQUIRE_OK_ELSE(simulate_per_poll(seq, W, H, POLLS, 11, KEY, &s, gt), free(seq));
    free(seq);
    for (pr = 0; pr < 2; pr++) { /* balanced; quality, which refines the motion here (on the parts) */
        spkr_recon_desc dp = d;
        int outline[3] = {0, 0, 0}, fitted[2] = {0, 0};
        dp.preset = pr ? SPKR_PRESET_QUALITY : SPKR_PRESET_BALANCED;
        dp.workers = 1;
        REQUIRE_OK_ELSE(stream_polls(&s, &dp, &key, 1, on, &st_on), spkr_stream_free(&s));
        /* the objects' bounding box at the key alone: (40, 30) to (274, 144) */
        CHECKF(st_on.pixels_static > 0 && W * H - st_on.pixels_static < 234 * 114 && st_on.moving_parts == 2,
               "pixels_static %d, moving_parts %d", st_on.pixels_static, st_on.moving_parts);
        CHECKF(st_on.refined == pr, "preset %d: refined %d", dp.preset, st_on.refined);
        dp.workers = 2;
        REQUIRE_OK_ELSE(stream_polls(&s, &dp, &key, 1, other, &st), spkr_stream_free(&s));
        CHECK(memcmp(on, other, sizeof(on)) == 0 && st.pixels_static == st_on.pixels_static);
        spkr__debug_general_paths = 1;
        REQUIRE_OK_ELSE(stream_polls(&s, &dp, &key, 1, other, &st), (spkr__debug_general_paths = 0, spkr_stream_free(&s)));
        spkr__debug_general_paths = 0;
        CHECK(memcmp(on, other, sizeof(on)) == 0);
        CHECK_OK(map_of_poll(&s, dp, KEY, other, rgb, &st, &before));
        for (y = 0; y < H; y++)
            for (x = 0; x < W; x++) { /* the outlines' colour near each object and midway between */
                const uint8_t *o = rgb + 3 * ((size_t)y * W + x);
                int where = x < 100 && y < 90 ? 0 : (x > 200 && y > 110 ? 1 : (x > 130 && x < 190 && y > 70 && y < 130 ? 2 : -1));
                if (where >= 0 && o[0] == 0 && o[1] == 200 && o[2] == 230) outline[where]++;
                if (where >= 0 && where < 2 && ((o[0] == 235 && o[1] == 200) || (o[0] == 117 && o[1] == 100) ||
                                                (o[0] == 210 && o[1] == 40) || (o[0] == 105 && o[1] == 20) ||
                                                (o[0] == 90 && o[1] == 150) || (o[0] == 45 && o[1] == 75)))
                    fitted[where]++; /* yellow, magenta, light blue (bright or dark): a block of the fit */
            }
        CHECKF(outline[0] > 0 && outline[1] > 0 && outline[2] == 0, "outline pixels %d, %d, midway %d", outline[0],
               outline[1], outline[2]);
        /* both parts fitted: weights fitted, fallen back or agreeing there, not the ground's gray */
        CHECKF(fitted[0] > 100 && fitted[1] > 100, "pixels not gray near the objects: %d, %d", fitted[0], fitted[1]);
        dp.mahtf.force_full = 1; /* every flow of the whole frame (and, in quality, its refinement) */
        dp.mahtf.no_refine = !pr;
        REQUIRE_OK_ELSE(stream_polls(&s, &dp, &key, 1, other, &st), spkr_stream_free(&s));
        p_on = rates_psnr(on, gt, (size_t)W * H);
        p_all = rates_psnr(other, gt, (size_t)W * H);
        if (getenv("SPKR_TEST_VERBOSE"))
            fprintf(stderr, "  preset %d: moving %d px of %d; parts %.2f dB, whole frame %.2f\n", dp.preset,
                    W * H - st_on.pixels_static, W * H, p_on, p_all);
        /* measured: balanced 12800 px moving, 30.16 dB against 30.22; quality 14080 px, 31.73 against
           31.70 (31.74 when its refinement ran on the whole frame; the checkerboards are a hard region:
           16-17 dB whatever flow aligns them, docs/mahtf.md "Known weaknesses") */
        CHECKF(p_on >= p_all - 0.1, "parts %.2f dB, whole frame %.2f dB", p_on, p_all);
    }
    spkr_stream_free(&s);
}

/* The other side of the zero-motion check (spkr__moving_part): a faint
   object, 32x32 px at 40 gray levels over the still test scene (256x160),
   moving (0.2, 0.1) px per poll, balanced preset. No pixel's residual
   without motion passes the static test's threshold, but the flow sees the
   object: the flow's part is kept, and every key moves in part (the check
   alone would leave the frame to the global test). */
static void partly_static_faint_object(void) {
    enum { W = 256, H = 160, POLLS = 121, S = 32, KEYS = 5 };
    static float bg[W * H], obj[S * S], gt[W * H];
    static const int keys[KEYS] = {40, 50, 60, 70, 80};
    float *seq = (float *)malloc(sizeof(float) * W * H * POLLS), *out = (float *)malloc(sizeof(float) * W * H * KEYS);
    spkr_stream s;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st[KEYS];
    int k, x, y, parts = 0;
    REQUIRE_ELSE(seq && out, (free(seq), free(out)));
    spkr_sim_test_scene(W, H, bg);
    for (y = 0; y < S; y++) /* the ground under the object's place at poll 60, 40 gray levels brighter (or darker) */
        for (x = 0; x < S; x++) {
            float b = bg[(60 + y) * W + 100 + x];
            obj[y * S + x] = b + 40.0f > 255.0f ? b - 40.0f : b + 40.0f;
        }
    object_over_still(seq, W, H, POLLS, bg, obj, S, 100 - 0.2 * 60, 60 - 0.1 * 60, 0.2, 0.1);
    REQUIRE_OK_ELSE(simulate_per_poll(seq, W, H, POLLS, 7, keys[0], &s, gt), (free(seq), free(out)));
    free(seq);
    REQUIRE_OK_ELSE(stream_polls(&s, &d, keys, KEYS, out, st), (free(out), spkr_stream_free(&s)));
    for (k = 0; k < KEYS; k++) parts += st[k].pixels_static > 0 && !st[k].is_static;
    if (getenv("SPKR_TEST_VERBOSE")) fprintf(stderr, "  keys in part: %d of %d\n", parts, KEYS);
    CHECKF(parts == KEYS, "%d of %d keys in part", parts, KEYS);
    free(out);
    spkr_stream_free(&s);
}

/* And where it must not apply: the benchmark's low-light scene (the test
   scene moving (0.4, 0.2) px per poll everywhere, white 0.1 spikes per
   poll), fast preset. The flow moves every tile; without motion most
   pixels differ by less than the threshold, which one spike of so dim a
   window sets high (2 q). The check then finds a small "part", and 24 of
   the benchmark's 30 frames lost 1.4 dB to it; with the flow's tiles over
   half the frame the check is not used, and no key moves in part. */
static void moving_everywhere_not_partial(void) {
    enum { W = 400, H = 250, POLLS = 121, KEYS = 4 };
    static const int keys[KEYS] = {45, 55, 65, 75};
    float *img = (float *)malloc(sizeof(float) * (W + 160) * (H + 120)), *out = (float *)malloc(sizeof(float) * W * H * KEYS);
    spkr_stream s;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    spkr_recon_stats st[KEYS];
    int k, parts = 0;
    REQUIRE_ELSE(img && out, (free(img), free(out)));
    spkr_sim_test_scene(W + 160, H + 120, img);
    REQUIRE_OK_ELSE(simulate_pan(img, W + 160, H + 120, W, H, 0.4, 0.2, 0.1f, 0.0f, POLLS, &s), (free(img), free(out)));
    free(img);
    d.preset = SPKR_PRESET_FAST;
    d.white_rate = 0.1f;
    REQUIRE_OK_ELSE(stream_polls(&s, &d, keys, KEYS, out, st), (free(out), spkr_stream_free(&s)));
    for (k = 0; k < KEYS; k++) parts += st[k].pixels_static > 0;
    if (getenv("SPKR_TEST_VERBOSE")) fprintf(stderr, "  keys in part: %d of %d\n", parts, KEYS);
    CHECKF(parts == 0, "%d of %d keys in part", parts, KEYS);
    free(out);
    spkr_stream_free(&s);
}

/* The denoising stage calibrates the noise model on each frame
   (spkr__mahtf_denoise): 200x125, balanced, keys 50, 60, 70.
   - A smooth scene (two slow sinusoids) moving (0.2, 0.1) px per poll: the
     model reads low (the taps share the error of sampling along the
     trajectories), the calibration reads 2 (the cap) and the frames gain
     2.2 dB (measured 46.19 dB on average; 44.03 with the model as it is).
   - The same scene still: the model is right (1.00; 52.81 dB).
   - The test scene still, whose dense detail fills the flattest boxes: the
     5th percentile still reads 1.00 (the 10th read 1.42 and lost 0.8 dB).
   - Fine texture (a 5 px grating) moving: at most the cap.
   - Off with `denoise` < 0: 0; the fast preset calibrates as well (2). */
static double smooth_sinusoids(double x, double y) { return 128.0 + 60.0 * sin(0.05 * x + 0.03 * y) + 40.0 * sin(0.04 * y - 0.02 * x); }
static double fine_grating(double x, double y) { return 128.0 + 70.0 * sin(1.3 * x) * sin(1.1 * y); }
static void denoise_calibration(void) {
    enum { W = 200, H = 125, IW = W + 80, IH = H + 60, POLLS = 121, KEYS = 3, CASES = 6 };
    typedef struct { double (*scene)(double, double); double vx; int preset; float denoise; } cal_case;
    static const cal_case cases[CASES] = {
        {smooth_sinusoids, 0.2, SPKR_PRESET_BALANCED, 0.0f}, {smooth_sinusoids, 0.0, SPKR_PRESET_BALANCED, 0.0f},
        {NULL, 0.0, SPKR_PRESET_BALANCED, 0.0f},              {fine_grating, 0.2, SPKR_PRESET_BALANCED, 0.0f},
        {smooth_sinusoids, 0.2, SPKR_PRESET_BALANCED, -1.0f}, {smooth_sinusoids, 0.2, SPKR_PRESET_FAST, 0.0f},
    };
    static const int keys[KEYS] = {50, 60, 70};
    static float img[IW * IH], gt[W * H];
    float *out = (float *)malloc(sizeof(float) * W * H * KEYS);
    int ci, k, x, y;
    REQUIRE(out != NULL);
    for (ci = 0; ci < CASES; ci++) {
        const cal_case *c = &cases[ci];
        spkr_stream s;
        spkr_sim_desc sd;
        spkr_sim sim;
        spkr_image im;
        spkr_recon_desc d = fs_desc(FS_MAHTF);
        spkr_recon_stats st[KEYS];
        double psnr = 0.0, lo = 9.0, hi = -1.0;
        if (c->scene) for (y = 0; y < IH; y++) for (x = 0; x < IW; x++) img[y * IW + x] = (float)c->scene(x, y);
        else spkr_sim_test_scene(IW, IH, img);
        REQUIRE_OK_ELSE(simulate_pan(img, IW, IH, W, H, c->vx, c->vx / 2, 0.6f, 0.0f, POLLS, &s), free(out));
        d.preset = c->preset;
        d.mahtf.denoise = c->denoise;
        REQUIRE_OK_ELSE(stream_polls(&s, &d, keys, KEYS, out, st), (free(out), spkr_stream_free(&s)));
        im.width = IW; im.height = IH; im.pixels = img; /* the truth of each key */
        memset(&sd, 0, sizeof(sd));
        sd.images = &im; sd.image_count = 1; sd.width = W; sd.height = H; sd.motion.vx = c->vx; sd.motion.vy = c->vx / 2;
        sd.rate = 0.6f; sd.seed = 2026;
        REQUIRE_OK_ELSE(spkr_sim_init(&sim, &sd), (free(out), spkr_stream_free(&s)));
        for (k = 0; k < KEYS; k++) {
            spkr_sim_ground_truth(&sim, keys[k], gt);
            psnr += rates_psnr(out + (size_t)k * W * H, gt, (size_t)W * H) / KEYS;
            lo = st[k].noise_scale < lo ? st[k].noise_scale : lo;
            hi = st[k].noise_scale > hi ? st[k].noise_scale : hi;
        }
        spkr_sim_free(&sim);
        spkr_stream_free(&s);
        if (getenv("SPKR_TEST_VERBOSE")) fprintf(stderr, "  case %d: noise_scale %.3f..%.3f, %.2f dB\n", ci, lo, hi, psnr);
        if (ci == 0) {
            CHECKF(lo >= 1.9, "smooth moving: noise_scale %.3f", lo);
            CHECKF(psnr >= 45.2, "smooth moving: %.2f dB", psnr);
        } else if (ci == 1 || ci == 2) {
            CHECKF(lo >= 1.0 && hi <= 1.1, "still (case %d): noise_scale %.3f..%.3f", ci, lo, hi);
        } else if (ci == 3) {
            CHECKF(lo >= 1.0 && hi <= 2.0, "fine grating: noise_scale %.3f..%.3f", lo, hi);
        } else if (ci == 4) {
            CHECKF(lo == 0.0 && hi == 0.0, "no denoising: noise_scale %.3f..%.3f", lo, hi);
        } else {
            CHECKF(lo >= 1.9, "fast, smooth moving: noise_scale %.3f", lo);
        }
    }
    free(out);
}

/* Partly static frames at the edges of the image and at odd sizes: a 10x10
   checkerboard moving slowly over the still test scene (one image per poll),
   starting in a corner or at an edge, in frames from 17x250 to 400x250;
   poll 60, balanced preset. Every frame gives the same bytes with 1 and 2
   workers and with the still parts sampled along their zero trajectories;
   a frame that moved in part only is within 0.5 dB of the whole frame's
   every flow (force_full, no_refine). Before the part's pyramid followed
   its own size, the object in the bottom-right corner of 400x250 lost 3 dB
   (the coarse levels of a 48x42 part are a few pixels). */
static void partly_static_edges(void) {
    typedef struct { int w, h; double x, y, vx, vy; } edge_case;
    static const edge_case cases[] = {
        {400, 250, 390, 240, -0.1, -0.05}, {400, 250, 0, 0, 0.1, 0.05},  {400, 250, 388, 125, 0.15, 0.0},
        {400, 250, 200, -10, 0.0, 0.2},     {131, 67, 119, 33, 0.15, 0.0}, {17, 250, 7, 240, -0.1, -0.05},
        {200, 33, 1, 22, 0.5, -0.2},        {100, 31, 0, 0, 0.1, 0.05},
    };
    enum { POLLS = 121, KEY = 60, OBJ = 10 };
    int ci, partial = 0, key = KEY;
    for (ci = 0; ci < (int)(sizeof(cases) / sizeof(cases[0])); ci++) {
        const edge_case *e = &cases[ci];
        size_t n = (size_t)e->w * (size_t)e->h;
        float *bg = (float *)malloc(n * sizeof(float)), *seq = (float *)malloc(n * sizeof(float) * POLLS);
        float *gt = (float *)malloc(n * sizeof(float)), *out = (float *)malloc(6 * n * sizeof(float));
        spkr_recon_desc d = fs_desc(FS_MAHTF);
        spkr_recon_stats st[4];
        spkr_stream s;
        int p, x, y, ok, geo;
        REQUIRE_ELSE(bg && seq && gt && out, (free(bg), free(seq), free(gt), free(out)));
        spkr_sim_test_scene(e->w, e->h, bg);
        for (p = 0; p < POLLS; p++) {
            float *im = seq + (size_t)p * n;
            double ox = e->x + e->vx * (p - KEY), oy = e->y + e->vy * (p - KEY);
            for (y = 0; y < e->h; y++)
                for (x = 0; x < e->w; x++) {
                    double lx = x - ox, ly = y - oy;
                    im[(size_t)y * e->w + x] = lx >= 0 && ly >= 0 && lx < OBJ && ly < OBJ
                                                   ? ((((int)lx / 3 + (int)ly / 3) % 2) ? 230.0f : 20.0f)
                                                   : bg[(size_t)y * e->w + x];
                }
        }
        ok = simulate_per_poll(seq, e->w, e->h, POLLS, 11u + (uint64_t)ci, KEY, &s, gt) == SPKR_OK;
        free(bg); free(seq);
        if (!ok) { free(gt); free(out); CHECKF(0, "%dx%d: simulation", e->w, e->h); return; }
        d.workers = 1;
        ok = stream_polls(&s, &d, &key, 1, out, &st[0]) == SPKR_OK;
        d.workers = 2;
        ok = ok && stream_polls(&s, &d, &key, 1, out + n, &st[1]) == SPKR_OK;
        spkr__debug_general_paths = 1;
        ok = ok && stream_polls(&s, &d, &key, 1, out + 2 * n, &st[2]) == SPKR_OK;
        spkr__debug_general_paths = 0;
        d.mahtf.force_full = 1;
        d.mahtf.no_refine = 1;
        ok = ok && stream_polls(&s, &d, &key, 1, out + 3 * n, &st[3]) == SPKR_OK;
        CHECKF(ok, "case %d (%dx%d): reconstruction failed", ci, e->w, e->h);
        if (ok) {
            CHECKF(memcmp(out, out + n, n * sizeof(float)) == 0, "case %d: 1 and 2 workers differ", ci);
            CHECKF(memcmp(out + n, out + 2 * n, n * sizeof(float)) == 0, "case %d: still parts differ", ci);
            if (st[0].pixels_static > 0 && !st[0].is_static) {
                double on = rates_psnr(out, gt, n), full = rates_psnr(out + 3 * n, gt, n);
                if (getenv("SPKR_TEST_VERBOSE"))
                    fprintf(stderr, "  %dx%d object at (%.0f, %.0f): %.2f dB, whole frame %.2f\n", e->w, e->h, e->x, e->y, on, full);
                CHECKF(on >= full - 0.5, "case %d (%dx%d): %.2f dB in part, %.2f whole frame", ci, e->w, e->h, on, full);
                partial++;
            }
        }
        /* the LTF's box passes on what the part reads against the whole frame's (SPKR_DEBUG switch 4),
           at the defaults and with 5 px blocks, an 11 px fitting window and an occlusion check so
           tight that most masks are fractional: the same boxes, rounding apart */
        for (geo = 0; ok && geo < 2; geo++) {
            spkr_recon_desc dg = fs_desc(FS_MAHTF);
            spkr_recon_stats sg;
            float worst;
            dg.workers = 1;
            if (geo) { dg.mahtf.block = 5; dg.mahtf.local_window = 11; dg.mahtf.occlusion = 0.1f; }
            ok = stream_polls(&s, &dg, &key, 1, out + 4 * n, &sg) == SPKR_OK;
            spkr__debug_general_paths = 4;
            ok = ok && stream_polls(&s, &dg, &key, 1, out + 5 * n, &st[3]) == SPKR_OK;
            spkr__debug_general_paths = 0;
            CHECKF(ok, "case %d (%dx%d): reconstruction failed", ci, e->w, e->h);
            worst = ok ? largest_change(out + 4 * n, out + 5 * n, n) : 0.0f;
            CHECKF(worst <= 1e-6f, "case %d (%dx%d), geometry %d: the part's box passes %g spikes/poll from the whole frame's",
                   ci, e->w, e->h, geo, (double)worst);
        }
        spkr_stream_free(&s);
        free(gt);
        free(out);
    }
    CHECKF(partial >= 6, "only %d of the frames moved in part", partial); /* measured: 7 of 8 */
}

/* A small fast object over still ground: a flat 16x16 square moving (2,
   0.5) px per poll over the still test scene (256x160, poll 60), so fast
   that the static test's flow (1/4 resolution) does not see it move. Its
   two ends over the quality preset's window (38 polls each side: 150 px
   apart) then make two parts with its place at the key between them, where
   both end frames show still ground: that place was read as still, the
   object averaged away with the ground behind it (quality: 30.50 dB against
   33.68 with every flow of the whole frame, the object's box 10.68 against
   14.14). The key's own coarse frame now marks where it differs from both
   ends; that joins the parts into one too large for this frame, which then
   moves everywhere (it was taken for static). Checked in balanced (one
   part) and quality: not static, within 1 dB of every flow of the whole
   frame (force_full, no_refine), the object's box within 1.5 dB. */
static void fast_object_at_key(void) {
    static float bg[PS_W * PS_H], obj[16 * 16], gt[PS_W * PS_H], on[PS_W * PS_H], whole[PS_W * PS_H];
    const int side = 16, key = PS_KEY;
    const double vx = 2.0, vy = 0.5, kx = 120.0, ky = 72.0; /* the object's top left at the key */
    float *seq = (float *)malloc(sizeof(float) * PS_W * PS_H * PS_POLLS);
    spkr_stream s;
    int preset, k;
    REQUIRE(seq != NULL);
    spkr_sim_test_scene(PS_W, PS_H, bg);
    for (k = 0; k < side * side; k++) obj[k] = 225.0f;
    object_over_still(seq, PS_W, PS_H, PS_POLLS, bg, obj, side, kx - vx * key, ky - vy * key, vx, vy);
    REQUIRE_OK_ELSE(simulate_per_poll(seq, PS_W, PS_H, PS_POLLS, 31u, key, &s, gt), free(seq));
    free(seq);
    for (preset = SPKR_PRESET_BALANCED; preset <= SPKR_PRESET_QUALITY; preset++) {
        spkr_recon_desc d = fs_desc(FS_MAHTF);
        spkr_recon_stats st, st_whole;
        double p_on, p_whole, box_on = 0.0, box_whole = 0.0;
        float box_gt[20 * 20], box_a[20 * 20], box_b[20 * 20];
        int x, y, nb = 0;
        d.preset = (spkr_preset)preset;
        REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, on, &st), spkr_stream_free(&s));
        d.mahtf.force_full = 1;
        d.mahtf.no_refine = 1;
        REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, whole, &st_whole), spkr_stream_free(&s));
        p_on = ps_psnr(on, gt);
        p_whole = ps_psnr(whole, gt);
        for (y = (int)ky - 2; y < (int)ky + side + 2; y++) /* the object's box at the key and 2 px around */
            for (x = (int)kx - 2; x < (int)kx + side + 2; x++, nb++) {
                box_gt[nb] = gt[y * PS_W + x];
                box_a[nb] = on[y * PS_W + x];
                box_b[nb] = whole[y * PS_W + x];
            }
        box_on = rates_psnr(box_a, box_gt, (size_t)nb);
        box_whole = rates_psnr(box_b, box_gt, (size_t)nb);
        if (getenv("SPKR_TEST_VERBOSE"))
            fprintf(stderr, "  %s: %.2f dB in %d parts (object box %.2f), every flow %.2f (%.2f)\n", spkr_preset_name(d.preset),
                    p_on, st.moving_parts, box_on, p_whole, box_whole);
        CHECKF(!st.is_static, "%s: taken for a static frame", spkr_preset_name(d.preset));
        CHECKF(p_on >= p_whole - 1.0, "%s: %.2f dB, every flow of the whole frame %.2f", spkr_preset_name(d.preset), p_on, p_whole);
        CHECKF(box_on >= box_whole - 1.5, "%s: the object's box %.2f dB, with every flow %.2f", spkr_preset_name(d.preset), box_on,
               box_whole);
    }
    spkr_stream_free(&s);
}

/* The light-matching test (spkr__light_ratio) on planes with known sums: a
   knot 10% brighter everywhere is matched (the aligned ratio returned), 1%
   is not (under 2%); the same 10% in a frame of few spikes (1,000 each:
   a standard error of 4.5%) is not, nor when only 10 pixels of 1,000 are
   aligned (their standard error); nor a change that only the aligned
   pixels show (the plain means agree: a poor flow), nor one where the two
   ratios disagree in sign; pixels the flow takes out of the frame or gives
   confidence 0.5 or less are left out of the aligned sums. Without a flow
   (the static test's) the plain ratio is returned when every quarter of
   the frame agrees, not when half the frame alone is brighter. */
static void light_ratio_test(void) {
    enum { W = 40, H = 25, N = W * H };
    static float key[N], knot[N], u[N], v[N], conf[N];
    int x, y;
    size_t z;
    float g;
    for (z = 0; z < N; z++) { key[z] = 100.0f; knot[z] = 110.0f; u[z] = v[z] = 0.0f; conf[z] = 1.0f; }
    g = spkr__light_ratio(key, knot, u, v, conf, W, H, 0.01f, 0.01f);
    CHECKF(fabsf(g - 1.1f) < 1e-5f, "a 10%% brighter knot: %f", g);
    g = spkr__light_ratio(key, knot, u, v, conf, W, H, 100.0f, 100.0f); /* 1,000 spikes per frame */
    CHECKF(g == 1.0f, "10%% within the noise of a dark frame: %f", g);
    for (z = 10; z < N; z++) conf[z] = 0.0f; /* 10 px aligned of 1,000: 1,000 spikes of 100,000 */
    g = spkr__light_ratio(key, knot, u, v, conf, W, H, 1.0f, 1.0f);
    CHECKF(g == 1.0f, "10%% on few aligned pixels: %f", g);
    for (z = 0; z < N; z++) conf[z] = 1.0f;
    g = spkr__light_ratio(key, knot, NULL, NULL, NULL, W, H, 0.01f, 0.01f); /* no flow: the plain ratio */
    CHECKF(fabsf(g - 1.1f) < 1e-5f, "no flow, a 10%% brighter knot: %f", g);
    for (z = 0; z < N; z++) knot[z] = (z % W) < W / 2 ? 120.0f : 100.0f; /* plain 1.10, its right half 1.00 */
    g = spkr__light_ratio(key, knot, NULL, NULL, NULL, W, H, 0.01f, 0.01f);
    CHECKF(g == 1.0f, "no flow, half the frame brighter: %f", g);
    for (z = 0; z < N; z++) knot[z] = 101.0f;
    g = spkr__light_ratio(key, knot, u, v, conf, W, H, 0.01f, 0.01f);
    CHECKF(g == 1.0f, "1%% brighter: %f", g);
    for (y = 0; y < H; y++) /* left half 110 and confident, right half 90 and not: plain 1.00, aligned 1.10 */
        for (x = 0; x < W; x++) {
            z = (size_t)y * W + x;
            knot[z] = x < W / 2 ? 110.0f : 90.0f;
            conf[z] = x < W / 2 ? 1.0f : 0.5f;
        }
    g = spkr__light_ratio(key, knot, u, v, conf, W, H, 0.01f, 0.01f);
    CHECKF(g == 1.0f, "aligned pixels alone brighter: %f", g);
    for (z = 0; z < N; z++) knot[z] = (z % W) < W / 2 ? 95.0f : 125.0f; /* plain 1.10, aligned 0.95 */
    g = spkr__light_ratio(key, knot, u, v, conf, W, H, 0.01f, 0.01f);
    CHECKF(g == 1.0f, "the two ratios disagree: %f", g);
    for (z = 0; z < N; z++) { /* the right half flows out of the frame: aligned = the left half's 1.10 */
        conf[z] = 1.0f;
        knot[z] = (z % W) < W / 2 ? 110.0f : 130.0f;
        u[z] = (z % W) < W / 2 ? 0.0f : (float)W;
    }
    g = spkr__light_ratio(key, knot, u, v, conf, W, H, 0.01f, 0.01f);
    CHECKF(fabsf(g - 1.1f) < 1e-5f, "out of the frame left out: %f", g);
}

/* A lamp's flicker (spkr_mahtf_desc.light_match): the test scene (256x160)
   at 80% of its gray levels, still or panning (0.3, 0.15) px per poll, under
   a constant light or one of 1 + 0.3 sin(2 pi (t - 60) / 200) (a 100 Hz
   lamp at 20 kHz, the key poll 60 where it changes fastest; for the still
   scene also an eighth of a period later, "off centre"), photon noise 40
   per threshold. The flow's constant brightness reads the knots' change of
   light (up to 9% over the balanced window, 26% over the quality one) as
   motion, and the LTF then averages misaligned taps; the still scene failed
   the static test and lost 5.6 dB in balanced and 10.6 in quality (28.90
   dB against 39.53 with zero motion given). Checked in both presets: under
   the flicker flows are solved again with the light matched, the still
   scene is static (its static test tried again at one light) and the
   panning one is not; the frame gains at least 2 dB (still) or 0.5 dB
   (panning) over light_match = -1, the still one is within 1 dB of zero
   motion given as a flow provider, and off centre in quality at least
   1.5 dB above it (a static frame under a changing light keeps fitted
   weights: the plain average of the taps, which zero motion given takes,
   is the window's light, not the key's; measured 35.26 against 32.32); the
   still scene with every flow (force_full) gains at least 3 dB too (every
   knot matched, and refined in quality); one worker gives the bytes of one
   per core. Under the constant light nothing is matched and the bytes are
   those of light_match = -1. */
static spkr_result zero_motion_flow(void *user, int64_t poll0, int64_t poll1, const float *i0, const float *i1, int width,
                                    int height, float *u, float *v, float *confidence) {
    (void)user; (void)poll0; (void)poll1; (void)i0; (void)i1; (void)confidence;
    memset(u, 0, sizeof(float) * (size_t)width * height);
    memset(v, 0, sizeof(float) * (size_t)width * height);
    return SPKR_OK;
}
static void light_change(void) {
    enum { BW = PS_W + 60, BH = PS_H + 40 };
    static float bg[BW * BH], gt[PS_W * PS_H], on[PS_W * PS_H], off[PS_W * PS_H], zero[PS_W * PS_H];
    const int key = PS_KEY;
    float *seq = (float *)malloc(sizeof(float) * PS_W * PS_H * PS_POLLS);
    int flicker, pan, preset, p, x, y;
    REQUIRE(seq != NULL);
    spkr_sim_test_scene(BW, BH, bg);
    for (pan = 0; pan <= 1; pan++)
        for (flicker = 0; flicker <= 2 - pan; flicker++) { /* 2: the key an eighth of a period after */
            spkr_stream s;
            for (p = 0; p < PS_POLLS; p++) {
                double phase = 6.283185307179586 * (p - key) / 200.0 + (flicker == 2 ? 0.7853981633974483 : 0.0);
                double light = 0.8 * (1.0 + (flicker ? 0.3 * sin(phase) : 0.0));
                for (y = 0; y < PS_H; y++)
                    for (x = 0; x < PS_W; x++)
                        seq[((size_t)p * PS_H + y) * PS_W + x] =
                            (float)(light * ps_sample(bg, BW, BH, x + (pan ? 0.3 * (p - key) + 30 : 30),
                                                      y + (pan ? 0.15 * (p - key) + 20 : 20)));
            }
            REQUIRE_OK_ELSE(simulate_sequence(seq, PS_W, PS_H, PS_POLLS, 41u, 0.6f, 40.0f, key, &s, gt), free(seq));
            for (preset = SPKR_PRESET_BALANCED; preset <= SPKR_PRESET_QUALITY; preset++) {
                spkr_recon_desc d = fs_desc(FS_MAHTF);
                spkr_recon_stats st, st_off, st_zero;
                double p_on, p_off, p_zero = 0.0;
                const char *name = spkr_preset_name((spkr_preset)preset);
                d.preset = (spkr_preset)preset;
                REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, on, &st), (spkr_stream_free(&s), free(seq)));
                d.mahtf.light_match = -1;
                REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, off, &st_off), (spkr_stream_free(&s), free(seq)));
                p_on = ps_psnr(on, gt);
                p_off = ps_psnr(off, gt);
                if (!pan) {
                    d.mahtf.light_match = 0;
                    d.mahtf.flow_fn = zero_motion_flow;
                    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, zero, &st_zero), (spkr_stream_free(&s), free(seq)));
                    p_zero = ps_psnr(zero, gt);
                }
                if (getenv("SPKR_TEST_VERBOSE"))
                    fprintf(stderr, "  %s, %s, %s: %.2f dB (%d flows solved again, %d flows), off %.2f (%d flows), zero motion %.2f\n",
                            pan ? "panning" : "still", flicker ? (flicker == 2 ? "flicker, off centre" : "flicker") : "constant light",
                            name, p_on, st.light_matched,
                            st.flows, p_off, st_off.flows, p_zero);
                CHECKF(st_off.light_matched == 0, "%s: matched with light_match -1", name);
                if (!flicker) {
                    CHECKF(st.light_matched == 0, "%s: %d flows matched under a constant light", name, st.light_matched);
                    CHECK(memcmp(on, off, sizeof(on)) == 0);
                    continue;
                }
                CHECKF(st.light_matched > 0, "%s: no flow solved again with the light matched", name);
                CHECKF(st.is_static == !pan, "%s: static %d", name, st.is_static);
                d.mahtf.light_match = 0;
                d.mahtf.flow_fn = NULL;
                d.workers = 1; /* the others ran with one worker per core */
                REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, off, &st_off), (spkr_stream_free(&s), free(seq)));
                CHECKF(memcmp(on, off, sizeof(on)) == 0 && st_off.light_matched == st.light_matched,
                       "%s: one worker gave other bytes", name);
                CHECKF(p_on >= p_off + (pan ? 0.5 : 2.0), "%s: %.2f dB, without the matching %.2f", name, p_on, p_off);
                if (!pan) CHECKF(p_on >= p_zero - 1.0, "%s: %.2f dB, zero motion given %.2f", name, p_on, p_zero);
                if (flicker == 2 && preset == SPKR_PRESET_QUALITY) /* fitted weights, not the plain average */
                    CHECKF(p_on >= p_zero + 1.5, "%s, off centre: %.2f dB, the static plain average %.2f", name, p_on, p_zero);
                if (!pan && flicker == 1) {
                    double p_ff, p_ff_off;
                    /* without the static test (force_full): every knot's flow, light matched, and refined */
                    d.mahtf.force_full = 1;
                    d.workers = 0;
                    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, off, &st_off), (spkr_stream_free(&s), free(seq)));
                    p_ff = ps_psnr(off, gt);
                    d.mahtf.light_match = -1;
                    REQUIRE_OK_ELSE(stream_polls(&s, &d, &key, 1, off, &st_off), (spkr_stream_free(&s), free(seq)));
                    p_ff_off = ps_psnr(off, gt);
                    if (getenv("SPKR_TEST_VERBOSE"))
                        fprintf(stderr, "    every flow (force_full): %.2f dB, without the matching %.2f\n", p_ff, p_ff_off);
                    CHECKF(p_ff >= p_ff_off + 3.0, "%s, every flow: %.2f dB, without the matching %.2f", name, p_ff, p_ff_off);
                }
            }
            spkr_stream_free(&s);
        }
    free(seq);
}

/* Random scenes from a fixed seed, for what no hand-made scene reaches: up to
   16 small objects, each moving its own way (most slowly, some up to 2 px
   per poll), over still ground (the test scene, random gray levels or a
   sinusoid); frames of 20x16 to 280x200, or (every other scene) 200x150 to
   320x200 with 4 to 16 small slow objects, so that frames move in several
   parts; white 0.2-0.8 spikes per poll, photon
   noise or none; every preset, STF, LTF and MAHTF, random filter options;
   a random key. Every frame gives rates in [0, 1], the same bytes with 1
   and 2 workers and with its still parts sampled along their zero
   trajectories (switch 1), and the same within 1e-6 spikes per poll with
   the LTF's passes of each part on the whole frame (switch 4) and, without
   the denoising, with the general blend of a static frame's plain average
   (switch 2: the blend rounds 1/nt, and the denoising's calibration, a
   quantile of a histogram, can turn that rounding into a step of 1e-5).
   Under ASan and UBSan (a scratch harness drawing scenes the same way,
   with the same comparisons) 600 frames of this version and 750 of the one before the
   key-frame check (spkr__moving_part), and 2,400 more of that one with
   fewer comparisons, gave no other difference and no report. */
static uint64_t random_scene_state;
static uint32_t random_scene_next(void) { /* xorshift64 */
    random_scene_state ^= random_scene_state << 13;
    random_scene_state ^= random_scene_state >> 7;
    random_scene_state ^= random_scene_state << 17;
    return (uint32_t)(random_scene_state >> 32);
}
static double random_scene_uniform(void) { return (double)(random_scene_next() >> 8) / 16777216.0; }
static int random_scene_int(int lo, int hi) { return lo + (int)(random_scene_next() % (uint32_t)(hi - lo + 1)); }
static void random_scene_options(spkr_recon_desc *d) {
    spkr_mahtf_desc *m = &d->mahtf;
    d->method = random_scene_uniform() < 0.8 ? SPKR_METHOD_MAHTF : (spkr_method)random_scene_int(SPKR_METHOD_STF, SPKR_METHOD_LTF);
    d->preset = (spkr_preset)random_scene_int(SPKR_PRESET_DEFAULT, SPKR_PRESET_COUNT - 1);
    if (random_scene_uniform() < 0.3) m->window = random_scene_int(8, 96);
    if (random_scene_uniform() < 0.2) m->ltf_interval = random_scene_int(2, 16);
    if (random_scene_uniform() < 0.2) m->stf_radius = random_scene_int(1, 10);
    if (random_scene_uniform() < 0.2) m->block = random_scene_int(1, 24);
    if (random_scene_uniform() < 0.2) m->local_window = random_scene_int(3, 41);
    if (random_scene_uniform() < 0.2) m->interp = (spkr_interp)random_scene_int(SPKR_INTERP_BILINEAR, SPKR_INTERP_BICUBIC);
    if (random_scene_uniform() < 0.2) m->refine = random_scene_uniform() < 0.5 ? 1 : -1;
    if (random_scene_uniform() < 0.15) m->static_threshold = (float)(0.1 + 2.0 * random_scene_uniform());
    if (random_scene_uniform() < 0.1) m->flow.levels = random_scene_int(1, 6);
    if (random_scene_uniform() < 0.1) m->flow.finest_level = random_scene_int(-1, 2);
    if (random_scene_uniform() < 0.1) m->prelim = (spkr_prelim)random_scene_int(SPKR_PRELIM_TFI, SPKR_PRELIM_SPIKES);
    if (random_scene_uniform() < 0.1) m->uniform_agreeing = -1;
    if (random_scene_uniform() < 0.1) m->static_average = random_scene_uniform() < 0.5 ? 1 : -1;
    if (random_scene_uniform() < 0.1) m->occlusion = -1.0f;
}
static void random_scenes(void) {
    enum { SCENES = 24, MAX_OBJECTS = 16 };
    int sc, in_parts = 0, several = 0, is_static = 0;
    random_scene_state = 0x9e3779b97f4a7c15ull;
    for (sc = 0; sc < SCENES; sc++) {
        const int many = sc % 2;
        int w = many ? random_scene_int(200, 320) : random_scene_int(20, 280);
        int h = many ? random_scene_int(150, 200) : random_scene_int(16, 200);
        int polls = random_scene_int(40, 130), objects = many ? random_scene_int(4, MAX_OBJECTS) : random_scene_int(0, 12);
        int ground = random_scene_int(0, 2), key, o, p, x, y, run, ok = 1;
        double ox[MAX_OBJECTS], oy[MAX_OBJECTS], vx[MAX_OBJECTS], vy[MAX_OBJECTS];
        float gray[MAX_OBJECTS][2], rate, photons;
        int side[MAX_OBJECTS];
        size_t n = (size_t)w * (size_t)h, k;
        float *bg = (float *)malloc(n * sizeof(float)), *seq = (float *)malloc(n * sizeof(float) * (size_t)polls);
        float *gt = (float *)malloc(n * sizeof(float)), *out = (float *)malloc(6 * n * sizeof(float));
        spkr_recon_desc d;
        spkr_recon_stats st;
        spkr_stream s;
        REQUIRE_ELSE(bg && seq && gt && out, (free(bg), free(seq), free(gt), free(out)));
        if (ground == 0) spkr_sim_test_scene(w, h, bg);
        for (k = 0; ground && k < n; k++)
            bg[k] = ground == 1 ? (float)(40.0 + 180.0 * random_scene_uniform())
                                : (float)(128.0 + 60.0 * sin(0.2 * (double)(k % (size_t)w)) * cos(0.15 * (double)(k / (size_t)w)));
        for (o = 0; o < objects; o++) {
            double speed = many ? 0.3 * random_scene_uniform()
                                : (random_scene_uniform() < 0.8 ? 0.5 : 2.0) * random_scene_uniform();
            double angle = 6.283185307 * random_scene_uniform();
            side[o] = many ? random_scene_int(4, 16) : random_scene_int(2, 24);
            ox[o] = random_scene_uniform() * w;
            oy[o] = random_scene_uniform() * h;
            vx[o] = speed * cos(angle);
            vy[o] = speed * sin(angle);
            gray[o][0] = (float)(255.0 * random_scene_uniform());
            gray[o][1] = (float)(255.0 * random_scene_uniform());
        }
        for (p = 0; p < polls; p++) { /* squares of 3 px checks, moving from their place at the middle poll */
            float *im = seq + (size_t)p * n;
            memcpy(im, bg, n * sizeof(float));
            for (o = 0; o < objects; o++) {
                double X = ox[o] + vx[o] * (p - polls / 2), Y = oy[o] + vy[o] * (p - polls / 2);
                for (y = (int)floor(Y); y < Y + side[o]; y++)
                    for (x = (int)floor(X); x < X + side[o]; x++)
                        if (x >= 0 && y >= 0 && x < w && y < h)
                            im[(size_t)y * w + x] = gray[o][((int)(x - X) / 3 + (int)(y - Y) / 3) & 1];
            }
        }
        rate = (float)(0.2 + 0.6 * random_scene_uniform());
        photons = random_scene_uniform() < 0.5 ? (float)(2.0 + 60.0 * random_scene_uniform()) : 0.0f;
        key = random_scene_int(0, polls - 1);
        memset(&d, 0, sizeof(d));
        random_scene_options(&d);
        d.white_rate = random_scene_uniform() < 0.7 ? rate : 0.0f; /* else estimated */
        ok = simulate_sequence(seq, w, h, polls, random_scene_next(), rate, photons, key, &s, gt) == SPKR_OK;
        free(bg);
        free(seq);
        if (!ok) { free(gt); free(out); CHECKF(0, "scene %d (%dx%d): simulation", sc, w, h); return; }
        for (run = 0; ok && run < 6; run++) { /* 1 worker, 2 workers, switches 1 and 4; without the denoising, 0 and 2 */
            static const int general[6] = {0, 0, 1, 4, 0, 2};
            const float *ref = run == 5 ? out + 4 * n : out;
            float worst;
            d.workers = run == 1 ? 2 : 1;
            if (run == 4) d.mahtf.denoise = -1.0f;
            spkr__debug_general_paths = general[run];
            ok = stream_polls(&s, &d, &key, 1, out + (size_t)run * n, run ? NULL : &st) == SPKR_OK;
            spkr__debug_general_paths = 0;
            CHECKF(ok, "scene %d (%dx%d, %s, %s), run %d: reconstruction failed", sc, w, h, spkr_method_name(d.method),
                   spkr_preset_name(d.preset), run);
            if (!ok) break;
            if (run == 0) {
                for (k = 0; k < n && out[k] >= 0.0f && out[k] <= 1.0f; k++) {}
                CHECKF(k == n, "scene %d: rate %g at pixel %zu (also NaN)", sc, k < n ? (double)out[k] : 0.0, k);
                in_parts += st.moving_parts > 0;
                several += st.moving_parts > 1;
                is_static += st.is_static;
                continue;
            }
            if (run == 4) continue; /* the reference of run 5 */
            worst = largest_change(ref, out + (size_t)run * n, n);
            if (run <= 2)
                CHECKF(memcmp(ref, out + (size_t)run * n, n * sizeof(float)) == 0,
                       "scene %d (%dx%d, %s, %s, %d parts): run %d differs by %g spikes per poll", sc, w, h,
                       spkr_method_name(d.method), spkr_preset_name(d.preset), st.moving_parts, run, (double)worst);
            else
                CHECKF(worst <= 1e-6f, "scene %d (%dx%d): switch %d moves a rate by %g spikes per poll", sc, w, h,
                       general[run], (double)worst);
        }
        spkr_stream_free(&s);
        free(gt);
        free(out);
    }
    if (getenv("SPKR_TEST_VERBOSE"))
        fprintf(stderr, "  %d scenes: %d moved in parts (%d in more than one), %d static\n", SCENES, in_parts, several, is_static);
    /* what the seed gives (measured: see SPKR_TEST_VERBOSE), so that the paths above were taken */
    CHECKF(in_parts >= 1 && several >= 1 && is_static >= 1, "%d scenes in parts, %d in several, %d static", in_parts, several,
           is_static);
}

/* Refused before a frame and for another method; on the constant scene most
   pixels are smoothed (bright: every box there is noise), on the static
   scene the border is blue (static shortcut) and no block has fitted
   weights (a static frame takes the plain average); the bright pixels are
   the stats' pixels_smoothed. */
static void decision_map(void) {
    static float tex[FS_TEX * FS_TEX], gt[N_PIX];
    static uint8_t rgb[3 * N_PIX];
    spkr_stream s;
    spkr_motion mo;
    spkr_recon_stats st;
    spkr_result before = SPKR_OK;
    size_t z, bright = 0;
    REQUIRE_OK(fs_make(FS_CONSTANT, tex, &s, gt, &mo));
    CHECK(map_of_key(&s, FS_STF, rgb, &st, &before) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK_OK(map_of_key(&s, FS_MAHTF, rgb, &st, &before));
    CHECK(before == SPKR_ERROR_INVALID_ARGUMENT);
    for (z = 0; z < N_PIX; z++) { /* the full-intensity colours: smoothed */
        const uint8_t *o = rgb + 3 * z;
        bright += (o[0] == 110 && o[1] == 110 && o[2] == 110) || (o[0] == 235 && o[1] == 200 && o[2] == 20) ||
                  (o[0] == 210 && o[1] == 40 && o[2] == 210) || (o[0] == 230 && o[1] == 40 && o[2] == 40) ||
                  (o[0] == 90 && o[1] == 150 && o[2] == 230);
    }
    CHECKF(bright > N_PIX / 2 && (int)bright <= st.pixels_smoothed, "constant scene: %zu bright pixels, %d smoothed",
           bright, st.pixels_smoothed);
    spkr_stream_free(&s);
    REQUIRE_OK(fs_make(FS_STATIC, tex, &s, gt, &mo));
    CHECK_OK(map_of_key(&s, FS_MAHTF, rgb, &st, &before));
    CHECK(st.is_static == 1 && rgb[0] == 0 && rgb[1] == 0 && rgb[2] == 230);
    CHECKF(st.blocks_adapted == 0, "static frame: %d blocks with fitted weights (the plain average has none)", st.blocks_adapted);
    spkr_stream_free(&s);
}

/* --- the gather's samplers ----------------------------------------------- */

/* The gather (spkr__gather_band, with its inline interior paths and, in SSE2
   builds, four lanes at once) gives spkr__prelim_bilinear's and
   spkr__prelim_bicubic's values bit for bit at every position, inside,
   near the border, and skipped beyond half a pixel outside (0). One poll
   with random codes and rates, random displacements of -3..3 px, one tap
   of weight 1 (so the aligned frame is the sample itself). */
static void gather_samplers(void) {
    enum { W = 23, H = 17 };
    static spkr__mahtf m;
    static float acc[W * H], wsum[W * H], ua[W * H], va[W * H], table[256];
    static uint8_t codes[W * H];
    spkr__gather_poll gp;
    spkr__gather_task task;
    uint32_t seed = 12345u;
    int interp, x, y, bad = 0, interior = 0, skipped = 0;
    size_t z;
    for (z = 0; z < 256; z++) { seed = seed * 1664525u + 1013904223u; table[z] = (float)(seed >> 8) / 16777216.0f; }
    for (z = 0; z < (size_t)W * H; z++) {
        seed = seed * 1664525u + 1013904223u;
        codes[z] = (uint8_t)(seed >> 24);
        seed = seed * 1664525u + 1013904223u;
        ua[z] = ((float)(seed >> 8) / 16777216.0f - 0.5f) * 6.0f;
        seed = seed * 1664525u + 1013904223u;
        va[z] = ((float)(seed >> 8) / 16777216.0f - 0.5f) * 6.0f;
    }
    for (interp = SPKR_INTERP_BILINEAR; interp <= SPKR_INTERP_BICUBIC; interp++) {
        memset(&m, 0, sizeof(m));
        m.width = W; m.height = H; m.kr = 0; m.acc[0] = acc; m.wsum[0] = wsum;
        m.d.interp = (spkr_interp)interp;
        memset(&gp, 0, sizeof(gp));
        gp.pf.c8 = codes; gp.pf.rate = table;
        gp.ntaps = 1; gp.tap[0] = 0; gp.w[0] = 1.0f;
        gp.ua = gp.ub = ua; gp.va = gp.vb = va; gp.frac = 0.0f;
        task.m = &m; task.npolls = 1; task.ilo = task.ihi = 0; task.bands = 1; task.polls = &gp;
        spkr__gather_band(&task, 0, 0);
        for (y = 0, z = 0; y < H; y++)
            for (x = 0; x < W; x++, z++) {
                float px = (float)x + ua[z], py = (float)y + va[z], want = 0.0f;
                if (px >= -0.5f && py >= -0.5f && px <= (float)W - 0.5f && py <= (float)H - 0.5f)
                    want = interp == SPKR_INTERP_BICUBIC ? spkr__prelim_bicubic(&gp.pf, W, H, px, py)
                                                         : spkr__prelim_bilinear(&gp.pf, W, H, px, py);
                else skipped++;
                interior += px >= 1.0f && py >= 1.0f && px < (float)(W - 2) && py < (float)(H - 2);
                if (memcmp(&acc[z], &want, sizeof(float)) != 0) bad++;
            }
    }
    CHECKF(bad == 0, "%d samples differ from the clamped samplers", bad);
    CHECK(interior > W * H && skipped > 0); /* both paths were taken */
}

/* --- the LTF weight fit (spkr__ltf_fit, eq. 19) ------------------------- */
/* mean_rr holds <r_j r_l> (r_j = A_0 - A_j) for j <= l in the order (1,1),
   (1,2), .., (1,nn), (2,2), ...; s0 is the key's noise variance. The
   covariance of the tap errors is C_00 = s0, C_0j = 0, C_jl = <r_j r_l> - s0,
   and alpha = (C + eta I)^-1 1 normalised to sum 1, eta = ridge * s0
   (+1e-14), negative weights clipped to 0. */

static int fit_sums_to_one(const float *alpha, int nt, double *sum) {
    int i, nonneg = 1;
    *sum = 0.0;
    for (i = 0; i < nt; i++) { *sum += alpha[i]; nonneg &= alpha[i] >= 0.0f; }
    return nonneg && fabs(*sum - 1.0) < 1e-6;
}

/* Identical taps: every tap's error independent with the key's variance, so
   <r_j r_j> = 2 s0 and <r_j r_l> = s0: C = s0 I, uniform weights. */
static void ltf_fit_identical_taps(void) {
    double rr[SPKR__MAHTF_MAX_PAIRS], sum;
    float alpha[SPKR__MAHTF_MAX_TAPS];
    int nn, j, l, p, i;
    for (nn = 1; nn <= 16; nn++) {
        const double s0 = 0.004;
        int ok;
        for (j = 1, p = 0; j <= nn; j++)
            for (l = j; l <= nn; l++) rr[p++] = j == l ? 2.0 * s0 : s0;
        ok = spkr__ltf_fit(rr, nn, s0, 10.0, alpha);
        CHECKF(ok == 1, "%d taps: fell back", nn + 1);
        CHECKF(fit_sums_to_one(alpha, nn + 1, &sum), "%d taps: sum %.9f", nn + 1, sum);
        for (i = 0; i <= nn; i++)
            CHECKF(fabs(alpha[i] - 1.0 / (nn + 1)) < 1e-6, "%d taps: alpha[%d] = %.9f, want %.9f", nn + 1, i, alpha[i],
                   1.0 / (nn + 1));
    }
}

/* One tap with a huge residual (a mismatch) gets almost no weight, the others share the rest. */
static void ltf_fit_outlier_tap(void) {
    double rr[3], sum;
    float alpha[3];
    const double s0 = 0.004;
    int ridge;
    for (ridge = 0; ridge < 2; ridge++) {
        rr[0] = 2.0 * s0; rr[1] = s0; rr[2] = 1e4 * s0; /* (1,1), (1,2), (2,2) */
        CHECK(spkr__ltf_fit(rr, 2, s0, ridge ? 10.0 : 0.0, alpha) == 1);
        CHECKF(fit_sums_to_one(alpha, 3, &sum), "sum %.9f", sum);
        CHECKF(alpha[2] < 1e-3f, "ridge %d: outlier weight %.6f", ridge ? 10 : 0, alpha[2]);
        CHECKF(fabs(alpha[0] - alpha[1]) < 1e-6 && alpha[0] > 0.499f, "ridge %d: %.6f %.6f", ridge ? 10 : 0, alpha[0], alpha[1]);
    }
}

/* Hand-solved cases. */
static void ltf_fit_known_answers(void) {
    double rr[3], sum;
    float alpha[3];
    /* two taps, C = diag(s0, c): alpha = (c + eta, s0 + eta) / (s0 + c + 2 eta).
       s0 0.01, <r_1^2> 0.05 (c 0.04), ridge 1 (eta 0.01): 5/7, 2/7 */
    rr[0] = 0.05;
    CHECK(spkr__ltf_fit(rr, 1, 0.01, 1.0, alpha) == 1);
    CHECKF(fabs(alpha[0] - 5.0 / 7.0) < 1e-6 && fabs(alpha[1] - 2.0 / 7.0) < 1e-6, "2 taps: %.9f %.9f", alpha[0], alpha[1]);
    /* three taps with correlated errors, no ridge: C = [[0.01, 0, 0], [0, 0.02, 0.005], [0, 0.005, 0.04]];
       C^-1 1 = (100, 0.035, 0.015) / 0.000775 in the last two: alpha = (31, 14, 6) / 51 */
    rr[0] = 0.03; rr[1] = 0.015; rr[2] = 0.05;
    CHECK(spkr__ltf_fit(rr, 2, 0.01, 0.0, alpha) == 1);
    CHECKF(fabs(alpha[0] - 31.0 / 51.0) < 1e-6 && fabs(alpha[1] - 14.0 / 51.0) < 1e-6 && fabs(alpha[2] - 6.0 / 51.0) < 1e-6,
           "3 taps: %.9f %.9f %.9f", alpha[0], alpha[1], alpha[2]);
    CHECKF(fit_sums_to_one(alpha, 3, &sum), "sum %.9f", sum);
    /* a negative solution is clipped to 0 and the rest renormalised: C = [[0.01, 0, 0], [0, 0.02, 0.03],
       [0, 0.03, 0.1]] gives (100, 700/11, -100/11): alpha = (11, 7, 0) / 18 */
    rr[0] = 0.03; rr[1] = 0.04; rr[2] = 0.11;
    CHECK(spkr__ltf_fit(rr, 2, 0.01, 0.0, alpha) == 1);
    CHECKF(fabs(alpha[0] - 11.0 / 18.0) < 1e-6 && fabs(alpha[1] - 7.0 / 18.0) < 1e-6 && alpha[2] == 0.0f,
           "clipped: %.9f %.9f %.9f", alpha[0], alpha[1], alpha[2]);
    CHECKF(fit_sums_to_one(alpha, 3, &sum), "sum %.9f", sum);
}

/* Random symmetric positive definite tap covariances, 2 to 17 taps: the
   weights are (C + eta I)^-1 1 solved here by Gauss-Jordan elimination,
   clipped at 0 and normalised; they sum to 1 and are never negative. */
static void ltf_fit_random(void) {
    uint64_t seed = 2024u;
    int trial, bad_sum = 0, bad_ref = 0, total = 0;
    for (trial = 0; trial < 400; trial++) {
        int nn = 1 + trial % 16, nt = nn + 1, i, j, l, p, c;
        double G[SPKR__MAHTF_MAX_TAPS][SPKR__MAHTF_MAX_TAPS + 2], M[SPKR__MAHTF_MAX_TAPS][SPKR__MAHTF_MAX_TAPS + 1];
        double rr[SPKR__MAHTF_MAX_PAIRS], s0, ridge = trial % 3 == 0 ? 0.0 : (trial % 3 == 1 ? 1.0 : 10.0), eta, sum;
        double x[SPKR__MAHTF_MAX_TAPS];
        float alpha[SPKR__MAHTF_MAX_TAPS];
        /* tap errors e_j = sum_c B_jc z_c: C_jl = sum_c B_jc B_lc (positive definite) */
        for (j = 0; j < nn; j++)
            for (c = 0; c < nn + 2; c++) {
                seed = seed * 6364136223846793005ull + 1442695040888963407ull;
                G[j][c] = ((double)(seed >> 11) / 9007199254740992.0 - 0.5) * 0.2;
            }
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        s0 = 1e-3 + 1e-2 * ((double)(seed >> 11) / 9007199254740992.0);
        for (j = 0, p = 0; j < nn; j++)
            for (l = j; l < nn; l++) {
                double cjl = 0.0;
                for (c = 0; c < nn + 2; c++) cjl += G[j][c] * G[l][c];
                rr[p++] = cjl + s0; /* <r_j r_l> = C_jl + s0 */
            }
        spkr__ltf_fit(rr, nn, s0, ridge, alpha);
        total++;
        bad_sum += !fit_sums_to_one(alpha, nt, &sum);
        /* the reference: C + eta I, [C | 1], Gauss-Jordan with partial pivoting */
        eta = ridge * s0 + 1e-14;
        for (i = 0; i < nt; i++) {
            for (j = 0; j < nt; j++) M[i][j] = 0.0;
            M[i][nt] = 1.0;
        }
        M[0][0] = s0;
        for (j = 1, p = 0; j <= nn; j++)
            for (l = j; l <= nn; l++, p++) M[j][l] = M[l][j] = rr[p] - s0;
        for (i = 0; i < nt; i++) M[i][i] += eta;
        for (c = 0; c < nt; c++) {
            int piv = c;
            for (i = c + 1; i < nt; i++) if (fabs(M[i][c]) > fabs(M[piv][c])) piv = i;
            for (j = 0; j <= nt; j++) { double tmp = M[c][j]; M[c][j] = M[piv][j]; M[piv][j] = tmp; }
            for (i = 0; i < nt; i++) {
                double f;
                if (i == c) continue;
                f = M[i][c] / M[c][c];
                for (j = c; j <= nt; j++) M[i][j] -= f * M[c][j];
            }
        }
        for (i = 0, sum = 0.0; i < nt; i++) { x[i] = M[i][nt] / M[i][i]; if (!(x[i] > 0.0)) x[i] = 0.0; sum += x[i]; }
        for (i = 0; i < nt; i++)
            if (fabs(alpha[i] - x[i] / sum) > 1e-5) {
                if (bad_ref++ < 3)
                    fprintf(stderr, "ltf_fit trial %d (%d taps): alpha[%d] %.7f, reference %.7f\n", trial, nt, i, alpha[i], x[i] / sum);
                break;
            }
    }
    CHECKF(bad_sum == 0, "%d of %d fits do not sum to 1 or have a negative weight", bad_sum, total);
    CHECKF(bad_ref == 0, "%d of %d fits differ from the reference solve", bad_ref, total);
}

/* A block with no usable statistics (NaN, or all zero with no noise) falls
   back to uniform weights and says so. */
static void ltf_fit_fallback(void) {
    double rr[3];
    float alpha[3];
    double sum;
    rr[0] = NAN; rr[1] = 0.0; rr[2] = 0.01;
    CHECK(spkr__ltf_fit(rr, 2, 0.01, 10.0, alpha) == 0);
    CHECK(alpha[0] == 1.0f / 3.0f && alpha[1] == 1.0f / 3.0f && alpha[2] == 1.0f / 3.0f);
    rr[0] = rr[1] = rr[2] = 0.0;
    spkr__ltf_fit(rr, 2, 0.0, 0.0, alpha); /* eta 1e-14 alone */
    CHECKF(fit_sums_to_one(alpha, 3, &sum), "black block: sum %.9f", sum);
}

/* The agree test's budget (spkr__ltf_agree_budget) is where the fit starts
   to adapt. With independent tap errors (<r_j r_l> = s0) and one tap's
   excess residual energy at the budget, the fit moves a weight by at most
   a little over SPKR__ADAPTED_LIMIT (the budget's first-order estimate) and
   by more than half of it (the budget is not loose); twice as far, the test
   fails and the fit moves one by more. k taps sharing one error (their
   excess fully correlated) pass at budget / k each, and the fit moves no
   weight further than for one tap; at the budget each (which a test of
   each tap alone would pass) they fail, and where k (nt - k) is at least
   twice nt - 1 the fit moves a weight by more than the limit. 2 to 17 taps,
   ridges 0.1 to 1000. */
static float agree_fit_move(double *rr, int nn, double s0, double ridge) {
    float alpha[SPKR__MAHTF_MAX_TAPS], dev = 0.0f;
    int i;
    if (!spkr__ltf_fit(rr, nn, s0, ridge, alpha)) return -1.0f;
    for (i = 0; i <= nn; i++) {
        float e = fabsf(alpha[i] - 1.0f / (float)(nn + 1));
        dev = e > dev ? e : dev;
    }
    return dev;
}
/* rr of nn taps whose first k share an excess e (units of s0, correlated fully), the rest matching. */
static void agree_residuals(double *rr, int nn, int k, double e, double s0) {
    int j, l, p;
    for (j = 1, p = 0; j <= nn; j++)
        for (l = j; l <= nn; l++) rr[p++] = (j == l ? 2.0 * s0 : s0) + (j <= k && l <= k ? e * s0 : 0.0);
}
static void ltf_fit_agree_budget(void) {
    static const double ridges[4] = {0.1, 1.0, 10.0, 1000.0};
    double rr[SPKR__MAHTF_MAX_PAIRS];
    const double s0 = 0.004;
    int nn, r, k;
    for (nn = 1; nn <= 16; nn++)
        for (r = 0; r < 4; r++) {
            const double budget = spkr__ltf_agree_budget(nn + 1, ridges[r]);
            float dev;
            agree_residuals(rr, nn, 1, budget * (1.0 - 1e-9), s0); /* at the budget, but for rounding */
            dev = agree_fit_move(rr, nn, s0, ridges[r]);
            CHECK(spkr__ltf_taps_agree(rr, nn, s0, budget));
            CHECKF(dev <= 1.1f * SPKR__ADAPTED_LIMIT && dev >= 0.5f * SPKR__ADAPTED_LIMIT,
                   "%d taps, ridge %g: a tap at the budget %.4f moves a weight by %.4f", nn + 1, ridges[r], budget, dev);
            agree_residuals(rr, nn, 1, 2.0 * budget, s0);
            dev = agree_fit_move(rr, nn, s0, ridges[r]);
            CHECK(!spkr__ltf_taps_agree(rr, nn, s0, budget));
            CHECKF(dev > SPKR__ADAPTED_LIMIT, "%d taps, ridge %g: a tap twice as far moves a weight by %.4f only", nn + 1,
                   ridges[r], dev);
            for (k = 2; k <= nn; k++) {
                agree_residuals(rr, nn, k, budget / k * (1.0 - 1e-9), s0);
                dev = agree_fit_move(rr, nn, s0, ridges[r]);
                CHECKF(spkr__ltf_taps_agree(rr, nn, s0, budget) && dev <= 1.1f * SPKR__ADAPTED_LIMIT,
                       "%d taps, ridge %g: %d taps sharing the budget move a weight by %.4f", nn + 1, ridges[r], k, dev);
                agree_residuals(rr, nn, k, budget, s0);
                dev = agree_fit_move(rr, nn, s0, ridges[r]);
                CHECKF(!spkr__ltf_taps_agree(rr, nn, s0, budget), "%d taps, ridge %g: %d taps at the budget each agree",
                       nn + 1, ridges[r], k);
                if (k * (nn + 1 - k) >= 2 * nn)
                    CHECKF(dev > SPKR__ADAPTED_LIMIT, "%d taps, ridge %g: %d taps at the budget each move a weight by %.4f only",
                           nn + 1, ridges[r], k, dev);
            }
        }
}

/* The products of two taps' residuals at a block centre, summed over its
   fitting window (spkr__ltf_cross_products), are the window means a plain
   double sum gives, for every block of frames whose windows are clipped on
   every side (a frame narrower than the window too), 3 to 9 taps. */
static void ltf_fit_cross_products(void) {
    static const int sizes[3][4] = {{37, 29, 8, 25}, {20, 13, 5, 3}, {9, 40, 4, 31}}; /* width, height, block, window */
    static float planes[SPKR__MAHTF_MAX_TAPS][40 * 40];
    static int centre_x[40];
    static spkr__mahtf m;
    uint32_t seed = 99u;
    int c, nt, bad = 0, blocks = 0;
    for (c = 0; c < 3; c++)
        for (nt = 3; nt <= 9; nt += 3) {
            spkr__ltf L;
            const int w = sizes[c][0], h = sizes[c][1], B = sizes[c][2], lr = sizes[c][3] / 2;
            int j, i, p, bx, by, x, y;
            memset(&m, 0, sizeof(m));
            memset(&L, 0, sizeof(L));
            m.width = w; m.height = h; m.d.block = B; m.d.local_window = sizes[c][3];
            m.kr = nt / 2;
            m.bw = (w + B - 1) / B; m.bh = (h + B - 1) / B;
            m.centre_x = centre_x;
            for (bx = 0; bx < m.bw; bx++) centre_x[bx] = spkr__clampi(bx * B + B / 2, 0, w - 1);
            for (j = 0; j < nt; j++) {
                m.acc[j] = planes[j];
                for (x = 0; x < w * h; x++) {
                    seed = seed * 1664525u + 1013904223u;
                    planes[j][x] = (float)(seed >> 8) / 16777216.0f;
                }
            }
            L.m = &m;
            L.nt = nt;
            L.tap[0] = m.kr;
            for (j = 0, i = 1; j < nt; j++) if (j != m.kr) L.tap[i++] = j;
            for (j = 1, p = 0; j < nt; j++)
                for (i = j; i < nt; i++, p++) { L.pair_j[p] = j; L.pair_i[p] = i; }
            L.npairs = p;
            for (by = 0; by < m.bh; by++)
                for (bx = 0; bx < m.bw; bx++) {
                    double rr[SPKR__MAHTF_MAX_PAIRS];
                    const int cx = centre_x[bx], cy = spkr__clampi(by * B + B / 2, 0, h - 1);
                    for (p = 0; p < L.npairs; p++) rr[p] = -1.0; /* the diagonal's places stay untouched */
                    spkr__ltf_cross_products(&L, bx, by, rr);
                    blocks++;
                    for (p = 0; p < L.npairs; p++) {
                        const float *a0 = planes[L.tap[0]], *aj = planes[L.tap[L.pair_j[p]]], *ai = planes[L.tap[L.pair_i[p]]];
                        double sum = 0.0, want;
                        int count = 0;
                        if (L.pair_j[p] == L.pair_i[p]) { bad += rr[p] != -1.0; continue; }
                        for (y = cy - lr; y <= cy + lr; y++)
                            for (x = cx - lr; x <= cx + lr; x++) {
                                size_t z = (size_t)y * w + x;
                                if (x < 0 || y < 0 || x >= w || y >= h) continue;
                                sum += ((double)a0[z] - aj[z]) * ((double)a0[z] - ai[z]);
                                count++;
                            }
                        want = sum / count;
                        if (fabs(rr[p] - want) > 1e-6 * fabs(want) + 1e-9) {
                            if (bad++ < 3)
                                fprintf(stderr, "%dx%d block (%d, %d) pair %d: %.9f, want %.9f\n", w, h, bx, by, p, rr[p], want);
                        }
                    }
                }
        }
    CHECKF(bad == 0 && blocks > 100, "%d wrong products in %d blocks", bad, blocks);
}

/* Blocks whose taps agree within the noise take uniform weights without the
   fit (spkr_mahtf_desc.uniform_agreeing): the moving scene with its exact
   flow, and the same with a bright square flashed over the frames of LTF
   tap +2 only (its STF support), the occlusion check off so that only the
   weight fit can keep the square out (measured: 33 of the 48 blocks agree
   on the clean stream, 18 with the flash; 8.81 gray levels off where it
   leaks with the skip and fitted everywhere, 58.8 with the plain average). Where the square would leak in
   (where the plain average of the taps, ridge 10^6, moves from the clean
   stream's), the frame with the skip is within 0.5 gray levels of the
   frame fitted everywhere, which in turn is at least 5 better than the
   plain average there; the clean stream's blocks mostly agree, and the
   flash's are fitted. The map shows agreeing blocks light blue. A static
   frame of the fast preset (which fits static frames) and force_full fit
   every block. */
static double agree_error(const float *rate, const float *gt, const uint8_t *area, int *count) {
    double e = 0.0;
    size_t k;
    *count = 0;
    for (k = 0; k < N_PIX; k++)
        if (area[k]) { e += fabs(255.0 * rate[k] / FS_WHITE - gt[k]); (*count)++; }
    return *count ? e / *count : 0.0;
}
static void taps_agree(void) {
    enum { FLASH_X0 = 20, FLASH_Y0 = 14, FLASH_SIDE = 16, FLASH_T0 = FS_KEY + 16 - 6, FLASH_T1 = FS_KEY + 16 + 6 };
    static float tex[FS_TEX * FS_TEX], gt[N_PIX], clean_plain[N_PIX], plain[N_PIX], skip[N_PIX], fitted[N_PIX], rate[N_PIX];
    static uint8_t rgb[3 * N_PIX], area[N_PIX];
    spkr_stream s, flash;
    spkr_stream_desc sd;
    spkr_motion mo;
    spkr_recon_stats st, st_fitted;
    spkr_result before;
    spkr_recon_desc d = fs_desc(FS_MAHTF);
    const int blocks = ((FS_W + 7) / 8) * ((FS_H + 7) / 8);
    int t, x, y, n_area, n, blue = 0;
    double e_skip, e_fitted, e_plain;
    size_t k;
    REQUIRE_OK(fs_make(FS_MOVING, tex, &s, gt, &mo));
    memset(&sd, 0, sizeof(sd));
    sd.width = FS_W; sd.height = FS_H;
    REQUIRE_OK_ELSE(spkr_stream_init(&flash, &sd), spkr_stream_free(&s));
    for (t = 0; t < s.frames; t++) {
        CHECK_OK(spkr_stream_append(&flash, s.bits + (size_t)t * s.frame_bytes));
        if (t < FLASH_T0 || t > FLASH_T1) continue;
        for (y = FLASH_Y0; y < FLASH_Y0 + FLASH_SIDE; y++)
            for (x = FLASH_X0; x < FLASH_X0 + FLASH_SIDE; x++) {
                k = (size_t)y * FS_W + x;
                flash.bits[(size_t)t * flash.frame_bytes + (k >> 3)] |= (uint8_t)(1u << (k & 7));
            }
    }
    d.mahtf.flow_fn = fs_exact_flow;
    d.mahtf.flow_user = &mo;
    /* the clean stream: most blocks agree, and the map shows them */
    CHECK_OK(map_of_poll(&s, d, FS_KEY, rate, rgb, &st, &before));
    if (getenv("SPKR_TEST_VERBOSE")) fprintf(stderr, "clean stream: %d of %d blocks agree\n", st.blocks_agreeing, blocks);
    CHECKF(st.blocks_agreeing >= blocks / 2, "clean stream: %d of %d blocks agree", st.blocks_agreeing, blocks);
    for (k = 0; k < N_PIX; k++) {
        const uint8_t *o = rgb + 3 * k;
        blue += (o[0] == 90 && o[1] == 150 && o[2] == 230) || (o[0] == 45 && o[1] == 75 && o[2] == 115);
    }
    CHECKF(blue >= (int)N_PIX / 4, "clean stream: %d light blue pixels on the map", blue);
    /* the flash: where the plain average lets it in */
    d.mahtf.occlusion = -1.0f;
    d.mahtf.ridge = 1e6f;
    CHECK_OK(map_of_poll(&s, d, FS_KEY, clean_plain, rgb, &st, &before));
    CHECK_OK(map_of_poll(&flash, d, FS_KEY, plain, rgb, &st, &before));
    CHECKF(st.blocks_agreeing == blocks, "ridge 10^6: %d of %d blocks agree", st.blocks_agreeing, blocks);
    for (k = 0; k < N_PIX; k++) area[k] = fabsf(plain[k] - clean_plain[k]) > 0.02f; /* 8.5 gray levels */
    d.mahtf.ridge = 0.0f;
    CHECK_OK(map_of_poll(&flash, d, FS_KEY, skip, rgb, &st, &before));
    d.mahtf.uniform_agreeing = -1;
    CHECK_OK(map_of_poll(&flash, d, FS_KEY, fitted, rgb, &st_fitted, &before));
    e_plain = agree_error(plain, gt, area, &n_area);
    e_skip = agree_error(skip, gt, area, &n);
    e_fitted = agree_error(fitted, gt, area, &n);
    if (getenv("SPKR_TEST_VERBOSE"))
        fprintf(stderr, "flash: %d pixels; error plain %.2f, skip %.2f, fitted %.2f gray levels; %d blocks agree, %d adapted\n",
                n_area, e_plain, e_skip, e_fitted, st.blocks_agreeing, st.blocks_adapted);
    CHECKF(n_area >= 40, "the flash leaks into %d pixels only", n_area);
    CHECKF(e_fitted <= e_plain - 5.0, "fitted %.2f against the plain average %.2f gray levels: the fit does not matter here",
           e_fitted, e_plain);
    CHECKF(e_skip <= e_fitted + 0.5, "with the skip %.2f gray levels off where the flash leaks, fitted everywhere %.2f",
           e_skip, e_fitted);
    CHECKF(st.blocks_agreeing > 0 && st.blocks_agreeing < blocks && st.blocks_adapted > 0,
           "flash: %d of %d blocks agree, %d adapted", st.blocks_agreeing, blocks, st.blocks_adapted);
    CHECKF(st_fitted.blocks_agreeing == 0, "uniform_agreeing -1: %d blocks agree", st_fitted.blocks_agreeing);
    d.mahtf.uniform_agreeing = 0;
    d.mahtf.force_full = 1;
    CHECK_OK(map_of_poll(&s, d, FS_KEY, rate, rgb, &st, &before));
    CHECKF(st.blocks_agreeing == 0, "force_full: %d blocks agree", st.blocks_agreeing);
    spkr_stream_free(&flash);
    spkr_stream_free(&s);
    /* a static frame of the fast preset is fitted */
    REQUIRE_OK(fs_make(FS_STATIC, tex, &s, gt, &mo));
    d = fs_desc(FS_MAHTF);
    d.preset = SPKR_PRESET_FAST;
    CHECK_OK(map_of_poll(&s, d, FS_KEY, rate, rgb, &st, &before));
    CHECKF(st.is_static == 1 && st.blocks_agreeing == 0, "fast, static frame: static %d, %d blocks agree", st.is_static,
           st.blocks_agreeing);
    spkr_stream_free(&s);
}

/* --- with --data: quality floors ----------------------------------------- */

/* Quality floors at poll 151 of the 301-poll REDS files (the README's TFP
   figures come from that index: TFP-41 gives 31.53 dB on 200_part1 against the
   README's 31.55, poll 150 gives 31.59). Each floor is at least 1 dB above the
   best TFP window of the README (32.55, 29.81, 26.69 dB) and was raised to
   0.5 dB under the measured MAHTF figure (docs/mahtf.md); floors only go up.
   The white rate is the sets' documented 0.6 (measured with it: 37.46, 35.27,
   30.52 dB; with the reconstructor's own estimate: 37.45, 35.27, 30.52). */
static void data_floor(int f) {
    static const char *const files[3] = {"200_part1", "200_part3", "203_part2"};
    static const double floors[3] = {36.9, 34.7, 30.0};
    char path[1024];
    spkr_stream s;
    spkr_decode_desc dd;
    spkr_recon_desc d;
    int w, h, c;
    unsigned char *gt8;
    float *rate, *gray, *gt;
    uint8_t *g8;
    size_t n, k;
    double p;
    memset(&dd, 0, sizeof(dd));
    memset(&d, 0, sizeof(d));
    d.white_rate = 0.6f;
    snprintf(path, sizeof(path), "%s/reds/%s_key_id151.dat", spkr_test_data_dir, files[f]);
    REQUIRE_OK(spkr_decode_file(path, &dd, &s, NULL));
    snprintf(path, sizeof(path), "%s/reds/%s_key_id151.png", spkr_test_data_dir, files[f]);
    gt8 = stbi_load(path, &w, &h, &c, 1);
    REQUIRE_ELSE(gt8 && w == s.width && h == s.height, spkr_stream_free(&s); if (gt8) stbi_image_free(gt8));
    n = (size_t)w * h;
    rate = (float *)malloc(n * sizeof(float)); gray = (float *)malloc(n * sizeof(float));
    gt = (float *)malloc(n * sizeof(float)); g8 = (uint8_t *)malloc(n);
    REQUIRE_ELSE(rate && gray && gt && g8, free(rate); free(gray); free(gt); free(g8); stbi_image_free(gt8); spkr_stream_free(&s));
    CHECK_OK(spkr_reconstruct(&s, 151, &d, rate));
    spkr_rate_to_gray(rate, n, 0.6f, g8);
    for (k = 0; k < n; k++) { gray[k] = g8[k]; gt[k] = gt8[k]; }
    p = spkr_psnr(gray, gt, n);
    CHECKF(p >= floors[f], "%s: MAHTF %.2f dB under the floor %.2f dB", files[f], p, floors[f]);
    free(rate); free(gray); free(gt); free(g8);
    stbi_image_free(gt8);
    spkr_stream_free(&s);
}
static void data_200_part1(void) { data_floor(0); }
static void data_200_part3(void) { data_floor(1); }
static void data_203_part2(void) { data_floor(2); }

const test_case test_filter_cases[] = {
    {"filter/shortcut/small_fast_object", shortcut_small_fast_object, 0},
    {"filter/shortcut/large_slow_object", shortcut_large_slow_object, 0},
    {"filter/shortcut/smooth_slow_motion", shortcut_smooth_slow_motion, 0},
    {"filter/shortcut/full_size", shortcut_full_size, 0},
    {"filter/resolve/defaults", resolve_defaults, 0},
    {"filter/resolve/presets", resolve_presets, 0},
    {"filter/names", names, 0},
    {"filter/golden/static_tfi", golden_static_tfi, 0},
    {"filter/golden/static_tfp", golden_static_tfp, 0},
    {"filter/golden/static_stf", golden_static_stf, 0},
    {"filter/golden/static_ltf", golden_static_ltf, 0},
    {"filter/golden/static_mahtf", golden_static_mahtf, 0},
    {"filter/golden/moving_tfi", golden_moving_tfi, 0},
    {"filter/golden/moving_tfp", golden_moving_tfp, 0},
    {"filter/golden/moving_stf", golden_moving_stf, 0},
    {"filter/golden/moving_ltf", golden_moving_ltf, 0},
    {"filter/golden/moving_mahtf", golden_moving_mahtf, 0},
    {"filter/golden/rotating_tfi", golden_rotating_tfi, 0},
    {"filter/golden/rotating_tfp", golden_rotating_tfp, 0},
    {"filter/golden/rotating_stf", golden_rotating_stf, 0},
    {"filter/golden/rotating_ltf", golden_rotating_ltf, 0},
    {"filter/golden/rotating_mahtf", golden_rotating_mahtf, 0},
    {"filter/golden/can_fail", golden_can_fail, 0},
    {"filter/constant_scene", constant_scene, 0},
    {"filter/static_scene", static_scene, 0},
    {"filter/stream_ends", stream_ends, 0},
    {"filter/cancellation", cancellation, 0},
    {"filter/moving/exact_flow", moving_exact_flow, 0},
    {"filter/moving/builtin_flow", moving_builtin_flow, 0},
    {"filter/moving/ablations", moving_ablations, 0},
    {"filter/black_stream", black_stream, 0},
    {"filter/occlusion", occlusion, 0},
    {"filter/gather/samplers", gather_samplers, 0},
    {"filter/denoise", denoise_stage, 0},
    {"filter/refine_test", refine_test, 0},
    {"filter/decision_map", decision_map, 0},
    {"filter/still_frame_sampler", still_frame_sampler, 0},
    {"filter/still_frame_shortcuts", still_frame_shortcuts, 0},
    {"filter/partly_static_frame", partly_static_frame, 0},
    {"filter/moving_tiles_parts", moving_tiles_parts, 0},
    {"filter/two_moving_parts", two_moving_parts, 0},
    {"filter/partly_static_ground", partly_static_ground, 0},
    {"filter/partly_static_edges", partly_static_edges, 0},
    {"filter/fast_object_at_key", fast_object_at_key, 0},
    {"filter/light_change", light_change, 0},
    {"filter/light_ratio", light_ratio_test, 0},
    {"filter/random_scenes", random_scenes, 0},
    {"filter/partly_static_object", partly_static_object, 0},
    {"filter/partly_static_faint_object", partly_static_faint_object, 0},
    {"filter/moving_everywhere_not_partial", moving_everywhere_not_partial, 0},
    {"filter/denoise_calibration", denoise_calibration, 0},
    {"filter/ltf_fit/identical_taps", ltf_fit_identical_taps, 0},
    {"filter/ltf_fit/outlier_tap", ltf_fit_outlier_tap, 0},
    {"filter/ltf_fit/known_answers", ltf_fit_known_answers, 0},
    {"filter/ltf_fit/random", ltf_fit_random, 0},
    {"filter/ltf_fit/fallback", ltf_fit_fallback, 0},
    {"filter/ltf_fit/agree_budget", ltf_fit_agree_budget, 0},
    {"filter/ltf_fit/cross_products", ltf_fit_cross_products, 0},
    {"filter/taps_agree", taps_agree, 0},
    {"filter/data/200_part1", data_200_part1, 1},
    {"filter/data/200_part3", data_200_part3, 1},
    {"filter/data/203_part2", data_203_part2, 1},
    {NULL, NULL, 0}};
