/* bench_decode.c - decoding throughput at 400x250 on one core (make bench-decode).
   Decodes an in-memory stream of random spikes with each orientation, with
   row tags, through the push decoder in 64 KiB chunks, and reports the
   median of repeated runs in MB/s and frames/s against the camera's
   500 MB/s (40,000 polls/s of 12,500 bytes). Also light inference speed. */
#define _POSIX_C_SOURCE 199309L
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "bench_util.h"

#define FRAMES 2000
#define REPEATS 9

static int count_frame(void *user, const uint8_t *frame, int64_t index) {
    (void)index;
    *(unsigned *)user += frame[0];
    return 0;
}

int main(void) {
    static const struct { const char *name; spkr_orientation o; int tags; int push; } cases[] = {
        {"memory, vertical flip", SPKR_ORIENT_FLIP_VERTICAL, 0, 0},
        {"memory, upright", SPKR_ORIENT_NONE, 0, 0},
        {"memory, rotate 180", SPKR_ORIENT_ROTATE_180, 0, 0},
        {"memory, row tags (raw)", SPKR_ORIENT_FLIP_VERTICAL, 16, 0},
        {"push, 64 KiB chunks", SPKR_ORIENT_FLIP_VERTICAL, 0, 1},
    };
    spkr_stream src;
    size_t c, k;
    int t, i;
    uint64_t h = 12345;
    float *rate = (float *)malloc(400 * 250 * sizeof(float));
    spkr_stream_init(&src, 400, 250, NULL);
    spkr_stream_reserve(&src, FRAMES);
    for (t = 0; t < FRAMES; t++) {
        spkr_stream_append(&src, NULL);
        for (k = 0; k < src.frame_bytes; k++) {
            h = h * 6364136223846793005ull + 1442695040888963407ull;
            src.bits[(size_t)t * src.frame_bytes + k] = (uint8_t)(h >> 56);
        }
    }
    printf("decoding a %d-frame 400x250 stream, median of %d runs, one core\n", FRAMES, REPEATS);
    printf("%-26s %10s %12s %14s %10s\n", "case", "MB/s", "frames/s", "x camera(500)", "min..max ms");
    for (c = 0; c < sizeof(cases) / sizeof(cases[0]); c++) {
        spkr_format f;
        size_t size = 0;
        uint8_t *buf;
        double times[REPEATS];
        bench_stats tm;
        memset(&f, 0, sizeof(f));
        f.orientation = cases[c].o;
        f.row_tag_bits = cases[c].tags;
        if (spkr_encoded_size(&src, &f, 0, -1, &size) != SPKR_OK || !(buf = (uint8_t *)malloc(size)) ||
            spkr_encode_memory(&src, &f, 0, -1, buf, size) != SPKR_OK) {
            printf("encoding failed\n");
            return 1;
        }
        for (i = 0; i < REPEATS; i++) {
            double t0 = bench_now();
            spkr_decode_desc dd;
            spkr_stream s;
            memset(&dd, 0, sizeof(dd));
            dd.format = f;
            if (cases[c].push) {
                spkr_decoder d;
                unsigned sink = 0;
                size_t off;
                spkr_decoder_init(&d, &f, NULL);
                for (off = 0; off < size; off += 65536)
                    spkr_decoder_push(&d, buf + off, size - off < 65536 ? size - off : 65536, count_frame, &sink, NULL);
                spkr_decoder_free(&d);
                if (sink == 12345u) printf(" "); /* keep the work observable */
            } else {
                if (spkr_decode_memory(buf, size, &dd, &s, NULL) != SPKR_OK) { printf("decode failed\n"); return 1; }
                if (memcmp(s.bits, src.bits, src.frame_bytes) != 0) { printf("decode mismatch\n"); return 1; }
                spkr_stream_free(&s);
            }
            times[i] = bench_now() - t0;
        }
        tm = bench_summarise(times, REPEATS);
        printf("%-26s %10.0f %12.0f %14.2f %5.1f..%.1f\n", cases[c].name, size / tm.median / 1e6, FRAMES / tm.median,
               size / tm.median / 500e6, tm.min * 1e3, tm.max * 1e3);
        free(buf);
    }
    printf("\nlight inference at 400x250 (one output frame), median of %d runs:\n", REPEATS);
    printf("%-26s %10s %12s %14s\n", "method", "ms/frame", "frames/s", "x 40000 polls/s");
    for (c = 0; c < 4; c++) {
        static const char *names[] = {"TFP, 41 polls", "TFP, 13 polls", "TFI, m=1, search 40", "TFI, m=4, search 40"};
        double times[REPEATS];
        bench_stats tm;
        for (i = 0; i < REPEATS; i++) {
            double t0 = bench_now();
            if (c == 0) spkr_tfp(&src, 1000 + i, 41, rate);
            else if (c == 1) spkr_tfp(&src, 1000 + i, 13, rate);
            else if (c == 2) spkr_tfi(&src, 1000 + i, 1, 40, rate);
            else spkr_tfi(&src, 1000 + i, 4, 40, rate);
            times[i] = bench_now() - t0;
        }
        tm = bench_summarise(times, REPEATS);
        printf("%-26s %10.2f %12.0f %14.3f\n", names[c], tm.median * 1e3, 1.0 / tm.median, 1.0 / tm.median / 40000.0);
    }
    spkr_stream_free(&src);
    free(rate);
    return 0;
}
