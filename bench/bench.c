/* bench.c - run time against error (make bench): every reconstruction method
   and preset on one scene suite, in one run, through the reconstructor.

   For each (method, scene): ms per output frame of a 30-poll sequence (the
   median of the repeats, with 1 and 2 workers and the speed-up), PSNR and
   SSIM against the exact ground truth. Writes a table to stdout, a CSV, and
   an SVG/PNG plot of mean PSNR against median ms per frame (log scale) with
   the Pareto front marked. Decoding throughput is `make bench-decode`. A
   progress line goes to stderr.

   --methods NAME,... runs only the rows named (e.g. tfi,mahtf-fast) for a
   quick measurement.

   --stages fast|balanced|quality|all (make bench-stages): instead of every
   method, the preset without the adaptive stages (no denoising, no refinement, static frames
   fitted; bilinear in fast and balanced) and with each adaptive stage added
   alone, then all of them, then the preset's defaults (--defaults-only: the
   first and the last): PSNR per scene and the frames each stage ran on, with 1 worker and
   no wall time (their cost: instruction counts, docs/mahtf.md).

   usage: bench [--data DIR] [--smoke] [--stages PRESET|all [--defaults-only]] [--csv FILE] [--svg FILE] [--png FILE]
                [--repeats N] [--ridge X] [--methods NAME,...] */
#define _POSIX_C_SOURCE 199309L
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include "bench_util.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stb_image.h>
#include <stb_image_write.h>
#include <stb_easy_font.h>

#define MAX_METHODS 24
#define MAX_SCENES 16
#define MAX_KEYS 32  /* frames of a sequence */

/* --- methods ------------------------------------------------------------ */
/* A row of the table: a name and the reconstructor's desc (the library
   chooses the method from it; this is data, not a dispatch). */
typedef struct bench_method {
    const char *name;    /* e.g. "tfp-41", "mahtf-fast" */
    const char *family;  /* "baseline" or "mahtf" */
    spkr_recon_desc desc;
} bench_method;

static int add_method(bench_method *m, int n, const char *name, spkr_method method, spkr_preset preset, int param) {
    memset(&m[n], 0, sizeof(m[n]));
    m[n].name = name;
    m[n].family = method == SPKR_METHOD_TFI || method == SPKR_METHOD_TFP ? "baseline" : "mahtf";
    m[n].desc.method = method;
    m[n].desc.preset = preset;
    if (method == SPKR_METHOD_TFI) m[n].desc.tfi.cycles = param;
    if (method == SPKR_METHOD_TFP) m[n].desc.tfp.window = param;
    return n + 1;
}

/* Keeps the methods named in the comma-separated list, in table order;
   returns how many are left. */
static int keep_methods(bench_method *m, int n, const char *list) {
    int i, kept = 0;
    for (i = 0; i < n; i++) {
        size_t len = strlen(m[i].name);
        const char *p = list;
        int named = 0;
        while (*p && !named) {
            size_t field = strcspn(p, ",");
            named = field == len && !strncmp(p, m[i].name, len);
            p += field + (p[field] == ',');
        }
        if (named) m[kept++] = m[i];
    }
    return kept;
}

/* --- scenes ------------------------------------------------------------- */
/* Each method rebuilds `frames` consecutive polls from `first` in a fresh
   context (as a video would be rebuilt); ground truth may exist for only some
   of them (the REDS files have one). */
typedef struct bench_scene {
    const char *name;
    spkr_stream stream;
    int first, frames;
    float *gt[MAX_KEYS];  /* ground truth of poll first+i, gray 0..255, or NULL */
    float white;          /* white rate of the gray conversion */
    int reds;             /* a REDS file (else simulated) */
} bench_scene;

/* A smooth scene: large blurred blobs and a gradient, little texture. */
static void smooth_scene(int w, int h, float *g) {
    int x, y;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double u = (double)x / w, v = (double)y / h;
            double val = 80 + 60 * u + 40 * sin(6.0 * u + 2.0) * cos(4.0 * v) + 30 * exp(-((u - 0.3) * (u - 0.3) + (v - 0.6) * (v - 0.6)) * 30);
            g[(size_t)y * w + x] = (float)(val < 0 ? 0 : val > 255 ? 255 : val);
        }
}

typedef struct scene_spec {
    const char *name;
    int smooth;          /* smooth scene instead of the textured test scene */
    double vx, vy, rot_deg, zoom;
    float rate, photons, dark;
} scene_spec;

static int make_scene(const scene_spec *sp, int w, int h, int frames, int first, int count, bench_scene *out) {
    /* the scene image is larger than the sensor so motion never shows its edge */
    int sw = w + 160, sh = h + 120, k;
    float *img = (float *)malloc(sizeof(float) * (size_t)sw * sh);
    spkr_image im;
    spkr_sim_desc d;
    spkr_sim sim;
    if (!img) return 0;
    if (sp->smooth) smooth_scene(sw, sh, img);
    else spkr_sim_test_scene(sw, sh, img);
    im.width = sw; im.height = sh; im.pixels = img;
    memset(&d, 0, sizeof(d));
    d.images = &im; d.image_count = 1; d.width = w; d.height = h;
    d.motion.vx = sp->vx; d.motion.vy = sp->vy;
    d.motion.rotation = sp->rot_deg * 3.14159265358979323846 / 180.0;
    d.motion.zoom = sp->zoom;
    d.rate = sp->rate; d.photons = sp->photons; d.dark = sp->dark; d.seed = 2026;
    if (spkr_simulate(&d, frames, &out->stream) != SPKR_OK || spkr_sim_init(&sim, &d) != SPKR_OK) { free(img); return 0; }
    out->name = sp->name;
    out->first = first;
    out->frames = count;
    out->white = d.rate;
    out->reds = 0;
    memset(out->gt, 0, sizeof(out->gt));
    for (k = 0; k < count; k += (count >= 12 ? 6 : 1)) { /* scored frames */
        out->gt[k] = (float *)malloc(sizeof(float) * (size_t)w * h);
        if (out->gt[k]) spkr_sim_ground_truth(&sim, first + k, out->gt[k]);
    }
    spkr_sim_free(&sim);
    free(img);
    return 1;
}

/* Bilinear sample of a w x h image at (x, y), clamped to it. */
static float sample(const float *img, int w, int h, double x, double y) {
    int x0, y0, x1, y1;
    double fx, fy;
    x = x < 0 ? 0 : (x > w - 1 ? w - 1 : x);
    y = y < 0 ? 0 : (y > h - 1 ? h - 1 : y);
    x0 = (int)x; y0 = (int)y; fx = x - x0; fy = y - y0;
    x1 = x0 + 1 < w ? x0 + 1 : x0; y1 = y0 + 1 < h ? y0 + 1 : y0;
    return (float)((img[(size_t)y0 * w + x0] * (1 - fx) + img[(size_t)y0 * w + x1] * fx) * (1 - fy) +
                   (img[(size_t)y1 * w + x0] * (1 - fx) + img[(size_t)y1 * w + x1] * fx) * fy);
}

