/* cmd_reconstruct.c - `spikerecon reconstruct FILE`: images from spikes, one
   poll (--at T) or a range (--from A --to B --step S), as image files (PNG 8
   or 16 bit, PGM, PFM: the extension of -o chooses, see cli.h) numbered by
   poll or consecutively (--number poll|seq), or one YUV4MPEG2 gray video
   (-o NAME.y4m, or -o - for stdout). One frame and a range take the same
   formats.

   The file is read as a stream, in constant memory whatever its length: a
   regular file is checked by its size, then read from the first frame the
   first poll wanted needs (a seek); stdin (`-`) is read in order, the frames
   before that discarded. Frames go through a push decoder into the one
   streaming reconstructor (spkr_recon_*), each wanted poll is made as soon as
   its frames have arrived, and reading stops once the last one is out. */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64
#include "cli_dataset.h"
#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct job {
    spkr_recon r;
    const cli_input *in;
    const char *out;            /* image name or pattern, NAME.y4m, or "-" */
    int64_t out_index;          /* one image: its number (its name is a pattern); a video: -1 (a plain name) */
    int range;                  /* --from/--to (else --at) */
    int y4m;                    /* one video: NAME.y4m or stdout */
    int number_seq;             /* --number seq: images numbered 0, 1, 2, ... (else by poll) */
    cli_frame_out format;       /* what -o names: the format of each frame */
    cli_out file;               /* the video, or the image being written */
    const char *gt_path;
    const char *map_path;       /* --debug-map MAP.png: what MAHTF decided where (--at only) */
    cli_out map;                /* its output, opened before the work */
    float *gt, *recf;           /* ground truth, and the result as gray levels in floats for PSNR / SSIM */
    float *rate;                /* the poll reconstructed, spikes per poll */
    uint8_t *gray;
    int64_t from, to, step, next;
    int auto_rate;
    int64_t done, total;
    cli_progress_state progress;  /* over the whole sequence */
    char label[64];             /* "reconstruct (METHOD)", what the progress says */
    int status;
} job;

static void report_quality(job *j, int64_t t) {
    size_t k, n = (size_t)j->r.width * (size_t)j->r.height;
    spkr_rate_to_gray(j->rate, n, j->r.white_rate, j->gray); /* the 8-bit image, as the ground truth is */
    for (k = 0; k < n; k++) j->recf[k] = j->gray[k];
    printf("poll %lld: PSNR %.2f dB, SSIM %.4f against %s\n", (long long)t, spkr_psnr(j->recf, j->gt, n),
           spkr_ssim(j->recf, j->gt, j->r.width, j->r.height), j->gt_path);
}

/* Frame `done` of the run, poll t: a video frame, or an image of its own. */
static int write_frame(job *j, int64_t t) {
    int status;
    if (j->range && !j->y4m && (status = cli_out_open(&j->file, j->out, j->number_seq ? j->done : t)) != CLI_OK)
        return status; /* one image, or the video, was opened before the work */
    return cli_frame_out_write(&j->format, &j->file, j->rate, j->r.white_rate);
}

/* The counts behind the map of poll p (spkr_recon_stats), one line on stderr. */
static void note_decisions(const job *j, int64_t p) {
    const spkr_recon_stats *st = &j->r.stats;
    size_t n = (size_t)j->r.width * (size_t)j->r.height;
    char motion[128], light[64] = "";
    if (st->light_matched > 0)
        snprintf(light, sizeof(light), " (%d solved again, the light matched)", st->light_matched);
    if (st->is_static) snprintf(motion, sizeof(motion), "static");
    else if (st->moving_parts > 0)
        snprintf(motion, sizeof(motion), "moving in %d part%s (%zu of %zu px, the rest still)", st->moving_parts,
                 st->moving_parts > 1 ? "s" : "", n - (size_t)st->pixels_static, n);
    else snprintf(motion, sizeof(motion), "moving everywhere");
    cli_note("reconstruct: poll %lld: %s, %d flow%s%s%s; blocks: %d agreed (uniform weights, no fit), %d fitted away "
             "from uniform, %d fell back; a tap dropped at %d px; %d px denoised to their box mean",
             (long long)p, motion, st->flows, st->flows == 1 ? "" : "s", light,
             st->refined ? ", motion refined" : (st->refine_skipped ? ", refinement not needed" : ""),
             st->blocks_agreeing, st->blocks_adapted, st->blocks_fallback, st->pixels_tap_dropped, st->pixels_smoothed);
}

