/* cmd_camera.c - `spikerecon camera`: list HID devices, or record a spike
   camera's frames to a .dat file while a live preview image is refreshed
   every N ms. Only in a build with hidapi (make CAMERA=1, the default when
   hidapi is installed).

   Two threads. The recorder (the calling thread) reads the camera through
   the library's reader and framer, writes every frame as it arrives and
   offers it to a bounded queue; it never waits for the preview: a frame the
   queue has no room for is dropped from the preview only, and counted. The
   preview thread feeds the frames it gets to a streaming reconstructor (a
   gap left by dropped frames restarts it at the next frame) and every
   --preview-ms writes the newest poll it can reconstruct, each image a
   checked output (cli_out) of its own renamed over the last one at once
   (cli_out_commit: a viewer never sees half an image). The recording is a
   checked output too, flushed after every read and committed when the
   recording ends, however it ends: a signal (Ctrl-C) stops it at the next
   frame and the file then holds every frame received; a failed preview does
   not cost the recording. */
#define _POSIX_C_SOURCE 200809L
#define _FILE_OFFSET_BITS 64
#include "cli.h"
#include "camera_io.h"
#include <hidapi.h>
#include <errno.h>
#include <stddef.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* --- the bounded queue from the recorder to the preview -------------------- */

typedef struct frame_queue {
    pthread_mutex_t lock;
    pthread_cond_t changed;
    uint8_t *frames;            /* capacity slots of frame_bytes (upright packed frames) */
    int64_t *polls;             /* the poll of each slot */
    size_t frame_bytes;
    int capacity, head, count;
    int closed;                 /* the recording ended: no more frames */
    int64_t offered, dropped;   /* frames offered, and those dropped for lack of room */
} frame_queue;

static int queue_init(frame_queue *q, int capacity, size_t frame_bytes) {
    memset(q, 0, sizeof(*q));
    q->frames = (uint8_t *)malloc((size_t)capacity * frame_bytes);
    q->polls = (int64_t *)malloc((size_t)capacity * sizeof(int64_t));
    if (!q->frames || !q->polls || pthread_mutex_init(&q->lock, NULL) != 0) {
        free(q->frames);
        free(q->polls);
        return -1;
    }
    if (pthread_cond_init(&q->changed, NULL) != 0) {
        pthread_mutex_destroy(&q->lock);
        free(q->frames);
        free(q->polls);
        return -1;
    }
    q->capacity = capacity;
    q->frame_bytes = frame_bytes;
    return 0;
}

static void queue_free(frame_queue *q) {
    pthread_cond_destroy(&q->changed);
    pthread_mutex_destroy(&q->lock);
    free(q->frames);
    free(q->polls);
}

/* The recorder's side: copies the frame in, or counts it dropped when full.
   Never waits longer than the copy of one frame under the lock. */
static void queue_offer(frame_queue *q, const uint8_t *frame, int64_t poll) {
    pthread_mutex_lock(&q->lock);
    q->offered++;
    if (q->count == q->capacity) q->dropped++;
    else {
        int slot = (q->head + q->count) % q->capacity;
        memcpy(q->frames + (size_t)slot * q->frame_bytes, frame, q->frame_bytes);
        q->polls[slot] = poll;
        q->count++;
        pthread_cond_signal(&q->changed);
    }
    pthread_mutex_unlock(&q->lock);
}

static void queue_close(frame_queue *q) {
    pthread_mutex_lock(&q->lock);
    q->closed = 1;
    pthread_cond_broadcast(&q->changed);
    pthread_mutex_unlock(&q->lock);
}

/* The preview's side: waits for a frame (with hold, until the queue is
   closed), copies it out. Returns 0 when closed and empty. */