/* --regions: a 64x64 object (the test scene, inverted) moving (0.5, 0.25)
   px per poll over the test scene, which stands still (kind 0) or moves
   (0.3, 0.15) px per poll itself (kind 1: the same scene, moving
   everywhere); kind 2 adds a second object, 48x48, moving (-0.4, 0.3) px
   per poll in the opposite corner (two small parts whose bounding box is
   most of the frame). Kinds 3 and 4 (--light) have no object: the scene
   still (3, "flicker") or moving as in kind 1 (4, "flicker-pan") at 80% of
   its gray levels under a lamp's flicker, light times 1 + 0.3 sin(2 pi (t -
   100) / 200) (100 Hz at 20 kHz). One image per poll (the simulator's image
   sequence), so the ground truth of each poll is exact. */
static int make_object_scene(int kind, int w, int h, int frames, int first, int count, bench_scene *out) {
    enum { S = 64, S2 = 48 };
    const int pan = kind == 1 || kind == 4, object = kind <= 2;
    int sw = w + 160, sh = h + 120, p, x, y, k;
    float *bg = (float *)malloc(sizeof(float) * (size_t)sw * sh), *obj = (float *)malloc(sizeof(float) * S * S);
    float *seq = (float *)malloc(sizeof(float) * (size_t)w * h * (size_t)frames);
    spkr_image *ims = (spkr_image *)malloc(sizeof(spkr_image) * (size_t)frames);
    spkr_sim_desc d;
    spkr_sim sim;
    int ok = bg && obj && seq && ims;
    if (ok) {
        spkr_sim_test_scene(sw, sh, bg);
        spkr_sim_test_scene(S, S, obj);
        for (k = 0; k < S * S; k++) obj[k] = 255.0f - obj[k];
        for (p = 0; p < frames; p++) {
            float *im = seq + (size_t)p * w * h;
            double bx = 80 + (pan ? 0.3 * p : 0), by = 60 + (pan ? 0.15 * p : 0);
            double ox = 60 + 0.5 * p, oy = 80 + 0.25 * p;
            double ox2 = w - 20 - S2 - 0.4 * p + 0.4 * 100, oy2 = 8 + 0.3 * p - 0.3 * 100; /* its poll-100 place: (w - 68, 8) */
            float light = object ? 1.0f : (float)(0.8 * (1.0 + 0.3 * sin(6.283185307179586 * (p - 100) / 200.0)));
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++) {
                    double lx = x - ox, ly = y - oy, lx2 = x - ox2, ly2 = y - oy2;
                    float g = object && lx >= 0 && ly >= 0 && lx < S - 1 && ly < S - 1 ? sample(obj, S, S, lx, ly)
                                                                             : sample(bg, sw, sh, x + bx, y + by);
                    if (kind == 2 && lx2 >= 0 && ly2 >= 0 && lx2 < S2 - 1 && ly2 < S2 - 1)
                        g = 255.0f - sample(obj, S, S, lx2, ly2); /* the test scene's corner, upright */
                    im[(size_t)y * w + x] = g * light;
                }
            ims[p].width = w; ims[p].height = h; ims[p].pixels = im;
        }
        memset(&d, 0, sizeof(d));
        d.images = ims; d.image_count = frames; d.polls_per_image = 1; d.width = w; d.height = h;
        d.rate = 0.6f; d.seed = 2026;
        ok = spkr_simulate(&d, frames, &out->stream) == SPKR_OK && spkr_sim_init(&sim, &d) == SPKR_OK;
    }
    if (ok) {
        static const char *const names[] = {"object", "object-pan", "two-objects", "flicker", "flicker-pan"};
        out->name = names[kind];
        out->first = first;
        out->frames = count;
        out->white = d.rate;
        out->reds = 0;
        memset(out->gt, 0, sizeof(out->gt));
        for (k = 0; k < count; k += (count >= 12 ? 6 : 1)) {
            out->gt[k] = (float *)malloc(sizeof(float) * (size_t)w * h);
            if (out->gt[k]) spkr_sim_ground_truth(&sim, first + k, out->gt[k]);
        }
        spkr_sim_free(&sim);
    }
    free(bg); free(obj); free(seq); free(ims);
    return ok;
}

static int load_reds(const char *dir, const char *name, int count, bench_scene *out) {
    char path[1024];
    spkr_decode_desc dd;
    int w, h, c, k;
    unsigned char *px;
    memset(&dd, 0, sizeof(dd));
    snprintf(path, sizeof(path), "%s/reds/%s_key_id151.dat", dir, name);
    if (spkr_decode_file(path, &dd, &out->stream, NULL) != SPKR_OK) { fprintf(stderr, "bench: cannot read %s\n", path); return 0; }
    snprintf(path, sizeof(path), "%s/reds/%s_key_id151.png", dir, name);
    px = stbi_load(path, &w, &h, &c, 1);
    if (!px || w != out->stream.width || h != out->stream.height) {
        fprintf(stderr, "bench: cannot read %s\n", path);
        spkr_stream_free(&out->stream);
        if (px) stbi_image_free(px);
        return 0;
    }
    out->name = name;
    out->first = 151 - count / 2; /* the ground truth is poll 151, in the middle of the range */
    if (count > MAX_KEYS) { spkr_stream_free(&out->stream); stbi_image_free(px); return 0; }
    out->white = 0.6f;             /* the REDS-based files' white rate */
    out->reds = 1;
    out->frames = count;
    memset(out->gt, 0, sizeof(out->gt));
    out->gt[count / 2] = (float *)malloc(sizeof(float) * (size_t)w * h);
    for (k = 0; k < w * h; k++) out->gt[count / 2][k] = px[k];
    stbi_image_free(px);
    return 1;
}

/* --- results ------------------------------------------------------------ */
typedef struct bench_result {
    double ms_median[2], ms_min[2], ms_max[2]; /* [0]: 1 worker, [1]: 2 workers */
    double psnr, ssim;
    int history, latency;   /* the reconstructor's window: polls before and after a poll */
    double peak_mb;         /* its allocations' high-water mark over the run, MB */
    int frames, is_static, refined; /* the first run's frames, and how many took the static shortcut / refined */
    int denoised;           /* ... and how many were denoised */
    int partial;            /* ... and how many moved in part of the frame only (stats.pixels_static) */
    int light_matched;      /* ... and how many had a knot's light matched (stats.light_matched) */
    double agreeing;        /* ... and the blocks whose taps agreed (stats.blocks_agreeing), summed */
    int ok;
} bench_result;

