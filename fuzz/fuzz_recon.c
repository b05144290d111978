/* fuzz_recon.c - libFuzzer harness for reconstruction on tiny random streams,
   through the streaming reconstructor (spkr_recon_*, spkr_reconstruct) for
   every method (TFI, TFP, STF, LTF, MAHTF), and the functions around it:
   spkr_tfi (m 1..5), spkr_tfi_range, spkr_tfp, spkr_stream_count,
   spkr_auto_white_rate, spkr_rate_to_gray, and optical flow (spkr_flow,
   spkr_warp_bilinear) between two reconstructions.

   HOW TO RUN
       make fuzz FUZZ_SECONDS=60
       build/fuzz/fuzz_recon -max_len=600 -dict=fuzz/spkr.dict fuzz/corpus/recon
       build/replay_recon fuzz/corpus/recon
   INPUT
       byte 0, 1   width, height: 1..8 each (any size: the stream, unlike the
                   file format, needs no multiple of 8)
       byte 2      frames: 1 + b % 64; bit 6: two workers, for the one-shot
                   reconstructions or for the streaming ones (which one from
                   the input's hash; else one worker everywhere); bit 7:
                   preset fast (quality when byte 3 is odd)
       byte 3      poll t (modulo frames; 255: out of range)
       byte 4      TFI search (0 = default 40; 255: invalid -1; 254: invalid
                   32768; 253: the largest, 32767)
       byte 5      TFP window (0 = default 41; 255: invalid -1); its high
                   nibble also picks the TFI m, 1 + (b >> 4) % 5
       byte 6, 7   count range t0, t1 (offset by -8, may fall outside)
       byte 8..11  flow options: levels, warps, iterations; smoothness and
                   presmooth; finest_level, confidence_fb, bit 3: run the
                   flow at all; second poll
       byte 12..17 options of the motion-aligned methods (window, radii and
                   interval, fit window and block, ridge and occlusion,
                   preliminary frames, interpolation, shortcuts; bit 7 of
                   byte 16: white rate 0.6 given, else estimated; byte 17:
                   the other poll served); bit 4 of byte 10: run STF, LTF
                   and MAHTF too
       the rest    the spike bits, frame after frame (zero once the input ends;
                   the unused high bits of a frame's last byte are kept)
       The split of the frames into pushes, and whether t or the other poll
       is served first, come from a hash of the input.
   CHECKS
       rates finite and in [0, 1]; TFI equal to a reference written from the
       header's description (with its stream-end rule); TFP equal to the spike
       count over the clipped window; auto white rate in [1e-6, 1]; gray 0 for
       no light, 255 at the white rate; every call gives the same bytes twice;
       flow finite, confidence in [0, 1], warping keeps gray levels in
       [0, 255]. For each method: spkr_reconstruct equals the library's
       function of that method (TFI, TFP); the streaming reconstructor fed in
       random pushes, with 1 or 2 workers, gives the same bytes as the
       one-shot call, also after it first served another poll (every poll for
       TFI and TFP); the white rate it estimates is that of the first poll's
       window; polls before the start, before 0 or past the end are
       SPKR_ERROR_OUT_OF_RANGE, polls whose frames have not arrived
       SPKR_ERROR_NOT_READY; a reconstructor started at t - history gives t's
       bytes again. */
#define SPIKERECON_IMPLEMENTATION
#include "fuzz_common.h"

/* TFI from its definition: the spikes within `search` polls of t, the nearest
   m on each side (before: k < t, after: k >= t); both sides full: (2m-1) /
   (N - P); else the spikes found, (count-1) / (last - first), 1 / (2 search)
   for one, 0 for none. Stream ends: a side whose search window is cut by the
   first or last poll and holds fewer than m spikes makes the rate the spike
   count over the clipped window over its length. */
