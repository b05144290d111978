/* test_camera.c - section 8: the resynchronising framer on synthetic raw
   camera streams (tagged rows with bytes lost, bytes inserted, garbage), and
   the camera reader over a custom transport. The expected output is built
   here independently of the library: upright source frames, turned into
   stored tagged rows by this file, damaged at known places; the framer must
   give back exactly the frames left intact and count what it dropped. */
#include "test.h"
#include <stdlib.h>
#include <string.h>

static uint32_t cam_rand(uint32_t *s) { /* xorshift32: fixed seeds, same run every time */
    uint32_t x = *s;
    x ^= x << 13; x ^= x >> 17; x ^= x << 5;
    return *s = x;
}

/* Tag writers: the stream's tag for stored row y. */
typedef void (*tag_writer)(uint8_t *tag, int tag_bytes, int row);
static void tag_row_le(uint8_t *tag, int tag_bytes, int row) {
    int i;
    for (i = 0; i < tag_bytes; i++) tag[i] = i < 4 ? (uint8_t)((uint32_t)row >> (8 * i)) : 0;
}
/* uint16 (channel << 14) | (line << 4) with channel 2, like the 1000x1000 PCIe blocks */
static void tag_channel_line(uint8_t *tag, int tag_bytes, int row) {
    uint32_t v = (2u << 14) | ((uint32_t)row << 4) | 0x5u; /* low bits: noise the mask ignores */
    (void)tag_bytes;
    tag[0] = (uint8_t)v;
    tag[1] = (uint8_t)(v >> 8);
}
/* a custom validator's pattern: big-endian 0xC000 + 3*row */
static void tag_custom(uint8_t *tag, int tag_bytes, int row) {
    uint32_t v = 0xC000u + 3u * (uint32_t)row;
    (void)tag_bytes;
    tag[0] = (uint8_t)(v >> 8);
    tag[1] = (uint8_t)v;
}
static int check_custom(void *user, const uint8_t *tag, int tag_bytes, int row) {
    int *calls = (int *)user;
    (*calls)++;
    return tag_bytes == 2 && (((uint32_t)tag[0] << 8) | tag[1]) == 0xC000u + 3u * (uint32_t)row;
}
static int accept_all(void *user, const uint8_t *tag, int tag_bytes, int row) {
    (void)user; (void)tag; (void)tag_bytes; (void)row;
    return 1;
}

/* A damaged raw stream and what should survive it. */
typedef struct raw_case {
    spkr_format fmt;
    size_t frame;          /* stored bytes per frame */
    size_t upright;        /* bytes per upright frame */
    uint8_t *src;          /* upright source frames */
    int nsrc;
    uint8_t *bytes;        /* the stream */
    size_t size, cap;
    int *intact;           /* source indices of the intact frames, in stream order */
    size_t *at;            /* their offsets in the stream */
    int nintact;
} raw_case;

static void put(raw_case *c, const uint8_t *p, size_t n) {
    if (c->size + n > c->cap) {
        c->cap = (c->size + n) * 2;
        c->bytes = (uint8_t *)realloc(c->bytes, c->cap);
    }
    memcpy(c->bytes + c->size, p, n);
    c->size += n;
}
static void put_garbage(raw_case *c, size_t n, uint32_t *rng) {
    while (n--) { uint8_t b = (uint8_t)cam_rand(rng); put(c, &b, 1); }
}

/* Stored frame (rows in arrival order, each data then tag) of upright frame u. */
static void store_frame(const raw_case *c, const uint8_t *u, uint8_t *out, tag_writer tw) {
    size_t row = (size_t)c->fmt.width / 8, tagb = (size_t)c->fmt.row_tag_bits / 8;
    int y, h = c->fmt.height;
    for (y = 0; y < h; y++) {
        int uy = c->fmt.orientation == SPKR_ORIENT_NONE ? y : h - 1 - y; /* flip: first stored row = bottom */
        memcpy(out + (size_t)y * (row + tagb), u + (size_t)uy * row, row);
        tw(out + (size_t)y * (row + tagb) + row, (int)tagb, y);
    }
}

/* nsrc frames; damage: 0 none, else about 1 frame in `damage` is damaged
   (bytes dropped or inserted inside it) and 1 in `damage` gaps gets garbage. */
