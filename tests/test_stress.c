/* test_stress.c - numerical stress tests: streams at the edges of what the
   reconstruction sees (no light, light at every poll, one spike, hot and dead
   pixels, firing rates from 1e-4 to 1, constant scenes, extreme sensor noise,
   one-pixel-wide images). Whatever the input, rates must be finite and in
   [0, 1], and the same call twice must give the same bytes; gray levels must
   be what spkr_rate_to_gray promises (255 * rate / white rate, rounded and
   clamped to 0..255: 0 for no light, 255 at and above the white rate,
   monotone in the rate). Where the right answer is known exactly, it is
   checked too. */
#include "test.h"
#include <stdlib.h>
#include <string.h>

static spkr_result tfi(const spkr_stream *s, int t, int m, int search, float *rate) {
    spkr_tfi_desc d;
    d.cycles = m;
    d.search = search;
    return spkr_tfi(s, t, &d, rate);
}
static spkr_result tfp(const spkr_stream *s, int t, int window, float *rate) {
    spkr_tfp_desc d;
    d.window = window;
    return spkr_tfp(s, t, &d, rate);
}

/* Gray levels of rates against what spkr_rate_to_gray promises, computed
   here: g = 255 * rate / white (white <= 1e-6: 1), 0 for rate <= 0 or NaN,
   255 from g >= 254.5 on, else within half a level of g; and monotone: a
   higher rate never gets a lower gray level. Returns the number of pixels
   that break a rule (and prints the first). */
typedef struct gray_pair { float rate; uint8_t gray; } gray_pair;
static int cmp_gray_pair(const void *x, const void *y) {
    const gray_pair *a = (const gray_pair *)x, *b = (const gray_pair *)y;
    if (a->rate != b->rate) return a->rate < b->rate ? -1 : 1;
    return (int)a->gray - (int)b->gray;
}
static int gray_errors(const float *rate, const uint8_t *gray, size_t n, float white, const char *what) {
    double scale = 255.0 / (white > 1e-6f ? white : 1.0f);
    gray_pair *pairs = (gray_pair *)malloc(n * sizeof(gray_pair));
    size_t k, m = 0;
    int bad = 0;
    for (k = 0; k < n; k++) {
        double want = (double)rate[k] * scale;
        int ok;
        if (!(rate[k] > 0.0f)) ok = gray[k] == 0;              /* no light (and NaN): black */
        else if (want >= 254.5 + 1e-3) ok = gray[k] == 255;   /* at and above the white rate: white */
        else if (want >= 254.5 - 1e-3) ok = gray[k] >= 254;   /* (float rounding at the edge) */
        else ok = fabs((double)gray[k] - want) <= 0.5 + 1e-3;
        if (!ok && bad++ == 0)
            fprintf(stderr, "%s: pixel %zu rate %g white %g: gray %d, want %.3f\n", what, k, rate[k], white, gray[k], want);
        if (pairs && rate[k] == rate[k]) { pairs[m].rate = rate[k]; pairs[m].gray = gray[k]; m++; }
    }
    if (pairs) {
        qsort(pairs, m, sizeof(gray_pair), cmp_gray_pair);
        for (k = 1; k < m; k++)
            if (pairs[k].gray < pairs[k - 1].gray || (pairs[k].rate == pairs[k - 1].rate && pairs[k].gray != pairs[k - 1].gray)) {
                if (bad++ == 0)
                    fprintf(stderr, "%s: not monotone: rate %g -> %d, rate %g -> %d\n", what, pairs[k - 1].rate,
                            pairs[k - 1].gray, pairs[k].rate, pairs[k].gray);
            }
        free(pairs);
    } else {
        bad++;
    }
    return bad;
}

/* A stream of w x h pixels and `frames` polls; fill(x, y, t) gives each bit. */
typedef int (*stress_fill_fn)(int x, int y, int t, void *user);
static int stress_make(spkr_stream *s, int w, int h, int frames, stress_fill_fn fill, void *user) {
    int x, y, t;
    if (stream_new(s, w, h) != SPKR_OK) return 0;
    if (spkr_stream_reserve(s, frames) != SPKR_OK) { spkr_stream_free(s); return 0; }
    for (t = 0; t < frames; t++) {
        uint8_t *f = s->bits + (size_t)t * s->frame_bytes;
        memset(f, 0, s->frame_bytes);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                size_t k = (size_t)y * (size_t)w + (size_t)x;
                if (fill(x, y, t, user)) f[k >> 3] = (uint8_t)(f[k >> 3] | (1u << (k & 7)));
            }
        s->frames++;
    }
    return 1;
}
static int fill_zero(int x, int y, int t, void *u) { (void)x; (void)y; (void)t; (void)u; return 0; }
static int fill_one(int x, int y, int t, void *u) { (void)x; (void)y; (void)t; (void)u; return 1; }
static int fill_single(int x, int y, int t, void *u) { (void)u; return x == 2 && y == 1 && t == 30; }
/* pixel x fires every (x+1)-th poll: rates 1, 1/2, ... 1/w, exactly periodic */
static int fill_periodic(int x, int y, int t, void *u) { (void)y; (void)u; return t % (x + 1) == 0; }