static int queue_take(frame_queue *q, uint8_t *frame, int64_t *poll, int hold) {
    int got = 0;
    pthread_mutex_lock(&q->lock);
    while (!q->closed && (q->count == 0 || hold)) pthread_cond_wait(&q->changed, &q->lock);
    if (q->count > 0) {
        memcpy(frame, q->frames + (size_t)q->head * q->frame_bytes, q->frame_bytes);
        *poll = q->polls[q->head];
        q->head = (q->head + 1) % q->capacity;
        q->count--;
        got = 1;
    }
    pthread_mutex_unlock(&q->lock);
    return got;
}

/* --- the preview thread -------------------------------------------------- */

typedef struct preview {
    frame_queue queue;
    const char *path;           /* PREVIEW.png, .pgm or .pfm */
    cli_frame_out format;       /* the image format the name gives */
    int interval_ms;
    int hold;                   /* --stall-preview: start only once the recording ended */
    spkr_recon_desc desc;       /* white_rate fixed once estimated, so restarts do not flicker */
    int width, height;
    int64_t images;             /* preview images written */
    int64_t restarts;           /* reconstructor restarts after a gap */
    int64_t last_poll;          /* poll of the last image written, -1 when none */
    int write_failed;           /* an image could not be written (cli_out said why): no more are tried */
    spkr_result error;          /* the reconstructor's failure, SPKR_OK if none */
} preview;

/* Writes poll `poll` of the reconstructor as the preview image. */
static void preview_write(preview *p, spkr_recon *r, int64_t poll, float *rate) {
    static cli_out o; /* one image at a time, from this thread only; 64 KiB, so not on its stack */
    spkr_result e;
    if (p->write_failed) return;
    if ((e = spkr_recon_frame(r, poll, rate)) != SPKR_OK) { p->error = e; return; }
    if (cli_out_open(&o, p->path, -1) != CLI_OK || cli_frame_out_write(&p->format, &o, rate, r->white_rate) != CLI_OK ||
        cli_out_commit(&o) != CLI_OK) {
        p->write_failed = 1;
        return;
    }
    p->images++;
    p->last_poll = poll;
}

static void *preview_main(void *arg) {
    preview *p = (preview *)arg;
    size_t n = (size_t)p->width * (size_t)p->height;
    uint8_t *frame = (uint8_t *)malloc(p->queue.frame_bytes);
    float *rate = (float *)malloc(n * sizeof(float));
    spkr_recon r;
    int have = 0;
    int64_t poll, expect = -1, target = -1;
    double last = cli_seconds();
    if (!frame || !rate) p->error = SPKR_ERROR_OUT_OF_MEMORY;
    while (p->error == SPKR_OK && queue_take(&p->queue, frame, &poll, p->hold)) {
        if (!have || poll != expect) { /* the first frame, or a gap left by dropped frames */
            if (have) { spkr_recon_free(&r); p->restarts++; }
            have = 0;
            if ((p->error = spkr_recon_init(&r, &p->desc)) != SPKR_OK) break;
            have = 1;
            if ((p->error = spkr_recon_start_at(&r, poll)) != SPKR_OK) break;
            target = -1;
        }
        if ((p->error = spkr_recon_push(&r, frame)) != SPKR_OK) break;
        expect = poll + 1;
        if (target < 0 && (cli_seconds() - last) * 1000.0 >= p->interval_ms) target = poll; /* the newest frame */
        if (target >= 0) {
            spkr_result ready = spkr_recon_ready(&r, target);
            if (ready == SPKR_ERROR_OUT_OF_RANGE) target = -1; /* too close to a restart: the next frame's turn */
            else if (ready == SPKR_OK) {
                preview_write(p, &r, target, rate);
                if (p->desc.white_rate == 0.0f) p->desc.white_rate = r.white_rate;
                last = cli_seconds();
                target = -1;
            }
        }
    }
    /* the recording ended: its last frame becomes ready, and is the last image */
    if (have && p->error == SPKR_OK && (p->error = spkr_recon_finish(&r)) == SPKR_OK && r.next_poll > 0 &&
        spkr_recon_ready(&r, r.next_poll - 1) == SPKR_OK)
        preview_write(p, &r, r.next_poll - 1, rate);
    if (have) spkr_recon_free(&r);
    free(frame);
    free(rate);
    return NULL;
}

