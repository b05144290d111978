/* filter_scenes.h - the small simulated scenes of the filter tests and of the
   golden-image generator (tests/golden_gen.c, `make golden`): one definition,
   so the test reconstructs exactly what the goldens were made from. */
#ifndef SPKR_FILTER_SCENES_H
#define SPKR_FILTER_SCENES_H
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "../spikerecon.h"

#define FS_W 64          /* sensor size of the scenes */
#define FS_H 48
#define FS_TEX 160       /* texture side: room for the motion */
#define FS_FRAMES 96
#define FS_KEY 48

/* Asymmetric texture: a bright "F" (so flips and transposes show), a
   horizontal ramp, two sinusoid gratings of different periods and a few dots. */
static void fs_texture(float *t) {
    int x, y;
    for (y = 0; y < FS_TEX; y++)
        for (x = 0; x < FS_TEX; x++) {
            float g = 40.0f + 100.0f * (float)x / FS_TEX + 35.0f * sinf((float)x * 0.45f) * cosf((float)y * 0.23f) +
                      20.0f * sinf((float)(x + 2 * y) * 0.9f);
            int fx = (x % 40) - 12, fy = (y % 40) - 8;
            if ((fx >= 0 && fx < 4 && fy >= 0 && fy < 24) || (fx >= 0 && fx < 16 && fy >= 0 && fy < 4) ||
                (fx >= 0 && fx < 11 && fy >= 10 && fy < 14))
                g = 235.0f;
            if (((x * 7 + y * 13) % 97) == 0) g = 10.0f;
            t[y * FS_TEX + x] = g < 0.0f ? 0.0f : (g > 255.0f ? 255.0f : g);
        }
}

#ifndef FS_TEXTURE_ONLY /* the benchmark needs only the texture */
typedef enum fs_scene { FS_STATIC, FS_MOVING, FS_ROTATING, FS_CONSTANT, FS_SCENES } fs_scene;
static const char *const fs_scene_names[FS_SCENES] = {"static", "moving", "rotating", "constant"};

/* Simulates the scene into *s (FS_FRAMES polls); gt (FS_W*FS_H) gets the
   ground truth of poll FS_KEY. tex is FS_TEX^2 floats of scratch owned by the caller. */
static spkr_result fs_make(fs_scene sc, float *tex, spkr_stream *s, float *gt, spkr_motion *motion) {
    spkr_sim_desc d;
    spkr_image im;
    spkr_sim sim;
    spkr_result r;
    int k;
    memset(&d, 0, sizeof(d));
    fs_texture(tex);
    if (sc == FS_CONSTANT) for (k = 0; k < FS_TEX * FS_TEX; k++) tex[k] = 128.0f;
    im.width = FS_TEX; im.height = FS_TEX; im.pixels = tex;
    d.width = FS_W; d.height = FS_H; d.images = &im; d.image_count = 1; d.seed = 7 + (uint64_t)sc;
    if (sc == FS_MOVING) { d.motion.vx = 0.7; d.motion.vy = -0.35; }
    if (sc == FS_ROTATING) d.motion.rotation = 0.004;
    *motion = d.motion;
    r = spkr_simulate(&d, FS_FRAMES, s);
    if (r != SPKR_OK) return r;
    r = spkr_sim_init(&sim, &d);
    if (r != SPKR_OK) { spkr_stream_free(s); return r; }
    r = spkr_sim_ground_truth(&sim, FS_KEY, gt);
    spkr_sim_free(&sim);
    if (r != SPKR_OK) spkr_stream_free(s);
    return r;
}

#ifndef FS_NO_EXACT_FLOW /* the golden generator uses the built-in flow only */
/* Exact flow of a pure translation (the simulator's convention): a flow provider. */
static spkr_result fs_exact_flow(void *user, int64_t poll0, int64_t poll1, const float *i0, const float *i1, int width,
                                 int height, float *u, float *v, float *confidence) {
    const spkr_motion *m = (const spkr_motion *)user;
    size_t k, n = (size_t)width * height;
    (void)i0; (void)i1; (void)confidence;
    for (k = 0; k < n; k++) { u[k] = (float)(m->vx * (double)(poll1 - poll0)); v[k] = (float)(m->vy * (double)(poll1 - poll0)); }
    return SPKR_OK;
}
#endif

/* The methods of the goldens, as the reconstructor names them. */
typedef enum fs_method { FS_TFI, FS_TFP, FS_STF, FS_LTF, FS_MAHTF, FS_METHODS } fs_method;
static const spkr_method fs_methods[FS_METHODS] = {SPKR_METHOD_TFI, SPKR_METHOD_TFP, SPKR_METHOD_STF, SPKR_METHOD_LTF,
                                                   SPKR_METHOD_MAHTF};
static const char *const fs_method_names[FS_METHODS] = {"tfi", "tfp", "stf", "ltf", "mahtf"};

/* The white rate of the scenes (the simulator's default): the gray scale of
   the goldens and of the filters' motion estimates, given rather than
   estimated, so that the goldens do not depend on the exposure estimate. */
#define FS_WHITE 0.6f

/* The reconstructor's desc of a method: its defaults (TFI m 1, search 40;
   TFP 41 polls; the paper's MAHTF parameters with the built-in flow), the
   white rate FS_WHITE, the stream's size. */
static spkr_recon_desc fs_desc(fs_method m) {
    spkr_recon_desc d;
    memset(&d, 0, sizeof(d));
    d.method = fs_methods[m];
    d.white_rate = FS_WHITE;
    return d;
}

/* Reconstructs poll FS_KEY with a desc (spkr_reconstruct) and converts it to
   8-bit gray (white rate FS_WHITE); gray may be NULL. */
static spkr_result fs_reconstruct_desc(const spkr_stream *s, const spkr_recon_desc *d, float *rate, uint8_t *gray) {
    spkr_result r = spkr_reconstruct(s, FS_KEY, d, rate);
    if (r == SPKR_OK && gray) spkr_rate_to_gray(rate, (size_t)FS_W * FS_H, FS_WHITE, gray);
    return r;
}
/* The same with a method's fs_desc. */
static spkr_result fs_reconstruct(const spkr_stream *s, fs_method m, float *rate, uint8_t *gray) {
    spkr_recon_desc d = fs_desc(m);
    return fs_reconstruct_desc(s, &d, rate, gray);
}

/* FNV-1a of the pixels: the checksum column of tests/golden/checksums.txt */
static uint32_t fs_fnv1a(const uint8_t *p, size_t n) {
    uint32_t h = 2166136261u;
    size_t k;
    for (k = 0; k < n; k++) { h ^= p[k]; h *= 16777619u; }
    return h;
}
#endif /* FS_TEXTURE_ONLY */
#endif