/* Every reconstruction of poll t: TFI m = 1..5, TFP (default and whole-stream
   windows), each twice; rates finite in [0, 1], identical bytes both times;
   gray through the stream's automatic white rate, checked against the
   conversion's definition. Returns the TFP (window 41) rates in tfp_out when
   it is not NULL. */
static void stress_reconstruct(const spkr_stream *s, int t, const char *what, float *tfp_out) {
    size_t n = (size_t)s->width * (size_t)s->height, k;
    float *a = (float *)malloc(n * sizeof(float)), *b = (float *)malloc(n * sizeof(float));
    uint8_t *ga = (uint8_t *)malloc(n), *gb = (uint8_t *)malloc(n);
    float white = spkr_auto_white_rate(s);
    int method, bad = 0, differ = 0, bad_gray = 0;
    CHECKF(a && b && ga && gb, "%s: out of memory", what);
    if (!a || !b || !ga || !gb) { free(a); free(b); free(ga); free(gb); return; }
    CHECKF(isfinite(white) && white >= 1e-6f && white <= 1.0f, "%s: white rate %g", what, white);
    CHECKF(spkr_auto_white_rate(s) == white, "%s: auto exposure not deterministic", what);
    for (method = 0; method < 7; method++) {
        spkr_result ra, rb;
        if (method < 5) {
            ra = tfi(s, t, method + 1, 0, a);
            rb = tfi(s, t, method + 1, 0, b);
        } else {
            int window = method == 5 ? 41 : (s->frames > 65535 ? 65535 : s->frames);
            ra = tfp(s, t, window, a);
            rb = tfp(s, t, window, b);
        }
        CHECKF(ra == SPKR_OK && rb == SPKR_OK, "%s: method %d: %s", what, method, spkr_result_string(ra));
        for (k = 0; k < n; k++)
            if (!(isfinite(a[k]) && a[k] >= 0.0f && a[k] <= 1.0f)) bad++;
        if (memcmp(a, b, n * sizeof(float))) differ++;
        spkr_rate_to_gray(a, n, white, ga);
        spkr_rate_to_gray(b, n, white, gb);
        if (memcmp(ga, gb, n)) differ++;
        bad_gray += gray_errors(a, ga, n, white, what);
        if (method == 5 && tfp_out) memcpy(tfp_out, a, n * sizeof(float));
    }
    CHECKF(bad == 0, "%s: %d rates not finite or outside [0, 1]", what, bad);
    CHECKF(differ == 0, "%s: %d results differ between two identical calls", what, differ);
    CHECKF(bad_gray == 0, "%s: %d gray levels wrong", what, bad_gray);
    free(a); free(b); free(ga); free(gb);
}

/* No spike at all: no light, black, and a white rate that cannot divide by zero. */
static void extreme_all_zero(void) {
    spkr_stream s;
    float rate[64];
    uint8_t gray[64];
    int m, k;
    REQUIRE(stress_make(&s, 8, 8, 100, fill_zero, NULL));
    stress_reconstruct(&s, 50, "all zero", NULL);
    for (m = 1; m <= 5; m++) {
        CHECK_OK(tfi(&s, 50, m, 0, rate));
        for (k = 0; k < 64; k++) CHECKF(rate[k] == 0.0f, "all zero: m %d rate %g", m, rate[k]);
    }
    spkr_rate_to_gray(rate, 64, spkr_auto_white_rate(&s), gray);
    for (k = 0; k < 64; k++) CHECK(gray[k] == 0);
    spkr_stream_free(&s);
}

/* A spike at every poll: rate 1 with every method away from the ends, white;
   at the first and last poll too, and every TFI stays in range. */
static void extreme_all_one(void) {
    spkr_stream s;
    float rate[64];
    uint8_t gray[64];
    int m, k;
    REQUIRE(stress_make(&s, 8, 8, 100, fill_one, NULL));
    stress_reconstruct(&s, 50, "all one", NULL);
    for (m = 1; m <= 5; m++) {
        CHECK_OK(tfi(&s, 50, m, 0, rate));
        for (k = 0; k < 64; k++) CHECKF(rate[k] == 1.0f, "all one: m %d rate %g", m, rate[k]);
    }
    CHECK_OK(tfp(&s, 0, 41, rate));
    for (k = 0; k < 64; k++) CHECK(rate[k] == 1.0f);
    CHECK(spkr_auto_white_rate(&s) == 1.0f); /* every pixel "hot": full scale */
    spkr_rate_to_gray(rate, 64, spkr_auto_white_rate(&s), gray);
    for (k = 0; k < 64; k++) CHECK(gray[k] == 255);
    stress_reconstruct(&s, 0, "all one, first poll", NULL);
    stress_reconstruct(&s, 99, "all one, last poll", NULL);
    /* at the ends the stream-end rule counts over the clipped window: still 1 */
    for (m = 1; m <= 5; m++) {
        CHECK_OK(tfi(&s, 0, m, 0, rate));
        CHECKF(rate[0] == 1.0f && rate[63] == 1.0f, "all one, first poll: m %d rate %g", m, rate[0]);
        CHECK_OK(tfi(&s, 99, m, 0, rate));
        CHECKF(rate[0] == 1.0f && rate[63] == 1.0f, "all one, last poll: m %d rate %g", m, rate[0]);
    }
    spkr_stream_free(&s);
}

