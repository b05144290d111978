/* cmd_demo.c - `spikerecon demo`: the main job on a built-in scene, no data
   files needed. Simulates the test scene moving under the sensor, rebuilds
   the middle poll with each method and writes ground truth and results side
   by side as one PNG, printing PSNR and SSIM of each. */
#include "cli.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEMO_W 240
#define DEMO_H 160
#define DEMO_POLLS 81

int cmd_demo(int argc, char **argv) {
    const char *out = "demo.png";
    static const struct { const char *label; cli_method method; int window, tfi_m; } methods[] = {
        {"TFI (m=1)", CLI_METHOD_TFI, 0, 1},
        {"TFP (13 polls)", CLI_METHOD_TFP, 13, 0},
        {"TFP (41 polls)", CLI_METHOD_TFP, 41, 0},
        {"MAHTF", CLI_METHOD_MAHTF, 0, 0},
    };
    const int count = (int)(sizeof(methods) / sizeof(methods[0]));
    const int key = DEMO_POLLS / 2, sw = 320, sh = 220;
    const size_t n = (size_t)DEMO_W * DEMO_H;
    float *scene, *gt, *light, *rec;
    unsigned char *sheet, *gray;
    spkr_sim_desc d;
    spkr_image im;
    spkr_sim sim;
    spkr_stream s;
    spkr_result r;
    int i, m, status = CLI_OK, x, y;
    for (i = 0; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc) out = argv[++i];
        else return cli_usage_error("usage: spikerecon demo [-o demo.png]");
    }
    scene = (float *)malloc((size_t)sw * sh * sizeof(float));
    gt = (float *)malloc(n * sizeof(float));
    light = (float *)malloc(n * sizeof(float));
    rec = (float *)malloc(n * sizeof(float));
    gray = (unsigned char *)malloc(n);
    sheet = (unsigned char *)calloc(n * (size_t)(count + 1), 1);
    if (!scene || !gt || !light || !rec || !gray || !sheet) return cli_data_error("demo: out of memory");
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
    r = spkr_sim_init(&sim, &d);
    if (r == SPKR_OK) r = spkr_simulate(&d, DEMO_POLLS, &s);
    if (r != SPKR_OK) return cli_data_error("demo: simulation failed: %s", spkr_result_string(r));
    spkr_sim_ground_truth(&sim, key, gt);
    printf("demo: %dx%d sensor, %d polls, scene moving (%.2f, %.2f) px per poll; poll %d rebuilt:\n", DEMO_W, DEMO_H,
           DEMO_POLLS, d.motion.vx, d.motion.vy, key);
    for (y = 0; y < DEMO_H; y++) /* ground truth first, then one column per method */
        for (x = 0; x < DEMO_W; x++) sheet[(size_t)y * DEMO_W * (count + 1) + x] = (unsigned char)(gt[(size_t)y * DEMO_W + x] + 0.5f);
    for (m = 0; m < count && status == CLI_OK; m++) {
        size_t k;
        cli_recon_options o;
        cli_reconstructor rc;
        memset(&o, 0, sizeof(o));
        o.method = methods[m].method;
        o.window = methods[m].window;
        o.tfi_m = methods[m].tfi_m;
        r = cli_reconstructor_init(&rc, &s, &o);
        if (r == SPKR_OK) r = cli_reconstruct_frame(&rc, key, light);
        cli_reconstructor_free(&rc);
        if (r != SPKR_OK) { status = cli_data_error("demo: %s: %s", methods[m].label, spkr_result_string(r)); break; }
        spkr_rate_to_gray(light, n, d.rate, gray);
        for (k = 0; k < n; k++) rec[k] = gray[k];
        printf("  %-16s PSNR %6.2f dB  SSIM %.4f\n", methods[m].label, spkr_psnr(rec, gt, n), spkr_ssim(rec, gt, DEMO_W, DEMO_H));
        for (y = 0; y < DEMO_H; y++)
            memcpy(sheet + (size_t)y * DEMO_W * (count + 1) + (size_t)(m + 1) * DEMO_W, gray + (size_t)y * DEMO_W, DEMO_W);
    }
    if (status == CLI_OK && cli_write_png_atomic(out, sheet, DEMO_W * (count + 1), DEMO_H, 1) != 0)
        status = cli_data_error("%s: cannot write", out);
    if (status == CLI_OK) printf("demo: wrote %s (left to right: ground truth, then the methods above)\n", out);
    spkr_stream_free(&s);
    spkr_sim_free(&sim);
    free(scene); free(gt); free(light); free(rec); free(gray); free(sheet);
    return status;
}