static float fz_tfi_reference(const spkr_stream *s, int x, int y, int t, int m, int search) {
    int before[64], after[64], nb = 0, na = 0, q, lo_t, hi_t, count;
    int lo = t - search < 0 ? 0 : t - search, hi = t + search > s->frames ? s->frames : t + search; /* [lo, hi) */
    for (q = t - 1; q >= lo && nb < m; q--)
        if (spkr_spike(s, x, y, q)) before[nb++] = q;
    for (q = t; q < hi && na < m; q++)
        if (spkr_spike(s, x, y, q)) after[na++] = q;
    if ((t - search < 0 && nb < m) || (t + search > s->frames && na < m)) {
        for (q = lo, count = 0; q < hi; q++) count += spkr_spike(s, x, y, q);
        return (float)count / (float)(hi - lo);
    }
    if (nb == m && na == m) return (float)(2 * m - 1) / (float)(after[m - 1] - before[m - 1]);
    count = nb + na;
    if (count == 0) return 0.0f;
    if (count == 1) return 1.0f / (float)(2 * search);
    lo_t = nb > 0 ? before[nb - 1] : after[0];
    hi_t = na > 0 ? after[na - 1] : before[0];
    return (float)(count - 1) / (float)(hi_t - lo_t);
}

static void fz_check_rates(const float *rate, size_t n) {
    size_t k;
    for (k = 0; k < n; k++) FZ_CHECK(isfinite(rate[k]) && rate[k] >= 0.0f && rate[k] <= 1.0f);
}

static spkr_tfi_desc fz_tfi(int m, int search) {
    spkr_tfi_desc d;
    d.cycles = m;
    d.search = search;
    return d;
}
static spkr_tfp_desc fz_tfp(int window) {
    spkr_tfp_desc d;
    d.window = window;
    return d;
}

/* Flow from the TFP image of poll t to the TFI image of another poll, with
   options from the input: finite, deterministic, and warping stays in range. */
static void fz_check_flow(const spkr_stream *s, int t, const unsigned *b, float white) {
    int w = s->width, h = s->height, t2 = (int)(b[3] % (unsigned)s->frames);
    size_t n = (size_t)w * (size_t)h, k;
    float r0[64], r1[64], i0[64], i1[64], u[64], v[64], c[64], u2[64], v2[64], c2[64], warped[64];
    uint8_t valid[64];
    spkr_flow_desc d;
    spkr_result r;
    memset(&d, 0, sizeof(d));
    d.levels = (int)(b[0] % 4u);
    d.warps = (int)(b[0] / 4u % 3u);
    d.iterations = (int)(b[0] / 12u % 6u);
    d.smoothness = (float)(b[1] % 8u) * 0.5f;
    d.presmooth = (float)(b[1] / 8u % 5u) * 0.5f - 0.5f; /* -0.5: none, 0: default */
    d.finest_level = (int)(b[2] % 4u) - 1;
    d.confidence_fb = (int)(b[2] / 4u % 2u);
    FZ_CHECK(spkr_tfp(s, t, NULL, r0) == SPKR_OK && spkr_tfi(s, t2, NULL, r1) == SPKR_OK);
    for (k = 0; k < n; k++) {
        i0[k] = fminf(255.0f, 255.0f * r0[k] / white);
        i1[k] = fminf(255.0f, 255.0f * r1[k] / white);
    }
    r = spkr_flow(i0, i1, w, h, &d, u, v, c);
    FZ_CHECK(r == SPKR_OK);
    FZ_CHECK(spkr_flow(i0, i1, w, h, &d, u2, v2, c2) == SPKR_OK);
    FZ_CHECK(!memcmp(u, u2, n * sizeof(float)) && !memcmp(v, v2, n * sizeof(float)) && !memcmp(c, c2, n * sizeof(float)));
    for (k = 0; k < n; k++) {
        FZ_CHECK(isfinite(u[k]) && isfinite(v[k]));
        FZ_CHECK(c[k] >= 0.0f && c[k] <= 1.0f);
    }
    FZ_CHECK(spkr_warp_bilinear(i1, w, h, u, v, warped, valid) == SPKR_OK);
    for (k = 0; k < n; k++) FZ_CHECK(isfinite(warped[k]) && warped[k] >= 0.0f && warped[k] <= 255.0f);
}

/* The pushes of a streaming run: chunks of 1..8 frames (sometimes 0) from a
   PRNG seeded by the input's hash. */
typedef struct fz_split { uint64_t state; } fz_split;
static int fz_next_chunk(fz_split *sp) {
    sp->state = sp->state * 6364136223846793005ull + 1442695040888963407ull;
    return (int)((sp->state >> 33) % 9u);
}

/* What spkr_recon_ready may say about poll p of a stream of `frames` polls
   after frames [start, start + pushed) went in (finished or not), from the
   header's description: the reconstructor keeps at least the last history +
   latency + 1 frames; a poll whose window reaches before those may be out of
   range (its frames dropped) or not. Returns 1 when `got` is allowed. */
