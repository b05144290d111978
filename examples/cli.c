/* cli.c - shared helpers of the programs in examples/ (see cli.h): messages,
   signals, option values, the option tables' parser and usage printer,
   output names and the input/output aliasing check, the checked output
   files, image files (reading with a bound; the codecs are in cli_image.c),
   the frame outputs and their options, the streaming reader of spike files
   and its options, and the reconstruction options. POSIX. */
#define _XOPEN_SOURCE 700 /* POSIX 2008 with realpath: fseeko, lstat, fsync, sigaction, clock_gettime */
#define _FILE_OFFSET_BITS 64    /* 64-bit off_t: files beyond 2 GB */
#include "cli.h"
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stddef.h>
#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#ifndef O_CLOEXEC
#define O_CLOEXEC 0
#endif

const char *cli_program = "spikerecon";

/* --- messages and progress ---------------------------------------------- */

static int cli_progress_open; /* a progress line is on stderr without its newline */
int cli_quiet;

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

static int cli_error(int status, const char *fmt, va_list ap) {
    cli_new_line();
    fprintf(stderr, "%s: ", cli_program);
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

/* --- jobs on worker processes (cli_run_jobs) -------------------------------- */

/* All `size` bytes of buf through fd; 0 on any failure (EINTR retried). */
static int cli_pipe_write(int fd, const void *buf, size_t size) {
    const char *p = (const char *)buf;
    while (size > 0) {
        ssize_t n = write(fd, p, size);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return 0;
        p += n;
        size -= (size_t)n;
    }
    return 1;
}
/* One record of `size` bytes from fd: 1, 0 at the end of the pipe, -1 on a
   failure or a part of a record. */
static int cli_pipe_read(int fd, void *buf, size_t size) {
    ssize_t n;
    do n = read(fd, buf, size); while (n < 0 && errno == EINTR);
    return n == 0 ? 0 : (n == (ssize_t)size ? 1 : -1);
}

/* A job's result, aligned for any type the caller keeps in it. */
typedef union cli_job_result {
    long double ld;
    double d;
    void *p;
    unsigned char bytes[PIPE_BUF];
} cli_job_result;

/* A worker: the next job number from `tickets`, its result (after the job
   number) to `results`, until the tickets end. */
static void cli_job_worker(int tickets, int results, size_t result_size, cli_job_run run, void *ctx) {
    static cli_job_result result;
    unsigned char record[PIPE_BUF];
    int job, got;
    while ((got = cli_pipe_read(tickets, &job, sizeof(job))) == 1 && !cli_interrupted()) {
        memset(result.bytes, 0, result_size);
        run(ctx, job, result.bytes);
        memcpy(record, &job, sizeof(job));
        memcpy(record + sizeof(job), result.bytes, result_size);
        if (!cli_pipe_write(results, record, sizeof(job) + result_size)) _exit(3);
    }
    _exit(got < 0 ? 3 : 0);
}

int cli_run_jobs(int count, int workers, size_t result_size, cli_job_run run, cli_job_done done, void *ctx,
                 const char *what) {
    static cli_job_result result;
    unsigned char record[PIPE_BUF];
    int tickets[2], results[2], w, started = 0, handed = 0, received = 0, status = CLI_OK, job, got;
    pid_t pids[CLI_MAX_JOBS];
    struct sigaction ignore, old_pipe;
    if (result_size + sizeof(int) > PIPE_BUF) return cli_data_error("%s: a job's result is too big for a pipe", what);
    if (workers > count) workers = count;
    if (workers > CLI_MAX_JOBS) workers = CLI_MAX_JOBS;
    if (workers <= 1) {
        for (job = 0; job < count && !cli_interrupted(); job++) {
            memset(result.bytes, 0, result_size);
            run(ctx, job, result.bytes);
            done(ctx, job, result.bytes);
        }
        return CLI_OK;
    }
    if (pipe(tickets) != 0) return cli_data_error("%s: cannot make a pipe: %s", what, strerror(errno));
    if (pipe(results) != 0) {
        close(tickets[0]);
        close(tickets[1]);
        return cli_data_error("%s: cannot make a pipe: %s", what, strerror(errno));
    }
    /* a worker that died leaves the ticket pipe without a reader: an error from write, not SIGPIPE */
    memset(&ignore, 0, sizeof(ignore));
    ignore.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &ignore, &old_pipe);
    fflush(stdout);
    fflush(stderr);
    for (w = 0; w < workers; w++) {
        pid_t pid = fork();
        if (pid < 0) { status = cli_data_error("%s: cannot start a worker process: %s", what, strerror(errno)); break; }
        if (pid == 0) {
            sigaction(SIGPIPE, &old_pipe, NULL);
            close(tickets[1]);
            close(results[0]);
            cli_job_worker(tickets[0], results[1], result_size, run, ctx);
        }
        pids[started++] = pid;
    }
    close(tickets[0]);
    close(results[1]);
    /* one job for each worker, then one more for each result that comes back */
    for (w = 0; w < started && handed < count && status == CLI_OK; w++, handed++)
        if (!cli_pipe_write(tickets[1], &handed, sizeof(handed))) status = cli_data_error("%s: a worker process is gone", what);
    if (handed == count || status != CLI_OK) { close(tickets[1]); tickets[1] = -1; }
    while ((got = cli_pipe_read(results[0], record, sizeof(int) + result_size)) == 1) {
        memcpy(&job, record, sizeof(job));
        if (job < 0 || job >= handed) { status = cli_data_error("%s: a worker sent a broken result", what); break; }
        memcpy(result.bytes, record + sizeof(job), result_size);
        done(ctx, job, result.bytes);
        received++;
        if (tickets[1] >= 0 && handed < count && !cli_interrupted()) {
            if (!cli_pipe_write(tickets[1], &handed, sizeof(handed))) status = cli_data_error("%s: a worker process is gone", what);
            else handed++;
        }
        if (tickets[1] >= 0 && (handed == count || cli_interrupted() || status != CLI_OK)) {
            close(tickets[1]);
            tickets[1] = -1;
        }
    }
    if (got < 0 && status == CLI_OK) status = cli_data_error("%s: a worker sent a broken result", what);
    if (tickets[1] >= 0) close(tickets[1]);
    close(results[0]);
    for (w = 0; w < started; w++) {
        int st;
        while (waitpid(pids[w], &st, 0) < 0 && errno == EINTR) {}
        if (status == CLI_OK && !(WIFEXITED(st) && WEXITSTATUS(st) == 0) && !cli_interrupted())
            status = cli_data_error("%s: worker process %d failed", what, w + 1);
    }
    sigaction(SIGPIPE, &old_pipe, NULL);
    if (status == CLI_OK && received != handed && !cli_interrupted())
        status = cli_data_error("%s: %d jobs got no result", what, handed - received);
    return status;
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

/* --- command-line options, described once (cli.h) -------------------------- */

static int cli_set_quiet(const cli_option *opt, const char *value, void *target) {
    (void)opt, (void)value, (void)target;
    cli_quiet = 1;
    return 1;
}

static const cli_option cli_common_options[] = {
    {"--quiet", "-q", NULL, "no progress, no notes (errors are still printed)", CLI_OPT_CALL, 0, 0, 0, NULL, cli_set_quiet},
    {"--help", "-h", NULL, "this usage on stdout", CLI_OPT_HELP, 0, 0, 0, NULL, NULL},
    {"--version", NULL, NULL, "the version on stdout", CLI_OPT_VERSION, 0, 0, 0, NULL, NULL},
};
const cli_group cli_common_group = {"every command", cli_common_options, CLI_COUNT(cli_common_options)};

int cli_option_takes_value(const cli_option *o) { return o->value != NULL || o->kind == CLI_OPT_CHOICE; }

static const cli_option *cli_group_find(const cli_group *g, const char *arg) {
    int k;
    for (k = 0; k < g->count; k++)
        if (!strcmp(arg, g->options[k].name) || (g->options[k].alias && !strcmp(arg, g->options[k].alias)))
            return &g->options[k];
    return NULL;
}

/* The option named arg and the index of its group (CLI_MAX_GROUPS: the common one). */
static const cli_option *cli_command_find(const cli_command *c, const char *arg, int *group) {
    const cli_option *o;
    int g;
    for (g = 0; g < CLI_MAX_GROUPS && c->groups[g]; g++)
        if ((o = cli_group_find(c->groups[g], arg))) { *group = g; return o; }
    *group = CLI_MAX_GROUPS;
    return cli_group_find(&cli_common_group, arg);
}

const cli_option *cli_find_option(const cli_command *c, const char *arg) {
    int g;
    return cli_command_find(c, arg, &g);
}

/* "a, b or c" style lists of the choices, for messages and placeholders */
static void cli_choice_list(const cli_choice *ch, const char *between, const char *last, char *out, size_t size) {
    size_t n = 0;
    int k, count = 0;
    out[0] = '\0';
    while (ch[count].name) count++;
    for (k = 0; k < count && n < size; k++)
        n += (size_t)snprintf(out + n, size - n, "%s%s", k == 0 ? "" : k == count - 1 ? last : between, ch[k].name);
}

/* Parses one option's value (NULL for an option without one) into target. 1, or 0 after a usage error. */
static int cli_option_apply(const cli_option *o, const char *value, void *target) {
    void *dest = target ? (char *)target + o->offset : NULL; /* the common options have no target */
    double x;
    int k;
    if (cli_option_takes_value(o) && !value) return cli_usage_error("%s needs a value", o->name), 0;
    switch (o->kind) {
    case CLI_OPT_FLAG: *(int *)dest = 1; return 1;
    case CLI_OPT_INT: return cli_parse_int(o->name, value, (long)o->lo, (long)o->hi, (int *)dest);
    case CLI_OPT_INT64: return cli_parse_int64(o->name, value, (int64_t)o->lo, (int64_t)o->hi, (int64_t *)dest);
    case CLI_OPT_U64: return cli_parse_u64(o->name, value, (uint64_t *)dest);
    case CLI_OPT_DOUBLE: return cli_parse_double(o->name, value, o->lo, o->hi, (double *)dest);
    case CLI_OPT_FLOAT:
        if (!cli_parse_double(o->name, value, o->lo, o->hi, &x)) return 0;
        *(float *)dest = (float)x;
        return 1;
    case CLI_OPT_STRING: *(const char **)dest = value; return 1;
    case CLI_OPT_CHOICE: {
        char names[256];
        int count = 0;
        for (k = 0; o->choices[k].name; k++)
            if (!strcmp(value, o->choices[k].name)) { *(int *)dest = o->choices[k].value; return 1; } /* an int or an enum */
        while (o->choices[count].name) count++;
        cli_choice_list(o->choices, ", ", count == 2 ? " or " : ", ", names, sizeof(names));
        return cli_usage_error("%s: '%s' is not %s%s", o->name, value, count == 2 ? "" : "one of ", names), 0;
    }
    case CLI_OPT_CALL: return o->handler(o, value, target);
    default: return 0; /* --help, --version: cli_parse */
    }
}

int cli_option_set(const cli_group *g, const char *name, const char *value, void *target) {
    const cli_option *o = cli_group_find(g, name);
    return o ? cli_option_apply(o, value, target) : (cli_usage_error("unknown option '%s'", name), 0);
}

int cli_parse(const cli_command *c, int argc, char **argv, void *const *targets, void *user, int *status) {
    int i, g;
    *status = CLI_USAGE;
    for (i = 0; i < argc; i++) {
        const char *a = argv[i];
        const cli_option *o;
        if (a[0] != '-' || !a[1]) { /* an argument, not an option ("-" is stdin or stdout) */
            if (!c->positional) return cli_usage_error("%s: unexpected argument '%s'", c->name, a), 0;
            if (!c->positional(user, a)) return 0;
            continue;
        }
        if (!(o = cli_command_find(c, a, &g)))
            return cli_usage_error("%s: unknown option '%s' (spikerecon %s --help lists them)", c->name, a, c->name), 0;
        if (o->kind == CLI_OPT_HELP) { cli_usage_print(stdout, c); *status = CLI_OK; return 0; }
        if (o->kind == CLI_OPT_VERSION) { printf("spikerecon %s\n", spkr_version()); *status = CLI_OK; return 0; }
        if (!cli_option_apply(o, cli_option_takes_value(o) && i + 1 < argc ? argv[i + 1] : NULL,
                              g < CLI_MAX_GROUPS ? targets[g] : NULL))
            return 0;
        if (cli_option_takes_value(o)) i++;
    }
    *status = CLI_OK;
    return 1;
}

int cli_only_one(const char *command, const char *what, const char **slot, const char *arg) {
    if (*slot) return cli_usage_error("%s: one %s only ('%s' and '%s')", command, what, *slot, arg), 0;
    *slot = arg;
    return 1;
}

/* A bound in the usage: whole numbers as such, others as %g */
static int cli_bound_text(char *out, size_t size, double v) {
    return v == (double)(long long)v && v > -1e15 && v < 1e15 ? snprintf(out, size, "%lld", (long long)v)
                                                             : snprintf(out, size, "%g", v);
}

static void cli_option_usage(FILE *f, const cli_option *o) {
    char names[256];
    int width = fprintf(f, "  %s%s%s", o->alias ? o->alias : "", o->alias ? ", " : "", o->name);
    if (cli_option_takes_value(o)) {
        if (!o->value) cli_choice_list(o->choices, "|", "|", names, sizeof(names));
        width += fprintf(f, " %s", o->value ? o->value : names);
    }
    if (width >= 26) width = fprintf(f, "\n") - 1; /* a long name and value: the help on a line of its own */
    fprintf(f, "%*s%s", 27 - width, "", o->help); /* the help from column 27 */
    if (o->lo != 0.0 || o->hi != 0.0) {
        char lo[32], hi[32];
        cli_bound_text(lo, sizeof(lo), o->lo);
        cli_bound_text(hi, sizeof(hi), o->hi);
        fprintf(f, " [%s..%s]", lo, hi);
    }
    fputc('\n', f);
}

static void cli_group_usage(FILE *f, const cli_group *g) {
    int k;
    fprintf(f, "%s:\n", g->title);
    for (k = 0; k < g->count; k++) cli_option_usage(f, &g->options[k]);
}

void cli_usage_print(FILE *f, const cli_command *c) {
    const char *line = c->synopsis;
    int g, k;
    for (k = 0; *line; k++) {
        size_t len = strcspn(line, "\n");
        fprintf(f, "%s spikerecon %s %.*s\n", k == 0 ? "usage:" : "      ", c->name, (int)len, line);
        line += len;
        if (*line) line++;
    }
    fprintf(f, "%s\n", c->about);
    for (g = 0; g < CLI_MAX_GROUPS && c->groups[g]; g++) cli_group_usage(f, c->groups[g]);
    cli_group_usage(f, &cli_common_group);
    if (c->notes) fputs(c->notes, f);
}

int cli_usage(const cli_command *c) {
    cli_new_line();
    fprintf(stderr, "%s: ", cli_program); /* the first line is the message, the rest the whole usage */
    cli_usage_print(stderr, c);
    return CLI_USAGE;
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

void cli_output_options_default(cli_output_options *o) {
    memset(o, 0, sizeof(*o));
    o->depth = 8;
    o->fps = 25;
}

static const cli_choice cli_depth_choices[] = {{"8", 8}, {"16", 16}, {NULL, 0}};
static const cli_choice cli_number_choices[] = {{"poll", 0}, {"seq", 1}, {NULL, 0}};
static const cli_option cli_output_options_rows[] = {
    {"-o", NULL, "OUT", "the image, pattern or video written (formats below)", CLI_OPT_STRING,
     offsetof(cli_output_options, out), 0, 0, NULL, NULL},
    {"--depth", NULL, NULL, "bits of a gray level of .png and .pgm (8)",
     CLI_OPT_CHOICE, offsetof(cli_output_options, depth), 0, 0, cli_depth_choices, NULL},
    {"--number", NULL, NULL, "%d of an image name takes the poll (default), or 0, 1, 2, ... in order (seq)", CLI_OPT_CHOICE,
     offsetof(cli_output_options, number_seq), 0, 0, cli_number_choices, NULL},
    {"--fps", NULL, "N", "frame rate written in a .y4m header (25)", CLI_OPT_INT, offsetof(cli_output_options, fps), 1,
     1000000, NULL, NULL},
};
const cli_group cli_output_group = {"output", cli_output_options_rows, CLI_COUNT(cli_output_options_rows)};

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

/* -W and -H: also says the size was given (a data set's config.yaml no longer sets it) */
static int cli_parse_size(const cli_option *opt, const char *value, void *target) {
    cli_stream_options *o = (cli_stream_options *)target;
    o->size_given = 1;
    return cli_parse_int(opt->name, value, (long)opt->lo, (long)opt->hi, (int *)(void *)((char *)target + opt->offset));
}

const cli_choice cli_flip_choices[] = {
    {"vertical", SPKR_ORIENT_FLIP_VERTICAL}, {"none", SPKR_ORIENT_NONE}, {"rot180", SPKR_ORIENT_ROTATE_180}, {NULL, 0}};

static const cli_option cli_stream_format_options[] = {
    {"-W", NULL, "W", "frame width, default 400; W*H at most 67108864 (a frame is padded to whole bytes)", CLI_OPT_CALL,
     offsetof(cli_stream_options, format.width), 1, 16384, NULL, cli_parse_size},
    {"-H", NULL, "H", "frame height, default 250", CLI_OPT_CALL, offsetof(cli_stream_options, format.height), 1, 16384, NULL,
     cli_parse_size},
    {"--flip", NULL, NULL, "how the rows are stored (vertical, the default: the PKU layout)", CLI_OPT_CHOICE,
     offsetof(cli_stream_options, format.orientation), 0, 0, cli_flip_choices, NULL},
    {"--row-tags", NULL, "BITS", "tag bits after each row, default 0", CLI_OPT_INT,
     offsetof(cli_stream_options, format.row_tag_bits), 0, 4096, NULL, NULL},
};
const cli_group cli_stream_format_group = {"stream format", cli_stream_format_options, CLI_COUNT(cli_stream_format_options)};

static const cli_option cli_stream_read_options[] = {
    {"--keep-whole-frames", NULL, NULL, "use the whole frames of a stream that ends inside a frame", CLI_OPT_FLAG,
     offsetof(cli_stream_options, keep_whole_frames), 0, 0, NULL, NULL},
    {"--max-frames", NULL, "N", "frames of a stream read at most, default 16777216; a longer stream is an error",
     CLI_OPT_INT64, offsetof(cli_stream_options, max_frames), 1, CLI_MAX_POLL, NULL, NULL},
};
const cli_group cli_stream_read_group = {"reading a spike file", cli_stream_read_options,
                                         CLI_COUNT(cli_stream_read_options)};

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

/* --window: the TFP window and the filters' temporal window alike */
static int cli_parse_window(const cli_option *opt, const char *value, void *target) {
    spkr_recon_desc *rd = (spkr_recon_desc *)target;
    int v;
    if (!cli_parse_int(opt->name, value, (long)opt->lo, (long)opt->hi, &v)) return 0;
    rd->tfp.window = rd->mahtf.window = v;
    return 1;
}

/* --occlusion, --denoise: a strength where 0 or negative switches the stage
   off (-1 to the library, whose 0 means the preset's default) */
static int cli_parse_strength(const cli_option *opt, const char *value, void *target) {
    float *strength = (float *)((char *)target + opt->offset);
    double x;
    if (!cli_parse_double(opt->name, value, opt->lo, opt->hi, &x)) return 0;
    *strength = x <= 0.0 ? -1.0f : (float)x;
    return 1;
}

static const cli_choice cli_method_choices[] = {{"mahtf", SPKR_METHOD_MAHTF}, {"stf", SPKR_METHOD_STF},
                                                {"ltf", SPKR_METHOD_LTF},     {"tfi", SPKR_METHOD_TFI},
                                                {"tfp", SPKR_METHOD_TFP},     {NULL, 0}};
static const cli_choice cli_preset_choices[] = {
    {"fast", SPKR_PRESET_FAST}, {"balanced", SPKR_PRESET_BALANCED}, {"quality", SPKR_PRESET_QUALITY}, {NULL, 0}};
static const cli_choice cli_interp_choices[] = {
    {"bilinear", SPKR_INTERP_BILINEAR}, {"bicubic", SPKR_INTERP_BICUBIC}, {NULL, 0}};
static const cli_choice cli_prelim_choices[] = {{"tfi", SPKR_PRELIM_TFI}, {"spikes", SPKR_PRELIM_SPIKES}, {NULL, 0}};
static const cli_choice cli_on_off_choices[] = {{"on", 1}, {"off", -1}, {NULL, 0}};

#define CLI_RECON(field) offsetof(spkr_recon_desc, field)
/* the filters' bounds are the library's (spkr_recon_init also bounds their reach) */
static const cli_option cli_recon_options[] = {
    {"--method", NULL, NULL, "the reconstruction method (default mahtf)", CLI_OPT_CHOICE, CLI_RECON(method), 0, 0,
     cli_method_choices, NULL},
    {"--preset", NULL, NULL, "speed-quality preset of stf/ltf/mahtf (default balanced)",
     CLI_OPT_CHOICE, CLI_RECON(preset), 0, 0, cli_preset_choices, NULL},
    {"--window", NULL, "L", "TFP window, or the temporal window of stf/ltf/mahtf, in polls (41 / 40)", CLI_OPT_CALL, 0, 1,
     65535, NULL, cli_parse_window},
    {"--tfi-m", NULL, "M", "TFI spikes on each side (1), also of the filters' preliminary TFI", CLI_OPT_INT,
     CLI_RECON(tfi.cycles), 1, 64, NULL, NULL},
    {"--search", NULL, "S", "TFI search radius in polls (40)", CLI_OPT_INT, CLI_RECON(tfi.search), 1, 32767, NULL, NULL},
    {"--stf-radius", NULL, "R", "STF radius r_s in polls (6)", CLI_OPT_INT, CLI_RECON(mahtf.stf_radius), 1,
     SPKR_MAHTF_MAX_STF_RADIUS, NULL, NULL},
    {"--stf-sigma", NULL, "S", "STF Gaussian sigma in polls (stf-radius / 2)",
     CLI_OPT_FLOAT, CLI_RECON(mahtf.stf_sigma), 0.05, 100, NULL, NULL},
    {"--ltf-interval", NULL, "T",
     "polls between LTF taps (8); the filters reach T x R + stf-radius polls each side, at most " CLI_NUMBER(SPKR_MAHTF_MAX_REACH),
     CLI_OPT_INT, CLI_RECON(mahtf.ltf_interval), 1, SPKR_MAHTF_MAX_LTF_INTERVAL, NULL, NULL},
    {"--ltf-radius", NULL, "R", "LTF taps each side (from --window)", CLI_OPT_INT, CLI_RECON(mahtf.ltf_radius), 1,
     SPKR_MAHTF_MAX_LTF_RADIUS, NULL, NULL},
    {"--local-window", NULL, "N", "side of the square fitting window in pixels (25)",
     CLI_OPT_INT, CLI_RECON(mahtf.local_window), 3, SPKR_MAHTF_MAX_LOCAL_WINDOW, NULL, NULL},
    {"--block", NULL, "B", "pixels between weight fits (8)",
     CLI_OPT_INT, CLI_RECON(mahtf.block), 1, SPKR_MAHTF_MAX_BLOCK, NULL, NULL},
    {"--ridge", NULL, "X", "ridge of the weight fit, relative to the noise variance (10)",
     CLI_OPT_FLOAT, CLI_RECON(mahtf.ridge), 1e-6, 1e6, NULL, NULL},
    {"--occlusion", NULL, "X", "noise deviations that drop a tap (3); 0 or negative: no occlusion check",
     CLI_OPT_CALL, CLI_RECON(mahtf.occlusion), -1, 1e6, NULL, cli_parse_strength},
    {"--denoise", NULL, "X", "strength of mahtf's denoising stage (1); 0 or negative: off",
     CLI_OPT_CALL, CLI_RECON(mahtf.denoise), -1, 1e6, NULL, cli_parse_strength},
    {"--interp", NULL, NULL, "interpolation of the aligned frames (bilinear; bicubic with --preset quality)",
     CLI_OPT_CHOICE, CLI_RECON(mahtf.interp), 0, 0, cli_interp_choices, NULL},
    {"--prelim", NULL, NULL, "the filters' preliminary frames (tfi)", CLI_OPT_CHOICE, CLI_RECON(mahtf.prelim), 0, 0,
     cli_prelim_choices, NULL},
    {"--static-regions", NULL, NULL, "a frame that moves in parts only: flows, trajectories and weight fit there alone (on)",
     CLI_OPT_CHOICE, CLI_RECON(mahtf.static_regions), 0, 0, cli_on_off_choices, NULL},
    {"--light-match", NULL, NULL, "a light that changes (flicker): flows solved again and the static test tried again at one light (on)",
     CLI_OPT_CHOICE, CLI_RECON(mahtf.light_match), 0, 0, cli_on_off_choices, NULL},
    {"--uniform-agreeing", NULL, NULL, "a block whose taps agree within the noise: uniform weights, no fit (on)",
     CLI_OPT_CHOICE, CLI_RECON(mahtf.uniform_agreeing), 0, 0, cli_on_off_choices, NULL},
    {"--no-shortcuts", NULL, NULL, "no static-scene / small-motion / agreeing-taps shortcuts, no refinement test (always refine)",
     CLI_OPT_FLAG, CLI_RECON(mahtf.force_full), 0, 0, NULL, NULL},
    {"--rate", NULL, "R", "spikes per poll of white (default: estimated from the first frame's window)", CLI_OPT_FLOAT,
     CLI_RECON(white_rate), 1e-6, 1.0, NULL, NULL},
    {"--workers", NULL, "N", "threads: 0 = one per core (default), 1 = none", CLI_OPT_INT, CLI_RECON(workers), 0, 64, NULL,
     NULL},
};
const cli_group cli_recon_group = {"reconstruction", cli_recon_options, CLI_COUNT(cli_recon_options)};

int cli_recon_error(const char *what, spkr_result r) {
    if (r == SPKR_ERROR_INVALID_ARGUMENT) /* the library's bounds of the reconstruction flags, checked before any work */
        return cli_usage_error("%s: the reconstruction flags are beyond the library's bounds or do not fit together: the "
                               "filters reach --ltf-interval x --ltf-radius + --stf-radius polls each side, at most %d (%s)",
                               what, SPKR_MAHTF_MAX_REACH, spkr_result_string(r));
    return cli_data_error("%s: %s", what, spkr_result_string(r));
}