static void extreme_all_one_short(void) {
    spkr_stream s;
    REQUIRE(stress_make(&s, 8, 8, 10, fill_one, NULL)); /* < 20 polls: no hot-pixel rule */
    CHECK(spkr_auto_white_rate(&s) == 1.0f);            /* was 1025/1024 before the fix */
    stress_reconstruct(&s, 5, "all one, 10 polls", NULL);
    spkr_stream_free(&s);
}

/* One spike in the whole stream: the longest interval, 1/(2*search), near it; 0 far away. */
static void extreme_single_spike(void) {
    spkr_stream s;
    float rate[40];
    REQUIRE(stress_make(&s, 5, 8, 200, fill_single, NULL));
    stress_reconstruct(&s, 30, "single spike", NULL);
    CHECK_OK(tfi(&s, 31, 1, 0, rate));
    CHECKF(rate[1 * 5 + 2] == 1.0f / 80.0f, "single spike: %g", rate[7]);
    CHECK(rate[0] == 0.0f);
    CHECK_OK(tfi(&s, 150, 1, 0, rate));
    CHECK(rate[1 * 5 + 2] == 0.0f);
    spkr_stream_free(&s);
}

static void extreme_one_poll(void) {
    spkr_stream s;
    REQUIRE(stress_make(&s, 8, 1, 1, fill_one, NULL));
    stress_reconstruct(&s, 0, "one poll", NULL);
    spkr_stream_free(&s);
}

/* Exactly periodic pixels: TFI m = 1..5 and whole-stream TFP know the rate 1/p. */
static void extreme_periodic(void) {
    spkr_stream s;
    float rate[16];
    int m, k;
    REQUIRE(stress_make(&s, 8, 2, 400, fill_periodic, NULL));
    stress_reconstruct(&s, 200, "periodic", NULL);
    for (m = 1; m <= 5; m++) {
        CHECK_OK(tfi(&s, 200, m, 0, rate));
        for (k = 0; k < 8; k++) CHECKF(fabsf(rate[k] - 1.0f / (float)(k + 1)) < 1e-6f, "periodic m %d p %d: %g", m, k + 1, rate[k]);
    }
    spkr_stream_free(&s);
}

/* The gray conversion itself at its edges, for white rates from 1e-6 to 1:
   0 is black, the white rate is 255, half of it mid-gray, beyond it 255,
   negative and NaN rates black, and levels rise with the rate. */
static void gray_known_answers(void) {
    static const float whites[] = {1e-6f, 1e-4f, 0.03f, 0.3f, 0.6f, 1.0f, 0.0f, -1.0f};
    size_t wi;
    for (wi = 0; wi < sizeof(whites) / sizeof(whites[0]); wi++) {
        float white = whites[wi], w = white > 1e-6f ? white : 1.0f, rate[262];
        uint8_t gray[262];
        char what[64];
        int k;
        for (k = 0; k < 256; k++) rate[k] = w * (float)k / 255.0f;
        rate[256] = 0.0f; rate[257] = w; rate[258] = 0.5f * w; rate[259] = 2.0f * w; rate[260] = -0.25f; rate[261] = (float)NAN;
        spkr_rate_to_gray(rate, 262, white, gray);
        snprintf(what, sizeof(what), "white %g", white);
        CHECKF(gray[256] == 0 && gray[257] == 255 && gray[259] == 255 && gray[260] == 0 && gray[261] == 0,
               "%s: 0 -> %d, white -> %d, twice white -> %d, negative -> %d, NaN -> %d", what, gray[256], gray[257],
               gray[259], gray[260], gray[261]);
        CHECKF(gray[258] == 128 || gray[258] == 127, "%s: half the white rate -> %d", what, gray[258]);
        for (k = 0; k < 256; k++) CHECKF(abs((int)gray[k] - k) <= 1, "%s: level %d -> %d", what, k, gray[k]);
        CHECK(gray_errors(rate, gray, 262, white, what) == 0);
    }
}

/* Hot (always firing) and dead (never firing) pixels in a simulated scene:
   exposure ignores the hot ones, so the scene keeps its brightness. */
