/* cli_format_check.c - an independent decoder of the tool's frame outputs,
   for tests/cli_formats_test.sh: prints a file's pixels as text, one value a
   line, top row first, after a line "FORMAT WIDTH HEIGHT DEPTH".
     cli_format_check FILE            PNG (stb_image, 8 or 16 bit), PGM (P5, 8 or 16 bit)
     cli_format_check FILE.pfm        PFM: the floats (%.9g), rows turned top first
     cli_format_check FILE.pfm WHITE  PFM as 16-bit levels: 65535 * v / WHITE, rounded, clamped
     cli_format_check FILE.y4m N      frame N of a mono Y4M (8 bit)
     cli_format_check FILE.y4m frames the number of frames (the header checked)
   Exit status 1 on anything malformed. Built by tests/cli_formats_test.sh,
   with its own copy of stb_image's PNG decoder. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb_image.h>

static unsigned char *slurp(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    unsigned char *d = NULL;
    size_t cap = 0, got;
    *n = 0;
    if (!f) return NULL;
    for (;;) {
        if (*n == cap && !(d = (unsigned char *)realloc(d, cap = cap * 2 + 65536))) break;
        if ((got = fread(d + *n, 1, cap - *n, f)) == 0) break;
        *n += got;
    }
    fclose(f);
    return d;
}

static int fail(const char *why) { fprintf(stderr, "cli_format_check: %s\n", why); return 1; }

int main(int argc, char **argv) {
    size_t n = 0, k;
    unsigned char *d;
    int w = 0, h = 0, maxval = 0, used = 0, x, y;
    if (argc < 2 || !(d = slurp(argv[1], &n))) return fail("usage: cli_format_check FILE [WHITE|N|frames]");
    if (n >= 2 && d[0] == 'P' && d[1] == '5') {
        if (sscanf((char *)d, "P5 %d %d %d%n", &w, &h, &maxval, &used) != 3 || (maxval != 255 && maxval != 65535))
            return fail("bad PGM header");
        used++; /* the one whitespace byte after maxval */
        if (n != (size_t)used + (size_t)w * h * (maxval > 255 ? 2 : 1)) return fail("PGM size is not header + pixels");
        printf("PGM %d %d %d\n", w, h, maxval > 255 ? 16 : 8);
        for (k = 0; k < (size_t)w * h; k++)
            printf("%u\n", maxval > 255 ? (unsigned)d[used + 2 * k] << 8 | d[used + 2 * k + 1] : (unsigned)d[used + k]);
    } else if (n >= 2 && d[0] == 'P' && d[1] == 'f') {
        float scale = 0, white = argc > 2 ? (float)atof(argv[2]) : 0.0f;
        if (sscanf((char *)d, "Pf %d %d %f%n", &w, &h, &scale, &used) != 3 || scale != -1.0f) return fail("bad PFM header");
        used++;
        if (n != (size_t)used + (size_t)4 * w * h) return fail("PFM size is not header + floats");
        printf("PFM %d %d %s\n", w, h, white > 0 ? "16" : "float");
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                const unsigned char *p = d + used + 4 * ((size_t)(h - 1 - y) * w + x); /* bottom row stored first */
                unsigned bits = (unsigned)p[0] | (unsigned)p[1] << 8 | (unsigned)p[2] << 16 | (unsigned)p[3] << 24;
                float v;
                memcpy(&v, &bits, 4);
                if (white > 0) {
                    float g = v * (65535.0f / white) + 0.5f;
                    printf("%u\n", g >= 65535.0f ? 65535u : g > 0.0f ? (unsigned)g : 0u);
                } else printf("%.9g\n", v);
            }
    } else if (n >= 10 && !memcmp(d, "YUV4MPEG2 ", 10)) {
        char *nl = memchr(d, '\n', n);
        size_t head, frame;
        long want = argc > 2 && strcmp(argv[2], "frames") ? atol(argv[2]) : -1;
        if (!nl || sscanf((char *)d, "YUV4MPEG2 W%d H%d", &w, &h) != 2 || !strstr((char *)d, " Cmono\n")) return fail("bad Y4M header");
        head = (size_t)(nl - (char *)d) + 1;
        frame = 6 + (size_t)w * h;
        if ((n - head) % frame) return fail("Y4M is not a whole number of frames");
        for (k = 0; k < (n - head) / frame; k++)
            if (memcmp(d + head + k * frame, "FRAME\n", 6)) return fail("a Y4M frame without its FRAME line");
        if (want < 0) printf("%lu\n", (unsigned long)((n - head) / frame));
        else {
            if ((size_t)want >= (n - head) / frame) return fail("no such Y4M frame");
            printf("Y4M %d %d 8\n", w, h);
            for (k = 0; k < (size_t)w * h; k++) printf("%u\n", d[head + (size_t)want * frame + 6 + k]);
        }
    } else {
        int c = 0;
        int depth = stbi_is_16_bit_from_memory(d, (int)n) ? 16 : 8;
        if (depth == 16) {
            unsigned short *p = stbi_load_16_from_memory(d, (int)n, &w, &h, &c, 1);
            if (!p) return fail("not a PNG");
            printf("PNG %d %d 16\n", w, h);
            for (k = 0; k < (size_t)w * h; k++) printf("%u\n", p[k]);
            stbi_image_free(p);
        } else {
            unsigned char *p = stbi_load_from_memory(d, (int)n, &w, &h, &c, 1);
            if (!p) return fail("not a PNG");
            printf("PNG %d %d 8\n", w, h);
            for (k = 0; k < (size_t)w * h; k++) printf("%u\n", p[k]);
            stbi_image_free(p);
        }
    }
    free(d);
    return 0;
}
