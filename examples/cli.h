/* cli.h - what the programs of examples/ share (the `spikerecon` tool and
   camera_capture): exit codes, messages and progress, signals, option
   parsing with bounds, the checked output files, image files, and the
   streaming reader of spike files.

   cli.c holds everything but the image codecs, which are in cli_image.c
   (PNG through stb_image / stb_image_write, PGM and PPM read by our own
   code); neither holds the spikerecon implementation (spikerecon.c and
   camera_capture.c define SPIKERECON_IMPLEMENTATION). POSIX is needed. */
#ifndef SPKR_CLI_H
#define SPKR_CLI_H
#include "../spikerecon.h"
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* Exit status: 0 success, 1 bad usage, 2 bad input data (or a failed write). */
enum { CLI_OK = 0, CLI_USAGE = 1, CLI_DATA = 2 };

/* --- bounds of what a user or a file controls (docs/bad-inputs.md) --------- */
#define CLI_MAX_POLL 2147483647L          /* --at, --from, --to, --step, --frames, --max-frames */
#define CLI_DEFAULT_MAX_FRAMES 16777216L  /* --max-frames when not given: frames of a stream read at most */
#define CLI_MAX_RANGE_FILES 1000000L      /* PNG files of one reconstruct range */
#define CLI_MAX_PATTERN_WIDTH 99          /* %0Nd in an output pattern: N of at most two digits */
#define CLI_PATH_MAX 4096                 /* bytes of a path, with its terminating NUL */
#define CLI_MAX_JOBS 64                   /* -j of reconstruct and eval: worker processes */

#define CLI_STRING(x) #x
#define CLI_NUMBER(macro) CLI_STRING(macro) /* the value of a macro, as text (for usage texts) */

/* The first word of every message ("spikerecon"; camera_capture sets its own). */
extern const char *cli_program;

/* Print "<program>: <message>" on stderr and return the status to exit with.
   A message always starts a line of its own, also after a progress line. */
int cli_usage_error(const char *fmt, ...);
int cli_data_error(const char *fmt, ...);
/* A note on stderr, as it is (e.g. "reconstruct: automatic exposure ..."). */
void cli_note(const char *fmt, ...);
/* -q/--quiet (an option of every command, cli_parse sets it): no progress
   and no notes (errors are still printed, results still go to stdout). */
extern int cli_quiet;
/* A progress line on stderr. On a terminal it is redrawn in place ("\r",
   no newline; the next message or cli_progress_end starts a new line);
   elsewhere (a file, a pipe) each is a line of its own. */
void cli_progress(const char *fmt, ...);
void cli_progress_end(void);
/* Progress over a sequence of `total` frames, `done` of them made (a
   fraction counts: the library's progress callback reports the stages of
   the frame being made). On a terminal a bar with the percentage and an ETA,
   redrawn at most 10 times a second; elsewhere a plain line every 2 s and
   one when done reaches total. Zero-initialize the state, then set t0 to
   cli_seconds() when the work starts. */
typedef struct cli_progress_state {
    double t0, last;
    int shown, finished;
    const char *unit;  /* what is counted, plural ("frames" when NULL) */
} cli_progress_state;
void cli_progress_bar(cli_progress_state *p, const char *what, double done, int64_t total);
/* Seconds on a monotonic clock (for rates in progress lines). */
double cli_seconds(void);

/* SIGINT, SIGTERM, SIGHUP: the command stops at the next frame or chunk it
   reads, removes its temporaries, and main() then dies of the signal. A
   second signal kills at once (the default action). */
void cli_catch_signals(void);
int cli_interrupted(void);      /* the signal caught, 0 when none */
void cli_reraise(void);         /* dies of the caught signal, if any */

/* --- jobs on worker processes ---------------------------------------------- */
/* Runs jobs 0..count-1 on `workers` forked processes (1 or fewer: in this
   one, in order). A worker is handed the next job whenever it is free, so
   long jobs do not hold up the others: job numbers go out on one pipe, one
   per free worker, and results come back on another. run(ctx, job, result)
   fills result_size bytes (at most PIPE_BUF, so results never interleave);
   done(ctx, job, result) gets them in this process, as they arrive. After a
   signal (cli_interrupted) no new job is handed out. Returns CLI_OK, or a
   data error when a worker dies or sends a broken result, or a pipe or fork
   fails; `what` names the command in those messages. */
typedef void (*cli_job_run)(void *ctx, int job, void *result);
typedef void (*cli_job_done)(void *ctx, int job, const void *result);
int cli_run_jobs(int count, int workers, size_t result_size, cli_job_run run, cli_job_done done, void *ctx,
                 const char *what);

