/* fuzz_image.c - libFuzzer harness for the tool's image files: the code of
   examples/cli_image.c itself (format check, declared size against the
   limits, the PNG chunk walk and bounded inflate, stb_image's PNG decoder as
   the tool builds it, our PGM/PPM reader).

   HOW TO RUN
       make fuzz FUZZ_SECONDS=60
       build/fuzz/fuzz_image -max_len=4096 -dict=fuzz/image.dict fuzz/corpus/image
       build/replay_image fuzz/corpus/image
   INPUT
       the whole input is an image file (PNG, PGM, PPM, or anything else).
   CHECKS
       a refusal says why and leaves the outputs untouched; an accepted image
       has the size its header declares (the probe agrees), within
       SPKR_MAX_DIMENSION and SPKR_MAX_PIXELS, took no more bytes than the
       input has nor than the file reader would read (the probe's bound), and
       every gray level is finite and in [0, 255]; the image is its first
       `used` bytes: one byte fewer is refused (truncation is always found),
       exactly those bytes give the same image. */
#define SPIKERECON_IMPLEMENTATION
#include "fuzz_common.h"
#include "../examples/cli_image.c"
#include "../examples/stb_impl.c" /* stb as the tool builds it (PNG only) */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    char err[256], err2[256];
    int w = -7, h = -7, w2 = -7, h2 = -7;
    size_t used = 12345, used2 = 0, n, k;
    cli_image_info info;
    float *g, *g2;
    err[0] = '\0';
    g = cli_image_decode(data, size, &w, &h, &used, err, sizeof(err));
    if (!g) {
        FZ_CHECK(err[0] != '\0');
        FZ_CHECK(w == -7 && h == -7 && used == 12345);
        return 0;
    }
    FZ_CHECK(cli_image_probe(data, size < CLI_IMAGE_HEAD ? size : CLI_IMAGE_HEAD, &info, err2, sizeof(err2)) == 0);
    FZ_CHECK(info.width == w && info.height == h);
    FZ_CHECK(w >= 1 && h >= 1 && w <= SPKR_MAX_DIMENSION && h <= SPKR_MAX_DIMENSION);
    FZ_CHECK((int64_t)w * h <= (int64_t)SPKR_MAX_PIXELS);
    FZ_CHECK(used >= 1 && used <= size && used <= info.max_bytes);
    if (info.need) FZ_CHECK(used == info.need);
    n = (size_t)w * (size_t)h;
    for (k = 0; k < n; k++) FZ_CHECK(isfinite(g[k]) && g[k] >= 0.0f && g[k] <= 255.0f);
    g2 = cli_image_decode(data, used - 1, &w2, &h2, &used2, err2, sizeof(err2));
    FZ_CHECK(g2 == NULL && w2 == -7);
    g2 = cli_image_decode(data, used, &w2, &h2, &used2, err2, sizeof(err2));
    FZ_CHECK(g2 != NULL && w2 == w && h2 == h && used2 == used);
    if (g2) FZ_CHECK(!memcmp(g, g2, n * sizeof(float)));
    free(g);
    free(g2);
    return 0;
}
