/* cli_image.c - the image files of the tool (see cli.h): what is accepted,
   checked before any decoding, and the codecs. PNG is decoded by stb_image
   once its structure has been walked here (every chunk inside the file, an
   IHDR within the limits, an IEND) and its image data has inflated to
   exactly the size its header declares, in a buffer of that size; binary PGM
   (P5) and PPM (P6) are read by our own code, which checks that every pixel
   is in the file. PNG files are written by stb_image_write, into memory.

   Nothing here depends on the rest of the tool, so the fuzz harness
   fuzz/fuzz_image.c runs exactly this code. */
#include "cli.h"
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stb_image.h>
#include <stb_image_write.h>

#define CLI_MIB ((size_t)1 << 20)
/* DEFLATE gives at most 1032 bytes out for one byte in (258-byte matches
   coded in 2 bits): image data that small cannot hold the declared image. */
#define CLI_DEFLATE_MAX_RATIO 1032u

static const unsigned char cli_png_signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

static uint32_t cli_be32(const unsigned char *p) {
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
}

static int cli_fail(char *err, size_t err_size, const char *fmt, const char *what) {
    snprintf(err, err_size, fmt, what);
    return -1;
}

static int cli_check_size(int w, int h, const char *format, char *err, size_t err_size) {
    if (w < 1 || h < 1) return cli_fail(err, err_size, "corrupt %s: a width or height of 0", format);
    if (w > SPKR_MAX_DIMENSION || h > SPKR_MAX_DIMENSION || (int64_t)w * h > (int64_t)SPKR_MAX_PIXELS) {
        snprintf(err, err_size, "%dx%d is too big (at most %d per side and %d pixels)", w, h, SPKR_MAX_DIMENSION,
                 SPKR_MAX_PIXELS);
        return -1;
    }
    return 0;
}

/* Formats that are recognised only to be refused by name. */
static const char *cli_other_format(const unsigned char *p, size_t n) {
    static const struct { const char *magic; size_t len; const char *name; } known[] = {
        {"\xFF\xD8\xFF", 3, "JPEG"},  {"GIF87a", 6, "GIF"},       {"GIF89a", 6, "GIF"},
        {"BM", 2, "BMP"},             {"#?RADIANCE", 10, "Radiance HDR"}, {"#?RGBE", 6, "Radiance HDR"},
        {"8BPS", 4, "PSD"},           {"\x53\x80\xF6\x34", 4, "Softimage PIC"}, {"II*\0", 4, "TIFF"},
        {"MM\0*", 4, "TIFF"},         {"P1", 2, "ASCII PBM"},     {"P2", 2, "ASCII PGM"},
        {"P3", 2, "ASCII PPM"},       {"P4", 2, "PBM"},           {"P7", 2, "PAM"},
    };
    size_t k;
    for (k = 0; k < sizeof(known) / sizeof(known[0]); k++)
        if (n >= known[k].len && !memcmp(p, known[k].magic, known[k].len)) return known[k].name;
    if (n >= 12 && !memcmp(p, "RIFF", 4) && !memcmp(p + 8, "WEBP", 4)) return "WebP";
    return NULL;
}

/* --- PGM / PPM ---------------------------------------------------------------- */

typedef struct cli_pnm { int width, height, channels, maxval; size_t header, need; } cli_pnm;

/* The header of a binary PGM or PPM: P5|P6, whitespace and comments, width,
   height, maxval, one whitespace byte. 0; 1 when the data ends inside the
   header; -1 when it is not such a header (reason in err). */
