/* cli_jobs_check.c - cli_run_jobs (examples/cli.c), the job runner of
   `eval -j N` and `reconstruct A.dat B.dat ... -j N`:
   - every job runs once and its result comes back, with 1, 2 and 5 workers;
   - jobs are handed out to whichever worker is free, not dealt out in
     advance: with 2 workers, job 0 waits until the last job has run (it
     polls for a file that job 4 creates). Dealt out round robin, job 4 would
     sit behind job 0 on the same worker and job 0 would give up after 60 s
     (a guard against a hang, not a timing threshold): the test fails;
   - a worker that dies is reported as an error.
   Usage: cli_jobs_check DIR (a scratch directory). Exit 0 when all pass. */
#define _POSIX_C_SOURCE 200809L
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include "../examples/cli.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static int passed, failed;
#define CHECK(cond, ...) do { if (cond) passed++; else { failed++; fprintf(stderr, "FAIL %s:%d: ", __FILE__, __LINE__); fprintf(stderr, __VA_ARGS__); fputc('\n', stderr); } } while (0)

typedef struct job_ctx {
    const char *marker; /* job 0 waits for it, the last job creates it (NULL: no waiting) */
    int count, die;     /* die: job 1 kills its worker */
    int seen[16], value[16], order[16], arrived;
} job_ctx;

static void run_job(void *ctx, int job, void *result) {
    job_ctx *c = (job_ctx *)ctx;
    int v = 1000 + job * job;
    if (c->die && job == 1) _exit(7);
    if (c->marker && job == c->count - 1) {
        FILE *f = fopen(c->marker, "w");
        if (f) fclose(f);
    }
    if (c->marker && job == 0) {
        int tries;
        struct timespec ts = {0, 10000000}; /* 10 ms */
        for (tries = 0; tries < 6000 && access(c->marker, F_OK) != 0; tries++) nanosleep(&ts, NULL);
        if (access(c->marker, F_OK) != 0) v = -1; /* gave up: the last job never ran meanwhile */
    }
    memcpy(result, &v, sizeof(v));
}
static void job_done(void *ctx, int job, const void *result) {
    job_ctx *c = (job_ctx *)ctx;
    c->seen[job]++;
    memcpy(&c->value[job], result, sizeof(int));
    c->order[c->arrived++] = job;
}

int main(int argc, char **argv) {
    int workers, j;
    char marker[4096];
    if (argc != 2) { fprintf(stderr, "usage: cli_jobs_check DIR\n"); return 2; }
    for (workers = 1; workers <= 5; workers += workers == 1 ? 1 : 3) {
        job_ctx c;
        memset(&c, 0, sizeof(c));
        c.count = 7;
        CHECK(cli_run_jobs(c.count, workers, sizeof(int), run_job, job_done, &c, "check") == CLI_OK, "%d workers: status", workers);
        for (j = 0; j < c.count; j++)
            CHECK(c.seen[j] == 1 && c.value[j] == 1000 + j * j, "%d workers: job %d seen %d times, result %d", workers, j,
                  c.seen[j], c.value[j]);
        if (workers == 1)
            for (j = 0; j < c.count; j++) CHECK(c.order[j] == j, "in this process: job %d came %d-th", c.order[j], j);
    }
    {   /* handed out when free: job 0 can only finish after job 4 ran on the other worker */
        job_ctx c;
        memset(&c, 0, sizeof(c));
        c.count = 5;
        snprintf(marker, sizeof(marker), "%s/cli_jobs_marker", argv[1]);
        remove(marker);
        c.marker = marker;
        CHECK(cli_run_jobs(c.count, 2, sizeof(int), run_job, job_done, &c, "check") == CLI_OK, "waiting job: status");
        CHECK(c.value[0] == 1000, "job 0 gave up waiting for job 4: jobs were not handed to the free worker");
        CHECK(c.arrived == 5 && c.order[4] == 0, "job 0 is not the last of %d results to arrive", c.arrived);
        remove(marker);
    }
    {   /* a worker that dies (its message on stderr is expected) */
        job_ctx c;
        memset(&c, 0, sizeof(c));
        c.count = 4;
        c.die = 1;
        CHECK(cli_run_jobs(c.count, 2, sizeof(int), run_job, job_done, &c, "check") == CLI_DATA, "a dead worker is an error");
        CHECK(c.seen[1] == 0, "the dead worker's job has no result");
    }
    printf("cli jobs: %d passed, %d failed\n", passed, failed);
    return failed ? 1 : 0;
}
