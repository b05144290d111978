/* cli.c - shared helpers of the `spikerecon` tool (see cli.h). This file also
   holds the one copy of the spikerecon implementation the tool links. */
#define _POSIX_C_SOURCE 200809L /* fseeko, fstat, fileno, sigaction, clock_gettime */
#define _FILE_OFFSET_BITS 64    /* 64-bit off_t: files beyond 2 GB */
#define SPIKERECON_IMPLEMENTATION
#include "cli.h"
#include <errno.h>
#include <limits.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/types.h>
#include <sys/stat.h>
#ifndef _WIN32
#include <fcntl.h>
#include <unistd.h>
#endif
#include <stb_image.h>
#include <stb_image_write.h>

/* --- messages and progress ---------------------------------------------- */

static int cli_progress_open; /* a progress line is on stderr without its newline */

static void cli_new_line(void) {
    if (cli_progress_open) fputc('\n', stderr);
    cli_progress_open = 0;
}

static int cli_error(int status, const char *fmt, va_list ap) {
    cli_new_line();
    fputs("spikerecon: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    return status;
}
int cli_usage_error(const char *fmt, ...) {
    va_list ap;
    int r;
    va_start(ap, fmt);
    r = cli_error(CLI_USAGE, fmt, ap);
    va_end(ap);
    return r;
}
int cli_data_error(const char *fmt, ...) {
    va_list ap;
    int r;
    va_start(ap, fmt);
    r = cli_error(CLI_DATA, fmt, ap);
    va_end(ap);
    return r;
}
void cli_note(const char *fmt, ...) {
    va_list ap;
    cli_new_line();
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}
void cli_progress(const char *fmt, ...) {
    va_list ap;
    fputc('\r', stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fflush(stderr);
    cli_progress_open = 1;
}
void cli_progress_end(void) { cli_new_line(); }

double cli_seconds(void) {
#if defined(CLOCK_MONOTONIC) && !defined(_WIN32)
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) == 0) return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
#endif
    return (double)time(NULL);
}

/* --- signals ------------------------------------------------------------- */

static volatile sig_atomic_t cli_signal;
static void cli_on_signal(int sig) { cli_signal = sig; }

void cli_catch_signals(void) {
    static const int sigs[] = {
        SIGINT, SIGTERM,
#ifdef SIGHUP
        SIGHUP,
#endif
    };
    size_t i;
    for (i = 0; i < sizeof(sigs) / sizeof(sigs[0]); i++) {
#ifndef _WIN32
        struct sigaction sa;
        memset(&sa, 0, sizeof(sa));
        sa.sa_handler = cli_on_signal; /* no SA_RESTART: a blocked read returns, and the command stops */
        sigemptyset(&sa.sa_mask);
        sigaction(sigs[i], &sa, NULL);
#else
        signal(sigs[i], cli_on_signal);
#endif
    }
}
int cli_interrupted(void) { return (int)cli_signal; }
void cli_reraise(void) {
    int sig = (int)cli_signal;
    if (!sig) return;
    signal(sig, SIG_DFL);
    raise(sig);
}

/* --- option values -------------------------------------------------------- */

int cli_parse_int(const char *flag, const char *text, long lo, long hi, int *out) {
    char *end;
    long v;
    if (!text) return cli_usage_error("%s needs a value", flag), 0;
    errno = 0;
    v = strtol(text, &end, 10);
    if (end == text || *end || errno || v < lo || v > hi)
        return cli_usage_error("%s: '%s' is not a whole number in [%ld, %ld]", flag, text, lo, hi), 0;
    *out = (int)v;
    return 1;
}

int cli_parse_double(const char *flag, const char *text, double lo, double hi, double *out) {
    char *end;
    double v;
    if (!text) return cli_usage_error("%s needs a value", flag), 0;
    errno = 0;
    v = strtod(text, &end);
    if (end == text || *end || errno || !(v >= lo && v <= hi))
        return cli_usage_error("%s: '%s' is not a number in [%g, %g]", flag, text, lo, hi), 0;
    *out = v;
    return 1;
}

