/* spikerecon.c - the `spikerecon` command-line tool: one subcommand a job.
   Run `spikerecon help` for the list; each subcommand lives in cmd_<name>.c,
   what they share in cli.c and cli_image.c. This file also holds the one
   copy of the spikerecon implementation the tool links. */
#define SPIKERECON_IMPLEMENTATION
#include "cli.h"
#include <stdio.h>
#include <string.h>

int cmd_info(int argc, char **argv);
int cmd_simulate(int argc, char **argv);
int cmd_reconstruct(int argc, char **argv);
int cmd_flow(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_eval(int argc, char **argv);
int cmd_camera(int argc, char **argv);
/* each command's options and usage (cmd_<name>.c) */
extern const cli_command cli_cmd_info, cli_cmd_simulate, cli_cmd_reconstruct, cli_cmd_flow, cli_cmd_demo, cli_cmd_eval,
    cli_cmd_camera;

typedef struct command { int (*run)(int argc, char **argv); const cli_command *spec; } command;

static const command commands[] = {
    {cmd_info, &cli_cmd_info},
    {cmd_simulate, &cli_cmd_simulate},
    {cmd_reconstruct, &cli_cmd_reconstruct},
    {cmd_flow, &cli_cmd_flow},
    {cmd_eval, &cli_cmd_eval},
    {cmd_demo, &cli_cmd_demo},
#ifdef SPKR_CLI_CAMERA /* a build with hidapi (see the Makefile) */
    {cmd_camera, &cli_cmd_camera},
#endif
};

/* The overview: each command's forms (the synopsis lines of its table) and what it does. */
static void usage(FILE *f) {
    size_t i;
    fprintf(f, "spikerecon %s - spike camera reconstruction\nusage:\n", spkr_version());
    for (i = 0; i < sizeof(commands) / sizeof(commands[0]); i++) {
        const cli_command *c = commands[i].spec;
        const char *line = c->synopsis;
        while (*line) {
            size_t len = strcspn(line, "\n");
            fprintf(f, "  spikerecon %s %.*s\n", c->name, (int)len, line);
            line += len;
            if (*line) line++;
        }
        fprintf(f, "      %s\n", c->about);
    }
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
               "  CMD --help (or -h): its usage with every option on stdout; CMD --version: the version\n");
    fprintf(f, "exit status: 0 success, 1 bad usage, 2 bad input data or a failed write\n");
}

int main(int argc, char **argv) {
    size_t i;
    if (argc < 2) { usage(stderr); return CLI_USAGE; }
    if (!strcmp(argv[1], "help") || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) { usage(stdout); return cli_finish(CLI_OK); }
    if (!strcmp(argv[1], "--version")) { printf("spikerecon %s\n", spkr_version()); return cli_finish(CLI_OK); }
    for (i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
        if (!strcmp(argv[1], commands[i].spec->name)) {
            int status;
            cli_catch_signals(); /* a command stopped by a signal removes what it wrote, then dies of it */
            status = cli_finish(commands[i].run(argc - 2, argv + 2)); /* its outputs, kept or removed */
            cli_reraise();
            return status;
        }
    fprintf(stderr, "spikerecon: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return CLI_USAGE;
}
