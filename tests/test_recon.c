/* test_recon.c - the streaming reconstructor (section 7): the one way every
   method runs. What it must guarantee, checked for every method:
     - the same bytes whatever the source: the stream in memory, the file
       pushed through a decoder in chunks of random sizes, a seek to
       p - history, polls asked in any order, any number of workers;
     - memory that does not grow with the stream (a counting allocator);
     - no fade and no jump at the stream's ends (static scene: every frame
       of the first and last 40 polls within 1% of the middle frame's mean;
       real capture: neighbouring polls within 2 gray levels in mean);
     - honest states: NOT_READY until the frames arrive, OUT_OF_RANGE before
       the start, after the end, or once the frames are dropped;
     - the camera path: frames from the framer reconstruct live.
   It reads internals (the frame window, the exposure estimate): this file
   has a private copy of the implementation. */
#define SPIKERECON_IMPLEMENTATION
#define SPIKERECON_STATIC
#include "test.h"
#include <stdlib.h>
#include <string.h>

static const spkr_method all_methods[] = {SPKR_METHOD_TFI, SPKR_METHOD_TFP, SPKR_METHOD_STF, SPKR_METHOD_LTF,
                                          SPKR_METHOD_MAHTF};
#define N_METHODS ((int)(sizeof(all_methods) / sizeof(all_methods[0])))

/* A textured scene with an asymmetric mark, gray 20..230. */
static void recon_texture(float *img, int w, int h) {
    int x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            float g = 70.0f + 90.0f * (float)x / (float)w + 45.0f * sinf((float)x * 0.37f) * cosf((float)y * 0.29f);
            if (x % 37 < 5 && y % 29 < 17) g = 225.0f;
            img[(size_t)y * w + x] = g < 20.0f ? 20.0f : (g > 230.0f ? 230.0f : g);
        }
}

/* Simulates `frames` polls of a w x h sensor over a larger textured scene
   moving (vx, vy) px per poll (0: static). */
static spkr_result recon_scene(spkr_stream *s, int w, int h, int frames, double vx, double vy, uint64_t seed) {
    int tw = w + 120, th = h + 90;
    float *tex = (float *)malloc(sizeof(float) * (size_t)tw * th);
    spkr_sim_desc d;
    spkr_image im;
    spkr_result r;
    if (!tex) return SPKR_ERROR_OUT_OF_MEMORY;
    recon_texture(tex, tw, th);
    memset(&d, 0, sizeof(d));
    im.width = tw;
    im.height = th;
    im.pixels = tex;
    d.images = &im;
    d.image_count = 1;
    d.width = w;
    d.height = h;
    d.motion.vx = vx;
    d.motion.vy = vy;
    d.seed = seed;
    r = spkr_simulate(&d, frames, s);
    free(tex);
    return r;
}

/* A fast desc of each method (small fitting windows, few flow sweeps: the
   properties under test do not depend on quality). */
static spkr_recon_desc recon_desc(spkr_method m, int w, int h, int workers) {
    spkr_recon_desc d;
    memset(&d, 0, sizeof(d));
    d.width = w;
    d.height = h;
    d.method = m;
    d.white_rate = 0.6f;
    d.workers = workers;
    d.mahtf.local_window = 9;
    d.mahtf.flow.iterations = 4;
    return d;
}

static double mean_of(const float *v, size_t n) {
    double s = 0.0;
    size_t k;
    for (k = 0; k < n; k++) s += v[k];
    return s / (double)n;
}

/* --- names and defaults ------------------------------------------------ */

static void recon_names(void) {
    int i;
    for (i = 1; i < SPKR_METHOD_COUNT; i++) {
        spkr_method m = SPKR_METHOD_DEFAULT;
        const char *name = spkr_method_name((spkr_method)i);
        REQUIRE(name != NULL);
        CHECK_OK(spkr_method_parse(name, &m));
        CHECK(m == (spkr_method)i);
    }
    for (i = 1; i < SPKR_PRESET_COUNT; i++) {
        spkr_preset p = SPKR_PRESET_DEFAULT;
        const char *name = spkr_preset_name((spkr_preset)i);
        REQUIRE(name != NULL);
        CHECK_OK(spkr_preset_parse(name, &p));
        CHECK(p == (spkr_preset)i);
    }
    CHECK(!strcmp(spkr_method_name(SPKR_METHOD_DEFAULT), "mahtf"));
    CHECK(!strcmp(spkr_preset_name(SPKR_PRESET_DEFAULT), "balanced"));
    CHECK(spkr_method_name(SPKR_METHOD_COUNT) == NULL);
    {
        spkr_method m = SPKR_METHOD_TFP;
        CHECK(spkr_method_parse("magic", &m) == SPKR_ERROR_INVALID_ARGUMENT && m == SPKR_METHOD_TFP);
        CHECK(spkr_method_parse(NULL, &m) == SPKR_ERROR_INVALID_ARGUMENT);
    }
}