static void make_case(raw_case *c, int w, int h, spkr_orientation o, int nsrc, int damage, size_t prefix,
                      tag_writer tw, uint32_t seed) {
    uint32_t rng = seed;
    uint8_t *stored;
    int t;
    size_t k;
    memset(c, 0, sizeof(*c));
    c->fmt.width = w;
    c->fmt.height = h;
    c->fmt.orientation = o;
    c->fmt.row_tag_bits = 16;
    c->frame = (size_t)h * ((size_t)w / 8 + 2);
    c->upright = (size_t)w * h / 8;
    c->nsrc = nsrc;
    c->src = (uint8_t *)malloc(c->upright * nsrc);
    c->intact = (int *)malloc(sizeof(int) * nsrc);
    c->at = (size_t *)malloc(sizeof(size_t) * nsrc);
    stored = (uint8_t *)malloc(c->frame);
    for (t = 0; t < nsrc; t++) { /* dark (all zero), sparse and dense frames */
        uint8_t *u = c->src + c->upright * t;
        int kind = t % 3;
        for (k = 0; k < c->upright; k++) {
            uint32_t v = cam_rand(&rng);
            u[k] = kind == 0 ? 0 : kind == 1 ? (uint8_t)(v & (v >> 8) & (v >> 16)) : (uint8_t)v;
        }
        u[t % c->upright] ^= 0x81; /* no two frames alike, even the dark ones */
    }
    put_garbage(c, prefix, &rng);
    for (t = 0; t < nsrc; t++) {
        int hurt = damage > 0 && t != nsrc - 1 && cam_rand(&rng) % (uint32_t)damage == 0; /* the last stays whole */
        store_frame(c, c->src + c->upright * t, stored, tw);
        if (!hurt) {
            c->intact[c->nintact] = t;
            c->at[c->nintact++] = c->size;
            put(c, stored, c->frame);
        } else {
            size_t n = 1 + cam_rand(&rng) % (c->frame / 3); /* under half a frame: the estimate stays exact */
            if (cam_rand(&rng) & 1) { /* lose n bytes at a random place of the frame */
                size_t off = cam_rand(&rng) % (c->frame - n + 1);
                put(c, stored, off);
                put(c, stored + off + n, c->frame - off - n);
            } else { /* n extra bytes inside it, past its first two rows (those: insert_in_first_row) */
                size_t two = 2 * ((size_t)w / 8 + 2);
                size_t off = two + 1 + cam_rand(&rng) % (c->frame - two - 1);
                put(c, stored, off);
                put_garbage(c, n, &rng);
                put(c, stored + off, c->frame - off);
            }
        }
        if (damage > 0 && t != nsrc - 1 && cam_rand(&rng) % (uint32_t)damage == 0)
            put_garbage(c, 1 + cam_rand(&rng) % 40, &rng); /* between frames: both neighbours stay intact */
    }
    free(stored);
}
static void free_case(raw_case *c) {
    free(c->src); free(c->bytes); free(c->intact); free(c->at);
}

/* Output collector: the frames in order, checked against the intact ones at the end. */
typedef struct sink {
    uint8_t *frames;
    int count, cap;
    size_t frame_bytes;
    int stop_every;        /* > 0: ask to stop after every such count of frames */
    int bad_index;
} sink;
static int sink_frame(void *user, const uint8_t *frame, int64_t index) {
    sink *s = (sink *)user;
    if (index != s->count) s->bad_index++;
    if (s->count == s->cap) {
        s->cap = s->cap ? s->cap * 2 : 16;
        s->frames = (uint8_t *)realloc(s->frames, s->frame_bytes * (size_t)s->cap);
    }
    memcpy(s->frames + s->frame_bytes * (size_t)s->count++, frame, s->frame_bytes);
    return s->stop_every > 0 && s->count % s->stop_every == 0;
}
/* What must come out, and what the stats must say: the runs of dropped bytes
   are the gaps between intact frames; strict also drops the frame after a gap. */