static void hot_dead_injected(void) {
    float scene[32 * 16];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    int k, t;
    float white;
    for (k = 0; k < 32 * 16; k++) scene[k] = 128.0f;
    im.width = 32; im.height = 16; im.pixels = scene;
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.rate = 0.4f; d.seed = 11;
    REQUIRE_OK(spkr_simulate(&d, 300, &s));
    for (t = 0; t < s.frames; t++) {
        uint8_t *f = s.bits + (size_t)t * s.frame_bytes;
        f[0] = 0xFF;               /* pixels 0..7 hot */
        f[1] = 0x00;               /* pixels 8..15 dead */
    }
    white = spkr_auto_white_rate(&s);
    /* the scene fires at 0.4 * 128/255 = 0.2 spikes per poll: white stays near that, not 1 */
    CHECKF(white > 0.19f && white < 0.23f, "hot pixels moved the white rate to %g", white);
    stress_reconstruct(&s, 150, "hot and dead pixels", NULL);
    spkr_stream_free(&s);
}

/* The simulator's own hot pixels. */
static void hot_dead_simulated(void) {
    float scene[32 * 16];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    int k;
    float white;
    for (k = 0; k < 32 * 16; k++) scene[k] = 128.0f;
    im.width = 32; im.height = 16; im.pixels = scene;
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.rate = 0.4f; d.seed = 11; d.hot_fraction = 0.3f;
    REQUIRE_OK(spkr_simulate(&d, 300, &s));
    white = spkr_auto_white_rate(&s);
    CHECKF(white > 0.19f && white < 0.23f, "simulated hot pixels: white rate %g", white);
    stress_reconstruct(&s, 150, "simulated hot pixels", NULL);
    spkr_stream_free(&s);
}

/* A white scene fired at rate r, for r from 1e-4 to 1: over the whole stream
   TFP counts floor(N r + u) spikes in N polls (u the initial charge in [0,1)),
   so it is within 1/N of r. */
static void rates(void) {
    static const float rates_[] = {1e-4f, 1e-3f, 0.01f, 0.05f, 0.2f, 0.5f, 0.9f, 0.999f, 1.0f};
    float scene[16 * 8], tfp_rate[16 * 8];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    size_t i;
    int k, worst;
    for (k = 0; k < 16 * 8; k++) scene[k] = 255.0f;
    im.width = 16; im.height = 8; im.pixels = scene;
    for (i = 0; i < sizeof(rates_) / sizeof(rates_[0]); i++) {
        char what[64];
        const int frames = 2000;
        memset(&d, 0, sizeof(d));
        d.images = &im; d.image_count = 1; d.rate = rates_[i]; d.seed = 3 + i;
        REQUIRE_OK(spkr_simulate(&d, frames, &s));
        snprintf(what, sizeof(what), "white scene at rate %g", rates_[i]);
        stress_reconstruct(&s, frames / 2, what, NULL);
        CHECK_OK(tfp(&s, frames / 2, frames * 2, tfp_rate));
        worst = -1;
        for (k = 0; k < 16 * 8; k++)
            if (fabsf(tfp_rate[k] - rates_[i]) > 1.0f / frames + 1e-5f) worst = k;
        CHECKF(worst < 0, "rate %g: pixel %d counted %g", rates_[i], worst, worst < 0 ? 0.0 : tfp_rate[worst]);
        spkr_stream_free(&s);
    }
}

/* Constant gray scenes from black to white: every method stays finite and in
   range; TFI m = 1 of a steady rate r sees an interval of floor or ceil(1/r). */
static void constant_levels(void) {
    static const float levels[] = {0.0f, 1.0f, 64.0f, 254.0f, 255.0f};
    float scene[24 * 16];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    size_t i;
    int k;
    im.width = 24; im.height = 16; im.pixels = scene;
    for (i = 0; i < sizeof(levels) / sizeof(levels[0]); i++) {
        char what[64];
        float rate[24 * 16];
        for (k = 0; k < 24 * 16; k++) scene[k] = levels[i];
        memset(&d, 0, sizeof(d));
        d.images = &im; d.image_count = 1; d.seed = 5;
        REQUIRE_OK(spkr_simulate(&d, 240, &s));
        snprintf(what, sizeof(what), "constant gray %g", levels[i]);
        stress_reconstruct(&s, 120, what, NULL);
        CHECK_OK(tfi(&s, 120, 1, 0, rate));
        if (levels[i] >= 64.0f) {
            double r = 0.6 * levels[i] / 255.0;
            int off = 0;
            for (k = 0; k < 24 * 16; k++)
                if (rate[k] < 1.0 / ceil(1.0 / r) - 1e-6 || rate[k] > 1.0 / floor(1.0 / r) + 1e-6) off++;
            CHECKF(off == 0, "%s: %d pixels with an interval not near 1/%g", what, off, r);
        }
        spkr_stream_free(&s);
    }
}

/* The same scene under extreme sensor noise (few photons, full dark current,
   wide gain and threshold spread, hot pixels): every method stays finite and
   in range, and the simulator gives the same stream twice from the same seed. */