int cli_parse_int_list(const char *flag, const char *text, int *out, int cap) {
    int n = 0;
    const char *p = text;
    if (!text || !*text) return cli_usage_error("%s needs a list like 10,20,30", flag), -1;
    while (*p) {
        char *end;
        long v;
        errno = 0;
        v = strtol(p, &end, 10);
        if (end == p || errno || v < 0 || v > 2147483647L || (*end && *end != ',') || n >= cap)
            return cli_usage_error("%s: '%s' is not a list of at most %d whole numbers >= 0", flag, text, cap), -1;
        out[n++] = (int)v;
        p = *end ? end + 1 : end;
    }
    return n;
}

int cli_parse_flip(const char *text, spkr_orientation *out) {
    if (!text) return cli_usage_error("--flip needs a value: vertical, none or rot180"), 0;
    if (!strcmp(text, "vertical")) *out = SPKR_ORIENT_FLIP_VERTICAL;
    else if (!strcmp(text, "none")) *out = SPKR_ORIENT_NONE;
    else if (!strcmp(text, "rot180")) *out = SPKR_ORIENT_ROTATE_180;
    else return cli_usage_error("--flip: '%s' is not one of vertical, none, rot180", text), 0;
    return 1;
}

/* --- images ---------------------------------------------------------------- */

float *cli_load_gray(const char *path, int *width, int *height, char *err, size_t err_size) {
    int w, h, c;
    size_t i, n;
    float *out;
    unsigned char *px = stbi_load(path, &w, &h, &c, 0);
    if (!px) {
        snprintf(err, err_size, "%s: cannot read image (%s)", path, stbi_failure_reason());
        return NULL;
    }
    n = (size_t)w * (size_t)h;
    out = (float *)malloc(n * sizeof(float));
    if (!out) {
        stbi_image_free(px);
        snprintf(err, err_size, "%s: out of memory", path);
        return NULL;
    }
    for (i = 0; i < n; i++) {
        const unsigned char *p = px + i * (size_t)c;
        if (c >= 3) out[i] = 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]; /* Rec. 601 luma */
        else out[i] = p[0];
    }
    stbi_image_free(px);
    *width = w;
    *height = h;
    return out;
}

/* --- output files through a temporary -------------------------------------- */

int cli_out_open(cli_out *o, const char *path) {
    size_t len = strlen(path);
    memset(o, 0, sizeof(*o));
    o->path = path;
    if (len + 5 > sizeof(o->tmp)) {
        errno = ENAMETOOLONG;
        return -1;
    }
    memcpy(o->tmp, path, len);
    memcpy(o->tmp + len, ".tmp", 5);
#ifndef _WIN32
    {
        int fd = open(o->tmp, O_WRONLY | O_CREAT | O_EXCL, 0666); /* never over a file of the user's */
        if (fd < 0) return -1;
        o->f = fdopen(fd, "wb");
        if (!o->f) {
            int e = errno;
            close(fd);
            remove(o->tmp);
            errno = e;
            return -1;
        }
    }
#else
    o->f = fopen(o->tmp, "wbx");
    if (!o->f) return -1;
#endif
    return 0;
}

int cli_out_write(cli_out *o, const void *data, size_t size) {
    if (o->err) return -1;
    if (size > 0 && fwrite(data, 1, size, o->f) != size) {
        o->err = errno ? errno : EIO;
        return -1;
    }
    return 0;
}

int cli_out_commit(cli_out *o) {
    int e = o->err;
    if (!o->f) { errno = EINVAL; return -1; }
    if (!e && fflush(o->f) != 0) e = errno ? errno : EIO;
    if (!e && ferror(o->f)) e = EIO;
    if (fclose(o->f) != 0 && !e) e = errno ? errno : EIO;
    o->f = NULL;
    if (!e && rename(o->tmp, o->path) != 0) e = errno ? errno : EIO;
    if (e) {
        remove(o->tmp);
        errno = e;
        return -1;
    }
    return 0;
}

void cli_out_abort(cli_out *o) {
    if (!o->f) return;
    fclose(o->f);
    o->f = NULL;
    remove(o->tmp);
}

int cli_write_error(const char *path, int err) {
    if (err == EEXIST)
        return cli_data_error("%s: cannot write: %s.tmp exists (left by another run? remove it)", path, path);
    return cli_data_error("%s: cannot write: %s", path, strerror(err));
}