static int expected(const raw_case *c, int strict, int *out, spkr_capture_stats *e) {
    int i, n = 0;
    size_t prev_end = 0;
    memset(e, 0, sizeof(*e));
    e->bytes_in = c->size;
    for (i = 0; i < c->nintact; i++) {
        size_t gap = c->at[i] - prev_end;
        prev_end = c->at[i] + c->frame;
        if (gap > 0) {
            e->bytes_dropped += gap;
            e->resyncs++;
            e->frames_dropped += (int64_t)((gap + c->frame / 2) / c->frame);
            if (strict) {
                e->bytes_dropped += c->frame;
                e->frames_dropped++;
                continue;
            }
        }
        out[n++] = c->intact[i];
    }
    e->frames_out = n;
    return n;
}

/* Index of the first output frame that is not the expected one; -1 when all match. */
static int first_mismatch(const raw_case *c, int strict, const sink *s) {
    spkr_capture_stats e;
    int *want = (int *)malloc(sizeof(int) * (c->nintact + 1)), n = expected(c, strict, want, &e), i;
    for (i = 0; i < n && i < s->count; i++)
        if (memcmp(s->frames + c->upright * i, c->src + c->upright * want[i], c->upright)) break;
    free(want);
    return i == n && s->count == n ? -1 : i;
}

/* Pushes the case in chunks of 1..max_chunk bytes (0: all at once). */
static void run_framer(const raw_case *c, const spkr_framer_desc *d, size_t max_chunk, int stop_every, sink *s,
                       spkr_capture_stats *st, uint32_t seed) {
    spkr_framer f;
    size_t pos = 0;
    uint32_t rng = seed;
    memset(s, 0, sizeof(*s));
    s->frame_bytes = c->upright;
    s->stop_every = stop_every;
    CHECK_OK(spkr_framer_init(&f, d));
    {
        int pushes_ok = 1; /* one check for the whole loop: it may push byte by byte */
        while (pos < c->size && pushes_ok) {
            size_t n = max_chunk ? 1 + cam_rand(&rng) % max_chunk : c->size;
            size_t used = 0;
            if (n > c->size - pos) n = c->size - pos;
            pushes_ok = spkr_framer_push(&f, c->bytes + pos, n, sink_frame, s, &used) == SPKR_OK && used <= n &&
                        (stop_every > 0 || used == n);
            pos += used;
        }
        CHECKF(pushes_ok, "a push failed or took the wrong number of bytes at offset %zu", pos);
    }
    if (stop_every > 0) { /* frames may still be held after a stop: continue without new bytes */
        int before;
        do {
            before = s->count;
            CHECK_OK(spkr_framer_push(&f, NULL, 0, sink_frame, s, NULL));
        } while (s->count != before);
    }
    CHECK_OK(spkr_framer_stats(&f, st));
    CHECKF(st->bytes_in == (uint64_t)st->frames_out * c->frame + st->bytes_dropped + spkr_framer_pending(&f),
           "bytes_in %llu != out+dropped+pending", (unsigned long long)st->bytes_in);
    spkr_framer_free(&f);
}

/* Every chunking, stopping or not, lax and strict. */
static void check_case(const raw_case *c, const spkr_framer_desc *desc, const char *what) {
    static const size_t chunks[] = {0, 1, 2, 7, 52, 1000, 20000};
    spkr_capture_stats e, st;
    spkr_framer_desc d = *desc;
    int *want = (int *)malloc(sizeof(int) * (c->nintact + 1));
    size_t i;
    for (i = 0; i < 2 * sizeof(chunks) / sizeof(chunks[0]); i++) {
        sink s;
        size_t chunk = chunks[i / 2];
        int stop = i / 2 == 3 ? 1 : i / 2 == 4 ? 3 : 0, bad;
        d.strict = (int)(i % 2);
        expected(c, d.strict, want, &e);
        run_framer(c, &d, chunk, stop, &s, &st, 1234u + (uint32_t)i);
        bad = first_mismatch(c, d.strict, &s);
        CHECKF(bad < 0, "%s, strict %d, chunks <= %zu: %d frames out, %d intact, first wrong output %d", what,
               d.strict, chunk, s.count, c->nintact, bad);
        CHECK(s.bad_index == 0);
        CHECKF(st.frames_out == e.frames_out && st.bytes_dropped == e.bytes_dropped && st.bytes_in == e.bytes_in,
               "%s: out %lld/%lld dropped %llu/%llu in %llu/%llu", what, (long long)st.frames_out,
               (long long)e.frames_out, (unsigned long long)st.bytes_dropped, (unsigned long long)e.bytes_dropped,
               (unsigned long long)st.bytes_in, (unsigned long long)e.bytes_in);
        CHECKF(st.resyncs == e.resyncs && st.frames_dropped == e.frames_dropped, "%s: resyncs %lld/%lld frames dropped %lld/%lld",
               what, (long long)st.resyncs, (long long)e.resyncs, (long long)st.frames_dropped, (long long)e.frames_dropped);
        free(s.frames);
    }
    free(want);
}