static int runs_workers = 2; /* 1 with --stages: PSNR, not time */

/* A counting allocator: the reconstructor's high-water mark. */
typedef struct alloc_count { size_t current, peak; } alloc_count;
static void *count_alloc(void *user, size_t size) {
    alloc_count *c = (alloc_count *)user;
    size_t *p = (size_t *)malloc(size + 2 * sizeof(size_t)); /* two words keep the payload aligned */
    if (!p) return NULL;
    p[0] = size;
    c->current += size;
    if (c->current > c->peak) c->peak = c->current;
    return p + 2;
}
static void count_free(void *user, void *ptr) {
    alloc_count *c = (alloc_count *)user;
    size_t *p = (size_t *)ptr;
    if (!p) return;
    c->current -= p[-2];
    free(p - 2);
}

/* Reconstructs the scene's polls first .. first+frames-1 as a sequence with
   a fresh reconstructor (frames pushed from first - history, as the tool
   reads a range), `repeats` times per worker count. The time per frame is
   the whole run (set-up, pushes, frames) over the frames: what a range
   costs. Scoring (first repeat, 1 worker) is not timed. Both worker counts
   must give the same bytes (checked). */
static bench_result run_one(const bench_method *m, const bench_scene *sc, int repeats) {
    bench_result r;
    size_t n = (size_t)sc->stream.width * sc->stream.height, p;
    float *rate = (float *)malloc(n * sizeof(float)), *rec = (float *)malloc(n * sizeof(float));
    float *first_run = (float *)malloc(n * sizeof(float) * (size_t)sc->frames);
    uint8_t *g = (uint8_t *)malloc(n);
    double times[16], psnr = 0, ssim = 0;
    int k, rep, scored = 0, ok = rate && rec && g && first_run, w;
    memset(&r, 0, sizeof(r));
    if (repeats > 16) repeats = 16;
    for (w = 0; w < runs_workers && ok; w++)
        for (rep = 0; rep < repeats && ok; rep++) {
            spkr_recon_desc d = m->desc;
            spkr_recon rc;
            double t0 = bench_now(), elapsed = 0;
            int t, start;
            alloc_count counted = {0, 0};
            if (rep == 0 && w == 0) { /* the first run also counts the reconstructor's memory */
                d.allocator.alloc_fn = count_alloc;
                d.allocator.free_fn = count_free;
                d.allocator.user = &counted;
            }
            d.width = sc->stream.width;
            d.height = sc->stream.height;
            d.white_rate = sc->white;
            d.workers = w + 1;
            ok = spkr_recon_init(&rc, &d) == SPKR_OK;
            if (!ok) break;
            start = sc->first - rc.history < 0 ? 0 : sc->first - rc.history;
            ok = spkr_recon_start_at(&rc, start) == SPKR_OK;
            for (k = 0, t = start; ok && k < sc->frames; t++) {
                if (t < sc->stream.frames) ok = spkr_recon_push(&rc, sc->stream.bits + (size_t)t * sc->stream.frame_bytes) == SPKR_OK;
                else ok = spkr_recon_finish(&rc) == SPKR_OK;
                while (ok && k < sc->frames && spkr_recon_ready(&rc, sc->first + k) == SPKR_OK) {
                    ok = spkr_recon_frame(&rc, sc->first + k, rate) == SPKR_OK;
                    if (!ok) break;
                    if (rep == 0 && w == 0) { /* what the adaptive decisions did */
                        memcpy(first_run + (size_t)k * n, rate, n * sizeof(float));
                        r.frames++;
                        r.is_static += rc.stats.is_static;
                        r.refined += rc.stats.refined;
                        r.denoised += rc.stats.denoised;
                        r.partial += rc.stats.pixels_static > 0;
                        r.light_matched += rc.stats.light_matched > 0;
                        r.agreeing += rc.stats.blocks_agreeing;
                    }
                    else if (memcmp(first_run + (size_t)k * n, rate, n * sizeof(float))) {
                        fprintf(stderr, "\nbench: %s on %s: %d workers gave other bytes at poll %d\n", m->name, sc->name,
                                w + 1, sc->first + k);
                        ok = 0;
                    }
                    if (rep == 0 && w == 0 && sc->gt[k]) {
                        elapsed += bench_now() - t0; /* scoring is not part of the time */
                        spkr_rate_to_gray(rate, n, sc->white, g);
                        for (p = 0; p < n; p++) rec[p] = g[p];
                        psnr += spkr_psnr(rec, sc->gt[k], n);
                        ssim += spkr_ssim(rec, sc->gt[k], sc->stream.width, sc->stream.height);
                        scored++;
                        t0 = bench_now();
                    }
                    k++;
                }
            }
            if (rep == 0 && w == 0) { r.history = rc.history; r.latency = rc.latency; }
            spkr_recon_free(&rc);
            if (rep == 0 && w == 0) r.peak_mb = counted.peak / 1e6;
            elapsed += bench_now() - t0;
            times[rep] = elapsed * 1e3 / sc->frames;
            if (rep == repeats - 1) {
                bench_stats s = bench_summarise(times, repeats);
                r.ms_median[w] = s.median; r.ms_min[w] = s.min; r.ms_max[w] = s.max;
            }
        }
    if (ok && scored > 0) {
        r.psnr = psnr / scored;
        r.ssim = ssim / scored;
        r.ok = 1;
    }
    free(rate); free(rec); free(g); free(first_run);
    return r;
}

/* --- the plot ----------------------------------------------------------- */
/* Pareto front: no other method is both faster and better (mean PSNR). */
static int dominated(int i, int nm, const double *ms, const double *ps) {
    int j;
    for (j = 0; j < nm; j++)
        if (j != i && ms[j] <= ms[i] && ps[j] >= ps[i] && (ms[j] < ms[i] || ps[j] > ps[i])) return 1;
    return 0;
}

/* A drawing surface with two back ends, so the plot is drawn once: SVG text,
   or an RGB raster written as PNG (stb_image_write, text by stb_easy_font). */
typedef struct canvas {
    FILE *svg;            /* SVG back end when non-NULL */
    unsigned char *rgb;   /* raster back end: width*height*3 */
    int width, height;
} canvas;