static void cli_png_sink(void *context, void *data, int size) {
    cli_out_write((cli_out *)context, data, (size_t)size);
}

int cli_write_png_atomic(const char *path, const unsigned char *pixels, int width, int height, int channels) {
    cli_out o;
    if (cli_out_open(&o, path) != 0) return -1;
    errno = 0;
    if (!stbi_write_png_to_func(cli_png_sink, &o, width, height, channels, pixels, width * channels)) {
        int e = o.err ? o.err : ENOMEM; /* stb fails only for lack of memory */
        cli_out_abort(&o);
        errno = e;
        return -1;
    }
    return cli_out_commit(&o);
}

int cli_format_path(char *out, size_t out_size, const char *pattern, int value) {
    const char *p = strchr(pattern, '%');
    int n;
    if (!p) n = snprintf(out, out_size, "%s", pattern);
    else {
        /* accept exactly one conversion of the form %[0][width]d */
        const char *q = p + 1;
        if (*q == '0') q++;
        while (*q >= '0' && *q <= '9') q++;
        if (*q != 'd' || strchr(q, '%')) return -1;
        n = snprintf(out, out_size, pattern, value);
    }
    return (n < 0 || (size_t)n >= out_size) ? -1 : 0;
}

int cli_same_file(const char *a, const char *b) {
    struct stat sa, sb;
    if (!a || !b || !strcmp(a, "-") || !strcmp(b, "-")) return 0;
    if (stat(a, &sa) != 0 || stat(b, &sb) != 0) return 0;
#ifndef _WIN32
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
#else
    return !strcmp(a, b);
#endif
}

int cli_has_suffix(const char *path, const char *suffix) {
    size_t n = strlen(path), m = strlen(suffix), i;
    if (n < m) return 0;
    for (i = 0; i < m; i++) {
        char c = path[n - m + i], d = suffix[i];
        if (c >= 'A' && c <= 'Z') c = (char)(c - 'A' + 'a');
        if (d >= 'A' && d <= 'Z') d = (char)(d - 'A' + 'a');
        if (c != d) return 0;
    }
    return 1;
}

/* --- stream options ---------------------------------------------------------- */

void cli_stream_options_default(cli_stream_options *o) {
    memset(o, 0, sizeof(*o));
    o->format.width = 400;
    o->format.height = 250;
    o->format.orientation = SPKR_ORIENT_FLIP_VERTICAL;
}

int cli_parse_stream_option(int argc, char **argv, int *i, cli_stream_options *o, int *status) {
    const char *a = argv[*i], *val = *i + 1 < argc ? argv[*i + 1] : NULL;
    int ok = 1;
    if (!strcmp(a, "-W") || !strcmp(a, "-H")) o->size_given = 1;
    if (!strcmp(a, "-W")) ok = cli_parse_int("-W", val, 1, 16384, &o->format.width);
    else if (!strcmp(a, "-H")) ok = cli_parse_int("-H", val, 1, 16384, &o->format.height);
    else if (!strcmp(a, "--flip")) ok = cli_parse_flip(val, &o->format.orientation);
    else if (!strcmp(a, "--row-tags")) ok = cli_parse_int("--row-tags", val, 0, 4096, &o->format.row_tag_bits);
    else if (!strcmp(a, "--keep-whole-frames")) { o->keep_whole_frames = 1; return 1; }
    else return 0;
    (*i)++;
    if (!ok) *status = CLI_USAGE;
    return 1;
}

/* --- the streaming reader ------------------------------------------------------ */

static int cli_seek(FILE *f, uint64_t offset) {
#if defined(_WIN32)
    return _fseeki64(f, (__int64)offset, SEEK_SET);
#else
    if ((uint64_t)(off_t)offset != offset || (off_t)offset < 0) { errno = EOVERFLOW; return -1; }
    return fseeko(f, (off_t)offset, SEEK_SET);
#endif
}

/* The size checks of a source of `bytes` bytes (at open for a regular file,
   at the end of the data otherwise). */
