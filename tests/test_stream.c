/* test_stream.c - section 2: stream formats, decoding, writing, bad input. */
#include "test.h"
#include <stdlib.h>
#include <string.h>

/* An asymmetric stream: every bit differs by pixel and frame, so a flip, a
   transpose or a frame swap cannot pass a comparison. */
static void make_pattern(spkr_stream *s, int w, int h, int frames, uint32_t salt) {
    int t, x, y;
    CHECK_OK(spkr_stream_init(s, w, h, NULL));
    for (t = 0; t < frames; t++) {
        CHECK_OK(spkr_stream_append(s, NULL));
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                uint32_t v = (uint32_t)(x * 2654435761u) ^ (uint32_t)(y * 40503u) ^ (uint32_t)(t * 97u) ^ salt;
                v ^= v >> 13; v *= 0x5bd1e995u; v ^= v >> 15;
                if (v & 1u) {
                    size_t k = (size_t)y * w + x;
                    s->bits[(size_t)t * s->frame_bytes + k / 8] |= (uint8_t)(1u << (k % 8));
                }
            }
    }
}

static int streams_equal(const spkr_stream *a, const spkr_stream *b) {
    return a->width == b->width && a->height == b->height && a->frames == b->frames &&
           memcmp(a->bits, b->bits, (size_t)a->frames * a->frame_bytes) == 0;
}

typedef struct chunk_reader { const uint8_t *p; size_t left, chunk; int fail_at; int calls; } chunk_reader;
static size_t read_chunks(void *user, void *buf, size_t size) {
    chunk_reader *r = (chunk_reader *)user;
    size_t n = r->chunk < size ? r->chunk : size;
    if (r->fail_at >= 0 && r->calls++ == r->fail_at) return (size_t)-1;
    if (n > r->left) n = r->left;
    memcpy(buf, r->p, n);
    r->p += n;
    r->left -= n;
    return n;
}

typedef struct collect { spkr_stream *s; int stop_after; } collect;
static int collect_frame(void *user, const uint8_t *frame, int64_t index) {
    collect *c = (collect *)user;
    CHECK(index == c->s->frames);
    CHECK_OK(spkr_stream_append(c->s, frame));
    return c->stop_after > 0 && c->s->frames >= c->stop_after;
}

static void round_trips(int w, int h, int tags) {
    static const spkr_orientation orients[] = {SPKR_ORIENT_FLIP_VERTICAL, SPKR_ORIENT_NONE, SPKR_ORIENT_ROTATE_180};
    static const size_t chunks[] = {1, 7, 13, 4096};
    spkr_stream src;
    int o, frames = 5;
    make_pattern(&src, w, h, frames, (uint32_t)(w * 31 + h));
    for (o = 0; o < 3; o++) {
        spkr_format f;
        spkr_decode_desc dd;
        spkr_decode_info info;
        spkr_stream back, back2;
        size_t size, c, stored;
        uint8_t *buf;
        memset(&f, 0, sizeof(f));
        f.width = w; f.height = h; f.orientation = orients[o]; f.row_tag_bits = tags;
        CHECK_OK(spkr_format_frame_bytes(&f, &stored));
        CHECK(stored == (size_t)h * (size_t)(w + tags) / 8);
        CHECK_OK(spkr_encoded_size(&src, &f, 0, -1, &size));
        CHECK(size == stored * frames);
        buf = (uint8_t *)malloc(size);
        CHECK_OK(spkr_encode_memory(&src, &f, 0, -1, buf, size));
        memset(&dd, 0, sizeof(dd));
        dd.format = f;
        CHECK_OK(spkr_decode_memory(buf, size, &dd, &back, &info));
        CHECKF(streams_equal(&src, &back), "memory round trip %dx%d tags %d orientation %d", w, h, tags, o);
        CHECK(info.frames == frames && info.trailing_bytes == 0 && info.bytes_used == size);
        spkr_stream_free(&back);
        for (c = 0; c < sizeof(chunks) / sizeof(chunks[0]); c++) {
            chunk_reader rd;
            spkr_decoder dec;
            collect col;
            size_t off = 0, piece = chunks[c];
            rd.p = buf; rd.left = size; rd.chunk = chunks[c]; rd.fail_at = -1; rd.calls = 0;
            CHECK_OK(spkr_decode_callback(read_chunks, &rd, &dd, &back, NULL));
            CHECKF(streams_equal(&src, &back), "callback round trip, chunk %zu", chunks[c]);
            spkr_stream_free(&back);
            /* push decoding in chunks of every size, including ones that split rows and frames */
            CHECK_OK(spkr_decoder_init(&dec, &f, NULL));
            CHECK_OK(spkr_stream_init(&back2, w, h, NULL));
            col.s = &back2; col.stop_after = 0;
            {
                int pushes_ok = 1;
                while (off < size) {
                    size_t n = piece < size - off ? piece : size - off, used = 0;
                    pushes_ok &= spkr_decoder_push(&dec, buf + off, n, collect_frame, &col, &used) == SPKR_OK && used == n;
                    off += n;
                    piece = piece * 3 % 17 + 1; /* vary the chunk size as we go */
                }
                CHECK(pushes_ok);
            }
            CHECK(spkr_decoder_pending(&dec) == 0);
            CHECKF(streams_equal(&src, &back2), "push round trip, first chunk %zu", chunks[c]);
            spkr_decoder_free(&dec);
            spkr_stream_free(&back2);
        }
        free(buf);
    }
    spkr_stream_free(&src);
}

