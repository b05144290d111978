/* fuzz_common.h - what the spikerecon fuzz harnesses share: a byte reader that
   turns the first input bytes into parameters, a format picker, an allocator
   that fails on request, and an independent bit-by-bit reference decoder that
   the library's decoders are checked against.

   Each harness (fuzz/fuzz_*.c) includes this file once, after defining
   SPIKERECON_IMPLEMENTATION. Failed checks call abort(): libFuzzer and the
   replay main (fuzz/replay_main.c) both report that as a crash. */
#ifndef SPKR_FUZZ_COMMON_H
#define SPKR_FUZZ_COMMON_H
/* A small frame limit, so that inputs of a few kB reach it (the harnesses
   define SPIKERECON_IMPLEMENTATION, so the limit applies to them). */
#ifndef SPKR_MAX_FRAMES
#define SPKR_MAX_FRAMES 1000
#endif
#include "../spikerecon.h"
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <math.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Helpers a harness may leave unused. */
#if defined(__GNUC__) || defined(__clang__)
#define FZ_FN static __attribute__((unused))
#else
#define FZ_FN static
#endif

/* A failed invariant: say which, then crash so the fuzzer keeps the input. */
#define FZ_CHECK(cond) do { if (!(cond)) { \
    fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); abort(); } } while (0)

/* Parameters come from the front of the input; past the end every byte is 0. */
typedef struct fz_reader { const uint8_t *p; size_t n; } fz_reader;
FZ_FN unsigned fz_byte(fz_reader *r) {
    if (r->n == 0) return 0;
    r->n--;
    return *r->p++;
}

/* A width or height: mostly 1..64, sometimes a special value (the default 0,
   negative, at and beyond SPKR_MAX_DIMENSION, huge). */
FZ_FN int fz_dimension(unsigned b) {
    static const int special[16] = {0, -1, -8, 400, 250, 1000, 16384, 16385, 16392, 2147483647,
                                    -2147483647 - 1, 8, 1 << 20, 4096, 8192, 2};
    return b >= 0xF0u ? special[b & 15u] : 1 + (int)(b & 63u);
}

/* Orientation including out-of-range values (-1, 4). */
FZ_FN spkr_orientation fz_orientation(unsigned b) { return (spkr_orientation)((int)(b % 6u) - 1); }

/* Allocator that counts live blocks and fails the fail_at-th call (0: never). */
typedef struct fz_alloc_state { long calls, fail_at, live; } fz_alloc_state;
FZ_FN void *fz_alloc(void *user, size_t size) {
    fz_alloc_state *s = (fz_alloc_state *)user;
    void *p;
    if (++s->calls == s->fail_at) return NULL;
    p = malloc(size);
    if (p) s->live++;
    return p;
}
FZ_FN void fz_free(void *user, void *p) {
    fz_alloc_state *s = (fz_alloc_state *)user;
    if (p) s->live--;
    free(p);
}
FZ_FN spkr_allocator fz_allocator(fz_alloc_state *s, long fail_at) {
    spkr_allocator a;
    memset(s, 0, sizeof(*s));
    s->fail_at = fail_at;
    a.alloc_fn = fz_alloc;
    a.free_fn = fz_free;
    a.user = s;
    return a;
}

/* Format with the defaults filled in; 0 when the library must reject it.
   Written from spike-format.md and the header comments, not from the code. */
FZ_FN int fz_resolve(const spkr_format *in, spkr_format *f, size_t *stored_bytes) {
    *f = *in;
    if (f->width == 0) f->width = 400;
    if (f->height == 0) f->height = 250;
    if ((int)f->orientation == 0) f->orientation = SPKR_ORIENT_FLIP_VERTICAL;
    if ((int)f->orientation < 1 || (int)f->orientation > 3) return 0;
    if (f->width < 1 || f->height < 1 || f->width > SPKR_MAX_DIMENSION || f->height > SPKR_MAX_DIMENSION) return 0;
    if ((int64_t)f->width * f->height > (int64_t)SPKR_MAX_PIXELS) return 0;
    if (f->row_tag_bits < 0 || f->row_tag_bits > 4096) return 0;
    if (f->row_tag_bits > 0 && (f->width % 8 || f->row_tag_bits % 8)) return 0;
    /* a frame is padded to whole bytes; rows with tags are whole bytes already */
    *stored_bytes = ((size_t)f->height * (size_t)(f->width + f->row_tag_bits) + 7u) / 8u;
    return 1;
}

