/* cli_image_check.c - the tool's image files (examples/cli_image.c), case
   by case: every PNG colour type and bit depth, interlaced or not, binary
   PGM/PPM of 8 and 16 bits, decode to the expected gray levels; every
   truncation of each of them is refused; trailing bytes are ignored; the
   declared size is checked against the limits before anything is decoded;
   image data that inflates to more, or less, than the declared size, or too
   little of it, is refused; the formats not accepted are named. PNGs are
   built here with stored DEFLATE blocks (no compressor needed), and also by
   the tool's own writer (stb_image_write) for a round trip.
   Built and run by `make test` (build/cli_image_check). */
#include "../examples/cli_image.c" /* the code itself: its static helpers too */
#include <math.h>

static int checks, failures;
#define CHECK(cond) do { checks++; if (!(cond)) { failures++; fprintf(stderr, "FAIL %s:%d: %s\n", __FILE__, __LINE__, #cond); } } while (0)
#define CHECKF(cond, ...) do { checks++; if (!(cond)) { failures++; fprintf(stderr, "FAIL %s:%d: %s: ", __FILE__, __LINE__, #cond); \
    fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); } } while (0)

typedef struct buf { unsigned char *p; size_t n, cap; } buf;
static void put(buf *b, const void *data, size_t n) {
    if (b->n + n > b->cap) {
        b->cap = 2 * (b->n + n) + 64;
        b->p = (unsigned char *)realloc(b->p, b->cap);
        if (!b->p) { fprintf(stderr, "out of memory\n"); exit(2); }
    }
    if (n) memcpy(b->p + b->n, data, n);
    b->n += n;
}
static void put8(buf *b, unsigned v) { unsigned char c = (unsigned char)v; put(b, &c, 1); }
static void put32(buf *b, uint32_t v) { put8(b, v >> 24); put8(b, (v >> 16) & 255); put8(b, (v >> 8) & 255); put8(b, v & 255); }
static void chunk(buf *b, const char *type, const unsigned char *data, size_t n) {
    put32(b, (uint32_t)n);
    put(b, type, 4);
    put(b, data, n);
    put32(b, 0); /* CRC: not checked */
}
/* A zlib stream of stored blocks holding raw. */
static void zlib_stored(buf *z, const unsigned char *raw, size_t n) {
    uint32_t a = 1, b = 0;
    size_t k = 0, i;
    put8(z, 0x78);
    put8(z, 0x01);
    do {
        size_t len = n - k < 65535 ? n - k : 65535;
        put8(z, k + len == n ? 1 : 0);
        put8(z, len & 255); put8(z, len >> 8); put8(z, ~len & 255); put8(z, (~len >> 8) & 255);
        put(z, raw + k, len);
        k += len;
    } while (k < n);
    for (i = 0; i < n; i++) { a = (a + raw[i]) % 65521u; b = (b + a) % 65521u; }
    put32(z, b << 16 | a);
}
/* A PNG of the given header with raw (filtered) scanlines, and a PLTE. */
static buf png_file(uint32_t w, uint32_t h, int depth, int color, int interlace, const unsigned char *raw, size_t n,
                    const unsigned char *plte, size_t plte_n) {
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
    buf f = {NULL, 0, 0}, ihdr = {NULL, 0, 0}, z = {NULL, 0, 0};
    put(&f, sig, 8);
    put32(&ihdr, w); put32(&ihdr, h);
    put8(&ihdr, (unsigned)depth); put8(&ihdr, (unsigned)color); put8(&ihdr, 0); put8(&ihdr, 0); put8(&ihdr, (unsigned)interlace);
    chunk(&f, "IHDR", ihdr.p, ihdr.n);
    if (plte) chunk(&f, "PLTE", plte, plte_n);
    zlib_stored(&z, raw, n);
    chunk(&f, "IDAT", z.p, z.n / 2); /* the image data in two chunks */
    chunk(&f, "IDAT", z.p + z.n / 2, z.n - z.n / 2);
    chunk(&f, "IEND", NULL, 0);
    free(ihdr.p);
    free(z.p);
    return f;
}