/* Intact stream: every frame out, nothing dropped. */
static void framer_clean(void) {
    raw_case c;
    spkr_framer_desc d;
    memset(&d, 0, sizeof(d));
    make_case(&c, 48, 20, SPKR_ORIENT_NONE, 12, 0, 0, tag_row_le, 7u);
    d.format = c.fmt;
    CHECK(c.nintact == 12);
    check_case(&c, &d, "clean");
    free_case(&c);
}

/* Garbage before the first frame only. */
static void framer_garbage_prefix(void) {
    raw_case c;
    spkr_framer_desc d;
    memset(&d, 0, sizeof(d));
    make_case(&c, 48, 20, SPKR_ORIENT_FLIP_VERTICAL, 6, 0, 333, tag_row_le, 8u);
    d.format = c.fmt;
    check_case(&c, &d, "garbage prefix");
    free_case(&c);
}

/* Bytes lost and inserted at random places, garbage between frames. */
static void framer_damaged(void) {
    raw_case c;
    spkr_framer_desc d;
    int damaged;
    memset(&d, 0, sizeof(d));
    make_case(&c, 48, 20, SPKR_ORIENT_FLIP_VERTICAL, 90, 3, 17, tag_row_le, 9u);
    d.format = c.fmt;
    damaged = c.nsrc - c.nintact;
    CHECKF(damaged >= 15 && c.nintact >= 30, "case too easy: %d damaged", damaged); /* the case is a real test */
    check_case(&c, &d, "damaged");
    free_case(&c);
}

/* The real raw camera layout, 400x250 with 16 tag bits: 13,000 bytes a frame. */
static void framer_400x250(void) {
    raw_case c;
    spkr_framer_desc d;
    memset(&d, 0, sizeof(d));
    make_case(&c, 400, 250, SPKR_ORIENT_DEFAULT, 9, 2, 100, tag_row_le, 10u);
    CHECK(c.frame == 13000);
    d.format = c.fmt;
    check_case(&c, &d, "400x250");
    free_case(&c);
}

/* Built-in check with mask and shift: (channel << 14) | (line << 4); the same
   stream read with the plain row-number check never locks. */
static void framer_mask_shift(void) {
    raw_case c;
    spkr_framer_desc d;
    sink s;
    spkr_capture_stats st;
    make_case(&c, 64, 24, SPKR_ORIENT_NONE, 40, 3, 5, tag_channel_line, 11u);
    memset(&d, 0, sizeof(d));
    d.format = c.fmt;
    d.tag_mask = 0x3FF0;
    d.tag_shift = 4;
    check_case(&c, &d, "mask/shift");
    d.tag_mask = 0;
    d.tag_shift = 0;
    run_framer(&c, &d, 0, 0, &s, &st, 1u);
    CHECK(s.count == 0 && st.frames_out == 0 && st.bytes_dropped + (uint64_t)c.frame > c.size);
    free(s.frames);
    free_case(&c);
}

/* A caller's validator; the big-endian built-in check (wrong base: nothing
   locks); a validator that accepts every tag cannot see losses, so the
   output must then differ from the intact frames (the comparison can fail). */
