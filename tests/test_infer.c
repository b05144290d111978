/* test_infer.c - section 4: TFI, multi-cycle TFI, TFP, gray conversion and
   pixel statistics on streams with known answers; section 9: PSNR and SSIM
   (against a plain reference written here); and (with --data) the shared
   REDS files. */
#include "test.h"
#include <stdlib.h>
#include <string.h>
#include <stb_image.h>

static spkr_tfi_desc tfi_desc(int m, int search) {
    spkr_tfi_desc d;
    d.cycles = m;
    d.search = search;
    return d;
}
static spkr_tfp_desc tfp_desc(int window) {
    spkr_tfp_desc d;
    d.window = window;
    return d;
}
/* spkr_tfi and spkr_tfp with the parameters spelled out */
static spkr_result tfi(const spkr_stream *s, int t, int m, int search, float *rate) {
    spkr_tfi_desc d = tfi_desc(m, search);
    return spkr_tfi(s, t, &d, rate);
}
static spkr_result tfp(const spkr_stream *s, int t, int window, float *rate) {
    spkr_tfp_desc d = tfp_desc(window);
    return spkr_tfp(s, t, &d, rate);
}

/* A 8x1 stream of `frames` polls; pixel 0 fires at the polls listed, pixel 1
   every period1 polls from phase1, pixel 2 at every poll, the rest never. */
static int stream_with_spikes(spkr_stream *s, int frames, const int *polls0, int n0, int period1, int phase1) {
    int t, i;
    if (stream_new(s, 8, 1) != SPKR_OK) return 0;
    for (t = 0; t < frames; t++)
        if (spkr_stream_append(s, NULL) != SPKR_OK) { spkr_stream_free(s); return 0; }
    for (i = 0; i < n0; i++) s->bits[(size_t)polls0[i] * s->frame_bytes] |= 1u;      /* pixel 0: the list */
    for (t = phase1; t < frames; t += period1) s->bits[(size_t)t * s->frame_bytes] |= 2u; /* pixel 1: periodic */
    for (t = 0; t < frames; t++) s->bits[(size_t)t * s->frame_bytes] |= 4u;             /* pixel 2: every poll */
    return 1;
}
static const int irregular[] = {5, 8, 20, 21, 40};

/* TFI, eq. 8: P = last spike before t, N = first at or after t. */
static void tfi_eq8(void) {
    spkr_stream s;
    float r[8];
    REQUIRE(stream_with_spikes(&s, 60, irregular, 5, 4, 2));
    CHECK_OK(tfi(&s, 10, 1, 40, r));
    CHECK(fabsf(r[0] - 1.0f / 12.0f) < 1e-6f); /* P 8, N 20 */
    CHECK(fabsf(r[1] - 0.25f) < 1e-6f);
    CHECK(fabsf(r[2] - 1.0f) < 1e-6f);
    CHECK(r[3] == 0.0f); /* never fires */
    CHECK_OK(tfi(&s, 20, 1, 40, r));
    CHECK(fabsf(r[0] - 1.0f / 12.0f) < 1e-6f); /* N = 20 itself (k >= t), P = 8 */
    CHECK_OK(tfi(&s, 21, 1, 40, r));
    CHECK(fabsf(r[0] - 1.0f) < 1e-6f); /* P 20, N 21 */
    /* a NULL desc is the defaults (m 1, search 40) */
    CHECK_OK(spkr_tfi(&s, 10, NULL, r));
    CHECK(fabsf(r[0] - 1.0f / 12.0f) < 1e-6f);
    spkr_stream_free(&s);
}

/* eq. 9, m = 2: before 10: 8, 5 -> P = 5; at/after: 20, 21 -> N = 21. */
static void tfi_eq9(void) {
    spkr_stream s;
    float r[8];
    REQUIRE(stream_with_spikes(&s, 60, irregular, 5, 4, 2));
    CHECK_OK(tfi(&s, 10, 2, 40, r));
    CHECK(fabsf(r[0] - 3.0f / 16.0f) < 1e-6f);
    CHECK(fabsf(r[1] - 0.25f) < 1e-6f);
    spkr_stream_free(&s);
}