/* --- the recorder ------------------------------------------------------- */

typedef struct recorder {
    cli_out out;                /* OUT.dat, when out_path is set */
    const char *out_path;       /* NULL without --record */
    spkr_format out_format;     /* the PKU layout reading undoes */
    uint8_t *stored;            /* one stored frame */
    size_t stored_bytes;
    preview *pv;                /* NULL without --preview */
    int64_t frames, max_frames; /* max_frames 0: no limit */
    int failed;                 /* a write failed (cli_out said why): stop */
} recorder;

static int record_frame(void *user, const uint8_t *frame, int64_t index) {
    recorder *rc = (recorder *)user;
    (void)index;
    if (rc->out_path) {
        if (spkr_encode_frame(&rc->out_format, frame, rc->stored) != SPKR_OK ||
            cli_out_write(&rc->out, rc->stored, rc->stored_bytes) != CLI_OK) {
            rc->failed = 1;
            return 1;
        }
    }
    if (rc->pv) queue_offer(&rc->pv->queue, frame, rc->frames);
    rc->frames++;
    return cli_interrupted() || (rc->max_frames > 0 && rc->frames >= rc->max_frames);
}

static int list_devices(void) {
    struct hid_device_info *all, *d;
    int n = 0;
    if (hid_init() != 0) return cli_data_error("camera: hid_init failed");
    all = hid_enumerate(0, 0);
    for (d = all; d; d = d->next, n++)
        printf("%04x:%04x  serial %ls  %ls %ls  %s\n", d->vendor_id, d->product_id,
               d->serial_number ? d->serial_number : L"-", d->manufacturer_string ? d->manufacturer_string : L"",
               d->product_string ? d->product_string : L"", d->path ? d->path : "");
    hid_free_enumeration(all);
    hid_exit();
    if (n == 0) printf("no HID devices found (plugged in? readable by this user? see docs/camera.md)\n");
    return fflush(stdout) == 0 && !ferror(stdout) ? CLI_OK : cli_data_error("stdout: cannot write");
}

typedef struct camera_args {
    spkr_camera_desc cd;        /* --serial, --path, --strict */
    const char *replay, *record, *preview;
    int list, vid, pid, skip, preview_ms, queue, hold, max_frames;
    double seconds;
} camera_args;

/* --vid, --pid: a USB id in hex */
static int parse_usb_id(const cli_option *opt, const char *value, void *target) {
    camera_args *a = (camera_args *)target;
    char *end;
    long v = strtol(value, &end, 16);
    if (end == value || *end || v < 0 || v > 0xFFFF)
        return cli_usage_error("%s: '%s' is not a hex USB id (e.g. 1d6b)", opt->name, value), 0;
    if (!strcmp(opt->name, "--vid")) a->vid = (int)v;
    else a->pid = (int)v;
    return 1;
}

