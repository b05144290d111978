/* cli.c - shared helpers of the programs in examples/ (see cli.h): messages,
   signals, option values, output names and the input/output aliasing check,
   the checked output files, image files (reading with a bound; the codecs
   are in cli_image.c), the streaming reader of spike files, and the
   reconstruction flags. POSIX. */
#define _XOPEN_SOURCE 700 /* POSIX 2008 with realpath: fseeko, lstat, fsync, sigaction, clock_gettime */
#define _FILE_OFFSET_BITS 64    /* 64-bit off_t: files beyond 2 GB */
#include "cli.h"
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#ifndef O_CLOEXEC
#define O_CLOEXEC 0
#endif

const char *cli_program = "spikerecon";

/* --- messages and progress ---------------------------------------------- */

static int cli_progress_open; /* a progress line is on stderr without its newline */
int cli_quiet;

int cli_parse_quiet_option(const char *arg) {
    if (strcmp(arg, "-q") && strcmp(arg, "--quiet")) return 0;
    cli_quiet = 1;
    return 1;
}

/* stderr is a terminal: progress is redrawn in place, else written as lines */
static int cli_stderr_is_tty(void) {
    static int known, tty;
    if (!known) { tty = isatty(2); known = 1; }
    return tty;
}

static void cli_new_line(void) {
    if (cli_progress_open) fputc('\n', stderr);
    cli_progress_open = 0;
}

int cli_help_mode;

static int cli_error(int status, const char *fmt, va_list ap) {
    cli_new_line();
    if (!cli_help_mode) fprintf(stderr, "%s: ", cli_program); /* a usage asked for is not an error */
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
    if (cli_quiet) return;
    cli_new_line();
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputc('\n', stderr);
}
void cli_progress(const char *fmt, ...) {
    va_list ap;
    int tty = cli_stderr_is_tty();
    if (cli_quiet) return;
    if (tty) fputc('\r', stderr);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    if (tty) fputs("\033[K", stderr); /* the rest of a longer earlier line erased */
    else fputc('\n', stderr);
    fflush(stderr);
    cli_progress_open = tty;
}

void cli_progress_bar(cli_progress_state *p, const char *what, double done, int64_t total) {
    double now = cli_seconds(), elapsed = now - p->t0, rate = elapsed > 0 ? done / elapsed : 0.0;
    /* a bar redrawn 10 times a second on a terminal; elsewhere a line every 2 s, and the last one */
    double every = cli_stderr_is_tty() ? 0.1 : 2.0;
    int finished = done >= (double)total;
    if (cli_quiet || total < 1 || (!finished && p->shown && now - p->last < every) || (finished && p->finished)) return;
    p->last = now;
    p->shown = 1;
    p->finished = finished;
    if (cli_stderr_is_tty()) {
        char bar[21];
        int k, full = (int)(20.0 * done / (double)total);
        for (k = 0; k < 20; k++) bar[k] = k < full ? '#' : '.';
        bar[20] = 0;
        if (finished || rate <= 0) cli_progress("%s [%s] %3.0f%% %.0f/%lld, %.1f s", what, bar, 100.0 * done / (double)total, done,
                                                (long long)total, elapsed);
        else cli_progress("%s [%s] %3.0f%% %.0f/%lld, ETA %.0f s", what, bar, 100.0 * done / (double)total, done,
                          (long long)total, ((double)total - done) / rate);
    } else
        cli_progress("%s: %.0f / %lld %s (%.0f%%), %.2f %s/s%s", what, done, (long long)total, p->unit ? p->unit : "frames",
                     100.0 * done / (double)total, rate, p->unit ? p->unit : "frames", finished ? "" : ", running");
}
void cli_progress_end(void) { cli_new_line(); }

double cli_seconds(void) {
#if defined(CLOCK_MONOTONIC)
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) == 0) return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
#endif
    return (double)time(NULL);
}

/* --- signals ------------------------------------------------------------- */

static volatile sig_atomic_t cli_signal;
static void cli_on_signal(int sig) { cli_signal = sig; }