static void hex_rgb(const char *hex, unsigned char c[3]) {
    unsigned v = (unsigned)strtoul(hex + 1, NULL, 16);
    if (strlen(hex) == 4) { c[0] = (unsigned char)(((v >> 8) & 15) * 17); c[1] = (unsigned char)(((v >> 4) & 15) * 17); c[2] = (unsigned char)((v & 15) * 17); }
    else { c[0] = (unsigned char)(v >> 16); c[1] = (unsigned char)(v >> 8); c[2] = (unsigned char)v; }
}
static void put_px(canvas *c, int x, int y, const unsigned char col[3]) {
    if (x < 0 || y < 0 || x >= c->width || y >= c->height) return;
    memcpy(c->rgb + ((size_t)y * c->width + x) * 3, col, 3);
}
static void cv_line(canvas *c, double x0, double y0, double x1, double y1, const char *color, double width) {
    if (c->svg) {
        fprintf(c->svg, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"%.1f\"/>\n", x0, y0, x1, y1, color, width);
    } else {
        unsigned char col[3];
        int i, steps = (int)(fabs(x1 - x0) > fabs(y1 - y0) ? fabs(x1 - x0) : fabs(y1 - y0)) + 1, dx, dy, r = width > 1.2 ? 1 : 0;
        hex_rgb(color, col);
        for (i = 0; i <= steps; i++) {
            double t = (double)i / steps;
            for (dx = -r; dx <= r; dx++)
                for (dy = -r; dy <= r; dy++) put_px(c, (int)(x0 + t * (x1 - x0) + 0.5) + dx, (int)(y0 + t * (y1 - y0) + 0.5) + dy, col);
        }
    }
}
static void cv_circle(canvas *c, double x, double y, double radius, const char *fill, const char *stroke) {
    if (c->svg) {
        fprintf(c->svg, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"%.0f\" fill=\"%s\" stroke=\"%s\" stroke-width=\"1.5\"/>\n", x, y, radius, fill,
                stroke ? stroke : "none");
    } else {
        unsigned char f[3], st[3];
        int dx, dy, r = (int)radius + 1;
        hex_rgb(fill, f);
        if (stroke) hex_rgb(stroke, st);
        for (dy = -r; dy <= r; dy++)
            for (dx = -r; dx <= r; dx++) {
                double d = sqrt((double)(dx * dx + dy * dy));
                if (d <= radius - 1.2 || (!stroke && d <= radius)) put_px(c, (int)x + dx, (int)y + dy, f);
                else if (stroke && d <= radius + 0.5) put_px(c, (int)x + dx, (int)y + dy, st);
            }
    }
}
/* anchor: 0 start, 1 middle, 2 end. */
static void cv_text(canvas *c, double x, double y, const char *text, const char *color, int anchor, int size) {
    if (c->svg) {
        static const char *anchors[] = {"start", "middle", "end"};
        fprintf(c->svg, "<text x=\"%.1f\" y=\"%.1f\" fill=\"%s\" font-size=\"%d\" text-anchor=\"%s\">%s</text>\n", x, y, color, size,
                anchors[anchor], text);
    } else {
        static float quads[8000];
        unsigned char col[3], rgba[4] = {0, 0, 0, 255};
        char buf[512];
        int q, n, w, scale = size >= 14 ? 2 : 1, px, py;
        snprintf(buf, sizeof(buf), "%s", text);
        hex_rgb(color, col);
        w = stb_easy_font_width(buf) * scale;
        x -= anchor == 1 ? w / 2.0 : anchor == 2 ? w : 0;
        y -= 8 * scale; /* easy_font draws below y; SVG text sits on its baseline */
        n = stb_easy_font_print(0, 0, buf, rgba, quads, (int)sizeof(quads));
        for (q = 0; q < n; q++) { /* each quad: 4 vertices of x, y, z, colour (16 bytes) */
            const float *v = quads + q * 16;
            int x0 = (int)v[0], y0 = (int)v[1], x1 = (int)v[8], y1 = (int)v[9];
            for (py = y0 * scale; py < y1 * scale; py++)
                for (px = x0 * scale; px < x1 * scale; px++) put_px(c, (int)x + px, (int)y + py, col);
        }
    }
}

/* The plot: mean PSNR against median ms per frame (log), Pareto front marked. */
static void draw_plot(canvas *c, const char *title, const char *machine, int nm, const bench_method *ms_list, const double *ms,
                      const double *ps) {
    const double W = c->width, H = c->height, L = 70, R = 20, T = 52, B = 60;
    double labels[MAX_METHODS][3], xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9, lx0, lx1;
    int nlabels = 0, i, order[MAX_METHODS], no = 0, a, b;
    char num[32];
    for (i = 0; i < nm; i++) {
        double lx = log10(ms[i] > 1e-3 ? ms[i] : 1e-3);
        if (lx < xmin) xmin = lx;
        if (lx > xmax) xmax = lx;
        if (ps[i] < ymin) ymin = ps[i];
        if (ps[i] > ymax) ymax = ps[i];
    }
    lx0 = floor(xmin); lx1 = ceil(xmax);
    if (lx1 <= lx0) lx1 = lx0 + 1;
    ymin = floor(ymin - 0.5); ymax = ceil(ymax + 0.5);
#define SX(lx) (L + ((lx) - lx0) / (lx1 - lx0) * (W - L - R))
#define SY(p) (T + (ymax - (p)) / (ymax - ymin) * (H - T - B))
    cv_text(c, L, 22, title, "#000", 0, 15);
    cv_text(c, L, 40, machine, "#555", 0, 11);
    for (a = (int)lx0; a <= (int)lx1; a++) { /* decades */
        cv_line(c, SX(a), T, SX(a), H - B, "#ddd", 1);
        snprintf(num, sizeof(num), "%g", pow(10.0, a));
        cv_text(c, SX(a), H - B + 16, num, "#000", 1, 12);
    }
    for (b = (int)ymin; b <= (int)ymax; b++) {
        cv_line(c, L, SY(b), W - R, SY(b), "#eee", 1);
        snprintf(num, sizeof(num), "%d", b);
        cv_text(c, L - 6, SY(b) + 4, num, "#000", 2, 12);
    }
    cv_text(c, (L + W - R) / 2, H - 18, "ms per 400x250 frame in a sequence, 2 workers (log scale)", "#000", 1, 12);
    cv_text(c, 8, T - 8, "PSNR dB", "#000", 0, 12);
    /* the Pareto front as a line, fastest first */
    for (i = 0; i < nm; i++) if (!dominated(i, nm, ms, ps)) order[no++] = i;
    for (a = 0; a < no; a++) for (b = a + 1; b < no; b++) if (ms[order[b]] < ms[order[a]]) { int t = order[a]; order[a] = order[b]; order[b] = t; }
    for (a = 0; a + 1 < no; a++)
        cv_line(c, SX(log10(ms[order[a]] > 1e-3 ? ms[order[a]] : 1e-3)), SY(ps[order[a]]),
                SX(log10(ms[order[a + 1]] > 1e-3 ? ms[order[a + 1]] : 1e-3)), SY(ps[order[a + 1]]), "#d33", 1.5);
    for (i = 0; i < nm; i++) {
        static const double offsets[] = {-6, 16, -20, 30, -34};
        double x = SX(log10(ms[i] > 1e-3 ? ms[i] : 1e-3)), y = SY(ps[i]), ly = y - 6;
        int front = !dominated(i, nm, ms, ps), mahtf = !strcmp(ms_list[i].family, "mahtf"), tries;
        cv_circle(c, x, y, front ? 5 : 4, mahtf ? "#2a6" : "#57c", front ? "#d33" : NULL);
        /* place the label where it does not cover an earlier one (about 7 px a character, 12 px high) */
        for (tries = 0; tries < 5; tries++) {
            int k, clash = 0;
            ly = y + offsets[tries];
            for (k = 0; k < nlabels; k++)
                if (fabs(labels[k][1] - ly) < 12 && x + 7 < labels[k][0] + labels[k][2] && labels[k][0] < x + 7 + 7.0 * strlen(ms_list[i].name))
                    clash = 1;
            if (!clash) break;
        }
        labels[nlabels][0] = x + 7; labels[nlabels][1] = ly; labels[nlabels][2] = 7.0 * strlen(ms_list[i].name);
        nlabels++;
        cv_text(c, x + 7, ly, ms_list[i].name, "#000", 0, 12);
    }
    cv_text(c, W - R - 230, H - B - 28, "red line and rings: Pareto front", "#d33", 0, 12);
    cv_text(c, W - R - 230, H - B - 12, "green: MAHTF family", "#2a6", 0, 12);
    cv_text(c, W - R - 95, H - B - 12, "blue: baselines", "#57c", 0, 12);
#undef SX
#undef SY
}