#define CAM(field) offsetof(camera_args, field)
static const cli_option camera_options[] = {
    {"--list", NULL, NULL, "the HID devices, then nothing else", CLI_OPT_FLAG, CAM(list), 0, 0, NULL, NULL},
    {"--vid", NULL, "HEX", "the camera's USB vendor id", CLI_OPT_CALL, 0, 0, 0, NULL, parse_usb_id},
    {"--pid", NULL, "HEX", "the camera's USB product id", CLI_OPT_CALL, 0, 0, 0, NULL, parse_usb_id},
    {"--serial", NULL, "S", "the camera's serial number, among several", CLI_OPT_STRING, CAM(cd.serial), 0, 0, NULL, NULL},
    {"--path", NULL, "P", "the camera's HID device path (instead of --vid/--pid)", CLI_OPT_STRING, CAM(cd.path), 0, 0, NULL,
     NULL},
    {"--replay", NULL, "RAW", "a raw capture replayed as the camera (instead of a device)",
     CLI_OPT_STRING, CAM(replay), 0, 0, NULL, NULL},
    {"--record", NULL, "OUT.dat", "the frames recorded to a spike file", CLI_OPT_STRING, CAM(record), 0, 0, NULL, NULL},
    {"--seconds", NULL, "S", "record for S seconds (default: until Ctrl-C or the end of a replay)", CLI_OPT_DOUBLE,
     CAM(seconds), 0.001, 1e7, NULL, NULL},
    {"--frames", NULL, "N", "record N frames", CLI_OPT_INT, CAM(max_frames), 1, CLI_MAX_POLL, NULL, NULL},
    {"--preview", NULL, "PREVIEW.png", "a live preview image (.png, .pgm or .pfm) replaced every --preview-ms",
     CLI_OPT_STRING, CAM(preview), 0, 0, NULL, NULL},
    {"--preview-ms", NULL, "MS", "milliseconds between preview images (500)", CLI_OPT_INT, CAM(preview_ms), 0, 3600000, NULL,
     NULL},
    {"--queue", NULL, "N", "frames the preview's queue holds; more are dropped from the preview only (256)", CLI_OPT_INT,
     CAM(queue), 1, 65536, NULL, NULL},
    {"--stall-preview", NULL, NULL, "the preview starts only once the recording ended (a test of the queue)", CLI_OPT_FLAG,
     CAM(hold), 0, 0, NULL, NULL},
    {"--report-skip", NULL, "N", "bytes skipped at the start of each HID report (0)", CLI_OPT_INT, CAM(skip), 0, 1023, NULL,
     NULL},
    {"--strict", NULL, NULL, "also drop the first frame found after dropped bytes (it may hold garbage)",
     CLI_OPT_FLAG, CAM(cd.framer.strict), 0, 0, NULL, NULL},
};
static const cli_group camera_group = {"options", camera_options, CLI_COUNT(camera_options)};

const cli_command cli_cmd_camera = {
    "camera",
    "--list\n"
    "--vid HEX --pid HEX [--serial S] | --path P | --replay RAW [--record OUT.dat] [--preview PREVIEW.png] [options]",
    "record a spike camera's frames to a .dat file while a live preview image is refreshed (a build with hidapi)",
    "at least one of --record and --preview; a camera's raw rows have 16 tag bits (--row-tags 16 by default),\n"
    "  and the preview reconstructs with --method tfp by default\n",
    {&camera_group, &cli_stream_format_group, &cli_recon_group, NULL},
    NULL,
};

