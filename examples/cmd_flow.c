/* cmd_flow.c - `spikerecon flow A.png B.png -o FLOW.flo [--vis FLOW.png]`:
   dense optical flow from A to B (A(x) ~ B(x + flow(x))), written as a
   Middlebury .flo file, optionally with a colour-wheel picture. */
#include "cli.h"
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct flow_args {
    const char *in[2], *out, *vis;
    int inputs;
} flow_args;

static int flow_image(void *user, const char *arg) {
    flow_args *a = (flow_args *)user;
    if (a->inputs >= 2) return cli_usage_error("flow: more than two input images ('%s')", arg), 0;
    a->in[a->inputs++] = arg;
    return 1;
}

static const cli_option flow_options[] = {
    {"-o", NULL, "FLOW.flo", "the flow written, a Middlebury .flo file",
     CLI_OPT_STRING, offsetof(flow_args, out), 0, 0, NULL, NULL},
    {"--vis", NULL, "FLOW.png", "a colour-wheel picture of the flow too",
     CLI_OPT_STRING, offsetof(flow_args, vis), 0, 0, NULL, NULL},
};
static const cli_group flow_group = {"options", flow_options, CLI_COUNT(flow_options)};

const cli_command cli_cmd_flow = {
    "flow",
    "A.png B.png -o FLOW.flo [--vis FLOW.png]",
    "dense optical flow from A to B (A(x) ~ B(x + flow(x)))",
    NULL,
    {&flow_group, NULL},
    flow_image,
};

int cmd_flow(int argc, char **argv) {
    flow_args args;
    void *targets[] = {&args};
    const char **in = args.in, *out, *vis;
    float *a = NULL, *b = NULL, *u = NULL, *v = NULL;
    uint8_t *rgb = NULL, *flo = NULL;
    int wa = 0, ha = 0, wb = 0, hb = 0, status = CLI_OK;
    char err[512];
    size_t flo_size = 0;
    spkr_flow_desc d;
    spkr_result r;
    static cli_files files;
    static cli_out fo, vo;
    memset(&d, 0, sizeof(d));
    memset(&args, 0, sizeof(args));
    if (!cli_parse(&cli_cmd_flow, argc, argv, targets, &args, &status)) return status;
    if (args.inputs != 2 || !args.out) return cli_usage(&cli_cmd_flow);
    out = args.out;
    vis = args.vis;
    /* nothing the user gave is replaced, and the two outputs are two files */
    cli_files_init(&files);
    cli_files_input(&files, "the first input image", in[0]);
    cli_files_input(&files, "the second input image", in[1]);
    cli_files_output(&files, "-o", out, -1, 0, 1);
    if (vis) cli_files_output(&files, "--vis", vis, -1, 0, 1);
    if ((status = cli_files_check(&files)) != CLI_OK) return status;
    a = cli_load_gray(in[0], &wa, &ha, err, sizeof(err));
    if (!a) return cli_data_error("%s", err);
    b = cli_load_gray(in[1], &wb, &hb, err, sizeof(err));
    if (!b) { free(a); return cli_data_error("%s", err); }
    if (wa != wb || ha != hb) {
        status = cli_data_error("%s is %dx%d but %s is %dx%d: the images must have the same size", in[0], wa, ha, in[1], wb, hb);
        goto done;
    }
    /* both outputs before the work: a bad directory fails now */
    if ((status = cli_out_open(&fo, out, -1)) != CLI_OK || (vis && (status = cli_out_open(&vo, vis, -1)) != CLI_OK)) goto done;
    u = (float *)malloc(sizeof(float) * (size_t)wa * (size_t)ha);
    v = (float *)malloc(sizeof(float) * (size_t)wa * (size_t)ha);
    if (!u || !v) { status = cli_data_error("%s: out of memory for a %dx%d flow", in[0], wa, ha); goto done; }
    r = spkr_flow(a, b, wa, ha, &d, u, v, NULL);
    if (r != SPKR_OK) { status = cli_data_error("%s, %s: flow failed: %s", in[0], in[1], spkr_result_string(r)); goto done; }
    /* the .flo encoded in memory, then written through the checked output */
    if ((r = spkr_flo_size(wa, ha, &flo_size)) != SPKR_OK || !(flo = (uint8_t *)malloc(flo_size)) ||
        (r = spkr_flo_encode(u, v, wa, ha, flo, flo_size)) != SPKR_OK) {
        status = cli_data_error("%s: cannot encode the flow: %s", out, spkr_result_string(flo ? r : SPKR_ERROR_OUT_OF_MEMORY));
        goto done;
    }
    if ((status = cli_out_write(&fo, flo, flo_size)) != CLI_OK || (status = cli_out_close(&fo)) != CLI_OK) goto done;
    if (vis) {
        rgb = (uint8_t *)malloc((size_t)3 * (size_t)wa * (size_t)ha);
        if (!rgb || (r = spkr_flow_to_rgb(u, v, wa, ha, 0, rgb)) != SPKR_OK) {
            status = cli_data_error("%s: cannot draw the flow picture: %s", vis, spkr_result_string(rgb ? r : SPKR_ERROR_OUT_OF_MEMORY));
            goto done;
        }
        status = cli_write_png(&vo, rgb, wa, ha, 3);
    }
done:
    free(a); free(b); free(u); free(v); free(rgb); free(flo);
    return status; /* main() keeps both outputs, or neither (cli_finish) */
}