static void recon_resolve(void) {
    spkr_recon_desc d, rd;
    memset(&d, 0, sizeof(d));
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_BAD_DIMENSIONS); /* the size is required */
    d.width = 40;
    d.height = 30;
    REQUIRE_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.method == SPKR_METHOD_MAHTF && rd.preset == SPKR_PRESET_BALANCED);
    CHECK(rd.tfi.cycles == 1 && rd.tfi.search == 40 && rd.tfp.window == 41);
    CHECK(rd.mahtf.window == 40 && rd.mahtf.stf_radius == 6 && rd.mahtf.ltf_interval == 8 && rd.mahtf.ltf_radius == 2);
    CHECK(rd.mahtf.local_window == 25 && rd.mahtf.block == 8 && rd.mahtf.ridge == 10.0f && rd.mahtf.occlusion == 3.0f);
    CHECK(rd.workers >= 1 && rd.white_rate == 0.0f);
    d.preset = SPKR_PRESET_FAST;
    REQUIRE_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.window == 24 && rd.mahtf.ltf_radius == 1 && rd.mahtf.flow.iterations == 10);
    d.preset = SPKR_PRESET_QUALITY;
    d.mahtf.interp = SPKR_INTERP_BILINEAR; /* explicit fields win over the preset */
    REQUIRE_OK(spkr_recon_resolve(&d, &rd));
    CHECK(rd.mahtf.window == 64 && rd.mahtf.ltf_radius == 4 && rd.mahtf.interp == SPKR_INTERP_BILINEAR);
    d.preset = SPKR_PRESET_DEFAULT;
    d.workers = -1;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.workers = 0;
    d.white_rate = 1.5f;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.white_rate = 0.0f;
    d.method = (spkr_method)42;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.method = SPKR_METHOD_DEFAULT;
    d.tfi.search = 40000;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.tfi.search = 0;
    d.mahtf.ltf_radius = 9;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
}

/* Every bound on the work a desc can ask for holds at its edge, and no
   non-finite parameter is taken (issue: `--ltf-interval 256 --ltf-radius 8
   --stf-radius 64` took 2 GB and 20 s for one frame). */
static void recon_bounds(void) {
    spkr_recon_desc d, rd;
    float bad[3] = {0.0f, 0.0f, 0.0f};
    int i;
    bad[0] = (float)NAN; bad[1] = (float)INFINITY; bad[2] = -(float)INFINITY;
    memset(&d, 0, sizeof(d));
    d.width = 40;
    d.height = 30;
    d.mahtf.stf_radius = SPKR_MAHTF_MAX_STF_RADIUS;
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    d.mahtf.stf_radius++;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.mahtf.stf_radius = 0;
    d.mahtf.ltf_interval = SPKR_MAHTF_MAX_LTF_INTERVAL;
    d.mahtf.ltf_radius = 4; /* reach 64 * 4 + 6 = 262 */
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.mahtf.ltf_radius = 3; /* 198 */
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    d.mahtf.ltf_interval++;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.mahtf.ltf_interval = 31; d.mahtf.ltf_radius = 8; d.mahtf.stf_radius = 8; /* reach exactly 256 */
    CHECK_OK(spkr_recon_resolve(&d, &rd));
    d.mahtf.stf_radius = 9;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.mahtf.ltf_interval = d.mahtf.ltf_radius = d.mahtf.stf_radius = 0;
    d.mahtf.local_window = 256;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.mahtf.local_window = 0;
    d.mahtf.block = 257;
    CHECK(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT);
    d.mahtf.block = 0;
    { /* every float parameter refuses NaN and the infinities (0 is its default) */
        float *const params[] = {&d.mahtf.stf_sigma, &d.mahtf.ridge, &d.mahtf.occlusion, &d.mahtf.static_threshold,
                                 &d.white_rate, &d.mahtf.flow.smoothness};
        static const char *const names[] = {"stf_sigma", "ridge", "occlusion", "static_threshold", "white_rate",
                                            "flow.smoothness"};
        size_t k;
        for (k = 0; k < sizeof(params) / sizeof(params[0]); k++)
            for (i = 0; i < 3; i++) {
                *params[k] = bad[i];
                CHECKF(spkr_recon_resolve(&d, &rd) == SPKR_ERROR_INVALID_ARGUMENT, "%s = %g accepted", names[k], bad[i]);
                *params[k] = 0.0f;
            }
    }
    d.mahtf.occlusion = -1.0f; /* negative: the gate is off */
    CHECK_OK(spkr_recon_resolve(&d, &rd));
}

