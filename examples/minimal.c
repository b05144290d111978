/* minimal.c - the library without any other dependency: a spike file decoded
   chunk by chunk with the push decoder straight into the streaming
   reconstructor, which gives one poll as soon as the frames it needs have
   arrived (the rest of the file is never read). The poll is written as a
   binary PGM.
   usage: minimal FILE.dat POLL OUT.pgm [tfp|tfi|stf|ltf|mahtf]
          (400x250, PKU orientation, white rate 0.6; default method TFP)
   exit status: 0 written, 1 bad usage, 2 bad data or a failed write */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include <stdio.h>
#include <stdlib.h>

int main(int argc, char **argv) {
    spkr_decoder_desc dd = SPKR_ZERO_INIT; /* zero means the defaults: 400x250, vertical flip */
    spkr_decoder dec;
    spkr_recon_desc rd = SPKR_ZERO_INIT;
    spkr_recon rec;
    spkr_result r = SPKR_OK;
    static unsigned char chunk[12500]; /* any chunk size works: here one stored 400x250 frame */
    char tmp[4096], *end;
    uint8_t *gray;
    FILE *in, *out;
    long poll;
    size_t n;
    int ok;
    if (argc < 4 || argc > 5) { fprintf(stderr, "usage: minimal FILE.dat POLL OUT.pgm [tfp|tfi|stf|ltf|mahtf]\n"); return 1; }
    poll = strtol(argv[2], &end, 10);
    rd.method = SPKR_METHOD_TFP; /* fast; MAHTF (the library's default) is the best */
    if (end == argv[2] || *end || poll < 0 || (argc == 5 && spkr_method_parse(argv[4], &rd.method) != SPKR_OK)) {
        fprintf(stderr, "usage: minimal FILE.dat POLL OUT.pgm [tfp|tfi|stf|ltf|mahtf]\n");
        return 1;
    }
    rd.width = 400;
    rd.height = 250;
    rd.white_rate = 0.6f;
    if (!(in = fopen(argv[1], "rb"))) { perror(argv[1]); return 2; }
    if ((r = spkr_decoder_init(&dec, &dd)) != SPKR_OK || (r = spkr_recon_init(&rec, &rd)) != SPKR_OK) {
        fprintf(stderr, "%s: %s\n", argv[1], spkr_result_string(r));
        return 2;
    }
    /* the frames before the poll's window are not needed: seek past them */
    if (poll > rec.history && fseek(in, (long)((poll - rec.history) * (long)dec.stored_frame_bytes), SEEK_SET) == 0)
        r = spkr_recon_start_at(&rec, poll - rec.history);
    /* feed chunks until the poll is ready, or the file ends (then its last polls become ready) */
    while (r == SPKR_OK && spkr_recon_ready(&rec, poll) == SPKR_ERROR_NOT_READY) {
        n = fread(chunk, 1, sizeof(chunk), in);
        if (n > 0) r = spkr_decoder_push(&dec, chunk, n, spkr_recon_push_fn, &rec, NULL);
        else if (ferror(in)) r = SPKR_ERROR_IO;
        else r = spkr_recon_finish(&rec);
    }
    fclose(in);
    gray = (uint8_t *)malloc((size_t)rec.width * rec.height);
    if (r == SPKR_OK && !gray) r = SPKR_ERROR_OUT_OF_MEMORY;
    if (r == SPKR_OK) r = spkr_recon_frame_gray(&rec, poll, gray); /* out of range past the end of the file */
    if (r != SPKR_OK) {
        fprintf(stderr, "%s: poll %ld: %s\n", argv[1], poll, spkr_result_string(r));
        return 2;
    }
    /* written to OUT.pgm.tmp and renamed: a failed write leaves no half-written file */
    if (snprintf(tmp, sizeof(tmp), "%s.tmp", argv[3]) >= (int)sizeof(tmp) || !(out = fopen(tmp, "wb"))) {
        perror(argv[3]);
        return 2;
    }
    ok = fprintf(out, "P5\n%d %d\n255\n", rec.width, rec.height) > 0;
    ok = fwrite(gray, 1, (size_t)rec.width * rec.height, out) == (size_t)rec.width * rec.height && ok;
    ok = fclose(out) == 0 && ok;
    if (!ok || rename(tmp, argv[3]) != 0) {
        perror(argv[3]);
        remove(tmp);
        return 2;
    }
    printf("%s: poll %ld written to %s (%s)\n", argv[1], poll, argv[3], spkr_method_name(rec.desc.method));
    free(gray);
    spkr_recon_free(&rec);
    spkr_decoder_free(&dec);
    return 0;
}