void cli_catch_signals(void) {
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    size_t i;
    for (i = 0; i < sizeof(sigs) / sizeof(sigs[0]); i++) {
        struct sigaction sa;
        memset(&sa, 0, sizeof(sa));
        sa.sa_handler = cli_on_signal;
        /* no SA_RESTART: a blocked read or write returns, and the command stops;
           SA_RESETHAND: a second signal is not caught, it kills */
        sa.sa_flags = SA_RESETHAND;
        sigemptyset(&sa.sa_mask);
        sigaction(sigs[i], &sa, NULL);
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

/* Decimal digits with an optional '-': the magnitude, or 0 when the text is
   anything else or the magnitude overflows 64 bits. */
static int cli_whole(const char *text, int allow_minus, uint64_t *magnitude, int *negative) {
    const char *p = text;
    uint64_t v = 0;
    *negative = 0;
    if (allow_minus && *p == '-') { *negative = 1; p++; }
    if (*p < '0' || *p > '9') return 0;
    for (; *p; p++) {
        unsigned d = (unsigned)(*p - '0');
        if (*p < '0' || *p > '9' || v > (UINT64_MAX - d) / 10u) return 0;
        v = v * 10u + d;
    }
    *magnitude = v;
    return 1;
}

int cli_parse_int64(const char *flag, const char *text, int64_t lo, int64_t hi, int64_t *out) {
    uint64_t m;
    int neg, ok;
    int64_t v = 0;
    if (!text) return cli_usage_error("%s needs a value", flag), 0;
    ok = cli_whole(text, lo < 0, &m, &neg) && (neg ? m <= (uint64_t)INT64_MAX + 1u : m <= (uint64_t)INT64_MAX);
    if (ok) v = neg ? (m == (uint64_t)INT64_MAX + 1u ? INT64_MIN : -(int64_t)m) : (int64_t)m;
    if (!ok || v < lo || v > hi)
        return cli_usage_error("%s: '%s' is not a whole number in [%lld, %lld]", flag, text, (long long)lo, (long long)hi), 0;
    *out = v;
    return 1;
}

int cli_parse_int(const char *flag, const char *text, long lo, long hi, int *out) {
    int64_t v;
    if (!cli_parse_int64(flag, text, lo, hi, &v)) return 0;
    *out = (int)v;
    return 1;
}

int cli_parse_u64(const char *flag, const char *text, uint64_t *out) {
    int neg;
    if (!text) return cli_usage_error("%s needs a value", flag), 0;
    if (!cli_whole(text, 0, out, &neg))
        return cli_usage_error("%s: '%s' is not a whole number in [0, %llu]", flag, text, (unsigned long long)UINT64_MAX), 0;
    return 1;
}

int cli_parse_double(const char *flag, const char *text, double lo, double hi, double *out) {
    char *end;
    double v;
    if (!text) return cli_usage_error("%s needs a value", flag), 0;
    errno = 0;
    v = strtod(text, &end);
    if (end == text || *end || errno || text[0] == ' ' || text[0] == '\t' || !(v >= lo && v <= hi))
        return cli_usage_error("%s: '%s' is not a number in [%g, %g]", flag, text, lo, hi), 0;
    *out = v;
    return 1;
}

int cli_parse_int_list(const char *flag, const char *text, int *out, int cap, long hi) {
    int n = 0, i;
    const char *p = text;
    if (!text || !*text) return cli_usage_error("%s needs a list like 10,20,30", flag), -1;
    while (*p) {
        char item[24];
        size_t len = strcspn(p, ",");
        uint64_t v = 0;
        int neg, ok = len > 0 && len < sizeof(item) && n < cap && (p[len] == '\0' || p[len + 1] != '\0');
        if (ok) {
            memcpy(item, p, len);
            item[len] = '\0';
            ok = cli_whole(item, 0, &v, &neg) && v <= (uint64_t)hi;
        }
        if (!ok)
            return cli_usage_error("%s: '%s' is not a list of at most %d whole numbers in [0, %ld]", flag, text, cap, hi), -1;
        for (i = 0; i < n; i++)
            if (out[i] == (int)v) return cli_usage_error("%s: %d is listed twice ('%s')", flag, (int)v, text), -1;
        out[n++] = (int)v;
        p += len;
        if (*p == ',') p++;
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

/* --- output names ---------------------------------------------------------------- */

/* The conversions of a pattern, or -1 when a % starts anything but %%, %d,
   %Nd or %0Nd (N of one or two digits, not starting with 0). The width and
   padding of the last conversion go to *width and *zero. */
static int cli_pattern_scan(const char *p, int *width, int *zero) {
    int n = 0;
    *width = 0;
    *zero = 0;
    for (; *p; p++) {
        int w = 0, digits = 0, z = 0;
        if (*p != '%') continue;
        if (p[1] == '%') { p++; continue; }
        if (p[1] == '0') { z = 1; p++; }
        while (p[1] >= '0' && p[1] <= '9' && digits < 3) {
            if (digits == 0 && p[1] == '0') return -1;
            w = w * 10 + (p[1] - '0');
            digits++;
            p++;
        }
        if (p[1] != 'd' || digits > 2) return -1;
        p++;
        n++;
        *width = w;
        *zero = z;
    }
    return n;
}

int cli_pattern_conversions(const char *pattern) {
    int w, z;
    return cli_pattern_scan(pattern, &w, &z);
}

int cli_name(char *out, size_t size, const char *pattern, int64_t index) {
    size_t n = 0;
    const char *p;
    int w, z, conversions;
    if (size == 0) return -1;
    if (index < 0) {
        size_t len = strlen(pattern);
        if (len >= size) return -1;
        memcpy(out, pattern, len + 1);
        return 0;
    }
    conversions = cli_pattern_scan(pattern, &w, &z);
    if (conversions < 0 || conversions > 1) return -1; /* invalid, or two polls in one name */
    for (p = pattern; *p; p++) {
        if (*p != '%') {
            if (n + 1 >= size) return -1;
            out[n++] = *p;
        } else if (p[1] == '%') {
            if (n + 1 >= size) return -1;
            out[n++] = '%';
            p++;
        } else { /* the conversion: index in decimal, padded to the width */
            char digits[24];
            int len = 0, pad;
            uint64_t v = (uint64_t)index;
            do { digits[len++] = (char)('0' + (int)(v % 10u)); v /= 10u; } while (v);
            for (pad = w - len; pad > 0; pad--) {
                if (n + 1 >= size) return -1;
                out[n++] = z ? '0' : ' ';
            }
            while (len > 0) {
                if (n + 1 >= size) return -1;
                out[n++] = digits[--len];
            }
            p++;
            while (*p != 'd') p++;
        }
    }
    out[n] = '\0';
    return 0;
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

/* The directory of a path ("." when it has no slash) into dir; returns the
   offset of its last component. */
static size_t cli_split(const char *path, char *dir, size_t size) {
    const char *slash = strrchr(path, '/');
    size_t len;
    if (!slash) {
        snprintf(dir, size, ".");
        return 0;
    }
    len = slash == path ? 1 : (size_t)(slash - path);
    if (len >= size) len = size - 1;
    memcpy(dir, path, len);
    dir[len] = '\0';
    return (size_t)(slash - path) + 1;
}

int cli_same_file(const char *a, const char *b) {
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* --- inputs and outputs checked before any work ---------------------------------- */

void cli_files_init(cli_files *f) {
    f->inputs = 0;
    f->outputs = 0;
}

void cli_files_input(cli_files *f, const char *what, const char *path) {
    if (!path || !strcmp(path, "-") || f->inputs >= (int)(sizeof(f->in) / sizeof(f->in[0]))) return;
    f->in[f->inputs].what = what;
    f->in[f->inputs].path = path;
    f->inputs++;
}

void cli_files_output(cli_files *f, const char *flag, const char *pattern, int64_t first, int64_t step, int64_t count) {
    if (f->outputs >= CLI_FILES_MAX) return;
    f->out[f->outputs].flag = flag;
    f->out[f->outputs].pattern = pattern;
    f->out[f->outputs].first = first;
    f->out[f->outputs].step = step;
    f->out[f->outputs].count = count;
    f->outputs++;
}

/* What a name would write: an existing file (kind 0: its device and inode,
   through links), a new entry of an existing directory (kind 1: the
   directory's, and a hash of the last component), or a name in a directory
   that does not exist (kind 2: a hash of the whole name). */
typedef struct cli_id {
    uint64_t dev, ino, hash;
    int kind, spec, regular;
    int64_t index;
} cli_id;

static uint64_t cli_hash(const char *s) { /* FNV-1a */
    uint64_t h = 14695981039346656037ull;
    for (; *s; s++) h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}

static void cli_identify(const char *name, cli_id *id) {
    struct stat st;
    char dir[CLI_PATH_MAX];
    size_t base;
    if (stat(name, &st) == 0 || lstat(name, &st) == 0) {
        id->kind = 0;
        id->dev = (uint64_t)st.st_dev;
        id->ino = (uint64_t)st.st_ino;
        id->hash = 0;
        id->regular = S_ISREG(st.st_mode);
        return;
    }
    base = cli_split(name, dir, sizeof(dir));
    id->regular = 0;
    if (stat(dir, &st) == 0) {
        id->kind = 1;
        id->dev = (uint64_t)st.st_dev;
        id->ino = (uint64_t)st.st_ino;
        id->hash = cli_hash(name + base);
    } else {
        id->kind = 2;
        id->dev = id->ino = 0;
        id->hash = cli_hash(name);
    }
}

static int cli_id_order(const void *pa, const void *pb) {
    const cli_id *a = (const cli_id *)pa, *b = (const cli_id *)pb;
    if (a->kind != b->kind) return a->kind < b->kind ? -1 : 1;
    if (a->dev != b->dev) return a->dev < b->dev ? -1 : 1;
    if (a->ino != b->ino) return a->ino < b->ino ? -1 : 1;
    if (a->hash != b->hash) return a->hash < b->hash ? -1 : 1;
    if (a->spec != b->spec) return a->spec < b->spec ? -1 : 1;
    return a->index < b->index ? -1 : a->index > b->index;
}

static int cli_is_char_device(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISCHR(st.st_mode);
}

static int cli_files_name(const cli_files *f, const cli_id *id, char *out) {
    return cli_name(out, CLI_PATH_MAX, f->out[id->spec].pattern, id->index);
}

int cli_files_check(const cli_files *f) {
    size_t total = 0, n = 0, k;
    cli_id *ids;
    int s, i, status = CLI_OK;
    char a[CLI_PATH_MAX], b[CLI_PATH_MAX];
    for (s = 0; s < f->outputs; s++) total += (size_t)f->out[s].count;
    ids = (cli_id *)malloc((total ? total : 1) * sizeof(cli_id));
    if (!ids) return cli_data_error("out of memory for the names of %zu outputs", total);
    for (s = 0; s < f->outputs && status == CLI_OK; s++) {
        int64_t c;
        if (!strcmp(f->out[s].pattern, "-")) continue; /* stdout */
        for (c = 0; c < f->out[s].count; c++) {
            cli_id *id = &ids[n];
            id->spec = s;
            id->index = f->out[s].first < 0 ? -1 : f->out[s].first + c * f->out[s].step;
            if (cli_files_name(f, id, a) != 0) {
                status = cli_usage_error("%s: the name is longer than %d bytes ('%s')", f->out[s].flag, CLI_PATH_MAX - 1,
                                         f->out[s].pattern);
                break;
            }
            cli_identify(a, id);
            n++;
            /* an output over an input: only a regular file can be replaced */
            for (i = 0; i < f->inputs && id->kind == 0 && id->regular; i++) {
                struct stat st;
                if (stat(f->in[i].path, &st) == 0 && (uint64_t)st.st_dev == id->dev && (uint64_t)st.st_ino == id->ino) {
                    status = cli_usage_error("%s: %s is %s; not replaced", f->out[s].flag, a, f->in[i].what);
                    break;
                }
            }
            if (status != CLI_OK) break;
        }
    }
    if (status == CLI_OK && n > 1) { /* two outputs that are the same file */
        qsort(ids, n, sizeof(cli_id), cli_id_order);
        for (k = 1; k < n && status == CLI_OK; k++) {
            const cli_id *p = &ids[k - 1], *q = &ids[k];
            char dir[CLI_PATH_MAX];
            int same;
            if (p->kind != q->kind || p->dev != q->dev || p->ino != q->ino || p->hash != q->hash) continue;
            cli_files_name(f, p, a);
            cli_files_name(f, q, b);
            if (p->kind == 0) same = 1;
            else if (p->kind == 1) same = !strcmp(a + cli_split(a, dir, sizeof(dir)), b + cli_split(b, dir, sizeof(dir)));
            else same = !strcmp(a, b);
            if (same) /* a character device (/dev/null) may take any number of outputs */
                if (p->kind != 0 || !cli_is_char_device(a))
                    status = cli_usage_error("%s: %s is the same file as %s %s; give different outputs", f->out[q->spec].flag, b,
                                             f->out[p->spec].flag, a);
        }
    }
    free(ids);
    return status;
}

/* --- checked output files ---------------------------------------------------------- */


/* The outputs of the run, in the order they were opened. */
typedef struct cli_entry {
    const char *pattern;        /* a copy kept by the run (see cli_keep) */
    int64_t index;              /* cli_name(pattern, index) is the name */
    char *target;               /* a symbolic link's target, renamed over instead of the name; or NULL */
    uint64_t id;                /* the temporary's name; 0 for an output written in place */
    int fd;                     /* still open, or -1 */
    int complete;               /* closed after a complete write */
} cli_entry;
static struct {
    cli_entry *e;
    long n, cap;
    char **kept;                /* the patterns of the entries */
    long kept_n;
} cli_run;
/* The camera's preview thread opens and commits its image while the
   recorder writes the recording: this lock guards cli_run and the state of
   the temporaries' names (cli_sys.temp_id). */
static pthread_mutex_t cli_run_lock = PTHREAD_MUTEX_INITIALIZER;

/* An output's entry: its descriptor now, and whether it was closed complete. */
static void cli_entry_update(long entry, int fd, int complete) {
    if (entry < 0) return;
    pthread_mutex_lock(&cli_run_lock);
    cli_run.e[entry].fd = fd;
    if (complete) cli_run.e[entry].complete = 1;
    pthread_mutex_unlock(&cli_run_lock);
}

static const char *cli_keep(const char *pattern) {
    long k;
    char **grown, *copy;
    for (k = 0; k < cli_run.kept_n; k++)
        if (!strcmp(cli_run.kept[k], pattern)) return cli_run.kept[k];
    grown = (char **)realloc(cli_run.kept, (size_t)(cli_run.kept_n + 1) * sizeof(char *));
    if (!grown) return NULL;
    cli_run.kept = grown;
    if (!(copy = (char *)malloc(strlen(pattern) + 1))) return NULL;
    strcpy(copy, pattern);
    return cli_run.kept[cli_run.kept_n++] = copy;
}

static long cli_register_locked(const char *pattern, int64_t index, char *target, uint64_t id, int fd) {
    cli_entry *e;
    const char *kept = cli_keep(pattern);
    if (!kept) return -1;
    if (cli_run.n == cli_run.cap) {
        long cap = cli_run.cap ? 2 * cli_run.cap : 16;
        cli_entry *grown = (cli_entry *)realloc(cli_run.e, (size_t)cap * sizeof(cli_entry));
        if (!grown) return -1;
        cli_run.e = grown;
        cli_run.cap = cap;
    }
    e = &cli_run.e[cli_run.n];
    e->pattern = kept;
    e->index = index;
    e->target = target;
    e->id = id;
    e->fd = fd;
    e->complete = 0;
    return cli_run.n++;
}
static long cli_register(const char *pattern, int64_t index, char *target, uint64_t id, int fd) {
    long entry;
    pthread_mutex_lock(&cli_run_lock);
    entry = cli_register_locked(pattern, index, target, id, fd);
    pthread_mutex_unlock(&cli_run_lock);
    return entry;
}
static uint64_t cli_temp_id(void) {
    uint64_t id;
    pthread_mutex_lock(&cli_run_lock);
    id = cli_sys.temp_id();
    pthread_mutex_unlock(&cli_run_lock);
    return id;
}

/* The temporary of a file: `.spikerecon-<id>.tmp` in the file's directory
   (a short name, so that a name of up to NAME_MAX bytes still works). */
static int cli_temp_path(char *out, size_t size, const char *file, uint64_t id) {
    char base[40];
    size_t len;
    cli_split(file, out, size);
    len = strlen(out);
    snprintf(base, sizeof(base), "/.spikerecon-%016llx.tmp", (unsigned long long)id);
    if (len + strlen(base) >= size) return -1;
    memcpy(out + len, base, strlen(base) + 1);
    return 0;
}

/* Names of temporaries: random, from /dev/urandom when it can be read. Their
   safety comes from O_EXCL, not from the randomness. */
static uint64_t cli_random(void) {
    static uint64_t state;
    static int seeded;
    uint64_t z;
    if (!seeded) {
        struct timespec ts;
        int fd = open("/dev/urandom", O_RDONLY | O_CLOEXEC);
        uint64_t extra = 0;
        if (fd >= 0) {
            if (read(fd, &extra, sizeof(extra)) != (ssize_t)sizeof(extra)) extra = 0;
            close(fd);
        }
        clock_gettime(CLOCK_REALTIME, &ts);
        state = extra ^ ((uint64_t)ts.tv_sec * 1000000007u) ^ (uint64_t)ts.tv_nsec ^ ((uint64_t)getpid() << 32);
        seeded = 1;
    }
    z = (state += 0x9E3779B97F4A7C15ull); /* splitmix64 */
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return (z ^ (z >> 31)) | 1u; /* never 0, which means "in place" */
}

static long cli_sys_write(int fd, const void *data, size_t size) { return (long)write(fd, data, size); }
cli_syscalls cli_sys = {cli_sys_write, fsync, close, rename, cli_random};

static int cli_out_fail(cli_out *o, const char *reason) {
    if (!o->failed) cli_data_error("%s: cannot write: %s", o->name, reason);
    o->failed = 1;
    if (o->fd > 1) close(o->fd); /* the failure is reported already */
    o->fd = -1;
    cli_entry_update(o->entry, -1, 0);
    return CLI_DATA;
}

int cli_out_open(cli_out *o, const char *pattern, int64_t index) {
    struct stat st;
    char tmp[CLI_PATH_MAX], *target = NULL;
    int fd = -1, attempt, replace = 0;
    uint64_t id = 0;
    mode_t mode = 0;
    o->fd = -1;
    o->direct = 0;
    o->failed = 0;
    o->entry = -1;
    o->used = 0;
    if (index < 0 && !strcmp(pattern, "-")) {
        snprintf(o->name, sizeof(o->name), "stdout");
        o->direct = 1;
        fd = 1;
    } else {
        if (cli_name(o->name, sizeof(o->name), pattern, index) != 0) {
            snprintf(o->name, sizeof(o->name), "%.80s...", pattern);
            return cli_out_fail(o, strerror(ENAMETOOLONG));
        }
        if (lstat(o->name, &st) == 0) {
            if (S_ISLNK(st.st_mode)) { /* what the link names decides */
                if (stat(o->name, &st) != 0)
                    return cli_out_fail(o, errno == ENOENT ? "a symbolic link to a missing file; not followed" : strerror(errno));
                if (S_ISREG(st.st_mode) && !(target = realpath(o->name, NULL))) return cli_out_fail(o, strerror(errno));
            }
            if (S_ISREG(st.st_mode)) { /* replaced as by mv: the directory's permission decides */
                replace = 1;
                mode = st.st_mode;
            } else if (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode)) o->direct = 1;
            else if (S_ISDIR(st.st_mode)) return cli_out_fail(o, strerror(EISDIR));
            else return cli_out_fail(o, S_ISBLK(st.st_mode) ? "a block device; not written" : "a socket; not written");
        } else if (errno != ENOENT) return cli_out_fail(o, strerror(errno));
        if (o->direct) { /* written as it is, never replaced */
            fd = open(o->name, O_WRONLY | O_NOCTTY | O_CLOEXEC);
            if (fd < 0) return cli_out_fail(o, strerror(errno));
            if (fstat(fd, &st) != 0 || !(S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode))) {
                close(fd);
                return cli_out_fail(o, "it changed while it was opened");
            }
        } else { /* a new temporary beside the file; an existing name (or link) is never opened */
            for (attempt = 0; attempt < 100; attempt++) {
                id = cli_temp_id();
                if (cli_temp_path(tmp, sizeof(tmp), target ? target : o->name, id) != 0) {
                    errno = ENAMETOOLONG;
                    break;
                }
                fd = open(tmp, O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
                if (fd >= 0 || errno != EEXIST) break;
            }
            if (fd < 0) {
                int e = errno;
                free(target);
                return cli_out_fail(o, strerror(e));
            }
            if (replace) (void)fchmod(fd, mode & 0777); /* the file keeps its permissions */
        }
    }
    o->fd = fd;
    if ((o->entry = cli_register(pattern, index, target, o->direct ? 0 : id, fd)) < 0) {
        if (!o->direct) unlink(tmp);
        free(target);
        return cli_out_fail(o, "out of memory");
    }
    return CLI_OK;
}

int cli_out_flush(cli_out *o) {
    size_t off = 0;
    if (o->failed) return CLI_DATA;
    if (o->fd < 0) return cli_out_fail(o, "written after it was closed");
    while (off < o->used) {
        long r = cli_sys.write(o->fd, o->buf + off, o->used - off);
        if (r > 0) off += (size_t)r;
        else if (r < 0 && errno == EINTR && !cli_interrupted()) continue;
        else return cli_out_fail(o, r == 0 ? "a write wrote nothing" : errno == EINTR ? "interrupted" : strerror(errno));
    }
    o->used = 0;
    return CLI_OK;
}

int cli_out_write(cli_out *o, const void *data, size_t size) {
    const unsigned char *p = (const unsigned char *)data;
    if (o->failed) return CLI_DATA;
    if (o->fd < 0) return cli_out_fail(o, "written after it was closed");
    while (size > 0) {
        size_t room = sizeof(o->buf) - o->used, take = size < room ? size : room;
        memcpy(o->buf + o->used, p, take);
        o->used += take;
        p += take;
        size -= take;
        if (o->used == sizeof(o->buf) && cli_out_flush(o) != CLI_OK) return CLI_DATA;
    }
    return CLI_OK;
}

int cli_out_close(cli_out *o) {
    int fd = o->fd;
    if (o->failed) return CLI_DATA;
    if (fd < 0) return cli_out_fail(o, "closed twice");
    if (cli_out_flush(o) != CLI_OK) return CLI_DATA;
    if (!o->direct && cli_sys.fsync(fd) != 0) return cli_out_fail(o, strerror(errno));
    o->fd = -1;
    cli_entry_update(o->entry, -1, 0);
    if (fd != 1 && cli_sys.close(fd) != 0) return cli_out_fail(o, strerror(errno));
    cli_entry_update(o->entry, -1, 1);
    return CLI_OK;
}

int cli_out_commit(cli_out *o) {
    char tmp[CLI_PATH_MAX];
    int renamed = 1, err = 0;
    cli_entry *e;
    if (o->failed) return CLI_DATA;
    if (o->entry < 0 || o->fd >= 0) return cli_out_fail(o, "committed before it was closed");
    pthread_mutex_lock(&cli_run_lock);
    e = &cli_run.e[o->entry];
    if (e->id) {
        const char *file = e->target ? e->target : o->name;
        cli_temp_path(tmp, sizeof(tmp), file, e->id);
        if (cli_sys.rename(tmp, file) != 0) {
            err = errno;
            renamed = 0;
            unlink(tmp);
        }
    }
    /* done with: cli_finish neither renames nor removes it (the last entry, as
       a preview replaced again and again is, leaves the list: it stays short) */
    free(e->target);
    e->target = NULL;
    e->id = 0;
    if (o->entry == cli_run.n - 1) cli_run.n--;
    pthread_mutex_unlock(&cli_run_lock);
    o->entry = -1;
    if (!renamed) {
        char reason[CLI_PATH_MAX + 64];
        snprintf(reason, sizeof(reason), "%s (renaming its temporary %s)", strerror(err), tmp);
        return cli_out_fail(o, reason);
    }
    return CLI_OK;
}

int cli_finish(int status) {
    long k = 0, n;
    char name[CLI_PATH_MAX], tmp[CLI_PATH_MAX];
    pthread_mutex_lock(&cli_run_lock); /* the list is read and emptied */
    n = cli_run.n;
    if (status == CLI_OK && cli_interrupted()) status = cli_data_error("interrupted");
    errno = 0;
    if (status == CLI_OK && (fflush(stdout) != 0 || ferror(stdout)))
        status = cli_data_error("stdout: cannot write: %s", strerror(errno ? errno : EIO));
    for (k = 0; k < n && status == CLI_OK; k++)
        if (!cli_run.e[k].complete) {
            cli_name(name, sizeof(name), cli_run.e[k].pattern, cli_run.e[k].index);
            status = cli_data_error("%s: cannot write: the output was not completed", name);
        }
    for (k = 0; k < n && status == CLI_OK; k++) { /* all is well: the temporaries become the files */
        cli_entry *e = &cli_run.e[k];
        const char *file = e->target ? e->target : name;
        if (!e->id) continue;
        cli_name(name, sizeof(name), e->pattern, e->index);
        cli_temp_path(tmp, sizeof(tmp), file, e->id);
        if (cli_sys.rename(tmp, file) != 0) {
            status = cli_data_error("%s: cannot write: %s (renaming its temporary %s)", name, strerror(errno), tmp);
            break; /* this one and the rest are removed below */
        }
    }
    for (; k < n; k++) { /* a failure: nothing of this run is left behind */
        cli_entry *e = &cli_run.e[k];
        if (e->fd > 1) close(e->fd);
        if (e->id) {
            cli_name(name, sizeof(name), e->pattern, e->index);
            if (cli_temp_path(tmp, sizeof(tmp), e->target ? e->target : name, e->id) == 0) unlink(tmp);
        }
    }
    for (k = 0; k < n; k++) free(cli_run.e[k].target);
    for (k = 0; k < cli_run.kept_n; k++) free(cli_run.kept[k]);
    free(cli_run.e);
    free(cli_run.kept);
    memset(&cli_run, 0, sizeof(cli_run));
    pthread_mutex_unlock(&cli_run_lock);
    return status;
}

/* --- image files --------------------------------------------------------------------- */

/* Reads until `want` bytes are in or the data ends; -1 with errno on an
   error or an interruption (EINTR). */
static long cli_read_fd(int fd, unsigned char *buf, size_t want) {
    size_t got = 0;
    while (got < want) {
        ssize_t r = read(fd, buf + got, want - got);
        if (r > 0) got += (size_t)r;
        else if (r == 0) break;
        else if (errno != EINTR || cli_interrupted()) return -1;
    }
    return (long)got;
}

float *cli_load_gray(const char *path, int *width, int *height, char *err, size_t err_size) {
    char why[400];
    struct stat st;
    cli_image_info info;
    unsigned char *buf = NULL;
    size_t got = 0, cap = CLI_IMAGE_HEAD, limit, used;
    long r;
    float *out = NULL;
    int fd = open(path, O_RDONLY | O_NOCTTY | O_CLOEXEC), regular = 0, too_large = 0;
    why[0] = '\0';
    if (fd < 0 || fstat(fd, &st) != 0) snprintf(why, sizeof(why), "%s", strerror(errno));
    else if (S_ISDIR(st.st_mode)) snprintf(why, sizeof(why), "%s", strerror(EISDIR));
    else if (!(buf = (unsigned char *)malloc(cap))) snprintf(why, sizeof(why), "out of memory");
    else if ((r = cli_read_fd(fd, buf, cap)) < 0) snprintf(why, sizeof(why), "%s", errno == EINTR ? "interrupted" : strerror(errno));
    else if (cli_image_probe(buf, got = (size_t)r, &info, why, sizeof(why)) == 0) {
        /* the bound: a PGM/PPM up to its pixels, a PNG up to one byte past the most it may take */
        limit = info.need ? info.need : info.max_bytes + 1;
        regular = S_ISREG(st.st_mode);
        /* a regular PNG file's size is known: one too large is not read at all */
        too_large = regular && !info.need && (uint64_t)st.st_size > (uint64_t)info.max_bytes;
        while (!too_large && got == cap && cap < limit) { /* the buffer is full and there may be more */
            size_t next = cap > limit / 2 ? limit : 2 * cap;
            unsigned char *grown;
            if (regular && (uint64_t)st.st_size < (uint64_t)next && (size_t)st.st_size >= cap) next = (size_t)st.st_size + 1;
            if (!(grown = (unsigned char *)realloc(buf, next))) { snprintf(why, sizeof(why), "out of memory"); break; }
            buf = grown;
            cap = next;
            if ((r = cli_read_fd(fd, buf + got, cap - got)) < 0) {
                snprintf(why, sizeof(why), "%s", errno == EINTR ? "interrupted" : strerror(errno));
                break;
            }
            got += (size_t)r;
        }
        if (!why[0] && !info.need && (too_large || got > info.max_bytes))
            snprintf(why, sizeof(why), "the file is larger than %zu bytes, the most a %dx%d PNG may take", info.max_bytes,
                     info.width, info.height);
        if (!why[0]) out = cli_image_decode(buf, got, width, height, &used, why, sizeof(why));
    }
    if (fd >= 0) close(fd);
    free(buf);
    if (!out) snprintf(err, err_size, "%s: cannot read image: %s", path, why[0] ? why : "unknown error");
    return out;
}

int cli_write_png(cli_out *o, const unsigned char *pixels, int width, int height, int channels) {
    size_t size = 0;
    unsigned char *png = cli_image_png(pixels, width, height, channels, &size);
    int status;
    if (!png) return cli_out_fail(o, "out of memory for the PNG");
    status = cli_out_write(o, png, size);
    free(png);
    return status == CLI_OK ? cli_out_close(o) : status;
}
/* --- frame outputs ------------------------------------------------------------ */

const char cli_frame_formats_help[] =
    "  -o NAME           the format by the extension: .png (8 bit; --depth 16: 16 bit), .pgm (P5, 8 or 16 bit),\n"
    "                    .pfm (float, spikes per poll), .y4m (gray video, --fps); - : y4m on stdout;\n"
    "                    no extension (/dev/null): png\n";

int cli_frame_is_video(const char *name) { return !strcmp(name, "-") || cli_has_suffix(name, ".y4m"); }

int cli_frame_out_init(cli_frame_out *f, const char *name, int depth, int width, int height, int fps) {
    const char *slash = strrchr(name, '/'), *dot = strrchr(slash ? slash + 1 : name, '.');
    memset(f, 0, sizeof(*f));
    f->depth = depth;
    f->width = width;
    f->height = height;
    f->fps = fps;
    if (cli_frame_is_video(name)) f->format = CLI_FRAME_Y4M;
    else if (!dot || cli_has_suffix(name, ".png")) f->format = CLI_FRAME_PNG;
    else if (cli_has_suffix(name, ".pgm")) f->format = CLI_FRAME_PGM;
    else if (cli_has_suffix(name, ".pfm")) f->format = CLI_FRAME_PFM;
    else
        return cli_usage_error("-o: '%s': the extension gives the format: .png, .pgm, .pfm or .y4m (- for y4m on stdout)", name);
    if (depth != 8 && (f->format == CLI_FRAME_PFM || f->format == CLI_FRAME_Y4M))
        return cli_usage_error("--depth %d: PNG and PGM only (PFM holds floats, Y4M 8-bit gray)", depth);
    /* bytes a pixel: a float of PFM, or the gray level (<= 4 * SPKR_MAX_PIXELS) */
    if (!(f->bytes = (unsigned char *)malloc((size_t)(f->format == CLI_FRAME_PFM ? 4 : depth / 8) * (size_t)width * (size_t)height)))
        return cli_data_error("-o: out of memory for a %dx%d frame", width, height);
    return CLI_OK;
}

int cli_frame_out_begin(cli_frame_out *f, cli_out *o) {
    char head[128];
    int len;
    if (f->format != CLI_FRAME_Y4M) return CLI_OK;
    len = snprintf(head, sizeof(head), "YUV4MPEG2 W%d H%d F%d:1 Ip A1:1 Cmono\n", f->width, f->height, f->fps);
    return cli_out_write(o, head, (size_t)len);
}

/* rate / white as a 16-bit gray level, rounded and clamped: spkr_rate_to_gray's rule with 65535 for 255. */
static uint16_t cli_gray16(float rate, float white_rate) {
    /* a zero, negative or NaN white rate would divide by nothing: 1 spike per poll, as spkr_rate_to_gray */
    float g = rate * (65535.0f / (white_rate > 1e-6f ? white_rate : 1.0f)) + 0.5f;
    return (uint16_t)(g >= 65535.0f ? 65535 : g > 0.0f ? (int)g : 0); /* NaN compares false: 0 */
}

int cli_frame_out_write(cli_frame_out *f, cli_out *o, const float *rate, float white_rate) {
    size_t n = (size_t)f->width * (size_t)f->height, k;
    unsigned char *b = f->bytes;
    char head[64];
    int len, status;
    if (f->format == CLI_FRAME_PFM) {
        int x, y;
        len = snprintf(head, sizeof(head), "Pf\n%d %d\n-1.0\n", f->width, f->height);
        for (y = 0; y < f->height; y++) /* the bottom row first */
            for (x = 0; x < f->width; x++) {
                uint32_t v;
                unsigned char *p = b + 4 * ((size_t)(f->height - 1 - y) * f->width + x);
                memcpy(&v, &rate[(size_t)y * f->width + x], 4);
                p[0] = (unsigned char)v; p[1] = (unsigned char)(v >> 8); p[2] = (unsigned char)(v >> 16); p[3] = (unsigned char)(v >> 24);
            }
        if ((status = cli_out_write(o, head, (size_t)len)) != CLI_OK || (status = cli_out_write(o, b, 4 * n)) != CLI_OK) return status;
        return cli_out_close(o);
    }
    if (f->depth == 16) {
        uint16_t *s = (uint16_t *)(void *)b; /* PNG: the samples; PGM: their big-endian bytes, in place */
        for (k = 0; k < n; k++) s[k] = cli_gray16(rate[k], white_rate);
        if (f->format == CLI_FRAME_PNG) {
            size_t size = 0;
            unsigned char *png = cli_image_png16(s, f->width, f->height, &size);
            if (!png) return cli_data_error("%s: cannot write: out of memory for the PNG", o->name);
            status = cli_out_write(o, png, size);
            free(png);
            return status == CLI_OK ? cli_out_close(o) : status;
        }
        for (k = 0; k < n; k++) {
            uint16_t v = s[k];
            b[2 * k] = (unsigned char)(v >> 8);
            b[2 * k + 1] = (unsigned char)v;
        }
    } else
        spkr_rate_to_gray(rate, n, white_rate, b);
    switch (f->format) {
    case CLI_FRAME_Y4M:
        if ((status = cli_out_write(o, "FRAME\n", 6)) != CLI_OK) return status;
        return cli_out_write(o, b, n);
    case CLI_FRAME_PGM:
        len = snprintf(head, sizeof(head), "P5\n%d %d\n%d\n", f->width, f->height, f->depth == 16 ? 65535 : 255);
        if ((status = cli_out_write(o, head, (size_t)len)) != CLI_OK ||
            (status = cli_out_write(o, b, n * (size_t)(f->depth / 8))) != CLI_OK)
            return status;
        return cli_out_close(o);
    default:
        return cli_write_png(o, b, f->width, f->height, 1);
    }
}

void cli_frame_out_free(cli_frame_out *f) {
    free(f->bytes);
    f->bytes = NULL;
}

/* --- stream options ---------------------------------------------------------- */

void cli_stream_options_default(cli_stream_options *o) {
    memset(o, 0, sizeof(*o));
    o->format.width = 400;
    o->format.height = 250;
    o->format.orientation = SPKR_ORIENT_FLIP_VERTICAL;
    o->max_frames = CLI_DEFAULT_MAX_FRAMES;
}

const char cli_stream_flags_help[] =
    "  -W, -H            frame size, 1..16384 each, W*H a multiple of 8 of at most 67108864 (400 x 250)\n"
    "  --flip vertical|none|rot180   how the rows are stored (vertical: the PKU layout)\n"
    "  --row-tags BITS   tag bits after each row, 0..4096 (0)\n"
    "  --keep-whole-frames   use the whole frames of a stream that ends inside a frame\n"
    "  --max-frames N    frames of a stream read at most, 1..2147483647 (16777216); a longer stream is an error\n";

int cli_parse_stream_option(int argc, char **argv, int *i, cli_stream_options *o, int *status) {
    const char *a = argv[*i], *val = *i + 1 < argc ? argv[*i + 1] : NULL;
    int ok = 1;
    if (!strcmp(a, "-W") || !strcmp(a, "-H")) o->size_given = 1;
    if (!strcmp(a, "-W")) ok = cli_parse_int("-W", val, 1, 16384, &o->format.width);
    else if (!strcmp(a, "-H")) ok = cli_parse_int("-H", val, 1, 16384, &o->format.height);
    else if (!strcmp(a, "--flip")) ok = cli_parse_flip(val, &o->format.orientation);
    else if (!strcmp(a, "--row-tags")) ok = cli_parse_int("--row-tags", val, 0, 4096, &o->format.row_tag_bits);
    else if (!strcmp(a, "--max-frames")) ok = cli_parse_int64("--max-frames", val, 1, CLI_MAX_POLL, &o->max_frames);
    else if (!strcmp(a, "--keep-whole-frames")) { o->keep_whole_frames = 1; return 1; }
    else return 0;
    (*i)++;
    if (!ok) *status = CLI_USAGE;
    return 1;
}

/* --- the streaming reader ------------------------------------------------------ */

static int cli_seek(FILE *f, uint64_t offset) {
    if ((uint64_t)(off_t)offset != offset || (off_t)offset < 0) { errno = EOVERFLOW; return -1; }
    return fseeko(f, (off_t)offset, SEEK_SET);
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
        if (cli_interrupted()) { *status = cli_data_error("%s: interrupted", in->name); break; }
        errno = 0;
        n = fread((char *)buf + got, 1, size - got, in->f);
        got += n;
        if (got == size) break;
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
        if (in->bytes >= (uint64_t)in->opt.max_frames * in->frame_bytes) { /* --max-frames read: does more follow? */
            if (in->regular || cli_read(in, buf, 1, &status) > 0) status = cli_input_too_long(in);
            else if (status == CLI_OK) in->ended = 1;
            break;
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

int cli_input_too_long(const cli_input *in) {
    return cli_data_error("%s: more than %lld frames (--max-frames %lld); not read further (give a larger --max-frames)",
                          in->name, (long long)in->opt.max_frames, (long long)in->opt.max_frames);
}

void cli_input_close(cli_input *in) {
    if (in->f && !in->is_stdin) fclose(in->f);
    in->f = NULL;
}

/* --- reconstruction options ------------------------------------------------------ */

void cli_recon_desc_default(spkr_recon_desc *d) { memset(d, 0, sizeof(*d)); }

#define CLI_STRING(x) #x
#define CLI_NUMBER(macro) CLI_STRING(macro) /* the value of a macro, as text */
const char cli_recon_flags_help[] =
    "  --method mahtf|stf|ltf|tfi|tfp   (default mahtf)\n"
    "  --preset fast|balanced|quality   speed-quality preset of stf/ltf/mahtf (default balanced)\n"
    "  --window L        TFP window (tfp), or the temporal window of stf/ltf/mahtf, in polls (41 / 40)\n"
    "  --tfi-m M         TFI spikes on each side (1), also of the filters' preliminary TFI\n"
    "  --search S        TFI search radius in polls, 1..32767 (40)\n"
    "  --stf-radius R (1.." CLI_NUMBER(SPKR_MAHTF_MAX_STF_RADIUS) ") --stf-sigma S --ltf-interval T (1.."
    CLI_NUMBER(SPKR_MAHTF_MAX_LTF_INTERVAL) ") --ltf-radius R (1.." CLI_NUMBER(SPKR_MAHTF_MAX_LTF_RADIUS) "):\n"
    "                    the filters reach T x R + stf-radius polls each side, at most " CLI_NUMBER(SPKR_MAHTF_MAX_REACH) "\n"
    "  --local-window N (3.." CLI_NUMBER(SPKR_MAHTF_MAX_LOCAL_WINDOW) ") --block B (1.." CLI_NUMBER(SPKR_MAHTF_MAX_BLOCK) ")\n"
    "  --ridge X --occlusion X (0 or negative: off) --interp bilinear|bicubic --prelim tfi|spikes\n"
    "  --denoise X       strength of mahtf's denoising stage (1, off in fast; 0 or negative: off)\n"
    "  --no-shortcuts    no static-scene shortcut, no refinement test (always refine)\n"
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
    /* the filters' bounds are the library's (spkr_recon_init also bounds their reach) */
    else if (!strcmp(a, "--stf-radius")) ok = cli_parse_int(a, val, 1, SPKR_MAHTF_MAX_STF_RADIUS, &d->stf_radius);
    else if (!strcmp(a, "--ltf-interval")) ok = cli_parse_int(a, val, 1, SPKR_MAHTF_MAX_LTF_INTERVAL, &d->ltf_interval);
    else if (!strcmp(a, "--ltf-radius")) ok = cli_parse_int(a, val, 1, SPKR_MAHTF_MAX_LTF_RADIUS, &d->ltf_radius);
    else if (!strcmp(a, "--local-window")) ok = cli_parse_int(a, val, 3, SPKR_MAHTF_MAX_LOCAL_WINDOW, &d->local_window);
    else if (!strcmp(a, "--block")) ok = cli_parse_int(a, val, 1, SPKR_MAHTF_MAX_BLOCK, &d->block);
    else if (!strcmp(a, "--workers")) ok = cli_parse_int(a, val, 0, 64, &rd->workers);
    else if (!strcmp(a, "--stf-sigma")) { ok = cli_parse_double(a, val, 0.05, 100, &x); d->stf_sigma = (float)x; }
    else if (!strcmp(a, "--ridge")) { ok = cli_parse_double(a, val, 1e-6, 1e6, &x); d->ridge = (float)x; }
    else if (!strcmp(a, "--denoise")) { /* 0 or negative: no denoising stage (the library's 0 is its default, 1) */
        ok = cli_parse_double(a, val, -1, 1e6, &x);
        d->denoise = x <= 0.0 ? -1.0f : (float)x;
    }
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
    if (r == SPKR_ERROR_INVALID_ARGUMENT) /* the library's bounds of the reconstruction flags, checked before any work */
        return cli_usage_error("%s: the reconstruction flags are beyond the library's bounds or do not fit together: the "
                               "filters reach --ltf-interval x --ltf-radius + --stf-radius polls each side, at most %d (%s)",
                               what, SPKR_MAHTF_MAX_REACH, spkr_result_string(r));
    return cli_data_error("%s: %s", what, spkr_result_string(r));
}
