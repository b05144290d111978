/* camera_rawgen.c - writes a raw 400x250 tagged capture for make camera-check:
   some garbage, then FRAMES frames of 250 rows of 50 data bytes + a uint16
   little-endian tag holding the row number, with one byte lost in frame 1
   (so FRAMES + 1 are written and FRAMES survive).
   usage: camera_rawgen OUT.bin FRAMES */
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
    FILE *f;
    int frames, t, y, x;
    unsigned seed = 12345u;
    if (argc != 3 || (frames = atoi(argv[2])) <= 0) { fprintf(stderr, "usage: camera_rawgen OUT.bin FRAMES\n"); return 1; }
    if (!(f = fopen(argv[1], "wb"))) { perror(argv[1]); return 1; }
    for (x = 0; x < 37; x++) fputc((int)((seed = seed * 1103515245u + 12345u) >> 16) & 0xFF, f); /* garbage */
    for (t = 0; t < frames + 1; t++)
        for (y = 0; y < 250; y++) {
            for (x = 0; x < 50; x++) {
                seed = seed * 1103515245u + 12345u;
                if (t == 1 && y == 100 && x == 7) continue; /* a lost byte */
                fputc((int)(seed >> 16) & (t % 2 ? 0x11 : 0xFF), f);
            }
            fputc(y & 0xFF, f);
            fputc(y >> 8, f);
        }
    return fclose(f) == 0 ? 0 : 1;
}