static void write_plots(const char *svg_path, const char *png_path, const char *title, const char *machine, int nm,
                        const bench_method *ms_list, const double *ms, const double *ps) {
    canvas c;
    memset(&c, 0, sizeof(c));
    c.width = 760; c.height = 480;
    if (svg_path) {
        c.svg = fopen(svg_path, "w");
        if (!c.svg) fprintf(stderr, "bench: cannot write %s\n", svg_path);
        else {
            fprintf(c.svg, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%d\" height=\"%d\" font-family=\"sans-serif\">\n"
                           "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n", c.width, c.height);
            draw_plot(&c, title, machine, nm, ms_list, ms, ps);
            fprintf(c.svg, "</svg>\n");
            fclose(c.svg);
            printf("wrote %s\n", svg_path);
        }
        c.svg = NULL;
    }
    if (png_path) {
        c.rgb = (unsigned char *)malloc((size_t)c.width * c.height * 3);
        if (!c.rgb) return;
        memset(c.rgb, 255, (size_t)c.width * c.height * 3);
        draw_plot(&c, title, machine, nm, ms_list, ms, ps);
        if (stbi_write_png(png_path, c.width, c.height, 3, c.rgb, c.width * 3)) printf("wrote %s\n", png_path);
        else fprintf(stderr, "bench: cannot write %s\n", png_path);
        free(c.rgb);
    }
}

/* The machine, for the record: CPU model (Linux /proc/cpuinfo) and cores. */
static void describe_machine(char *out, size_t size) {
    char line[512], model[256] = "unknown CPU";
    int cores = 0;
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (f) {
        while (fgets(line, sizeof(line), f)) {
            char *colon = strchr(line, ':');
            if (!colon) continue;
            if (strncmp(line, "model name", 10) != 0) continue;
            if (cores++ == 0) {
                size_t n = strlen(colon + 2);
                snprintf(model, sizeof(model), "%.*s", (int)(n > 0 && colon[1 + n] == '\n' ? n - 1 : n), colon + 2);
            }
        }
        fclose(f);
    }
    snprintf(out, size, "%s, %d logical cores", model, cores);
}

static void free_scenes(bench_scene *scenes, int ns) {
    int j, k;
    for (j = 0; j < ns; j++) {
        spkr_stream_free(&scenes[j].stream);
        for (k = 0; k < scenes[j].frames; k++) free(scenes[j].gt[k]);
    }
}

/* --stages: the rows of one preset: without the adaptive stages (bilinear in fast and balanced,
   no denoising, no refinement, static frames fitted), with each adaptive
   stage alone, all of them, and the preset's own defaults; defaults_only:
   only the first and the last. */
static int add_stage_rows(bench_method *m, int n, spkr_preset preset, int defaults) {
    static const char *names[SPKR_PRESET_COUNT][7] = {
        {0}, {"fast-base", "fast+static", "fast+denoise", "fast+refine", "fast+bicubic", "fast-all", "fast"},
        {"balanced-base", "balanced+static", "balanced+denoise", "balanced+refine", "balanced+bicubic", "balanced-all",
         "balanced"},
        {"quality-base", "quality+static", "quality+denoise", "quality+refine", "quality+bicubic", "quality-all", "quality"}};
    int s;
    for (s = 0; s < 7; s++) {
        spkr_mahtf_desc *d;
        if ((preset == SPKR_PRESET_QUALITY && s == 4) || (defaults && s > 0 && s < 6)) continue; /* quality: bicubic already */
        n = add_method(m, n, names[preset][s], SPKR_METHOD_MAHTF, preset, 0);
        if (s == 6) continue; /* the preset's own defaults */
        d = &m[n - 1].desc.mahtf;
        d->interp = preset == SPKR_PRESET_QUALITY || s >= 4 ? SPKR_INTERP_BICUBIC : SPKR_INTERP_BILINEAR;
        d->static_average = s == 1 || s == 5 ? 1 : -1;
        d->denoise = s == 2 || s == 5 ? 1.0f : -1.0f;
        d->refine = s == 3 || s == 5 ? 1 : -1;
    }
    return n;
}

/* The machine line, then the scenes of make_object_scene's kinds first ..
   first + count - 1: 400x250, seq frames around poll 100. 0 (nothing left
   allocated) when one cannot be made. */
static int make_kind_scenes(int first, int count, int seq, bench_scene *scenes) {
    char machine[400];
    int j;
    describe_machine(machine, sizeof(machine));
    printf("machine: %s\n", machine);
    for (j = 0; j < count; j++)
        if (!make_object_scene(first + j, 400, 250, 201, 100 - seq / 2, seq, &scenes[j])) {
            fprintf(stderr, "bench: cannot make the %s scenes\n", first < 3 ? "object" : "flicker");
            free_scenes(scenes, j);
            return 0;
        }
    return 1;
}
/* A row of MAHTF with a preset's defaults. */
static bench_method mahtf_row(spkr_preset preset) {
    bench_method m;
    memset(&m, 0, sizeof(m));
    m.name = spkr_preset_name(preset);
    m.family = "mahtf";
    m.desc.method = SPKR_METHOD_MAHTF;
    m.desc.preset = preset;
    return m;
}

/* --regions: the per-region static decision (spkr_mahtf_desc.static_regions)
   on a small moving object over a still background, against the same scene
   with the regions off and against it moving everywhere (object-pan), and
   on two small objects far apart with the regions on and off: ms per frame
   with 1 and 2 workers, PSNR, and the frames that moved in part only. */
