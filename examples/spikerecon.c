/* spikerecon.c - the `spikerecon` command-line tool: one subcommand a job.
   Run `spikerecon help` for the list; each subcommand lives in cmd_<name>.c,
   what they share in cli.c and cli_image.c. This file also holds the one
   copy of the spikerecon implementation the tool links. */
#define _POSIX_C_SOURCE 200809L /* dup2 */
#define SPIKERECON_IMPLEMENTATION
#include "cli.h"
#include <stdio.h>
#include <string.h>
#include <unistd.h>

int cmd_info(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_reconstruct(int argc, char **argv);
int cmd_flow(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_eval(int argc, char **argv);
int cmd_camera(int argc, char **argv);

typedef struct command { const char *name; int (*run)(int argc, char **argv); const char *usage; } command;

static const command commands[] = {
    {"info", cmd_info, "info FILE|- [-W 400 -H 250] [--flip vertical|none|rot180] [--row-tags BITS] [--keep-whole-frames]\n"
     "              [--max-frames N]\n"
     "              info --guess-size FILE: the candidate frame sizes, most plausible first"},
    {"simulate", cmd_simulate, "simulate IMAGE -o OUT.dat [--frames N --vx --vy --rot --zoom --rate --photons --dark --seed --gt-at LIST --gt-prefix P]"},
    {"reconstruct", cmd_reconstruct, "reconstruct FILE|- [--method mahtf|stf|ltf|tfi|tfp] [--preset P] [--window L] [--rate R] [--workers N]\n"
     "              --at T -o OUT.png|.pgm|.pfm|.y4m|- [--depth 8|16] [--gt TRUTH.png]\n"
     "              (or --from A --to B [--step S] -o frame_%05d.png|.pgm|.pfm|OUT.y4m|- [--number poll|seq] [--fps N])\n"
     "              (`spikerecon reconstruct` alone lists every reconstruction flag)\n"
     "              reconstruct A.dat B.dat ... [-j N] ... -o out/%n_%05d.png|out/%n.y4m [--gt gt/%n.png]: several inputs"},
    {"flow", cmd_flow, "flow A.png B.png -o FLOW.flo [--vis FLOW.png]"},
    {"eval", cmd_eval, "eval DATASET|FILE.dat|LIST... [--methods mahtf:fast,tfp,...] [-j N] [--csv OUT.csv] [--shard K/N]\n"
     "              eval --merge A.csv B.csv ... [--csv ALL.csv]: PSNR, SSIM and time per file, mean and spread"},
    {"demo", cmd_demo, "demo [-o demo.png]: simulate a moving built-in scene, reconstruct it, compare"},
#ifdef SPKR_CLI_CAMERA /* a build with hidapi (see the Makefile) */
    {"camera", cmd_camera, "camera --list | --vid HEX --pid HEX [--serial S] [--record OUT.dat] [--seconds S] [--preview PREVIEW.png|.pgm|.pfm]"},
#endif
};

static void usage(FILE *f) {
    size_t i;
    fprintf(f, "spikerecon %s - spike camera reconstruction\nusage:\n", spkr_version());
    for (i = 0; i < sizeof(commands) / sizeof(commands[0]); i++) fprintf(f, "  spikerecon %s\n", commands[i].usage);
    fprintf(f, "FILE - reads the spike stream from stdin; -o - writes a y4m video to stdout; the extension of -o\n"
               "  gives the format: .png (8 bit, --depth 16: 16 bit), .pgm (P5), .pfm (float spikes per poll), .y4m\n");
    fprintf(f, "limits, checked before any work:\n"
               "  -W, -H 1..16384 with W*H at most 67108864; --row-tags 0..4096; a stream is read for at most\n"
               "    --max-frames frames (1..2147483647, default 16777216)\n"
               "  --at, --from, --to 0..2147483647, --step 1..2147483647; a range writes at most 1000000 image files;\n"
               "    a pattern has one %%d, %%Nd or %%0Nd (N: two digits at most), %%%% for a literal %%\n"
               "  simulate: --frames 1..2147483647, --gt-at at most 256 polls below --frames, none twice,\n"
               "    --seed 0..18446744073709551615\n"
               "  images: PNG, binary PGM (P5) and PPM (P6) only, at most 16384 per side and 67108864 pixels;\n"
               "    a PNG file at most twice its raw pixel data + 16 MiB\n"
               "outputs: written to a temporary beside the file and renamed when the command succeeded; a FIFO or\n"
               "  a device (/dev/null, /dev/stdout) is written in place, never replaced\n");
    fprintf(f, "every command: -q, --quiet  no progress, no notes (errors are still printed);\n"
               "  CMD --help (or -h) alone: its usage on stdout\n");
    fprintf(f, "exit status: 0 success, 1 bad usage, 2 bad input data or a failed write\n");
}

/* `spikerecon CMD --help` (or -h): the usage CMD prints when it is run
   without arguments, on stdout, status 0. demo runs without arguments, so
   it has its line of the table. */
static int command_help(const command *c) {
    static char *no_args[] = {NULL};
    int status;
    if (!strcmp(c->name, "demo")) {
        printf("usage: spikerecon %s\n", c->usage);
        return cli_finish(CLI_OK);
    }
    fflush(stdout);
    fflush(stderr);
    if (dup2(STDOUT_FILENO, STDERR_FILENO) < 0) return cli_data_error("--help: cannot write the usage to stdout");
    cli_help_mode = 1;
    status = c->run(0, no_args);
    cli_help_mode = 0;
    return cli_finish(status == CLI_USAGE ? CLI_OK : status);
}

int main(int argc, char **argv) {
    size_t i;
    if (argc < 2) { usage(stderr); return CLI_USAGE; }
    if (!strcmp(argv[1], "help") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) { usage(stdout); return cli_finish(CLI_OK); }
    if (!strcmp(argv[1], "--version")) { printf("spikerecon %s\n", spkr_version()); return cli_finish(CLI_OK); }
    for (i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
        if (!strcmp(argv[1], commands[i].name)) {
            int status;
            if (argc == 3 && (!strcmp(argv[2], "--help") || !strcmp(argv[2], "-h"))) return command_help(&commands[i]);
            cli_catch_signals(); /* a command stopped by a signal removes what it wrote, then dies of it */
            status = cli_finish(commands[i].run(argc - 2, argv + 2)); /* its outputs, kept or removed */
            cli_reraise();
            return status;
        }
    fprintf(stderr, "spikerecon: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return CLI_USAGE;
}