/* --debug-map: the decisions of the frame just made (poll p), as an RGB PNG, and their counts. */
static int write_decision_map(job *j, int64_t p) {
    size_t n = (size_t)j->r.width * (size_t)j->r.height;
    uint8_t *rgb = (uint8_t *)malloc(3 * n);
    int status;
    if (!rgb) return cli_data_error("--debug-map: out of memory");
    if (spkr_recon_decision_map(&j->r, rgb) != SPKR_OK) status = cli_data_error("--debug-map: no MAHTF frame");
    else status = cli_write_png(&j->map, rgb, j->r.width, j->r.height, 3);
    free(rgb);
    if (status == CLI_OK) note_decisions(j, p);
    return status;
}

/* Makes every wanted poll whose frames are all in. Returns nonzero when the
   reading should stop (all done, or failed). */
static int make_ready(job *j) {
    while (j->status == CLI_OK && j->next <= j->to) {
        spkr_result rr = spkr_recon_ready(&j->r, j->next);
        if (rr == SPKR_ERROR_NOT_READY) return 0;
        if (rr == SPKR_ERROR_OUT_OF_RANGE && j->r.end_poll >= 0 && j->next >= j->r.end_poll) {
            j->status = cli_data_error("%s: poll %lld is beyond the last poll %lld of the stream", j->in->name,
                                       (long long)j->to, (long long)j->r.end_poll - 1);
            break;
        }
        if (rr == SPKR_OK) rr = spkr_recon_frame(&j->r, j->next, j->rate);
        if (rr != SPKR_OK) {
            if (rr == SPKR_ERROR_CANCELLED && cli_interrupted()) j->status = cli_data_error("%s: interrupted", j->in->name);
            else j->status = cli_data_error("%s: poll %lld: %s", j->in->name, (long long)j->next, spkr_result_string(rr));
            break;
        }
        if (j->auto_rate && j->done == 0)
            cli_note("reconstruct: automatic exposure: white = %.4f spikes per poll (estimated from the first frame's "
                     "window; set --rate to fix it)", j->r.white_rate);
        if (j->gt) report_quality(j, j->next); /* before writing, as a failed write may follow */
        if ((j->status = write_frame(j, j->next)) != CLI_OK) break;
        if (j->map_path && (j->status = write_decision_map(j, j->next)) != CLI_OK) break;
        j->done++;
        if (j->total > 1) cli_progress_bar(&j->progress, j->label, (double)j->done, j->total);
        j->next += j->step;
    }
    return j->status != CLI_OK || j->next > j->to;
}

static int on_frame(void *user, const uint8_t *bits, int64_t index) {
    job *j = (job *)user;
    spkr_result rr;
    (void)index;
    if (cli_interrupted()) {
        j->status = cli_data_error("%s: interrupted", j->in->name);
        return 1;
    }
    if ((rr = spkr_recon_push(&j->r, bits)) != SPKR_OK) {
        j->status = cli_data_error("%s: %s", j->in->name, spkr_result_string(rr));
        return 1;
    }
    return make_ready(j);
}

/* The reconstructor's progress callback, `done` of the `total` stages of
   the frame being made: moves the sequence's progress within a frame (a
   MAHTF frame takes seconds), and lets a signal cancel it. */
static int frame_progress(void *user, int done, int total) {
    job *j = (job *)user;
    if (j->total > 1 && total > 0) cli_progress_bar(&j->progress, j->label, (double)j->done + (double)done / total, j->total);
    return cli_interrupted() != 0;
}

