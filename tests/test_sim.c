/* test_sim.c - section 3: the simulator's statistics, determinism, motion
   and ground truth. */
#include "test.h"
#include <stdlib.h>
#include <string.h>

static uint64_t fnv1a(const uint8_t *p, size_t n) {
    uint64_t h = 1469598103934665603ull;
    size_t i;
    for (i = 0; i < n; i++) { h ^= p[i]; h *= 1099511628211ull; }
    return h;
}

static void fill(float *img, size_t n, float v) { size_t k; for (k = 0; k < n; k++) img[k] = v; }

static double mean_rate(const spkr_stream *s) {
    uint64_t total = 0;
    int t, x, y;
    for (t = 0; t < s->frames; t++)
        for (y = 0; y < s->height; y++)
            for (x = 0; x < s->width; x++) total += (uint64_t)spkr_spike(s, x, y, t);
    return (double)total / ((double)s->frames * s->width * s->height);
}

/* Mean firing rate is rate * I / 255, with and without photon noise. */
static void statistics_mean_rate(void) {
    static const float grays[] = {10.0f, 100.0f, 200.0f, 255.0f};
    float img[16 * 16];
    spkr_image im = {16, 16, img};
    spkr_sim_desc d;
    spkr_stream s;
    size_t g;
    for (g = 0; g < sizeof(grays) / sizeof(grays[0]); g++) {
        double want, got;
        fill(img, 256, grays[g]);
        memset(&d, 0, sizeof(d));
        d.images = &im; d.image_count = 1; d.rate = 0.6f; d.seed = 5;
        want = 0.6 * grays[g] / 255.0;
        REQUIRE_OK(spkr_simulate(&d, 2000, &s));
        got = mean_rate(&s);
        /* noise-free: each pixel's count is within one spike of polls * rate */
        CHECKF(fabs(got - want) < 1.0 / 2000 + 1e-6, "gray %g: mean rate %g, want %g", grays[g], got, want);
        spkr_stream_free(&s);
        d.photons = 20.0f; /* Poisson photon noise: same mean, within 3 standard errors and then some */
        REQUIRE_OK(spkr_simulate(&d, 2000, &s));
        got = mean_rate(&s);
        CHECKF(fabs(got - want) < 0.01 * want + 0.002, "gray %g with photon noise: mean rate %g, want %g", grays[g], got, want);
        spkr_stream_free(&s);
    }
}

/* A lamp's flicker (flicker, flicker_period): the ground truth of poll n is
   the scene's light times 1 + D sin(2 pi n / P), clamped to 255; the firing
   follows it (over each quarter period the mean rate is that of the mean
   light, within a spike per pixel); over whole periods it is the steady
   light's; the default period is 200 polls; out-of-range values are refused. */
static void flicker(void) {
    float img[16 * 16], gt[16 * 16];
    spkr_image im = {16, 16, img};
    spkr_sim_desc d;
    spkr_sim sim;
    spkr_stream s;
    int n, q, t, k;
    fill(img, 256, 100.0f);
    img[0] = 250.0f; /* clamped at the crests */
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.rate = 0.6f; d.seed = 3; d.flicker = 0.4f;
    REQUIRE_OK(spkr_sim_init(&sim, &d));
    CHECK(sim.desc.flicker_period == 200.0f);
    for (n = 0; n < 400; n += 7) {
        double lamp = 1.0 + 0.4 * sin(6.283185307179586 * n / 200.0), want0 = 250.0 * lamp;
        REQUIRE_OK(spkr_sim_ground_truth(&sim, n, gt));
        CHECKF(fabs(gt[1] - 100.0 * lamp) < 1e-3, "poll %d: %g, want %g", n, gt[1], 100.0 * lamp);
        CHECKF(fabs(gt[0] - (want0 < 255.0 ? want0 : 255.0)) < 1e-3, "poll %d, bright pixel: %g", n, gt[0]);
    }
    spkr_sim_free(&sim);
    REQUIRE_OK(spkr_simulate(&d, 800, &s));
    for (q = 0; q < 16; q++) { /* quarter periods of 50 polls: the mean light of each, against the counts */
        double light = 0.0, want, got = 0.0;
        for (t = q * 50; t < q * 50 + 50; t++) light += 100.0 * (1.0 + 0.4 * sin(6.283185307179586 * t / 200.0));
        want = 0.6 * light / 255.0; /* spikes over the quarter */
        for (k = 1; k < 256; k++)
            for (t = q * 50; t < q * 50 + 50; t++) got += spkr_spike(&s, k % 16, k / 16, t);
        got /= 255.0;
        CHECKF(fabs(got - want) <= 1.0 + 1e-9, "quarter %d: %g spikes per pixel, want %g", q, got, want);
    }
    spkr_stream_free(&s);
    d.flicker = 1.5f;
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    d.flicker = (float)NAN;
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    d.flicker = 0.3f; d.flicker_period = 1.0f;
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT);
}

