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

#endif
