/* fuzz_recon.c - libFuzzer harness for reconstruction on tiny random streams:
   spkr_tfi (m 1..5), spkr_tfp, spkr_stream_count, spkr_auto_white_rate,
   spkr_rate_to_gray, optical flow (spkr_flow, spkr_warp_bilinear) between
   two reconstructions, and MAHTF (spkr_mahtf, spkr_mahtf_init/frame/free).

   HOW TO RUN
       make fuzz FUZZ_SECONDS=60
       build/fuzz/fuzz_recon -max_len=1024 -dict=fuzz/spkr.dict fuzz/corpus/recon
       build/replay_recon fuzz/corpus/recon
   INPUT
       byte 0, 1   width, height: 1..8 each (any size: the stream, unlike the
                   file format, needs no multiple of 8)
       byte 2      frames: 1..64
       byte 3      poll t (modulo frames; 255: out of range)
       byte 4      TFI search (0 = default 40; 255: invalid -1)
       byte 5      TFP window (0 = default 41; 255: invalid -1); its high
                   nibble also picks the TFI m, 1 + (b >> 4) % 5
       byte 6, 7   count range t0, t1 (offset by -8, may fall outside)
       byte 8..11  flow options: levels, warps, iterations; smoothness and
                   presmooth; finest_level, confidence_fb, bit 3: run the
                   flow at all; second poll
       byte 12..17 MAHTF options (method, window, radii and interval, fit
                   window and block, ridge and occlusion, preliminary frames,
                   interpolation, shortcuts); bit 4 of byte 10: run MAHTF
       the rest    the spike bits, frame after frame (zero once the input ends;
                   the unused high bits of a frame's last byte are kept)
   CHECKS
       rates finite and in [0, 1]; TFI equal to a reference written from the
       header's description; TFP equal to the spike count over the clipped
       window; auto white rate in [1e-6, 1]; gray 0 for no light, 255 at the
       white rate; every call gives the same bytes twice; flow finite,
       confidence in [0, 1], warping keeps gray levels in [0, 255]; MAHTF
       rates finite in [0, 1], a context reused for other key polls gives the
       same bytes as a fresh one. */
#define SPIKERECON_IMPLEMENTATION
#include "fuzz_common.h"

/* TFI from its definition: the spikes within `search` polls of t, the nearest
   m on each side (before: k < t, after: k >= t). */
