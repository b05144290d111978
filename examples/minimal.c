/* minimal.c - the library without any other dependency: decode a spike file,
   infer the light of one poll with TFP and write it as a binary PGM.
   usage: minimal FILE.dat POLL OUT.pgm   (400x250, PKU orientation, white rate 0.6) */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
    spkr_decode_desc dd = {0}; /* zero means the defaults: 400x250, vertical flip */
    spkr_decode_info info;
    spkr_stream s;
    spkr_result r;
    float *rate;
    uint8_t *gray;
    FILE *f;
    int poll;
    if (argc != 4) { fprintf(stderr, "usage: minimal FILE.dat POLL OUT.pgm\n"); return 1; }
    poll = atoi(argv[2]);
    if ((r = spkr_decode_file(argv[1], &dd, &s, &info)) != SPKR_OK) {
        fprintf(stderr, "%s: %s\n", argv[1], spkr_result_string(r));
        return 2;
    }
    rate = (float *)malloc(sizeof(float) * s.width * s.height);
    gray = (uint8_t *)malloc((size_t)s.width * s.height);
    if (!rate || !gray || (r = spkr_tfp(&s, poll, 41, rate)) != SPKR_OK) {
        fprintf(stderr, "poll %d: %s\n", poll, rate && gray ? spkr_result_string(r) : "out of memory");
        return 2;
    }
    spkr_rate_to_gray(rate, (size_t)s.width * s.height, 0.6f, gray);
    if (!(f = fopen(argv[3], "wb"))) { perror(argv[3]); return 2; }
    fprintf(f, "P5\n%d %d\n255\n", s.width, s.height);
    fwrite(gray, 1, (size_t)s.width * s.height, f);
    fclose(f);
    printf("%s: %d frames; poll %d written to %s\n", argv[1], s.frames, poll, argv[3]);
    free(rate);
    free(gray);
    spkr_stream_free(&s);
    return 0;
}
