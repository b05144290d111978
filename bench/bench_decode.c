/* bench_decode.c - decoding throughput on one core at camera scale (make bench-decode).

   What a live camera needs: the PKU 400x250 camera polls 40,000 times a
   second, 12,500 bytes a poll = 500 MB/s (its raw output, 2 tag bytes after
   every 50-byte row, is 13,000 bytes a poll = 520 MB/s), and those bytes come
   from a transport, never from the cache. So every case here decodes an
   encoded buffer of at least 256 MiB (20,000+ frames, tiled from 2,000
   distinct random frames with 30% of the pixels firing), far larger than the
   caches, and reports over 5 or 7 runs the median (and the slowest..fastest)
   MB/s of stored input bytes, the frames/s, and frames/s against the
   camera's 40,000 polls/s.

   Cases: spkr_decode_memory into a stream (vertical flip, upright, rotate 180,
   and a 404-pixel-wide layout whose rows are not whole bytes: the bit-by-bit
   path); the push decoder on the camera's raw tagged layout in 64 KiB chunks;
   the framer on it, intact and with one byte lost every 50 frames (the
   resynchronisation path); the push decoder on the untagged layout (the
   fastest path). spkr_decode_memory allocates a new 268 MB stream each time,
   and first touching fresh memory can cost more than the decoding (page
   faults), so the whole-byte orientations run again into one reused, already
   touched buffer (through the allocator hook), and two references without
   decoding follow: the first touch of a fresh stream-sized allocation, and a
   plain read of the input (the memory ceiling).
   Before a path is timed its first frames are compared byte for byte with the
   source frames; every timed run must emit the expected number of frames, in
   order, with a checksum (three words of every frame) equal to the one
   computed from the source, so a broken path cannot report a speed.

   Ends with light inference speed (TFP, TFI) at 400x250, as before. */
#define _POSIX_C_SOURCE 199309L
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "bench_util.h"

#define MIN_INPUT_BYTES ((size_t)256 << 20) /* stored bytes decoded per case */
#define DISTINCT 2000                       /* distinct source frames, tiled */
#define DENSITY 0.3                         /* share of the pixels firing at each poll */
#define HEIGHT 250
#define RUNS 7                              /* per case, but SLOW_RUNS for the bit-by-bit path */
#define SLOW_RUNS 5
#define CHUNK 65536                         /* bytes per push */
#define VERIFY_FRAMES 200                   /* frames compared byte for byte before timing */
#define LOSS_EVERY 50                       /* lossy framer case: one data byte lost every 50 frames */
#define CAMERA_POLLS 40000.0
#define REPEATS 9                           /* light inference */

typedef enum {
    PATH_MEMORY,        /* spkr_decode_memory into a new stream */
    PATH_MEMORY_REUSED, /* the same, the stream's buffer handed back pre-touched by the allocator */
    PATH_PUSH,          /* spkr_decoder_push */
    PATH_FRAMER,        /* spkr_framer_push */
    PATH_TOUCH,         /* no decoding: malloc and memset a stream's worth of bytes */
    PATH_READ           /* no decoding: sum the input's 64-bit words */
} path_kind;

typedef struct bench_case {
    const char *heading;         /* printed above the row when not NULL */
    const char *name;
    path_kind path;
    int runs;                    /* RUNS or SLOW_RUNS */
    int width;                   /* height is HEIGHT */
    spkr_orientation orientation;
    int row_tag_bits;            /* tags hold the row number (little-endian uint16) */
    int loss_every;              /* one data byte removed in every loss_every-th frame; 0 = none */
} bench_case;

static volatile uint64_t bench_sink; /* keeps the plain read observable */
/* memset through a volatile pointer: malloc + memset + free cannot be optimised away */
static void *(*volatile touch_memory)(void *, int, size_t) = memset;

/* ---- source frames and encoded buffers -------------------------------- */