static int cli_check_size(cli_input *in, uint64_t bytes) {
    const spkr_format *fm = &in->opt.format;
    uint64_t whole = bytes / in->frame_bytes, trailing = bytes % in->frame_bytes;
    if (whole == 0 && (bytes == 0 || in->opt.keep_whole_frames))
        return cli_data_error("%s: no frames (an empty file, or smaller than one %zu-byte frame)", in->name, in->frame_bytes);
    if (whole == 0)
        return cli_data_error("%s: %llu bytes is less than one %zu-byte frame of %dx%d (wrong -W/-H?)", in->name,
                              (unsigned long long)bytes, in->frame_bytes, fm->width, fm->height);
    if (trailing && !in->opt.keep_whole_frames)
        return cli_data_error("%s: size is not a whole number of %zu-byte frames (%dx%d): %llu whole frames and %llu bytes "
                              "left over; pass --keep-whole-frames to use the %llu whole frames",
                              in->name, in->frame_bytes, fm->width, fm->height, (unsigned long long)whole,
                              (unsigned long long)trailing, (unsigned long long)whole);
    if (trailing)
        cli_note("spikerecon: %s: %llu trailing bytes after %llu whole frames ignored", in->name,
                 (unsigned long long)trailing, (unsigned long long)whole);
    in->frames = (int64_t)whole;
    return CLI_OK;
}

int cli_input_open(cli_input *in, const char *path, const cli_stream_options *o) {
    const spkr_format *fm = &o->format;
    spkr_result r;
    struct stat st;
    memset(in, 0, sizeof(*in));
    in->opt = *o;
    in->frames = -1;
    in->is_stdin = !strcmp(path, "-");
    in->name = in->is_stdin ? "stdin" : path;
    r = spkr_format_frame_bytes(fm, &in->frame_bytes);
    if (r == SPKR_ERROR_BAD_DIMENSIONS) /* the sizes come from the flags: a usage error */
        return cli_usage_error("%s: %dx%d is not a valid frame size: with row tags, width and --row-tags must be "
                               "multiples of 8 (--row-tags is %d)",
                               in->name, fm->width, fm->height, fm->row_tag_bits);
    if (r != SPKR_OK)
        return cli_usage_error("%s: frame size %dx%d: %s", in->name, fm->width, fm->height, spkr_result_string(r));
    if (in->is_stdin) {
        in->f = stdin; /* read in order, never seeked: it may be a pipe */
        return CLI_OK;
    }
    errno = 0;
    in->f = fopen(path, "rb");
    if (!in->f) return cli_data_error("%s: cannot read: %s", path, strerror(errno ? errno : EIO));
    if (fstat(fileno(in->f), &st) != 0) {
        int e = errno;
        cli_input_close(in);
        return cli_data_error("%s: cannot read: %s", path, strerror(e));
    }
    if (S_ISDIR(st.st_mode)) {
        cli_input_close(in);
        return cli_data_error("%s: cannot read: %s", path, strerror(EISDIR));
    }
    if (S_ISREG(st.st_mode)) { /* its length is known: check it before any output */
        int status;
        in->regular = 1;
        if ((status = cli_check_size(in, (uint64_t)st.st_size)) != CLI_OK) {
            cli_input_close(in);
            return status;
        }
        in->limit = (uint64_t)in->frames * in->frame_bytes; /* a trailing partial frame is never read */
    }
    return CLI_OK;
}

/* Reads up to size bytes (fewer only at the end of the data). *status gets a
   data error after a failed or interrupted read. */
static size_t cli_read(cli_input *in, void *buf, size_t size, int *status) {
    size_t got = 0;
    while (got < size) {
        size_t n;
        errno = 0;
        n = fread((char *)buf + got, 1, size - got, in->f);
        got += n;
        if (got == size) break;
        if (cli_interrupted()) { *status = cli_data_error("%s: interrupted", in->name); break; }
        if (feof(in->f)) break;
        if (ferror(in->f)) {
            if (errno == EINTR) { clearerr(in->f); continue; } /* a signal that does not stop us */
            *status = cli_data_error("%s: cannot read: %s", in->name, strerror(errno ? errno : EIO));
            break;
        }
    }
    return got;
}

typedef struct cli_relay { spkr_frame_fn fn; void *user; int stopped; } cli_relay;
static int cli_relay_frame(void *user, const uint8_t *bits, int64_t index) {
    cli_relay *r = (cli_relay *)user;
    if (r->fn(r->user, bits, index)) r->stopped = 1;
    return r->stopped;
}