/* The image of a case: w x h samples of `samples` channels, each in [0, 2^depth). */
static unsigned sample(int x, int y, int c, int depth) { return (unsigned)(x * 37 + y * 91 + c * 53 + x * y * 7) % (1u << depth); }
/* Its raw scanlines (filter 0), packed MSB first, for the whole image or the Adam7 passes. */
static buf raw_lines(int w, int h, int samples, int depth, int interlace) {
    static const int pass[7][4] = {{0, 0, 8, 8}, {4, 0, 8, 8}, {0, 4, 4, 8}, {2, 0, 4, 4}, {0, 2, 2, 4}, {1, 0, 2, 2}, {0, 1, 1, 2}};
    buf r = {NULL, 0, 0};
    int p, x, y, c;
    for (p = 0; p < (interlace ? 7 : 1); p++) {
        int x0 = interlace ? pass[p][0] : 0, y0 = interlace ? pass[p][1] : 0, dx = interlace ? pass[p][2] : 1,
            dy = interlace ? pass[p][3] : 1;
        if (x0 >= w || y0 >= h) continue;
        for (y = y0; y < h; y += dy) {
            unsigned acc = 0;
            int bits = 0;
            put8(&r, 0);
            for (x = x0; x < w; x += dx)
                for (c = 0; c < samples; c++) {
                    unsigned v = sample(x, y, c, depth);
                    if (depth == 16) { put8(&r, v >> 8); put8(&r, v & 255); continue; }
                    acc = acc << depth | v;
                    bits += depth;
                    if (bits == 8) { put8(&r, acc); acc = 0; bits = 0; }
                }
            if (bits) put8(&r, acc << (8 - bits));
        }
    }
    return r;
}

/* What the decoder must give for a pixel (stb's 8-bit output, then gray). */
static float expected(int x, int y, int color, int depth, const unsigned char *plte) {
    unsigned s[4];
    int c, n = color == 0 || color == 3 ? 1 : color == 4 ? 2 : color == 2 ? 3 : 4;
    for (c = 0; c < n; c++) {
        unsigned v = sample(x, y, c, depth);
        s[c] = depth == 16 ? v >> 8 : depth == 8 ? v : color == 3 ? v : v * (255u / ((1u << depth) - 1u));
    }
    if (color == 3) return 0.299f * plte[3 * s[0]] + 0.587f * plte[3 * s[0] + 1] + 0.114f * plte[3 * s[0] + 2];
    if (n >= 3) return 0.299f * s[0] + 0.587f * s[1] + 0.114f * s[2];
    return (float)s[0];
}

/* A valid file: decodes as expected; every shorter prefix is refused; bytes
   after it are ignored. */
static void whole_and_cut(const char *what, const buf *f, int w, int h, int color, int depth, const unsigned char *plte) {
    char err[256];
    int dw = 0, dh = 0, x, y, bad = 0;
    size_t used = 0, n, cut_ok = 0;
    float *g = cli_image_decode(f->p, f->n, &dw, &dh, &used, err, sizeof(err));
    buf longer = {NULL, 0, 0};
    CHECKF(g != NULL, "%s: %s", what, err);
    if (!g) return;
    CHECKF(dw == w && dh == h && used == f->n, "%s: %dx%d, %zu of %zu bytes", what, dw, dh, used, f->n);
    for (y = 0; y < h && dw == w; y++)
        for (x = 0; x < w; x++)
            if (fabsf(g[y * w + x] - expected(x, y, color, depth, plte)) > 1e-3f) bad++;
    CHECKF(bad == 0, "%s: %d pixels differ", what, bad);
    free(g);
    for (n = 0; n < f->n; n++) { /* every truncation */
        float *t = cli_image_decode(f->p, n, &dw, &dh, &used, err, sizeof(err));
        if (t) { cut_ok++; free(t); }
    }
    CHECKF(cut_ok == 0, "%s: %zu truncated copies were accepted", what, cut_ok);
    put(&longer, f->p, f->n);
    put(&longer, "trailing bytes", 14);
    g = cli_image_decode(longer.p, longer.n, &dw, &dh, &used, err, sizeof(err));
    CHECKF(g && used == f->n, "%s with trailing bytes: %s", what, g ? "" : err);
    free(g);
    free(longer.p);
}