/* --- option values ---------------------------------------------------------- */
/* Each returns 1, or 0 after a usage error when `text` is missing or not a
   whole number (decimal digits, an optional leading '-') in [lo, hi]. */
int cli_parse_int(const char *flag, const char *text, long lo, long hi, int *out);
int cli_parse_int64(const char *flag, const char *text, int64_t lo, int64_t hi, int64_t *out);
int cli_parse_u64(const char *flag, const char *text, uint64_t *out); /* [0, 2^64 - 1] */
/* A finite number in [lo, hi]. */
int cli_parse_double(const char *flag, const char *text, double lo, double hi, double *out);
/* A list like "10,20,30" of whole numbers in [0, hi], none twice, into out
   (at most cap values); returns the count or -1 after a usage error. */
int cli_parse_int_list(const char *flag, const char *text, int *out, int cap, long hi);

/* --- command-line options, described once ------------------------------------
   A command's options are rows of tables (groups); a command composes its
   own group with shared ones (the stream format, the reconstruction, the
   frame outputs) and cli_parse reads its arguments through them: each
   option is found by its name (or its alias), its value checked and stored
   at `offset` in the group's target (a struct the command passes). Every
   command also has -q/--quiet, -h/--help and --version (cli_common_group).
   The usage texts (`CMD --help`, and the usage of a usage error) are
   printed from the same tables, so they name exactly the options parsed. */
typedef enum cli_option_kind {
    CLI_OPT_FLAG,       /* no value: the int at offset becomes 1 */
    CLI_OPT_INT,        /* int, a whole number in [lo, hi] */
    CLI_OPT_INT64,      /* int64_t, a whole number in [lo, hi] */
    CLI_OPT_U64,        /* uint64_t, a whole number in [0, 2^64 - 1] */
    CLI_OPT_DOUBLE,     /* double, a finite number in [lo, hi] */
    CLI_OPT_FLOAT,      /* float, a finite number in [lo, hi] */
    CLI_OPT_STRING,     /* const char *: the argument itself */
    CLI_OPT_CHOICE,     /* an int (or an enum) set to the value of the choice named */
    CLI_OPT_CALL,       /* the handler parses and stores (its bounds: lo, hi, shown in the usage) */
    CLI_OPT_HELP,       /* -h/--help: the command's usage on stdout, status 0 */
    CLI_OPT_VERSION     /* --version: "spikerecon VERSION" on stdout, status 0 */
} cli_option_kind;

typedef struct cli_choice { const char *name; int value; } cli_choice;

typedef struct cli_option {
    const char *name;           /* "--window", "-W" */
    const char *alias;          /* another name ("-q" of --quiet), or NULL */
    const char *value;          /* the value's placeholder in the usage ("N"), NULL for none:
                                   then the option takes no value (a choice always takes one,
                                   its placeholder the choices a|b|c when NULL) */
    const char *help;           /* one line */
    cli_option_kind kind;
    size_t offset;              /* where the value goes in the group's target */
    double lo, hi;              /* bounds of a number (both 0: none shown) */
    const cli_choice *choices;  /* CLI_OPT_CHOICE: ends with a NULL name */
    /* CLI_OPT_CALL: parses `value` (NULL for an option without a value) into
       the group's target; 1, or 0 after a usage error */
    int (*handler)(const struct cli_option *opt, const char *value, void *target);
} cli_option;

typedef struct cli_group {
    const char *title;          /* the heading of its options in the usage */
    const cli_option *options;
    int count;
} cli_group;
#define CLI_COUNT(rows) ((int)(sizeof(rows) / sizeof((rows)[0])))

#define CLI_MAX_GROUPS 6
typedef struct cli_command {
    const char *name;           /* "reconstruct" */
    const char *synopsis;       /* its forms, a line each ('\n' between), each after "spikerecon NAME " */
    const char *about;          /* what it does, one line */
    const char *notes;          /* printed after the options (NULL: none) */
    const cli_group *groups[CLI_MAX_GROUPS]; /* NULL after the last; cli_common_group is added */
    /* An argument that is not an option (a word not starting with '-', or
       "-" alone): 1, or 0 after a usage error. NULL: none is accepted. */
    int (*positional)(void *user, const char *arg);
} cli_command;

extern const cli_group cli_common_group;       /* -q/--quiet, -h/--help, --version */

/* Reads argv through the command's groups, targets[k] receiving the values
   of groups[k] (cli_common_group needs none), left to right; stops at the
   first error ("CMD: unknown option 'X'", "X needs a value", or the value's
   own message). Returns 1 when the command goes on; else 0 with *status:
   CLI_USAGE after an error, CLI_OK after -h/--help or --version (printed). */