static int cli_pnm_header(const unsigned char *p, size_t n, cli_pnm *h, char *err, size_t err_size) {
    const char *format = p[1] == '5' ? "PGM" : "PPM";
    long v[3];
    size_t i = 2;
    int k;
    for (k = 0; k < 3; k++) {
        int gap = 0, digits = 0;
        for (;;) { /* whitespace and # comments before each number */
            if (i >= n) return 1;
            if (p[i] == '#') {
                while (i < n && p[i] != '\n' && p[i] != '\r') i++;
                gap = 1;
            } else if (p[i] == ' ' || p[i] == '\t' || p[i] == '\n' || p[i] == '\r' || p[i] == '\v' || p[i] == '\f') {
                i++;
                gap = 1;
            } else break;
        }
        if (!gap || p[i] < '0' || p[i] > '9') return cli_fail(err, err_size, "corrupt %s header", format);
        v[k] = 0;
        while (i < n && p[i] >= '0' && p[i] <= '9') {
            if (++digits > 9) return cli_fail(err, err_size, "corrupt %s header: a number of more than 9 digits", format);
            v[k] = v[k] * 10 + (p[i++] - '0');
        }
        if (i >= n) return 1;
    }
    if (p[i] != ' ' && p[i] != '\t' && p[i] != '\n' && p[i] != '\r' && p[i] != '\v' && p[i] != '\f')
        return cli_fail(err, err_size, "corrupt %s header", format);
    if (v[2] < 1 || v[2] > 65535) return cli_fail(err, err_size, "corrupt %s header: maxval must be 1..65535", format);
    if (cli_check_size((int)v[0], (int)v[1], format, err, err_size) != 0) return -1;
    h->width = (int)v[0];
    h->height = (int)v[1];
    h->channels = p[1] == '5' ? 1 : 3;
    h->maxval = (int)v[2];
    h->header = i + 1;
    h->need = h->header + (size_t)h->width * (size_t)h->height * (size_t)h->channels * (h->maxval > 255 ? 2u : 1u);
    return 0;
}

/* --- PNG ---------------------------------------------------------------------- */

typedef struct cli_png {
    int width, height;
    size_t raw;                 /* bytes of filtered scanlines the header declares */
    size_t idat;                /* bytes of image data in the IDAT chunks */
    size_t end;                 /* bytes up to the end of IEND */
} cli_png;

/* The IHDR at the start of a PNG (the first 33 bytes): size and raw length. */
static int cli_png_header(const unsigned char *p, size_t n, cli_png *png, char *err, size_t err_size) {
    static const struct { int color, samples, depths; } types[] = { /* depths: bit set of 1, 2, 4, 8, 16 */
        {0, 1, 1 | 2 | 4 | 8 | 16}, {2, 3, 8 | 16}, {3, 1, 1 | 2 | 4 | 8}, {4, 2, 8 | 16}, {6, 4, 8 | 16},
    };
    static const int pass[7][4] = {{0, 0, 8, 8}, {4, 0, 8, 8}, {0, 4, 4, 8}, {2, 0, 4, 4}, {0, 2, 2, 4}, {1, 0, 2, 2}, {0, 1, 1, 2}};
    uint32_t w, h;
    int depth, color, interlace, samples = 0, k;
    size_t bits;
    if (n < 33) return cli_fail(err, err_size, "truncated %s: it ends inside its header", "PNG");
    if (cli_be32(p + 8) != 13 || memcmp(p + 12, "IHDR", 4))
        return cli_fail(err, err_size, "corrupt %s: it does not start with an IHDR chunk", "PNG");
    w = cli_be32(p + 16);
    h = cli_be32(p + 20);
    depth = p[24];
    color = p[25];
    interlace = p[28];
    for (k = 0; k < 5; k++)
        if (types[k].color == color && depth >= 1 && depth <= 16 && (depth & (depth - 1)) == 0 && (types[k].depths & depth))
            samples = types[k].samples;
    if (!samples || p[26] != 0 || p[27] != 0 || interlace > 1)
        return cli_fail(err, err_size, "corrupt %s: a colour type, bit depth or method it does not define", "PNG");
    if (w > 0x7FFFFFFFu || h > 0x7FFFFFFFu) return cli_fail(err, err_size, "corrupt %s: a size beyond 2^31 - 1", "PNG");
    if (cli_check_size((int)w, (int)h, "PNG", err, err_size) != 0) return -1;
    png->width = (int)w;
    png->height = (int)h;
    bits = (size_t)samples * (size_t)depth;
    png->raw = 0;
    for (k = 0; k < (interlace ? 7 : 1); k++) { /* each Adam7 pass is an image of its own */
        size_t pw = interlace ? ((size_t)w + (size_t)(pass[k][2] - pass[k][0] - 1)) / (size_t)pass[k][2] : w;
        size_t ph = interlace ? ((size_t)h + (size_t)(pass[k][3] - pass[k][1] - 1)) / (size_t)pass[k][3] : h;
        if (pw && ph) png->raw += ph * (1u + (pw * bits + 7u) / 8u);
    }
    return 0;
}