static float fz_tfi_reference(const spkr_stream *s, int x, int y, int t, int m, int search) {
    int before[64], after[64], nb = 0, na = 0, q, lo_t, hi_t, count;
    for (q = t - 1; q >= 0 && q >= t - search && nb < m; q--)
        if (spkr_spike(s, x, y, q)) before[nb++] = q;
    for (q = t; q < s->frames && q <= t + search - 1 && na < m; q++)
        if (spkr_spike(s, x, y, q)) after[na++] = q;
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
    FZ_CHECK(spkr_tfp(s, t, 0, r0) == SPKR_OK && spkr_tfi(s, t2, 0, 0, r1) == SPKR_OK);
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

/* MAHTF of key poll t with options from the input: rates finite in [0, 1];
   the one-shot call, a fresh context and a context that first served
   another key poll give the same bytes. */
static void fz_check_mahtf(const spkr_stream *s, int t, const unsigned *b) {
    static const float ridges[4] = {0.0f, 1e-6f, 1.0f, 1e4f};
    static const float occlusions[4] = {0.0f, -1.0f, 0.25f, 10.0f};
    size_t n = (size_t)s->width * (size_t)s->height;
    float a[64], b2[64], c[64];
    spkr_mahtf_desc d, resolved;
    spkr_mahtf_ctx ctx;
    spkr_result r;
    int other = (int)(b[5] % (unsigned)s->frames);
    memset(&d, 0, sizeof(d));
    d.method = (spkr_mahtf_method)(b[0] % 4u);
    d.window = (int)(b[0] / 4u % 48u);
    d.stf_radius = (int)(b[1] % 5u);
    d.ltf_interval = (int)(b[1] / 5u % 9u);
    d.ltf_radius = (int)(b[1] / 45u % 4u);
    d.local_window = (int)(b[2] % 8u);
    d.block = (int)(b[2] / 8u % 5u);
    d.ridge = ridges[b[2] / 40u % 4u];
    d.occlusion = occlusions[b[3] % 4u];
    d.prelim = (spkr_prelim)(b[3] / 4u % 3u);
    d.tfi_cycles = (int)(b[3] / 12u % 4u);
    d.interp = (spkr_interp)(b[3] / 48u % 3u);
    d.no_refine = (int)(b[4] & 1u);
    d.force_full = (int)(b[4] >> 1 & 1u);
    d.static_threshold = (float)(b[4] >> 2 & 3u) * 0.5f;
    d.flow.iterations = 1 + (int)(b[4] >> 4 & 3u); /* a few sweeps: flow is not what is under test here */
    d.flow.levels = 1 + (int)(b[4] >> 6 & 1u);
    r = spkr_mahtf(s, t, &d, a);
    if (spkr_mahtf_resolve(&d, &resolved) != SPKR_OK) { /* e.g. a derived ltf_radius above 8 */
        FZ_CHECK(r == SPKR_ERROR_INVALID_ARGUMENT);
        return;
    }
    FZ_CHECK(r == SPKR_OK);
    fz_check_rates(a, n);
    FZ_CHECK(spkr_mahtf_init(&ctx, s, &d) == SPKR_OK);
    FZ_CHECK(spkr_mahtf_frame(&ctx, other, c) == SPKR_OK);
    fz_check_rates(c, n);
    FZ_CHECK(spkr_mahtf_frame(&ctx, t, b2) == SPKR_OK);
    FZ_CHECK(!memcmp(a, b2, n * sizeof(float)));
    FZ_CHECK(spkr_mahtf_frame(&ctx, s->frames, c) == SPKR_ERROR_OUT_OF_RANGE);
    spkr_mahtf_free(&ctx);
    spkr_mahtf_free(&ctx); /* twice is harmless */
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    fz_reader rd;
    spkr_stream s;
    int w, h, frames, t, search, window, t0, t1, m, x, y, f;
    unsigned bt, bs, bw, bm;
    float rate[64], again[64], white;
    uint8_t gray[64], gray2[64], frame[8];
    uint16_t counts[64];
    unsigned flow_bytes[4], mahtf_bytes[6];
    size_t n, k;
    rd.p = data;
    rd.n = size;
    w = 1 + (int)(fz_byte(&rd) % 8u);
    h = 1 + (int)(fz_byte(&rd) % 8u);
    frames = 1 + (int)(fz_byte(&rd) % 64u);
    bt = fz_byte(&rd);
    bs = fz_byte(&rd);
    bw = fz_byte(&rd);
    bm = bw >> 4; /* TFI m: 1 + bm % 5 */
    t0 = (int)fz_byte(&rd) - 8;
    t1 = (int)fz_byte(&rd) - 8;
    for (k = 0; k < 4; k++) flow_bytes[k] = fz_byte(&rd);
    for (k = 0; k < 6; k++) mahtf_bytes[k] = fz_byte(&rd);
    n = (size_t)w * (size_t)h;
    FZ_CHECK(spkr_stream_init(&s, w, h, NULL) == SPKR_OK);
    for (f = 0; f < frames; f++) {
        for (k = 0; k < s.frame_bytes; k++) frame[k] = (uint8_t)fz_byte(&rd);
        FZ_CHECK(spkr_stream_append(&s, frame) == SPKR_OK);
    }
    t = bt == 255u ? frames : (int)(bt % (unsigned)frames);
    search = bs == 255u ? -1 : (int)bs;
    window = bw == 255u ? -1 : (int)bw;

    if (t >= frames) {
        FZ_CHECK(spkr_tfi(&s, t, 1, search, rate) == SPKR_ERROR_OUT_OF_RANGE || search < 0);
        FZ_CHECK(spkr_tfp(&s, t, window, rate) == SPKR_ERROR_OUT_OF_RANGE);
        FZ_CHECK(spkr_tfi(&s, -1, 1, 0, rate) == SPKR_ERROR_OUT_OF_RANGE);
        t = frames - 1;
    }

    /* TFI, multi-cycle: m = 1..5 */
    for (m = 1 + (int)(bm % 5u); m <= 5; m += 5) { /* one m per input: 1..5 */
        spkr_result r = spkr_tfi(&s, t, m, search, rate);
        if (search < 0) { FZ_CHECK(r == SPKR_ERROR_INVALID_ARGUMENT); break; }
        FZ_CHECK(r == SPKR_OK);
        fz_check_rates(rate, n);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                FZ_CHECK(rate[y * w + x] == fz_tfi_reference(&s, x, y, t, m, search ? search : 40));
        FZ_CHECK(spkr_tfi(&s, t, m, search, again) == SPKR_OK && !memcmp(rate, again, n * sizeof(float)));
    }
    FZ_CHECK(spkr_tfi(&s, t, -1, 0, rate) == SPKR_ERROR_INVALID_ARGUMENT);
    FZ_CHECK(spkr_tfi(&s, t, 0, 0, rate) == SPKR_OK);

    /* TFP against the spike count of the clipped window */
    if (window < 0) {
        FZ_CHECK(spkr_tfp(&s, t, window, rate) == SPKR_ERROR_INVALID_ARGUMENT);
    } else {
        int L = window ? window : 41, a, b;
        FZ_CHECK(spkr_tfp(&s, t, window, rate) == SPKR_OK);
        fz_check_rates(rate, n);
        a = t - L / 2 < 0 ? 0 : t - L / 2;
        b = t - L / 2 + L > frames ? frames : t - L / 2 + L;
        FZ_CHECK(b > a);
        FZ_CHECK(spkr_stream_count(&s, a, b, counts) == SPKR_OK);
        for (k = 0; k < n; k++) FZ_CHECK(fabsf(rate[k] - (float)counts[k] / (float)(b - a)) <= 1e-6f);
        FZ_CHECK(spkr_tfp(&s, t, window, again) == SPKR_OK && !memcmp(rate, again, n * sizeof(float)));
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
    FZ_CHECK(spkr_tfi(&s, t, 1, 0, rate) == SPKR_OK);
    spkr_rate_to_gray(rate, n, white, gray);
    spkr_rate_to_gray(rate, n, white, gray2);
    FZ_CHECK(!memcmp(gray, gray2, n));
    for (k = 0; k < n; k++) {
        if (rate[k] == 0.0f) FZ_CHECK(gray[k] == 0);
        if (rate[k] >= white) FZ_CHECK(gray[k] == 255);
    }
    if (flow_bytes[2] & 8u) fz_check_flow(&s, t, flow_bytes, white); /* flow is slower: some inputs only */
    if (flow_bytes[2] & 16u) fz_check_mahtf(&s, t, mahtf_bytes);
    spkr_stream_free(&s);
    return 0;
}