static int fz_ready_allowed(const spkr_recon *r, int64_t p, int64_t start, int64_t pushed, int finished, spkr_result got) {
    int64_t lo = p - r->history < 0 ? 0 : p - r->history, hi = p + r->latency + 1;
    int64_t kept = start + pushed - (r->history + r->latency + 1);
    if (p < 0 || (finished && p >= start + pushed)) return got == SPKR_ERROR_OUT_OF_RANGE;
    if (finished && hi > start + pushed) hi = start + pushed;
    if (lo < start) return got == SPKR_ERROR_OUT_OF_RANGE;
    if (hi > start + pushed) return got == SPKR_ERROR_NOT_READY;
    if (lo < kept) return got == SPKR_OK || got == SPKR_ERROR_OUT_OF_RANGE;
    return got == SPKR_OK;
}

/* The white rate a reconstructor estimates from the window of poll p. */
static float fz_window_white(const spkr_stream *s, const spkr_recon *r, int64_t p) {
    int64_t lo = p - r->history < 0 ? 0 : p - r->history, hi = p + r->latency + 1, q;
    spkr_stream sub;
    spkr_stream_desc sd;
    float w;
    if (hi > s->frames) hi = s->frames;
    memset(&sd, 0, sizeof(sd));
    sd.width = s->width;
    sd.height = s->height;
    FZ_CHECK(spkr_stream_init(&sub, &sd) == SPKR_OK);
    for (q = lo; q < hi; q++) FZ_CHECK(spkr_stream_append(&sub, s->bits + (size_t)q * s->frame_bytes) == SPKR_OK);
    w = spkr_auto_white_rate(&sub);
    spkr_stream_free(&sub);
    return w;
}

/* One method with desc d at poll t, every way the reconstructor can be
   driven. With `expect` (frames * W*H rates: spkr_tfi_range or spkr_tfp of
   every poll) the streaming run serves every poll in order as it becomes
   ready and each must equal it; without, it serves t and `other` in an order
   from the input, and each must equal the one-shot call (the second one at
   the white rate the first one settled on). */
