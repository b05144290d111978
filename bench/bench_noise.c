/* bench_noise.c - the noise model of the MAHTF filters against the truth
   (make bench-noise; docs/mahtf.md, "Noise model").

   For simulated 400x250 scenes with exact ground truth, reconstructs polls
   98..102 with MAHTF (balanced preset, white rate given) and compares, per
   gray-level bin of the key's STF frame A_0, the error variance the model
   predicts (measured from the taps' residuals, spkr__noise_measure) and the
   Bernoulli bound r(1-r)q with the mean squared error of A_0 against the
   ground truth (rates, spikes per poll squared). Prints a table per scene,
   the median ratio measured / predicted over every bin with enough pixels,
   and, with --svg FILE, a log-log plot of predicted against measured.

   usage: bench_noise [--svg FILE] */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { W = 400, H = 250, SW = 560, SH = 370, FIRST = 98, KEYS = 5, MAX_POINTS = 1024 };

typedef struct scene { const char *name; int smooth; double vx, vy; float rate, photons, dark; } scene;
typedef struct point { double predicted, bound, measured; } point;

/* A smooth scene (as bench.c's): blurred blobs and a gradient. */
static void smooth_scene(int w, int h, float *g) {
    int x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double u = (double)x / w, v = (double)y / h;
            double val = 80 + 60 * u + 40 * sin(6.0 * u + 2.0) * cos(4.0 * v) +
                         30 * exp(-((u - 0.3) * (u - 0.3) + (v - 0.6) * (v - 0.6)) * 30);
            g[(size_t)y * w + x] = (float)(val < 0 ? 0 : val > 255 ? 255 : val);
        }
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

