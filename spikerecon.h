/* spikerecon.h - v0.1.0 - spike camera image reconstruction - MIT licence (end of file)

   Turns the binary output of a spike camera (integrate-and-fire pixels read
   at 20-40 kHz, e.g. the PKU 400x250 camera) into images of high-speed scenes.

   Do this:
       #define SPIKERECON_IMPLEMENTATION
   before you include this file in *one* C or C++ file to create the
   implementation. Every other file includes it without the define.

   QUICK START
       spkr_stream s = {0};
       spkr_decode_desc dd = {0};                 // zero = 400x250, vertical flip
       spkr_decode_info info;
       if (spkr_decode_file("scene.dat", &dd, &s, &info) != SPKR_OK) ...;
       float *rate = malloc(sizeof(float) * s.width * s.height);
       unsigned char *gray = malloc(s.width * s.height);
       spkr_tfp(&s, 150, 41, rate);               // baseline: spikes per poll, 41-poll window
       spkr_mahtf_desc md = {0};                  // zero = the paper's MAHTF parameters
       spkr_mahtf_ctx ctx;                        // reuses work between neighbouring polls
       spkr_mahtf_init(&ctx, &s, &md);
       spkr_mahtf_frame(&ctx, 150, rate);         // motion-aligned reconstruction of poll 150
       spkr_rate_to_gray(rate, s.width * s.height, 0.6f, gray);  // 0.6 = rate of white
       spkr_mahtf_free(&ctx);
       spkr_stream_free(&s);

   CONFIGURATION MACROS (define before including)
       SPIKERECON_IMPLEMENTATION  emit the implementation (one translation unit)
       SPIKERECON_STATIC          make every function static (private copy)
       SPKR_NO_STDIO              drop the file helpers (spkr_*_file); the rest
                                  works from memory, callbacks and push decoding
       SPKR_MAX_DIMENSION         largest accepted width or height (default 16384)
       SPKR_MAX_PIXELS            largest accepted width*height (default 1<<26)
       SPKR_MAX_FRAMES            largest accepted frame count (default 1<<24)
       SPKR_ASSERT(x)             internal assertion (default: assert.h)
       SPIKERECON_WITH_HIDAPI     (implementation file) camera capture from HID
                                  devices through hidapi: include path
                                  /usr/include/hidapi, link -lhidapi-hidraw or
                                  -lhidapi-libusb; the application calls
                                  hid_init / hid_exit. Without it the camera
                                  reader still runs on a custom transport.

   UNITS
       Time is counted in polls (one camera read-out, 25 us at 40 kHz). Light is
       inferred in spikes per poll (0..1). Images are gray levels 0..255: a pixel
       of gray g fires about rate_white * g / 255 spikes per poll.

   MEMORY
       Every allocation goes through an spkr_allocator (malloc/free when its
       functions are NULL). Structures filled by the library (spkr_stream,
       spkr_decoder, spkr_sim) own their memory until their *_free function.
       On failure, outputs are left untouched and partial allocations freed.
       There is no global or thread-local state: distinct objects may be used
       from distinct threads at once.

   SECTIONS (the data flows one way through them)
       1. common: results, allocator, limits
       2. spike streams: format, decoding (memory, callback, push), writing
       3. simulator: integrate-and-fire sensor over a moving scene
       4. light inference: TFI, multi-cycle TFI, TFP, gray conversion
       5. optical flow
       6. temporal filtering: STF, LTF, MAHTF
       7. camera capture: resynchronising framer, reader (hidapi or callback)
       8. evaluation: PSNR and SSIM against ground truth
*/
#ifndef SPIKERECON_H
#define SPIKERECON_H

#include <stddef.h>
#include <stdint.h>

#define SPKR_VERSION_MAJOR 0
#define SPKR_VERSION_MINOR 1
#define SPKR_VERSION_PATCH 0
#define SPKR_VERSION_STRING "0.1.0"

/* Limits on untrusted sizes (override by defining them first). */
#ifndef SPKR_MAX_DIMENSION
#define SPKR_MAX_DIMENSION 16384
#endif
#ifndef SPKR_MAX_PIXELS
#define SPKR_MAX_PIXELS (1 << 26)
#endif
#ifndef SPKR_MAX_FRAMES
#define SPKR_MAX_FRAMES (1 << 24)
#endif

#ifndef SPKRDEF
#ifdef SPIKERECON_STATIC
#if defined(__GNUC__) || defined(__clang__)
#define SPKRDEF static __attribute__((unused)) /* a private copy need not use every function */
#else
#define SPKRDEF static
#endif
#else
#define SPKRDEF extern
#endif
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ======================================================================== */
/* 1. Common: results, allocator, limits                                    */
/* ======================================================================== */

typedef enum spkr_result {
    SPKR_OK = 0,
    SPKR_ERROR_INVALID_ARGUMENT, /* a NULL pointer, a negative size, a bad option */
    SPKR_ERROR_BAD_DIMENSIONS,   /* zero size, or width*height not a multiple of 8 */
    SPKR_ERROR_TOO_BIG,          /* beyond SPKR_MAX_* or size arithmetic would overflow */
    SPKR_ERROR_TRUNCATED,        /* input ends inside a frame */
    SPKR_ERROR_OUT_OF_MEMORY,
    SPKR_ERROR_IO,               /* a read or write failed */
    SPKR_ERROR_DEVICE,           /* the camera failed or went away */
    SPKR_ERROR_UNSUPPORTED,      /* a valid request this build cannot serve */
    SPKR_ERROR_OUT_OF_RANGE,     /* a poll index outside the stream */
    SPKR_ERROR_CANCELLED,        /* a progress callback asked to stop */
    SPKR_RESULT_COUNT
} spkr_result;

/* A short English description; never NULL, also for unknown values. */
SPKRDEF const char *spkr_result_string(spkr_result r);
SPKRDEF const char *spkr_version(void);

/* Allocator hook: both NULL means malloc/free. alloc_fn returns NULL on failure. */
typedef struct spkr_allocator {
    void *(*alloc_fn)(size_t size, void *user);
    void (*free_fn)(void *ptr, void *user);
    void *user;
} spkr_allocator;

/* Progress report for long work: `done` steps out of `total`. Return nonzero
   to cancel; a cancelled call returns SPKR_ERROR_CANCELLED. */
typedef int (*spkr_progress_fn)(void *user, int done, int total);

/* ======================================================================== */
/* 2. Spike streams: format, decoding, writing                              */
/* ======================================================================== */

/* How stored rows map to the upright image. Orientation belongs to a data set,
   not to the .dat layout: PKU captures and REDS-based sets store the bottom row
   first (vertical flip, the default), SPCS-made sets are upright, and some raw
   camera dumps are rotated by 180 degrees. */
typedef enum spkr_orientation {
    SPKR_ORIENT_DEFAULT = 0,    /* = SPKR_ORIENT_FLIP_VERTICAL */
    SPKR_ORIENT_FLIP_VERTICAL,  /* first stored row is the bottom of the image */
    SPKR_ORIENT_NONE,           /* stored upright */
    SPKR_ORIENT_ROTATE_180      /* stored pixel k is upright pixel W*H-1-k */
} spkr_orientation;

/* The on-disk layout of a stream. Zero fields mean the PKU defaults. A stored
   frame is width*height bits in raster order, LSB first (pixel k is bit k%8 of
   byte k/8), frames back to back, no header. With row_tag_bits > 0 (the raw
   400x250 camera output uses 16) every stored row of width bits is followed by
   that many tag bits, which decoding drops and writing sets to zero; width and
   row_tag_bits must then be multiples of 8. */
typedef struct spkr_format {
    int width;                    /* pixels; 0 = 400 */
    int height;                   /* pixels; 0 = 250 */
    spkr_orientation orientation; /* 0 = vertical flip */
    int row_tag_bits;             /* 0 = none */
} spkr_format;

/* Checks a format and returns the size of one stored frame in bytes. */
SPKRDEF spkr_result spkr_format_frame_bytes(const spkr_format *format, size_t *stored_frame_bytes);

/* Spikes in memory: one bit per pixel per poll, upright, packed. Frame t,
   pixel (x, y) (y = 0 at the top) is bit k%8 of bits[t*frame_bytes + k/8],
   k = y*width + x. A 301-frame 400x250 stream takes 3.8 MB. */
typedef struct spkr_stream {
    int width, height;        /* pixels */
    int frames;               /* polls held */
    size_t frame_bytes;       /* ceil(width*height/8) */
    uint8_t *bits;            /* frames * frame_bytes bytes */
    int capacity;             /* frames allocated */
    spkr_allocator allocator;
} spkr_stream;

/* Empty stream of the given size (any width, height >= 1 within the limits). */
SPKRDEF spkr_result spkr_stream_init(spkr_stream *s, int width, int height, const spkr_allocator *allocator);
SPKRDEF spkr_result spkr_stream_reserve(spkr_stream *s, int frames);
/* Appends one upright packed frame of s->frame_bytes bytes (NULL: all zero). */
SPKRDEF spkr_result spkr_stream_append(spkr_stream *s, const uint8_t *frame_bits);
SPKRDEF void spkr_stream_free(spkr_stream *s);

/* Bit at (x, y, t); no bounds check (callers check, this is the hot path). */
static inline int spkr_spike(const spkr_stream *s, int x, int y, int t) {
    size_t k = (size_t)y * (size_t)s->width + (size_t)x;
    return (s->bits[(size_t)t * s->frame_bytes + (k >> 3)] >> (k & 7)) & 1;
}
/* counts[k] = spikes of pixel k over polls [t0, t1); t0, t1 are clipped to the stream. */
SPKRDEF spkr_result spkr_stream_count(const spkr_stream *s, int t0, int t1, uint16_t *counts);

typedef struct spkr_decode_desc {
    spkr_format format;
    int keep_whole_frames;   /* nonzero: a trailing partial frame is dropped and
                                reported in info->trailing_bytes instead of failing */
    int max_frames;          /* 0 = all; a stream of more than SPKR_MAX_FRAMES whole
                                frames is SPKR_ERROR_TOO_BIG unless max_frames (at
                                most SPKR_MAX_FRAMES) asks for fewer */
    spkr_allocator allocator;
} spkr_decode_desc;

typedef struct spkr_decode_info {
    int frames;                 /* frames decoded */
    size_t stored_frame_bytes;  /* bytes per stored frame */
    size_t bytes_used;          /* bytes consumed by whole frames */
    size_t trailing_bytes;      /* bytes after the last whole frame */
} spkr_decode_info;

/* Decodes a whole stream into *out (initialised by the call; free with
   spkr_stream_free). info may be NULL; it is filled on success and on
   SPKR_ERROR_TRUNCATED, so a caller can say what was left over. */
SPKRDEF spkr_result spkr_decode_memory(const void *data, size_t size, const spkr_decode_desc *desc,
                                       spkr_stream *out, spkr_decode_info *info);
/* read returns the bytes it put in buf (0 at the end), or (size_t)-1 on error. */
typedef size_t (*spkr_read_fn)(void *user, void *buf, size_t size);
SPKRDEF spkr_result spkr_decode_callback(spkr_read_fn read, void *user, const spkr_decode_desc *desc,
                                         spkr_stream *out, spkr_decode_info *info);

/* Push decoder: feed bytes in chunks of any size, get whole upright frames. */
typedef int (*spkr_frame_fn)(void *user, const uint8_t *frame_bits, int64_t index); /* nonzero: stop */
typedef struct spkr_decoder {
    spkr_format format;         /* resolved (no zero fields) */
    size_t stored_frame_bytes;  /* bytes per stored frame */
    size_t frame_bytes;         /* bytes per upright frame in memory */
    uint8_t *pending;           /* partial stored frame */
    size_t pending_size;
    uint8_t *frame;             /* upright frame being emitted */
    int64_t frames_out;         /* frames emitted so far */
    spkr_allocator allocator;
} spkr_decoder;
SPKRDEF spkr_result spkr_decoder_init(spkr_decoder *d, const spkr_format *format, const spkr_allocator *allocator);
/* Emits every frame completed by these bytes. If on_frame asks to stop, the
   push ends right after that frame; *consumed (may be NULL) says how many of
   the bytes were taken, the rest are the caller's to push again. */
SPKRDEF spkr_result spkr_decoder_push(spkr_decoder *d, const void *data, size_t size,
                                      spkr_frame_fn on_frame, void *user, size_t *consumed);
/* Bytes held back that do not yet make a whole frame. */
SPKRDEF size_t spkr_decoder_pending(const spkr_decoder *d);
SPKRDEF void spkr_decoder_free(spkr_decoder *d);

/* Writing: the exact inverse of decoding with the same format. frames
   [first, first+count) of s are written; count < 0 means to the end. */
typedef size_t (*spkr_write_fn)(void *user, const void *data, size_t size); /* returns bytes written */
SPKRDEF spkr_result spkr_encoded_size(const spkr_stream *s, const spkr_format *format, int first, int count, size_t *size);
/* Writes into buf of capacity bytes (use spkr_encoded_size first). */
SPKRDEF spkr_result spkr_encode_memory(const spkr_stream *s, const spkr_format *format, int first, int count,
                                       void *buf, size_t capacity);
SPKRDEF spkr_result spkr_encode_callback(const spkr_stream *s, const spkr_format *format, int first, int count,
                                         spkr_write_fn write, void *user);

#ifndef SPKR_NO_STDIO
SPKRDEF spkr_result spkr_decode_file(const char *path, const spkr_decode_desc *desc, spkr_stream *out,
                                     spkr_decode_info *info);
/* Writes to path.tmp and renames it over path, so a failed write leaves no
   half-written file. */
SPKRDEF spkr_result spkr_encode_file(const char *path, const spkr_stream *s, const spkr_format *format,
                                     int first, int count);
#endif

/* ======================================================================== */
/* 3. Simulator: integrate-and-fire sensor over a moving scene               */
/* ======================================================================== */

/* A gray image, gray levels 0..255, row-major, upright. */
typedef struct spkr_image {
    int width, height;
    const float *pixels;
} spkr_image;

/* Motion of the scene under the sensor, per poll. At poll n the scene is
   scaled by (1 + zoom*n) and rotated by rotation*n radians about the sensor
   centre, then moved by (vx*n, vy*n) pixels, so a scene point seen at p at
   poll 0 is seen near p + (vx, vy)*n: the optical flow from poll a to poll b
   of a pure translation is (vx, vy)*(b - a). */
typedef struct spkr_motion {
    double vx, vy;     /* pixels per poll */
    double rotation;   /* radians per poll, counter-clockwise on screen (y down) */
    double zoom;       /* relative scale change per poll */
} spkr_motion;

/* Where the scene is at one poll, for arbitrary paths: moved by (dx, dy)
   pixels, rotated by `angle` radians and scaled by `scale` about the sensor
   centre (a pose of {0, 0, 0, 1} shows the scene as it is). */
typedef struct spkr_pose {
    double dx, dy, angle, scale;
} spkr_pose;
typedef spkr_pose (*spkr_path_fn)(void *user, int64_t poll);

typedef struct spkr_sim_desc {
    int width, height;        /* sensor size; 0 = size of the first image */
    const spkr_image *images; /* scene; more than one: a sequence, image i shown at */
    int image_count;          /* poll i*polls_per_image, linearly interpolated in time */
    int polls_per_image;      /* 0 = 1 */
    spkr_motion motion;       /* constant motion, or: */
    spkr_path_fn path;        /* a pose per poll (non-NULL overrides motion) */
    void *path_user;
    float rate;               /* spikes per poll of a white (255) pixel; 0 = 0.6 */
    float photons;            /* photons per threshold: Poisson photon noise; 0 = none */
    float dark;               /* dark current, thresholds per poll; 0 = none */
    float gain_spread;        /* per-pixel gain, relative standard deviation (fixed pattern) */
    float threshold_spread;   /* per-pixel threshold, relative standard deviation */
    float hot_fraction;       /* fraction of pixels that fire at every poll */
    uint64_t seed;            /* same seed, same stream, on every platform */
    spkr_allocator allocator;
} spkr_sim_desc;

/* Sensor state. Charge is fixed point (SPKR_SIM_ONE units per threshold) so
   that spike generation is exact integer arithmetic. */
#define SPKR_SIM_ONE 1048576u
typedef struct spkr_sim {
    spkr_sim_desc desc;       /* resolved copy (images are not copied: keep them alive) */
    int width, height;
    int64_t poll;             /* next poll to simulate */
    uint32_t *charge;         /* per pixel, SPKR_SIM_ONE = one threshold */
    uint32_t *threshold;      /* per pixel threshold (fixed point) */
    float *gain;              /* per pixel gain */
    uint8_t *hot;             /* per pixel: fires at every poll */
    float *light;             /* scratch: scene gray levels of the current poll */
} spkr_sim;

SPKRDEF spkr_result spkr_sim_init(spkr_sim *sim, const spkr_sim_desc *desc);
/* Simulates the next poll into frame_bits (upright packed, ceil(W*H/8) bytes). */
SPKRDEF spkr_result spkr_sim_step(spkr_sim *sim, uint8_t *frame_bits);
/* The exact light of poll n in gray levels (what drives the charge, before
   gain and noise): the ground truth of that poll. n may be any poll. */
SPKRDEF spkr_result spkr_sim_ground_truth(const spkr_sim *sim, int64_t poll, float *gray);
SPKRDEF void spkr_sim_free(spkr_sim *sim);
/* Convenience: simulate polls [0, frames) into *out (initialised by the call). */
SPKRDEF spkr_result spkr_simulate(const spkr_sim_desc *desc, int frames, spkr_stream *out);
/* A built-in test scene of any size, gray levels 16..240: a large "F" (so
   flips and transposes show), a gradient, rings, bars of several spatial
   frequencies and a fine texture. Deterministic; for demos and tests. */
SPKRDEF void spkr_sim_test_scene(int width, int height, float *gray);

/* ======================================================================== */
/* 4. Light inference: TFI, multi-cycle TFI, TFP, gray conversion           */
/* ======================================================================== */

/* TFP: spikes per poll averaged over the window of `window` polls centred on
   poll t, [t - window/2, t - window/2 + window), clipped to the stream (the
   average is then over the polls that exist). window 0 = 41. */
SPKRDEF spkr_result spkr_tfp(const spkr_stream *s, int t, int window, float *rate);

/* TFI (paper eq. 8-11): with P the m-th spike before t (k < t) and N the m-th
   spike at or after t (k >= t), rate = (2m-1) / (N - P) spikes per poll.
   m 0 = 1 (eq. 8). The search goes at most `search` polls each way (0 = 40).
   Where fewer than m spikes are found on a side, the spikes found (at most m
   on each side, inside the search window) are used: (count-1) / (last - first) for count >= 2, and
   1 / (2*search) for a single spike (the longest interval); no spike at all
   gives 0. Uses scratch memory from the stream's allocator (about 1 MB, more only
   for m and search in the tens of thousands; SPKR_ERROR_OUT_OF_MEMORY when that fails). */
SPKRDEF spkr_result spkr_tfi(const spkr_stream *s, int t, int m, int search, float *rate);
/* TFI of every poll t in [t0, t0 + count), frame-major: poll t0 + i goes to
   rate[i*W*H .. (i+1)*W*H) (count*W*H floats). Bit for bit the same as calling
   spkr_tfi for each poll (spkr_tfi is this function with count 1), but one
   sweep through the spikes serves the whole range (docs/mahtf.md, "Speed").
   The range must lie in the stream. */
SPKRDEF spkr_result spkr_tfi_range(const spkr_stream *s, int t0, int count, int m, int search, float *rate);

/* gray = 255 * rate / white_rate, rounded and clamped to 0..255. */
SPKRDEF void spkr_rate_to_gray(const float *rate, size_t n, float white_rate, uint8_t *gray);
/* Automatic exposure for streams of unknown white rate: the 99.5th percentile
   of the per-pixel mean firing rate over the whole stream, ignoring pixels that
   fire at more than 95% of polls (hot pixels). One value per stream, so the
   brightness of reconstructed frames does not flicker over time. Never returns
   less than 1e-6 (an empty stream). */
SPKRDEF float spkr_auto_white_rate(const spkr_stream *s);

/* ======================================================================== */
/* 5. Optical flow: dense variational flow, warping, .flo files, colours     */
/* ======================================================================== */

/* Motion between two gray images, for aligning preliminary reconstructions
   along motion trajectories (paper IV-B). The solver minimises a robust
   energy, coarse to fine over an anti-aliased pyramid:
       E(u,v) = sum Psi_d( (I1(x+u, y+v) - I0(x,y))^2 / (|grad I|^2 + zeta^2) )
              + smoothness * sum Psi_s( |grad u|^2 + |grad v|^2 ),
   Psi(s^2) = sqrt(s^2 + eps^2) (Charbonnier, close to L1 / TV), linearised
   around the current flow at each warp and solved by red-black SOR on the
   lagged Euler-Lagrange equations. Details and figures: docs/flow.md.

   Flow convention: I1(x + u(x,y), y + v(x,y)) ~= I0(x, y). Images are gray
   levels 0..255, row-major, width*height floats; u, v and confidence are
   width*height floats. Results are finite for every finite input, and the
   solver is single-threaded and deterministic (same input, same bits). */
typedef struct spkr_flow_desc {
    int levels;          /* pyramid levels; 0 = auto (halve while the smaller side stays >= 16 px, at most 6) */
    int warps;           /* warps (relinearisations) per level; 0 = default 1 */
    int iterations;      /* SOR sweeps per warp at the finest solved level (x2 per coarser
                            level, at most x8); 0 = default 20 */
    float smoothness;    /* regularisation weight (dimensionless: the data term is in px); 0 = default 3 */
    float presmooth;     /* Gaussian pre-smoothing sigma in px; 0 = default 0.8, <0 = none; at most 10 */
    int use_initial;     /* nonzero: u, v on input hold a warm start (full resolution) */
    spkr_allocator allocator;
    float zeta;          /* gradient floor of the data normalisation, gray levels/px; 0 = default 3 */
    float data_epsilon;  /* Charbonnier epsilon of the data term, px; 0 = default 0.05 */
    float smooth_epsilon;/* Charbonnier epsilon of the smoothness term, px/px; 0 = default 0.02 */
    int finest_level;    /* finest level solved, then upsampled bilinearly: 0 = auto (1, i.e. half
                            resolution, when the smaller side is >= 64 px, else full); -1 = full
                            resolution; k > 0 = level k (1/2^k size; 4^k times fewer pixels) */
    int confidence_fb;   /* nonzero: the confidence map also uses a forward-backward check
                            (a second, backward solve: about twice the time) */
} spkr_flow_desc;

/* One-shot flow. confidence may be NULL; otherwise it receives values in
   [0, 1], 1 = trustworthy: 0 where the match falls outside I1, lowered where
   the warped residual is large against the image's own noise level and (with
   confidence_fb) where the backward flow disagrees. On failure u, v and
   confidence are untouched. Allocates and frees a workspace per call. */
SPKRDEF spkr_result spkr_flow(const float *i0, const float *i1, int width, int height, const spkr_flow_desc *desc,
                              float *u, float *v, float *confidence);

/* Reusable workspace for repeated calls at one size: no allocation per call,
   and the pyramid of a fixed reference image can be kept. */
struct spkr__flow_ws;
typedef struct spkr_flow_workspace {
    int width, height;
    struct spkr__flow_ws *impl; /* owned; NULL before init and after free */
} spkr_flow_workspace;
SPKRDEF spkr_result spkr_flow_workspace_init(spkr_flow_workspace *ws, int width, int height, const spkr_allocator *allocator);
SPKRDEF void spkr_flow_workspace_free(spkr_flow_workspace *ws);
/* Builds and keeps the pyramid of i0 (pre-smoothing, levels and gradients)
   for later spkr_flow_ws calls with i0 == NULL (MAHTF: the key frame is fixed,
   the neighbours vary). desc must have the same levels / presmooth / finest_level
   in those calls (else SPKR_ERROR_INVALID_ARGUMENT). */
SPKRDEF spkr_result spkr_flow_set_reference(spkr_flow_workspace *ws, const float *i0, const spkr_flow_desc *desc);
/* Flow with a workspace of the images' size. i0 NULL: the reference set last. */
SPKRDEF spkr_result spkr_flow_ws(spkr_flow_workspace *ws, const float *i0, const float *i1, const spkr_flow_desc *desc,
                                 float *u, float *v, float *confidence);

/* dst(x,y) = src(x + u(x,y), y + v(x,y)), bilinear interpolation of the four
   neighbouring pixels; positions outside [0, w-1] x [0, h-1] are clamped to
   the border (so dst is always finite for finite src) and marked 0 in valid
   (1 inside) when valid is not NULL. Non-finite u, v count as outside. */
SPKRDEF spkr_result spkr_warp_bilinear(const float *src, int width, int height, const float *u, const float *v,
                                       float *dst, uint8_t *valid);

/* Middlebury .flo: float 202021.25 tag, int32 width, int32 height, then
   float32 (u, v) pairs row by row, all little-endian. */
SPKRDEF spkr_result spkr_flo_size(int width, int height, size_t *bytes);
/* Writes into buf of capacity >= spkr_flo_size bytes. */
SPKRDEF spkr_result spkr_flo_encode(const float *u, const float *v, int width, int height, void *buf, size_t capacity);
/* Reads the header: checks the tag, the dimensions (within SPKR_MAX_*) and that
   size holds the whole payload (SPKR_ERROR_TRUNCATED otherwise). */
SPKRDEF spkr_result spkr_flo_info(const void *data, size_t size, int *width, int *height);
/* Decodes into u, v of pixel_capacity floats each (>= width*height). */
SPKRDEF spkr_result spkr_flo_decode(const void *data, size_t size, float *u, float *v, size_t pixel_capacity);
#ifndef SPKR_NO_STDIO
/* Writes path.tmp and renames it over path (no half-written file on failure). */
SPKRDEF spkr_result spkr_flo_save_file(const char *path, const float *u, const float *v, int width, int height);
/* Allocates *u and *v with allocator (NULL = malloc); free them with it. */
SPKRDEF spkr_result spkr_flo_load_file(const char *path, const spkr_allocator *allocator, float **u, float **v,
                                       int *width, int *height);
#endif

/* Middlebury colour wheel: hue = direction, saturation = magnitude / max_flow
   (max_flow <= 0: the largest finite magnitude in the field). Non-finite
   vectors and |flow| > 1e9 (Middlebury "unknown") are black. rgb gets
   3*width*height bytes. */
SPKRDEF spkr_result spkr_flow_to_rgb(const float *u, const float *v, int width, int height, float max_flow,
                                     uint8_t *rgb);

/* ======================================================================== */
/* 6. Temporal filtering: STF, LTF, MAHTF                                   */
/* ======================================================================== */
/* Motion-aligned hierarchical temporal filtering (MAHTF, paper sections
   IV-V): reconstructs the light of one key poll from the spikes around it by
   following the motion. For a key poll k:
     1. preliminary light per poll (raw spikes or TFI, eq. 8-9) and coarse
        TFP frames at the LTF tap centres k + i*T, i = -r_l..r_l;
     2. motion estimation between the key's coarse frame and its neighbours';
        the trajectory of every key pixel is the piecewise-linear path through
        those displacements (sub-pixel, sampled with the chosen interpolator);
     3. short-term filtering (eq. 16-17): at every tap centre, a Gaussian
        weighted sum of the preliminary frames over +-r_s polls along the
        trajectory, giving STF frames already aligned to the key;
     4. refined motion: the residual flow between the key STF frame and each
        aligned neighbour STF frame corrects the trajectory, and the STF
        frames are gathered again along it;
     5. long-term filtering (eq. 18-19): per block, TAR weights over the
        2*r_l+1 aligned STF frames fitted on a local window by ridge-
        regularised least squares (sum of weights 1), blended between block
        centres, with a per-pixel occlusion check.
   See docs/mahtf.md for the derivation of the weight fit and measurements. */

