/* cli_dataset.h - data sets for the `spikerecon` tool: the frame size a data
   set states (SpikeCV's config.yaml) or its bytes suggest, the files of a
   data set (the REDS-based layout, list files), and the per-file results of
   `eval` (CSV rows, their table). */
#ifndef SPKR_CLI_DATASET_H
#define SPKR_CLI_DATASET_H
#include "cli.h"

/* When -W/-H were not given: a config.yaml beside the spike file or in its
   parent directory stating `spike_w: W` and `spike_h: H` (the SpikeCV data
   set layout) sets the size, with a note on stderr unless quiet. Returns
   CLI_OK, or a data error for a config.yaml that states a bad size. */
int cli_dataset_size(cli_stream_options *o, const char *spike_path, int quiet);

/* The candidate frame sizes of a regular file ranked from a bounded prefix
   (SPKR_SIZE_GUESS_PREFIX bytes). Returns CLI_OK or the status of the
   message printed; *prefix_read gets the bytes read. */
int cli_size_guess(const char *path, spkr_size_candidate *out, int capacity, int *count, size_t *prefix_read,
                   uint64_t *file_bytes);
/* A warning on stderr when the size in use is implausible for a regular
   file's data (its score below half the best candidate's, or its frames
   look like several frames stacked). Files with row tags, files too short
   to score and stdin are not checked. Returns 1 when it warned. */
int cli_size_warning(const char *path, const cli_stream_options *o);

/* One file of a data set: the spike stream, its ground truth, the poll the
   truth shows. */
typedef struct cli_eval_item {
    char *spike, *truth;
    char *name;                 /* the spike file's name without .dat: a row of the table */
    int poll;
} cli_eval_item;
typedef struct cli_eval_list {
    cli_eval_item *items;
    int count, capacity;
} cli_eval_list;
/* Adds the files of `arg`: a directory in the REDS-based layout
   (spike/NAME_key_idK.dat with gt/NAME_key_idK.png, or both side by side;
   the truth may also be NAME_gt_frameK.png), one such .dat file, or a list
   file of lines `SPIKE.dat TRUTH.png POLL` (paths relative to the list's
   directory; # starts a comment). Returns CLI_OK or the status of the
   message printed. */
int cli_eval_list_add(cli_eval_list *list, const char *arg);
/* Sorts by name (then spike path) and refuses a name given twice. */
int cli_eval_list_finish(cli_eval_list *list);
void cli_eval_list_free(cli_eval_list *list);

/* One result: a file under one method configuration. */
typedef struct cli_eval_row {
    char *name, *spike, *truth, *config; /* config: the method label, e.g. "mahtf:fast" */
    int poll;
    double psnr, ssim, seconds, white_rate;
} cli_eval_row;
/* CSV of rows (a header line, then one line per row) written through a
   temporary (never over a file of the user's .tmp); numbers with 17
   significant digits, so a table of the rows read back is the same. */
int cli_eval_write_csv(const char *path, const cli_eval_row *rows, int count);
/* Appends the rows of a CSV written by cli_eval_write_csv. */
int cli_eval_read_csv(const char *path, cli_eval_row **rows, int *count, int *capacity);
void cli_eval_rows_free(cli_eval_row *rows, int count);
/* The table on stdout: a line per file (sorted by name), a column group per
   configuration (in order of first appearance): PSNR dB, SSIM, ms; then the
   mean and the standard deviation over the files of each configuration.
   Refuses (data error) a file and configuration given twice. Without
   with_times the ms columns are left out (tables that can be compared). */
int cli_eval_print_table(const cli_eval_row *rows, int count, int with_times);

#endif
