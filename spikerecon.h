/* spikerecon.h - v0.2.0 - spike camera image reconstruction - MIT licence (end of file)

   Turns the binary output of a spike camera (integrate-and-fire pixels read
   at 20-40 kHz, e.g. the PKU 400x250 camera) into images of high-speed scenes.

   Do this:
       #define SPIKERECON_IMPLEMENTATION
   before you include this file in *one* C or C++ file to create the
   implementation. Every other file includes it without the define.

   QUICK START: one reconstructor for every method, fed frames in order
       spkr_recon_desc rd = SPKR_ZERO_INIT;       // zero = MAHTF, the paper's parameters
       spkr_recon r;
       rd.width = 400; rd.height = 250;
       rd.white_rate = 0.6f;                      // spikes per poll of white (0 = estimate it)
       spkr_recon_init(&r, &rd);                  // keeps only the frames its window needs
       for (each upright packed frame f of the stream, in order) {   // decoder, camera, simulator...
           spkr_recon_push(&r, f);
           while (spkr_recon_ready(&r, r.want) == SPKR_OK)          // r.latency polls behind the newest
               spkr_recon_frame_gray(&r, r.want, gray);            // width*height gray levels; want + 1
       }
       spkr_recon_finish(&r);                     // the stream ended: its last polls become ready
       while (spkr_recon_ready(&r, r.want) == SPKR_OK) spkr_recon_frame_gray(&r, r.want, gray);
       spkr_recon_free(&r);
   Bytes of a file decode straight into it, the decoder stopping whenever the
   reconstructor is full (so no frame a wanted poll needs is dropped):
       while (n > 0) {
           spkr_decoder_push(&dec, bytes, n, spkr_recon_push_fn, &r, &used);
           bytes += used; n -= used;
           while (spkr_recon_ready(&r, r.want) == SPKR_OK) spkr_recon_frame_gray(&r, r.want, gray);
       }
   For a stream already in memory, spkr_reconstruct(&stream, poll, &rd, rate) does one poll.

   CONFIGURATION MACROS (define before including)
       SPIKERECON_IMPLEMENTATION  emit the implementation (one translation unit)
       SPIKERECON_STATIC          make every function static (private copy)
       SPKR_NO_STDIO              drop the file helpers (spkr_*_file); the rest
                                  works from memory, callbacks and push decoding
       SPKR_NO_THREADS            no worker threads (spkr_recon_desc.workers is
                                  then always 1); otherwise POSIX threads (link
                                  with -pthread) or, on _WIN32, Windows threads
       SPKR_MAX_DIMENSION         largest accepted width or height (default 16384)
       SPKR_MAX_PIXELS            largest accepted width*height (default 1<<26)
       SPKR_MAX_FRAMES            largest frame count of a stream in memory (default 1<<24)
       SPKR_ASSERT(x)             internal assertion (default: assert.h)
       SPKR_DEBUG                 also check the invariants of the hot loops (a check
                                  per pixel or frame word: for tests and fuzzing)
       SPKR_NO_SIMD               scalar code only (the SSE2 paths give the same bits)
       SPIKERECON_WITH_HIDAPI     (implementation file) camera capture from HID
                                  devices through hidapi: include path
                                  /usr/include/hidapi, link -lhidapi-hidraw or
                                  -lhidapi-libusb; the application calls
                                  hid_init / hid_exit. Without it the camera
                                  reader still runs on a custom transport.

   UNITS
       Time is counted in polls (one camera read-out, 25 us at 40 kHz). Light is
       inferred in spikes per poll (0..1). Images are gray levels 0..255: a pixel
       of gray g fires about white_rate * g / 255 spikes per poll.

   MEMORY
       Every allocation goes through an spkr_allocator (malloc/free when its
       functions are NULL), given in the desc of the object that allocates.
       Objects filled by the library (spkr_stream, spkr_decoder, spkr_recon, ...)
       own their memory until their *_free function. On failure, outputs are
       left untouched and partial allocations freed. The reconstructor's memory
       depends on the frame size and its window, never on the stream's length.
       There is no global or thread-local state: distinct objects may be used
       from distinct threads at once.

   SECTIONS (the data flows one way through them)
       1. common: results, allocator, limits, worker threads
       2. spike streams: format, decoding (memory, callback, push), writing,
          the frame size of a headerless file
       3. simulator: integrate-and-fire sensor over a moving scene
       4. light inference: pixel statistics and exposure, TFP, TFI
       5. optical flow
       6. temporal filtering: motion-aligned STF and LTF (MAHTF)
       7. reconstruction: the streaming reconstructor every method goes through
       8. camera capture: resynchronising framer, reader (hidapi or callback)
       9. evaluation: PSNR and SSIM against ground truth
*/
#ifndef SPIKERECON_H
#define SPIKERECON_H

#include <stddef.h>
#include <stdint.h>

#define SPKR_VERSION_MAJOR 0
#define SPKR_VERSION_MINOR 2
#define SPKR_VERSION_PATCH 0
#define SPKR_VERSION_STRING "0.2.0"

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

/* Every *_desc starts all zero: a zero field means its default (see each
   field; sizes have none). SPKR_ZERO_INIT zero-initialises a desc (or any
   struct of the library) the same way in C and C++, warning-free under
   -Wall -Wextra:
       spkr_recon_desc rd = SPKR_ZERO_INIT;
   It is {0} in C, and {} in C++, where {0} warns (-Wmissing-field-initializers)
   and is an error for a struct whose first member is an enum. `= {0}` and
   memset(&desc, 0, sizeof desc) remain valid in C. */
#ifdef __cplusplus
#define SPKR_ZERO_INIT {}
#else
#define SPKR_ZERO_INIT {0}
#endif

typedef enum spkr_result {
    SPKR_OK = 0,
    SPKR_ERROR_INVALID_ARGUMENT, /* a NULL pointer, a negative size, a bad option */
    SPKR_ERROR_BAD_DIMENSIONS,   /* zero size, or row tags on rows that are not whole bytes */
    SPKR_ERROR_TOO_BIG,          /* beyond SPKR_MAX_* or size arithmetic would overflow */
    SPKR_ERROR_TRUNCATED,        /* input ends inside a frame */
    SPKR_ERROR_OUT_OF_MEMORY,
    SPKR_ERROR_IO,               /* a read or write failed */
    SPKR_ERROR_DEVICE,           /* the camera failed or went away */
    SPKR_ERROR_UNSUPPORTED,      /* a valid request this build cannot serve */
    SPKR_ERROR_OUT_OF_RANGE,     /* a poll outside the stream, or whose frames are gone */
    SPKR_ERROR_CANCELLED,        /* a progress callback asked to stop */
    SPKR_ERROR_NOT_READY,        /* a poll whose frames have not all arrived yet */
    SPKR_ERROR_FILE_EXISTS,      /* an output file already exists (it is left alone) */
    SPKR_RESULT_COUNT
} spkr_result;

/* A short English description; never NULL, also for unknown values. */
SPKRDEF const char *spkr_result_string(spkr_result r);
SPKRDEF const char *spkr_version(void);

/* Allocator hook: both NULL means malloc/free. alloc_fn returns NULL on
   failure. Like every callback of the library, it gets `user` first. */
typedef struct spkr_allocator {
    void *(*alloc_fn)(void *user, size_t size);
    void (*free_fn)(void *user, void *ptr);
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
   byte k/8), frames back to back, no header. A frame is padded to whole bytes
   (ceil(width*height/8) bytes, e.g. 7,813 at 250x250): the pad bits follow
   the last stored pixel in its byte, are written as zero and ignored when read.
   With row_tag_bits > 0 (the raw 400x250 camera output uses 16) every stored
   row of width bits is followed by that many tag bits, which decoding drops and
   writing sets to zero; width and row_tag_bits must then be multiples of 8. */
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
   k = y*width + x. A 301-frame 400x250 stream takes 3.8 MB. For streams of
   any length, feed the frames to a reconstructor (section 7) instead. */
typedef struct spkr_stream {
    int width, height;        /* pixels */
    int frames;               /* polls held */
    size_t frame_bytes;       /* ceil(width*height/8) */
    uint8_t *bits;            /* frames * frame_bytes bytes */
    int capacity;             /* frames allocated */
    spkr_allocator allocator;
} spkr_stream;

/* Frame size and allocator of a stream (and of other per-frame objects). */
typedef struct spkr_stream_desc {
    int width, height;        /* pixels, >= 1 each, within the limits */
    spkr_allocator allocator;
} spkr_stream_desc;

/* Empty stream of the given size (any width, height >= 1 within the limits). */
SPKRDEF spkr_result spkr_stream_init(spkr_stream *s, const spkr_stream_desc *desc);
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

/* Push decoder: feed bytes in chunks of any size, get whole upright frames
   (a stream of any length in constant memory: one stored frame). */
typedef int (*spkr_frame_fn)(void *user, const uint8_t *frame_bits, int64_t index); /* nonzero: stop */
typedef struct spkr_decoder_desc {
    spkr_format format;
    spkr_allocator allocator;
} spkr_decoder_desc;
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
SPKRDEF spkr_result spkr_decoder_init(spkr_decoder *d, const spkr_decoder_desc *desc);
/* Emits every frame completed by these bytes. If on_frame asks to stop, the
   push ends right after that frame; *consumed (may be NULL) says how many of
   the bytes were taken, the rest are the caller's to push again. */
SPKRDEF spkr_result spkr_decoder_push(spkr_decoder *d, const void *data, size_t size,
                                      spkr_frame_fn on_frame, void *user, size_t *consumed);
/* Bytes held back that do not yet make a whole frame. */
SPKRDEF size_t spkr_decoder_pending(const spkr_decoder *d);
SPKRDEF void spkr_decoder_free(spkr_decoder *d);

/* Writing: the exact inverse of decoding with the same format. */
/* One upright packed frame (ceil(W*H/8) bytes) into `stored`
   (spkr_format_frame_bytes bytes); no zero fields in format other than
   orientation 0 (= vertical flip) and row_tag_bits 0 are filled in here:
   width and height 0 are the PKU 400x250 as everywhere. */
SPKRDEF spkr_result spkr_encode_frame(const spkr_format *format, const uint8_t *upright, void *stored);
/* Frames [first, first+count) of s (count < 0 or past the end: to the end);
   format must not be NULL, and its width and height 0 mean the stream's. */
typedef size_t (*spkr_write_fn)(void *user, const void *data, size_t size); /* returns bytes written */
SPKRDEF spkr_result spkr_encoded_size(const spkr_stream *s, const spkr_format *format, int first, int count, size_t *size);
/* Writes into buf of capacity bytes (use spkr_encoded_size first). */
SPKRDEF spkr_result spkr_encode_memory(const spkr_stream *s, const spkr_format *format, int first, int count,
                                       void *buf, size_t capacity);
SPKRDEF spkr_result spkr_encode_callback(const spkr_stream *s, const spkr_format *format, int first, int count,
                                         spkr_write_fn write, void *user);

/* The frame size of a headerless file, found from its bytes. A .dat file does
   not state its size and a wrong one still decodes: a wrong width shears the
   image, a wrong frame length mixes frames. Candidates are the known camera
   sizes (400x250 PKU, 248x250 and 250x250 UHSR, 1000x1000, 1920x1080) and
   every W x H with sides of at least 16 pixels and an aspect of at most 4:1
   whose frame of ceil(W*H/8) bytes divides total_bytes (0 = the length is not
   known: the known sizes only). Each is scored by the correlation of the spike
   counts of vertically neighbouring pixels (pixel k and k + W) over the frames
   of the prefix: the rows of a natural scene are alike, a wrong width
   compares pixels that are not neighbours. That score is multiplied by the
   contrast of the frame length (the spread of the firing rates of its bits,
   measured as the covariance of the rates of the first and second half of
   the frames counted, so the noise cancels: at a wrong length a bit shows
   different pixels in turn, whose rates average out). A size W x H whose
   W x H/m (m = 2..16) keeps 0.95 of its contrast is marked `repeats`
   (several frames stacked in one) and ranked after the rest. Orientation
   does not matter; row tags are not considered. Every length is counted
   over the same number of frames (64, or as many 400x250 frames as a short
   prefix holds, at least 8), and is tried when the prefix holds that many
   of it (SPKR_SIZE_GUESS_PREFIX bytes hold 64 frames of every known size). */
typedef struct spkr_size_candidate {
    int width, height;     /* pixels */
    double score;          /* spatial * contrast (a negative correlation as 0): higher is more plausible */
    double spatial;        /* -1..1, correlation of vertical neighbours' counts (pixel k and k + W) */
    double contrast;       /* spikes per poll: spread of the firing rates of the frame's bits, noise
                              cancelled (square root of the covariance of two halves' rates) */
    int frames;            /* frames of the prefix counted (64, fewer for a short prefix) */
    int known;             /* 1: one of the known camera sizes */
    int repeats;           /* 1: its frames look like several frames of a smaller length */
} spkr_size_candidate;
#define SPKR_SIZE_GUESS_PREFIX ((size_t)16 << 20)
/* The best min(capacity, candidates) candidates, best first, in out[0..*count).
   allocator may be NULL (malloc/free). */
SPKRDEF spkr_result spkr_guess_frame_size(const void *prefix, size_t prefix_size, uint64_t total_bytes,
                                          const spkr_allocator *allocator, spkr_size_candidate *out, int capacity,
                                          int *count);
/* The same score for one size (e.g. the size in use); SPKR_ERROR_TRUNCATED
   when the prefix holds fewer of its frames than are counted. */
SPKRDEF spkr_result spkr_frame_size_score(const void *prefix, size_t prefix_size, int width, int height,
                                          const spkr_allocator *allocator, spkr_size_candidate *out);

#ifndef SPKR_NO_STDIO
SPKRDEF spkr_result spkr_decode_file(const char *path, const spkr_decode_desc *desc, spkr_stream *out,
                                     spkr_decode_info *info);
/* Creates the file path (SPKR_ERROR_FILE_EXISTS if anything exists there: a
   file, a link, a device; it is left alone). On a failed write the partial
   file is removed and SPKR_ERROR_IO returned. */
SPKRDEF spkr_result spkr_encode_file(const char *path, const spkr_stream *s, const spkr_format *format,
                                     int first, int count);
#endif

/* ======================================================================== */
/* 3. Simulator: integrate-and-fire sensor over a moving scene               */
/* ======================================================================== */

/* A gray image, gray levels 0..255, row-major, upright. Every pixel must be
   finite (spkr_sim_init refuses others); the light seen is clamped to 0..255
   (a pixel made NaN after init is black, never undefined behaviour). */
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
    float flicker;            /* a changing light (a lamp's flicker): the scene's light times
                                 1 + flicker sin(2 pi poll / flicker_period), then clamped to
                                 0..255 like the scene; 0..1, 0 = none */
    float flicker_period;     /* polls; 0 = 200 (a 100 Hz lamp at 20 kHz) */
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
/* 4. Light inference: pixel statistics and exposure, TFP, TFI              */
/* ======================================================================== */
/* Light of one poll in spikes per poll, pixel by pixel, from the spikes
   around it: the baselines, and the preliminary light the filters refine. */

/* Per-pixel spike counts gathered frame by frame, for statistics of a stream
   of any length in 6 bytes per pixel (`spikerecon info`, automatic exposure). */
typedef struct spkr_census {
    int width, height;
    int64_t frames;           /* frames added */
    uint32_t *counts;         /* spikes per pixel up to the last flush */
    uint16_t *recent;         /* spikes per pixel since (flushed every 65535 frames) */
    int recent_frames;
    spkr_allocator allocator;
} spkr_census;
typedef struct spkr_census_summary {
    int64_t frames;
    double mean_rate;         /* spikes per poll over every pixel and frame */
    float white_rate;         /* automatic exposure: see spkr_auto_white_rate */
    int64_t hot_pixels;       /* fire at more than 95% of the polls (left out of the exposure from 20 frames on) */
    int64_t dead_pixels;      /* never fired */
} spkr_census_summary;
SPKRDEF spkr_result spkr_census_init(spkr_census *c, const spkr_stream_desc *desc);
/* Adds one upright packed frame. */
SPKRDEF void spkr_census_add(spkr_census *c, const uint8_t *frame_bits);
SPKRDEF spkr_result spkr_census_summary_of(const spkr_census *c, spkr_census_summary *out);
SPKRDEF void spkr_census_free(spkr_census *c);

/* Automatic exposure for streams of unknown white rate: the 99.5th percentile
   of the per-pixel mean firing rate (in 1/1024 steps), ignoring pixels that
   fire at more than 95% of polls (hot pixels; from 20 polls on). Never less
   than 1e-6 (an empty stream) nor more than 1. The reconstructor estimates it
   once, from the frames of the first poll it reconstructs, so brightness does
   not flicker; this function does it over a whole stream in memory. */
SPKRDEF float spkr_auto_white_rate(const spkr_stream *s);
/* gray = 255 * rate / white_rate, rounded and clamped to 0..255; a NaN rate
   gives 0, a white_rate that is not above 1e-6 (or NaN) counts as 1. */
SPKRDEF void spkr_rate_to_gray(const float *rate, size_t n, float white_rate, uint8_t *gray);

/* TFP: spikes per poll averaged over the window of `window` polls centred on
   poll t, [t - window/2, t - window/2 + window), clipped to the stream (the
   average is then over the polls that exist: no fade at the ends). */
typedef struct spkr_tfp_desc {
    int window;               /* polls, 1..65535; 0 = 41 */
} spkr_tfp_desc;

/* TFI (paper eq. 8-11): with P the m-th spike before t (k < t) and N the m-th
   spike at or after t (k >= t), rate = (2m-1) / (N - P) spikes per poll. The
   search goes at most `search` polls each way: before t in [t - search, t - 1],
   after it in [t, t + search - 1]. Where fewer than m spikes are found on a
   side, the spikes found (at most m on each side) are used: (count-1) / (last -
   first) for count >= 2, 1 / (2*search) for a single spike (the longest
   interval), 0 for none.
   Stream ends: where a side's search window is cut by the first or last poll
   of the stream and holds fewer than m spikes, the interval on that side is
   unknown rather than long, so the pixel's rate is the spike count over the
   search window clipped to the stream, divided by its length (an unbiased
   estimate: brightness neither fades nor jumps near the ends). */
typedef struct spkr_tfi_desc {
    int cycles;               /* m, 1..64; 0 = 1 (eq. 8) */
    int search;               /* polls each way, 1..32767; 0 = 40 */
} spkr_tfi_desc;

/* One poll of a stream in memory into rate (width*height floats). desc NULL
   means the defaults. */
SPKRDEF spkr_result spkr_tfp(const spkr_stream *s, int t, const spkr_tfp_desc *desc, float *rate);
SPKRDEF spkr_result spkr_tfi(const spkr_stream *s, int t, const spkr_tfi_desc *desc, float *rate);
/* TFI of every poll in [t0, t0 + count), frame-major: poll t0 + i goes to
   rate[i*W*H .. (i+1)*W*H). Bit for bit the same as spkr_tfi poll by poll,
   but one sweep through the spikes serves the whole range. */
SPKRDEF spkr_result spkr_tfi_range(const spkr_stream *s, int t0, int count, const spkr_tfi_desc *desc, float *rate);

/* ======================================================================== */
/* 5. Optical flow: dense variational flow, warping, .flo files, colours     */
/* ======================================================================== */

/* Motion between two gray images, for aligning preliminary reconstructions
   along motion trajectories (paper IV-B). The solver minimises a robust
   energy, coarse to fine over an anti-aliased pyramid:
       E(u,v) = sum Psi_d( (I1(x+u, y+v) - I0(x,y))^2 / (|grad I|^2 + zeta^2) )
              + smoothness * sum Psi_s( |grad u|^2 + |grad v|^2 ),
   Psi(s^2) = sqrt(s^2 + eps^2) (Charbonnier, close to L1 / TV; the smoothness
   term's eps grows where the image is flat: flat_epsilon), linearised
   around the current flow at each warp and solved by red-black SOR on the
   lagged Euler-Lagrange equations. Details and figures: docs/flow.md.

   Flow convention: I1(x + u(x,y), y + v(x,y)) ~= I0(x, y). Images are gray
   levels 0..255, row-major, width*height floats; u, v and confidence are
   width*height floats. Results are finite for every finite input; images (or
   a warm start) holding NaN or Inf are refused (SPKR_ERROR_INVALID_ARGUMENT).
   The solver is single-threaded and deterministic (same input, same bits). */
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
    float flat_epsilon;  /* Charbonnier epsilon of the smoothness term where the image is flat,
                            px/px: added (in squares) to smooth_epsilon with the weight
                            (1 - g)^4, g = |grad I|^2 / (|grad I|^2 + zeta^2) in [0, 1), so a flat
                            region fills in smoothly (close to a quadratic prior, which keeps an
                            affine motion affine) while edges keep the TV-like prior that lets the
                            flow jump there; 0 = default 0.1, < 0 = none (smooth_epsilon everywhere) */
    int final_sweeps;    /* SOR sweeps of one more warp at the finest level solved, after its
                            `warps` (a relinearisation around the converged flow: finer sub-pixel
                            accuracy for little time); 0 = default 5, < 0 = none */
} spkr_flow_desc;

/* One-shot flow. confidence may be NULL; otherwise it receives values in
   [0, 1], 1 = trustworthy: 0 where the match falls outside I1, lowered where
   the warped residual is large against the image's own noise level and (with
   confidence_fb) where the backward flow disagrees. On failure u, v and
   confidence are untouched. Allocates and frees a workspace per call. */
SPKRDEF spkr_result spkr_flow(const float *i0, const float *i1, int width, int height, const spkr_flow_desc *desc,
                              float *u, float *v, float *confidence);

/* Reusable workspace for repeated calls at one size: no allocation per call,
   and the pyramid of a fixed reference image can be kept. desc gives the
   allocator and the options the workspace will be used with (the finest level
   solved sizes its buffers; a later call that solves finer levels, or asks
   for confidence_fb when the init desc did not, is refused with
   SPKR_ERROR_INVALID_ARGUMENT); NULL = defaults. */
struct spkr__flow_ws;
typedef struct spkr_flow_workspace {
    int width, height;
    struct spkr__flow_ws *impl; /* owned; NULL before init and after free */
} spkr_flow_workspace;
SPKRDEF spkr_result spkr_flow_workspace_init(spkr_flow_workspace *ws, int width, int height, const spkr_flow_desc *desc);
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
   (1 inside) when valid is not NULL. Non-finite u, v count as outside; a
   non-finite src value reaches only the pixels that sample it. */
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
/* Creates the file path, as spkr_encode_file: never over anything that
   exists (SPKR_ERROR_FILE_EXISTS), no partial file left on failure. */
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
/* 6. Temporal filtering: motion-aligned STF and LTF (MAHTF)                */
/* ======================================================================== */
/* Motion-aligned hierarchical temporal filtering (MAHTF, paper sections
   IV-V): reconstructs the light of one key poll from the spikes around it by
   following the motion. For a key poll k:
     1. preliminary light per poll (TFI, eq. 8-9, or the raw spikes) and
        coarse TFP frames at the LTF tap centres k + i*T, i = -r_l..r_l;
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
   Near the stream's ends the taps whose centre lies outside the stream are
   left out and the weights renormalised. It runs inside the reconstructor
   (section 7: SPKR_METHOD_STF, _LTF, _MAHTF); docs/mahtf.md has the
   derivation of the weight fit and the measurements. */

typedef enum spkr_prelim {
    SPKR_PRELIM_DEFAULT = 0, /* = SPKR_PRELIM_TFI */
    SPKR_PRELIM_TFI,         /* interval inference per poll (the reconstructor's tfi desc; the
                                paper's choice, +1.9 dB over spikes on the REDS files) */
    SPKR_PRELIM_SPIKES       /* the spike bit of each poll (0 or 1): STF is then a
                                motion-aligned, Gaussian-weighted TFP (faster) */
} spkr_prelim;

typedef enum spkr_interp {
    SPKR_INTERP_DEFAULT = 0, /* = SPKR_INTERP_BICUBIC (SPKR_INTERP_BILINEAR in the fast preset) */
    SPKR_INTERP_BILINEAR,    /* 2x2 taps: never overshoots */
    SPKR_INTERP_BICUBIC      /* Catmull-Rom 4x4 taps: sharper, may overshoot (clamped at the end) */
} spkr_interp;

/* Flow provider: fills u, v (width*height each) so that i1(x+u, y+v) ~= i0(x, y),
   from the images i0 (at poll poll0) and i1 (at poll1), gray 0..255.
   confidence may be NULL; if given, the provider may write [0,1] values into it
   and return SPKR_OK; it must leave it untouched if it has none (the caller
   fills it with 1 first). On entry u, v hold an initial guess (zeros or an
   extrapolation). Polls let a test supply exact motion. With several workers
   the provider may be called from two threads at once. */
typedef spkr_result (*spkr_flow_provider_fn)(void *user, int64_t poll0, int64_t poll1, const float *i0, const float *i1,
                                             int width, int height, float *u, float *v, float *confidence);

/* Parameters of the motion-aligned filters; all fields zero = the paper's
   defaults (or the preset's, see spkr_recon_desc.preset). */
/* Largest values a spkr_mahtf_desc may ask for (SPKR_ERROR_INVALID_ARGUMENT
   beyond): the reach ltf_interval * ltf_radius + stf_radius is in polls each
   side of the key poll. At 400x250 the largest reach costs about 105 MB and
   1.5 s of one core per frame. */
#define SPKR_MAHTF_MAX_STF_RADIUS 32
#define SPKR_MAHTF_MAX_LTF_INTERVAL 64
#define SPKR_MAHTF_MAX_LTF_RADIUS 8
#define SPKR_MAHTF_MAX_REACH 256
#define SPKR_MAHTF_MAX_LOCAL_WINDOW 255 /* pixels: the side of the fitting window */
#define SPKR_MAHTF_MAX_BLOCK 256        /* pixels between weight fits */
typedef struct spkr_mahtf_desc {
    int window;          /* temporal window in polls; 0 = 40. Sets ltf_radius when that is 0:
                            r_l = (window/2) / ltf_interval, clamped to 1..8 */
    int stf_radius;      /* r_s, polls; 0 = 6 (the LTF method uses 0 regardless); at most 32 */
    float stf_sigma;     /* Gaussian sigma of eq. 17, polls; 0 = stf_radius / 2 */
    int ltf_interval;    /* T, polls between LTF taps; 0 = 8; at most 64 */
    int ltf_radius;      /* r_l, taps each side; 0 = from window; at most 8 */
    int local_window;    /* side of the square fitting window Omega, pixels; 0 = 25 (odd); at most 255 */
    int block;           /* weights are fitted every `block` pixels and blended; 0 = 8; at most 256 */
    float ridge;         /* eta of eq. 19 relative to the estimated noise variance; 0 = 10 */
    float occlusion;     /* a tap whose local residual exceeds this many noise deviations is
                            dropped at that pixel; 0 = 3; negative = no occlusion check */
    float denoise;       /* strength of the denoising stage after the LTF (MAHTF only), times the
                            noise the model predicts; 0 = 1 (every preset); negative = no
                            denoising */
    spkr_prelim prelim;
    spkr_interp interp;
    int coarse_window;   /* TFP window of the frames used for the first motion estimate;
                            0 = 2*stf_radius+1 (at least ltf_interval+1) */
    int no_refine;       /* nonzero: skip step 4 (refined motion); wins over `refine` */
    int refine;          /* step 4 (refined motion, MAHTF only): 1 = where the noise model's test
                            asks, -1 = never; 0 = the preset's (see spkr_preset) */
    int force_full;      /* nonzero: disable the shortcuts (static-scene detection, uniform
                            weights where the taps agree, and the refinement test: always
                            refine), so their effect can be measured */
    float static_threshold; /* static when 98% of the pixels move less than this (px) between the
                            first and the last tap (one 1/4-resolution flow); 0 = 0.5 */
    int static_average;  /* a static frame's LTF: 1 = the plain average of its taps, -1 = fitted
                            weights as for motion; 0 = the preset's (see spkr_preset) */
    int static_regions;  /* a moving frame whose motion stays in parts of the image (rectangles,
                            at most 8, together at most half of it, found by the static test): 1 =
                            flows, trajectories and the LTF's weight fit on those parts only, the
                            rest static (the plain average of its taps, in every preset); -1 = the
                            whole frame; 0 = 1 */
    int light_match;     /* a knot whose light differs from the key's (a lamp's flicker: the whole
                            frame brighter or darker, measured over the whole frames and over
                            the pixels its flow aligned, beyond 2% and the counts' noise): 1 =
                            its flow solved again with its coarse frame scaled to the key's
                            light, and the refinement's tap frame too; and the static test
                            tried again with its two frames at one light (static then: fitted
                            weights, not the plain average); -1 = never; 0 = 1. Built-in flow
                            on the whole frame only (docs/mahtf.md "Shortcuts") */
    int uniform_agreeing; /* a block whose taps agree within the noise (their residual energies
                            above the noise too small to move a weight of the fit by 0.02,
                            however their errors correlate; docs/mahtf.md "Shortcuts"): 1 =
                            uniform weights without the fit; -1 = fitted as every block; 0 = 1 */
    spkr_flow_desc flow;           /* options of the built-in flow (section 5); zero = its defaults,
                                      except iterations (preset fast: 10), final_sweeps (none: it
                                      does not pay here) and, in the static test only, flat_epsilon
                                      (none: a moving object's flow stays on it); its allocator is
                                      ignored (the reconstructor's is used) */
    spkr_flow_provider_fn flow_fn; /* NULL = spkr_flow of section 5; else every flow comes from here */
    void *flow_user;
} spkr_mahtf_desc;

/* ======================================================================== */
/* 7. Reconstruction: one streaming reconstructor for every method          */
/* ======================================================================== */
/* Frames go in, in order, from any source (a push decoder, the camera
   framer, the simulator, a stream in memory); the light of a poll comes out
   once the frames it needs have arrived: `latency` polls after it (or when
   the stream is finished). The reconstructor holds the last history +
   latency + 1 + 16 frames pushed, so its memory does not grow with the
   stream; `want`, the next poll the caller will ask for, says which frames
   must not be dropped yet. Output is the same bit for bit whatever the
   chunking of the input and the number of workers, and (with white_rate
   given) whatever the order of the requests: an estimated white level comes
   from the first poll reconstructed. */

typedef enum spkr_method {
    SPKR_METHOD_DEFAULT = 0, /* = SPKR_METHOD_MAHTF */
    SPKR_METHOD_TFI,         /* interval inference (section 4), eq. 8-9 */
    SPKR_METHOD_TFP,         /* window average (section 4) */
    SPKR_METHOD_STF,         /* motion-aligned short-term filtering of the key poll only */
    SPKR_METHOD_LTF,         /* motion-aligned long-term filtering of the preliminary frames,
                                no STF (the paper's Fig. 16 ablation) */
    SPKR_METHOD_MAHTF,       /* STF then LTF: the paper's method */
    SPKR_METHOD_COUNT
} spkr_method;

/* Presets span the speed-quality range of the motion-aligned methods
   (measured in docs/benchmarks.md). A preset only fills the spkr_mahtf_desc
   fields left at zero: explicit fields always win. */
typedef enum spkr_preset {
    SPKR_PRESET_DEFAULT = 0, /* = SPKR_PRESET_BALANCED */
    SPKR_PRESET_FAST,        /* window 24 (one LTF tap each side), 10 flow sweeps per warp; bilinear,
                                denoising, no refinement, static frames fitted */
    SPKR_PRESET_BALANCED,    /* the paper's parameters: window 40, r_s 6, T 8, 25x25; bilinear,
                                denoising, no refinement, static frames averaged */
    SPKR_PRESET_QUALITY,     /* window 64 (four LTF taps each side); bicubic, denoising, refinement
                                where the noise model's test asks, static frames averaged */
    SPKR_PRESET_COUNT
} spkr_preset;

/* Names for command lines and reports ("tfi", "tfp", "stf", "ltf", "mahtf";
   "fast", "balanced", "quality"); NULL for values out of range. parse returns
   SPKR_ERROR_INVALID_ARGUMENT for unknown names. */
SPKRDEF const char *spkr_method_name(spkr_method m);
SPKRDEF spkr_result spkr_method_parse(const char *name, spkr_method *out);
SPKRDEF const char *spkr_preset_name(spkr_preset p);
SPKRDEF spkr_result spkr_preset_parse(const char *name, spkr_preset *out);

/* All fields zero (but the size) = MAHTF with the paper's parameters,
   automatic exposure, one worker per core. */
typedef struct spkr_recon_desc {
    int width, height;          /* frame size in pixels (required) */
    spkr_method method;
    spkr_preset preset;
    spkr_tfi_desc tfi;          /* the TFI method, and the preliminary light of STF/LTF/MAHTF */
    spkr_tfp_desc tfp;          /* the TFP method */
    spkr_mahtf_desc mahtf;      /* STF, LTF, MAHTF */
    float white_rate;           /* spikes per poll of gray 255 (0.6 for the REDS-based sets):
                                   the gray scale of the output and of the motion estimates;
                                   0 = estimated once (spkr_auto_white_rate) from the frames
                                   of the first poll reconstructed, then kept */
    int workers;                /* threads sharing the work of a frame: 0 = one per core,
                                   1 = none; at most 64 */
    spkr_progress_fn progress;  /* stages of each frame (done/total); nonzero cancels it */
    void *progress_user;
    spkr_allocator allocator;
} spkr_recon_desc;

/* What the last frame cost: makes the shortcuts measurable. */
typedef struct spkr_recon_stats {
    int flows;            /* flow computations */
    int is_static;        /* the static shortcut fired (no flow at all) */
    int refine_skipped;   /* the refinement test skipped the refined motion */
    int refined;          /* the refined motion (step 4) ran */
    int denoised;         /* the denoising stage ran */
    int pixels_smoothed;  /* pixels the denoising stage took to their box mean (gain under 0.5) */
    int pixels_tap_dropped; /* pixels where the LTF dropped a tap (occlusion, outside the image) */
    int blocks_adapted;   /* blocks whose fitted weights differ from uniform by more than 0.02 */
    int taps;             /* LTF taps used (fewer near the ends of the stream) */
    int prelim_computed;  /* preliminary frames computed (others came from the cache) */
    int prelim_cached;    /* preliminary frames reused from the previous key polls */
    int blocks_fallback;  /* blocks whose weight fit fell back to uniform weights */
    int blocks_agreeing;  /* blocks whose taps agreed within the noise: uniform weights, no fit
                             (spkr_mahtf_desc.uniform_agreeing) */
    int noise_bins;       /* gray-level bins of the noise model measured from the key's taps (of 32) */
    int pixels_static;    /* pixels of a moving frame outside its moving parts: no flow there
                             (coarse or refined) and no trajectory sampled (0: the whole frame
                             moves, or is static) */
    int moving_parts;     /* the moving parts of such a frame: rectangles, at most 8 (0: the whole
                             frame moves, or is static) */
    int light_matched;    /* knot flows solved again with the knot's light matched to the key's
                             (the light itself changed between them: a lamp's flicker; at
                             most two per knot; counted in flows too) */
    float refine_ratio;   /* the refinement test: the largest tap residual energy over its noise (model) */
    float noise_scale;    /* the denoising stage's calibration of the noise model on the frame, 1..2
                             (0: the stage did not run) */
} spkr_recon_stats;

struct spkr__recon;
typedef struct spkr_recon {
    spkr_recon_desc desc;     /* resolved: no zero fields (but white_rate until known) */
    int width, height;
    int history;              /* polls before a poll that its reconstruction reads */
    int latency;              /* polls after it: poll p is ready once poll p + latency arrived */
    int64_t next_poll;        /* the poll the next pushed frame is */
    int64_t end_poll;         /* one past the last poll once finished, else -1 */
    int64_t want;             /* the next poll the caller will ask for: spkr_recon_frame(p) sets
                                 p + 1, spkr_recon_start_at(s) s + history (s = 0: 0); set it
                                 to skip ahead. spkr_recon_push_fn stops its source rather than
                                 drop a frame this poll needs. */
    float white_rate;         /* in use; 0 until estimated */
    spkr_recon_stats stats;   /* of the last frame */
    struct spkr__recon *impl; /* frames, caches, workers (opaque) */
} spkr_recon;

SPKRDEF spkr_result spkr_recon_init(spkr_recon *r, const spkr_recon_desc *desc);
/* The desc with every zero field replaced by its default (for printing). */
SPKRDEF spkr_result spkr_recon_resolve(const spkr_recon_desc *in, spkr_recon_desc *out);
/* Before the first push: the first frame pushed is poll `poll` of its stream
   (a seek; default 0). The polls before it exist but are not given, so polls
   whose window reaches them cannot be reconstructed (SPKR_ERROR_OUT_OF_RANGE):
   start at p - history to reconstruct p exactly as from the whole stream. */
SPKRDEF spkr_result spkr_recon_start_at(spkr_recon *r, int64_t poll);
/* Appends the next frame (upright packed, ceil(W*H/8) bytes). When full, the
   oldest frame is dropped (whatever poll needed it). */
SPKRDEF spkr_result spkr_recon_push(spkr_recon *r, const uint8_t *frame_bits);
/* The same as an spkr_frame_fn, to pass to spkr_decoder_push, spkr_framer_push
   or spkr_camera_read with user = the spkr_recon (the index is not used).
   Returns nonzero (stop) when the frame could not be taken, or when the next
   frame would drop one that poll `want` needs: reconstruct, then push the
   rest. */
SPKRDEF int spkr_recon_push_fn(void *user, const uint8_t *frame_bits, int64_t index);
/* No more frames: the last frame pushed is the stream's last poll. */
SPKRDEF spkr_result spkr_recon_finish(spkr_recon *r);
/* SPKR_OK when poll can be reconstructed now, SPKR_ERROR_NOT_READY when it
   needs frames still to come, SPKR_ERROR_OUT_OF_RANGE when it is outside the
   stream or needs frames already dropped (or before the start). */
SPKRDEF spkr_result spkr_recon_ready(const spkr_recon *r, int64_t poll);
/* Light of a poll in spikes per poll (width*height floats, 0..1). Any order
   of polls works; neighbouring polls in increasing order reuse the most. */
SPKRDEF spkr_result spkr_recon_frame(spkr_recon *r, int64_t poll, float *rate);
/* The same as gray levels (spkr_rate_to_gray with white_rate). */
SPKRDEF spkr_result spkr_recon_frame_gray(spkr_recon *r, int64_t poll, uint8_t *gray);
/* What the MAHTF method decided where in its last frame, as width*height RGB
   pixels (3 bytes each): red, a tap dropped at the pixel (occlusion check,
   or its sample outside the image); magenta, its block's weight fit fell
   back to uniform weights; yellow, its block's fitted weights differ from
   uniform (by more than 0.02); light blue, its block's taps agreed within
   the noise, so it took uniform weights without the fit
   (stats.blocks_agreeing); gray, a plain average. Bright: the denoising
   stage smoothed the pixel (its box's variance mostly noise); dark: it kept
   its detail. A 4-pixel frame: blue, the static shortcut fired; green, the
   motion was refined. 2-pixel cyan outlines: the moving parts of a frame
   that moved in part only (stats.pixels_static; outside them, no motion
   and the plain average: gray).
   SPKR_ERROR_INVALID_ARGUMENT for another method or before the first frame. */
SPKRDEF spkr_result spkr_recon_decision_map(const spkr_recon *r, uint8_t *rgb);
SPKRDEF void spkr_recon_free(spkr_recon *r);
/* One poll of a stream in memory: a reconstructor fed just the frames it
   needs. desc width/height 0 = the stream's. */
SPKRDEF spkr_result spkr_reconstruct(const spkr_stream *s, int poll, const spkr_recon_desc *desc, float *rate);

/* ======================================================================== */
/* 8. Camera capture: a resynchronising framer and a live reader            */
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
/* 9. Evaluation: PSNR and SSIM against a ground truth                      */
/* ======================================================================== */

/* PSNR in dB of a against b (gray levels 0..255, n values); identical images
   give 100 dB (the cap keeps the figure finite). Both figures are NaN when an
   input value is NaN or infinite (a reconstruction never is). */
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
#if defined(__unix__) || defined(__APPLE__)
#include <sys/stat.h> /* stat(): the file helpers never write over anything that exists */
#endif
#endif
#ifndef SPKR_ASSERT
#include <assert.h>
#define SPKR_ASSERT(x) assert(x)
#endif
/* Internal invariants on hot paths (a check per frame word or pixel): only
   with SPKR_DEBUG (the test, sanitizer and fuzz builds define it). */
#ifdef SPKR_DEBUG
#define SPKR__HOT_ASSERT(x) SPKR_ASSERT(x)
/* Tests only: 1 = the gather of a frame without motion (or of the static
   part of a frame) takes the general path, 2 = so does the blend of a static
   frame's plain average, 4 = the LTF's box passes of a moving part run on
   the whole frame (the shortcuts are checked against the paths they skip). */
static int spkr__debug_general_paths = 0;
#define SPKR__SHORTCUT(bit) (!(spkr__debug_general_paths & (bit)))
#else
#define SPKR__HOT_ASSERT(x) ((void)0)
#define SPKR__SHORTCUT(bit) 1
#endif
#include <stdlib.h>
#ifndef SPKR_NO_THREADS
#ifdef _WIN32
#ifndef WIN32_LEAN_AND_MEAN
#define WIN32_LEAN_AND_MEAN
#endif
#include <windows.h>
#else
#include <pthread.h>
#include <sched.h>
#include <unistd.h>
#endif
#endif


/* ======================================================================== */
/* 1. Common                                                                */
/* ======================================================================== */

SPKRDEF const char *spkr_result_string(spkr_result r) {
    switch (r) {
    case SPKR_OK: return "ok";
    case SPKR_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case SPKR_ERROR_BAD_DIMENSIONS: return "bad dimensions (zero, or row tags on rows that are not whole bytes)";
    case SPKR_ERROR_TOO_BIG: return "too big (beyond the size limits or size arithmetic would overflow)";
    case SPKR_ERROR_TRUNCATED: return "truncated (the data ends inside a frame)";
    case SPKR_ERROR_OUT_OF_MEMORY: return "out of memory";
    case SPKR_ERROR_IO: return "input/output error";
    case SPKR_ERROR_DEVICE: return "device error";
    case SPKR_ERROR_UNSUPPORTED: return "unsupported";
    case SPKR_ERROR_OUT_OF_RANGE: return "poll out of range (outside the stream, or its frames are gone)";
    case SPKR_ERROR_CANCELLED: return "cancelled";
    case SPKR_ERROR_FILE_EXISTS: return "the output file already exists (it is left alone)";
    case SPKR_ERROR_NOT_READY: return "not ready (the frames this poll needs have not all arrived)";
    default: return "unknown result";
    }
}

SPKRDEF const char *spkr_version(void) { return SPKR_VERSION_STRING; }

static void *spkr__alloc(const spkr_allocator *a, size_t size) {
    if (size == 0) size = 1;
    if (a && a->alloc_fn) return a->alloc_fn(a->user, size);
    return malloc(size);
}
static void spkr__free(const spkr_allocator *a, void *p) {
    if (!p) return;
    if (a && a->free_fn) a->free_fn(a->user, p);
    else free(p);
}
/* a*b into *out; 0 when it would overflow size_t. */
/* Every value finite? (inputs where NaN or Inf would spread through all the work) */
static int spkr__all_finite(const float *a, size_t n) {
    size_t i;
    float acc = 0.0f;
    for (i = 0; i < n; i++) acc += a[i] - a[i]; /* 0 for finite values, NaN once any is not */
    return acc == 0.0f;
}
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

/* --- one allocation for many buffers ------------------------------------ */
/* A layout adds up the sizes of the buffers of an object (each aligned to 64
   bytes, sizes checked against overflow); one allocation then holds them
   all, and one free releases them. Typical use:
       spkr__layout l = {0};  size_t a = spkr__layout_add(&l, n, sizeof(float)); ...
       base = spkr__layout_alloc(&l, allocator);  float *pa = (float *)(base + a); */
typedef struct spkr__layout { size_t size; int overflow; } spkr__layout;
static size_t spkr__layout_add(spkr__layout *l, size_t count, size_t elem) {
    size_t bytes, at = (l->size + 63u) & ~(size_t)63u;
    if (at < l->size || !spkr__mul_size(count, elem, &bytes) || bytes > SIZE_MAX - at - 64u) {
        l->overflow = 1;
        return 0;
    }
    l->size = at + bytes;
    return at;
}
/* The block (64-byte aligned offsets need a 64-byte aligned base: the
   allocation is over-sized and the base rounded up; *raw keeps what to free).
   Contents are not initialised: untouched pages cost no resident memory. */
static unsigned char *spkr__layout_alloc(const spkr__layout *l, const spkr_allocator *a, void **raw) {
    unsigned char *p;
    *raw = NULL;
    if (l->overflow || l->size > SIZE_MAX - 64u) return NULL;
    p = (unsigned char *)spkr__alloc(a, l->size + 64u);
    if (!p) return NULL;
    *raw = p;
    return p + ((64u - ((uintptr_t)p & 63u)) & 63u);
}

/* --- worker threads ------------------------------------------------------ */
/* A pool runs the items 0..count-1 of a task on its threads and the caller's
   (worker 0), each item once, and returns when all are done. Items must not
   depend on which worker runs them or in what order (they write disjoint
   outputs; `worker` only selects scratch), so results are the same for every
   worker count. Without threads (SPKR_NO_THREADS, or workers 1) the caller
   runs every item in order. */
#define SPKR__MAX_WORKERS 64
typedef void (*spkr__task_fn)(void *ctx, int item, int worker);
struct spkr__pool;
typedef struct spkr__pool_arg { struct spkr__pool *pool; int worker; } spkr__pool_arg;

typedef struct spkr__pool {
    int workers;                 /* threads sharing a task, the caller included */
#ifndef SPKR_NO_THREADS
    int started;                 /* helper threads running */
    spkr__task_fn fn;
    void *ctx;
    int count, next, busy;       /* items, next item to hand out, helpers still working */
    unsigned generation;         /* bumped per task: wakes the helpers */
    int quit;
#ifdef _WIN32
    HANDLE thread[SPKR__MAX_WORKERS];
    CRITICAL_SECTION lock;
    CONDITION_VARIABLE wake, done;
#else
    pthread_t thread[SPKR__MAX_WORKERS];
    pthread_mutex_t lock;
    pthread_cond_t wake, done;
#endif
    spkr__pool_arg arg[SPKR__MAX_WORKERS];
#endif
} spkr__pool;

#ifndef SPKR_NO_THREADS
#ifdef _WIN32
#define SPKR__LOCK(p) EnterCriticalSection(&(p)->lock)
#define SPKR__UNLOCK(p) LeaveCriticalSection(&(p)->lock)
#define SPKR__WAIT(p, c) SleepConditionVariableCS(&(p)->c, &(p)->lock, INFINITE)
#define SPKR__WAKE_ALL(p, c) WakeAllConditionVariable(&(p)->c)
#define SPKR__YIELD() SwitchToThread()
#else
#define SPKR__LOCK(p) pthread_mutex_lock(&(p)->lock)
#define SPKR__UNLOCK(p) pthread_mutex_unlock(&(p)->lock)
#define SPKR__WAIT(p, c) pthread_cond_wait(&(p)->c, &(p)->lock)
#define SPKR__WAKE_ALL(p, c) pthread_cond_broadcast(&(p)->c)
#define SPKR__YIELD() sched_yield()
#endif

/* A thread about to wait for the pool (a helper for the next task, the
   caller for the helpers) first looks again up to SPKR__POOL_SPINS times,
   giving the processor away in between: the next task of a frame usually
   follows within microseconds, and a wake-up from sleep takes tens of them.
   Called and returns with the lock held. */
#define SPKR__POOL_SPINS 50
static void spkr__pool_pause(spkr__pool *p) {
    SPKR__UNLOCK(p);
    SPKR__YIELD();
    SPKR__LOCK(p);
}

/* Hands out items until none is left. */
static void spkr__pool_work(spkr__pool *p, int worker) {
    for (;;) {
        int item;
        SPKR__LOCK(p);
        item = p->next < p->count ? p->next++ : -1;
        SPKR__UNLOCK(p);
        if (item < 0) return;
        p->fn(p->ctx, item, worker);
    }
}

static void spkr__pool_helper(spkr__pool_arg *a) {
    spkr__pool *p = a->pool;
    unsigned seen = 0;
    for (;;) {
        int spins;
        SPKR__LOCK(p);
        for (spins = 0; p->generation == seen && !p->quit && spins < SPKR__POOL_SPINS; spins++) spkr__pool_pause(p);
        while (p->generation == seen && !p->quit) SPKR__WAIT(p, wake);
        if (p->quit) { SPKR__UNLOCK(p); return; }
        seen = p->generation;
        SPKR__UNLOCK(p);
        spkr__pool_work(p, a->worker);
        SPKR__LOCK(p);
        if (--p->busy == 0) SPKR__WAKE_ALL(p, done);
        SPKR__UNLOCK(p);
    }
}
#ifdef _WIN32
static DWORD WINAPI spkr__pool_thread(LPVOID a) { spkr__pool_helper((spkr__pool_arg *)a); return 0; }
#else
static void *spkr__pool_thread(void *a) { spkr__pool_helper((spkr__pool_arg *)a); return NULL; }
#endif
#endif /* SPKR_NO_THREADS */

/* Logical processors (1 when unknown or without threads). */
static int spkr__cpu_count(void) {
#if defined(SPKR_NO_THREADS)
    return 1;
#elif defined(_WIN32)
    SYSTEM_INFO si;
    GetSystemInfo(&si);
    return si.dwNumberOfProcessors > 0 ? (int)si.dwNumberOfProcessors : 1;
#elif defined(_SC_NPROCESSORS_ONLN)
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    return n > 0 ? (int)(n < SPKR__MAX_WORKERS ? n : SPKR__MAX_WORKERS) : 1;
#else
    return 1;
#endif
}

/* workers: 0 = one per processor. The pool must not move once started (the
   threads hold its address). If threads cannot be started, fewer are used. */
static void spkr__pool_start(spkr__pool *p, int workers) {
    memset(p, 0, sizeof(*p));
    if (workers <= 0) workers = spkr__cpu_count();
    if (workers > SPKR__MAX_WORKERS) workers = SPKR__MAX_WORKERS;
    p->workers = 1;
#ifndef SPKR_NO_THREADS
    if (workers < 2) return;
#ifdef _WIN32
    InitializeCriticalSection(&p->lock);
    InitializeConditionVariable(&p->wake);
    InitializeConditionVariable(&p->done);
#else
    if (pthread_mutex_init(&p->lock, NULL) != 0) return;
    if (pthread_cond_init(&p->wake, NULL) != 0) { pthread_mutex_destroy(&p->lock); return; }
    if (pthread_cond_init(&p->done, NULL) != 0) {
        pthread_cond_destroy(&p->wake);
        pthread_mutex_destroy(&p->lock);
        return;
    }
#endif
    while (p->workers < workers) {
        spkr__pool_arg *a = &p->arg[p->started];
        a->pool = p;
        a->worker = p->workers;
#ifdef _WIN32
        p->thread[p->started] = CreateThread(NULL, 0, spkr__pool_thread, a, 0, NULL);
        if (!p->thread[p->started]) break;
#else
        if (pthread_create(&p->thread[p->started], NULL, spkr__pool_thread, a) != 0) break;
#endif
        p->started++;
        p->workers++;
    }
    if (p->started == 0) { /* no thread could start: the caller works alone */
#ifdef _WIN32
        DeleteCriticalSection(&p->lock);
#else
        pthread_cond_destroy(&p->done);
        pthread_cond_destroy(&p->wake);
        pthread_mutex_destroy(&p->lock);
#endif
    }
#else
    (void)workers;
#endif
}

/* Runs items 0..count-1 of fn; returns when every item is done. */
static void spkr__pool_run(spkr__pool *p, int count, spkr__task_fn fn, void *ctx) {
    int i;
#ifndef SPKR_NO_THREADS
    if (p->started > 0 && count > 1) {
        SPKR__LOCK(p);
        p->fn = fn;
        p->ctx = ctx;
        p->count = count;
        p->next = 0;
        p->busy = p->started;
        p->generation++;
        SPKR__WAKE_ALL(p, wake);
        SPKR__UNLOCK(p);
        spkr__pool_work(p, 0);
        SPKR__LOCK(p);
        for (i = 0; p->busy > 0 && i < SPKR__POOL_SPINS; i++) spkr__pool_pause(p);
        while (p->busy > 0) SPKR__WAIT(p, done);
        SPKR__UNLOCK(p);
        return;
    }
#endif
    (void)p;
    for (i = 0; i < count; i++) fn(ctx, i, 0);
}

static void spkr__pool_stop(spkr__pool *p) {
#ifndef SPKR_NO_THREADS
    int i;
    if (p->started == 0) return;
    SPKR__LOCK(p);
    p->quit = 1;
    SPKR__WAKE_ALL(p, wake);
    SPKR__UNLOCK(p);
    for (i = 0; i < p->started; i++) {
#ifdef _WIN32
        WaitForSingleObject(p->thread[i], INFINITE);
        CloseHandle(p->thread[i]);
#else
        pthread_join(p->thread[i], NULL);
#endif
    }
#ifdef _WIN32
    DeleteCriticalSection(&p->lock);
#else
    pthread_cond_destroy(&p->done);
    pthread_cond_destroy(&p->wake);
    pthread_mutex_destroy(&p->lock);
#endif
    p->started = 0;
#endif
    p->workers = 1;
}

/* Rows [y0, y1) of band `item` when h rows are cut into `bands` bands. */
static void spkr__band(int item, int bands, int h, int *y0, int *y1) {
    *y0 = (int)((int64_t)h * item / bands);
    *y1 = (int)((int64_t)h * (item + 1) / bands);
}

/* ======================================================================== */
/* 2. Spike streams                                                         */
/* ======================================================================== */

static spkr_result spkr__check_size(int width, int height) {
    if (width <= 0 || height <= 0) return SPKR_ERROR_BAD_DIMENSIONS;
    if (width > SPKR_MAX_DIMENSION || height > SPKR_MAX_DIMENSION) return SPKR_ERROR_TOO_BIG;
    if ((int64_t)width * (int64_t)height > (int64_t)SPKR_MAX_PIXELS) return SPKR_ERROR_TOO_BIG;
    return SPKR_OK;
}

/* Bytes of one packed frame of `pixels` bits, stored or upright: the last
   byte is padded with zero bits when the count is not a multiple of 8. */
static size_t spkr__packed_bytes(size_t pixels) { return (pixels + 7u) / 8u; }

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
    if (f.row_tag_bits == 0) *stored_frame_bytes = spkr__packed_bytes((size_t)f.width * (size_t)f.height);
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_stream_init(spkr_stream *s, const spkr_stream_desc *desc) {
    spkr_result r;
    if (!s || !desc) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__check_size(desc->width, desc->height);
    if (r != SPKR_OK) return r;
    memset(s, 0, sizeof(*s));
    s->width = desc->width;
    s->height = desc->height;
    s->frame_bytes = spkr__packed_bytes((size_t)desc->width * (size_t)desc->height);
    s->allocator = desc->allocator;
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

/* --- spike counting: the one place frames are added up per pixel -------- */
/* Bit j of a byte as 8 uint16 lanes of 0/1, in memory order on every host:
   adding (or subtracting) 16 bytes of it to 8 uint16 counts counts 8 pixels
   with two 64-bit additions (no carry crosses a lane while counts stay below
   65536). */
#define SPKR__SPREAD1(b) {(b) & 1, ((b) >> 1) & 1, ((b) >> 2) & 1, ((b) >> 3) & 1, \
                          ((b) >> 4) & 1, ((b) >> 5) & 1, ((b) >> 6) & 1, ((b) >> 7) & 1}
#define SPKR__SPREAD4(b) SPKR__SPREAD1(b), SPKR__SPREAD1((b) + 1), SPKR__SPREAD1((b) + 2), SPKR__SPREAD1((b) + 3)
#define SPKR__SPREAD16(b) SPKR__SPREAD4(b), SPKR__SPREAD4((b) + 4), SPKR__SPREAD4((b) + 8), SPKR__SPREAD4((b) + 12)
#define SPKR__SPREAD64(b) SPKR__SPREAD16(b), SPKR__SPREAD16((b) + 16), SPKR__SPREAD16((b) + 32), SPKR__SPREAD16((b) + 48)
static const uint16_t spkr__spread[256][8] = {SPKR__SPREAD64(0), SPKR__SPREAD64(64), SPKR__SPREAD64(128),
                                              SPKR__SPREAD64(192)};

/* counts[k] += bit k of frame (sign > 0) or -= (sign < 0), k < n. The
   caller keeps every count in 0..65535. */
static void spkr__count_frame(uint16_t *counts, const uint8_t *frame, size_t n, int sign) {
    size_t i, whole = n / 8u, k;
    for (i = 0; i < whole; i++) {
        uint64_t c0, c1, s0, s1;
        uint16_t *c = counts + 8u * i;
        memcpy(&s0, spkr__spread[frame[i]], 8);
        memcpy(&s1, spkr__spread[frame[i]] + 4, 8);
        memcpy(&c0, c, 8);
        memcpy(&c1, c + 4, 8);
        if (sign > 0) { c0 += s0; c1 += s1; }
        else { c0 -= s0; c1 -= s1; }
        memcpy(c, &c0, 8);
        memcpy(c + 4, &c1, 8);
    }
    for (k = 8u * whole; k < n; k++) { /* the pixels of a last partial byte */
        uint16_t bit = (uint16_t)((frame[k >> 3] >> (k & 7)) & 1);
        counts[k] = (uint16_t)(sign > 0 ? counts[k] + bit : counts[k] - bit);
    }
}

SPKRDEF spkr_result spkr_stream_count(const spkr_stream *s, int t0, int t1, uint16_t *counts) {
    size_t n;
    int t;
    if (!s || !counts || !s->bits) return SPKR_ERROR_INVALID_ARGUMENT;
    n = (size_t)s->width * (size_t)s->height;
    t0 = spkr__clampi(t0, 0, s->frames);
    t1 = spkr__clampi(t1, 0, s->frames);
    if (t1 - t0 > 65535) return SPKR_ERROR_TOO_BIG; /* uint16 counts */
    memset(counts, 0, n * sizeof(uint16_t));
    for (t = t0; t < t1; t++) spkr__count_frame(counts, s->bits + (size_t)t * s->frame_bytes, n, 1);
    return SPKR_OK;
}

/* --- frames of a stream: what light inference and the filters read ------ */
/* A run of upright packed frames, polls [first, first + count), of a stream
   whose polls are [begin, end) (end = SPKR__NO_END while the stream goes on):
   a stream in memory, or the reconstructor's window of a stream of any
   length. Windows clip to [begin, end); reading a poll outside [first,
   first + count) is a bug of the caller (asserted). */
#define SPKR__NO_END INT64_MAX
typedef struct spkr__frames {
    const uint8_t *bits;      /* frame storage: poll `first` is at slot `start` */
    size_t frame_bytes;
    int width, height;
    int64_t first, count;
    int64_t begin, end;
    int64_t start, slots;     /* a ring of `slots` frames (0: contiguous from bits) */
} spkr__frames;

static spkr__frames spkr__stream_frames(const spkr_stream *s) {
    spkr__frames f;
    f.bits = s->bits;
    f.frame_bytes = s->frame_bytes;
    f.width = s->width;
    f.height = s->height;
    f.first = 0;
    f.count = s->frames;
    f.begin = 0;
    f.end = s->frames;
    f.start = f.slots = 0;
    return f;
}
static inline const uint8_t *spkr__frame_at(const spkr__frames *f, int64_t poll) {
    int64_t i = poll - f->first + f->start;
    SPKR__HOT_ASSERT(poll >= f->first && poll < f->first + f->count);
    if (f->slots && i >= f->slots) i -= f->slots;
    return f->bits + (size_t)i * f->frame_bytes;
}
/* Polls [lo, hi) clipped to the stream. */
static void spkr__clip_polls(const spkr__frames *f, int64_t *lo, int64_t *hi) {
    if (*lo < f->begin) *lo = f->begin;
    if (*hi > f->end) *hi = f->end;
    if (*hi < *lo) *hi = *lo;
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

/* Frames padded to whole bytes (W*H not a multiple of 8): the pad bits of a
   frame's last byte, P = 8*ceil(W*H/8) - W*H of them (0..7). */
static unsigned spkr__pad_bits(size_t pixels) { return (unsigned)(8u * spkr__packed_bytes(pixels) - pixels); }

/* Rotate 180 of a frame of nb bytes padded with P bits: reversing the whole
   bit string (byte order and the bits of each byte) puts stored pixel k at
   bit 8*nb-1-k = (N-1-k) + P, so upright pixel j lands P bits above bit j; a
   shift down by P then drops the stored pad bits (now the lowest P) and
   leaves the upright pad bits zero. Writing is the inverse: a shift up by P
   (the upright pad bits leave past the top), then the reversal. */
static void spkr__stored_to_upright_rot180(const uint8_t *stored, uint8_t *upright, size_t nb, unsigned pad) {
    size_t j;
    for (j = 0; j < nb; j++) upright[j] = spkr__reversed_bits[stored[nb - 1u - j]];
    if (pad == 0) return;
    for (j = 0; j < nb; j++) /* in place, ascending: byte j+1 is still unshifted */
        upright[j] = (uint8_t)((upright[j] >> pad) | (j + 1u < nb ? (unsigned)upright[j + 1u] << (8u - pad) : 0u));
}
static void spkr__upright_to_stored_rot180(const uint8_t *upright, uint8_t *stored, size_t nb, unsigned pad) {
    size_t j;
    for (j = 0; j < nb; j++) { /* stored byte j = reversed byte nb-1-j of (upright shifted up by pad) */
        size_t i = nb - 1u - j;
        unsigned up = upright[i];
        if (pad) up = (up << pad) | (i > 0 ? (unsigned)upright[i - 1u] >> (8u - pad) : 0u);
        stored[j] = spkr__reversed_bits[up & 0xFFu];
    }
}
/* A frame copied as it is, its pad bits (the top `pad` bits of the last byte) cleared. */
static void spkr__copy_frame_clear_pad(uint8_t *dst, const uint8_t *src, size_t nb, unsigned pad) {
    memcpy(dst, src, nb);
    if (pad) dst[nb - 1u] = (uint8_t)(dst[nb - 1u] & ((1u << (8u - pad)) - 1u));
}

/* Stored frame -> upright frame, and back (the exact inverse; tags and pad
   bits written as zero, the input's pad bits ignored). With row tags (width
   and tags whole bytes, so no pad) rows move one at a time: stored row y
   holds upright row h-1-y (vertical flip), row y (none), or row h-1-y
   reversed pixel by pixel (rotate 180). */
static void spkr__stored_to_upright(const spkr_format *f, const uint8_t *stored, uint8_t *upright) {
    size_t w = (size_t)f->width, h = (size_t)f->height, nb = spkr__packed_bytes(w * h), x, y, j;
    unsigned pad = spkr__pad_bits(w * h);
    if (f->row_tag_bits > 0) {
        size_t row = w / 8u, stride = row + (size_t)f->row_tag_bits / 8u;
        for (y = 0; y < h; y++) {
            const uint8_t *src = stored + y * stride;
            if (f->orientation == SPKR_ORIENT_NONE) memcpy(upright + y * row, src, row);
            else if (f->orientation == SPKR_ORIENT_ROTATE_180)
                for (j = 0; j < row; j++) upright[(h - 1u - y) * row + row - 1u - j] = spkr__reversed_bits[src[j]];
            else memcpy(upright + (h - 1u - y) * row, src, row);
        }
    } else if (f->orientation == SPKR_ORIENT_NONE) {
        spkr__copy_frame_clear_pad(upright, stored, nb, pad);
    } else if (f->orientation == SPKR_ORIENT_ROTATE_180) {
        spkr__stored_to_upright_rot180(stored, upright, nb, pad);
    } else if (w % 8u == 0) {
        size_t row = w / 8u;
        for (y = 0; y < h; y++) memcpy(upright + y * row, stored + (h - 1u - y) * row, row);
    } else { /* rows are not byte aligned: move bit by bit (the pad bits stay zero) */
        memset(upright, 0, nb);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                if (spkr__get_bit(stored, spkr__stored_index(f, x, y))) spkr__put_bit(upright, y * w + x, 1);
    }
}

static void spkr__upright_to_stored(const spkr_format *f, const uint8_t *upright, uint8_t *stored) {
    size_t w = (size_t)f->width, h = (size_t)f->height, nb = spkr__packed_bytes(w * h), x, y, j;
    unsigned pad = spkr__pad_bits(w * h);
    if (f->row_tag_bits > 0) {
        size_t row = w / 8u, tag = (size_t)f->row_tag_bits / 8u;
        for (y = 0; y < h; y++) {
            uint8_t *dst = stored + y * (row + tag);
            if (f->orientation == SPKR_ORIENT_NONE) memcpy(dst, upright + y * row, row);
            else if (f->orientation == SPKR_ORIENT_ROTATE_180)
                for (j = 0; j < row; j++) dst[j] = spkr__reversed_bits[upright[(h - 1u - y) * row + row - 1u - j]];
            else memcpy(dst, upright + (h - 1u - y) * row, row);
            memset(dst + row, 0, tag);
        }
    } else if (f->orientation == SPKR_ORIENT_NONE) {
        spkr__copy_frame_clear_pad(stored, upright, nb, pad);
    } else if (f->orientation == SPKR_ORIENT_ROTATE_180) {
        spkr__upright_to_stored_rot180(upright, stored, nb, pad);
    } else if (w % 8u == 0) {
        size_t row = w / 8u;
        for (y = 0; y < h; y++) memcpy(stored + (h - 1u - y) * row, upright + y * row, row);
    } else {
        memset(stored, 0, nb);
        for (y = 0; y < h; y++)
            for (x = 0; x < w; x++)
                if (spkr__get_bit(upright, y * w + x)) spkr__put_bit(stored, spkr__stored_index(f, x, y), 1);
    }
}

SPKRDEF spkr_result spkr_encode_frame(const spkr_format *format, const uint8_t *upright, void *stored) {
    spkr_format f;
    spkr_result r = spkr__resolve_format(format, &f);
    if (r != SPKR_OK) return r;
    if (!upright || !stored) return SPKR_ERROR_INVALID_ARGUMENT;
    spkr__upright_to_stored(&f, upright, (uint8_t *)stored);
    return SPKR_OK;
}

/* --- push decoder ------------------------------------------------------ */

SPKRDEF spkr_result spkr_decoder_init(spkr_decoder *d, const spkr_decoder_desc *desc) {
    spkr_decoder nd;
    spkr_result r;
    if (!d || !desc) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&nd, 0, sizeof(nd));
    nd.allocator = desc->allocator;
    r = spkr__resolve_format(&desc->format, &nd.format);
    if (r != SPKR_OK) return r;
    r = spkr_format_frame_bytes(&nd.format, &nd.stored_frame_bytes);
    if (r != SPKR_OK) return r;
    nd.frame_bytes = spkr__packed_bytes((size_t)nd.format.width * (size_t)nd.format.height);
    nd.pending = (uint8_t *)spkr__alloc(&nd.allocator, nd.stored_frame_bytes); /* one partial stored frame */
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
    if (consumed) *consumed = 0;
    if (!d || !d->pending || (!data && size) || !on_frame) return SPKR_ERROR_INVALID_ARGUMENT;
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
        spkr__stored_to_upright(&d->format, whole, d->frame);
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
    {
        spkr_decoder_desc dd;
        spkr_stream_desc sd;
        dd.format = desc->format;
        dd.allocator = desc->allocator;
        r = spkr_decoder_init(&j->dec, &dd);
        if (r != SPKR_OK) return r;
        sd.width = j->dec.format.width;
        sd.height = j->dec.format.height;
        sd.allocator = desc->allocator;
        r = spkr_stream_init(&j->s, &sd);
    }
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
    buf = (uint8_t *)spkr__alloc(&s->allocator, stored);
    if (!buf) return SPKR_ERROR_OUT_OF_MEMORY;
    for (t = first; t < first + count && r == SPKR_OK; t++) {
        spkr__upright_to_stored(&f, s->bits + (size_t)t * s->frame_bytes, buf);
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
    if (!buf) return SPKR_ERROR_INVALID_ARGUMENT;
    if (capacity < need) return SPKR_ERROR_INVALID_ARGUMENT; /* the writer checks again, as a second guard */
    w.p = (uint8_t *)buf;
    w.left = capacity;
    return spkr_encode_callback(s, format, first, count, spkr__write_memory, &w);
}

/* --- the frame size of a headerless file ------------------------------- */

static const int spkr__known_sizes[][2] = {
    {400, 250},   /* PKU camera, REDS-based sets */
    {248, 250},   /* UHSR captures with 248 of their 250 columns kept (whole bytes a frame) */
    {250, 250},   /* UHSR captures, whole (frames padded to 7,813 bytes) */
    {1000, 1000}, /* PCIe capture camera */
    {1920, 1080}, /* the 1920x1080 camera, its frame headers removed */
};
enum {
    SPKR__GUESS_MIN_SIDE = 16,   /* pixels: smaller sides have too few neighbours to tell */
    SPKR__GUESS_MAX_ASPECT = 4,  /* longest side at most 4x the shortest */
    SPKR__GUESS_FRAMES = 64,     /* frames counted for every length (fewer when the prefix holds fewer of
                                    400x250): the same polls per pixel for all lengths */
    SPKR__GUESS_MIN_FRAMES = 8,  /* and never fewer: two halves of 4 polls */
    SPKR__GUESS_MAX_REPEAT = 16, /* a frame tested as 2..16 shorter frames stacked */
    SPKR__GUESS_SIZES_PER_LENGTH = 128
};
/* A frame W x H is m frames of W x H/m stacked when W x H/m has at least
   this fraction of its contrast (both see the same pixels; the margin is for
   chance). Half frames of a real one mix two pixels per bit: 0.66-0.86 of
   the contrast on the shared and simulated files. */
#define SPKR__GUESS_REPEAT_MARGIN 0.95

/* Scratch of a guess: spike counts of the first and second half of the
   frames counted, for the longest length tried, and a histogram. */
typedef struct spkr__guess_work {
    uint16_t *first, *second;
    size_t *histogram;
    size_t frames;            /* frames counted for every length */
} spkr__guess_work;

static int spkr__is_known_size(int w, int h) {
    size_t i;
    for (i = 0; i < sizeof(spkr__known_sizes) / sizeof(spkr__known_sizes[0]); i++)
        if (spkr__known_sizes[i][0] == w && spkr__known_sizes[i][1] == h) return 1;
    return 0;
}

/* Clips counts of at most max_count to their 99.5th percentile, so that hot
   pixels (firing at almost every poll) do not dominate the correlations.
   histogram has 65536 entries. */
static void spkr__clip_counts(uint16_t *counts, size_t n, size_t max_count, size_t *histogram) {
    size_t k, seen = 0;
    unsigned q = 0;
    memset(histogram, 0, (max_count + 1u) * sizeof(size_t));
    for (k = 0; k < n; k++) histogram[counts[k]]++;
    while (q < max_count && (seen += histogram[q]) < n - n / 200u) q++; /* 99.5% of the counts are <= q */
    for (k = 0; k < n; k++)
        if (counts[k] > q) counts[k] = (uint16_t)q;
}

/* Covariance (correlate 0) or Pearson correlation (correlate 1) of a[k] and
   b[k + offset], k < n - offset; a correlation is 0 when either side has no
   variance (a uniform frame tells nothing). */
static double spkr__offset_moment(const uint16_t *a, const uint16_t *b, size_t n, size_t offset, int correlate) {
    double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0, m, vx, vy;
    size_t k, pairs;
    if (offset >= n) return 0.0;
    pairs = n - offset;
    for (k = 0; k < pairs; k++) {
        double x = a[k], y = b[k + offset];
        sx += x; sy += y; sxx += x * x; syy += y * y; sxy += x * y;
    }
    m = (double)pairs;
    if (!correlate) return (sxy - sx * sy / m) / m;
    vx = sxx - sx * sx / m;
    vy = syy - sy * sy / m;
    if (vx <= 0.0 || vy <= 0.0) return 0.0;
    return (sxy - sx * sy / m) / sqrt(vx * vy);
}

/* Scores one size W x H: counts of its frame length over the first and
   second half of w->frames frames. Contrast, in spikes per poll: the square
   root of the covariance, over the stored bits, of the firing rates of the
   two halves. At the true length each bit is one pixel in both halves, so
   that is the spread of the pixels' rates, the noise of the halves being
   independent; at another length a bit shows different pixels in turn, and
   the two halves agree less. Spatial: correlation of the summed, clipped
   counts of pixel k and pixel k + W. */
static void spkr__score_size(const uint8_t *prefix, spkr__guess_work *w, spkr_size_candidate *c) {
    size_t n = (size_t)c->width * (size_t)c->height, fb = spkr__packed_bytes(n), half = w->frames / 2u, t, k;
    double cov;
    memset(w->first, 0, n * sizeof(uint16_t));
    memset(w->second, 0, n * sizeof(uint16_t));
    for (t = 0; t < 2u * half; t++) spkr__count_frame(t < half ? w->first : w->second, prefix + t * fb, n, 1);
    cov = spkr__offset_moment(w->first, w->second, n, 0, 0) / ((double)half * (double)half);
    for (k = 0; k < n; k++) w->first[k] = (uint16_t)(w->first[k] + w->second[k]);
    spkr__clip_counts(w->first, n, 2u * half, w->histogram);
    c->spatial = spkr__offset_moment(w->first, w->first, n, (size_t)c->width, 1);
    c->contrast = cov > 0.0 ? sqrt(cov) : 0.0;
    c->score = (c->spatial > 0.0 ? c->spatial : 0.0) * c->contrast;
    c->frames = (int)(2u * half);
    c->known = spkr__is_known_size(c->width, c->height);
    c->repeats = 0;
}

/* Is W x H m frames of W x H/m stacked (m = 2..MAX_REPEAT dividing H)? The
   shorter frames show the same pixels, so they have as much contrast. */
static int spkr__size_repeats(const uint8_t *prefix, spkr__guess_work *w, const spkr_size_candidate *c) {
    int m;
    for (m = 2; m <= SPKR__GUESS_MAX_REPEAT; m++) {
        spkr_size_candidate part;
        if (c->height % m || c->height / m < SPKR__GUESS_MIN_SIDE) continue;
        memset(&part, 0, sizeof(part));
        part.width = c->width;
        part.height = c->height / m;
        spkr__score_size(prefix, w, &part);
        if (part.contrast >= SPKR__GUESS_REPEAT_MARGIN * c->contrast) return 1;
    }
    return 0;
}

/* Better first: not repeating, then a higher score, then a known size. */
static int spkr__candidate_better(const spkr_size_candidate *a, const spkr_size_candidate *b) {
    if (a->repeats != b->repeats) return a->repeats < b->repeats;
    if (a->score != b->score) return a->score > b->score;
    return a->known > b->known;
}
/* Inserts c into the sorted list out[0..*count) of at most capacity entries. */
static void spkr__keep_candidate(spkr_size_candidate *out, int capacity, int *count, const spkr_size_candidate *c) {
    int i;
    if (*count == capacity && !spkr__candidate_better(c, &out[capacity - 1])) return; /* not among the best */
    i = *count < capacity ? (*count)++ : capacity - 1;
    for (; i > 0 && spkr__candidate_better(c, &out[i - 1]); i--) out[i] = out[i - 1];
    out[i] = *c;
}

static int spkr__size_allowed(int64_t w, int64_t h) {
    return w >= SPKR__GUESS_MIN_SIDE && h >= SPKR__GUESS_MIN_SIDE && w <= SPKR__GUESS_MAX_ASPECT * h &&
           h <= SPKR__GUESS_MAX_ASPECT * w && spkr__check_size((int)w, (int)h) == SPKR_OK;
}

/* The sizes of frame_bytes bytes a frame worth trying into
   sizes[0..SIZES_PER_LENGTH): the known ones, and with `derived` every W x H
   within the side and aspect limits (W*H in [8*frame_bytes - 7,
   8*frame_bytes]). Returns the count. */
static int spkr__sizes_of_length(size_t frame_bytes, int derived, spkr_size_candidate *sizes) {
    int n = 0, i;
    size_t j;
    int64_t pixels, w;
    memset(sizes, 0, SPKR__GUESS_SIZES_PER_LENGTH * sizeof(*sizes));
    for (pixels = 8 * (int64_t)frame_bytes - 7; derived && pixels <= 8 * (int64_t)frame_bytes; pixels++)
        for (w = 1; w * w <= pixels && n + 2 <= SPKR__GUESS_SIZES_PER_LENGTH; w++) { /* w <= sqrt: w x h and h x w */
            int64_t h = pixels / w;
            if (pixels <= 0 || pixels % w || !spkr__size_allowed(w, h)) continue;
            sizes[n].width = (int)w; sizes[n].height = (int)h; n++;
            if (w != h) { sizes[n].width = (int)h; sizes[n].height = (int)w; n++; }
        }
    for (j = 0; j < sizeof(spkr__known_sizes) / sizeof(spkr__known_sizes[0]); j++) {
        int kw = spkr__known_sizes[j][0], kh = spkr__known_sizes[j][1], dup = 0;
        if (spkr__packed_bytes((size_t)kw * (size_t)kh) != frame_bytes) continue;
        for (i = 0; i < n; i++) dup |= sizes[i].width == kw && sizes[i].height == kh;
        if (!dup && n < SPKR__GUESS_SIZES_PER_LENGTH) { sizes[n].width = kw; sizes[n].height = kh; n++; }
    }
    return n;
}

/* Frames counted for every length: 64, or as many 400x250 frames as the
   prefix holds (a short recording), at least MIN_FRAMES. */
static size_t spkr__guess_frame_count(size_t prefix_size) {
    size_t f = prefix_size / 12500u;
    if (f > (size_t)SPKR__GUESS_FRAMES) f = (size_t)SPKR__GUESS_FRAMES;
    return f < (size_t)SPKR__GUESS_MIN_FRAMES ? (size_t)SPKR__GUESS_MIN_FRAMES : f;
}

/* Is frame length b tried? The prefix must hold the frames counted, and b
   must divide the file (derived sizes) or be a known size's length (when the
   file's length is unknown, or divisible by it). */
static int spkr__length_wanted(size_t b, size_t prefix_size, size_t frames, uint64_t total_bytes, int *derived) {
    size_t j;
    int known = 0;
    if (b == 0 || b > prefix_size / frames || b > (size_t)SPKR_MAX_PIXELS / 8u) return 0;
    *derived = total_bytes > 0 && total_bytes % b == 0 && 8u * b >= (size_t)SPKR__GUESS_MIN_SIDE * SPKR__GUESS_MIN_SIDE;
    for (j = 0; j < sizeof(spkr__known_sizes) / sizeof(spkr__known_sizes[0]); j++)
        known |= spkr__packed_bytes((size_t)spkr__known_sizes[j][0] * (size_t)spkr__known_sizes[j][1]) == b &&
                 (total_bytes == 0 || total_bytes % b == 0);
    return *derived || known;
}

static void spkr__guess_work_free(const spkr_allocator *a, spkr__guess_work *w) {
    spkr__free(a, w->first);
    spkr__free(a, w->second);
    spkr__free(a, w->histogram);
}
static spkr_result spkr__guess_work_init(const spkr_allocator *a, size_t longest, size_t frames, spkr__guess_work *w) {
    w->frames = frames;
    w->first = (uint16_t *)spkr__calloc(a, 8u * longest, sizeof(uint16_t));
    w->second = (uint16_t *)spkr__calloc(a, 8u * longest, sizeof(uint16_t));
    w->histogram = (size_t *)spkr__calloc(a, 65536u, sizeof(size_t));
    if (w->first && w->second && w->histogram) return SPKR_OK;
    spkr__guess_work_free(a, w);
    return SPKR_ERROR_OUT_OF_MEMORY;
}

SPKRDEF spkr_result spkr_guess_frame_size(const void *prefix, size_t prefix_size, uint64_t total_bytes,
                                          const spkr_allocator *allocator, spkr_size_candidate *out, int capacity,
                                          int *count) {
    spkr_allocator a;
    spkr_size_candidate sizes[SPKR__GUESS_SIZES_PER_LENGTH];
    spkr__guess_work w;
    size_t b, longest = 0, frames = spkr__guess_frame_count(prefix_size);
    int derived, i, kept;
    spkr_result r;
    if (!prefix || !out || capacity <= 0 || !count) return SPKR_ERROR_INVALID_ARGUMENT;
    *count = 0;
    memset(&a, 0, sizeof(a));
    if (allocator) a = *allocator;
    for (b = 1; b <= prefix_size / frames; b++) /* the longest length tried sizes the scratch */
        if (spkr__length_wanted(b, prefix_size, frames, total_bytes, &derived)) longest = b;
    if (longest == 0) return SPKR_OK;
    if ((r = spkr__guess_work_init(&a, longest, frames, &w)) != SPKR_OK) return r;
    for (b = 1; b <= longest; b++) {
        int n;
        if (!spkr__length_wanted(b, prefix_size, frames, total_bytes, &derived)) continue;
        n = spkr__sizes_of_length(b, derived, sizes);
        for (i = 0; i < n; i++) {
            spkr__score_size((const uint8_t *)prefix, &w, &sizes[i]);
            spkr__keep_candidate(out, capacity, count, &sizes[i]);
        }
    }
    /* stacked frames among the best: marked, and the list sorted again */
    kept = *count;
    *count = 0;
    for (i = 0; i < kept; i++) sizes[i % SPKR__GUESS_SIZES_PER_LENGTH] = out[i];
    for (i = 0; i < kept && i < SPKR__GUESS_SIZES_PER_LENGTH; i++) {
        sizes[i].repeats = spkr__size_repeats((const uint8_t *)prefix, &w, &sizes[i]);
        spkr__keep_candidate(out, capacity, count, &sizes[i]);
    }
    spkr__guess_work_free(&a, &w);
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_frame_size_score(const void *prefix, size_t prefix_size, int width, int height,
                                          const spkr_allocator *allocator, spkr_size_candidate *out) {
    spkr_allocator a;
    spkr_size_candidate c;
    spkr__guess_work w;
    size_t b, frames = spkr__guess_frame_count(prefix_size);
    spkr_result r;
    if (!prefix || !out) return SPKR_ERROR_INVALID_ARGUMENT;
    if ((r = spkr__check_size(width, height)) != SPKR_OK) return r;
    b = spkr__packed_bytes((size_t)width * (size_t)height);
    if (prefix_size / b < frames) return SPKR_ERROR_TRUNCATED;
    memset(&a, 0, sizeof(a));
    if (allocator) a = *allocator;
    if ((r = spkr__guess_work_init(&a, b, frames, &w)) != SPKR_OK) return r;
    memset(&c, 0, sizeof(c));
    c.width = width;
    c.height = height;
    spkr__score_size((const uint8_t *)prefix, &w, &c);
    c.repeats = spkr__size_repeats((const uint8_t *)prefix, &w, &c);
    *out = c;
    spkr__guess_work_free(&a, &w);
    return SPKR_OK;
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
/* Writes a new file at path through write_fn(user, f): never over anything
   that exists there (checked with stat() on POSIX systems, so that a FIFO is
   not opened, then created with C11's exclusive "x" mode, which also refuses
   a link), and on failure the file this call created is removed. */
typedef int (*spkr__file_writer_fn)(void *user, FILE *f); /* nonzero = failed */
static spkr_result spkr__write_new_file(const char *path, spkr__file_writer_fn write_fn, void *user) {
    FILE *f;
    int failed;
#if defined(__unix__) || defined(__APPLE__)
    struct stat st;
    if (stat(path, &st) == 0) return SPKR_ERROR_FILE_EXISTS;
#else
    if ((f = fopen(path, "rb")) != NULL) { fclose(f); return SPKR_ERROR_FILE_EXISTS; }
#endif
    f = fopen(path, "wbx");
    if (!f) return SPKR_ERROR_IO; /* no directory, no permission, or created meanwhile */
    failed = write_fn(user, f);
    failed |= fflush(f) != 0;
    failed |= fclose(f) != 0;
    if (failed) { remove(path); return SPKR_ERROR_IO; }
    return SPKR_OK;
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

typedef struct spkr__encode_job { const spkr_stream *s; const spkr_format *format; int first, count; } spkr__encode_job;
static int spkr__encode_to_file(void *user, FILE *f) {
    spkr__encode_job *j = (spkr__encode_job *)user;
    return spkr_encode_callback(j->s, j->format, j->first, j->count, spkr__write_file, f) != SPKR_OK;
}
SPKRDEF spkr_result spkr_encode_file(const char *path, const spkr_stream *s, const spkr_format *format, int first, int count) {
    spkr__encode_job job;
    size_t size;
    spkr_result r = spkr_encoded_size(s, format, first, count, &size); /* bad arguments before any file exists */
    if (r != SPKR_OK) return r;
    if (!path) return SPKR_ERROR_INVALID_ARGUMENT;
    job.s = s; job.format = format; job.first = first; job.count = count;
    return spkr__write_new_file(path, spkr__encode_to_file, &job);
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
    double lamp = d->flicker > 0.0f ? 1.0 + d->flicker * sin(6.283185307179586 * (double)poll / d->flicker_period)
                                    : 1.0; /* the lamp's factor: libm once per poll; >= 0, as flicker <= 1 */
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
            if (d->flicker > 0.0f) g = (float)(g * lamp);
            /* clamped to 0..255; written so that NaN (a NaN pixel of the scene) gives 0 */
            out[(size_t)y * width + x] = g >= 0.0f ? (g <= 255.0f ? g : 255.0f) : 0.0f;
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
        if (!spkr__all_finite(im->pixels, (size_t)im->width * im->height)) return SPKR_ERROR_INVALID_ARGUMENT;
    }
    *out = *d;
    *w = d->width > 0 ? d->width : d->images[0].width;
    *h = d->height > 0 ? d->height : d->images[0].height;
    if (d->width < 0 || d->height < 0) return SPKR_ERROR_BAD_DIMENSIONS;
    r = spkr__check_size(*w, *h);
    if (r != SPKR_OK) return r;
    if (out->rate == 0.0f) out->rate = 0.6f;
    if (out->flicker_period == 0.0f) out->flicker_period = 200.0f;
    /* finite, non-negative parameters only: NaN would poison every charge */
    if (!(out->rate > 0.0f && out->rate <= 1.0f) || !(out->photons >= 0.0f && out->photons <= 1e6f) ||
        !(out->dark >= 0.0f && out->dark <= 1.0f) || !(out->gain_spread >= 0.0f && out->gain_spread <= 1.0f) ||
        !(out->threshold_spread >= 0.0f && out->threshold_spread <= 0.5f) ||
        !(out->hot_fraction >= 0.0f && out->hot_fraction <= 1.0f) || out->polls_per_image < 0 ||
        !(out->flicker >= 0.0f && out->flicker <= 1.0f) || !(out->flicker_period >= 2.0f && out->flicker_period <= 1e9f))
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
    memset(frame_bits, 0, spkr__packed_bytes(n));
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
    {
        spkr_stream_desc sd;
        sd.width = sim.width;
        sd.height = sim.height;
        sd.allocator = sim.desc.allocator;
        r = spkr_stream_init(&s, &sd);
    }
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
/* 4. Light inference: pixel statistics and exposure, TFP, TFI              */
/* ======================================================================== */
/* Turns spikes around one poll into light in spikes per poll, pixel by pixel,
   without looking at neighbours or motion: the preliminary estimates that the
   temporal filters refine, and the baselines they are measured against. All
   of it reads frames through an spkr__frames window (section 2), so it serves
   a stream in memory and the reconstructor's window of a stream alike. */

/* --- per-pixel statistics and automatic exposure ------------------------- */

SPKRDEF spkr_result spkr_census_init(spkr_census *c, const spkr_stream_desc *desc) {
    spkr_census nc;
    size_t n;
    spkr_result r;
    if (!c || !desc) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__check_size(desc->width, desc->height);
    if (r != SPKR_OK) return r;
    memset(&nc, 0, sizeof(nc));
    nc.width = desc->width;
    nc.height = desc->height;
    nc.allocator = desc->allocator;
    n = (size_t)desc->width * (size_t)desc->height;
    nc.counts = (uint32_t *)spkr__calloc(&nc.allocator, n, sizeof(uint32_t));
    nc.recent = (uint16_t *)spkr__calloc(&nc.allocator, n, sizeof(uint16_t));
    if (!nc.counts || !nc.recent) {
        spkr__free(&nc.allocator, nc.counts);
        spkr__free(&nc.allocator, nc.recent);
        return SPKR_ERROR_OUT_OF_MEMORY;
    }
    *c = nc;
    return SPKR_OK;
}

SPKRDEF void spkr_census_add(spkr_census *c, const uint8_t *frame_bits) {
    size_t n, k;
    if (!c || !c->counts || !frame_bits) return;
    n = (size_t)c->width * (size_t)c->height;
    spkr__count_frame(c->recent, frame_bits, n, 1);
    c->frames++;
    if (++c->recent_frames == 65535) { /* uint16 counts are full: move them on */
        for (k = 0; k < n; k++) { c->counts[k] += c->recent[k]; c->recent[k] = 0; }
        c->recent_frames = 0;
    }
}

SPKRDEF spkr_result spkr_census_summary_of(const spkr_census *c, spkr_census_summary *out) {
    size_t n, k, hist_total = 0, target, acc = 0;
    uint32_t hist[1025];
    uint64_t total = 0;
    int64_t hot = 0, dead = 0;
    double hot_limit;
    int b;
    if (!c || !c->counts || !out) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(out, 0, sizeof(*out));
    out->frames = c->frames;
    out->white_rate = 1e-6f; /* an empty stream */
    if (c->frames <= 0) return SPKR_OK;
    n = (size_t)c->width * (size_t)c->height;
    /* histogram of per-pixel rates in 1/1024 steps; hot pixels left out of it */
    memset(hist, 0, sizeof(hist));
    hot_limit = 0.95 * (double)c->frames;
    for (k = 0; k < n; k++) {
        uint64_t count = (uint64_t)c->counts[k] + c->recent[k];
        int is_hot = (double)count > hot_limit;
        total += count;
        dead += count == 0;
        hot += is_hot;
        if (c->frames >= 20 && is_hot) continue;
        hist[(size_t)((double)count / (double)c->frames * 1024.0)]++;
        hist_total++;
    }
    out->mean_rate = (double)total / ((double)n * (double)c->frames);
    out->hot_pixels = hot;
    out->dead_pixels = dead;
    if (hist_total == 0) { out->white_rate = 1.0f; return SPKR_OK; } /* every pixel hot */
    target = (size_t)(0.995 * (double)hist_total);
    for (b = 0; b <= 1024; b++) {
        acc += hist[b];
        if (acc > target) break;
    }
    /* the top bin holds only pixels firing at every poll: its upper edge
       would be 1025/1024, more than one spike per poll, so report 1 */
    if (b > 1023) b = 1023;
    out->white_rate = (float)(b + 1) / 1024.0f;
    return SPKR_OK;
}

SPKRDEF void spkr_census_free(spkr_census *c) {
    if (!c) return;
    spkr__free(&c->allocator, c->counts);
    spkr__free(&c->allocator, c->recent);
    c->counts = NULL;
    c->recent = NULL;
}

/* Automatic exposure over polls [lo, hi) of a window (the reconstructor's
   estimate, and spkr_auto_white_rate over a whole stream). 1 when the
   statistics cannot be had (no memory): the full scale. */
static float spkr__auto_white(const spkr__frames *f, int64_t lo, int64_t hi, const spkr_allocator *al) {
    spkr_census c;
    spkr_census_summary sum;
    spkr_stream_desc d;
    int64_t q;
    d.width = f->width;
    d.height = f->height;
    d.allocator = *al;
    if (spkr_census_init(&c, &d) != SPKR_OK) return 1.0f;
    for (q = lo; q < hi; q++) spkr_census_add(&c, spkr__frame_at(f, q));
    spkr_census_summary_of(&c, &sum);
    spkr_census_free(&c);
    return sum.white_rate;
}

SPKRDEF float spkr_auto_white_rate(const spkr_stream *s) {
    spkr__frames f;
    if (!s || !s->bits || s->frames <= 0) return 1e-6f;
    f = spkr__stream_frames(s);
    return spkr__auto_white(&f, 0, s->frames, &s->allocator);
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

/* --- spike counts over a sliding window of polls ------------------------- */
/* Per-pixel counts over polls [lo, hi) (at most 65535 polls), moved along a
   stream by adding the frames that enter and subtracting those that leave;
   recounted when that would be more work. Serves TFP, the coarse frames of
   the filters and TFI at the stream ends. */
typedef struct spkr__window_count {
    uint16_t *counts;        /* n pixels */
    int64_t lo, hi;          /* polls counted; lo == hi: empty */
} spkr__window_count;

static void spkr__window_count_move(spkr__window_count *w, const spkr__frames *f, int64_t lo, int64_t hi) {
    size_t n = (size_t)f->width * (size_t)f->height;
    int64_t q, overlap_lo = lo > w->lo ? lo : w->lo, overlap_hi = hi < w->hi ? hi : w->hi;
    SPKR_ASSERT(hi - lo <= 65535);
    if (lo == w->lo && hi == w->hi) return;
    if (overlap_hi - overlap_lo <= 0 || (w->hi - w->lo) + (hi - lo) - 2 * (overlap_hi - overlap_lo) >= hi - lo ||
        w->lo < f->first || w->hi > f->first + f->count) { /* cheaper, or the frames that leave are gone: recount */
        memset(w->counts, 0, n * sizeof(uint16_t));
        for (q = lo; q < hi; q++) spkr__count_frame(w->counts, spkr__frame_at(f, q), n, 1);
    } else { /* leaving frames first, so no count ever leaves 0..65535 */
        for (q = w->lo; q < overlap_lo; q++) spkr__count_frame(w->counts, spkr__frame_at(f, q), n, -1);
        for (q = overlap_hi; q < w->hi; q++) spkr__count_frame(w->counts, spkr__frame_at(f, q), n, -1);
        for (q = lo; q < overlap_lo; q++) spkr__count_frame(w->counts, spkr__frame_at(f, q), n, 1);
        for (q = overlap_hi; q < hi; q++) spkr__count_frame(w->counts, spkr__frame_at(f, q), n, 1);
    }
    w->lo = lo;
    w->hi = hi;
}

/* --- TFP --------------------------------------------------------------- */

static spkr_result spkr__tfp_resolve(const spkr_tfp_desc *d, int *window) {
    *window = d ? d->window : 0;
    if (*window < 0 || *window > 65535) return SPKR_ERROR_INVALID_ARGUMENT;
    if (*window == 0) *window = 41;
    return SPKR_OK;
}
/* Polls [lo, hi) of the TFP window of poll t, clipped to the stream. */
static void spkr__tfp_polls(const spkr__frames *f, int64_t t, int window, int64_t *lo, int64_t *hi) {
    *lo = t - window / 2;
    *hi = *lo + window;
    spkr__clip_polls(f, lo, hi);
}
/* rate = count / polls: the average over the polls that exist. The count is
   exact in float, so this is the sum of the spikes times 1/polls. */
static void spkr__counts_to_rate(const uint16_t *counts, size_t n, int64_t polls, float *rate) {
    float inv = 1.0f / (float)polls; /* polls >= 1: the window holds t */
    size_t k;
    for (k = 0; k < n; k++) rate[k] = (float)counts[k] * inv;
}

static spkr_result spkr__check_poll(const spkr_stream *s, int t, const void *out) {
    if (!s || !s->bits || !out) return SPKR_ERROR_INVALID_ARGUMENT;
    if (t < 0 || t >= s->frames) return SPKR_ERROR_OUT_OF_RANGE;
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_tfp(const spkr_stream *s, int t, const spkr_tfp_desc *desc, float *rate) {
    spkr__frames f;
    spkr__window_count w;
    int window;
    int64_t lo, hi;
    spkr_result r = spkr__check_poll(s, t, rate);
    if (r != SPKR_OK) return r;
    if ((r = spkr__tfp_resolve(desc, &window)) != SPKR_OK) return r;
    f = spkr__stream_frames(s);
    w.counts = (uint16_t *)spkr__alloc(&s->allocator, (size_t)s->width * (size_t)s->height * sizeof(uint16_t));
    if (!w.counts) return SPKR_ERROR_OUT_OF_MEMORY;
    w.lo = w.hi = 0;
    spkr__tfp_polls(&f, t, window, &lo, &hi);
    spkr__window_count_move(&w, &f, lo, hi);
    spkr__counts_to_rate(w.counts, (size_t)s->width * (size_t)s->height, hi - lo, rate);
    spkr__free(&s->allocator, w.counts);
    return SPKR_OK;
}

/* --- TFI: the spikes nearest to a poll, followed poll by poll ------------ */
/* State per pixel, for the poll t it describes: `before`, the R = min(m,
   search) nearest spikes before t (k < t), nearest first (spikes farther than
   `search` stay in it until pushed out, and are left out when the rate is
   formed); `after`, the first n_after <= R spikes in [t, t + search - 1],
   nearest first. Moving to t+1:
     - a pixel that fired at t puts t in front of `before`, and t leaves the
       front of `after`. If its `after` list was full it had looked only up to
       its last entry, so it looks on from there to t + search;
     - a pixel whose list is short had looked through t + search - 1 and now
       looks only at frame t + search.
   With m = 1 every pixel that fired at t looks on from t + 1: 64 pixels at a
   time. The rate of the state is coded (spkr__tfi_codes) so that a frame of
   TFI costs one byte per pixel in the filters' caches:
       0  no spike;  1  one spike: 1 / (2 search);
       2 + (num-1)(2 search-1) + (d-1)  num spikes-1 over d polls: num / d;
       censor + count  a side cut by the stream's end: count / window polls.
   Positions are int32 offsets from `base`; SPKR__TFI_NONE is "no spike". */
#define SPKR__TFI_NONE (-(1 << 30))
#define SPKR__TFI_MAX_SEARCH 32767 /* 2 search - 1 polls fit the counts and codes */
#define SPKR__TFI_SCAN 64          /* frames ahead whose addresses a step computes once */

typedef struct spkr__tfi {
    int R, search;
    size_t n, words;          /* pixels; words of 64 pixels */
    int64_t t, base;          /* the poll its owner brought it to; poll of offset 0 */
    int32_t *before, *after;  /* R rows of n: the r-th nearest is row r */
    uint8_t *n_after;         /* n */
    uint64_t *short_list;     /* words: pixels with n_after < R */
    spkr__window_count window; /* counts over the clipped window, at the ends */
    int codes;                /* number of codes */
    int censor;               /* first censored code */
} spkr__tfi;

static spkr_result spkr__tfi_resolve(const spkr_tfi_desc *d, int *m, int *search) {
    *m = d ? d->cycles : 0;
    *search = d ? d->search : 0;
    if (*m < 0 || *m > 64 || *search < 0 || *search > SPKR__TFI_MAX_SEARCH) return SPKR_ERROR_INVALID_ARGUMENT;
    if (*m == 0) *m = 1;
    if (*search == 0) *search = 40;
    return SPKR_OK;
}

/* The layout of a TFI state of n pixels (one allocation with its owner's). */
typedef struct spkr__tfi_layout { size_t before, after, n_after, short_list, window; } spkr__tfi_layout;
static void spkr__tfi_plan(spkr__layout *l, spkr__tfi_layout *o, int R, size_t n) {
    size_t words = (n + 63u) / 64u;
    o->before = spkr__layout_add(l, (size_t)R * n, sizeof(int32_t));
    o->after = spkr__layout_add(l, (size_t)R * n, sizeof(int32_t));
    o->n_after = spkr__layout_add(l, n, 1);
    o->short_list = spkr__layout_add(l, words, sizeof(uint64_t));
    o->window = spkr__layout_add(l, n, sizeof(uint16_t));
}
static void spkr__tfi_bind(spkr__tfi *s, unsigned char *base, const spkr__tfi_layout *o, int m, int search, size_t n) {
    memset(s, 0, sizeof(*s));
    s->R = m < search ? m : search;
    s->search = search;
    s->n = n;
    s->words = (n + 63u) / 64u;
    s->before = (int32_t *)(base + o->before);
    s->after = (int32_t *)(base + o->after);
    s->n_after = base + o->n_after;
    s->short_list = (uint64_t *)(base + o->short_list);
    s->window.counts = (uint16_t *)(base + o->window);
    s->t = INT64_MIN;
    s->censor = 2 + (2 * s->R - 1) * (2 * search - 1);
    s->codes = s->censor + 2 * search + 1;
}

/* 64 pixels 64w.. of a frame as a word (bit j = pixel 64w + j), pixels past n zero. */
static inline uint64_t spkr__frame_word(const uint8_t *frame, size_t w, size_t n) {
    const uint8_t *p = frame + 8u * w;
    size_t k0 = 64u * w, nby, b;
    uint64_t v = 0;
    if (n - k0 >= 64u) /* a whole word (one load on most compilers) */
        return (uint64_t)p[0] | (uint64_t)p[1] << 8 | (uint64_t)p[2] << 16 | (uint64_t)p[3] << 24 | (uint64_t)p[4] << 32 |
               (uint64_t)p[5] << 40 | (uint64_t)p[6] << 48 | (uint64_t)p[7] << 56;
    nby = (n - k0 + 7u) / 8u;
    for (b = 0; b < nby; b++) v |= (uint64_t)p[b] << (8u * b);
    return v & (((uint64_t)1 << (n - k0)) - 1u);
}
/* Index of the single set bit of x (a power of two): the compiler's
   count of trailing zeros (one instruction) where there is one, else de
   Bruijn multiplication. */
static inline int spkr__bit_index(uint64_t x) {
#if defined(__GNUC__) || defined(__clang__)
    return __builtin_ctzll(x);
#else
    static const unsigned char idx[64] = {
        0, 1, 48, 2, 57, 49, 28, 3, 61, 58, 50, 42, 38, 29, 17, 4, 62, 55, 59, 36, 53, 51, 43, 22, 45, 39, 33, 30, 24, 18, 12, 5,
        63, 47, 56, 27, 60, 41, 37, 16, 54, 35, 52, 21, 44, 32, 23, 11, 46, 26, 40, 15, 34, 20, 31, 10, 25, 14, 19, 9, 13, 8, 7, 6};
    return idx[(x * 0x03F79D71B4CB0A89ull) >> 58];
#endif
}
static int32_t spkr__tfi_at(const spkr__tfi *s, int64_t poll) { return (int32_t)(poll - s->base); }

/* Words [w0, w1) of the state at poll t: scan back from t - 1 and forward
   from t (within search and the stream) for the first R spikes of each pixel,
   64 pixels at a time, stopping once all of a word have R. base must be at
   most t - search - 1. The functions of the state read no field that another
   share of the pixels writes, so workers may run them on disjoint words. */
static void spkr__tfi_fill(spkr__tfi *s, const spkr__frames *f, int64_t t, size_t w0, size_t w1) {
    size_t n = s->n, w;
    int R = s->R, r, side;
    for (w = w0; w < w1; w++) {
        size_t k0 = 64u * w, lim = n - k0 < 64u ? n - k0 : 64u, j;
        for (side = 0; side < 2; side++) { /* 0: before t, going back; 1: from t on, going forward */
            int32_t *reg = side ? s->after : s->before;
            int cnt[64];
            int64_t q = side ? t : t - 1, stop = side ? t + s->search : t - 1 - s->search, dir = side ? 1 : -1;
            uint64_t pending = lim == 64u ? ~(uint64_t)0 : (((uint64_t)1 << lim) - 1u);
            if (side) { if (stop > f->end) stop = f->end; }
            else if (stop < f->begin - 1) stop = f->begin - 1;
            for (r = 0; r < R; r++) for (j = 0; j < lim; j++) reg[(size_t)r * n + k0 + j] = SPKR__TFI_NONE;
            memset(cnt, 0, sizeof(cnt));
            for (; q != stop && pending; q += dir) {
                uint64_t v = spkr__frame_word(spkr__frame_at(f, q), w, n) & pending;
                while (v) {
                    uint64_t low = v & (~v + 1u);
                    int b = spkr__bit_index(low);
                    v ^= low;
                    reg[(size_t)cnt[b] * n + k0 + (size_t)b] = spkr__tfi_at(s, q);
                    if (++cnt[b] == R) pending ^= low;
                }
            }
            if (side) {
                uint64_t shorts = 0;
                for (j = 0; j < lim; j++) {
                    s->n_after[k0 + j] = (uint8_t)cnt[j];
                    if (cnt[j] < R) shorts |= (uint64_t)1 << j;
                }
                s->short_list[w] = shorts;
            }
        }
    }
}

/* Words [w0, w1) of the state from poll t to t + 1. Frames t .. min(t +
   search, end - 1) must be in f. */
static void spkr__tfi_step(spkr__tfi *s, const spkr__frames *f, int64_t t, size_t w0, size_t w1) {
    size_t n = s->n, w;
    int R = s->R, r;
    int64_t q_new = t + s->search, q_last = q_new < f->end ? q_new : f->end - 1;
    const uint8_t *ft = spkr__frame_at(f, t), *fnew = q_new < f->end ? spkr__frame_at(f, q_new) : NULL;
    const uint8_t *ahead[SPKR__TFI_SCAN]; /* the frames t + 1 .. the scan reads most */
    int32_t at_t = spkr__tfi_at(s, t);
    int64_t qa;
    for (qa = t + 1; qa <= q_last && qa - t <= SPKR__TFI_SCAN; qa++) ahead[qa - t - 1] = spkr__frame_at(f, qa);
    for (w = w0; w < w1; w++) {
        uint64_t fired = spkr__frame_word(ft, w, n), was_short = s->short_list[w], looks_on = 0, v;
        size_t k0 = 64u * w;
        if (R == 1) { /* fired at t: before = t; after (t) was full, so every such pixel looks on from t + 1 */
            for (v = fired; v;) {
                uint64_t low = v & (~v + 1u);
                s->before[k0 + (size_t)spkr__bit_index(low)] = at_t;
                v ^= low;
            }
            looks_on = fired;
        } else /* fired at t: t moves from the front of `after` to the front of `before` */
        for (v = fired; v;) {
            uint64_t low = v & (~v + 1u);
            size_t k = k0 + (size_t)spkr__bit_index(low);
            int na = s->n_after[k];
            v ^= low;
            for (r = R - 1; r > 0; r--) s->before[(size_t)r * n + k] = s->before[(size_t)(r - 1) * n + k];
            s->before[k] = at_t;
            SPKR__HOT_ASSERT(na >= 1 && s->after[k] == at_t);
            for (r = 1; r < na; r++) s->after[(size_t)(r - 1) * n + k] = s->after[(size_t)r * n + k];
            s->n_after[k] = (uint8_t)(na - 1);
            if (na == R) looks_on |= low; /* full: it stopped at its last entry */
        }
        if (R == 1) { /* every such pixel looks on from t + 1: a word at a time */
            int64_t q;
            uint64_t pending = looks_on, seen_new = 0;
            for (q = t + 1; q <= q_last && pending; q++) {
                uint64_t hit = spkr__frame_word(q - t <= SPKR__TFI_SCAN ? ahead[q - t - 1] : spkr__frame_at(f, q), w, n) & pending;
                int32_t at_q = spkr__tfi_at(s, q);
                pending ^= hit;
                for (v = hit; v;) { /* found: n_after stays 1 */
                    uint64_t low = v & (~v + 1u);
                    s->after[k0 + (size_t)spkr__bit_index(low)] = at_q;
                    v ^= low;
                }
            }
            for (v = pending; v;) { /* none within the search: the list is empty now */
                uint64_t low = v & (~v + 1u);
                s->n_after[k0 + (size_t)spkr__bit_index(low)] = 0;
                v ^= low;
            }
            /* the lists still short: those that found nothing, and the short ones the new frame misses */
            if (fnew) {
                uint64_t hit = spkr__frame_word(fnew, w, n) & was_short;
                seen_new = hit;
                for (v = hit; v;) {
                    uint64_t low = v & (~v + 1u);
                    size_t k = k0 + (size_t)spkr__bit_index(low);
                    v ^= low;
                    s->after[k] = spkr__tfi_at(s, q_new);
                    s->n_after[k] = 1;
                }
            }
            s->short_list[w] = pending | (was_short & ~seen_new);
            continue;
        } else {
            for (v = looks_on; v;) { /* from the entry after its last one */
                uint64_t low = v & (~v + 1u);
                size_t k = k0 + (size_t)spkr__bit_index(low);
                int64_t q = (R >= 2 ? s->after[(size_t)(R - 2) * n + k] : at_t) + s->base + 1;
                v ^= low;
                for (; q <= q_last && s->n_after[k] < R; q++)
                    if ((spkr__frame_at(f, q)[k >> 3] >> (k & 7)) & 1) {
                        s->after[(size_t)s->n_after[k] * n + k] = spkr__tfi_at(s, q);
                        s->n_after[k]++;
                    }
            }
        }
        /* short lists (that were short before t, so looked through t + search - 1) see the new frame */
        if (fnew) {
            for (v = spkr__frame_word(fnew, w, n) & was_short; v;) {
                uint64_t low = v & (~v + 1u);
                size_t k = k0 + (size_t)spkr__bit_index(low);
                v ^= low;
                s->after[(size_t)s->n_after[k] * n + k] = spkr__tfi_at(s, q_new);
                s->n_after[k]++;
            }
        }
        { /* the short lists now */
            size_t lim = n - k0 < 64u ? n - k0 : 64u, j;
            uint64_t shorts = 0;
            for (j = 0; j < lim; j++) if (s->n_after[k0 + j] < R) shorts |= (uint64_t)1 << j;
            s->short_list[w] = shorts;
        }
    }
}

/* Offsets grow with the poll: far from base (the state at poll t), move base
   forward (every stored spike in use is within search of t; older ones are
   clamped, still older than any window). */
static void spkr__tfi_rebase(spkr__tfi *s, int64_t t) {
    int64_t shift = t - s->base - 2 * (int64_t)s->search - 1;
    size_t i, cells = (size_t)s->R * s->n;
    if (t - s->base < (1 << 29)) return;
    for (i = 0; i < cells; i++) {
        int64_t b = (int64_t)s->before[i] - shift, a = (int64_t)s->after[i] - shift;
        s->before[i] = s->before[i] == SPKR__TFI_NONE || b < SPKR__TFI_NONE ? SPKR__TFI_NONE : (int32_t)b;
        s->after[i] = s->after[i] == SPKR__TFI_NONE || a < SPKR__TFI_NONE ? SPKR__TFI_NONE : (int32_t)a;
    }
    s->base += shift;
}

/* The polls a TFI of poll t reads: [t - search, t + search - 1], clipped. */
static void spkr__tfi_polls(const spkr__frames *f, int64_t t, int search, int64_t *lo, int64_t *hi) {
    *lo = t - search;
    *hi = t + search;
    spkr__clip_polls(f, lo, hi);
}

#if defined(__SSE2__) && !defined(SPKR_NO_SIMD)
#include <emmintrin.h>
#define SPKR__SSE2_TFI 1
/* Pixels k..k+3 of m = 1, lane by lane: *both = a spike before (at or
   after lo) and one after, *either = one of them at least, *d = after -
   before (the interval when both). */
static inline void spkr__tfi_sides4_r1(const spkr__tfi *s, int32_t lo, size_t k, __m128i *both, __m128i *either, __m128i *d) {
    const __m128i zero = _mm_setzero_si128();
    __m128i before = _mm_loadu_si128((const __m128i *)(s->before + k)), after = _mm_loadu_si128((const __m128i *)(s->after + k));
    uint32_t na4;
    __m128i na, b, a;
    memcpy(&na4, s->n_after + k, 4);
    na = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128((int)na4), zero), zero);
    b = _mm_cmpgt_epi32(before, _mm_set1_epi32(lo - 1));                /* before >= lo */
    a = _mm_xor_si128(_mm_cmpeq_epi32(na, zero), _mm_set1_epi32(-1)); /* n_after != 0 */
    *both = _mm_and_si128(a, b);
    *either = _mm_or_si128(a, b);
    *d = _mm_sub_epi32(after, before);
}
/* The codes of m = 1 for pixels k0.. four at a time (the scalar loop's
   integer arithmetic, lane by lane); returns the first pixel left. */
static size_t spkr__tfi_codes_r1_sse2(const spkr__tfi *s, int32_t lo, size_t k0, size_t k1, void *codes, int code_bytes) {
    const __m128i one = _mm_set1_epi32(1);
    size_t k = k0;
    for (; k + 4 <= k1; k += 4) {
        __m128i both, either, d, code;
        spkr__tfi_sides4_r1(s, lo, k, &both, &either, &d);
        /* both: 1 + d; one side: 1; none: 0 */
        code = _mm_or_si128(_mm_and_si128(both, _mm_add_epi32(one, d)), _mm_andnot_si128(both, _mm_and_si128(either, one)));
        if (code_bytes == 4) _mm_storeu_si128((__m128i *)((uint32_t *)codes + (k - k0)), code);
        else {
            int32_t c4[4];
            int j;
            _mm_storeu_si128((__m128i *)c4, code);
            if (code_bytes == 1) for (j = 0; j < 4; j++) ((uint8_t *)codes)[k - k0 + j] = (uint8_t)c4[j];
            else for (j = 0; j < 4; j++) ((uint16_t *)codes)[k - k0 + j] = (uint16_t)c4[j];
        }
    }
    return k;
}

/* The rates of m = 1 for pixels k0.. four at a time, straight from the
   state (no codes): what spkr__tfi_code_rate gives their codes when the
   window is not cut by the stream's ends (both: 1 / d, as the float
   division of code 1 + d; one side: a single spike, 1 / (2 search); none:
   0). Returns the first pixel left. */
static size_t spkr__tfi_rates_r1_sse2(const spkr__tfi *s, int32_t lo, size_t k0, size_t k1, float *rate) {
    const __m128i one = _mm_set1_epi32(1);
    const __m128 single = _mm_set1_ps(1.0f / (float)(2 * s->search)), fone = _mm_set1_ps(1.0f);
    size_t k = k0;
    for (; k + 4 <= k1; k += 4) {
        __m128i both, either, d;
        __m128 bothf, inv;
        spkr__tfi_sides4_r1(s, lo, k, &both, &either, &d);
        d = _mm_or_si128(_mm_and_si128(both, d), _mm_andnot_si128(both, one)); /* 1 where unused: no division by 0 */
        bothf = _mm_castsi128_ps(both);
        inv = _mm_div_ps(fone, _mm_cvtepi32_ps(d));
        _mm_storeu_ps(rate + (k - k0), _mm_or_ps(_mm_and_ps(bothf, inv),
                                                 _mm_andnot_ps(bothf, _mm_and_ps(_mm_castsi128_ps(either), single))));
    }
    return k;
}
#endif

/* Whether the window of poll t is cut by the stream's ends (the codes are
   then censored where a side is short). */
static int spkr__tfi_window_cut(const spkr__tfi *s, const spkr__frames *f, int64_t t) {
    return t - s->search < f->begin || t + s->search > f->end;
}

/* Stores code c of pixel k into codes of code_bytes (1, 2 or 4) bytes each. */
static void spkr__put_code(void *codes, int code_bytes, size_t k, uint32_t c) {
    if (code_bytes == 1) ((uint8_t *)codes)[k] = (uint8_t)c;
    else if (code_bytes == 2) ((uint16_t *)codes)[k] = (uint16_t)c;
    else ((uint32_t *)codes)[k] = c;
}
/* The codes of the state at poll t for pixels [k0, k1) (spkr__tfi_code_rate
   turns them into rates) into codes[0 .. k1-k0) of code_bytes bytes each,
   enough for s->codes values; spkr__tfi_prepare_ends(t) first. */
static void spkr__tfi_codes(const spkr__tfi *s, const spkr__frames *f, int64_t t, size_t k0, size_t k1, void *codes,
                            int code_bytes) {
    size_t n = s->n, k;
    int R = s->R, S = s->search, stride = 2 * S - 1;
    int32_t lo = spkr__tfi_at(s, t - S);
    int cut_before = t - S < f->begin, cut_after = t + S > f->end;
    if (R == 1) { /* one loop per code width: no branch on it inside */
#define SPKR__TFI_CODES_R1(T)                                                                                             \
        for (k = k_simd; k < k1; k++) {                                                                                    \
            int b = s->before[k] >= lo, a = s->n_after[k];                                                                 \
            int d = s->after[k] - s->before[k];                                                                            \
            ((T *)codes)[k - k0] = (T)(a & b ? 1 + d : a | b);                                                             \
        }
        size_t k_simd = k0;
#ifdef SPKR__SSE2_TFI
        k_simd = spkr__tfi_codes_r1_sse2(s, lo, k0, k1, codes, code_bytes);
#endif
        if (code_bytes == 1) { SPKR__TFI_CODES_R1(uint8_t) }
        else if (code_bytes == 2) { SPKR__TFI_CODES_R1(uint16_t) }
        else { SPKR__TFI_CODES_R1(uint32_t) }
#undef SPKR__TFI_CODES_R1
    } else {
        for (k = k0; k < k1; k++) {
            int b = 0, a = s->n_after[k], c, first, last;
            while (b < R && s->before[(size_t)b * n + k] >= lo) b++;
            c = a + b;
            if (c < 2) { spkr__put_code(codes, code_bytes, k - k0, (uint32_t)c); continue; }
            first = b ? s->before[(size_t)(b - 1) * n + k] : s->after[k];
            last = a ? s->after[(size_t)(a - 1) * n + k] : s->before[k];
            spkr__put_code(codes, code_bytes, k - k0, (uint32_t)(2 + (c - 2) * stride + (last - first - 1)));
        }
    }
    if (cut_before || cut_after) { /* the stream ends: a short side is not a long interval */
        for (k = k0; k < k1; k++) {
            int b = 0;
            while (b < R && s->before[(size_t)b * n + k] >= lo) b++;
            if ((cut_before && b < R) || (cut_after && s->n_after[k] < R))
                spkr__put_code(codes, code_bytes, k - k0, (uint32_t)s->censor + s->window.counts[k]);
        }
    }
}

/* The counts the codes of poll t need at the stream ends (all pixels). */
static void spkr__tfi_prepare_ends(spkr__tfi *s, const spkr__frames *f, int64_t t) {
    int64_t lo, hi;
    if (!spkr__tfi_window_cut(s, f, t)) return;
    spkr__tfi_polls(f, t, s->search, &lo, &hi);
    spkr__window_count_move(&s->window, f, lo, hi);
}

/* The rate of a code of a poll whose clipped window holds window_polls polls. */
static float spkr__tfi_code_rate(const spkr__tfi *s, uint32_t code, int64_t window_polls) {
    uint32_t stride = 2u * (uint32_t)s->search - 1u;
    if (code == 0) return 0.0f;
    if (code == 1) return 1.0f / (float)(2 * s->search); /* a single spike: the longest interval */
    if (code < (uint32_t)s->censor) return (float)((code - 2u) / stride + 1u) / (float)((code - 2u) % stride + 1u);
    return (float)(code - (uint32_t)s->censor) / (float)(window_polls > 0 ? window_polls : 1);
}
/* Polls in the clipped window of poll t (the divisor of the censored codes). */
static int64_t spkr__tfi_window_polls(const spkr__tfi *s, const spkr__frames *f, int64_t t) {
    int64_t lo, hi;
    spkr__tfi_polls(f, t, s->search, &lo, &hi);
    return hi - lo;
}
/* table[c] = the rate of code c < entries, for poll t. */
static void spkr__tfi_table(const spkr__tfi *s, const spkr__frames *f, int64_t t, float *table, uint32_t entries) {
    int64_t polls = spkr__tfi_window_polls(s, f, t);
    uint32_t c;
    for (c = 0; c < entries; c++) table[c] = spkr__tfi_code_rate(s, c, polls);
}
/* Largest table worth building (more codes: the rate is computed per pixel). */
#define SPKR__TFI_TABLE_MAX 65536u

/* Brings the state to poll p and writes its codes: stepped from where it is
   when that is cheaper and the frames on the way are still in f, else filled
   afresh (the same state either way). The pixels are shared out between the
   pool's workers in whole words. s->t = the poll the state is at (INT64_MIN:
   none yet). */
typedef struct spkr__tfi_task {
    spkr__tfi *s;
    const spkr__frames *f;
    int64_t from, to;
    int fill, items, code_bytes;
    void *codes;                 /* the codes, or NULL: */
    float *rate;                 /* the rates: table[code] (table NULL: spkr__tfi_code_rate) */
    const float *table;
} spkr__tfi_task;
#define SPKR__TFI_CHUNK 1024 /* pixels whose codes become rates while they are in cache */
static void spkr__tfi_task_run(void *ctx, int item, int worker) {
    spkr__tfi_task *c = (spkr__tfi_task *)ctx;
    spkr__tfi *s = c->s;
    size_t w0 = s->words * (size_t)item / (size_t)c->items, w1 = s->words * (size_t)(item + 1) / (size_t)c->items;
    size_t k1 = 64u * w1 < s->n ? 64u * w1 : s->n, k, j;
    int64_t q;
    (void)worker;
    if (c->fill) spkr__tfi_fill(s, c->f, c->to, w0, w1);
    else for (q = c->from; q < c->to; q++) spkr__tfi_step(s, c->f, q, w0, w1);
    if (c->codes) {
        spkr__tfi_codes(s, c->f, c->to, 64u * w0, k1, (uint8_t *)c->codes + 64u * w0 * (size_t)c->code_bytes, c->code_bytes);
        return;
    }
    k = 64u * w0;
#ifdef SPKR__SSE2_TFI
    if (s->R == 1 && !spkr__tfi_window_cut(s, c->f, c->to)) /* the rates without codes; the last pixels below */
        k = spkr__tfi_rates_r1_sse2(s, spkr__tfi_at(s, c->to - s->search), k, k1, c->rate + k);
#endif
    for (; k < k1; k += SPKR__TFI_CHUNK) {
        uint32_t chunk[SPKR__TFI_CHUNK];
        size_t end = k + SPKR__TFI_CHUNK < k1 ? k + SPKR__TFI_CHUNK : k1;
        int64_t polls = c->table ? 0 : spkr__tfi_window_polls(s, c->f, c->to);
        spkr__tfi_codes(s, c->f, c->to, k, end, chunk, 4);
        if (c->table) for (j = k; j < end; j++) c->rate[j] = c->table[chunk[j - k]];
        else for (j = k; j < end; j++) c->rate[j] = spkr__tfi_code_rate(s, chunk[j - k], polls);
    }
}
/* codes NULL: the rates of poll p go to rate instead (through table, which
   the caller filled for poll p; NULL when there are too many codes). */
static void spkr__tfi_advance(spkr__tfi *s, const spkr__frames *f, int64_t p, void *codes, int code_bytes, float *rate,
                              const float *table, spkr__pool *pool) {
    spkr__tfi_task task;
    task.s = s;
    task.f = f;
    task.from = s->t;
    task.to = p;
    task.codes = codes;
    task.code_bytes = code_bytes;
    task.rate = rate;
    task.table = table;
    task.fill = s->t == INT64_MIN || s->t > p || p - s->t > 2 * (int64_t)s->search || s->t < f->first;
    if (task.fill) s->base = p - s->search - 1;
    else spkr__tfi_rebase(s, p);
    task.items = pool->workers > 1 ? 4 * pool->workers : 1;
    if ((size_t)task.items > s->words) task.items = (int)s->words;
    spkr__tfi_prepare_ends(s, f, p);
    spkr__pool_run(pool, task.items, spkr__tfi_task_run, &task);
    s->t = p;
}

SPKRDEF spkr_result spkr_tfi_range(const spkr_stream *s, int t0, int count, const spkr_tfi_desc *desc, float *rate) {
    spkr__frames f;
    spkr__tfi st;
    spkr__tfi_layout lay;
    spkr__layout l;
    unsigned char *base;
    void *raw;
    float *table;
    uint32_t *codes, entries;
    size_t n, k, tab_at, codes_at;
    int m, search, i, R;
    spkr_result r = spkr__check_poll(s, t0, rate);
    if (r != SPKR_OK) return r;
    if ((r = spkr__tfi_resolve(desc, &m, &search)) != SPKR_OK) return r;
    if (count < 1) return SPKR_ERROR_INVALID_ARGUMENT;
    if (count > s->frames - t0) return SPKR_ERROR_OUT_OF_RANGE;
    n = (size_t)s->width * (size_t)s->height;
    R = m < search ? m : search;
    entries = (uint32_t)(2 + (2 * R - 1) * (2 * search - 1) + 2 * search + 1);
    if (entries > SPKR__TFI_TABLE_MAX) entries = 0;
    memset(&l, 0, sizeof(l));
    spkr__tfi_plan(&l, &lay, R, n);
    codes_at = spkr__layout_add(&l, n, sizeof(uint32_t));
    tab_at = spkr__layout_add(&l, entries, sizeof(float));
    base = spkr__layout_alloc(&l, &s->allocator, &raw);
    if (!base) return l.overflow ? SPKR_ERROR_TOO_BIG : SPKR_ERROR_OUT_OF_MEMORY;
    spkr__tfi_bind(&st, base, &lay, m, search, n);
    codes = (uint32_t *)(base + codes_at);
    table = (float *)(base + tab_at);
    f = spkr__stream_frames(s);
    st.base = (int64_t)t0 - search - 1;
    spkr__tfi_fill(&st, &f, t0, 0, st.words);
    for (i = 0; i < count; i++) {
        float *out = rate + (size_t)i * n;
        int64_t t = (int64_t)t0 + i;
        if (i > 0) {
            spkr__tfi_step(&st, &f, t - 1, 0, st.words);
            spkr__tfi_rebase(&st, t);
        }
        spkr__tfi_prepare_ends(&st, &f, t);
        spkr__tfi_codes(&st, &f, t, 0, n, codes, 4);
        if (entries) {
            spkr__tfi_table(&st, &f, t, table, entries);
            for (k = 0; k < n; k++) out[k] = table[codes[k]];
        } else {
            int64_t polls = spkr__tfi_window_polls(&st, &f, t);
            for (k = 0; k < n; k++) out[k] = spkr__tfi_code_rate(&st, codes[k], polls);
        }
    }
    spkr__free(&s->allocator, raw);
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_tfi(const spkr_stream *s, int t, const spkr_tfi_desc *desc, float *rate) {
    return spkr_tfi_range(s, t, 1, desc, rate);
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

/* SIMD: SSE2 where the compiler enables it (every x86-64 build) and
   SPKR_NO_SIMD is not defined. Each SIMD lane performs the scalar code's
   IEEE operations in the same order (no fused multiply-add; the Makefile
   builds with -ffp-contract=off), so both paths give the same bits. */
#if defined(__SSE2__) && !defined(SPKR_NO_SIMD)
#include <emmintrin.h>
#define SPKR__SSE2 1
#endif

/* t[x] += k * s[x] for x < n. */
static void spkr__axpy(float *t, const float *s, float k, int n) {
    int x = 0;
#ifdef SPKR__SSE2
    __m128 vk = _mm_set1_ps(k);
    for (; x + 4 <= n; x += 4) _mm_storeu_ps(t + x, _mm_add_ps(_mm_loadu_ps(t + x), _mm_mul_ps(vk, _mm_loadu_ps(s + x))));
#endif
    for (; x < n; x++) t[x] += k * s[x];
}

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
    /* working arrays, sized at init for the finest level solved (coarser
       levels use their first w*h entries): u, v, uc, vc hold level
       min(finest, 1) (the last upsampling writes the caller's arrays), t0, t1
       (the warm start's halvings from level 2 on) level 2, the linearised
       system (u0 .. wx) level finest, ub, vb (the backward flow of the
       forward-backward check, full size) only when asked for at init */
    float *u, *v, *uc, *vc, *t0, *t1, *u0, *v0, *nx, *ny, *nt, *a12, *c1, *c2, *d1, *d2, *wx, *ub, *vb;
    float *own_ref[3][SPKR__FLOW_MAX_LEVELS];  /* slot 0's own buffers while it borrows another's reference */
    int borrowed;                              /* slot 0 points at another workspace's reference pyramid */
    float *rows;                               /* row ring of the separable filters: 2*32+1 rows */
    void *up_tab;                              /* column tables of spkr__flow_up2: 3 * width */
    int finest_cap, fb_cap;                    /* what the arrays were sized for */
    int cap_w, cap_h;                          /* the size at init: spkr__flow_ws_resize goes no larger */
    int ref_ready;                             /* slot 0 holds a reference pyramid */
    int ref_levels, ref_finest;
    float ref_presmooth;
    void *block;
};

typedef struct spkr__flow_params {
    int levels, warps, iters, finest, fb, use_initial, final_sweeps;
    float alpha, presmooth, zeta, eps_d, eps_s, eps_flat;
} spkr__flow_params;

static int spkr__flow_finite(float x) { return x == x && x - x == 0.0f; }

/* The automatic pyramid depth of a w x h image: halve (rounding up, as
   spkr__flow_set_levels does) while the smaller side stays >= 16 px, at
   most 6 levels. */
static int spkr__flow_auto_levels_of(int w, int h) {
    int l = 1;
    for (;;) {
        w = (w + 1) / 2;
        h = (h + 1) / 2;
        if (l >= 6 || (w < h ? w : h) < 16) return l;
        l++;
    }
}
static int spkr__flow_auto_levels(const struct spkr__flow_ws *W) { return spkr__flow_auto_levels_of(W->w[0], W->h[0]); }

/* The options' ranges (NaN fails every comparison; a presmooth of -Inf is "none"). */
static spkr_result spkr__flow_desc_check(const spkr_flow_desc *d) {
    if (!d) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d->levels < 0 || d->warps < 0 || d->warps > 1000 || d->iterations < 0 || d->iterations > 100000 ||
        d->finest_level < -1 || d->final_sweeps > 100000)
        return SPKR_ERROR_INVALID_ARGUMENT;
    if (!(d->smoothness >= 0 && d->smoothness <= 1e6f) || !(d->presmooth <= 10.0f) || !(d->zeta >= 0 && d->zeta <= 1e6f) ||
        !(d->data_epsilon >= 0 && d->data_epsilon <= 1e6f) || !(d->smooth_epsilon >= 0 && d->smooth_epsilon <= 1e6f) ||
        !(d->flat_epsilon <= 1e6f))
        return SPKR_ERROR_INVALID_ARGUMENT;
    return SPKR_OK;
}
static spkr_result spkr__flow_resolve(const struct spkr__flow_ws *W, const spkr_flow_desc *d, spkr__flow_params *p) {
    spkr_result r = spkr__flow_desc_check(d);
    if (r != SPKR_OK) return r;
    p->levels = d->levels ? d->levels : spkr__flow_auto_levels(W);
    if (p->levels > W->nlev) p->levels = W->nlev;
    p->finest = d->finest_level > 0 ? d->finest_level : 0;
    if (d->finest_level == 0 && (W->w[0] < W->h[0] ? W->w[0] : W->h[0]) >= 64) p->finest = 1;
    if (p->finest > p->levels - 1) p->finest = p->levels - 1;
    p->warps = d->warps ? d->warps : 1;
    p->final_sweeps = d->final_sweeps == 0 ? 5 : (d->final_sweeps > 0 ? d->final_sweeps : 0);
    p->iters = d->iterations ? d->iterations : 20;
    p->alpha = d->smoothness > 0 ? d->smoothness : 3.0f;
    p->presmooth = d->presmooth == 0 ? 0.8f : d->presmooth;
    p->zeta = d->zeta > 0 ? d->zeta : 3.0f;
    p->eps_d = d->data_epsilon > 0 ? d->data_epsilon : 0.05f;
    if (p->eps_d < 1e-4f) p->eps_d = 1e-4f;   /* px: bounds the data weight by 1e4 */
    p->eps_s = d->smooth_epsilon > 0 ? d->smooth_epsilon : 0.02f;
    if (p->eps_s < 1e-5f) p->eps_s = 1e-5f;   /* px/px: bounds the smoothness weight by 1e5 */
    p->eps_flat = d->flat_epsilon == 0 ? 0.1f : (d->flat_epsilon > 0 ? d->flat_epsilon : 0.0f);
    p->fb = d->confidence_fb != 0;
    p->use_initial = d->use_initial != 0;
    return SPKR_OK;
}

/* The pyramid's level sizes for a w x h image: halved (rounding up) down to 1 x 1. */
static void spkr__flow_set_levels(struct spkr__flow_ws *W, int w, int h) {
    W->w[0] = w;
    W->h[0] = h;
    W->nlev = 1;
    while (W->nlev < SPKR__FLOW_MAX_LEVELS && (W->w[W->nlev - 1] > 1 || W->h[W->nlev - 1] > 1)) {
        W->w[W->nlev] = (W->w[W->nlev - 1] + 1) / 2;
        W->h[W->nlev] = (W->h[W->nlev - 1] + 1) / 2;
        W->nlev++;
    }
}

SPKRDEF spkr_result spkr_flow_workspace_init(spkr_flow_workspace *ws, int width, int height, const spkr_flow_desc *desc) {
    struct spkr__flow_ws *W;
    spkr_flow_desc zero;
    spkr__flow_params p;
    size_t total = 0, off = 0, n_a, n_b, n_t, n0;
    int l, s, c, k;
    float **work;
    spkr_result r;
    if (!ws) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__check_size(width, height);
    if (r != SPKR_OK) return r;
    memset(&zero, 0, sizeof(zero));
    if (!desc) desc = &zero;
    W = (struct spkr__flow_ws *)spkr__calloc(&desc->allocator, 1, sizeof(*W));
    if (!W) return SPKR_ERROR_OUT_OF_MEMORY;
    W->allocator = desc->allocator;
    spkr__flow_set_levels(W, width, height);
    r = spkr__flow_resolve(W, desc, &p);
    if (r != SPKR_OK) { spkr__free(&desc->allocator, W); return r; }
    W->finest_cap = p.finest;
    W->fb_cap = p.fb;
    /* sizes in floats (<= a few times SPKR_MAX_PIXELS: no overflow) */
    n0 = (size_t)width * (size_t)height;
    n_a = (size_t)W->w[p.finest >= 1 ? 1 : 0] * (size_t)W->h[p.finest >= 1 ? 1 : 0];
    n_b = (size_t)W->w[p.finest] * (size_t)W->h[p.finest];
    n_t = (size_t)W->w[W->nlev > 2 ? 2 : W->nlev - 1] * (size_t)W->h[W->nlev > 2 ? 2 : W->nlev - 1];
    for (l = 0; l < W->nlev; l++) total += (l >= p.finest ? 6u : 2u) * (size_t)W->w[l] * (size_t)W->h[l];
    total += 4u * n_a + 2u * n_t + 11u * n_b + (p.fb ? 2u * n0 : 0u) + 65u * (size_t)width + 3u * (size_t)width;
    W->block = spkr__alloc(&W->allocator, total * sizeof(float));
    if (!W->block) { spkr__free(&W->allocator, W); return SPKR_ERROR_OUT_OF_MEMORY; }
    for (l = 0; l < W->nlev; l++)
        for (s = 0; s < 2; s++)
            for (c = 0; c < 3; c++) {
                if (c > 0 && l < p.finest) continue; /* no gradients below the finest level solved */
                W->pyr[s][c][l] = (float *)W->block + off;
                off += (size_t)W->w[l] * (size_t)W->h[l];
            }
    work = &W->u;
    for (k = 0; k < 19; k++) { /* the 19 pointers u .. vb in their order */
        size_t len = k < 4 ? n_a : (k < 6 ? n_t : (k < 17 ? n_b : (p.fb ? n0 : 0u)));
        work[k] = len ? (float *)W->block + off : NULL;
        off += len;
    }
    W->rows = (float *)W->block + off;
    off += 65u * (size_t)width;
    W->up_tab = (float *)W->block + off; /* ints and floats are both 4 bytes here, and 4-byte aligned */
    W->cap_w = width;
    W->cap_h = height;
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

/* The workspace for images of w x h within the size it was made for (MAHTF's
   flows on the part of a frame that moves): every level is smaller than or
   as large as at init, so each level's buffers still hold it; the kept
   reference pyramid no longer applies. */
static void spkr__flow_ws_resize(spkr_flow_workspace *ws, int w, int h) {
    struct spkr__flow_ws *W = ws->impl;
    SPKR_ASSERT(w >= 1 && h >= 1 && w <= W->cap_w && h <= W->cap_h);
    if (w == ws->width && h == ws->height) return;
    spkr__flow_set_levels(W, w, h);
    W->ref_ready = 0;
    ws->width = w;
    ws->height = h;
}

/* Separable Gaussian blur of img in place, borders clamped. The horizontal
   pass of a row goes into a ring of 2R+1 rows (rows, R <= 32) just before
   the vertical pass first needs it, while the row is still unchanged. */
static void spkr__flow_blur(float *img, float *rows, int w, int h, float sigma) {
    float k[65], sum = 0;
    int R = (int)ceilf(3.0f * sigma), i, x, y, done = 0;
    if (R > 32) R = 32;
    if (R < 1) return;
    for (i = -R; i <= R; i++) { k[i + R] = expf(-0.5f * (float)(i * i) / (sigma * sigma)); sum += k[i + R]; }
    for (i = 0; i <= 2 * R; i++) k[i] /= sum;
    for (y = 0; y < h; y++) {
        float *d = img + (size_t)y * w;
        for (; done < h && done <= y + R; done++) { /* horizontal pass of row `done` */
            const float *s = img + (size_t)done * w;
            float *t = rows + (size_t)(done % (2 * R + 1)) * w;
            for (x = 0; x < w; x++) { /* borders, clamped */
                float acc = 0;
                if (x >= R && x < w - R) continue;
                for (i = -R; i <= R; i++) acc += k[i + R] * s[spkr__clampi(x + i, 0, w - 1)];
                t[x] = acc;
            }
            if (w > 2 * R) { /* interior: each pixel sums the taps in the same order, the loop runs over x */
                for (x = R; x < w - R; x++) t[x] = 0;
                for (i = -R; i <= R; i++) spkr__axpy(t + R, s + R + i, k[i + R], w - 2 * R);
            }
        }
        for (x = 0; x < w; x++) d[x] = 0;
        for (i = -R; i <= R; i++)
            spkr__axpy(d, rows + (size_t)(spkr__clampi(y + i, 0, h - 1) % (2 * R + 1)) * w, k[i + R], w);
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
   fine 2X + 0.5 and reads fine 2X-1 .. 2X+2 (clamped). The horizontal pass
   of a fine row goes into a ring of 4 rows of dw (rows) when first needed. */
static void spkr__flow_down_aa(const float *src, int sw, int sh, float *rows, float *dst, int dw, int dh) {
    int x, y, done = 0;
    for (y = 0; y < dh; y++) {
        const float *ra, *rb, *rc, *rd;
        float *o = dst + (size_t)y * dw;
        for (; done < sh && done <= 2 * y + 2; done++) {
            const float *r = src + (size_t)done * sw;
            float *t = rows + (size_t)(done % 4) * dw;
            for (x = 0; x < dw; x++) {
                int a = 2 * x - 1 < 0 ? 0 : 2 * x - 1, b = 2 * x, c = 2 * x + 1 < sw ? 2 * x + 1 : sw - 1;
                int d = 2 * x + 2 < sw ? 2 * x + 2 : sw - 1;
                t[x] = 0.125f * (r[a] + r[d]) + 0.375f * (r[b] + r[c]);
            }
        }
        ra = rows + (size_t)((2 * y - 1 < 0 ? 0 : 2 * y - 1) % 4) * dw;
        rb = rows + (size_t)((2 * y) % 4) * dw;
        rc = rows + (size_t)((2 * y + 1 < sh ? 2 * y + 1 : sh - 1) % 4) * dw;
        rd = rows + (size_t)((2 * y + 2 < sh ? 2 * y + 2 : sh - 1) % 4) * dw;
        for (x = 0; x < dw; x++) o[x] = 0.125f * (ra[x] + rd[x]) + 0.375f * (rb[x] + rc[x]);
    }
}

/* Bilinear upsampling by the inverse mapping x_c = (x_f + 0.5)/2 - 0.5
   (clamped to the coarse image), times scale. */
/* The source columns and weight of each destination column, computed once
   per call into tab (3 * dw entries: x0, x1 as ints, then ax). */
static void spkr__flow_up2(const float *src, int sw, int sh, float *dst, int dw, int dh, float scale, void *tab) {
    int x, y, *tx0 = (int *)tab, *tx1 = tx0 + dw;
    float *tax = (float *)(tx1 + dw);
    for (x = 0; x < dw; x++) {
        float fx = 0.5f * (float)x - 0.25f;
        if (fx < 0) fx = 0;
        if (fx > (float)(sw - 1)) fx = (float)(sw - 1);
        tx0[x] = (int)fx; /* fx >= 0: truncation is floor */
        tx1[x] = tx0[x] + 1 < sw ? tx0[x] + 1 : sw - 1;
        tax[x] = fx - (float)tx0[x];
    }
    for (y = 0; y < dh; y++) {
        float fy = 0.5f * (float)y - 0.25f, ay;
        int y0, y1;
        const float *r0, *r1;
        float *o = dst + (size_t)y * dw;
        if (fy < 0) fy = 0;
        if (fy > (float)(sh - 1)) fy = (float)(sh - 1);
        y0 = (int)fy;
        y1 = y0 + 1 < sh ? y0 + 1 : sh - 1;
        ay = fy - (float)y0;
        r0 = src + (size_t)y0 * sw;
        r1 = src + (size_t)y1 * sw;
        for (x = 0; x < dw; x++) {
            float ax = tax[x];
            float a = r0[tx0[x]] + ax * (r0[tx1[x]] - r0[tx0[x]]);
            float b = r1[tx0[x]] + ax * (r1[tx1[x]] - r1[tx0[x]]);
            o[x] = scale * (a + ay * (b - a));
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
    if (p->presmooth > 0) spkr__flow_blur(l0, W->rows, W->w[0], W->h[0], p->presmooth);
    for (l = 1; l < p->levels; l++)
        spkr__flow_down_aa(W->pyr[s][0][l - 1], W->w[l - 1], W->h[l - 1], W->rows, W->pyr[s][0][l], W->w[l], W->h[l]);
    for (l = p->finest; l < p->levels; l++)
        spkr__flow_gradient(W->pyr[s][0][l], W->w[l], W->h[l], W->pyr[s][1][l], W->pyr[s][2][l]);
}

/* Bilinear sample position: clamps (x, y) into the image, returns 1 when it was inside. */
static inline int spkr__flow_bil_pos(float px, float py, int w, int h, int *i00, int *dx, int *dy, float *ax, float *ay) {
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

static inline float spkr__flow_bil(const float *im, int i00, int dx, int dy, float ax, float ay) {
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
   into the coefficients of the SOR update. The smoothness term's eps^2 is
   eps_s^2 + eps_flat^2 (1 - g)^4 with g = nx^2 + ny^2 = |grad I|^2 /
   (|grad I|^2 + zeta^2), the data term's strength in [0, 1): 0 out of frame
   and on flat ground, near 1 on texture and edges. */
static void spkr__flow_weights(struct spkr__flow_ws *W, int l, const spkr__flow_params *p) {
    int w = W->w[l], h = W->h[l], x, y;
    float ed2 = p->eps_d * p->eps_d, es2 = p->eps_s * p->eps_s, ef2 = p->eps_flat * p->eps_flat;
    const float *u = W->u, *v = W->v;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t q = (size_t)y * w + x;
#ifdef SPKR__SSE2
            if (y + 1 < h && x + 4 < w) { /* four pixels with both forward neighbours */
                const __m128 one = _mm_set1_ps(1.0f), reg = _mm_set1_ps(SPKR__FLOW_EPS_REG);
                __m128 uq = _mm_loadu_ps(u + q), vq = _mm_loadu_ps(v + q);
                __m128 ux = _mm_sub_ps(_mm_loadu_ps(u + q + 1), uq), vx = _mm_sub_ps(_mm_loadu_ps(v + q + 1), vq);
                __m128 uy = _mm_sub_ps(_mm_loadu_ps(u + q + w), uq), vy = _mm_sub_ps(_mm_loadu_ps(v + q + w), vq);
                __m128 nx = _mm_loadu_ps(W->nx + q), ny = _mm_loadu_ps(W->ny + q), nt = _mm_loadu_ps(W->nt + q);
                __m128 flat = _mm_sub_ps(one, _mm_add_ps(_mm_mul_ps(nx, nx), _mm_mul_ps(ny, ny))), s2, ps;
                flat = _mm_mul_ps(flat, flat);
                flat = _mm_mul_ps(flat, flat);
                s2 = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(ux, ux), _mm_mul_ps(uy, uy)), _mm_mul_ps(vx, vx)),
                                           _mm_mul_ps(vy, vy)), _mm_add_ps(_mm_set1_ps(es2), _mm_mul_ps(_mm_set1_ps(ef2), flat)));
                ps = _mm_div_ps(one, _mm_sqrt_ps(s2));
                __m128 u0 = _mm_loadu_ps(W->u0 + q), v0 = _mm_loadu_ps(W->v0 + q);
                __m128 rr = _mm_add_ps(_mm_add_ps(nt, _mm_mul_ps(nx, _mm_sub_ps(uq, u0))), _mm_mul_ps(ny, _mm_sub_ps(vq, v0)));
                __m128 pd = _mm_div_ps(one, _mm_sqrt_ps(_mm_add_ps(_mm_mul_ps(rr, rr), _mm_set1_ps(ed2))));
                __m128 pnx = _mm_mul_ps(pd, nx), pny = _mm_mul_ps(pd, ny);
                __m128 a11 = _mm_mul_ps(pnx, nx), a12 = _mm_mul_ps(pnx, ny), a22 = _mm_mul_ps(pny, ny);
                _mm_storeu_ps(W->wx + q, ps);
                _mm_storeu_ps(W->a12 + q, a12);
                _mm_storeu_ps(W->c1 + q, _mm_sub_ps(_mm_add_ps(_mm_mul_ps(_mm_add_ps(a11, reg), u0), _mm_mul_ps(a12, v0)),
                                                    _mm_mul_ps(pnx, nt)));
                _mm_storeu_ps(W->c2 + q, _mm_sub_ps(_mm_add_ps(_mm_mul_ps(a12, u0), _mm_mul_ps(_mm_add_ps(a22, reg), v0)),
                                                    _mm_mul_ps(pny, nt)));
                _mm_storeu_ps(W->d1 + q, a11);
                _mm_storeu_ps(W->d2 + q, a22);
                x += 3;
                continue;
            }
#endif
            {
            float ux = x + 1 < w ? u[q + 1] - u[q] : 0, vx = x + 1 < w ? v[q + 1] - v[q] : 0;
            float uy = y + 1 < h ? u[q + w] - u[q] : 0, vy = y + 1 < h ? v[q + w] - v[q] : 0;
            float nx = W->nx[q], ny = W->ny[q], nt = W->nt[q];
            float flat = 1.0f - (nx * nx + ny * ny), ps;
            flat = flat * flat;
            flat = flat * flat;
            ps = 1.0f / sqrtf(ux * ux + uy * uy + vx * vx + vy * vy + (es2 + ef2 * flat));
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
        }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t q = (size_t)y * w + x;
            float sw;
#ifdef SPKR__SSE2
            if (y > 0 && y + 1 < h && x > 0 && x + 4 < w) { /* four pixels with all four edges */
                const __m128 one = _mm_set1_ps(1.0f), reg = _mm_set1_ps(SPKR__FLOW_EPS_REG), al = _mm_set1_ps(p->alpha);
                __m128 wq = _mm_loadu_ps(W->wx + q);
                __m128 s4 = _mm_add_ps(_mm_add_ps(_mm_add_ps(wq, wq), _mm_loadu_ps(W->wx + q - 1)), _mm_loadu_ps(W->wx + q - w));
                __m128 as = _mm_mul_ps(al, s4);
                _mm_storeu_ps(W->d1 + q, _mm_div_ps(one, _mm_add_ps(_mm_add_ps(_mm_loadu_ps(W->d1 + q), as), reg)));
                _mm_storeu_ps(W->d2 + q, _mm_div_ps(one, _mm_add_ps(_mm_add_ps(_mm_loadu_ps(W->d2 + q), as), reg)));
                x += 3;
                continue;
            }
#endif
            sw = (x + 1 < w ? W->wx[q] : 0) + (y + 1 < h ? W->wx[q] : 0) + (x > 0 ? W->wx[q - 1] : 0) +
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
    x = x0 == 0 ? 2 : 1;
#ifdef SPKR__SSE2
    /* four pixels of this colour, x .. x+6, at a time: loads of 8 neighbours split into even (this
       colour) and odd lanes; the odd lanes (the other colour, not changed by this pass) are written back */
    for (; x + 7 <= w - 1; x += 8) {
        const size_t q = (size_t)y * w + x;
        const __m128 va = _mm_set1_ps(alpha), om = _mm_set1_ps(SPKR__FLOW_OMEGA);
#define SPKR__EVEN(a, at) _mm_shuffle_ps(_mm_loadu_ps((a) + (at)), _mm_loadu_ps((a) + (at) + 4), _MM_SHUFFLE(2, 0, 2, 0))
#define SPKR__ODD(a, at) _mm_shuffle_ps(_mm_loadu_ps((a) + (at)), _mm_loadu_ps((a) + (at) + 4), _MM_SHUFFLE(3, 1, 3, 1))
        __m128 wl = SPKR__ODD(ps, q - 2), wc = SPKR__EVEN(ps, q), wu = SPKR__EVEN(ps, q - w);
        __m128 uq = SPKR__EVEN(u, q), vq = SPKR__EVEN(v, q), uo = SPKR__ODD(u, q), vo = SPKR__ODD(v, q);
        __m128 su = _mm_add_ps(_mm_add_ps(_mm_mul_ps(wl, SPKR__ODD(u, q - 2)), _mm_mul_ps(wc, _mm_add_ps(uo, SPKR__EVEN(u, q + w)))),
                               _mm_mul_ps(wu, SPKR__EVEN(u, q - w)));
        __m128 sv = _mm_add_ps(_mm_add_ps(_mm_mul_ps(wl, SPKR__ODD(v, q - 2)), _mm_mul_ps(wc, _mm_add_ps(vo, SPKR__EVEN(v, q + w)))),
                               _mm_mul_ps(wu, SPKR__EVEN(v, q - w)));
        __m128 a = SPKR__EVEN(a12, q);
        __m128 un = _mm_mul_ps(_mm_sub_ps(_mm_add_ps(SPKR__EVEN(c1, q), _mm_mul_ps(va, su)), _mm_mul_ps(a, vq)), SPKR__EVEN(d1, q));
        __m128 vn;
        uq = _mm_add_ps(uq, _mm_mul_ps(om, _mm_sub_ps(un, uq)));
        vn = _mm_mul_ps(_mm_sub_ps(_mm_add_ps(SPKR__EVEN(c2, q), _mm_mul_ps(va, sv)), _mm_mul_ps(a, uq)), SPKR__EVEN(d2, q));
        vq = _mm_add_ps(vq, _mm_mul_ps(om, _mm_sub_ps(vn, vq)));
        _mm_storeu_ps(u + q, _mm_unpacklo_ps(uq, uo));
        _mm_storeu_ps(u + q + 4, _mm_unpackhi_ps(uq, uo));
        _mm_storeu_ps(v + q, _mm_unpacklo_ps(vq, vo));
        _mm_storeu_ps(v + q + 4, _mm_unpackhi_ps(vq, vo));
#undef SPKR__EVEN
#undef SPKR__ODD
    }
#endif
    for (; x < w - 1; x += 2) {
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

/* Guard of the flow values (see the section comment): into [-lim, lim] px, NaN -> 0. */
static void spkr__flow_guard(float *u, size_t n, float lim) {
    size_t i;
    for (i = 0; i < n; i++)
        if (!(u[i] >= -lim && u[i] <= lim)) u[i] = u[i] > 0 ? lim : (u[i] < 0 ? -lim : 0);
}
static float spkr__flow_guarded(float u, float lim) { return u >= -lim && u <= lim ? u : (u > 0 ? lim : (u < 0 ? -lim : 0)); }
/* spkr__flow_down2 (scale 0.5) of the guarded values of src. */
static void spkr__flow_down2_guarded(const float *src, int sw, int sh, float *dst, int dw, int dh, float lim) {
    int x, y;
    for (y = 0; y < dh; y++) {
        const float *r0 = src + (size_t)(2 * y) * sw, *r1 = src + (size_t)(2 * y + 1 < sh ? 2 * y + 1 : sh - 1) * sw;
        for (x = 0; x < dw; x++) {
            int x0 = 2 * x, x1 = 2 * x + 1 < sw ? 2 * x + 1 : sw - 1;
            dst[(size_t)y * dw + x] = 0.25f * 0.5f * (spkr__flow_guarded(r0[x0], lim) + spkr__flow_guarded(r0[x1], lim) +
                                                      spkr__flow_guarded(r1[x0], lim) + spkr__flow_guarded(r1[x1], lim));
        }
    }
}

/* Coarse-to-fine solve of the flow from slot ref to slot tgt; result at full size in out_u, out_v. */
static void spkr__flow_solve(struct spkr__flow_ws *W, int ref, int tgt, const spkr__flow_params *p,
                             const float *init_u, const float *init_v, float *out_u, float *out_v) {
    int l, k, it, L = p->levels;
    size_t n0 = (size_t)W->w[0] * (size_t)W->h[0];
    float lim = 2.0f * (float)(W->w[0] > W->h[0] ? W->w[0] : W->h[0]) + 16.0f; /* px at full size */
    if (init_u) { /* warm start: 2x2 means down to the coarsest level, halving the vectors */
        if (L == 1) { /* the full-size flow is the coarsest level (finest 0: u is full size) */
            memcpy(W->u, init_u, n0 * sizeof(float));
            memcpy(W->v, init_v, n0 * sizeof(float));
            spkr__flow_guard(W->u, n0, lim);
            spkr__flow_guard(W->v, n0, lim);
        } else { /* level 1 straight from the guarded full-size values */
            spkr__flow_down2_guarded(init_u, W->w[0], W->h[0], W->u, W->w[1], W->h[1], lim);
            spkr__flow_down2_guarded(init_v, W->w[0], W->h[0], W->v, W->w[1], W->h[1], lim);
        }
        for (l = 2; l < L; l++) {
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
            spkr__flow_up2(W->u, W->w[l + 1], W->h[l + 1], W->uc, W->w[l], W->h[l], 2.0f, W->up_tab);
            spkr__flow_up2(W->v, W->w[l + 1], W->h[l + 1], W->vc, W->w[l], W->h[l], 2.0f, W->up_tab);
            t = W->u; W->u = W->uc; W->uc = t;
            t = W->v; W->v = W->vc; W->vc = t;
        }
        for (k = 0; k < p->warps + (l == p->finest && p->final_sweeps > 0); k++) {
            /* coarser levels get more sweeps (x2 per level, up to x8): they are cheap
               (1/4 the pixels per level) and the flow must travel far there; the
               finest level's last warp relinearises around its converged flow, a
               small correction that needs few sweeps */
            int up = l - p->finest, iters = p->iters << (up < SPKR__FLOW_ITER_GROWTH ? up : SPKR__FLOW_ITER_GROWTH);
            if (k == p->warps) iters = p->final_sweeps;
            memcpy(W->u0, W->u, nl * sizeof(float));
            memcpy(W->v0, W->v, nl * sizeof(float));
            spkr__flow_data(W, ref, tgt, l, p);
            for (it = 0; it < iters; it++) {
                if (it % SPKR__FLOW_RELIN == 0) spkr__flow_weights(W, l, p);
                spkr__flow_sor(W, l, p->alpha);
            }
            spkr__flow_guard(W->u, nl, ll);
            spkr__flow_guard(W->v, nl, ll);
        }
    }
    for (l = p->finest - 1; l >= 1; l--) { /* below the finest solved level: upsample only */
        float *t;
        spkr__flow_up2(W->u, W->w[l + 1], W->h[l + 1], W->uc, W->w[l], W->h[l], 2.0f, W->up_tab);
        spkr__flow_up2(W->v, W->w[l + 1], W->h[l + 1], W->vc, W->w[l], W->h[l], 2.0f, W->up_tab);
        t = W->u; W->u = W->uc; W->uc = t;
        t = W->v; W->v = W->vc; W->vc = t;
    }
    if (p->finest >= 1) { /* the last upsampling writes the result */
        spkr__flow_up2(W->u, W->w[1], W->h[1], out_u, W->w[0], W->h[0], 2.0f, W->up_tab);
        spkr__flow_up2(W->v, W->w[1], W->h[1], out_v, W->w[0], W->h[0], 2.0f, W->up_tab);
    } else {
        memcpy(out_u, W->u, n0 * sizeof(float));
        memcpy(out_v, W->v, n0 * sizeof(float));
    }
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

/* Slot 0 back to the workspace's own buffers (before it builds there). */
static void spkr__flow_own_reference(struct spkr__flow_ws *W) {
    int c, l;
    if (!W->borrowed) return;
    for (c = 0; c < 3; c++) for (l = 0; l < SPKR__FLOW_MAX_LEVELS; l++) W->pyr[0][c][l] = W->own_ref[c][l];
    W->borrowed = 0;
    W->ref_ready = 0;
}
/* dst solves against the reference pyramid src holds (spkr_flow_set_reference),
   reading it only: two workspaces of one size share one key frame without
   building it twice (nor holding it twice). src must keep it while dst uses it. */
static void spkr__flow_borrow_reference(spkr_flow_workspace *dst, const spkr_flow_workspace *src) {
    struct spkr__flow_ws *D = dst->impl;
    const struct spkr__flow_ws *S = src->impl;
    int c, l;
    if (!D->borrowed)
        for (c = 0; c < 3; c++) for (l = 0; l < SPKR__FLOW_MAX_LEVELS; l++) D->own_ref[c][l] = D->pyr[0][c][l];
    for (c = 0; c < 3; c++) for (l = 0; l < SPKR__FLOW_MAX_LEVELS; l++) D->pyr[0][c][l] = S->pyr[0][c][l];
    D->borrowed = 1;
    D->ref_ready = S->ref_ready;
    D->ref_levels = S->ref_levels;
    D->ref_finest = S->ref_finest;
    D->ref_presmooth = S->ref_presmooth;
}

SPKRDEF spkr_result spkr_flow_set_reference(spkr_flow_workspace *ws, const float *i0, const spkr_flow_desc *desc) {
    spkr__flow_params p;
    spkr_result r;
    if (!ws || !ws->impl || !i0) return SPKR_ERROR_INVALID_ARGUMENT;
    if (!spkr__all_finite(i0, (size_t)ws->width * ws->height)) return SPKR_ERROR_INVALID_ARGUMENT;
    r = spkr__flow_resolve(ws->impl, desc, &p);
    if (r != SPKR_OK) return r;
    if (p.finest < ws->impl->finest_cap) return SPKR_ERROR_INVALID_ARGUMENT; /* not sized for it */
    spkr__flow_own_reference(ws->impl);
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
    size_t n;
    if (!ws || !ws->impl || !i1 || !u || !v) return SPKR_ERROR_INVALID_ARGUMENT;
    W = ws->impl;
    r = spkr__flow_resolve(W, desc, &p);
    if (r != SPKR_OK) return r;
    if (!i0 && (!W->ref_ready || W->ref_levels != p.levels || W->ref_finest != p.finest || W->ref_presmooth != p.presmooth))
        return SPKR_ERROR_INVALID_ARGUMENT;
    if (p.finest < W->finest_cap || (p.fb && confidence && !W->fb_cap)) return SPKR_ERROR_INVALID_ARGUMENT; /* not sized for it */
    n = (size_t)ws->width * ws->height;
    if ((i0 && !spkr__all_finite(i0, n)) || !spkr__all_finite(i1, n) ||
        (p.use_initial && (!spkr__all_finite(u, n) || !spkr__all_finite(v, n))))
        return SPKR_ERROR_INVALID_ARGUMENT;
    if (i0) { spkr__flow_own_reference(W); spkr__flow_build(W, 0, i0, &p); W->ref_ready = 0; }
    spkr__flow_build(W, 1, i1, &p);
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
    r = spkr_flow_workspace_init(&ws, width, height, desc);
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
typedef struct spkr__bytes_job { const uint8_t *data; size_t size; } spkr__bytes_job;
static int spkr__bytes_to_file(void *user, FILE *f) {
    spkr__bytes_job *j = (spkr__bytes_job *)user;
    return fwrite(j->data, 1, j->size, f) != j->size;
}
SPKRDEF spkr_result spkr_flo_save_file(const char *path, const float *u, const float *v, int width, int height) {
    spkr_allocator al;
    spkr__bytes_job job;
    uint8_t *buf;
    size_t need;
    spkr_result r = spkr_flo_size(width, height, &need);
    if (r != SPKR_OK) return r;
    if (!path || !u || !v) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&al, 0, sizeof(al));
    buf = (uint8_t *)spkr__alloc(&al, need);
    if (!buf) return SPKR_ERROR_OUT_OF_MEMORY;
    spkr_flo_encode(u, v, width, height, buf, need);
    job.data = buf;
    job.size = need;
    r = spkr__write_new_file(path, spkr__bytes_to_file, &job);
    spkr__free(&al, buf);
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
/* 6. Temporal filtering: motion-aligned STF and LTF (MAHTF)                */
/* ======================================================================== */
/* Follows the motion through the spikes around a key poll and averages along
   it: short-term Gaussian filtering (STF), then long-term TAR filtering (LTF)
   with weights fitted to the local content. Reads frames through an
   spkr__frames window (section 2), light through section 4 (TFI codes, window
   counts) and motion through section 5; runs inside the reconstructor
   (section 7), whose workers share the work of a frame. Units: rates in
   spikes per poll unless a name says "gray" (0..255, what the flow sees);
   displacements in pixels; time in polls. */

#define SPKR__MAHTF_MAX_RADIUS SPKR_MAHTF_MAX_LTF_RADIUS        /* largest r_l */
#define SPKR__MAHTF_MAX_TAPS (2 * SPKR__MAHTF_MAX_RADIUS + 1)  /* 17 taps */
#define SPKR__MAHTF_MAX_PAIRS (SPKR__MAHTF_MAX_TAPS * (SPKR__MAHTF_MAX_TAPS - 1) / 2) /* 136 residual products */
#define SPKR__MAHTF_FLOW_SLOTS 2    /* flows solved at once: the two sides of the key */
#define SPKR__MAHTF_SLOT_PLANES 5   /* scratch planes of a flow slot: neighbour gray, flow, old knot copy */
#define SPKR__MAHTF_VALID_SHARE 0.3f /* a tap sample is valid with >= 30% of its STF weight in the image */
#define SPKR__DECIDED_TAP_DROPPED 1 /* decision bits: the LTF dropped a tap at the pixel */
#define SPKR__DECIDED_SMOOTHED 2    /* the denoising stage took it (mostly) to its box mean */
#define SPKR__ADAPTED_LIMIT 0.02f   /* a block's weights are "adapted" when one is this far from uniform */
#define SPKR__FIT_NONE 0            /* what a block's weights came from: no fit (a plain average, or no LTF) */
#define SPKR__FIT_SOLVED 1          /* the TAR fit */
#define SPKR__FIT_FELL_BACK 2       /* uniform: the fit's solve failed */
#define SPKR__FIT_AGREEING 3        /* uniform: its taps agreed within the noise, no fit */
#define SPKR__NOISE_BINS 32       /* gray-level bins of the noise model (8 gray levels each) */
#define SPKR__NOISE_OCTAVES 48    /* squared residuals it tells apart: 2^-46 .. 1 rate^2 */
#define SPKR__NOISE_LEVELS (SPKR__NOISE_OCTAVES * 8) /* 8 levels per octave */

/* The filters' parameters with every default filled in (preset first). */
static spkr_result spkr__mahtf_resolve(spkr_preset preset, const spkr_mahtf_desc *in, spkr_mahtf_desc *out) {
    spkr_mahtf_desc d = *in;
    /* the adaptive stages by preset, chosen by measurement (docs/mahtf.md, "Defaults of the
       presets"): refinement and bicubic sampling cost fast and balanced far more than their
       time budget, so only the quality preset has them */
    if (preset == SPKR_PRESET_FAST) {
        if (d.window == 0) d.window = 24;
        if (d.flow.iterations == 0) d.flow.iterations = 10;
        /* denoising: +4.1% instructions, and its calibration about 1.3% more; it pays since the
           calibration (docs/mahtf.md, "Denoising"): simulated +1.44 dB, 10 held-out scenes +2.75 */
        if (d.static_average == 0) d.static_average = -1; /* 3 taps: the fit beats the plain average */
    } else if (preset == SPKR_PRESET_QUALITY) {
        if (d.window == 0) d.window = 64;
        if (d.interp == SPKR_INTERP_DEFAULT) d.interp = SPKR_INTERP_BICUBIC;
        if (d.refine == 0) d.refine = 1;
    }
    if (d.refine == 0) d.refine = -1;
    /* the flow's last sub-pixel warp: +0.01-0.02 dB for 6-8% of a frame in every preset (docs/flow.md) */
    if (d.flow.final_sweeps == 0) d.flow.final_sweeps = -1;
    if (d.static_average == 0) d.static_average = 1;
    if (d.static_regions == 0) d.static_regions = 1;
    if (d.light_match == 0) d.light_match = 1;
    if (d.uniform_agreeing == 0) d.uniform_agreeing = 1;
    if (d.prelim == SPKR_PRELIM_DEFAULT) d.prelim = SPKR_PRELIM_TFI;
    if (d.prelim < SPKR_PRELIM_TFI || d.prelim > SPKR_PRELIM_SPIKES) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d.interp == SPKR_INTERP_DEFAULT) d.interp = SPKR_INTERP_BILINEAR;
    if (d.interp < SPKR_INTERP_BILINEAR || d.interp > SPKR_INTERP_BICUBIC) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d.window < 0 || d.stf_radius < 0 || d.ltf_interval < 0 || d.ltf_radius < 0 || d.local_window < 0 ||
        d.block < 0 || d.coarse_window < 0)
        return SPKR_ERROR_INVALID_ARGUMENT;
    /* finite only (NaN and Inf fail these comparisons); the occlusion gate and the denoising strength may be negative (off) */
    if (!(d.stf_sigma >= 0.0f && d.stf_sigma <= 1e6f) || !(d.ridge >= 0.0f && d.ridge <= 1e6f) ||
        !(d.static_threshold >= 0.0f && d.static_threshold <= 1e6f) || !(d.occlusion >= -1e6f && d.occlusion <= 1e6f) ||
        !(d.denoise >= -1e6f && d.denoise <= 1e6f))
        return SPKR_ERROR_INVALID_ARGUMENT;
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
    if (d.denoise == 0.0f) d.denoise = 1.0f; /* strength measured: docs/mahtf.md, "Denoising" */
    if (d.coarse_window == 0) d.coarse_window = 2 * d.stf_radius + 1 > d.ltf_interval + 1 ? 2 * d.stf_radius + 1 : d.ltf_interval + 1;
    if (d.static_threshold == 0.0f) d.static_threshold = 0.5f;
    /* Bounds on the work and memory a desc can ask for (checked before any
       allocation): the filters read SPKR_MAHTF_MAX_REACH polls each side at
       most (the quality preset: 38), which bounds the frames kept, the
       preliminary frames cached and the taps gathered. */
    if (d.stf_radius > SPKR_MAHTF_MAX_STF_RADIUS || d.ltf_interval > SPKR_MAHTF_MAX_LTF_INTERVAL ||
        d.ltf_radius > SPKR__MAHTF_MAX_RADIUS || d.ltf_interval * d.ltf_radius + d.stf_radius > SPKR_MAHTF_MAX_REACH ||
        d.local_window > SPKR_MAHTF_MAX_LOCAL_WINDOW || d.block > SPKR_MAHTF_MAX_BLOCK ||
        d.coarse_window > 2 * SPKR_MAHTF_MAX_REACH + 1 || d.window > 65535)
        return SPKR_ERROR_INVALID_ARGUMENT;
    if (spkr__flow_desc_check(&d.flow) != SPKR_OK) return SPKR_ERROR_INVALID_ARGUMENT; /* refused now, not at the first flow */
    memset(&d.flow.allocator, 0, sizeof(d.flow.allocator)); /* the reconstructor's is used */
    *out = d;
    return SPKR_OK;
}

/* One poll's share of the gather: the taps whose STF support holds it, with
   their weights, and the trajectory segment it falls in (step 3). */
typedef struct spkr__prelim_frame { const uint8_t *c8; const uint16_t *c16; const float *rate; } spkr__prelim_frame;
typedef struct spkr__gather_poll {
    spkr__prelim_frame pf;            /* its preliminary frame */
    int ntaps, tap[SPKR__MAHTF_MAX_TAPS];
    float w[SPKR__MAHTF_MAX_TAPS];
    const float *ua, *ub, *va, *vb;   /* knots at the segment's ends (NULL: knot 0, no displacement) */
    float frac;                       /* position in the segment, 0..1 */
} spkr__gather_poll;

/* Everything the filtering of key polls keeps between frames, in one
   allocation. Caches are exact (functions of the spikes only): the
   preliminary frames by poll, the coarse frames as sliding window counts per
   knot. Everything else depends on the key and is recomputed. */
/* A rectangle of pixels, [x0, x1) x [y0, y1). */
typedef struct spkr__rect { int x0, y0, x1, y1; } spkr__rect;
static int spkr__rect_holds(const spkr__rect *r, int x, int y) { return x >= r->x0 && x < r->x1 && y >= r->y0 && y < r->y1; }
static size_t spkr__rect_area(const spkr__rect *r) { return (size_t)(r->x1 - r->x0) * (size_t)(r->y1 - r->y0); }
#define SPKR__MAX_PARTS 8 /* moving parts of a partly static frame; more: the bounding box of them all */
typedef struct spkr__mahtf {
    spkr_mahtf_desc d;           /* resolved */
    spkr_method method;          /* STF, LTF or MAHTF */
    int width, height;
    size_t n;
    int kr, taps, rs, T;         /* knots each side (r_l), 2 r_l + 1, STF radius used, LTF interval */
    int radius;                  /* polls each side of the key the gather reads: r_l T + r_s */
    float gs;                    /* rates to gray levels for the flows: 255 / white rate */
    int light_matched[2];        /* knot flows solved again on each side, light matched (stats.light_matched) */
    float light[SPKR__MAHTF_MAX_TAPS]; /* each knot's light over the key's as the flows matched it (1: not) */
    spkr__pool *pool;            /* the reconstructor's workers */
    spkr_recon_stats *stats;
    void *raw;                   /* the allocation */
    /* preliminary frames: ring slots of codes (bytes when they fit) with a rate table each */
    int ring, wide, entries;
    void *codes;                 /* ring * n codes (uint8 or uint16) */
    float *tables;               /* ring * entries */
    int64_t *slot_poll;          /* poll held by each slot, -1 = none */
    spkr__tfi tfi;               /* the TFI state behind them (prelim TFI) */
    /* coarse frames (TFP of coarse_window polls at the knots k + i T) */
    spkr__window_count coarse[SPKR__MAHTF_MAX_TAPS];
    /* per key */
    float *ku[SPKR__MAHTF_MAX_TAPS], *kv[SPKR__MAHTF_MAX_TAPS]; /* knots: displacement key -> k + i T (knot 0: NULL) */
    float *kc[SPKR__MAHTF_MAX_TAPS];   /* flow confidence of each knot in [0, 1], then the tap's LTF mask */
    float *acc[SPKR__MAHTF_MAX_TAPS];  /* aligned STF frames A_i (sums, then means) */
    float *wsum[SPKR__MAHTF_MAX_TAPS]; /* their STF weight sums */
    float *zero_row;             /* width zeros: the displacement of knot 0 along a row of the gather */
    float *key_gray;             /* n: the key's coarse frame in gray levels (a wsum plane: free until the gather) */
    int key_ready;               /* key_gray and the key's pyramid are built for this key (see spkr__mahtf_key_reference) */
    float *refine_key;           /* n: the key's STF frame in gray levels (touched only when refining) */
    float *slot[SPKR__MAHTF_FLOW_SLOTS][SPKR__MAHTF_SLOT_PLANES]; /* per flow slot scratch */
    spkr_flow_workspace ws[SPKR__MAHTF_FLOW_SLOTS];
    float noise_var[SPKR__NOISE_BINS];  /* the key's noise model: STF error variance per gray-level bin, rate^2 */
    uint32_t noise_hist[2][SPKR__NOISE_BINS][SPKR__NOISE_LEVELS]; /* its squared residuals per bin and level, per nearest tap */
    int static_f, static_w, static_h; /* the static test's reduction (1, 2 or 4) and image size */
    float *static_plane[4];           /* its two reduced coarse frames and flow (u, v) */
    spkr_flow_workspace ws_static;    /* its flows, at the reduced size (unused with static_f 1) */
    int flow_slots;
    float stf_w[2 * 64 + 1];     /* Gaussian weights of eq. 17 */
    /* LTF */
    int bw, bh;
    float *alpha;                /* bw * bh * taps block weights */
    uint8_t *fit;                /* bw * bh: SPKR__FIT_* of each block */
    uint8_t *adapted;            /* bw * bh: the fitted weights differ from uniform (> 0.02) */
    uint8_t *decision;           /* n: SPKR__DECIDED_* bits of the last frame, per pixel */
    int frame_done;              /* a frame was made: decision and the block flags are its */
    int still;                   /* the frame has no motion (static shortcut, or a single knot) */
    int partial;                 /* only parts of the frame move: their flows are solved on them alone */
    int static_lit;              /* static once the light was matched: its LTF keeps fitted weights */
    int nparts;                  /* those parts (spkr__moving_part): disjoint, in order of x0 */
    spkr__rect part[SPKR__MAX_PARTS];      /* each part, [x0, x1) x [y0, y1) */
    spkr__rect flow_rect[SPKR__MAX_PARTS]; /* each part grown by a tile: where its flows are solved */
    spkr_flow_desc part_fd;      /* the parts' flow options: the frame's, its finest level fixed (spkr__part_flow_desc) */
    int part_levels, part_finest; /* the whole frame's flow levels and finest level (a part's flows are no deeper) */
    int ltf_ground;              /* the last frame's LTF took the plain average outside the parts */
    int *centre_x;               /* bw: the centre column of each block column */
    struct spkr__gather_poll *gather_polls; /* 2 radius + 1: the gather's plan */
    float *at_centres;           /* taps * bw * bh: local means at the block centres, plane j of the
                                    residual energy r_j^2 of LTF tap j (1..taps-1), plane 0 of the noise */
    float *box_ring;             /* workers * ring of box rows (see spkr__ltf_box) */
    double *box_col;             /* workers * width */
    size_t box_ring_floats;
} spkr__mahtf;

/* The filters of a method read: the polls each side of a key (STF supports
   around the taps, TFI search around those, the coarse windows around the
   knots). The STF method gathers the key tap only, along knots -1..1 (see
   spkr__mahtf_taps). */
static void spkr__mahtf_reach(const spkr_mahtf_desc *d, spkr_method method, const spkr_tfi_desc *tfi, int *before,
                              int *after) {
    int rs = method == SPKR_METHOD_LTF ? 0 : d->stf_radius, T = d->ltf_interval;
    int taps = method == SPKR_METHOD_STF ? 0 : d->ltf_radius, knots = method == SPKR_METHOD_STF ? 1 : d->ltf_radius;
    int radius = taps * T + rs, search = tfi->search, cw = d->coarse_window;
    int prelim_before = radius + (d->prelim == SPKR_PRELIM_TFI ? search : 0);
    int prelim_after = radius + (d->prelim == SPKR_PRELIM_TFI ? search - 1 : 0);
    int coarse_before = knots * T + cw / 2, coarse_after = knots * T + (cw - cw / 2 - 1);
    *before = prelim_before > coarse_before ? prelim_before : coarse_before;
    *after = prelim_after > coarse_after ? prelim_after : coarse_after;
}

static void spkr__mahtf_free(spkr__mahtf *m, const spkr_allocator *al) {
    int i;
    for (i = 0; i < SPKR__MAHTF_FLOW_SLOTS; i++) spkr_flow_workspace_free(&m->ws[i]);
    spkr_flow_workspace_free(&m->ws_static);
    spkr__free(al, m->raw);
    memset(m, 0, sizeof(*m));
}

/* tfi: the resolved TFI desc of the preliminary frames. */
static spkr_result spkr__mahtf_init(spkr__mahtf *m, const spkr_mahtf_desc *d, spkr_method method, const spkr_tfi_desc *tfi,
                                    int width, int height, spkr__pool *pool, spkr_recon_stats *stats,
                                    const spkr_allocator *al) {
    spkr__layout l;
    spkr__tfi_layout tl;
    size_t n = (size_t)width * (size_t)height, at_codes, at_tables, at_polls, at_alpha, at_centres, at_ring,
           at_col, at_zero_row, at_key, at_fit, at_adapted, at_decision, at_cx, at_plan,
           at_slot[SPKR__MAHTF_FLOW_SLOTS][SPKR__MAHTF_SLOT_PLANES],
           at_static[4];
    size_t at_coarse[SPKR__MAHTF_MAX_TAPS], at_ku[SPKR__MAHTF_MAX_TAPS], at_kv[SPKR__MAHTF_MAX_TAPS],
           at_kc[SPKR__MAHTF_MAX_TAPS], at_acc[SPKR__MAHTF_MAX_TAPS], at_wsum[SPKR__MAHTF_MAX_TAPS];
    unsigned char *base;
    int i, j, R, workers = pool->workers, lr;
    spkr_result r;
    memset(m, 0, sizeof(*m));
    m->d = *d;
    m->method = method;
    m->width = width;
    m->height = height;
    m->n = n;
    m->kr = d->ltf_radius;
    m->taps = 2 * m->kr + 1;
    m->rs = method == SPKR_METHOD_LTF ? 0 : d->stf_radius;
    m->T = d->ltf_interval;
    m->radius = m->kr * m->T + m->rs;
    m->pool = pool;
    m->stats = stats;
    m->ring = 2 * m->radius + 1; /* the polls one key reads: consecutive, so each has its own slot */
    R = tfi->cycles < tfi->search ? tfi->cycles : tfi->search;
    m->entries = d->prelim == SPKR_PRELIM_TFI ? 2 + (2 * R - 1) * (2 * tfi->search - 1) + 2 * tfi->search + 1 : 2;
    if (m->entries > 65536) return SPKR_ERROR_INVALID_ARGUMENT; /* codes must fit 16 bits */
    m->wide = m->entries > 256;
    m->bw = (width + d->block - 1) / d->block;
    m->bh = (height + d->block - 1) / d->block;
    m->flow_slots = workers < SPKR__MAHTF_FLOW_SLOTS ? workers : SPKR__MAHTF_FLOW_SLOTS;
    lr = d->local_window / 2;
    m->box_ring_floats = (size_t)(2 * (lr > 1 ? lr : 1) + 3) * (size_t)width; /* a ring of 2r+2 rows (r <= lr, r = 1) and a row */
    /* the static test works at 1/4 resolution (1/16 of the pixels), less for images
       under 192 px, so that the smaller side keeps >= 48 px */
    m->static_f = 4;
    while (m->static_f > 1 && (width < height ? width : height) / m->static_f < 48) m->static_f /= 2;
    m->static_w = width / m->static_f;
    m->static_h = height / m->static_f;
    for (i = -(m->rs); i <= m->rs; i++) /* eq. 17 */
        m->stf_w[i + m->rs] = m->rs == 0 ? 1.0f : expf(-(float)(i * i) / (2.0f * d->stf_sigma * d->stf_sigma));
    /* the layout */
    memset(&l, 0, sizeof(l));
    at_codes = spkr__layout_add(&l, (size_t)m->ring * n, m->wide ? 2u : 1u);
    at_tables = spkr__layout_add(&l, (size_t)m->ring * (size_t)m->entries, sizeof(float));
    at_polls = spkr__layout_add(&l, (size_t)m->ring, sizeof(int64_t));
    spkr__tfi_plan(&l, &tl, R, n);
    for (i = 0; i < m->taps; i++) {
        at_coarse[i] = spkr__layout_add(&l, n, sizeof(uint16_t));
        at_ku[i] = i == m->kr ? 0 : spkr__layout_add(&l, n, sizeof(float));
        at_kv[i] = i == m->kr ? 0 : spkr__layout_add(&l, n, sizeof(float));
        at_kc[i] = i == m->kr ? 0 : spkr__layout_add(&l, n, sizeof(float));
        at_acc[i] = spkr__layout_add(&l, n, sizeof(float));
        at_wsum[i] = spkr__layout_add(&l, n, sizeof(float));
    }
    at_zero_row = spkr__layout_add(&l, (size_t)width, sizeof(float));
    at_key = spkr__layout_add(&l, n, sizeof(float));
    for (i = 0; i < m->flow_slots; i++)
        for (j = 0; j < SPKR__MAHTF_SLOT_PLANES; j++) at_slot[i][j] = spkr__layout_add(&l, n, sizeof(float));
    at_alpha = spkr__layout_add(&l, (size_t)m->bw * (size_t)m->bh * (size_t)m->taps, sizeof(float));
    at_fit = spkr__layout_add(&l, (size_t)m->bw * (size_t)m->bh, 1);
    at_adapted = spkr__layout_add(&l, (size_t)m->bw * (size_t)m->bh, 1);
    at_decision = spkr__layout_add(&l, n, 1);
    at_cx = spkr__layout_add(&l, (size_t)m->bw, sizeof(int));
    at_plan = spkr__layout_add(&l, (size_t)(2 * m->radius + 1), sizeof(struct spkr__gather_poll));
    at_centres = spkr__layout_add(&l, (size_t)m->taps * (size_t)m->bw * (size_t)m->bh, sizeof(float));
    at_ring = spkr__layout_add(&l, (size_t)workers * m->box_ring_floats, sizeof(float));
    at_col = spkr__layout_add(&l, (size_t)workers * (size_t)width, sizeof(double));
    for (i = 0; i < 4; i++) at_static[i] = spkr__layout_add(&l, (size_t)m->static_w * (size_t)m->static_h, sizeof(float));
    base = spkr__layout_alloc(&l, al, &m->raw);
    if (!base) return l.overflow ? SPKR_ERROR_TOO_BIG : SPKR_ERROR_OUT_OF_MEMORY;
    m->codes = base + at_codes;
    m->tables = (float *)(base + at_tables);
    m->slot_poll = (int64_t *)(base + at_polls);
    for (i = 0; i < m->ring; i++) m->slot_poll[i] = -1;
    spkr__tfi_bind(&m->tfi, base, &tl, tfi->cycles, tfi->search, n);
    m->zero_row = (float *)(base + at_zero_row);
    memset(m->zero_row, 0, (size_t)width * sizeof(float));
    for (i = 0; i < m->taps; i++) {
        m->coarse[i].counts = (uint16_t *)(base + at_coarse[i]);
        m->coarse[i].lo = m->coarse[i].hi = 0;
        m->ku[i] = i == m->kr ? NULL : (float *)(base + at_ku[i]);
        m->kv[i] = i == m->kr ? NULL : (float *)(base + at_kv[i]);
        m->kc[i] = i == m->kr ? NULL : (float *)(base + at_kc[i]);
        m->acc[i] = (float *)(base + at_acc[i]);
        m->wsum[i] = (float *)(base + at_wsum[i]);
    }
    m->key_gray = m->wsum[0];
    m->refine_key = (float *)(base + at_key);
    for (i = 0; i < m->flow_slots; i++)
        for (j = 0; j < SPKR__MAHTF_SLOT_PLANES; j++) m->slot[i][j] = (float *)(base + at_slot[i][j]);
    m->alpha = (float *)(base + at_alpha);
    m->fit = base + at_fit;
    m->adapted = base + at_adapted;
    m->decision = base + at_decision;
    m->centre_x = (int *)(base + at_cx);
    for (i = 0; i < m->bw; i++) m->centre_x[i] = spkr__clampi(i * d->block + d->block / 2, 0, width - 1);
    m->gather_polls = (struct spkr__gather_poll *)(base + at_plan);
    m->at_centres = (float *)(base + at_centres);
    m->box_ring = (float *)(base + at_ring);
    m->box_col = (double *)(base + at_col);
    for (i = 0; i < 4; i++) m->static_plane[i] = (float *)(base + at_static[i]);
    if (!d->flow_fn && m->static_f > 1) {
        spkr_flow_desc fd = d->flow;
        fd.allocator = *al;
        fd.finest_level = -1; /* the reduced images at full resolution */
        if ((r = spkr_flow_workspace_init(&m->ws_static, m->static_w, m->static_h, &fd)) != SPKR_OK) {
            spkr__mahtf_free(m, al);
            return r;
        }
    }
    if (!d->flow_fn) {
        for (i = 0; i < m->flow_slots; i++) {
            spkr_flow_desc fd = d->flow;
            fd.allocator = *al;
            if ((r = spkr_flow_workspace_init(&m->ws[i], width, height, &fd)) != SPKR_OK) {
                spkr__mahtf_free(m, al);
                return r;
            }
        }
    }
    return SPKR_OK;
}

/* --- step 1: preliminary frames ---------------------------------------- */

/* Whether offset t from the key lies in the STF support of one of the taps
   [ilo, ihi] (gaps between the supports when T > 2 r_s + 1 are never read). */
static int spkr__mahtf_used(int t, int ilo, int ihi, int T, int rs) {
    int i;
    for (i = ilo; i <= ihi; i++)
        if (t - i * T >= -rs && t - i * T <= rs) return 1;
    return 0;
}

/* The codes of poll p into its ring slot (and its table). */
static void spkr__mahtf_make_prelim(spkr__mahtf *m, const spkr__frames *f, int64_t p) {
    size_t n = m->n, k;
    int slot = (int)(p % m->ring);
    float *table = m->tables + (size_t)slot * (size_t)m->entries;
    if (m->d.prelim == SPKR_PRELIM_TFI) {
        spkr__tfi_advance(&m->tfi, f, p, (uint8_t *)m->codes + (size_t)slot * n * (m->wide ? 2u : 1u), m->wide ? 2 : 1,
                          NULL, NULL, m->pool);
        spkr__tfi_table(&m->tfi, f, p, table, (uint32_t)m->entries);
    } else { /* the spike bits */
        const uint8_t *bits = spkr__frame_at(f, p);
        table[0] = 0.0f;
        table[1] = 1.0f;
        if (m->wide) { uint16_t *c = (uint16_t *)m->codes + (size_t)slot * n; for (k = 0; k < n; k++) c[k] = (uint16_t)((bits[k >> 3] >> (k & 7)) & 1); }
        else { uint8_t *c = (uint8_t *)m->codes + (size_t)slot * n; for (k = 0; k < n; k++) c[k] = (uint8_t)((bits[k >> 3] >> (k & 7)) & 1); }
    }
    m->slot_poll[slot] = p;
}

/* Makes the ring hold the preliminary frame of every poll the gather of key
   k reads (offsets ilo T - r_s .. ihi T + r_s, inside the stream). */
static void spkr__mahtf_prelims(spkr__mahtf *m, const spkr__frames *f, int64_t k, int ilo, int ihi) {
    int t;
    for (t = ilo * m->T - m->rs; t <= ihi * m->T + m->rs; t++) {
        int64_t p = k + t;
        if (p < f->begin || p >= f->end || !spkr__mahtf_used(t, ilo, ihi, m->T, m->rs)) continue;
        if (m->slot_poll[p % m->ring] == p) { m->stats->prelim_cached++; continue; }
        spkr__mahtf_make_prelim(m, f, p);
        m->stats->prelim_computed++;
    }
}

/* The coarse frame of knot i (TFP of coarse_window polls around k + i T) in gray levels. */
static void spkr__mahtf_coarse_gray(spkr__mahtf *m, const spkr__frames *f, int64_t k, int i, float *gray) {
    spkr__window_count *w = &m->coarse[i + m->kr];
    int64_t lo, hi;
    size_t z;
    float inv, gs = m->gs;
    spkr__tfp_polls(f, k + (int64_t)i * m->T, m->d.coarse_window, &lo, &hi);
    spkr__window_count_move(w, f, lo, hi);
    inv = 1.0f / (float)(hi - lo);
    for (z = 0; z < m->n; z++) gray[z] = (float)w->counts[z] * inv * gs; /* the TFP rate, then gray */
}

/* Gray levels per spike of knot i's coarse frame (its window as last counted). */
static float spkr__coarse_gps(const spkr__mahtf *m, int i) {
    const spkr__window_count *w = &m->coarse[i + m->kr];
    return w->hi > w->lo ? m->gs / (float)(w->hi - w->lo) : m->gs;
}

/* --- step 2: motion ------------------------------------------------------ */

/* THE flow call of this section, on flow slot `slot`. i0, i1 in gray levels;
   u, v hold the initial guess and receive the flow; conf (may be NULL)
   receives a confidence in [0,1] (1 everywhere when a provider has none).
   key_ref nonzero says i0 is the key's coarse frame: the built-in flow then
   uses the pyramid spkr__mahtf_coarse_motion built once for every slot (the
   same pyramid bit for bit, so the same flows). */
static spkr_result spkr__mahtf_flow(spkr__mahtf *m, int slot, const spkr_flow_desc *fd_in, int64_t p0, int64_t p1,
                                    const float *i0, const float *i1, float *u, float *v, float *conf, int key_ref) {
    spkr_flow_desc fd = *fd_in;
    spkr_flow_workspace *ws = &m->ws[slot];
    size_t k;
    if (conf) for (k = 0; k < m->n; k++) conf[k] = 1.0f;
    if (m->d.flow_fn) return m->d.flow_fn(m->d.flow_user, p0, p1, i0, i1, m->width, m->height, u, v, conf);
    fd.use_initial = 1;
    if (!key_ref) return spkr_flow_ws(ws, i0, i1, &fd, u, v, conf);
    return spkr_flow_ws(ws, NULL, i1, &fd, u, v, conf); /* the key's pyramid (spkr__mahtf_coarse_motion set it) */
}

/* A knot's light against the key's, for a flow that assumes constant
   brightness: the ratio of the knot's coarse frame to the key's (w x h, gray
   levels; key_gps, knot_gps: gray levels per spike of each), measured twice:
   over the whole frames, and over the pixels the flow (u, v, conf) aligned
   with confidence over 0.5, the knot sampled where the flow points. The
   first holds for any flow but moves with what enters and leaves a moving
   frame; the second holds for any content but moves with a poor flow. Only
   when both put the light more than 2% away from the key's, to the same
   side, and by more than 4 standard errors of the counts (Poisson: a spike
   count N has relative error 1/sqrt(N); a dark frame's few spikes), is the
   change taken for the light's: the aligned ratio is returned. 1 otherwise.
   Without a flow (u NULL: the static test, whose question is whether the
   light alone changed) the plain ratio is returned when each quarter of the
   frame is beyond its own bound to the same side (what enters a moving
   frame changes its sides, not every quarter alike: a 32x24 panning test
   scene's 11% was taken for a flicker without this).
   2% is four times the largest aligned ratio measured under a constant
   light in frames of many spikes (0.51%: the `make bench` suite, whose
   plain ratios reach 4.4%); the 4 standard errors keep a dark frame's
   noise out (the real capture, about 0.03 spikes per poll: both ratios
   up to 2.0% together, 4 standard errors there 3.6%; the Poisson error
   is an upper bound, as integrate-and-fire counts are more regular). */
static float spkr__light_ratio(const float *key, const float *knot, const float *u, const float *v, const float *conf,
                               int w, int h, float key_gps, float knot_gps) {
    double key_all = 0, knot_all = 0, key_al = 0, knot_al = 0, plain, aligned, lim;
    size_t z, n = (size_t)w * (size_t)h;
    int x, y;
    for (z = 0; z < n; z++) {
        key_all += key[z];
        knot_all += knot[z];
    }
    if (!(key_all * knot_all > 0)) return 1.0f; /* no light to compare */
    plain = knot_all / key_all;
    /* the aligned sums are parts of these, so their bound is no smaller: a
       plain ratio within this one is within it too (the usual case, without
       the pass below) */
    lim = 4.0 * sqrt((double)key_gps / key_all + (double)knot_gps / knot_all);
    if (!(fabs(plain - 1.0) > (lim > 0.02 ? lim : 0.02))) return 1.0f;
    if (!u) { /* no flow: the plain ratio, when each quarter of the frame is beyond its own bound too, to
                 the same side (a lamp lights every part alike; what enters a moving frame does not) */
        int qx, qy;
        for (qy = 0; qy < 2; qy++)
            for (qx = 0; qx < 2; qx++) {
                double kq = 0, nq = 0, rq, lq;
                for (y = qy * h / 2; y < (qy + 1) * h / 2; y++)
                    for (x = qx * w / 2; x < (qx + 1) * w / 2; x++) {
                        kq += key[(size_t)y * w + x];
                        nq += knot[(size_t)y * w + x];
                    }
                if (!(kq * nq > 0)) return 1.0f;
                rq = nq / kq;
                lq = 4.0 * sqrt((double)key_gps / kq + (double)knot_gps / nq);
                if (!(fabs(rq - 1.0) > (lq > 0.02 ? lq : 0.02)) || !((rq - 1.0) * (plain - 1.0) > 0)) return 1.0f;
            }
        return (float)plain;
    }
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int i00, dx, dy;
            float ax, ay;
            z = (size_t)y * w + x;
            if ((conf && !(conf[z] > 0.5f)) ||
                !spkr__flow_bil_pos((float)x + u[z], (float)y + v[z], w, h, &i00, &dx, &dy, &ax, &ay))
                continue;
            key_al += key[z];
            knot_al += spkr__flow_bil(knot, i00, dx, dy, ax, ay);
        }
    if (!(key_al * knot_al > 0)) return 1.0f;
    aligned = knot_al / key_al;
    lim = 4.0 * sqrt((double)key_gps / key_al + (double)knot_gps / knot_al);
    if (lim < 0.02) lim = 0.02;
    if (fabs(plain - 1.0) > lim && fabs(aligned - 1.0) > lim && (plain - 1.0) * (aligned - 1.0) > 0)
        return (float)aligned;
    return 1.0f;
}

/* Residuals of the static test: |a(z) - b(z + flow)| in gray levels, b
   sampled bilinearly (section 5's sampler). */
static float spkr__static_residual(const float *a, const float *b, const float *u, const float *v, int w, int h, size_t z) {
    int i00, dx, dy, x = (int)(z % (size_t)w), y = (int)(z / (size_t)w);
    float ax, ay;
    spkr__flow_bil_pos((float)x + u[z], (float)y + v[z], w, h, &i00, &dx, &dy, &ax, &ay);
    return fabsf(a[z] - spkr__flow_bil(b, i00, dx, dy, ax, ay));
}

/* Pixels the flow between the first and the last coarse frame does not
   explain (spkr__static_unexplained counts them; spkr__static_threshold
   gives the bound): residuals above max(6 sigma, 2 q), with sigma = 1.4826 times the
   median residual (robust: in a scene that is mostly static, most residuals
   are noise) and q = one spike of the shorter coarse window in gray levels
   (the counts' quantisation: two frames of a static pixel can differ by one
   spike, and a median of 0 then says nothing). */
static float spkr__static_threshold(const float *a, const float *b, const float *u, const float *v, int w, int h,
                                    float q) {
    enum { BINS = 1024 };           /* histogram of residuals in steps of q/64, up to 16 q */
    size_t hist[BINS], z, n = (size_t)w * (size_t)h, seen = 0;
    float step = q / 64.0f, thr, median = 0.0f;
    int i;
    memset(hist, 0, sizeof(hist));
    for (z = 0; z < n; z++) {
        float r = spkr__static_residual(a, b, u, v, w, h, z) / step;
        hist[r < (float)(BINS - 1) ? (int)r : BINS - 1]++; /* NaN: the last bin */
    }
    for (i = 0; i < BINS; i++) {
        seen += hist[i];
        if (2 * seen >= n) { median = ((float)i + 0.5f) * step; break; }
    }
    thr = 6.0f * 1.4826f * median;
    return thr < 2.0f * q ? 2.0f * q : thr;
}
static size_t spkr__static_unexplained(const float *a, const float *b, const float *u, const float *v, int w, int h,
                                       float q) {
    float thr = spkr__static_threshold(a, b, u, v, w, h, q);
    size_t z, n = (size_t)w * (size_t)h, over = 0;
    for (z = 0; z < n; z++)
        if (!(spkr__static_residual(a, b, u, v, w, h, z) <= thr)) over++;
    return over;
}

/* f x f box means of a w x h image into (w/f) x (h/f) (the last w % f columns
   and h % f rows are left out): an anti-aliased reduction. */
static void spkr__box_reduce(const float *in, int w, int h, int f, float *out) {
    int ow = w / f, oh = h / f, x, y, i, j;
    float inv = 1.0f / (float)(f * f);
    (void)h;
    for (y = 0; y < oh; y++)
        for (x = 0; x < ow; x++) {
            float sum = 0.0f;
            for (j = 0; j < f; j++)
                for (i = 0; i < f; i++) sum += in[(size_t)(y * f + j) * w + (size_t)(x * f + i)];
            out[(size_t)y * ow + x] = sum * inv;
        }
}

/* One of the static test's two coarse frames, and its reduction. */
typedef struct spkr__static_frames_task {
    spkr__mahtf *m; const spkr__frames *f; int64_t k; int knot[2]; float *out[2];
} spkr__static_frames_task;
static void spkr__static_frames_run(void *ctx, int item, int worker) {
    spkr__static_frames_task *c = (spkr__static_frames_task *)ctx;
    spkr__mahtf *m = c->m;
    (void)worker;
    spkr__mahtf_coarse_gray(m, c->f, c->k, c->knot[item], c->out[item]);
    if (m->static_f > 1 && !m->d.flow_fn) spkr__box_reduce(c->out[item], m->width, m->height, m->static_f, m->static_plane[item]);
}

/* The verdict on a flow between the static test's two frames a, b (w x h):
   static when 98% of the pixels move less than lim px and 98% of them are
   explained by the flow. */
static int spkr__static_flow_verdict(const float *a, const float *b, const float *u, const float *v, int w, int h,
                                     float lim, float q) {
    size_t z, over = 0, n = (size_t)w * (size_t)h;
    for (z = 0; z < n; z++) {
        float m2 = u[z] * u[z] + v[z] * v[z];
        if (!(m2 <= lim * lim)) over++; /* NaN counts as moving */
    }
    return over <= n / 50 && spkr__static_unexplained(a, b, u, v, w, h, q) <= n / 50;
}

static spkr_result spkr__mahtf_key_reference(spkr__mahtf *m, const spkr__frames *f, int64_t k);

/* The options of the static test's flow: the frame's, with the TV-like
   prior everywhere unless flat_epsilon was set. The test marks the tiles
   that move, and the flat-region prior spreads an object's motion into its
   flat surroundings (`build/bench --regions`: 8 of 30 fast frames found a
   part small enough with it, 23 without). */
static spkr_flow_desc spkr__static_test_flow(const spkr__mahtf *m) {
    spkr_flow_desc fd = m->d.flow;
    if (fd.flat_epsilon == 0.0f) fd.flat_epsilon = -1.0f;
    return fd;
}

/* Item 0: the static test's flow at the reduced size (on its own workspace)
   and its verdict; item 1: the key's reference for the coarse motion, which
   reads and writes none of item 0's planes. */
typedef struct spkr__static_verdict_task {
    spkr__mahtf *m; const spkr__frames *f; int64_t k; float lim, q; int is_static; spkr_result r[2];
} spkr__static_verdict_task;
/* The static test's flow from a to b (reduced planes) into u, v, from zero. */
static spkr_result spkr__static_reduced_flow(spkr__mahtf *m, const float *a, const float *b, float *u, float *v) {
    size_t n = (size_t)m->static_w * (size_t)m->static_h;
    spkr_flow_desc fd = spkr__static_test_flow(m);
    fd.finest_level = -1;
    fd.use_initial = 1;
    memset(u, 0, n * sizeof(float));
    memset(v, 0, n * sizeof(float));
    return spkr_flow_ws(&m->ws_static, a, b, &fd, u, v, NULL);
}
static void spkr__static_verdict_run(void *ctx, int item, int worker) {
    spkr__static_verdict_task *c = (spkr__static_verdict_task *)ctx;
    spkr__mahtf *m = c->m;
    float *a = m->static_plane[0], *b = m->static_plane[1], *u = m->static_plane[2], *v = m->static_plane[3];
    (void)worker;
    if (item == 1) { c->r[1] = spkr__mahtf_key_reference(m, c->f, c->k); return; }
    c->r[0] = spkr__static_reduced_flow(m, a, b, u, v);
    c->is_static = c->r[0] == SPKR_OK && spkr__static_flow_verdict(a, b, u, v, m->static_w, m->static_h, c->lim, c->q);
}

/* Tiles of a moving frame where nothing moves, when its motion stays in
   part of the image (a small moving object on a still background): on the
   static test's two frames and flow (w x h, 1/fr of full resolution), a
   pixel moves when the flow moves it by lim px or more or does not explain
   it (spkr__static_threshold), or when the key's coarse frame (`key`, the
   same size) differs from both (by more than that threshold): an object too
   fast for the test's flow to see sits at the key where neither end frame
   has it, between its two ends (a 16 px square moving 2 px/poll, whose ends
   are 150 px apart in the quality preset's window: filter/fast_object_at_key).
   A SPKR__TILE-pixel tile (full resolution) moves when 2 of its pixels do
   (one alone is noise). The flow's smoothness
   prior spreads an object's motion over the still ground around it, where
   zero motion explains the two frames as well; so a pixel the flow moves
   but whose frames agree without motion (within the same threshold) does
   not count, and the tiles left are the object's path (the bench scene's
   64x64 object: 10752-14336 px of part instead of 21-37 thousand, so its
   part no longer passes half the frame; docs/mahtf.md, "Shortcuts"). That
   check trusts the threshold as a noise level, which it is only when most
   of the frame stands still (it comes from the median residual), and it
   sees less than the flow in dim or faint motion (one pixel's residual
   against the flow's evidence pooled over its neighbours); so the flow's
   tiles are kept when they are more than half of all tiles or the check
   leaves none. The moving tiles then make the moving parts: each run of
   them along a row of tiles is a rectangle, grown by one tile on each side
   (the margin the flow solved on it needs) and clipped to the frame, and
   two rectangles are one part (their bounding box) while their gap is
   under 2 SPKR__FLOW_MARGIN plus the reach, on both axes. The reach is the
   largest displacement the flow finds over the tested span: the tiles hold
   the motion's two ends over that span, so an object's two ends and the
   path between them make one part, and the flows of two parts are solved
   on rectangles that never overlap. More than SPKR__MAX_PARTS parts (or
   more than SPKR__MAX_RUNS runs) become their one bounding box. Returns 1
   when the parts, each grown by SPKR__FLOW_MARGIN (where its flows are
   solved), are together at most SPKR__PART_MAX_SHARE of the frame: then
   only the parts have coarse flows and are sampled along trajectories, the
   rest has zero motion (the LTF is the same everywhere). */
#define SPKR__TILE 16               /* px: tiles of the per-region static test */
#define SPKR__PART_MARGIN 1         /* tiles added on each side of the moving tiles */
#define SPKR__FLOW_MARGIN 16        /* px the flows are solved beyond the part (a flow is least sure at its edges) */
#define SPKR__PART_MAX_SHARE 0.5    /* larger parts: the frame moves everywhere (their key frames fill acc[2] at most) */
#define SPKR__MAX_RUNS 4096         /* runs of moving tiles merged pairwise (a bound on that work); more: one box */
/* Tiles [tx0, tx1] x [ty0, ty1] of a tw x th grid as a part in pixels: grown by SPKR__PART_MARGIN
   tiles, clipped, and to the frame's edge from the last tile (the pixels the reduction left out). */
static spkr__rect spkr__tiles_part(const spkr__mahtf *m, int tx0, int ty0, int tx1, int ty1, int tw, int th) {
    spkr__rect r;
    r.x0 = spkr__clampi((tx0 - SPKR__PART_MARGIN) * SPKR__TILE, 0, m->width);
    r.y0 = spkr__clampi((ty0 - SPKR__PART_MARGIN) * SPKR__TILE, 0, m->height);
    r.x1 = tx1 + 1 >= tw ? m->width : spkr__clampi((tx1 + 1 + SPKR__PART_MARGIN) * SPKR__TILE, 0, m->width);
    r.y1 = ty1 + 1 >= th ? m->height : spkr__clampi((ty1 + 1 + SPKR__PART_MARGIN) * SPKR__TILE, 0, m->height);
    return r;
}
/* Whether two parts are one: their gap is under g px on both axes (negative where they overlap). */
static int spkr__parts_close(const spkr__rect *a, const spkr__rect *b, int g) {
    int gx = a->x0 > b->x1 ? a->x0 - b->x1 : b->x0 - a->x1, gy = a->y0 > b->y1 ? a->y0 - b->y1 : b->y0 - a->y1;
    return gx < g && gy < g;
}
static void spkr__rect_grow_to(spkr__rect *a, const spkr__rect *b) { /* a becomes the bounding box of a and b */
    if (b->x0 < a->x0) a->x0 = b->x0;
    if (b->y0 < a->y0) a->y0 = b->y0;
    if (b->x1 > a->x1) a->x1 = b->x1;
    if (b->y1 > a->y1) a->y1 = b->y1;
}
/* rects[0] becomes the bounding box of rects[0..k) (k >= 1); returns 1, their number now. */
static int spkr__rects_one_box(spkr__rect *rects, int k) {
    int i;
    for (i = 1; i < k; i++) spkr__rect_grow_to(&rects[0], &rects[i]);
    return 1;
}
/* The parts of the tiles whose count is 2 (tw x th), into rects (room for max_runs >= 1); the
   number of parts (0: no moving tile). g: the gap under which two are one. */
static int spkr__tiles_parts(const spkr__mahtf *m, const uint8_t *count, int tw, int th, int g, spkr__rect *rects,
                             int max_runs) {
    int x, y, k = 0, i, j, merged;
    for (y = 0; y < th; y++)
        for (x = 0; x < tw; x++) {
            int x1 = x;
            if (count[(size_t)y * tw + x] < 2) continue;
            while (x1 + 1 < tw && count[(size_t)y * tw + x1 + 1] >= 2) x1++;
            if (k == max_runs) { /* past the bound: one box of them all, which every later run joins */
                k = spkr__rects_one_box(rects, k);
                g = m->width + m->height + 1; /* over any gap */
            }
            rects[k++] = spkr__tiles_part(m, x, y, x1, y, tw, th);
            x = x1;
        }
    do { /* merged pairwise until no two are close (a part that grew is checked again against all) */
        merged = 0;
        for (i = 0; i < k; i++)
            for (j = i + 1; j < k; j++)
                if (spkr__parts_close(&rects[i], &rects[j], g)) {
                    spkr__rect_grow_to(&rects[i], &rects[j]);
                    rects[j--] = rects[--k];
                    merged = 1;
                }
    } while (merged);
    if (k > SPKR__MAX_PARTS) k = spkr__rects_one_box(rects, k);
    for (i = 1; i < k; i++) { /* in order of x0 (disjoint parts: the gather's spans of a row follow it) */
        spkr__rect r = rects[i];
        for (j = i; j > 0 && rects[j - 1].x0 > r.x0; j--) rects[j] = rects[j - 1];
        rects[j] = r;
    }
    return k;
}
static int spkr__moving_part(spkr__mahtf *m, const float *a, const float *b, const float *key, const float *u,
                             const float *v, int w, int h, int fr, float lim, float q) {
    int t = SPKR__TILE / fr, tw = (w + t - 1) / t, th = (h + t - 1) / t, x, y, i, flow_tiles = 0, needed_tiles = 0, g;
    float thr = spkr__static_threshold(a, b, u, v, w, h, q), reach2 = 0.0f, reach;
    size_t tiles = (size_t)tw * (size_t)th, area = 0;
    uint8_t *count = m->decision, *needed = m->decision + tiles; /* free until the LTF: moving pixels per tile (capped) */
    spkr__rect *rects = (spkr__rect *)(void *)m->wsum[2]; /* free until the gather */
    size_t room = m->n * sizeof(float) / sizeof(spkr__rect); /* rects that plane holds */
    if (2 * tiles > m->n || room < 1) return 0;
    memset(count, 0, 2 * tiles);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t z = (size_t)y * w + x, tile = (size_t)(y / t) * tw + (size_t)(x / t);
            float m2 = u[z] * u[z] + v[z] * v[z];
            int unexplained = !(spkr__static_residual(a, b, u, v, w, h, z) <= thr), moved = !(m2 < lim * lim); /* NaN: moving */
            /* something at the key that neither end has (NaN: moving) */
            int at_key = !(fabsf(key[z] - a[z]) <= thr) && !(fabsf(key[z] - b[z]) <= thr);
            if ((moved || unexplained || at_key) && count[tile] < 2) count[tile]++;
            if (((moved && !(fabsf(a[z] - b[z]) <= thr)) || unexplained || at_key) && needed[tile] < 2) needed[tile]++;
            if (m2 > reach2) reach2 = m2; /* NaN: not larger */
        }
    for (i = 0; i < (int)tiles; i++) { flow_tiles += count[i] >= 2; needed_tiles += needed[i] >= 2; }
    /* most of the frame still: the tiles zero motion does not explain */
    if (2 * (size_t)flow_tiles <= tiles && needed_tiles > 0) count = needed;
    /* the gap under which two parts are one, px at full resolution (an infinite reach: one box) */
    reach = sqrtf(reach2) * (float)fr;
    g = 2 * SPKR__FLOW_MARGIN + (reach < (float)(m->width + m->height) ? (int)ceilf(reach) : m->width + m->height);
    m->nparts = spkr__tiles_parts(m, count, tw, th, g, rects, room < SPKR__MAX_RUNS ? (int)room : SPKR__MAX_RUNS);
    memset(m->decision, 0, 2 * tiles);
    if (m->nparts == 0) return 0; /* nothing moves in a tile of its own: moving everywhere (the global test said so) */
    for (i = 0; i < m->nparts; i++) {
        spkr__rect *f = &m->flow_rect[i];
        m->part[i] = rects[i];
        /* the flows are solved a tile further out: a flow is least sure near its image's edges */
        f->x0 = spkr__clampi(rects[i].x0 - SPKR__FLOW_MARGIN, 0, m->width);
        f->y0 = spkr__clampi(rects[i].y0 - SPKR__FLOW_MARGIN, 0, m->height);
        f->x1 = spkr__clampi(rects[i].x1 + SPKR__FLOW_MARGIN, 0, m->width);
        f->y1 = spkr__clampi(rects[i].y1 + SPKR__FLOW_MARGIN, 0, m->height);
        area += spkr__rect_area(f);
    }
    return (double)area <= SPKR__PART_MAX_SHARE * (double)m->n;
}

/* Static-scene shortcut: one flow between the first and the last knot's
   coarse frames gives the largest displacement over the whole window. The
   frames are first reduced to 1/4 resolution (box means: 1/16 of the pixels;
   less reduction for images under 192 px), where the flow is cheap and their
   noise is 4 times lower. Static when 98% of the pixels move less than
   static_threshold px over that span (the trajectories then stay within the
   interpolation blur) and 98% of them are explained by that flow (a small
   moving object can vanish from a coarse flow, never from the residual);
   every other flow is then skipped. But a frame with tiles that move
   (spkr__moving_part: small objects the 2% let pass) is not static: it
   moves in parts, or everywhere when they are too large or too many (their
   flow rectangles over half the frame, as in a small frame, or more than
   SPKR__MAX_PARTS far apart: such frames were averaged as still before,
   docs/mahtf.md "Shortcuts"). A flow provider gets the full frames. */
static spkr_result spkr__mahtf_is_static(spkr__mahtf *m, const spkr__frames *f, int64_t k, int klo, int khi, int *is_static) {
    float *a = m->acc[0], *b = m->acc[1], *u = m->wsum[0], *v = m->wsum[1]; /* free until the gather */
    int fr = m->d.flow_fn ? 1 : m->static_f, w = m->width, h = m->height, i;
    float lim = m->d.static_threshold / (float)fr; /* px at the size the flow is solved */
    size_t n = m->n;
    spkr_flow_desc fd = spkr__static_test_flow(m);
    spkr_result r;
    int64_t lo, hi, shorter = m->d.coarse_window, p0 = k + (int64_t)klo * m->T, p1 = k + (int64_t)khi * m->T;
    float q;
    for (i = 0; i < 2; i++) { /* the shorter of the two coarse windows (clipped at the stream's ends) */
        spkr__tfp_polls(f, i ? p1 : p0, m->d.coarse_window, &lo, &hi);
        if (hi - lo < shorter) shorter = hi - lo;
    }
    /* one spike of the shorter window in gray levels; a mean of fr^2 pixels quantises fr times finer */
    q = m->gs / (float)(shorter > 0 ? shorter : 1) / (float)fr;
    {   /* the two coarse frames (and their reductions) at once */
        spkr__static_frames_task task;
        task.m = m; task.f = f; task.k = k; task.knot[0] = klo; task.knot[1] = khi; task.out[0] = a; task.out[1] = b;
        spkr__pool_run(m->pool, 2, spkr__static_frames_run, &task);
    }
    m->stats->flows++;
    if (fr > 1) {
        spkr__static_verdict_task task;
        task.m = m; task.f = f; task.k = k; task.lim = lim; task.q = q;
        /* with a second worker, the key's pyramid (needed when the scene moves) is built meanwhile */
        spkr__pool_run(m->pool, m->pool->workers > 1 ? 2 : 1, spkr__static_verdict_run, &task);
        if (task.r[0] != SPKR_OK) return task.r[0];
        if (m->pool->workers > 1 && task.r[1] != SPKR_OK) return task.r[1];
        *is_static = task.is_static;
        a = m->static_plane[0]; b = m->static_plane[1]; u = m->static_plane[2]; v = m->static_plane[3];
        w = m->static_w; h = m->static_h;
    } else {
        memset(u, 0, n * sizeof(float));
        memset(v, 0, n * sizeof(float));
        r = spkr__mahtf_flow(m, 0, &fd, p0, p1, a, b, u, v, NULL, 0);
        if (r != SPKR_OK) return r;
        *is_static = spkr__static_flow_verdict(a, b, u, v, w, h, lim, q);
    }
    if (!*is_static && !m->d.flow_fn && m->d.light_match > 0) {
        /* the light of the two frames differs (a lamp's flicker reads as motion): b at a's light, the
           flow solved again, in the first flow slot's planes (free until the coarse motion); static
           then, the test goes on with them and the frame keeps fitted weights (spkr__mahtf_ltf);
           otherwise it goes on as it was */
        float ga = spkr__coarse_gps(m, klo) / (float)(fr * fr), gb = spkr__coarse_gps(m, khi) / (float)(fr * fr);
        float *lb = m->slot[0][0], *lu = m->slot[0][1], *lv = m->slot[0][2], g = 1.0f, step;
        const float *tb = b; /* the frame the next ratio reads */
        size_t z, nw = (size_t)w * (size_t)h;
        int pass;
        for (pass = 0; pass < 2; pass++) { /* at most twice, as a knot's (spkr__motion_task_run) */
            step = spkr__light_ratio(a, tb, NULL, NULL, NULL, w, h, ga, gb / g);
            if (step == 1.0f) break;
            g *= step;
            for (z = 0; z < nw; z++) lb[z] = b[z] / g;
            m->stats->flows++;
            m->stats->light_matched++;
            if (fr > 1) r = spkr__static_reduced_flow(m, a, lb, lu, lv);
            else {
                memset(lu, 0, n * sizeof(float));
                memset(lv, 0, n * sizeof(float));
                r = spkr__mahtf_flow(m, 0, &fd, p0, p1, a, lb, lu, lv, NULL, 0);
            }
            if (r != SPKR_OK) return r;
            if (spkr__static_flow_verdict(a, lb, lu, lv, w, h, lim, q)) {
                m->static_lit = 1;
                *is_static = 1;
                b = lb; u = lu; v = lv;
                break;
            }
            tb = lb;
        }
    }
    /* the same frames and flow (w x h), and the key's coarse frame, tell whether the motion stays
       in part of the frame */
    m->partial = 0;
    m->nparts = 0;
    if (!m->d.flow_fn && m->d.static_regions > 0) {
        float *key;
        if (fr > 1) { /* the key's coarse frame (a second worker built it meanwhile), reduced into acc[0], free
                         once the test's frames are */
            if (!m->key_ready) spkr__mahtf_coarse_gray(m, f, k, 0, m->key_gray);
            spkr__box_reduce(m->key_gray, m->width, m->height, fr, m->acc[0]);
            key = m->acc[0];
        } else { /* at full size key_gray is u here; acc[2] is free until the coarse motion */
            spkr__mahtf_coarse_gray(m, f, k, 0, m->acc[2]);
            key = m->acc[2];
        }
        if (m->static_lit) { /* the key at a's light too (a still scene: the plain ratio is the light's) */
            double sa = 0.0, sk = 0.0;
            size_t z, nw = (size_t)w * (size_t)h;
            for (z = 0; z < nw; z++) { sa += a[z]; sk += key[z]; }
            if (sk > 0.0) for (z = 0; z < nw; z++) key[z] = (float)(key[z] * (sa / sk));
        }
        m->partial = spkr__moving_part(m, a, b, key, u, v, w, h, fr, lim, q);
        /* moving tiles, in parts too large to move alone (or too many): the frame moves everywhere,
           whatever the global test said (small objects the 2% let pass, in a small frame or many of
           them); in part: a small moving object the 2% let pass */
        if (m->nparts > 0) *is_static = 0;
    }
    if (m->static_lit && !*is_static) { /* moving tiles under a changing light: it moves everywhere (the
                                            parts' flows do not match the light; the knots' do) */
        m->static_lit = 0;
        m->partial = m->nparts = 0;
    }
    return SPKR_OK;
}

/* Coarse motion: the flow from the key's coarse frame to each knot's, on
   the two sides of the key (one flow slot each). Knot i >= 2 starts from a
   constant-velocity extrapolation of knot i - 1 on its side. */
typedef struct spkr__motion_task {
    spkr__mahtf *m; const spkr__frames *f; int64_t k; int klo, khi; spkr_result r[2];
} spkr__motion_task;
/* A w x h plane's part [x0, x0 + pw) x [y0, y0 + ph) into `part` (pw x ph), times s; in
   place (part == full) too, as every row moves to an earlier place. */
static void spkr__part_copy(const float *full, int w, int x0, int y0, int pw, int ph, float s, float *part) {
    int y, x;
    for (y = 0; y < ph; y++) {
        const float *src = full + (size_t)(y0 + y) * w + x0;
        float *dst = part + (size_t)y * pw;
        if (s == 1.0f) memmove(dst, src, (size_t)pw * sizeof(float));
        else for (x = 0; x < pw; x++) dst[x] = src[x] * s;
    }
}
/* Part p of the full w x h plane `full` from `flow` (the pw-wide plane of its
   flow rectangle). */
static void spkr__part_paste(const float *flow, int pw, const spkr__mahtf *m, int p, float *full) {
    const spkr__rect *r = &m->part[p], *f = &m->flow_rect[p];
    int y;
    for (y = r->y0; y < r->y1; y++)
        memcpy(full + (size_t)y * m->width + r->x0, flow + (size_t)(y - f->y0) * pw + (r->x0 - f->x0),
               (size_t)(r->x1 - r->x0) * sizeof(float));
}
/* Where part p's key frame starts in acc[2]: the parts' flow rectangles, packed in order. */
static size_t spkr__part_key_at(const spkr__mahtf *m, int p) {
    size_t at = 0;
    int i;
    for (i = 0; i < p; i++) at += spkr__rect_area(&m->flow_rect[i]);
    return at;
}
/* The options of a flow on a pw x ph part: the whole frame's, its finest
   level fixed (m->part_fd), and the pyramid the part's own size allows (the
   automatic rule), never deeper than the whole frame's nor shallower than
   its finest level. As deep as the whole frame's, the coarse levels of a
   small part are a few pixels that its borders dominate (a 10 px object in
   a corner of 400x250: 3.2 dB lost); down to 8 px instead of 16, an object
   entering at the first poll lost 2.9 dB (docs/mahtf.md, "Shortcuts"). */
static spkr_flow_desc spkr__part_flow_desc(const spkr__mahtf *m, int pw, int ph) {
    spkr_flow_desc fd = m->part_fd;
    fd.levels = spkr__flow_auto_levels_of(pw, ph);
    if (fd.levels > m->part_levels) fd.levels = m->part_levels;
    if (fd.levels < m->part_finest + 1) fd.levels = m->part_finest + 1;
    return fd;
}
/* The flow of knot j (side `item`) of a partly static frame on its moving
   part p only: solved on the part's flow rectangle (the part and a tile
   around it; the key's cut into acc[2] by spkr__mahtf_coarse_motion, the
   knot's coarse frame `gray` cut here), warm-started from the previous knot
   on this side (prev, times s; NULL: none), in the flow slot's scratch
   planes (dead until the refinement); then pasted into the knot's planes,
   which hold zero motion and full confidence outside the parts. */
static spkr_result spkr__motion_part(spkr__mahtf *m, int item, int j, int p, const float *gray, const float *prev_u,
                                     const float *prev_v, float s) {
    const spkr__rect *f = &m->flow_rect[p];
    int w = m->width, pw = f->x1 - f->x0, ph = f->y1 - f->y0, slot = item % m->flow_slots;
    float *pg = m->slot[slot][0], *pu = m->slot[slot][1], *pv = m->slot[slot][2], *pc = m->slot[slot][3];
    spkr_flow_workspace *ws = &m->ws[slot];
    spkr_flow_desc fd = spkr__part_flow_desc(m, pw, ph);
    spkr_result r;
    if (prev_u) {
        spkr__part_copy(prev_u, w, f->x0, f->y0, pw, ph, s, pu);
        spkr__part_copy(prev_v, w, f->x0, f->y0, pw, ph, s, pv);
    } else {
        memset(pu, 0, (size_t)pw * ph * sizeof(float));
        memset(pv, 0, (size_t)pw * ph * sizeof(float));
    }
    spkr__part_copy(gray, w, f->x0, f->y0, pw, ph, 1.0f, pg);
    spkr__flow_ws_resize(ws, pw, ph);
    if ((r = spkr_flow_ws(ws, m->acc[2] + spkr__part_key_at(m, p), pg, &fd, pu, pv, pc)) != SPKR_OK) return r;
    spkr__part_paste(pu, pw, m, p, m->ku[j + m->kr]);
    spkr__part_paste(pv, pw, m, p, m->kv[j + m->kr]);
    spkr__part_paste(pc, pw, m, p, m->kc[j + m->kr]);
    return SPKR_OK;
}
static void spkr__motion_task_run(void *ctx, int item, int worker) {
    spkr__motion_task *c = (spkr__motion_task *)ctx;
    spkr__mahtf *m = c->m;
    int sgn = item == 0 ? -1 : 1, slot = item % m->flow_slots, i, last = sgn < 0 ? -c->klo : c->khi, pass;
    size_t n = m->n, z;
    float *gray = m->acc[item]; /* free until the gather */
    (void)worker;
    c->r[item] = SPKR_OK;
    for (i = 1; i <= last && c->r[item] == SPKR_OK; i++) {
        int j = sgn * i;
        float *u = m->ku[j + m->kr], *v = m->kv[j + m->kr];
        if (m->partial) { /* its moving parts only: zero motion and full confidence elsewhere */
            const float *pu = i == 1 ? NULL : m->ku[j - sgn + m->kr], *pv = i == 1 ? NULL : m->kv[j - sgn + m->kr];
            int p;
            memset(u, 0, n * sizeof(float));
            memset(v, 0, n * sizeof(float));
            for (z = 0; z < n; z++) m->kc[j + m->kr][z] = 1.0f;
            spkr__mahtf_coarse_gray(m, c->f, c->k, j, gray);
            for (p = 0; p < m->nparts && c->r[item] == SPKR_OK; p++)
                c->r[item] = spkr__motion_part(m, item, j, p, gray, pu, pv, i == 1 ? 1.0f : (float)i / (float)(i - 1));
            continue;
        }
        spkr__mahtf_coarse_gray(m, c->f, c->k, j, gray);
        for (pass = 0;; pass++) { /* solved again (at most twice) while the knot's light differs from the key's */
            float g;
            if (i == 1) { /* no motion known yet */
                memset(u, 0, n * sizeof(float));
                memset(v, 0, n * sizeof(float));
            } else { /* the previous knot on this side, scaled to this one */
                const float *pu = m->ku[j - sgn + m->kr], *pv = m->kv[j - sgn + m->kr];
                float s = (float)i / (float)(i - 1);
                for (z = 0; z < n; z++) { u[z] = pu[z] * s; v[z] = pv[z] * s; }
            }
            c->r[item] = spkr__mahtf_flow(m, slot, &m->d.flow, c->k, c->k + (int64_t)j * m->T, m->key_gray, gray, u, v,
                                          m->kc[j + m->kr], 1);
            if (c->r[item] != SPKR_OK || pass == 2 || m->d.flow_fn || m->d.light_match < 0) break;
            g = spkr__light_ratio(m->key_gray, gray, u, v, m->kc[j + m->kr], m->width, m->height, spkr__coarse_gps(m, 0),
                                  spkr__coarse_gps(m, j));
            if (g == 1.0f) break;
            for (z = 0; z < n; z++) gray[z] /= g; /* the knot at the key's light */
            m->light[j + m->kr] *= g;
            m->light_matched[item]++;
        }
    }
}
/* The key's coarse frame and, for the built-in flow, its pyramid, built once
   in slot 0 and lent to the other slot. */
static spkr_result spkr__mahtf_key_reference(spkr__mahtf *m, const spkr__frames *f, int64_t k) {
    int i;
    spkr__mahtf_coarse_gray(m, f, k, 0, m->key_gray); /* each side then moves its own knots' counts */
    if (!m->d.flow_fn) {
        spkr_flow_desc fd = m->d.flow;
        spkr_result r;
        fd.use_initial = 1;
        if ((r = spkr_flow_set_reference(&m->ws[0], m->key_gray, &fd)) != SPKR_OK) return r;
        for (i = 1; i < m->flow_slots; i++) spkr__flow_borrow_reference(&m->ws[i], &m->ws[0]);
    }
    m->key_ready = 1;
    return SPKR_OK;
}
static spkr_result spkr__mahtf_coarse_motion(spkr__mahtf *m, const spkr__frames *f, int64_t k, int klo, int khi) {
    spkr__motion_task task;
    spkr_result r;
    int t;
    for (t = 0; t < SPKR__MAHTF_MAX_TAPS; t++) m->light[t] = 1.0f; /* until a knot's flow matches it */
    task.m = m;
    task.f = f;
    task.k = k;
    task.klo = klo;
    task.khi = khi;
    m->stats->flows += khi - klo;
    if (m->partial) { /* the key's parts (its pyramid, if built meanwhile, is not needed) */
        spkr__flow_params p;
        size_t moving = 0;
        int i;
        if (!m->key_ready) spkr__mahtf_coarse_gray(m, f, k, 0, m->key_gray);
        for (i = 0; i < m->nparts; i++) {
            const spkr__rect *fr = &m->flow_rect[i];
            spkr__part_copy(m->key_gray, m->width, fr->x0, fr->y0, fr->x1 - fr->x0, fr->y1 - fr->y0, 1.0f,
                            m->acc[2] + spkr__part_key_at(m, i));
            moving += spkr__rect_area(&m->part[i]);
        }
        /* the levels and the finest level the whole frame's flow would solve (the workspaces are sized for it) */
        m->part_fd = m->d.flow;
        m->part_fd.use_initial = 1;
        for (i = 0; i < m->flow_slots; i++) spkr__flow_ws_resize(&m->ws[i], m->width, m->height);
        if ((r = spkr__flow_resolve(m->ws[0].impl, &m->part_fd, &p)) != SPKR_OK) return r;
        m->part_fd.finest_level = p.finest == 0 ? -1 : p.finest;
        m->part_levels = p.levels;
        m->part_finest = p.finest;
        spkr__pool_run(m->pool, 2, spkr__motion_task_run, &task);
        for (i = 0; i < m->flow_slots; i++) spkr__flow_ws_resize(&m->ws[i], m->width, m->height);
        m->key_ready = 0; /* the pyramid in slot 0 (if any) was cut */
        m->stats->pixels_static = (int)(m->n - moving);
        m->stats->moving_parts = m->nparts;
        return task.r[0] != SPKR_OK ? task.r[0] : task.r[1];
    }
    if (!m->key_ready && (r = spkr__mahtf_key_reference(m, f, k)) != SPKR_OK) return r;
    m->light_matched[0] = m->light_matched[1] = 0;
    spkr__pool_run(m->pool, 2, spkr__motion_task_run, &task);
    m->stats->light_matched += m->light_matched[0] + m->light_matched[1]; /* after the static test's */
    m->stats->flows += m->light_matched[0] + m->light_matched[1];
    return task.r[0] != SPKR_OK ? task.r[0] : task.r[1];
}

/* --- step 3: short-term filtering along the trajectories ---------------- */

/* Catmull-Rom (a = -0.5) weights of the 4 taps around fraction t. */
static void spkr__cubic_weights(float t, float *wt) {
    wt[0] = ((-0.5f * t + 1.0f) * t - 0.5f) * t;
    wt[1] = (1.5f * t - 2.5f) * t * t + 1.0f;
    wt[2] = ((-1.5f * t + 2.0f) * t + 0.5f) * t;
    wt[3] = (0.5f * t - 0.5f) * t * t;
}

/* A preliminary frame: codes of a ring slot and their rates. */
#define SPKR__PRELIM(pf, i) ((pf)->rate[(pf)->c8 ? (pf)->c8[i] : (pf)->c16[i]])

/* Bilinear sample at (x, y), coordinates clamped to the image. */
static float spkr__prelim_bilinear(const spkr__prelim_frame *pf, int w, int h, float x, float y) {
    int x0, y0, x1, y1;
    float fx, fy;
    size_t r0, r1;
    x = x < 0.0f ? 0.0f : (x > (float)(w - 1) ? (float)(w - 1) : x);
    y = y < 0.0f ? 0.0f : (y > (float)(h - 1) ? (float)(h - 1) : y);
    x0 = (int)x; y0 = (int)y;
    fx = x - (float)x0; fy = y - (float)y0;
    x1 = x0 + 1 < w ? x0 + 1 : x0;
    y1 = y0 + 1 < h ? y0 + 1 : y0;
    r0 = (size_t)y0 * w; r1 = (size_t)y1 * w;
    return (SPKR__PRELIM(pf, r0 + x0) * (1.0f - fx) + SPKR__PRELIM(pf, r0 + x1) * fx) * (1.0f - fy) +
           (SPKR__PRELIM(pf, r1 + x0) * (1.0f - fx) + SPKR__PRELIM(pf, r1 + x1) * fx) * fy;
}
/* Catmull-Rom bicubic sample, indices clamped to the image. */
static float spkr__prelim_bicubic(const spkr__prelim_frame *pf, int w, int h, float x, float y) {
    int x0, y0, i, j;
    float fx, fy, wx[4], wy[4], s = 0.0f;
    x = x < 0.0f ? 0.0f : (x > (float)(w - 1) ? (float)(w - 1) : x);
    y = y < 0.0f ? 0.0f : (y > (float)(h - 1) ? (float)(h - 1) : y);
    x0 = (int)x; y0 = (int)y;
    fx = x - (float)x0; fy = y - (float)y0;
    spkr__cubic_weights(fx, wx);
    spkr__cubic_weights(fy, wy);
    for (j = 0; j < 4; j++) {
        size_t row = (size_t)spkr__clampi(y0 - 1 + j, 0, h - 1) * w;
        float rs = 0.0f;
        for (i = 0; i < 4; i++) rs += wx[i] * SPKR__PRELIM(pf, row + (size_t)spkr__clampi(x0 - 1 + i, 0, w - 1));
        s += wy[j] * rs;
    }
    return s;
}

enum { SPKR__SPAN_MOVING, SPKR__SPAN_STILL }; /* spans of a row of the gather */
/* The moving spans of row y of a partly static frame, [b[i], e[i]) in order of x (the parts
   are disjoint and in order of x0); their number. */
static int spkr__part_spans(const spkr__mahtf *m, int y, int *b, int *e) {
    int p, n = 0;
    for (p = 0; p < m->nparts; p++)
        if (y >= m->part[p].y0 && y < m->part[p].y1) { b[n] = m->part[p].x0; e[n++] = m->part[p].x1; }
    return n;
}
#define SPKR__MAX_SPANS (2 * SPKR__MAX_PARTS + 1)
/* Row y of a partly static frame as spans [b[i], e[i]) of kind[i] (SPKR__SPAN_*) covering
   [0, w) in order: still up to each moving span, then still to the row's end; their number. */
static int spkr__row_spans(const spkr__mahtf *m, int y, int *b, int *e, int *kind) {
    int mb[SPKR__MAX_PARTS], me[SPKR__MAX_PARTS], nm = spkr__part_spans(m, y, mb, me), k, at = 0, n = 0;
    for (k = 0; k <= nm; k++) {
        int still_end = k < nm ? mb[k] : m->width;
        if (still_end > at) { b[n] = at; e[n] = still_end; kind[n++] = SPKR__SPAN_STILL; }
        if (k < nm) { b[n] = mb[k]; e[n] = me[k]; kind[n++] = SPKR__SPAN_MOVING; at = me[k]; }
    }
    return n;
}
typedef struct spkr__gather_task {
    spkr__mahtf *m;
    int npolls, ilo, ihi, bands;
    const spkr__gather_poll *polls;
} spkr__gather_task;

/* SSE2: four samples at once when all four fall in the sampler's interior
   (bilinear: [0, w-1) x [0, h-1); bicubic: [1, w-2) x [1, h-2), where no
   index needs a clamp); else those four go through the scalar code. Each
   lane does the scalar code's IEEE operations in the same order (no fused
   multiply-add), so the result is the same bit for bit. The codes are read
   lane by lane (SSE2 has no gather). SPKR_NO_SIMD turns it off. */
#if defined(__SSE2__) && !defined(SPKR_NO_SIMD)
#include <emmintrin.h>
/* Catmull-Rom weights of 4 fractions at once: spkr__cubic_weights's operations. */
#define SPKR__CUBIC_WEIGHTS4(t, wt)                                                                                        \
    {                                                                                                                      \
        const __m128 c05 = _mm_set1_ps(0.5f), c15 = _mm_set1_ps(1.5f), c1 = _mm_set1_ps(1.0f);                             \
        wt[0] = _mm_mul_ps(_mm_sub_ps(_mm_mul_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(-0.5f), t), c1), t), c05), t);          \
        wt[1] = _mm_add_ps(_mm_mul_ps(_mm_mul_ps(_mm_sub_ps(_mm_mul_ps(c15, t), _mm_set1_ps(2.5f)), t), t), c1);           \
        wt[2] = _mm_mul_ps(_mm_add_ps(_mm_mul_ps(_mm_add_ps(_mm_mul_ps(_mm_set1_ps(-1.5f), t), _mm_set1_ps(2.0f)), t),     \
                                      c05), t);                                                                            \
        wt[3] = _mm_mul_ps(_mm_mul_ps(_mm_sub_ps(_mm_mul_ps(c05, t), c05), t), t);                                         \
    }
/* The rates at offset d from the four lanes' pixels o[0..3], built in a
   register (four values stored one by one and loaded as a vector would
   wait for the stores to reach the cache). */
#define SPKR__RATES4(CODE, o, d)                                                                                           \
    _mm_setr_ps(rate[CODE((o)[0] + (d))], rate[CODE((o)[1] + (d))], rate[CODE((o)[2] + (d))], rate[CODE((o)[3] + (d))])
#define SPKR__GATHER_SIMD(CODE, BICUBIC, NT)                                                                               \
    {                                                                                                                      \
        const __m128 v_frac = _mm_set1_ps(frac), v_fy0 = _mm_set1_ps(fy0), v_lo = _mm_set1_ps(BICUBIC ? 1.0f : 0.0f);      \
        const __m128 v_wl = _mm_set1_ps(BICUBIC ? wl2 : wl), v_hl = _mm_set1_ps(BICUBIC ? hl2 : hl);                       \
        const __m128 v_one = _mm_set1_ps(1.0f), v_w0 = _mm_set1_ps(w0), v_w1 = _mm_set1_ps(w1);                            \
        __m128 v_x = _mm_add_ps(_mm_set_ps(3.0f, 2.0f, 1.0f, 0.0f), _mm_set1_ps((float)x));                                \
        for (; x + 4 <= xe; x += 4, v_x = _mm_add_ps(v_x, _mm_set1_ps(4.0f))) {                                            \
            __m128 ua4 = _mm_loadu_ps(ua + x), va4 = _mm_loadu_ps(va + x);                                                 \
            __m128 vpx = _mm_add_ps(_mm_add_ps(v_x, ua4), _mm_mul_ps(v_frac, _mm_sub_ps(_mm_loadu_ps(ub + x), ua4)));      \
            __m128 vpy = _mm_add_ps(_mm_add_ps(v_fy0, va4), _mm_mul_ps(v_frac, _mm_sub_ps(_mm_loadu_ps(vb + x), va4)));    \
            __m128 inside = _mm_and_ps(_mm_and_ps(_mm_cmpge_ps(vpx, v_lo), _mm_cmpge_ps(vpy, v_lo)),                       \
                                       _mm_and_ps(_mm_cmplt_ps(vpx, v_wl), _mm_cmplt_ps(vpy, v_hl)));                      \
            __m128i vxi, vyi;                                                                                              \
            __m128 vfx, vfy, vsv;                                                                                          \
            int ix[4], iy[4], j, l;                                                                                        \
            if (_mm_movemask_ps(inside) != 15) { /* a lane needs the clamped or the skip path */                           \
                int x_end = x + 4;                                                                                         \
                for (; x < x_end; x++) SPKR__GATHER_PIXEL(CODE, BICUBIC, NT)                                               \
                x -= 4;                                                                                                    \
                continue;                                                                                                  \
            }                                                                                                              \
            vxi = _mm_cvttps_epi32(vpx);                                                                                   \
            vyi = _mm_cvttps_epi32(vpy);                                                                                   \
            vfx = _mm_sub_ps(vpx, _mm_cvtepi32_ps(vxi));                                                                   \
            vfy = _mm_sub_ps(vpy, _mm_cvtepi32_ps(vyi));                                                                   \
            _mm_storeu_si128((__m128i *)ix, vxi);                                                                          \
            _mm_storeu_si128((__m128i *)iy, vyi);                                                                          \
            if (!BICUBIC) {                                                                                                \
                size_t o[4];                                                                                               \
                __m128 gx = _mm_sub_ps(v_one, vfx), gy = _mm_sub_ps(v_one, vfy), top, bottom;                              \
                for (j = 0; j < 4; j++) o[j] = (size_t)iy[j] * w + (size_t)ix[j];                                          \
                top = _mm_add_ps(_mm_mul_ps(SPKR__RATES4(CODE, o, 0), gx), _mm_mul_ps(SPKR__RATES4(CODE, o, 1), vfx));     \
                bottom = _mm_add_ps(_mm_mul_ps(SPKR__RATES4(CODE, o, (size_t)w), gx),                                      \
                                    _mm_mul_ps(SPKR__RATES4(CODE, o, (size_t)w + 1), vfx));                                \
                vsv = _mm_add_ps(_mm_mul_ps(top, gy), _mm_mul_ps(bottom, vfy));                                            \
            } else { /* spkr__prelim_bicubic: rows of 4 taps from 0, then the rows from 0 */                               \
                size_t o[4];                                                                                               \
                __m128 wx[4], wy[4];                                                                                       \
                SPKR__CUBIC_WEIGHTS4(vfx, wx)                                                                              \
                SPKR__CUBIC_WEIGHTS4(vfy, wy)                                                                              \
                for (l = 0; l < 4; l++) o[l] = (size_t)(iy[l] - 1) * w + (size_t)(ix[l] - 1);                              \
                vsv = _mm_setzero_ps();                                                                                    \
                for (j = 0; j < 4; j++) {                                                                                  \
                    size_t at = (size_t)j * w;                                                                             \
                    __m128 rsum = _mm_add_ps(_mm_setzero_ps(), _mm_mul_ps(wx[0], SPKR__RATES4(CODE, o, at)));              \
                    rsum = _mm_add_ps(rsum, _mm_mul_ps(wx[1], SPKR__RATES4(CODE, o, at + 1)));                             \
                    rsum = _mm_add_ps(rsum, _mm_mul_ps(wx[2], SPKR__RATES4(CODE, o, at + 2)));                             \
                    rsum = _mm_add_ps(rsum, _mm_mul_ps(wx[3], SPKR__RATES4(CODE, o, at + 3)));                             \
                    vsv = _mm_add_ps(vsv, _mm_mul_ps(wy[j], rsum));                                                        \
                }                                                                                                          \
            }                                                                                                              \
            _mm_storeu_ps(a0 + x, _mm_add_ps(_mm_loadu_ps(a0 + x), _mm_mul_ps(v_w0, vsv)));                                \
            _mm_storeu_ps(s0 + x, _mm_add_ps(_mm_loadu_ps(s0 + x), v_w0));                                                 \
            if (NT == 2) {                                                                                                 \
                _mm_storeu_ps(a1 + x, _mm_add_ps(_mm_loadu_ps(a1 + x), _mm_mul_ps(v_w1, vsv)));                            \
                _mm_storeu_ps(s1 + x, _mm_add_ps(_mm_loadu_ps(s1 + x), v_w1));                                             \
            }                                                                                                              \
        }                                                                                                                  \
    }
/* The still gather (below) four pixels at once: the same products and sums per lane. */
#define SPKR__GATHER_STILL_SIMD(CODE, NT)                                                                                  \
    {                                                                                                                      \
        const __m128 v_w0 = _mm_set1_ps(w0), v_w1 = _mm_set1_ps(w1);                                                       \
        for (; x + 4 <= xe; x += 4) {                                                                                      \
            __m128 sv = _mm_setr_ps(rate[CODE(row + x)], rate[CODE(row + x + 1)], rate[CODE(row + x + 2)],                \
                                    rate[CODE(row + x + 3)]);                                                              \
            _mm_storeu_ps(a0 + x, _mm_add_ps(_mm_loadu_ps(a0 + x), _mm_mul_ps(v_w0, sv)));                                 \
            if (NT == 2) _mm_storeu_ps(a1 + x, _mm_add_ps(_mm_loadu_ps(a1 + x), _mm_mul_ps(v_w1, sv)));                    \
        }                                                                                                                  \
    }
#else
#define SPKR__GATHER_SIMD(CODE, BICUBIC, NT) {}
#define SPKR__GATHER_STILL_SIMD(CODE, NT) {}
#endif

/* Rows of one band: every sample of every poll along the trajectory of each
   key pixel, in poll order (so each pixel sums in the same order whatever
   the bands), accumulated per tap; then A_i = acc_i / wsum_i. A sample whose
   position falls more than half a pixel outside the image is skipped. */
static void spkr__gather_band(void *ctx, int item, int worker) {
    spkr__gather_task *c = (spkr__gather_task *)ctx;
    spkr__mahtf *m = c->m;
    int w = m->width, h = m->height, y0, y1, y, x, q, ti, i;
    /* no motion: every sample is at a pixel centre, where bicubic and bilinear weights are
       (0, 1, 0, 0) and (1, 0): the same value exactly, so the cheaper sampler */
    const int bicubic = m->d.interp == SPKR_INTERP_BICUBIC && !m->still;
    const int still = m->still && SPKR__SHORTCUT(1);                    /* the still path below */
    const int partial = !m->still && m->partial && SPKR__SHORTCUT(1); /* still spans outside the part */
    const float wl = (float)(w - 1), hl = (float)(h - 1); /* below these, x0 + 1 and y0 + 1 are inside */
    const float wl2 = (float)(w - 2), hl2 = (float)(h - 2); /* below these (and from 1), x0 - 1 .. x0 + 2 are inside */
    (void)worker;
    spkr__band(item, c->bands, h, &y0, &y1);
    for (i = c->ilo; i <= c->ihi; i++) {
        memset(m->acc[i + m->kr] + (size_t)y0 * w, 0, (size_t)(y1 - y0) * w * sizeof(float));
        if (!still) memset(m->wsum[i + m->kr] + (size_t)y0 * w, 0, (size_t)(y1 - y0) * w * sizeof(float));
    }
    for (y = y0; y < y1; y++) {
        size_t row = (size_t)y * w;
        const float fy0 = (float)y, xmax = (float)w - 0.5f, ymax = (float)h - 0.5f;
        /* the row's spans: still or sampled along the trajectories (a partly static frame's
           part, spkr__moving_part: outside it every knot is exactly zero) */
        int span_b[SPKR__MAX_SPANS], span_e[SPKR__MAX_SPANS], span_kind[SPKR__MAX_SPANS], nspans = 0, sp, xb, xe;
        if (still) {
            span_b[0] = 0; span_e[0] = w; span_kind[0] = SPKR__SPAN_STILL; nspans = 1;
        } else if (!partial) {
            span_b[0] = 0; span_e[0] = w; span_kind[0] = SPKR__SPAN_MOVING; nspans = 1;
        } else {
            nspans = spkr__row_spans(m, y, span_b, span_e, span_kind);
        }
        for (q = 0; q < c->npolls; q++) {
            const spkr__gather_poll *gp = &c->polls[q];
            const spkr__prelim_frame *pf = &gp->pf;
            const float *zero = m->zero_row, *rate = pf->rate;
            const float *ua = gp->ua ? gp->ua + row : zero, *ub = gp->ub ? gp->ub + row : zero;
            const float *va = gp->va ? gp->va + row : zero, *vb = gp->vb ? gp->vb + row : zero;
            const uint8_t *c8 = pf->c8;
            const uint16_t *c16 = pf->c16;
            const float frac = gp->frac, w0 = gp->w[0], w1 = gp->ntaps > 1 ? gp->w[1] : 0.0f;
            float *a0 = m->acc[gp->tap[0]] + row, *s0 = m->wsum[gp->tap[0]] + row;
            float *a1 = gp->ntaps > 1 ? m->acc[gp->tap[1]] + row : a0, *s1 = gp->ntaps > 1 ? m->wsum[gp->tap[1]] + row : s0;
            const int nt = gp->ntaps;
            /* One instance per code width, sampler and tap count (most polls feed one or two taps),
               so the inner loop has no branch on them. A sample more than half a pixel outside the
               image is skipped (the trajectory left the sensor); inside [0, w-1) x [0, h-1) bilinear
               sampling, inside [1, w-2) x [1, h-2) bicubic sampling needs no clamp (the same
               arithmetic as spkr__prelim_bilinear / spkr__prelim_bicubic, so the same bits). */
#define SPKR__GATHER_PIXEL(CODE, BICUBIC, NT)                                                                              \
            {                                                                                                              \
                float px = (float)x + ua[x] + frac * (ub[x] - ua[x]);                                                      \
                float py = fy0 + va[x] + frac * (vb[x] - va[x]);                                                           \
                float sv = 0.0f;                                                                                           \
                int have = 1;                                                                                              \
                if (!BICUBIC && px >= 0.0f && py >= 0.0f && px < wl && py < hl) {                                          \
                    int xi = (int)px, yi = (int)py;                                                                        \
                    float fx = px - (float)xi, fy = py - (float)yi;                                                        \
                    size_t r0 = (size_t)yi * w + xi, r1 = r0 + w;                                                          \
                    sv = (rate[CODE(r0)] * (1.0f - fx) + rate[CODE(r0 + 1)] * fx) * (1.0f - fy) +                          \
                         (rate[CODE(r1)] * (1.0f - fx) + rate[CODE(r1 + 1)] * fx) * fy;                                    \
                } else if (BICUBIC && px >= 1.0f && py >= 1.0f && px < wl2 && py < hl2) {                                  \
                    int xi = (int)px, yi = (int)py, jr;                                                                    \
                    float cwx[4], cwy[4];                                                                                  \
                    size_t r0 = (size_t)(yi - 1) * w + (size_t)(xi - 1);                                                   \
                    spkr__cubic_weights(px - (float)xi, cwx);                                                              \
                    spkr__cubic_weights(py - (float)yi, cwy);                                                              \
                    for (jr = 0; jr < 4; jr++, r0 += w) { /* spkr__prelim_bicubic's sums, without its clamps */            \
                        float rsum = 0.0f;                                                                                 \
                        rsum += cwx[0] * rate[CODE(r0)];                                                                   \
                        rsum += cwx[1] * rate[CODE(r0 + 1)];                                                               \
                        rsum += cwx[2] * rate[CODE(r0 + 2)];                                                               \
                        rsum += cwx[3] * rate[CODE(r0 + 3)];                                                               \
                        sv += cwy[jr] * rsum;                                                                              \
                    }                                                                                                      \
                } else if (px >= -0.5f && py >= -0.5f && px <= xmax && py <= ymax) {                                       \
                    sv = BICUBIC ? spkr__prelim_bicubic(pf, w, h, px, py) : spkr__prelim_bilinear(pf, w, h, px, py);       \
                } else {                                                                                                   \
                    have = 0; /* no sample */                                                                              \
                }                                                                                                          \
                if (!have) {                                                                                               \
                } else if (NT == 1) {                                                                                      \
                    a0[x] += w0 * sv;                                                                                      \
                    s0[x] += w0;                                                                                           \
                } else if (NT == 2) {                                                                                      \
                    a0[x] += w0 * sv;                                                                                      \
                    s0[x] += w0;                                                                                           \
                    a1[x] += w1 * sv;                                                                                      \
                    s1[x] += w1;                                                                                           \
                } else {                                                                                                   \
                    for (ti = 0; ti < nt; ti++) {                                                                          \
                        m->acc[gp->tap[ti]][row + (size_t)x] += gp->w[ti] * sv;                                            \
                        m->wsum[gp->tap[ti]][row + (size_t)x] += gp->w[ti];                                                \
                    }                                                                                                      \
                }                                                                                                          \
            }
#define SPKR__GATHER_ROW(CODE, BICUBIC, NT)                                                                                \
            x = xb;                                                                                                        \
            if (NT != 0) { SPKR__GATHER_SIMD(CODE, BICUBIC, NT) }                                                          \
            for (; x < xe; x++) SPKR__GATHER_PIXEL(CODE, BICUBIC, NT)
#define SPKR__CODE8(i) c8[i]
#define SPKR__CODE16(i) c16[i]
#define SPKR__GATHER_TAPS(CODE, BICUBIC)                                                                                   \
            if (nt == 1) { SPKR__GATHER_ROW(CODE, BICUBIC, 1) }                                                            \
            else if (nt == 2) { SPKR__GATHER_ROW(CODE, BICUBIC, 2) }                                                       \
            else { SPKR__GATHER_ROW(CODE, BICUBIC, 0) }
            /* No motion in the span (a still frame, or the static part of a partly static
               one): every sample is at its pixel centre, where the bilinear (and the bicubic)
               sample is the pixel's own rate exactly (weights 1 and 0, x + 0 = x), so the rate
               is read directly: the same bits, a quarter of the loads and no position math. No
               sample is skipped there, so every still pixel's weight sums are the same: summed
               once below, in poll order, as each pixel would sum them. */
#define SPKR__GATHER_STILL(CODE)                                                                                           \
            x = xb;                                                                                                        \
            if (nt == 1) {                                                                                                 \
                SPKR__GATHER_STILL_SIMD(CODE, 1)                                                                           \
                for (; x < xe; x++) a0[x] += w0 * rate[CODE(row + x)];                                                     \
            } else if (nt == 2) {                                                                                          \
                SPKR__GATHER_STILL_SIMD(CODE, 2)                                                                           \
                for (; x < xe; x++) {                                                                                      \
                    float sv = rate[CODE(row + x)];                                                                        \
                    a0[x] += w0 * sv; a1[x] += w1 * sv;                                                                    \
                }                                                                                                          \
            } else {                                                                                                       \
                for (; x < xe; x++)                                                                                        \
                    for (ti = 0; ti < nt; ti++) m->acc[gp->tap[ti]][row + (size_t)x] += gp->w[ti] * rate[CODE(row + x)];   \
            }
            for (sp = 0; sp < nspans; sp++) {
                xb = span_b[sp];
                xe = span_e[sp];
                if (span_kind[sp] == SPKR__SPAN_STILL && c8) { SPKR__GATHER_STILL(SPKR__CODE8) }
                else if (span_kind[sp] == SPKR__SPAN_STILL) { SPKR__GATHER_STILL(SPKR__CODE16) }
                else if (c8 && !bicubic) { SPKR__GATHER_TAPS(SPKR__CODE8, 0) }
                else if (c8) { SPKR__GATHER_TAPS(SPKR__CODE8, 1) }
                else if (!bicubic) { SPKR__GATHER_TAPS(SPKR__CODE16, 0) }
                else { SPKR__GATHER_TAPS(SPKR__CODE16, 1) }
            }
#undef SPKR__GATHER_STILL
#undef SPKR__GATHER_TAPS
#undef SPKR__CODE16
#undef SPKR__CODE8
#undef SPKR__GATHER_ROW
#undef SPKR__GATHER_PIXEL
        }
    }
    if (still || partial) { /* each tap's weight sum at a still pixel, as the pixel would sum it (in poll order, from 0) */
        float sum[SPKR__MAHTF_MAX_TAPS] = {0};
        for (q = 0; q < c->npolls; q++)
            for (ti = 0; ti < c->polls[q].ntaps; ti++) sum[c->polls[q].tap[ti]] += c->polls[q].w[ti];
        for (i = c->ilo; i <= c->ihi; i++)
            for (y = y0; y < y1; y++) { /* the row, but a partly static frame's moving spans */
                float *ws = m->wsum[i + m->kr] + (size_t)y * w;
                int sb[SPKR__MAX_SPANS], se[SPKR__MAX_SPANS], sk[SPKR__MAX_SPANS], k;
                int ns = partial ? spkr__row_spans(m, y, sb, se, sk) : 1;
                if (!partial) { sb[0] = 0; se[0] = w; sk[0] = SPKR__SPAN_STILL; }
                for (k = 0; k < ns; k++)
                    if (sk[k] == SPKR__SPAN_STILL) for (x = sb[k]; x < se[k]; x++) ws[x] = sum[i + m->kr];
            }
    }
    for (i = c->ilo; i <= c->ihi; i++) {
        float *a = m->acc[i + m->kr] + (size_t)y0 * w, *ws = m->wsum[i + m->kr] + (size_t)y0 * w;
        size_t z, cnt = (size_t)(y1 - y0) * w;
        for (z = 0; z < cnt; z++) a[z] = ws[z] > 0.0f ? a[z] / ws[z] : 0.0f;
    }
}

/* Gathers the aligned STF frames of taps [ilo, ihi] along the trajectory of
   knots [klo, khi] (piecewise linear in time, extrapolated past the end
   knots). Returns through *q the sum of squared over squared summed STF
   weights of the key tap (its variance factor, for the noise bound). */
static void spkr__mahtf_gather(spkr__mahtf *m, const spkr__frames *f, int64_t k, int ilo, int ihi, int klo, int khi,
                               float *q) {
    spkr__gather_task task;
    int T = m->T, kr = m->kr, rs = m->rs, t, i;
    size_t n = m->n;
    double sw = 0.0, sw2 = 0.0;
    spkr__mahtf_prelims(m, f, k, ilo, ihi);
    task.m = m;
    task.ilo = ilo;
    task.ihi = ihi;
    task.npolls = 0;
    task.polls = m->gather_polls;
    for (t = ilo * T - rs; t <= ihi * T + rs; t++) {
        int64_t p = k + t;
        int seg, slot;
        spkr__gather_poll *gp = &m->gather_polls[task.npolls];
        if (p < f->begin || p >= f->end) continue;
        gp->ntaps = 0;
        for (i = ilo; i <= ihi; i++) /* taps whose STF support contains t */
            if (t - i * T >= -rs && t - i * T <= rs) {
                gp->tap[gp->ntaps] = i + kr;
                gp->w[gp->ntaps] = m->stf_w[t - i * T + rs];
                if (i == 0) { sw += gp->w[gp->ntaps]; sw2 += (double)gp->w[gp->ntaps] * gp->w[gp->ntaps]; }
                gp->ntaps++;
            }
        if (gp->ntaps == 0) continue;
        slot = (int)(p % m->ring);
        SPKR_ASSERT(m->slot_poll[slot] == p); /* spkr__mahtf_prelims put it there */
        gp->pf.c8 = m->wide ? NULL : (const uint8_t *)m->codes + (size_t)slot * n;
        gp->pf.c16 = m->wide ? (const uint16_t *)m->codes + (size_t)slot * n : NULL;
        gp->pf.rate = m->tables + (size_t)slot * (size_t)m->entries;
        /* segment of the trajectory: floor(t / T), kept inside the knots */
        seg = t >= 0 ? t / T : -((-t + T - 1) / T);
        if (seg > khi - 1) seg = khi - 1;
        if (seg < klo) seg = klo;
        if (khi == klo) seg = klo; /* a single knot (0): no motion known, U = 0 */
        gp->frac = khi == klo ? 0.0f : (float)(t - seg * T) / (float)T;
        gp->ua = m->ku[seg + kr]; gp->va = m->kv[seg + kr];
        gp->ub = khi == klo ? gp->ua : m->ku[seg + 1 + kr];
        gp->vb = khi == klo ? gp->va : m->kv[seg + 1 + kr];
        task.npolls++;
    }
    task.bands = m->pool->workers > 1 ? 4 * m->pool->workers : 1;
    if (task.bands > m->height) task.bands = m->height;
    spkr__pool_run(m->pool, task.bands, spkr__gather_band, &task);
    *q = sw > 0.0 ? (float)(sw2 / (sw * sw)) : 1.0f;
}

/* --- noise model: the error variance of an STF frame, by gray level ---- */

/* Bernoulli bound of an STF rate r (spikes per poll) with variance factor q:
   r(1-r) q, plus 1e-6 rate^2 ((0.001 spikes/poll)^2, far below any reachable
   noise) so black areas have a nonzero scale. The noise model's fallback. */
static float spkr__stf_noise(float a, float q) {
    float r = a < 0.0f ? 0.0f : (a > 1.0f ? 1.0f : a);
    return r * (1.0f - r) * q + 1e-6f;
}

/* The model is measured per key from the spikes: in each gray-level bin
   (SPKR__NOISE_BINS bins over 0..255), the mean over the key's pixels of
   the squared residual between the key's STF frame and its nearest aligned
   taps (A_0 - A_-1, A_0 - A_1), leaving out the largest 10% (edges the flow
   misses), halved (key and tap noise add). A mean, not a median: where the
   light is constant, most pixels fire at the same period in every tap and
   their residual is exactly 0, a median then says "no noise" (static test
   scene: the occlusion check dropped good taps, -3.3 dB). It predicts the
   noise the taps disagree by, what the decisions compare residuals with;
   the error against the truth adds what every tap shares (docs/mahtf.md,
   "Noise model"). A bin with fewer than SPKR__NOISE_MIN_PIXELS pixels is
   interpolated linearly between the nearest measured bins (the nearest one
   past the last); with none measured (no neighbour tap), the Bernoulli
   bound. Units: rate^2 (spikes per poll, squared). */
#define SPKR__NOISE_KEEP 0.9
#define SPKR__NOISE_MIN_PIXELS 32
#define SPKR__NOISE_STEPS 8 /* levels per octave of squared residual: the median within 9% */

/* The bin of rate a (spikes per poll); NaN and below 0: the first. */
static int spkr__noise_bin(const spkr__mahtf *m, float a) {
    float b = a * m->gs * (float)SPKR__NOISE_BINS / 256.0f;
    return b > 0.0f ? (b < (float)(SPKR__NOISE_BINS - 1) ? (int)b : SPKR__NOISE_BINS - 1) : 0;
}

/* The level of squared residual e (rate^2, 0..1) in steps of 1/8 octave from
   2^-(SPKR__NOISE_OCTAVES - 1) (smaller: level 0), and a level's centre. */
static int spkr__noise_level(float e) {
    uint32_t bits;
    int l;
    if (!(e > 0.0f)) return 0;
    /* IEEE single: e = 1.f 2^(E - 127), E the 8 bits above the 23 of f; its top 3 bits of f are
       the 1/8-octave step (SPKR__NOISE_STEPS = 8; what frexpf's mantissa gave, without the call) */
    memcpy(&bits, &e, sizeof(bits));
    l = (int)(bits >> (23 - 3)) - (127 - SPKR__NOISE_OCTAVES + 1) * SPKR__NOISE_STEPS;
    return l < 0 ? 0 : (l >= SPKR__NOISE_LEVELS ? SPKR__NOISE_LEVELS - 1 : l);
}
static float spkr__noise_level_value(int l) {
    return ldexpf(0.5f + ((float)(l % SPKR__NOISE_STEPS) + 0.5f) / (float)(2 * SPKR__NOISE_STEPS),
                  l / SPKR__NOISE_STEPS - SPKR__NOISE_OCTAVES + 2);
}

typedef struct spkr__noise_task { spkr__mahtf *m; int tap[2]; } spkr__noise_task;
/* Item i: the histogram of nearest tap tap[i] (one per worker: integer counts, merged after). */
static void spkr__noise_tap(void *ctx, int item, int worker) {
    spkr__noise_task *t = (spkr__noise_task *)ctx;
    spkr__mahtf *m = t->m;
    const float *a0 = m->acc[m->kr], *aj = m->acc[t->tap[item]], *wj = m->wsum[t->tap[item]];
    uint32_t(*hist)[SPKR__NOISE_LEVELS] = m->noise_hist[item];
    size_t z;
    (void)worker;
    memset(hist, 0, sizeof(m->noise_hist[item]));
    for (z = 0; z < m->n; z++) {
        float d = a0[z] - aj[z];
        if (!(wj[z] > 0.0f)) continue; /* no sample of that tap here */
        hist[spkr__noise_bin(m, a0[z])][spkr__noise_level(d * d)]++;
    }
}
/* Measures the model of key k from its gathered taps [ilo, ihi] (q: the key
   tap's variance factor, for the fallback). */
static void spkr__noise_measure(spkr__mahtf *m, int ilo, int ihi, float q) {
    spkr__noise_task t;
    uint32_t count[SPKR__NOISE_BINS];
    int measured[SPKR__NOISE_BINS], b, l, j, lo, hi, taps = 0;
    t.m = m;
    for (j = -1; j <= 1; j += 2) /* the nearest taps: both, one (a stream end) or none */
        if (j >= ilo && j <= ihi) t.tap[taps++] = j + m->kr;
    spkr__pool_run(m->pool, taps, spkr__noise_tap, &t);
    if (taps < 2) memset(m->noise_hist[1], 0, sizeof(m->noise_hist[1]));
    if (taps < 1) memset(m->noise_hist[0], 0, sizeof(m->noise_hist[0]));
    for (b = 0; b < SPKR__NOISE_BINS; b++) { /* both taps' residuals in histogram 0 */
        count[b] = 0;
        for (l = 0; l < SPKR__NOISE_LEVELS; l++) {
            m->noise_hist[0][b][l] += m->noise_hist[1][b][l];
            count[b] += m->noise_hist[0][b][l];
        }
    }
    m->stats->noise_bins = 0;
    for (b = 0; b < SPKR__NOISE_BINS; b++) {
        uint32_t seen = 0, keep = (uint32_t)((double)count[b] * SPKR__NOISE_KEEP);
        double sum = 0.0;
        measured[b] = count[b] >= SPKR__NOISE_MIN_PIXELS;
        if (!measured[b]) continue;
        for (l = 0; l < SPKR__NOISE_LEVELS && seen < keep; l++) { /* the smallest `keep` residuals */
            uint32_t take = m->noise_hist[0][b][l] < keep - seen ? m->noise_hist[0][b][l] : keep - seen;
            sum += (double)take * spkr__noise_level_value(l);
            seen += take;
        }
        m->noise_var[b] = (float)(sum / (double)(seen > 0 ? seen : 1) / 2.0) + 1e-6f; /* floor: as the bound's */
        m->stats->noise_bins++;
    }
    for (b = 0; b < SPKR__NOISE_BINS; b++) {
        if (measured[b]) continue;
        for (lo = b - 1; lo >= 0 && !measured[lo]; lo--) {}
        for (hi = b + 1; hi < SPKR__NOISE_BINS && !measured[hi]; hi++) {}
        if (lo >= 0 && hi < SPKR__NOISE_BINS)
            m->noise_var[b] = m->noise_var[lo] + (m->noise_var[hi] - m->noise_var[lo]) * (float)(b - lo) / (float)(hi - lo);
        else if (lo >= 0) m->noise_var[b] = m->noise_var[lo];
        else if (hi < SPKR__NOISE_BINS) m->noise_var[b] = m->noise_var[hi];
        else m->noise_var[b] = spkr__stf_noise(((float)b + 0.5f) * 256.0f / (float)SPKR__NOISE_BINS / m->gs, q);
    }
}

/* The model's error variance of an STF rate a (spikes per poll), rate^2. */
static float spkr__noise_var(const spkr__mahtf *m, float a) {
    return m->noise_var[spkr__noise_bin(m, a)];
}

/* --- step 4: refined motion --------------------------------------------- */

/* Refinement test: the residual energy of the worst tap against the key
   over the noise the model predicts for it (2 var: key and tap noise,
   summed over the frame). Below SPKR__REFINE_ALIGNED the taps are aligned
   about as well as the noise lets a flow tell; above SPKR__REFINE_LOST the
   coarse flow is off by more than a flow between two noisy STF frames
   recovers (fast motion, textured or smooth scenes far from the flow's
   model). Measured on 13 scenes (docs/mahtf.md, "Noise model"): REDS 5.5 to
   6.7 (refinement +0.06 to +0.26 dB), zoom 10.4 (+0.06); it lost at 1.4 to
   4.0 and at 15 to 32. */
#define SPKR__REFINE_ALIGNED 5.0
#define SPKR__REFINE_LOST 12.0
#define SPKR__REFINE_BANDS 8 /* fixed, so the sums do not depend on the number of workers */
typedef struct spkr__refine_test {
    const spkr__mahtf *m;
    int ilo, ihi;
    double vs[SPKR__REFINE_BANDS], e[SPKR__REFINE_BANDS][SPKR__MAHTF_MAX_TAPS]; /* per band */
} spkr__refine_test;
static void spkr__refine_test_band(void *ctx, int item, int worker) {
    spkr__refine_test *c = (spkr__refine_test *)ctx;
    const float *a0 = c->m->acc[c->m->kr];
    int y0, y1, i;
    size_t z, z0, z1;
    (void)worker;
    spkr__band(item, SPKR__REFINE_BANDS, c->m->height, &y0, &y1);
    z0 = (size_t)y0 * c->m->width;
    z1 = (size_t)y1 * c->m->width;
    c->vs[item] = 0.0;
    for (z = z0; z < z1; z++) c->vs[item] += 2.0 * (double)spkr__noise_var(c->m, a0[z]);
    for (i = c->ilo; i <= c->ihi; i++) {
        const float *ai = c->m->acc[i + c->m->kr];
        double e = 0.0;
        if (i != 0)
            for (z = z0; z < z1; z++) e += ((double)a0[z] - ai[z]) * ((double)a0[z] - ai[z]);
        c->e[item][i + c->m->kr] = e;
    }
}
static int spkr__mahtf_needs_refinement(const spkr__mahtf *m, int ilo, int ihi) {
    spkr__refine_test t;
    double vs = 0.0, worst = 0.0;
    int i, b;
    t.m = m;
    t.ilo = ilo;
    t.ihi = ihi;
    spkr__pool_run(m->pool, SPKR__REFINE_BANDS, spkr__refine_test_band, &t);
    for (b = 0; b < SPKR__REFINE_BANDS; b++) vs += t.vs[b];
    for (i = ilo; i <= ihi; i++) {
        double e = 0.0;
        if (i == 0) continue;
        for (b = 0; b < SPKR__REFINE_BANDS; b++) e += t.e[b][i + m->kr];
        if (e > worst * vs) worst = e / vs; /* vs > 0: the model's floor */
    }
    m->stats->refine_ratio = (float)worst;
    return worst > SPKR__REFINE_ALIGNED && worst < SPKR__REFINE_LOST;
}

/* Composition of flows: U(z) <- d(z) + U(z + d(z)); old holds a copy of U. */
static void spkr__compose_flow(float *u, float *v, const float *du, const float *dv, const float *old_u, const float *old_v,
                               int w, int h) {
    int x, y;
    size_t z;
    for (y = 0, z = 0; y < h; y++)
        for (x = 0; x < w; x++, z++) { /* section 5's sampler: clamped to the image */
            int i00, dx, dy;
            float ax, ay;
            spkr__flow_bil_pos((float)x + du[z], (float)y + dv[z], w, h, &i00, &dx, &dy, &ax, &ay);
            u[z] = du[z] + spkr__flow_bil(old_u, i00, dx, dy, ax, ay);
            v[z] = dv[z] + spkr__flow_bil(old_v, i00, dx, dy, ax, ay);
        }
}

typedef struct spkr__refine_task {
    spkr__mahtf *m;
    int64_t k;
    int count, tap[SPKR__MAHTF_MAX_TAPS];
    spkr_result r[SPKR__MAHTF_MAX_TAPS];
} spkr__refine_task;
/* Tap i's aligned STF frame at pixel z in gray levels, the key's where it has no sample (no false edge). */
static float spkr__refine_tap_gray(const spkr__mahtf *m, int i, size_t z) {
    return (m->wsum[i + m->kr][z] > 0.0f ? m->acc[i + m->kr][z] : m->acc[m->kr][z]) * m->gs;
}
/* One tap: the residual flow from the key STF frame to the tap's aligned STF
   frame corrects its knot; its confidence replaces the coarse one (it judges
   the aligned frames). */
static void spkr__refine_tap(spkr__refine_task *c, int item, int slot) {
    spkr__mahtf *m = c->m;
    int i = c->tap[item];
    float *gray = m->slot[slot][0], *du = m->slot[slot][1], *dv = m->slot[slot][2], *ou = m->slot[slot][3], *ov = m->slot[slot][4];
    float *u = m->ku[i + m->kr], *v = m->kv[i + m->kr];
    size_t z, n = m->n;
    float light = m->light[i + m->kr];
    for (z = 0; z < n; z++) {
        gray[z] = spkr__refine_tap_gray(m, i, z) / light;
        du[z] = 0.0f;
        dv[z] = 0.0f;
    }
    c->r[item] = spkr__mahtf_flow(m, slot, &m->d.flow, c->k, c->k + (int64_t)i * m->T, m->refine_key, gray, du, dv,
                                  m->kc[i + m->kr], 0);
    if (c->r[item] != SPKR_OK) return;
    memcpy(ou, u, n * sizeof(float));
    memcpy(ov, v, n * sizeof(float));
    spkr__compose_flow(u, v, du, dv, ou, ov, m->width, m->height);
}
/* The same on part p of a partly static frame: the residual flow solved on
   the part's flow rectangle (in the slot's planes: confidence, du, dv, and
   the key's and the tap's frames, whose planes then hold the knot's old
   flow there), composed there and pasted into the part; outside the parts
   the knots stay zero and fully confident. */
static spkr_result spkr__refine_part(spkr__mahtf *m, int i, int p, int slot) {
    const spkr__rect *f = &m->flow_rect[p];
    int w = m->width, pw = f->x1 - f->x0, ph = f->y1 - f->y0, x, y;
    float *pc = m->slot[slot][0], *du = m->slot[slot][1], *dv = m->slot[slot][2], *key = m->slot[slot][3], *tap = m->slot[slot][4];
    spkr_flow_desc fd = spkr__part_flow_desc(m, pw, ph);
    spkr_result r;
    for (y = 0; y < ph; y++)
        for (x = 0; x < pw; x++) {
            size_t z = (size_t)(f->y0 + y) * w + (size_t)(f->x0 + x), q = (size_t)y * pw + x;
            key[q] = m->refine_key[z];
            tap[q] = spkr__refine_tap_gray(m, i, z);
            du[q] = 0.0f;
            dv[q] = 0.0f;
        }
    spkr__flow_ws_resize(&m->ws[slot], pw, ph);
    if ((r = spkr_flow_ws(&m->ws[slot], key, tap, &fd, du, dv, pc)) != SPKR_OK) return r;
    spkr__part_copy(m->ku[i + m->kr], w, f->x0, f->y0, pw, ph, 1.0f, key); /* the old flow */
    spkr__part_copy(m->kv[i + m->kr], w, f->x0, f->y0, pw, ph, 1.0f, tap);
    spkr__compose_flow(du, dv, du, dv, key, tap, pw, ph); /* in place: each pixel reads its own du, dv first */
    spkr__part_paste(du, pw, m, p, m->ku[i + m->kr]);
    spkr__part_paste(dv, pw, m, p, m->kv[i + m->kr]);
    spkr__part_paste(pc, pw, m, p, m->kc[i + m->kr]);
    return SPKR_OK;
}
/* Flow slot `item` takes the taps item, item + slots, ... */
static void spkr__refine_task_run(void *ctx, int item, int worker) {
    spkr__refine_task *c = (spkr__refine_task *)ctx;
    int t;
    (void)worker;
    for (t = item; t < c->count; t += c->m->flow_slots) {
        int p;
        if (!c->m->partial) { spkr__refine_tap(c, t, item); continue; }
        for (p = 0, c->r[t] = SPKR_OK; p < c->m->nparts && c->r[t] == SPKR_OK; p++)
            c->r[t] = spkr__refine_part(c->m, c->tap[t], p, item);
    }
}
static spkr_result spkr__mahtf_refine(spkr__mahtf *m, int64_t k, int ilo, int ihi) {
    spkr__refine_task task;
    const float *a0 = m->acc[m->kr];
    size_t z;
    int i, count = 0;
    task.m = m;
    task.k = k;
    for (z = 0; z < m->n; z++) m->refine_key[z] = a0[z] * m->gs;
    for (i = ilo; i <= ihi; i++) if (i != 0) task.tap[count++] = i;
    task.count = count;
    m->stats->flows += count;
    spkr__pool_run(m->pool, count < m->flow_slots ? count : m->flow_slots, spkr__refine_task_run, &task);
    if (m->partial) for (i = 0; i < m->flow_slots; i++) spkr__flow_ws_resize(&m->ws[i], m->width, m->height);
    for (i = 0; i < count; i++) if (task.r[i] != SPKR_OK) return task.r[i];
    return SPKR_OK;
}

/* --- step 5: long-term filtering --------------------------------------- */

/* Box means of one plane (values produced a row at a time by `row_fn`) over
   the (2r+1)^2 box around each pixel, clipped to the image (the mean over the
   pixels that exist: no dark borders), delivered one output row at a time
   (`out_fn`). Running sums in double: a float sum over a 25-wide window of
   values around 1e-2 would lose ~1e-7 relative per step. The horizontal
   mean of a row is kept in a ring of 2r+2 rows until the vertical running
   sums (one per column, moved a row at a time) are done with it. Only the
   columns listed in xs (all when xs is NULL) are summed vertically and
   given out: the LTF needs its window means at the block centres only.
   The plane may be a rectangle of the frame: row_fn's rows are its w
   columns from frame column x0, and xs are frame columns in it. */
/* The horizontal means of one row: a running sum over [x - r, x + r]
   clipped to [0, w), moved one column at a time (the entering value added
   before the leaving one is subtracted), into out at the columns xs - x0
   (all when xs is NULL; xs ascending, repeats allowed). The columns where the
   window is clipped and the interior ones run in separate loops, so the
   interior loop has no test on the window. */
static void spkr__box_row_means(const float *row, int w, int r, int x0, const int *xs, int nx, float *out) {
    double s = 0.0, full = (double)(2 * r + 1);
    int x, next = 0, x_in = r + 1, x_out = w - r; /* [x_in, x_out): both ends of the window move */
    for (x = 0; x <= r && x < w; x++) s += row[x]; /* the window of column 0 */
    if (x_out < x_in) x_out = x_in;
    for (x = 0; x < w; x++) {
        if (x >= x_in && x < x_out) { /* the interior, in one run */
            if (!xs) {
                for (; x < x_out; x++) {
                    s += row[x + r];
                    s -= row[x - r - 1];
                    out[x] = (float)(s / full);
                }
            } else {
                for (; x < x_out; x++) {
                    s += row[x + r];
                    s -= row[x - r - 1];
                    if (next < nx && xs[next] - x0 == x) {
                        out[x] = (float)(s / full);
                        while (next < nx && xs[next] - x0 == x) next++;
                    }
                }
            }
            if (x >= w) break;
        }
        if (x > 0 && x + r < w) s += row[x + r];
        if (x - r - 1 >= 0) s -= row[x - r - 1];
        if (!xs || (next < nx && xs[next] - x0 == x)) {
            int lo = x - r < 0 ? 0 : x - r, hi = x + r >= w ? w - 1 : x + r;
            out[x] = (float)(s / (double)(hi - lo + 1));
            while (xs && next < nx && xs[next] - x0 == x) next++;
        }
    }
}

typedef void (*spkr__row_fn)(void *ctx, int y, float *row);
typedef void (*spkr__out_fn)(void *ctx, int y, const double *col_sum, double count, const int *xs, int nx);
static void spkr__box_rows(int w, int h, int r, int x0, const int *xs, int nx, spkr__row_fn row_fn,
                           spkr__out_fn out_fn, void *ctx, float *ring, float *row, double *col) {
    int y, lo = 0, hi = -1, j, slots = 2 * r + 2;
    if (!xs) nx = w;
    for (j = 0; j < nx; j++) col[j] = 0.0;
    for (y = 0; y < h; y++) {
        int nlo = y - r < 0 ? 0 : y - r, nhi = y + r >= h ? h - 1 : y + r;
        while (hi < nhi) { /* horizontal means of row hi + 1 into the ring, then into the column sums */
            float *out = ring + (size_t)((hi + 1) % slots) * w;
            row_fn(ctx, hi + 1, row);
            spkr__box_row_means(row, w, r, x0, xs, nx, out);
            hi++;
            for (j = 0; j < nx; j++) col[j] += out[xs ? xs[j] - x0 : j];
        }
        while (lo < nlo) {
            const float *sub = ring + (size_t)(lo % slots) * w;
            for (j = 0; j < nx; j++) col[j] -= sub[xs ? xs[j] - x0 : j];
            lo++;
        }
        out_fn(ctx, y, col, (double)(hi - lo + 1), xs, nx);
    }
}

/* Taps of the LTF: key first, then the taps [ilo, ihi] but 0. */
typedef struct spkr__ltf {
    spkr__mahtf *m;
    int nt, tap[SPKR__MAHTF_MAX_TAPS];   /* tap slots (i + kr) */
    int pair_j[SPKR__MAHTF_MAX_PAIRS], pair_i[SPKR__MAHTF_MAX_PAIRS]; /* residual products r_j r_i, j <= i (tap list indices) */
    int npairs;
    float q, kappa2;
    float *out;
    int bands;
    int plain;                           /* uniform weights 1/nt (a static frame's plain average) */
    int ground;                          /* pixels outside f* take the plain average (a partly static frame) */
    int fx0, fy0, fx1, fy1;              /* the pixels of fitted weights and occlusion masks: [fx0, fx1) x [fy0, fy1) */
    int bx0, by0, bx1, by1;              /* the blocks fitted (those the pixels blend, or all) */
    int ox0, oy0, ox1, oy1;              /* the pixels the occlusion pass reads (f* and a pixel around, or all) */
    int cx0, cy0, cx1, cy1;              /* the pixels the centre means of the blocks read */
    int agree_test;                      /* blocks whose taps agree take uniform weights (spkr__ltf_taps_agree) */
    double agree_budget;                 /* of the agree test, in units of s0 (spkr__ltf_agree_budget) */
} spkr__ltf;

/* Invalid tap samples (less than the valid share of the tap's largest STF
   weight: mostly outside the image) are replaced by the key's and masked
   out; valid ones keep the knot's flow confidence as their mask. One item
   per tap (list index item + 1): each writes its own tap's planes only. */
static void spkr__ltf_validity_run(void *ctx, int item, int worker) {
    spkr__ltf *L = (spkr__ltf *)ctx;
    spkr__mahtf *m = L->m;
    const float *a0 = m->acc[m->kr];
    size_t z, n = m->n;
    float *aj = m->acc[L->tap[item + 1]], *mask = m->kc[L->tap[item + 1]], wmax = 0.0f;
    const float *ws = m->wsum[L->tap[item + 1]];
    (void)worker;
    for (z = 0; z < n; z++) if (ws[z] > wmax) wmax = ws[z];
    for (z = 0; z < n; z++)
        if (ws[z] < SPKR__MAHTF_VALID_SHARE * wmax) { aj[z] = a0[z]; mask[z] = 0.0f; }
}

/* Occlusion check of tap j (per pixel): full weight up to kappa^2 times the
   residual variance of a matching tap (2 var: key and tap noise) over the
   3x3 mean of r_j^2, falling to 0 at twice that. */
/* The box passes run on a rectangle of the frame, from column x0 and row y0,
   w columns wide: the y and the columns they see are the rectangle's. */
typedef struct spkr__occlusion_ctx { spkr__ltf *L; int j, x0, y0, w; } spkr__occlusion_ctx;
static void spkr__occlusion_row(void *ctx, int y, float *row) {
    spkr__occlusion_ctx *c = (spkr__occlusion_ctx *)ctx;
    spkr__mahtf *m = c->L->m;
    size_t at = (size_t)(c->y0 + y) * m->width + (size_t)c->x0;
    const float *a0 = m->acc[m->kr] + at, *aj = m->acc[c->L->tap[c->j]] + at;
    int x;
    for (x = 0; x < c->w; x++) row[x] = (a0[x] - aj[x]) * (a0[x] - aj[x]);
}
/* The masks of the pixels in L->f* only. */
static void spkr__occlusion_out(void *ctx, int y, const double *col, double count, const int *xs, int nx) {
    spkr__occlusion_ctx *c = (spkr__occlusion_ctx *)ctx;
    spkr__mahtf *m = c->L->m;
    int x, gy = c->y0 + y, x1 = c->L->fx1 - c->x0;
    float *mask = m->kc[c->L->tap[c->j]] + (size_t)gy * m->width + c->x0;
    const float *a0 = m->acc[m->kr] + (size_t)gy * m->width + c->x0;
    (void)xs;
    (void)nx;
    if (gy < c->L->fy0 || gy >= c->L->fy1) return;
    for (x = c->L->fx0 - c->x0; x < x1; x++) {
        float e = (float)(col[x] / count);
        float s = e / (c->L->kappa2 * 2.0f * spkr__stf_noise(a0[x], c->L->q));
        float mm = 2.0f - s;
        mask[x] *= mm < 0.0f ? 0.0f : (mm > 1.0f ? 1.0f : mm);
    }
}

/* Local means (the fitting window Omega) at the block centres of the
   residual energy r_j^2 of tap j (1..nt-1), or (j = 0) of the key's noise
   bound: every block needs them (the key's noise and the agree test); the
   products r_j r_i of two taps only the blocks fitted do
   (spkr__ltf_cross_products). */
typedef struct spkr__centre_ctx { spkr__ltf *L; int j, x0, y0, w; } spkr__centre_ctx;
static void spkr__centre_row(void *ctx, int y, float *row) {
    spkr__centre_ctx *c = (spkr__centre_ctx *)ctx;
    spkr__mahtf *m = c->L->m;
    size_t at = (size_t)(c->y0 + y) * m->width + (size_t)c->x0;
    const float *a0 = m->acc[m->kr] + at;
    int x;
    if (c->j == 0) {
        for (x = 0; x < c->w; x++) row[x] = spkr__stf_noise(a0[x], c->L->q);
    } else {
        const float *aj = m->acc[c->L->tap[c->j]] + at;
        for (x = 0; x < c->w; x++) row[x] = (a0[x] - aj[x]) * (a0[x] - aj[x]);
    }
}
/* The means at the centres of blocks [bx0, bx1) of the block rows whose centre row this is. */
static void spkr__centre_out(void *ctx, int y, const double *col, double count, const int *xs, int nx) {
    spkr__centre_ctx *c = (spkr__centre_ctx *)ctx;
    spkr__mahtf *m = c->L->m;
    int B = m->d.block, gy = c->y0 + y, by = gy / B, i;
    (void)xs;
    /* the centre row of block row by is clamp(by B + B/2): only the last one
       can be clamped, to h - 1, which is then in block row (h - 1) / B too */
    if (by < c->L->by0 || by >= c->L->by1 || spkr__clampi(by * B + B / 2, 0, m->height - 1) != gy) return;
    for (i = 0; i < nx; i++)
        m->at_centres[((size_t)c->j * m->bh + (size_t)by) * m->bw + (size_t)(c->L->bx0 + i)] = (float)(col[i] / count);
}

/* The box passes: occlusion masks (one per tap) and centre means (one per
   tap, and the noise), each an independent item. */
typedef struct spkr__box_task { spkr__ltf *L; int occlusion_items; } spkr__box_task;
static void spkr__box_task_run(void *ctx, int item, int worker) {
    spkr__box_task *c = (spkr__box_task *)ctx;
    spkr__ltf *L = c->L;
    spkr__mahtf *m = L->m;
    float *ring = m->box_ring + (size_t)worker * m->box_ring_floats;
    double *col = m->box_col + (size_t)worker * m->width;
    if (item < c->occlusion_items) {
        spkr__occlusion_ctx oc;
        oc.L = L;
        oc.j = item + 1;
        oc.x0 = L->ox0;
        oc.y0 = L->oy0;
        oc.w = L->ox1 - L->ox0;
        spkr__box_rows(oc.w, L->oy1 - L->oy0, 1, oc.x0, NULL, 0, spkr__occlusion_row, spkr__occlusion_out, &oc, ring,
                       ring + (size_t)4 * m->width, col);
    } else {
        spkr__centre_ctx cc;
        int lr = m->d.local_window / 2;
        cc.L = L;
        cc.j = item - c->occlusion_items;
        cc.x0 = L->cx0;
        cc.y0 = L->cy0;
        cc.w = L->cx1 - L->cx0;
        spkr__box_rows(cc.w, L->cy1 - L->cy0, lr, cc.x0, m->centre_x + L->bx0, L->bx1 - L->bx0, spkr__centre_row,
                       spkr__centre_out, &cc, ring, ring + (size_t)(2 * lr + 2) * m->width, col);
    }
}

/* Cholesky solve of the SPD system A x = b (n x n, row-major, overwritten).
   Returns 0 when a pivot is not above rel_eps times the largest diagonal
   entry (not numerically positive definite); b then holds garbage. */
static int spkr__chol_solve(double *A, int n, double *b, double rel_eps) {
    int i, j, k;
    double dmax = 0.0;
    for (i = 0; i < n; i++) if (A[i * n + i] > dmax) dmax = A[i * n + i];
    if (!(dmax > 0.0)) return 0;
    for (j = 0; j < n; j++) {
        double d = A[j * n + j];
        for (k = 0; k < j; k++) d -= A[j * n + k] * A[j * n + k];
        if (!(d > rel_eps * dmax)) return 0;
        d = sqrt(d);
        A[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double s = A[i * n + j];
            for (k = 0; k < j; k++) s -= A[i * n + k] * A[j * n + k];
            A[i * n + j] = s / d;
        }
    }
    for (i = 0; i < n; i++) { /* L y = b */
        double s = b[i];
        for (k = 0; k < i; k++) s -= A[i * n + k] * b[k];
        b[i] = s / A[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) { /* L^T x = y */
        double s = b[i];
        for (k = i + 1; k < n; k++) s -= A[k * n + i] * b[k];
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
   fit fell back to uniform weights. mean_rr is in the pairs' order: (1,1),
   (1,2), .., (1,nn), (2,2), ... */
static int spkr__ltf_fit(const double *mean_rr, int nn, double s0, double ridge, float *alpha) {
    double A[SPKR__MAHTF_MAX_TAPS * SPKR__MAHTF_MAX_TAPS], x[SPKR__MAHTF_MAX_TAPS];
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

/* The key's noise s0 at a block centre: the local mean of its noise bound,
   capped by half the median over the taps of the residual energy <r_j^2>
   (key and tap noise add). The median, not the minimum: the minimum of noisy
   estimates is biased low, and a low s0 over-trusts the key and adds its
   bias to every tap pair (C_jl = <r_j r_l> - s0), which limits what many
   taps can average (static scene, window 64: 42.9 dB with the minimum, 50.9
   dB with the median; docs/mahtf.md). */
static double spkr__ltf_key_noise(const double *rr, int nn, double bound) {
    double half[SPKR__MAHTF_MAX_TAPS], s0 = bound;
    int j, hi, cnt = 0, p = 0;
    for (j = 1; j <= nn; j++) { /* insertion sort of <r_j^2> / 2 */
        double v = rr[p] * 0.5;
        for (hi = cnt++; hi > 0 && half[hi - 1] > v; hi--) half[hi] = half[hi - 1];
        half[hi] = v;
        p += nn - j + 1; /* the next (j, j) product */
    }
    if (cnt > 0 && half[(cnt - 1) / 2] < s0) s0 = half[(cnt - 1) / 2];
    if (s0 < 1e-8) s0 = 1e-8; /* rate^2: (1e-4 spikes/poll)^2, keeps the ridge scale positive */
    return s0;
}

/* Taps that agree: the excess residual energies e_j = <r_j^2> / s0 - 2 of
   the taps (above the key's noise and the tap's own, in units of s0; none
   under 0) are too small to move the fit's weights. To first order the fit
   moves weight j by about ((E 1)_j - mean) / (nt (1 + ridge) s0), E the
   excess covariance of the tap errors. The test knows its diagonal only
   (e_j s0), but by Cauchy-Schwarz |(E 1)_j| <= sqrt(e_j) sum_l sqrt(e_l) s0
   however the errors correlate, so it asks sqrt(max e) sum sqrt(e_l) <=
   budget (spkr__ltf_agree_budget): for one tap alone, e <= budget; for k
   taps with the same error, e <= budget / k each. The fit would then give
   (nearly) uniform weights, and they are taken without it. rr in the
   pairs' order, as spkr__ltf_fit; NaN never agrees. */
static int spkr__ltf_taps_agree(const double *rr, int nn, double s0, double budget) {
    double e_max = 0.0, root_sum = 0.0;
    int j, p = 0;
    for (j = 1; j <= nn; j++) {
        double e = rr[p] / s0 - 2.0;
        if (e != e) return 0;
        if (e > 0.0) {
            root_sum += sqrt(e);
            e_max = e > e_max ? e : e_max;
        }
        p += nn - j + 1; /* the next (j, j) product */
    }
    return sqrt(e_max) * root_sum <= budget;
}
/* The budget of the agree test for nt taps and the fit's ridge, in units of
   s0: one tap with excess e raises its diagonal C_jj + eta of the fit from
   (1 + ridge) s0 (a matching tap) by e s0, which lowers its weight from
   1/nt by about e / (1 + ridge) (nt - 1) / nt^2: the budget keeps that
   within SPKR__ADAPTED_LIMIT, what counts as fitted weights. (A test of
   each tap alone, e <= budget, let through the error several taps share
   at a moving object's edge: the quality preset lost 0.19 dB there against
   every block fitted, 0.05 with this one; docs/mahtf.md, "Shortcuts".) */
static double spkr__ltf_agree_budget(int nt, double ridge) {
    return (double)SPKR__ADAPTED_LIMIT * (double)nt * (double)nt * (1.0 + ridge) / (double)(nt - 1);
}
/* The sum over n of the products a[x] b[x] (floats, each product rounded to
   float as the box passes' rows are), in double: four running sums, of the
   x = 0, 1, 2, 3 mod 4 (the SSE2 lanes: the same bits). */
static double spkr__dot(const float *a, const float *b, int n) {
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int x = 0;
#ifdef SPKR__SSE2
    __m128d lo = _mm_setzero_pd(), hi = _mm_setzero_pd();
    double l[2], h[2];
    for (; x + 4 <= n; x += 4) {
        __m128 p = _mm_mul_ps(_mm_loadu_ps(a + x), _mm_loadu_ps(b + x));
        lo = _mm_add_pd(lo, _mm_cvtps_pd(p));
        hi = _mm_add_pd(hi, _mm_cvtps_pd(_mm_movehl_ps(p, p)));
    }
    _mm_storeu_pd(l, lo);
    _mm_storeu_pd(h, hi);
    s0 = l[0]; s1 = l[1]; s2 = h[0]; s3 = h[1];
#endif
    for (; x + 4 <= n; x += 4) {
        s0 += (double)(a[x] * b[x]);
        s1 += (double)(a[x + 1] * b[x + 1]);
        s2 += (double)(a[x + 2] * b[x + 2]);
        s3 += (double)(a[x + 3] * b[x + 3]);
    }
    for (; x < n; x++) s0 += (double)(a[x] * b[x]);
    return (s0 + s1) + (s2 + s3);
}
/* The products <r_j r_i> (j < i) of the residuals of two taps at one block
   centre, the means over its fitting window clipped to the frame (as the box
   passes clip), summed here directly: only the blocks fitted need them (a
   box pass per product would cover the frame). A row of the window at a
   time: the residuals of every tap, then each pair's dot product. Rounded
   to float, as the box passes' means are; into their places of rr (the
   pairs' order). */
static void spkr__ltf_cross_products(const spkr__ltf *L, int bx, int by, double *rr) {
    const spkr__mahtf *m = L->m;
    const int w = m->width, h = m->height, B = m->d.block, lr = m->d.local_window / 2, nn = L->nt - 1;
    const int cx = m->centre_x[bx], cy = spkr__clampi(by * B + B / 2, 0, h - 1);
    const int x0 = cx - lr < 0 ? 0 : cx - lr, x1 = cx + lr >= w ? w - 1 : cx + lr;
    const int y0 = cy - lr < 0 ? 0 : cy - lr, y1 = cy + lr >= h ? h - 1 : cy + lr, nx = x1 - x0 + 1;
    double sum[SPKR__MAHTF_MAX_PAIRS], count = (double)nx * (double)(y1 - y0 + 1);
    float r[SPKR__MAHTF_MAX_TAPS][SPKR_MAHTF_MAX_LOCAL_WINDOW]; /* the residuals of a row of the window */
    int x, y, j, i, k, p, cross = nn * (nn - 1) / 2;
    if (cross == 0) return; /* one tap: no product of two */
    for (k = 0; k < cross; k++) sum[k] = 0.0;
    for (y = y0; y <= y1; y++) {
        const size_t at = (size_t)y * w + (size_t)x0;
        const float *a0 = m->acc[m->kr] + at;
        for (j = 1; j <= nn; j++) {
            const float *aj = m->acc[L->tap[j]] + at;
            for (x = 0; x < nx; x++) r[j][x] = a0[x] - aj[x];
        }
        for (j = 1, k = 0; j < nn; j++)
            for (i = j + 1; i <= nn; i++) sum[k++] += spkr__dot(r[j], r[i], nx);
    }
    for (p = 0, k = 0; p < L->npairs; p++)
        if (L->pair_j[p] != L->pair_i[p]) rr[p] = (double)(float)(sum[k++] / count);
}

/* Block weights of one row of the fitted blocks (row L->by0 + item). */
static void spkr__ltf_fit_row(void *ctx, int item, int worker) {
    spkr__ltf *L = (spkr__ltf *)ctx;
    spkr__mahtf *m = L->m;
    int bx, p, j, nn = L->nt - 1, by = L->by0 + item;
    (void)worker;
    for (bx = L->bx0; bx < L->bx1; bx++) {
        double rr[SPKR__MAHTF_MAX_PAIRS], s0;
        size_t cz = (size_t)by * m->bw + (size_t)bx, plane = (size_t)m->bw * m->bh;
        float *alpha = m->alpha + cz * (size_t)L->nt;
        for (p = 0; p < L->npairs; p++)
            if (L->pair_j[p] == L->pair_i[p]) rr[p] = m->at_centres[(size_t)L->pair_j[p] * plane + cz];
        s0 = spkr__ltf_key_noise(rr, nn, m->at_centres[cz]);
        if (L->agree_test && spkr__ltf_taps_agree(rr, nn, s0, L->agree_budget)) {
            for (j = 0; j < L->nt; j++) alpha[j] = 1.0f / (float)L->nt;
            m->fit[cz] = SPKR__FIT_AGREEING;
            continue;
        }
        spkr__ltf_cross_products(L, bx, by, rr);
        m->fit[cz] = spkr__ltf_fit(rr, nn, s0, m->d.ridge, alpha) ? SPKR__FIT_SOLVED : SPKR__FIT_FELL_BACK;
    }
}

/* The weights blended bilinearly between block centres (no seams), masked
   per pixel; one band of rows. */
static void spkr__ltf_blend_band(void *ctx, int item, int worker) {
    spkr__ltf *L = (spkr__ltf *)ctx;
    spkr__mahtf *m = L->m;
    int w = m->width, B = m->d.block, bw = m->bw, bh = m->bh, nt = L->nt, y0, y1, y, x, j;
    const float *a0 = m->acc[m->kr];
    (void)worker;
    spkr__band(item, L->bands, m->height, &y0, &y1);
    for (y = y0; y < y1; y++) {
        float fy = ((float)y - (float)(B / 2)) / (float)B, wy;
        int by0, by1;
        size_t z = (size_t)y * w;
        fy = fy < 0.0f ? 0.0f : (fy > (float)(bh - 1) ? (float)(bh - 1) : fy);
        by0 = (int)fy; by1 = by0 + 1 < bh ? by0 + 1 : by0; wy = fy - (float)by0;
        /* a partly static frame's row: fitted in the moving parts' spans, the plain average elsewhere */
        int mb[SPKR__MAX_PARTS], me[SPKR__MAX_PARTS], nm = L->ground ? spkr__part_spans(m, y, mb, me) : 0, sp = 0;
        for (x = 0; x < w; x++, z++) {
            float wx = 0.0f, num = 0.0f, den = 0.0f, v;
            const float *a00 = NULL, *a01 = NULL, *a10 = NULL, *a11 = NULL;
            int plain = L->plain;
            if (L->ground) {
                while (sp < nm && x >= me[sp]) sp++;
                plain = !(sp < nm && x >= mb[sp]);
            }
            if (!plain) { /* the weights blended between the four block centres around the pixel */
                float fx = ((float)x - (float)(B / 2)) / (float)B;
                int bx0, bx1;
                fx = fx < 0.0f ? 0.0f : (fx > (float)(bw - 1) ? (float)(bw - 1) : fx);
                bx0 = (int)fx; bx1 = bx0 + 1 < bw ? bx0 + 1 : bx0; wx = fx - (float)bx0;
                a00 = m->alpha + ((size_t)by0 * bw + bx0) * nt; a01 = m->alpha + ((size_t)by0 * bw + bx1) * nt;
                a10 = m->alpha + ((size_t)by1 * bw + bx0) * nt; a11 = m->alpha + ((size_t)by1 * bw + bx1) * nt;
            }
            for (j = 0; j < nt; j++) {
                float al = plain ? 1.0f / (float)nt /* the plain average: no blending between blocks */
                                    : (a00[j] * (1.0f - wx) + a01[j] * wx) * (1.0f - wy) + (a10[j] * (1.0f - wx) + a11[j] * wx) * wy;
                float mk = j == 0 ? 1.0f : m->kc[L->tap[j]][z];
                if (mk < 0.5f) m->decision[z] |= SPKR__DECIDED_TAP_DROPPED;
                num += al * mk * m->acc[L->tap[j]][z];
                den += al * mk;
            }
            /* den >= the key weight; under 1e-3 the taps left are too few to trust */
            v = den > 1e-3f ? num / den : a0[z];
            L->out[z] = v;
        }
    }
}

/* The block column (or row) whose centre is the last at or before pixel x,
   as the blend takes it (clamped to [0, count - 1]). */
static int spkr__block_before(int x, int B, int count) {
    int b = x - B / 2 < 0 ? 0 : (x - B / 2) / B;
    return b < count - 1 ? b : count - 1;
}

/* The region the LTF fits: the whole frame (part NULL), or in a partly
   static frame whose still ground takes the plain average (L->ground), one
   moving part (f*; spkr__mahtf_ltf takes them in turn). Its box passes then
   run on what that part reads: the occlusion
   masks on the part and a pixel around (their 3x3 boxes), the centre means
   on the blocks the part's pixels blend (the four block centres around
   each) and a fitting window around each of those centres, clipped to the
   frame, so that every box is the one of the whole frame's passes. The
   SPKR_DEBUG switch 4 runs them on the whole frame instead. */
static void spkr__ltf_region(spkr__ltf *L, const spkr__rect *part) {
    spkr__mahtf *m = L->m;
    int B = m->d.block, lr = m->d.local_window / 2;
    L->fx0 = 0; L->fy0 = 0; L->fx1 = m->width; L->fy1 = m->height;
    L->bx0 = 0; L->by0 = 0; L->bx1 = m->bw; L->by1 = m->bh;
    L->ox0 = 0; L->oy0 = 0; L->ox1 = m->width; L->oy1 = m->height;
    L->cx0 = 0; L->cy0 = 0; L->cx1 = m->width; L->cy1 = m->height;
    if (part) { L->fx0 = part->x0; L->fy0 = part->y0; L->fx1 = part->x1; L->fy1 = part->y1; }
    if (part && SPKR__SHORTCUT(4)) {
        L->bx0 = spkr__block_before(L->fx0, B, m->bw);
        L->by0 = spkr__block_before(L->fy0, B, m->bh);
        L->bx1 = spkr__block_before(L->fx1 - 1, B, m->bw) + 2;
        L->by1 = spkr__block_before(L->fy1 - 1, B, m->bh) + 2;
        if (L->bx1 > m->bw) L->bx1 = m->bw;
        if (L->by1 > m->bh) L->by1 = m->bh;
        L->ox0 = spkr__clampi(L->fx0 - 1, 0, m->width);
        L->oy0 = spkr__clampi(L->fy0 - 1, 0, m->height);
        L->ox1 = spkr__clampi(L->fx1 + 1, 0, m->width);
        L->oy1 = spkr__clampi(L->fy1 + 1, 0, m->height);
        L->cx0 = spkr__clampi(m->centre_x[L->bx0] - lr, 0, m->width);
        L->cx1 = spkr__clampi(m->centre_x[L->bx1 - 1] + lr + 1, 0, m->width);
        L->cy0 = spkr__clampi(spkr__clampi(L->by0 * B + B / 2, 0, m->height - 1) - lr, 0, m->height);
        L->cy1 = spkr__clampi(spkr__clampi((L->by1 - 1) * B + B / 2, 0, m->height - 1) + lr + 1, 0, m->height);
    }
}

/* LTF over taps [ilo, ihi] (A_i aligned to the key) into out. */
static void spkr__mahtf_ltf(spkr__mahtf *m, int ilo, int ihi, float q, float *out) {
    spkr__ltf L;
    spkr__box_task bt;
    int i, j, p, nn, plain = m->stats->is_static && m->d.static_average > 0 && !m->static_lit;
    size_t b, blocks = (size_t)m->bw * m->bh;
    memset(&L, 0, sizeof(L));
    L.m = m;
    L.q = q;
    L.out = out;
    L.kappa2 = m->d.occlusion * m->d.occlusion;
    L.tap[L.nt++] = m->kr;
    for (i = ilo; i <= ihi; i++) if (i != 0) L.tap[L.nt++] = i + m->kr;
    nn = L.nt - 1;
    for (j = 1, p = 0; j <= nn; j++)
        for (i = j; i <= nn; i++, p++) { L.pair_j[p] = j; L.pair_i[p] = i; }
    L.npairs = p;
    /* a static frame (the static shortcut) takes the long plain average, uniform weights without
       the fit and its means, and without the occlusion masks: its taps are the same light (the
       static test found 98% of its pixels explained without motion), fitted weights there follow
       the noise, and the masks cost a fifth of such a frame (docs/mahtf.md, "Static frames"); the
       still ground of a partly static frame takes it in every preset (it ties with fitted weights
       there, fast included), and the fit, its means and the masks run on the moving part alone
       (docs/mahtf.md, "Shortcuts") */
    L.ground = !plain && m->partial;
    m->ltf_ground = L.ground;
    /* blocks whose taps agree take uniform weights without the fit, but not in a static frame
       fitted (fast: there the fit beat uniform weights by 0.09 dB, docs/mahtf.md "Shortcuts",
       taps that agree) nor with the shortcuts off */
    L.agree_test = m->d.uniform_agreeing > 0 && !m->d.force_full && !m->stats->is_static;
    L.agree_budget = spkr__ltf_agree_budget(L.nt, m->d.ridge);
    spkr__pool_run(m->pool, nn, spkr__ltf_validity_run, &L);
    bt.L = &L;
    /* the occlusion masks first (they read the residuals only, as the centre means do) */
    bt.occlusion_items = m->d.occlusion > 0.0f && !plain ? nn : 0;
    if (plain || L.ground) /* every block uniform (m->fit: SPKR__FIT_NONE since the frame began), then
                              (ground) the parts' blocks fitted */
        for (b = 0; b < blocks * (size_t)L.nt; b++) m->alpha[b] = 1.0f / (float)L.nt;
    for (p = 0; p < (L.ground ? m->nparts : 1); p++) { /* the whole frame, or each part (their masks are
                        disjoint; a block two parts blend is fitted twice, from the same boxes) */
        spkr__ltf_region(&L, L.ground ? &m->part[p] : NULL);
        spkr__pool_run(m->pool, bt.occlusion_items + (plain ? 0 : L.nt), spkr__box_task_run, &bt);
        if (!plain) spkr__pool_run(m->pool, L.by1 - L.by0, spkr__ltf_fit_row, &L);
    }
    for (b = 0; b < blocks; b++) {
        const float *al = m->alpha + b * (size_t)L.nt;
        m->adapted[b] = 0;
        for (j = 0; j < L.nt; j++) /* a fallback is exactly uniform */
            if (fabsf(al[j] - 1.0f / (float)L.nt) > SPKR__ADAPTED_LIMIT) m->adapted[b] = 1;
        m->stats->blocks_fallback += m->fit[b] == SPKR__FIT_FELL_BACK;
        m->stats->blocks_agreeing += m->fit[b] == SPKR__FIT_AGREEING;
        m->stats->blocks_adapted += m->adapted[b];
    }
    L.bands = m->pool->workers > 1 ? 4 * m->pool->workers : 1;
    if (L.bands > m->height) L.bands = m->height;
    L.plain = plain && SPKR__SHORTCUT(2);
    spkr__pool_run(m->pool, L.bands, spkr__ltf_blend_band, &L);
}

/* --- step 6: denoising ------------------------------------------------- */

/* A local Wiener (Lee) filter of the LTF output: with mu and v the mean and
   variance over the 3x3 box around a pixel (clipped to the image) and s the
   noise variance expected of the output there, the pixel becomes
   mu + max(0, v - s) / v (x - mu): a box whose variance is all noise goes to
   its mean, a textured one (v >> s) keeps its detail. s = the noise model's
   variance of an STF frame at mu over the number of taps the LTF averaged
   (their errors taken as independent), times the `denoise` strength. Units:
   rates (spikes per poll) and rate^2.
   The model sees only the error in which the taps disagree, not the error
   they share (docs/mahtf.md, "Noise model": measured / model 2.23 at the
   median), so a first pass calibrates it on the frame itself: where the
   image is flattest, a box's variance is noise alone, and of pure noise v /
   s (9 samples, the box's own mean) follows chi^2_8 / 9, whose 5th
   percentile is SPKR__CALIB_P05. The 5th percentile of v / s over the
   frame's interior boxes, over SPKR__CALIB_P05, is how much the model reads
   low: s is scaled by it, clamped to [1, SPKR__CALIB_MAX]. */
#define SPKR__DENOISE_RADIUS 1 /* measured: 3x3 beat 5x5 and 7x7 (docs/mahtf.md, "Denoising") */
#define SPKR__DENOISE_BANDS 8 /* row bands on the workers (a pixel's result does not depend on them) */
/* The 5th percentile: the 10th read 1.42 on a still, noiseless frame of dense detail (the
   200x125 test scene; 0.8 dB lost), the 5th reads 1.00 there and the same elsewhere */
#define SPKR__CALIB_QUANTILE 0.05
#define SPKR__CALIB_P05 0.3036f /* chi^2_8 5th percentile (2.7326) / 9 */
/* Never more: where fine texture fills the frame its flattest boxes still hold detail (a held-out
   scene of 4-5 px grain read 3.5 and lost 2.7 dB uncapped; 2 lost it 0.12), and 2 is under the
   model's measured median shortfall */
#define SPKR__CALIB_MAX 2.0f
#define SPKR__CALIB_BINS 128   /* histogram of v / s over [0, SPKR__CALIB_MAX * SPKR__CALIB_P05), then one over */
typedef struct spkr__denoise_ctx {
    spkr__mahtf *m;
    const float *in;
    float *out;
    float *col_sum, *col_sq;           /* per pixel: the sums of its column over rows y-1..y+1 (clipped) */
    float strength;                    /* times the model's STF variance: the output's noise, rate^2 */
    int calibrate;                     /* the first pass: only the histogram of v / s, no output */
    int smoothed[SPKR__DENOISE_BANDS]; /* per band: pixels taken (mostly) to their box mean */
    unsigned hist[SPKR__DENOISE_BANDS][SPKR__CALIB_BINS + 1]; /* per band: interior boxes by v / s */
} spkr__denoise_ctx;
/* A box from the sums of its values (s) and squares (q), inv = 1 / their count: its mean
   (returned), its variance *v and the noise the model expects there *noise (rate^2). */
static inline float spkr__denoise_box(const spkr__denoise_ctx *c, float s, float q, float inv, float *v, float *noise) {
    float mu = s * inv;
    *v = q * inv - mu * mu;
    *noise = spkr__noise_var(c->m, mu) * c->strength;
    return mu;
}
/* One pixel x from its box's sums; *smoothed: 1 when it went (mostly) to the box mean, else 0. */
static inline float spkr__denoise_pixel(const spkr__denoise_ctx *c, float x, float s, float q, float inv, int *smoothed) {
    float v, noise, mu = spkr__denoise_box(c, s, q, inv, &v, &noise);
    float g = v > noise ? (v - noise) / v : 0.0f; /* v <= noise (also v <= 0 from rounding): all noise */
    *smoothed = g < 0.5f;
    return mu + g * (x - mu);
}
/* The calibration pass's count of one interior box (sums s, q of 9 values) by v / s. */
static void spkr__denoise_count(const spkr__denoise_ctx *c, float s, float q, float inv, unsigned *hist) {
    float v, noise, at;
    spkr__denoise_box(c, s, q, inv, &v, &noise);
    at = v / noise * ((float)SPKR__CALIB_BINS / (SPKR__CALIB_MAX * SPKR__CALIB_P05));
    /* noise > 0 always (the model's floor); v < 0 from rounding counts as 0, NaN (cannot happen) as over */
    hist[at < (float)SPKR__CALIB_BINS ? (at > 0.0f ? (int)at : 0) : SPKR__CALIB_BINS]++;
}
/* The rows of band `item`. The calibration pass takes the 3-row column sums
   of each row (values and squares, floats: rates are 0..1, far from float's
   rounding at the variances compared) into two whole-frame planes and counts
   the interior boxes; the output pass reads them back and takes each pixel's
   3x3 (clipped) sums from them. */
static void spkr__denoise_band(void *ctx, int item, int worker) {
    spkr__denoise_ctx *c = (spkr__denoise_ctx *)ctx;
    spkr__mahtf *m = c->m;
    const int w = m->width, h = m->height;
    int y0 = (int)((int64_t)h * item / SPKR__DENOISE_BANDS), y1 = (int)((int64_t)h * (item + 1) / SPKR__DENOISE_BANDS), y, x;
    int count = 0, sm;
    (void)worker;
    if (c->calibrate) memset(c->hist[item], 0, sizeof(c->hist[item]));
    for (y = y0; y < y1; y++) {
        const int ya = y > 0 ? y - 1 : y, yb = y < h - 1 ? y + 1 : y;
        const float *in = c->in + (size_t)y * w;
        float *out = c->out + (size_t)y * w, *cs = c->col_sum + (size_t)y * w, *cq = c->col_sq + (size_t)y * w;
        uint8_t *dec = m->decision + (size_t)y * w;
        const float rows = (float)(yb - ya + 1), inv2 = 1.0f / (2.0f * rows), inv3 = 1.0f / (3.0f * rows);
        if (c->calibrate) {
            int yy;
            for (x = 0; x < w; x++) {
                float sum = 0.0f, sq = 0.0f;
                for (yy = ya; yy <= yb; yy++) {
                    float v = c->in[(size_t)yy * w + x];
                    sum += v;
                    sq += v * v;
                }
                cs[x] = sum;
                cq[x] = sq;
            }
            if (y == 0 || y == h - 1) continue; /* interior boxes only: 9 values each */
            for (x = 1; x < w - 1; x++)
                spkr__denoise_count(c, cs[x - 1] + cs[x] + cs[x + 1], cq[x - 1] + cq[x] + cq[x + 1], inv3, c->hist[item]);
            continue;
        }
        if (w == 1) {
            out[0] = spkr__denoise_pixel(c, in[0], cs[0], cq[0], 1.0f / rows, &sm);
            dec[0] |= (uint8_t)(sm * SPKR__DECIDED_SMOOTHED);
            count += sm;
            continue;
        }
        for (x = 0; x < w; x++) { /* the box clipped at the first and last column */
            float sum, sq, inv;
            if (x > 0 && x < w - 1) {
                sum = cs[x - 1] + cs[x] + cs[x + 1];
                sq = cq[x - 1] + cq[x] + cq[x + 1];
                inv = inv3;
            } else {
                sum = x > 0 ? cs[x - 1] + cs[x] : cs[x] + cs[x + 1];
                sq = x > 0 ? cq[x - 1] + cq[x] : cq[x] + cq[x + 1];
                inv = inv2;
            }
            out[x] = spkr__denoise_pixel(c, in[x], sum, sq, inv, &sm);
            dec[x] |= (uint8_t)(sm * SPKR__DECIDED_SMOOTHED);
            count += sm;
        }
    }
    c->smoothed[item] = count;
}
static void spkr__mahtf_denoise(spkr__mahtf *m, float *rate, int taps) {
    spkr__denoise_ctx c;
    int b;
    float strength = m->d.denoise / (float)taps;
    unsigned long total = 0, seen = 0;
    float scale = 1.0f;
    c.m = m;
    c.in = rate;
    c.out = m->wsum[0]; /* a plane every frame touches (key_gray, the gather), dead after the LTF until the next frame */
    c.col_sum = m->slot[0][0]; /* a flow slot's scratch planes: dead after the refinement (step 4) */
    c.col_sq = m->slot[0][1];
    c.strength = strength;
    c.calibrate = 1;
    spkr__pool_run(m->pool, SPKR__DENOISE_BANDS, spkr__denoise_band, &c);
    {   /* the bands' histograms (integer counts: the same for any number of workers), then the 5th percentile */
        int i;
        for (b = 1; b < SPKR__DENOISE_BANDS; b++)
            for (i = 0; i <= SPKR__CALIB_BINS; i++) c.hist[0][i] += c.hist[b][i];
        for (i = 0; i <= SPKR__CALIB_BINS; i++) total += c.hist[0][i];
        for (i = 0; i <= SPKR__CALIB_BINS && total > 0; i++) {
            seen += c.hist[0][i];
            if ((double)seen >= SPKR__CALIB_QUANTILE * (double)total) { /* the bin's upper edge, over pure noise's */
                scale = (float)(i + 1) / (float)SPKR__CALIB_BINS * SPKR__CALIB_MAX;
                break;
            }
        }
        scale = scale < 1.0f ? 1.0f : (scale > SPKR__CALIB_MAX ? SPKR__CALIB_MAX : scale);
    }
    m->stats->noise_scale = scale;
    c.strength = strength * scale;
    c.calibrate = 0;
    spkr__pool_run(m->pool, SPKR__DENOISE_BANDS, spkr__denoise_band, &c);
    memcpy(rate, c.out, m->n * sizeof(float));
    for (b = 0; b < SPKR__DENOISE_BANDS; b++) m->stats->pixels_smoothed += c.smoothed[b];
    m->stats->denoised = 1;
}

/* --- one key poll -------------------------------------------------------- */

/* Taps whose centre lies in the stream (the window shrinks at the ends), and
   the trajectory knots the gather follows (the STF method keeps only the key
   tap but still follows knots -1..1). */
typedef struct spkr__taps { int ilo, ihi, klo, khi; } spkr__taps;
static spkr__taps spkr__mahtf_taps(const spkr__mahtf *m, const spkr__frames *f, int64_t k) {
    spkr__taps t;
    int64_t before = (k - f->begin) / m->T, after = f->end == SPKR__NO_END ? m->kr : (f->end - 1 - k) / m->T;
    t.ilo = before > m->kr ? -m->kr : -(int)before;
    t.ihi = after > m->kr ? m->kr : (int)after;
    t.klo = t.ilo;
    t.khi = t.ihi;
    if (m->method == SPKR_METHOD_STF) {
        t.klo = t.klo < -1 ? -1 : t.klo;
        t.khi = t.khi > 1 ? 1 : t.khi;
        t.ilo = t.ihi = 0;
    }
    return t;
}

static spkr_result spkr__mahtf_stage(spkr__mahtf *m, const spkr_recon_desc *rd, int done) {
    if (rd->progress && rd->progress(rd->progress_user, done, 5)) return SPKR_ERROR_CANCELLED;
    (void)m;
    return SPKR_OK;
}

/* Reconstructs key poll k into rate (spikes per poll, 0..1). */
static spkr_result spkr__mahtf_frame(spkr__mahtf *m, const spkr__frames *f, int64_t k, const spkr_recon_desc *rd,
                                     float *rate) {
    spkr__taps tp = spkr__mahtf_taps(m, f, k);
    int i, moving = tp.klo != tp.khi, refining, refine_tested, denoising;
    size_t n = m->n, z;
    float q;
    spkr_result r;
    m->stats->taps = tp.ihi - tp.ilo + 1;
    m->key_ready = 0;
    m->partial = 0;
    m->ltf_ground = 0;
    m->static_lit = 0;
    /* the noise model is measured only for its consumers: the refinement test and the denoising */
    denoising = m->method == SPKR_METHOD_MAHTF && m->d.denoise > 0.0f;
    memset(m->decision, 0, n);
    memset(m->fit, SPKR__FIT_NONE, (size_t)m->bw * (size_t)m->bh); /* no LTF: no fit */
    memset(m->adapted, 0, (size_t)m->bw * (size_t)m->bh);
    m->frame_done = 1;
    if ((r = spkr__mahtf_stage(m, rd, 1)) != SPKR_OK) return r;
    /* 1-2: coarse frames and motion from the key to every knot */
    if (moving && !m->d.force_full) {
        int st = 0;
        if ((r = spkr__mahtf_is_static(m, f, k, tp.klo, tp.khi, &st)) != SPKR_OK) return r;
        if (st) { moving = 0; m->stats->is_static = 1; }
    }
    for (i = tp.klo; i <= tp.khi && !moving; i++) { /* no motion, full confidence (moving: spkr__motion_task_run) */
        if (i == 0) continue;
        memset(m->ku[i + m->kr], 0, n * sizeof(float));
        memset(m->kv[i + m->kr], 0, n * sizeof(float));
        for (z = 0; z < n; z++) m->kc[i + m->kr][z] = 1.0f;
    }
    if (moving && (r = spkr__mahtf_coarse_motion(m, f, k, tp.klo, tp.khi)) != SPKR_OK) return r;
    m->still = !moving; /* every knot is zero: the gather samples at pixel centres */
    if ((r = spkr__mahtf_stage(m, rd, 2)) != SPKR_OK) return r;
    /* 3: aligned STF frames */
    spkr__mahtf_gather(m, f, k, tp.ilo, tp.ihi, tp.klo, tp.khi, &q);
    refining = m->method == SPKR_METHOD_MAHTF && moving && !m->d.no_refine && (m->d.refine > 0 || m->d.force_full) &&
               tp.ihi > tp.ilo;
    refine_tested = refining && !m->d.force_full; /* force_full refines without the test */
    if (denoising || refine_tested) spkr__noise_measure(m, tp.ilo, tp.ihi, q);
    if ((r = spkr__mahtf_stage(m, rd, 3)) != SPKR_OK) return r;
    /* 4: refined motion on the STF frames */
    if (refining) {
        if (refine_tested && !spkr__mahtf_needs_refinement(m, tp.ilo, tp.ihi)) {
            m->stats->refine_skipped = 1;
        } else {
            if ((r = spkr__mahtf_refine(m, k, tp.ilo, tp.ihi)) != SPKR_OK) return r;
            m->stats->refined = 1;
            spkr__mahtf_gather(m, f, k, tp.ilo, tp.ihi, tp.klo, tp.khi, &q);
            if (denoising) spkr__noise_measure(m, tp.ilo, tp.ihi, q); /* of the better aligned taps */
        }
    }
    if ((r = spkr__mahtf_stage(m, rd, 4)) != SPKR_OK) return r;
    /* 5: long-term filtering */
    if (m->method != SPKR_METHOD_STF && tp.ihi > tp.ilo) spkr__mahtf_ltf(m, tp.ilo, tp.ihi, q, rate);
    else memcpy(rate, m->acc[m->kr], n * sizeof(float));
    /* 6: denoising */
    if (denoising && m->stats->noise_bins > 0) /* not on the bound */
        spkr__mahtf_denoise(m, rate, tp.ihi - tp.ilo + 1);
    for (z = 0; z < n; z++) { /* spikes per poll: 0..1; NaN (cannot happen, but never leaves) -> 0 */
        float v = rate[z];
        m->stats->pixels_tap_dropped += (m->decision[z] & SPKR__DECIDED_TAP_DROPPED) != 0;
        rate[z] = v > 0.0f ? (v < 1.0f ? v : 1.0f) : 0.0f;
    }
    return spkr__mahtf_stage(m, rd, 5);
}

/* ======================================================================== */
/* 7. Reconstruction: one streaming reconstructor for every method          */
/* ======================================================================== */
/* The one place a method is chosen. Holds a ring of the last frames pushed
   (history + latency + 1 polls and SPKR__RECON_SLACK more), presents them to
   sections 4 and 6 as an spkr__frames window, and keeps each method's state
   from one poll to the next (TFP window counts, the TFI state, the filters'
   caches). */

#define SPKR__RECON_SLACK 16 /* frames a source may push ahead of the next poll it wants */

static const char *const spkr__method_names[SPKR_METHOD_COUNT] = {NULL, "tfi", "tfp", "stf", "ltf", "mahtf"};
static const char *const spkr__preset_names[SPKR_PRESET_COUNT] = {NULL, "fast", "balanced", "quality"};

/* Names of enum values 1..count-1 (0 = default, named as `fallback`). */
static const char *spkr__enum_name(const char *const *names, int count, int v, int fallback) {
    if (v == 0) v = fallback;
    return v > 0 && v < count ? names[v] : NULL;
}
static spkr_result spkr__enum_parse(const char *const *names, int count, const char *name, int *out) {
    int i;
    for (i = 1; name && i < count; i++)
        if (!strcmp(name, names[i])) { *out = i; return SPKR_OK; }
    return SPKR_ERROR_INVALID_ARGUMENT;
}
SPKRDEF const char *spkr_method_name(spkr_method m) {
    return spkr__enum_name(spkr__method_names, SPKR_METHOD_COUNT, (int)m, SPKR_METHOD_MAHTF);
}
SPKRDEF spkr_result spkr_method_parse(const char *name, spkr_method *out) {
    int v;
    if (!out || spkr__enum_parse(spkr__method_names, SPKR_METHOD_COUNT, name, &v) != SPKR_OK) return SPKR_ERROR_INVALID_ARGUMENT;
    *out = (spkr_method)v;
    return SPKR_OK;
}
SPKRDEF const char *spkr_preset_name(spkr_preset p) {
    return spkr__enum_name(spkr__preset_names, SPKR_PRESET_COUNT, (int)p, SPKR_PRESET_BALANCED);
}
SPKRDEF spkr_result spkr_preset_parse(const char *name, spkr_preset *out) {
    int v;
    if (!out || spkr__enum_parse(spkr__preset_names, SPKR_PRESET_COUNT, name, &v) != SPKR_OK) return SPKR_ERROR_INVALID_ARGUMENT;
    *out = (spkr_preset)v;
    return SPKR_OK;
}

static int spkr__is_filter(spkr_method m) { return m == SPKR_METHOD_STF || m == SPKR_METHOD_LTF || m == SPKR_METHOD_MAHTF; }

SPKRDEF spkr_result spkr_recon_resolve(const spkr_recon_desc *in, spkr_recon_desc *out) {
    spkr_recon_desc d;
    spkr_result r;
    if (!in || !out) return SPKR_ERROR_INVALID_ARGUMENT;
    d = *in;
    if ((r = spkr__check_size(d.width, d.height)) != SPKR_OK) return r;
    if (d.method == SPKR_METHOD_DEFAULT) d.method = SPKR_METHOD_MAHTF;
    if (d.method <= SPKR_METHOD_DEFAULT || d.method >= SPKR_METHOD_COUNT) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d.preset == SPKR_PRESET_DEFAULT) d.preset = SPKR_PRESET_BALANCED;
    if (d.preset <= SPKR_PRESET_DEFAULT || d.preset >= SPKR_PRESET_COUNT) return SPKR_ERROR_INVALID_ARGUMENT;
    if ((r = spkr__tfi_resolve(&in->tfi, &d.tfi.cycles, &d.tfi.search)) != SPKR_OK) return r;
    if ((r = spkr__tfp_resolve(&in->tfp, &d.tfp.window)) != SPKR_OK) return r;
    if ((r = spkr__mahtf_resolve(d.preset, &in->mahtf, &d.mahtf)) != SPKR_OK) return r;
    if (!(d.white_rate >= 0.0f && d.white_rate <= 1.0f)) return SPKR_ERROR_INVALID_ARGUMENT; /* also NaN */
    if (d.workers < 0 || d.workers > SPKR__MAX_WORKERS) return SPKR_ERROR_INVALID_ARGUMENT;
    if (d.workers == 0) d.workers = spkr__cpu_count();
    memset(&d.mahtf.flow.allocator, 0, sizeof(d.mahtf.flow.allocator));
    *out = d;
    return SPKR_OK;
}

/* Polls before and after a poll that its method reads. */
static void spkr__recon_reach(const spkr_recon_desc *d, int *before, int *after) {
    if (d->method == SPKR_METHOD_TFP) {
        *before = d->tfp.window / 2;
        *after = d->tfp.window - d->tfp.window / 2 - 1;
    } else if (d->method == SPKR_METHOD_TFI) {
        *before = d->tfi.search;
        *after = d->tfi.search - 1;
    } else {
        spkr__mahtf_reach(&d->mahtf, d->method, &d->tfi, before, after);
    }
}

struct spkr__recon {
    spkr__pool pool;             /* first: its threads hold its address, which never moves */
    spkr_allocator allocator;
    void *raw;                   /* the allocation of the buffers below */
    uint8_t *ring;               /* slots frames of frame_bytes */
    int64_t slots, start;        /* ring size; slot of poll `first` */
    int64_t first, count;        /* polls [first, first + count) held */
    size_t frame_bytes, n;
    int finished;
    /* the methods' states */
    spkr__window_count tfp;      /* TFP: counts of the last window */
    spkr__tfi tfi;               /* TFI */
    float *table;                /* TFI rates of the codes (entries) */
    uint32_t entries;            /* 0: too many codes for a table */
    spkr__mahtf mahtf;           /* STF, LTF, MAHTF */
    int has_mahtf;
    float *rate;                 /* n: for spkr_recon_frame_gray */
};

static spkr__frames spkr__recon_frames(const spkr_recon *r) {
    const struct spkr__recon *I = r->impl;
    spkr__frames f;
    f.bits = I->ring;
    f.frame_bytes = I->frame_bytes;
    f.width = r->width;
    f.height = r->height;
    f.first = I->first;
    f.count = I->count;
    f.begin = 0;
    f.end = r->end_poll >= 0 ? r->end_poll : SPKR__NO_END;
    f.start = I->start;
    f.slots = I->slots;
    return f;
}

SPKRDEF void spkr_recon_free(spkr_recon *r) {
    struct spkr__recon *I;
    spkr_allocator al;
    if (!r || !r->impl) return;
    I = r->impl;
    al = I->allocator;
    spkr__pool_stop(&I->pool);
    if (I->has_mahtf) spkr__mahtf_free(&I->mahtf, &al);
    spkr__free(&al, I->raw);
    spkr__free(&al, I);
    r->impl = NULL;
}

SPKRDEF spkr_result spkr_recon_init(spkr_recon *r, const spkr_recon_desc *desc) {
    spkr_recon nr;
    struct spkr__recon *I;
    spkr__layout l;
    spkr__tfi_layout tl;
    size_t at_ring, at_counts = 0, at_table = 0, at_rate;
    unsigned char *base;
    int before, after, R = 1;
    spkr_result res;
    if (!r || !desc) return SPKR_ERROR_INVALID_ARGUMENT;
    memset(&nr, 0, sizeof(nr));
    if ((res = spkr_recon_resolve(desc, &nr.desc)) != SPKR_OK) return res;
    nr.width = nr.desc.width;
    nr.height = nr.desc.height;
    spkr__recon_reach(&nr.desc, &before, &after);
    nr.history = before;
    nr.latency = after;
    nr.end_poll = -1;
    nr.white_rate = nr.desc.white_rate;
    I = (struct spkr__recon *)spkr__calloc(&nr.desc.allocator, 1, sizeof(*I));
    if (!I) return SPKR_ERROR_OUT_OF_MEMORY;
    I->allocator = nr.desc.allocator;
    I->n = (size_t)nr.width * (size_t)nr.height;
    I->frame_bytes = spkr__packed_bytes(I->n);
    I->slots = (int64_t)before + after + 1 + SPKR__RECON_SLACK;
    /* the buffers */
    memset(&l, 0, sizeof(l));
    at_ring = spkr__layout_add(&l, (size_t)I->slots, I->frame_bytes);
    if (nr.desc.method == SPKR_METHOD_TFP) at_counts = spkr__layout_add(&l, I->n, sizeof(uint16_t));
    if (nr.desc.method == SPKR_METHOD_TFI) {
        R = nr.desc.tfi.cycles < nr.desc.tfi.search ? nr.desc.tfi.cycles : nr.desc.tfi.search;
        I->entries = (uint32_t)(2 + (2 * R - 1) * (2 * nr.desc.tfi.search - 1) + 2 * nr.desc.tfi.search + 1);
        if (I->entries > SPKR__TFI_TABLE_MAX) I->entries = 0;
        spkr__tfi_plan(&l, &tl, R, I->n);
        at_table = spkr__layout_add(&l, I->entries, sizeof(float));
    }
    at_rate = spkr__layout_add(&l, I->n, sizeof(float));
    base = spkr__layout_alloc(&l, &I->allocator, &I->raw);
    if (!base) {
        spkr__free(&I->allocator, I);
        return l.overflow ? SPKR_ERROR_TOO_BIG : SPKR_ERROR_OUT_OF_MEMORY;
    }
    I->ring = base + at_ring;
    I->rate = (float *)(base + at_rate);
    if (nr.desc.method == SPKR_METHOD_TFP) {
        I->tfp.counts = (uint16_t *)(base + at_counts);
        I->tfp.lo = I->tfp.hi = 0;
    }
    if (nr.desc.method == SPKR_METHOD_TFI) {
        spkr__tfi_bind(&I->tfi, base, &tl, nr.desc.tfi.cycles, nr.desc.tfi.search, I->n);
        I->table = (float *)(base + at_table);
    }
    nr.impl = I;
    /* workers for the methods that share out their work */
    spkr__pool_start(&I->pool, nr.desc.method == SPKR_METHOD_TFP ? 1 : nr.desc.workers);
    nr.desc.workers = I->pool.workers;
    if (spkr__is_filter(nr.desc.method)) {
        res = spkr__mahtf_init(&I->mahtf, &nr.desc.mahtf, nr.desc.method, &nr.desc.tfi, nr.width, nr.height, &I->pool,
                               &r->stats, &I->allocator);
        if (res != SPKR_OK) {
            spkr_recon_free(&nr);
            return res;
        }
        I->has_mahtf = 1;
    }
    *r = nr;
    if (I->has_mahtf) I->mahtf.stats = &r->stats; /* the caller's struct, not the local copy */
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_recon_start_at(spkr_recon *r, int64_t poll) {
    if (!r || !r->impl || poll < 0 || r->impl->count > 0 || r->end_poll >= 0) return SPKR_ERROR_INVALID_ARGUMENT;
    r->impl->first = poll;
    r->next_poll = poll;
    r->want = poll == 0 ? 0 : poll + r->history; /* the first poll whose window is all there */
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_recon_push(spkr_recon *r, const uint8_t *frame_bits) {
    struct spkr__recon *I;
    int64_t slot;
    if (!r || !r->impl || !frame_bits || r->end_poll >= 0) return SPKR_ERROR_INVALID_ARGUMENT;
    I = r->impl;
    if (I->count == I->slots) { /* full: the oldest frame makes room */
        I->first++;
        I->count--;
        if (++I->start == I->slots) I->start = 0;
    }
    slot = I->start + I->count;
    if (slot >= I->slots) slot -= I->slots;
    memcpy(I->ring + (size_t)slot * I->frame_bytes, frame_bits, I->frame_bytes);
    I->count++;
    r->next_poll++;
    return SPKR_OK;
}

SPKRDEF int spkr_recon_push_fn(void *user, const uint8_t *frame_bits, int64_t index) {
    spkr_recon *r = (spkr_recon *)user;
    const struct spkr__recon *I;
    int64_t needed;
    (void)index;
    if (spkr_recon_push(r, frame_bits) != SPKR_OK) return 1;
    I = r->impl;
    needed = r->want - r->history < 0 ? 0 : r->want - r->history;
    return I->count == I->slots && I->first >= needed; /* full, and the oldest frame still needed */
}

SPKRDEF spkr_result spkr_recon_finish(spkr_recon *r) {
    if (!r || !r->impl) return SPKR_ERROR_INVALID_ARGUMENT;
    if (r->end_poll < 0) r->end_poll = r->next_poll;
    return SPKR_OK;
}

/* The polls [lo, hi) poll p reads, clipped to the stream. */
static void spkr__recon_window(const spkr_recon *r, int64_t p, int64_t *lo, int64_t *hi) {
    *lo = p - r->history < 0 ? 0 : p - r->history;
    *hi = p + r->latency + 1;
    if (r->end_poll >= 0 && *hi > r->end_poll) *hi = r->end_poll;
}

SPKRDEF spkr_result spkr_recon_ready(const spkr_recon *r, int64_t poll) {
    const struct spkr__recon *I;
    int64_t lo, hi;
    if (!r || !r->impl) return SPKR_ERROR_INVALID_ARGUMENT;
    I = r->impl;
    if (poll < 0 || (r->end_poll >= 0 && poll >= r->end_poll)) return SPKR_ERROR_OUT_OF_RANGE;
    spkr__recon_window(r, poll, &lo, &hi);
    if (lo < I->first) return SPKR_ERROR_OUT_OF_RANGE; /* before the start, or dropped */
    if (hi > I->first + I->count) return SPKR_ERROR_NOT_READY;
    return SPKR_OK;
}

/* The white rate, estimated from the window of the first poll reconstructed. */
static void spkr__recon_exposure(spkr_recon *r, const spkr__frames *f, int64_t p) {
    int64_t lo, hi;
    if (r->white_rate > 0.0f) return;
    spkr__recon_window(r, p, &lo, &hi);
    r->white_rate = spkr__auto_white(f, lo, hi, &r->impl->allocator);
}

SPKRDEF spkr_result spkr_recon_frame(spkr_recon *r, int64_t poll, float *rate) {
    struct spkr__recon *I;
    spkr__frames f;
    spkr_result res;
    if (!r || !r->impl || !rate) return SPKR_ERROR_INVALID_ARGUMENT;
    if ((res = spkr_recon_ready(r, poll)) != SPKR_OK) return res;
    I = r->impl;
    f = spkr__recon_frames(r);
    memset(&r->stats, 0, sizeof(r->stats));
    spkr__recon_exposure(r, &f, poll);
    if (r->desc.method == SPKR_METHOD_TFP) {
        int64_t lo, hi;
        spkr__tfp_polls(&f, poll, r->desc.tfp.window, &lo, &hi);
        spkr__window_count_move(&I->tfp, &f, lo, hi);
        spkr__counts_to_rate(I->tfp.counts, I->n, hi - lo, rate);
    } else if (r->desc.method == SPKR_METHOD_TFI) {
        if (I->entries) spkr__tfi_table(&I->tfi, &f, poll, I->table, I->entries);
        spkr__tfi_advance(&I->tfi, &f, poll, NULL, 4, rate, I->entries ? I->table : NULL, &I->pool);
    } else { /* the motion-aligned filters */
        /* a nearly empty stream: avoid a gray scale of millions for the flows */
        I->mahtf.gs = 255.0f / (r->white_rate > 1e-3f ? r->white_rate : 1e-3f);
        res = spkr__mahtf_frame(&I->mahtf, &f, poll, &r->desc, rate);
    }
    if (res == SPKR_OK) r->want = poll + 1;
    return res;
}

SPKRDEF spkr_result spkr_recon_frame_gray(spkr_recon *r, int64_t poll, uint8_t *gray) {
    spkr_result res;
    if (!r || !r->impl || !gray) return SPKR_ERROR_INVALID_ARGUMENT;
    if ((res = spkr_recon_frame(r, poll, r->impl->rate)) != SPKR_OK) return res;
    spkr_rate_to_gray(r->impl->rate, r->impl->n, r->white_rate, gray);
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_recon_decision_map(const spkr_recon *r, uint8_t *rgb) {
    static const uint8_t colour[5][3] = {{110, 110, 110}, {235, 200, 20}, {210, 40, 210}, {230, 40, 40}, {90, 150, 230}}; /* see the declaration */
    const spkr__mahtf *m;
    int x, y, w, h, border;
    if (!r || !r->impl || !rgb || !r->impl->has_mahtf || r->desc.method != SPKR_METHOD_MAHTF) return SPKR_ERROR_INVALID_ARGUMENT;
    m = &r->impl->mahtf;
    if (!m->frame_done) return SPKR_ERROR_INVALID_ARGUMENT;
    w = m->width;
    h = m->height;
    border = r->stats.is_static ? 1 : (r->stats.refined ? 2 : 0);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            size_t z = (size_t)y * w + x, b = (size_t)(y / m->d.block) * m->bw + (size_t)(x / m->d.block);
            int ground = m->ltf_ground, p;
            int kind;
            for (p = 0; ground && p < m->nparts; p++) ground = !spkr__rect_holds(&m->part[p], x, y);
            kind = (m->decision[z] & SPKR__DECIDED_TAP_DROPPED) ? 3
                       : ground ? 0 /* the still ground of a partly static frame: the plain average */
                       : m->fit[b] == SPKR__FIT_FELL_BACK ? 2
                       : m->fit[b] == SPKR__FIT_AGREEING ? 4 /* uniform weights, no fit */
                       : m->adapted[b] ? 1 : 0;
            int bright = (m->decision[z] & SPKR__DECIDED_SMOOTHED) != 0, c;
            uint8_t *o = rgb + 3 * z;
            for (c = 0; c < 3; c++) o[c] = (uint8_t)(bright ? colour[kind][c] : colour[kind][c] / 2);
            if (border && (x < 4 || y < 4 || x >= w - 4 || y >= h - 4)) {
                o[0] = 0; o[1] = border == 2 ? 200 : 0; o[2] = border == 1 ? 230 : 0;
            }
            for (p = 0; r->stats.pixels_static > 0 && p < m->nparts; p++) { /* each moving part's outline */
                const spkr__rect *pr = &m->part[p];
                if (spkr__rect_holds(pr, x, y) && (x < pr->x0 + 2 || x >= pr->x1 - 2 || y < pr->y0 + 2 || y >= pr->y1 - 2)) {
                    o[0] = 0; o[1] = 200; o[2] = 230;
                }
            }
        }
    return SPKR_OK;
}

SPKRDEF spkr_result spkr_reconstruct(const spkr_stream *s, int poll, const spkr_recon_desc *desc, float *rate) {
    spkr_recon_desc d;
    spkr_recon r;
    spkr_result res;
    int t;
    if (!s || !s->bits || !desc || !rate) return SPKR_ERROR_INVALID_ARGUMENT;
    if (poll < 0 || poll >= s->frames) return SPKR_ERROR_OUT_OF_RANGE;
    d = *desc;
    if (d.width == 0 && d.height == 0) { d.width = s->width; d.height = s->height; }
    if (d.width != s->width || d.height != s->height) return SPKR_ERROR_INVALID_ARGUMENT;
    if ((res = spkr_recon_init(&r, &d)) != SPKR_OK) return res;
    t = poll - r.history < 0 ? 0 : poll - r.history;
    res = spkr_recon_start_at(&r, t);
    for (; res == SPKR_OK && spkr_recon_ready(&r, poll) == SPKR_ERROR_NOT_READY; t++) {
        if (t == s->frames) res = spkr_recon_finish(&r);
        else res = spkr_recon_push(&r, s->bits + (size_t)t * s->frame_bytes);
    }
    if (res == SPKR_OK) res = spkr_recon_frame(&r, poll, rate);
    spkr_recon_free(&r);
    return res;
}

/* ======================================================================== */
/* 8. Camera capture                                                        */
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
    {
        spkr_decoder_desc dd;
        dd.format = desc->format;
        dd.allocator = desc->allocator;
        r = spkr_decoder_init(&nf.dec, &dd);
    }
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
/* 9. Evaluation                                                            */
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
