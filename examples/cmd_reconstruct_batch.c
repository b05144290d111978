/* cmd_reconstruct_batch.c - `spikerecon reconstruct A.dat B.dat ... -o
   out/%n_%05d.png [-j N]`: several inputs in one call. %n in -o (and in
   --gt) stands for each input's name without .dat; each input then runs
   the one-file `reconstruct` with its own -o and --gt, in this process
   (-j 1) or on N worker processes, each handed the next input when it is
   free (cli_run_jobs; default: one per core; each file on one worker thread
   unless --workers is given). A file that fails is reported
   and leaves nothing behind, the others go on; the exit status is the
   worst one. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

int cmd_reconstruct(int argc, char **argv);
extern const cli_command cli_cmd_reconstruct;

enum { BATCH_MAX_JOBS = CLI_MAX_JOBS };

/* The words of a reconstruct command line (already parsed, so every option
   is known and its value valid): an option takes a value or not as its row
   of the command's table says, and the inputs are the words that are
   neither an option nor an option's value. */
static int takes_no_value(const char *a) {
    const cli_option *o = cli_find_option(&cli_cmd_reconstruct, a);
    return o && !cli_option_takes_value(o);
}

typedef struct batch_args {
    int inputs[4096], count;    /* argv indices of the inputs (count may exceed the array: refused) */
    int out, gt, jobs;          /* argv indices of the values of -o, --gt, -j; -1 if absent */
    int workers_given;
} batch_args;

static void scan(int argc, char **argv, batch_args *b) {
    int i;
    b->count = 0;
    b->out = b->gt = b->jobs = -1;
    b->workers_given = 0;
    for (i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (a[0] == '-' && a[1]) {
            if (takes_no_value(a) || i + 1 >= argc) continue;
            if (!strcmp(a, "-o")) b->out = i + 1;
            else if (!strcmp(a, "--gt")) b->gt = i + 1;
            else if (!strcmp(a, "-j")) b->jobs = i + 1;
            else if (!strcmp(a, "--workers")) b->workers_given = 1;
            i++;
            continue;
        }
        if (b->count < (int)(sizeof(b->inputs) / sizeof(b->inputs[0]))) b->inputs[b->count] = i;
        b->count++;
    }
}

/* pattern with every %n replaced by name. */
static int expand_name(char *out, size_t size, const char *pattern, const char *name) {
    size_t n = 0;
    const char *p;
    for (p = pattern; *p; p++) {
        if (p[0] == '%' && p[1] == 'n') {
            size_t len = strlen(name);
            if (n + len >= size) return -1;
            memcpy(out + n, name, len);
            n += len;
            p++;
        } else {
            if (n + 1 >= size) return -1;
            out[n++] = *p;
        }
    }
    out[n] = 0;
    return 0;
}

/* The name of an input: its file name without a .dat ending. */
static void input_name(const char *path, char *name, size_t size) {
    const char *base = strrchr(path, '/');
    size_t len;
    base = base ? base + 1 : path;
    len = strlen(base);
    if (cli_has_suffix(base, ".dat")) len -= 4;
    snprintf(name, size, "%.*s", (int)len, base);
}

/* One input: argv with the other inputs left out, -o and --gt expanded. */
static int run_one(int argc, char **argv, const batch_args *b, int k, int add_workers) {
    char **args = (char **)malloc((size_t)(argc + 2) * sizeof(*args));
    char name[1024], out[4096], gt[4096];
    int i, n = 0, status, skip = 0, in = b->inputs[k];
    if (!args) return cli_data_error("out of memory");
    input_name(argv[in], name, sizeof(name));
    if ((b->out >= 0 && expand_name(out, sizeof(out), argv[b->out], name) != 0) ||
        (b->gt >= 0 && expand_name(gt, sizeof(gt), argv[b->gt], name) != 0)) {
        free(args);
        return cli_usage_error("%s: the output name is too long", argv[in]);
    }
    for (i = 0; i < argc; i++) {
        int is_input = 0, j;
        for (j = 0; j < b->count; j++) is_input |= b->inputs[j] == i;
        if (is_input && i != in) continue;
        if (i == b->jobs - 1) { skip = 1; continue; } /* -j and its value are the batch's */
        if (skip) { skip = 0; continue; }
        if (i == b->out) args[n++] = out;
        else if (i == b->gt) args[n++] = gt;
        else args[n++] = argv[i];
    }
    if (add_workers) { args[n++] = (char *)"--workers"; args[n++] = (char *)"1"; }
    status = cli_finish(cmd_reconstruct(n, args)); /* this input's outputs in place, or removed: the others go on */
    free(args);
    return status;
}