/* Where one stored bit lands in the upright image, per orientation. */
static void orientation_semantics(void) {
    static const struct { spkr_orientation o; int x, y; } want[] = {
        {SPKR_ORIENT_FLIP_VERTICAL, 1, 3}, {SPKR_ORIENT_NONE, 1, 0}, {SPKR_ORIENT_ROTATE_180, 6, 3}, {SPKR_ORIENT_DEFAULT, 1, 3}};
    size_t i;
    for (i = 0; i < sizeof(want) / sizeof(want[0]); i++) {
        uint8_t stored[4] = {0x02, 0, 0, 0}; /* stored pixel 1: first stored row, second column */
        spkr_decode_desc dd;
        spkr_stream s;
        int x, y, on = 0;
        memset(&dd, 0, sizeof(dd));
        dd.format.width = 8; dd.format.height = 4; dd.format.orientation = want[i].o;
        CHECK_OK(spkr_decode_memory(stored, 4, &dd, &s, NULL));
        for (y = 0; y < 4; y++)
            for (x = 0; x < 8; x++) on += spkr_spike(&s, x, y, 0);
        CHECKF(on == 1 && spkr_spike(&s, want[i].x, want[i].y, 0), "orientation %d", (int)want[i].o);
        spkr_stream_free(&s);
    }
}

/* Row tags: 8x2 pixels with 16 tag bits per row; the tags are dropped. */
static void row_tags(void) {
    uint8_t stored[6] = {0x81, 0xAA, 0xBB, 0x01, 0xCC, 0xDD};
    spkr_decode_desc dd;
    spkr_stream s;
    uint8_t back[6];
    memset(&dd, 0, sizeof(dd));
    dd.format.width = 8; dd.format.height = 2; dd.format.orientation = SPKR_ORIENT_NONE; dd.format.row_tag_bits = 16;
    CHECK_OK(spkr_decode_memory(stored, 6, &dd, &s, NULL));
    CHECK(s.frames == 1 && s.bits[0] == 0x81 && s.bits[1] == 0x01);
    CHECK_OK(spkr_encode_memory(&s, &dd.format, 0, -1, back, sizeof(back)));
    CHECK(back[0] == 0x81 && back[1] == 0 && back[2] == 0 && back[3] == 0x01 && back[4] == 0 && back[5] == 0);
    spkr_stream_free(&s);
    dd.format.width = 12; dd.format.height = 2; /* tags need byte-aligned rows */
    CHECK(spkr_decode_memory(stored, 6, &dd, &s, NULL) == SPKR_ERROR_BAD_DIMENSIONS);
    dd.format.width = 8; dd.format.row_tag_bits = 12;
    CHECK(spkr_decode_memory(stored, 6, &dd, &s, NULL) == SPKR_ERROR_BAD_DIMENSIONS);
}

typedef struct counting_alloc { int live, fail_after, calls; } counting_alloc;
static void *count_alloc(size_t size, void *user) {
    counting_alloc *c = (counting_alloc *)user;
    if (c->fail_after >= 0 && c->calls++ >= c->fail_after) return NULL;
    c->live++;
    return malloc(size);
}
static void count_free(void *p, void *user) { ((counting_alloc *)user)->live--; free(p); }

