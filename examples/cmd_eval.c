/* cmd_eval.c - `spikerecon eval`: a method (or several) scored over a whole
   data set: PSNR, SSIM and time per file, their mean and spread, as a table
   on stdout and a CSV; `--merge` prints the same table from the CSVs of runs
   split over machines.

   Each file goes through the one streaming reconstructor exactly as
   `reconstruct FILE --at K --gt TRUTH` does (frames read from the first one
   the window of poll K needs, the white level estimated from that window
   unless --rate is given), so the figures are the same. -j N runs N worker
   processes, each handed the next (file, configuration) job when it is free
   and sending its results back over a pipe (cli_run_jobs); the results do
   not depend on N. */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64
#include "cli_dataset.h"
#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h>

enum { EVAL_MAX_CONFIGS = 32, EVAL_MAX_JOBS = CLI_MAX_JOBS };

/* A method configuration: the recon desc and its label in the table. */
typedef struct eval_config {
    spkr_recon_desc desc;
    char label[64];
} eval_config;

/* What a job sends back: fixed size, below PIPE_BUF, so a write is atomic. */
typedef struct eval_result {
    int job, status;
    double psnr, ssim, seconds, white_rate;
} eval_result;

/* --- one file under one configuration ----------------------------------- */

typedef struct eval_run {
    spkr_recon r;
    const cli_input *in;
    int poll, done, status;
    uint8_t *gray;
} eval_run;

static int eval_on_frame(void *user, const uint8_t *bits, int64_t index) {
    eval_run *e = (eval_run *)user;
    spkr_result rr;
    (void)index;
    if (cli_interrupted()) { e->status = cli_data_error("%s: interrupted", e->in->name); return 1; }
    if ((rr = spkr_recon_push(&e->r, bits)) != SPKR_OK) {
        e->status = cli_data_error("%s: %s", e->in->name, spkr_result_string(rr));
        return 1;
    }
    rr = spkr_recon_ready(&e->r, e->poll);
    if (rr == SPKR_ERROR_NOT_READY) return 0;
    if (rr == SPKR_OK) rr = spkr_recon_frame_gray(&e->r, e->poll, e->gray);
    if (rr != SPKR_OK) e->status = cli_data_error("%s: poll %d: %s", e->in->name, e->poll, spkr_result_string(rr));
    e->done = rr == SPKR_OK;
    return 1;
}

static int eval_cancel(void *user, int done, int total) {
    (void)user; (void)done; (void)total;
    return cli_interrupted() != 0;
}

/* Reconstructs the item's poll and scores it against its truth. */
static int eval_one(const cli_eval_item *it, const eval_config *cfg, const cli_stream_options *base, eval_result *res) {
    cli_stream_options so = *base;
    cli_input in;
    eval_run e;
    spkr_recon_desc rd = cfg->desc;
    float *gt = NULL, *recf = NULL;
    int status, gw = 0, gh = 0, have_recon = 0;
    size_t n, k;
    int64_t first;
    double t0;
    char err[512];
    spkr_result rr;
    memset(&e, 0, sizeof(e));
    if ((status = cli_dataset_size(&so, it->spike, 1)) != CLI_OK) return status;
    if ((status = cli_input_open(&in, it->spike, &so)) != CLI_OK) return status;
    e.in = &in;
    e.poll = it->poll;
    if (in.frames >= 0 && it->poll >= in.frames) {
        status = cli_data_error("%s: poll %d is beyond the last poll %lld of the stream", in.name, it->poll,
                                (long long)in.frames - 1);
        goto done;
    }
    if (!(gt = cli_load_gray(it->truth, &gw, &gh, err, sizeof(err)))) { status = cli_data_error("%s", err); goto done; }
    if (gw != so.format.width || gh != so.format.height) {
        status = cli_data_error("%s: ground truth is %dx%d, the stream %dx%d", it->truth, gw, gh, so.format.width,
                                so.format.height);
        goto done;
    }
    n = (size_t)gw * (size_t)gh;
    e.gray = (uint8_t *)malloc(n);
    recf = (float *)malloc(n * sizeof(float));
    if (!e.gray || !recf) { status = cli_data_error("%s: out of memory", in.name); goto done; }
    t0 = cli_seconds();
    rd.width = so.format.width;
    rd.height = so.format.height;
    rd.progress = eval_cancel;
    if ((rr = spkr_recon_init(&e.r, &rd)) != SPKR_OK) { status = cli_recon_error("eval", rr); goto done; }
    have_recon = 1;
    first = it->poll - e.r.history > 0 ? it->poll - e.r.history : 0; /* the first frame the poll reads */
    if ((rr = spkr_recon_start_at(&e.r, first)) != SPKR_OK) {
        status = cli_recon_error("eval", rr);
        goto done;
    }
    status = cli_input_stream(&in, first, eval_on_frame, &e);
    if (status == CLI_OK) status = e.status;
    if (status == CLI_OK && !e.done) { /* the data ended: its last polls become ready */
        spkr_recon_finish(&e.r);
        rr = spkr_recon_ready(&e.r, e.poll);
        if (rr == SPKR_OK) rr = spkr_recon_frame_gray(&e.r, e.poll, e.gray);
        if (rr != SPKR_OK) status = cli_data_error("%s: poll %d: %s", in.name, e.poll, spkr_result_string(rr));
    }
    if (status == CLI_OK) {
        res->seconds = cli_seconds() - t0;
        for (k = 0; k < n; k++) recf[k] = e.gray[k]; /* as `reconstruct --gt` scores it */
        res->psnr = spkr_psnr(recf, gt, n);
        res->ssim = spkr_ssim(recf, gt, gw, gh);
        res->white_rate = e.r.white_rate;
    }
done:
    if (have_recon) spkr_recon_free(&e.r);
    cli_input_close(&in);
    free(gt);
    free(recf);
    free(e.gray);
    return status;
}

