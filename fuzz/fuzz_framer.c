/* fuzz_framer.c - libFuzzer harness for the camera framer (spkr_framer_init /
   push / pending / stats / free): raw tagged rows with bytes lost, inserted or
   garbled, pushed in chunks of random sizes.

   HOW TO RUN
       make fuzz FUZZ_SECONDS=60
       build/fuzz/fuzz_framer -max_len=4096 -dict=fuzz/spkr.dict fuzz/corpus/framer
       build/replay_framer fuzz/corpus/framer
   INPUT
       byte 0      width 8 * (1 + b % 4)
       byte 1      height 1 + b % 6
       byte 2      row tag bits 8 * (b % 4) (0: no tags, the framer is the push decoder)
       byte 3      orientation (-1..4, invalid values included)
       byte 4      tag check: mask {0, 0xFF, 0x3FF0, 0x0F}[b % 4], shift (b >> 2) % 8,
                   bit 5 big-endian, bit 6 strict
       byte 5      n: number of chunk-size bytes that follow (1..32)
       n bytes     chunk sizes used in turn (bit 7: the frame callback asks to stop)
       the rest    the byte stream
   CHECKS
       the frames are exactly those of a reference written from docs/camera.md:
       scanning the stream from the start, a frame is taken at the first offset
       where every row's tag passes the check (else one byte is dropped), the
       first frame after dropped bytes is dropped too when strict; frames are
       decoded as the reference decoder decodes them, with indices counting
       from 0; bytes_in = frames_out * frame size + bytes_dropped + pending at
       every step; a stopped push resumes with the bytes not taken. */
#define SPIKERECON_IMPLEMENTATION
#include "fuzz_common.h"

typedef struct fz_framer_model {
    spkr_format f;           /* resolved */
    size_t sfb, stride, row_data, tag_bytes;
    uint32_t mask;
    int shift, big, strict;
} fz_framer_model;

/* The built-in tag check, from the header's description. */
static int fz_tag_ok(const fz_framer_model *m, const uint8_t *tag, int row) {
    size_t nb = m->tag_bytes < 4 ? m->tag_bytes : 4, i;
    uint32_t v = 0, mask = m->mask;
    for (i = 0; i < nb; i++) v |= (uint32_t)tag[m->big ? nb - 1 - i : i] << (8 * i);
    if (mask == 0) mask = nb >= 4 ? 0xFFFFFFFFu : (((uint32_t)1 << (8 * nb)) - 1u);
    return ((v & mask) >> m->shift) == (uint32_t)row;
}

/* Rows of the candidate frame at data[pos] that exist and validate: the
   first failing row, or the number of complete rows when none fails. */
static int fz_rows_valid(const fz_framer_model *m, const uint8_t *data, size_t size, size_t pos, int *failed) {
    int r;
    *failed = 0;
    for (r = 0; r < m->f.height; r++) {
        size_t end = pos + (size_t)(r + 1) * m->stride;
        if (end > size) return r;
        if (m->tag_bytes && !fz_tag_ok(m, data + end - m->tag_bytes, r)) { *failed = 1; return r; }
    }
    return r;
}

typedef struct fz_framer_ctx {
    const uint8_t *expect;   /* expected frames, upright, back to back */
    int64_t count, next;
    size_t frame_bytes;
    int stop, stopped;
} fz_framer_ctx;