/* The inputs as jobs of cli_run_jobs: a job's result is its status. */
typedef struct batch_run {
    int argc;
    char **argv;
    const batch_args *b;
    int one_thread; /* --workers 1 added: files in parallel, not the threads of one file */
    int worst, failed;
} batch_run;
static void batch_job_run(void *ctx, int job, void *result) {
    batch_run *br = (batch_run *)ctx;
    int s = run_one(br->argc, br->argv, br->b, job, br->one_thread);
    fflush(stdout);
    memcpy(result, &s, sizeof(s));
}
static void batch_job_done(void *ctx, int job, const void *result) {
    batch_run *br = (batch_run *)ctx;
    int s;
    (void)job;
    memcpy(&s, result, sizeof(s));
    if (s != CLI_OK) { br->failed++; if (s > br->worst) br->worst = s; }
}

int cmd_reconstruct_batch(int argc, char **argv, int jobs) {
    batch_args *b = (batch_args *)malloc(sizeof(*b));
    int k, status = CLI_OK, failed = 0;
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    if (!b) return cli_data_error("out of memory");
    scan(argc, argv, b);
    if (b->count > (int)(sizeof(b->inputs) / sizeof(b->inputs[0]))) {
        free(b);
        return cli_usage_error("reconstruct: at most %d inputs in one call", (int)(sizeof(b->inputs) / sizeof(b->inputs[0])));
    }
    if (b->count > 1 && !strstr(argv[b->out], "%n")) {
        free(b);
        return cli_usage_error("-o: several inputs need %%n (the input's name) in the output pattern, like out/%%n_%%05d.png");
    }
    if (!strcmp(argv[b->out], "-")) { free(b); return cli_usage_error("-o -: one input only (stdout holds one video)"); }
    for (k = 0; k < b->count && status == CLI_OK; k++) { /* no stdin, no name that is a pattern, no two of one name */
        const char *path = argv[b->inputs[k]];
        char a[1024], c[1024];
        int j;
        input_name(path, a, sizeof(a));
        if (!strcmp(path, "-")) status = cli_usage_error("reconstruct: stdin (-) is one input only");
        else if (strchr(a, '%')) status = cli_usage_error("%s: a name with %% cannot go into an output pattern", path);
        for (j = 0; j < k && status == CLI_OK; j++) {
            input_name(argv[b->inputs[j]], c, sizeof(c));
            if (!strcmp(a, c))
                status = cli_usage_error("%s and %s have the same name %s: their outputs would collide",
                                         argv[b->inputs[j]], path, a);
        }
    }
    if (status != CLI_OK) { free(b); return status; }
    if (jobs == 0) jobs = cores > 0 ? (int)(cores < BATCH_MAX_JOBS ? cores : BATCH_MAX_JOBS) : 1;
    if (jobs > b->count) jobs = b->count;
    {
        batch_run br;
        int s;
        br.argc = argc;
        br.argv = argv;
        br.b = b;
        br.one_thread = jobs > 1 && !b->workers_given;
        br.worst = CLI_OK;
        br.failed = 0;
        if (jobs > 1) setvbuf(stdout, NULL, _IOLBF, 0); /* whole lines, not mixed with the other workers' */
        s = cli_run_jobs(b->count, jobs, sizeof(int), batch_job_run, batch_job_done, &br, "reconstruct");
        status = br.worst > s ? br.worst : s;
        failed = br.failed;
    }
    if (cli_interrupted() && status == CLI_OK) status = cli_data_error("reconstruct: interrupted");
    if (failed) cli_note("reconstruct: %d of %d inputs failed (messages above)", failed, b->count);
    free(b);
    return status;
}
