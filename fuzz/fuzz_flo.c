/* fuzz_flo.c - libFuzzer harness for the Middlebury .flo reader
   (spkr_flo_info / spkr_flo_decode) and, on what it reads, the flow writer
   (spkr_flo_encode), the flow picture (spkr_flow_to_rgb) and warping by an
   arbitrary, possibly non-finite flow (spkr_warp_bilinear).

   HOW TO RUN
       make fuzz FUZZ_SECONDS=60
       build/fuzz/fuzz_flo -max_len=4096 -dict=fuzz/spkr.dict fuzz/corpus/flo
       build/replay_flo fuzz/corpus/flo
   INPUT
       the whole input is the .flo file: "PIEH" (202021.25f), int32 width,
       int32 height, then float32 (u, v) pairs, little-endian.
   CHECKS
       info and decode agree on the result; a valid file has its dimensions
       within the limits and its payload inside the input; decoding needs
       width*height floats of room (one less is refused, untouched); encoding
       the decoded field gives back the input's bytes; the picture is written
       for any field; warping an image of gray levels in [0, 255] by the field
       gives finite values in [0, 255] and a 0/1 valid mask, 0 wherever the
       flow is not finite. */
#define SPIKERECON_IMPLEMENTATION
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    int w = -7, h = -7, w2 = 0, h2 = 0;
    size_t n, k, need = 0;
    float *u, *v, *img, *dst;
    uint8_t *buf, *rgb, *valid;
    spkr_result r = spkr_flo_info(data, size, &w, &h), rd;
    if (r != SPKR_OK) {
        float one;
        FZ_CHECK(r == SPKR_ERROR_UNSUPPORTED || r == SPKR_ERROR_TRUNCATED || r == SPKR_ERROR_BAD_DIMENSIONS ||
                 r == SPKR_ERROR_TOO_BIG);
        FZ_CHECK(w == -7 && h == -7); /* untouched */
        FZ_CHECK(spkr_flo_decode(data, size, &one, &one, 1) == r);
        return 0;
    }
    FZ_CHECK(w >= 1 && h >= 1 && w <= SPKR_MAX_DIMENSION && h <= SPKR_MAX_DIMENSION);
    n = (size_t)w * (size_t)h;
    FZ_CHECK(n <= (size_t)SPKR_MAX_PIXELS && 12u + 8u * n <= size);
    FZ_CHECK(spkr_flo_size(w, h, &need) == SPKR_OK && need == 12u + 8u * n);
    u = (float *)malloc(n * sizeof(float));
    v = (float *)malloc(n * sizeof(float));
    img = (float *)malloc(n * sizeof(float));
    dst = (float *)malloc(n * sizeof(float));
    buf = (uint8_t *)malloc(need);
    rgb = (uint8_t *)malloc(3 * n);
    valid = (uint8_t *)malloc(n);
    FZ_CHECK(u && v && img && dst && buf && rgb && valid);
    if (n > 1) {
        memset(u, 0x11, n * sizeof(float));
        FZ_CHECK(spkr_flo_decode(data, size, u, v, n - 1) == SPKR_ERROR_INVALID_ARGUMENT);
        for (k = 0; k < n * sizeof(float); k++) FZ_CHECK(((uint8_t *)u)[k] == 0x11);
    }
    rd = spkr_flo_decode(data, size, u, v, n);
    FZ_CHECK(rd == SPKR_OK);
    FZ_CHECK(spkr_flo_info(data, size, &w2, &h2) == SPKR_OK && w2 == w && h2 == h);
    /* writing is the inverse of reading, bit for bit (NaN payloads included) */
    FZ_CHECK(spkr_flo_encode(u, v, w, h, buf, need) == SPKR_OK);
    FZ_CHECK(!memcmp(buf, data, need));
    FZ_CHECK(spkr_flo_encode(u, v, w, h, buf, need - 1) == SPKR_ERROR_INVALID_ARGUMENT);
    /* any field has a picture: automatic and fixed scale */
    FZ_CHECK(spkr_flow_to_rgb(u, v, w, h, 0.0f, rgb) == SPKR_OK);
    FZ_CHECK(spkr_flow_to_rgb(u, v, w, h, 3.5f, rgb) == SPKR_OK);
    /* warping by any field stays inside the image's range */
    for (k = 0; k < n; k++) img[k] = (float)((k * 53u) % 256u);
    FZ_CHECK(spkr_warp_bilinear(img, w, h, u, v, dst, valid) == SPKR_OK);
    for (k = 0; k < n; k++) {
        FZ_CHECK(isfinite(dst[k]) && dst[k] >= 0.0f && dst[k] <= 255.0f);
        FZ_CHECK(valid[k] == 0 || valid[k] == 1);
        if (!isfinite(u[k]) || !isfinite(v[k])) FZ_CHECK(valid[k] == 0);
    }
    free(u); free(v); free(img); free(dst); free(buf); free(rgb); free(valid);
    return 0;
}