/* --- states ------------------------------------------------------------- */

static void recon_states(void) {
    spkr_stream s;
    spkr_recon r;
    spkr_recon_desc d = recon_desc(SPKR_METHOD_TFP, 16, 8, 1);
    float rate[16 * 8];
    int t;
    REQUIRE_OK(recon_scene(&s, 16, 8, 100, 0.0, 0.0, 3));
    d.tfp.window = 11; /* history 5, latency 5 */
    REQUIRE_OK(spkr_recon_init(&r, &d));
    CHECK(r.history == 5 && r.latency == 5 && r.end_poll == -1);
    CHECK(spkr_recon_ready(&r, 0) == SPKR_ERROR_NOT_READY);
    CHECK(spkr_recon_frame(&r, 0, rate) == SPKR_ERROR_NOT_READY);
    CHECK(spkr_recon_ready(&r, -1) == SPKR_ERROR_OUT_OF_RANGE);
    for (t = 0; t < 5; t++) CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
    CHECK(spkr_recon_ready(&r, 0) == SPKR_ERROR_NOT_READY); /* needs polls 0..5 */
    CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)5 * s.frame_bytes));
    CHECK_OK(spkr_recon_ready(&r, 0));
    CHECK(spkr_recon_start_at(&r, 3) == SPKR_ERROR_INVALID_ARGUMENT); /* only before the first push */
    for (t = 6; t < 100; t++) CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
    /* the ring holds history + latency + 1 + 16 = 27 frames: polls 73..99 */
    CHECK(spkr_recon_ready(&r, 77) == SPKR_ERROR_OUT_OF_RANGE); /* needs 72, dropped */
    CHECK_OK(spkr_recon_ready(&r, 78));
    CHECK(spkr_recon_ready(&r, 95) == SPKR_ERROR_NOT_READY); /* needs 100: not pushed yet */
    CHECK_OK(spkr_recon_finish(&r));
    CHECK(r.end_poll == 100);
    CHECK_OK(spkr_recon_ready(&r, 99)); /* the end clips the window */
    CHECK_OK(spkr_recon_frame(&r, 99, rate));
    CHECK(spkr_recon_ready(&r, 100) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK(spkr_recon_push(&r, s.bits) == SPKR_ERROR_INVALID_ARGUMENT); /* nothing after the end */
    spkr_recon_free(&r);
    spkr_recon_free(&r); /* twice is harmless */
    /* a seek: polls whose window reaches before the start are out of range */
    REQUIRE_OK(spkr_recon_init(&r, &d));
    CHECK_OK(spkr_recon_start_at(&r, 50));
    for (t = 50; t < 70; t++) CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
    CHECK(spkr_recon_ready(&r, 54) == SPKR_ERROR_OUT_OF_RANGE);
    CHECK_OK(spkr_recon_ready(&r, 55));
    spkr_recon_free(&r);
    spkr_stream_free(&s);
}

/* --- the same bytes whatever the source --------------------------------- */

typedef struct feed_ctx {
    spkr_recon *r;
    const spkr_stream *s;
    int next, stride, step_out, failures, done;
    float *rate;
    const float *expected; /* per output: the one-shot result */
    size_t n;
} feed_ctx;

/* Pushes a decoded frame, then reconstructs every wanted poll now ready. */
static int feed_frame(void *user, const uint8_t *frame, int64_t index) {
    feed_ctx *c = (feed_ctx *)user;
    (void)index;
    if (spkr_recon_push(c->r, frame) != SPKR_OK) { c->failures++; return 1; }
    while (c->next < c->s->frames && spkr_recon_ready(c->r, c->next) == SPKR_OK) {
        if (spkr_recon_frame(c->r, c->next, c->rate) != SPKR_OK ||
            memcmp(c->rate, c->expected + (size_t)c->done * c->n, c->n * sizeof(float)) != 0)
            c->failures++;
        c->done++;
        c->next += c->step_out;
    }
    return 0;
}

/* One-shot results of polls 0, step, 2 step, ... into a new array. */
static float *one_shot_results(const spkr_stream *s, const spkr_recon_desc *d, int step, int *count) {
    size_t n = (size_t)s->width * s->height;
    int t, c = 0;
    float *out = (float *)malloc(n * sizeof(float) * (size_t)(s->frames / step + 1));
    if (!out) return NULL;
    for (t = 0; t < s->frames; t += step, c++)
        if (spkr_reconstruct(s, t, d, out + (size_t)c * n) != SPKR_OK) { free(out); return NULL; }
    *count = c;
    return out;
}