static void framer_custom_validator(void) {
    raw_case c;
    spkr_framer_desc d;
    sink s;
    spkr_capture_stats st;
    int calls = 0;
    make_case(&c, 32, 16, SPKR_ORIENT_FLIP_VERTICAL, 40, 3, 9, tag_custom, 12u);
    memset(&d, 0, sizeof(d));
    d.format = c.fmt;
    d.tag_fn = check_custom;
    d.tag_user = &calls;
    check_case(&c, &d, "custom validator");
    CHECK(calls > 0);
    d.tag_fn = NULL;
    d.tag_big_endian = 1;
    run_framer(&c, &d, 0, 0, &s, &st, 1u);
    CHECK(s.count == 0);
    free(s.frames);
    d.tag_fn = accept_all;
    run_framer(&c, &d, 0, 0, &s, &st, 1u);
    CHECK(first_mismatch(&c, 0, &s) >= 0);
    free(s.frames);
    free_case(&c);
}

/* The documented limit: bytes inserted into the first row of a frame keep
   its tags aligned, so a lax framer lets the frame out with that row's data
   wrong (and nothing else); a strict one drops it. */
static void insert_in_first_row(void) {
    raw_case c;
    spkr_framer_desc d;
    sink s;
    spkr_capture_stats st;
    uint8_t *stored, junk[9] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
    int strict;
    make_case(&c, 48, 20, SPKR_ORIENT_NONE, 3, 0, 0, tag_row_le, 14u);
    stored = (uint8_t *)malloc(c.frame);
    c.size = 0;
    store_frame(&c, c.src, stored, tag_row_le);
    put(&c, stored, c.frame);
    store_frame(&c, c.src + c.upright, stored, tag_row_le);
    put(&c, stored, 3);            /* frame 1: 3 data bytes of row 0, */
    put(&c, junk, sizeof(junk));   /* 9 inserted, */
    put(&c, stored + 3, c.frame - 3); /* the rest */
    store_frame(&c, c.src + 2 * c.upright, stored, tag_row_le);
    put(&c, stored, c.frame);
    memset(&d, 0, sizeof(d));
    d.format = c.fmt;
    for (strict = 0; strict < 2; strict++) {
        d.strict = strict;
        run_framer(&c, &d, 0, 0, &s, &st, 1u);
        CHECK(s.count == 3 - strict && st.bytes_dropped == sizeof(junk) + strict * c.frame && st.resyncs == 1);
        CHECK(s.count >= 2 && !memcmp(s.frames, c.src, c.upright));
        CHECK(s.count >= 2 && !memcmp(s.frames + c.upright * (2 - strict), c.src + 2 * c.upright, c.upright));
        if (!strict && s.count == 3) { /* upright row 0 (NONE) = first stored row: its first 3 bytes are junk */
            CHECK(memcmp(s.frames + c.upright, c.src + c.upright, 3) != 0);
            CHECK(!memcmp(s.frames + c.upright + 3, c.src + c.upright + 3, c.upright - 3));
            CHECK(!memcmp(s.frames + c.upright, junk + 6, 3));
        }
        free(s.frames);
    }
    free(stored);
    free_case(&c);
}

/* No tags: the framer is the push decoder (same frames, trailing bytes held). */
static void framer_untagged(void) {
    spkr_framer_desc d;
    spkr_framer f;
    spkr_stream ref;
    spkr_decode_desc dd;
    sink s;
    uint8_t *raw;
    size_t n = 5 * 12500 + 100, i, used;
    uint32_t rng = 77u;
    spkr_capture_stats st;
    raw = (uint8_t *)malloc(n);
    REQUIRE(raw != NULL);
    for (i = 0; i < n; i++) raw[i] = (uint8_t)cam_rand(&rng);
    memset(&d, 0, sizeof(d));
    memset(&dd, 0, sizeof(dd));
    dd.keep_whole_frames = 1;
    CHECK_OK(spkr_decode_memory(raw, n, &dd, &ref, NULL));
    CHECK_OK(spkr_framer_init(&f, &d));
    memset(&s, 0, sizeof(s));
    s.frame_bytes = 12500;
    for (i = 0; i < n; i += 999) CHECK_OK(spkr_framer_push(&f, raw + i, i + 999 > n ? n - i : 999, sink_frame, &s, &used));
    CHECK(s.count == 5 && ref.frames == 5 && memcmp(s.frames, ref.bits, 5 * 12500) == 0);
    CHECK(spkr_framer_pending(&f) == 100);
    CHECK_OK(spkr_framer_stats(&f, &st));
    CHECK(st.bytes_in == n && st.frames_out == 5 && st.bytes_dropped == 0 && st.resyncs == 0);
    spkr_framer_free(&f);
    spkr_framer_free(&f); /* twice is harmless */
    spkr_stream_free(&ref);
    free(s.frames);
    free(raw);
}