/* A search window too short to find both sides falls back to the spikes found
   (all of these polls are interior: their windows lie in the stream). */
static void tfi_short_search(void) {
    spkr_stream s;
    float r[8];
    REQUIRE(stream_with_spikes(&s, 60, irregular, 5, 4, 2));
    CHECK_OK(tfi(&s, 30, 1, 8, r)); /* searched 22..37: no spike */
    CHECK(r[0] == 0.0f);
    CHECK_OK(tfi(&s, 30, 1, 10, r)); /* searched 20..39: 21 is the one spike before t, none after */
    CHECK(fabsf(r[0] - 1.0f / 20.0f) < 1e-6f);
    CHECK_OK(tfi(&s, 30, 2, 10, r)); /* m = 2 takes 21 and 20 before t, none after */
    CHECK(fabsf(r[0] - 1.0f) < 1e-6f);  /* (2-1) / (21-20) */
    CHECK_OK(tfi(&s, 35, 1, 10, r)); /* searched 25..44: only 40 */
    CHECK(fabsf(r[0] - 1.0f / 20.0f) < 1e-6f); /* one spike: 1 / (2*search) */
    spkr_stream_free(&s);
}

/* The stream-end rule (section 4): where a side's search window is cut by
   the stream's first or last poll and holds fewer than m spikes, the rate is
   the spike count over the clipped window over its length. A side that is
   cut but holds m spikes keeps the interval rule. */
static void tfi_stream_ends(void) {
    spkr_stream s;
    float r[8];
    REQUIRE(stream_with_spikes(&s, 60, irregular, 5, 4, 2));
    /* t = 3, search 40: polls 0..2 before t hold no spike of pixel 0: 5 spikes over [0, 43) */
    CHECK_OK(tfi(&s, 3, 1, 40, r));
    CHECKF(fabsf(r[0] - 5.0f / 43.0f) < 1e-6f, "%g", r[0]);
    CHECKF(fabsf(r[1] - 0.25f) < 1e-6f, "%g", r[1]); /* pixel 1 fired at 2: the interval rule, P 2, N 6 */
    CHECK(r[2] == 1.0f); /* every poll: P 2, N 3 */
    CHECK(r[3] == 0.0f); /* never fires: 0 spikes over the window */
    /* t = 1: pixel 1 has no spike before t (its first is at 2): 10 spikes (2, 6, .., 38) over [0, 41) */
    CHECK_OK(tfi(&s, 1, 1, 40, r));
    CHECKF(fabsf(r[1] - 10.0f / 41.0f) < 1e-6f, "%g", r[1]);
    /* t = 0: nothing before the stream; pixel 2 fires at every poll: 40 / 40 */
    CHECK_OK(tfi(&s, 0, 1, 40, r));
    CHECK(r[2] == 1.0f);
    CHECKF(fabsf(r[0] - 4.0f / 40.0f) < 1e-6f, "%g", r[0]); /* 5, 8, 20, 21 in [0, 40) */
    /* t = 58: polls 58, 59 after t hold no spike of pixel 0: 20, 21, 40 over [18, 60) */
    CHECK_OK(tfi(&s, 58, 1, 40, r));
    CHECKF(fabsf(r[0] - 3.0f / 42.0f) < 1e-6f, "%g", r[0]);
    /* m = 3 at t = 10: only 8 and 5 before t, cut at 0: 5 spikes over [0, 50) */
    CHECK_OK(tfi(&s, 10, 3, 40, r));
    CHECKF(fabsf(r[0] - 0.1f) < 1e-6f, "%g", r[0]);
    /* m = 2 at t = 10: the cut side holds 2 spikes: eq. 9 as before */
    CHECK_OK(tfi(&s, 10, 2, 40, r));
    CHECK(fabsf(r[0] - 3.0f / 16.0f) < 1e-6f);
    spkr_stream_free(&s);
}