static int fz_framer_frame(void *user, const uint8_t *frame, int64_t index) {
    fz_framer_ctx *c = (fz_framer_ctx *)user;
    FZ_CHECK(index == c->next && index < c->count);
    FZ_CHECK(!memcmp(frame, c->expect + (size_t)index * c->frame_bytes, c->frame_bytes));
    c->next++;
    if (c->stop) { c->stop = 0; c->stopped = 1; return 1; }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const uint32_t masks[4] = {0, 0xFFu, 0x3FF0u, 0x0Fu};
    fz_reader rd;
    spkr_framer_desc desc;
    spkr_framer fr;
    spkr_capture_stats st;
    fz_framer_model m;
    fz_framer_ctx ctx;
    const uint8_t *sizes, *p;
    uint8_t *expect;
    size_t nsizes, pos, left, turn = 0, dropped = 0, max_frames;
    unsigned b;
    int after_drop = 0, valid;
    spkr_result r;
    rd.p = data;
    rd.n = size;
    memset(&desc, 0, sizeof(desc));
    desc.format.width = 8 * (1 + (int)(fz_byte(&rd) % 4u));
    desc.format.height = 1 + (int)(fz_byte(&rd) % 6u);
    desc.format.row_tag_bits = 8 * (int)(fz_byte(&rd) % 4u);
    desc.format.orientation = fz_orientation(fz_byte(&rd));
    b = fz_byte(&rd);
    desc.tag_mask = masks[b % 4u];
    desc.tag_shift = (int)((b >> 2) % 8u);
    desc.tag_big_endian = (int)((b >> 5) & 1u);
    desc.strict = (int)((b >> 6) & 1u);
    nsizes = 1u + fz_byte(&rd) % 32u;
    if (rd.n < nsizes) return 0;
    sizes = rd.p;
    rd.p += nsizes;
    rd.n -= nsizes;

    valid = fz_resolve(&desc.format, &m.f, &m.sfb);
    memset(&fr, 0x5C, sizeof(fr));
    r = spkr_framer_init(&fr, &desc);
    if (!valid) { FZ_CHECK(r != SPKR_OK); return 0; }
    FZ_CHECK(r == SPKR_OK);
    m.row_data = (size_t)m.f.width / 8u;
    m.tag_bytes = (size_t)m.f.row_tag_bits / 8u;
    m.stride = m.row_data + m.tag_bytes;
    m.mask = desc.tag_mask;
    m.shift = desc.tag_shift;
    m.big = desc.tag_big_endian;
    m.strict = desc.strict;

    /* the reference: greedy scan of the whole stream */
    max_frames = rd.n / m.sfb + 1u;
    expect = (uint8_t *)malloc(max_frames * (m.sfb + 1u));
    FZ_CHECK(expect != NULL);
    memset(&ctx, 0, sizeof(ctx));
    ctx.frame_bytes = ((size_t)m.f.width * (size_t)m.f.height + 7u) / 8u;
    ctx.expect = expect;
    pos = 0;
    for (;;) {
        int failed, rows = fz_rows_valid(&m, rd.p, rd.n, pos, &failed);
        if (failed) { pos++; dropped++; after_drop = 1; continue; }
        if (rows < m.f.height) break; /* the rest may still become a frame */
        if (m.strict && after_drop) dropped += m.sfb;
        else fz_reference_frame(&m.f, rd.p + pos, expect + (size_t)ctx.count++ * ctx.frame_bytes);
        after_drop = 0;
        pos += m.sfb;
    }

    /* the framer, in chunks */
    p = rd.p;
    left = rd.n;
    while (left > 0) {
        unsigned sb = sizes[turn++ % nsizes];
        size_t chunk = (size_t)(sb & 0x7Fu) * ((sb & 0x40u) ? 31u : 1u) + 1u, consumed = 777;
        if (chunk > left) chunk = left;
        ctx.stop = (sb & 0x80u) != 0;
        ctx.stopped = 0;
        FZ_CHECK(spkr_framer_push(&fr, p, chunk, fz_framer_frame, &ctx, &consumed) == SPKR_OK);
        FZ_CHECK(consumed <= chunk);
        if (!ctx.stopped) FZ_CHECK(consumed == chunk);
        ctx.stop = 0;
        p += consumed;
        left -= consumed;
        FZ_CHECK(spkr_framer_stats(&fr, &st) == SPKR_OK);
        FZ_CHECK(st.bytes_in == (uint64_t)(rd.n - left));
        FZ_CHECK(st.bytes_in == (uint64_t)st.frames_out * m.sfb + st.bytes_dropped + spkr_framer_pending(&fr));
        FZ_CHECK(st.frames_out == ctx.next);
    }
    /* bytes held after a stop are examined on the next push: empty pushes
       until nothing changes */
    for (;;) {
        int64_t before = ctx.next;
        size_t held = spkr_framer_pending(&fr);
        FZ_CHECK(spkr_framer_push(&fr, NULL, 0, fz_framer_frame, &ctx, NULL) == SPKR_OK);
        if (ctx.next == before && spkr_framer_pending(&fr) == held) break;
    }
    FZ_CHECK(ctx.next == ctx.count);
    FZ_CHECK(spkr_framer_stats(&fr, &st) == SPKR_OK);
    FZ_CHECK(st.frames_out == ctx.count && st.bytes_dropped == (uint64_t)dropped);
    FZ_CHECK(spkr_framer_pending(&fr) == rd.n - pos);
    spkr_framer_free(&fr);
    spkr_framer_free(&fr);
    free(expect);
    return 0;
}
