/* simd_check.c - the SIMD and scalar paths give the same bits (make test
   builds this twice, with and without -DSPKR_NO_SIMD, and compares the
   outputs). Prints a hash of the reconstruction of every method and preset,
   with both interpolators, on a moving simulated scene. */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include <stdio.h>
#include <string.h>

static uint32_t fnv1a(const void *p, size_t n) {
    const uint8_t *b = (const uint8_t *)p;
    uint32_t h = 2166136261u;
    size_t k;
    for (k = 0; k < n; k++) { h ^= b[k]; h *= 16777619u; }
    return h;
}

int main(void) {
    enum { W = 96, H = 64, SW = 200, SH = 160, FRAMES = 120 };
    static float scene[SW * SH], rate[W * H];
    spkr_sim_desc d;
    spkr_image im;
    spkr_stream s;
    int m, p, interp;
    spkr_sim_test_scene(SW, SH, scene);
    memset(&d, 0, sizeof(d));
    im.width = SW;
    im.height = SH;
    im.pixels = scene;
    d.images = &im;
    d.image_count = 1;
    d.width = W;
    d.height = H;
    d.motion.vx = 0.55;
    d.motion.vy = -0.3;
    d.motion.rotation = 0.002;
    d.seed = 4;
    if (spkr_simulate(&d, FRAMES, &s) != SPKR_OK) return 1;
    for (m = 1; m < SPKR_METHOD_COUNT; m++)
        for (p = 1; p < SPKR_PRESET_COUNT; p++)
            for (interp = 1; interp <= 2; interp++) {
                spkr_recon_desc rd;
                spkr_result r;
                memset(&rd, 0, sizeof(rd));
                rd.method = (spkr_method)m;
                rd.preset = (spkr_preset)p;
                rd.mahtf.interp = (spkr_interp)interp;
                rd.mahtf.force_full = 1; /* every stage, refinement included */
                rd.white_rate = 0.6f;
                rd.workers = 2;
                r = spkr_reconstruct(&s, 60, &rd, rate);
                printf("%-6s %-9s %-8s %s %08x\n", spkr_method_name((spkr_method)m), spkr_preset_name((spkr_preset)p),
                       interp == 1 ? "bilinear" : "bicubic", spkr_result_string(r), (unsigned)fnv1a(rate, sizeof(rate)));
            }
    for (interp = 1; interp <= 2; interp++) { /* taps 3 polls apart: a poll feeds up to three STF taps */
        spkr_recon_desc rd;
        spkr_result r;
        memset(&rd, 0, sizeof(rd));
        rd.mahtf.ltf_interval = 3;
        rd.mahtf.stf_radius = 4;
        rd.mahtf.interp = (spkr_interp)interp;
        rd.mahtf.force_full = 1;
        rd.white_rate = 0.6f;
        rd.workers = 2;
        r = spkr_reconstruct(&s, 60, &rd, rate);
        printf("mahtf  T=3       %-8s %s %08x\n", interp == 1 ? "bilinear" : "bicubic", spkr_result_string(r),
               (unsigned)fnv1a(rate, sizeof(rate)));
    }
    spkr_stream_free(&s);
    return 0;
}