/* TFP: window count over polls [t - L/2, t - L/2 + L), clipped to the stream. */
static void tfp_known_answers(void) {
    spkr_stream s;
    float r[8];
    REQUIRE(stream_with_spikes(&s, 60, irregular, 5, 4, 2));
    CHECK_OK(tfp(&s, 20, 41, r));         /* polls 0..40: 5 spikes of pixel 0 */
    CHECK(fabsf(r[0] - 5.0f / 41.0f) < 1e-6f);
    CHECK(fabsf(r[2] - 1.0f) < 1e-6f);
    CHECK_OK(tfp(&s, 20, 8, r));          /* polls 16..23: 20, 21 */
    CHECK(fabsf(r[0] - 0.25f) < 1e-6f);
    CHECK(fabsf(r[1] - 0.25f) < 1e-6f);   /* 18, 22 */
    CHECK_OK(tfp(&s, 2, 41, r));          /* clipped to polls 0..22 */
    CHECK(fabsf(r[0] - 4.0f / 23.0f) < 1e-6f);
    CHECK_OK(tfp(&s, 0, 1, r));
    CHECK(r[0] == 0.0f && r[2] == 1.0f);
    CHECK_OK(spkr_tfp(&s, 20, NULL, r));  /* NULL desc: window 41 */
    CHECK(fabsf(r[0] - 5.0f / 41.0f) < 1e-6f);
    spkr_stream_free(&s);
}