/* Dark current adds its rate; a black scene then fires at exactly that rate. */
static void statistics_dark_current(void) {
    float img[16 * 16];
    spkr_image im = {16, 16, img};
    spkr_sim_desc d;
    spkr_stream s;
    fill(img, 256, 0.0f);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.dark = 0.01f;
    REQUIRE_OK(spkr_simulate(&d, 2000, &s));
    CHECKF(fabs(mean_rate(&s) - 0.01) < 0.001, "dark rate %g", mean_rate(&s));
    spkr_stream_free(&s);
}

/* Hot pixels fire at every poll; about hot_fraction of them. */
static void statistics_hot_pixels(void) {
    float img[16 * 16];
    spkr_image im = {16, 16, img};
    spkr_sim_desc d;
    spkr_stream s;
    int x, y, hot = 0;
    fill(img, 256, 0.0f);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.hot_fraction = 0.1f;
    REQUIRE_OK(spkr_simulate(&d, 50, &s));
    for (y = 0; y < 16; y++)
        for (x = 0; x < 16; x++) {
            int t, c = 0;
            for (t = 0; t < 50; t++) c += spkr_spike(&s, x, y, t);
            CHECK(c == 0 || c == 50);
            hot += c == 50;
        }
    CHECKF(hot >= 12 && hot <= 42, "%d hot pixels of 256 at 10%%", hot);
    spkr_stream_free(&s);
}

/* The fixed-pattern spreads change single pixels but not the mean much. */
static void statistics_fixed_pattern(void) {
    float img[16 * 16];
    spkr_image im = {16, 16, img};
    spkr_sim_desc d;
    spkr_stream s;
    fill(img, 256, 128.0f);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.gain_spread = 0.05f; d.threshold_spread = 0.05f;
    REQUIRE_OK(spkr_simulate(&d, 1000, &s));
    CHECKF(fabs(mean_rate(&s) - 0.6 * 128 / 255) < 0.02, "mean with spreads %g", mean_rate(&s));
    spkr_stream_free(&s);
}

static void determinism(void) {
    float img[40 * 16];
    spkr_image im = {40, 16, img};
    spkr_sim_desc d;
    spkr_stream a, b;
    spkr_sim_test_scene(40, 16, img);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.seed = 42; d.photons = 8.0f; d.dark = 0.002f;
    d.gain_spread = 0.02f; d.threshold_spread = 0.03f; d.hot_fraction = 0.01f;
    d.motion.vx = 0.3; d.motion.rotation = 0.001; d.motion.zoom = 0.0005;
    REQUIRE_OK(spkr_simulate(&d, 64, &a));
    REQUIRE_OK_ELSE(spkr_simulate(&d, 64, &b), spkr_stream_free(&a));
    CHECK(memcmp(a.bits, b.bits, (size_t)64 * a.frame_bytes) == 0);
    /* The stream of this seed on every platform: a checksum recorded once
       (x86-64 gcc); it changes only when the simulator's model changes. */
    CHECKF(fnv1a(a.bits, (size_t)64 * a.frame_bytes) == 0x64a433ce87132549ull, "checksum %016llx",
           (unsigned long long)fnv1a(a.bits, (size_t)64 * a.frame_bytes));
    spkr_stream_free(&b);
    d.seed = 43;
    REQUIRE_OK_ELSE(spkr_simulate(&d, 64, &b), spkr_stream_free(&a));
    CHECK(memcmp(a.bits, b.bits, (size_t)64 * a.frame_bytes) != 0);
    spkr_stream_free(&a);
    spkr_stream_free(&b);
}

/* The sensor stepped poll by poll gives the frames spkr_simulate gives. */
static void step_matches_simulate(void) {
    enum { W = 24, H = 10, N = 30 };
    float img[W * H];
    spkr_image im = {W, H, img};
    spkr_sim_desc d;
    spkr_sim sim;
    spkr_stream s;
    uint8_t frame[(W * H + 7) / 8];
    int t, same = 1;
    spkr_sim_test_scene(W, H, img);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.seed = 17; d.photons = 6.0f; d.motion.vx = 0.4;
    REQUIRE_OK(spkr_simulate(&d, N, &s));
    REQUIRE_OK_ELSE(spkr_sim_init(&sim, &d), spkr_stream_free(&s));
    for (t = 0; t < N; t++) {
        CHECK_OK(spkr_sim_step(&sim, frame));
        same &= memcmp(frame, s.bits + (size_t)t * s.frame_bytes, sizeof(frame)) == 0;
    }
    CHECK(same && sim.poll == N);
    spkr_sim_free(&sim);
    spkr_stream_free(&s);
}