static void png_every_type(void) {
    static const struct { int color, samples, depth; } types[] = {
        {0, 1, 1}, {0, 1, 2}, {0, 1, 4}, {0, 1, 8}, {0, 1, 16}, {2, 3, 8}, {2, 3, 16}, {3, 1, 1}, {3, 1, 2},
        {3, 1, 4}, {3, 1, 8}, {4, 2, 8}, {4, 2, 16}, {6, 4, 8}, {6, 4, 16},
    };
    unsigned char plte[768];
    size_t t, k;
    int interlace;
    for (k = 0; k < sizeof(plte); k++) plte[k] = (unsigned char)(k * 29 % 256);
    for (t = 0; t < sizeof(types) / sizeof(types[0]); t++)
        for (interlace = 0; interlace <= 1; interlace++) {
            const int w = 13, h = 11; /* odd sizes: partial bytes, every Adam7 pass */
            char what[64];
            buf raw = raw_lines(w, h, types[t].samples, types[t].depth, interlace);
            int plte_n = types[t].color == 3 ? 3 << types[t].depth : 0;
            buf f = png_file(w, h, types[t].depth, types[t].color, interlace, raw.p, raw.n, plte_n ? plte : NULL, (size_t)plte_n);
            snprintf(what, sizeof(what), "PNG colour %d depth %d%s", types[t].color, types[t].depth, interlace ? " interlaced" : "");
            whole_and_cut(what, &f, w, h, types[t].color, types[t].depth, plte);
            free(raw.p);
            free(f.p);
        }
}

/* PNGs of the tool's own writer (stb_image_write) read back. */
static void png_round_trip(void) {
    unsigned char px[3 * 40 * 30];
    size_t k, size = 0;
    int c;
    for (k = 0; k < sizeof(px); k++) px[k] = (unsigned char)(k * 7 % 251);
    for (c = 1; c <= 3; c += 2) {
        unsigned char *png = cli_image_png(px, 40, 30, c, &size);
        char err[256];
        int w = 0, h = 0, bad = 0;
        size_t used = 0, i;
        float *g;
        CHECK(png != NULL);
        if (!png) continue;
        g = cli_image_decode(png, size, &w, &h, &used, err, sizeof(err));
        CHECKF(g && w == 40 && h == 30 && used == size, "%d channels: %s", c, g ? "" : err);
        for (i = 0; g && i < 40 * 30; i++) {
            const unsigned char *q = px + i * (size_t)c;
            float want = c == 1 ? q[0] : 0.299f * q[0] + 0.587f * q[1] + 0.114f * q[2];
            if (fabsf(g[i] - (want > 255.0f ? 255.0f : want)) > 1e-3f) bad++;
        }
        CHECKF(bad == 0, "%d channels: %d pixels differ", c, bad);
        free(g);
        free(png);
    }
}

static buf pnm_file(const char *magic, int w, int h, int maxval, int channels, const char *comment) {
    buf f = {NULL, 0, 0};
    char head[128];
    int x, y, c, n = snprintf(head, sizeof(head), "%s\n%s%d %d\n%d\n", magic, comment, w, h, maxval);
    put(&f, head, (size_t)n);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++)
            for (c = 0; c < channels; c++) {
                unsigned v = sample(x, y, c, 16) % (unsigned)(maxval + 1);
                if (maxval > 255) put8(&f, v >> 8);
                put8(&f, v & 255);
            }
    return f;
}

