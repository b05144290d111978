/* cmd_reconstruct.c - `spikerecon reconstruct FILE`: images from spikes, one
   poll (--at T -o OUT.png) or a range (--from A --to B --step S -o PATTERN). */
#include "cli.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Compares with a ground-truth image and prints PSNR / SSIM. */
static int report_quality(const char *gt_path, const unsigned char *gray, int w, int h, int t) {
    char err[512];
    int gw, gh;
    size_t k, n = (size_t)w * h;
    float *gt = cli_load_gray(gt_path, &gw, &gh, err, sizeof(err)), *rec;
    if (!gt) return cli_data_error("%s", err);
    if (gw != w || gh != h) {
        free(gt);
        return cli_data_error("%s: ground truth is %dx%d, the stream %dx%d", gt_path, gw, gh, w, h);
    }
    rec = (float *)malloc(n * sizeof(float));
    if (!rec) { free(gt); return cli_data_error("out of memory"); }
    for (k = 0; k < n; k++) rec[k] = gray[k];
    printf("poll %d: PSNR %.2f dB, SSIM %.4f against %s\n", t, spkr_psnr(rec, gt, n), spkr_ssim(rec, gt, w, h), gt_path);
    free(rec);
    free(gt);
    return CLI_OK;
}

int cmd_reconstruct(int argc, char **argv) {
    cli_stream_options so;
    cli_recon_options ro;
    const char *path = NULL, *out = NULL, *gt = NULL;
    int i, status = CLI_OK, at = -1, from = -1, to = -1, step = 1, t, done = 0, total;
    double rate = 0.0;
    spkr_stream s;
    cli_reconstructor rec;
    spkr_result rr;
    float *light = NULL;
    unsigned char *gray = NULL;
    size_t n;
    cli_stream_options_default(&so);
    memset(&ro, 0, sizeof(ro));
    ro.method = CLI_METHOD_MAHTF;
    for (i = 0; i < argc; i++) {
        const char *a = argv[i], *val = i + 1 < argc ? argv[i + 1] : NULL;
        int ok = 1;
        if (cli_parse_stream_option(argc, argv, &i, &so, &status) || cli_parse_recon_option(argc, argv, &i, &ro, &status)) {
            if (status) return status;
            continue;
        }
        if ((!strcmp(a, "-o") || !strcmp(a, "--gt")) && !val) return cli_usage_error("%s needs a value", a);
        if (!strcmp(a, "-o")) out = val;
        else if (!strcmp(a, "--gt")) gt = val;
        else if (!strcmp(a, "--at")) ok = cli_parse_int(a, val, 0, 1 << 24, &at);
        else if (!strcmp(a, "--from")) ok = cli_parse_int(a, val, 0, 1 << 24, &from);
        else if (!strcmp(a, "--to")) ok = cli_parse_int(a, val, 0, 1 << 24, &to);
        else if (!strcmp(a, "--step")) ok = cli_parse_int(a, val, 1, 1 << 24, &step);
        else if (!strcmp(a, "--rate")) ok = cli_parse_double(a, val, 1e-6, 1.0, &rate);
        else if (a[0] == '-' && a[1]) return cli_usage_error("reconstruct: unknown option '%s'", a);
        else {
            if (path) return cli_usage_error("reconstruct: one FILE only ('%s' and '%s')", path, a);
            path = a;
            continue;
        }
        if (!ok) return CLI_USAGE;
        i++;
    }
    if (!path || !out || (at < 0 && (from < 0 || to < 0)) || (at >= 0 && (from >= 0 || to >= 0)))
    {
        cli_usage_error("usage: spikerecon reconstruct FILE [-W 400 -H 250 --flip vertical|none|rot180] [--rate R]\n"
                        "         --at T -o OUT.png [--gt TRUTH.png] | --from A --to B [--step S] -o frame_%%05d.png");
        fputs(cli_recon_flags_help, stderr);
        return CLI_USAGE;
    }
    if (at >= 0) from = to = at;
    if (from > to) return cli_usage_error("reconstruct: --from %d is after --to %d", from, to);
    if (at < 0) {
        char probe[4096];
        if (cli_format_path(probe, sizeof(probe), out, from) != 0 || !strchr(out, '%'))
            return cli_usage_error("-o: a range needs a pattern with one %%d, like frame_%%05d.png ('%s')", out);
    }
    if (gt && at < 0) return cli_usage_error("--gt compares one frame: use it with --at");
    if ((status = cli_load_stream(path, &so.format, so.keep_whole_frames, &s)) != CLI_OK) return status;
    if (to >= s.frames) {
        status = cli_data_error("%s: poll %d is beyond the last poll %d of the stream", path, to, s.frames - 1);
        spkr_stream_free(&s);
        return status;
    }
    if (rate == 0.0) {
        rate = spkr_auto_white_rate(&s);
        fprintf(stderr, "reconstruct: automatic exposure: white = %.4f spikes per poll (set --rate to fix it)\n", rate);
    }
    if ((rr = cli_reconstructor_init(&rec, &s, &ro)) != SPKR_OK) {
        status = rr == SPKR_ERROR_INVALID_ARGUMENT ? cli_usage_error("reconstruct: these options do not fit together (%s)",
                                                                     spkr_result_string(rr))
                                                   : cli_data_error("%s: %s", path, spkr_result_string(rr));
        spkr_stream_free(&s);
        return status;
    }
    n = (size_t)s.width * (size_t)s.height;
    light = (float *)malloc(n * sizeof(float));
    gray = (unsigned char *)malloc(n);
    if (!light || !gray) status = cli_data_error("out of memory");
    total = (to - from) / step + 1;
/* an error message starts a line of its own, not the end of the progress line */
#define END_PROGRESS() do { if (total > 1 && done > 0) fputc('\n', stderr); } while (0)
    for (t = from; t <= to && status == CLI_OK; t += step) {
        char file[4096];
        spkr_result r = cli_reconstruct_frame(&rec, t, light);
        if (r != SPKR_OK) { END_PROGRESS(); status = cli_data_error("%s: poll %d: %s", path, t, spkr_result_string(r)); break; }
        spkr_rate_to_gray(light, n, (float)rate, gray);
        if (gt && (status = report_quality(gt, gray, s.width, s.height, t)) != CLI_OK) break; /* before writing */
        if (cli_format_path(file, sizeof(file), out, t) != 0) { END_PROGRESS(); status = cli_usage_error("-o: bad pattern '%s'", out); break; }
        if (cli_write_png_atomic(file, gray, s.width, s.height, 1) != 0) { END_PROGRESS(); status = cli_data_error("%s: cannot write", file); break; }
        done++;
        if (total > 1) fprintf(stderr, "\rreconstruct: %d / %d frames (%s)", done, total, cli_method_name(ro.method));
    }
    if (total > 1 && status == CLI_OK) fputc('\n', stderr);
    if (status != CLI_OK && at < 0) { /* a failed range leaves no frames behind (as simulate does) */
        int u;
        char file[4096];
        for (u = from; u < t; u += step)
            if (cli_format_path(file, sizeof(file), out, u) == 0) remove(file);
    }
#undef END_PROGRESS
    cli_reconstructor_free(&rec);
    free(light);
    free(gray);
    spkr_stream_free(&s);
    return status;
}
