/* golden_gen.c - writes tests/golden/<scene>_<method>.png and
   tests/golden/checksums.txt (FNV-1a of the 8-bit pixels): poll FS_KEY of
   each scene of tests/filter_scenes.h reconstructed by each method through
   the reconstructor (spkr_reconstruct, the method's defaults, white rate
   FS_WHITE = 0.6 given, not estimated). Run only by `make golden`, after a
   deliberate change of the filters; review the checksum diff with
   `git diff tests/golden/checksums.txt`; it prints each golden's PSNR
   against the truth. */
#define SPIKERECON_IMPLEMENTATION
#define FS_NO_EXACT_FLOW
#include "filter_scenes.h"
#include <stdio.h>
#include "stb_image_write.h"

int main(int argc, char **argv) {
    const char *dir = argc > 1 ? argv[1] : "tests/golden";
    static float tex[FS_TEX * FS_TEX], gt[FS_W * FS_H], rate[FS_W * FS_H];
    static uint8_t gray[FS_W * FS_H];
    char path[512];
    FILE *sums;
    int sc, m;
    snprintf(path, sizeof(path), "%s/checksums.txt", dir);
    sums = fopen(path, "w");
    if (!sums) { fprintf(stderr, "cannot write %s\n", path); return 1; }
    fprintf(sums, "# scene method width height fnv1a (tests/golden_gen.c, make golden)\n");
    for (sc = 0; sc < FS_SCENES; sc++) {
        spkr_stream s;
        spkr_motion mo;
        if (sc == FS_CONSTANT) continue; /* checked by a property, not a golden */
        if (fs_make((fs_scene)sc, tex, &s, gt, &mo) != SPKR_OK) return 1;
        for (m = 0; m < FS_METHODS; m++) {
            if (fs_reconstruct(&s, (fs_method)m, rate, gray) != SPKR_OK) return 1;
            snprintf(path, sizeof(path), "%s/%s_%s.png", dir, fs_scene_names[sc], fs_method_names[m]);
            if (!stbi_write_png(path, FS_W, FS_H, 1, gray, FS_W)) { fprintf(stderr, "cannot write %s\n", path); return 1; }
            fprintf(sums, "%s %s %d %d %08x\n", fs_scene_names[sc], fs_method_names[m], FS_W, FS_H,
                    (unsigned)fs_fnv1a(gray, (size_t)FS_W * FS_H));
            { /* for the review of a change: each golden's PSNR against the scene's truth */
                static float grayf[FS_W * FS_H];
                size_t k;
                for (k = 0; k < (size_t)FS_W * FS_H; k++) grayf[k] = gray[k];
                printf("%-8s %-5s PSNR %.2f dB against the truth\n", fs_scene_names[sc], fs_method_names[m],
                       spkr_psnr(grayf, gt, (size_t)FS_W * FS_H));
            }
        }
        spkr_stream_free(&s);
    }
    fclose(sums);
    printf("goldens written to %s\n", dir);
    return 0;
}
