/* cli_dataset.c - data sets for the `spikerecon` tool (see cli_dataset.h). */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64
#include "cli_dataset.h"
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static char *cli_strdup(const char *s) {
    size_t n = strlen(s) + 1;
    char *d = (char *)malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

/* dir of path ("." when it has none) into out. */
static void cli_dirname(const char *path, char *out, size_t size) {
    const char *slash = strrchr(path, '/');
    if (!slash) snprintf(out, size, ".");
    else if (slash == path) snprintf(out, size, "/");
    else snprintf(out, size, "%.*s", (int)(slash - path), path);
}

static int cli_is_dir(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}
static int cli_is_file(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

/* --- the size a data set states ----------------------------------------- */

/* `key: value` lines of a YAML file; the integer after `key:` at the start
   of a line (spaces before it allowed), or -1 when there is none. */
static long cli_yaml_int(FILE *f, const char *key) {
    char line[1024];
    size_t klen = strlen(key);
    long v = -1;
    rewind(f);
    while (fgets(line, sizeof(line), f)) {
        char *p = line, *end;
        while (*p == ' ' || *p == '\t') p++;
        if (strncmp(p, key, klen) != 0) continue;
        p += klen;
        while (*p == ' ' || *p == '\t') p++;
        if (*p++ != ':') continue;
        errno = 0;
        v = strtol(p, &end, 10);
        if (end == p || errno) v = -2; /* the key with something that is not a number */
        break;
    }
    return v;
}

int cli_dataset_size(cli_stream_options *o, const char *spike_path, int quiet) {
    char dir[4096], path[4200];
    int level;
    if (o->size_given || !strcmp(spike_path, "-")) return CLI_OK;
    cli_dirname(spike_path, dir, sizeof(dir));
    for (level = 0; level < 2; level++) { /* beside the file, then in its parent directory */
        FILE *f;
        long w, h;
        snprintf(path, sizeof(path), level == 0 ? "%s/config.yaml" : "%s/../config.yaml", dir);
        if (!(f = fopen(path, "r"))) continue;
        w = cli_yaml_int(f, "spike_w");
        h = cli_yaml_int(f, "spike_h");
        fclose(f);
        if (w == -1 && h == -1) continue; /* a config.yaml of something else */
        if (w < 1 || h < 1 || w > SPKR_MAX_DIMENSION || h > SPKR_MAX_DIMENSION)
            return cli_data_error("%s: spike_w / spike_h do not state a frame size (1..%d each)", path, SPKR_MAX_DIMENSION);
        o->format.width = (int)w;
        o->format.height = (int)h;
        if (!quiet) cli_note("spikerecon: %s: size %ldx%ld from %s", spike_path, w, h, path);
        return CLI_OK;
    }
    return CLI_OK;
}

/* --- the size the bytes suggest ----------------------------------------- */

/* Up to SPKR_SIZE_GUESS_PREFIX bytes of a regular file, and its length. */
static int cli_read_prefix(const char *path, uint8_t **buf, size_t *got, uint64_t *file_bytes, int quiet) {
    FILE *f;
    struct stat st;
    size_t want;
    *buf = NULL;
    errno = 0;
    if (!(f = fopen(path, "rb"))) return quiet ? CLI_DATA : cli_data_error("%s: cannot read: %s", path, strerror(errno ? errno : EIO));
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(f);
        return quiet ? CLI_DATA : cli_data_error("%s: the frame size can be guessed for a regular file only", path);
    }
    *file_bytes = (uint64_t)st.st_size;
    want = *file_bytes < SPKR_SIZE_GUESS_PREFIX ? (size_t)*file_bytes : SPKR_SIZE_GUESS_PREFIX;
    *buf = (uint8_t *)malloc(want ? want : 1);
    if (!*buf) { fclose(f); return quiet ? CLI_DATA : cli_data_error("%s: out of memory", path); }
    *got = fread(*buf, 1, want, f);
    if (ferror(f)) {
        int e = errno ? errno : EIO;
        fclose(f);
        free(*buf);
        *buf = NULL;
        return quiet ? CLI_DATA : cli_data_error("%s: cannot read: %s", path, strerror(e));
    }
    fclose(f);
    return CLI_OK;
}

int cli_size_guess(const char *path, spkr_size_candidate *out, int capacity, int *count, size_t *prefix_read,
                   uint64_t *file_bytes) {
    uint8_t *buf;
    spkr_result r;
    int status = cli_read_prefix(path, &buf, prefix_read, file_bytes, 0);
    if (status != CLI_OK) return status;
    r = spkr_guess_frame_size(buf, *prefix_read, *file_bytes, NULL, out, capacity, count);
    free(buf);
    if (r != SPKR_OK) return cli_data_error("%s: %s", path, spkr_result_string(r));
    return CLI_OK;
}

/* The score of the size in use below this fraction of the best candidate's
   is implausible: on the shared files a right size scores the best, and the
   real capture read as 400x250 scores 0 against 0.0086 (docs/datasets.md). */
#define CLI_IMPLAUSIBLE_FRACTION 0.5

int cli_size_warning(const char *path, const cli_stream_options *o) {
    uint8_t *buf;
    size_t got = 0;
    uint64_t file_bytes = 0;
    spkr_size_candidate used, best[1];
    int count = 0, warn;
    if (!strcmp(path, "-") || o->format.row_tag_bits > 0) return 0;
    if (cli_read_prefix(path, &buf, &got, &file_bytes, 1) != CLI_OK) return 0;
    warn = spkr_frame_size_score(buf, got, o->format.width, o->format.height, NULL, &used) == SPKR_OK &&
           spkr_guess_frame_size(buf, got, file_bytes, NULL, best, 1, &count) == SPKR_OK && count > 0 &&
           (best[0].width != used.width || best[0].height != used.height) &&
           (used.repeats || used.score < CLI_IMPLAUSIBLE_FRACTION * best[0].score);
    free(buf);
    if (warn)
        cli_note("spikerecon: warning: %s: %dx%d looks implausible for this data (score %.4f%s; %dx%d scores %.4f): "
                 "try -W %d -H %d, and see `spikerecon info --guess-size %s`",
                 path, used.width, used.height, used.score, used.repeats ? ", frames stacked" : "", best[0].width,
                 best[0].height, best[0].score, best[0].width, best[0].height, path);
    return warn;
}

/* --- the files of a data set -------------------------------------------- */

/* The key poll of a name ending in _key_idK; -1 when it has none. */
static int cli_key_poll(const char *name) {
    const char *p = strstr(name, "_key_id"), *last = NULL;
    while (p) { last = p; p = strstr(p + 1, "_key_id"); }
    if (!last) return -1;
    p = last + 7;
    if (!*p) return -1;
    {
        char *end;
        long v;
        errno = 0;
        v = strtol(p, &end, 10);
        if (end == p || *end || errno || v < 0 || v > 2147483647L) return -1;
        return (int)v;
    }
}

static int cli_eval_list_push(cli_eval_list *l, const char *spike, const char *truth, const char *name, int poll) {
    cli_eval_item it;
    if (l->count == l->capacity) {
        int cap = l->capacity ? 2 * l->capacity : 16;
        cli_eval_item *n = (cli_eval_item *)realloc(l->items, (size_t)cap * sizeof(*n));
        if (!n) return cli_data_error("out of memory");
        l->items = n;
        l->capacity = cap;
    }
    it.spike = cli_strdup(spike);
    it.truth = cli_strdup(truth);
    it.name = cli_strdup(name);
    it.poll = poll;
    if (!it.spike || !it.truth || !it.name) {
        free(it.spike); free(it.truth); free(it.name);
        return cli_data_error("out of memory");
    }
    l->items[l->count++] = it;
    return CLI_OK;
}

/* One NAME_key_idK.dat: its truth is STEM.png in truth_dir, or
   NAME_gt_frameK.png there. */
static int cli_eval_add_dat(cli_eval_list *l, const char *spike, const char *truth_dir) {
    const char *base = strrchr(spike, '/');
    char stem[1024], truth[4200];
    int poll;
    size_t n;
    base = base ? base + 1 : spike;
    n = strlen(base);
    if (n < 5 || !cli_has_suffix(base, ".dat") || n - 4 >= sizeof(stem))
        return cli_usage_error("eval: %s: not a .dat file", spike);
    snprintf(stem, sizeof(stem), "%.*s", (int)(n - 4), base);
    if ((poll = cli_key_poll(stem)) < 0)
        return cli_data_error("eval: %s: the name does not end in _key_idK (the key poll); use a list file", spike);
    snprintf(truth, sizeof(truth), "%s/%s.png", truth_dir, stem);
    if (!cli_is_file(truth)) { /* NAME_gt_frameK.png, NAME being the stem before its last _key_id */
        const char *last = strstr(stem, "_key_id"), *p;
        while ((p = strstr(last + 1, "_key_id")) != NULL) last = p;
        snprintf(truth, sizeof(truth), "%s/%.*s_gt_frame%d.png", truth_dir, (int)(last - stem), stem, poll);
    }
    if (!cli_is_file(truth)) return cli_data_error("eval: %s: no ground truth (%s/%s.png)", spike, truth_dir, stem);
    return cli_eval_list_push(l, spike, truth, stem, poll);
}

static int cli_name_cmp(const void *a, const void *b) { return strcmp(*(const char *const *)a, *(const char *const *)b); }

/* The .dat files of a directory, sorted, each with its truth in truth_dir. */
static int cli_eval_add_dir(cli_eval_list *l, const char *dir, const char *truth_dir) {
    DIR *d = opendir(dir);
    struct dirent *e;
    char **names = NULL;
    int n = 0, cap = 0, i, status = CLI_OK;
    if (!d) return cli_data_error("eval: %s: cannot read: %s", dir, strerror(errno ? errno : EIO));
    while ((e = readdir(d)) != NULL) {
        if (!cli_has_suffix(e->d_name, ".dat") || e->d_name[0] == '.') continue;
        if (n == cap) {
            char **nn;
            cap = cap ? 2 * cap : 64;
            if (!(nn = (char **)realloc(names, (size_t)cap * sizeof(*nn)))) { status = cli_data_error("out of memory"); break; }
            names = nn;
        }
        if (!(names[n] = cli_strdup(e->d_name))) { status = cli_data_error("out of memory"); break; }
        n++;
    }
    closedir(d);
    if (status == CLI_OK && n == 0) status = cli_data_error("eval: %s: no .dat files", dir);
    if (status == CLI_OK) qsort(names, (size_t)n, sizeof(*names), cli_name_cmp);
    for (i = 0; i < n; i++) {
        char spike[4200];
        snprintf(spike, sizeof(spike), "%s/%s", dir, names[i]);
        if (status == CLI_OK) status = cli_eval_add_dat(l, spike, truth_dir);
        free(names[i]);
    }
    free(names);
    return status;
}

/* A list file: `SPIKE.dat TRUTH.png POLL` a line. */
static int cli_eval_add_list(cli_eval_list *l, const char *path) {
    FILE *f = fopen(path, "r");
    char line[8400], dir[4096];
    int lineno = 0, status = CLI_OK, added = 0;
    if (!f) return cli_data_error("eval: %s: cannot read: %s", path, strerror(errno ? errno : EIO));
    cli_dirname(path, dir, sizeof(dir));
    while (status == CLI_OK && fgets(line, sizeof(line), f)) {
        char spike[4096], truth[4096], extra[8], sp[8300], tr[8300], name[1024];
        const char *base;
        long poll;
        int n;
        char *hash = strchr(line, '#');
        lineno++;
        if (hash) *hash = 0;
        n = sscanf(line, "%4095s %4095s %ld %7s", spike, truth, &poll, extra);
        if (n <= 0) continue;
        if (n != 3 || poll < 0 || poll > 2147483647L) {
            status = cli_data_error("eval: %s:%d: not a line `SPIKE.dat TRUTH.png POLL`", path, lineno);
            break;
        }
        snprintf(sp, sizeof(sp), spike[0] == '/' ? "%s%s" : "%s/%s", spike[0] == '/' ? "" : dir, spike);
        snprintf(tr, sizeof(tr), truth[0] == '/' ? "%s%s" : "%s/%s", truth[0] == '/' ? "" : dir, truth);
        base = strrchr(spike, '/');
        base = base ? base + 1 : spike;
        snprintf(name, sizeof(name), "%.*s", (int)(cli_has_suffix(base, ".dat") ? strlen(base) - 4 : strlen(base)), base);
        status = cli_eval_list_push(l, sp, tr, name, (int)poll);
        added++;
    }
    fclose(f);
    if (status == CLI_OK && added == 0) status = cli_data_error("eval: %s: no files listed", path);
    return status;
}

int cli_eval_list_add(cli_eval_list *l, const char *arg) {
    char a[4096], b[4200];
    if (cli_is_dir(arg)) {
        snprintf(a, sizeof(a), "%s/spike", arg);
        snprintf(b, sizeof(b), "%s/gt", arg);
        if (cli_is_dir(a) && cli_is_dir(b)) return cli_eval_add_dir(l, a, b); /* spike/ and gt/ */
        return cli_eval_add_dir(l, arg, arg);                              /* side by side */
    }
    if (cli_has_suffix(arg, ".dat")) {
        cli_dirname(arg, a, sizeof(a));
        snprintf(b, sizeof(b), "%s/../gt", a);
        if (cli_is_dir(b) && strlen(a) >= 5 && !strcmp(a + strlen(a) - 5, "spike")) return cli_eval_add_dat(l, arg, b);
        return cli_eval_add_dat(l, arg, a);
    }
    if (!cli_is_file(arg)) return cli_data_error("eval: %s: cannot read: %s", arg, strerror(ENOENT));
    return cli_eval_add_list(l, arg);
}

static int cli_item_cmp(const void *a, const void *b) {
    const cli_eval_item *x = (const cli_eval_item *)a, *y = (const cli_eval_item *)b;
    int c = strcmp(x->name, y->name);
    return c ? c : strcmp(x->spike, y->spike);
}

int cli_eval_list_finish(cli_eval_list *l) {
    int i;
    if (l->count > 1) qsort(l->items, (size_t)l->count, sizeof(*l->items), cli_item_cmp);
    for (i = 1; i < l->count; i++)
        if (!strcmp(l->items[i].name, l->items[i - 1].name))
            return cli_usage_error("eval: %s and %s have the same name %s (a row of the table each)", l->items[i - 1].spike,
                                   l->items[i].spike, l->items[i].name);
    return CLI_OK;
}

void cli_eval_list_free(cli_eval_list *l) {
    int i;
    for (i = 0; i < l->count; i++) {
        free(l->items[i].spike);
        free(l->items[i].truth);
        free(l->items[i].name);
    }
    free(l->items);
    memset(l, 0, sizeof(*l));
}

/* --- results: CSV and table --------------------------------------------- */

static const char cli_csv_header[] = "name,poll,config,psnr_db,ssim,seconds,white_rate,spike,truth\n";

/* A CSV field: quoted, quotes doubled. */
static int cli_csv_text(cli_out *o, const char *s) {
    const char *p;
    if (cli_out_write(o, "\"", 1)) return -1;
    for (p = s; *p; p++)
        if (cli_out_write(o, p, 1) || (*p == '"' && cli_out_write(o, "\"", 1))) return -1;
    return cli_out_write(o, "\"", 1);
}

int cli_eval_write_csv(const char *path, const cli_eval_row *rows, int count) {
    static cli_out o; /* 64 KiB of buffer: not on the stack */
    int i;
    if (cli_out_open(&o, path, -1) != CLI_OK) return CLI_DATA;
    cli_out_write(&o, cli_csv_header, strlen(cli_csv_header));
    for (i = 0; i < count; i++) { /* after a failure the writes do nothing: the close reports it */
        const cli_eval_row *r = &rows[i];
        char num[256];
        int n;
        cli_csv_text(&o, r->name);
        n = snprintf(num, sizeof(num), ",%d,", r->poll);
        cli_out_write(&o, num, (size_t)n);
        cli_csv_text(&o, r->config);
        n = snprintf(num, sizeof(num), ",%.17g,%.17g,%.17g,%.17g,", r->psnr, r->ssim, r->seconds, r->white_rate);
        cli_out_write(&o, num, (size_t)n);
        cli_csv_text(&o, r->spike);
        cli_out_write(&o, ",", 1);
        cli_csv_text(&o, r->truth);
        cli_out_write(&o, "\n", 1);
    }
    return cli_out_close(&o); /* renamed into place by cli_finish when the command succeeded */
}

/* Splits one CSV line into at most cap fields (in place: quotes removed,
   doubled quotes undone). Returns the count, or -1 for a broken quote. */
static int cli_csv_split(char *line, char **fields, int cap) {
    char *r = line, *w = line;
    int n = 0;
    for (;;) {
        if (n == cap) return -1;
        fields[n++] = w;
        if (*r == '"') {
            r++;
            for (;;) {
                if (!*r) return -1;
                if (*r == '"' && r[1] == '"') { *w++ = '"'; r += 2; }
                else if (*r == '"') { r++; break; }
                else *w++ = *r++;
            }
        } else
            while (*r && *r != ',' && *r != '\n' && *r != '\r') *w++ = *r++;
        if (*r == ',') { *w++ = 0; r++; w = r; continue; }
        *w = 0;
        return (*r == 0 || *r == '\n' || *r == '\r') ? n : -1;
    }
}

static int cli_parse_number(const char *s, double *out) {
    char *end;
    errno = 0;
    *out = strtod(s, &end);
    return end != s && !*end && !errno;
}

int cli_eval_read_csv(const char *path, cli_eval_row **rows, int *count, int *capacity) {
    FILE *f = fopen(path, "r");
    char line[20000];
    int lineno = 0, status = CLI_OK;
    if (!f) return cli_data_error("%s: cannot read: %s", path, strerror(errno ? errno : EIO));
    while (status == CLI_OK && fgets(line, sizeof(line), f)) {
        char *fl[9];
        cli_eval_row r;
        double poll;
        lineno++;
        if (lineno == 1) {
            if (strcmp(line, cli_csv_header) != 0)
                status = cli_data_error("%s: not a CSV of `spikerecon eval` (its first line is not %.*s)", path,
                                        (int)strlen(cli_csv_header) - 1, cli_csv_header);
            continue;
        }
        memset(&r, 0, sizeof(r));
        if (cli_csv_split(line, fl, 9) != 9 || !cli_parse_number(fl[1], &poll) || poll < 0 || poll > 2147483647.0 ||
            !cli_parse_number(fl[3], &r.psnr) || !cli_parse_number(fl[4], &r.ssim) ||
            !cli_parse_number(fl[5], &r.seconds) || !cli_parse_number(fl[6], &r.white_rate)) {
            status = cli_data_error("%s:%d: not a row of `spikerecon eval`", path, lineno);
            break;
        }
        r.poll = (int)poll;
        if (*count == *capacity) {
            int cap = *capacity ? 2 * *capacity : 64;
            cli_eval_row *n = (cli_eval_row *)realloc(*rows, (size_t)cap * sizeof(*n));
            if (!n) { status = cli_data_error("out of memory"); break; }
            *rows = n;
            *capacity = cap;
        }
        r.name = cli_strdup(fl[0]);
        r.config = cli_strdup(fl[2]);
        r.spike = cli_strdup(fl[7]);
        r.truth = cli_strdup(fl[8]);
        if (!r.name || !r.config || !r.spike || !r.truth) {
            free(r.name); free(r.config); free(r.spike); free(r.truth);
            status = cli_data_error("out of memory");
            break;
        }
        (*rows)[(*count)++] = r;
    }
    if (status == CLI_OK && ferror(f)) status = cli_data_error("%s: cannot read: %s", path, strerror(errno ? errno : EIO));
    if (status == CLI_OK && lineno == 0) status = cli_data_error("%s: empty (not a CSV of `spikerecon eval`)", path);
    fclose(f);
    return status;
}

void cli_eval_rows_free(cli_eval_row *rows, int count) {
    int i;
    for (i = 0; i < count; i++) {
        free(rows[i].name);
        free(rows[i].config);
        free(rows[i].spike);
        free(rows[i].truth);
    }
    free(rows);
}

/* Mean and sample standard deviation (0 for one value) of v[0..n). */
static void cli_mean_sd(const double *v, int n, double *mean, double *sd) {
    double s = 0, ss = 0;
    int i;
    for (i = 0; i < n; i++) s += v[i];
    *mean = n ? s / n : 0.0;
    for (i = 0; i < n; i++) ss += (v[i] - *mean) * (v[i] - *mean);
    *sd = n > 1 ? sqrt(ss / (n - 1)) : 0.0;
}

static int cli_str_cmp(const void *a, const void *b) { return strcmp(*(const char *const *)a, *(const char *const *)b); }

int cli_eval_print_table(const cli_eval_row *rows, int count, int with_times) {
    const char **configs = (const char **)malloc((size_t)(count + 1) * sizeof(*configs));
    const char **names = (const char **)malloc((size_t)(count + 1) * sizeof(*names));
    double *v[3];
    int nc = 0, nn = 0, i, j, c, status = CLI_OK;
    size_t namew = 4;
    v[0] = (double *)malloc((size_t)(count + 1) * sizeof(double));
    v[1] = (double *)malloc((size_t)(count + 1) * sizeof(double));
    v[2] = (double *)malloc((size_t)(count + 1) * sizeof(double));
    if (!configs || !names || !v[0] || !v[1] || !v[2]) { status = cli_data_error("out of memory"); goto done; }
    for (i = 0; i < count; i++) { /* the configurations in order of first appearance, the names sorted */
        for (j = 0; j < nc && strcmp(configs[j], rows[i].config); j++) {}
        if (j == nc) configs[nc++] = rows[i].config;
        for (j = 0; j < nn && strcmp(names[j], rows[i].name); j++) {}
        if (j == nn) names[nn++] = rows[i].name;
        for (j = i + 1; j < count; j++)
            if (!strcmp(rows[i].name, rows[j].name) && !strcmp(rows[i].config, rows[j].config)) {
                status = cli_data_error("eval: %s under %s is given twice", rows[i].name, rows[i].config);
                goto done;
            }
        if (strlen(rows[i].name) > namew) namew = strlen(rows[i].name);
    }
    qsort(names, (size_t)nn, sizeof(*names), cli_str_cmp);
    printf("%-*s %6s", (int)namew, "file", "poll");
    for (c = 0; c < nc; c++) printf(" | %-*s", with_times ? 24 : 15, configs[c]);
    printf("\n%-*s %6s", (int)namew, "", "");
    for (c = 0; c < nc; c++) printf(with_times ? " | %7s %7s %8s" : " | %7s %7s", "PSNR dB", "SSIM", "ms");
    printf("\n");
    for (i = 0; i < nn; i++) {
        int poll = -1;
        for (j = 0; j < count; j++)
            if (!strcmp(rows[j].name, names[i])) { poll = rows[j].poll; break; }
        printf("%-*s %6d", (int)namew, names[i], poll);
        for (c = 0; c < nc; c++) {
            for (j = 0; j < count && (strcmp(rows[j].name, names[i]) || strcmp(rows[j].config, configs[c])); j++) {}
            if (j == count) printf(with_times ? " | %7s %7s %8s" : " | %7s %7s", "-", "-", "-");
            else printf(with_times ? " | %7.2f %7.4f %8.1f" : " | %7.2f %7.4f", rows[j].psnr, rows[j].ssim, 1000.0 * rows[j].seconds);
        }
        printf("\n");
    }
    for (i = 0; i < 2; i++) { /* the mean, then the spread */
        printf("%-*s %6s", (int)namew, i == 0 ? "mean" : "sd", "");
        for (c = 0; c < nc; c++) {
            int n = 0;
            double m[3], s[3];
            for (j = 0; j < count; j++)
                if (!strcmp(rows[j].config, configs[c])) {
                    v[0][n] = rows[j].psnr;
                    v[1][n] = rows[j].ssim;
                    v[2][n] = 1000.0 * rows[j].seconds;
                    n++;
                }
            for (j = 0; j < 3; j++) cli_mean_sd(v[j], n, &m[j], &s[j]);
            if (i == 0) printf(with_times ? " | %7.2f %7.4f %8.1f" : " | %7.2f %7.4f", m[0], m[1], m[2]);
            else printf(with_times ? " | %7.2f %7.4f %8.1f" : " | %7.2f %7.4f", s[0], s[1], s[2]);
        }
        printf("\n");
    }
    printf("%d files, %d configurations\n", nn, nc);
    if (fflush(stdout) != 0 || ferror(stdout)) status = cli_data_error("stdout: cannot write");
done:
    free(configs);
    free(names);
    free(v[0]);
    free(v[1]);
    free(v[2]);
    return status;
}