int cli_input_stream(cli_input *in, int64_t first, spkr_frame_fn on_frame, void *user) {
    spkr_decoder dec;
    spkr_decoder_desc dd;
    cli_relay relay;
    uint8_t *buf;
    uint64_t skip;
    int status = CLI_OK;
    spkr_result r;
    memset(&dd, 0, sizeof(dd));
    dd.format = in->opt.format;
    if ((r = spkr_decoder_init(&dec, &dd)) != SPKR_OK) return cli_data_error("%s: %s", in->name, spkr_result_string(r));
    buf = (uint8_t *)malloc(in->frame_bytes);
    if (!buf) {
        spkr_decoder_free(&dec);
        return cli_data_error("%s: out of memory", in->name);
    }
    relay.fn = on_frame;
    relay.user = user;
    relay.stopped = 0;
    skip = (uint64_t)(first > 0 ? first : 0) * in->frame_bytes;
    if (in->regular) { /* straight to the first frame wanted */
        if (skip > in->limit) skip = in->limit;
        if (cli_seek(in->f, skip) != 0) status = cli_data_error("%s: cannot seek: %s", in->name, strerror(errno));
        in->bytes = skip;
    } else { /* read and discard the frames before it */
        while (status == CLI_OK && in->bytes < skip) {
            size_t want = skip - in->bytes < in->frame_bytes ? (size_t)(skip - in->bytes) : in->frame_bytes;
            size_t n = cli_read(in, buf, want, &status);
            in->bytes += n;
            if (n < want) break;
        }
        if (in->bytes < skip && status == CLI_OK) in->ended = 1;
    }
    while (status == CLI_OK && !in->ended && !relay.stopped) {
        size_t want = in->frame_bytes, n, used = 0;
        if (in->regular) {
            if (in->bytes >= in->limit) { in->ended = 1; break; }
            if (in->limit - in->bytes < want) want = (size_t)(in->limit - in->bytes);
        }
        n = cli_read(in, buf, want, &status);
        in->bytes += n;
        if (n > 0 && (r = spkr_decoder_push(&dec, buf, n, cli_relay_frame, &relay, &used)) != SPKR_OK)
            status = cli_data_error("%s: %s", in->name, spkr_result_string(r));
        if (status == CLI_OK && n < want && !relay.stopped) in->ended = 1;
    }
    if (status == CLI_OK && in->ended && !in->regular) status = cli_check_size(in, in->bytes);
    if (status == CLI_OK && in->ended && in->regular && in->bytes < in->limit) /* the file shrank while read */
        status = cli_data_error("%s: the file ended after %llu of its %llu bytes (changed while read?)", in->name,
                                (unsigned long long)in->bytes, (unsigned long long)in->limit);
    free(buf);
    spkr_decoder_free(&dec);
    return status;
}

void cli_input_close(cli_input *in) {
    if (in->f && !in->is_stdin) fclose(in->f);
    in->f = NULL;
}

/* --- reconstruction options ------------------------------------------------------ */

void cli_recon_desc_default(spkr_recon_desc *d) { memset(d, 0, sizeof(*d)); }

const char cli_recon_flags_help[] =
    "  --method mahtf|stf|ltf|tfi|tfp   (default mahtf)\n"
    "  --preset fast|balanced|quality   speed-quality preset of stf/ltf/mahtf (default balanced)\n"
    "  --window L        TFP window (tfp), or the temporal window of stf/ltf/mahtf, in polls (41 / 40)\n"
    "  --tfi-m M         TFI spikes on each side (1), also of the filters' preliminary TFI\n"
    "  --search S        TFI search radius in polls, 1..32767 (40)\n"
    "  --stf-radius R --stf-sigma S --ltf-interval T --ltf-radius R --local-window N --block B\n"
    "  --ridge X --occlusion X (0 or negative: off) --interp bilinear|bicubic --prelim tfi|spikes\n"
    "  --no-shortcuts    no static-scene / small-motion shortcuts\n"
    "  --rate R          spikes per poll of white (default: estimated from the first frame's window)\n"
    "  --workers N       threads: 0 = one per core (default), 1 = none\n";