/* Walks the chunks of a whole PNG: each must lie inside the data, up to IEND. */
static int cli_png_walk(const unsigned char *p, size_t n, cli_png *png, char *err, size_t err_size) {
    size_t at = 8;
    png->idat = 0;
    for (;;) { /* a chunk: length, type, data, CRC (not checked, as by most decoders) */
        const unsigned char *chunk = p + at;
        uint32_t len;
        if (n - at < 12) return cli_fail(err, err_size, "truncated %s: it ends before its IEND chunk", "PNG");
        len = cli_be32(chunk);
        if (len > 0x7FFFFFFFu) return cli_fail(err, err_size, "corrupt %s: a chunk longer than 2^31 - 1 bytes", "PNG");
        if (n - at - 12 < len) return cli_fail(err, err_size, "truncated %s: it ends inside a chunk", "PNG");
        /* an empty IDAT is legal but never written by encoders, and stb_image
           (2.27) reads a first empty one to NULL + 0, undefined behaviour that
           fuzz_image found: refused */
        if (!memcmp(chunk + 4, "IDAT", 4) && len == 0) return cli_fail(err, err_size, "corrupt %s: an empty IDAT chunk", "PNG");
        if (!memcmp(chunk + 4, "IDAT", 4)) png->idat += len;
        at += 12u + len;
        if (!memcmp(chunk + 4, "IEND", 4)) break;
    }
    png->end = at;
    return 0;
}

/* The image data must inflate to exactly png->raw bytes: checked in a buffer
   of that size, so that no stream, however compressed, makes more. */
static int cli_png_inflate_check(const unsigned char *p, const cli_png *png, char *err, size_t err_size) {
    unsigned char *idat, *raw;
    size_t at = 8, got = 0;
    int out;
    if (png->raw > (size_t)INT_MAX || png->idat > (size_t)INT_MAX)
        return cli_fail(err, err_size, "%s image data beyond 2 GB", "PNG");
    if (png->raw / CLI_DEFLATE_MAX_RATIO > png->idat + 64u)
        return cli_fail(err, err_size, "corrupt %s: too little image data for its size", "PNG");
    idat = (unsigned char *)malloc(png->idat + 1u);
    raw = (unsigned char *)malloc(png->raw);
    if (!idat || !raw) {
        free(idat);
        free(raw);
        return cli_fail(err, err_size, "out of memory for the %s image data", "PNG");
    }
    while (at < png->end) { /* the IDAT chunks in order make one zlib stream */
        uint32_t len = cli_be32(p + at);
        if (!memcmp(p + at + 4, "IDAT", 4)) {
            memcpy(idat + got, p + at + 8, len);
            got += len;
        }
        at += 12u + len;
    }
    out = stbi_zlib_decode_buffer((char *)raw, (int)png->raw, (const char *)idat, (int)png->idat);
    free(idat);
    free(raw);
    if (out < 0) return cli_fail(err, err_size, "corrupt %s image data (more than its size, or not zlib)", "PNG");
    if ((size_t)out != png->raw) return cli_fail(err, err_size, "truncated %s: its image data ends early", "PNG");
    return 0;
}

/* --- both ------------------------------------------------------------------------ */

int cli_image_probe(const unsigned char *head, size_t n, cli_image_info *info, char *err, size_t err_size) {
    const char *other;
    memset(info, 0, sizeof(*info));
    if (n == 0) return cli_fail(err, err_size, "an empty %s", "file");
    if (n >= 8 && !memcmp(head, cli_png_signature, 8)) {
        cli_png png;
        if (cli_png_header(head, n, &png, err, err_size) != 0) return -1;
        info->format = "PNG";
        info->width = png.width;
        info->height = png.height;
        info->max_bytes = 2u * png.raw + 16u * CLI_MIB;
        return 0;
    }
    if (n >= 2 && head[0] == 'P' && (head[1] == '5' || head[1] == '6')) {
        cli_pnm h;
        int r = cli_pnm_header(head, n, &h, err, err_size);
        if (r < 0) return -1;
        if (r > 0 && n >= CLI_IMAGE_HEAD)
            return cli_fail(err, err_size, "corrupt %s: a header longer than 4096 bytes", head[1] == '5' ? "PGM" : "PPM");
        if (r > 0) return cli_fail(err, err_size, "truncated %s: it ends inside its header", head[1] == '5' ? "PGM" : "PPM");
        info->format = h.channels == 1 ? "PGM" : "PPM";
        info->width = h.width;
        info->height = h.height;
        info->need = info->max_bytes = h.need;
        return 0;
    }
    if ((other = cli_other_format(head, n)) != NULL)
        return cli_fail(err, err_size, "%s is not accepted (only PNG, binary PGM P5 and binary PPM P6 are; convert it)", other);
    return cli_fail(err, err_size, "not a PNG, binary PGM (P5) or binary PPM (P6) %s", "file");
}

