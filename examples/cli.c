/* cli.c - shared helpers of the `spikerecon` tool (see cli.h). This file also
   holds the one copy of the spikerecon implementation the tool links. */
#define SPIKERECON_IMPLEMENTATION
#include "cli.h"
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stb_image.h>
#include <stb_image_write.h>

static int cli_error(int status, const char *fmt, va_list ap) {
    fputs("spikerecon: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    return status;
}
int cli_usage_error(const char *fmt, ...) {
    va_list ap;
    int r;
    va_start(ap, fmt);
    r = cli_error(CLI_USAGE, fmt, ap);
    va_end(ap);
    return r;
}
int cli_data_error(const char *fmt, ...) {
    va_list ap;
    int r;
    va_start(ap, fmt);
    r = cli_error(CLI_DATA, fmt, ap);
    va_end(ap);
    return r;
}

int cli_parse_int(const char *flag, const char *text, long lo, long hi, int *out) {
    char *end;
    long v;
    if (!text) return cli_usage_error("%s needs a value", flag), 0;
    errno = 0;
    v = strtol(text, &end, 10);
    if (end == text || *end || errno || v < lo || v > hi)
        return cli_usage_error("%s: '%s' is not a whole number in [%ld, %ld]", flag, text, lo, hi), 0;
    *out = (int)v;
    return 1;
}

int cli_parse_double(const char *flag, const char *text, double lo, double hi, double *out) {
    char *end;
    double v;
    if (!text) return cli_usage_error("%s needs a value", flag), 0;
    errno = 0;
    v = strtod(text, &end);
    if (end == text || *end || errno || !(v >= lo && v <= hi))
        return cli_usage_error("%s: '%s' is not a number in [%g, %g]", flag, text, lo, hi), 0;
    *out = v;
    return 1;
}

int cli_parse_int_list(const char *flag, const char *text, int *out, int cap) {
    int n = 0;
    const char *p = text;
    if (!text || !*text) return cli_usage_error("%s needs a list like 10,20,30", flag), -1;
    while (*p) {
        char *end;
        long v;
        errno = 0;
        v = strtol(p, &end, 10);
        if (end == p || errno || v < 0 || v > 2147483647L || (*end && *end != ',') || n >= cap)
            return cli_usage_error("%s: '%s' is not a list of at most %d whole numbers >= 0", flag, text, cap), -1;
        out[n++] = (int)v;
        p = *end ? end + 1 : end;
    }
    return n;
}

int cli_parse_flip(const char *text, spkr_orientation *out) {
    if (!text) return cli_usage_error("--flip needs a value: vertical, none or rot180"), 0;
    if (!strcmp(text, "vertical")) *out = SPKR_ORIENT_FLIP_VERTICAL;
    else if (!strcmp(text, "none")) *out = SPKR_ORIENT_NONE;
    else if (!strcmp(text, "rot180")) *out = SPKR_ORIENT_ROTATE_180;
    else return cli_usage_error("--flip: '%s' is not one of vertical, none, rot180", text), 0;
    return 1;
}

float *cli_load_gray(const char *path, int *width, int *height, char *err, size_t err_size) {
    int w, h, c;
    size_t i, n;
    float *out;
    unsigned char *px = stbi_load(path, &w, &h, &c, 0);
    if (!px) {
        snprintf(err, err_size, "%s: cannot read image (%s)", path, stbi_failure_reason());
        return NULL;
    }
    n = (size_t)w * (size_t)h;
    out = (float *)malloc(n * sizeof(float));
    if (!out) {
        stbi_image_free(px);
        snprintf(err, err_size, "%s: out of memory", path);
        return NULL;
    }
    for (i = 0; i < n; i++) {
        const unsigned char *p = px + i * (size_t)c;
        if (c >= 3) out[i] = 0.299f * p[0] + 0.587f * p[1] + 0.114f * p[2]; /* Rec. 601 luma */
        else out[i] = p[0];
    }
    stbi_image_free(px);
    *width = w;
    *height = h;
    return out;
}

int cli_write_png_atomic(const char *path, const unsigned char *gray, int width, int height, int channels) {
    size_t len = strlen(path);
    char *tmp = (char *)malloc(len + 5);
    int ok;
    if (!tmp) return -1;
    memcpy(tmp, path, len);
    memcpy(tmp + len, ".tmp", 5);
    ok = stbi_write_png(tmp, width, height, channels, gray, width * channels);
    if (ok && rename(tmp, path) == 0) {
        free(tmp);
        return 0;
    }
    remove(tmp);
    free(tmp);
    return -1;
}

int cli_format_path(char *out, size_t out_size, const char *pattern, int value) {
    const char *p = strchr(pattern, '%');
    int n;
    if (!p) n = snprintf(out, out_size, "%s", pattern);
    else {
        /* accept exactly one conversion of the form %[0][width]d */
        const char *q = p + 1;
        if (*q == '0') q++;
        while (*q >= '0' && *q <= '9') q++;
        if (*q != 'd' || strchr(q, '%')) return -1;
        n = snprintf(out, out_size, pattern, value);
    }
    return (n < 0 || (size_t)n >= out_size) ? -1 : 0;
}

int cli_load_stream(const char *path, const spkr_format *format, int keep_whole_frames, spkr_stream *out) {
    spkr_decode_desc dd;
    spkr_decode_info info;
    spkr_result r;
    size_t frame_bytes;
    memset(&dd, 0, sizeof(dd));
    dd.format = *format;
    dd.keep_whole_frames = keep_whole_frames;
    r = spkr_format_frame_bytes(format, &frame_bytes);
    if (r == SPKR_ERROR_BAD_DIMENSIONS) /* the sizes come from the flags: a usage error */
        return cli_usage_error("%s: %dx%d is not a valid frame size: width*height must be a positive multiple of 8 "
                              "(and with row tags, width and --row-tags multiples of 8; --row-tags is %d)", path,
                               format->width, format->height, format->row_tag_bits);
    if (r != SPKR_OK) return cli_usage_error("%s: frame size %dx%d: %s", path, format->width, format->height,
                                             spkr_result_string(r));
    errno = 0;
    r = spkr_decode_file(path, &dd, out, &info);
    if (r == SPKR_ERROR_IO) return cli_data_error("%s: cannot read: %s", path, errno ? strerror(errno) : "read error");
    if (r == SPKR_ERROR_TRUNCATED && info.frames == 0)
        return cli_data_error("%s: %zu bytes is less than one %zu-byte frame of %dx%d (wrong -W/-H?)", path,
                              info.trailing_bytes, info.stored_frame_bytes, format->width, format->height);
    if (r == SPKR_ERROR_TRUNCATED)
        return cli_data_error("%s: size is not a whole number of %zu-byte frames (%dx%d): %d whole frames and %zu bytes "
                              "left over; pass --keep-whole-frames to use the %d whole frames",
                              path, info.stored_frame_bytes, format->width, format->height, info.frames,
                              info.trailing_bytes, info.frames);
    if (r != SPKR_OK) return cli_data_error("%s: %s", path, spkr_result_string(r));
    if (out->frames == 0) {
        spkr_stream_free(out);
        return cli_data_error("%s: no frames (an empty file, or smaller than one %zu-byte frame)", path,
                              info.stored_frame_bytes);
    }
    if (info.trailing_bytes > 0)
        fprintf(stderr, "spikerecon: %s: %zu trailing bytes after %d whole frames ignored\n", path,
                info.trailing_bytes, info.frames);
    return CLI_OK;
}

void cli_stream_options_default(cli_stream_options *o) {
    memset(o, 0, sizeof(*o));
    o->format.width = 400;
    o->format.height = 250;
    o->format.orientation = SPKR_ORIENT_FLIP_VERTICAL;
}

int cli_parse_stream_option(int argc, char **argv, int *i, cli_stream_options *o, int *status) {
    const char *a = argv[*i], *val = *i + 1 < argc ? argv[*i + 1] : NULL;
    int ok = 1;
    if (!strcmp(a, "-W")) ok = cli_parse_int("-W", val, 1, 16384, &o->format.width);
    else if (!strcmp(a, "-H")) ok = cli_parse_int("-H", val, 1, 16384, &o->format.height);
    else if (!strcmp(a, "--flip")) ok = cli_parse_flip(val, &o->format.orientation);
    else if (!strcmp(a, "--row-tags")) ok = cli_parse_int("--row-tags", val, 0, 4096, &o->format.row_tag_bits);
    else if (!strcmp(a, "--keep-whole-frames")) { o->keep_whole_frames = 1; return 1; }
    else return 0;
    (*i)++;
    if (!ok) *status = CLI_USAGE;
    return 1;
}

static const struct { const char *name; cli_method method; } cli_methods[] = {
    {"mahtf", CLI_METHOD_MAHTF}, {"stf", CLI_METHOD_STF}, {"ltf", CLI_METHOD_LTF},
    {"tfi", CLI_METHOD_TFI}, {"tfp", CLI_METHOD_TFP},
};

int cli_parse_method(const char *text, cli_method *out) {
    size_t i;
    for (i = 0; text && i < sizeof(cli_methods) / sizeof(cli_methods[0]); i++)
        if (!strcmp(text, cli_methods[i].name)) { *out = cli_methods[i].method; return 1; }
    return cli_usage_error("--method: '%s' is not one of mahtf, stf, ltf, tfi, tfp", text ? text : ""), 0;
}

const char *cli_method_name(cli_method m) {
    size_t i;
    for (i = 0; i < sizeof(cli_methods) / sizeof(cli_methods[0]); i++)
        if (cli_methods[i].method == m) return cli_methods[i].name;
    return "?";
}

const char cli_recon_flags_help[] =
    "  --method mahtf|stf|ltf|tfi|tfp   (default mahtf)\n"
    "  --preset fast|balanced|quality   MAHTF speed-quality preset (default balanced)\n"
    "  --window L        TFP window, or the MAHTF temporal window, in polls (41 / 40)\n"
    "  --tfi-m M         TFI spikes on each side (1); --search S  TFI search radius (40)\n"
    "  --stf-radius R --stf-sigma S --ltf-interval T --ltf-radius R --local-window N --block B\n"
    "  --ridge X --occlusion X --interp bilinear|bicubic --prelim tfi|spikes --no-shortcuts\n";

/* Picks one of `names` (NULL-terminated); the index + 1, or 0 after a usage error. */
static int cli_parse_choice(const char *flag, const char *text, const char *const *names) {
    int i;
    for (i = 0; text && names[i]; i++)
        if (!strcmp(text, names[i])) return i + 1;
    cli_usage_error("%s: '%s' is not a valid choice", flag, text ? text : "");
    return 0;
}

int cli_parse_recon_option(int argc, char **argv, int *i, cli_recon_options *o, int *status) {
    static const char *const presets[] = {"fast", "balanced", "quality", NULL};
    static const char *const interps[] = {"bilinear", "bicubic", NULL};
    static const char *const prelims[] = {"tfi", "spikes", NULL};
    const char *a = argv[*i], *val = *i + 1 < argc ? argv[*i + 1] : NULL;
    spkr_mahtf_desc *d = &o->mahtf;
    double x = 0.0;
    int ok, c;
    if (!strcmp(a, "--no-shortcuts")) { d->force_full = 1; return 1; }
    if (!strcmp(a, "--method")) ok = cli_parse_method(val, &o->method);
    else if (!strcmp(a, "--window")) ok = cli_parse_int(a, val, 1, 65535, &o->window);
    else if (!strcmp(a, "--tfi-m")) ok = cli_parse_int(a, val, 1, 64, &o->tfi_m);
    else if (!strcmp(a, "--search")) ok = cli_parse_int(a, val, 1, 65535, &o->tfi_search);
    else if (!strcmp(a, "--stf-radius")) ok = cli_parse_int(a, val, 1, 64, &d->stf_radius);
    else if (!strcmp(a, "--ltf-interval")) ok = cli_parse_int(a, val, 1, 256, &d->ltf_interval);
    else if (!strcmp(a, "--ltf-radius")) ok = cli_parse_int(a, val, 1, 8, &d->ltf_radius);
    else if (!strcmp(a, "--local-window")) ok = cli_parse_int(a, val, 3, 255, &d->local_window);
    else if (!strcmp(a, "--block")) ok = cli_parse_int(a, val, 1, 256, &d->block);
    else if (!strcmp(a, "--stf-sigma")) { ok = cli_parse_double(a, val, 0.05, 100, &x); d->stf_sigma = (float)x; }
    else if (!strcmp(a, "--ridge")) { ok = cli_parse_double(a, val, 1e-6, 1e6, &x); d->ridge = (float)x; }
    else if (!strcmp(a, "--occlusion")) { ok = cli_parse_double(a, val, -1, 1e6, &x); d->occlusion = x == 0.0 ? -1.0f : (float)x; }
    else if (!strcmp(a, "--preset")) { c = cli_parse_choice(a, val, presets); ok = c != 0; d->preset = (spkr_mahtf_preset)(SPKR_PRESET_FAST + c - 1); }
    else if (!strcmp(a, "--interp")) { c = cli_parse_choice(a, val, interps); ok = c != 0; d->interp = (spkr_interp)(SPKR_INTERP_BILINEAR + c - 1); }
    else if (!strcmp(a, "--prelim")) { c = cli_parse_choice(a, val, prelims); ok = c != 0; d->prelim = (spkr_prelim)(SPKR_PRELIM_TFI + c - 1); }
    else return 0;
    (*i)++;
    if (!ok) *status = CLI_USAGE;
    return 1;
}

spkr_result cli_reconstructor_init(cli_reconstructor *r, const spkr_stream *s, const cli_recon_options *o) {
    spkr_mahtf_desc d = o->mahtf;
    memset(r, 0, sizeof(*r));
    r->stream = s;
    r->options = *o;
    if (o->method != CLI_METHOD_MAHTF && o->method != CLI_METHOD_STF && o->method != CLI_METHOD_LTF) return SPKR_OK;
    d.method = o->method == CLI_METHOD_STF ? SPKR_MAHTF_STF_ONLY : o->method == CLI_METHOD_LTF ? SPKR_MAHTF_LTF_ONLY : SPKR_MAHTF_FULL;
    if (o->window) d.window = o->window;
    if (o->tfi_m) d.tfi_cycles = o->tfi_m;
    r->has_ctx = 1;
    return spkr_mahtf_init(&r->ctx, s, &d);
}

spkr_result cli_reconstruct_frame(cli_reconstructor *r, int t, float *rate) {
    const cli_recon_options *o = &r->options;
    switch (o->method) {
    case CLI_METHOD_TFI: return spkr_tfi(r->stream, t, o->tfi_m, o->tfi_search, rate);
    case CLI_METHOD_TFP: return spkr_tfp(r->stream, t, o->window, rate);
    default: return spkr_mahtf_frame(&r->ctx, t, rate);
    }
}

void cli_reconstructor_free(cli_reconstructor *r) {
    if (r->has_ctx) spkr_mahtf_free(&r->ctx);
    r->has_ctx = 0;
}