static void recon_chunked_equals_memory(void) {
    enum { W = 24, H = 16, FRAMES = 90, STEP = 4 };
    spkr_stream s;
    uint8_t *bytes;
    size_t size = 0, n = (size_t)W * H;
    spkr_format fmt;
    int mi;
    uint64_t rnd = 99;
    REQUIRE_OK(recon_scene(&s, W, H, FRAMES, 0.45, -0.3, 5));
    memset(&fmt, 0, sizeof(fmt));
    fmt.width = W;
    fmt.height = H;
    REQUIRE_OK(spkr_encoded_size(&s, &fmt, 0, -1, &size));
    bytes = (uint8_t *)malloc(size);
    REQUIRE(bytes != NULL);
    REQUIRE_OK(spkr_encode_memory(&s, &fmt, 0, -1, bytes, size));
    for (mi = 0; mi < N_METHODS; mi++) {
        int workers, count = 0;
        spkr_recon_desc d = recon_desc(all_methods[mi], W, H, 1);
        float *expected = one_shot_results(&s, &d, STEP, &count), rate[W * H];
        CHECKF(expected != NULL, "%s: one-shot failed", spkr_method_name(all_methods[mi]));
        if (!expected) continue;
        for (workers = 1; workers <= 3; workers++) {
            spkr_recon r;
            spkr_decoder dec;
            spkr_decoder_desc dd;
            feed_ctx c;
            size_t off = 0;
            d.workers = workers;
            if (spkr_recon_init(&r, &d) != SPKR_OK) { CHECK(0); continue; }
            memset(&dd, 0, sizeof(dd));
            dd.format = fmt;
            if (spkr_decoder_init(&dec, &dd) != SPKR_OK) { CHECK(0); spkr_recon_free(&r); continue; }
            memset(&c, 0, sizeof(c));
            c.r = &r;
            c.s = &s;
            c.step_out = STEP;
            c.rate = rate;
            c.expected = expected;
            c.n = n;
            while (off < size) { /* chunks of 1 byte to 3 frames */
                size_t len;
                rnd = rnd * 6364136223846793005ull + 1442695040888963407ull;
                len = 1 + (size_t)(rnd >> 33) % (3 * (size_t)W * H / 8);
                if (len > size - off) len = size - off;
                CHECK_OK(spkr_decoder_push(&dec, bytes + off, len, feed_frame, &c, NULL));
                off += len;
            }
            CHECK_OK(spkr_recon_finish(&r));
            while (c.next < s.frames && spkr_recon_ready(&r, c.next) == SPKR_OK) {
                if (spkr_recon_frame(&r, c.next, rate) != SPKR_OK ||
                    memcmp(rate, expected + (size_t)c.done * n, n * sizeof(float)) != 0)
                    c.failures++;
                c.done++;
                c.next += STEP;
            }
            CHECKF(c.failures == 0 && c.done == count, "%s, %d workers: %d of %d polls differ from the one-shot result (%d done)",
                   spkr_method_name(all_methods[mi]), workers, c.failures, count, c.done);
            spkr_decoder_free(&dec);
            spkr_recon_free(&r);
        }
        free(expected);
    }
    free(bytes);
    spkr_stream_free(&s);
}

/* A whole file pushed through a decoder in one call, with spkr_recon_push_fn
   stopping the decoder whenever the reconstructor is full: every poll comes
   out (none of the frames a wanted poll needs is dropped), as the one-shot. */
static void recon_push_fn_stops_source(void) {
    enum { W = 24, H = 16, FRAMES = 150 };
    spkr_stream s;
    spkr_format fmt;
    spkr_decoder dec;
    spkr_decoder_desc dd;
    uint8_t *bytes;
    const uint8_t *at;
    size_t size = 0, left, used;
    int mi;
    REQUIRE_OK(recon_scene(&s, W, H, FRAMES, 0.3, 0.1, 12));
    memset(&fmt, 0, sizeof(fmt));
    fmt.width = W;
    fmt.height = H;
    REQUIRE_OK(spkr_encoded_size(&s, &fmt, 0, -1, &size));
    REQUIRE((bytes = (uint8_t *)malloc(size)) != NULL);
    REQUIRE_OK(spkr_encode_memory(&s, &fmt, 0, -1, bytes, size));
    for (mi = 0; mi < N_METHODS; mi++) {
        spkr_recon_desc d = recon_desc(all_methods[mi], W, H, 1);
        spkr_recon r;
        float got[W * H], want[W * H];
        int count = 0, same = 1, stops = 0;
        memset(&dd, 0, sizeof(dd));
        dd.format = fmt;
        REQUIRE_OK(spkr_recon_init(&r, &d));
        REQUIRE_OK(spkr_decoder_init(&dec, &dd));
        for (at = bytes, left = size; left > 0; at += used, left -= used) {
            CHECK_OK(spkr_decoder_push(&dec, at, left, spkr_recon_push_fn, &r, &used));
            stops += used < left;
            for (; spkr_recon_ready(&r, r.want) == SPKR_OK; count++) {
                int p = (int)r.want;
                CHECK_OK(spkr_recon_frame(&r, p, got));
                CHECK_OK(spkr_reconstruct(&s, p, &d, want));
                if (memcmp(got, want, sizeof(got))) same = 0;
            }
        }
        CHECK_OK(spkr_recon_finish(&r));
        for (; spkr_recon_ready(&r, r.want) == SPKR_OK; count++) CHECK_OK(spkr_recon_frame(&r, r.want, got));
        CHECKF(count == FRAMES && same && stops > 0, "%s: %d of %d polls, same %d, the decoder stopped %d times",
               spkr_method_name(all_methods[mi]), count, FRAMES, same, stops);
        spkr_decoder_free(&dec);
        spkr_recon_free(&r);
    }
    free(bytes);
    spkr_stream_free(&s);
}

