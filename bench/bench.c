/* bench.c - run time against error (make bench): every reconstruction method
   and preset on one scene suite, in one run.

   For each (method, scene): ms per output frame (median over the key polls
   and repeats, with min and max), PSNR and SSIM against the exact ground
   truth. Writes a table to stdout, a CSV, and an SVG plot of mean PSNR
   against median ms per frame (log scale) with the Pareto front marked.
   Also measures decoding throughput and TFP/TFI speed against the camera's
   40,000 polls/s. A progress line goes to stderr.

   usage: bench [--data DIR] [--smoke] [--csv FILE] [--svg FILE] [--png FILE] [--repeats N] [--ridge X] */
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
#define MAX_KEYS 8

/* --- methods ------------------------------------------------------------ */
/* A method reconstructs key polls of one stream; `begin` may build state
   (a context) once per stream, outside the timing of single frames only when
   it is shared work a user would also pay once (it is timed and reported). */
typedef struct bench_method {
    const char *name;    /* e.g. "tfp-41", "mahtf-fast" */
    const char *family;  /* "baseline" or "mahtf" */
    int kind;            /* which runner */
    int param;           /* window, m, ... */
    spkr_mahtf_desc mahtf;
} bench_method;

enum { KIND_TFP, KIND_TFI, KIND_MAHTF };

typedef struct bench_state { spkr_mahtf_ctx ctx; int has_ctx; } bench_state;

static spkr_result method_begin(const bench_method *m, const spkr_stream *s, bench_state *st) {
    st->has_ctx = 0;
    if (m->kind != KIND_MAHTF) return SPKR_OK;
    st->has_ctx = 1;
    return spkr_mahtf_init(&st->ctx, s, &m->mahtf);
}
static spkr_result method_frame(const bench_method *m, const spkr_stream *s, bench_state *st, int t, float *rate) {
    switch (m->kind) {
    case KIND_TFP: return spkr_tfp(s, t, m->param, rate);
    case KIND_TFI: return spkr_tfi(s, t, m->param, 40, rate);
    default: return spkr_mahtf_frame(&st->ctx, t, rate);
    }
}
static void method_end(bench_state *st) {
    if (st->has_ctx) spkr_mahtf_free(&st->ctx);
    st->has_ctx = 0;
}

/* The MAHTF rows: the paper's ablations (STF only, LTF only) and the presets. */
static int bench_add_mahtf_methods(bench_method *m, int n, int cap) {
    static const struct { const char *name; spkr_mahtf_method method; spkr_mahtf_preset preset; } rows[] = {
        {"stf", SPKR_MAHTF_STF_ONLY, SPKR_PRESET_BALANCED},
        {"ltf", SPKR_MAHTF_LTF_ONLY, SPKR_PRESET_BALANCED},
        {"mahtf-fast", SPKR_MAHTF_FULL, SPKR_PRESET_FAST},
        {"mahtf-balanced", SPKR_MAHTF_FULL, SPKR_PRESET_BALANCED},
        {"mahtf-quality", SPKR_MAHTF_FULL, SPKR_PRESET_QUALITY},
    };
    size_t i;
    for (i = 0; i < sizeof(rows) / sizeof(rows[0]) && n < cap; i++, n++) {
        memset(&m[n], 0, sizeof(m[n]));
        m[n].name = rows[i].name;
        m[n].family = "mahtf";
        m[n].kind = KIND_MAHTF;
        m[n].mahtf.method = rows[i].method;
        m[n].mahtf.preset = rows[i].preset;
    }
    return n;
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
    for (k = 0; k < count; k++) {
        out->gt[k] = (float *)malloc(sizeof(float) * (size_t)w * h);
        spkr_sim_ground_truth(&sim, first + k, out->gt[k]);
    }
    spkr_sim_free(&sim);
    free(img);
    return 1;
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
    out->white = 0.6f;             /* the REDS-based files' white rate */
    out->frames = count;
    memset(out->gt, 0, sizeof(out->gt));
    out->gt[count / 2] = (float *)malloc(sizeof(float) * (size_t)w * h);
    for (k = 0; k < w * h; k++) out->gt[count / 2][k] = px[k];
    stbi_image_free(px);
    return 1;
}

/* --- results ------------------------------------------------------------ */
typedef struct bench_result { double ms_median, ms_min, ms_max, psnr, ssim; int ok; } bench_result;