static void extreme_noise(void) {
    float scene[24 * 16];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s, s2;
    int k;
    im.width = 24; im.height = 16; im.pixels = scene;
    for (k = 0; k < 24 * 16; k++) scene[k] = (float)((k * 37) % 256);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.seed = 99;
    d.photons = 1.0f; d.dark = 1.0f; d.gain_spread = 1.0f; d.threshold_spread = 0.5f; d.hot_fraction = 0.5f;
    d.motion.vx = 3.5; d.motion.rotation = 0.2; d.motion.zoom = -0.01;
    REQUIRE_OK(spkr_simulate(&d, 200, &s));
    REQUIRE_OK_ELSE(spkr_simulate(&d, 200, &s2), spkr_stream_free(&s));
    CHECK(s.frames == 200 && s2.frames == 200 && !memcmp(s.bits, s2.bits, 200 * s.frame_bytes));
    stress_reconstruct(&s, 0, "extreme noise, first poll", NULL);
    stress_reconstruct(&s, 100, "extreme noise", NULL);
    stress_reconstruct(&s, 199, "extreme noise, last poll", NULL);
    spkr_stream_free(&s);
    spkr_stream_free(&s2);
}

/* 1x8 and 8x1 images: simulated, written, read back in every orientation, and
   reconstructed. */
static void tiny(void) {
    static const int sizes[2][2] = {{1, 8}, {8, 1}};
    static const spkr_orientation orients[3] = {SPKR_ORIENT_FLIP_VERTICAL, SPKR_ORIENT_NONE, SPKR_ORIENT_ROTATE_180};
    float scene[8] = {0, 30, 60, 90, 120, 180, 230, 255};
    int i, o;
    for (i = 0; i < 2; i++) {
        spkr_image im;
        spkr_sim_desc d;
        spkr_stream s, back;
        char what[64];
        im.width = sizes[i][0]; im.height = sizes[i][1]; im.pixels = scene;
        memset(&d, 0, sizeof(d));
        d.images = &im; d.image_count = 1; d.seed = 21;
        REQUIRE_OK(spkr_simulate(&d, 120, &s));
        snprintf(what, sizeof(what), "%dx%d", im.width, im.height);
        stress_reconstruct(&s, 60, what, NULL);
        for (o = 0; o < 3; o++) {
            spkr_format f;
            spkr_decode_desc dd;
            uint8_t buf[120];
            size_t size = 0;
            memset(&f, 0, sizeof(f));
            f.width = im.width; f.height = im.height; f.orientation = orients[o];
            CHECK_OK(spkr_encoded_size(&s, &f, 0, -1, &size));
            CHECK(size == 120);
            CHECK_OK(spkr_encode_memory(&s, &f, 0, -1, buf, sizeof(buf)));
            memset(&dd, 0, sizeof(dd));
            dd.format = f;
            CHECK_OK(spkr_decode_memory(buf, size, &dd, &back, NULL));
            CHECK(back.frames == 120 && !memcmp(back.bits, s.bits, 120));
            spkr_stream_free(&back);
        }
        spkr_stream_free(&s);
    }
}

/* More frames than SPKR_MAX_FRAMES: every decoder says TOO_BIG (the callback
   decoder used to keep the first 2^24 frames and say OK), unless max_frames
   asks for fewer. 8x1 frames are one byte: 2^24 + 1 zero bytes. */
typedef struct stress_zeros { size_t left; } stress_zeros;
static size_t stress_read_zeros(void *user, void *buf, size_t size) {
    stress_zeros *z = (stress_zeros *)user;
    if (size > z->left) size = z->left;
    memset(buf, 0, size);
    z->left -= size;
    return size;
}
static void frame_limit(void) {
    const size_t bytes = (size_t)SPKR_MAX_FRAMES + 1u;
    spkr_decode_desc dd;
    spkr_stream s;
    stress_zeros z;
    uint8_t *buf = (uint8_t *)calloc(bytes, 1);
    REQUIRE(buf != NULL);
    memset(&dd, 0, sizeof(dd));
    dd.format.width = 8;
    dd.format.height = 1;
    CHECK(spkr_decode_memory(buf, bytes, &dd, &s, NULL) == SPKR_ERROR_TOO_BIG);
    z.left = bytes;
    CHECK(spkr_decode_callback(stress_read_zeros, &z, &dd, &s, NULL) == SPKR_ERROR_TOO_BIG);
    dd.max_frames = 5; /* asking for fewer is fine */
    CHECK_OK(spkr_decode_memory(buf, bytes, &dd, &s, NULL));
    CHECK(s.frames == 5);
    spkr_stream_free(&s);
    z.left = bytes;
    CHECK_OK(spkr_decode_callback(stress_read_zeros, &z, &dd, &s, NULL));
    CHECK(s.frames == 5);
    spkr_stream_free(&s);
    free(buf);
}

/* Flow between two images: u, v finite, confidence in [0, 1], the same bits
   twice, and i1 warped back stays in [0, 255]. */