static void bad_input(void) {
    uint8_t buf[12500 * 2 + 7];
    spkr_decode_desc dd;
    spkr_decode_info info;
    spkr_stream s;
    spkr_format f;
    chunk_reader rd;
    counting_alloc ca;
    size_t sz;
    int fail;
    memset(buf, 0x5A, sizeof(buf));
    memset(&dd, 0, sizeof(dd));
    memset(&s, 0, sizeof(s));
    /* the default format: 400x250, 12500-byte frames */
    CHECK_OK(spkr_format_frame_bytes(&dd.format, &sz));
    CHECK(sz == 12500);
    /* a size that is not a whole number of frames: error, with what is left over */
    memset(&info, 0, sizeof(info));
    CHECK(spkr_decode_memory(buf, sizeof(buf), &dd, &s, &info) == SPKR_ERROR_TRUNCATED);
    CHECK(info.frames == 2 && info.trailing_bytes == 7 && info.stored_frame_bytes == 12500);
    CHECK(s.bits == NULL); /* outputs untouched on failure */
    /* ... and the whole frames on request */
    dd.keep_whole_frames = 1;
    CHECK_OK(spkr_decode_memory(buf, sizeof(buf), &dd, &s, &info));
    CHECK(s.frames == 2 && info.trailing_bytes == 7);
    spkr_stream_free(&s);
    /* max_frames stops early, and what follows is not "left over" */
    dd.keep_whole_frames = 0;
    dd.max_frames = 1;
    CHECK_OK(spkr_decode_memory(buf, sizeof(buf), &dd, &s, &info));
    CHECK(s.frames == 1 && info.trailing_bytes == 0);
    spkr_stream_free(&s);
    dd.max_frames = 0;
    /* truncated inside the first frame */
    CHECK(spkr_decode_memory(buf, 100, &dd, &s, &info) == SPKR_ERROR_TRUNCATED);
    CHECK(info.frames == 0 && info.trailing_bytes == 100);
    /* empty input is zero frames, not an error */
    CHECK_OK(spkr_decode_memory(buf, 0, &dd, &s, &info));
    CHECK(s.frames == 0);
    spkr_stream_free(&s);
    /* sizes */
    memset(&f, 0, sizeof(f));
    f.width = 5; f.height = 5; /* 25 bits */
    CHECK(spkr_format_frame_bytes(&f, &sz) == SPKR_ERROR_BAD_DIMENSIONS);
    f.width = -8; f.height = 1;
    CHECK(spkr_format_frame_bytes(&f, &sz) == SPKR_ERROR_BAD_DIMENSIONS);
    f.width = 100000; f.height = 8;
    CHECK(spkr_format_frame_bytes(&f, &sz) == SPKR_ERROR_TOO_BIG);
    f.width = 16384; f.height = 16384; /* 2^28 pixels: beyond SPKR_MAX_PIXELS */
    CHECK(spkr_format_frame_bytes(&f, &sz) == SPKR_ERROR_TOO_BIG);
    f.width = 8; f.height = 1; f.orientation = (spkr_orientation)9;
    CHECK(spkr_format_frame_bytes(&f, &sz) == SPKR_ERROR_INVALID_ARGUMENT);
    f.width = 1; f.height = 8; f.orientation = SPKR_ORIENT_NONE; /* 1x8 and 8x1 are valid */
    CHECK_OK(spkr_format_frame_bytes(&f, &sz));
    CHECK(sz == 1);
    /* frame count that would not fit: a huge claimed size is refused before allocating */
    dd.format.width = 8; dd.format.height = 1;
    CHECK(spkr_decode_memory(buf, (size_t)SPKR_MAX_FRAMES + 1, &dd, &s, &info) == SPKR_ERROR_TOO_BIG);
    dd.format.width = 0; dd.format.height = 0;
    /* null arguments */
    CHECK(spkr_decode_memory(NULL, 10, &dd, &s, &info) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_decode_memory(buf, 10, NULL, &s, &info) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_decode_callback(NULL, NULL, &dd, &s, &info) == SPKR_ERROR_INVALID_ARGUMENT);
    /* a read error mid-stream */
    rd.p = buf; rd.left = sizeof(buf); rd.chunk = 5000; rd.fail_at = 3; rd.calls = 0;
    CHECK(spkr_decode_callback(read_chunks, &rd, &dd, &s, &info) == SPKR_ERROR_IO);
    /* allocation failures at every step leave nothing allocated */
    for (fail = 0; fail < 6; fail++) {
        spkr_result r;
        ca.live = 0; ca.fail_after = fail; ca.calls = 0;
        dd.allocator.alloc_fn = count_alloc; dd.allocator.free_fn = count_free; dd.allocator.user = &ca;
        dd.keep_whole_frames = 1;
        r = spkr_decode_memory(buf, sizeof(buf), &dd, &s, &info);
        if (r == SPKR_OK) spkr_stream_free(&s);
        else CHECK(r == SPKR_ERROR_OUT_OF_MEMORY);
        CHECKF(ca.live == 0, "allocation %d failing: %d blocks leaked", fail, ca.live);
    }
    /* writing: the size query and a too small buffer */
    make_pattern(&s, 16, 2, 3, 7);
    memset(&f, 0, sizeof(f));
    CHECK_OK(spkr_encoded_size(&s, &f, 1, 1, &sz));
    CHECK(sz == 4);
    CHECK(spkr_encode_memory(&s, &f, 0, -1, buf, 11) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_encoded_size(&s, &f, 4, 1, &sz) == SPKR_ERROR_INVALID_ARGUMENT);
    f.width = 8; /* a format that does not match the stream */
    CHECK(spkr_encoded_size(&s, &f, 0, -1, &sz) == SPKR_ERROR_INVALID_ARGUMENT);
    spkr_stream_free(&s);
}