int cli_parse(const cli_command *c, int argc, char **argv, void *const *targets, void *user, int *status);
/* The option of the command named `arg` (its groups and the common one), or NULL. */
const cli_option *cli_find_option(const cli_command *c, const char *arg);
int cli_option_takes_value(const cli_option *o);
/* One option of a group given by name, as if it were on the command line
   (for values that come from elsewhere, e.g. eval's --methods list). */
int cli_option_set(const cli_group *g, const char *name, const char *value, void *target);
/* For a positional callback of a command that takes one argument: *slot
   gets arg, or a usage error "COMMAND: one WHAT only" when it is taken. */
int cli_only_one(const char *command, const char *what, const char **slot, const char *arg);
/* The usage: the synopsis lines, what it does, every option of every group
   with its placeholder, bounds and help, then the notes. */
void cli_usage_print(FILE *f, const cli_command *c);
/* The usage as the message of a usage error (stderr); returns CLI_USAGE. */
int cli_usage(const cli_command *c);

/* --- output names ------------------------------------------------------------ */
/* The PNG names of `reconstruct` are patterns: a conversion %d, %Nd or %0Nd
   (N of one or two digits) takes the poll, %% is a literal %, and a % that
   starts anything else makes the name invalid. Returns the number of
   conversions, or -1 for an invalid name (found at once, whatever its
   length: a width of more than two digits stops the scan). A range needs
   exactly one conversion, one frame at most one. Every other output name
   (videos, .dat, .flo, pictures) is a plain name, % and all. */
int cli_pattern_conversions(const char *pattern);
/* The name of file `index` of a pattern (index >= 0, a pattern of at most
   one conversion), or the plain name itself (index < 0). 0, or -1 when it
   does not fit in size. */
int cli_name(char *out, size_t size, const char *pattern, int64_t index);
/* Nonzero when path ends with suffix, ignoring ASCII case. */
int cli_has_suffix(const char *path, const char *suffix);

/* Nonzero when both names are one existing file (the same device and inode:
   a hard link or a symbolic link to it too). */
int cli_same_file(const char *a, const char *b);

/* The files a command reads and writes, checked before any work: an output
   that is one of the inputs (the same file: the same path, a hard link or a
   symbolic link to it), or two outputs that are the same file, are refused
   with a usage error, and so is a name longer than CLI_PATH_MAX - 1. Outputs
   are plain names (first < 0, count 1) or `count` numbered names of a pattern
   (first, first + step, ...). At most CLI_MAX_RANGE_FILES + 300 names. */
#define CLI_FILES_MAX 300
typedef struct cli_files {
    int inputs, outputs;
    struct { const char *what, *path; } in[4];
    struct { const char *flag, *pattern; int64_t first, step, count; } out[CLI_FILES_MAX];
} cli_files;
void cli_files_init(cli_files *f);
void cli_files_input(cli_files *f, const char *what, const char *path); /* "-" (stdin) is skipped */
void cli_files_output(cli_files *f, const char *flag, const char *pattern, int64_t first, int64_t step, int64_t count);
int cli_files_check(const cli_files *f);

/* --- checked output files ------------------------------------------------------
   Every file a program writes goes through a cli_out. A regular file (new,
   or replacing one) is written to a new temporary in the same directory,
   `.spikerecon-<16 hex digits>.tmp`, created exclusively (never over an
   existing file, never through a link); every write, the flush, fsync and
   close are checked, and the temporaries of a run are renamed over their
   names only by cli_finish when the whole command succeeded. On a failure
   the temporaries are removed and every earlier file stays as it was.
   `-` is stdout; a FIFO or a character device (/dev/null, a terminal, also
   through a symbolic link such as /dev/stdout) is written in place, as it
   is: never replaced. A symbolic link to a regular file writes that file
   (atomically, in its own directory; the link stays); a link to nothing, a
   directory, a block device or a socket is refused.
   Each function prints "NAME: cannot write: REASON" at the first failure
   and returns CLI_DATA; later calls on a failed output do nothing. */