/* --- jobs on worker processes ------------------------------------------- */

typedef struct eval_plan {
    const cli_eval_list *list;
    const eval_config *configs;
    int nconfigs;
    const cli_stream_options *so;
    eval_result *results;       /* one per job: file i, configuration c is job i * nconfigs + c */
    int jobs, done;
    cli_progress_state progress; /* of the runs done */
} eval_plan;

static void eval_job(const eval_plan *p, int job, eval_result *res) {
    memset(res, 0, sizeof(*res));
    res->job = job;
    res->status = eval_one(&p->list->items[job / p->nconfigs], &p->configs[job % p->nconfigs], p->so, res);
}

/* Progress on stderr (a bar on a terminal, periodic lines elsewhere): runs done of all. */
static void eval_progress(eval_plan *p) {
    p->done++;
    cli_progress_bar(&p->progress, "eval", (double)p->done, p->jobs);
}

static void eval_job_run(void *ctx, int job, void *result) { eval_job((const eval_plan *)ctx, job, (eval_result *)result); }
static void eval_job_done(void *ctx, int job, const void *result) {
    eval_plan *p = (eval_plan *)ctx;
    p->results[job] = *(const eval_result *)result;
    p->results[job].job = -1 - job; /* arrived */
    eval_progress(p);
}

/* Runs every job on `workers` processes (1: in this one), each handed the
   next job when it is free (cli_run_jobs). */
static int eval_run_jobs(eval_plan *p, int workers) {
    int status, j;
    memset(&p->progress, 0, sizeof(p->progress));
    p->progress.t0 = cli_seconds();
    p->progress.unit = "runs";
    status = cli_run_jobs(p->jobs, workers, sizeof(eval_result), eval_job_run, eval_job_done, p, "eval");
    if (status == CLI_OK && cli_interrupted()) status = cli_data_error("eval: interrupted");
    for (j = 0; j < p->jobs && status == CLI_OK; j++) {
        if (p->results[j].job != -1 - j) return cli_data_error("eval: job %d got no result", j);
        p->results[j].job = j;
    }
    return status;
}

/* --- the command -------------------------------------------------------- */

/* --methods mahtf:fast,tfp,...: each entry through the reconstruction
   options' own rows (--method M --preset P) on a copy of the base desc. */