static int bench_regions(int repeats) {
    enum { ROWS = 5 };
    static bench_scene scenes[3];
    static const spkr_preset presets[] = {SPKR_PRESET_FAST, SPKR_PRESET_BALANCED, SPKR_PRESET_QUALITY};
    static const int row_scene[ROWS] = {0, 0, 1, 2, 2}, row_off[ROWS] = {0, 1, 0, 0, 1};
    static const char *const row_name[ROWS] = {"object", "object, regions off", "object-pan", "two-objects",
                                               "two-objects, regions off"};
    int i, j, seq = 30;
    if (!make_kind_scenes(0, 3, seq, scenes)) return 1;
    printf("a 64x64 object moving over a still scene (object), the same scene moving everywhere (object-pan) and\n"
           "a second, 48x48 object in the opposite corner (two-objects); 400x250, %d frames each, %d repeat(s);\n"
           "ms per frame, median (1 / 2 workers); static_regions on / off\n\n", seq, repeats);
    printf("%-9s %-26s %9s %9s %8s %8s\n", "preset", "scene", "ms 1w", "ms 2w", "PSNR", "partial");
    for (i = 0; i < 3; i++) {
        bench_result r[ROWS];
        for (j = 0; j < ROWS; j++) {
            bench_method m = mahtf_row(presets[i]);
            if (row_off[j]) m.desc.mahtf.static_regions = -1;
            fprintf(stderr, "bench: %s %d / %d\r", m.name, j + 1, ROWS);
            r[j] = run_one(&m, &scenes[row_scene[j]], repeats);
            if (!r[j].ok) { fprintf(stderr, "\nbench: a run failed\n"); free_scenes(scenes, 3); return 1; }
            printf("%-9s %-26s %9.2f %9.2f %8.2f %5d/%2d\n", m.name, row_name[j], r[j].ms_median[0], r[j].ms_median[1],
                   r[j].psnr, r[j].partial, r[j].frames);
        }
        printf("%-9s object against object-pan: %.2fx / %.2fx faster; regions on - off: %+.2f dB, %.2fx / %.2fx faster\n",
               spkr_preset_name(presets[i]), r[2].ms_median[0] / r[0].ms_median[0], r[2].ms_median[1] / r[0].ms_median[1],
               r[0].psnr - r[1].psnr, r[1].ms_median[0] / r[0].ms_median[0], r[1].ms_median[1] / r[0].ms_median[1]);
        printf("%-9s two-objects, regions on - off: %+.2f dB, %.2fx / %.2fx faster\n\n", spkr_preset_name(presets[i]),
               r[3].psnr - r[4].psnr, r[4].ms_median[0] / r[3].ms_median[0], r[4].ms_median[1] / r[3].ms_median[1]);
    }
    free_scenes(scenes, 3);
    return 0;
}

/* --light: light matching (spkr_mahtf_desc.light_match) under a lamp's
   flicker, on the still scene and on the same scene moving (make_object_scene
   kinds 3 and 4), with the matching on and off: ms per frame with 1 and 2
   workers, PSNR, and the frames where a knot's light was matched. */
static int bench_light(int repeats) {
    static bench_scene scenes[2];
    static const spkr_preset presets[] = {SPKR_PRESET_FAST, SPKR_PRESET_BALANCED, SPKR_PRESET_QUALITY};
    int i, j, seq = 30;
    if (!make_kind_scenes(3, 2, seq, scenes)) return 1;
    printf("the test scene at 80%% of its gray levels under a light of 1 + 0.3 sin(2 pi (t - 100) / 200), still\n"
           "(flicker) or moving (0.3, 0.15) px per poll (flicker-pan); 400x250, %d frames each, %d repeat(s);\n"
           "ms per frame, median (1 / 2 workers); light_match on / off\n\n", seq, repeats);
    printf("%-9s %-20s %9s %9s %8s %8s\n", "preset", "scene", "ms 1w", "ms 2w", "PSNR", "matched");
    for (i = 0; i < 3; i++) {
        bench_result r[4];
        for (j = 0; j < 4; j++) {
            bench_method m = mahtf_row(presets[i]);
            if (j % 2) m.desc.mahtf.light_match = -1;
            fprintf(stderr, "bench: %s %d / 4\r", m.name, j + 1);
            r[j] = run_one(&m, &scenes[j / 2], repeats);
            if (!r[j].ok) { fprintf(stderr, "\nbench: a run failed\n"); free_scenes(scenes, 2); return 1; }
            printf("%-9s %-20s %9.2f %9.2f %8.2f %5d/%2d\n", m.name, j % 2 ? (j / 2 ? "flicker-pan, off" : "flicker, off")
                                                                              : scenes[j / 2].name,
                   r[j].ms_median[0], r[j].ms_median[1], r[j].psnr, r[j].light_matched, r[j].frames);
        }
        printf("%-9s light matching on - off: flicker %+.2f dB (%.2fx / %.2fx the time), flicker-pan %+.2f dB (%.2fx / %.2fx)\n\n",
               spkr_preset_name(presets[i]), r[0].psnr - r[1].psnr, r[0].ms_median[0] / r[1].ms_median[0],
               r[0].ms_median[1] / r[1].ms_median[1], r[2].psnr - r[3].psnr, r[2].ms_median[0] / r[3].ms_median[0],
               r[2].ms_median[1] / r[3].ms_median[1]);
    }
    free_scenes(scenes, 2);
    return 0;
}

/* --stages: PSNR of each row, per scene, and the frames refined / denoised. */
static void print_stages(const bench_method *methods, int nm, const bench_scene *scenes, int ns,
                         bench_result res[][MAX_SCENES]) {
    int i, j;
    printf("\n%-17s %9s %9s", "row", "sim PSNR", "REDS PSNR");
    for (j = 0; j < ns; j++) printf(" %10.10s", scenes[j].name);
    printf("\n");
    for (i = 0; i < nm; i++) {
        double sim = 0, reds = 0;
        int nsim = 0, nreds = 0;
        for (j = 0; j < ns; j++) {
            if (scenes[j].reds) { reds += res[i][j].psnr; nreds++; } else { sim += res[i][j].psnr; nsim++; }
        }
        printf("%-17s %9.2f %9.2f", methods[i].name, nsim ? sim / nsim : 0.0, nreds ? reds / nreds : 0.0);
        for (j = 0; j < ns; j++) printf(" %10.2f", res[i][j].psnr);
        printf("\n%-37s", "  frames refined / denoised:");
        for (j = 0; j < ns; j++) printf("      %2d/%2d", res[i][j].refined, res[i][j].denoised);
        printf("\n");
    }
    printf("(sim / REDS PSNR: the means over the simulated scenes / the REDS files)\n");
}