static bench_result run_one(const bench_method *m, const bench_scene *sc, int repeats) {
    bench_result r;
    bench_state st;
    size_t n = (size_t)sc->stream.width * sc->stream.height, p;
    float *rate = (float *)malloc(n * sizeof(float)), *rec = (float *)malloc(n * sizeof(float));
    uint8_t *g = (uint8_t *)malloc(n);
    double times[16], psnr = 0, ssim = 0;
    int k, rep, scored = 0, ok = rate && rec && g;
    memset(&r, 0, sizeof(r));
    if (repeats > 16) repeats = 16;
    for (rep = 0; rep < repeats && ok; rep++) {
        double t0 = bench_now(), elapsed = 0;
        ok = method_begin(m, &sc->stream, &st) == SPKR_OK; /* a fresh context: nothing cached */
        for (k = 0; k < sc->frames && ok; k++) {
            ok = method_frame(m, &sc->stream, &st, sc->first + k, rate) == SPKR_OK;
            if (rep > 0 || !ok || !sc->gt[k]) continue;
            elapsed += bench_now() - t0; /* scoring is not part of the time */
            spkr_rate_to_gray(rate, n, sc->white, g);
            for (p = 0; p < n; p++) rec[p] = g[p];
            psnr += spkr_psnr(rec, sc->gt[k], n);
            ssim += spkr_ssim(rec, sc->gt[k], sc->stream.width, sc->stream.height);
            scored++;
            t0 = bench_now();
        }
        method_end(&st);
        elapsed += bench_now() - t0;
        times[rep] = elapsed * 1e3 / sc->frames;
    }
    if (ok && scored > 0) {
        bench_stats s = bench_summarise(times, repeats);
        r.ms_median = s.median; r.ms_min = s.min; r.ms_max = s.max;
        r.psnr = psnr / scored;
        r.ssim = ssim / scored;
        r.ok = 1;
    }
    free(rate); free(rec); free(g);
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
    cv_text(c, (L + W - R) / 2, H - 18, "ms per 400x250 frame, one core (log scale)", "#000", 1, 12);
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

/* --- throughput ---------------------------------------------------------- */
static int sink_frame(void *user, const uint8_t *frame, int64_t index) {
    (void)index;
    *(unsigned *)user += frame[0];
    return 0;
}

static void throughput(const spkr_stream *s, int repeats) {
    spkr_format f;
    size_t size = 0;
    uint8_t *buf;
    double times[16];
    int i;
    bench_stats st;
    memset(&f, 0, sizeof(f));
    f.width = s->width; f.height = s->height;
    if (spkr_encoded_size(s, &f, 0, -1, &size) != SPKR_OK || !(buf = (uint8_t *)malloc(size)) ||
        spkr_encode_memory(s, &f, 0, -1, buf, size) != SPKR_OK) return;
    for (i = 0; i < repeats; i++) {
        spkr_decoder d;
        unsigned sink = 0;
        size_t off;
        double t0 = bench_now();
        spkr_decoder_init(&d, &f, NULL);
        for (off = 0; off < size; off += 65536)
            spkr_decoder_push(&d, buf + off, size - off < 65536 ? size - off : 65536, sink_frame, &sink, NULL);
        spkr_decoder_free(&d);
        times[i] = bench_now() - t0;
    }
    st = bench_summarise(times, repeats);
    printf("decode (push, 64 KiB chunks): %.0f MB/s, %.0f polls/s at %dx%d = %.1fx the camera's 40,000 polls/s\n",
           size / st.median / 1e6, s->frames / st.median, s->width, s->height, s->frames / st.median / 40000.0);
    free(buf);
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
    snprintf(out, size, "%s, %d logical cores; timings on one core", model, cores);
}

/* --- main ---------------------------------------------------------------- */
int main(int argc, char **argv) {
    const char *data = NULL, *csv_path = "build/bench.csv", *svg_path = "build/bench.svg", *png_path = NULL;
    int smoke = 0, repeats = 3, a, nm = 0, ns = 0, i, j, done = 0;
    float ridge = 0.0f; /* --ridge: the LTF ridge of every MAHTF row (0 = the library default) */
    static bench_method methods[MAX_METHODS];
    static bench_scene scenes[MAX_SCENES];
    static bench_result res[MAX_METHODS][MAX_SCENES];
    double mean_ms[MAX_METHODS], mean_psnr[MAX_METHODS], mean_ssim[MAX_METHODS];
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
        else if (!strcmp(argv[a], "--csv") && a + 1 < argc) csv_path = argv[++a];
        else if (!strcmp(argv[a], "--svg") && a + 1 < argc) svg_path = argv[++a];
        else if (!strcmp(argv[a], "--png") && a + 1 < argc) png_path = argv[++a];
        else if (!strcmp(argv[a], "--repeats") && a + 1 < argc) repeats = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--ridge") && a + 1 < argc) ridge = (float)atof(argv[++a]);
        else { fprintf(stderr, "usage: bench [--data DIR] [--smoke] [--csv FILE] [--svg FILE] [--png FILE] [--repeats N] [--ridge X]\n"); return 1; }
    }
    if (repeats < 1 || repeats > 16) repeats = 3;
    describe_machine(machine, sizeof(machine));
    printf("machine: %s\n", machine);
    if (smoke) repeats = 1;
    /* methods: the baselines, then the MAHTF presets */
    methods[nm].name = "tfi"; methods[nm].family = "baseline"; methods[nm].kind = KIND_TFI; methods[nm++].param = 1;
    methods[nm].name = "tfi-m4"; methods[nm].family = "baseline"; methods[nm].kind = KIND_TFI; methods[nm++].param = 4;
    methods[nm].name = "tfp-13"; methods[nm].family = "baseline"; methods[nm].kind = KIND_TFP; methods[nm++].param = 13;
    methods[nm].name = "tfp-21"; methods[nm].family = "baseline"; methods[nm].kind = KIND_TFP; methods[nm++].param = 21;
    methods[nm].name = "tfp-41"; methods[nm].family = "baseline"; methods[nm].kind = KIND_TFP; methods[nm++].param = 41;
    methods[nm].name = "tfp-81"; methods[nm].family = "baseline"; methods[nm].kind = KIND_TFP; methods[nm++].param = 81;
    nm = bench_add_mahtf_methods(methods, nm, MAX_METHODS);
    for (i = 0; i < nm; i++) methods[i].mahtf.ridge = ridge;
    /* scenes */
    for (i = 0; i < (int)(sizeof(suite) / sizeof(suite[0])) && ns < MAX_SCENES; i++) {
        if (smoke && i != 0 && i != 2) continue;
        fprintf(stderr, "\rbench: simulating scene %s...          ", suite[i].name);
        if (make_scene(&suite[i], 400, 250, 201, 98, smoke ? 2 : 5, &scenes[ns])) ns++;
    }
    if (data) {
        static const char *reds[] = {"200_part1", "200_part3", "203_part2"};
        for (i = 0; i < (smoke ? 1 : 3); i++) if (load_reds(data, reds[i], smoke ? 1 : 5, &scenes[ns])) ns++;
    }
    fputc('\n', stderr);
    throughput(&scenes[0].stream, smoke ? 3 : 9);
    for (i = 0; i < nm; i++) {
        for (j = 0; j < ns; j++) {
            fprintf(stderr, "\rbench: %3d / %d  %-14s on %-18s", ++done, nm * ns, methods[i].name, scenes[j].name);
            res[i][j] = run_one(&methods[i], &scenes[j], repeats);
        }
    }
    fputc('\n', stderr);
    /* table: per method, each scene's PSNR, then means */
    printf("\n%-14s %9s %9s %9s %8s %7s", "method", "ms/frame", "min", "max", "PSNR", "SSIM");
    for (j = 0; j < ns; j++) printf(" %10.10s", scenes[j].name);
    printf("\n");
    for (i = 0; i < nm; i++) { /* every method's means first: the front needs them all */
        double msv[MAX_SCENES];
        mean_psnr[i] = mean_ssim[i] = 0;
        for (j = 0; j < ns; j++) {
            msv[j] = res[i][j].ms_median;
            mean_psnr[i] += res[i][j].psnr / ns;
            mean_ssim[i] += res[i][j].ssim / ns;
        }
        mean_ms[i] = bench_summarise(msv, ns).median;
    }
    for (i = 0; i < nm; i++) {
        double mn = 1e30, mx = 0;
        for (j = 0; j < ns; j++) {
            if (res[i][j].ms_min < mn) mn = res[i][j].ms_min;
            if (res[i][j].ms_max > mx) mx = res[i][j].ms_max;
        }
        printf("%-14s %9.2f %9.2f %9.2f %8.2f %7.4f", methods[i].name, mean_ms[i], mn, mx, mean_psnr[i], mean_ssim[i]);
        for (j = 0; j < ns; j++) printf(" %10.2f", res[i][j].psnr);
        printf("%s\n", dominated(i, nm, mean_ms, mean_psnr) ? "" : "  *");
    }
    printf("(ms/frame: median over scenes of each scene's median; * = on the Pareto front of mean PSNR against ms)\n");
    printf("\nagainst the camera (40,000 polls/s): output frames per second on one core\n");
    for (i = 0; i < nm; i++)
        if (mean_ms[i] > 0.0)
            printf("  %-14s %9.1f frames/s = 1/%.0f of the poll rate\n", methods[i].name, 1000.0 / mean_ms[i],
                   40000.0 / (1000.0 / mean_ms[i]));
    csv = fopen(csv_path, "w");
    if (csv) {
        fprintf(csv, "method,family,scene,ms_median,ms_min,ms_max,psnr,ssim\n");
        for (i = 0; i < nm; i++)
            for (j = 0; j < ns; j++)
                fprintf(csv, "%s,%s,%s,%.3f,%.3f,%.3f,%.3f,%.5f\n", methods[i].name, methods[i].family, scenes[j].name,
                        res[i][j].ms_median, res[i][j].ms_min, res[i][j].ms_max, res[i][j].psnr, res[i][j].ssim);
        fclose(csv);
        printf("wrote %s\n", csv_path);
    }
    write_plots(svg_path, png_path, "spikerecon: quality against run time", machine, nm, methods, mean_ms, mean_psnr);
    for (j = 0; j < ns; j++) {
        int k;
        spkr_stream_free(&scenes[j].stream);
        for (k = 0; k < scenes[j].frames; k++) free(scenes[j].gt[k]);
    }
    return 0;
}