static void framer_bad_arguments(void) {
    spkr_framer_desc d;
    spkr_framer f;
    sink s;
    memset(&d, 0, sizeof(d));
    memset(&s, 0, sizeof(s));
    CHECK(spkr_framer_init(NULL, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_framer_init(&f, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    d.tag_shift = 32;
    CHECK(spkr_framer_init(&f, &d) == SPKR_ERROR_INVALID_ARGUMENT);
    d.tag_shift = 0;
    d.format.row_tag_bits = 12; /* tags must be whole bytes */
    CHECK(spkr_framer_init(&f, &d) == SPKR_ERROR_BAD_DIMENSIONS);
    d.format.row_tag_bits = 16;
    REQUIRE_OK(spkr_framer_init(&f, &d));
    CHECK(spkr_framer_push(&f, NULL, 3, sink_frame, &s, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_framer_push(&f, "abc", 3, NULL, &s, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_framer_stats(&f, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    spkr_framer_free(&f);
    CHECK(spkr_framer_push(&f, "abc", 3, sink_frame, &s, NULL) == SPKR_ERROR_INVALID_ARGUMENT); /* freed */
}

/* A test transport: the stream in pieces of 1..max bytes, each behind a
   one-byte report id, with a "timeout" (0 bytes) now and then. */
typedef struct test_source {
    const uint8_t *p;
    size_t left;
    uint32_t rng;
    int max, fail_at, calls;
} test_source;
static int source_read(void *user, uint8_t *buf, int size, int timeout_ms) {
    test_source *s = (test_source *)user;
    int n;
    (void)timeout_ms;
    if (s->fail_at >= 0 && s->calls == s->fail_at) return -1;
    s->calls++;
    if (s->left == 0 || cam_rand(&s->rng) % 5 == 0) return 0;
    n = 1 + (int)(cam_rand(&s->rng) % (uint32_t)s->max);
    if (n > size - 1) n = size - 1;
    if ((size_t)n > s->left) n = (int)s->left;
    buf[0] = 0xEE; /* report id: the reader must skip it */
    memcpy(buf + 1, s->p, (size_t)n);
    s->p += n;
    s->left -= (size_t)n;
    return n + 1;
}

/* The camera reader over a custom transport (pieces behind a report id,
   timeouts now and then): the framer's frames and stats. */
static void reader_prepare(raw_case *c, spkr_camera_desc *cd, test_source *src) {
    make_case(c, 48, 20, SPKR_ORIENT_FLIP_VERTICAL, 50, 3, 21, tag_row_le, 13u);
    memset(cd, 0, sizeof(*cd));
    memset(src, 0, sizeof(*src));
    src->p = c->bytes;
    src->left = c->size;
    src->rng = 99u;
    src->max = 300;
    src->fail_at = -1;
    cd->framer.format = c->fmt;
    cd->read_fn = source_read;
    cd->read_user = src;
    cd->report_bytes = 64;
    cd->report_skip_bytes = 1;
}

static void reader_custom_transport(void) {
    raw_case c;
    spkr_camera cam;
    spkr_camera_desc cd;
    test_source src;
    sink s;
    spkr_capture_stats e, st;
    int got, idle = 0;
    reader_prepare(&c, &cd, &src);
    memset(&s, 0, sizeof(s));
    s.frame_bytes = c.upright;
    REQUIRE_OK_ELSE(spkr_camera_open(&cam, &cd), free_case(&c));
    CHECK(spkr_camera_error(&cam)[0] == '\0');
    /* three frames at a time, until the source is dry and a read gives nothing */
    while (idle < 20) {
        CHECK_OK(spkr_camera_read(&cam, sink_frame, &s, 3, 10, &got));
        CHECK(got >= 0 && got <= 3);
        idle = src.left == 0 && got == 0 ? idle + 1 : 0;
    }
    CHECKF(first_mismatch(&c, 0, &s) < 0, "camera: %d frames, %d intact", s.count, c.nintact);
    {
        int *want = (int *)malloc(sizeof(int) * (c.nintact + 1));
        expected(&c, 0, want, &e);
        free(want);
    }
    CHECK_OK(spkr_camera_stats(&cam, &st));
    CHECK(st.bytes_in == e.bytes_in && st.bytes_dropped == e.bytes_dropped && st.frames_out == e.frames_out);
    CHECK(st.resyncs == e.resyncs && st.frames_dropped == e.frames_dropped);
    CHECK(spkr_camera_read(&cam, NULL, &s, 3, 0, &got) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_camera_read(&cam, sink_frame, &s, 0, 0, &got) == SPKR_ERROR_INVALID_ARGUMENT);
    spkr_camera_close(&cam);
    spkr_camera_close(&cam); /* twice is harmless */
    free(s.frames);
    free_case(&c);
}

/* A failing transport: SPKR_ERROR_DEVICE and a reason. */
static void reader_failing_transport(void) {
    raw_case c;
    spkr_camera cam;
    spkr_camera_desc cd;
    test_source src;
    sink s;
    spkr_result r = SPKR_OK;
    int got = -1, tries;
    reader_prepare(&c, &cd, &src);
    src.fail_at = 4;
    memset(&s, 0, sizeof(s));
    s.frame_bytes = c.upright;
    REQUIRE_OK_ELSE(spkr_camera_open(&cam, &cd), free_case(&c));
    for (tries = 0; tries < 10 && r == SPKR_OK; tries++) r = spkr_camera_read(&cam, sink_frame, &s, 100, 10, &got);
    CHECK(r == SPKR_ERROR_DEVICE);
    CHECK(strstr(spkr_camera_error(&cam), "transport") != NULL);
    spkr_camera_close(&cam);
    free(s.frames);
    free_case(&c);
}

/* Open errors leave a reason and nothing to close. */
static void reader_open_errors(void) {
    spkr_camera cam;
    spkr_camera_desc cd;
    sink s;
    int got;
    memset(&s, 0, sizeof(s));
    memset(&cd, 0, sizeof(cd));
    cd.framer.format.row_tag_bits = 16;
    cd.report_skip_bytes = 5000;
    CHECK(spkr_camera_open(&cam, &cd) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_camera_error(&cam)[0] != '\0');
    cd.report_skip_bytes = 0;
    cd.framer.format.width = 7;
    CHECK(spkr_camera_open(&cam, &cd) != SPKR_OK);
    CHECK(strstr(spkr_camera_error(&cam), "format") != NULL);
    CHECK(spkr_camera_read(&cam, sink_frame, &s, 1, 0, &got) == SPKR_ERROR_INVALID_ARGUMENT);
    cd.framer.format.width = 0;
#ifndef SPIKERECON_WITH_HIDAPI
    cd.vendor_id = 0x1234;
    cd.product_id = 0x5678;
    CHECK(spkr_camera_open(&cam, &cd) == SPKR_ERROR_UNSUPPORTED);
    CHECK(strstr(spkr_camera_error(&cam), "SPIKERECON_WITH_HIDAPI") != NULL);
#endif
    CHECK(spkr_camera_open(NULL, &cd) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_camera_open(&cam, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_camera_error(NULL) != NULL);
}

const test_case test_camera_cases[] = {
    {"camera/framer/clean", framer_clean, 0},
    {"camera/framer/garbage_prefix", framer_garbage_prefix, 0},
    {"camera/framer/damaged", framer_damaged, 0},
    {"camera/framer/400x250", framer_400x250, 0},
    {"camera/framer/mask_shift", framer_mask_shift, 0},
    {"camera/framer/custom_validator", framer_custom_validator, 0},
    {"camera/framer/insert_in_first_row", insert_in_first_row, 0},
    {"camera/framer/untagged", framer_untagged, 0},
    {"camera/framer/bad_arguments", framer_bad_arguments, 0},
    {"camera/reader/custom_transport", reader_custom_transport, 0},
    {"camera/reader/failing_transport", reader_failing_transport, 0},
    {"camera/reader/open_errors", reader_open_errors, 0},
    {NULL, NULL, 0}};
