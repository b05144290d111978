/* fuzz_push.c - libFuzzer harness for the push decoder (spkr_decoder_init /
   push / pending / free) and the callback decoder (spkr_decode_callback): fed
   the same bytes in chunks of random sizes, both must yield exactly what
   spkr_decode_memory yields, frame by frame.

   HOW TO RUN
       make fuzz FUZZ_SECONDS=60
       build/fuzz/fuzz_push -max_len=4096 -dict=fuzz/spkr.dict fuzz/corpus/push
       build/replay_push fuzz/corpus/push
   INPUT
       byte 0, 1   width, height: 1..64, or for b >= 240 one of 0 (default),
                   -1, 16385, 7, INT_MAX, -8, 3
       byte 2      orientation (-1..4)
       byte 3      row tags: 0 for b < 128, else 8 * (1 + b % 4)
       byte 4      n: number of chunk-size bytes that follow (1..32)
       n bytes     chunk sizes, used in turn (size 0 included); bit 7 of a size
                   byte also makes the frame callback ask to stop once
       byte        bit 0..5: read callback fails after this many reads (63: never)
       the rest    the stream bytes
   CHECKS
       push: frame k is frame k of the memory decode, indices count from 0,
       consumed stops right after a frame when the callback says stop, the
       rest can be pushed again, pending() = trailing bytes at the end.
       callback: same stream and info as memory decoding, or SPKR_ERROR_IO
       when the read callback fails, with outputs untouched. */
#define SPIKERECON_IMPLEMENTATION
#include "fuzz_common.h"

typedef struct fz_push_ctx {
    const spkr_stream *ref;  /* frames of the memory decoder */
    int64_t next;            /* index of the next frame expected */
    int stop;                /* ask to stop after the next frame */
    int stopped;
} fz_push_ctx;

static int fz_on_frame(void *user, const uint8_t *frame, int64_t index) {
    fz_push_ctx *c = (fz_push_ctx *)user;
    FZ_CHECK(index == c->next);
    FZ_CHECK(index < c->ref->frames);
    FZ_CHECK(!memcmp(frame, c->ref->bits + (size_t)index * c->ref->frame_bytes, c->ref->frame_bytes));
    c->next++;
    if (c->stop) { c->stop = 0; c->stopped = 1; return 1; }
    return 0;
}

typedef struct fz_reads {
    const uint8_t *p;
    size_t left;
    const uint8_t *sizes;
    size_t nsizes, turn;
    int fail_after;          /* reads before a failure, -1: never */
} fz_reads;