static void stress_flow_pair(const float *i0, const float *i1, int w, int h, const spkr_flow_desc *d, const char *what) {
    size_t n = (size_t)w * (size_t)h, k;
    float *buf = (float *)malloc(7 * n * sizeof(float));
    float *u, *v, *c, *u2, *v2, *c2, *warped;
    int bad = 0;
    CHECK(buf != NULL);
    if (!buf) return;
    u = buf; v = buf + n; c = buf + 2 * n; u2 = buf + 3 * n; v2 = buf + 4 * n; c2 = buf + 5 * n; warped = buf + 6 * n;
    CHECKF(spkr_flow(i0, i1, w, h, d, u, v, c) == SPKR_OK, "%s", what);
    CHECKF(spkr_flow(i0, i1, w, h, d, u2, v2, c2) == SPKR_OK, "%s", what);
    CHECKF(!memcmp(u, u2, n * sizeof(float)) && !memcmp(v, v2, n * sizeof(float)) && !memcmp(c, c2, n * sizeof(float)),
           "%s: flow differs between two identical calls", what);
    CHECK_OK(spkr_warp_bilinear(i1, w, h, u, v, warped, NULL));
    for (k = 0; k < n; k++)
        if (!isfinite(u[k]) || !isfinite(v[k]) || !(c[k] >= 0.0f && c[k] <= 1.0f) ||
            !(warped[k] >= 0.0f && warped[k] <= 255.0f)) bad++;
    CHECKF(bad == 0, "%s: %d pixels with non-finite flow, confidence outside [0, 1] or warped outside [0, 255]", what, bad);
    free(buf);
}

enum { FW = 64, FH = 32 };
static void flow_scene(float *scene) {
    int x, y;
    for (y = 0; y < FH; y++)
        for (x = 0; x < FW; x++) scene[y * FW + x] = (float)(((x / 4 + y / 4) % 2) * 200 + (x * 3) % 50);
}

/* Motion far beyond what the pyramid can reach (a 64x32 scene moved by 40 px
   between the two reconstructions), with and without a pyramid. */
static void flow_beyond_pyramid(void) {
    static float scene[FW * FH], a[FW * FH], b[FW * FH];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    spkr_flow_desc fd;
    float wr;
    int k, variant;
    flow_scene(scene);
    im.width = FW; im.height = FH; im.pixels = scene;
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.seed = 8; d.motion.vx = 4.0; d.motion.vy = -1.0;
    REQUIRE_OK(spkr_simulate(&d, 120, &s));
    wr = spkr_auto_white_rate(&s);
    CHECK_OK(tfp(&s, 20, 21, a));
    CHECK_OK(tfp(&s, 30, 21, b)); /* 40 px right, 10 px up */
    for (k = 0; k < FW * FH; k++) { a[k] = fminf(255.0f, 255.0f * a[k] / wr); b[k] = fminf(255.0f, 255.0f * b[k] / wr); }
    for (variant = 0; variant < 3; variant++) {
        memset(&fd, 0, sizeof(fd));
        if (variant == 1) { fd.levels = 1; fd.finest_level = -1; fd.confidence_fb = 1; } /* no pyramid at all */
        if (variant == 2) { fd.levels = 6; fd.warps = 3; fd.smoothness = 0.01f; fd.presmooth = -1.0f; }
        stress_flow_pair(a, b, FW, FH, &fd, "motion beyond the pyramid");
    }
    spkr_stream_free(&s);
}

/* Flat and saturated images, a hard checkerboard, one-pixel-wide and single-pixel images. */
static void flow_hostile_images(void) {
    static float scene[FW * FH], flat[FW * FH], white[FW * FH], checker[FW * FH];
    spkr_flow_desc fd;
    int x, y;
    flow_scene(scene);
    for (y = 0; y < FH; y++)
        for (x = 0; x < FW; x++) {
            flat[y * FW + x] = 77.0f;
            white[y * FW + x] = 255.0f;
            checker[y * FW + x] = (float)(((x + y) % 2) * 255);
        }
    memset(&fd, 0, sizeof(fd));
    stress_flow_pair(flat, flat, FW, FH, &fd, "flat images");
    stress_flow_pair(flat, white, FW, FH, &fd, "flat to white");
    stress_flow_pair(white, checker, FW, FH, &fd, "white to checkerboard");
    stress_flow_pair(checker, scene, FW, FH, &fd, "checkerboard to scene");
    stress_flow_pair(scene, scene + 8, 8, 1, &fd, "8x1");
    stress_flow_pair(scene, scene + 8, 1, 8, &fd, "1x8");
    stress_flow_pair(scene, scene + 1, 1, 1, &fd, "1x1");
}