/* Polls in any order, and a seek to p - history, give the one-shot bytes. */
static void recon_any_order(void) {
    enum { W = 24, H = 16, FRAMES = 120 };
    static const int order[] = {60, 57, 63, 61, 58, 70, 59};
    spkr_stream s;
    size_t n = (size_t)W * H;
    int mi;
    REQUIRE_OK(recon_scene(&s, W, H, FRAMES, -0.35, 0.25, 8));
    for (mi = 0; mi < N_METHODS; mi++) {
        spkr_recon_desc d = recon_desc(all_methods[mi], W, H, 2);
        spkr_recon r;
        float got[W * H], want[W * H];
        size_t i;
        int t;
        REQUIRE_OK(spkr_recon_init(&r, &d));
        REQUIRE_OK(spkr_recon_start_at(&r, 57 - r.history > 0 ? 57 - r.history : 0));
        for (t = 57 - r.history > 0 ? 57 - r.history : 0; t <= 70 + r.latency && t < FRAMES; t++)
            CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
        if (t == FRAMES) CHECK_OK(spkr_recon_finish(&r));
        for (i = 0; i < sizeof(order) / sizeof(order[0]); i++) {
            CHECK_OK(spkr_recon_frame(&r, order[i], got));
            CHECK_OK(spkr_reconstruct(&s, order[i], &d, want));
            CHECKF(memcmp(got, want, n * sizeof(float)) == 0, "%s: poll %d asked out of order differs",
                   spkr_method_name(all_methods[mi]), order[i]);
        }
        spkr_recon_free(&r);
    }
    spkr_stream_free(&s);
}

/* --- bounded memory -------------------------------------------------------- */

typedef struct counting { size_t live, high, calls; } counting;
/* Each block carries its size in front (16 bytes, alignment kept). */
static void *count_alloc(void *user, size_t size) {
    counting *c = (counting *)user;
    unsigned char *p = (unsigned char *)malloc(size + 16);
    if (!p) return NULL;
    memcpy(p, &size, sizeof(size));
    c->live += size;
    c->calls++;
    if (c->live > c->high) c->high = c->live;
    return p + 16;
}
static void count_free(void *user, void *ptr) {
    counting *c = (counting *)user;
    size_t size;
    if (!ptr) return;
    memcpy(&size, (unsigned char *)ptr - 16, sizeof(size));
    c->live -= size;
    free((unsigned char *)ptr - 16);
}

/* Reconstructs every `step`-th poll of a `frames`-poll static scene made on
   the fly (no stream in memory); returns the allocator's high-water mark. */
static size_t recon_high_water(spkr_method m, int frames, int step, int *ok) {
    enum { W = 32, H = 24 };
    float tex[(W + 120) * (H + 90)], rate[W * H];
    uint8_t frame[W * H / 8];
    counting c;
    spkr_recon_desc d = recon_desc(m, W, H, 2);
    spkr_recon r;
    spkr_sim_desc sd;
    spkr_sim sim;
    spkr_image im;
    int t, p = 0;
    *ok = 0;
    memset(&c, 0, sizeof(c));
    d.allocator.alloc_fn = count_alloc;
    d.allocator.free_fn = count_free;
    d.allocator.user = &c;
    recon_texture(tex, W + 120, H + 90);
    memset(&sd, 0, sizeof(sd));
    im.width = W + 120;
    im.height = H + 90;
    im.pixels = tex;
    sd.images = &im;
    sd.image_count = 1;
    sd.width = W;
    sd.height = H;
    sd.motion.vx = 0.2;
    if (spkr_sim_init(&sim, &sd) != SPKR_OK) return 0;
    if (spkr_recon_init(&r, &d) != SPKR_OK) { spkr_sim_free(&sim); return 0; }
    for (t = 0; t < frames; t++) {
        if (spkr_sim_step(&sim, frame) != SPKR_OK || spkr_recon_push(&r, frame) != SPKR_OK) break;
        while (spkr_recon_ready(&r, p) == SPKR_OK) {
            if (spkr_recon_frame(&r, p, rate) != SPKR_OK) break;
            p += step;
        }
    }
    *ok = t == frames && p >= frames - step - r.latency - 1;
    spkr_recon_free(&r);
    spkr_sim_free(&sim);
    if (c.live != 0) *ok = 0; /* everything freed */
    return c.high;
}