typedef enum spkr_mahtf_method {
    SPKR_MAHTF_DEFAULT = 0,  /* = SPKR_MAHTF_FULL */
    SPKR_MAHTF_FULL,         /* STF then LTF: the paper's MAHTF */
    SPKR_MAHTF_STF_ONLY,     /* motion-aligned STF of the key poll only */
    SPKR_MAHTF_LTF_ONLY      /* LTF over preliminary frames, no STF (paper Fig. 16 ablation) */
} spkr_mahtf_method;

typedef enum spkr_prelim {
    SPKR_PRELIM_DEFAULT = 0, /* = SPKR_PRELIM_TFI */
    SPKR_PRELIM_TFI,         /* interval inference per poll, eq. 8 (m = 1) or 9 (the paper's choice;
                                +1.9 dB over spikes on the REDS files, docs/mahtf.md) */
    SPKR_PRELIM_SPIKES       /* the spike bit of each poll (0 or 1): STF is then a
                                motion-aligned, Gaussian-weighted TFP (faster) */
} spkr_prelim;

typedef enum spkr_interp {
    SPKR_INTERP_DEFAULT = 0, /* = SPKR_INTERP_BILINEAR */
    SPKR_INTERP_BILINEAR,    /* 2x2 taps: never overshoots */
    SPKR_INTERP_BICUBIC      /* Catmull-Rom 4x4 taps: sharper, may overshoot (clamped at the end) */
} spkr_interp;

/* Flow provider: fills u, v (width*height each) so that i1(x+u, y+v) ~= i0(x, y),
   from the images i0 (at poll poll0) and i1 (at poll1), gray 0..255.
   confidence may be NULL; if given, the provider may write [0,1] values into it
   and return SPKR_OK; it must leave it untouched if it has none (the caller
   fills it with 1 first). On entry u, v hold an initial guess (zeros or an
   extrapolation). Polls let a test supply exact motion. */
typedef spkr_result (*spkr_flow_provider_fn)(void *user, int poll0, int poll1, const float *i0, const float *i1,
                                             int width, int height, float *u, float *v, float *confidence);

/* Presets span the speed-quality range (measured in docs/benchmarks.md).
   A preset only fills fields left at zero: explicit fields always win. */
typedef enum spkr_mahtf_preset {
    SPKR_PRESET_DEFAULT = 0, /* = SPKR_PRESET_BALANCED */
    SPKR_PRESET_FAST,        /* window 24 (one LTF tap each side), 10 flow sweeps per warp */
    SPKR_PRESET_BALANCED,    /* the paper's parameters: window 40, r_s 6, T 8, 25x25 */
    SPKR_PRESET_QUALITY      /* window 64 (four LTF taps each side), bicubic sampling */
} spkr_mahtf_preset;

/* All fields zero = the paper's defaults. */
typedef struct spkr_mahtf_desc {
    spkr_mahtf_method method;
    spkr_mahtf_preset preset;
    int window;          /* temporal window in polls; 0 = 40. Sets ltf_radius when that is 0:
                            r_l = (window/2) / ltf_interval, clamped to 1..8 */
    int stf_radius;      /* r_s, polls; 0 = 6 (LTF_ONLY uses 0 regardless) */
    float stf_sigma;     /* Gaussian sigma of eq. 17, polls; 0 = stf_radius / 2 */
    int ltf_interval;    /* T, polls between LTF taps; 0 = 8 */
    int ltf_radius;      /* r_l, taps each side; 0 = from window; at most 8 */
    int local_window;    /* side of the square fitting window Omega, pixels; 0 = 25 (odd) */
    int block;           /* weights are fitted every `block` pixels and blended; 0 = 8 */
    float ridge;         /* eta of eq. 19 relative to the estimated noise variance; 0 = 10 */
    float occlusion;     /* a tap whose local residual exceeds this many noise deviations is
                            dropped at that pixel; 0 = 3; negative = no occlusion check */
    spkr_prelim prelim;
    int tfi_cycles;      /* m of eq. 9 for SPKR_PRELIM_TFI; 0 = 1 */
    spkr_interp interp;
    int coarse_window;   /* TFP window of the frames used for the first motion estimate;
                            0 = 2*stf_radius+1 (at least ltf_interval+1) */
    int no_refine;       /* nonzero: skip step 4 (refined motion) */
    int force_full;      /* nonzero: disable the shortcuts (static-scene and small-motion
                            detection), so their effect can be measured */
    float static_threshold; /* static when 98% of the pixels move less than this (px) between the
                            first and the last tap (one 1/4-resolution flow); 0 = 0.5 */
    spkr_flow_desc flow;           /* options of the built-in flow (section 5); zero = its defaults */
    spkr_flow_provider_fn flow_fn; /* NULL = spkr_flow of section 5; else every flow comes from here */
    void *flow_user;
    spkr_progress_fn progress;     /* called with the pipeline stage done/total; may cancel */
    void *progress_user;
    spkr_allocator allocator;
} spkr_mahtf_desc;

/* What the last frame cost: makes the shortcuts measurable. */
typedef struct spkr_mahtf_stats {
    int flows;            /* flow computations */
    int is_static;        /* the static shortcut fired (no flow at all) */
    int refine_skipped;   /* the small-motion shortcut skipped the refined motion */
    int taps;             /* LTF taps used (fewer near the ends of the stream) */
    int prelim_computed;  /* preliminary frames computed (others came from the cache) */
    int prelim_cached;    /* preliminary frames reused from the previous key polls */
    int blocks_fallback;  /* blocks whose weight fit fell back to uniform weights */
} spkr_mahtf_stats;

/* Reconstruction context for many key polls of one stream. The stream must
   outlive the context and not change. Preliminary and coarse frames are cached
   by poll index (exact: they depend only on the spikes), so neighbouring key
   polls, e.g. a range with step 1, reuse almost all of them. Flows depend on
   the key poll and are recomputed. */
typedef struct spkr_mahtf_ctx {
    const spkr_stream *stream;
    spkr_mahtf_desc desc;     /* resolved: no zero fields */
    spkr_mahtf_stats stats;   /* of the last spkr_mahtf_frame */
    int width, height;
    int radius;               /* polls each side the pipeline reads: r_l*T + r_s */
    float white;              /* rate mapped to gray 255 for the motion estimates */
    void *internal;           /* buffers and caches (opaque) */
} spkr_mahtf_ctx;

SPKRDEF spkr_result spkr_mahtf_init(spkr_mahtf_ctx *ctx, const spkr_stream *s, const spkr_mahtf_desc *desc);
/* Reconstructs key poll k into rate (width*height, spikes per poll, 0..1). */
SPKRDEF spkr_result spkr_mahtf_frame(spkr_mahtf_ctx *ctx, int k, float *rate);
SPKRDEF void spkr_mahtf_free(spkr_mahtf_ctx *ctx);
/* One-shot convenience: init, one frame, free. */
SPKRDEF spkr_result spkr_mahtf(const spkr_stream *s, int k, const spkr_mahtf_desc *desc, float *rate);
/* The desc with every zero field replaced by its default (for printing). */
SPKRDEF spkr_result spkr_mahtf_resolve(const spkr_mahtf_desc *in, spkr_mahtf_desc *out);

/* ======================================================================== */
/* 7. Camera capture: a resynchronising framer and a live reader            */
/* ======================================================================== */

/* For reading a live camera (or a raw capture file) whose bytes may arrive
   with some lost or extra. Two layers:
   - the framer (always compiled, no dependency) finds frame boundaries in a
     byte stream of raw tagged rows, drops bytes until it re-locks after a
     loss, and hands only whole, validated frames to the push decoder
     (spkr_decoder_push), which converts them as it converts any stream;
   - the reader (spkr_camera_*) pulls bytes from a transport into a framer:
     a HID device through hidapi (only when the implementation is compiled
     with SPIKERECON_WITH_HIDAPI; the application calls hid_init / hid_exit),
     or any read callback (a file, a socket, a test source).
   No vendor protocol is published: the framing rules below are assumptions,
   see docs/camera.md. */

/* Is the tag of stored row `row` (0 = first row of a frame as it arrives,
   0..height-1) plausible? tag points at the tag_bytes = row_tag_bits/8 tag
   bytes that follow the row's width/8 data bytes. Return nonzero for yes. */
typedef int (*spkr_row_tag_fn)(void *user, const uint8_t *tag, int tag_bytes, int row);

typedef struct spkr_framer_desc {
    spkr_format format;        /* as for decoding; row_tag_bits = 16 for the raw 400x250 camera.
                                  Without row tags the framer is only the push decoder. */
    spkr_row_tag_fn tag_fn;    /* NULL: the built-in row-number check below */
    void *tag_user;
    /* Built-in check: v = the first min(tag_bytes, 4) tag bytes read as an
       unsigned integer (little-endian unless tag_big_endian); the tag is
       plausible when ((v & tag_mask) >> tag_shift) == row. tag_mask 0 means
       all of those bits. E.g. a uint16 (channel << 14) | (line << 4) tag:
       tag_mask 0x3FF0, tag_shift 4. */
    uint32_t tag_mask;
    int tag_shift;             /* 0..31 */
    int tag_big_endian;
    /* Tags prove where rows are, not what their data is: bytes inserted into
       the first row(s) of a frame look like garbage before a whole frame
       (docs/camera.md). Nonzero: also drop the first frame found after
       dropped bytes, so that no such frame gets out; costs one frame per resync. */
    int strict;
    spkr_allocator allocator;
} spkr_framer_desc;

/* What was lost on the way. bytes_in = frames_out * stored_frame_bytes +
   bytes_dropped + spkr_framer_pending() at any time. */
typedef struct spkr_capture_stats {
    uint64_t bytes_in;         /* bytes pushed (taken) so far */
    uint64_t bytes_dropped;    /* bytes skipped while searching for a frame start (and frames dropped by strict) */
    int64_t frames_out;        /* whole validated frames emitted */
    int64_t resyncs;           /* runs of dropped bytes (one per loss of lock, or the garbage before the first frame) */
    int64_t frames_dropped;    /* estimate: each run of n dropped bytes counts round(n / stored_frame_bytes)
                                  frames (plus the frame a strict framer drops after it) */
} spkr_capture_stats;

typedef struct spkr_framer {
    spkr_decoder dec;          /* the push decoder whole frames go through */
    spkr_row_tag_fn tag_fn;
    void *tag_user;
    uint32_t tag_mask;
    int tag_shift, tag_big_endian, strict;
    size_t row_data, row_stride; /* bytes of pixel data per row, and per row with its tag */
    uint8_t *buf;              /* held bytes: buf[start, end), capacity 2 frames */
    size_t start, end, capacity;
    int rows_ok;               /* rows from buf[start] validated so far (0 = searching) */
    uint64_t run;              /* bytes dropped since the last frame emitted */
    spkr_capture_stats stats;  /* closed runs only; spkr_framer_stats adds the open one */
} spkr_framer;

SPKRDEF spkr_result spkr_framer_init(spkr_framer *f, const spkr_framer_desc *desc);
/* Takes bytes and emits, through the push decoder, every whole frame whose
   rows all validate, in order (index = count of frames emitted before it).
   Other bytes are dropped and counted. If on_frame asks to stop, the push
   ends right after that frame; *consumed (may be NULL) says how many of the
   bytes were taken (push the rest again later). Bytes already held are
   examined on every push, so pushing 0 bytes continues after a stop. */
SPKRDEF spkr_result spkr_framer_push(spkr_framer *f, const void *data, size_t size, spkr_frame_fn on_frame,
                                     void *user, size_t *consumed);
/* Bytes held that may still become part of a frame. */
SPKRDEF size_t spkr_framer_pending(const spkr_framer *f);
SPKRDEF spkr_result spkr_framer_stats(const spkr_framer *f, spkr_capture_stats *out);
SPKRDEF void spkr_framer_free(spkr_framer *f);

/* A custom transport: puts up to size bytes in buf, waiting at most
   timeout_ms (< 0: as long as it takes). Returns the bytes delivered, 0 when
   none arrived in time (or the source has ended), negative on failure. */
typedef int (*spkr_transport_fn)(void *user, uint8_t *buf, int size, int timeout_ms);

typedef struct spkr_camera_desc {
    spkr_framer_desc framer;   /* stream layout and tag check */
    /* Transport: read_fn when set, else the HID device below. */
    spkr_transport_fn read_fn;
    void *read_user;
    /* HID device (SPIKERECON_WITH_HIDAPI): path if set, else vendor_id:product_id
       (and serial when set, ASCII). The application has called hid_init. */
    unsigned short vendor_id, product_id;
    const char *serial;
    const char *path;
    int report_bytes;          /* largest report read at once; 0 = 1024 */
    int report_skip_bytes;     /* leading bytes of each report that are not payload (e.g. 1 for a report id) */
} spkr_camera_desc;

typedef struct spkr_camera {
    spkr_framer framer;
    spkr_transport_fn read_fn;
    void *read_user;
    void *hid;                 /* hid_device * when a device is open */
    uint8_t *report;           /* last report; payload bytes [report_pos, report_end) not yet taken */
    int report_bytes, report_skip, report_pos, report_end;
    char error[256];           /* last error text, "" when none */
} spkr_camera;

/* Opens the transport. On failure returns SPKR_ERROR_DEVICE (no device, no
   permission), SPKR_ERROR_UNSUPPORTED (a device asked of a build without
   SPIKERECON_WITH_HIDAPI) or an argument error; spkr_camera_error(cam) then
   says why, and nothing needs closing. */
SPKRDEF spkr_result spkr_camera_open(spkr_camera *cam, const spkr_camera_desc *desc);
/* Reads until max_frames (> 0) frames were emitted, on_frame asks to stop, or
   no byte arrives within timeout_ms (< 0: wait forever): the last two return
   SPKR_OK with fewer frames. *frames (may be NULL) gets the count emitted by
   this call. A failing read returns SPKR_ERROR_DEVICE (see spkr_camera_error).
   Bytes not yet used are kept for the next call. */
SPKRDEF spkr_result spkr_camera_read(spkr_camera *cam, spkr_frame_fn on_frame, void *user, int max_frames,
                                     int timeout_ms, int *frames);
SPKRDEF spkr_result spkr_camera_stats(const spkr_camera *cam, spkr_capture_stats *out);
/* The last error text (hidapi's when it gave one); "" when none; never NULL. */
SPKRDEF const char *spkr_camera_error(const spkr_camera *cam);
SPKRDEF void spkr_camera_close(spkr_camera *cam);

/* ======================================================================== */
/* 8. Evaluation: PSNR and SSIM against a ground truth                      */
/* ======================================================================== */

/* PSNR in dB of a against b (gray levels 0..255, n values); identical images
   give 100 dB (the cap keeps the figure finite). */
SPKRDEF double spkr_psnr(const float *a, const float *b, size_t n);
SPKRDEF double spkr_psnr_u8(const uint8_t *a, const uint8_t *b, size_t n);
/* SSIM as Wang et al. 2004: 11x11 Gaussian window (sigma 1.5), K1 0.01,
   K2 0.03, L 255, mean over the positions where the window fits (the whole
   image when it is smaller than 11 px: the window is then clipped). */
SPKRDEF double spkr_ssim(const float *a, const float *b, int width, int height);
/* The same with an allocator for its scratch (6 doubles per pixel; NULL =
   malloc). Both return 0 when the scratch cannot be had. */
SPKRDEF double spkr_ssim_alloc(const float *a, const float *b, int width, int height, const spkr_allocator *allocator);

#ifdef __cplusplus
}
#endif
#endif /* SPIKERECON_H */

/* ######################################################################## */
/*                              IMPLEMENTATION                              */
/* ######################################################################## */
#ifdef SPIKERECON_IMPLEMENTATION
#ifndef SPIKERECON_IMPLEMENTATION_DONE
#define SPIKERECON_IMPLEMENTATION_DONE

#include <string.h>
#include <math.h>
#ifndef SPKR_NO_STDIO
#include <stdio.h>
#endif
#ifndef SPKR_ASSERT
#include <assert.h>
#define SPKR_ASSERT(x) assert(x)
#endif
#include <stdlib.h>


/* ======================================================================== */
/* 1. Common                                                                */
/* ======================================================================== */

SPKRDEF const char *spkr_result_string(spkr_result r) {
    switch (r) {
    case SPKR_OK: return "ok";
    case SPKR_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case SPKR_ERROR_BAD_DIMENSIONS: return "bad dimensions (zero, or width*height not a multiple of 8)";
    case SPKR_ERROR_TOO_BIG: return "too big (beyond the size limits or size arithmetic would overflow)";
    case SPKR_ERROR_TRUNCATED: return "truncated (the data ends inside a frame)";
    case SPKR_ERROR_OUT_OF_MEMORY: return "out of memory";
    case SPKR_ERROR_IO: return "input/output error";
    case SPKR_ERROR_DEVICE: return "device error";
    case SPKR_ERROR_UNSUPPORTED: return "unsupported";
    case SPKR_ERROR_OUT_OF_RANGE: return "poll index out of range";
    case SPKR_ERROR_CANCELLED: return "cancelled";
    default: return "unknown result";
    }
}

SPKRDEF const char *spkr_version(void) { return SPKR_VERSION_STRING; }

static void *spkr__alloc(const spkr_allocator *a, size_t size) {
    if (size == 0) size = 1;
    if (a && a->alloc_fn) return a->alloc_fn(size, a->user);
    return malloc(size);
}
static void spkr__free(const spkr_allocator *a, void *p) {
    if (!p) return;
    if (a && a->free_fn) a->free_fn(p, a->user);
    else free(p);
}
/* a*b into *out; 0 when it would overflow size_t. */
static int spkr__mul_size(size_t a, size_t b, size_t *out) {
    if (b != 0 && a > SIZE_MAX / b) return 0;
    *out = a * b;
    return 1;
}
/* Allocates count*elem bytes, zeroed; NULL on overflow or failure. */
static void *spkr__calloc(const spkr_allocator *a, size_t count, size_t elem) {
    size_t n;
    void *p;
    if (!spkr__mul_size(count, elem, &n)) return NULL;
    p = spkr__alloc(a, n);
    if (p) memset(p, 0, n);
    return p;
}
static int spkr__clampi(int v, int lo, int hi) { return v < lo ? lo : (v > hi ? hi : v); }

/* ======================================================================== */
/* 2. Spike streams                                                         */
/* ======================================================================== */

static spkr_result spkr__check_size(int width, int height) {
    if (width <= 0 || height <= 0) return SPKR_ERROR_BAD_DIMENSIONS;
    if (width > SPKR_MAX_DIMENSION || height > SPKR_MAX_DIMENSION) return SPKR_ERROR_TOO_BIG;
    if ((int64_t)width * (int64_t)height > (int64_t)SPKR_MAX_PIXELS) return SPKR_ERROR_TOO_BIG;
    return SPKR_OK;
}