/* Gray levels from 8-bit samples of 1-4 channels (stb's output). */
static void cli_gray8(const unsigned char *px, int channels, size_t n, float *out) {
    size_t i;
    for (i = 0; i < n; i++) {
        const unsigned char *q = px + i * (size_t)channels;
        float g = channels >= 3 ? 0.299f * q[0] + 0.587f * q[1] + 0.114f * q[2] : (float)q[0]; /* Rec. 601 luma */
        out[i] = g > 255.0f ? 255.0f : g;
    }
}

static float *cli_pnm_decode(const unsigned char *data, size_t size, const cli_pnm *h, char *err, size_t err_size) {
    size_t n = (size_t)h->width * (size_t)h->height, i, bytes = h->maxval > 255 ? 2u : 1u;
    const unsigned char *q = data + h->header;
    const char *format = h->channels == 1 ? "PGM" : "PPM";
    float *out;
    double scale = 255.0 / h->maxval;
    if (size < h->need) {
        snprintf(err, err_size, "truncated %s: %zu of its %zu bytes of pixels", format, size - h->header, h->need - h->header);
        return NULL;
    }
    if (!(out = (float *)malloc(n * sizeof(float)))) {
        cli_fail(err, err_size, "out of memory for the %s", format);
        return NULL;
    }
    for (i = 0; i < n; i++) {
        double s[3];
        int c;
        for (c = 0; c < h->channels; c++, q += bytes) {
            unsigned v = bytes == 2 ? (unsigned)q[0] << 8 | q[1] : q[0];
            if (v > (unsigned)h->maxval) {
                free(out);
                snprintf(err, err_size, "corrupt %s: a sample above its maxval %d", format, h->maxval);
                return NULL;
            }
            s[c] = v * scale;
        }
        if (h->channels == 3) {
            float g = (float)(0.299 * s[0] + 0.587 * s[1] + 0.114 * s[2]);
            out[i] = g > 255.0f ? 255.0f : g;
        } else out[i] = (float)s[0];
    }
    return out;
}

static float *cli_png_decode(const unsigned char *data, size_t size, cli_png *png, char *err, size_t err_size) {
    int w = 0, h = 0, c = 0;
    unsigned char *px;
    float *out;
    if (cli_png_walk(data, size, png, err, err_size) != 0 || cli_png_inflate_check(data, png, err, err_size) != 0) return NULL;
    px = stbi_load_from_memory(data, (int)png->end, &w, &h, &c, 0);
    if (!px) {
        snprintf(err, err_size, "corrupt PNG (%s)", stbi_failure_reason());
        return NULL;
    }
    if (w != png->width || h != png->height || c < 1 || c > 4) { /* cannot happen: stb read the same IHDR */
        stbi_image_free(px);
        cli_fail(err, err_size, "corrupt %s: its size changed while decoded", "PNG");
        return NULL;
    }
    out = (float *)malloc((size_t)w * (size_t)h * sizeof(float));
    if (out) cli_gray8(px, c, (size_t)w * (size_t)h, out);
    else cli_fail(err, err_size, "out of memory for the %s", "PNG");
    stbi_image_free(px);
    return out;
}

float *cli_image_decode(const unsigned char *data, size_t size, int *width, int *height, size_t *used, char *err,
                        size_t err_size) {
    cli_image_info info;
    float *out = NULL;
    if (cli_image_probe(data, size < CLI_IMAGE_HEAD ? size : CLI_IMAGE_HEAD, &info, err, err_size) != 0) return NULL;
    if (size > (size_t)INT_MAX) {
        cli_fail(err, err_size, "%s beyond 2 GB", "a file");
        return NULL;
    }
    if (info.need) { /* PGM, PPM */
        cli_pnm h;
        cli_pnm_header(data, size, &h, err, err_size);
        if ((out = cli_pnm_decode(data, size, &h, err, err_size)) != NULL) *used = h.need;
    } else {
        cli_png png;
        cli_png_header(data, size, &png, err, err_size);
        if ((out = cli_png_decode(data, size, &png, err, err_size)) != NULL) *used = png.end;
    }
    if (out) {
        *width = info.width;
        *height = info.height;
    }
    return out;
}