static void fz_check_method(const spkr_stream *s, int t, int other, const spkr_recon_desc *d_in, int stream_workers,
                            uint64_t seed, const float *expect) {
    size_t n = (size_t)s->width * (size_t)s->height;
    float a[64], b[64], c[64];
    spkr_recon_desc d = *d_in, resolved, ds, dw;
    spkr_recon r, r2;
    spkr_result res;
    fz_split sp;
    int64_t pushed = 0, next = 0, q, start, p;
    int finished = 0, order[2], served[2] = {0, 0}, nserve, i, first_done = 0;
    if (seed & 1u) { d.width = s->width; d.height = s->height; } /* (0, 0: the stream's, for spkr_reconstruct) */
    res = spkr_reconstruct(s, t, &d, a);
    d.width = s->width;
    d.height = s->height;
    if (spkr_recon_resolve(&d, &resolved) != SPKR_OK) { /* e.g. a derived ltf_radius above 8 */
        FZ_CHECK(res == SPKR_ERROR_INVALID_ARGUMENT);
        FZ_CHECK(spkr_recon_init(&r, &d) != SPKR_OK);
        return;
    }
    if (res == SPKR_ERROR_INVALID_ARGUMENT) { /* a TFI too long for the filters' 16-bit codes */
        FZ_CHECK(d.method != SPKR_METHOD_TFI && d.method != SPKR_METHOD_TFP);
        FZ_CHECK(spkr_recon_init(&r, &d) == SPKR_ERROR_INVALID_ARGUMENT);
        return;
    }
    FZ_CHECK(res == SPKR_OK);
    fz_check_rates(a, n);
    if (expect) FZ_CHECK(!memcmp(a, expect + (size_t)t * n, n * sizeof(float)));
    FZ_CHECK(spkr_reconstruct(s, s->frames, &d, b) == SPKR_ERROR_OUT_OF_RANGE);
    FZ_CHECK(spkr_reconstruct(s, -1, &d, b) == SPKR_ERROR_OUT_OF_RANGE);

    /* streaming, with the other worker count, in random pushes */
    ds = d;
    ds.workers = stream_workers;
    FZ_CHECK(spkr_recon_init(&r, &ds) == SPKR_OK);
    FZ_CHECK(r.history >= 0 && r.latency >= 0 && r.next_poll == 0 && r.end_poll == -1);
    sp.state = seed;
    order[0] = (seed >> 17) & 1u ? t : other;
    order[1] = order[0] == t ? other : t;
    nserve = other == t ? 1 : 2;
    for (;;) {
        int chunk = fz_next_chunk(&sp), k, done;
        for (k = 0; k < chunk && pushed < s->frames; k++, pushed++) {
            FZ_CHECK(spkr_recon_push(&r, s->bits + (size_t)pushed * s->frame_bytes) == SPKR_OK);
            FZ_CHECK(r.next_poll == pushed + 1);
        }
        if (pushed == s->frames && !finished && (chunk == 0 || (sp.state >> 45) & 1u)) { /* the finish may come late */
            FZ_CHECK(spkr_recon_finish(&r) == SPKR_OK);
            FZ_CHECK(r.end_poll == s->frames);
            finished = 1;
        }
        for (q = -1; q <= s->frames; q++) FZ_CHECK(fz_ready_allowed(&r, q, 0, pushed, finished, spkr_recon_ready(&r, q)));
        if (spkr_recon_ready(&r, t) == SPKR_ERROR_NOT_READY) FZ_CHECK(spkr_recon_frame(&r, t, c) == SPKR_ERROR_NOT_READY);
        if (expect) { /* every poll in order as it becomes ready */
            while (next < s->frames && spkr_recon_ready(&r, next) == SPKR_OK) {
                FZ_CHECK(spkr_recon_frame(&r, next, b) == SPKR_OK);
                FZ_CHECK(!memcmp(b, expect + (size_t)next * n, n * sizeof(float)));
                next++;
            }
            done = next == s->frames;
        } else {
            for (i = 0; i < nserve; i++) {
                spkr_result ready;
                if (served[i] || (i == 1 && !served[0])) continue;
                ready = spkr_recon_ready(&r, order[i]);
                if (ready == SPKR_ERROR_OUT_OF_RANGE) { served[i] = -1; continue; } /* its frames are gone: allowed above */
                if (ready != SPKR_OK) continue;
                FZ_CHECK(spkr_recon_frame(&r, order[i], b) == SPKR_OK);
                fz_check_rates(b, n);
                if (!first_done) { /* the first poll served sets an estimated white rate, from its window */
                    first_done = 1;
                    if (d.white_rate == 0.0f) FZ_CHECK(r.white_rate == fz_window_white(s, &r, order[i]));
                    else FZ_CHECK(r.white_rate == d.white_rate);
                    FZ_CHECK(r.white_rate >= 1e-6f && r.white_rate <= 1.0f);
                }
                dw = d;
                dw.white_rate = r.white_rate;
                if (order[i] == t && d.white_rate == dw.white_rate) FZ_CHECK(!memcmp(a, b, n * sizeof(float)));
                FZ_CHECK(spkr_reconstruct(s, order[i], i == 0 ? &d : &dw, c) == SPKR_OK);
                FZ_CHECK(!memcmp(b, c, n * sizeof(float)));
                served[i] = 1;
            }
            done = served[0] && (nserve == 1 || served[1]);
        }
        if (done) break;
    }
    if (!expect && order[0] == t && served[0] == 1) FZ_CHECK(first_done);
    if (!finished) FZ_CHECK(spkr_recon_finish(&r) == SPKR_OK);
    FZ_CHECK(spkr_recon_frame(&r, s->frames, c) == SPKR_ERROR_OUT_OF_RANGE);
    FZ_CHECK(spkr_recon_frame(&r, -1, c) == SPKR_ERROR_OUT_OF_RANGE);
    FZ_CHECK(spkr_recon_push(&r, s->bits) == SPKR_ERROR_INVALID_ARGUMENT); /* finished */
    { /* gray: the rates at the white rate in use */
        uint8_t g[64], g2[64];
        int64_t last = s->frames - 1;
        if (spkr_recon_ready(&r, last) == SPKR_OK) {
            FZ_CHECK(spkr_recon_frame_gray(&r, last, g) == SPKR_OK);
            FZ_CHECK(spkr_recon_frame(&r, last, c) == SPKR_OK);
            spkr_rate_to_gray(c, n, r.white_rate, g2);
            FZ_CHECK(!memcmp(g, g2, n));
        }
    }
    spkr_recon_free(&r);
    spkr_recon_free(&r); /* twice is harmless */

    /* a reconstructor started at t - history: t exactly as from the whole
       stream; polls reaching before the start are out of range; before its
       frames arrive, t is not ready */
    FZ_CHECK(spkr_recon_init(&r2, &d) == SPKR_OK);
    start = t - r2.history < 0 ? 0 : t - r2.history;
    p = start;
    FZ_CHECK(spkr_recon_start_at(&r2, start) == SPKR_OK);
    FZ_CHECK(r2.next_poll == start);
    FZ_CHECK(spkr_recon_ready(&r2, t) == SPKR_ERROR_NOT_READY);
    FZ_CHECK(spkr_recon_frame(&r2, t, c) == SPKR_ERROR_NOT_READY);
    while (spkr_recon_ready(&r2, t) == SPKR_ERROR_NOT_READY) {
        if (p == s->frames) FZ_CHECK(spkr_recon_finish(&r2) == SPKR_OK);
        else FZ_CHECK(spkr_recon_push(&r2, s->bits + (size_t)p++ * s->frame_bytes) == SPKR_OK);
        if (p == start + 1) FZ_CHECK(spkr_recon_start_at(&r2, 0) == SPKR_ERROR_INVALID_ARGUMENT); /* too late */
    }
    for (q = -1; q <= s->frames; q++)
        FZ_CHECK(fz_ready_allowed(&r2, q, start, p - start, r2.end_poll >= 0, spkr_recon_ready(&r2, q)));
    if (start > 0) {
        FZ_CHECK(spkr_recon_ready(&r2, t - 1) == SPKR_ERROR_OUT_OF_RANGE);
        FZ_CHECK(spkr_recon_frame(&r2, t - 1, c) == SPKR_ERROR_OUT_OF_RANGE);
    }
    FZ_CHECK(spkr_recon_frame(&r2, t, c) == SPKR_OK);
    FZ_CHECK(!memcmp(a, c, n * sizeof(float)));
    spkr_recon_free(&r2);
}