static void bad_calls(void) {
    spkr_stream s;
    float r[8];
    REQUIRE(stream_with_spikes(&s, 60, irregular, 5, 4, 2));
    CHECK(tfp(&s, 60, 41, r) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(tfp(&s, -1, 41, r) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(tfi(&s, 60, 1, 40, r) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(tfi(&s, 10, -1, 40, r) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(tfp(&s, 10, 41, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    /* the documented ranges: m 1..64, search 1..32767, window 1..65535 (0: default) */
    CHECK(tfi(&s, 10, 65, 40, r) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK_OK(tfi(&s, 10, 64, 40, r));
    CHECK(tfi(&s, 10, 1, 32768, r) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(tfi(&s, 10, 1, -1, r) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK_OK(tfi(&s, 10, 1, 32767, r));
    CHECK(fabsf(r[2] - 1.0f) < 1e-6f);
    CHECK(tfp(&s, 10, 65536, r) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(tfp(&s, 10, -1, r) == SPKR_ERROR_INVALID_ARGUMENT);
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
static void simulated_static(void) {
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
    REQUIRE_OK(spkr_simulate(&d, 200, &s));
    CHECK_OK(tfp(&s, 100, 13, rate));
    spkr_rate_to_gray(rate, N, 0.3f, g);
    for (k = 0; k < N; k++) rec[k] = g[k];
    p13 = spkr_psnr(rec, img, N);
    CHECK_OK(tfp(&s, 100, 161, rate));
    spkr_rate_to_gray(rate, N, 0.3f, g);
    for (k = 0; k < N; k++) rec[k] = g[k];
    p41 = spkr_psnr(rec, img, N);
    CHECK_OK(tfi(&s, 100, 1, 40, rate));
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

/* Per-pixel statistics frame by frame (spkr_census): the same exposure as
   spkr_auto_white_rate over the same frames, the mean rate, hot and dead
   pixels, for a stream with known counts. */
static void census_summary(void) {
    enum { W = 13, H = 3, N = W * H, F = 50 };
    spkr_stream s;
    spkr_stream_desc sd;
    spkr_census c;
    spkr_census_summary sum;
    int t, k;
    uint64_t total = 0;
    REQUIRE_OK(stream_new(&s, W, H));
    for (t = 0; t < F; t++) {
        REQUIRE_OK_ELSE(spkr_stream_append(&s, NULL), spkr_stream_free(&s));
        for (k = 0; k < N; k++) {
            /* pixel 0 hot (every poll), pixels 1, 2 dead, pixel 3 at 2 polls of 3 (66%: not hot),
               pixel 4 at every poll but the first (98%: hot), the others every (k % 7 + 2)-th poll */
            int on = k == 0 ? 1 : (k < 3 ? 0 : (k == 3 ? t % 3 != 0 : (k == 4 ? t > 0 : t % (k % 7 + 2) == 0)));
            if (on) s.bits[(size_t)t * s.frame_bytes + (size_t)k / 8] |= (uint8_t)(1u << (k % 8));
            total += (uint64_t)on;
        }
    }
    memset(&sd, 0, sizeof(sd));
    sd.width = W; sd.height = H;
    REQUIRE_OK_ELSE(spkr_census_init(&c, &sd), spkr_stream_free(&s));
    CHECK_OK(spkr_census_summary_of(&c, &sum)); /* no frame yet: the documented floor */
    CHECK(sum.frames == 0 && sum.white_rate == 1e-6f);
    for (t = 0; t < F; t++) spkr_census_add(&c, s.bits + (size_t)t * s.frame_bytes);
    CHECK_OK(spkr_census_summary_of(&c, &sum));
    CHECK(sum.frames == F && c.frames == F);
    CHECKF(fabs(sum.mean_rate - (double)total / ((double)N * F)) < 1e-12, "mean rate %g", sum.mean_rate);
    CHECKF(sum.hot_pixels == 2 && sum.dead_pixels == 2, "hot %lld dead %lld", (long long)sum.hot_pixels,
           (long long)sum.dead_pixels);
    CHECKF(sum.white_rate == spkr_auto_white_rate(&s), "census %g, auto %g", sum.white_rate, spkr_auto_white_rate(&s));
    /* the fastest pixel that is not hot fires at 33 of 50 polls: the 99.5th percentile is its bin */
    CHECKF(sum.white_rate > 0.66f - 1.0f / 1024.0f && sum.white_rate <= 0.66f + 1.0f / 1024.0f + 1e-6f, "white %g",
           sum.white_rate);
    CHECK(spkr_census_summary_of(&c, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    {
        spkr_census c2;
        CHECK(spkr_census_init(&c2, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
        sd.width = 0;
        CHECK(spkr_census_init(&c2, &sd) == SPKR_ERROR_BAD_DIMENSIONS);
    }
    spkr_census_free(&c);
    spkr_census_free(&c); /* twice is harmless */
    spkr_stream_free(&s);
}

/* More than 65535 frames: the per-pixel counts stay exact across the flush
   of the 16-bit counts. */
static void census_long(void) {
    enum { F = 65535 * 2 + 77 };
    spkr_stream_desc sd;
    spkr_census c;
    spkr_census_summary sum;
    uint8_t frame[1];
    int t;
    memset(&sd, 0, sizeof(sd));
    sd.width = 8; sd.height = 1;
    REQUIRE_OK(spkr_census_init(&c, &sd));
    for (t = 0; t < F; t++) {
        frame[0] = (uint8_t)(0x01 | (t % 2 ? 0x02 : 0) | (t % 3 == 0 ? 0x04 : 0)); /* rates 1, 1/2, ~1/3; others 0 */
        spkr_census_add(&c, frame);
    }
    CHECK_OK(spkr_census_summary_of(&c, &sum));
    CHECK(sum.frames == F);
    CHECKF(c.counts[0] + c.recent[0] == (uint32_t)F && c.counts[1] + c.recent[1] == (uint32_t)(F / 2) &&
           c.counts[2] + c.recent[2] == (uint32_t)((F + 2) / 3) && c.counts[3] + c.recent[3] == 0,
           "counts %u %u %u", c.counts[0] + c.recent[0], c.counts[1] + c.recent[1], c.counts[2] + c.recent[2]);
    CHECK(sum.hot_pixels == 1 && sum.dead_pixels == 5);
    CHECKF(fabs(sum.mean_rate - ((double)F + F / 2 + (F + 2) / 3) / (8.0 * F)) < 1e-12, "mean %g", sum.mean_rate);
    spkr_census_free(&c);
}

/* The TFI definition written out plainly, per poll (the library computes it
   in sweeps): the nearest m spikes each side within `search` polls (before:
   k < t, after: k >= t); both sides full: (2m-1) / (N - P); else the spikes
   found: (count-1) / (last - first), 1 / (2 search) for one, 0 for none.
   At the stream's ends (section 4): a side whose search window is cut by the
   first or last poll and holds fewer than m spikes makes the rate the spike
   count over the clipped window over its length. */
static float tfi_reference(const spkr_stream *s, int k, int t, int m, int search) {
    int x = k % s->width, y = k / s->width;
    int lo = t - search < 0 ? 0 : t - search, hi = t + search - 1 >= s->frames ? s->frames - 1 : t + search - 1;
    int before = 0, after = 0, first = -1, last = -1, q;
    for (q = t - 1; q >= lo && before < m; q--)
        if (spkr_spike(s, x, y, q)) { before++; first = q; }
    for (q = t; q <= hi && after < m; q++)
        if (spkr_spike(s, x, y, q)) { after++; last = q; }
    if ((t - search < 0 && before < m) || (t + search > s->frames && after < m)) {
        int count = 0;
        for (q = lo; q <= hi; q++) count += spkr_spike(s, x, y, q);
        return (float)count / (float)(hi - lo + 1);
    }
    if (before + after >= 2) {
        if (first < 0) for (q = t; q <= hi; q++) if (spkr_spike(s, x, y, q)) { first = q; break; }
        if (last < 0) for (q = t - 1; q >= lo; q--) if (spkr_spike(s, x, y, q)) { last = q; break; }
        return (float)(before + after - 1) / (float)(last - first);
    }
    return before + after == 1 ? 1.0f / (float)(2 * search) : 0.0f;
}

/* spkr_tfi_range against per-poll spkr_tfi and the plain definition, exactly,
   for m = 1..5, several search radii and ranges touching both stream ends. */
static void tfi_range_against(spkr_stream *s, int si) {
    static const int searches[5] = {1, 3, 8, 40, 0};
    size_t n = (size_t)s->width * (size_t)s->height, k;
    int frames = s->frames, mi, ri, t, fails = 0, checked = 0;
    /* ranges: the whole stream, one poll at each end, a middle stretch, both ends */
    int ranges[5][2] = {{0, 0}, {0, 1}, {0, 0}, {0, 0}, {0, 0}};
    float *all, *one;
    spkr_tfi_desc d;
    ranges[0][1] = frames;
    ranges[2][0] = frames - 1; ranges[2][1] = 1;
    ranges[3][0] = frames / 3; ranges[3][1] = frames / 4;
    ranges[4][0] = 2; ranges[4][1] = frames - 5;
    all = (float *)malloc(n * (size_t)frames * sizeof(float));
    one = (float *)malloc(n * sizeof(float));
    REQUIRE_ELSE(all && one, free(all); free(one));
    for (mi = 1; mi <= 5; mi++)
        for (ri = 0; ri < 5; ri++) {
            int search = searches[(mi + ri + si) % 5], t0 = ranges[ri][0], cnt = ranges[ri][1];
            d = tfi_desc(mi, search);
            CHECK_OK(spkr_tfi_range(s, t0, cnt, &d, all));
            for (t = t0; t < t0 + cnt; t++) {
                const float *fr = all + (size_t)(t - t0) * n;
                CHECK_OK(spkr_tfi(s, t, &d, one));
                for (k = 0; k < n; k++) {
                    float ref = tfi_reference(s, (int)k, t, mi, search ? search : 40);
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
    d = tfi_desc(1, 40);
    CHECK(spkr_tfi_range(s, frames - 2, 3, &d, all) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_tfi_range(s, -1, 2, &d, all) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_tfi_range(s, 0, 0, &d, all) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_tfi_range(s, 0, 1, &d, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    free(all);
    free(one);
    CHECKF(fails == 0 && checked > 100000, "tfi_range: %d of %d values differ", fails, checked);
}

/* a random 13x7 stream (91 pixels: the last byte is partial) of mixed densities per pixel */
static void tfi_range_random(void) {
    spkr_stream s;
    int t;
    uint64_t h = 12345u;
    REQUIRE_OK(stream_new(&s, 13, 7));
    for (t = 0; t < 120; t++) {
        int k;
        REQUIRE_OK_ELSE(spkr_stream_append(&s, NULL), spkr_stream_free(&s));
        for (k = 0; k < 91; k++) {
            unsigned dens = (unsigned)(k * 37 % 101); /* percent of polls that fire */
            h = h * 6364136223846793005ull + 1442695040888963407ull;
            if ((unsigned)(h >> 33) % 100u < dens) s.bits[(size_t)t * s.frame_bytes + (size_t)(k >> 3)] |= (uint8_t)(1u << (k & 7));
        }
    }
    tfi_range_against(&s, 0);
    spkr_stream_free(&s);
}

/* a simulated 40x30 moving scene with photon noise, and a dark 64x40 stream */
static void tfi_range_simulated(int dark) {
    enum { W = 40, H = 30 };
    static float img[W * H];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    spkr_sim_test_scene(W, H, img);
    im.width = W; im.height = H; im.pixels = img;
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.rate = 0.4f; d.seed = 3; d.motion.vx = 0.3; d.photons = 20.0f;
    if (dark) { d.width = 64; d.height = 40; d.rate = 0.03f; d.seed = 4; }
    REQUIRE_OK(spkr_simulate(&d, dark ? 200 : 150, &s));
    tfi_range_against(&s, dark ? 2 : 1);
    spkr_stream_free(&s);
}
static void tfi_range_moving(void) { tfi_range_simulated(0); }
static void tfi_range_dark(void) { tfi_range_simulated(1); }

/* Section 9: PSNR and SSIM on known cases, and SSIM's scratch through an allocator. */
typedef struct eval_alloc { int live, fail; } eval_alloc;
static void *eval_alloc_fn(void *user, size_t size) {
    eval_alloc *e = (eval_alloc *)user;
    if (e->fail) return NULL;
    e->live++;
    return malloc(size);
}
static void eval_free_fn(void *user, void *p) { ((eval_alloc *)user)->live--; free(p); }

static void eval_psnr(void) {
    enum { W = 32, H = 24, N = W * H };
    float a[N], b[N];
    uint8_t a8[N], b8[N];
    int k;
    spkr_sim_test_scene(W, H, a);
    for (k = 0; k < N; k++) b[k] = a[k] + 1.0f;
    CHECK(fabs(spkr_psnr(a, b, N) - 10.0 * log10(255.0 * 255.0)) < 1e-3); /* MSE 1 (up to float rounding of a + 1) */
    CHECK(fabs(spkr_psnr((const float[]){1, 2, 3}, (const float[]){1, 2, 3}, 3) - 100.0) < 1e-9);
    for (k = 0; k < N; k++) { a8[k] = (uint8_t)(k % 200); b8[k] = (uint8_t)(k % 200 + (k % 3 == 0 ? 3 : 0)); }
    CHECK(fabs(spkr_psnr_u8(a8, b8, N) - 10.0 * log10(255.0 * 255.0 / 3.0)) < 1e-9); /* MSE 9 * 1/3 */
    CHECK(spkr_psnr_u8(a8, a8, N) == 100.0);
}

static void eval_ssim_properties(void) {
    enum { W = 32, H = 24, N = W * H };
    float a[N], b[N], c[N];
    int k;
    spkr_sim_test_scene(W, H, a);
    for (k = 0; k < N; k++) { b[k] = a[k] + 1.0f; c[k] = 255.0f - a[k]; }
    CHECK(fabs(spkr_ssim(a, a, W, H) - 1.0) < 1e-9);
    CHECK(spkr_ssim(a, b, W, H) > 0.99 && spkr_ssim(a, c, W, H) < 0.0); /* an inverted image correlates negatively */
    CHECK(fabs(spkr_ssim(a, a, 5, 3) - 1.0) < 1e-9); /* smaller than the window: clipped */
}

static void eval_ssim_allocator(void) {
    enum { W = 32, H = 24, N = W * H };
    float a[N], b[N];
    eval_alloc ea = {0, 0};
    spkr_allocator al;
    int k;
    spkr_sim_test_scene(W, H, a);
    for (k = 0; k < N; k++) b[k] = a[k] + 1.0f;
    al.alloc_fn = eval_alloc_fn; al.free_fn = eval_free_fn; al.user = &ea;
    CHECK(fabs(spkr_ssim_alloc(a, b, W, H, &al) - spkr_ssim(a, b, W, H)) < 1e-12 && ea.live == 0);
    ea.fail = 1;
    CHECK(spkr_ssim_alloc(a, b, W, H, &al) == 0.0 && ea.live == 0);
}

/* SSIM as Wang et al. 2004 define it, written out plainly: at every position
   where the 11x11 window fits (every pixel for an image under 11 px, the
   window then clipped to the image and its weights renormalised), Gaussian
   weighted (sigma 1.5) means, variances and covariance, C1 = (0.01 L)^2,
   C2 = (0.03 L)^2, L = 255, and the mean of the SSIM map. */
static double ssim_reference(const float *a, const float *b, int w, int h) {
    const double c1 = (0.01 * 255.0) * (0.01 * 255.0), c2 = (0.03 * 255.0) * (0.03 * 255.0);
    double g[11][11], total = 0.0;
    int i, j, cx, cy, count = 0;
    int x0 = w >= 11 ? 5 : 0, x1 = w >= 11 ? w - 6 : w - 1, y0 = h >= 11 ? 5 : 0, y1 = h >= 11 ? h - 6 : h - 1;
    for (j = 0; j < 11; j++)
        for (i = 0; i < 11; i++) g[j][i] = exp(-((i - 5) * (i - 5) + (j - 5) * (j - 5)) / (2.0 * 1.5 * 1.5));
    for (cy = y0; cy <= y1; cy++)
        for (cx = x0; cx <= x1; cx++) {
            double ws = 0.0, ma = 0.0, mb = 0.0, saa = 0.0, sbb = 0.0, sab = 0.0, va, vb, cov;
            for (j = 0; j < 11; j++)
                for (i = 0; i < 11; i++) {
                    int x = cx + i - 5, y = cy + j - 5;
                    double wt, pa, pb;
                    if (x < 0 || x >= w || y < 0 || y >= h) continue;
                    wt = g[j][i];
                    pa = a[y * w + x];
                    pb = b[y * w + x];
                    ws += wt; ma += wt * pa; mb += wt * pb; saa += wt * pa * pa; sbb += wt * pb * pb; sab += wt * pa * pb;
                }
            ma /= ws; mb /= ws;
            va = saa / ws - ma * ma;
            vb = sbb / ws - mb * mb;
            cov = sab / ws - ma * mb;
            total += (2.0 * ma * mb + c1) * (2.0 * cov + c2) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
            count++;
        }
    return total / count;
}

/* Known answers: spkr_ssim equals the reference within 1e-6 on pairs that
   differ in structure, contrast and brightness, at several sizes. */
static void eval_ssim_reference(void) {
    static const int sizes[][2] = {{48, 36}, {23, 17}, {11, 11}, {64, 12}, {9, 7}};
    size_t si;
    for (si = 0; si < sizeof(sizes) / sizeof(sizes[0]); si++) {
        int w = sizes[si][0], h = sizes[si][1], x, y, pair;
        size_t n = (size_t)w * h, k;
        float *a = (float *)malloc(n * sizeof(float)), *b = (float *)malloc(n * sizeof(float));
        uint64_t seed = 77u + si;
        REQUIRE_ELSE(a && b, free(a); free(b));
        spkr_sim_test_scene(w, h, a);
        for (pair = 0; pair < 4; pair++) {
            double got, want;
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++) {
                    size_t q = (size_t)y * w + x;
                    double v;
                    seed = seed * 6364136223846793005ull + 1442695040888963407ull;
                    v = (double)(seed >> 40) / (double)(1u << 24); /* uniform 0..1 */
                    if (pair == 0) b[q] = a[q] + (float)(90.0 * (v - 0.5)); /* noise */
                    else if (pair == 1) b[q] = 0.6f * a[q] + 30.0f; /* contrast and brightness */
                    else if (pair == 2) b[q] = a[(size_t)y * w + (x + 2) % w]; /* shifted structure */
                    else { a[q] = (float)(255.0 * v); b[q] = (float)(255.0 * (1.0 - v) * 0.5 + 60.0 * (x % 3)); }
                }
            got = spkr_ssim(a, b, w, h);
            want = ssim_reference(a, b, w, h);
            CHECKF(fabs(got - want) < 1e-6, "%dx%d pair %d: spkr_ssim %.9f, reference %.9f", w, h, pair, got, want);
            CHECKF(fabs(spkr_ssim(b, a, w, h) - want) < 1e-6, "%dx%d pair %d, images swapped: spkr_ssim %.9f", w, h, pair, spkr_ssim(b, a, w, h));
            /* the pairs are not trivial: far from 1 */
            CHECKF(want < 0.97, "%dx%d pair %d: SSIM %.4f", w, h, pair, want);
        }
        for (k = 0; k < n; k++) b[k] = a[k];
        CHECK(fabs(spkr_ssim(a, b, w, h) - 1.0) < 1e-9);
        free(a);
        free(b);
    }
}

/* --- with --data: the shared files --------------------------------------- */

static float *load_png(const char *path, int *w, int *h) {
    int c, k;
    unsigned char *p = stbi_load(path, w, h, &c, 1);
    float *f;
    if (!p) return NULL;
    f = (float *)malloc(sizeof(float) * (size_t)(*w) * (*h));
    if (f) for (k = 0; k < (*w) * (*h); k++) f[k] = p[k];
    stbi_image_free(p);
    return f;
}

/* TFP PSNRs listed in ../shared/data/README.md (rate 0.6, frame 151). */
static void data_reds_tfp(void) {
    static const struct { const char *name; double psnr[4]; } files[] = {
        {"200_part1", {25.38, 29.05, 31.55, 29.78}},
        {"200_part3", {25.23, 28.40, 28.81, 26.27}},
        {"203_part2", {24.30, 25.69, 23.47, 20.62}},
    };
    static const int windows[4] = {13, 21, 41, 81};
    static float rate[400 * 250], rec[400 * 250];
    static uint8_t g[400 * 250];
    char path[1024];
    size_t f;
    int wi;
    for (f = 0; f < sizeof(files) / sizeof(files[0]); f++) {
        spkr_decode_desc dd;
        spkr_stream s;
        int gw, gh;
        float *gt;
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
            CHECK_OK(tfp(&s, 151, windows[wi], rate));
            spkr_rate_to_gray(rate, 400 * 250, 0.6f, g);
            for (k = 0; k < 400 * 250; k++) rec[k] = g[k];
            p = spkr_psnr(rec, gt, 400 * 250);
            CHECKF(fabs(p - files[f].psnr[wi]) < 0.2, "%s TFP-%d: %.2f dB, README %.2f", files[f].name, windows[wi], p,
                   files[f].psnr[wi]);
        }
        free(gt);
        spkr_stream_free(&s);
    }
}

/* The real capture: 248x250, 200 frames, dark (rate about 0.03). */
static void data_real_exposure(void) {
    char path[1024];
    spkr_decode_desc dd;
    spkr_stream s;
    float white;
    memset(&dd, 0, sizeof(dd));
    dd.format.width = 248;
    snprintf(path, sizeof(path), "%s/real/uhsr_helicopter_248x250_200f.dat", spkr_test_data_dir);
    REQUIRE_OK(spkr_decode_file(path, &dd, &s, NULL));
    CHECK(s.frames == 200);
    white = spkr_auto_white_rate(&s);
    CHECKF(white > 0.01f && white < 0.5f, "real capture auto white %.4f", white);
    spkr_stream_free(&s);
}

const test_case test_infer_cases[] = {
    {"infer/tfi/eq8", tfi_eq8, 0},
    {"infer/tfi/eq9", tfi_eq9, 0},
    {"infer/tfi/short_search", tfi_short_search, 0},
    {"infer/tfi/stream_ends", tfi_stream_ends, 0},
    {"infer/tfi/range_random", tfi_range_random, 0},
    {"infer/tfi/range_moving", tfi_range_moving, 0},
    {"infer/tfi/range_dark", tfi_range_dark, 0},
    {"infer/tfp/known_answers", tfp_known_answers, 0},
    {"infer/bad_calls", bad_calls, 0},
    {"infer/gray", gray_conversion, 0},
    {"infer/simulated_static", simulated_static, 0},
    {"infer/census/summary", census_summary, 0},
    {"infer/census/long", census_long, 0},
    {"eval/psnr", eval_psnr, 0},
    {"eval/ssim/properties", eval_ssim_properties, 0},
    {"eval/ssim/allocator", eval_ssim_allocator, 0},
    {"eval/ssim/reference", eval_ssim_reference, 0},
    {"infer/data/reds_tfp", data_reds_tfp, 1},
    {"infer/data/real_exposure", data_real_exposure, 1},
    {NULL, NULL, 0}};
