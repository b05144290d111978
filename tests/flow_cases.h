/* flow_cases.h - test and benchmark pairs for the optical flow section:
   a deterministic textured scene (sinusoids + smooth value noise, an analytic
   function of continuous position, so that any warp of it is exact), affine
   motions with exact ground truth, Gaussian noise from a fixed-seed PRNG, and
   the end-point error. Shared by tests/test_flow.c and bench/bench_flow.c. */
#ifndef SPKR_FLOW_CASES_H
#define SPKR_FLOW_CASES_H
#include <math.h>
#include <stdint.h>
#include <stddef.h>

/* Affine motion about the image centre c: a point p of frame 0 is at
   c + (1 + zoom) R(rot_deg) (p - c) + (tx, ty) in frame 1. */
typedef struct fc_motion { double tx, ty, rot_deg, zoom; } fc_motion;

static uint64_t fc_splitmix(uint64_t *s) {
    uint64_t z = (*s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static double fc_uniform(uint64_t *s) { return (double)(fc_splitmix(s) >> 11) * (1.0 / 9007199254740992.0); }

/* Lattice value in [-1, 1] from a hash of (i, j, octave). */
static double fc_lattice(long i, long j, int o) {
    uint64_t s = (uint64_t)(i * 73856093L) ^ ((uint64_t)(j * 19349663L) << 1) ^ ((uint64_t)o * 83492791u);
    return 2.0 * fc_uniform(&s) - 1.0;
}
/* C1 value noise with period-`cell` lattice (smoothstep interpolation). */
static double fc_value_noise(double x, double y, double cell, int o) {
    double fx = x / cell, fy = y / cell, ax, ay;
    long i = (long)floor(fx), j = (long)floor(fy);
    ax = fx - (double)i; ay = fy - (double)j;
    ax = ax * ax * (3 - 2 * ax); ay = ay * ay * (3 - 2 * ay);
    return (1 - ay) * ((1 - ax) * fc_lattice(i, j, o) + ax * fc_lattice(i + 1, j, o)) +
           ay * ((1 - ax) * fc_lattice(i, j + 1, o) + ax * fc_lattice(i + 1, j + 1, o));
}
/* The scene, gray levels about 20..235 at any real position. */
static double fc_scene(double x, double y) {
    double g = 128.0;
    g += 22.0 * sin(0.21 * x + 0.05 * y) + 18.0 * sin(0.13 * y - 0.31 * x + 1.0) + 12.0 * sin(0.47 * x * 0.7 + 0.39 * y);
    g += 30.0 * fc_value_noise(x + 1000.0, y + 1000.0, 12.0, 1) + 16.0 * fc_value_noise(x + 1000.0, y + 1000.0, 6.0, 2);
    return g;
}

/* Position in frame 0 of pixel (x, y) of frame 1 (inverse of the motion). */
static void fc_inverse(const fc_motion *m, int w, int h, double x, double y, double *x0, double *y0) {
    double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1), a = m->rot_deg * 3.14159265358979323846 / 180.0;
    double s = 1.0 + m->zoom, dx = x - cx - m->tx, dy = y - cy - m->ty;
    /* p - c = R^-1 (q - c - t) / s; R rotates counter-clockwise on screen (y down) */
    *x0 = cx + (cos(a) * dx - sin(a) * dy) / s;
    *y0 = cy + (sin(a) * dx + cos(a) * dy) / s;
}

/* A scene with flat regions, as man-made scenes have (walls, sky, signs):
   constant-gray ellipses and bars on a constant background, edges blended
   over about 1.5 px (a smoothstep of the distance, so any warp is exact),
   and one textured disc (fc_scene inside it). Positions in pixels, gray
   levels 40..220; the shapes are laid out for images up to 512x512. */
static double fc_smooth_edge(double d) { /* 0 inside (d < -0.75), 1 outside (d > 0.75) */
    double t = (d + 0.75) / 1.5;
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    return t * t * (3 - 2 * t);
}
static double fc_scene_flat(double x, double y) {
    static const double ellipses[5][5] = { /* centre x, y, radii rx, ry, gray */
        {120, 110, 80, 55, 200}, {330, 150, 95, 70, 70}, {200, 360, 120, 60, 160}, {420, 400, 60, 90, 110},
        {90, 300, 40, 40, 220}};
    double g = 100.0, d;
    int i;
    for (i = 0; i < 5; i++) { /* approximate distance to the ellipse: (radial ratio - 1) * mean radius */
        const double *e = ellipses[i];
        double dx = (x - e[0]) / e[2], dy = (y - e[1]) / e[3];
        d = (sqrt(dx * dx + dy * dy) - 1.0) * 0.5 * (e[2] + e[3]);
        g += (e[4] - g) * (1.0 - fc_smooth_edge(d));
    }
    d = fabs(y - 240.0) - 12.0; /* a horizontal bar */
    g += (40.0 - g) * (1.0 - fc_smooth_edge(d > fabs(x - 256.0) - 230.0 ? d : fabs(x - 256.0) - 230.0));
    d = sqrt((x - 300.0) * (x - 300.0) + (y - 60.0) * (y - 60.0)) - 45.0; /* the textured disc */
    g += (fc_scene(x, y) - g) * (1.0 - fc_smooth_edge(d));
    return g;
}

/* Gaussian noise of deviation sigma (gray levels) added to n pixels, from
   the stream of seed and frame (Box-Muller). */
static void fc_add_noise(float *img, size_t n, double sigma, uint64_t seed, int frame) {
    uint64_t s = seed * 2654435761u + (uint64_t)frame + 1u;
    size_t i;
    if (!(sigma > 0)) return;
    for (i = 0; i < n; i++) {
        double u1 = fc_uniform(&s), u2 = fc_uniform(&s);
        if (u1 < 1e-300) u1 = 1e-300;
        img[i] = (float)((double)img[i] + sigma * sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2));
    }
}