/* The options of the motion-aligned methods from 6 input bytes. */
static void fz_mahtf_options(spkr_recon_desc *d, const unsigned *b) {
    static const float ridges[4] = {0.0f, 1e-6f, 1.0f, 1e4f};
    static const float occlusions[4] = {0.0f, -1.0f, 0.25f, 10.0f};
    d->mahtf.window = (int)(b[0] / 4u % 48u);
    d->mahtf.stf_radius = (int)(b[1] % 5u);
    d->mahtf.ltf_interval = (int)(b[1] / 5u % 9u);
    d->mahtf.ltf_radius = (int)(b[1] / 45u % 4u);
    d->mahtf.local_window = (int)(b[2] % 8u);
    d->mahtf.block = (int)(b[2] / 8u % 5u);
    d->mahtf.ridge = ridges[b[2] / 40u % 4u];
    d->mahtf.occlusion = occlusions[b[3] % 4u];
    d->mahtf.prelim = (spkr_prelim)(b[3] / 4u % 3u);
    d->tfi.cycles = (int)(b[3] / 12u % 4u);
    d->mahtf.interp = (spkr_interp)(b[3] / 48u % 3u);
    d->mahtf.no_refine = (int)(b[4] & 1u);
    d->mahtf.force_full = (int)(b[4] >> 1 & 1u);
    d->mahtf.static_threshold = (float)(b[4] >> 2 & 3u) * 0.5f;
    d->mahtf.flow.iterations = 1 + (int)(b[4] >> 4 & 3u); /* a few sweeps: flow is not what is under test here */
    d->mahtf.flow.levels = 1 + (int)(b[4] >> 6 & 1u);
    d->white_rate = (b[4] & 0x80u) ? 0.6f : 0.0f;    /* given, or estimated from the first poll's window */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    fz_reader rd;
    spkr_stream s;
    spkr_stream_desc sdesc;
    spkr_tfi_desc td;
    spkr_tfp_desc pd;
    spkr_recon_desc d;
    int w, h, frames, t, search, window, t0, t1, m, x, y, f, other, one_shot_workers, stream_workers;
    unsigned bt, bs, bw, bm, bf;
    float rate[64], again[64], white, *all = NULL;
    uint8_t gray[64], gray2[64], frame[8];
    uint16_t counts[64];
    unsigned flow_bytes[4], mahtf_bytes[6];
    size_t n, k;
    uint64_t hash = 1469598103934665603ull;
    spkr_preset preset;
    for (k = 0; k < size; k++) { hash ^= data[k]; hash *= 1099511628211ull; }
    rd.p = data;
    rd.n = size;
    w = 1 + (int)(fz_byte(&rd) % 8u);
    h = 1 + (int)(fz_byte(&rd) % 8u);
    bf = fz_byte(&rd);
    frames = 1 + (int)(bf % 64u);
    one_shot_workers = (bf & 0x40u) && (hash & 0x100u) ? 2 : 1;
    stream_workers = (bf & 0x40u) && !(hash & 0x100u) ? 2 : 1;
    bt = fz_byte(&rd);
    preset = !(bf & 0x80u) ? SPKR_PRESET_DEFAULT : (bt & 1u) ? SPKR_PRESET_QUALITY : SPKR_PRESET_FAST;
    bs = fz_byte(&rd);
    bw = fz_byte(&rd);
    bm = bw >> 4; /* TFI m: 1 + bm % 5 */
    t0 = (int)fz_byte(&rd) - 8;
    t1 = (int)fz_byte(&rd) - 8;
    for (k = 0; k < 4; k++) flow_bytes[k] = fz_byte(&rd);
    for (k = 0; k < 6; k++) mahtf_bytes[k] = fz_byte(&rd);
    n = (size_t)w * (size_t)h;
    memset(&sdesc, 0, sizeof(sdesc));
    sdesc.width = w;
    sdesc.height = h;
    FZ_CHECK(spkr_stream_init(&s, &sdesc) == SPKR_OK);
    for (f = 0; f < frames; f++) {
        for (k = 0; k < s.frame_bytes; k++) frame[k] = (uint8_t)fz_byte(&rd);
        FZ_CHECK(spkr_stream_append(&s, frame) == SPKR_OK);
    }
    t = bt == 255u ? frames : (int)(bt % (unsigned)frames);
    search = bs == 255u ? -1 : bs == 254u ? 32768 : bs == 253u ? 32767 : (int)bs;
    window = bw == 255u ? -1 : (int)bw;
    other = (int)(mahtf_bytes[5] % (unsigned)frames);

    if (t >= frames) {
        td = fz_tfi(1, search);
        pd = fz_tfp(window);
        FZ_CHECK(spkr_tfi(&s, t, &td, rate) == SPKR_ERROR_OUT_OF_RANGE || search < 0 || search > 32767);
        FZ_CHECK(spkr_tfp(&s, t, &pd, rate) == SPKR_ERROR_OUT_OF_RANGE);
        FZ_CHECK(spkr_tfi(&s, -1, NULL, rate) == SPKR_ERROR_OUT_OF_RANGE);
        t = frames - 1;
    }

    /* TFI, multi-cycle: one m per input, 1..5 */
    m = 1 + (int)(bm % 5u);
    td = fz_tfi(m, search);
    {
        spkr_result r = spkr_tfi(&s, t, &td, rate);
        if (search < 0 || search > 32767) {
            FZ_CHECK(r == SPKR_ERROR_INVALID_ARGUMENT);
        } else {
            FZ_CHECK(r == SPKR_OK);
            fz_check_rates(rate, n);
            for (y = 0; y < h; y++)
                for (x = 0; x < w; x++)
                    FZ_CHECK(rate[y * w + x] == fz_tfi_reference(&s, x, y, t, m, search ? search : 40));
            FZ_CHECK(spkr_tfi(&s, t, &td, again) == SPKR_OK && !memcmp(rate, again, n * sizeof(float)));
            /* the whole stream in one sweep: the same bits poll by poll */
            all = (float *)malloc((size_t)frames * n * sizeof(float));
            FZ_CHECK(all != NULL);
            FZ_CHECK(spkr_tfi_range(&s, 0, frames, &td, all) == SPKR_OK);
            FZ_CHECK(!memcmp(all + (size_t)t * n, rate, n * sizeof(float)));
        }
    }
    td = fz_tfi(-1, 0);
    FZ_CHECK(spkr_tfi(&s, t, &td, rate) == SPKR_ERROR_INVALID_ARGUMENT);
    td = fz_tfi(65, 0);
    FZ_CHECK(spkr_tfi(&s, t, &td, rate) == SPKR_ERROR_INVALID_ARGUMENT);
    FZ_CHECK(spkr_tfi(&s, t, NULL, rate) == SPKR_OK);

    /* TFP against the spike count of the clipped window */
    pd = fz_tfp(window);
    if (window < 0) {
        FZ_CHECK(spkr_tfp(&s, t, &pd, rate) == SPKR_ERROR_INVALID_ARGUMENT);
    } else {
        int L = window ? window : 41, a, b;
        FZ_CHECK(spkr_tfp(&s, t, &pd, rate) == SPKR_OK);
        fz_check_rates(rate, n);
        a = t - L / 2 < 0 ? 0 : t - L / 2;
        b = t - L / 2 + L > frames ? frames : t - L / 2 + L;
        FZ_CHECK(b > a);
        FZ_CHECK(spkr_stream_count(&s, a, b, counts) == SPKR_OK);
        for (k = 0; k < n; k++) FZ_CHECK(fabsf(rate[k] - (float)counts[k] / (float)(b - a)) <= 1e-6f);
        FZ_CHECK(spkr_tfp(&s, t, &pd, again) == SPKR_OK && !memcmp(rate, again, n * sizeof(float)));
    }

    /* counts over any range, clipped to the stream */
    FZ_CHECK(spkr_stream_count(&s, t0, t1, counts) == SPKR_OK);
    {
        int a = t0 < 0 ? 0 : (t0 > frames ? frames : t0), b = t1 < 0 ? 0 : (t1 > frames ? frames : t1), q;
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++) {
                int c = 0;
                for (q = a; q < b; q++) c += spkr_spike(&s, x, y, q);
                FZ_CHECK(counts[y * w + x] == c);
            }
    }

    /* exposure and gray conversion */
    white = spkr_auto_white_rate(&s);
    FZ_CHECK(isfinite(white) && white >= 1e-6f && white <= 1.0f);
    FZ_CHECK(spkr_auto_white_rate(&s) == white);
    FZ_CHECK(spkr_tfi(&s, t, NULL, rate) == SPKR_OK);
    spkr_rate_to_gray(rate, n, white, gray);
    spkr_rate_to_gray(rate, n, white, gray2);
    FZ_CHECK(!memcmp(gray, gray2, n));
    for (k = 0; k < n; k++) {
        if (rate[k] == 0.0f) FZ_CHECK(gray[k] == 0);
        if (rate[k] >= white) FZ_CHECK(gray[k] == 255);
    }
    if (flow_bytes[2] & 8u) fz_check_flow(&s, t, flow_bytes, white); /* flow is slower: some inputs only */

    /* the reconstructor, every method */
    memset(&d, 0, sizeof(d));
    d.preset = preset;
    d.workers = one_shot_workers;
    d.method = SPKR_METHOD_TFI;
    d.tfi = fz_tfi(m, search);
    fz_check_method(&s, t, other, &d, stream_workers, hash, all); /* (all NULL: search invalid, refused) */
    free(all);
    all = NULL;
    d.method = SPKR_METHOD_TFP;
    d.tfi = fz_tfi(0, 0);
    d.tfp = fz_tfp(window);
    if (window >= 0) { /* every poll's TFP, the library's own function */
        int q;
        all = (float *)malloc((size_t)frames * n * sizeof(float));
        FZ_CHECK(all != NULL);
        for (q = 0; q < frames; q++) FZ_CHECK(spkr_tfp(&s, q, &pd, all + (size_t)q * n) == SPKR_OK);
    }
    fz_check_method(&s, t, other, &d, stream_workers, hash ^ 0x5555u, all);
    free(all);
    all = NULL;
    if (flow_bytes[2] & 16u) { /* the motion-aligned methods: slower, some inputs only */
        static const spkr_method methods[3] = {SPKR_METHOD_STF, SPKR_METHOD_LTF, SPKR_METHOD_MAHTF};
        int i;
        memset(&d, 0, sizeof(d));
        d.preset = preset;
        d.workers = one_shot_workers;
        fz_mahtf_options(&d, mahtf_bytes);
        for (i = 0; i < 3; i++) {
            d.method = methods[(i + (int)(mahtf_bytes[0] % 3u)) % 3];
            fz_check_method(&s, t, other, &d, stream_workers, hash + (uint64_t)i, NULL);
        }
    }
    spkr_stream_free(&s);
    return 0;
}