/* --- writing PNG ------------------------------------------------------------------------ */

typedef struct cli_png_buf { unsigned char *data; size_t size; } cli_png_buf;

static void cli_png_sink(void *context, void *data, int size) { /* stb gives the whole file at once */
    cli_png_buf *b = (cli_png_buf *)context;
    if (b->data || size <= 0 || !(b->data = (unsigned char *)malloc((size_t)size))) return;
    memcpy(b->data, data, (size_t)size);
    b->size = (size_t)size;
}

unsigned char *cli_image_png(const unsigned char *pixels, int width, int height, int channels, size_t *size) {
    cli_png_buf b = {NULL, 0};
    if (!stbi_write_png_to_func(cli_png_sink, &b, width, height, channels, pixels, width * channels) || !b.data) {
        free(b.data);
        return NULL;
    }
    *size = b.size;
    return b.data;
}

/* --- writing 16-bit PNG ------------------------------------------------------------------
   stb_image_write writes 8 bits only: the chunks are made here, the image
   data compressed by stb's zlib compressor (public in stb_image_write.c,
   though its header does not declare it). */
unsigned char *stbi_zlib_compress(unsigned char *data, int data_len, int *out_len, int quality);

static uint32_t cli_crc32(const unsigned char *p, size_t n) { /* PNG's CRC (ISO 3309), bit by bit */
    uint32_t c = 0xFFFFFFFFu;
    size_t k;
    int b;
    for (k = 0; k < n; k++) {
        c ^= p[k];
        for (b = 0; b < 8; b++) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return c ^ 0xFFFFFFFFu;
}

static unsigned char *cli_put_be32(unsigned char *p, uint32_t v) {
    p[0] = (unsigned char)(v >> 24); p[1] = (unsigned char)(v >> 16); p[2] = (unsigned char)(v >> 8); p[3] = (unsigned char)v;
    return p + 4;
}

/* One chunk at p: length, type, data, CRC of type and data; returns its end. */
static unsigned char *cli_png_chunk(unsigned char *p, const char *type, const unsigned char *data, size_t n) {
    unsigned char *start = p + 4;
    p = cli_put_be32(p, (uint32_t)n);
    memcpy(p, type, 4);
    if (n) memcpy(p + 4, data, n);
    p += 4 + n;
    return cli_put_be32(p, cli_crc32(start, n + 4));
}

unsigned char *cli_image_png16(const uint16_t *samples, int width, int height, size_t *size) {
    size_t row = 1 + 2 * (size_t)width, raw_size = row * (size_t)height, k;
    unsigned char *raw, *z, *png = NULL, *p, ihdr[13];
    int x, y, zlen = 0;
    if (raw_size > INT_MAX || !(raw = (unsigned char *)malloc(raw_size))) return NULL; /* stb takes an int size */
    for (y = 0; y < height; y++) { /* filter 0 (none), then big-endian samples */
        unsigned char *r = raw + (size_t)y * row;
        r[0] = 0;
        for (x = 0; x < width; x++) {
            uint16_t v = samples[(size_t)y * width + x];
            r[1 + 2 * x] = (unsigned char)(v >> 8);
            r[2 + 2 * x] = (unsigned char)v;
        }
    }
    z = stbi_zlib_compress(raw, (int)raw_size, &zlen, 8);
    free(raw);
    if (!z) return NULL;
    cli_put_be32(ihdr, (uint32_t)width);
    cli_put_be32(ihdr + 4, (uint32_t)height);
    ihdr[8] = 16; /* bits per sample */
    ihdr[9] = 0;  /* gray */
    ihdr[10] = ihdr[11] = ihdr[12] = 0; /* deflate, filtering method 0, not interlaced */
    k = sizeof(cli_png_signature) + (12 + 13) + (12 + (size_t)zlen) + 12;
    if ((png = (unsigned char *)malloc(k)) != NULL) {
        memcpy(png, cli_png_signature, sizeof(cli_png_signature));
        p = cli_png_chunk(png + sizeof(cli_png_signature), "IHDR", ihdr, 13);
        p = cli_png_chunk(p, "IDAT", z, (size_t)zlen);
        cli_png_chunk(p, "IEND", NULL, 0);
        *size = k;
    }
    free(z); /* STBIW_FREE is free */
    return png;
}