static void pnm_every_kind(void) {
    static const struct { const char *magic; int channels, maxval; const char *comment; } kinds[] = {
        {"P5", 1, 255, ""}, {"P5", 1, 65535, "# sixteen bits\n"}, {"P5", 1, 15, "#\n#\n"}, {"P6", 3, 255, ""}, {"P6", 3, 1000, ""},
    };
    size_t k;
    for (k = 0; k < sizeof(kinds) / sizeof(kinds[0]); k++) {
        const int w = 7, h = 5;
        buf f = pnm_file(kinds[k].magic, w, h, kinds[k].maxval, kinds[k].channels, kinds[k].comment);
        char err[256], what[64];
        int dw = 0, dh = 0, x, y, bad = 0;
        size_t used = 0, n, cut_ok = 0;
        float *g = cli_image_decode(f.p, f.n, &dw, &dh, &used, err, sizeof(err));
        snprintf(what, sizeof(what), "%s maxval %d", kinds[k].magic, kinds[k].maxval);
        CHECKF(g && dw == w && dh == h && used == f.n, "%s: %s", what, g ? "" : err);
        for (y = 0; g && y < h; y++)
            for (x = 0; x < w; x++) {
                double s[3], want;
                int c;
                for (c = 0; c < kinds[k].channels; c++) s[c] = (sample(x, y, c, 16) % (unsigned)(kinds[k].maxval + 1)) * 255.0 / kinds[k].maxval;
                want = kinds[k].channels == 1 ? s[0] : 0.299 * s[0] + 0.587 * s[1] + 0.114 * s[2];
                if (fabs(g[y * w + x] - (want > 255.0 ? 255.0 : want)) > 1e-3) bad++;
            }
        CHECKF(bad == 0, "%s: %d pixels differ", what, bad);
        free(g);
        for (n = 0; n < f.n; n++) {
            float *t = cli_image_decode(f.p, n, &dw, &dh, &used, err, sizeof(err));
            if (t) { cut_ok++; free(t); }
        }
        CHECKF(cut_ok == 0, "%s: %zu truncated copies were accepted", what, cut_ok);
        free(f.p);
    }
}

/* The reason given for a file, or "" when it is accepted. */
static const char *refused(const unsigned char *data, size_t n) {
    static char err[256];
    int w, h;
    size_t used;
    float *g = cli_image_decode(data, n, &w, &h, &used, err, sizeof(err));
    if (g) { free(g); return ""; }
    return err;
}
#define REFUSED(data, n, text) CHECKF(strstr(refused(data, n), text) != NULL, "'%s' is not '%s'", refused(data, n), text)