/* Reference: stored frame -> upright frame, one pixel at a time. */
FZ_FN int fz_stored_bit(const spkr_format *f, const uint8_t *stored, int x, int y) {
    int64_t w = f->width, h = f->height, sx = x, sy = y, bit;
    if (f->orientation == SPKR_ORIENT_FLIP_VERTICAL) sy = h - 1 - y;
    else if (f->orientation == SPKR_ORIENT_ROTATE_180) { sx = w - 1 - x; sy = h - 1 - y; }
    bit = sy * (w + f->row_tag_bits) + sx;
    return (stored[bit / 8] >> (bit % 8)) & 1;
}
FZ_FN void fz_reference_frame(const spkr_format *f, const uint8_t *stored, uint8_t *upright) {
    int x, y;
    memset(upright, 0, ((size_t)f->width * (size_t)f->height + 7u) / 8u); /* pad bits zero */
    for (y = 0; y < f->height; y++)
        for (x = 0; x < f->width; x++) {
            size_t k = (size_t)y * (size_t)f->width + (size_t)x;
            if (fz_stored_bit(f, stored, x, y)) upright[k / 8] = (uint8_t)(upright[k / 8] | (1u << (k % 8)));
        }
}

/* Decodes data with desc through spkr_decode_memory (with an allocator that
   may fail) and checks everything the header promises: the result, info, the
   frames against the reference decoder, untouched outputs on failure, no
   leaks, and that encoding the frames gives back the input (tags zeroed),
   as a range and frame by frame (spkr_encode_frame). */