static void recon_memory_bounded(void) {
    int mi;
    for (mi = 0; mi < N_METHODS; mi++) {
        int ok_short = 0, ok_long = 0;
        size_t shorter = recon_high_water(all_methods[mi], 1000, 37, &ok_short);
        size_t longer = recon_high_water(all_methods[mi], 20000, 997, &ok_long);
        CHECKF(ok_short && ok_long, "%s: the runs failed", spkr_method_name(all_methods[mi]));
        CHECKF(longer == shorter && shorter > 0, "%s: high-water mark %zu bytes over 1,000 polls, %zu over 20,000",
               spkr_method_name(all_methods[mi]), shorter, longer);
    }
}

/* --- stream ends ---------------------------------------------------------- */

/* Static scene, 200 polls: the mean of every frame in the first and last 40
   polls is within 1% of the middle frame's, for every method. */
static void recon_ends_static(void) {
    enum { W = 64, H = 48, FRAMES = 200 };
    spkr_stream s;
    size_t n = (size_t)W * H;
    int mi;
    REQUIRE_OK(recon_scene(&s, W, H, FRAMES, 0.0, 0.0, 21));
    for (mi = 0; mi < N_METHODS; mi++) {
        spkr_recon_desc d = recon_desc(all_methods[mi], W, H, 2);
        spkr_recon r;
        float rate[W * H];
        double middle, worst = 0.0;
        int t, p = 0, worst_poll = -1;
        REQUIRE_OK(spkr_recon_init(&r, &d));
        REQUIRE_OK(spkr_reconstruct(&s, FRAMES / 2, &d, rate));
        middle = mean_of(rate, n);
        for (t = 0; t < FRAMES; t++) {
            CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
            if (t == FRAMES - 1) CHECK_OK(spkr_recon_finish(&r));
            for (; spkr_recon_ready(&r, p) == SPKR_OK; p++) {
                double dev;
                if (p >= 40 && p < FRAMES - 40) continue;
                CHECK_OK(spkr_recon_frame(&r, p, rate));
                dev = fabs(mean_of(rate, n) / middle - 1.0);
                if (dev > worst) { worst = dev; worst_poll = p; }
            }
        }
        CHECKF(p == FRAMES, "%s: %d polls reconstructed", spkr_method_name(all_methods[mi]), p);
        CHECKF(worst <= 0.01, "%s: poll %d is %.2f%% off the middle frame's mean", spkr_method_name(all_methods[mi]),
               worst_poll, worst * 100.0);
        if (getenv("SPKR_TEST_VERBOSE"))
            fprintf(stderr, "  %s: worst %.3f%% at poll %d\n", spkr_method_name(all_methods[mi]), worst * 100.0, worst_poll);
        spkr_recon_free(&r);
    }
    spkr_stream_free(&s);
}

/* The real capture: no jump of more than 2 gray levels in mean between
   neighbouring polls, from the first to the last, for every method. */