typedef struct recon_args {
    const char *path;           /* the first input */
    int inputs;                 /* inputs given: several make a batch */
    int at, from, to, step, jobs;
    const char *gt;
    const char *debug_map;      /* --debug-map MAP.png */
} recon_args;

static int recon_input(void *user, const char *arg) {
    recon_args *a = (recon_args *)user;
    if (!a->path) a->path = arg;
    a->inputs++;
    return 1;
}

#define RECON_ARG(field) offsetof(recon_args, field)
static const cli_option reconstruct_options[] = {
    {"--at", NULL, "T", "the one poll reconstructed (below --max-frames)", CLI_OPT_INT, RECON_ARG(at), 0, CLI_MAX_POLL, NULL,
     NULL},
    {"--from", NULL, "A", "the first poll of a range", CLI_OPT_INT, RECON_ARG(from), 0, CLI_MAX_POLL, NULL, NULL},
    {"--to", NULL, "B", "the last poll of a range (below --max-frames)", CLI_OPT_INT, RECON_ARG(to), 0, CLI_MAX_POLL, NULL,
     NULL},
    {"--step", NULL, "S", "polls between the frames of a range (1)",
     CLI_OPT_INT, RECON_ARG(step), 1, CLI_MAX_POLL, NULL, NULL},
    {"--gt", NULL, "TRUTH.png", "the ground truth of --at: PSNR and SSIM printed", CLI_OPT_STRING, RECON_ARG(gt), 0, 0, NULL,
     NULL},
    {"--debug-map", NULL, "MAP.png", "what MAHTF decided where in the frame of --at, as an RGB picture", CLI_OPT_STRING,
     RECON_ARG(debug_map), 0, 0, NULL, NULL},
    {"-j", NULL, "N", "several inputs: on N processes (default one per core)", CLI_OPT_INT, RECON_ARG(jobs), 1, CLI_MAX_JOBS,
     NULL, NULL},
};
static const cli_group reconstruct_group = {"options", reconstruct_options, CLI_COUNT(reconstruct_options)};

const cli_command cli_cmd_reconstruct = {
    "reconstruct",
    "FILE|- --at T -o OUT.png|.pgm|.pfm|.y4m|- [--gt TRUTH.png] [options]\n"
    "FILE|- --from A --to B [--step S] -o frame_%05d.png|.pgm|.pfm|OUT.y4m|- [options]\n"
    "A.dat B.dat ... -o out/%n_%05d.png|out/%n.y4m [--gt gt/%n.png] [-j N] [options]",
    "images from spikes: one poll, or a range as images or one video",
    CLI_FRAME_FORMATS_HELP
    "image names: a range writes at most 1000000 image files; a pattern has one %d, %Nd or %0Nd (N: two digits\n"
    "  at most), %% for a literal %; the image of one frame follows the same rules (at most one %d)\n"
    "several inputs: %n in -o and --gt is each input's name without .dat; each file runs on one worker\n"
    "  thread unless --workers is given\n",
    {&reconstruct_group, &cli_output_group, &cli_stream_format_group, &cli_stream_read_group, &cli_recon_group, NULL},
    recon_input,
};

/* several inputs, -j, or %n in -o: cmd_reconstruct_batch.c, which runs this command once per input */
int cmd_reconstruct_batch(int argc, char **argv, int jobs);

