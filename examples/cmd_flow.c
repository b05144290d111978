/* cmd_flow.c - `spikerecon flow A.png B.png -o FLOW.flo [--vis FLOW.png]`:
   dense optical flow from A to B (A(x) ~ B(x + flow(x))), written as a
   Middlebury .flo file, optionally with a colour-wheel picture. */
#include "cli.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int cmd_flow(int argc, char **argv) {
    const char *in[2] = {NULL, NULL}, *out = NULL, *vis = NULL;
    float *a = NULL, *b = NULL, *u = NULL, *v = NULL;
    uint8_t *rgb = NULL;
    int wa = 0, ha = 0, wb = 0, hb = 0, i, nin = 0, status = CLI_OK;
    char err[512];
    spkr_flow_desc d;
    spkr_result r;
    memset(&d, 0, sizeof(d));
    for (i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "-o") || !strcmp(argv[i], "--vis")) {
            if (i + 1 >= argc) return cli_usage_error("flow: %s needs a file name", argv[i]);
            if (argv[i][1] == 'o') out = argv[++i];
            else vis = argv[++i];
        } else if (argv[i][0] == '-' && argv[i][1]) {
            return cli_usage_error("flow: unknown option '%s' (usage: flow A.png B.png -o FLOW.flo [--vis FLOW.png])", argv[i]);
        } else {
            if (nin >= 2) return cli_usage_error("flow: more than two input images ('%s')", argv[i]);
            in[nin++] = argv[i];
        }
    }
    if (nin != 2 || !out) return cli_usage_error("flow: usage: flow A.png B.png -o FLOW.flo [--vis FLOW.png]");
    a = cli_load_gray(in[0], &wa, &ha, err, sizeof(err));
    if (!a) return cli_data_error("%s", err);
    b = cli_load_gray(in[1], &wb, &hb, err, sizeof(err));
    if (!b) { free(a); return cli_data_error("%s", err); }
    if (wa != wb || ha != hb) {
        status = cli_data_error("%s is %dx%d but %s is %dx%d: the images must have the same size", in[0], wa, ha, in[1], wb, hb);
        goto done;
    }
    u = (float *)malloc(sizeof(float) * (size_t)wa * (size_t)ha);
    v = (float *)malloc(sizeof(float) * (size_t)wa * (size_t)ha);
    if (!u || !v) { status = cli_data_error("%s: out of memory for a %dx%d flow", in[0], wa, ha); goto done; }
    r = spkr_flow(a, b, wa, ha, &d, u, v, NULL);
    if (r != SPKR_OK) { status = cli_data_error("%s, %s: flow failed: %s", in[0], in[1], spkr_result_string(r)); goto done; }
    r = spkr_flo_save_file(out, u, v, wa, ha); /* via out.tmp, renamed: no half-written file */
    if (r != SPKR_OK) { status = cli_data_error("%s: cannot write: %s", out, spkr_result_string(r)); goto done; }
    if (vis) {
        rgb = (uint8_t *)malloc((size_t)3 * (size_t)wa * (size_t)ha);
        if (!rgb || spkr_flow_to_rgb(u, v, wa, ha, 0, rgb) != SPKR_OK || cli_write_png_atomic(vis, rgb, wa, ha, 3) != 0) {
            status = cli_data_error("%s: cannot write the flow picture", vis);
            remove(out); /* a failed command leaves no output behind: not the .flo either */
            goto done;
        }
    }
done:
    free(a); free(b); free(u); free(v); free(rgb);
    return status;
}