int cmd_camera(int argc, char **argv) {
    static camera_args a;
    cli_stream_options so;
    spkr_camera cam;
    spkr_capture_stats st;
    spkr_recon_desc rd;
    void *targets[] = {&a, &so, &rd};
    static recorder rc; /* its cli_out holds a 64 KiB buffer: not on the stack */
    preview pv;
    static cli_files files;
    camera_replay replay;
    pthread_t thread;
    int status = CLI_OK, have_replay = 0, have_hid = 0, have_cam = 0, have_queue = 0, have_thread = 0;
    double t0, last_progress;
    spkr_result r = SPKR_OK;
    char text[256];

    cli_stream_options_default(&so);
    so.format.row_tag_bits = 16; /* raw 400x250 camera rows: 50 data bytes + 2 tag bytes */
    cli_recon_desc_default(&rd);
    rd.method = SPKR_METHOD_TFP; /* the cheapest preview; any method works */
    memset(&rc, 0, sizeof(rc));
    memset(&pv, 0, sizeof(pv));
    memset(&a, 0, sizeof(a));
    a.vid = a.pid = -1;
    a.preview_ms = 500;
    a.queue = 256;
    if (!cli_parse(&cli_cmd_camera, argc, argv, targets, NULL, &status)) return status;
    rc.out_path = a.record;
    if (a.list) return list_devices();
    if ((a.replay != NULL) + (a.cd.path != NULL) + (a.vid >= 0 || a.pid >= 0) != 1 || (a.vid >= 0) != (a.pid >= 0) ||
        (!rc.out_path && !a.preview))
        return cli_usage(&cli_cmd_camera);
    /* nothing read is replaced, and the two outputs are two files */
    cli_files_init(&files);
    if (a.replay) cli_files_input(&files, "the capture being replayed", a.replay);
    if (rc.out_path) cli_files_output(&files, "--record", rc.out_path, -1, 0, 1);
    if (a.preview) cli_files_output(&files, "--preview", a.preview, -1, 0, 1);
    if ((status = cli_files_check(&files)) != CLI_OK) return status;
    if (a.preview) { /* the image format by the extension, as reconstruct's -o (the frame size is the stream's) */
        if (cli_frame_is_video(a.preview))
            return cli_usage_error("--preview: '%s': an image replaced in place: .png, .pgm or .pfm", a.preview);
        if ((status = cli_frame_out_init(&pv.format, a.preview, 8, so.format.width, so.format.height, 0)) != CLI_OK)
            return status;
    }
    a.cd.framer.format = so.format;
    a.cd.vendor_id = (unsigned short)(a.vid < 0 ? 0 : a.vid);
    a.cd.product_id = (unsigned short)(a.pid < 0 ? 0 : a.pid);
    a.cd.report_skip_bytes = a.skip;
    rc.max_frames = a.max_frames;

    /* the source first: a missing device leaves nothing behind */
    if (a.replay) {
        if (camera_replay_open(&replay, a.replay) != 0) {
            status = cli_data_error("%s: cannot read: %s", a.replay, strerror(errno));
            goto done;
        }
        have_replay = 1;
        a.cd.read_fn = camera_replay_read;
        a.cd.read_user = &replay;
    } else {
        if (hid_init() != 0) { status = cli_data_error("camera: hid_init failed"); goto done; }
        have_hid = 1;
    }
    if ((r = spkr_camera_open(&cam, &a.cd)) != SPKR_OK) {
        if (r == SPKR_ERROR_DEVICE)
            status = cli_data_error("camera: no camera: %s (plugged in? readable by this user? `spikerecon camera --list` "
                                    "shows the devices)", spkr_camera_error(&cam));
        else status = cli_usage_error("camera: %s (%s)", spkr_camera_error(&cam), spkr_result_string(r));
        goto done;
    }
    have_cam = 1;
    if (camera_recording_format(&cam, &rc.out_format, &rc.stored, &rc.stored_bytes) != 0) {
        status = cli_data_error("camera: out of memory");
        goto done;
    }
    if (a.preview) {
        pv.path = a.preview;
        pv.interval_ms = a.preview_ms;
        pv.hold = a.hold;
        pv.width = rc.out_format.width;
        pv.height = rc.out_format.height;
        pv.last_poll = -1;
        pv.desc = rd;
        pv.desc.width = pv.width;
        pv.desc.height = pv.height;
        if (queue_init(&pv.queue, a.queue, cam.framer.dec.frame_bytes) != 0) {
            status = cli_data_error("camera: out of memory (--queue %d)", a.queue);
            goto done;
        }
        have_queue = 1;
        { /* refused here rather than in the thread: options that do not fit together */
            spkr_recon probe;
            if ((r = spkr_recon_init(&probe, &pv.desc)) != SPKR_OK) { status = cli_recon_error("camera: preview", r); goto done; }
            spkr_recon_free(&probe);
        }
        rc.pv = &pv;
    }
    if (rc.out_path && (status = cli_out_open(&rc.out, rc.out_path, -1)) != CLI_OK) goto done;
    if (rc.pv) {
        sigset_t block, old;
        int e;
        sigemptyset(&block); /* signals go to the recorder, whose read they end */
        sigaddset(&block, SIGINT);
        sigaddset(&block, SIGTERM);
        sigaddset(&block, SIGHUP);
        pthread_sigmask(SIG_BLOCK, &block, &old);
        e = pthread_create(&thread, NULL, preview_main, &pv);
        pthread_sigmask(SIG_SETMASK, &old, NULL);
        if (e != 0) { status = cli_data_error("camera: cannot start the preview thread: %s", strerror(e)); goto done; }
        have_thread = 1;
    }

    /* record until --seconds, --frames, a signal, the end of a replay, or a failure */
    t0 = last_progress = cli_seconds();
    while (!cli_interrupted() && !rc.failed && (a.seconds <= 0.0 || cli_seconds() - t0 < a.seconds) &&
           (a.max_frames == 0 || rc.frames < a.max_frames) && !(have_replay && replay.ended)) {
        int got = 0;
        if ((r = spkr_camera_read(&cam, record_frame, &rc, 64, 100, &got)) != SPKR_OK) break;
        if (got > 0 && rc.out_path && !rc.failed && cli_out_flush(&rc.out) != CLI_OK) rc.failed = 1; /* on disk as it comes */
        if (cli_seconds() - last_progress >= 1.0) {
            double dt = cli_seconds() - t0;
            last_progress = cli_seconds();
            cli_progress("camera: %lld frames, %.0f s, %.0f frames/s", (long long)rc.frames, dt, rc.frames / dt);
        }
    }
    cli_progress_end();
    if (have_thread) { queue_close(&pv.queue); pthread_join(thread, NULL); have_thread = 0; }
    spkr_camera_stats(&cam, &st);
    camera_stats_text(text, sizeof(text), &st);
    if (rc.failed) status = CLI_DATA; /* cli_out said why */
    else if (r != SPKR_OK && rc.frames == 0) status = cli_data_error("camera: %s (%s)", spkr_camera_error(&cam), spkr_result_string(r));
    else if (rc.frames == 0) status = cli_data_error("camera: no frame arrived (%s)", text);
    else {
        if (r != SPKR_OK) /* a device that fails mid-way: the frames so far are whole and kept */
            status = cli_data_error("camera: the camera failed after %lld frames: %s (%s); the frames received are kept",
                                    (long long)rc.frames, spkr_camera_error(&cam), spkr_result_string(r));
        printf("camera: %lld frames in %.2f s; %s\n", (long long)rc.frames, cli_seconds() - t0, text);
        if (rc.out_path) { /* kept now, even if the preview failed or a signal ended the recording */
            if (cli_out_close(&rc.out) != CLI_OK || cli_out_commit(&rc.out) != CLI_OK) status = CLI_DATA;
            else printf("camera: recorded %lld frames to %s\n", (long long)rc.frames, rc.out_path);
        }
        if (rc.pv) {
            printf("camera: preview: %lld images (last: poll %lld) to %s; %lld of %lld frames dropped from the preview "
                   "(its queue holds %d), %lld restarts\n",
                   (long long)pv.images, (long long)pv.last_poll, pv.path, (long long)pv.queue.dropped,
                   (long long)pv.queue.offered, a.queue, (long long)pv.restarts);
            if (pv.error != SPKR_OK) status = cli_data_error("camera: preview: %s", spkr_result_string(pv.error));
            else if (pv.write_failed) status = CLI_DATA; /* cli_out said why */
        }
        if (cli_interrupted()) cli_note("camera: interrupted after %lld frames; %s holds every frame received",
                                        (long long)rc.frames, rc.out_path ? rc.out_path : "nothing");
    }
done:
    if (have_thread) { queue_close(&pv.queue); pthread_join(thread, NULL); }
    /* a recording not committed is removed by cli_finish: nothing is left behind */
    if (have_queue) queue_free(&pv.queue);
    cli_frame_out_free(&pv.format);
    free(rc.stored);
    if (have_cam) spkr_camera_close(&cam);
    if (have_hid) hid_exit();
    if (have_replay) camera_replay_close(&replay);
    return status; /* main's cli_finish checks stdout */
}