/* Frame 0 (frame == 0) or frame 1 of a moving scene, plus Gaussian noise. */
typedef double (*fc_scene_fn)(double x, double y);
static void fc_render_scene(fc_scene_fn scene, const fc_motion *m, int w, int h, int frame, double noise_sigma,
                            uint64_t seed, float *out) {
    int x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double px = x, py = y;
            if (frame) fc_inverse(m, w, h, x, y, &px, &py);
            out[(size_t)y * w + x] = (float)scene(px, py);
        }
    fc_add_noise(out, (size_t)w * h, noise_sigma, seed, frame);
}
/* The textured scene (fc_scene). */
static void fc_render(const fc_motion *m, int w, int h, int frame, double noise_sigma, uint64_t seed, float *out) {
    fc_render_scene(fc_scene, m, w, h, frame, noise_sigma, seed, out);
}

/* Exact flow of frame 0 pixels: (u, v)(p) = motion(p) - p. */
static void fc_truth(const fc_motion *m, int w, int h, float *u, float *v) {
    int x, y;
    double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1), a = m->rot_deg * 3.14159265358979323846 / 180.0, s = 1.0 + m->zoom;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double dx = x - cx, dy = y - cy;
            double qx = cx + s * (cos(a) * dx + sin(a) * dy) + m->tx;
            double qy = cy + s * (-sin(a) * dx + cos(a) * dy) + m->ty;
            u[(size_t)y * w + x] = (float)(qx - x);
            v[(size_t)y * w + x] = (float)(qy - y);
        }
}

/* Mean end-point error over pixels at least `border` px from every edge. */
static double fc_epe(const float *u, const float *v, const float *gu, const float *gv, int w, int h, int border) {
    double sum = 0;
    long cnt = 0;
    int x, y;
    for (y = border; y < h - border; y++)
        for (x = border; x < w - border; x++) {
            size_t p = (size_t)y * w + x;
            double du = (double)u[p] - gu[p], dv = (double)v[p] - gv[p];
            sum += sqrt(du * du + dv * dv);
            cnt++;
        }
    return cnt ? sum / (double)cnt : 0.0;
}
#endif
