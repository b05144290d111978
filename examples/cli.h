/* cli.h - what the subcommands of the `spikerecon` tool share: exit codes,
   option parsing, image files, atomic output. */
#ifndef SPKR_CLI_H
#define SPKR_CLI_H
#include "../spikerecon.h"

/* Exit status: 0 success, 1 bad usage, 2 bad input data (or a failed write). */
enum { CLI_OK = 0, CLI_USAGE = 1, CLI_DATA = 2 };

/* Print "spikerecon: <message>" on stderr and return the status to exit with. */
int cli_usage_error(const char *fmt, ...);
int cli_data_error(const char *fmt, ...);

/* Option values; each returns 0 and reports a usage error when `text` is not
   a number in [lo, hi]. */
int cli_parse_int(const char *flag, const char *text, long lo, long hi, int *out);
int cli_parse_double(const char *flag, const char *text, double lo, double hi, double *out);
/* A list like "10,20,30" into out (at most cap values); returns the count or -1. */
int cli_parse_int_list(const char *flag, const char *text, int *out, int cap);

/* Loads an image file as gray levels 0..255 (RGB is converted to luma,
   Rec. 601). Returns NULL with a message in err on failure. free() it. */
float *cli_load_gray(const char *path, int *width, int *height, char *err, size_t err_size);
/* Writes an 8-bit gray PNG through a temporary file renamed over path, so a
   failed write leaves nothing behind. Returns 0 on success. */
int cli_write_png_atomic(const char *path, const unsigned char *gray, int width, int height, int channels);
/* Expands one integer into a printf-style pattern with a single %d-like
   conversion (frame_%05d.png); a pattern without one is used as it is. */
int cli_format_path(char *out, size_t out_size, const char *pattern, int value);

/* Decodes a spike file, turning every failure into a one-line message naming
   the file and the reason. Returns CLI_OK or CLI_DATA. */
int cli_load_stream(const char *path, const spkr_format *format, int keep_whole_frames, spkr_stream *out);
/* Parses a --flip value. */
int cli_parse_flip(const char *text, spkr_orientation *out);


/* Stream-format flags shared by the subcommands that read spike files:
   -W, -H, --flip, --row-tags, --keep-whole-frames. If argv[*i] is one of them,
   consumes it (and its value), sets *status on a bad value and returns 1. */
typedef struct cli_stream_options {
    spkr_format format;
    int keep_whole_frames;
} cli_stream_options;
void cli_stream_options_default(cli_stream_options *o);
int cli_parse_stream_option(int argc, char **argv, int *i, cli_stream_options *o, int *status);

/* Reconstruction methods, shared by `reconstruct` and `demo`. */
typedef enum cli_method { CLI_METHOD_MAHTF, CLI_METHOD_STF, CLI_METHOD_LTF, CLI_METHOD_TFI, CLI_METHOD_TFP } cli_method;
typedef struct cli_recon_options {
    cli_method method;     /* default: MAHTF */
    int window;            /* TFP window, or the MAHTF temporal window, polls (0 = 41 / 40) */
    int tfi_m;             /* TFI spikes on each side (0 = 1); also MAHTF's preliminary TFI */
    int tfi_search;        /* TFI search radius, polls (0 = 40) */
    spkr_mahtf_desc mahtf; /* the MAHTF options (method, window and TFI m are set from the above) */
} cli_recon_options;
/* Parses a method name; returns 0 (after a usage error) when unknown. */
int cli_parse_method(const char *text, cli_method *out);
const char *cli_method_name(cli_method m);
/* If argv[*i] is a reconstruction flag, consumes it and returns 1. */
int cli_parse_recon_option(int argc, char **argv, int *i, cli_recon_options *o, int *status);
/* The reconstruction flags, for usage messages. */
extern const char cli_recon_flags_help[];

/* Reconstructs many polls of one stream, keeping what the method can reuse
   between neighbouring polls (MAHTF's cached preliminary frames). */
typedef struct cli_reconstructor {
    const spkr_stream *stream;
    cli_recon_options options;
    spkr_mahtf_ctx ctx;
    int has_ctx;
} cli_reconstructor;
spkr_result cli_reconstructor_init(cli_reconstructor *r, const spkr_stream *s, const cli_recon_options *o);
/* Light of poll t in spikes per poll, width*height floats. */
spkr_result cli_reconstruct_frame(cli_reconstructor *r, int t, float *rate);
void cli_reconstructor_free(cli_reconstructor *r);

#endif