/* --- main ---------------------------------------------------------------- */
int main(int argc, char **argv) {
    const char *data = NULL, *only = NULL, *csv_path = "build/bench.csv", *svg_path = "build/bench.svg", *png_path = NULL;
    int smoke = 0, regions = 0, light = 0, repeats = 2, a, nm = 0, ns = 0, i, j, done = 0, seq = 30, w;
    const char *stages = NULL; /* --stages PRESET|all */
    spkr_preset stage_preset = SPKR_PRESET_DEFAULT;
    int defaults_only = 0; /* --defaults-only: of the --stages rows, the first (no adaptive stage) and the preset's defaults */
    float ridge = 0.0f; /* --ridge: the LTF ridge of every MAHTF row (0 = the library default) */
    static bench_method methods[MAX_METHODS];
    static bench_scene scenes[MAX_SCENES];
    static bench_result res[MAX_METHODS][MAX_SCENES];
    double mean_ms[2][MAX_METHODS], mean_psnr[MAX_METHODS], mean_ssim[MAX_METHODS];
    static const scene_spec suite[] = {
        {"static", 0, 0, 0, 0, 0, 0.6f, 0, 0},
        {"slow-translation", 0, 0.2, 0.1, 0, 0, 0.6f, 0, 0},
        {"fast-translation", 0, 1.5, -0.5, 0, 0, 0.6f, 0, 0},
        {"rotation", 0, 0, 0, 0.05, 0, 0.6f, 0, 0},
        {"zoom", 0, 0, 0, 0, 0.002, 0.6f, 0, 0},
        {"smooth-moving", 1, 0.6, 0.3, 0, 0, 0.6f, 0, 0},
        {"low-light", 0, 0.4, 0.2, 0, 0, 0.1f, 0, 0},
        {"noisy", 0, 0.4, 0.2, 0, 0, 0.6f, 4.0f, 0.01f},
    };
    FILE *csv;
    char machine[400];
    for (a = 1; a < argc; a++) {
        if (!strcmp(argv[a], "--data") && a + 1 < argc) data = argv[++a];
        else if (!strcmp(argv[a], "--smoke")) smoke = 1;
        else if (!strcmp(argv[a], "--stages") && a + 1 < argc) stages = argv[++a];
        else if (!strcmp(argv[a], "--defaults-only")) defaults_only = 1;
        else if (!strcmp(argv[a], "--csv") && a + 1 < argc) csv_path = argv[++a];
        else if (!strcmp(argv[a], "--svg") && a + 1 < argc) svg_path = argv[++a];
        else if (!strcmp(argv[a], "--png") && a + 1 < argc) png_path = argv[++a];
        else if (!strcmp(argv[a], "--repeats") && a + 1 < argc) repeats = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--ridge") && a + 1 < argc) ridge = (float)atof(argv[++a]);
        else if (!strcmp(argv[a], "--methods") && a + 1 < argc) only = argv[++a];
        else if (!strcmp(argv[a], "--regions")) regions = 1;
        else if (!strcmp(argv[a], "--light")) light = 1;
        else {
            fprintf(stderr, "usage: bench [--data DIR] [--smoke] [--stages fast|balanced|quality|all [--defaults-only]]\n"
                            "             [--csv FILE] [--svg FILE] [--png FILE] [--repeats N] [--ridge X] [--methods NAME,...]\n"
                            "       bench [--repeats N] --regions\n"
                            "       bench [--repeats N] --light\n");
            return 1;
        }
    }
    if (stages && strcmp(stages, "all") && (spkr_preset_parse(stages, &stage_preset) != SPKR_OK ||
                                             stage_preset == SPKR_PRESET_DEFAULT)) {
        fprintf(stderr, "bench: --stages %s: not fast, balanced, quality or all\n", stages);
        return 1;
    }
    if (repeats < 1 || repeats > 16) repeats = 2;
    if (regions) return bench_regions(repeats);
    if (light) return bench_light(repeats);
    describe_machine(machine, sizeof(machine));
    printf("machine: %s\n", machine);
    if (smoke) repeats = 1;
    /* methods: the baselines, then the motion-aligned methods and presets */
    nm = add_method(methods, nm, "tfi", SPKR_METHOD_TFI, SPKR_PRESET_DEFAULT, 1);
    nm = add_method(methods, nm, "tfi-m4", SPKR_METHOD_TFI, SPKR_PRESET_DEFAULT, 4);
    nm = add_method(methods, nm, "tfp-13", SPKR_METHOD_TFP, SPKR_PRESET_DEFAULT, 13);
    nm = add_method(methods, nm, "tfp-21", SPKR_METHOD_TFP, SPKR_PRESET_DEFAULT, 21);
    nm = add_method(methods, nm, "tfp-41", SPKR_METHOD_TFP, SPKR_PRESET_DEFAULT, 41);
    nm = add_method(methods, nm, "tfp-81", SPKR_METHOD_TFP, SPKR_PRESET_DEFAULT, 81);
    nm = add_method(methods, nm, "stf", SPKR_METHOD_STF, SPKR_PRESET_BALANCED, 0);
    nm = add_method(methods, nm, "ltf", SPKR_METHOD_LTF, SPKR_PRESET_BALANCED, 0);
    nm = add_method(methods, nm, "mahtf-fast", SPKR_METHOD_MAHTF, SPKR_PRESET_FAST, 0);
    nm = add_method(methods, nm, "mahtf-balanced", SPKR_METHOD_MAHTF, SPKR_PRESET_BALANCED, 0);
    nm = add_method(methods, nm, "mahtf-quality", SPKR_METHOD_MAHTF, SPKR_PRESET_QUALITY, 0);
    /* the adaptive decisions' effect: the balanced preset without the refinement / without any shortcut */
    nm = add_method(methods, nm, "mahtf-norefine", SPKR_METHOD_MAHTF, SPKR_PRESET_BALANCED, 0);
    methods[nm - 1].desc.mahtf.no_refine = 1;
    nm = add_method(methods, nm, "mahtf-full", SPKR_METHOD_MAHTF, SPKR_PRESET_BALANCED, 0);
    methods[nm - 1].desc.mahtf.force_full = 1;
    nm = add_method(methods, nm, "mahtf-fitall", SPKR_METHOD_MAHTF, SPKR_PRESET_BALANCED, 0);
    methods[nm - 1].desc.mahtf.uniform_agreeing = -1;
    if (stages) { /* instead of the methods above */
        spkr_preset p;
        nm = 0;
        runs_workers = 1;
        repeats = 1;
        for (p = SPKR_PRESET_FAST; p < SPKR_PRESET_COUNT; p++)
            if (!strcmp(stages, "all") || stage_preset == p) nm = add_stage_rows(methods, nm, p, defaults_only);
    }
    for (i = 0; i < nm; i++) methods[i].desc.mahtf.ridge = ridge;
    if (only && (nm = keep_methods(methods, nm, only)) == 0) {
        fprintf(stderr, "bench: --methods %s names no method\n", only);
        return 1;
    }
    if (smoke) seq = 4;
    /* scenes: a sequence of seq polls each; ground truth of every 6th (sim) or of poll 151 (REDS) */
    for (i = 0; i < (int)(sizeof(suite) / sizeof(suite[0])) && ns < MAX_SCENES; i++) {
        if (smoke && i != 0 && i != 2) continue;
        fprintf(stderr, "\rbench: simulating scene %s...          ", suite[i].name);
        if (make_scene(&suite[i], 400, 250, 201, 100 - seq / 2, seq, &scenes[ns])) ns++;
    }
    if (data) {
        static const char *reds[] = {"200_part1", "200_part3", "203_part2"};
        for (i = 0; i < (smoke ? 1 : 3); i++) if (load_reds(data, reds[i], seq, &scenes[ns])) ns++;
    }
    fputc('\n', stderr);
    printf("each method reconstructs a sequence of %d polls per scene with a fresh reconstructor, %d repeat(s), with 1 and\n"
           "2 workers (same bytes, checked); ms/frame = the whole run over the frames\n", seq, repeats);
    for (i = 0; i < nm; i++) {
        for (j = 0; j < ns; j++) {
            fprintf(stderr, "\rbench: %3d / %d  %-14s on %-18s", ++done, nm * ns, methods[i].name, scenes[j].name);
            res[i][j] = run_one(&methods[i], &scenes[j], repeats);
            if (!res[i][j].ok) { fprintf(stderr, "\nbench: %s on %s failed\n", methods[i].name, scenes[j].name); return 2; }
        }
    }
    fputc('\n', stderr);
    if (stages) { /* no time table, CSV or plot */
        print_stages(methods, nm, scenes, ns, res);
        free_scenes(scenes, ns);
        return 0;
    }
    /* table: per method, each scene's PSNR, then means */
    printf("\n%-14s %8s %8s %6s %8s %7s", "method", "ms 1w", "ms 2w", "x", "PSNR", "SSIM");
    for (j = 0; j < ns; j++) printf(" %10.10s", scenes[j].name);
    printf("\n");
    for (i = 0; i < nm; i++) { /* every method's means first: the front needs them all */
        double msv[2][MAX_SCENES];
        mean_psnr[i] = mean_ssim[i] = 0;
        for (j = 0; j < ns; j++) {
            for (w = 0; w < 2; w++) msv[w][j] = res[i][j].ms_median[w];
            mean_psnr[i] += res[i][j].psnr / ns;
            mean_ssim[i] += res[i][j].ssim / ns;
        }
        for (w = 0; w < 2; w++) mean_ms[w][i] = bench_summarise(msv[w], ns).median;
    }
    for (i = 0; i < nm; i++) {
        printf("%-14s %8.2f %8.2f %6.2f %8.2f %7.4f", methods[i].name, mean_ms[0][i], mean_ms[1][i],
               mean_ms[0][i] / mean_ms[1][i], mean_psnr[i], mean_ssim[i]);
        for (j = 0; j < ns; j++) printf(" %10.2f", res[i][j].psnr);
        printf("%s\n", dominated(i, nm, mean_ms[1], mean_psnr) ? "" : "  *");
    }
    printf("(ms 1w / 2w: median over scenes of each scene's median ms per frame with 1 / 2 workers, x = the speed-up;\n"
           " * = on the Pareto front of mean PSNR against ms with 2 workers)\n");
    printf("\nagainst the camera (40,000 polls/s) with 2 workers, and the reconstructor's window and memory at %dx%d\n"
           "(history / latency: polls before / after a poll that it reads; peak: its allocations' high-water mark)\n",
           scenes[0].stream.width, scenes[0].stream.height);
    for (i = 0; i < nm; i++)
        if (mean_ms[1][i] > 0.0)
            printf("  %-14s %9.1f frames/s = 1/%-6.0f of the poll rate  history %3d  latency %3d  peak %5.1f MB\n",
                   methods[i].name, 1000.0 / mean_ms[1][i], 40000.0 / (1000.0 / mean_ms[1][i]), res[i][0].history,
                   res[i][0].latency, res[i][0].peak_mb);
    printf("\nadaptive decisions (first run): frames that took the static shortcut / that refined the motion / of the\n"
           "scene, and the share of the blocks whose taps agreed (uniform weights, no fit), per scene\n");
    for (i = 0; i < nm; i++) {
        if (strcmp(methods[i].family, "mahtf") || methods[i].desc.method != SPKR_METHOD_MAHTF) continue;
        printf("  %-14s", methods[i].name);
        for (j = 0; j < ns; j++) {
            const spkr_stream *st = &scenes[j].stream;
            const int b = methods[i].desc.mahtf.block > 0 ? methods[i].desc.mahtf.block : 8; /* 0: the default, 8 px */
            double blocks = (double)res[i][j].frames * (double)((st->width + b - 1) / b) * (double)((st->height + b - 1) / b);
            printf(" %10.10s %2d/%2d/%2d %3.0f%%", scenes[j].name, res[i][j].is_static, res[i][j].refined, res[i][j].frames,
                   blocks > 0.0 ? 100.0 * res[i][j].agreeing / blocks : 0.0);
        }
        printf("\n");
    }
    printf("(mahtf-norefine, mahtf-full and mahtf-fitall against mahtf-balanced above: what refining, the shortcuts and\n"
           "uniform weights where the taps agree change in time and PSNR)\n");
    csv = fopen(csv_path, "w");
    if (csv) {
        fprintf(csv, "method,family,scene,ms_median,ms_min,ms_max,ms_median_2w,ms_min_2w,ms_max_2w,psnr,ssim\n");
        for (i = 0; i < nm; i++)
            for (j = 0; j < ns; j++)
                fprintf(csv, "%s,%s,%s,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.5f\n", methods[i].name, methods[i].family,
                        scenes[j].name, res[i][j].ms_median[0], res[i][j].ms_min[0], res[i][j].ms_max[0],
                        res[i][j].ms_median[1], res[i][j].ms_min[1], res[i][j].ms_max[1], res[i][j].psnr, res[i][j].ssim);
        if (fclose(csv) == 0) printf("wrote %s\n", csv_path);
        else fprintf(stderr, "bench: cannot write %s\n", csv_path);
    } else {
        fprintf(stderr, "bench: cannot write %s\n", csv_path);
    }
    write_plots(svg_path, png_path, "spikerecon: quality against run time", machine, nm, methods, mean_ms[1], mean_psnr);
    free_scenes(scenes, ns);
    return 0;
}