/* Ground truth follows the motion convention: content moves by (vx, vy) per poll. */
static void ground_truth_translation(void) {
    enum { W = 48, H = 32 };
    float img[W * H], g0[W * H], g3[W * H];
    spkr_image im = {W, H, img};
    spkr_sim_desc d;
    spkr_sim sim;
    int x, y, ok = 1;
    spkr_sim_test_scene(W, H, img);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.motion.vx = 1.0; d.motion.vy = -2.0;
    REQUIRE_OK(spkr_sim_init(&sim, &d));
    CHECK_OK(spkr_sim_ground_truth(&sim, 0, g0));
    CHECK(memcmp(g0, img, sizeof(img)) == 0); /* poll 0 is the image itself */
    CHECK_OK(spkr_sim_ground_truth(&sim, 3, g3));
    for (y = 8; y < H - 8; y++)
        for (x = 8; x < W - 8; x++) ok &= g3[y * W + x] == img[(y + 6) * W + (x - 3)];
    CHECK(ok);
    spkr_sim_free(&sim);
}

/* A half-pixel move is the average of the neighbours (bilinear sampling). */
static void ground_truth_half_pixel(void) {
    enum { W = 48, H = 32 };
    float img[W * H], g1[W * H];
    spkr_image im = {W, H, img};
    spkr_sim_desc d;
    spkr_sim sim;
    int x, y, ok = 1;
    spkr_sim_test_scene(W, H, img);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.motion.vx = 0.5;
    REQUIRE_OK(spkr_sim_init(&sim, &d));
    CHECK_OK(spkr_sim_ground_truth(&sim, 1, g1));
    for (y = 1; y < H - 1; y++)
        for (x = 1; x < W - 1; x++) ok &= fabsf(g1[y * W + x] - 0.5f * (img[y * W + x - 1] + img[y * W + x])) < 1e-3f;
    CHECK(ok);
    spkr_sim_free(&sim);
}

/* A quarter turn about the centre maps columns to rows. */
static void ground_truth_quarter_turn(void) {
    float sq[32 * 32], r1[32 * 32];
    spkr_image ims = {32, 32, sq};
    spkr_sim_desc d;
    spkr_sim sim;
    int x, y, ok = 1;
    spkr_sim_test_scene(32, 32, sq);
    memset(&d, 0, sizeof(d));
    d.images = &ims; d.image_count = 1; d.motion.rotation = 3.14159265358979323846 / 2;
    REQUIRE_OK(spkr_sim_init(&sim, &d));
    CHECK_OK(spkr_sim_ground_truth(&sim, 1, r1));
    /* screen y points down: a counter-clockwise turn sends (x, y) to (y, 31 - x) about the centre */
    for (y = 0; y < 32; y++)
        for (x = 0; x < 32; x++) ok &= fabsf(r1[(31 - x) * 32 + y] - sq[y * 32 + x]) < 1e-2f;
    CHECK(ok);
    spkr_sim_free(&sim);
}

/* An image sequence is interpolated linearly in time. */
static void ground_truth_sequence(void) {
    enum { W = 48, H = 32 };
    float black[W * H], white[W * H], g5[W * H];
    spkr_image seq[2] = {{W, H, black}, {W, H, white}};
    spkr_sim_desc d;
    spkr_sim sim;
    fill(black, W * H, 0.0f);
    fill(white, W * H, 200.0f);
    memset(&d, 0, sizeof(d));
    d.images = seq; d.image_count = 2; d.polls_per_image = 10;
    REQUIRE_OK(spkr_sim_init(&sim, &d));
    CHECK_OK(spkr_sim_ground_truth(&sim, 5, g5));
    CHECK(fabsf(g5[100] - 100.0f) < 1e-3f);
    CHECK_OK(spkr_sim_ground_truth(&sim, 50, g5)); /* after the last image: the last image */
    CHECK(fabsf(g5[100] - 200.0f) < 1e-3f);
    spkr_sim_free(&sim);
}

/* A path callback: poll n is moved by (n, 0) until 4, then held. */
static spkr_pose step_path(void *user, int64_t poll) {
    spkr_pose p = {0.0, 0.0, 0.0, 1.0};
    (void)user;
    p.dx = (double)(poll < 4 ? poll : 4);
    return p;
}

