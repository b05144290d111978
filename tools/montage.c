/* montage.c - the pictures of the docs (make figures): gray PNG tiles of one
   size side by side, COLUMNS to a row, each with a label drawn under it
   (stb_easy_font's bitmap font, scaled 2x), written as one gray PNG through
   OUT.png.tmp and a rename (a failed run leaves the previous picture).
   usage: montage OUT.png COLUMNS TILE.png LABEL [TILE.png LABEL ...]
   exit status: 0 written, 1 bad usage, 2 a tile unreadable or of another size,
   or the write failed */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stb_image.h>
#include <stb_image_write.h>
#include <stb_easy_font.h>

enum { GAP = 4, SCALE = 2, LABEL_H = 12 * SCALE + 6, MAX_TILES = 64 };

/* Fills the quads stb_easy_font makes for `text` (at x0, y0, scaled) with `value`. */
static void draw_text(unsigned char *img, int w, int h, int x0, int y0, const char *text, unsigned char value) {
    static char vb[64 * 1024]; /* stb_easy_font: about 270 bytes a character */
    char buf[256];
    int quads, q, x, y;
    snprintf(buf, sizeof(buf), "%s", text);
    quads = stb_easy_font_print(0, 0, buf, NULL, vb, (int)sizeof(vb));
    for (q = 0; q < quads; q++) {
        const float *v0 = (const float *)(vb + (size_t)q * 4 * 16);       /* 4 vertices of 16 bytes: x, y, z, rgba */
        const float *v2 = (const float *)(vb + (size_t)q * 4 * 16 + 32);  /* the opposite corner */
        int xa = x0 + (int)(v0[0] * SCALE), ya = y0 + (int)(v0[1] * SCALE);
        int xb = x0 + (int)(v2[0] * SCALE), yb = y0 + (int)(v2[1] * SCALE);
        for (y = ya; y < yb; y++)
            for (x = xa; x < xb; x++)
                if (x >= 0 && x < w && y >= 0 && y < h) img[(size_t)y * w + x] = value;
    }
}

int main(int argc, char **argv) {
    int cols, n, rows, tw = 0, th = 0, i, W, H, ok;
    unsigned char *tile[MAX_TILES], *img;
    char tmp[4096];
    if (argc < 5 || (argc - 3) % 2 != 0 || (cols = atoi(argv[2])) < 1) {
        fprintf(stderr, "usage: montage OUT.png COLUMNS TILE.png LABEL [TILE.png LABEL ...]\n");
        return 1;
    }
    n = (argc - 3) / 2;
    if (n > MAX_TILES) { fprintf(stderr, "montage: at most %d tiles\n", MAX_TILES); return 1; }
    for (i = 0; i < n; i++) {
        int w, h, c;
        tile[i] = stbi_load(argv[3 + 2 * i], &w, &h, &c, 1);
        if (!tile[i]) { fprintf(stderr, "montage: %s: %s\n", argv[3 + 2 * i], stbi_failure_reason()); return 2; }
        if (i == 0) { tw = w; th = h; }
        else if (w != tw || h != th) { fprintf(stderr, "montage: %s is %dx%d, not %dx%d\n", argv[3 + 2 * i], w, h, tw, th); return 2; }
    }
    if (cols > n) cols = n;
    rows = (n + cols - 1) / cols;
    W = cols * tw + (cols + 1) * GAP;
    H = rows * (th + LABEL_H) + (rows + 1) * GAP;
    if (!(img = (unsigned char *)calloc((size_t)W * H, 1))) { fprintf(stderr, "montage: out of memory\n"); return 2; }
    for (i = 0; i < n; i++) {
        int x0 = GAP + (i % cols) * (tw + GAP), y0 = GAP + (i / cols) * (th + LABEL_H + GAP), y;
        for (y = 0; y < th; y++) memcpy(img + (size_t)(y0 + y) * W + x0, tile[i] + (size_t)y * tw, (size_t)tw);
        draw_text(img, W, H, x0 + 4, y0 + th + 4, argv[4 + 2 * i], 255);
        stbi_image_free(tile[i]);
    }
    if (snprintf(tmp, sizeof(tmp), "%s.tmp", argv[1]) >= (int)sizeof(tmp)) { fprintf(stderr, "montage: path too long\n"); return 1; }
    {
        FILE *f = fopen(tmp, "rb");
        if (f) { /* someone else's file, or a run still going: never replaced */
            fclose(f);
            fprintf(stderr, "montage: %s exists (left by another run? remove it)\n", tmp);
            free(img);
            return 2;
        }
    }
    ok = stbi_write_png(tmp, W, H, 1, img, W) && rename(tmp, argv[1]) == 0;
    if (!ok) { remove(tmp); fprintf(stderr, "montage: cannot write %s\n", argv[1]); }
    free(img);
    return ok ? 0 : 2;
}
