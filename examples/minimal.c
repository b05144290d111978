/* minimal.c - the library without any other dependency: a spike file decoded
   chunk by chunk with the push decoder straight into the streaming
   reconstructor, which gives one poll as soon as the frames it needs have
   arrived (the rest of the file is never read). The poll is written as a
   binary PGM.
   usage: minimal FILE.dat POLL OUT.pgm [tfp|tfi|stf|ltf|mahtf]
          (400x250, PKU orientation, white rate 0.6; default method TFP)
   exit status: 0 written, 1 bad usage, 2 bad data or a failed write */
#define _POSIX_C_SOURCE 200809L /* open, fsync: the PGM is written safely (write_pgm) */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <unistd.h>

/* Every byte to fd, or 0 with errno. */
static int write_all(int fd, const void *data, size_t size) {
    const char *p = (const char *)data;
    while (size > 0) {
        ssize_t n = write(fd, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return 0;
        p += n;
        size -= (size_t)n;
    }
    return 1;
}

/* The PGM goes to a new temporary beside OUT (created exclusively, never
   through a link), every write checked, flushed to disk, then renamed over
   OUT: a failure leaves OUT as it was. A FIFO or a character device (also
   through a link: /dev/stdout, /dev/null) is written in place; a directory,
   a link to a file or any other special file is refused. 0, or -1 with the
   reason in errno. (The spikerecon tool does the same in examples/cli.c, and
   also writes through a link to a regular file.) */
static int write_pgm(const char *out, const uint8_t *gray, int width, int height) {
    char tmp[4096], head[32];
    struct stat st;
    const char *slash = strrchr(out, '/');
    int dir = slash ? (int)(slash - out) + 1 : 0, fd = -1, in_place = 0, ok, k, e;
    unsigned long salt = (unsigned long)time(NULL) ^ ((unsigned long)getpid() << 16);
    if (lstat(out, &st) == 0 && !S_ISREG(st.st_mode)) {
        if (stat(out, &st) != 0 || !(S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode))) { errno = EINVAL; return -1; }
        in_place = 1;
        fd = open(out, O_WRONLY | O_NOCTTY);
    } else {
        for (k = 0; k < 100 && fd < 0; k++) { /* a name taken by anything (a link too): the next one */
            if (snprintf(tmp, sizeof(tmp), "%.*s.spikerecon-%016lx.tmp", dir, out, salt * 2654435761u + (unsigned long)k) >=
                (int)sizeof(tmp)) { errno = ENAMETOOLONG; return -1; }
            fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW, 0666);
            if (fd < 0 && errno != EEXIST) break;
        }
    }
    if (fd < 0) return -1;
    k = snprintf(head, sizeof(head), "P5\n%d %d\n255\n", width, height);
    ok = write_all(fd, head, (size_t)k) && write_all(fd, gray, (size_t)width * (size_t)height) && (in_place || fsync(fd) == 0);
    e = errno;
    if (close(fd) != 0 && ok) { ok = 0; e = errno; }
    if (!in_place && ok && rename(tmp, out) != 0) { ok = 0; e = errno; }
    if (!in_place && !ok) unlink(tmp);
    errno = e;
    return ok ? 0 : -1;
}

int main(int argc, char **argv) {
    spkr_decoder_desc dd = SPKR_ZERO_INIT; /* zero means the defaults: 400x250, vertical flip */
    spkr_decoder dec;
    spkr_recon_desc rd = SPKR_ZERO_INIT;
    spkr_recon rec;
    spkr_result r = SPKR_OK;
    static unsigned char chunk[12500]; /* any chunk size works: here one stored 400x250 frame */
    char *end;
    uint8_t *gray;
    FILE *in;
    long poll;
    size_t n;
    if (argc < 4 || argc > 5) { fprintf(stderr, "usage: minimal FILE.dat POLL OUT.pgm [tfp|tfi|stf|ltf|mahtf]\n"); return 1; }
    errno = 0;
    poll = strtol(argv[2], &end, 10);
    rd.method = SPKR_METHOD_TFP; /* fast; MAHTF (the library's default) is the best */
    if (end == argv[2] || *end || errno || argv[2][0] < '0' || argv[2][0] > '9' || poll > 2147483647L || (argc == 5 && spkr_method_parse(argv[4], &rd.method) != SPKR_OK)) {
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
    if (write_pgm(argv[3], gray, rec.width, rec.height) != 0) {
        fprintf(stderr, "%s: cannot write: %s\n", argv[3], errno == EINVAL ? "not a regular file, a FIFO or a device" : strerror(errno));
        return 2;
    }
    printf("%s: poll %ld written to %s (%s)\n", argv[1], poll, argv[3], spkr_method_name(rec.desc.method));
    free(gray);
    spkr_recon_free(&rec);
    spkr_decoder_free(&dec);
    return 0;
}
