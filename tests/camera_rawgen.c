/* camera_rawgen.c - writes a raw 400x250 tagged capture for make camera-check
   and tests/cli_camera_test.sh: some garbage, then FRAMES frames of 250 rows
   of 50 data bytes + a uint16 little-endian tag holding the row number, with
   one byte lost in frame 1 (so FRAMES + 1 are written and FRAMES survive).
   With EXPECTED.dat, also writes the frames that survive (every frame but
   frame 1) as a reader records them: the data bytes of each row, in the
   order they arrived (the .dat layout of the same orientation).
   usage: camera_rawgen OUT.bin FRAMES [EXPECTED.dat] */
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
    FILE *f, *e = NULL;
    int frames, t, y, x, ok;
    unsigned seed = 12345u;
    if (argc < 3 || argc > 4 || (frames = atoi(argv[2])) <= 0) {
        fprintf(stderr, "usage: camera_rawgen OUT.bin FRAMES [EXPECTED.dat]\n");
        return 1;
    }
    if (!(f = fopen(argv[1], "wb"))) { perror(argv[1]); return 1; }
    if (argc == 4 && !(e = fopen(argv[3], "wb"))) { perror(argv[3]); fclose(f); return 1; }
    for (x = 0; x < 37; x++) fputc((int)((seed = seed * 1103515245u + 12345u) >> 16) & 0xFF, f); /* garbage */
    for (t = 0; t < frames + 1; t++)
        for (y = 0; y < 250; y++) {
            for (x = 0; x < 50; x++) {
                int byte;
                seed = seed * 1103515245u + 12345u;
                if (t == 1 && y == 100 && x == 7) continue; /* a lost byte */
                byte = (int)(seed >> 16) & (t % 2 ? 0x11 : 0xFF);
                fputc(byte, f);
                if (e && t != 1) fputc(byte, e);
            }
            fputc(y & 0xFF, f);
            fputc(y >> 8, f);
        }
    ok = fclose(f) == 0;
    if (e && fclose(e) != 0) ok = 0;
    return ok ? 0 : 1;
}