int main(int argc, char **argv) {
    static const scene scenes[] = {
        {"static", 0, 0, 0, 0.6f, 0, 0},       {"slow", 0, 0.2, 0.1, 0.6f, 0, 0},
        {"smooth", 1, 0.6, 0.3, 0.6f, 0, 0},   {"low-light", 0, 0.4, 0.2, 0.1f, 0, 0},
        {"noisy", 0, 0.4, 0.2, 0.6f, 4.0f, 0.01f},
    };
    static float img[SW * SH], gt[W * H], out[W * H];
    static point pts[MAX_POINTS];
    static double ratios[MAX_POINTS], bound_ratios[MAX_POINTS];
    const char *svg = NULL;
    int si, np = 0, a, i;
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--svg") && a + 1 < argc) svg = argv[++a];
        else { fprintf(stderr, "usage: bench_noise [--svg FILE]\n"); return 1; }
    }
    printf("per gray-level bin of the key's STF frame (8 gray levels a bin; bins with >= 500 pixels over the %d keys):\n"
           "model = the variance the noise model predicts, bound = the Bernoulli bound r(1-r)q, measured = the mean\n"
           "squared error of the STF frame against the ground truth; rate^2 x 1e6\n", KEYS);
    for (si = 0; si < (int)(sizeof(scenes) / sizeof(scenes[0])); si++) {
        const scene *sc = &scenes[si];
        double sum_e2[SPKR__NOISE_BINS], sum_pred[SPKR__NOISE_BINS], sum_bound[SPKR__NOISE_BINS];
        long cnt[SPKR__NOISE_BINS];
        spkr_image im;
        spkr_sim_desc d;
        spkr_sim sim;
        spkr_stream s;
        spkr_recon r;
        spkr_recon_desc rd;
        int k, b, t;
        if (sc->smooth) smooth_scene(SW, SH, img);
        else spkr_sim_test_scene(SW, SH, img);
        memset(&d, 0, sizeof(d));
        im.width = SW; im.height = SH; im.pixels = img;
        d.images = &im; d.image_count = 1; d.width = W; d.height = H;
        d.motion.vx = sc->vx; d.motion.vy = sc->vy;
        d.rate = sc->rate; d.photons = sc->photons; d.dark = sc->dark; d.seed = 2026;
        if (spkr_simulate(&d, 201, &s) != SPKR_OK || spkr_sim_init(&sim, &d) != SPKR_OK) return 2;
        memset(&rd, 0, sizeof(rd));
        rd.width = W; rd.height = H; rd.white_rate = sc->rate; rd.workers = 1;
        rd.mahtf.denoise = 1.0f; /* the model is measured for its consumers: the denoising uses it */
        if (spkr_recon_init(&r, &rd) != SPKR_OK) return 2;
        memset(sum_e2, 0, sizeof(sum_e2)); memset(sum_pred, 0, sizeof(sum_pred)); memset(sum_bound, 0, sizeof(sum_bound));
        memset(cnt, 0, sizeof(cnt));
        for (t = 0, k = 0; k < KEYS; t++) {
            if (t < s.frames && spkr_recon_push(&r, s.bits + (size_t)t * s.frame_bytes) != SPKR_OK) return 2;
            while (k < KEYS && spkr_recon_ready(&r, FIRST + k) == SPKR_OK) {
                const spkr__mahtf *m = &r.impl->mahtf;
                const float *a0 = m->acc[m->kr];
                float q = 0.0f;
                size_t z;
                double sw = 0, sw2 = 0;
                if (spkr_recon_frame(&r, FIRST + k, out) != SPKR_OK) return 2;
                for (i = -m->rs; i <= m->rs; i++) { sw += m->stf_w[i + m->rs]; sw2 += m->stf_w[i + m->rs] * m->stf_w[i + m->rs]; }
                q = (float)(sw2 / (sw * sw)); /* the key tap's variance factor, as the gather's */
                spkr_sim_ground_truth(&sim, FIRST + k, gt);
                for (z = 0; z < (size_t)W * H; z++) {
                    double e = a0[z] - gt[z] * sc->rate / 255.0;
                    b = spkr__noise_bin(m, a0[z]);
                    sum_e2[b] += e * e;
                    sum_pred[b] += spkr__noise_var(m, a0[z]);
                    sum_bound[b] += spkr__stf_noise(a0[z], q);
                    cnt[b]++;
                }
                k++;
            }
        }
        printf("\n%s (white rate %.2f%s)\n  gray     pixels      model      bound   measured  measured/model\n", sc->name,
               sc->rate, sc->photons > 0 ? ", photon noise and dark current" : "");
        for (b = 0; b < SPKR__NOISE_BINS; b++) {
            double me, pr, bo;
            if (cnt[b] < 500) continue;
            me = sum_e2[b] / cnt[b]; pr = sum_pred[b] / cnt[b]; bo = sum_bound[b] / cnt[b];
            printf("  %3d-%3d %7ld %10.2f %10.2f %10.2f %10.2f\n", b * 8, b * 8 + 7, cnt[b], pr * 1e6, bo * 1e6, me * 1e6, me / pr);
            if (np < MAX_POINTS) {
                pts[np].predicted = pr; pts[np].bound = bo; pts[np].measured = me;
                ratios[np] = me / pr; bound_ratios[np] = me / bo; np++;
            }
        }
        spkr_recon_free(&r);
        spkr_sim_free(&sim);
        spkr_stream_free(&s);
    }
    if (np == 0) return 3;
    qsort(ratios, (size_t)np, sizeof(double), cmp_double);
    qsort(bound_ratios, (size_t)np, sizeof(double), cmp_double);
    printf("\nover %d bins: measured / model median %.2f (quartiles %.2f, %.2f); measured / bound median %.4f (1/%.0f)\n", np,
           ratios[np / 2], ratios[np / 4], ratios[3 * np / 4], bound_ratios[np / 2], 1.0 / bound_ratios[np / 2]);
    if (svg) { /* log-log: x = measured, y = model (dots) and bound (crosses), 1e-7 .. 1e-1 rate^2 */
        FILE *f = fopen(svg, "w");
        const double lo = -7.0, hi = -1.0, S = 400.0 / (hi - lo);
        int ok = f != NULL;
        if (ok) {
            fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' width='480' height='470' font-family='sans-serif' font-size='11'>\n"
                       "<rect width='480' height='470' fill='white'/><g transform='translate(60,20)'>\n"
                       "<rect width='400' height='400' fill='none' stroke='black'/>\n"
                       "<line x1='0' y1='400' x2='400' y2='0' stroke='#999' stroke-dasharray='4'/>\n");
            for (i = 0; i <= 6; i++)
                fprintf(f, "<text x='%g' y='415' text-anchor='middle'>1e%d</text><text x='-5' y='%g' text-anchor='end'>1e%d</text>\n",
                        i * S, (int)lo + i, 400 - i * S + 4, (int)lo + i);
            for (i = 0; i < np; i++) {
                double x = (log10(pts[i].measured) - lo) * S, ym = 400 - (log10(pts[i].predicted) - lo) * S;
                double yb = 400 - (log10(pts[i].bound) - lo) * S;
                fprintf(f, "<circle cx='%.1f' cy='%.1f' r='2.5' fill='#1565c0'/>", x, ym);
                fprintf(f, "<path d='M%.1f %.1fl5 5m0 -5l-5 5' stroke='#c62828' transform='translate(-2.5,-2.5)'/>\n", x, yb);
            }
            fprintf(f, "<text x='200' y='440' text-anchor='middle'>measured error variance of the key STF frame (rate^2)</text>\n"
                       "<text x='-45' y='200' transform='rotate(-90,-45,200)' text-anchor='middle'>predicted</text>\n"
                       "<circle cx='20' cy='20' r='3' fill='#1565c0'/><text x='28' y='24'>noise model</text>\n"
                       "<path d='M17.5 37.5l5 5m0 -5l-5 5' stroke='#c62828'/><text x='28' y='44'>Bernoulli bound r(1-r)q</text>\n"
                       "</g></svg>\n");
            ok = !ferror(f);
            ok = fclose(f) == 0 && ok;
        }
        if (!ok) { fprintf(stderr, "bench_noise: cannot write %s\n", svg); return 4; }
        printf("wrote %s\n", svg);
    }
    return 0;
}