static int parse_configs(const char *text, const spkr_recon_desc *base, eval_config *cfg, int *n) {
    char buf[1024], *tok, *save = NULL;
    if (strlen(text) >= sizeof(buf)) return cli_usage_error("--methods: list too long");
    strcpy(buf, text);
    for (tok = strtok_r(buf, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
        char *colon = strchr(tok, ':');
        if (*n >= EVAL_MAX_CONFIGS) return cli_usage_error("--methods: at most %d configurations", EVAL_MAX_CONFIGS);
        cfg[*n].desc = *base;
        snprintf(cfg[*n].label, sizeof(cfg[*n].label), "%s", tok);
        if (colon) *colon = 0;
        if (!cli_option_set(&cli_recon_group, "--method", tok, &cfg[*n].desc) ||
            (colon && !cli_option_set(&cli_recon_group, "--preset", colon + 1, &cfg[*n].desc)))
            return CLI_USAGE;
        (*n)++;
    }
    if (*n == 0) return cli_usage_error("--methods needs a list like mahtf,mahtf:fast,tfp");
    return CLI_OK;
}

typedef struct eval_args {
    char **inputs;              /* DATASET, FILE.dat, LIST or (--merge) CSV files */
    int ninputs;
    const char *csv, *methods;
    int jobs, shard_k, shard_n, merge, no_times;
} eval_args;

static int eval_input(void *user, const char *arg) {
    eval_args *a = (eval_args *)user;
    a->inputs[a->ninputs++] = (char *)arg;
    return 1;
}

/* --shard K/N */
static int parse_shard(const cli_option *opt, const char *text, void *target) {
    eval_args *args = (eval_args *)target;
    char *end;
    const char *second;
    long a, b;
    errno = 0;
    a = strtol(text, &end, 10);
    if (end == text || *end != '/' || errno) return cli_usage_error("%s: '%s' is not K/N", opt->name, text), 0;
    second = end + 1;
    b = strtol(second, &end, 10);
    if (end == second || *end || errno || b < 1 || b > 1000000 || a < 0 || a >= b)
        return cli_usage_error("%s: '%s' is not K/N with 0 <= K < N", opt->name, text), 0;
    args->shard_k = (int)a;
    args->shard_n = (int)b;
    return 1;
}

#define EVAL(field) offsetof(eval_args, field)
static const cli_option eval_options[] = {
    {"--methods", NULL, "M[:PRESET],...", "the configurations compared, like mahtf:fast,tfp (default: --method, --preset)",
     CLI_OPT_STRING, EVAL(methods), 0, 0, NULL, NULL},
    {"-j", NULL, "N", "files in parallel on N processes (default: one per core)",
     CLI_OPT_INT, EVAL(jobs), 1, EVAL_MAX_JOBS, NULL, NULL},
    {"--csv", NULL, "OUT.csv", "every result as a CSV too", CLI_OPT_STRING, EVAL(csv), 0, 0, NULL, NULL},
    {"--shard", NULL, "K/N", "this run's share: files K, K + N, ... of the sorted list (0 <= K < N)", CLI_OPT_CALL, 0, 0, 0,
     NULL, parse_shard},
    {"--merge", NULL, NULL, "the table of the CSV files of split runs", CLI_OPT_FLAG, EVAL(merge), 0, 0, NULL, NULL},
    {"--no-times", NULL, NULL, "no time column (a table that does not depend on the machine)", CLI_OPT_FLAG, EVAL(no_times),
     0, 0, NULL, NULL},
};
static const cli_group eval_group = {"options", eval_options, CLI_COUNT(eval_options)};

const cli_command cli_cmd_eval = {
    "eval",
    "DATASET|FILE.dat|LIST... [options]\n--merge A.csv B.csv ... [--csv ALL.csv] [--no-times]",
    "PSNR, SSIM and time per file of a method (or several) over a data set, their mean and spread",
    "DATASET: spike/NAME_key_idK.dat with gt/NAME_key_idK.png, or the two side by side\n"
    "LIST: lines `SPIKE.dat TRUTH.png POLL`\n"
    "each file runs on one worker thread (--workers 1) unless --workers is given\n",
    {&eval_group, &cli_stream_format_group, &cli_stream_read_group, &cli_recon_group, NULL},
    eval_input,
};

static int eval_merge(char **files, int nfiles, const char *csv, int with_times) {
    cli_eval_row *rows = NULL;
    int count = 0, cap = 0, i, status = CLI_OK;
    for (i = 0; i < nfiles && status == CLI_OK; i++) status = cli_eval_read_csv(files[i], &rows, &count, &cap);
    if (status == CLI_OK && count == 0) status = cli_data_error("eval --merge: no rows");
    if (status == CLI_OK && csv) {
        for (i = 0; i < nfiles; i++)
            if (cli_same_file(csv, files[i])) { status = cli_usage_error("--csv: %s is an input; not replaced", csv); break; }
    }
    if (status == CLI_OK) status = cli_eval_print_table(rows, count, with_times);
    if (status == CLI_OK && csv) status = cli_eval_write_csv(csv, rows, count);
    cli_eval_rows_free(rows, count);
    return status;
}

int cmd_eval(int argc, char **argv) {
    cli_stream_options so;
    spkr_recon_desc base;
    eval_args args;
    void *targets[] = {&args, &so, &so, &base};
    eval_config configs[EVAL_MAX_CONFIGS];
    cli_eval_list list;
    eval_plan plan;
    cli_eval_row *rows = NULL;
    int i, status = CLI_OK, nconfigs = 0, nrows = 0;
    long cores;
    cli_stream_options_default(&so);
    cli_recon_desc_default(&base);
    base.workers = 1; /* files in parallel, not the threads of one file (unless --workers is given) */
    memset(&args, 0, sizeof(args));
    args.shard_n = 1;
    memset(&list, 0, sizeof(list));
    memset(&plan, 0, sizeof(plan));
    if (!(args.inputs = (char **)malloc((size_t)(argc > 0 ? argc : 1) * sizeof(*args.inputs))))
        return cli_data_error("out of memory");
    if (!cli_parse(&cli_cmd_eval, argc, argv, targets, &args, &status)) goto out;
    if (args.ninputs == 0) { status = cli_usage(&cli_cmd_eval); goto out; }
    if (args.merge) { status = eval_merge(args.inputs, args.ninputs, args.csv, !args.no_times); goto out; }

    if (args.methods) status = parse_configs(args.methods, &base, configs, &nconfigs);
    else {
        configs[0].desc = base;
        snprintf(configs[0].label, sizeof(configs[0].label), "%s", spkr_method_name(base.method));
        if (base.method == SPKR_METHOD_STF || base.method == SPKR_METHOD_LTF || base.method == SPKR_METHOD_MAHTF)
            snprintf(configs[0].label, sizeof(configs[0].label), "%s:%s", spkr_method_name(base.method),
                     spkr_preset_name(base.preset));
        nconfigs = 1;
    }
    if (status != CLI_OK) goto out;
    for (i = 0; i < args.ninputs && status == CLI_OK; i++) status = cli_eval_list_add(&list, args.inputs[i]);
    if (status == CLI_OK) status = cli_eval_list_finish(&list);
    if (status != CLI_OK) goto out;
    if (args.shard_n > 1) { /* this run's share: files K, K + N, ... of the sorted list */
        int kept = 0;
        for (i = 0; i < list.count; i++) {
            if (i % args.shard_n == args.shard_k) { list.items[kept++] = list.items[i]; continue; }
            free(list.items[i].spike); free(list.items[i].truth); free(list.items[i].name);
        }
        list.count = kept;
        if (kept == 0) { status = cli_usage_error("eval: shard %d/%d has no files", args.shard_k, args.shard_n); goto out; }
    }
    if (args.csv)
        for (i = 0; i < list.count; i++)
            if (cli_same_file(args.csv, list.items[i].spike) || cli_same_file(args.csv, list.items[i].truth)) {
                status = cli_usage_error("--csv: %s is an input; not replaced", args.csv);
                goto out;
            }

    plan.list = &list;
    plan.configs = configs;
    plan.nconfigs = nconfigs;
    plan.so = &so;
    plan.jobs = list.count * nconfigs;
    plan.results = (eval_result *)calloc((size_t)plan.jobs, sizeof(eval_result));
    rows = (cli_eval_row *)calloc((size_t)plan.jobs, sizeof(cli_eval_row));
    if (!plan.results || !rows) { status = cli_data_error("out of memory"); goto out; }
    cores = sysconf(_SC_NPROCESSORS_ONLN);
    if (args.jobs == 0) args.jobs = cores > 0 ? (int)(cores < EVAL_MAX_JOBS ? cores : EVAL_MAX_JOBS) : 1;
    if (args.jobs > plan.jobs) args.jobs = plan.jobs;
    status = eval_run_jobs(&plan, args.jobs);
    cli_progress_end();
    if (status == CLI_OK) {
        int failed = 0;
        for (i = 0; i < plan.jobs; i++) {
            const eval_result *r = &plan.results[i];
            const cli_eval_item *it = &list.items[i / nconfigs];
            if (r->status != CLI_OK) { failed++; continue; } /* its message was printed */
            rows[nrows].name = it->name;
            rows[nrows].spike = it->spike;
            rows[nrows].truth = it->truth;
            rows[nrows].config = configs[i % nconfigs].label;
            rows[nrows].poll = it->poll;
            rows[nrows].psnr = r->psnr;
            rows[nrows].ssim = r->ssim;
            rows[nrows].seconds = r->seconds;
            rows[nrows].white_rate = r->white_rate;
            nrows++;
        }
        if (nrows > 0) status = cli_eval_print_table(rows, nrows, !args.no_times);
        if (status == CLI_OK && args.csv && nrows > 0) status = cli_eval_write_csv(args.csv, rows, nrows);
        if (status == CLI_OK && failed) { /* a note under the messages of the failed runs, not another error */
            cli_note("eval: %d of %d runs (a file under a method) failed (messages above); the table leaves them out",
                     failed, plan.jobs);
            status = CLI_DATA;
        }
    }
out:
    free(rows); /* its strings belong to the list and the configurations */
    free(plan.results);
    cli_eval_list_free(&list);
    free(args.inputs);
    return status;
}
