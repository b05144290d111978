/* cmd_demo.c - `spikerecon demo`: the main job on a built-in scene, no data
   files needed. Simulates the test scene moving under the sensor and feeds
   each frame, as it is made, to one streaming reconstructor per method; each
   rebuilds the middle poll. Ground truth and results go side by side into one
   PNG, with PSNR and SSIM of each printed. */
#include "cli.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEMO_W 240
#define DEMO_H 160
#define DEMO_POLLS 81
#define DEMO_METHODS 4

static const cli_option demo_options[] = {
    {"-o", NULL, "demo.png", "the picture written: the ground truth, then each method (demo.png)", CLI_OPT_STRING, 0, 0, 0,
     NULL, NULL},
};
static const cli_group demo_group = {"options", demo_options, CLI_COUNT(demo_options)};

const cli_command cli_cmd_demo = {
    "demo",
    "[-o demo.png]",
    "simulate a moving built-in scene, reconstruct it with each method, compare (no data files needed)",
    NULL,
    {&demo_group, NULL},
    NULL,
};

int cmd_demo(int argc, char **argv) {
    const char *out = "demo.png";
    static const struct { const char *label; spkr_method method; int window, tfi_m; } methods[DEMO_METHODS] = {
        {"TFI (m=1)", SPKR_METHOD_TFI, 0, 1},
        {"TFP (13 polls)", SPKR_METHOD_TFP, 13, 0},
        {"TFP (41 polls)", SPKR_METHOD_TFP, 41, 0},
        {"MAHTF", SPKR_METHOD_MAHTF, 0, 0},
    };
    const int key = DEMO_POLLS / 2, sw = 320, sh = 220;
    const size_t n = (size_t)DEMO_W * DEMO_H;
    float *scene, *gt, *rec;
    unsigned char *sheet, *gray, *frame;
    spkr_sim_desc d;
    spkr_image im;
    spkr_sim sim;
    spkr_recon rc[DEMO_METHODS];
    int made[DEMO_METHODS];
    double psnr[DEMO_METHODS], ssim[DEMO_METHODS];
    spkr_result r = SPKR_OK;
    int m, status = CLI_OK, x, y, t, inited = 0, have_sim = 0;
    static cli_out o;
    void *targets[] = {&out};
    if (!cli_parse(&cli_cmd_demo, argc, argv, targets, NULL, &status)) return status;
    if ((status = cli_out_open(&o, out, -1)) != CLI_OK) return status; /* before the work: a bad directory fails now */
    scene = (float *)malloc((size_t)sw * sh * sizeof(float));
    gt = (float *)malloc(n * sizeof(float));
    rec = (float *)malloc(n * sizeof(float));
    gray = (unsigned char *)malloc(n);
    frame = (unsigned char *)malloc(n / 8);
    sheet = (unsigned char *)calloc(n * (size_t)(DEMO_METHODS + 1), 1);
    if (!scene || !gt || !rec || !gray || !frame || !sheet) { status = cli_data_error("demo: out of memory"); goto done; }
    spkr_sim_test_scene(sw, sh, scene);
    memset(&d, 0, sizeof(d));
    im.width = sw; im.height = sh; im.pixels = scene;
    d.images = &im;
    d.image_count = 1;
    d.width = DEMO_W;
    d.height = DEMO_H;
    d.motion.vx = 0.4;  /* pixels per poll: 32 px over the 81 polls */
    d.motion.vy = 0.15;
    d.rate = 0.6f;
    d.seed = 1;
    if ((r = spkr_sim_init(&sim, &d)) != SPKR_OK) { status = cli_data_error("demo: simulation failed: %s", spkr_result_string(r)); goto done; }
    have_sim = 1;
    for (m = 0; m < DEMO_METHODS; m++, inited++) { /* one reconstructor per method, all fed the same frames */
        spkr_recon_desc rd;
        memset(&rd, 0, sizeof(rd));
        rd.width = DEMO_W;
        rd.height = DEMO_H;
        rd.method = methods[m].method;
        rd.tfp.window = methods[m].window;
        rd.tfi.cycles = methods[m].tfi_m;
        rd.white_rate = d.rate;
        made[m] = 0;
        if ((r = spkr_recon_init(&rc[m], &rd)) != SPKR_OK) {
            status = cli_data_error("demo: %s: %s", methods[m].label, spkr_result_string(r));
            goto done;
        }
    }
    spkr_sim_ground_truth(&sim, key, gt);
    printf("demo: %dx%d sensor, %d polls, scene moving (%.2f, %.2f) px per poll; poll %d rebuilt:\n", DEMO_W, DEMO_H,
           DEMO_POLLS, d.motion.vx, d.motion.vy, key);
    for (y = 0; y < DEMO_H; y++) /* ground truth first, then one column per method */
        for (x = 0; x < DEMO_W; x++)
            sheet[(size_t)y * DEMO_W * (DEMO_METHODS + 1) + x] = (unsigned char)(gt[(size_t)y * DEMO_W + x] + 0.5f);
    for (t = 0; t <= DEMO_POLLS && status == CLI_OK; t++) {
        if (t < DEMO_POLLS && (r = spkr_sim_step(&sim, frame)) != SPKR_OK) {
            status = cli_data_error("demo: simulation failed: %s", spkr_result_string(r));
            break;
        }
        for (m = 0; m < DEMO_METHODS && status == CLI_OK; m++) {
            size_t k;
            r = t < DEMO_POLLS ? spkr_recon_push(&rc[m], frame) : spkr_recon_finish(&rc[m]);
            if (r != SPKR_OK || made[m] || spkr_recon_ready(&rc[m], key) != SPKR_OK) {
                if (r != SPKR_OK) status = cli_data_error("demo: %s: %s", methods[m].label, spkr_result_string(r));
                continue;
            }
            if ((r = spkr_recon_frame_gray(&rc[m], key, gray)) != SPKR_OK) {
                status = cli_data_error("demo: %s: %s", methods[m].label, spkr_result_string(r));
                break;
            }
            made[m] = 1;
            for (k = 0; k < n; k++) rec[k] = gray[k];
            psnr[m] = spkr_psnr(rec, gt, n); /* printed below in the order of the columns */
            ssim[m] = spkr_ssim(rec, gt, DEMO_W, DEMO_H);
            for (y = 0; y < DEMO_H; y++)
                memcpy(sheet + (size_t)y * DEMO_W * (DEMO_METHODS + 1) + (size_t)(m + 1) * DEMO_W,
                       gray + (size_t)y * DEMO_W, DEMO_W);
        }
    }
    for (m = 0; m < DEMO_METHODS && status == CLI_OK; m++)
        if (!made[m]) status = cli_data_error("demo: %s: poll %d was never ready", methods[m].label, key);
        else printf("  %-16s PSNR %6.2f dB  SSIM %.4f\n", methods[m].label, psnr[m], ssim[m]);
    if (status == CLI_OK) status = cli_write_png(&o, sheet, DEMO_W * (DEMO_METHODS + 1), DEMO_H, 1);
    if (status == CLI_OK) status = cli_finish(status); /* in place before it is announced */
    if (status == CLI_OK) printf("demo: wrote %s (left to right: ground truth, then the methods above)\n", out);
done:
    for (m = 0; m < inited; m++) spkr_recon_free(&rc[m]);
    if (have_sim) spkr_sim_free(&sim);
    free(scene); free(gt); free(rec); free(gray); free(frame); free(sheet);
    return status;
}