/* The push decoder stops right after the frame whose callback asked it to. */
static void push_stop(void) {
    spkr_stream src, got;
    spkr_format f;
    spkr_decoder dec;
    collect col;
    uint8_t buf[64];
    size_t used, size;
    make_pattern(&src, 8, 2, 4, 3);
    memset(&f, 0, sizeof(f));
    f.width = 8; f.height = 2;
    CHECK_OK(spkr_encoded_size(&src, &f, 0, -1, &size));
    CHECK_OK(spkr_encode_memory(&src, &f, 0, -1, buf, sizeof(buf)));
    CHECK_OK(spkr_decoder_init(&dec, &f, NULL));
    CHECK_OK(spkr_stream_init(&got, 8, 2, NULL));
    col.s = &got; col.stop_after = 2;
    CHECK_OK(spkr_decoder_push(&dec, buf, size, collect_frame, &col, &used));
    CHECK(got.frames == 2 && used == 4);
    col.stop_after = 0;
    CHECK_OK(spkr_decoder_push(&dec, buf + used, size - used, collect_frame, &col, &used));
    CHECK(streams_equal(&src, &got));
    spkr_decoder_free(&dec);
    spkr_stream_free(&got);
    spkr_stream_free(&src);
}

static void counting(void) {
    spkr_stream s;
    uint16_t counts[12 * 2];
    int k, t, ok = 1;
    make_pattern(&s, 12, 2, 9, 11);
    CHECK_OK(spkr_stream_count(&s, -3, 7, counts)); /* clipped to [0, 7) */
    for (k = 0; k < 24; k++) {
        int c = 0;
        for (t = 0; t < 7; t++) c += spkr_spike(&s, k % 12, k / 12, t);
        ok &= c == counts[k];
    }
    CHECK(ok);
    spkr_stream_free(&s);
}

void test_stream(void) {
    int r;
    for (r = 0; r <= SPKR_RESULT_COUNT; r++) CHECK(spkr_result_string((spkr_result)r) != NULL);
    CHECK(strcmp(spkr_result_string((spkr_result)-1), "unknown result") == 0);
    CHECK(strcmp(spkr_version(), SPKR_VERSION_STRING) == 0);
    round_trips(16, 8, 0);
    round_trips(400, 250, 0);
    round_trips(400, 250, 16);
    round_trips(12, 2, 0); /* rows that are not whole bytes */
    round_trips(1, 8, 0);
    round_trips(8, 1, 0);
    round_trips(16, 3, 8);
    orientation_semantics();
    row_tags();
    bad_input();
    push_stop();
    counting();
}