typedef struct cli_out {
    char name[CLI_PATH_MAX];    /* as the user names it ("stdout" for -) */
    int fd;                     /* -1 when closed */
    int direct;                 /* written in place: stdout, a FIFO, a device */
    int failed;
    long entry;                 /* index in the run's list of outputs */
    size_t used;                /* bytes in buf */
    unsigned char buf[1 << 16];
} cli_out;
/* Opens output `index` of a pattern, or the plain name (index < 0; "-" is stdout). */
int cli_out_open(cli_out *o, const char *pattern, int64_t index);
int cli_out_write(cli_out *o, const void *data, size_t size);
int cli_out_close(cli_out *o);  /* flush, fsync and close: the output is complete */
/* Writes what is buffered now (a recording is on disk as its frames come,
   in its temporary until it is committed or the command succeeds). */
int cli_out_flush(cli_out *o);
/* An output closed complete (cli_out_close, cli_write_png) renamed over its
   name now rather than by cli_finish, and kept whatever the command does
   after: for a file replaced again and again while a command runs (the
   camera's live preview, each version whole) and for a recording that is
   worth keeping even when something after it fails. Outputs of other
   threads may be opened, written and committed meanwhile (the list of a
   run's outputs is guarded by a lock). */
int cli_out_commit(cli_out *o);
/* The end of a command (main() calls it too): with status CLI_OK, every
   output must be complete and stdout flushes cleanly, then the temporaries
   are renamed over their names (in the order they were opened; should one
   rename fail, the outputs renamed before it stay); otherwise every
   temporary is removed. Returns the status (CLI_DATA after a failure). */
int cli_finish(int status);

/* The system calls of the output module, and the names of its temporaries
   (random, never 0); a test build replaces them (tests/write_hook.c) to make
   writes, fsync, close or rename fail, or to know the temporaries' names. */
typedef struct cli_syscalls {
    long (*write)(int fd, const void *data, size_t size);
    int (*fsync)(int fd);
    int (*close)(int fd);
    int (*rename)(const char *from, const char *to);
    uint64_t (*temp_id)(void);
} cli_syscalls;
extern cli_syscalls cli_sys;

/* --- images (cli_image.c for the codecs) ---------------------------------------
   Accepted: PNG (every colour type and bit depth, interlaced or not) and
   binary PGM (P5) and PPM (P6) of maxval 1..65535. Every other format is
   refused by name, before any decoding, and so is a declared size beyond
   SPKR_MAX_DIMENSION per side or SPKR_MAX_PIXELS pixels. The file is read
   with a bound: a PGM/PPM up to its header and pixels (more is ignored), a
   PNG up to 2 x its raw pixel data + 16 MiB (more is refused). Truncated
   files of either format are refused. */
#define CLI_IMAGE_HEAD 4096     /* a PGM/PPM header must fit in the first 4096 bytes */
typedef struct cli_image_info {
    const char *format;         /* "PNG", "PGM", "PPM" */
    int width, height;
    size_t need;                /* PGM/PPM: header + pixels; PNG: 0 */
    size_t max_bytes;           /* the largest file accepted */
} cli_image_info;
/* From the first bytes of a file (CLI_IMAGE_HEAD of them, or all when it is
   shorter): its format and declared size, within the limits. 0, or -1 with
   the reason in err. */
int cli_image_probe(const unsigned char *head, size_t n, cli_image_info *info, char *err, size_t err_size);
/* A whole image file in memory as gray levels in [0, 255] (RGB to Rec. 601
   luma, alpha ignored); *used gets the bytes the image takes (any after
   them are ignored). NULL with the reason in err; free() the result. */
float *cli_image_decode(const unsigned char *data, size_t size, int *width, int *height, size_t *used, char *err,
                        size_t err_size);
/* An 8-bit PNG of 1 or 3 channels, encoded in memory (free() it); NULL when
   out of memory. */
unsigned char *cli_image_png(const unsigned char *pixels, int width, int height, int channels, size_t *size);

/* A 16-bit gray PNG of samples (0..65535), encoded in memory (free() it);
   NULL when out of memory. */
unsigned char *cli_image_png16(const uint16_t *samples, int width, int height, size_t *size);

/* Loads an image file (as above) as gray levels; NULL with "PATH: cannot read
   image: REASON" in err. free() it. */
float *cli_load_gray(const char *path, int *width, int *height, char *err, size_t err_size);
/* Writes an 8-bit PNG (1 or 3 channels) to an open output and closes it. */
int cli_write_png(cli_out *o, const unsigned char *pixels, int width, int height, int channels);