static void path(void) {
    enum { W = 24, H = 16 };
    float img[W * H], g2[W * H], g9[W * H];
    spkr_image im = {W, H, img};
    spkr_sim_desc d;
    spkr_sim sim;
    int x, y, ok = 1;
    spkr_sim_test_scene(W, H, img);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.path = step_path;
    d.motion.vx = 100.0; /* ignored: the path wins */
    REQUIRE_OK(spkr_sim_init(&sim, &d));
    CHECK_OK(spkr_sim_ground_truth(&sim, 2, g2));
    CHECK_OK(spkr_sim_ground_truth(&sim, 9, g9));
    for (y = 0; y < H; y++)
        for (x = 4; x < W; x++) ok &= g2[y * W + x] == img[y * W + x - 2] && g9[y * W + x] == img[y * W + x - 4];
    CHECK(ok);
    spkr_sim_free(&sim);
}

static void bad_desc(void) {
    float img[8];
    spkr_image im = {8, 1, img};
    spkr_sim_desc d;
    spkr_sim sim;
    fill(img, 8, 1.0f);
    memset(&d, 0, sizeof(d));
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT); /* no images */
    d.images = &im; d.image_count = 1;
    d.rate = 1.5f;
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    d.rate = (float)NAN;
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    d.rate = 0.5f; d.photons = -1.0f;
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    d.photons = 0.0f; d.motion.vx = INFINITY;
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    d.motion.vx = 0.0; d.width = -3;
    CHECK(spkr_sim_init(&sim, &d) != SPKR_OK);
    d.width = 0; im.width = 0;
    CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_BAD_DIMENSIONS);
}

/* Non-finite pixels are refused by spkr_sim_init; made non-finite later,
   they are defined (the light is clamped to 0..255, NaN is black): no
   undefined float-to-integer conversion (UBSan in make sanitize). */
static void non_finite_pixels(void) {
    float img[8], specials[3];
    spkr_image im = {8, 1, img};
    spkr_sim_desc d;
    spkr_stream s;
    spkr_sim sim;
    uint8_t frame[1];
    float truth[8];
    int i, t, fired_nan = 0, fired_far = 0;
    specials[0] = (float)NAN; specials[1] = (float)INFINITY; specials[2] = -(float)INFINITY;
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.rate = 0.5f; d.seed = 2;
    for (i = 0; i < 3; i++) {
        fill(img, 8, 128.0f);
        img[1] = specials[i];
        CHECK(spkr_simulate(&d, 10, &s) == SPKR_ERROR_INVALID_ARGUMENT);
        CHECK(spkr_sim_init(&sim, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    }
    fill(img, 8, 128.0f);
    REQUIRE_OK(spkr_sim_init(&sim, &d));
    img[1] = (float)NAN; /* the scene is not copied: changed behind the simulator's back */
    for (t = 0; t < 400; t++) {
        CHECK_OK(spkr_sim_step(&sim, frame));
        fired_nan += (frame[0] >> 1) & 1;
        fired_far += (frame[0] >> 6) & 1;
    }
    CHECKF(fired_nan == 0, "the NaN pixel fired %d times", fired_nan);
    CHECKF(fired_far >= 99 && fired_far <= 102, "gray 128 fired %d times in 400 polls at rate 0.5", fired_far);
    CHECK_OK(spkr_sim_ground_truth(&sim, 10, truth));
    CHECK(truth[1] == 0.0f && truth[6] == 128.0f);
    spkr_sim_free(&sim);
}

const test_case test_sim_cases[] = {
    {"sim/statistics/mean_rate", statistics_mean_rate, 0},
    {"sim/statistics/dark_current", statistics_dark_current, 0},
    {"sim/statistics/hot_pixels", statistics_hot_pixels, 0},
    {"sim/statistics/fixed_pattern", statistics_fixed_pattern, 0},
    {"sim/determinism", determinism, 0},
    {"sim/step_matches_simulate", step_matches_simulate, 0},
    {"sim/ground_truth/translation", ground_truth_translation, 0},
    {"sim/ground_truth/half_pixel", ground_truth_half_pixel, 0},
    {"sim/ground_truth/quarter_turn", ground_truth_quarter_turn, 0},
    {"sim/ground_truth/sequence", ground_truth_sequence, 0},
    {"sim/path", path, 0},
    {"sim/flicker", flicker, 0},
    {"sim/bad_desc", bad_desc, 0},
    {"sim/non_finite_pixels", non_finite_pixels, 0},
    {NULL, NULL, 0}};