static void recon_data_real_capture(void) {
    char path[1024];
    spkr_stream s;
    spkr_decode_desc dd;
    int mi;
    memset(&dd, 0, sizeof(dd));
    dd.format.width = 248;
    dd.format.height = 250;
    snprintf(path, sizeof(path), "%s/real/uhsr_helicopter_248x250_200f.dat", spkr_test_data_dir);
    REQUIREF(spkr_decode_file(path, &dd, &s, NULL) == SPKR_OK, "cannot read %s", path);
    for (mi = 0; mi < N_METHODS; mi++) {
        spkr_recon_desc d;
        spkr_recon r;
        uint8_t *gray = (uint8_t *)malloc((size_t)s.width * s.height);
        double last = -1.0, worst = 0.0;
        int t, p = 0, worst_poll = -1;
        memset(&d, 0, sizeof(d)); /* the defaults of each method, automatic exposure */
        d.width = s.width;
        d.height = s.height;
        d.method = all_methods[mi];
        REQUIRE(gray != NULL);
        REQUIRE_OK(spkr_recon_init(&r, &d));
        for (t = 0; t < s.frames; t++) {
            CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
            if (t == s.frames - 1) CHECK_OK(spkr_recon_finish(&r));
            for (; spkr_recon_ready(&r, p) == SPKR_OK; p++) {
                double m = 0.0;
                size_t k;
                CHECK_OK(spkr_recon_frame_gray(&r, p, gray));
                for (k = 0; k < (size_t)s.width * s.height; k++) m += gray[k];
                m /= (double)s.width * s.height;
                if (last >= 0.0 && fabs(m - last) > worst) { worst = fabs(m - last); worst_poll = p; }
                last = m;
            }
        }
        CHECKF(p == s.frames, "%s: %d polls", spkr_method_name(all_methods[mi]), p);
        CHECKF(worst <= 2.0, "%s: mean gray jumps by %.2f at poll %d (white %.4f)", spkr_method_name(all_methods[mi]),
               worst, worst_poll, r.white_rate);
        spkr_recon_free(&r);
        free(gray);
    }
    spkr_stream_free(&s);
}

/* --- exposure, cancellation ------------------------------------------------ */

static void recon_exposure(void) {
    enum { W = 32, H = 24 };
    spkr_stream s;
    spkr_recon_desc d = recon_desc(SPKR_METHOD_TFP, W, H, 1);
    spkr_recon r;
    uint8_t gray[W * H];
    spkr__frames f;
    float white;
    int t, p = 0;
    REQUIRE_OK(recon_scene(&s, W, H, 150, 0.3, 0.0, 4));
    d.white_rate = 0.0f;
    REQUIRE_OK(spkr_recon_init(&r, &d));
    CHECK(r.white_rate == 0.0f);
    REQUIRE_OK(spkr_recon_start_at(&r, 0));
    for (t = 0; t < 150; t++) {
        CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
        for (; spkr_recon_ready(&r, p) == SPKR_OK; p++) {
            CHECK_OK(spkr_recon_frame_gray(&r, p, gray));
            if (p == 0) { /* estimated once from the first poll's window [0, latency] */
                f = spkr__stream_frames(&s);
                white = spkr__auto_white(&f, 0, r.latency + 1, &s.allocator);
                CHECKF(r.white_rate == white, "white %g, want %g", r.white_rate, white);
            }
            CHECKF(r.white_rate == white, "the white rate moved to %g at poll %d", r.white_rate, p);
        }
    }
    spkr_recon_free(&r);
    spkr_stream_free(&s);
}

static int cancel_at_stage_2(void *user, int done, int total) {
    (void)total;
    return *(int *)user && done >= 2;
}

static void recon_cancel(void) {
    enum { W = 24, H = 16 };
    spkr_stream s;
    spkr_recon_desc d = recon_desc(SPKR_METHOD_MAHTF, W, H, 2);
    spkr_recon r;
    float a[W * H], b[W * H], c[W * H];
    int cancel = 1, t;
    REQUIRE_OK(recon_scene(&s, W, H, 80, 0.3, 0.2, 6));
    CHECK_OK(spkr_reconstruct(&s, 40, &d, a)); /* without a callback */
    d.progress = cancel_at_stage_2;
    d.progress_user = &cancel;
    CHECK(spkr_reconstruct(&s, 40, &d, b) == SPKR_ERROR_CANCELLED);
    /* one reconstructor: poll 39 done, poll 40 cancelled halfway, then asked again */
    cancel = 0;
    REQUIRE_OK(spkr_recon_init(&r, &d));
    for (t = 0; t < s.frames; t++) CHECK_OK(spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes));
    CHECK_OK(spkr_recon_finish(&r));
    CHECK_OK(spkr_recon_frame(&r, 39, c));
    cancel = 1;
    CHECK(spkr_recon_frame(&r, 40, b) == SPKR_ERROR_CANCELLED);
    CHECK(r.want == 40); /* a cancelled poll is still wanted */
    cancel = 0;
    CHECK_OK(spkr_recon_frame(&r, 40, b));
    CHECK(memcmp(a, b, sizeof(a)) == 0); /* the cancelled call left no trace, watching changes nothing */
    CHECK_OK(spkr_recon_frame(&r, 41, b));
    CHECK_OK(spkr_reconstruct(&s, 41, &d, c));
    CHECK(memcmp(b, c, sizeof(b)) == 0);
    spkr_recon_free(&r);
    spkr_stream_free(&s);
}

/* --- the camera path -------------------------------------------------------- */