int cli_parse_recon_option(int argc, char **argv, int *i, spkr_recon_desc *rd, int *status) {
    const char *a = argv[*i], *val = *i + 1 < argc ? argv[*i + 1] : NULL;
    spkr_mahtf_desc *d = &rd->mahtf;
    double x = 0.0;
    int ok, v = 0;
    if (!strcmp(a, "--no-shortcuts")) { d->force_full = 1; return 1; }
    if (!val && (!strcmp(a, "--method") || !strcmp(a, "--preset") || !strcmp(a, "--interp") || !strcmp(a, "--prelim"))) {
        *status = cli_usage_error("%s needs a value", a);
        return 1;
    }
    if (!strcmp(a, "--method")) {
        ok = val && spkr_method_parse(val, &rd->method) == SPKR_OK;
        if (!ok) cli_usage_error("--method: '%s' is not one of mahtf, stf, ltf, tfi, tfp", val ? val : "");
    } else if (!strcmp(a, "--preset")) {
        ok = val && spkr_preset_parse(val, &rd->preset) == SPKR_OK;
        if (!ok) cli_usage_error("--preset: '%s' is not a valid choice (fast, balanced, quality)", val ? val : "");
    } else if (!strcmp(a, "--window")) {
        ok = cli_parse_int(a, val, 1, 65535, &v);
        rd->tfp.window = d->window = v;
    } else if (!strcmp(a, "--tfi-m")) ok = cli_parse_int(a, val, 1, 64, &rd->tfi.cycles);
    else if (!strcmp(a, "--search")) ok = cli_parse_int(a, val, 1, 32767, &rd->tfi.search);
    else if (!strcmp(a, "--stf-radius")) ok = cli_parse_int(a, val, 1, 64, &d->stf_radius);
    else if (!strcmp(a, "--ltf-interval")) ok = cli_parse_int(a, val, 1, 256, &d->ltf_interval);
    else if (!strcmp(a, "--ltf-radius")) ok = cli_parse_int(a, val, 1, 8, &d->ltf_radius);
    else if (!strcmp(a, "--local-window")) ok = cli_parse_int(a, val, 3, 255, &d->local_window);
    else if (!strcmp(a, "--block")) ok = cli_parse_int(a, val, 1, 256, &d->block);
    else if (!strcmp(a, "--workers")) ok = cli_parse_int(a, val, 0, 64, &rd->workers);
    else if (!strcmp(a, "--stf-sigma")) { ok = cli_parse_double(a, val, 0.05, 100, &x); d->stf_sigma = (float)x; }
    else if (!strcmp(a, "--ridge")) { ok = cli_parse_double(a, val, 1e-6, 1e6, &x); d->ridge = (float)x; }
    else if (!strcmp(a, "--occlusion")) { /* 0 or negative: no occlusion check (the library's 0 is its default, 3) */
        ok = cli_parse_double(a, val, -1, 1e6, &x);
        d->occlusion = x <= 0.0 ? -1.0f : (float)x;
    } else if (!strcmp(a, "--rate")) { ok = cli_parse_double(a, val, 1e-6, 1.0, &x); rd->white_rate = (float)x; }
    else if (!strcmp(a, "--interp")) {
        ok = val && (!strcmp(val, "bilinear") || !strcmp(val, "bicubic"));
        if (ok) d->interp = !strcmp(val, "bilinear") ? SPKR_INTERP_BILINEAR : SPKR_INTERP_BICUBIC;
        else cli_usage_error("--interp: '%s' is not a valid choice (bilinear, bicubic)", val ? val : "");
    } else if (!strcmp(a, "--prelim")) {
        ok = val && (!strcmp(val, "tfi") || !strcmp(val, "spikes"));
        if (ok) d->prelim = !strcmp(val, "tfi") ? SPKR_PRELIM_TFI : SPKR_PRELIM_SPIKES;
        else cli_usage_error("--prelim: '%s' is not a valid choice (tfi, spikes)", val ? val : "");
    } else return 0;
    (*i)++;
    if (!ok) *status = CLI_USAGE;
    return 1;
}

int cli_recon_error(const char *what, spkr_result r) {
    if (r == SPKR_ERROR_INVALID_ARGUMENT)
        return cli_usage_error("%s: these options do not fit together (%s)", what, spkr_result_string(r));
    return cli_data_error("%s: %s", what, spkr_result_string(r));
}