static uint64_t splitmix64(uint64_t *state) {
    uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/* DISTINCT upright frames, each pixel firing with probability DENSITY. */
static int make_source(spkr_stream *s, int width, int height, uint64_t seed) {
    const uint32_t threshold = (uint32_t)(DENSITY * 4294967296.0);
    size_t k, n = (size_t)width * (size_t)height;
    int t;
    spkr_stream_desc sd;
    memset(&sd, 0, sizeof(sd));
    sd.width = width;
    sd.height = height;
    if (spkr_stream_init(s, &sd) != SPKR_OK) return 0;
    if (spkr_stream_reserve(s, DISTINCT) != SPKR_OK) return 0;
    for (t = 0; t < DISTINCT; t++) {
        uint8_t *frame;
        if (spkr_stream_append(s, NULL) != SPKR_OK) { spkr_stream_free(s); return 0; }
        frame = s->bits + (size_t)t * s->frame_bytes;
        for (k = 0; k < n; k += 2) { /* two 32-bit draws per 64-bit number */
            uint64_t r = splitmix64(&seed);
            if ((uint32_t)r < threshold) frame[k >> 3] = (uint8_t)(frame[k >> 3] | (1u << (k & 7)));
            if (k + 1 < n && (uint32_t)(r >> 32) < threshold)
                frame[(k + 1) >> 3] = (uint8_t)(frame[(k + 1) >> 3] | (1u << ((k + 1) & 7)));
        }
    }
    return 1;
}

/* Whether stored frame t of a lossy buffer has lost a byte. */
static int frame_damaged(int64_t t, int every) { return every > 0 && t % every == every / 2; }

/* Encodes the source with format f, writes the row number into each row's
   tag (as the framer's built-in check expects) and tiles the result to
   `frames` stored frames. NULL on failure. */
static uint8_t *make_encoded(const spkr_stream *src, const spkr_format *f, int frames, size_t *size) {
    size_t sfb, one, total, off;
    uint8_t *tile, *buf;
    if (spkr_format_frame_bytes(f, &sfb) != SPKR_OK || spkr_encoded_size(src, f, 0, -1, &one) != SPKR_OK) return NULL;
    if (!(tile = (uint8_t *)malloc(one))) return NULL;
    if (spkr_encode_memory(src, f, 0, -1, tile, one) != SPKR_OK) { free(tile); return NULL; }
    if (f->row_tag_bits > 0) {
        size_t row_data = (size_t)f->width / 8u, stride = row_data + (size_t)f->row_tag_bits / 8u;
        int t, y;
        for (t = 0; t < src->frames; t++)
            for (y = 0; y < f->height; y++) {
                uint8_t *tag = tile + (size_t)t * sfb + (size_t)y * stride + row_data;
                tag[0] = (uint8_t)(y & 0xFF);
                tag[1] = (uint8_t)(y >> 8);
            }
    }
    total = (size_t)frames * sfb;
    if (!(buf = (uint8_t *)malloc(total))) { free(tile); return NULL; }
    for (off = 0; off < total; off += one) memcpy(buf + off, tile, total - off < one ? total - off : one);
    free(tile);
    *size = total;
    return buf;
}

/* Removes one data byte (never a tag byte) from every damaged frame, in
   place, so every later byte moves; returns the new size. */
static size_t lose_bytes(uint8_t *buf, size_t size, const spkr_format *f, size_t sfb, int every, int *lost) {
    size_t row_data = (size_t)f->width / 8u, stride = row_data + (size_t)f->row_tag_bits / 8u;
    size_t rd = 0, wr = 0;
    int64_t t, frames = (int64_t)(size / sfb);
    *lost = 0;
    for (t = 0; t < frames; t++) {
        size_t pos;
        if (!frame_damaged(t, every)) continue;
        pos = (size_t)t * sfb + (size_t)((t * 7) % f->height) * stride + (size_t)((t * 13) % (int64_t)row_data);
        memmove(buf + wr, buf + rd, pos - rd);
        wr += pos - rd;
        rd = pos + 1;
        ++*lost;
    }
    memmove(buf + wr, buf + rd, size - rd);
    return wr + (size - rd);
}

/* ---- frame sinks ------------------------------------------------------ */

static uint64_t fold_frame(uint64_t h, const uint8_t *frame, size_t bytes, int64_t index) {
    uint64_t a, b, c;
    memcpy(&a, frame, 8);
    memcpy(&b, frame + bytes / 2u, 8);
    memcpy(&c, frame + bytes - 8u, 8);
    h ^= a ^ ((b << 21) | (b >> 43)) ^ ((c << 42) | (c >> 22)) ^ (uint64_t)index;
    return h * 0x100000001B3ull;
}

/* The timed callback: touches the frame, checks the order. */
typedef struct sink {
    uint64_t sum;
    int64_t frames;
    size_t frame_bytes;
    int out_of_order;
} sink;

static int sink_frame(void *user, const uint8_t *frame, int64_t index) {
    sink *k = (sink *)user;
    if (index != k->frames) k->out_of_order = 1;
    k->sum = fold_frame(k->sum, frame, k->frame_bytes, index);
    k->frames++;
    return 0;
}

/* The checksum and frame count a correct decoder produces. */
static uint64_t expected_sum(const spkr_stream *src, int frames, int every, int64_t *out_frames) {
    uint64_t h = 0;
    int64_t t, i = 0;
    for (t = 0; t < frames; t++)
        if (!frame_damaged(t, every))
            h = fold_frame(h, src->bits + (size_t)(t % DISTINCT) * src->frame_bytes, src->frame_bytes, i++);
    *out_frames = i;
    return h;
}

/* The untimed check: every frame equal to its source frame. */
typedef struct verifier {
    const spkr_stream *src;
    int every;
    int64_t next;    /* stored frame expected next */
    int64_t checked;
    int bad;
} verifier;

static int verify_frame(void *user, const uint8_t *frame, int64_t index) {
    verifier *v = (verifier *)user;
    while (frame_damaged(v->next, v->every)) v->next++;
    if (index != v->checked ||
        memcmp(frame, v->src->bits + (size_t)(v->next % DISTINCT) * v->src->frame_bytes, v->src->frame_bytes) != 0)
        v->bad = 1;
    v->next++;
    v->checked++;
    return 0;
}

/* Pushes buf in CHUNK-byte pieces through a push decoder or a framer. */
static spkr_result feed(path_kind path, const spkr_format *f, const uint8_t *buf, size_t size, spkr_frame_fn fn,
                        void *user, spkr_capture_stats *stats) {
    spkr_result r = SPKR_OK;
    size_t off, used;
    if (path == PATH_PUSH) {
        spkr_decoder d;
        spkr_decoder_desc dd;
        memset(&dd, 0, sizeof(dd));
        dd.format = *f;
        if ((r = spkr_decoder_init(&d, &dd)) != SPKR_OK) return r;
        for (off = 0; off < size && r == SPKR_OK; off += CHUNK) {
            size_t n = size - off < CHUNK ? size - off : CHUNK;
            r = spkr_decoder_push(&d, buf + off, n, fn, user, &used);
            if (r == SPKR_OK && used != n) r = SPKR_ERROR_CANCELLED;
        }
        memset(stats, 0, sizeof(*stats));
        stats->frames_out = d.frames_out;
        spkr_decoder_free(&d);
    } else {
        spkr_framer fr;
        spkr_framer_desc fd;
        memset(&fd, 0, sizeof(fd));
        fd.format = *f; /* built-in tag check: the 16-bit tag is the row number */
        if ((r = spkr_framer_init(&fr, &fd)) != SPKR_OK) return r;
        for (off = 0; off < size && r == SPKR_OK; off += CHUNK) {
            size_t n = size - off < CHUNK ? size - off : CHUNK;
            r = spkr_framer_push(&fr, buf + off, n, fn, user, &used);
            if (r == SPKR_OK && used != n) r = SPKR_ERROR_CANCELLED;
        }
        if (r == SPKR_OK) r = spkr_framer_stats(&fr, stats);
        spkr_framer_free(&fr);
    }
    return r;
}

/* An allocator that hands one pre-touched block to the stream's allocation
   (of exactly `size` bytes) and mallocs the rest: the cost of decoding into
   a stream buffer that is reused, without the first-touch page faults. */
typedef struct reuse_pool {
    uint8_t *block;
    size_t size;
    int in_use;
} reuse_pool;

static void *pool_alloc(void *user, size_t size) {
    reuse_pool *p = (reuse_pool *)user;
    if (size == p->size && !p->in_use) {
        p->in_use = 1;
        return p->block;
    }
    return malloc(size);
}

static void pool_free(void *user, void *ptr) {
    reuse_pool *p = (reuse_pool *)user;
    if (ptr && ptr == p->block) p->in_use = 0;
    else free(ptr);
}

/* ---- machine ---------------------------------------------------------- */

/* "48 KiB", "1 MiB", "508 MiB"; "?" when unknown. */
static void format_size(char *out, size_t n, long bytes) {
    if (bytes <= 0) snprintf(out, n, "?");
    else if (bytes >= (1L << 20)) snprintf(out, n, "%.0f MiB", (double)bytes / (1L << 20));
    else snprintf(out, n, "%ld KiB", bytes >> 10);
}

/* Nanoseconds per dependent load over a random cycle through `bytes` of
   memory, one 64-byte line per step: what an access costs that no prefetcher
   can hide. Negative on failure. */
static double load_latency_ns(size_t bytes) {
    size_t lines = bytes / 64u, k, p = 0, steps = 2000000;
    size_t *a = (size_t *)malloc(bytes), *order = (size_t *)malloc(lines * sizeof(size_t));
    uint64_t seed = 42;
    double t0, t;
    if (!a || !order) { free(a); free(order); return -1.0; }
    for (k = 0; k < lines; k++) order[k] = k;
    for (k = lines - 1; k > 0; k--) {
        size_t j = (size_t)(splitmix64(&seed) % (k + 1)), tmp = order[k];
        order[k] = order[j];
        order[j] = tmp;
    }
    for (k = 0; k < lines; k++) a[order[k] * 8u] = order[(k + 1) % lines] * 8u;
    free(order);
    for (k = 0; k < lines; k++) p = a[p]; /* one lap to warm what can be warmed */
    t0 = bench_now();
    for (k = 0; k < steps; k++) p = a[p];
    t = bench_now() - t0;
    bench_sink += p;
    free(a);
    return t / (double)steps * 1e9;
}

static void print_machine(void) {
    char line[512], model[256] = "?", cache[64] = "?", s1[32], s2[32], s3[32];
    FILE *f = fopen("/proc/cpuinfo", "r");
    long l1 = 0, l2 = 0, l3 = 0;
    double lat[3];
    if (f) {
        while (fgets(line, sizeof(line), f)) {
            char *colon = strchr(line, ':'), *nl = strchr(line, '\n');
            if (nl) *nl = '\0';
            if (!colon) continue;
            if (!strncmp(line, "model name", 10) && model[0] == '?') snprintf(model, sizeof(model), "%s", colon + 2);
            if (!strncmp(line, "cache size", 10) && cache[0] == '?') snprintf(cache, sizeof(cache), "%s", colon + 2);
        }
        fclose(f);
    }
#ifdef _SC_LEVEL1_DCACHE_SIZE
    l1 = sysconf(_SC_LEVEL1_DCACHE_SIZE);
    l2 = sysconf(_SC_LEVEL2_CACHE_SIZE);
    l3 = sysconf(_SC_LEVEL3_CACHE_SIZE);
#endif
    printf("machine: %s, %ld logical cores; timings on one core\n", model, sysconf(_SC_NPROCESSORS_ONLN));
    format_size(s1, sizeof(s1), l1);
    format_size(s2, sizeof(s2), l2);
    format_size(s3, sizeof(s3), l3);
    printf("caches as reported (sysconf): L1d %s, L2 %s, L3 %s; /proc/cpuinfo cache size: %s\n", s1, s2, s3, cache);
    lat[0] = load_latency_ns((size_t)256 << 10);
    lat[1] = load_latency_ns((size_t)16 << 20);
    lat[2] = load_latency_ns((size_t)256 << 20);
    if (lat[0] < 0 || lat[1] < 0 || lat[2] < 0) printf("dependent random loads: out of memory\n");
    else printf("dependent random loads (a cache hit or a miss): %.0f ns over 256 KiB, %.0f ns over 16 MiB, "
                "%.0f ns over 256 MiB\n", lat[0], lat[1], lat[2]);
}

/* ---- one case --------------------------------------------------------- */

typedef struct input {
    spkr_format format;
    int frames;        /* stored frames before any loss */
    int lost;          /* bytes removed (one per damaged frame) */
    uint8_t *buf;
    size_t size;       /* stored bytes in buf */
} input;

/* Builds (or keeps, when the layout is the same and intact) the input of case c. */
static int prepare_input(input *in, const bench_case *c, const spkr_stream *src) {
    spkr_format f;
    size_t sfb;
    memset(&f, 0, sizeof(f));
    f.width = c->width;
    f.height = HEIGHT;
    f.orientation = c->orientation;
    f.row_tag_bits = c->row_tag_bits;
    if (spkr_format_frame_bytes(&f, &sfb) != SPKR_OK) return 0;
    if (in->buf && in->lost == 0 && !memcmp(&f, &in->format, sizeof(f))) { /* same layout, still intact */
        if (c->loss_every > 0) in->size = lose_bytes(in->buf, in->size, &f, sfb, c->loss_every, &in->lost);
        return 1;
    }
    free(in->buf); /* one buffer at a time */
    in->buf = NULL;
    in->format = f;
    in->frames = (int)((MIN_INPUT_BYTES + sfb - 1u) / sfb);
    in->lost = 0;
    if (!(in->buf = make_encoded(src, &f, in->frames, &in->size))) return 0;
    if (c->loss_every > 0) in->size = lose_bytes(in->buf, in->size, &f, sfb, c->loss_every, &in->lost);
    return 1;
}

/* Sum of the buffer's 64-bit words: reading at the memory's pace. */
static uint64_t read_all(const uint8_t *buf, size_t size) {
    uint64_t s = 0, w;
    size_t k;
    for (k = 0; k + 8u <= size; k += 8u) {
        memcpy(&w, buf + k, 8);
        s += w;
    }
    for (; k < size; k++) s += buf[k];
    return s;
}

/* Decodes in->buf with spkr_decode_memory (through pool when not NULL) and
   checks the stream: frame count and checksum. Returns the seconds taken by
   the call, negative on failure. */
static double time_memory_decode(const bench_case *c, const input *in, reuse_pool *pool, uint64_t want_sum) {
    spkr_decode_desc dd;
    spkr_stream s;
    spkr_result r;
    uint64_t h = 0;
    double t0, t;
    int k;
    memset(&dd, 0, sizeof(dd));
    dd.format = in->format;
    if (pool) {
        dd.allocator.alloc_fn = pool_alloc;
        dd.allocator.free_fn = pool_free;
        dd.allocator.user = pool;
    }
    t0 = bench_now();
    r = spkr_decode_memory(in->buf, in->size, &dd, &s, NULL);
    t = bench_now() - t0;
    if (r != SPKR_OK) {
        printf("%s: decoding failed: %s\n", c->name, spkr_result_string(r));
        return -1.0;
    }
    for (k = 0; k < s.frames; k++) h = fold_frame(h, s.bits + (size_t)k * s.frame_bytes, s.frame_bytes, k);
    if (s.frames != in->frames || h != want_sum || (pool && s.bits != pool->block)) {
        printf("%s: %d frames decoded (want %d)%s%s\n", c->name, s.frames, in->frames,
               h != want_sum ? ", wrong checksum" : "", pool && s.bits != pool->block ? ", pool not used" : "");
        t = -1.0;
    }
    spkr_stream_free(&s);
    return t;
}

/* Untimed: the first VERIFY_FRAMES frames of the path equal their source frames. */
static int verify_first_frames(const bench_case *c, const input *in, const spkr_stream *src, size_t prefix) {
    spkr_capture_stats st;
    if (c->path == PATH_MEMORY || c->path == PATH_MEMORY_REUSED) {
        spkr_decode_desc dd;
        spkr_stream s;
        int t, bad = 0;
        memset(&dd, 0, sizeof(dd));
        dd.format = in->format;
        if (spkr_decode_memory(in->buf, prefix, &dd, &s, NULL) != SPKR_OK) {
            printf("%s: decoding the first frames failed\n", c->name);
            return 0;
        }
        for (t = 0; t < s.frames && !bad; t++)
            bad = memcmp(s.bits + (size_t)t * s.frame_bytes, src->bits + (size_t)(t % DISTINCT) * src->frame_bytes,
                         src->frame_bytes) != 0;
        if (bad || s.frames != VERIFY_FRAMES) printf("%s: the first frames differ from their source\n", c->name);
        spkr_stream_free(&s);
        return !bad && t == VERIFY_FRAMES;
    }
    if (c->path == PATH_PUSH || c->path == PATH_FRAMER) {
        verifier v;
        memset(&v, 0, sizeof(v));
        v.src = src;
        v.every = c->loss_every;
        /* a lossy prefix holds fewer whole frames: those damaged and the last one cut */
        if (feed(c->path, &in->format, in->buf, prefix, verify_frame, &v, &st) != SPKR_OK || v.bad ||
            v.checked < VERIFY_FRAMES - (c->loss_every > 0 ? VERIFY_FRAMES / c->loss_every + 2 : 0)) {
            printf("%s: the first frames differ from their source (%lld checked)\n", c->name, (long long)v.checked);
            return 0;
        }
    }
    return 1;
}

/* Runs case c c->runs times on in; prints its row. Returns 0 on any failure. */
static int run_case(const bench_case *c, const input *in, const spkr_stream *src) {
    double times[RUNS > SLOW_RUNS ? RUNS : SLOW_RUNS];
    bench_stats tm;
    int64_t want_frames;
    uint64_t want_sum = expected_sum(src, in->frames, c->loss_every, &want_frames);
    spkr_capture_stats st;
    reuse_pool pool;
    char note[160] = "";
    size_t sfb, stream_bytes = (size_t)in->frames * src->frame_bytes;
    int i, ok = 1;
    double fr;
    if (c->runs < 5 || c->runs > (int)(sizeof(times) / sizeof(times[0]))) return 0;
    if (spkr_format_frame_bytes(&in->format, &sfb) != SPKR_OK) return 0;
    if (!verify_first_frames(c, in, src, (size_t)VERIFY_FRAMES * sfb)) return 0;
    memset(&st, 0, sizeof(st));
    memset(&pool, 0, sizeof(pool));
    if (c->path == PATH_MEMORY_REUSED) {
        pool.size = stream_bytes;
        if (!(pool.block = (uint8_t *)malloc(pool.size))) {
            printf("%s: out of memory\n", c->name);
            return 0;
        }
        touch_memory(pool.block, 0, pool.size);
    }

    for (i = 0; i < c->runs && ok; i++) {
        double t0;
        if (c->path == PATH_MEMORY || c->path == PATH_MEMORY_REUSED) {
            times[i] = time_memory_decode(c, in, c->path == PATH_MEMORY_REUSED ? &pool : NULL, want_sum);
            ok = times[i] >= 0.0;
            snprintf(note, sizeof(note), c->path == PATH_MEMORY ? "incl. allocating the %.0f MB stream"
                                                                : "the allocator hands back one touched %.0f MB buffer",
                     (double)stream_bytes / 1e6);
        } else if (c->path == PATH_TOUCH) {
            uint8_t *p = (uint8_t *)malloc(stream_bytes);
            if (!p) {
                printf("%s: out of memory\n", c->name);
                ok = 0;
                break;
            }
            t0 = bench_now();
            touch_memory(p, 1, stream_bytes);
            times[i] = bench_now() - t0;
            bench_sink += p[stream_bytes / 3u];
            free(p);
            snprintf(note, sizeof(note), "memset of a fresh %.0f MB malloc, no decoding", (double)stream_bytes / 1e6);
        } else if (c->path == PATH_READ) {
            t0 = bench_now();
            bench_sink += read_all(in->buf, in->size);
            times[i] = bench_now() - t0;
            snprintf(note, sizeof(note), "sum of 64-bit words, no decoding");
        } else {
            sink k;
            spkr_result r;
            memset(&k, 0, sizeof(k));
            k.frame_bytes = src->frame_bytes;
            t0 = bench_now();
            r = feed(c->path, &in->format, in->buf, in->size, sink_frame, &k, &st);
            times[i] = bench_now() - t0;
            if (r != SPKR_OK || k.out_of_order || k.frames != want_frames || k.sum != want_sum ||
                st.frames_out != want_frames) {
                printf("%s: run %d emitted %lld frames (want %lld)%s%s: %s\n", c->name, i, (long long)k.frames,
                       (long long)want_frames, k.out_of_order ? ", out of order" : "",
                       k.sum != want_sum ? ", wrong checksum" : "", spkr_result_string(r));
                ok = 0;
            }
            if (c->path == PATH_FRAMER)
                snprintf(note, sizeof(note), "out %lld of %d, resyncs %lld, dropped %llu B", (long long)st.frames_out,
                         in->frames, (long long)st.resyncs, (unsigned long long)st.bytes_dropped);
        }
    }
    free(pool.block);
    if (!ok) return 0;
    tm = bench_summarise(times, c->runs);
    fr = c->path == PATH_READ || c->path == PATH_TOUCH ? (double)in->frames : (double)want_frames;
    if (c->heading) printf("%s\n", c->heading);
    printf("%-40s %4d %6.0f %7.0f %7.0f..%-7.0f %9.0f %6.2f  %s\n", c->name, c->runs, in->size / 1e6,
           in->size / tm.median / 1e6, in->size / tm.max / 1e6, in->size / tm.min / 1e6, fr / tm.median,
           fr / tm.median / CAMERA_POLLS, note);
    return 1;
}

/* ---- light inference in a sequence ------------------------------------- */
/* TFP and TFI of 400 consecutive polls through the reconstructor (the way
   `spikerecon reconstruct --from --to` runs them), 1 and 2 workers, on 2000
   frames of uniform random bytes (half the pixels fire: the worst case for
   counting), against the way the Python toolkits compute a window mean:
   spikes expanded to float32, then a sum over the window for each frame
   (here in C). */

#define SEQ_POLLS 400

static double sequence_ms(const spkr_stream *src, spkr_method method, int window, int cycles, int workers, float *rate) {
    spkr_recon_desc rd;
    spkr_recon r;
    double t0;
    int t, p = 1000, done = 0;
    memset(&rd, 0, sizeof(rd));
    rd.width = src->width;
    rd.height = src->height;
    rd.method = method;
    rd.tfp.window = window;
    rd.tfi.cycles = cycles;
    rd.white_rate = 0.6f;
    rd.workers = workers;
    if (spkr_recon_init(&r, &rd) != SPKR_OK) return -1.0;
    spkr_recon_start_at(&r, p - r.history);
    t0 = bench_now();
    for (t = p - r.history; t < src->frames && done < SEQ_POLLS; t++) {
        spkr_recon_push(&r, src->bits + (size_t)t * src->frame_bytes);
        while (done < SEQ_POLLS && spkr_recon_ready(&r, p) == SPKR_OK) {
            if (spkr_recon_frame(&r, p, rate) != SPKR_OK) { spkr_recon_free(&r); return -1.0; }
            p++;
            done++;
        }
    }
    t0 = bench_now() - t0;
    spkr_recon_free(&r);
    return done == SEQ_POLLS ? t0 * 1e3 / SEQ_POLLS : -1.0;
}

/* The float32 way: every frame expanded once, then a 41-frame sum per output. */
static double float_window_ms(const spkr_stream *src, int window, float *rate) {
    size_t n = (size_t)src->width * src->height, k;
    float *expanded = (float *)malloc((size_t)(SEQ_POLLS + window) * n * sizeof(float)), inv = 1.0f / (float)window;
    double t0;
    int t, i;
    if (!expanded) return -1.0;
    t0 = bench_now();
    for (t = 0; t < SEQ_POLLS + window; t++) {
        const uint8_t *f = src->bits + (size_t)(1000 - window / 2 + t) * src->frame_bytes;
        for (k = 0; k < n; k++) expanded[(size_t)t * n + k] = (float)((f[k >> 3] >> (k & 7)) & 1);
    }
    for (t = 0; t < SEQ_POLLS; t++) {
        memset(rate, 0, n * sizeof(float));
        for (i = 0; i < window; i++) {
            const float *e = expanded + (size_t)(t + i) * n;
            for (k = 0; k < n; k++) rate[k] += e[k];
        }
        for (k = 0; k < n; k++) rate[k] *= inv;
    }
    t0 = bench_now() - t0;
    free(expanded);
    return t0 * 1e3 / SEQ_POLLS;
}

static int light_inference(void) {
    static const struct { const char *name; spkr_method method; int window, cycles; } rows[] = {
        {"TFP, 41 polls", SPKR_METHOD_TFP, 41, 0}, {"TFP, 13 polls", SPKR_METHOD_TFP, 13, 0},
        {"TFI, m=1, search 40", SPKR_METHOD_TFI, 0, 1}, {"TFI, m=4, search 40", SPKR_METHOD_TFI, 0, 4}};
    spkr_stream src;
    spkr_stream_desc sd;
    size_t c, k;
    int t, i, w;
    uint64_t h = 12345;
    float *rate = (float *)malloc(400 * 250 * sizeof(float));
    memset(&sd, 0, sizeof(sd));
    sd.width = 400;
    sd.height = 250;
    if (!rate || spkr_stream_init(&src, &sd) != SPKR_OK || spkr_stream_reserve(&src, 2000) != SPKR_OK) {
        printf("out of memory\n");
        free(rate);
        return 0;
    }
    for (t = 0; t < 2000; t++) {
        if (spkr_stream_append(&src, NULL) != SPKR_OK) { printf("out of memory\n"); spkr_stream_free(&src); free(rate); return 0; }
        for (k = 0; k < src.frame_bytes; k++) {
            h = h * 6364136223846793005ull + 1442695040888963407ull;
            src.bits[(size_t)t * src.frame_bytes + k] = (uint8_t)(h >> 56);
        }
    }
    printf("\nlight inference at 400x250 in a sequence of %d polls (the reconstructor), median of %d runs:\n", SEQ_POLLS, REPEATS);
    printf("%-34s %8s %10s %10s %12s\n", "method", "workers", "ms/frame", "frames/s", "x 40000/s");
    for (c = 0; c < sizeof(rows) / sizeof(rows[0]); c++)
        for (w = 1; w <= (rows[c].method == SPKR_METHOD_TFP ? 1 : 2); w++) { /* TFP has no work to share */
            double times[REPEATS];
            bench_stats tm;
            for (i = 0; i < REPEATS; i++) times[i] = sequence_ms(&src, rows[c].method, rows[c].window, rows[c].cycles, w, rate);
            tm = bench_summarise(times, REPEATS);
            if (tm.min < 0.0) { printf("%-34s failed\n", rows[c].name); continue; }
            printf("%-34s %8d %10.3f %10.0f %12.3f\n", rows[c].name, w, tm.median, 1e3 / tm.median, 1e3 / tm.median / 40000.0);
        }
    {
        double times[REPEATS];
        bench_stats tm;
        for (i = 0; i < REPEATS; i++) times[i] = float_window_ms(&src, 41, rate);
        tm = bench_summarise(times, REPEATS);
        printf("%-34s %8d %10.3f %10.0f %12.3f\n", "float32 window mean, 41 (reference)", 1, tm.median, 1e3 / tm.median,
               1e3 / tm.median / 40000.0);
    }
    spkr_stream_free(&src);
    free(rate);
    return 1;
}

int main(int argc, char **argv) {
    static const bench_case cases[] = {
        {NULL, "memory, vertical flip", PATH_MEMORY, RUNS, 400, SPKR_ORIENT_FLIP_VERTICAL, 0, 0},
        {NULL, "memory, vertical flip, reused buffer", PATH_MEMORY_REUSED, RUNS, 400, SPKR_ORIENT_FLIP_VERTICAL, 0, 0},
        {NULL, "memory, upright", PATH_MEMORY, RUNS, 400, SPKR_ORIENT_NONE, 0, 0},
        {NULL, "memory, upright, reused buffer", PATH_MEMORY_REUSED, RUNS, 400, SPKR_ORIENT_NONE, 0, 0},
        {NULL, "memory, rotate 180", PATH_MEMORY, RUNS, 400, SPKR_ORIENT_ROTATE_180, 0, 0},
        {NULL, "memory, rotate 180, reused buffer", PATH_MEMORY_REUSED, RUNS, 400, SPKR_ORIENT_ROTATE_180, 0, 0},
        {NULL, "memory, 404x250 flip (bit by bit)", PATH_MEMORY, SLOW_RUNS, 404, SPKR_ORIENT_FLIP_VERTICAL, 0, 0},
        {NULL, "push, raw tagged rows", PATH_PUSH, RUNS, 400, SPKR_ORIENT_FLIP_VERTICAL, 16, 0},
        {NULL, "framer, raw tagged rows", PATH_FRAMER, RUNS, 400, SPKR_ORIENT_FLIP_VERTICAL, 16, 0},
        {NULL, "framer, 1 byte lost every 50 frames", PATH_FRAMER, RUNS, 400, SPKR_ORIENT_FLIP_VERTICAL, 16, LOSS_EVERY},
        {NULL, "push, untagged (PKU .dat)", PATH_PUSH, RUNS, 400, SPKR_ORIENT_FLIP_VERTICAL, 0, 0},
        {"references, no decoding (the untagged vertical-flip input):",
         "first touch of a stream's memory", PATH_TOUCH, RUNS, 400, SPKR_ORIENT_FLIP_VERTICAL, 0, 0},
        {NULL, "read only (memory ceiling)", PATH_READ, RUNS, 400, SPKR_ORIENT_FLIP_VERTICAL, 0, 0},
    };
    spkr_stream src400, src404;
    input in;
    size_t c;
    int ok = 1;
    if (argc > 1 && !strcmp(argv[1], "--light")) return light_inference() ? 0 : 1; /* the light inference part alone */
    if (argc > 1) { fprintf(stderr, "usage: %s [--light]\n", argv[0]); return 1; }
    memset(&in, 0, sizeof(in));
    memset(&src400, 0, sizeof(src400));
    memset(&src404, 0, sizeof(src404));
    print_machine();
    if (!make_source(&src400, 400, HEIGHT, 1) || !make_source(&src404, 404, HEIGHT, 2)) {
        printf("out of memory\n");
        spkr_stream_free(&src400);
        spkr_stream_free(&src404);
        return 1;
    }
    printf("input: >= %zu MiB of stored bytes per case (%d distinct random frames, %.0f%% of pixels firing, tiled);\n",
           MIN_INPUT_BYTES >> 20, DISTINCT, DENSITY * 100);
    printf("400x250 unless noted, 64 KiB pushes; MB = 10^6 bytes of stored input; MB/s: median of the runs;\n");
    printf("x cam = frames/s / 40,000 polls/s (500 MB/s untagged, 520 MB/s with the raw row tags)\n\n");
    printf("%-40s %4s %6s %7s %17s %9s %6s  %s\n", "case", "runs", "MB in", "MB/s", "slowest..fastest", "frames/s",
           "x cam", "notes");
    for (c = 0; c < sizeof(cases) / sizeof(cases[0]) && ok; c++) {
        const spkr_stream *src = cases[c].width == 404 ? &src404 : &src400;
        fflush(stdout);
        if (!prepare_input(&in, &cases[c], src)) {
            printf("%s: cannot build the input (out of memory?)\n", cases[c].name);
            ok = 0;
            break;
        }
        ok = run_case(&cases[c], &in, src);
    }
    free(in.buf);
    spkr_stream_free(&src404);
    spkr_stream_free(&src400);
    if (!ok) return 1;
    return light_inference() ? 0 : 1;
}