int cmd_reconstruct(int argc, char **argv) {
    cli_stream_options so;
    spkr_recon_desc rd;
    cli_output_options oo;
    recon_args a;
    void *targets[] = {&a, &oo, &so, &so, &rd};
    cli_input in;
    static job j;
    static cli_files files;
    const char *path;
    int status = CLI_OK, at, from, to, step, have_recon = 0;
    int64_t first;
    size_t n;
    spkr_result rr;
    cli_stream_options_default(&so);
    cli_recon_desc_default(&rd);
    cli_output_options_default(&oo);
    memset(&a, 0, sizeof(a));
    a.at = a.from = a.to = -1;
    a.step = 1;
    if (!cli_parse(&cli_cmd_reconstruct, argc, argv, targets, &a, &status)) return status;
    if (a.inputs > 1 || a.jobs > 0 || (oo.out && strstr(oo.out, "%n"))) {
        if (a.debug_map) return cli_usage_error("--debug-map shows one frame of one input: it cannot be used with several inputs");
        return a.inputs == 0 || !oo.out ? cli_usage(&cli_cmd_reconstruct) : cmd_reconstruct_batch(argc, argv, a.jobs);
    }
    memset(&j, 0, sizeof(j));
    memset(&in, 0, sizeof(in)); /* closed at done: also before it is opened */
    path = a.path;
    at = a.at;
    from = a.from;
    to = a.to;
    step = a.step;
    j.out = oo.out;
    j.number_seq = oo.number_seq;
    j.gt_path = a.gt;
    j.map_path = a.debug_map;
    if (!path || !j.out || (at < 0 && (from < 0 || to < 0)) || (at >= 0 && (from >= 0 || to >= 0)))
        return cli_usage(&cli_cmd_reconstruct);
    j.range = at < 0;
    if (at >= 0) from = to = at;
    if (from > to) return cli_usage_error("reconstruct: --from %d is after --to %d", from, to);
    if (to >= so.max_frames)
        return cli_usage_error("reconstruct: poll %d is not below --max-frames %lld (the frames of a stream read at most)", to,
                               (long long)so.max_frames);
    j.y4m = cli_frame_is_video(j.out);
    j.total = (to - from) / step + 1;
    if (!j.y4m) { /* image names are patterns, checked before any work */
        int conversions = cli_pattern_conversions(j.out);
        if (j.range && conversions != 1) {
            status = cli_usage_error("-o: a range needs a pattern with one %%d, like frame_%%05d.png ('%s')", j.out);
            goto done;
        }
        if (conversions < 0 || conversions > 1) {
            status = cli_usage_error("-o: '%s' is not a valid image name: a %% starts %%d, %%Nd or %%0Nd (N of one or two "
                                     "digits; at most one of them) or %%%% (a literal %%)", j.out);
            goto done;
        }
    }
    if (j.range && !j.y4m && j.total > CLI_MAX_RANGE_FILES) {
        status = cli_usage_error("-o: a range writes at most %ld image files; --from %d --to %d --step %d makes %lld (write a "
                                 ".y4m video, or a larger --step)", CLI_MAX_RANGE_FILES, from, to, step, (long long)j.total);
        goto done;
    }
    if (j.gt_path && j.range) { status = cli_usage_error("--gt compares one frame: use it with --at"); goto done; }
    if (j.map_path && (j.range || (rd.method != SPKR_METHOD_MAHTF && rd.method != SPKR_METHOD_DEFAULT))) {
        status = cli_usage_error("--debug-map shows one MAHTF frame: use it with --at and the mahtf method");
        goto done;
    }
    if (j.gt_path && !strcmp(j.out, "-")) {
        status = cli_usage_error("--gt prints to stdout: it cannot be used with -o - (the video goes there)");
        goto done;
    }
    j.out_index = j.y4m ? -1 : j.number_seq ? 0 : from; /* an image name is a pattern (%d takes its number, %% is a %); a video's is plain */
    j.from = from;
    j.to = to;
    j.step = step;
    j.next = from;
    j.auto_rate = rd.white_rate == 0.0f;

    /* the input: for a regular file, its size and the polls wanted are checked
       first (nothing is read yet), before the names of a long range are */
    if ((status = cli_dataset_size(&so, path, 0)) != CLI_OK) goto done; /* a data set's config.yaml, without -W/-H */
    if ((status = cli_input_open(&in, path, &so)) != CLI_OK) goto done;
    j.in = &in;
    if (in.regular && to >= in.frames) {
        status = cli_data_error("%s: poll %d is beyond the last poll %lld of the stream", in.name, to, (long long)in.frames - 1);
        goto done;
    }
    /* nothing the user gave is replaced: checked for every name before any work */
    cli_files_init(&files);
    cli_files_input(&files, "the spike file being read", path);
    cli_files_input(&files, "the ground truth", j.gt_path);
    if (j.range && !j.y4m) cli_files_output(&files, "-o", j.out, j.out_index, j.number_seq ? 1 : step, j.total);
    else cli_files_output(&files, "-o", j.out, j.out_index, 0, 1);
    if (j.map_path) cli_files_output(&files, "--debug-map", j.map_path, -1, 0, 1);
    if ((status = cli_files_check(&files)) != CLI_OK) goto done;
    if ((status = cli_frame_out_init(&j.format, j.out, oo.depth, so.format.width, so.format.height, oo.fps)) != CLI_OK)
        goto done;
    n = (size_t)so.format.width * (size_t)so.format.height;
    if (j.gt_path) {
        char err[512];
        int gw, gh;
        if (!(j.gt = cli_load_gray(j.gt_path, &gw, &gh, err, sizeof(err)))) { status = cli_data_error("%s", err); goto done; }
        if (gw != so.format.width || gh != so.format.height) {
            status = cli_data_error("%s: ground truth is %dx%d, the stream %dx%d", j.gt_path, gw, gh, so.format.width,
                                    so.format.height);
            goto done;
        }
    }
    j.gray = (uint8_t *)malloc(n);
    j.recf = (float *)malloc(n * sizeof(float));
    j.rate = (float *)malloc(n * sizeof(float));
    if (!j.gray || !j.recf || !j.rate) { status = cli_data_error("%s: out of memory", in.name); goto done; }

    rd.width = so.format.width;
    rd.height = so.format.height;
    rd.progress = frame_progress;
    rd.progress_user = &j;
    if ((rr = spkr_recon_init(&j.r, &rd)) != SPKR_OK) { status = cli_recon_error("reconstruct", rr); goto done; }
    have_recon = 1;
    first = from - j.r.history > 0 ? from - j.r.history : 0; /* the first frame poll `from` reads */
    if ((rr = spkr_recon_start_at(&j.r, first)) != SPKR_OK) { status = cli_recon_error("reconstruct", rr); goto done; }

    /* the outputs that are known already are opened before the work: a bad directory fails now */
    if (j.y4m || !j.range) {
        if ((status = cli_out_open(&j.file, j.out, j.out_index)) != CLI_OK) goto done;
    }
    if (j.y4m && (status = cli_frame_out_begin(&j.format, &j.file)) != CLI_OK) goto done;
    if (j.map_path && (status = cli_out_open(&j.map, j.map_path, -1)) != CLI_OK) goto done;

    snprintf(j.label, sizeof(j.label), "reconstruct (%s)", spkr_method_name(j.r.desc.method));
    j.progress.t0 = cli_seconds();
    status = cli_input_stream(&in, first, on_frame, &j);
    if (status == CLI_OK) status = j.status;
    if (status == CLI_OK && j.next <= j.to) { /* the data ended: its last polls become ready */
        spkr_recon_finish(&j.r);
        make_ready(&j);
        status = j.status;
        if (status == CLI_OK && j.next <= j.to) /* cannot happen: finish makes every poll of the stream ready */
            status = cli_data_error("%s: poll %lld could not be reconstructed", in.name, (long long)j.next);
    }
    if (status == CLI_OK && j.y4m) status = cli_out_close(&j.file);

done:
    cli_progress_end();
    if (have_recon) spkr_recon_free(&j.r);
    cli_input_close(&in);
    free(j.gt);
    free(j.recf);
    free(j.gray);
    free(j.rate);
    cli_frame_out_free(&j.format);
    return status; /* main() keeps the outputs, or removes them all (cli_finish) */
}