/* --- frame outputs --------------------------------------------------------------
   A reconstructed poll written as an image or as a frame of a video, in the
   format the output's name gives by its extension (ASCII case ignored):
     .png  PNG, 8 bit (--depth 8, the default) or 16 bit (--depth 16)
     .pgm  binary PGM (P5), maxval 255 (8 bit) or 65535 (16 bit, big-endian)
     .pfm  PFM ("Pf", one channel): the light itself in spikes per poll, float32
           little-endian (scale -1), rows bottom to top as the format says
     .y4m  YUV4MPEG2 gray video (C mono), 8 bit, --fps frames a second; "-" is
           a Y4M video on stdout
   A name without an extension (a device such as /dev/null) is PNG. Gray
   levels are 255 (8 bit) or 65535 (16 bit) x rate / white rate, rounded and
   clamped (a NaN rate is 0). An image is one output (cli_out) per frame; a
   video is one output, its header written once, each frame as it is made. */
typedef enum cli_frame_format { CLI_FRAME_PNG, CLI_FRAME_PGM, CLI_FRAME_PFM, CLI_FRAME_Y4M } cli_frame_format;
typedef struct cli_frame_out {
    cli_frame_format format;
    int depth;                  /* bits of a gray level: 8 or 16 (PNG, PGM) */
    int width, height;
    int fps;                    /* Y4M frames a second */
    unsigned char *bytes;       /* one frame's pixels encoded: 4 bytes a pixel for PFM, else depth / 8 */
} cli_frame_out;
/* Nonzero when the name is a Y4M video ("-" or .y4m): one plain name, not a pattern. */
int cli_frame_is_video(const char *name);
/* The format of a name; a usage error (naming the formats) for another
   extension, or for --depth 16 with PFM or Y4M. */
int cli_frame_out_init(cli_frame_out *f, const char *name, int depth, int width, int height, int fps);
/* Y4M: the stream header, on an open output; images: nothing. */
int cli_frame_out_begin(cli_frame_out *f, cli_out *o);
/* One frame (width * height rates, spikes per poll) to o: an image is
   complete and o closed; a video frame is appended. */
int cli_frame_out_write(cli_frame_out *f, cli_out *o, const float *rate, float white_rate);
void cli_frame_out_free(cli_frame_out *f);
/* For usage texts: the formats and their extensions. */
#define CLI_FRAME_FORMATS_HELP \
    "formats, by the extension of -o: .png (8 bit; --depth 16: 16 bit), .pgm (P5, 8 or 16 bit),\n" \
    "  .pfm (float, spikes per poll), .y4m (gray video, --fps); - : y4m on stdout; no extension (/dev/null): png\n"
/* The output options of a command that writes frames: -o, --depth,
   --number, --fps (cli_output_group, target a cli_output_options). */
typedef struct cli_output_options {
    const char *out;            /* -o */
    int depth;                  /* --depth 8|16 (8) */
    int number_seq;             /* --number seq: images numbered 0, 1, 2, ... (else by poll) */
    int fps;                    /* --fps (25) */
} cli_output_options;
void cli_output_options_default(cli_output_options *o);
extern const cli_group cli_output_group;

/* --- spike streams -------------------------------------------------------------
   The stream format of the commands that read spike files or a camera
   (cli_stream_format_group: -W, -H, --flip, --row-tags) and how a file is
   read (cli_stream_read_group: --keep-whole-frames, --max-frames); both
   have a cli_stream_options as their target. */
typedef struct cli_stream_options {
    spkr_format format;
    int keep_whole_frames;
    int64_t max_frames;         /* frames read at most (CLI_DEFAULT_MAX_FRAMES) */
    int size_given;             /* -W or -H was given (else a data set's config.yaml may set the size) */
} cli_stream_options;
void cli_stream_options_default(cli_stream_options *o);
extern const cli_group cli_stream_format_group, cli_stream_read_group;
/* The orientations of --flip (simulate has its own --flip row). */
extern const cli_choice cli_flip_choices[];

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
   frames" (unless --keep-whole-frames) are data errors; so is a stream that
   goes on past --max-frames frames (it is not read further). Returns CLI_OK or
   the status of the message printed (read errors, interruption). */
int cli_input_stream(cli_input *in, int64_t first, spkr_frame_fn on_frame, void *user);
/* The data error of a stream longer than --max-frames. */
int cli_input_too_long(const cli_input *in);
void cli_input_close(cli_input *in);

/* The reconstruction options of `reconstruct`, `eval` and `camera`
   (cli_recon_group, target an spkr_recon_desc): method, preset, the TFI,
   TFP and filter fields, white rate, workers. */
void cli_recon_desc_default(spkr_recon_desc *d);
extern const cli_group cli_recon_group;
/* A recon desc refused by spkr_recon_init / spkr_recon_start_at: a usage
   error for values beyond the library's bounds or that do not fit together,
   else a data error naming `what`. */
int cli_recon_error(const char *what, spkr_result r);

#endif