static size_t fz_read(void *user, void *buf, size_t cap) {
    fz_reads *r = (fz_reads *)user;
    size_t want;
    if (r->fail_after == 0) return (size_t)-1;
    if (r->fail_after > 0) r->fail_after--;
    want = (size_t)(r->sizes[r->turn++ % r->nsizes] & 0x7Fu) * 37u + 1u; /* 1..4700 bytes */
    if (want > cap) want = cap;
    if (want > r->left) want = r->left;
    memcpy(buf, r->p, want);
    r->p += want;
    r->left -= want;
    return want;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const int odd[8] = {0, -1, 16385, 0, 7, 2147483647, -8, 3};
    fz_reader rd;
    spkr_decode_desc desc;
    spkr_stream ref, cb, sentinel;
    spkr_decode_info ref_info, cb_info;
    spkr_decoder dec;
    spkr_decoder_desc ddesc;
    fz_push_ctx ctx;
    fz_reads reads;
    const uint8_t *sizes, *p;
    size_t nsizes, left, turn = 0;
    unsigned b;
    int fail_after;
    spkr_result r;
    rd.p = data;
    rd.n = size;
    memset(&desc, 0, sizeof(desc));
    /* sizes up to 64, or 400x250 (0), or invalid: large valid frames are fuzz_decode's */
    b = fz_byte(&rd);
    desc.format.width = b >= 0xF0u ? odd[b & 7u] : 1 + (int)(b & 63u);
    b = fz_byte(&rd);
    desc.format.height = b >= 0xF0u ? odd[b & 7u] : 1 + (int)(b & 63u);
    desc.format.orientation = fz_orientation(fz_byte(&rd));
    b = fz_byte(&rd);
    desc.format.row_tag_bits = b < 128u ? 0 : 8 * (1 + (int)(b % 4u));
    nsizes = 1u + fz_byte(&rd) % 32u;
    if (rd.n < nsizes + 1u) return 0;
    sizes = rd.p;
    rd.p += nsizes;
    rd.n -= nsizes;
    fail_after = (int)(fz_byte(&rd) & 63u);
    if (fail_after == 63) fail_after = -1;
    desc.keep_whole_frames = 1;
    memset(&ddesc, 0, sizeof(ddesc));
    ddesc.format = desc.format;

    r = spkr_decode_memory(rd.p, rd.n, &desc, &ref, &ref_info);
    if (r == SPKR_ERROR_TOO_BIG && spkr_format_frame_bytes(&desc.format, &left) == SPKR_OK) {
        /* more than SPKR_MAX_FRAMES frames: the callback decoder must refuse them too */
        reads.p = rd.p; reads.left = rd.n; reads.sizes = sizes; reads.nsizes = nsizes; reads.turn = 0;
        reads.fail_after = fail_after;
        r = spkr_decode_callback(fz_read, &reads, &desc, &cb, &cb_info);
        FZ_CHECK(r == SPKR_ERROR_TOO_BIG || (r == SPKR_ERROR_IO && fail_after >= 0));
        return 0;
    }
    if (r != SPKR_OK) { /* a bad format: the push decoder must refuse it too */
        FZ_CHECK(r == SPKR_ERROR_INVALID_ARGUMENT || r == SPKR_ERROR_BAD_DIMENSIONS || r == SPKR_ERROR_TOO_BIG);
        memset(&dec, 0x77, sizeof(dec));
        FZ_CHECK(spkr_decoder_init(&dec, &ddesc) == r);
        return 0;
    }

    /* push decoding in random chunks */
    FZ_CHECK(spkr_decoder_init(&dec, &ddesc) == SPKR_OK);
    FZ_CHECK(dec.stored_frame_bytes == ref_info.stored_frame_bytes && dec.frame_bytes == ref.frame_bytes);
    memset(&ctx, 0, sizeof(ctx));
    ctx.ref = &ref;
    p = rd.p;
    left = rd.n;
    while (left > 0) {
        unsigned sb = sizes[turn++ % nsizes];
        size_t chunk = (size_t)(sb & 0x7Fu) * ((sb & 0x40u) ? 97u : 1u), consumed = 12345;
        size_t pending_before = spkr_decoder_pending(&dec);
        if (chunk == 0) { /* an empty push emits nothing and takes nothing */
            FZ_CHECK(spkr_decoder_push(&dec, p, 0, fz_on_frame, &ctx, &consumed) == SPKR_OK && consumed == 0);
            FZ_CHECK(spkr_decoder_pending(&dec) == pending_before);
            chunk = 1;
        }
        if (chunk > left) chunk = left;
        ctx.stop = (sb & 0x80u) != 0;
        ctx.stopped = 0;
        FZ_CHECK(spkr_decoder_push(&dec, p, chunk, fz_on_frame, &ctx, &consumed) == SPKR_OK);
        FZ_CHECK(consumed <= chunk);
        if (ctx.stopped) {
            /* stopped right after a frame: nothing pending, the rest is ours to push again */
            FZ_CHECK(spkr_decoder_pending(&dec) == 0);
            FZ_CHECK((pending_before + consumed) % dec.stored_frame_bytes == 0);
        } else {
            FZ_CHECK(consumed == chunk);
            FZ_CHECK(spkr_decoder_pending(&dec) == (pending_before + chunk) % dec.stored_frame_bytes);
        }
        ctx.stop = 0;
        p += consumed;
        left -= consumed;
    }
    FZ_CHECK(ctx.next == ref.frames);
    FZ_CHECK(spkr_decoder_pending(&dec) == ref_info.trailing_bytes);
    FZ_CHECK(spkr_decoder_push(&dec, NULL, 0, fz_on_frame, &ctx, NULL) == SPKR_OK);
    FZ_CHECK(spkr_decoder_push(&dec, NULL, 1, fz_on_frame, &ctx, NULL) == SPKR_ERROR_INVALID_ARGUMENT);
    spkr_decoder_free(&dec);
    spkr_decoder_free(&dec); /* freeing twice is harmless */
    FZ_CHECK(spkr_decoder_pending(&dec) == 0);

    /* callback decoding with random read sizes and maybe a failing read */
    reads.p = rd.p;
    reads.left = rd.n;
    reads.sizes = sizes;
    reads.nsizes = nsizes;
    reads.turn = 0;
    reads.fail_after = fail_after;
    memset(&cb, 0x3C, sizeof(cb));
    sentinel = cb;
    r = spkr_decode_callback(fz_read, &reads, &desc, &cb, &cb_info);
    if (r == SPKR_ERROR_IO) {
        FZ_CHECK(fail_after >= 0);
        FZ_CHECK(!memcmp(&cb, &sentinel, sizeof(cb)));
    } else {
        FZ_CHECK(r == SPKR_OK);
        FZ_CHECK(cb.frames == ref.frames && cb.width == ref.width && cb.height == ref.height);
        FZ_CHECK(cb.frames == 0 || !memcmp(cb.bits, ref.bits, (size_t)ref.frames * ref.frame_bytes));
        FZ_CHECK(cb_info.frames == ref_info.frames && cb_info.stored_frame_bytes == ref_info.stored_frame_bytes);
        FZ_CHECK(cb_info.bytes_used == ref_info.bytes_used && cb_info.trailing_bytes == ref_info.trailing_bytes);
        spkr_stream_free(&cb);
    }
    spkr_stream_free(&ref);
    return 0;
}