/* Reconstructions of very noisy spikes. */
static void flow_extreme_noise(void) {
    static float scene[FW * FH], a[FW * FH], b[FW * FH];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    spkr_flow_desc fd;
    int k;
    flow_scene(scene);
    im.width = FW; im.height = FH; im.pixels = scene;
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.seed = 8; d.motion.vx = 4.0; d.motion.vy = -1.0;
    d.photons = 1.0f; d.dark = 1.0f; d.gain_spread = 1.0f; d.threshold_spread = 0.5f; d.hot_fraction = 0.5f;
    REQUIRE_OK(spkr_simulate(&d, 60, &s));
    CHECK_OK(tfi(&s, 10, 1, 0, a));
    CHECK_OK(tfi(&s, 50, 3, 0, b));
    for (k = 0; k < FW * FH; k++) { a[k] *= 255.0f; b[k] *= 255.0f; }
    memset(&fd, 0, sizeof(fd));
    fd.confidence_fb = 1;
    stress_flow_pair(a, b, FW, FH, &fd, "extreme noise");
    spkr_stream_free(&s);
}

/* A motion-aligned reconstruction of poll k, twice through a streaming
   reconstructor fed frame by frame and once through spkr_reconstruct: rates
   finite in [0, 1], identical bytes, and gray levels (spkr_recon_frame_gray,
   at the white rate the reconstructor settled on) as the conversion
   promises. */
static void stress_mahtf_key(const spkr_stream *s, int k, const spkr_recon_desc *d, const char *what) {
    size_t n = (size_t)s->width * (size_t)s->height, i;
    float *a = (float *)malloc(3 * n * sizeof(float)), *b, *c;
    uint8_t *g = (uint8_t *)malloc(2 * n), *g2;
    spkr_recon r;
    spkr_recon_desc rd = *d;
    spkr_result res;
    int bad = 0, t = 0;
    CHECK(a != NULL && g != NULL);
    if (!a || !g) { free(a); free(g); return; }
    b = a + n; c = a + 2 * n; g2 = g + n;
    rd.width = s->width;
    rd.height = s->height;
    res = spkr_recon_init(&r, &rd);
    CHECKF(res == SPKR_OK, "%s: init: %s", what, spkr_result_string(res));
    if (res != SPKR_OK) { free(a); free(g); return; }
    while (res == SPKR_OK && spkr_recon_ready(&r, k) == SPKR_ERROR_NOT_READY)
        res = t < s->frames ? spkr_recon_push(&r, s->bits + (size_t)t++ * s->frame_bytes) : spkr_recon_finish(&r);
    res = res == SPKR_OK ? spkr_recon_frame(&r, k, a) : res;
    CHECKF(res == SPKR_OK, "%s, poll %d: %s", what, k, spkr_result_string(res));
    CHECKF(spkr_recon_frame(&r, k, b) == SPKR_OK && !memcmp(a, b, n * sizeof(float)), "%s, poll %d: not deterministic", what, k);
    CHECKF(spkr_reconstruct(s, k, d, c) == SPKR_OK && !memcmp(a, c, n * sizeof(float)), "%s, poll %d: one-shot differs", what, k);
    for (i = 0; i < n; i++)
        if (!(isfinite(a[i]) && a[i] >= 0.0f && a[i] <= 1.0f)) bad++;
    CHECKF(bad == 0, "%s, poll %d: %d rates not finite or outside [0, 1]", what, k, bad);
    CHECKF(isfinite(r.white_rate) && r.white_rate >= 1e-6f && r.white_rate <= 1.0f, "%s: white rate %g", what, r.white_rate);
    CHECK_OK(spkr_recon_frame_gray(&r, k, g));
    spkr_rate_to_gray(a, n, r.white_rate, g2);
    CHECKF(!memcmp(g, g2, n), "%s, poll %d: frame_gray differs from rate_to_gray at the white rate %g", what, k, r.white_rate);
    CHECKF(gray_errors(a, g, n, r.white_rate, what) == 0, "%s, poll %d: gray levels wrong", what, k);
    spkr_recon_free(&r);
    free(a);
    free(g);
}

/* A default ltf_radius derived from a short interval is clamped to 8, not refused. */
static void mahtf_radius_clamped(void) {
    spkr_recon_desc d, rd;
    memset(&d, 0, sizeof(d));
    d.width = 32; d.height = 16;
    d.mahtf.ltf_interval = 1;
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.ltf_radius == 8);
    d.mahtf.window = 3;
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.ltf_radius == 1);
}

/* The motion-aligned methods where the least-squares weight fit is
   degenerate (every tap the same: empty, saturated and constant scenes; a
   one-pixel fitting window; no ridge to speak of), with hot pixels, extreme
   noise, and motion far beyond what the flow pyramid reaches; every method,
   both kinds of preliminary frames, both interpolators; at the first,
   middle and last poll. The white rate is left to the reconstructor's
   estimate (from the first poll's window). */
