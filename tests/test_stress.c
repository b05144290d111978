/* test_stress.c - numerical stress tests: streams at the edges of what the
   reconstruction sees (no light, light at every poll, one spike, hot and dead
   pixels, firing rates from 1e-4 to 1, constant scenes, extreme sensor noise,
   one-pixel-wide images). Whatever the input, rates must be finite and in
   [0, 1], gray levels in [0, 255], and the same call twice must give the same
   bytes. Where the right answer is known exactly, it is checked too. */
#include "test.h"
#include <stdlib.h>
#include <string.h>

/* A stream of w x h pixels and `frames` polls; fill(x, y, t) gives each bit. */
typedef int (*stress_fill_fn)(int x, int y, int t, void *user);
static int stress_make(spkr_stream *s, int w, int h, int frames, stress_fill_fn fill, void *user) {
    int x, y, t;
    if (spkr_stream_init(s, w, h, NULL) != SPKR_OK || spkr_stream_reserve(s, frames) != SPKR_OK) return 0;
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
   gray through the stream's automatic white rate. Returns the TFP (window 41)
   rates in tfp_out when it is not NULL. */
static void stress_reconstruct(const spkr_stream *s, int t, const char *what, float *tfp_out) {
    size_t n = (size_t)s->width * (size_t)s->height, k;
    float *a = (float *)malloc(n * sizeof(float)), *b = (float *)malloc(n * sizeof(float));
    uint8_t *ga = (uint8_t *)malloc(n), *gb = (uint8_t *)malloc(n);
    float white = spkr_auto_white_rate(s);
    int method, bad = 0, differ = 0;
    CHECKF(a && b && ga && gb, "%s: out of memory", what);
    if (!a || !b || !ga || !gb) { free(a); free(b); free(ga); free(gb); return; }
    CHECKF(isfinite(white) && white >= 1e-6f && white <= 1.0f, "%s: white rate %g", what, white);
    CHECKF(spkr_auto_white_rate(s) == white, "%s: auto exposure not deterministic", what);
    for (method = 0; method < 7; method++) {
        spkr_result ra, rb;
        if (method < 5) {
            ra = spkr_tfi(s, t, method + 1, 0, a);
            rb = spkr_tfi(s, t, method + 1, 0, b);
        } else {
            int window = method == 5 ? 41 : (s->frames > 65535 ? 65535 : s->frames);
            ra = spkr_tfp(s, t, window, a);
            rb = spkr_tfp(s, t, window, b);
        }
        CHECKF(ra == SPKR_OK && rb == SPKR_OK, "%s: method %d: %s", what, method, spkr_result_string(ra));
        for (k = 0; k < n; k++)
            if (!(isfinite(a[k]) && a[k] >= 0.0f && a[k] <= 1.0f)) bad++;
        if (memcmp(a, b, n * sizeof(float))) differ++;
        spkr_rate_to_gray(a, n, white, ga);
        spkr_rate_to_gray(b, n, white, gb);
        if (memcmp(ga, gb, n)) differ++;
        if (method == 5 && tfp_out) memcpy(tfp_out, a, n * sizeof(float));
    }
    CHECKF(bad == 0, "%s: %d rates not finite or outside [0, 1]", what, bad);
    CHECKF(differ == 0, "%s: %d results differ between two identical calls", what, differ);
    free(a); free(b); free(ga); free(gb);
}

static void stress_extreme_streams(void) {
    spkr_stream s;
    float rate[64];
    uint8_t gray[64];
    int m, k;
    /* no spike at all: no light, black, and a white rate that cannot divide by zero */
    CHECK(stress_make(&s, 8, 8, 100, fill_zero, NULL));
    stress_reconstruct(&s, 50, "all zero", NULL);
    for (m = 1; m <= 5; m++) {
        CHECK_OK(spkr_tfi(&s, 50, m, 0, rate));
        for (k = 0; k < 64; k++) CHECKF(rate[k] == 0.0f, "all zero: m %d rate %g", m, rate[k]);
    }
    spkr_rate_to_gray(rate, 64, spkr_auto_white_rate(&s), gray);
    for (k = 0; k < 64; k++) CHECK(gray[k] == 0);
    spkr_stream_free(&s);

    /* a spike at every poll: rate 1 with every method away from the ends, white */
    CHECK(stress_make(&s, 8, 8, 100, fill_one, NULL));
    stress_reconstruct(&s, 50, "all one", NULL);
    for (m = 1; m <= 5; m++) {
        CHECK_OK(spkr_tfi(&s, 50, m, 0, rate));
        for (k = 0; k < 64; k++) CHECKF(rate[k] == 1.0f, "all one: m %d rate %g", m, rate[k]);
    }
    CHECK_OK(spkr_tfp(&s, 0, 41, rate));
    for (k = 0; k < 64; k++) CHECK(rate[k] == 1.0f);
    CHECK(spkr_auto_white_rate(&s) == 1.0f); /* every pixel "hot": full scale */
    spkr_rate_to_gray(rate, 64, spkr_auto_white_rate(&s), gray);
    for (k = 0; k < 64; k++) CHECK(gray[k] == 255);
    /* at the first and last poll too, a short stream and every TFI still stay in range */
    stress_reconstruct(&s, 0, "all one, first poll", NULL);
    stress_reconstruct(&s, 99, "all one, last poll", NULL);
    spkr_stream_free(&s);
    CHECK(stress_make(&s, 8, 8, 10, fill_one, NULL)); /* < 20 polls: no hot-pixel rule */
    CHECK(spkr_auto_white_rate(&s) == 1.0f);          /* was 1025/1024 before the fix */
    stress_reconstruct(&s, 5, "all one, 10 polls", NULL);
    spkr_stream_free(&s);

    /* one spike in the whole stream: the longest interval, 1/(2*search), near it; 0 far away */
    CHECK(stress_make(&s, 5, 8, 200, fill_single, NULL));
    stress_reconstruct(&s, 30, "single spike", NULL);
    CHECK_OK(spkr_tfi(&s, 31, 1, 0, rate));
    CHECKF(rate[1 * 5 + 2] == 1.0f / 80.0f, "single spike: %g", rate[7]);
    CHECK(rate[0] == 0.0f);
    CHECK_OK(spkr_tfi(&s, 150, 1, 0, rate));
    CHECK(rate[1 * 5 + 2] == 0.0f);
    spkr_stream_free(&s);

    /* one frame only */
    CHECK(stress_make(&s, 8, 1, 1, fill_one, NULL));
    stress_reconstruct(&s, 0, "one poll", NULL);
    spkr_stream_free(&s);

    /* exactly periodic pixels: TFI m = 1..5 and whole-stream TFP know the rate 1/p */
    CHECK(stress_make(&s, 8, 2, 400, fill_periodic, NULL));
    stress_reconstruct(&s, 200, "periodic", NULL);
    for (m = 1; m <= 5; m++) {
        CHECK_OK(spkr_tfi(&s, 200, m, 0, rate));
        for (k = 0; k < 8; k++) CHECKF(fabsf(rate[k] - 1.0f / (float)(k + 1)) < 1e-6f, "periodic m %d p %d: %g", m, k + 1, rate[k]);
    }
    spkr_stream_free(&s);
}

/* Hot (always firing) and dead (never firing) pixels in a simulated scene:
   exposure ignores the hot ones, so the scene keeps its brightness. */
static void stress_hot_dead(void) {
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
    CHECK_OK(spkr_simulate(&d, 300, &s));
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

    /* the simulator's own hot pixels */
    d.hot_fraction = 0.3f;
    CHECK_OK(spkr_simulate(&d, 300, &s));
    white = spkr_auto_white_rate(&s);
    CHECKF(white > 0.19f && white < 0.23f, "simulated hot pixels: white rate %g", white);
    stress_reconstruct(&s, 150, "simulated hot pixels", NULL);
    spkr_stream_free(&s);
}

/* A white scene fired at rate r, for r from 1e-4 to 1: over the whole stream
   TFP counts floor(N r + u) spikes in N polls (u the initial charge in [0,1)),
   so it is within 1/N of r. */
static void stress_rates(void) {
    static const float rates[] = {1e-4f, 1e-3f, 0.01f, 0.05f, 0.2f, 0.5f, 0.9f, 0.999f, 1.0f};
    float scene[16 * 8], tfp[16 * 8];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    size_t i;
    int k, worst;
    for (k = 0; k < 16 * 8; k++) scene[k] = 255.0f;
    im.width = 16; im.height = 8; im.pixels = scene;
    for (i = 0; i < sizeof(rates) / sizeof(rates[0]); i++) {
        char what[64];
        const int frames = 2000;
        memset(&d, 0, sizeof(d));
        d.images = &im; d.image_count = 1; d.rate = rates[i]; d.seed = 3 + i;
        CHECK_OK(spkr_simulate(&d, frames, &s));
        snprintf(what, sizeof(what), "white scene at rate %g", rates[i]);
        stress_reconstruct(&s, frames / 2, what, NULL);
        CHECK_OK(spkr_tfp(&s, frames / 2, frames * 2, tfp));
        worst = -1;
        for (k = 0; k < 16 * 8; k++)
            if (fabsf(tfp[k] - rates[i]) > 1.0f / frames + 1e-5f) worst = k;
        CHECKF(worst < 0, "rate %g: pixel %d counted %g", rates[i], worst, worst < 0 ? 0.0 : tfp[worst]);
        spkr_stream_free(&s);
    }
}

/* Constant gray scenes from black to white, and the same scene under extreme
   sensor noise (few photons, full dark current, wide gain and threshold
   spread, hot pixels): every method stays finite and in range, and the
   simulator gives the same stream twice from the same seed. */
static void stress_constant_and_noise(void) {
    static const float levels[] = {0.0f, 1.0f, 64.0f, 254.0f, 255.0f};
    float scene[24 * 16];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s, s2;
    size_t i;
    int k;
    im.width = 24; im.height = 16; im.pixels = scene;
    for (i = 0; i < sizeof(levels) / sizeof(levels[0]); i++) {
        char what[64];
        float rate[24 * 16];
        for (k = 0; k < 24 * 16; k++) scene[k] = levels[i];
        memset(&d, 0, sizeof(d));
        d.images = &im; d.image_count = 1; d.seed = 5;
        CHECK_OK(spkr_simulate(&d, 240, &s));
        snprintf(what, sizeof(what), "constant gray %g", levels[i]);
        stress_reconstruct(&s, 120, what, NULL);
        /* TFI m = 1 of a steady rate r sees an interval of floor or ceil(1/r) */
        CHECK_OK(spkr_tfi(&s, 120, 1, 0, rate));
        if (levels[i] >= 64.0f) {
            double r = 0.6 * levels[i] / 255.0;
            int off = 0;
            for (k = 0; k < 24 * 16; k++)
                if (rate[k] < 1.0 / ceil(1.0 / r) - 1e-6 || rate[k] > 1.0 / floor(1.0 / r) + 1e-6) off++;
            CHECKF(off == 0, "%s: %d pixels with an interval not near 1/%g", what, off, r);
        }
        spkr_stream_free(&s);
    }
    for (k = 0; k < 24 * 16; k++) scene[k] = (float)((k * 37) % 256);
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.seed = 99;
    d.photons = 1.0f; d.dark = 1.0f; d.gain_spread = 1.0f; d.threshold_spread = 0.5f; d.hot_fraction = 0.5f;
    d.motion.vx = 3.5; d.motion.rotation = 0.2; d.motion.zoom = -0.01;
    CHECK_OK(spkr_simulate(&d, 200, &s));
    CHECK_OK(spkr_simulate(&d, 200, &s2));
    CHECK(s.frames == 200 && s2.frames == 200 && !memcmp(s.bits, s2.bits, 200 * s.frame_bytes));
    stress_reconstruct(&s, 0, "extreme noise, first poll", NULL);
    stress_reconstruct(&s, 100, "extreme noise", NULL);
    stress_reconstruct(&s, 199, "extreme noise, last poll", NULL);
    spkr_stream_free(&s);
    spkr_stream_free(&s2);
}

/* 1x8 and 8x1 images: simulated, written, read back in every orientation, and
   reconstructed. */
static void stress_tiny(void) {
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
        CHECK_OK(spkr_simulate(&d, 120, &s));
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
static void stress_frame_limit(void) {
    const size_t bytes = (size_t)SPKR_MAX_FRAMES + 1u;
    spkr_decode_desc dd;
    spkr_stream s;
    stress_zeros z;
    uint8_t *buf = (uint8_t *)calloc(bytes, 1);
    CHECK(buf != NULL);
    if (!buf) return;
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
    float *u = buf, *v = buf + n, *c = buf + 2 * n, *u2 = buf + 3 * n, *v2 = buf + 4 * n, *c2 = buf + 5 * n, *warped = buf + 6 * n;
    int bad = 0;
    CHECK(buf != NULL);
    if (!buf) return;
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

/* Motion far beyond what the pyramid can reach (a 64x32 scene moved by 40 px
   between the two reconstructions), flat and saturated images, a hard
   checkerboard, one-pixel-wide and single-pixel images, and reconstructions
   of very noisy spikes: the flow always stays finite and in range. */
static void stress_flow(void) {
    enum { W = 64, H = 32 };
    static float scene[W * H], a[W * H], b[W * H], flat[W * H], white[W * H], checker[W * H];
    spkr_image im;
    spkr_sim_desc d;
    spkr_stream s;
    spkr_flow_desc fd;
    float wr;
    int x, y, k, variant;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) {
            scene[y * W + x] = (float)(((x / 4 + y / 4) % 2) * 200 + (x * 3) % 50);
            flat[y * W + x] = 77.0f;
            white[y * W + x] = 255.0f;
            checker[y * W + x] = (float)(((x + y) % 2) * 255);
        }
    im.width = W; im.height = H; im.pixels = scene;
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.seed = 8; d.motion.vx = 4.0; d.motion.vy = -1.0;
    CHECK_OK(spkr_simulate(&d, 120, &s));
    wr = spkr_auto_white_rate(&s);
    CHECK_OK(spkr_tfp(&s, 20, 21, a));
    CHECK_OK(spkr_tfp(&s, 30, 21, b)); /* 40 px right, 10 px up */
    for (k = 0; k < W * H; k++) { a[k] = fminf(255.0f, 255.0f * a[k] / wr); b[k] = fminf(255.0f, 255.0f * b[k] / wr); }
    for (variant = 0; variant < 3; variant++) {
        memset(&fd, 0, sizeof(fd));
        if (variant == 1) { fd.levels = 1; fd.finest_level = -1; fd.confidence_fb = 1; } /* no pyramid at all */
        if (variant == 2) { fd.levels = 6; fd.warps = 3; fd.smoothness = 0.01f; fd.presmooth = -1.0f; }
        stress_flow_pair(a, b, W, H, &fd, "motion beyond the pyramid");
    }
    spkr_stream_free(&s);
    memset(&fd, 0, sizeof(fd));
    stress_flow_pair(flat, flat, W, H, &fd, "flat images");
    stress_flow_pair(flat, white, W, H, &fd, "flat to white");
    stress_flow_pair(white, checker, W, H, &fd, "white to checkerboard");
    stress_flow_pair(checker, scene, W, H, &fd, "checkerboard to scene");
    stress_flow_pair(scene, scene + 8, 8, 1, &fd, "8x1");
    stress_flow_pair(scene, scene + 8, 1, 8, &fd, "1x8");
    stress_flow_pair(scene, scene + 1, 1, 1, &fd, "1x1");
    /* reconstructions of extreme sensor noise */
    d.photons = 1.0f; d.dark = 1.0f; d.gain_spread = 1.0f; d.threshold_spread = 0.5f; d.hot_fraction = 0.5f;
    CHECK_OK(spkr_simulate(&d, 60, &s));
    CHECK_OK(spkr_tfi(&s, 10, 1, 0, a));
    CHECK_OK(spkr_tfi(&s, 50, 3, 0, b));
    for (k = 0; k < W * H; k++) { a[k] *= 255.0f; b[k] *= 255.0f; }
    fd.confidence_fb = 1;
    stress_flow_pair(a, b, W, H, &fd, "extreme noise");
    spkr_stream_free(&s);
}

/* MAHTF of key poll k twice: rates finite in [0, 1], identical bytes, gray in range. */
static void stress_mahtf_key(const spkr_stream *s, int k, const spkr_mahtf_desc *d, const char *what) {
    size_t n = (size_t)s->width * (size_t)s->height, i;
    float *a = (float *)malloc(2 * n * sizeof(float)), *b;
    uint8_t *g = (uint8_t *)malloc(n);
    spkr_result r;
    int bad = 0;
    CHECK(a != NULL && g != NULL);
    if (!a || !g) { free(a); free(g); return; }
    b = a + n;
    r = spkr_mahtf(s, k, d, a);
    CHECKF(r == SPKR_OK, "%s, poll %d: %s", what, k, spkr_result_string(r));
    CHECKF(spkr_mahtf(s, k, d, b) == SPKR_OK && !memcmp(a, b, n * sizeof(float)), "%s, poll %d: not deterministic", what, k);
    for (i = 0; i < n; i++)
        if (!(isfinite(a[i]) && a[i] >= 0.0f && a[i] <= 1.0f)) bad++;
    CHECKF(bad == 0, "%s, poll %d: %d rates not finite or outside [0, 1]", what, k, bad);
    spkr_rate_to_gray(a, n, spkr_auto_white_rate(s), g);
    free(a);
    free(g);
}

/* MAHTF where its least-squares weight fit is degenerate (every tap the same:
   empty, saturated and constant scenes; a one-pixel fitting window; no ridge
   to speak of), with hot pixels, extreme noise, and motion far beyond what
   the flow pyramid reaches; every method, both kinds of preliminary frames,
   both interpolators; at the first, middle and last poll. */
static void stress_mahtf(void) {
    enum { W = 32, H = 16, N = 72 };
    static float scene[W * H];
    spkr_image im;
    spkr_sim_desc sd;
    spkr_stream s;
    spkr_mahtf_desc d;
    int c, x, y, v;
    for (y = 0; y < H; y++)
        for (x = 0; x < W; x++) scene[y * W + x] = (float)(((x / 4 + y / 4) % 2) * 180 + 30);
    im.width = W; im.height = H; im.pixels = scene;
    /* a default ltf_radius derived from a short interval is clamped to 8, not refused */
    memset(&d, 0, sizeof(d));
    d.ltf_interval = 1;
    {
        spkr_mahtf_desc rd;
        CHECK_OK(spkr_mahtf_resolve(&d, &rd));
        CHECK(rd.ltf_radius == 8);
        d.window = 3;
        CHECK_OK(spkr_mahtf_resolve(&d, &rd));
        CHECK(rd.ltf_radius == 1);
    }
    for (c = 0; c < 6; c++) {
        const char *what = "?";
        memset(&sd, 0, sizeof(sd));
        sd.images = &im; sd.image_count = 1; sd.seed = 40 + c;
        if (c == 0) { CHECK(stress_make(&s, W, H, N, fill_zero, NULL)); what = "mahtf, no spikes"; }
        else if (c == 1) { CHECK(stress_make(&s, W, H, N, fill_one, NULL)); what = "mahtf, spikes at every poll"; }
        else if (c == 2) { /* constant gray: all taps equal */
            static float flat[W * H];
            int k;
            for (k = 0; k < W * H; k++) flat[k] = 128.0f;
            im.pixels = flat;
            CHECK_OK(spkr_simulate(&sd, N, &s));
            im.pixels = scene;
            what = "mahtf, constant scene";
        } else if (c == 3) { sd.hot_fraction = 0.2f; CHECK_OK(spkr_simulate(&sd, N, &s)); what = "mahtf, hot pixels"; }
        else if (c == 4) {
            sd.photons = 1.0f; sd.dark = 1.0f; sd.gain_spread = 1.0f; sd.threshold_spread = 0.5f;
            CHECK_OK(spkr_simulate(&sd, N, &s));
            what = "mahtf, extreme noise";
        } else { sd.motion.vx = 6.0; sd.motion.vy = 2.0; CHECK_OK(spkr_simulate(&sd, N, &s)); what = "mahtf, 48 px between taps"; }
        for (v = 0; v < 4; v++) {
            memset(&d, 0, sizeof(d));
            if (v == 1) { d.local_window = 1; d.block = 1; d.ridge = 1e-6f; d.force_full = 1; } /* underdetermined fits */
            if (v == 2) { d.method = SPKR_MAHTF_STF_ONLY; d.prelim = SPKR_PRELIM_SPIKES; d.interp = SPKR_INTERP_BICUBIC; }
            if (v == 3) { d.method = SPKR_MAHTF_LTF_ONLY; d.occlusion = -1.0f; d.tfi_cycles = 3; d.ltf_interval = 4; }
            stress_mahtf_key(&s, N / 2, &d, what);
            if (v == 0) { stress_mahtf_key(&s, 0, &d, what); stress_mahtf_key(&s, N - 1, &d, what); }
        }
        spkr_stream_free(&s);
    }
}

void test_stress(void) {
    stress_mahtf();
    stress_flow();
    stress_frame_limit();
    stress_extreme_streams();
    stress_hot_dead();
    stress_rates();
    stress_constant_and_noise();
    stress_tiny();
}
