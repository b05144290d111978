/* test_stream.c - section 2: stream formats, decoding, writing, bad input. */
#define _POSIX_C_SOURCE 200809L /* symlink() and lstat() for the file tests */
#include "test.h"
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* An asymmetric stream: every bit differs by pixel and frame, so a flip, a
   transpose or a frame swap cannot pass a comparison. 1 when it was made. */
static int make_pattern(spkr_stream *s, int w, int h, int frames, uint32_t salt) {
    int t, x, y;
    if (stream_new(s, w, h) != SPKR_OK) return 0;
    for (t = 0; t < frames; t++) {
        if (spkr_stream_append(s, NULL) != SPKR_OK) { spkr_stream_free(s); return 0; }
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
    return 1;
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

static spkr_result decoder_new(spkr_decoder *d, const spkr_format *f) {
    spkr_decoder_desc dd;
    memset(&dd, 0, sizeof(dd));
    dd.format = *f;
    return spkr_decoder_init(d, &dd);
}

/* Encode, then decode from memory, through a read callback and through the
   push decoder in chunks of every size: the stream comes back, in every
   orientation. */
static void round_trips(int w, int h, int tags) {
    static const spkr_orientation orients[] = {SPKR_ORIENT_FLIP_VERTICAL, SPKR_ORIENT_NONE, SPKR_ORIENT_ROTATE_180};
    static const size_t chunks[] = {1, 7, 13, 4096};
    spkr_stream src;
    int o, frames = 5;
    REQUIRE(make_pattern(&src, w, h, frames, (uint32_t)(w * 31 + h)));
    for (o = 0; o < 3; o++) {
        spkr_format f;
        spkr_decode_desc dd;
        spkr_decode_info info;
        spkr_stream back, back2;
        size_t size, c, stored;
        uint8_t *buf, *one;
        int t, frames_ok = 1;
        memset(&f, 0, sizeof(f));
        f.width = w; f.height = h; f.orientation = orients[o]; f.row_tag_bits = tags;
        CHECK_OK(spkr_format_frame_bytes(&f, &stored));
        CHECK(stored == (tags ? (size_t)h * (size_t)(w + tags) / 8 : ((size_t)w * h + 7) / 8)); /* padded to whole bytes */
        CHECK_OK(spkr_encoded_size(&src, &f, 0, -1, &size));
        CHECK(size == stored * frames);
        buf = (uint8_t *)malloc(size);
        one = (uint8_t *)malloc(stored);
        REQUIRE_ELSE(buf && one, free(buf); free(one); spkr_stream_free(&src));
        CHECK_OK(spkr_encode_memory(&src, &f, 0, -1, buf, size));
        /* one frame at a time: the same bytes */
        for (t = 0; t < frames; t++)
            frames_ok &= spkr_encode_frame(&f, src.bits + (size_t)t * src.frame_bytes, one) == SPKR_OK &&
                         memcmp(one, buf + (size_t)t * stored, stored) == 0;
        CHECKF(frames_ok, "spkr_encode_frame differs from spkr_encode_memory, %dx%d tags %d orientation %d", w, h, tags, o);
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
            CHECK_OK(decoder_new(&dec, &f));
            CHECK_OK(stream_new(&back2, w, h));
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
        free(one);
    }
    spkr_stream_free(&src);
}
static void round_trip_16x8(void) { round_trips(16, 8, 0); }
static void round_trip_400x250(void) { round_trips(400, 250, 0); }
static void round_trip_400x250_tags(void) { round_trips(400, 250, 16); }
static void round_trip_12x2(void) { round_trips(12, 2, 0); } /* rows that are not whole bytes */
static void round_trip_1x8(void) { round_trips(1, 8, 0); }
static void round_trip_8x1(void) { round_trips(8, 1, 0); }
static void round_trip_16x3_tags(void) { round_trips(16, 3, 8); }
/* frames padded to whole bytes: W*H not a multiple of 8 */
static void round_trip_250x250(void) { round_trips(250, 250, 0); } /* 7,813 bytes a frame, 4 pad bits */
static void round_trip_5x5(void) { round_trips(5, 5, 0); }
static void round_trip_7x3(void) { round_trips(7, 3, 0); }
static void round_trip_1x1(void) { round_trips(1, 1, 0); }
static void round_trip_16x3(void) { round_trips(16, 3, 0); } /* rows of whole bytes, 6 bytes */

static void result_strings(void) {
    int r;
    for (r = 0; r <= SPKR_RESULT_COUNT; r++) CHECK(spkr_result_string((spkr_result)r) != NULL);
    CHECK(strcmp(spkr_result_string((spkr_result)-1), "unknown result") == 0);
    CHECK(strcmp(spkr_result_string(SPKR_ERROR_NOT_READY), spkr_result_string(SPKR_ERROR_OUT_OF_RANGE)) != 0);
    CHECK(strcmp(spkr_version(), SPKR_VERSION_STRING) == 0);
}

/* Where one stored bit lands in the upright image, per orientation. */
static void orientation_one_bit(void) {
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
        if (s.frames != 1) continue;
        for (y = 0; y < 4; y++)
            for (x = 0; x < 8; x++) on += spkr_spike(&s, x, y, 0);
        CHECKF(on == 1 && spkr_spike(&s, want[i].x, want[i].y, 0), "orientation %d", (int)want[i].o);
        spkr_stream_free(&s);
    }
}

/* Rows that are not whole bytes (width % 8 != 0), and frames padded to whole
   bytes (width*height % 8 != 0): the stored frames are built here bit by bit
   from the documented layout (stored pixel k is bit k%8 of byte k/8, a frame
   takes ceil(w*h/8) bytes, its pad bits zero; vertical flip: stored row r is
   upright row h-1-r; rotate 180: stored pixel k is upright pixel w*h-1-k;
   none: upright), from an asymmetric upright pattern, and decoding must give
   that pattern back (and writing must give the stored bytes back). Pad bits
   set in the input change nothing. */
static void orientation_unaligned_rows(void) {
    static const int sizes[][2] = {{12, 2}, {20, 6}, {4, 2}, {6, 4}, {5, 5}, {7, 3}, {3, 3}, {9, 7}, {19, 6}};
    static const spkr_orientation orients[] = {SPKR_ORIENT_FLIP_VERTICAL, SPKR_ORIENT_NONE, SPKR_ORIENT_ROTATE_180,
                                               SPKR_ORIENT_DEFAULT};
    enum { FRAMES = 3 };
    size_t si, oi;
    for (si = 0; si < sizeof(sizes) / sizeof(sizes[0]); si++) {
        int w = sizes[si][0], h = sizes[si][1], t, x, y;
        size_t fb = ((size_t)w * h + 7) / 8;
        uint8_t up[FRAMES][20 * 6], stored[FRAMES * 15], back[FRAMES * 15];
        uint32_t seed = 0x9E3779B9u + (uint32_t)si;
        int flip_differs = 0;
        /* the upright pattern: pseudo-random, plus pixel (0, 0) on and (0, h-1), (w-1, h-1) off
           in every frame, so that no flip or rotation of it is itself */
        for (t = 0; t < FRAMES; t++)
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++) {
                    seed = seed * 1664525u + 1013904223u;
                    up[t][y * w + x] = (uint8_t)((seed >> 27) & 1u);
                    if (x == 0 && y == 0) up[t][0] = 1;
                    if ((x == w - 1 || x == 0) && y == h - 1) up[t][y * w + x] = 0;
                }
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) flip_differs |= up[0][y * w + x] != up[0][(h - 1 - y) * w + x];
        CHECK(flip_differs); /* the pattern can tell a flip */
        for (oi = 0; oi < sizeof(orients) / sizeof(orients[0]); oi++) {
            spkr_orientation o = orients[oi];
            spkr_decode_desc dd;
            spkr_stream s;
            int bad = 0;
            memset(stored, 0, sizeof(stored));
            for (t = 0; t < FRAMES; t++) {
                int sk;
                for (sk = 0; sk < w * h; sk++) { /* stored pixel sk shows upright pixel (ux, uy) */
                    int sx = sk % w, sy = sk / w, ux, uy;
                    if (o == SPKR_ORIENT_NONE) { ux = sx; uy = sy; }
                    else if (o == SPKR_ORIENT_ROTATE_180) { ux = (w * h - 1 - sk) % w; uy = (w * h - 1 - sk) / w; }
                    else { ux = sx; uy = h - 1 - sy; } /* vertical flip (and the default) */
                    if (up[t][uy * w + ux]) stored[(size_t)t * fb + (size_t)sk / 8] |= (uint8_t)(1u << (sk % 8));
                }
            }
            memset(&dd, 0, sizeof(dd));
            dd.format.width = w; dd.format.height = h; dd.format.orientation = o;
            CHECK_OK(spkr_decode_memory(stored, fb * FRAMES, &dd, &s, NULL));
            if (s.frames != FRAMES || s.width != w || s.height != h) {
                CHECKF(0, "%dx%d orientation %d: %d frames of %dx%d", w, h, (int)o, s.frames, s.width, s.height);
                continue;
            }
            for (t = 0; t < FRAMES; t++)
                for (y = 0; y < h; y++)
                    for (x = 0; x < w; x++) {
                        /* the upright layout too, read here without spkr_spike: bit k%8 of byte k/8, k = y*w + x */
                        int k = y * w + x, got = (s.bits[(size_t)t * s.frame_bytes + (size_t)k / 8] >> (k % 8)) & 1;
                        if (got != up[t][k] || got != spkr_spike(&s, x, y, t)) bad++;
                    }
            CHECKF(bad == 0, "%dx%d orientation %d: %d upright pixels wrong", w, h, (int)o, bad);
            /* and writing puts every bit back where it was stored */
            CHECK_OK(spkr_encode_memory(&s, &dd.format, 0, -1, back, fb * FRAMES));
            CHECKF(memcmp(back, stored, fb * FRAMES) == 0, "%dx%d orientation %d: encoding differs", w, h, (int)o);
            CHECK_OK(spkr_encode_frame(&dd.format, s.bits + s.frame_bytes, back));
            CHECK(memcmp(back, stored + fb, fb) == 0);
            if ((w * h) % 8) { /* pad bits set in the input are ignored, in memory and by the push decoder */
                int pad = (int)(8 * fb) - w * h;
                spkr_stream s2, s3;
                spkr_decoder dec;
                collect col;
                size_t used = 0;
                for (t = 0; t < FRAMES; t++) stored[(size_t)t * fb + fb - 1] |= (uint8_t)(0xFFu << (8 - pad));
                CHECK_OK(spkr_decode_memory(stored, fb * FRAMES, &dd, &s2, NULL));
                CHECKF(s2.frames == FRAMES && memcmp(s2.bits, s.bits, fb * FRAMES) == 0, "%dx%d orientation %d: pad bits read",
                       w, h, (int)o);
                spkr_stream_free(&s2);
                CHECK_OK(decoder_new(&dec, &dd.format));
                CHECK_OK(stream_new(&s3, w, h));
                col.s = &s3; col.stop_after = 0;
                CHECK_OK(spkr_decoder_push(&dec, stored, fb * FRAMES, collect_frame, &col, &used));
                CHECK(used == fb * FRAMES && s3.frames == FRAMES && memcmp(s3.bits, s.bits, fb * FRAMES) == 0);
                spkr_decoder_free(&dec);
                spkr_stream_free(&s3);
            }
            spkr_stream_free(&s);
        }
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
    REQUIRE_OK(spkr_decode_memory(stored, 6, &dd, &s, NULL));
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
static void *count_alloc(void *user, size_t size) {
    counting_alloc *c = (counting_alloc *)user;
    if (c->fail_after >= 0 && c->calls++ >= c->fail_after) return NULL;
    c->live++;
    return malloc(size);
}
static void count_free(void *user, void *p) { ((counting_alloc *)user)->live--; free(p); }

/* Two default (400x250) frames and 7 bytes more. */
static uint8_t two_frames[12500 * 2 + 7];
static void fill_two_frames(void) { memset(two_frames, 0x5A, sizeof(two_frames)); }

static void default_format(void) {
    spkr_format f;
    size_t sz = 0;
    memset(&f, 0, sizeof(f));
    CHECK_OK(spkr_format_frame_bytes(&f, &sz)); /* the default format: 400x250, 12500-byte frames */
    CHECK(sz == 12500);
}

/* A size that is not a whole number of frames: an error that says what is left
   over, and outputs untouched. */
static void decode_truncated(void) {
    spkr_decode_desc dd;
    spkr_decode_info info;
    spkr_stream s;
    fill_two_frames();
    memset(&dd, 0, sizeof(dd));
    memset(&s, 0, sizeof(s));
    memset(&info, 0, sizeof(info));
    CHECK(spkr_decode_memory(two_frames, sizeof(two_frames), &dd, &s, &info) == SPKR_ERROR_TRUNCATED);
    CHECK(info.frames == 2 && info.trailing_bytes == 7 && info.stored_frame_bytes == 12500);
    CHECK(s.bits == NULL); /* outputs untouched on failure */
    /* truncated inside the first frame */
    CHECK(spkr_decode_memory(two_frames, 100, &dd, &s, &info) == SPKR_ERROR_TRUNCATED);
    CHECK(info.frames == 0 && info.trailing_bytes == 100);
}

/* ... the whole frames on request; max_frames stops early, and what follows
   is not "left over"; empty input is zero frames, not an error. */
static void decode_whole_frames(void) {
    spkr_decode_desc dd;
    spkr_decode_info info;
    spkr_stream s;
    fill_two_frames();
    memset(&dd, 0, sizeof(dd));
    dd.keep_whole_frames = 1;
    REQUIRE_OK(spkr_decode_memory(two_frames, sizeof(two_frames), &dd, &s, &info));
    CHECK(s.frames == 2 && info.trailing_bytes == 7);
    spkr_stream_free(&s);
    dd.keep_whole_frames = 0;
    dd.max_frames = 1;
    REQUIRE_OK(spkr_decode_memory(two_frames, sizeof(two_frames), &dd, &s, &info));
    CHECK(s.frames == 1 && info.trailing_bytes == 0);
    spkr_stream_free(&s);
    dd.max_frames = 0;
    REQUIRE_OK(spkr_decode_memory(two_frames, 0, &dd, &s, &info));
    CHECK(s.frames == 0);
    spkr_stream_free(&s);
}

static void format_sizes(void) {
    spkr_format f;
    size_t sz;
    memset(&f, 0, sizeof(f));
    f.width = 5; f.height = 5; /* 25 bits: padded to 4 bytes */
    CHECK_OK(spkr_format_frame_bytes(&f, &sz));
    CHECK(sz == 4);
    f.width = 250; f.height = 250;
    CHECK_OK(spkr_format_frame_bytes(&f, &sz));
    CHECK(sz == 7813);
    f.row_tag_bits = 16; /* row tags need rows of whole bytes */
    CHECK(spkr_format_frame_bytes(&f, &sz) == SPKR_ERROR_BAD_DIMENSIONS);
    f.row_tag_bits = 0;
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
}

/* A frame count that would not fit: a huge claimed size is refused before allocating. */
static void decode_too_many_frames(void) {
    spkr_decode_desc dd;
    spkr_decode_info info;
    spkr_stream s;
    fill_two_frames();
    memset(&dd, 0, sizeof(dd));
    dd.format.width = 8; dd.format.height = 1;
    CHECK(spkr_decode_memory(two_frames, (size_t)SPKR_MAX_FRAMES + 1, &dd, &s, &info) == SPKR_ERROR_TOO_BIG);
}

static void null_arguments(void) {
    spkr_decode_desc dd;
    spkr_decode_info info;
    spkr_stream s;
    spkr_decoder dec;
    spkr_stream_desc sd;
    fill_two_frames();
    memset(&dd, 0, sizeof(dd));
    CHECK(spkr_decode_memory(NULL, 10, &dd, &s, &info) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_decode_memory(two_frames, 10, NULL, &s, &info) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_decode_callback(NULL, NULL, &dd, &s, &info) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_decoder_init(&dec, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    CHECK(spkr_stream_init(&s, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    memset(&sd, 0, sizeof(sd));
    CHECK(spkr_stream_init(&s, &sd) == SPKR_ERROR_BAD_DIMENSIONS); /* zero size */
    CHECK(spkr_encode_frame(NULL, two_frames, two_frames + 100) == SPKR_ERROR_INVALID_ARGUMENT);
}

/* A read error mid-stream. */
static void decode_read_error(void) {
    spkr_decode_desc dd;
    spkr_decode_info info;
    spkr_stream s;
    chunk_reader rd;
    fill_two_frames();
    memset(&dd, 0, sizeof(dd));
    rd.p = two_frames; rd.left = sizeof(two_frames); rd.chunk = 5000; rd.fail_at = 3; rd.calls = 0;
    CHECK(spkr_decode_callback(read_chunks, &rd, &dd, &s, &info) == SPKR_ERROR_IO);
}

/* Allocation failures at every step leave nothing allocated. */
static void decode_allocation_failures(void) {
    spkr_decode_desc dd;
    spkr_decode_info info;
    spkr_stream s;
    counting_alloc ca;
    int fail;
    fill_two_frames();
    memset(&dd, 0, sizeof(dd));
    for (fail = 0; fail < 6; fail++) {
        spkr_result r;
        ca.live = 0; ca.fail_after = fail; ca.calls = 0;
        dd.allocator.alloc_fn = count_alloc; dd.allocator.free_fn = count_free; dd.allocator.user = &ca;
        dd.keep_whole_frames = 1;
        r = spkr_decode_memory(two_frames, sizeof(two_frames), &dd, &s, &info);
        if (r == SPKR_OK) spkr_stream_free(&s);
        else CHECK(r == SPKR_ERROR_OUT_OF_MEMORY);
        CHECKF(ca.live == 0, "allocation %d failing: %d blocks leaked", fail, ca.live);
    }
    /* the stream keeps its allocator: every block goes back through it */
    ca.live = 0; ca.fail_after = -1; ca.calls = 0;
    REQUIRE_OK(spkr_decode_memory(two_frames, sizeof(two_frames), &dd, &s, &info));
    CHECK(ca.live > 0);
    spkr_stream_free(&s);
    CHECK(ca.live == 0);
}

/* Writing: the size query and a too small buffer. */
static void encode_size_and_capacity(void) {
    spkr_stream s;
    spkr_format f;
    size_t sz;
    uint8_t buf[64];
    REQUIRE(make_pattern(&s, 16, 2, 3, 7));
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
    REQUIRE(make_pattern(&src, 8, 2, 4, 3));
    memset(&f, 0, sizeof(f));
    f.width = 8; f.height = 2;
    CHECK_OK(spkr_encoded_size(&src, &f, 0, -1, &size));
    CHECK_OK(spkr_encode_memory(&src, &f, 0, -1, buf, sizeof(buf)));
    CHECK_OK(decoder_new(&dec, &f));
    CHECK_OK(stream_new(&got, 8, 2));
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
    REQUIRE(make_pattern(&s, 12, 2, 9, 11));
    CHECK_OK(spkr_stream_count(&s, -3, 7, counts)); /* clipped to [0, 7) */
    for (k = 0; k < 24; k++) {
        int c = 0;
        for (t = 0; t < 7; t++) c += spkr_spike(&s, k % 12, k / 12, t);
        ok &= c == counts[k];
    }
    CHECK(ok);
    spkr_stream_free(&s);
}

/* --- writing: every failure seen, nothing replaced ------------------------- */

/* A writer that takes `limit` bytes in all, then writes short. */
typedef struct limited_writer { size_t limit, taken; } limited_writer;
static size_t limited_write(void *user, const void *data, size_t size) {
    limited_writer *w = (limited_writer *)user;
    size_t room = w->limit - w->taken, n = size < room ? size : room;
    (void)data;
    w->taken += n;
    return n;
}

/* spkr_encode_callback with a sink that fails at every byte offset of the
   output (row tags too): SPKR_ERROR_IO every time, never beyond the limit. */
static void encode_write_fails_everywhere(void) {
    spkr_stream s;
    spkr_format fmt;
    size_t total, k;
    int bad = 0;
    REQUIRE(make_pattern(&s, 24, 4, 3, 7));
    memset(&fmt, 0, sizeof(fmt));
    fmt.width = 24; fmt.height = 4; fmt.row_tag_bits = 16;
    REQUIRE_OK_ELSE(spkr_encoded_size(&s, &fmt, 0, 3, &total), spkr_stream_free(&s));
    for (k = 0; k < total; k++) {
        limited_writer w = {0, 0};
        w.limit = k;
        if (spkr_encode_callback(&s, &fmt, 0, 3, limited_write, &w) != SPKR_ERROR_IO || w.taken != k) bad++;
    }
    CHECKF(bad == 0, "%d of %zu offsets not reported as I/O errors", bad, total);
    {
        limited_writer w = {0, 0};
        w.limit = total;
        CHECK_OK(spkr_encode_callback(&s, &fmt, 0, 3, limited_write, &w));
        CHECK(w.taken == total);
    }
    spkr_stream_free(&s);
}

static int file_holds(const char *path, const char *text) {
    char buf[64];
    size_t n;
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    n = fread(buf, 1, sizeof(buf), f);
    fclose(f);
    return n == strlen(text) && memcmp(buf, text, n) == 0;
}
static int write_text(const char *path, const char *text) {
    FILE *f = fopen(path, "wb");
    int ok = f && fputs(text, f) >= 0;
    if (f && fclose(f) != 0) ok = 0;
    return ok;
}

/* The file helpers create a new file and never write over anything that
   exists: a file, a link (also one to nowhere), a device. */
static void encode_file_never_replaces(void) {
#ifndef SPKR_NO_STDIO
    const char *path = "build/test_never_replaces.dat", *link = "build/test_never_replaces.lnk",
               *target = "build/test_never_replaces.target";
    spkr_stream s, back;
    spkr_decode_desc dd;
    spkr_format fmt;
    struct stat st;
    REQUIRE(make_pattern(&s, 16, 8, 4, 3));
    memset(&fmt, 0, sizeof(fmt));
    fmt.width = 16; fmt.height = 8;
    remove(path); remove(link); remove(target);
    CHECK_OK(spkr_encode_file(path, &s, &fmt, 0, 4));
    memset(&dd, 0, sizeof(dd));
    dd.format.width = 16; dd.format.height = 8;
    if (spkr_decode_file(path, &dd, &back, NULL) == SPKR_OK) {
        CHECK(back.frames == 4 && !memcmp(back.bits, s.bits, 4 * s.frame_bytes));
        spkr_stream_free(&back);
    } else CHECK(!"the written file decodes");
    /* an existing file is left alone */
    CHECK(write_text(path, "keep"));
    CHECK(spkr_encode_file(path, &s, &fmt, 0, 4) == SPKR_ERROR_FILE_EXISTS);
    CHECK(file_holds(path, "keep"));
    /* a link to a file: neither the link nor its target replaced */
    CHECK(write_text(target, "target"));
    CHECK(symlink("test_never_replaces.target", link) == 0);
    CHECK(spkr_encode_file(link, &s, &fmt, 0, 4) == SPKR_ERROR_FILE_EXISTS);
    CHECK(file_holds(target, "target") && lstat(link, &st) == 0 && S_ISLNK(st.st_mode));
    /* a link to nowhere: not followed, nothing created where it points */
    remove(target);
    CHECK(spkr_encode_file(link, &s, &fmt, 0, 4) != SPKR_OK);
    CHECK(lstat(target, &st) != 0 && lstat(link, &st) == 0 && S_ISLNK(st.st_mode));
    /* a device stays a device (as root, replacing /dev/null would break the system) */
    CHECK(spkr_encode_file("/dev/null", &s, &fmt, 0, 4) == SPKR_ERROR_FILE_EXISTS);
    CHECK(stat("/dev/null", &st) == 0 && S_ISCHR(st.st_mode));
    /* no directory: an I/O error, nothing left behind */
    CHECK(spkr_encode_file("build/no-such-dir/x.dat", &s, &fmt, 0, 4) == SPKR_ERROR_IO);
    /* a bad argument stays a bad argument, and leaves no file */
    remove(path);
    CHECK(spkr_encode_file(path, &s, &fmt, 5, 1) != SPKR_OK);
    CHECK(stat(path, &st) != 0);
    /* the .flo writer goes the same way */
    {
        float u[2] = {1.0f, 2.0f}, v[2] = {3.0f, 4.0f};
        CHECK(spkr_flo_save_file(target, u, v, 2, 1) == SPKR_OK);
        CHECK(spkr_flo_save_file(target, u, v, 2, 1) == SPKR_ERROR_FILE_EXISTS);
        CHECK(spkr_flo_save_file(link, u, v, 2, 1) == SPKR_ERROR_FILE_EXISTS); /* now points at it */
    }
    remove(path); remove(link); remove(target);
    spkr_stream_free(&s);
#endif
}

/* The frame size found from the bytes: files of known size, simulated from
   the built-in scene moving slowly (photon noise, a few hot pixels), each
   encoded in the PKU layout (vertical flip), padded sizes among them: the
   true size must come first, its score must beat the common 400x250 read of
   the same bytes when that is a candidate, and scoring the true size alone
   gives the same figure as the ranking. */
static void guess_size_simulated(void) {
    static const int sizes[][2] = {{400, 250}, {248, 250}, {250, 250}, {320, 240}, {160, 120}, {250, 400}};
    size_t si;
    for (si = 0; si < sizeof(sizes) / sizeof(sizes[0]); si++) {
        int w = sizes[si][0], h = sizes[si][1], count = 0, frames = 140;
        spkr_sim_desc d;
        spkr_image im;
        spkr_stream s;
        spkr_format f;
        spkr_size_candidate c[5], one;
        float *scene = (float *)malloc((size_t)w * h * 2 * sizeof(float));
        uint8_t *buf;
        size_t size = 0;
        REQUIRE(scene);
        spkr_sim_test_scene(2 * w, h, scene); /* wider than the sensor: the scene moves through it */
        memset(&d, 0, sizeof(d));
        im.width = 2 * w; im.height = h; im.pixels = scene;
        d.width = w; d.height = h; d.images = &im; d.image_count = 1;
        d.motion.vx = 0.3; d.photons = 20.0f; d.hot_fraction = 0.001f; d.seed = 7u + (uint64_t)si;
        REQUIRE_OK_ELSE(spkr_simulate(&d, frames, &s), free(scene));
        memset(&f, 0, sizeof(f));
        f.width = w; f.height = h;
        REQUIRE_OK_ELSE(spkr_encoded_size(&s, &f, 0, -1, &size), free(scene); spkr_stream_free(&s));
        buf = (uint8_t *)malloc(size);
        REQUIRE_ELSE(buf, free(scene); spkr_stream_free(&s));
        CHECK_OK(spkr_encode_memory(&s, &f, 0, -1, buf, size));
        CHECK_OK(spkr_guess_frame_size(buf, size, size, NULL, c, 5, &count));
        CHECKF(count > 0 && c[0].width == w && c[0].height == h, "%dx%d: first %dx%d (score %.4f, then %dx%d %.4f)", w, h,
               count > 0 ? c[0].width : 0, count > 0 ? c[0].height : 0, count > 0 ? c[0].score : 0.0,
               count > 1 ? c[1].width : 0, count > 1 ? c[1].height : 0, count > 1 ? c[1].score : 0.0);
        CHECK_OK(spkr_frame_size_score(buf, size, w, h, NULL, &one));
        CHECK(count > 0 && one.score == c[0].score && !one.repeats);
        if (spkr_frame_size_score(buf, size, w, 2 * h, NULL, &one) == SPKR_OK) /* two frames as one: marked */
            CHECKF(one.repeats, "%dx%d read as %dx%d: not marked as stacked frames", w, h, w, 2 * h);
        if (w * h != 400 * 250 && size / 12500 >= 64) { /* the default size read of these bytes scores far lower */
            CHECK_OK(spkr_frame_size_score(buf, size, 400, 250, NULL, &one));
            CHECKF(one.score < 0.5 * c[0].score, "%dx%d read as 400x250: %.4f against %.4f", w, h, one.score, c[0].score);
        }
        free(buf);
        free(scene);
        spkr_stream_free(&s);
    }
}

/* The real capture (248 x 250, 200 frames) and the REDS-based files (400 x 250). */
static void guess_size_data(void) {
    static const struct { const char *file; int w, h; } files[] = {
        {"real/uhsr_helicopter_248x250_200f.dat", 248, 250},
        {"reds/200_part1_key_id151.dat", 400, 250},
        {"reds/203_part2_key_id151.dat", 400, 250},
        {"reds/short41/000_part1_key_id21.dat", 400, 250},
    };
    size_t i;
    for (i = 0; i < sizeof(files) / sizeof(files[0]); i++) {
        char path[1024];
        FILE *fp;
        uint8_t *buf = (uint8_t *)malloc(SPKR_SIZE_GUESS_PREFIX);
        size_t n;
        long total;
        spkr_size_candidate c[3];
        int count = 0;
        REQUIRE(buf);
        snprintf(path, sizeof(path), "%s/%s", spkr_test_data_dir, files[i].file);
        fp = fopen(path, "rb");
        REQUIREF(fp, "%s", path);
        fseek(fp, 0, SEEK_END);
        total = ftell(fp);
        fseek(fp, 0, SEEK_SET);
        n = fread(buf, 1, SPKR_SIZE_GUESS_PREFIX, fp);
        fclose(fp);
        CHECK_OK(spkr_guess_frame_size(buf, n, (uint64_t)total, NULL, c, 3, &count));
        CHECKF(count > 0 && c[0].width == files[i].w && c[0].height == files[i].h, "%s: first %dx%d", files[i].file,
               count > 0 ? c[0].width : 0, count > 0 ? c[0].height : 0);
        free(buf);
    }
}

const test_case test_stream_cases[] = {
    {"stream/result_strings", result_strings, 0},
    {"stream/round_trip/16x8", round_trip_16x8, 0},
    {"stream/round_trip/400x250", round_trip_400x250, 0},
    {"stream/round_trip/400x250_tags16", round_trip_400x250_tags, 0},
    {"stream/round_trip/12x2", round_trip_12x2, 0},
    {"stream/round_trip/1x8", round_trip_1x8, 0},
    {"stream/round_trip/8x1", round_trip_8x1, 0},
    {"stream/round_trip/16x3_tags8", round_trip_16x3_tags, 0},
    {"stream/round_trip/250x250_padded", round_trip_250x250, 0},
    {"stream/round_trip/5x5_padded", round_trip_5x5, 0},
    {"stream/round_trip/7x3_padded", round_trip_7x3, 0},
    {"stream/round_trip/1x1_padded", round_trip_1x1, 0},
    {"stream/round_trip/16x3", round_trip_16x3, 0},
    {"stream/orientation/one_bit", orientation_one_bit, 0},
    {"stream/orientation/unaligned_rows", orientation_unaligned_rows, 0},
    {"stream/row_tags", row_tags, 0},
    {"stream/format/default", default_format, 0},
    {"stream/format/sizes", format_sizes, 0},
    {"stream/decode/truncated", decode_truncated, 0},
    {"stream/decode/whole_frames", decode_whole_frames, 0},
    {"stream/decode/too_many_frames", decode_too_many_frames, 0},
    {"stream/decode/null_arguments", null_arguments, 0},
    {"stream/decode/read_error", decode_read_error, 0},
    {"stream/decode/allocation_failures", decode_allocation_failures, 0},
    {"stream/encode/size_and_capacity", encode_size_and_capacity, 0},
    {"stream/push/stop", push_stop, 0},
    {"stream/count", counting, 0},
    {"stream/encode/write_fails_everywhere", encode_write_fails_everywhere, 0},
    {"stream/encode/file_never_replaces", encode_file_never_replaces, 0},
    {"stream/guess_size/simulated", guess_size_simulated, 0},
    {"stream/guess_size/data", guess_size_data, 1},
    {NULL, NULL, 0}};