enum { MW = 32, MH = 16, MN = 72 };
static void stress_mahtf(int c) {
    static float scene[MW * MH], flat[MW * MH];
    spkr_image im;
    spkr_sim_desc sd;
    spkr_stream s;
    spkr_recon_desc d;
    const char *what = "?";
    int x, y, v, k;
    for (y = 0; y < MH; y++)
        for (x = 0; x < MW; x++) scene[y * MW + x] = (float)(((x / 4 + y / 4) % 2) * 180 + 30);
    for (k = 0; k < MW * MH; k++) flat[k] = 128.0f;
    im.width = MW; im.height = MH; im.pixels = scene;
    memset(&sd, 0, sizeof(sd));
    sd.images = &im; sd.image_count = 1; sd.seed = 40 + c;
    if (c == 0) { REQUIRE(stress_make(&s, MW, MH, MN, fill_zero, NULL)); what = "mahtf, no spikes"; }
    else if (c == 1) { REQUIRE(stress_make(&s, MW, MH, MN, fill_one, NULL)); what = "mahtf, spikes at every poll"; }
    else if (c == 2) { /* constant gray: all taps equal */
        im.pixels = flat;
        REQUIRE_OK(spkr_simulate(&sd, MN, &s));
        what = "mahtf, constant scene";
    } else if (c == 3) { sd.hot_fraction = 0.2f; REQUIRE_OK(spkr_simulate(&sd, MN, &s)); what = "mahtf, hot pixels"; }
    else if (c == 4) {
        sd.photons = 1.0f; sd.dark = 1.0f; sd.gain_spread = 1.0f; sd.threshold_spread = 0.5f;
        REQUIRE_OK(spkr_simulate(&sd, MN, &s));
        what = "mahtf, extreme noise";
    } else { sd.motion.vx = 6.0; sd.motion.vy = 2.0; REQUIRE_OK(spkr_simulate(&sd, MN, &s)); what = "mahtf, 48 px between taps"; }
    for (v = 0; v < 4; v++) {
        memset(&d, 0, sizeof(d));
        d.method = SPKR_METHOD_MAHTF;
        if (v == 1) { d.mahtf.local_window = 1; d.mahtf.block = 1; d.mahtf.ridge = 1e-6f; d.mahtf.force_full = 1; } /* underdetermined fits */
        if (v == 2) { d.method = SPKR_METHOD_STF; d.mahtf.prelim = SPKR_PRELIM_SPIKES; d.mahtf.interp = SPKR_INTERP_BICUBIC; }
        if (v == 3) { d.method = SPKR_METHOD_LTF; d.mahtf.occlusion = -1.0f; d.tfi.cycles = 3; d.mahtf.ltf_interval = 4; }
        stress_mahtf_key(&s, MN / 2, &d, what);
        if (v == 0) { stress_mahtf_key(&s, 0, &d, what); stress_mahtf_key(&s, MN - 1, &d, what); }
    }
    spkr_stream_free(&s);
}
static void mahtf_no_spikes(void) { stress_mahtf(0); }
static void mahtf_every_poll(void) { stress_mahtf(1); }
static void mahtf_constant(void) { stress_mahtf(2); }
static void mahtf_hot_pixels(void) { stress_mahtf(3); }
static void mahtf_extreme_noise(void) { stress_mahtf(4); }
static void mahtf_fast_motion(void) { stress_mahtf(5); }

const test_case test_stress_cases[] = {
    {"stress/mahtf/radius_clamped", mahtf_radius_clamped, 0},
    {"stress/mahtf/no_spikes", mahtf_no_spikes, 0},
    {"stress/mahtf/every_poll", mahtf_every_poll, 0},
    {"stress/mahtf/constant", mahtf_constant, 0},
    {"stress/mahtf/hot_pixels", mahtf_hot_pixels, 0},
    {"stress/mahtf/extreme_noise", mahtf_extreme_noise, 0},
    {"stress/mahtf/fast_motion", mahtf_fast_motion, 0},
    {"stress/flow/beyond_pyramid", flow_beyond_pyramid, 0},
    {"stress/flow/hostile_images", flow_hostile_images, 0},
    {"stress/flow/extreme_noise", flow_extreme_noise, 0},
    {"stress/frame_limit", frame_limit, 0},
    {"stress/extreme/all_zero", extreme_all_zero, 0},
    {"stress/extreme/all_one", extreme_all_one, 0},
    {"stress/extreme/all_one_short", extreme_all_one_short, 0},
    {"stress/extreme/single_spike", extreme_single_spike, 0},
    {"stress/extreme/one_poll", extreme_one_poll, 0},
    {"stress/extreme/periodic", extreme_periodic, 0},
    {"stress/gray/known_answers", gray_known_answers, 0},
    {"stress/hot_dead/injected", hot_dead_injected, 0},
    {"stress/hot_dead/simulated", hot_dead_simulated, 0},
    {"stress/rates", rates, 0},
    {"stress/constant_levels", constant_levels, 0},
    {"stress/extreme_noise", extreme_noise, 0},
    {"stress/tiny", tiny, 0},
    {NULL, NULL, 0}};