static spkr_result spkr__resolve_format(const spkr_format *in, spkr_format *out) {
    spkr_format f;
    spkr_result r;
    if (!in) return SPKR_ERROR_INVALID_ARGUMENT;
    f = *in;
    if (f.width == 0) f.width = 400;
    if (f.height == 0) f.height = 250;
    if (f.orientation == SPKR_ORIENT_DEFAULT) f.orientation = SPKR_ORIENT_FLIP_VERTICAL;
    if (f.orientation < SPKR_ORIENT_DEFAULT || f.orientation > SPKR_ORIENT_ROTATE_180) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__check_size(f.width, f.height);
    if (r != SPKR_OK) return r;
    if (((int64_t)f.width * f.height) % 8 != 0) return SPKR_ERROR_BAD_DIMENSIONS;
    if (f.row_tag_bits < 0 || f.row_tag_bits > 4096) return SPKR_ERROR_INVALID_ARGUMENT;
    if (f.row_tag_bits > 0 && (f.width % 8 != 0 || f.row_tag_bits % 8 != 0)) return SPKR_ERROR_BAD_DIMENSIONS;
    *out = f;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_format_frame_bytes(const spkr_format *format, size_t *stored_frame_bytes) {
    spkr_format f;
    spkr_result r = spkr__resolve_format(format, &f);
    if (r != SPKR_OK) return r;
    if (!stored_frame_bytes) return SPKR_ERROR_INVALID_ARGUMENT;
    *stored_frame_bytes = (size_t)f.height * (((size_t)f.width + (size_t)f.row_tag_bits) / 8u);
    if (f.row_tag_bits == 0) *stored_frame_bytes = (size_t)f.width * (size_t)f.height / 8u;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_stream_init(spkr_stream *s, int width, int height, const spkr_allocator *allocator) {
    spkr_result r;
    if (!s) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__check_size(width, height);
    if (r != SPKR_OK) return r;
    memset(s, 0, sizeof(*s));
    s->width = width;
    s->height = height;
    s->frame_bytes = ((size_t)width * (size_t)height + 7u) / 8u;
    if (allocator) s->allocator = *allocator;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_stream_reserve(spkr_stream *s, int frames) {
    size_t bytes;
    uint8_t *nb;
    if (!s || frames < 0 || s->frame_bytes == 0) return SPKR_ERROR_INVALID_ARGUMENT;
    if (frames <= s->capacity) return SPKR_OK;
    if (frames > SPKR_MAX_FRAMES) return SPKR_ERROR_TOO_BIG;
    if (!spkr__mul_size((size_t)frames, s->frame_bytes, &bytes)) return SPKR_ERROR_TOO_BIG;
    nb = (uint8_t *)spkr__alloc(&s->allocator, bytes);
    if (!nb) return SPKR_ERROR_OUT_OF_MEMORY;
    if (s->bits) memcpy(nb, s->bits, (size_t)s->frames * s->frame_bytes);
    spkr__free(&s->allocator, s->bits);
    s->bits = nb;
    s->capacity = frames;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_stream_append(spkr_stream *s, const uint8_t *frame_bits) {
    uint8_t *dst;
    if (!s || s->frame_bytes == 0) return SPKR_ERROR_INVALID_ARGUMENT;
    if (s->frames >= s->capacity) {
        int64_t want = s->capacity < 16 ? 16 : (int64_t)s->capacity * 2;
        spkr_result r;
        if (s->frames >= SPKR_MAX_FRAMES) return SPKR_ERROR_TOO_BIG;
        if (want > SPKR_MAX_FRAMES) want = SPKR_MAX_FRAMES;
        r = spkr_stream_reserve(s, (int)want);
        if (r != SPKR_OK) return r;
    }
    dst = s->bits + (size_t)s->frames * s->frame_bytes;
    if (frame_bits) memcpy(dst, frame_bits, s->frame_bytes);
    else memset(dst, 0, s->frame_bytes);
    s->frames++;
    return SPKR_OK;
}

SPKRDEF void spkr_stream_free(spkr_stream *s) {
    if (!s) return;
    spkr__free(&s->allocator, s->bits);
    s->bits = NULL;
    s->frames = s->capacity = 0;
}

SPKRDEF spkr_result spkr_stream_count(const spkr_stream *s, int t0, int t1, uint16_t *counts) {
    size_t n, k;
    int t;
    if (!s || !counts || !s->bits) return SPKR_ERROR_INVALID_ARGUMENT;
    n = (size_t)s->width * (size_t)s->height;
    memset(counts, 0, n * sizeof(uint16_t));
    t0 = spkr__clampi(t0, 0, s->frames);
    t1 = spkr__clampi(t1, 0, s->frames);
    if (t1 - t0 > 65535) return SPKR_ERROR_TOO_BIG; /* uint16 counts */
    for (t = t0; t < t1; t++) {
        const uint8_t *f = s->bits + (size_t)t * s->frame_bytes;
        for (k = 0; k + 8 <= n; k += 8) {
            unsigned b = f[k >> 3];
            if (!b) continue; /* most bytes of dim scenes are empty */
            counts[k + 0] += (uint16_t)(b & 1);        counts[k + 1] += (uint16_t)((b >> 1) & 1);
            counts[k + 2] += (uint16_t)((b >> 2) & 1); counts[k + 3] += (uint16_t)((b >> 3) & 1);
            counts[k + 4] += (uint16_t)((b >> 4) & 1); counts[k + 5] += (uint16_t)((b >> 5) & 1);
            counts[k + 6] += (uint16_t)((b >> 6) & 1); counts[k + 7] += (uint16_t)((b >> 7) & 1);
        }
        for (; k < n; k++) counts[k] += (uint16_t)((f[k >> 3] >> (k & 7)) & 1);
    }
    return SPKR_OK;
}

/* --- frame conversion between stored and upright layouts --------------- */

/* The bits of a byte in reverse order (rotate-180 frames); a constant table. */
static const uint8_t spkr__reversed_bits[256] = {
    0x00, 0x80, 0x40, 0xC0, 0x20, 0xA0, 0x60, 0xE0, 0x10, 0x90, 0x50, 0xD0, 0x30, 0xB0, 0x70, 0xF0,
    0x08, 0x88, 0x48, 0xC8, 0x28, 0xA8, 0x68, 0xE8, 0x18, 0x98, 0x58, 0xD8, 0x38, 0xB8, 0x78, 0xF8,
    0x04, 0x84, 0x44, 0xC4, 0x24, 0xA4, 0x64, 0xE4, 0x14, 0x94, 0x54, 0xD4, 0x34, 0xB4, 0x74, 0xF4,
    0x0C, 0x8C, 0x4C, 0xCC, 0x2C, 0xAC, 0x6C, 0xEC, 0x1C, 0x9C, 0x5C, 0xDC, 0x3C, 0xBC, 0x7C, 0xFC,
    0x02, 0x82, 0x42, 0xC2, 0x22, 0xA2, 0x62, 0xE2, 0x12, 0x92, 0x52, 0xD2, 0x32, 0xB2, 0x72, 0xF2,
    0x0A, 0x8A, 0x4A, 0xCA, 0x2A, 0xAA, 0x6A, 0xEA, 0x1A, 0x9A, 0x5A, 0xDA, 0x3A, 0xBA, 0x7A, 0xFA,
    0x06, 0x86, 0x46, 0xC6, 0x26, 0xA6, 0x66, 0xE6, 0x16, 0x96, 0x56, 0xD6, 0x36, 0xB6, 0x76, 0xF6,
    0x0E, 0x8E, 0x4E, 0xCE, 0x2E, 0xAE, 0x6E, 0xEE, 0x1E, 0x9E, 0x5E, 0xDE, 0x3E, 0xBE, 0x7E, 0xFE,
    0x01, 0x81, 0x41, 0xC1, 0x21, 0xA1, 0x61, 0xE1, 0x11, 0x91, 0x51, 0xD1, 0x31, 0xB1, 0x71, 0xF1,
    0x09, 0x89, 0x49, 0xC9, 0x29, 0xA9, 0x69, 0xE9, 0x19, 0x99, 0x59, 0xD9, 0x39, 0xB9, 0x79, 0xF9,
    0x05, 0x85, 0x45, 0xC5, 0x25, 0xA5, 0x65, 0xE5, 0x15, 0x95, 0x55, 0xD5, 0x35, 0xB5, 0x75, 0xF5,
    0x0D, 0x8D, 0x4D, 0xCD, 0x2D, 0xAD, 0x6D, 0xED, 0x1D, 0x9D, 0x5D, 0xDD, 0x3D, 0xBD, 0x7D, 0xFD,
    0x03, 0x83, 0x43, 0xC3, 0x23, 0xA3, 0x63, 0xE3, 0x13, 0x93, 0x53, 0xD3, 0x33, 0xB3, 0x73, 0xF3,
    0x0B, 0x8B, 0x4B, 0xCB, 0x2B, 0xAB, 0x6B, 0xEB, 0x1B, 0x9B, 0x5B, 0xDB, 0x3B, 0xBB, 0x7B, 0xFB,
    0x07, 0x87, 0x47, 0xC7, 0x27, 0xA7, 0x67, 0xE7, 0x17, 0x97, 0x57, 0xD7, 0x37, 0xB7, 0x77, 0xF7,
    0x0F, 0x8F, 0x4F, 0xCF, 0x2F, 0xAF, 0x6F, 0xEF, 0x1F, 0x9F, 0x5F, 0xDF, 0x3F, 0xBF, 0x7F, 0xFF,
};
static int spkr__get_bit(const uint8_t *p, size_t k) { return (p[k >> 3] >> (k & 7)) & 1; }
static void spkr__put_bit(uint8_t *p, size_t k, int v) {
    if (v) p[k >> 3] = (uint8_t)(p[k >> 3] | (1u << (k & 7)));
    else p[k >> 3] = (uint8_t)(p[k >> 3] & ~(1u << (k & 7)));
}

/* Index in the stored data bits (tags removed) of upright pixel (x, y). */
static size_t spkr__stored_index(const spkr_format *f, size_t x, size_t y) {
    size_t w = (size_t)f->width, h = (size_t)f->height;
    switch (f->orientation) {
    case SPKR_ORIENT_NONE: return y * w + x;
    case SPKR_ORIENT_ROTATE_180: return w * h - 1u - (y * w + x);
    default: return (h - 1u - y) * w + x; /* vertical flip */
    }
}

/* Stored frame -> upright frame. data_bits is the stored frame without tags;
   when the format has row tags, `stored` is first compacted into `scratch`. */
static void spkr__stored_to_upright(const spkr_format *f, const uint8_t *stored, uint8_t *upright, uint8_t *scratch) {
    size_t w = (size_t)f->width, h = (size_t)f->height, n = w * h, nb = n / 8u, x, y;
    const uint8_t *data = stored;
    if (f->row_tag_bits > 0) { /* width and tags are whole bytes: drop the tag bytes of each row */
        size_t row = w / 8u, stride = row + (size_t)f->row_tag_bits / 8u;
        for (y = 0; y < h; y++) memcpy(scratch + y * row, stored + y * stride, row);
        data = scratch;
    }
    if (f->orientation == SPKR_ORIENT_NONE) {
        memcpy(upright, data, nb);
    } else if (f->orientation == SPKR_ORIENT_ROTATE_180) {
        size_t j; /* pixel k <-> W*H-1-k: reverse the byte order and the bits in each byte */
        for (j = 0; j < nb; j++) upright[j] = spkr__reversed_bits[data[nb - 1u - j]];
    } else if (w % 8u == 0) {
        size_t row = w / 8u;
        for (y = 0; y < h; y++) memcpy(upright + y * row, data + (h - 1u - y) * row, row);
    } else { /* rows are not byte aligned: move bit by bit */
        memset(upright, 0, nb);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                if (spkr__get_bit(data, spkr__stored_index(f, x, y))) spkr__put_bit(upright, y * w + x, 1);
    }
}

/* Upright frame -> stored frame (tags zero). scratch holds W*H/8 bytes. */
static void spkr__upright_to_stored(const spkr_format *f, const uint8_t *upright, uint8_t *stored, uint8_t *scratch) {
    size_t w = (size_t)f->width, h = (size_t)f->height, n = w * h, nb = n / 8u, x, y;
    uint8_t *data = f->row_tag_bits > 0 ? scratch : stored;
    if (f->orientation == SPKR_ORIENT_NONE) {
        memcpy(data, upright, nb);
    } else if (f->orientation == SPKR_ORIENT_ROTATE_180) {
        size_t j;
        for (j = 0; j < nb; j++) data[j] = spkr__reversed_bits[upright[nb - 1u - j]];
    } else if (w % 8u == 0) {
        size_t row = w / 8u;
        for (y = 0; y < h; y++) memcpy(data + (h - 1u - y) * row, upright + y * row, row);
    } else {
        memset(data, 0, nb);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                if (spkr__get_bit(upright, y * w + x)) spkr__put_bit(data, spkr__stored_index(f, x, y), 1);
    }
    if (f->row_tag_bits > 0) {
        size_t row = w / 8u, tag = (size_t)f->row_tag_bits / 8u;
        for (y = 0; y < h; y++) {
            memcpy(stored + y * (row + tag), scratch + y * row, row);
            memset(stored + y * (row + tag) + row, 0, tag);
        }
    }
}

/* --- push decoder ------------------------------------------------------ */

SPKRDEF spkr_result spkr_decoder_init(spkr_decoder *d, const spkr_format *format, const spkr_allocator *allocator) {
    spkr_decoder nd;
    spkr_result r;
    if (!d || !format) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&nd, 0, sizeof(nd));
    if (allocator) nd.allocator = *allocator;
    r = spkr__resolve_format(format, &nd.format);
    if (r != SPKR_OK) return r;
    r = spkr_format_frame_bytes(&nd.format, &nd.stored_frame_bytes);
    if (r != SPKR_OK) return r;
    nd.frame_bytes = (size_t)nd.format.width * (size_t)nd.format.height / 8u;
    /* pending holds one stored frame plus, behind it, the tag-free scratch */
    nd.pending = (uint8_t *)spkr__alloc(&nd.allocator, nd.stored_frame_bytes + nd.frame_bytes);
    nd.frame = (uint8_t *)spkr__alloc(&nd.allocator, nd.frame_bytes);
    if (!nd.pending || !nd.frame) {
        spkr__free(&nd.allocator, nd.pending);
        spkr__free(&nd.allocator, nd.frame);
        return SPKR_ERROR_OUT_OF_MEMORY;
    }
    *d = nd;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_decoder_push(spkr_decoder *d, const void *data, size_t size, spkr_frame_fn on_frame, void *user,
                                      size_t *consumed) {
    const uint8_t *p = (const uint8_t *)data;
    uint8_t *scratch;
    if (consumed) *consumed = 0;
    if (!d || !d->pending || (!data && size) || !on_frame) return SPKR_ERROR_INVALID_ARGUMENT;
    scratch = d->pending + d->stored_frame_bytes;
    while (size > 0) {
        const uint8_t *whole;
        if (d->pending_size > 0 || size < d->stored_frame_bytes) { /* assemble a frame from pieces */
            size_t take = d->stored_frame_bytes - d->pending_size;
            if (take > size) take = size;
            memcpy(d->pending + d->pending_size, p, take);
            d->pending_size += take;
            p += take;
            size -= take;
            if (d->pending_size < d->stored_frame_bytes) break;
            whole = d->pending;
        } else { /* a whole frame in the input: convert in place, no copy */
            whole = p;
            p += d->stored_frame_bytes;
            size -= d->stored_frame_bytes;
        }
        spkr__stored_to_upright(&d->format, whole, d->frame, scratch);
        d->pending_size = 0;
        if (on_frame(user, d->frame, d->frames_out++)) break;
    }
    if (consumed) *consumed = (size_t)(p - (const uint8_t *)data);
    return SPKR_OK;
}

SPKRDEF size_t spkr_decoder_pending(const spkr_decoder *d) { return d ? d->pending_size : 0; }

SPKRDEF void spkr_decoder_free(spkr_decoder *d) {
    if (!d) return;
    spkr__free(&d->allocator, d->pending);
    spkr__free(&d->allocator, d->frame);
    d->pending = d->frame = NULL;
    d->pending_size = 0;
}

/* --- whole-stream decoding: a push decoder appending to a stream ------- */

typedef struct spkr__append_ctx {
    spkr_stream *s;
    int max_frames;
    spkr_result r;
} spkr__append_ctx;

static int spkr__append_frame(void *user, const uint8_t *frame, int64_t index) {
    spkr__append_ctx *c = (spkr__append_ctx *)user;
    (void)index;
    c->r = spkr_stream_append(c->s, frame);
    return c->r != SPKR_OK || c->s->frames >= c->max_frames;
}

typedef struct spkr__decode_job {
    spkr_decoder dec;
    spkr_stream s;
    spkr__append_ctx ctx;
    size_t bytes_seen;
    int full;       /* ctx.max_frames frames held */
    int user_limit; /* ctx.max_frames is the caller's max_frames, not SPKR_MAX_FRAMES */
    size_t over;    /* bytes seen after SPKR_MAX_FRAMES frames (without a user limit) */
} spkr__decode_job;

static spkr_result spkr__decode_begin(spkr__decode_job *j, const spkr_decode_desc *desc) {
    spkr_result r;
    memset(j, 0, sizeof(*j));
    if (!desc) return SPKR_ERROR_INVALID_ARGUMENT;
    if (desc->max_frames < 0) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr_decoder_init(&j->dec, &desc->format, &desc->allocator);
    if (r != SPKR_OK) return r;
    r = spkr_stream_init(&j->s, j->dec.format.width, j->dec.format.height, &desc->allocator);
    if (r != SPKR_OK) { spkr_decoder_free(&j->dec); return r; }
    j->ctx.s = &j->s;
    j->user_limit = desc->max_frames > 0 && desc->max_frames <= SPKR_MAX_FRAMES;
    j->ctx.max_frames = j->user_limit ? desc->max_frames : SPKR_MAX_FRAMES;
    j->ctx.r = SPKR_OK;
    return SPKR_OK;
}

/* Feeds bytes; stops taking input once max_frames frames are held. */
static spkr_result spkr__decode_feed(spkr__decode_job *j, const uint8_t *p, size_t size) {
    spkr_result r;
    size_t room;
    if (size == 0) return SPKR_OK;
    if (j->full) {
        /* past the library's frame limit: a trailing partial frame is fine, another whole frame is not */
        if (j->user_limit) return SPKR_OK;
        j->over = size > SIZE_MAX - j->over ? SIZE_MAX : j->over + size;
        return j->over >= j->dec.stored_frame_bytes ? SPKR_ERROR_TOO_BIG : SPKR_OK;
    }
    /* never hand the decoder more than it may turn into frames, so that stopping is exact */
    if (!spkr__mul_size((size_t)(j->ctx.max_frames - j->s.frames), j->dec.stored_frame_bytes, &room)) room = SIZE_MAX;
    room -= j->dec.pending_size;
    if (size > room) {
        if (!j->user_limit) {
            j->over = size - room;
            if (j->over >= j->dec.stored_frame_bytes) return SPKR_ERROR_TOO_BIG;
        }
        size = room;
        j->full = 1;
    }
    j->bytes_seen += size;
    r = spkr_decoder_push(&j->dec, p, size, spkr__append_frame, &j->ctx, NULL);
    if (j->ctx.r != SPKR_OK) return j->ctx.r;
    if (j->s.frames >= j->ctx.max_frames) j->full = 1;
    return r;
}

static spkr_result spkr__decode_end(spkr__decode_job *j, spkr_result r, int keep_whole, spkr_stream *out, spkr_decode_info *info) {
    spkr_decode_info in;
    in.frames = j->s.frames;
    in.stored_frame_bytes = j->dec.stored_frame_bytes;
    in.bytes_used = (size_t)j->s.frames * j->dec.stored_frame_bytes;
    in.trailing_bytes = j->full ? (j->user_limit ? 0 : j->over) : j->dec.pending_size;
    if (r == SPKR_OK && in.trailing_bytes > 0 && !keep_whole) r = SPKR_ERROR_TRUNCATED;
    if (info && (r == SPKR_OK || r == SPKR_ERROR_TRUNCATED)) *info = in;
    spkr_decoder_free(&j->dec);
    if (r == SPKR_OK) *out = j->s;
    else spkr_stream_free(&j->s);
    return r;
}

SPKRDEF spkr_result spkr_decode_memory(const void *data, size_t size, const spkr_decode_desc *desc,
                                       spkr_stream *out, spkr_decode_info *info) {
    spkr__decode_job j;
    spkr_result r;
    if (!out || (!data && size)) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__decode_begin(&j, desc);
    if (r != SPKR_OK) return r;
    if (size / j.dec.stored_frame_bytes > (size_t)SPKR_MAX_FRAMES && !j.user_limit)
        r = SPKR_ERROR_TOO_BIG;
    if (r == SPKR_OK) {
        size_t whole = size / j.dec.stored_frame_bytes;
        if (whole > (size_t)j.ctx.max_frames) whole = (size_t)j.ctx.max_frames;
        r = spkr_stream_reserve(&j.s, (int)whole); /* one allocation for the whole file */
    }
    if (r == SPKR_OK) r = spkr__decode_feed(&j, (const uint8_t *)data, size);
    return spkr__decode_end(&j, r, desc->keep_whole_frames, out, info);
}

SPKRDEF spkr_result spkr_decode_callback(spkr_read_fn read, void *user, const spkr_decode_desc *desc,
                                         spkr_stream *out, spkr_decode_info *info) {
    spkr__decode_job j;
    spkr_result r;
    uint8_t buf[65536];
    if (!out || !read) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__decode_begin(&j, desc);
    if (r != SPKR_OK) return r;
    while (r == SPKR_OK && !(j.full && j.user_limit)) {
        size_t got = read(user, buf, sizeof(buf));
        if (got == (size_t)-1 || got > sizeof(buf)) { r = SPKR_ERROR_IO; break; }
        if (got == 0) break;
        r = spkr__decode_feed(&j, buf, got);
    }
    return spkr__decode_end(&j, r, desc->keep_whole_frames, out, info);
}

/* --- writing ----------------------------------------------------------- */

static spkr_result spkr__encode_range(const spkr_stream *s, const spkr_format *format, int first, int *count, spkr_format *f, size_t *stored) {
    spkr_format want;
    spkr_result r;
    if (!s || !s->bits || !format || first < 0 || first > s->frames) return SPKR_ERROR_INVALID_ARGUMENT;
    want = *format;
    if (want.width == 0) want.width = s->width;
    if (want.height == 0) want.height = s->height;
    r = spkr__resolve_format(&want, f);
    if (r != SPKR_OK) return r;
    if (f->width != s->width || f->height != s->height) return SPKR_ERROR_INVALID_ARGUMENT;
    if (*count < 0 || *count > s->frames - first) *count = s->frames - first;
    return spkr_format_frame_bytes(f, stored);
}

SPKRDEF spkr_result spkr_encoded_size(const spkr_stream *s, const spkr_format *format, int first, int count, size_t *size) {
    spkr_format f;
    size_t stored;
    spkr_result r = spkr__encode_range(s, format, first, &count, &f, &stored);
    if (r != SPKR_OK) return r;
    if (!size) return SPKR_ERROR_INVALID_ARGUMENT;
    if (!spkr__mul_size(stored, (size_t)count, size)) return SPKR_ERROR_TOO_BIG;
    return SPKR_OK;
}

typedef struct spkr__mem_writer { uint8_t *p; size_t left; } spkr__mem_writer;
static size_t spkr__write_memory(void *user, const void *data, size_t size) {
    spkr__mem_writer *w = (spkr__mem_writer *)user;
    if (size > w->left) return 0;
    memcpy(w->p, data, size);
    w->p += size;
    w->left -= size;
    return size;
}

SPKRDEF spkr_result spkr_encode_callback(const spkr_stream *s, const spkr_format *format, int first, int count,
                                         spkr_write_fn write, void *user) {
    spkr_format f;
    size_t stored;
    uint8_t *buf;
    int t;
    spkr_result r = spkr__encode_range(s, format, first, &count, &f, &stored);
    if (r != SPKR_OK) return r;
    if (!write) return SPKR_ERROR_INVALID_ARGUMENT;
    buf = (uint8_t *)spkr__alloc(&s->allocator, stored + s->frame_bytes); /* stored frame + scratch */
    if (!buf) return SPKR_ERROR_OUT_OF_MEMORY;
    for (t = first; t < first + count && r == SPKR_OK; t++) {
        spkr__upright_to_stored(&f, s->bits + (size_t)t * s->frame_bytes, buf, buf + stored);
        if (write(user, buf, stored) != stored) r = SPKR_ERROR_IO;
    }
    spkr__free(&s->allocator, buf);
    return r;
}

SPKRDEF spkr_result spkr_encode_memory(const spkr_stream *s, const spkr_format *format, int first, int count,
                                       void *buf, size_t capacity) {
    size_t need;
    spkr__mem_writer w;
    spkr_result r = spkr_encoded_size(s, format, first, count, &need);
    if (r != SPKR_OK) return r;
    if (!buf || capacity < need) return SPKR_ERROR_INVALID_ARGUMENT;
    w.p = (uint8_t *)buf;
    w.left = capacity;
    return spkr_encode_callback(s, format, first, count, spkr__write_memory, &w);
}

#ifndef SPKR_NO_STDIO
static size_t spkr__read_file(void *user, void *buf, size_t size) {
    FILE *f = (FILE *)user;
    size_t got = fread(buf, 1, size, f);
    if (got == 0 && ferror(f)) return (size_t)-1;
    return got;
}
static size_t spkr__write_file(void *user, const void *data, size_t size) {
    return fwrite(data, 1, size, (FILE *)user);
}

SPKRDEF spkr_result spkr_decode_file(const char *path, const spkr_decode_desc *desc, spkr_stream *out, spkr_decode_info *info) {
    FILE *f;
    spkr_result r;
    if (!path) return SPKR_ERROR_INVALID_ARGUMENT;
    f = fopen(path, "rb");
    if (!f) return SPKR_ERROR_IO;
    r = spkr_decode_callback(spkr__read_file, f, desc, out, info);
    fclose(f);
    return r;
}

SPKRDEF spkr_result spkr_encode_file(const char *path, const spkr_stream *s, const spkr_format *format, int first, int count) {
    FILE *f;
    spkr_result r;
    char *tmp;
    size_t len, tmp_size;
    if (!path || !s) return SPKR_ERROR_INVALID_ARGUMENT;
    len = strlen(path);
    tmp_size = len + 5;
    tmp = (char *)spkr__alloc(&s->allocator, tmp_size);
    if (!tmp) return SPKR_ERROR_OUT_OF_MEMORY;
    memcpy(tmp, path, len);
    memcpy(tmp + len, ".tmp", 5);
    f = fopen(tmp, "wb");
    if (!f) { spkr__free(&s->allocator, tmp); return SPKR_ERROR_IO; }
    r = spkr_encode_callback(s, format, first, count, spkr__write_file, f);
    if (fclose(f) != 0 && r == SPKR_OK) r = SPKR_ERROR_IO;
    if (r == SPKR_OK && rename(tmp, path) != 0) r = SPKR_ERROR_IO;
    if (r != SPKR_OK) remove(tmp);
    spkr__free(&s->allocator, tmp);
    return r;
}
#endif /* SPKR_NO_STDIO */

/* ======================================================================== */
/* 3. Simulator: integrate-and-fire sensor over a moving scene               */
/* ======================================================================== */
/* Portable randomness: a counter-based hash (splitmix64 finaliser) of
   (seed, pixel, poll, draw), so every value depends only on its coordinates:
   the same seed gives the same stream on every platform and in any order.
   Only integer arithmetic and correctly rounded IEEE operations (+ - * / sqrt,
   ldexp) are used, never the platform's exp/log/rand. */

static uint64_t spkr__mix64(uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}
static uint64_t spkr__hash4(uint64_t seed, uint64_t a, uint64_t b, uint64_t c) {
    return spkr__mix64(spkr__mix64(spkr__mix64(seed ^ spkr__mix64(a)) ^ b) ^ c);
}
/* uniform in [0, 1) with 53 bits */
static double spkr__uniform(uint64_t h) { return (double)(h >> 11) * (1.0 / 9007199254740992.0); }
/* approximately standard normal: Irwin-Hall sum of 12 uniforms minus 6 (bounded to +-6) */
static double spkr__normal(uint64_t seed, uint64_t a, uint64_t b) {
    double s = 0.0;
    uint64_t i;
    for (i = 0; i < 12; i++) s += spkr__uniform(spkr__hash4(seed, a, b, 100u + i));
    return s - 6.0;
}
/* exp(x) for x <= 0 without libm: x = -k ln2 + r, r in (-ln2, 0], Taylor series
   of exp(r) to 1e-17, then an exact scaling by 2^-k. */
static double spkr__exp_nonpositive(double x) {
    const double ln2 = 0.69314718055994530942;
    double r, term = 1.0, sum = 1.0;
    int k, i;
    if (x < -700.0) return 0.0;
    k = (int)(-x / ln2);
    r = x + k * ln2;
    for (i = 1; i < 20; i++) { term *= r / i; sum += term; }
    return ldexp(sum, -k);
}
/* Poisson(mean) sample from the hash stream of one (pixel, poll): inversion
   for small means, rounded normal approximation (mean >= 64) otherwise. */
static uint32_t spkr__poisson(uint64_t seed, uint64_t pixel, uint64_t poll, double mean) {
    if (mean <= 0.0) return 0;
    if (mean < 64.0) {
        double u = spkr__uniform(spkr__hash4(seed, pixel, poll, 1u));
        double p = spkr__exp_nonpositive(-mean), cdf = p;
        uint32_t k = 0;
        while (u > cdf && k < 1000u) { k++; p *= mean / k; cdf += p; }
        return k;
    } else {
        double z = spkr__normal(seed ^ 0x5DEECE66Dull, pixel, poll);
        double k = mean + sqrt(mean) * z + 0.5;
        return k <= 0.0 ? 0u : (uint32_t)k;
    }
}

/* Bilinear sample of image at (x, y), coordinates clamped to the image
   (the scene's edge pixels extend outwards). */
static float spkr__sample_bilinear(const spkr_image *im, double x, double y) {
    int x0, y0, x1, y1;
    double fx, fy;
    const float *p = im->pixels;
    if (x < 0.0) x = 0.0;
    if (y < 0.0) y = 0.0;
    if (x > im->width - 1) x = im->width - 1;
    if (y > im->height - 1) y = im->height - 1;
    x0 = (int)x; y0 = (int)y;
    x1 = x0 + 1 < im->width ? x0 + 1 : x0;
    y1 = y0 + 1 < im->height ? y0 + 1 : y0;
    fx = x - x0; fy = y - y0;
    return (float)((1 - fy) * ((1 - fx) * p[(size_t)y0 * im->width + x0] + fx * p[(size_t)y0 * im->width + x1]) +
                   fy * ((1 - fx) * p[(size_t)y1 * im->width + x0] + fx * p[(size_t)y1 * im->width + x1]));
}

/* Pose of the scene at a poll: the path's, or constant motion times the poll. */
static spkr_pose spkr__pose_at(const spkr_sim_desc *d, int64_t poll) {
    spkr_pose p;
    double n = (double)poll;
    if (d->path) {
        p = d->path(d->path_user, poll);
        /* a path that returns NaN or Inf would poison every sample: hold the scene still */
        if (!(fabs(p.dx) < 1e9 && fabs(p.dy) < 1e9 && fabs(p.angle) < 1e9 && fabs(p.scale) < 1e9)) {
            p.dx = p.dy = p.angle = 0.0;
            p.scale = 1.0;
        }
        return p;
    }
    p.dx = d->motion.vx * n;
    p.dy = d->motion.vy * n;
    p.angle = d->motion.rotation * n;
    p.scale = 1.0 + d->motion.zoom * n;
    return p;
}

/* Scene gray levels seen by the sensor at poll n (the ground truth). */
static void spkr__scene_at(const spkr_sim_desc *d, int width, int height, int64_t poll, float *out) {
    spkr_pose pose = spkr__pose_at(d, poll);
    double scale = pose.scale, ca = cos(pose.angle), sa = sin(pose.angle);
    double csx = (width - 1) * 0.5, csy = (height - 1) * 0.5;
    double dx = pose.dx, dy = pose.dy;
    int ppi = d->polls_per_image > 0 ? d->polls_per_image : 1;
    int64_t seg = poll < 0 ? 0 : poll / ppi;
    double frac = poll < 0 ? 0.0 : (double)(poll - seg * ppi) / ppi;
    const spkr_image *a, *b;
    int x, y;
    if (seg >= d->image_count - 1) { seg = d->image_count - 1; frac = 0.0; }
    a = &d->images[seg];
    b = frac > 0.0 ? &d->images[seg + 1] : a;
    if (scale < 1e-3) scale = 1e-3; /* a zoom that shrinks the scene to nothing: keep the map invertible */
    for (y = 0; y < height; y++) {
        for (x = 0; x < width; x++) {
            /* undo the move, the rotation (counter-clockwise as seen: right turns to up) and the scale */
            double px = x - csx - dx, py = y - csy - dy;
            double qx = (ca * px - sa * py) / scale, qy = (sa * px + ca * py) / scale;
            float va = spkr__sample_bilinear(a, qx + (a->width - 1) * 0.5, qy + (a->height - 1) * 0.5);
            float g = va;
            if (b != a) {
                float vb = spkr__sample_bilinear(b, qx + (b->width - 1) * 0.5, qy + (b->height - 1) * 0.5);
                g = (float)((1.0 - frac) * va + frac * vb);
            }
            out[(size_t)y * width + x] = g < 0.0f ? 0.0f : (g > 255.0f ? 255.0f : g);
        }
    }
}

static spkr_result spkr__sim_check(const spkr_sim_desc *d, spkr_sim_desc *out, int *w, int *h) {
    int i;
    spkr_result r;
    if (!d || !d->images || d->image_count <= 0) return SPKR_ERROR_INVALID_ARGUMENT;
    for (i = 0; i < d->image_count; i++) {
        const spkr_image *im = &d->images[i];
        if (!im->pixels) return SPKR_ERROR_INVALID_ARGUMENT;
        r = spkr__check_size(im->width, im->height);
        if (r != SPKR_OK) return r;
    }
    *out = *d;
    *w = d->width > 0 ? d->width : d->images[0].width;
    *h = d->height > 0 ? d->height : d->images[0].height;
    if (d->width < 0 || d->height < 0) return SPKR_ERROR_BAD_DIMENSIONS;
    r = spkr__check_size(*w, *h);
    if (r != SPKR_OK) return r;
    if (out->rate == 0.0f) out->rate = 0.6f;
    /* finite, non-negative parameters only: NaN would poison every charge */
    if (!(out->rate > 0.0f && out->rate <= 1.0f) || !(out->photons >= 0.0f && out->photons <= 1e6f) ||
        !(out->dark >= 0.0f && out->dark <= 1.0f) || !(out->gain_spread >= 0.0f && out->gain_spread <= 1.0f) ||
        !(out->threshold_spread >= 0.0f && out->threshold_spread <= 0.5f) ||
        !(out->hot_fraction >= 0.0f && out->hot_fraction <= 1.0f) || out->polls_per_image < 0)
        return SPKR_ERROR_INVALID_ARGUMENT;
    if (!(fabs(out->motion.vx) < 1e6 && fabs(out->motion.vy) < 1e6 && fabs(out->motion.rotation) < 1e3 &&
          fabs(out->motion.zoom) < 1e3))
        return SPKR_ERROR_INVALID_ARGUMENT;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_sim_init(spkr_sim *sim, const spkr_sim_desc *desc) {
    spkr_sim s;
    spkr_result r;
    size_t n, k;
    const spkr_allocator *al;
    if (!sim) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&s, 0, sizeof(s));
    r = spkr__sim_check(desc, &s.desc, &s.width, &s.height);
    if (r != SPKR_OK) return r;
    al = &s.desc.allocator;
    n = (size_t)s.width * (size_t)s.height;
    s.charge = (uint32_t *)spkr__calloc(al, n, sizeof(uint32_t));
    s.threshold = (uint32_t *)spkr__calloc(al, n, sizeof(uint32_t));
    s.gain = (float *)spkr__calloc(al, n, sizeof(float));
    s.hot = (uint8_t *)spkr__calloc(al, n, 1);
    s.light = (float *)spkr__calloc(al, n, sizeof(float));
    if (!s.charge || !s.threshold || !s.gain || !s.hot || !s.light) {
        spkr_sim_free(&s);
        return SPKR_ERROR_OUT_OF_MEMORY;
    }
    for (k = 0; k < n; k++) {
        uint64_t seed = s.desc.seed;
        double th = 1.0 + s.desc.threshold_spread * spkr__normal(seed, k, (uint64_t)-1);
        double g = 1.0 + s.desc.gain_spread * spkr__normal(seed, k, (uint64_t)-2);
        if (th < 0.25) th = 0.25; /* spreads above 12% could give tiny thresholds: keep 1/4 of nominal */
        if (g < 0.0) g = 0.0;     /* a gain cannot be negative */
        s.threshold[k] = (uint32_t)(th * SPKR_SIM_ONE + 0.5);
        s.gain[k] = (float)g;
        /* initial charge uniform in [0, threshold) */
        s.charge[k] = (uint32_t)(spkr__uniform(spkr__hash4(seed, k, (uint64_t)-3, 0)) * s.threshold[k]);
        s.hot[k] = s.desc.hot_fraction > 0.0f && spkr__uniform(spkr__hash4(seed, k, (uint64_t)-4, 0)) < s.desc.hot_fraction;
    }
    *sim = s;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_sim_step(spkr_sim *sim, uint8_t *frame_bits) {
    size_t n, k;
    const spkr_sim_desc *d;
    double unit, photons;
    if (!sim || !sim->charge || !frame_bits) return SPKR_ERROR_INVALID_ARGUMENT;
    d = &sim->desc;
    n = (size_t)sim->width * (size_t)sim->height;
    spkr__scene_at(d, sim->width, sim->height, sim->poll, sim->light);
    memset(frame_bits, 0, (n + 7u) / 8u);
    photons = d->photons;
    unit = photons > 0.0 ? SPKR_SIM_ONE / photons : 0.0; /* charge of one photon */
    for (k = 0; k < n; k++) {
        /* expected charge this poll, in thresholds: photo-current plus dark current */
        double mean = d->rate * sim->gain[k] * (sim->light[k] / 255.0) + d->dark;
        uint64_t add;
        if (photons > 0.0) add = (uint64_t)(spkr__poisson(d->seed, k, (uint64_t)sim->poll, mean * photons) * unit + 0.5);
        else add = (uint64_t)(mean * SPKR_SIM_ONE + 0.5);
        add += sim->charge[k];
        if (sim->hot[k] || add >= sim->threshold[k]) {
            frame_bits[k >> 3] = (uint8_t)(frame_bits[k >> 3] | (1u << (k & 7)));
            if (add >= sim->threshold[k]) add -= sim->threshold[k]; /* keep the residual charge */
        }
        /* one spike per poll at most: the flag is binary, so a pixel brighter
           than one threshold per poll saturates (charge capped below threshold) */
        if (add >= sim->threshold[k]) add = sim->threshold[k] - 1u;
        sim->charge[k] = (uint32_t)add;
    }
    sim->poll++;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_sim_ground_truth(const spkr_sim *sim, int64_t poll, float *gray) {
    if (!sim || !sim->charge || !gray) return SPKR_ERROR_INVALID_ARGUMENT;
    spkr__scene_at(&sim->desc, sim->width, sim->height, poll, gray);
    return SPKR_OK;
}

SPKRDEF void spkr_sim_free(spkr_sim *sim) {
    const spkr_allocator *al;
    if (!sim) return;
    al = &sim->desc.allocator;
    spkr__free(al, sim->charge);
    spkr__free(al, sim->threshold);
    spkr__free(al, sim->gain);
    spkr__free(al, sim->hot);
    spkr__free(al, sim->light);
    sim->charge = sim->threshold = NULL;
    sim->gain = sim->light = NULL;
    sim->hot = NULL;
}

SPKRDEF void spkr_sim_test_scene(int width, int height, float *gray) {
    int x, y;
    double sx, sy;
    if (!gray || width <= 0 || height <= 0) return;
    sx = 1.0 / width;
    sy = 1.0 / height;
    for (y = 0; y < height; y++) {
        for (x = 0; x < width; x++) {
            double u = x * sx, v = y * sy, g;
            double cx = u - 0.72, cy = (v - 0.35) * height * sx, rr = sqrt(cx * cx + cy * cy);
            /* background: diagonal gradient plus a fine deterministic texture */
            g = 60.0 + 110.0 * (0.6 * u + 0.4 * v);
            g += 14.0 * ((spkr__mix64((uint64_t)(x / 2) * 7919u + (uint64_t)(y / 2) * 104729u) >> 40) / 16777216.0 - 0.5);
            /* rings, upper right */
            if (rr < 0.2) g = 128.0 + 90.0 * cos(rr * 80.0);
            /* bars of rising frequency, bottom strip */
            if (v > 0.78) g = 128.0 + 100.0 * (sin(u * u * 180.0) > 0 ? 1.0 : -1.0) * (v > 0.89 ? 0.5 : 1.0);
            /* the F: a vertical stroke, a top bar and a shorter middle bar */
            if ((u > 0.10 && u < 0.16 && v > 0.12 && v < 0.70) || (u > 0.10 && u < 0.40 && v > 0.12 && v < 0.22) ||
                (u > 0.10 && u < 0.30 && v > 0.37 && v < 0.46))
                g = 230.0;
            gray[(size_t)y * width + x] = (float)(g < 16.0 ? 16.0 : (g > 240.0 ? 240.0 : g));
        }
    }
}

SPKRDEF spkr_result spkr_simulate(const spkr_sim_desc *desc, int frames, spkr_stream *out) {
    spkr_sim sim;
    spkr_stream s;
    spkr_result r;
    int t;
    if (!out || frames < 0) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr_sim_init(&sim, desc);
    if (r != SPKR_OK) return r;
    memset(&s, 0, sizeof(s)); /* a failed init must not leave s.bits for spkr_stream_free to free */
    r = spkr_stream_init(&s, sim.width, sim.height, &sim.desc.allocator);
    if (r == SPKR_OK) r = spkr_stream_reserve(&s, frames);
    for (t = 0; t < frames && r == SPKR_OK; t++) {
        r = spkr_sim_step(&sim, s.bits + (size_t)t * s.frame_bytes);
        if (r == SPKR_OK) s.frames++;
    }
    spkr_sim_free(&sim);
    if (r != SPKR_OK) { spkr_stream_free(&s); return r; }
    *out = s;
    return SPKR_OK;
}

/* ======================================================================== */
/* 4. Light inference: TFI, multi-cycle TFI, TFP, gray conversion           */
/* ======================================================================== */
/* Turns spikes around one poll into light in spikes per poll, pixel by pixel,
   without looking at neighbours or motion: the preliminary estimates that the
   temporal filters refine, and the baselines they are measured against. */

static spkr_result spkr__check_poll(const spkr_stream *s, int t, const void *out) {
    if (!s || !s->bits || !out) return SPKR_ERROR_INVALID_ARGUMENT;
    if (t < 0 || t >= s->frames) return SPKR_ERROR_OUT_OF_RANGE;
    return SPKR_OK;
}

/* 64 pixels i..i+63 (i a multiple of 8) at one poll as a 64-bit word (bit j
   = pixel i + j), from the nby <= 8 bytes that hold them. */
static uint64_t spkr__tfi_word(const uint8_t *p, int nby) {
    uint64_t v = 0;
    int b;
    if (nby == 8)
        return (uint64_t)p[0] | (uint64_t)p[1] << 8 | (uint64_t)p[2] << 16 | (uint64_t)p[3] << 24 |
               (uint64_t)p[4] << 32 | (uint64_t)p[5] << 40 | (uint64_t)p[6] << 48 | (uint64_t)p[7] << 56;
    for (b = 0; b < nby; b++) v |= (uint64_t)p[b] << (8 * b);
    return v;
}
/* Index of the single set bit of x (a power of two): de Bruijn multiplication. */
static int spkr__bit_index(uint64_t x) {
    static const unsigned char idx[64] = {
        0, 1, 48, 2, 57, 49, 28, 3, 61, 58, 50, 42, 38, 29, 17, 4, 62, 55, 59, 36, 53, 51, 43, 22, 45, 39, 33, 30, 24, 18, 12, 5,
        63, 47, 56, 27, 60, 41, 37, 16, 54, 35, 52, 21, 44, 32, 23, 11, 46, 26, 40, 15, 34, 20, 31, 10, 25, 14, 19, 9, 13, 8, 7, 6};
    return idx[(x * 0x03F79D71B4CB0A89ull) >> 58];
}

SPKRDEF spkr_result spkr_tfp(const spkr_stream *s, int t, int window, float *rate) {
    size_t n, k;
    int t0, t1, tt;
    float inv;
    spkr_result r = spkr__check_poll(s, t, rate);
    if (r != SPKR_OK) return r;
    if (window < 0 || window > 65535) return SPKR_ERROR_INVALID_ARGUMENT;
    if (window == 0) window = 41;
    n = (size_t)s->width * (size_t)s->height;
    t0 = spkr__clampi(t - window / 2, 0, s->frames);
    t1 = spkr__clampi(t - window / 2 + window, 0, s->frames);
    memset(rate, 0, n * sizeof(float));
    for (tt = t0; tt < t1; tt++) { /* counts (exact in float), visiting only the spikes */
        const uint8_t *f = s->bits + (size_t)tt * s->frame_bytes;
        for (k = 0; k < n; k += 64) {
            size_t lim = n - k < 64 ? n - k : 64;
            uint64_t v = spkr__tfi_word(f + (k >> 3), (int)((lim + 7) >> 3));
            if (lim < 64) v &= ((uint64_t)1 << lim) - 1u; /* bits past the last pixel */
            while (v) {
                uint64_t low = v & (~v + 1u);
                rate[k + (size_t)spkr__bit_index(low)] += 1.0f;
                v ^= low;
            }
        }
    }
    inv = 1.0f / (float)(t1 - t0); /* t1 > t0: t is inside the stream and window >= 1 */
    for (k = 0; k < n; k++) rate[k] *= inv;
    return SPKR_OK;
}

/* ---- TFI over a range of polls (spkr_tfi is the range of one poll) ------
   Per pixel, the rate at t needs the nearest R = min(m, search) spikes before
   t (inside [t - search, t - 1]) and the nearest R at or after t (inside
   [t, t + search - 1]); a window of search polls cannot hold more. For a
   range [t0, t1] and a chunk of pixels:
     forward:  a register per pixel holds its nearest spikes before t, nearest
               first: filled at t0 by scanning back from t0 - 1 (8 pixels at a
               time, stopping once all 8 have R), then advanced one poll at a
               time (a spike at t shifts the register and becomes entry 0). At
               each t it gives how many lie in the window (b), the farthest of
               those (F) and the nearest (P1), recorded per output poll;
     backward: the same for the spikes at or after t, filled at t1 by scanning
               forward, then moved back to t0: count a, farthest L, nearest N1;
               and the two sides combine into the rate:
       c = a + b >= 2:  (c - 1) / (last - first), first = b ? F : N1,
                        last = a ? L : P1            (c = 2m: eq. 9)
       c == 1:          1 / (2 search);   c == 0:  0.
   Pixels go in chunks of whole bytes and output polls in runs, so the scratch
   stays near SPKR__TFI_BUDGET bytes whatever the stream; the inner loops run
   over the pixels of a chunk, reading each frame's bytes in order. */
#define SPKR__TFI_BUDGET (1 << 20) /* scratch bytes aimed at (L2-sized) */
#define SPKR__TFI_RUN 256          /* most output polls per sweep */
#define SPKR__TFI_PAST (-(1 << 30))  /* "no spike" before: below every t - search (>= -65535) */
#define SPKR__TFI_FUTURE (1 << 30)   /* "no spike" after: above every t + search - 1 */

/* Fills the registers (R rows of cap ints, for npix pixels) with the first R
   spikes of each pixel met scanning polls q0, q0 + dir, ... for `steps`
   polls (the nearest first); rows not reached hold `none`. Scans 64 pixels at
   a time and stops as soon as all of them have R. */
static void spkr__tfi_fill(int *reg, int R, size_t cap, const uint8_t *bits, size_t fb, int npix, int q0, int steps,
                           int dir, int none) {
    int i, r, st;
    int cnt[64]; /* spikes found per pixel of the word */
    for (r = 0; r < R; r++) for (i = 0; i < npix; i++) reg[(size_t)r * cap + (size_t)i] = none;
    for (i = 0; i < npix; i += 64) {
        int lim = npix - i < 64 ? npix - i : 64, nby = (lim + 7) >> 3, q = q0;
        uint64_t pending = lim == 64 ? ~(uint64_t)0 : (((uint64_t)1 << lim) - 1u); /* pixels that want spikes */
        const uint8_t *col = bits + (i >> 3);
        int *row = reg + i;
        memset(cnt, 0, sizeof(cnt));
        for (st = 0; st < steps && pending; st++, q += dir) {
            uint64_t v = spkr__tfi_word(col + (size_t)q * fb, nby) & pending;
            while (v) {
                uint64_t low = v & (~v + 1u);
                int j = spkr__bit_index(low);
                v ^= low;
                row[(size_t)cnt[j] * cap + (size_t)j] = q;
                if (++cnt[j] == R) pending ^= low;
            }
        }
    }
}

/* Advances the registers by one poll q (the chunk's bytes f): a pixel that
   fired shifts its register outwards and takes q as entry 0. */
static void spkr__tfi_push(int *reg, int R, size_t cap, const uint8_t *f, int npix, int q) {
    int i, r;
    for (i = 0; i < npix; i += 64) {
        int lim = npix - i < 64 ? npix - i : 64;
        uint64_t v = spkr__tfi_word(f + (i >> 3), (lim + 7) >> 3);
        if (lim < 64) v &= ((uint64_t)1 << lim) - 1u; /* bits past the last pixel */
        while (v) {
            uint64_t low = v & (~v + 1u);
            size_t z = (size_t)(i + spkr__bit_index(low));
            v ^= low;
            for (r = R - 1; r > 0; r--) reg[(size_t)r * cap + z] = reg[(size_t)(r - 1) * cap + z];
            reg[z] = q;
        }
    }
}

/* How many register entries lie within [lo, hi] (entries are sorted from the
   nearest outwards, so those inside come first) and the farthest of them,
   into cnt[] and far[] for the npix pixels. */
static void spkr__tfi_window(const int *reg, int R, size_t cap, int npix, int lo, int hi, int *cnt, int *far) {
    int i, r;
    for (i = 0; i < npix; i++) { /* entry 0 */
        int in = reg[i] >= lo && reg[i] <= hi;
        cnt[i] = in;
        far[i] = in ? reg[i] : 0;
    }
    for (r = 1; r < R; r++) {
        const int *e = reg + r * cap;
        for (i = 0; i < npix; i++) {
            int in = e[i] >= lo && e[i] <= hi;
            cnt[i] += in;
            far[i] = in ? e[i] : far[i];
        }
    }
}

/* One run: output polls [t0, t0 + count) of the pixels [k0, k0 + npix). */
static void spkr__tfi_run(const spkr_stream *s, int t0, int count, int R, int search, size_t k0, int npix, size_t cap,
                          int *scratch, float *rate) {
    size_t n = (size_t)s->width * (size_t)s->height, fb = s->frame_bytes, o;
    int *reg = scratch, *sb = reg + (size_t)R * cap, *sf = sb + (size_t)count * cap, *sp = sf + (size_t)count * cap;
    int *a = sp + (size_t)count * cap, *lst = a + cap;
    const uint8_t *bits = s->bits + (k0 >> 3);
    int q, i, t1 = t0 + count - 1;
    int qlo = t0 - search < 0 ? 0 : t0 - search;                              /* earliest poll read */
    int qhi = t1 + search - 1 >= s->frames ? s->frames - 1 : t1 + search - 1; /* latest poll read */
    float one = 1.0f / (float)(2 * search); /* a single spike in the window: the longest interval */
    /* forward: the spikes before each output poll */
    spkr__tfi_fill(reg, R, cap, bits, fb, npix, t0 - 1, t0 - qlo, -1, SPKR__TFI_PAST);
    for (q = t0; q <= t1; q++) {
        o = (size_t)(q - t0) * cap;
        if (q > t0) spkr__tfi_push(reg, R, cap, bits + (size_t)(q - 1) * fb, npix, q - 1);
        spkr__tfi_window(reg, R, cap, npix, q - search, q - 1, sb + o, sf + o);
        for (i = 0; i < npix; i++) sp[o + (size_t)i] = reg[i];
    }
    /* backward: the spikes at or after each output poll, and the rate */
    spkr__tfi_fill(reg, R, cap, bits, fb, npix, t1, qhi - t1 + 1, 1, SPKR__TFI_FUTURE);
    for (q = t1; q >= t0; q--) {
        float *out = rate + (size_t)(q - t0) * n + k0;
        o = (size_t)(q - t0) * cap;
        if (q < t1) spkr__tfi_push(reg, R, cap, bits + (size_t)q * fb, npix, q);
        spkr__tfi_window(reg, R, cap, npix, q, q + search - 1, a, lst);
        for (i = 0; i < npix; i++) {
            int b = sb[o + (size_t)i], c = a[i] + b;
            int first = b > 0 ? sf[o + (size_t)i] : reg[i];  /* nearest spike at or after t when none before */
            int last = a[i] > 0 ? lst[i] : sp[o + (size_t)i]; /* nearest spike before t when none after */
            /* c >= 2: first < last are two distinct spikes; otherwise the
               placeholder 1 keeps the unused quotient finite */
            int d = c >= 2 ? last - first : 1;
            float v = (float)(c - 1) / (float)d;
            out[i] = c >= 2 ? v : (c == 1 ? one : 0.0f);
        }
    }
}

SPKRDEF spkr_result spkr_tfi_range(const spkr_stream *s, int t0, int count, int m, int search, float *rate) {
    size_t n, cap, per, ints, k0;
    int R, run, t;
    int *scratch;
    spkr_result r = spkr__check_poll(s, t0, rate);
    if (r != SPKR_OK) return r;
    if (count < 1 || m < 0 || search < 0 || m > 65535 || search > 65535) return SPKR_ERROR_INVALID_ARGUMENT;
    if (count > s->frames - t0) return SPKR_ERROR_OUT_OF_RANGE;
    if (m == 0) m = 1;
    if (search == 0) search = 40;
    n = (size_t)s->width * (size_t)s->height;
    R = m < search ? m : search;
    run = count < SPKR__TFI_RUN ? count : SPKR__TFI_RUN;
    /* ints per pixel of a chunk: the register (R), b / F / P1 per output poll, a and L */
    per = (size_t)R + 3u * (size_t)run + 2u;
    cap = (size_t)SPKR__TFI_BUDGET / sizeof(int) / per;
    cap = cap < 8 ? 8 : cap & ~(size_t)7; /* whole bytes of every frame */
    if (cap > ((n + 7) & ~(size_t)7)) cap = (n + 7) & ~(size_t)7;
    if (!spkr__mul_size(per, cap, &ints)) return SPKR_ERROR_TOO_BIG;
    scratch = ints <= SIZE_MAX / sizeof(int) ? (int *)spkr__alloc(&s->allocator, ints * sizeof(int)) : NULL;
    if (!scratch) return SPKR_ERROR_OUT_OF_MEMORY;
    for (k0 = 0; k0 < n; k0 += cap) {
        int npix = n - k0 < cap ? (int)(n - k0) : (int)cap;
        for (t = t0; t < t0 + count; t += run) {
            int c = t0 + count - t < run ? t0 + count - t : run;
            spkr__tfi_run(s, t, c, R, search, k0, npix, cap, scratch, rate + (size_t)(t - t0) * n);
        }
    }
    spkr__free(&s->allocator, scratch);
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_tfi(const spkr_stream *s, int t, int m, int search, float *rate) {
    return spkr_tfi_range(s, t, 1, m, search, rate);
}

SPKRDEF void spkr_rate_to_gray(const float *rate, size_t n, float white_rate, uint8_t *gray) {
    size_t k;
    /* a zero, negative or NaN white rate would divide by nothing: fall back to 1 spike per poll */
    float scale = 255.0f / (white_rate > 1e-6f ? white_rate : 1.0f);
    for (k = 0; k < n; k++) {
        float g = rate[k] * scale + 0.5f;
        gray[k] = (uint8_t)(g >= 255.0f ? 255 : (g > 0.0f ? (int)g : 0)); /* NaN compares false: 0 */
    }
}

SPKRDEF float spkr_auto_white_rate(const spkr_stream *s) {
    size_t n, k, hist_total = 0, target, acc = 0;
    uint32_t *count, hot_limit;
    uint32_t hist[1025];
    int t, b;
    if (!s || !s->bits || s->frames <= 0) return 1e-6f;
    n = (size_t)s->width * (size_t)s->height;
    count = (uint32_t *)spkr__calloc(&s->allocator, n, sizeof(uint32_t));
    if (!count) return 1.0f; /* no memory for the statistics: assume the full scale */
    for (t = 0; t < s->frames; t++) {
        const uint8_t *f = s->bits + (size_t)t * s->frame_bytes;
        for (k = 0; k < n; k++) count[k] += (uint32_t)((f[k >> 3] >> (k & 7)) & 1);
    }
    /* histogram of per-pixel rates in 1/1024 steps; hot pixels left out */
    memset(hist, 0, sizeof(hist));
    hot_limit = (uint32_t)(0.95 * s->frames);
    for (k = 0; k < n; k++) {
        if (s->frames >= 20 && count[k] > hot_limit) continue;
        hist[(size_t)((double)count[k] / s->frames * 1024.0)]++;
        hist_total++;
    }
    spkr__free(&s->allocator, count);
    if (hist_total == 0) return 1.0f; /* every pixel hot */
    target = (size_t)(0.995 * (double)hist_total);
    for (b = 0; b <= 1024; b++) {
        acc += hist[b];
        if (acc > target) break;
    }
    /* the top bin holds only pixels firing at every poll: its upper edge
       would be 1025/1024, more than one spike per poll, so report 1 */
    if (b > 1023) b = 1023;
    return (float)(b + 1) / 1024.0f;
}

/* ======================================================================== */
/* 5. Optical flow                                                          */
/* ======================================================================== */
/* Dense variational flow (robust data and smoothness terms, coarse to fine,
   warping with a relinearised increment, red-black SOR), the bilinear warp,
   .flo files and the colour wheel. docs/flow.md explains the choices.

   Numerical guards of this section (units, reason):
   - SPKR__FLOW_IMG_CLAMP: input gray levels are clamped to +-1e6 and NaN
     becomes 0, so squares of gradients (<= ~1e13) stay far from FLT_MAX.
   - SPKR__FLOW_EPS_REG (1e-6 px^-2): Tikhonov pull towards the flow of the
     current warp; keeps every SOR diagonal > 0 where there is no data and no
     neighbour (1x1 images, out-of-frame pixels of a 1-pixel-wide image).
   - data_epsilon >= 1e-4 px, smooth_epsilon >= 1e-5 px/px: bound the lagged
     Charbonnier weights 1/sqrt(s^2+eps^2) by 1e4 / 1e5 (no division by 0).
   - zeta^2 + 1e-6 (gray levels/px)^2 in the normalisation: no division by
     zero on flat images even with zeta = tiny.
   - SPKR__FLOW_MAX_DISP: flow values are clamped to +-(2 * larger side + 16)
     px after each warp: a diverging or absurd warm start cannot overflow, and
     no true motion between two frames of the image can be larger. */

#define SPKR__FLOW_MAX_LEVELS 16
#define SPKR__FLOW_IMG_CLAMP 1e6f
#define SPKR__FLOW_EPS_REG 1e-6f
#ifndef SPKR__FLOW_OMEGA
#define SPKR__FLOW_OMEGA 1.95f       /* SOR over-relaxation (1 = Gauss-Seidel, < 2 for convergence) */
#endif
#ifndef SPKR__FLOW_ITER_GROWTH
#define SPKR__FLOW_ITER_GROWTH 3     /* sweeps double per coarser level, at most 2^3 times */
#endif
#ifndef SPKR__FLOW_RELIN
#define SPKR__FLOW_RELIN 5           /* SOR sweeps between updates of the lagged weights */
#endif

struct spkr__flow_ws {
    spkr_allocator allocator;
    int nlev;                                  /* levels with storage */
    int w[SPKR__FLOW_MAX_LEVELS], h[SPKR__FLOW_MAX_LEVELS];
    float *pyr[2][3][SPKR__FLOW_MAX_LEVELS];   /* [slot][image, d/dx, d/dy][level] */
    /* full-size working arrays (coarser levels use their first w*h entries) */
    float *u, *v, *uc, *vc, *u0, *v0, *nx, *ny, *nt, *a12, *c1, *c2, *d1, *d2, *wx, *wy, *t0, *t1, *ub, *vb;
    int ref_ready;                             /* slot 0 holds a reference pyramid */
    int ref_levels, ref_finest;
    float ref_presmooth;
    void *block;
};

typedef struct spkr__flow_params {
    int levels, warps, iters, finest, fb, use_initial;
    float alpha, presmooth, zeta, eps_d, eps_s;
} spkr__flow_params;

static int spkr__flow_finite(float x) { return x == x && x - x == 0.0f; }

static int spkr__flow_auto_levels(const struct spkr__flow_ws *W) {
    int l = 1;
    while (l < 6 && l < W->nlev && (W->w[l] < W->h[l] ? W->w[l] : W->h[l]) >= 16) l++;
    return l;
}

static spkr_result spkr__flow_resolve(const struct spkr__flow_ws *W, const spkr_flow_desc *d, spkr__flow_params *p) {
    if (!d) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d->levels < 0 || d->warps < 0 || d->warps > 1000 || d->iterations < 0 || d->iterations > 100000 ||
        d->finest_level < -1)
        return SPKR_ERROR_INVALID_ARGUMENT;
    if (!(d->smoothness >= 0 && d->smoothness <= 1e6f) || !(d->presmooth <= 10.0f) || !(d->zeta >= 0 && d->zeta <= 1e6f) ||
        !(d->data_epsilon >= 0 && d->data_epsilon <= 1e6f) || !(d->smooth_epsilon >= 0 && d->smooth_epsilon <= 1e6f))
        return SPKR_ERROR_INVALID_ARGUMENT;
    p->levels = d->levels ? d->levels : spkr__flow_auto_levels(W);
    if (p->levels > W->nlev) p->levels = W->nlev;
    p->finest = d->finest_level > 0 ? d->finest_level : 0;
    if (d->finest_level == 0 && (W->w[0] < W->h[0] ? W->w[0] : W->h[0]) >= 64) p->finest = 1;
    if (p->finest > p->levels - 1) p->finest = p->levels - 1;
    p->warps = d->warps ? d->warps : 1;
    p->iters = d->iterations ? d->iterations : 20;
    p->alpha = d->smoothness > 0 ? d->smoothness : 3.0f;
    p->presmooth = d->presmooth == 0 ? 0.8f : d->presmooth;
    p->zeta = d->zeta > 0 ? d->zeta : 3.0f;
    p->eps_d = d->data_epsilon > 0 ? d->data_epsilon : 0.05f;
    if (p->eps_d < 1e-4f) p->eps_d = 1e-4f;   /* px: bounds the data weight by 1e4 */
    p->eps_s = d->smooth_epsilon > 0 ? d->smooth_epsilon : 0.02f;
    if (p->eps_s < 1e-5f) p->eps_s = 1e-5f;   /* px/px: bounds the smoothness weight by 1e5 */
    p->fb = d->confidence_fb != 0;
    p->use_initial = d->use_initial != 0;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_flow_workspace_init(spkr_flow_workspace *ws, int width, int height, const spkr_allocator *allocator) {
    struct spkr__flow_ws *W;
    spkr_allocator al;
    size_t n, total = 0, off = 0;
    int l, s, c, k;
    float **work;
    spkr_result r;
    if (!ws) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__check_size(width, height);
    if (r != SPKR_OK) return r;
    memset(&al, 0, sizeof(al));
    if (allocator) al = *allocator;
    W = (struct spkr__flow_ws *)spkr__calloc(&al, 1, sizeof(*W));
    if (!W) return SPKR_ERROR_OUT_OF_MEMORY;
    W->allocator = al;
    W->w[0] = width;
    W->h[0] = height;
    W->nlev = 1;
    while (W->nlev < SPKR__FLOW_MAX_LEVELS && (W->w[W->nlev - 1] > 1 || W->h[W->nlev - 1] > 1)) {
        W->w[W->nlev] = (W->w[W->nlev - 1] + 1) / 2;
        W->h[W->nlev] = (W->h[W->nlev - 1] + 1) / 2;
        W->nlev++;
    }
    n = (size_t)width * (size_t)height; /* <= SPKR_MAX_PIXELS: the sums below cannot overflow */
    for (l = 0; l < W->nlev; l++) total += 6u * (size_t)W->w[l] * (size_t)W->h[l];
    total += 20u * n;
    W->block = spkr__alloc(&al, total * sizeof(float));
    if (!W->block) { spkr__free(&al, W); return SPKR_ERROR_OUT_OF_MEMORY; }
    for (l = 0; l < W->nlev; l++)
        for (s = 0; s < 2; s++)
            for (c = 0; c < 3; c++) {
                W->pyr[s][c][l] = (float *)W->block + off;
                off += (size_t)W->w[l] * (size_t)W->h[l];
            }
    work = &W->u;
    for (k = 0; k < 20; k++) { work[k] = (float *)W->block + off; off += n; } /* the 20 pointers u..vb in order */
    ws->width = width;
    ws->height = height;
    ws->impl = W;
    return SPKR_OK;
}

SPKRDEF void spkr_flow_workspace_free(spkr_flow_workspace *ws) {
    spkr_allocator al;
    if (!ws || !ws->impl) return;
    al = ws->impl->allocator;
    spkr__free(&al, ws->impl->block);
    spkr__free(&al, ws->impl);
    ws->impl = NULL;
}

/* Separable Gaussian blur with clamped borders; tmp holds w*h floats. src may equal dst. */
static void spkr__flow_blur(const float *src, float *dst, float *tmp, int w, int h, float sigma) {
    float k[65], sum = 0;
    int R = (int)ceilf(3.0f * sigma), i, x, y;
    if (R > 32) R = 32;
    if (R < 1) { if (src != dst) memcpy(dst, src, sizeof(float) * (size_t)w * (size_t)h); return; }
    for (i = -R; i <= R; i++) { k[i + R] = expf(-0.5f * (float)(i * i) / (sigma * sigma)); sum += k[i + R]; }
    for (i = 0; i <= 2 * R; i++) k[i] /= sum;
    for (y = 0; y < h; y++) {
        const float *s = src + (size_t)y * w;
        float *t = tmp + (size_t)y * w;
        for (x = 0; x < w; x++) {
            float acc = 0;
            if (x >= R && x < w - R) for (i = -R; i <= R; i++) acc += k[i + R] * s[x + i];
            else for (i = -R; i <= R; i++) acc += k[i + R] * s[spkr__clampi(x + i, 0, w - 1)];
            t[x] = acc;
        }
    }
    for (y = 0; y < h; y++) {
        float *d = dst + (size_t)y * w;
        for (x = 0; x < w; x++) d[x] = 0;
        for (i = -R; i <= R; i++) {
            const float *t = tmp + (size_t)spkr__clampi(y + i, 0, h - 1) * w;
            float kk = k[i + R];
            for (x = 0; x < w; x++) d[x] += kk * t[x];
        }
    }
}

/* 2x2 mean (clamped at odd borders) times scale: coarse pixel X covers fine 2X, 2X+1. */
static void spkr__flow_down2(const float *src, int sw, int sh, float *dst, int dw, int dh, float scale) {
    int x, y;
    for (y = 0; y < dh; y++) {
        const float *r0 = src + (size_t)(2 * y) * sw, *r1 = src + (size_t)(2 * y + 1 < sh ? 2 * y + 1 : sh - 1) * sw;
        for (x = 0; x < dw; x++) {
            int x0 = 2 * x, x1 = 2 * x + 1 < sw ? 2 * x + 1 : sw - 1;
            dst[(size_t)y * dw + x] = 0.25f * scale * (r0[x0] + r0[x1] + r1[x0] + r1[x1]);
        }
    }
}

/* Anti-aliased halving: the binomial filter (1 3 3 1)/8 in each direction
   (= ((1+z)/2)^3: a zero at the Nyquist frequency, close to a Gaussian of
   sigma 0.87 px), evaluated only at the coarse pixels. Coarse X is centred on
   fine 2X + 0.5 and reads fine 2X-1 .. 2X+2 (clamped). tmp: dw*sh floats. */
static void spkr__flow_down_aa(const float *src, int sw, int sh, float *tmp, float *dst, int dw, int dh) {
    int x, y;
    for (y = 0; y < sh; y++) {
        const float *r = src + (size_t)y * sw;
        float *t = tmp + (size_t)y * dw;
        for (x = 0; x < dw; x++) {
            int a = 2 * x - 1 < 0 ? 0 : 2 * x - 1, b = 2 * x, c = 2 * x + 1 < sw ? 2 * x + 1 : sw - 1;
            int d = 2 * x + 2 < sw ? 2 * x + 2 : sw - 1;
            t[x] = 0.125f * (r[a] + r[d]) + 0.375f * (r[b] + r[c]);
        }
    }
    for (y = 0; y < dh; y++) {
        const float *ra = tmp + (size_t)(2 * y - 1 < 0 ? 0 : 2 * y - 1) * dw, *rb = tmp + (size_t)(2 * y) * dw;
        const float *rc = tmp + (size_t)(2 * y + 1 < sh ? 2 * y + 1 : sh - 1) * dw;
        const float *rd = tmp + (size_t)(2 * y + 2 < sh ? 2 * y + 2 : sh - 1) * dw;
        float *o = dst + (size_t)y * dw;
        for (x = 0; x < dw; x++) o[x] = 0.125f * (ra[x] + rd[x]) + 0.375f * (rb[x] + rc[x]);
    }
}

/* Bilinear upsampling by the inverse mapping x_c = (x_f + 0.5)/2 - 0.5
   (clamped to the coarse image), times scale. */
static void spkr__flow_up2(const float *src, int sw, int sh, float *dst, int dw, int dh, float scale) {
    int x, y;
    for (y = 0; y < dh; y++) {
        float fy = 0.5f * (float)y - 0.25f, ay;
        int y0, y1;
        if (fy < 0) fy = 0;
        if (fy > (float)(sh - 1)) fy = (float)(sh - 1);
        y0 = (int)fy; /* fy >= 0: truncation is floor */
        y1 = y0 + 1 < sh ? y0 + 1 : sh - 1;
        ay = fy - (float)y0;
        for (x = 0; x < dw; x++) {
            float fx = 0.5f * (float)x - 0.25f, ax, a, b;
            int x0, x1;
            if (fx < 0) fx = 0;
            if (fx > (float)(sw - 1)) fx = (float)(sw - 1);
            x0 = (int)fx;
            x1 = x0 + 1 < sw ? x0 + 1 : sw - 1;
            ax = fx - (float)x0;
            a = src[(size_t)y0 * sw + x0] + ax * (src[(size_t)y0 * sw + x1] - src[(size_t)y0 * sw + x0]);
            b = src[(size_t)y1 * sw + x0] + ax * (src[(size_t)y1 * sw + x1] - src[(size_t)y1 * sw + x0]);
            dst[(size_t)y * dw + x] = scale * (a + ay * (b - a));
        }
    }
}

/* Derivatives by the 5-point stencil (-1, 8, 0, -8, 1)/12, borders clamped. */
static void spkr__flow_gradient(const float *im, int w, int h, float *gx, float *gy) {
    int x, y;
    for (y = 0; y < h; y++) {
        const float *r = im + (size_t)y * w;
        const float *rm1 = im + (size_t)spkr__clampi(y - 1, 0, h - 1) * w, *rm2 = im + (size_t)spkr__clampi(y - 2, 0, h - 1) * w;
        const float *rp1 = im + (size_t)spkr__clampi(y + 1, 0, h - 1) * w, *rp2 = im + (size_t)spkr__clampi(y + 2, 0, h - 1) * w;
        float *ox = gx + (size_t)y * w, *oy = gy + (size_t)y * w;
        for (x = 0; x < w; x++) {
            int xm1 = x > 0 ? x - 1 : 0, xm2 = x > 1 ? x - 2 : 0, xp1 = x + 1 < w ? x + 1 : w - 1, xp2 = x + 2 < w ? x + 2 : w - 1;
            ox[x] = (r[xm2] - 8.0f * r[xm1] + 8.0f * r[xp1] - r[xp2]) * (1.0f / 12.0f);
            oy[x] = (rm2[x] - 8.0f * rm1[x] + 8.0f * rp1[x] - rp2[x]) * (1.0f / 12.0f);
        }
    }
}

/* Pyramid of one image into slot s: clamp, pre-smooth, then blur + 2x2 mean per level. */
static void spkr__flow_build(struct spkr__flow_ws *W, int s, const float *img, const spkr__flow_params *p) {
    size_t i, n = (size_t)W->w[0] * (size_t)W->h[0];
    float *l0 = W->pyr[s][0][0];
    int l;
    for (i = 0; i < n; i++) {
        float g = img[i];
        if (!(g >= -SPKR__FLOW_IMG_CLAMP)) g = g == g ? -SPKR__FLOW_IMG_CLAMP : 0.0f; /* NaN -> 0 */
        if (g > SPKR__FLOW_IMG_CLAMP) g = SPKR__FLOW_IMG_CLAMP;
        l0[i] = g;
    }
    if (p->presmooth > 0) spkr__flow_blur(l0, l0, W->t0, W->w[0], W->h[0], p->presmooth);
    for (l = 1; l < p->levels; l++)
        spkr__flow_down_aa(W->pyr[s][0][l - 1], W->w[l - 1], W->h[l - 1], W->t0, W->pyr[s][0][l], W->w[l], W->h[l]);
    for (l = p->finest; l < p->levels; l++)
        spkr__flow_gradient(W->pyr[s][0][l], W->w[l], W->h[l], W->pyr[s][1][l], W->pyr[s][2][l]);
}

/* Bilinear sample position: clamps (x, y) into the image, returns 1 when it was inside. */
static int spkr__flow_bil_pos(float px, float py, int w, int h, int *i00, int *dx, int *dy, float *ax, float *ay) {
    int inside = px >= 0 && px <= (float)(w - 1) && py >= 0 && py <= (float)(h - 1); /* NaN: outside */
    int x0, y0;
    if (!(px >= 0)) px = 0;
    if (px > (float)(w - 1)) px = (float)(w - 1);
    if (!(py >= 0)) py = 0;
    if (py > (float)(h - 1)) py = (float)(h - 1);
    x0 = (int)px;
    y0 = (int)py;
    if (x0 > w - 2) x0 = w > 1 ? w - 2 : 0;
    if (y0 > h - 2) y0 = h > 1 ? h - 2 : 0;
    *ax = px - (float)x0; /* in [0, 1]; 0 for a 1-wide image */
    *ay = py - (float)y0;
    *dx = w > 1 ? 1 : 0;
    *dy = h > 1 ? w : 0;
    *i00 = y0 * w + x0;
    return inside;
}

static float spkr__flow_bil(const float *im, int i00, int dx, int dy, float ax, float ay) {
    float a = im[i00] + ax * (im[i00 + dx] - im[i00]);
    float b = im[i00 + dy] + ax * (im[i00 + dy + dx] - im[i00 + dy]);
    return a + ay * (b - a);
}

SPKRDEF spkr_result spkr_warp_bilinear(const float *src, int width, int height, const float *u, const float *v,
                                       float *dst, uint8_t *valid) {
    int x, y;
    spkr_result r = spkr__check_size(width, height);
    if (r != SPKR_OK) return r;
    if (!src || !u || !v || !dst) return SPKR_ERROR_INVALID_ARGUMENT;
    for (y = 0; y < height; y++)
        for (x = 0; x < width; x++) {
            size_t p = (size_t)y * width + x;
            int i00, dx, dy, in;
            float ax, ay;
            in = spkr__flow_bil_pos((float)x + u[p], (float)y + v[p], width, height, &i00, &dx, &dy, &ax, &ay);
            dst[p] = spkr__flow_bil(src, i00, dx, dy, ax, ay);
            if (valid) valid[p] = (uint8_t)in;
        }
    return SPKR_OK;
}

/* Linearised, normalised data term at one warp: nx, ny, nt such that the
   residual in px is nt + nx du + ny dv; zero out of frame. */
static void spkr__flow_data(struct spkr__flow_ws *W, int ref, int tgt, int l, const spkr__flow_params *p) {
    int w = W->w[l], h = W->h[l], x, y;
    const float *I0 = W->pyr[ref][0][l], *X0 = W->pyr[ref][1][l], *Y0 = W->pyr[ref][2][l];
    const float *I1 = W->pyr[tgt][0][l], *X1 = W->pyr[tgt][1][l], *Y1 = W->pyr[tgt][2][l];
    float z2 = p->zeta * p->zeta + 1e-6f;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t q = (size_t)y * w + x;
            int i00, dx, dy;
            float ax, ay, ix, iy, s;
            if (!spkr__flow_bil_pos((float)x + W->u[q], (float)y + W->v[q], w, h, &i00, &dx, &dy, &ax, &ay)) {
                W->nx[q] = W->ny[q] = W->nt[q] = 0;
                continue;
            }
            ix = 0.5f * (X0[q] + spkr__flow_bil(X1, i00, dx, dy, ax, ay));
            iy = 0.5f * (Y0[q] + spkr__flow_bil(Y1, i00, dx, dy, ax, ay));
            s = 1.0f / sqrtf(ix * ix + iy * iy + z2);
            W->nx[q] = ix * s;
            W->ny[q] = iy * s;
            W->nt[q] = (spkr__flow_bil(I1, i00, dx, dy, ax, ay) - I0[q]) * s;
        }
}

/* Lagged weights of both Charbonnier terms around the current flow, folded
   into the coefficients of the SOR update. */
static void spkr__flow_weights(struct spkr__flow_ws *W, int l, const spkr__flow_params *p) {
    int w = W->w[l], h = W->h[l], x, y;
    float ed2 = p->eps_d * p->eps_d, es2 = p->eps_s * p->eps_s;
    const float *u = W->u, *v = W->v;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t q = (size_t)y * w + x;
            float ux = x + 1 < w ? u[q + 1] - u[q] : 0, vx = x + 1 < w ? v[q + 1] - v[q] : 0;
            float uy = y + 1 < h ? u[q + w] - u[q] : 0, vy = y + 1 < h ? v[q + w] - v[q] : 0;
            float ps = 1.0f / sqrtf(ux * ux + uy * uy + vx * vx + vy * vy + es2);
            float nx = W->nx[q], ny = W->ny[q], nt = W->nt[q];
            float r = nt + nx * (u[q] - W->u0[q]) + ny * (v[q] - W->v0[q]);
            float pd = 1.0f / sqrtf(r * r + ed2);
            float a11 = pd * nx * nx, a12 = pd * nx * ny, a22 = pd * ny * ny;
            W->wx[q] = ps;
            W->a12[q] = a12;
            W->c1[q] = (a11 + SPKR__FLOW_EPS_REG) * W->u0[q] + a12 * W->v0[q] - pd * nx * nt;
            W->c2[q] = a12 * W->u0[q] + (a22 + SPKR__FLOW_EPS_REG) * W->v0[q] - pd * ny * nt;
            W->d1[q] = a11; /* finished below once all edge weights are known */
            W->d2[q] = a22;
        }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t q = (size_t)y * w + x;
            float sw = (x + 1 < w ? W->wx[q] : 0) + (y + 1 < h ? W->wx[q] : 0) + (x > 0 ? W->wx[q - 1] : 0) +
                       (y > 0 ? W->wx[q - w] : 0);
            W->d1[q] = 1.0f / (W->d1[q] + p->alpha * sw + SPKR__FLOW_EPS_REG);
            W->d2[q] = 1.0f / (W->d2[q] + p->alpha * sw + SPKR__FLOW_EPS_REG);
        }
}

/* One pixel of the coupled point SOR update (any position: border checks). */
static void spkr__flow_sor_px(struct spkr__flow_ws *W, size_t q, int x, int y, int w, int h, float alpha) {
    float *u = W->u, *v = W->v;
    const float *ps = W->wx;
    float su = 0, sv = 0, un, vn, wt;
    if (x > 0) { wt = ps[q - 1]; su += wt * u[q - 1]; sv += wt * v[q - 1]; }
    if (x + 1 < w) { wt = ps[q]; su += wt * u[q + 1]; sv += wt * v[q + 1]; }
    if (y > 0) { wt = ps[q - w]; su += wt * u[q - w]; sv += wt * v[q - w]; }
    if (y + 1 < h) { wt = ps[q]; su += wt * u[q + w]; sv += wt * v[q + w]; }
    un = (W->c1[q] + alpha * su - W->a12[q] * v[q]) * W->d1[q];
    u[q] += SPKR__FLOW_OMEGA * (un - u[q]);
    vn = (W->c2[q] + alpha * sv - W->a12[q] * u[q]) * W->d2[q];
    v[q] += SPKR__FLOW_OMEGA * (vn - v[q]);
}

/* The red (colour 0) or black (1) pixels of one row; interior pixels without
   branches. Edge (p, p+1) and edge (p, p+w) both carry the weight wx[p]. */
static void spkr__flow_sor_row(struct spkr__flow_ws *W, int w, int h, int y, int colour, float alpha) {
    float *u = W->u, *v = W->v;
    const float *ps = W->wx, *c1 = W->c1, *c2 = W->c2, *a12 = W->a12, *d1 = W->d1, *d2 = W->d2;
    int x0 = (y + colour) & 1, x;
    if (y == 0 || y == h - 1 || w < 3) {
        for (x = x0; x < w; x += 2) spkr__flow_sor_px(W, (size_t)y * w + x, x, y, w, h, alpha);
        return;
    }
    if (x0 == 0) spkr__flow_sor_px(W, (size_t)y * w, 0, y, w, h, alpha);
    for (x = x0 == 0 ? 2 : 1; x < w - 1; x += 2) {
        size_t q = (size_t)y * w + x;
        float wl = ps[q - 1], wc = ps[q], wu = ps[q - w];
        float su = wl * u[q - 1] + wc * (u[q + 1] + u[q + w]) + wu * u[q - w];
        float sv = wl * v[q - 1] + wc * (v[q + 1] + v[q + w]) + wu * v[q - w];
        float un = (c1[q] + alpha * su - a12[q] * v[q]) * d1[q], vn;
        u[q] += SPKR__FLOW_OMEGA * (un - u[q]);
        vn = (c2[q] + alpha * sv - a12[q] * u[q]) * d2[q];
        v[q] += SPKR__FLOW_OMEGA * (vn - v[q]);
    }
    if (((w - 1 + y + colour) & 1) == 0) spkr__flow_sor_px(W, (size_t)y * w + (w - 1), w - 1, y, w, h, alpha);
}

/* One red-black sweep in a single pass over memory: the black pixels of row
   y-1 follow the red pixels of row y (they need red rows y-2..y), which gives
   exactly the result of a red pass followed by a black pass. */
static void spkr__flow_sor(struct spkr__flow_ws *W, int l, float alpha) {
    int w = W->w[l], h = W->h[l], y;
    for (y = 0; y < h; y++) {
        spkr__flow_sor_row(W, w, h, y, 0, alpha);
        if (y > 0) spkr__flow_sor_row(W, w, h, y - 1, 1, alpha);
    }
    spkr__flow_sor_row(W, w, h, h - 1, 1, alpha);
}

/* Coarse-to-fine solve of the flow from slot ref to slot tgt; result at full size in out_u, out_v. */
static void spkr__flow_solve(struct spkr__flow_ws *W, int ref, int tgt, const spkr__flow_params *p,
                             const float *init_u, const float *init_v, float *out_u, float *out_v) {
    int l, k, it, L = p->levels;
    size_t n0 = (size_t)W->w[0] * (size_t)W->h[0], i;
    float lim = 2.0f * (float)(W->w[0] > W->h[0] ? W->w[0] : W->h[0]) + 16.0f; /* px at full size */
    if (init_u) { /* warm start: 2x2 means down to the coarsest level, halving the vectors */
        memcpy(W->u, init_u, n0 * sizeof(float));
        memcpy(W->v, init_v, n0 * sizeof(float));
        for (i = 0; i < n0; i++) { /* guard: non-finite or absurd warm starts become 0 / the limit */
            if (!(W->u[i] >= -lim && W->u[i] <= lim)) W->u[i] = W->u[i] > 0 ? lim : (W->u[i] < 0 ? -lim : 0);
            if (!(W->v[i] >= -lim && W->v[i] <= lim)) W->v[i] = W->v[i] > 0 ? lim : (W->v[i] < 0 ? -lim : 0);
        }
        for (l = 1; l < L; l++) {
            spkr__flow_down2(W->u, W->w[l - 1], W->h[l - 1], W->t0, W->w[l], W->h[l], 0.5f);
            spkr__flow_down2(W->v, W->w[l - 1], W->h[l - 1], W->t1, W->w[l], W->h[l], 0.5f);
            memcpy(W->u, W->t0, (size_t)W->w[l] * W->h[l] * sizeof(float));
            memcpy(W->v, W->t1, (size_t)W->w[l] * W->h[l] * sizeof(float));
        }
    } else {
        memset(W->u, 0, (size_t)W->w[L - 1] * W->h[L - 1] * sizeof(float));
        memset(W->v, 0, (size_t)W->w[L - 1] * W->h[L - 1] * sizeof(float));
    }
    for (l = L - 1; l >= p->finest; l--) {
        size_t nl = (size_t)W->w[l] * (size_t)W->h[l];
        float ll = lim / (float)(1 << l);
        if (l < L - 1) {
            float *t;
            spkr__flow_up2(W->u, W->w[l + 1], W->h[l + 1], W->uc, W->w[l], W->h[l], 2.0f);
            spkr__flow_up2(W->v, W->w[l + 1], W->h[l + 1], W->vc, W->w[l], W->h[l], 2.0f);
            t = W->u; W->u = W->uc; W->uc = t;
            t = W->v; W->v = W->vc; W->vc = t;
        }
        for (k = 0; k < p->warps; k++) {
            /* coarser levels get more sweeps (x2 per level, up to x8): they are cheap
               (1/4 the pixels per level) and the flow must travel far there */
            int up = l - p->finest, iters = p->iters << (up < SPKR__FLOW_ITER_GROWTH ? up : SPKR__FLOW_ITER_GROWTH);
            memcpy(W->u0, W->u, nl * sizeof(float));
            memcpy(W->v0, W->v, nl * sizeof(float));
            spkr__flow_data(W, ref, tgt, l, p);
            for (it = 0; it < iters; it++) {
                if (it % SPKR__FLOW_RELIN == 0) spkr__flow_weights(W, l, p);
                spkr__flow_sor(W, l, p->alpha);
            }
            for (i = 0; i < nl; i++) { /* guard: see the section comment (also turns NaN into 0) */
                if (!(W->u[i] >= -ll && W->u[i] <= ll)) W->u[i] = W->u[i] > 0 ? ll : (W->u[i] < 0 ? -ll : 0);
                if (!(W->v[i] >= -ll && W->v[i] <= ll)) W->v[i] = W->v[i] > 0 ? ll : (W->v[i] < 0 ? -ll : 0);
            }
        }
    }
    for (l = p->finest - 1; l >= 0; l--) { /* below the finest solved level: upsample only */
        float *t;
        spkr__flow_up2(W->u, W->w[l + 1], W->h[l + 1], W->uc, W->w[l], W->h[l], 2.0f);
        spkr__flow_up2(W->v, W->w[l + 1], W->h[l + 1], W->vc, W->w[l], W->h[l], 2.0f);
        t = W->u; W->u = W->uc; W->uc = t;
        t = W->v; W->v = W->vc; W->vc = t;
    }
    memcpy(out_u, W->u, n0 * sizeof(float));
    memcpy(out_v, W->v, n0 * sizeof(float));
}

/* Confidence in [0, 1] from the frame test, the warped residual against a
   robust noise estimate, and optionally the forward-backward check. */
static void spkr__flow_confidence(struct spkr__flow_ws *W, const spkr__flow_params *p, const float *u, const float *v,
                                  float *conf) {
    enum { BINS = 1280 };             /* 0.05 gray-level bins up to 64 gray levels */
    int hist[BINS], w = W->w[0], h = W->h[0], x, y, b, count = 0, acc = 0;
    const float *I0 = W->pyr[0][0][0], *I1 = W->pyr[1][0][0];
    float sigma, inv;
    size_t q;
    memset(hist, 0, sizeof(hist));
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int i00, dx, dy;
            float ax, ay, r;
            q = (size_t)y * w + x;
            if (!spkr__flow_bil_pos((float)x + u[q], (float)y + v[q], w, h, &i00, &dx, &dy, &ax, &ay)) {
                conf[q] = -1.0f; /* marks out of frame */
                continue;
            }
            r = fabsf(spkr__flow_bil(I1, i00, dx, dy, ax, ay) - I0[q]);
            conf[q] = r;
            b = r < 64.0f ? (int)(r * 20.0f) : BINS - 1;
            hist[b]++;
            count++;
        }
    for (b = 0; b < BINS - 1 && 2 * (acc + hist[b]) < count; b++) acc += hist[b];
    /* robust residual scale: 1.4826 * median |r|; floor 0.5 gray levels so that
       noise-free pairs (median ~0) do not turn rounding errors into distrust */
    sigma = 1.4826f * 0.05f * ((float)b + 0.5f);
    if (sigma < 0.5f) sigma = 0.5f;
    inv = 1.0f / (3.0f * sigma);
    for (q = 0; q < (size_t)w * h; q++) {
        if (conf[q] < 0) { conf[q] = 0; continue; }
        conf[q] = 1.0f / (1.0f + conf[q] * inv * conf[q] * inv);
    }
    if (!p->fb) return;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int i00, dx, dy;
            float ax, ay, bu, bv, eu, ev, t;
            q = (size_t)y * w + x;
            spkr__flow_bil_pos((float)x + u[q], (float)y + v[q], w, h, &i00, &dx, &dy, &ax, &ay);
            bu = spkr__flow_bil(W->ub, i00, dx, dy, ax, ay);
            bv = spkr__flow_bil(W->vb, i00, dx, dy, ax, ay);
            eu = u[q] + bu;
            ev = v[q] + bv;
            /* Sundaram et al.: consistent when |e|^2 < 0.01 (|w|^2 + |w_b|^2) + 0.5 px^2 */
            t = 0.01f * (u[q] * u[q] + v[q] * v[q] + bu * bu + bv * bv) + 0.5f;
            conf[q] *= t / (t + eu * eu + ev * ev);
        }
}

SPKRDEF spkr_result spkr_flow_set_reference(spkr_flow_workspace *ws, const float *i0, const spkr_flow_desc *desc) {
    spkr__flow_params p;
    spkr_result r;
    if (!ws || !ws->impl || !i0) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__flow_resolve(ws->impl, desc, &p);
    if (r != SPKR_OK) return r;
    spkr__flow_build(ws->impl, 0, i0, &p);
    ws->impl->ref_ready = 1;
    ws->impl->ref_levels = p.levels;
    ws->impl->ref_finest = p.finest;
    ws->impl->ref_presmooth = p.presmooth;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_flow_ws(spkr_flow_workspace *ws, const float *i0, const float *i1, const spkr_flow_desc *desc,
                                 float *u, float *v, float *confidence) {
    struct spkr__flow_ws *W;
    spkr__flow_params p;
    spkr_result r;
    if (!ws || !ws->impl || !i1 || !u || !v) return SPKR_ERROR_INVALID_ARGUMENT;
    W = ws->impl;
    r = spkr__flow_resolve(W, desc, &p);
    if (r != SPKR_OK) return r;
    if (!i0 && (!W->ref_ready || W->ref_levels != p.levels || W->ref_finest != p.finest || W->ref_presmooth != p.presmooth))
        return SPKR_ERROR_INVALID_ARGUMENT;
    if (i0) { spkr__flow_build(W, 0, i0, &p); W->ref_ready = 0; }
    spkr__flow_build(W, 1, i1, &p);
    if (i0 == NULL && W->ref_ready) { /* slot 0 still holds the reference */ }
    spkr__flow_solve(W, 0, 1, &p, p.use_initial ? u : NULL, p.use_initial ? v : NULL, u, v);
    if (confidence) {
        if (p.fb) spkr__flow_solve(W, 1, 0, &p, NULL, NULL, W->ub, W->vb);
        spkr__flow_confidence(W, &p, u, v, confidence);
    }
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_flow(const float *i0, const float *i1, int width, int height, const spkr_flow_desc *desc,
                              float *u, float *v, float *confidence) {
    spkr_flow_workspace ws;
    spkr_result r;
    if (!i0 || !i1 || !u || !v || !desc) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr_flow_workspace_init(&ws, width, height, &desc->allocator);
    if (r != SPKR_OK) return r;
    r = spkr_flow_ws(&ws, i0, i1, desc, u, v, confidence);
    spkr_flow_workspace_free(&ws);
    return r;
}

/* --- .flo files -------------------------------------------------------- */

#define SPKR__FLO_TAG 202021.25f

static void spkr__put_le32(uint8_t *p, uint32_t x) {
    p[0] = (uint8_t)x; p[1] = (uint8_t)(x >> 8); p[2] = (uint8_t)(x >> 16); p[3] = (uint8_t)(x >> 24);
}
static uint32_t spkr__get_le32(const uint8_t *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static uint32_t spkr__f2u(float f) { uint32_t x; memcpy(&x, &f, 4); return x; }
static float spkr__u2f(uint32_t x) { float f; memcpy(&f, &x, 4); return f; }

SPKRDEF spkr_result spkr_flo_size(int width, int height, size_t *bytes) {
    spkr_result r = spkr__check_size(width, height);
    if (r != SPKR_OK) return r;
    if (!bytes) return SPKR_ERROR_INVALID_ARGUMENT;
    *bytes = 12u + 8u * (size_t)width * (size_t)height; /* <= 12 + 8 * SPKR_MAX_PIXELS */
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_flo_encode(const float *u, const float *v, int width, int height, void *buf, size_t capacity) {
    size_t need, i, n;
    uint8_t *p = (uint8_t *)buf;
    spkr_result r = spkr_flo_size(width, height, &need);
    if (r != SPKR_OK) return r;
    if (!u || !v || !buf || capacity < need) return SPKR_ERROR_INVALID_ARGUMENT;
    spkr__put_le32(p, spkr__f2u(SPKR__FLO_TAG));
    spkr__put_le32(p + 4, (uint32_t)width);
    spkr__put_le32(p + 8, (uint32_t)height);
    n = (size_t)width * (size_t)height;
    for (i = 0; i < n; i++) {
        spkr__put_le32(p + 12 + 8 * i, spkr__f2u(u[i]));
        spkr__put_le32(p + 16 + 8 * i, spkr__f2u(v[i]));
    }
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_flo_info(const void *data, size_t size, int *width, int *height) {
    const uint8_t *p = (const uint8_t *)data;
    uint32_t w, h;
    spkr_result r;
    if (!data || !width || !height) return SPKR_ERROR_INVALID_ARGUMENT;
    if (size < 12) return size >= 4 && spkr__u2f(spkr__get_le32(p)) != SPKR__FLO_TAG ? SPKR_ERROR_UNSUPPORTED
                                                                                      : SPKR_ERROR_TRUNCATED;
    if (spkr__u2f(spkr__get_le32(p)) != SPKR__FLO_TAG) return SPKR_ERROR_UNSUPPORTED; /* not a .flo file */
    w = spkr__get_le32(p + 4);
    h = spkr__get_le32(p + 8);
    if (w == 0 || h == 0 || w > 0x7fffffffu || h > 0x7fffffffu) return SPKR_ERROR_BAD_DIMENSIONS;
    r = spkr__check_size((int)w, (int)h);
    if (r != SPKR_OK) return r;
    if ((size - 12u) / 8u < (size_t)w * (size_t)h) return SPKR_ERROR_TRUNCATED;
    *width = (int)w;
    *height = (int)h;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_flo_decode(const void *data, size_t size, float *u, float *v, size_t pixel_capacity) {
    int w, h;
    size_t i, n;
    const uint8_t *p = (const uint8_t *)data;
    spkr_result r = spkr_flo_info(data, size, &w, &h);
    if (r != SPKR_OK) return r;
    n = (size_t)w * (size_t)h;
    if (!u || !v || pixel_capacity < n) return SPKR_ERROR_INVALID_ARGUMENT;
    for (i = 0; i < n; i++) {
        u[i] = spkr__u2f(spkr__get_le32(p + 12 + 8 * i));
        v[i] = spkr__u2f(spkr__get_le32(p + 16 + 8 * i));
    }
    return SPKR_OK;
}

#ifndef SPKR_NO_STDIO
SPKRDEF spkr_result spkr_flo_save_file(const char *path, const float *u, const float *v, int width, int height) {
    spkr_allocator al;
    size_t need, len;
    char *tmp;
    uint8_t *buf;
    FILE *f;
    spkr_result r = spkr_flo_size(width, height, &need);
    if (r != SPKR_OK) return r;
    if (!path || !u || !v) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&al, 0, sizeof(al));
    len = strlen(path);
    buf = (uint8_t *)spkr__alloc(&al, need);
    tmp = (char *)spkr__alloc(&al, len + 5);
    if (!buf || !tmp) { spkr__free(&al, buf); spkr__free(&al, tmp); return SPKR_ERROR_OUT_OF_MEMORY; }
    spkr_flo_encode(u, v, width, height, buf, need);
    memcpy(tmp, path, len);
    memcpy(tmp + len, ".tmp", 5);
    f = fopen(tmp, "wb");
    if (!f) r = SPKR_ERROR_IO;
    else {
        if (fwrite(buf, 1, need, f) != need) r = SPKR_ERROR_IO;
        if (fclose(f) != 0) r = SPKR_ERROR_IO;
        if (r == SPKR_OK && rename(tmp, path) != 0) r = SPKR_ERROR_IO;
        if (r != SPKR_OK) remove(tmp);
    }
    spkr__free(&al, buf);
    spkr__free(&al, tmp);
    return r;
}

SPKRDEF spkr_result spkr_flo_load_file(const char *path, const spkr_allocator *allocator, float **u, float **v,
                                       int *width, int *height) {
    spkr_allocator al;
    uint8_t head[12];
    size_t got, n, body;
    uint8_t *buf = NULL;
    float *pu, *pv;
    int w, h;
    FILE *f;
    spkr_result r;
    if (!path || !u || !v || !width || !height) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&al, 0, sizeof(al));
    if (allocator) al = *allocator;
    f = fopen(path, "rb");
    if (!f) return SPKR_ERROR_IO;
    got = fread(head, 1, 12, f);
    if (got < 12 && ferror(f)) { fclose(f); return SPKR_ERROR_IO; }
    /* check the header with a pretend payload size: the real size is checked by reading */
    r = spkr_flo_info(head, got < 12 ? got : (size_t)12 + 8u * (size_t)SPKR_MAX_PIXELS, &w, &h);
    if (r != SPKR_OK) { fclose(f); return r; }
    n = (size_t)w * (size_t)h;
    body = 8u * n;
    buf = (uint8_t *)spkr__alloc(&al, 12u + body);
    pu = (float *)spkr__calloc(&al, n, sizeof(float));
    pv = (float *)spkr__calloc(&al, n, sizeof(float));
    if (!buf || !pu || !pv) r = SPKR_ERROR_OUT_OF_MEMORY;
    else {
        memcpy(buf, head, 12);
        got = fread(buf + 12, 1, body, f);
        if (got < body) r = ferror(f) ? SPKR_ERROR_IO : SPKR_ERROR_TRUNCATED;
        else r = spkr_flo_decode(buf, 12u + body, pu, pv, n);
    }
    fclose(f);
    spkr__free(&al, buf);
    if (r != SPKR_OK) { spkr__free(&al, pu); spkr__free(&al, pv); return r; }
    *u = pu;
    *v = pv;
    *width = w;
    *height = h;
    return SPKR_OK;
}
#endif /* SPKR_NO_STDIO */

/* --- colour wheel ------------------------------------------------------ */

/* The Middlebury wheel: 55 hues in six ramps (red-yellow 15, yellow-green 6,
   green-cyan 4, cyan-blue 11, blue-magenta 13, magenta-red 6). */
static void spkr__flow_wheel(float wheel[55][3]) {
    static const int ramp[6] = {15, 6, 4, 11, 13, 6};
    int s, i, k = 0;
    for (s = 0; s < 6; s++)
        for (i = 0; i < ramp[s]; i++, k++) {
            float t = (float)i / (float)ramp[s];
            float *c = wheel[k];
            switch (s) {
            case 0: c[0] = 1; c[1] = t; c[2] = 0; break;
            case 1: c[0] = 1 - t; c[1] = 1; c[2] = 0; break;
            case 2: c[0] = 0; c[1] = 1; c[2] = t; break;
            case 3: c[0] = 0; c[1] = 1 - t; c[2] = 1; break;
            case 4: c[0] = t; c[1] = 0; c[2] = 1; break;
            default: c[0] = 1; c[1] = 0; c[2] = 1 - t; break;
            }
        }
}

SPKRDEF spkr_result spkr_flow_to_rgb(const float *u, const float *v, int width, int height, float max_flow, uint8_t *rgb) {
    float wheel[55][3];
    size_t i, n;
    spkr_result r = spkr__check_size(width, height);
    if (r != SPKR_OK) return r;
    if (!u || !v || !rgb || max_flow != max_flow) return SPKR_ERROR_INVALID_ARGUMENT;
    n = (size_t)width * (size_t)height;
    spkr__flow_wheel(wheel);
    if (!(max_flow > 0) || !spkr__flow_finite(max_flow)) {
        max_flow = 0;
        for (i = 0; i < n; i++)
            if (spkr__flow_finite(u[i]) && spkr__flow_finite(v[i]) && fabsf(u[i]) <= 1e9f && fabsf(v[i]) <= 1e9f) {
                float m = sqrtf(u[i] * u[i] + v[i] * v[i]);
                if (m > max_flow) max_flow = m;
            }
        if (max_flow < 1e-6f) max_flow = 1e-6f; /* px: an all-zero field is white, not 0/0 */
    }
    for (i = 0; i < n; i++) {
        uint8_t *o = rgb + 3 * i;
        float fx, fy, rad, a, fk, f;
        int k0, k1, c;
        if (!spkr__flow_finite(u[i]) || !spkr__flow_finite(v[i]) || fabsf(u[i]) > 1e9f || fabsf(v[i]) > 1e9f) {
            o[0] = o[1] = o[2] = 0;
            continue;
        }
        fx = u[i] / max_flow;
        fy = v[i] / max_flow;
        rad = sqrtf(fx * fx + fy * fy);
        a = atan2f(-fy, -fx) / 3.14159265f;            /* -1..1 */
        fk = (a + 1.0f) * 0.5f * 54.0f;                /* 0..54 */
        k0 = (int)fk;
        if (k0 > 54) k0 = 54;
        if (k0 < 0) k0 = 0;
        k1 = k0 + 1 == 55 ? 0 : k0 + 1;
        f = fk - (float)k0;
        for (c = 0; c < 3; c++) {
            float col = (1 - f) * wheel[k0][c] + f * wheel[k1][c];
            col = rad <= 1 ? 1 - rad * (1 - col) : col * 0.75f; /* out of range: darker */
            o[c] = (uint8_t)(255.0f * col + 0.5f);
        }
    }
    return SPKR_OK;
}

/* ======================================================================== */
/* 6. Temporal filtering: STF, LTF, MAHTF                                   */
/* ======================================================================== */
/* Follows the motion through the spikes around a key poll and averages along
   it: short-term Gaussian filtering (STF), then long-term TAR filtering (LTF)
   with weights fitted to the local content. Reads sections 2 and 4 (spikes,
   TFP, TFI) and the flow of section 5; everything it allocates lives in the
   spkr_mahtf context. Units: rates in spikes per poll unless a name says
   "gray" (0..255, what the flow sees); displacements in pixels. */

#define SPKR__MAHTF_MAX_RADIUS 8 /* largest r_l: 17 taps, 136 residual products */

/* ---- small image helpers ---------------------------------------------- */

/* In-place mean over the (2r+1)^2 box around each pixel, the box clipped to
   the image (so the mean is over the pixels that exist: no dark borders).
   Running sums in double: a float sum over a 25-wide window of values around
   1e-2 would lose ~1e-7 relative per step, which adds up over a 400-px row.
   The vertical pass keeps one running sum per column (col, w doubles) and
   moves all of them a row at a time: each column sees the same additions in
   the same order as a column-by-column walk, with memory read row by row. */
static void spkr__box_mean(float *img, int w, int h, int r, float *tmp, double *col) {
    int x, y, lo = 0, hi = -1;
    for (y = 0; y < h; y++) {
        const float *row = img + (size_t)y * w;
        float *out = tmp + (size_t)y * w;
        double s = 0.0;
        int l = 0, u = -1;
        for (x = 0; x < w; x++) {
            int nlo = x - r < 0 ? 0 : x - r, nhi = x + r >= w ? w - 1 : x + r;
            while (u < nhi) s += row[++u];
            while (l < nlo) s -= row[l++];
            out[x] = (float)(s / (double)(u - l + 1));
        }
    }
    for (x = 0; x < w; x++) col[x] = 0.0;
    for (y = 0; y < h; y++) {
        int nlo = y - r < 0 ? 0 : y - r, nhi = y + r >= h ? h - 1 : y + r;
        double cnt;
        float *out = img + (size_t)y * w;
        while (hi < nhi) {
            const float *add = tmp + (size_t)(++hi) * w;
            for (x = 0; x < w; x++) col[x] += add[x];
        }
        while (lo < nlo) {
            const float *sub = tmp + (size_t)(lo++) * w;
            for (x = 0; x < w; x++) col[x] -= sub[x];
        }
        cnt = (double)(hi - lo + 1);
        for (x = 0; x < w; x++) out[x] = (float)(col[x] / cnt);
    }
}

/* Bilinear sample at (x, y), coordinates clamped to the image. */
static float spkr__bilin(const float *img, int w, int h, float x, float y) {
    int x0, y0, x1, y1;
    float fx, fy;
    const float *r0, *r1;
    x = x < 0.0f ? 0.0f : (x > (float)(w - 1) ? (float)(w - 1) : x);
    y = y < 0.0f ? 0.0f : (y > (float)(h - 1) ? (float)(h - 1) : y);
    x0 = (int)x; y0 = (int)y;
    fx = x - (float)x0; fy = y - (float)y0;
    x1 = x0 + 1 < w ? x0 + 1 : x0;
    y1 = y0 + 1 < h ? y0 + 1 : y0;
    r0 = img + (size_t)y0 * w; r1 = img + (size_t)y1 * w;
    return (r0[x0] * (1.0f - fx) + r0[x1] * fx) * (1.0f - fy) + (r1[x0] * (1.0f - fx) + r1[x1] * fx) * fy;
}

/* Catmull-Rom (a = -0.5) bicubic sample, indices clamped to the image. */
static float spkr__bicubic(const float *img, int w, int h, float x, float y) {
    int x0, y0, i, j;
    float fx, fy, wx[4], wy[4], s = 0.0f;
    x = x < 0.0f ? 0.0f : (x > (float)(w - 1) ? (float)(w - 1) : x);
    y = y < 0.0f ? 0.0f : (y > (float)(h - 1) ? (float)(h - 1) : y);
    x0 = (int)x; y0 = (int)y;
    fx = x - (float)x0; fy = y - (float)y0;
    for (i = 0; i < 2; i++) {
        float t = i ? fy : fx, *wt = i ? wy : wx;
        wt[0] = ((-0.5f * t + 1.0f) * t - 0.5f) * t;
        wt[1] = (1.5f * t - 2.5f) * t * t + 1.0f;
        wt[2] = ((-1.5f * t + 2.0f) * t + 0.5f) * t;
        wt[3] = (0.5f * t - 0.5f) * t * t;
    }
    for (j = 0; j < 4; j++) {
        const float *row = img + (size_t)spkr__clampi(y0 - 1 + j, 0, h - 1) * w;
        float rs = 0.0f;
        for (i = 0; i < 4; i++) rs += wx[i] * row[spkr__clampi(x0 - 1 + i, 0, w - 1)];
        s += wy[j] * rs;
    }
    return s;
}

/* ---- MAHTF ------------------------------------------------------------- */

typedef struct spkr__mahtf_int {
    size_t n;
    int kr;              /* knots each side: max(r_l, 1) */
    int ring;            /* preliminary frames cached */
    float *prelim;       /* ring * n */
    int *prelim_poll;    /* poll held by each slot, -1 = none (in the block of col) */
    int cring;           /* coarse frames cached */
    float *coarse;       /* cring * n, rates */
    int *coarse_poll;
    float *ku, *kv;      /* trajectory knots (2*kr+1) * n: displacement from the key to poll k + i*T */
    float *acc, *wsum;   /* (2*kr+1) * n: aligned STF frames (A_i) and their weight sums */
    float *res;          /* residual products, up to 136 * n */
    float *mask;         /* per neighbour tap occlusion weight, (2*kr) * n */
    float *var;          /* n: noise variance bound of the key STF frame, rate^2 */
    float *alpha;        /* blocks * (2*kr+1) */
    float *t0, *t1, *t2, *t3, *t4, *t5; /* n each: scratch (flow inputs, flows, confidences) */
    float *stf_w;        /* 2*r_s+1 Gaussian weights */
    float *kc;           /* (2*kr+1) * n: flow confidence of each knot, [0,1] */
    double *col;         /* width: running column sums of spkr__box_mean */
    int key_ref;         /* the flow workspace holds the pyramid of this key's coarse frame */
    spkr_flow_workspace ws;
} spkr__mahtf_int;

SPKRDEF spkr_result spkr_mahtf_resolve(const spkr_mahtf_desc *in, spkr_mahtf_desc *out) {
    spkr_mahtf_desc d;
    if (!in || !out) return SPKR_ERROR_INVALID_ARGUMENT;
    d = *in;
    if (d.preset < SPKR_PRESET_DEFAULT || d.preset > SPKR_PRESET_QUALITY) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d.preset == SPKR_PRESET_FAST) {
        if (d.window == 0) d.window = 24;
        if (d.flow.iterations == 0) d.flow.iterations = 10;
    } else if (d.preset == SPKR_PRESET_QUALITY) {
        if (d.window == 0) d.window = 64;
        if (d.interp == SPKR_INTERP_DEFAULT) d.interp = SPKR_INTERP_BICUBIC;
    }
    if (d.method == SPKR_MAHTF_DEFAULT) d.method = SPKR_MAHTF_FULL;
    if (d.method < SPKR_MAHTF_FULL || d.method > SPKR_MAHTF_LTF_ONLY) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d.prelim == SPKR_PRELIM_DEFAULT) d.prelim = SPKR_PRELIM_TFI;
    if (d.prelim < SPKR_PRELIM_TFI || d.prelim > SPKR_PRELIM_SPIKES) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d.interp == SPKR_INTERP_DEFAULT) d.interp = SPKR_INTERP_BILINEAR;
    if (d.interp < SPKR_INTERP_BILINEAR || d.interp > SPKR_INTERP_BICUBIC) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d.window < 0 || d.stf_radius < 0 || d.ltf_interval < 0 || d.ltf_radius < 0 || d.local_window < 0 ||
        d.block < 0 || d.tfi_cycles < 0 || d.coarse_window < 0)
        return SPKR_ERROR_INVALID_ARGUMENT;
    if (!(d.stf_sigma >= 0.0f) || !(d.ridge >= 0.0f) || !(d.static_threshold >= 0.0f) || d.occlusion != d.occlusion)
        return SPKR_ERROR_INVALID_ARGUMENT; /* negative or NaN */
    if (d.window == 0) d.window = 40;
    if (d.stf_radius == 0) d.stf_radius = 6;
    if (d.stf_sigma == 0.0f) d.stf_sigma = (float)d.stf_radius / 2.0f;
    if (d.ltf_interval == 0) d.ltf_interval = 8;
    if (d.ltf_radius == 0) { /* derived from the window: clamped, so that a zero (default) field is never refused */
        d.ltf_radius = (d.window / 2) / d.ltf_interval;
        d.ltf_radius = d.ltf_radius < 1 ? 1 : (d.ltf_radius > SPKR__MAHTF_MAX_RADIUS ? SPKR__MAHTF_MAX_RADIUS : d.ltf_radius);
    }
    if (d.local_window == 0) d.local_window = 25;
    if (d.local_window % 2 == 0) d.local_window++;
    if (d.block == 0) d.block = 8;
    if (d.ridge == 0.0f) d.ridge = 10.0f; /* measured: docs/mahtf.md, "Ridge" */
    if (d.occlusion == 0.0f) d.occlusion = 3.0f;
    if (d.tfi_cycles == 0) d.tfi_cycles = 1;
    if (d.coarse_window == 0) d.coarse_window = 2 * d.stf_radius + 1 > d.ltf_interval + 1 ? 2 * d.stf_radius + 1 : d.ltf_interval + 1;
    if (d.static_threshold == 0.0f) d.static_threshold = 0.5f;
    if (d.stf_radius > 64 || d.ltf_interval > 256 || d.ltf_radius > SPKR__MAHTF_MAX_RADIUS || d.local_window > 255 ||
        d.block > 256 || d.tfi_cycles > 64 || d.coarse_window > 1024 || d.window > 65535)
        return SPKR_ERROR_INVALID_ARGUMENT;
    *out = d;
    return SPKR_OK;
}

static int spkr__mahtf_rs(const spkr_mahtf_ctx *c) { return c->desc.method == SPKR_MAHTF_LTF_ONLY ? 0 : c->desc.stf_radius; }

SPKRDEF void spkr_mahtf_free(spkr_mahtf_ctx *ctx) {
    spkr__mahtf_int *in;
    if (!ctx || !ctx->internal) return;
    in = (spkr__mahtf_int *)ctx->internal;
    spkr_flow_workspace_free(&in->ws);
    spkr__free(&ctx->desc.allocator, in->prelim);
    spkr__free(&ctx->desc.allocator, in->col);
    spkr__free(&ctx->desc.allocator, in);
    ctx->internal = NULL;
}

SPKRDEF spkr_result spkr_mahtf_init(spkr_mahtf_ctx *ctx, const spkr_stream *s, const spkr_mahtf_desc *desc) {
    spkr_mahtf_ctx c;
    spkr__mahtf_int *in;
    spkr_mahtf_desc zero;
    size_t n, planes, nprod, nblocks, floats;
    int kr, rs, taps, i, bw, bh;
    spkr_result r;
    float *p;
    if (!ctx || !s || !s->bits || s->frames <= 0) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&zero, 0, sizeof(zero));
    memset(&c, 0, sizeof(c));
    r = spkr_mahtf_resolve(desc ? desc : &zero, &c.desc);
    if (r != SPKR_OK) return r;
    c.stream = s; c.width = s->width; c.height = s->height;
    n = (size_t)s->width * (size_t)s->height;
    kr = c.desc.ltf_radius;
    rs = spkr__mahtf_rs(&c);
    taps = 2 * kr + 1;
    c.radius = kr * c.desc.ltf_interval + rs;
    c.white = spkr_auto_white_rate(s);
    if (c.white < 1e-3f) c.white = 1e-3f; /* a nearly empty stream: avoid a gray scale of millions */
    bw = (s->width + c.desc.block - 1) / c.desc.block; bh = (s->height + c.desc.block - 1) / c.desc.block;
    nblocks = (size_t)bw * (size_t)bh;
    in = (spkr__mahtf_int *)spkr__calloc(&c.desc.allocator, 1, sizeof(*in));
    if (!in) return SPKR_ERROR_OUT_OF_MEMORY;
    in->n = n; in->kr = kr;
    in->ring = 2 * c.radius + 2;
    in->cring = taps + 2;
    nprod = (size_t)(taps - 1) * (size_t)taps / 2;
    /* planes of n floats: prelim ring, coarse ring, knots (2 * taps), acc, wsum,
       residual products, masks, var, 6 scratch */
    planes = (size_t)in->ring + (size_t)in->cring + 5 * (size_t)taps + nprod + (size_t)(taps - 1) + 1 + 6;
    if (!spkr__mul_size(planes, n, &floats) || floats > SIZE_MAX / sizeof(float) - nblocks * taps - 200) {
        spkr__free(&c.desc.allocator, in);
        return SPKR_ERROR_TOO_BIG;
    }
    floats += nblocks * (size_t)taps + 2 * 64 + 1;
    in->prelim = (float *)spkr__calloc(&c.desc.allocator, floats, sizeof(float));
    /* one block: the column sums (w doubles) first, then the poll indices */
    in->col = (double *)spkr__calloc(&c.desc.allocator, 1,
                                     (size_t)s->width * sizeof(double) + (size_t)(in->ring + in->cring) * sizeof(int));
    if (!in->prelim || !in->col) {
        spkr__free(&c.desc.allocator, in->prelim);
        spkr__free(&c.desc.allocator, in->col);
        spkr__free(&c.desc.allocator, in);
        return SPKR_ERROR_OUT_OF_MEMORY;
    }
    in->prelim_poll = (int *)(in->col + s->width);
    in->coarse_poll = in->prelim_poll + in->ring;
    for (i = 0; i < in->ring + in->cring; i++) in->prelim_poll[i] = -1;
    p = in->prelim + (size_t)in->ring * n;
    in->coarse = p; p += (size_t)in->cring * n;
    in->ku = p; p += (size_t)taps * n;
    in->kv = p; p += (size_t)taps * n;
    in->acc = p; p += (size_t)taps * n;
    in->kc = p; p += (size_t)taps * n;
    in->wsum = p; p += (size_t)taps * n;
    in->res = p; p += nprod * n;
    in->mask = p; p += (size_t)(taps - 1) * n;
    in->var = p; p += n;
    in->t0 = p; p += n; in->t1 = p; p += n; in->t2 = p; p += n;
    in->t3 = p; p += n; in->t4 = p; p += n; in->t5 = p; p += n;
    in->alpha = p; p += nblocks * (size_t)taps;
    in->stf_w = p;
    for (i = -rs; i <= rs; i++) /* eq. 17 */
        in->stf_w[i + rs] = rs == 0 ? 1.0f : expf(-(float)(i * i) / (2.0f * c.desc.stf_sigma * c.desc.stf_sigma));
    if (!c.desc.flow_fn) {
        c.desc.flow.allocator = c.desc.allocator;
        r = spkr_flow_workspace_init(&in->ws, s->width, s->height, &c.desc.allocator);
        if (r != SPKR_OK) {
            spkr__free(&c.desc.allocator, in->prelim);
            spkr__free(&c.desc.allocator, in->col);
            spkr__free(&c.desc.allocator, in);
            return r;
        }
    }
    c.internal = in;
    *ctx = c;
    return SPKR_OK;
}

/* Whether offset t from the key lies in the STF support of one of the taps
   [ilo, ihi] (gaps between the supports when T > 2 r_s + 1 are never read). */
static int spkr__mahtf_used(int t, int ilo, int ihi, int T, int rs) {
    int i;
    for (i = ilo; i <= ihi; i++)
        if (t - i * T >= -rs && t - i * T <= rs) return 1;
    return 0;
}

/* Makes the cache hold the preliminary frame of every poll the gather of key
   k reads (offsets ilo*T - r_s .. ihi*T + r_s in the stream). Missing frames
   are computed in runs of consecutive polls whose slots are consecutive too,
   one spkr_tfi_range call per run (one sweep through the spikes instead of a
   search per poll and pixel). The ring holds 2*radius + 2 >= the polls read,
   so nothing this key needs is evicted. */
static spkr_result spkr__mahtf_prelims(spkr_mahtf_ctx *c, int k, int ilo, int ihi, int rs) {
    spkr__mahtf_int *in = (spkr__mahtf_int *)c->internal;
    const spkr_stream *s = c->stream;
    int T = c->desc.ltf_interval, t = ilo * T - rs, tend = ihi * T + rs, p, p1, q;
    while (t <= tend) {
        float *f;
        p = k + t;
        if (p < 0 || p >= s->frames || !spkr__mahtf_used(t, ilo, ihi, T, rs)) { t++; continue; }
        if (in->prelim_poll[p % in->ring] == p) { c->stats.prelim_cached++; t++; continue; }
        for (p1 = p; p1 + 1 - k <= tend && p1 + 1 < s->frames && (p1 + 1) % in->ring != 0 &&
                     in->prelim_poll[(p1 + 1) % in->ring] != p1 + 1 && spkr__mahtf_used(p1 + 1 - k, ilo, ihi, T, rs);
             p1++) {
        }
        f = in->prelim + (size_t)(p % in->ring) * in->n;
        for (q = p; q <= p1; q++) in->prelim_poll[q % in->ring] = -1; /* invalid until written */
        if (c->desc.prelim == SPKR_PRELIM_TFI) {
            spkr_result r = spkr_tfi_range(s, p, p1 - p + 1, c->desc.tfi_cycles, 0, f);
            if (r != SPKR_OK) return r;
        } else {
            size_t z;
            for (q = p; q <= p1; q++, f += in->n) {
                const uint8_t *bits = s->bits + (size_t)q * s->frame_bytes;
                for (z = 0; z < in->n; z++) f[z] = (float)((bits[z >> 3] >> (z & 7)) & 1);
            }
        }
        for (q = p; q <= p1; q++) in->prelim_poll[q % in->ring] = q;
        c->stats.prelim_computed += p1 - p + 1;
        t = p1 + 1 - k;
    }
    return SPKR_OK;
}

/* Coarse TFP frame (rates) centred on poll p, cached. Evicts the slot farthest
   from the key poll `near` among those that are not knots of that key (there
   are 2*r_l+3 slots for at most 2*r_l+1 knots), so a frame fetched for this
   key stays valid while the next one is fetched. */
static spkr_result spkr__mahtf_coarse(spkr_mahtf_ctx *c, int p, int near, const float **out) {
    spkr__mahtf_int *in = (spkr__mahtf_int *)c->internal;
    int i, best = 0, bestd = -1;
    spkr_result r;
    for (i = 0; i < in->cring; i++)
        if (in->coarse_poll[i] == p) { *out = in->coarse + (size_t)i * in->n; return SPKR_OK; }
    for (i = 0; i < in->cring; i++) {
        int q = in->coarse_poll[i], d = q < 0 ? 1 << 30 : abs(q - near);
        if (q >= 0 && (q - near) % c->desc.ltf_interval == 0 && d <= in->kr * c->desc.ltf_interval) continue;
        if (d > bestd) { bestd = d; best = i; }
    }
    r = spkr_tfp(c->stream, p, c->desc.coarse_window, in->coarse + (size_t)best * in->n);
    if (r != SPKR_OK) { in->coarse_poll[best] = -1; return r; }
    in->coarse_poll[best] = p;
    *out = in->coarse + (size_t)best * in->n;
    return SPKR_OK;
}

/* THE flow call of this section. i0, i1 in gray levels; u, v hold the initial
   guess and receive the flow; conf receives a confidence in [0,1] (1 everywhere
   when a provider has none). Built-in: section 5's solver with a workspace
   kept in the context, warm-started from u, v. key_ref nonzero says i0 is the
   key's coarse frame, the same image in every such call of one key poll: the
   built-in flow then builds its pyramid once (spkr_flow_set_reference) and
   reuses it (the same pyramid bit for bit, so the same flows). */
static spkr_result spkr__mahtf_flow(spkr_mahtf_ctx *c, int p0, int p1, const float *i0, const float *i1, float *u, float *v,
                                    float *conf, int key_ref) {
    spkr__mahtf_int *in = (spkr__mahtf_int *)c->internal;
    spkr_flow_desc fd = c->desc.flow;
    size_t k;
    c->stats.flows++;
    for (k = 0; k < in->n; k++) conf[k] = 1.0f;
    if (c->desc.flow_fn) return c->desc.flow_fn(c->desc.flow_user, p0, p1, i0, i1, c->width, c->height, u, v, conf);
    fd.use_initial = 1;
    if (!key_ref) {
        in->key_ref = 0; /* this solve overwrites the workspace's reference */
        return spkr_flow_ws(&in->ws, i0, i1, &fd, u, v, conf);
    }
    if (!in->key_ref) {
        spkr_result r = spkr_flow_set_reference(&in->ws, i0, &fd);
        if (r != SPKR_OK) return r;
        in->key_ref = 1;
    }
    return spkr_flow_ws(&in->ws, NULL, i1, &fd, u, v, conf);
}

/* Static-scene shortcut: one flow between the first and the last knot's
   coarse frames, solved at 1/4 resolution only (finest_level 2: 1/16 of the
   pixels; less reduction for images under 192 px), gives the largest displacement over the whole window. Static when
   98% of the pixels move less than static_threshold px over that span: the
   trajectories then stay within the interpolation blur, and every other flow
   is skipped (the knots stay 0). */
static spkr_result spkr__mahtf_is_static(spkr_mahtf_ctx *c, int p0, int p1, const float *a, const float *b, int *is_static) {
    spkr__mahtf_int *in = (spkr__mahtf_int *)c->internal;
    size_t n = in->n, z, over = 0;
    float gs = 255.0f / c->white, lim = c->desc.static_threshold;
    spkr_result r;
    spkr_flow_desc keep = c->desc.flow;
    for (z = 0; z < n; z++) { in->t0[z] = a[z] * gs; in->t1[z] = b[z] * gs; in->t2[z] = 0.0f; in->t3[z] = 0.0f; }
    {   /* coarsest level that keeps >= 48 px on the smaller side (2 = 1/4 on 400x250) */
        int lv = 2, side = c->width < c->height ? c->width : c->height;
        while (lv > 0 && (side >> lv) < 48) lv--;
        if (c->desc.flow.finest_level >= 0 && c->desc.flow.finest_level < lv) c->desc.flow.finest_level = lv;
    }
    r = spkr__mahtf_flow(c, p0, p1, in->t0, in->t1, in->t2, in->t3, in->t5, 0);
    c->desc.flow = keep;
    if (r != SPKR_OK) return r;
    for (z = 0; z < n; z++) {
        float m2 = in->t2[z] * in->t2[z] + in->t3[z] * in->t3[z];
        if (!(m2 <= lim * lim)) over++; /* NaN counts as moving */
    }
    *is_static = over <= n / 50;
    return SPKR_OK;
}

/* Gathers the aligned STF frames of taps [ilo, ihi] along the trajectory of
   knots [klo, khi] (piecewise linear in time, extrapolated past the end
   knots). A sample whose position falls more than half a pixel outside the
   image is skipped (border handling); A_i = acc_i / wsum_i. Returns the sum of
   squared and plain STF weights of the key tap through *q (for the noise bound). */
static spkr_result spkr__mahtf_gather(spkr_mahtf_ctx *c, int k, int ilo, int ihi, int klo, int khi, int rs, float *q) {
    spkr__mahtf_int *in = (spkr__mahtf_int *)c->internal;
    int w = c->width, h = c->height, T = c->desc.ltf_interval, kr = in->kr, t, i;
    size_t n = in->n, z;
    double sw = 0.0, sw2 = 0.0;
    const int bicubic = c->desc.interp == SPKR_INTERP_BICUBIC;
    const float wl = (float)(w - 1), hl = (float)(h - 1); /* below these, x0 + 1 and y0 + 1 are inside */
    spkr_result r = spkr__mahtf_prelims(c, k, ilo, ihi, rs);
    if (r != SPKR_OK) return r;
    for (i = ilo; i <= ihi; i++) {
        memset(in->acc + (size_t)(i + kr) * n, 0, n * sizeof(float));
        memset(in->wsum + (size_t)(i + kr) * n, 0, n * sizeof(float));
    }
    for (t = ilo * T - rs; t <= ihi * T + rs; t++) {
        int p = k + t, seg, x, y, tl = 0, th = -1, ti;
        float frac, tw[2 * SPKR__MAHTF_MAX_RADIUS + 1], *acc[2 * SPKR__MAHTF_MAX_RADIUS + 1], *wsm[2 * SPKR__MAHTF_MAX_RADIUS + 1];
        int tidx[2 * SPKR__MAHTF_MAX_RADIUS + 1];
        const float *f, *ua, *ub, *va, *vb;
        if (p < 0 || p >= c->stream->frames) continue;
        /* taps whose STF support contains t */
        for (i = ilo; i <= ihi; i++)
            if (t - i * T >= -rs && t - i * T <= rs) {
                tidx[++th] = i + kr;
                tw[th] = in->stf_w[t - i * T + rs];
                if (i == 0) { sw += tw[th]; sw2 += (double)tw[th] * tw[th]; }
            }
        if (th < tl) continue;
        SPKR_ASSERT(in->prelim_poll[p % in->ring] == p); /* spkr__mahtf_prelims put it there */
        f = in->prelim + (size_t)(p % in->ring) * n;
        /* segment of the trajectory: floor(t / T), kept inside the knots */
        seg = t >= 0 ? t / T : -((-t + T - 1) / T);
        if (seg > khi - 1) seg = khi - 1;
        if (seg < klo) seg = klo;
        if (khi == klo) seg = klo; /* a single knot (0): no motion known, U = 0 */
        frac = khi == klo ? 0.0f : (float)(t - seg * T) / (float)T;
        ua = in->ku + (size_t)(seg + kr) * n; va = in->kv + (size_t)(seg + kr) * n;
        ub = khi == klo ? ua : ua + n;        vb = khi == klo ? va : va + n;
        for (ti = 0; ti <= th; ti++) { acc[ti] = in->acc + (size_t)tidx[ti] * n; wsm[ti] = in->wsum + (size_t)tidx[ti] * n; }
        for (y = 0, z = 0; y < h; y++)
            for (x = 0; x < w; x++, z++) {
                float px = (float)x + ua[z] + frac * (ub[z] - ua[z]);
                float py = (float)y + va[z] + frac * (vb[z] - va[z]);
                float sv;
                /* more than half a pixel outside: the trajectory left the sensor */
                if (!(px >= -0.5f && py >= -0.5f && px <= (float)w - 0.5f && py <= (float)h - 0.5f)) continue;
                if (!bicubic && px >= 0.0f && py >= 0.0f && px < wl && py < hl) {
                    /* spkr__bilin without its clamps (none applies here): the same arithmetic */
                    int x0 = (int)px, y0 = (int)py;
                    float fx = px - (float)x0, fy = py - (float)y0;
                    const float *r0 = f + (size_t)y0 * w + x0, *r1 = r0 + w;
                    sv = (r0[0] * (1.0f - fx) + r0[1] * fx) * (1.0f - fy) + (r1[0] * (1.0f - fx) + r1[1] * fx) * fy;
                } else {
                    sv = bicubic ? spkr__bicubic(f, w, h, px, py) : spkr__bilin(f, w, h, px, py);
                }
                acc[0][z] += tw[0] * sv;
                wsm[0][z] += tw[0];
                for (ti = 1; ti <= th; ti++) {
                    acc[ti][z] += tw[ti] * sv;
                    wsm[ti][z] += tw[ti];
                }
            }
    }
    for (i = ilo; i <= ihi; i++) {
        float *a = in->acc + (size_t)(i + kr) * n, *ws = in->wsum + (size_t)(i + kr) * n;
        for (z = 0; z < n; z++) a[z] = ws[z] > 0.0f ? a[z] / ws[z] : 0.0f;
    }
    *q = sw > 0.0 ? (float)(sw2 / (sw * sw)) : 1.0f;
    return SPKR_OK;
}

/* Cholesky solve of the SPD system A x = b (n x n, row-major, overwritten).
   Returns 0 when a pivot is not above rel_eps times the largest diagonal
   entry (not numerically positive definite); b then holds garbage. */
static int spkr__chol_solve(double *A, int n, double *b, double rel_eps) {
    int i, j, m;
    double dmax = 0.0;
    for (i = 0; i < n; i++) if (A[i * n + i] > dmax) dmax = A[i * n + i];
    if (!(dmax > 0.0)) return 0;
    for (j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (m = 0; m < j; m++) d -= A[j * n + m] * A[j * n + m];
        if (!(d > rel_eps * dmax)) return 0;
        d = sqrt(d);
        A[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double s = A[i * n + j];
            for (m = 0; m < j; m++) s -= A[i * n + m] * A[j * n + m];
            A[i * n + j] = s / d;
        }
    }
    for (i = 0; i < n; i++) { /* L y = b */
        double s = b[i];
        for (m = 0; m < i; m++) s -= A[i * n + m] * b[m];
        b[i] = s / A[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) { /* L^T x = y */
        double s = b[i];
        for (m = i + 1; m < n; m++) s -= A[m * n + i] * b[m];
        b[i] = s / A[i * n + i];
    }
    return 1;
}

/* TAR weights of one block (eq. 19), written to alpha[0..nt-1] (tap 0 = key).
   With r_j = A_0 - A_j the residual of neighbour j, sum alpha = 1 turns the
   data term into alpha^T R alpha. R is corrected for the key's own noise
   (sigma0^2, which appears in every residual), giving the covariance of the
   tap errors: C_00 = s0, C_0j = 0, C_jl = <r_j r_l> - s0; then
   alpha = (C + eta I)^-1 1 / (1^T (C + eta I)^-1 1), eta = ridge * s0.
   Perfectly aligned taps give uniform weights; a tap that does not match the
   key gets a large C_jj and little weight. Negative weights are clipped to 0
   and the rest renormalised (brightness kept: sum 1). Returns 0 when the
   fit fell back to uniform weights. */
static int spkr__mahtf_fit(const double *mean_rr, int nn, double s0, double ridge, float *alpha) {
    double A[(2 * SPKR__MAHTF_MAX_RADIUS + 1) * (2 * SPKR__MAHTF_MAX_RADIUS + 1)], x[2 * SPKR__MAHTF_MAX_RADIUS + 1];
    int nt = nn + 1, i, j, tries, ok = 0;
    double eta = ridge * s0 + 1e-14, sum; /* 1e-14 rate^2 = (1e-7 spikes/poll)^2: keeps eta > 0 on black blocks */
    for (tries = 0; tries < 6 && !ok; tries++, eta *= 10.0) {
        int p = 0;
        for (i = 0; i < nt * nt; i++) A[i] = 0.0;
        A[0] = s0;
        for (i = 1; i < nt; i++)
            for (j = i; j < nt; j++) {
                A[i * nt + j] = A[j * nt + i] = mean_rr[p++] - s0;
            }
        for (i = 0; i < nt; i++) { A[i * nt + i] += eta; x[i] = 1.0; }
        /* 1e-9: a pivot that small relative to the diagonal means C + eta I has
           lost definiteness to rounding or to a negative noise correction */
        ok = spkr__chol_solve(A, nt, x, 1e-9);
    }
    if (ok) {
        sum = 0.0;
        for (i = 0; i < nt; i++) { if (!(x[i] > 0.0) || x[i] != x[i]) x[i] = 0.0; sum += x[i]; }
        if (!(sum > 0.0) || sum > 1e300) ok = 0;
        else for (i = 0; i < nt; i++) alpha[i] = (float)(x[i] / sum);
    }
    if (!ok) for (i = 0; i < nt; i++) alpha[i] = 1.0f / (float)nt; /* flat or degenerate block */
    return ok;
}

/* LTF over taps [ilo, ihi] (A_i aligned to the key), writes the result into out. */
static void spkr__mahtf_ltf(spkr_mahtf_ctx *c, int ilo, int ihi, float q, float *out) {
    spkr__mahtf_int *in = (spkr__mahtf_int *)c->internal;
    int w = c->width, h = c->height, kr = in->kr, B = c->desc.block, lr = c->desc.local_window / 2;
    int tap[2 * SPKR__MAHTF_MAX_RADIUS + 1], nt = 0, nn, i, j, p, x, y, bw, bh;
    size_t n = in->n, z;
    const float *a0 = in->acc + (size_t)kr * n;
    float *vmean = in->t3, kappa2 = c->desc.occlusion * c->desc.occlusion;
    float rmin = 0.3f; /* a tap sample is valid when it has at least 30% of its STF weight in the image */
    tap[nt++] = kr;
    for (i = ilo; i <= ihi; i++) if (i != 0) tap[nt++] = i + kr;
    nn = nt - 1;
    /* noise bound of the key STF frame: Bernoulli r(1-r) * sum w^2 / (sum w)^2,
       plus 1e-6 rate^2 ((0.001 spikes/poll)^2, far below any reachable noise)
       so black areas have a nonzero scale */
    for (z = 0; z < n; z++) {
        float r = a0[z] < 0.0f ? 0.0f : (a0[z] > 1.0f ? 1.0f : a0[z]);
        in->var[z] = r * (1.0f - r) * q + 1e-6f;
    }
    {
        float wmax[2 * SPKR__MAHTF_MAX_RADIUS + 1];
        for (j = 1; j <= nn; j++) {
            const float *ws = in->wsum + (size_t)tap[j] * n;
            wmax[j] = 0.0f;
            for (z = 0; z < n; z++) if (ws[z] > wmax[j]) wmax[j] = ws[z];
        }
        for (j = 1; j <= nn; j++) {
            float *aj = in->acc + (size_t)tap[j] * n, *m = in->mask + (size_t)(j - 1) * n;
            const float *ws = in->wsum + (size_t)tap[j] * n, *kc = in->kc + (size_t)tap[j] * n;
            for (z = 0; z < n; z++) {
                if (ws[z] < rmin * wmax[j]) { aj[z] = a0[z]; m[z] = 0.0f; } else m[z] = kc[z];
            }
        }
    }
    /* residual products r_j r_l, and the occlusion masks from a 3x3 mean of r_j^2 */
    for (j = 1, p = 0; j <= nn; j++)
        for (i = j; i <= nn; i++, p++) {
            const float *aj = in->acc + (size_t)tap[j] * n, *ai = in->acc + (size_t)tap[i] * n;
            float *rr = in->res + (size_t)p * n;
            for (z = 0; z < n; z++) rr[z] = (a0[z] - aj[z]) * (a0[z] - ai[z]);
            if (i == j && c->desc.occlusion > 0.0f) {
                float *m = in->mask + (size_t)(j - 1) * n, *e = in->t2;
                memcpy(e, rr, n * sizeof(float));
                spkr__box_mean(e, w, h, 1, in->t4, in->col);
                /* full weight up to kappa^2 times the residual variance of a matching tap
                   (2 var: key and tap noise), falling to 0 at twice that */
                for (z = 0; z < n; z++) {
                    float s = e[z] / (kappa2 * 2.0f * in->var[z]);
                    float mm = 2.0f - s;
                    m[z] *= mm < 0.0f ? 0.0f : (mm > 1.0f ? 1.0f : mm);
                }
            }
        }
    for (p = 0; p < nn * (nn + 1) / 2; p++) spkr__box_mean(in->res + (size_t)p * n, w, h, lr, in->t4, in->col);
    memcpy(vmean, in->var, n * sizeof(float));
    spkr__box_mean(vmean, w, h, lr, in->t4, in->col);
    bw = (w + B - 1) / B; bh = (h + B - 1) / B;
    for (y = 0; y < bh; y++)
        for (x = 0; x < bw; x++) {
            int cx = spkr__clampi(x * B + B / 2, 0, w - 1), cy = spkr__clampi(y * B + B / 2, 0, h - 1);
            size_t cz = (size_t)cy * w + cx;
            double rr[(2 * SPKR__MAHTF_MAX_RADIUS) * (2 * SPKR__MAHTF_MAX_RADIUS + 1) / 2], s0 = vmean[cz];
            for (p = 0; p < nn * (nn + 1) / 2; p++) rr[p] = in->res[(size_t)p * n + cz];
            /* the key noise is about half the residual energy of a matching tap (key and
               tap noise add): the data caps the Bernoulli bound. The median over the taps,
               not the minimum: the minimum of noisy estimates is biased low, and a low s0
               over-trusts the key and adds its bias to every tap pair (C_jl = <r_j r_l> - s0),
               which limits what many taps can average (static scene, window 64: 42.9 dB
               with the minimum, 50.9 dB with the median; docs/mahtf.md) */
            {
                double half[2 * SPKR__MAHTF_MAX_RADIUS];
                int hi, cnt = 0;
                for (j = 1, p = 0; j <= nn; j++) { /* insertion sort of rr_jj / 2 */
                    double v = rr[p] * 0.5;
                    for (hi = cnt++; hi > 0 && half[hi - 1] > v; hi--) half[hi] = half[hi - 1];
                    half[hi] = v;
                    p += nn - j + 1;
                }
                if (cnt > 0 && half[(cnt - 1) / 2] < s0) s0 = half[(cnt - 1) / 2];
            }
            if (s0 < 1e-8) s0 = 1e-8; /* rate^2: (1e-4 spikes/poll)^2, keeps the ridge scale positive */
            if (!spkr__mahtf_fit(rr, nn, s0, c->desc.ridge, in->alpha + ((size_t)y * bw + x) * nt))
                c->stats.blocks_fallback++;
        }
    /* blend the block weights bilinearly between block centres (no seams) */
    for (y = 0, z = 0; y < h; y++) {
        float fy = ((float)y - (float)(B / 2)) / (float)B;
        int y0, y1;
        float wy;
        fy = fy < 0.0f ? 0.0f : (fy > (float)(bh - 1) ? (float)(bh - 1) : fy);
        y0 = (int)fy; y1 = y0 + 1 < bh ? y0 + 1 : y0; wy = fy - (float)y0;
        for (x = 0; x < w; x++, z++) {
            float fx = ((float)x - (float)(B / 2)) / (float)B, wx, num = 0.0f, den = 0.0f, v;
            int x0, x1;
            const float *a00, *a01, *a10, *a11;
            fx = fx < 0.0f ? 0.0f : (fx > (float)(bw - 1) ? (float)(bw - 1) : fx);
            x0 = (int)fx; x1 = x0 + 1 < bw ? x0 + 1 : x0; wx = fx - (float)x0;
            a00 = in->alpha + ((size_t)y0 * bw + x0) * nt; a01 = in->alpha + ((size_t)y0 * bw + x1) * nt;
            a10 = in->alpha + ((size_t)y1 * bw + x0) * nt; a11 = in->alpha + ((size_t)y1 * bw + x1) * nt;
            for (j = 0; j < nt; j++) {
                float al = (a00[j] * (1.0f - wx) + a01[j] * wx) * (1.0f - wy) + (a10[j] * (1.0f - wx) + a11[j] * wx) * wy;
                float m = j == 0 ? 1.0f : in->mask[(size_t)(j - 1) * n + z];
                num += al * m * in->acc[(size_t)tap[j] * n + z];
                den += al * m;
            }
            /* den >= the key weight; under 1e-3 the taps left are too few to trust */
            v = den > 1e-3f ? num / den : a0[z];
            out[z] = v;
        }
    }
}

static spkr_result spkr__mahtf_stage(spkr_mahtf_ctx *c, int done) {
    if (c->desc.progress && c->desc.progress(c->desc.progress_user, done, 5)) return SPKR_ERROR_CANCELLED;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_mahtf_frame(spkr_mahtf_ctx *c, int k, float *rate) {
    spkr__mahtf_int *in;
    int T, kr, rs, ilo, ihi, klo, khi, i, sgn, moving = 1;
    size_t n, z;
    float q, gs;
    spkr_result r;
    const float *ck, *cj;
    if (!c || !c->internal || !rate) return SPKR_ERROR_INVALID_ARGUMENT;
    if (k < 0 || k >= c->stream->frames) return SPKR_ERROR_OUT_OF_RANGE;
    in = (spkr__mahtf_int *)c->internal;
    n = in->n; T = c->desc.ltf_interval; kr = in->kr; rs = spkr__mahtf_rs(c);
    memset(&c->stats, 0, sizeof(c->stats));
    in->key_ref = 0; /* a new key: its coarse frame is not in the flow workspace yet */
    gs = 255.0f / c->white;
    /* taps whose centre lies in the stream: the window shrinks at the ends */
    ilo = -(k / T) < -kr ? -kr : -(k / T);
    ihi = (c->stream->frames - 1 - k) / T > kr ? kr : (c->stream->frames - 1 - k) / T;
    klo = ilo; khi = ihi;
    if (c->desc.method == SPKR_MAHTF_STF_ONLY) { ilo = ihi = 0; } /* knots +-1 still give the motion */
    klo = klo < -1 ? -1 : klo; khi = khi > 1 && c->desc.method == SPKR_MAHTF_STF_ONLY ? 1 : khi;
    if (c->desc.method != SPKR_MAHTF_STF_ONLY) { klo = ilo; khi = ihi; }
    c->stats.taps = ihi - ilo + 1;
    for (i = klo; i <= khi; i++) {
        float *kc = in->kc + (size_t)(i + kr) * n;
        memset(in->ku + (size_t)(i + kr) * n, 0, n * sizeof(float));
        memset(in->kv + (size_t)(i + kr) * n, 0, n * sizeof(float));
        for (z = 0; z < n; z++) kc[z] = 1.0f;
    }
    if ((r = spkr__mahtf_stage(c, 1)) != SPKR_OK) return r;
    /* 1-2: coarse frames and motion from the key to every knot */
    if (klo == khi) moving = 0;
    if (moving && !c->desc.force_full) {
        const float *a, *b;
        int st = 0;
        if ((r = spkr__mahtf_coarse(c, k + klo * T, k, &a)) != SPKR_OK) return r;
        if ((r = spkr__mahtf_coarse(c, k + khi * T, k, &b)) != SPKR_OK) return r;
        if ((r = spkr__mahtf_is_static(c, k + klo * T, k + khi * T, a, b, &st)) != SPKR_OK) return r;
        if (st) { moving = 0; c->stats.is_static = 1; }
    }
    if (moving) {
        for (i = 1; i <= (klo < -khi ? -klo : khi); i++)
            for (sgn = -1; sgn <= 1; sgn += 2) {
                int j = sgn * i;
                float *u = in->ku + (size_t)(j + kr) * n, *v = in->kv + (size_t)(j + kr) * n;
                if (j < klo || j > khi) continue;
                if ((r = spkr__mahtf_coarse(c, k, k, &ck)) != SPKR_OK) return r;
                for (z = 0; z < n; z++) in->t0[z] = ck[z] * gs;
                if ((r = spkr__mahtf_coarse(c, k + j * T, k, &cj)) != SPKR_OK) return r;
                for (z = 0; z < n; z++) in->t1[z] = cj[z] * gs;
                if (i >= 2) { /* initial guess: constant velocity from the previous knot */
                    /* the previous knot is j - sgn: n floats back for sgn = +1, forward for -1
                       (not u - (size_t)sgn * n: a pointer minus 2^64 - n is undefined) */
                    const float *pu = sgn > 0 ? u - n : u + n, *pv = sgn > 0 ? v - n : v + n;
                    float s = (float)i / (float)(i - 1);
                    for (z = 0; z < n; z++) { u[z] = pu[z] * s; v[z] = pv[z] * s; }
                }
                if ((r = spkr__mahtf_flow(c, k, k + j * T, in->t0, in->t1, u, v, in->kc + (size_t)(j + kr) * n, 1)) != SPKR_OK)
                    return r;
            }
    }
    if ((r = spkr__mahtf_stage(c, 2)) != SPKR_OK) return r;
    /* 3: aligned STF frames */
    if ((r = spkr__mahtf_gather(c, k, ilo, ihi, klo, khi, rs, &q)) != SPKR_OK) return r;
    if ((r = spkr__mahtf_stage(c, 3)) != SPKR_OK) return r;
    /* 4: refined motion on the STF frames */
    if (c->desc.method == SPKR_MAHTF_FULL && moving && !c->desc.no_refine && ihi > ilo) {
        const float *a0 = in->acc + (size_t)kr * n;
        int need = 1;
        if (!c->desc.force_full) {
            /* small-motion shortcut: every tap already matches the key within
               1.2 times the residual noise bound (2 var): nothing to refine */
            double vs = 0.0;
            for (z = 0; z < n; z++) {
                float rr = a0[z] < 0.0f ? 0.0f : (a0[z] > 1.0f ? 1.0f : a0[z]);
                vs += 2.0 * (rr * (1.0f - rr) * q + 1e-6f);
            }
            need = 0;
            for (i = ilo; i <= ihi && !need; i++) {
                const float *ai = in->acc + (size_t)(i + kr) * n;
                double e = 0.0;
                if (i == 0) continue;
                for (z = 0; z < n; z++) e += ((double)a0[z] - ai[z]) * ((double)a0[z] - ai[z]);
                if (e > 1.2 * vs) need = 1;
            }
            if (!need) c->stats.refine_skipped = 1;
        }
        if (need) {
            for (i = ilo; i <= ihi; i++) {
                float *u = in->ku + (size_t)(i + kr) * n, *v = in->kv + (size_t)(i + kr) * n;
                const float *ai = in->acc + (size_t)(i + kr) * n, *wi = in->wsum + (size_t)(i + kr) * n;
                int x, y;
                if (i == 0) continue;
                for (z = 0; z < n; z++) {
                    in->t0[z] = a0[z] * gs;
                    in->t1[z] = (wi[z] > 0.0f ? ai[z] : a0[z]) * gs; /* no sample: no false edge */
                    in->t2[z] = 0.0f; in->t3[z] = 0.0f;
                }
                /* the refined flow's confidence replaces the coarse one: it judges the aligned frames */
                if ((r = spkr__mahtf_flow(c, k, k + i * T, in->t0, in->t1, in->t2, in->t3, in->kc + (size_t)(i + kr) * n, 0)) != SPKR_OK)
                    return r;
                /* compose: new U(z) = d(z) + U(z + d(z)) */
                memcpy(in->t0, u, n * sizeof(float)); memcpy(in->t1, v, n * sizeof(float));
                for (y = 0, z = 0; y < c->height; y++)
                    for (x = 0; x < c->width; x++, z++) {
                        float px = (float)x + in->t2[z], py = (float)y + in->t3[z];
                        u[z] = in->t2[z] + spkr__bilin(in->t0, c->width, c->height, px, py);
                        v[z] = in->t3[z] + spkr__bilin(in->t1, c->width, c->height, px, py);
                    }
            }
            if ((r = spkr__mahtf_gather(c, k, ilo, ihi, klo, khi, rs, &q)) != SPKR_OK) return r;
        }
    }
    if ((r = spkr__mahtf_stage(c, 4)) != SPKR_OK) return r;
    /* 5: long-term filtering */
    if (c->desc.method != SPKR_MAHTF_STF_ONLY && ihi > ilo) {
        spkr__mahtf_ltf(c, ilo, ihi, q, rate);
    } else {
        memcpy(rate, in->acc + (size_t)kr * n, n * sizeof(float));
    }
    for (z = 0; z < n; z++) { /* spikes per poll: 0..1; NaN (cannot happen, but never leaves) -> 0 */
        float v = rate[z];
        rate[z] = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
    }
    return spkr__mahtf_stage(c, 5);
}

SPKRDEF spkr_result spkr_mahtf(const spkr_stream *s, int k, const spkr_mahtf_desc *desc, float *rate) {
    spkr_mahtf_ctx c;
    spkr_result r;
    if (!rate) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr_mahtf_init(&c, s, desc);
    if (r != SPKR_OK) return r;
    r = spkr_mahtf_frame(&c, k, rate);
    spkr_mahtf_free(&c);
    return r;
}

/* ======================================================================== */
/* 7. Camera capture                                                        */
/* ======================================================================== */

#ifdef SPIKERECON_WITH_HIDAPI
#include <hidapi.h> /* Debian: libhidapi-dev, build with -I/usr/include/hidapi */
#endif

/* --- framer ------------------------------------------------------------ */

/* The built-in check: masked, shifted tag value == row. */
static int spkr__row_tag_default(const spkr_framer *f, const uint8_t *tag, int tag_bytes, int row) {
    int n = tag_bytes < 4 ? tag_bytes : 4, i;
    uint32_t v = 0, mask;
    for (i = 0; i < n; i++) {
        if (f->tag_big_endian) v = (v << 8) | tag[i];
        else v |= (uint32_t)tag[i] << (8 * i);
    }
    mask = f->tag_mask ? f->tag_mask : (n >= 4 ? 0xFFFFFFFFu : (uint32_t)((1u << (8 * n)) - 1u));
    return ((v & mask) >> f->tag_shift) == (uint32_t)row;
}

SPKRDEF spkr_result spkr_framer_init(spkr_framer *f, const spkr_framer_desc *desc) {
    spkr_framer nf;
    spkr_result r;
    if (!f || !desc || desc->tag_shift < 0 || desc->tag_shift > 31) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&nf, 0, sizeof(nf));
    r = spkr_decoder_init(&nf.dec, &desc->format, &desc->allocator);
    if (r != SPKR_OK) return r;
    nf.tag_fn = desc->tag_fn;
    nf.tag_user = desc->tag_user;
    nf.tag_mask = desc->tag_mask;
    nf.tag_shift = desc->tag_shift;
    nf.tag_big_endian = desc->tag_big_endian;
    nf.strict = desc->strict != 0;
    if (nf.dec.format.row_tag_bits > 0) { /* tagged rows: hold up to two stored frames */
        nf.row_data = (size_t)nf.dec.format.width / 8u;
        nf.row_stride = nf.row_data + (size_t)nf.dec.format.row_tag_bits / 8u;
        if (!spkr__mul_size(nf.dec.stored_frame_bytes, 2, &nf.capacity)) r = SPKR_ERROR_TOO_BIG;
        else if (!(nf.buf = (uint8_t *)spkr__alloc(&nf.dec.allocator, nf.capacity))) r = SPKR_ERROR_OUT_OF_MEMORY;
        if (r != SPKR_OK) { spkr_decoder_free(&nf.dec); return r; }
    }
    *f = nf;
    return SPKR_OK;
}

typedef struct spkr__stop_ctx { spkr_frame_fn fn; void *user; int stop; } spkr__stop_ctx;
static int spkr__stop_frame(void *user, const uint8_t *frame, int64_t index) {
    spkr__stop_ctx *c = (spkr__stop_ctx *)user;
    c->stop = c->fn(c->user, frame, index) != 0;
    return c->stop;
}

/* Examines the held bytes: validates rows from buf[start], drops one byte at
   a time on a mismatch, emits whole frames. Returns when more bytes are needed
   or on_frame asked to stop (ctx->stop). */
static spkr_result spkr__framer_scan(spkr_framer *f, spkr__stop_ctx *ctx) {
    size_t frame = f->dec.stored_frame_bytes, used;
    int height = f->dec.format.height, tag_bytes = f->dec.format.row_tag_bits / 8;
    spkr_result r;
    for (;;) {
        const uint8_t *tag;
        int ok;
        if (f->end - f->start < (size_t)(f->rows_ok + 1) * f->row_stride) return SPKR_OK; /* need more */
        tag = f->buf + f->start + (size_t)f->rows_ok * f->row_stride + f->row_data;
        ok = f->tag_fn ? f->tag_fn(f->tag_user, tag, tag_bytes, f->rows_ok)
                       : spkr__row_tag_default(f, tag, tag_bytes, f->rows_ok);
        if (!ok) { /* not a frame start here after all: drop its first byte, look again from the next */
            f->start++;
            f->run++;
            f->stats.bytes_dropped++;
            f->rows_ok = 0;
            continue;
        }
        if (++f->rows_ok < height) continue;
        f->rows_ok = 0;
        if (f->run > 0) { /* the end of a run of dropped bytes */
            f->stats.resyncs++;
            f->stats.frames_dropped += (int64_t)((f->run + frame / 2u) / frame);
            f->run = 0;
            if (f->strict) { /* its first rows may hold inserted bytes: drop it, keep the lock */
                f->start += frame;
                f->stats.bytes_dropped += frame;
                f->stats.frames_dropped++;
                continue;
            }
        }
        /* a whole validated frame: the decoder turns it into an upright one */
        r = spkr_decoder_push(&f->dec, f->buf + f->start, frame, spkr__stop_frame, ctx, &used);
        if (r != SPKR_OK) return r;
        SPKR_ASSERT(used == frame);
        f->start += frame;
        f->stats.frames_out = f->dec.frames_out;
        if (ctx->stop) return SPKR_OK;
    }
}

SPKRDEF spkr_result spkr_framer_push(spkr_framer *f, const void *data, size_t size, spkr_frame_fn on_frame,
                                     void *user, size_t *consumed) {
    const uint8_t *p = (const uint8_t *)data;
    size_t taken = 0;
    spkr__stop_ctx ctx;
    spkr_result r;
    if (consumed) *consumed = 0;
    if (!f || !f->dec.pending || (!data && size) || !on_frame) return SPKR_ERROR_INVALID_ARGUMENT;
    if (!f->buf) { /* no row tags, nothing to check: the push decoder alone */
        r = spkr_decoder_push(&f->dec, data, size, on_frame, user, &taken);
        f->stats.bytes_in += taken;
        f->stats.frames_out = f->dec.frames_out;
        if (consumed) *consumed = taken;
        return r;
    }
    ctx.fn = on_frame;
    ctx.user = user;
    ctx.stop = 0;
    for (;;) {
        size_t n;
        r = spkr__framer_scan(f, &ctx);
        if (r != SPKR_OK || ctx.stop || taken == size) break;
        /* the scan wants more than is held, which is less than one frame: compact and refill */
        if (f->start > 0) {
            memmove(f->buf, f->buf + f->start, f->end - f->start);
            f->end -= f->start;
            f->start = 0;
        }
        n = f->capacity - f->end;
        if (n > size - taken) n = size - taken;
        memcpy(f->buf + f->end, p + taken, n);
        f->end += n;
        taken += n;
        f->stats.bytes_in += n;
    }
    if (consumed) *consumed = taken;
    return r;
}

SPKRDEF size_t spkr_framer_pending(const spkr_framer *f) {
    if (!f) return 0;
    return f->buf ? f->end - f->start : spkr_decoder_pending(&f->dec);
}

SPKRDEF spkr_result spkr_framer_stats(const spkr_framer *f, spkr_capture_stats *out) {
    size_t frame;
    if (!f || !out || !f->dec.pending) return SPKR_ERROR_INVALID_ARGUMENT;
    *out = f->stats;
    frame = f->dec.stored_frame_bytes;
    if (f->run > 0) { /* the open run, as counted when a frame ends it (not the frame strict drops then) */
        out->resyncs++;
        out->frames_dropped += (int64_t)((f->run + frame / 2u) / frame);
    }
    return SPKR_OK;
}

SPKRDEF void spkr_framer_free(spkr_framer *f) {
    if (!f) return;
    spkr__free(&f->dec.allocator, f->buf);
    spkr_decoder_free(&f->dec);
    memset(f, 0, sizeof(*f));
}

/* --- reader: transport -> framer --------------------------------------- */

/* Appends text to the error buffer (always NUL-terminated). */
static void spkr__cam_error(spkr_camera *cam, const char *text) {
    size_t len = strlen(cam->error), room = sizeof(cam->error) - 1u - len, n = strlen(text);
    if (n > room) n = room;
    memcpy(cam->error + len, text, n);
    cam->error[len + n] = '\0';
}

#ifdef SPIKERECON_WITH_HIDAPI
static void spkr__cam_error_wide(spkr_camera *cam, const wchar_t *text) {
    char narrow[128];
    size_t i;
    if (!text) return;
    for (i = 0; i + 1 < sizeof(narrow) && text[i]; i++)
        narrow[i] = text[i] > 0 && text[i] < 128 ? (char)text[i] : '?';
    narrow[i] = '\0';
    spkr__cam_error(cam, narrow);
}
static void spkr__cam_error_hex4(spkr_camera *cam, unsigned v) {
    static const char hex[] = "0123456789abcdef";
    char s[5];
    s[0] = hex[(v >> 12) & 15]; s[1] = hex[(v >> 8) & 15]; s[2] = hex[(v >> 4) & 15]; s[3] = hex[v & 15]; s[4] = '\0';
    spkr__cam_error(cam, s);
}
#endif

/* Frees what c holds and leaves *cam empty with the error text. */
static spkr_result spkr__cam_fail(spkr_camera *cam, spkr_camera *c, spkr_result r, const char *text) {
    spkr__free(&c->framer.dec.allocator, c->report);
    spkr_framer_free(&c->framer);
    memcpy(cam->error, c->error, sizeof(cam->error));
    memset(cam, 0, offsetof(spkr_camera, error));
    if (text) spkr__cam_error(cam, text);
    return r;
}

SPKRDEF spkr_result spkr_camera_open(spkr_camera *cam, const spkr_camera_desc *desc) {
    spkr_camera c;
    spkr_result r;
    if (!cam) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&c, 0, sizeof(c));
    if (!desc) return spkr__cam_fail(cam, &c, SPKR_ERROR_INVALID_ARGUMENT, "no camera description");
    c.report_bytes = desc->report_bytes ? desc->report_bytes : 1024;
    c.report_skip = desc->report_skip_bytes;
    if (c.report_bytes < 1 || c.report_bytes > (1 << 24) || c.report_skip < 0 || c.report_skip >= c.report_bytes)
        return spkr__cam_fail(cam, &c, SPKR_ERROR_INVALID_ARGUMENT, "bad report_bytes or report_skip_bytes");
    r = spkr_framer_init(&c.framer, &desc->framer);
    if (r != SPKR_OK) {
        spkr__cam_error(&c, "bad stream format: ");
        return spkr__cam_fail(cam, &c, r, spkr_result_string(r));
    }
    c.report = (uint8_t *)spkr__alloc(&c.framer.dec.allocator, (size_t)c.report_bytes);
    if (!c.report) return spkr__cam_fail(cam, &c, SPKR_ERROR_OUT_OF_MEMORY, "out of memory");
    if (desc->read_fn) {
        c.read_fn = desc->read_fn;
        c.read_user = desc->read_user;
    } else {
#ifdef SPIKERECON_WITH_HIDAPI
        hid_device *h;
        if (desc->path) {
            h = hid_open_path(desc->path);
        } else {
            wchar_t serial[128];
            size_t i = 0;
            if (desc->serial)
                for (; i + 1 < sizeof(serial) / sizeof(serial[0]) && desc->serial[i]; i++)
                    serial[i] = (wchar_t)(unsigned char)desc->serial[i];
            serial[i] = 0;
            h = hid_open(desc->vendor_id, desc->product_id, desc->serial ? serial : NULL);
        }
        if (!h) {
            spkr__cam_error(&c, "cannot open HID device ");
            if (desc->path) spkr__cam_error(&c, desc->path);
            else {
                spkr__cam_error_hex4(&c, desc->vendor_id);
                spkr__cam_error(&c, ":");
                spkr__cam_error_hex4(&c, desc->product_id);
            }
#if defined(HID_API_VERSION) && HID_API_VERSION >= HID_API_MAKE_VERSION(0, 10, 0)
            spkr__cam_error(&c, ": ");
            spkr__cam_error_wide(&c, hid_error(NULL));
#endif
            return spkr__cam_fail(cam, &c, SPKR_ERROR_DEVICE, NULL);
        }
        c.hid = h;
#else
        return spkr__cam_fail(cam, &c, SPKR_ERROR_UNSUPPORTED,
                              "no HID support in this build (compile the implementation with SPIKERECON_WITH_HIDAPI)");
#endif
    }
    *cam = c;
    return SPKR_OK;
}

/* One read from the transport into cam->report: bytes, 0 on timeout, -1 on failure (error set). */
static int spkr__cam_transport(spkr_camera *cam, int timeout_ms) {
    int n;
    if (cam->read_fn) {
        n = cam->read_fn(cam->read_user, cam->report, cam->report_bytes, timeout_ms);
        if (n >= 0 && n <= cam->report_bytes) return n;
        spkr__cam_error(cam, n < 0 ? "transport read failed" : "transport returned more bytes than asked for");
        return -1;
    }
#ifdef SPIKERECON_WITH_HIDAPI
    if (cam->hid) {
        n = hid_read_timeout((hid_device *)cam->hid, cam->report, (size_t)cam->report_bytes, timeout_ms);
        if (n >= 0) return n;
        spkr__cam_error(cam, "HID read failed: ");
        spkr__cam_error_wide(cam, hid_error((hid_device *)cam->hid));
        return -1;
    }
#endif
    spkr__cam_error(cam, "camera is not open");
    return -1;
}

typedef struct spkr__cam_ctx { spkr_frame_fn fn; void *user; int max, count, stop; } spkr__cam_ctx;
static int spkr__cam_frame(void *user, const uint8_t *frame, int64_t index) {
    spkr__cam_ctx *c = (spkr__cam_ctx *)user;
    c->count++;
    if (c->fn(c->user, frame, index)) c->stop = 1;
    return c->stop || c->count >= c->max;
}

SPKRDEF spkr_result spkr_camera_read(spkr_camera *cam, spkr_frame_fn on_frame, void *user, int max_frames,
                                     int timeout_ms, int *frames) {
    spkr__cam_ctx ctx;
    spkr_result r;
    if (frames) *frames = 0;
    if (!cam || !cam->report || !on_frame || max_frames <= 0) return SPKR_ERROR_INVALID_ARGUMENT;
    cam->error[0] = '\0';
    ctx.fn = on_frame;
    ctx.user = user;
    ctx.max = max_frames;
    ctx.count = ctx.stop = 0;
    for (;;) {
        size_t used = 0;
        int n;
        /* what is left of the last report (at least the bytes the framer holds) */
        r = spkr_framer_push(&cam->framer, cam->report + cam->report_pos, (size_t)(cam->report_end - cam->report_pos),
                             spkr__cam_frame, &ctx, &used);
        if (r != SPKR_OK) break;
        cam->report_pos += (int)used;
        if (ctx.stop || ctx.count >= max_frames) break;
        n = spkr__cam_transport(cam, timeout_ms);
        if (n < 0) { r = SPKR_ERROR_DEVICE; break; }
        if (n == 0) break; /* nothing within timeout_ms, or the source ended */
        cam->report_pos = n < cam->report_skip ? n : cam->report_skip;
        cam->report_end = n;
    }
    if (frames) *frames = ctx.count;
    return r;
}

SPKRDEF spkr_result spkr_camera_stats(const spkr_camera *cam, spkr_capture_stats *out) {
    if (!cam) return SPKR_ERROR_INVALID_ARGUMENT;
    return spkr_framer_stats(&cam->framer, out);
}

SPKRDEF const char *spkr_camera_error(const spkr_camera *cam) {
    if (!cam) return "no camera";
    return cam->error;
}

SPKRDEF void spkr_camera_close(spkr_camera *cam) {
    if (!cam) return;
#ifdef SPIKERECON_WITH_HIDAPI
    if (cam->hid) hid_close((hid_device *)cam->hid);
#endif
    spkr__free(&cam->framer.dec.allocator, cam->report);
    spkr_framer_free(&cam->framer);
    memset(cam, 0, sizeof(*cam));
}

/* ======================================================================== */
/* 8. Evaluation                                                            */
/* ======================================================================== */

/* PSNR of a mean squared error in gray levels^2; 100 dB cap for (near) identical images. */
static double spkr__psnr_of_mse(double mse) {
    if (mse < 255.0 * 255.0 * 1e-10) return 100.0;
    return 10.0 * log10(255.0 * 255.0 / mse);
}

SPKRDEF double spkr_psnr(const float *a, const float *b, size_t n) {
    double se = 0.0;
    size_t k;
    if (!a || !b || n == 0) return 0.0;
    for (k = 0; k < n; k++) { double d = (double)a[k] - b[k]; se += d * d; }
    return spkr__psnr_of_mse(se / (double)n);
}

SPKRDEF double spkr_psnr_u8(const uint8_t *a, const uint8_t *b, size_t n) {
    double se = 0.0;
    size_t k;
    if (!a || !b || n == 0) return 0.0;
    for (k = 0; k < n; k++) { double d = (double)a[k] - b[k]; se += d * d; }
    return spkr__psnr_of_mse(se / (double)n);
}

/* Separable Gaussian SSIM: window sums of a, b, a^2, b^2, ab by two 1-D passes. */
SPKRDEF double spkr_ssim(const float *a, const float *b, int width, int height) {
    return spkr_ssim_alloc(a, b, width, height, NULL);
}

SPKRDEF double spkr_ssim_alloc(const float *a, const float *b, int width, int height, const spkr_allocator *allocator) {
    const double c1 = (0.01 * 255) * (0.01 * 255), c2 = (0.03 * 255) * (0.03 * 255);
    double g[11], gs = 0.0, total = 0.0;
    size_t n;
    double *buf, *tmp;
    int x, y, i, ch, x0, x1, y0, y1, count = 0;
    if (!a || !b || width <= 0 || height <= 0) return 0.0;
    for (i = 0; i < 11; i++) { g[i] = exp(-(i - 5) * (i - 5) / (2.0 * 1.5 * 1.5)); gs += g[i]; }
    for (i = 0; i < 11; i++) g[i] /= gs;
    if (!spkr__mul_size((size_t)width, (size_t)height, &n) || n > SIZE_MAX / (6 * sizeof(double))) return 0.0;
    buf = (double *)spkr__alloc(allocator, n * 5 * sizeof(double));
    tmp = (double *)spkr__alloc(allocator, n * sizeof(double));
    if (!buf || !tmp) { spkr__free(allocator, buf); spkr__free(allocator, tmp); return 0.0; }
    /* window fits: centres [5, size-6]; for images under 11 px use every pixel and clip */
    x0 = width >= 11 ? 5 : 0;  x1 = width >= 11 ? width - 6 : width - 1;
    y0 = height >= 11 ? 5 : 0; y1 = height >= 11 ? height - 6 : height - 1;
    for (ch = 0; ch < 5; ch++) {
        double *out = buf + (size_t)ch * n;
        for (y = 0; y < height; y++)
            for (x = 0; x < width; x++) {
                double s = 0.0, ws = 0.0;
                for (i = -5; i <= 5; i++) {
                    int xx = x + i;
                    size_t k;
                    double va, vb, v;
                    if (xx < 0 || xx >= width) continue;
                    k = (size_t)y * width + xx;
                    va = a[k]; vb = b[k];
                    v = ch == 0 ? va : ch == 1 ? vb : ch == 2 ? va * va : ch == 3 ? vb * vb : va * vb;
                    s += g[i + 5] * v; ws += g[i + 5];
                }
                tmp[(size_t)y * width + x] = s / ws;
            }
        for (y = y0; y <= y1; y++)
            for (x = x0; x <= x1; x++) {
                double s = 0.0, ws = 0.0;
                for (i = -5; i <= 5; i++) {
                    int yy = y + i;
                    if (yy < 0 || yy >= height) continue;
                    s += g[i + 5] * tmp[(size_t)yy * width + x]; ws += g[i + 5];
                }
                out[(size_t)y * width + x] = s / ws;
            }
    }
    for (y = y0; y <= y1; y++)
        for (x = x0; x <= x1; x++) {
            size_t k = (size_t)y * width + x;
            double ma = buf[k], mb = buf[n + k];
            double va = buf[2 * n + k] - ma * ma, vb = buf[3 * n + k] - mb * mb, cov = buf[4 * n + k] - ma * mb;
            total += ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
            count++;
        }
    spkr__free(allocator, buf);
    spkr__free(allocator, tmp);
    return count ? total / count : 0.0;
}

#endif /* SPIKERECON_IMPLEMENTATION_DONE */
#endif /* SPIKERECON_IMPLEMENTATION */

/*
------------------------------------------------------------------------------
MIT License

Copyright (c) 2026 the spikerecon authors

Permission is hereby granted, free of charge, to any person obtaining a copy of
this software and associated documentation files (the "Software"), to deal in
the Software without restriction, including without limitation the rights to
use, copy, modify, merge, publish, distribute, sublicense, and/or sell copies
of the Software, and to permit persons to whom the Software is furnished to do
so, subject to the following conditions:

The above copyright notice and this permission notice shall be included in all
copies or substantial portions of the Software.

THE SOFTWARE IS PROVIDED "AS IS", WITHOUT WARRANTY OF ANY KIND, EXPRESS OR
IMPLIED, INCLUDING BUT NOT LIMITED TO THE WARRANTIES OF MERCHANTABILITY,
FITNESS FOR A PARTICULAR PURPOSE AND NONINFRINGEMENT. IN NO EVENT SHALL THE
AUTHORS OR COPYRIGHT HOLDERS BE LIABLE FOR ANY CLAIM, DAMAGES OR OTHER
LIABILITY, WHETHER IN AN ACTION OF CONTRACT, TORT OR OTHERWISE, ARISING FROM,
OUT OF OR IN CONNECTION WITH THE SOFTWARE OR THE USE OR OTHER DEALINGS IN THE
SOFTWARE.
------------------------------------------------------------------------------
*/