static void refusals(void) {
    unsigned char raw[64 * 1024], *big;
    buf f;
    size_t k;
    static const struct { const char *magic; size_t n; const char *name; } others[] = {
        {"\xFF\xD8\xFF\xE0", 4, "JPEG"}, {"GIF89a", 6, "GIF"}, {"BM", 2, "BMP"}, {"#?RADIANCE\n", 11, "Radiance HDR"},
        {"#?RGBE\n", 7, "Radiance HDR"}, {"8BPS", 4, "PSD"}, {"II*\0", 4, "TIFF"}, {"P3\n", 3, "ASCII PPM"},
        {"P7\n", 3, "PAM"}, {"RIFF\0\0\0\0WEBPVP8 ", 16, "WebP"},
    };
    memset(raw, 0, sizeof(raw));
    for (k = 0; k < sizeof(others) / sizeof(others[0]); k++) REFUSED((const unsigned char *)others[k].magic, others[k].n, others[k].name);
    REFUSED((const unsigned char *)"", 0, "an empty file");
    REFUSED((const unsigned char *)"\0\0\2\0\0\0\0\0\0\0\0\0\4\0\4\0\x08\0", 18, "not a PNG, binary PGM (P5) or binary PPM (P6)");
    /* sizes beyond the limits, refused from the header alone (no image data at all) */
    f = png_file(16385, 1, 8, 0, 0, raw, 2, NULL, 0); REFUSED(f.p, f.n, "16385x1 is too big"); free(f.p);
    f = png_file(16384, 4097, 8, 0, 0, raw, 2, NULL, 0); REFUSED(f.p, f.n, "16384x4097 is too big"); free(f.p);
    f = png_file(0x80000000u, 1, 8, 0, 0, raw, 2, NULL, 0); REFUSED(f.p, f.n, "a size beyond 2^31 - 1"); free(f.p);
    f = png_file(0, 5, 8, 0, 0, raw, 2, NULL, 0); REFUSED(f.p, f.n, "a width or height of 0"); free(f.p);
    f = png_file(4, 4, 8, 1, 0, raw, 20, NULL, 0); REFUSED(f.p, f.n, "a colour type, bit depth or method"); free(f.p);
    f = png_file(4, 4, 3, 0, 0, raw, 20, NULL, 0); REFUSED(f.p, f.n, "a colour type, bit depth or method"); free(f.p);
    f = png_file(4, 4, 8, 0, 2, raw, 20, NULL, 0); REFUSED(f.p, f.n, "a colour type, bit depth or method"); free(f.p);
    f = pnm_file("P5", 30000, 2, 255, 1, ""); REFUSED(f.p, 40, "30000x2 is too big"); free(f.p);
    /* image data of the wrong size: more (a "bomb" of any ratio is refused the same way), less, far too little */
    f = png_file(4, 4, 8, 0, 0, raw, 21, NULL, 0); REFUSED(f.p, f.n, "more than its size"); free(f.p);
    f = png_file(1, 1, 8, 0, 0, raw, sizeof(raw), NULL, 0); REFUSED(f.p, f.n, "more than its size"); free(f.p);
    f = png_file(4, 4, 8, 0, 0, raw, 19, NULL, 0); REFUSED(f.p, f.n, "its image data ends early"); free(f.p);
    f = png_file(16384, 4096, 8, 0, 0, raw, 100, NULL, 0); REFUSED(f.p, f.n, "too little image data for its size"); free(f.p);
    /* an empty IDAT chunk before the image data (stb_image would compute NULL + 0) */
    f = png_file(4, 4, 8, 0, 0, raw, 20, NULL, 0);
    {
        buf g = {NULL, 0, 0};
        put(&g, f.p, 33);               /* signature and IHDR */
        chunk(&g, "IDAT", NULL, 0);
        put(&g, f.p + 33, f.n - 33);
        REFUSED(g.p, g.n, "corrupt PNG: an empty IDAT chunk");
        free(g.p);
    }
    free(f.p);
    /* a PNG that does not start with IHDR, or whose filter bytes are bad (stb says why) */
    f = png_file(4, 4, 8, 0, 0, raw, 20, NULL, 0);
    memcpy(f.p + 12, "CgBI", 4); REFUSED(f.p, f.n, "does not start with an IHDR chunk"); free(f.p);
    memset(raw, 9, 20);
    f = png_file(4, 4, 8, 0, 0, raw, 20, NULL, 0); REFUSED(f.p, f.n, "corrupt PNG ("); free(f.p);
    /* PGM/PPM headers */
    REFUSED((const unsigned char *)"P5\n4 4\n0\n", 9, "maxval must be 1..65535");
    REFUSED((const unsigned char *)"P5\n4 4\n65536\n", 13, "maxval must be 1..65535");
    REFUSED((const unsigned char *)"P5 4 4 255x", 11, "corrupt PGM header");
    REFUSED((const unsigned char *)"P54 4 255 ", 10, "corrupt PGM header");
    REFUSED((const unsigned char *)"P5\n4 4\n1234567890\n", 18, "more than 9 digits");
    REFUSED((const unsigned char *)"P6\n1 1\n255\n\1\2", 13, "truncated PPM: 2 of its 3 bytes");
    REFUSED((const unsigned char *)"P5\n1 2\n100\n\1\145", 13, "a sample above its maxval 100");
    big = (unsigned char *)malloc(CLI_IMAGE_HEAD + 64);
    if (big) {
        memcpy(big, "P5\n#", 4);
        memset(big + 4, 'x', CLI_IMAGE_HEAD + 60);
        REFUSED(big, CLI_IMAGE_HEAD + 64, "a header longer than 4096 bytes");
        free(big);
    }
}

/* The probe: what the file reader bounds its reading by. */
static void probe_bounds(void) {
    unsigned char raw[20] = {0};
    cli_image_info info;
    char err[256];
    buf f = png_file(4, 4, 8, 0, 0, raw, 20, NULL, 0), p = pnm_file("P6", 3, 2, 65535, 3, "");
    CHECK(cli_image_probe(f.p, 33, &info, err, sizeof(err)) == 0 && info.need == 0 && info.max_bytes == 2 * 20 + 16 * CLI_MIB);
    CHECK(cli_image_probe(p.p, p.n, &info, err, sizeof(err)) == 0 && info.need == p.n && info.max_bytes == p.n);
    CHECK(cli_image_probe(f.p, 20, &info, err, sizeof(err)) != 0 && strstr(err, "ends inside its header"));
    CHECK(cli_image_probe((const unsigned char *)"P5\n3", 4, &info, err, sizeof(err)) != 0 && strstr(err, "ends inside its header"));
    free(f.p);
    free(p.p);
}

int main(void) {
    png_every_type();
    png_round_trip();
    pnm_every_kind();
    refusals();
    probe_bounds();
    printf("cli-image: %d passed, %d failed\n", checks - failures, failures);
    return failures ? 1 : 0;
}
