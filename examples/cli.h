/* cli.h - what the subcommands of the `spikerecon` tool share: exit codes,
   messages and progress, option parsing, image files, output files written
   through a temporary, and the streaming reader of spike files. */
#ifndef SPKR_CLI_H
#define SPKR_CLI_H
#include "../spikerecon.h"
#include <stdio.h>

/* Exit status: 0 success, 1 bad usage, 2 bad input data (or a failed write). */
enum { CLI_OK = 0, CLI_USAGE = 1, CLI_DATA = 2 };

/* Print "spikerecon: <message>" on stderr and return the status to exit with.
   A message always starts a line of its own, also after a progress line. */
int cli_usage_error(const char *fmt, ...);
int cli_data_error(const char *fmt, ...);
/* A note on stderr, as it is (e.g. "reconstruct: automatic exposure ..."). */
void cli_note(const char *fmt, ...);
/* A progress line on stderr ("\r" then the text, no newline); the next
   message or cli_progress_end starts a new line. */
void cli_progress(const char *fmt, ...);
void cli_progress_end(void);
/* Seconds on a monotonic clock (for rates in progress lines). */
double cli_seconds(void);

/* SIGINT, SIGTERM, SIGHUP: the commands that write files stop at the next
   frame, remove what they wrote, and main() then dies of the signal. */
void cli_catch_signals(void);
int cli_interrupted(void);      /* the signal caught, 0 when none */
void cli_reraise(void);         /* dies of the caught signal, if any */

/* Option values; each returns 0 and reports a usage error when `text` is not
   a number in [lo, hi]. */
int cli_parse_int(const char *flag, const char *text, long lo, long hi, int *out);
int cli_parse_double(const char *flag, const char *text, double lo, double hi, double *out);
/* A list like "10,20,30" into out (at most cap values); returns the count or -1. */
int cli_parse_int_list(const char *flag, const char *text, int *out, int cap);
/* Parses a --flip value. */
int cli_parse_flip(const char *text, spkr_orientation *out);

/* Loads an image file as gray levels 0..255 (RGB is converted to luma,
   Rec. 601). Returns NULL with a message in err on failure. free() it. */
float *cli_load_gray(const char *path, int *width, int *height, char *err, size_t err_size);

/* An output file written as path.tmp (created exclusively: an existing
   path.tmp is never overwritten) and renamed over path by cli_out_commit, so
   a failed or interrupted write leaves nothing behind. Writes are checked;
   the first failure sticks. Functions return 0, or -1 with errno set. */
typedef struct cli_out {
    FILE *f;
    const char *path;
    char tmp[4200];
    int err;                    /* errno of the first failed write, 0 if none */
} cli_out;
int cli_out_open(cli_out *o, const char *path);
int cli_out_write(cli_out *o, const void *data, size_t size);
int cli_out_commit(cli_out *o); /* flush, close, rename; on failure the temporary is removed */
void cli_out_abort(cli_out *o); /* close and remove the temporary */
/* "PATH: cannot write: REASON" for a failed cli_out_* call (errno). */
int cli_write_error(const char *path, int err);

/* Writes an 8-bit PNG (1 or 3 channels) through cli_out. Returns 0, or -1
   with errno set. */
int cli_write_png_atomic(const char *path, const unsigned char *pixels, int width, int height, int channels);
/* Expands one integer into a printf-style pattern with a single %d-like
   conversion (frame_%05d.png); a pattern without one is used as it is. */
int cli_format_path(char *out, size_t out_size, const char *pattern, int value);
/* Nonzero when both paths name the same existing file (so an output would
   replace an input the user gave). */
int cli_same_file(const char *a, const char *b);
/* Nonzero when path ends with suffix, ignoring ASCII case. */
int cli_has_suffix(const char *path, const char *suffix);

/* Stream-format flags shared by the subcommands that read spike files:
   -W, -H, --flip, --row-tags, --keep-whole-frames. If argv[*i] is one of them,
   consumes it (and its value), sets *status on a bad value and returns 1. */
typedef struct cli_stream_options {
    spkr_format format;
    int keep_whole_frames;
    int size_given;             /* -W or -H was given (else a data set's config.yaml may set the size) */
} cli_stream_options;
void cli_stream_options_default(cli_stream_options *o);
int cli_parse_stream_option(int argc, char **argv, int *i, cli_stream_options *o, int *status);

/* A spike file read frame by frame in constant memory: a regular file (its
   size checked when opened, seeks to the first frame wanted) or any other
   source, `-` being stdin (read in order; its size is checked when the data
   ends). */
typedef struct cli_input {
    const char *name;           /* for messages: the path, or "stdin" */
    FILE *f;
    int is_stdin, regular;
    cli_stream_options opt;
    size_t frame_bytes;         /* bytes per stored frame */
    int64_t frames;             /* whole frames: known from the start for a regular
                                   file, else once the data ended; -1 until then */
    uint64_t bytes;             /* bytes of the source seen (skipped or read) */
    uint64_t limit;             /* regular file: bytes of its whole frames */
    int ended;                  /* the data ended */
} cli_input;
/* Checks the format (usage error) and opens the file; for a regular file,
   checks its size (data errors as for a whole-file decode; with
   --keep-whole-frames a trailing partial frame is reported and left out). */
int cli_input_open(cli_input *in, const char *path, const cli_stream_options *o);
/* Frames from `first` on (seek, or read and discard), through a push decoder
   into on_frame, read in chunks of at most one stored frame, until on_frame
   asks to stop or the data ends (in->ended). At the end of the data the size
   is checked: "no frames", "less than one frame", "not a whole number of
   frames" (unless --keep-whole-frames) are data errors. Returns CLI_OK or the
   status of the message printed (read errors, interruption). */
int cli_input_stream(cli_input *in, int64_t first, spkr_frame_fn on_frame, void *user);
void cli_input_close(cli_input *in);

/* Reconstruction flags shared by `reconstruct` and `demo`: they fill an
   spkr_recon_desc (method, preset, TFI, TFP and filter fields, white rate,
   workers). If argv[*i] is one of them, consumes it and returns 1. */
void cli_recon_desc_default(spkr_recon_desc *d);
int cli_parse_recon_option(int argc, char **argv, int *i, spkr_recon_desc *d, int *status);
/* The reconstruction flags, for usage messages. */
extern const char cli_recon_flags_help[];
/* A recon desc refused by spkr_recon_init: a usage error for options that do
   not fit together, else a data error naming `what`. */
int cli_recon_error(const char *what, spkr_result r);

#endif