FZ_FN void fz_check_decode(const uint8_t *data, size_t size, spkr_decode_desc desc, long fail_at,
                            int first_byte, int count_byte) {
    spkr_format f;
    size_t sfb = 0, whole, limit, expect_frames, expect_trailing;
    int valid = fz_resolve(&desc.format, &f, &sfb) && desc.max_frames >= 0;
    int user_limit = desc.max_frames > 0 && desc.max_frames <= SPKR_MAX_FRAMES;
    spkr_stream s, sentinel;
    spkr_decode_info info, info_sentinel;
    spkr_result r;
    fz_alloc_state as;
    int t;
    desc.allocator = fz_allocator(&as, fail_at);
    memset(&s, 0xA5, sizeof(s));
    memset(&info, 0x5A, sizeof(info));
    sentinel = s;
    info_sentinel = info;
    r = spkr_decode_memory(data, size, &desc, &s, &info);
    if (!valid) {
        FZ_CHECK(r == SPKR_ERROR_INVALID_ARGUMENT || r == SPKR_ERROR_BAD_DIMENSIONS || r == SPKR_ERROR_TOO_BIG);
        FZ_CHECK(!memcmp(&s, &sentinel, sizeof(s)) && !memcmp(&info, &info_sentinel, sizeof(info)));
        FZ_CHECK(as.live == 0);
        return;
    }
    whole = size / sfb;
    limit = user_limit ? (size_t)desc.max_frames : (size_t)SPKR_MAX_FRAMES;
    if (!user_limit && whole > limit) { /* more frames than the library takes, and no max_frames asking for fewer */
        FZ_CHECK(r == SPKR_ERROR_TOO_BIG || (r == SPKR_ERROR_OUT_OF_MEMORY && fail_at > 0));
        FZ_CHECK(!memcmp(&s, &sentinel, sizeof(s)) && !memcmp(&info, &info_sentinel, sizeof(info)));
        FZ_CHECK(as.live == 0);
        return;
    }
    expect_frames = whole > limit ? limit : whole;
    expect_trailing = user_limit && whole >= limit ? 0 : size % sfb;
    if (r == SPKR_ERROR_OUT_OF_MEMORY) {
        FZ_CHECK(fail_at > 0 && as.calls >= fail_at);
        FZ_CHECK(!memcmp(&s, &sentinel, sizeof(s)) && !memcmp(&info, &info_sentinel, sizeof(info)));
        FZ_CHECK(as.live == 0);
        return;
    }
    FZ_CHECK(r == SPKR_OK || r == SPKR_ERROR_TRUNCATED);
    FZ_CHECK(info.frames == (int)expect_frames && info.stored_frame_bytes == sfb);
    FZ_CHECK(info.bytes_used == expect_frames * sfb && info.trailing_bytes == expect_trailing);
    if (r == SPKR_ERROR_TRUNCATED) {
        FZ_CHECK(expect_trailing > 0 && !desc.keep_whole_frames);
        FZ_CHECK(!memcmp(&s, &sentinel, sizeof(s)));
        FZ_CHECK(as.live == 0);
        return;
    }
    FZ_CHECK(expect_trailing == 0 || desc.keep_whole_frames);
    FZ_CHECK(s.width == f.width && s.height == f.height && s.frames == (int)expect_frames);
    FZ_CHECK(s.frame_bytes == ((size_t)f.width * (size_t)f.height + 7u) / 8u);
    if (s.frames > 0) {
        uint8_t *ref = (uint8_t *)malloc(s.frame_bytes), *enc;
        size_t enc_size = 0;
        int first, count;
        FZ_CHECK(ref != NULL);
        for (t = 0; t < s.frames; t++) {
            fz_reference_frame(&f, data + (size_t)t * sfb, ref);
            FZ_CHECK(!memcmp(ref, s.bits + (size_t)t * s.frame_bytes, s.frame_bytes));
        }
        free(ref);
        /* writing is the inverse of reading: frames [first, first+count) give back their bytes, tags
           and the pad bits of a frame's last byte (W*H not a multiple of 8) zeroed */
        first = first_byte % (s.frames + 1);
        count = count_byte == 255 ? -1 : count_byte % (s.frames + 2);
        FZ_CHECK(spkr_encoded_size(&s, &f, first, count, &enc_size) == SPKR_OK);
        if (count < 0 || count > s.frames - first) count = s.frames - first;
        FZ_CHECK(enc_size == (size_t)count * sfb);
        enc = (uint8_t *)malloc(enc_size + 1);
        FZ_CHECK(enc != NULL);
        r = spkr_encode_memory(&s, &f, first, count, enc, enc_size);
        FZ_CHECK(r == SPKR_OK || (r == SPKR_ERROR_OUT_OF_MEMORY && fail_at > 0));
        if (r == SPKR_OK) {
            size_t i, row = (size_t)(f.width + f.row_tag_bits) / 8u, tag = (size_t)f.row_tag_bits / 8u;
            const uint8_t *src = data + (size_t)first * sfb;
            unsigned pad = (unsigned)(8u * sfb - (size_t)f.height * (size_t)(f.width + f.row_tag_bits));
            for (i = 0; i < enc_size; i++) {
                int is_tag = tag > 0 && i % row >= row - tag;
                unsigned keep = pad && i % sfb == sfb - 1u ? (1u << (8u - pad)) - 1u : 0xFFu;
                FZ_CHECK(enc[i] == (is_tag ? 0 : (src[i] & keep)));
            }
        }
        if (r == SPKR_OK && count > 0) { /* one frame at a time: the same bytes */
            uint8_t *one = (uint8_t *)malloc(sfb);
            FZ_CHECK(one != NULL);
            for (t = first; t < first + count; t++) {
                FZ_CHECK(spkr_encode_frame(&f, s.bits + (size_t)t * s.frame_bytes, one) == SPKR_OK);
                FZ_CHECK(!memcmp(one, enc + (size_t)(t - first) * sfb, sfb));
            }
            free(one);
        }
        if (enc_size > 0) FZ_CHECK(spkr_encode_memory(&s, &f, first, count, enc, enc_size - 1) == SPKR_ERROR_INVALID_ARGUMENT);
        free(enc);
    }
    spkr_stream_free(&s);
    FZ_CHECK(as.live == 0);
}

/* The parameters every decoding harness ends its header with (orientation,
   keep_whole_frames, max_frames as a signed byte, the allocation to fail,
   first frame and count for the re-encoding), then fz_check_decode on the
   rest of the input. */
FZ_FN void fz_decode_rest(fz_reader *rd, spkr_decode_desc desc) {
    long fail_at;
    int first, count;
    desc.format.orientation = fz_orientation(fz_byte(rd));
    desc.keep_whole_frames = (int)(fz_byte(rd) & 1u);
    desc.max_frames = (int)(signed char)fz_byte(rd);
    fail_at = (long)fz_byte(rd);
    first = (int)fz_byte(rd);
    count = (int)fz_byte(rd);
    fz_check_decode(rd->p, rd->n, desc, fail_at, first, count);
}

#endif