/* A transport over raw tagged bytes in memory, `chunk` bytes per read. */
typedef struct replay { const uint8_t *data; size_t size, at, chunk; } replay;
static int replay_read(void *user, uint8_t *buf, int size, int timeout_ms) {
    replay *rp = (replay *)user;
    size_t n = rp->size - rp->at;
    (void)timeout_ms;
    if (n > rp->chunk) n = rp->chunk;
    if (n > (size_t)size) n = (size_t)size;
    memcpy(buf, rp->data + rp->at, n);
    rp->at += n;
    return (int)n;
}

/* A replayed raw capture, read through the camera reader with the framer,
   reconstructs live (frames straight from the framer into the
   reconstructor), with garbage before the first frame, and gives the same
   bytes as the decoded stream. */
static void recon_camera_live(void) {
    enum { W = 48, H = 16, FRAMES = 70, ROW = W / 8 + 2 };
    spkr_stream s;
    uint8_t *raw;
    size_t size, i, n = (size_t)W * H;
    spkr_format fmt;
    spkr_camera_desc cd;
    spkr_camera cam;
    spkr_recon_desc d = recon_desc(SPKR_METHOD_MAHTF, W, H, 2);
    spkr_recon r;
    replay rp;
    float got[W * H], want[W * H];
    int p = 0, frames = 0, y, t, same = 1;
    REQUIRE_OK(recon_scene(&s, W, H, FRAMES, 0.4, 0.1, 9));
    memset(&fmt, 0, sizeof(fmt));
    fmt.width = W;
    fmt.height = H;
    fmt.row_tag_bits = 16;
    REQUIRE_OK(spkr_encoded_size(&s, &fmt, 0, -1, &size));
    raw = (uint8_t *)malloc(size + 37);
    REQUIRE(raw != NULL);
    for (i = 0; i < 37; i++) raw[i] = (uint8_t)(0xA5 ^ i); /* garbage first: the framer locks on */
    REQUIRE_OK(spkr_encode_memory(&s, &fmt, 0, -1, raw + 37, size));
    for (t = 0; t < FRAMES; t++) /* tags: the row number, as the built-in check expects */
        for (y = 0; y < H; y++) {
            uint8_t *tag = raw + 37 + (size_t)t * H * ROW + (size_t)y * ROW + W / 8;
            tag[0] = (uint8_t)y;
            tag[1] = 0;
        }
    memset(&cd, 0, sizeof(cd));
    cd.framer.format = fmt;
    rp.data = raw;
    rp.size = size + 37;
    rp.at = 0;
    rp.chunk = 100;
    cd.read_fn = replay_read;
    cd.read_user = &rp;
    REQUIRE_OK(spkr_camera_open(&cam, &cd));
    REQUIRE_OK(spkr_recon_init(&r, &d));
    for (;;) {
        int got_frames = 0;
        CHECK_OK(spkr_camera_read(&cam, spkr_recon_push_fn, &r, 1, 0, &got_frames));
        if (got_frames == 0) break;
        frames += got_frames;
        for (; spkr_recon_ready(&r, p) == SPKR_OK; p++) {
            CHECK_OK(spkr_recon_frame(&r, p, got));
            CHECK_OK(spkr_reconstruct(&s, p, &d, want));
            if (memcmp(got, want, n * sizeof(float))) same = 0;
        }
    }
    CHECK_OK(spkr_recon_finish(&r));
    for (; spkr_recon_ready(&r, p) == SPKR_OK; p++) {
        CHECK_OK(spkr_recon_frame(&r, p, got));
        CHECK_OK(spkr_reconstruct(&s, p, &d, want));
        if (memcmp(got, want, n * sizeof(float))) same = 0;
    }
    CHECKF(frames == FRAMES && p == FRAMES, "%d frames through the camera, %d polls reconstructed", frames, p);
    CHECK(same);
    spkr_camera_close(&cam);
    spkr_recon_free(&r);
    free(raw);
    spkr_stream_free(&s);
}

const test_case test_recon_cases[] = {
    {"recon/names", recon_names, 0},
    {"recon/resolve", recon_resolve, 0},
    {"recon/bounds", recon_bounds, 0},
    {"recon/states", recon_states, 0},
    {"recon/chunked_equals_memory", recon_chunked_equals_memory, 0},
    {"recon/any_order", recon_any_order, 0},
    {"recon/push_fn_stops_source", recon_push_fn_stops_source, 0},
    {"recon/memory_bounded", recon_memory_bounded, 0},
    {"recon/ends_static", recon_ends_static, 0},
    {"recon/exposure", recon_exposure, 0},
    {"recon/cancel", recon_cancel, 0},
    {"recon/camera_live", recon_camera_live, 0},
    {"recon/data/real_capture", recon_data_real_capture, 1},
    {NULL, NULL, 0}};
