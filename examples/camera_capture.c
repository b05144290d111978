/* camera_capture.c - capture frames from a spike camera on USB HID (or from a
   raw capture file), write them as a .dat file as they arrive, reconstruct
   them live, and say what was lost on the way.

   usage: camera_capture VID:PID FRAMES OUT.dat [options]
          camera_capture --file RAW.bin FRAMES OUT.dat [options]
     VID:PID           hex USB ids of the device (e.g. 1d6b:0104)
     OUT.dat           the frames in the PKU layout (no tags, first row = bottom),
                       which `spikerecon info` reads; "-" for none
     --path P          open this hidapi device path instead of VID:PID
     --serial S        the device with this serial number
     --file RAW        read raw tagged rows from a file instead (no device)
     --report-skip N   leading bytes of each HID report that are not data (e.g. 1: a report id)
     --no-tags         the source sends plain .dat frames (no row tags)
     --strict          also drop the first frame after lost bytes (see docs/camera.md)
     --live OUT.y4m    reconstruct while capturing: every --every N-th poll (default 100)
                       as a frame of a gray YUV4MPEG2 video (ffmpeg, mpv and VLC play it)
     --method M        tfi, tfp, stf, ltf or mahtf (default tfp, the cheapest: bench-decode
                       measures its cost per poll)
     --rate R          spikes per poll of white (default: estimated from the first frames)
   The stream is raw 400x250 with 16 tag bits per row (52-byte rows), tags
   holding the row number (the library's default check). Frames go from the
   framer straight into the reconstructor (spkr_recon_push_fn); memory does
   not grow with FRAMES. Both outputs are written to NAME.tmp and renamed at
   the end; a failed capture leaves neither behind.
   Exit status: 0 all frames captured, 1 usage, 2 no device / capture failed.

   Build (Debian: apt-get install libhidapi-dev):
     cc -DSPIKERECON_WITH_HIDAPI -I/usr/include/hidapi examples/camera_capture.c examples/camera_io.c \
        -lhidapi-hidraw -lm -pthread
   Without SPIKERECON_WITH_HIDAPI only --file works. */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include "camera_io.h" /* the replay transport and the statistics line, shared with `spikerecon camera` */
#ifdef SPIKERECON_WITH_HIDAPI
#include <hidapi.h> /* hid_init / hid_exit: the application's, not the library's */
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* An output written to NAME.tmp, renamed over NAME only when all went well. */
typedef struct output { const char *name; char tmp[4096]; FILE *f; } output;

static int output_open(output *o, const char *name) {
    o->name = name;
    o->f = NULL;
    if (!name) return 1;
    if (snprintf(o->tmp, sizeof(o->tmp), "%s.tmp", name) >= (int)sizeof(o->tmp)) return 0;
    o->f = fopen(o->tmp, "wb");
    return o->f != NULL;
}
/* Closes; renames when ok, else removes. Returns whether the file is in place. */
static int output_close(output *o, int ok) {
    if (!o->f) return !o->name;
    if (fclose(o->f) != 0) ok = 0;
    o->f = NULL;
    if (ok && rename(o->tmp, o->name) == 0) return 1;
    remove(o->tmp);
    return 0;
}

typedef struct capture {
    spkr_recon r;
    int live;                /* reconstructing */
    int64_t next;            /* next poll to reconstruct */
    int every;
    uint8_t *gray, *stored;
    size_t stored_bytes;
    spkr_format out_format;
    output dat, y4m;
    int frames, want, y4m_frames, header_done;
    spkr_result err;
    const char *what;        /* what failed */
} capture;

/* Reconstructs every wanted poll that is ready and appends it to the video. */
static void reconstruct_ready(capture *c) {
    while (c->err == SPKR_OK && spkr_recon_ready(&c->r, c->next) == SPKR_OK) {
        size_t n = (size_t)c->r.width * c->r.height;
        if ((c->err = spkr_recon_frame_gray(&c->r, c->next, c->gray)) != SPKR_OK) { c->what = "reconstruct"; return; }
        if (!c->header_done) {
            if (fprintf(c->y4m.f, "YUV4MPEG2 W%d H%d F25:1 Ip A1:1 Cmono\n", c->r.width, c->r.height) < 0) {
                c->err = SPKR_ERROR_IO;
                c->what = "write the video";
                return;
            }
            c->header_done = 1;
        }
        if (fputs("FRAME\n", c->y4m.f) < 0 || fwrite(c->gray, 1, n, c->y4m.f) != n) {
            c->err = SPKR_ERROR_IO;
            c->what = "write the video";
            return;
        }
        c->y4m_frames++;
        c->next += c->every;
    }
    c->r.want = c->next; /* the frames between are not wanted: the reconstructor may drop them */
}

/* Each frame from the framer: to the .dat file and into the reconstructor. */
static int on_frame(void *user, const uint8_t *frame, int64_t index) {
    capture *c = (capture *)user;
    (void)index;
    if (c->dat.f) {
        if ((c->err = spkr_encode_frame(&c->out_format, frame, c->stored)) != SPKR_OK ||
            fwrite(c->stored, 1, c->stored_bytes, c->dat.f) != c->stored_bytes) {
            if (c->err == SPKR_OK) c->err = SPKR_ERROR_IO;
            c->what = "write the frames";
            return 1;
        }
    }
    if (c->live) {
        /* never refused: poll `want` is reconstructed as soon as it is ready, so the
           reconstructor's window always holds the frames it needs */
        if ((c->err = spkr_recon_push(&c->r, frame)) != SPKR_OK) { c->what = "reconstruct"; return 1; }
        reconstruct_ready(c);
    }
    c->frames++;
    return c->err != SPKR_OK || c->frames >= c->want;
}

static int usage(void) {
    fprintf(stderr, "usage: camera_capture VID:PID FRAMES OUT.dat [--path P] [--serial S] [--report-skip N] [--no-tags] [--strict]\n"
                    "                      [--live OUT.y4m [--every N] [--method M] [--rate R]]\n"
                    "       camera_capture --file RAW.bin FRAMES OUT.dat [same options]   (OUT.dat may be -)\n");
    return 1;
}

int main(int argc, char **argv) {
    spkr_camera_desc cd = SPKR_ZERO_INIT;
    spkr_camera cam;
    spkr_capture_stats st;
    spkr_recon_desc rd = SPKR_ZERO_INIT;
    capture cap;
    spkr_result r = SPKR_OK;
    camera_replay raw;
    char text[256];
    const char *file = NULL, *live = NULL, *dat;
    unsigned vid = 0, pid = 0;
    int frames, a, idle = 0, status = 0, opened = 0, ok, have_raw = 0;
    double rate = 0.0;

    if (argc < 4) return usage();
    memset(&cap, 0, sizeof(cap));
    rd.method = SPKR_METHOD_TFP;
    cap.every = 100;
    cd.framer.format.row_tag_bits = 16; /* raw 400x250 camera rows: 50 data bytes + 2 tag bytes */
    if (!strcmp(argv[1], "--file")) {
        if (argc < 5) return usage();
        file = argv[2];
        argv++;
        argc--;
    } else if (sscanf(argv[1], "%x:%x", &vid, &pid) != 2 || vid > 0xFFFF || pid > 0xFFFF) {
        fprintf(stderr, "camera_capture: '%s' is not VID:PID (hex, e.g. 1d6b:0104)\n", argv[1]);
        return 1;
    }
    frames = atoi(argv[2]);
    if (frames <= 0) { fprintf(stderr, "camera_capture: FRAMES must be > 0\n"); return 1; }
    dat = strcmp(argv[3], "-") ? argv[3] : NULL;
    for (a = 4; a < argc; a++) {
        if (!strcmp(argv[a], "--path") && a + 1 < argc) cd.path = argv[++a];
        else if (!strcmp(argv[a], "--serial") && a + 1 < argc) cd.serial = argv[++a];
        else if (!strcmp(argv[a], "--report-skip") && a + 1 < argc) cd.report_skip_bytes = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--no-tags")) cd.framer.format.row_tag_bits = 0;
        else if (!strcmp(argv[a], "--strict")) cd.framer.strict = 1;
        else if (!strcmp(argv[a], "--live") && a + 1 < argc) live = argv[++a];
        else if (!strcmp(argv[a], "--every") && a + 1 < argc) cap.every = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--rate") && a + 1 < argc) rate = atof(argv[++a]);
        else if (!strcmp(argv[a], "--method") && a + 1 < argc) {
            if (spkr_method_parse(argv[++a], &rd.method) != SPKR_OK) {
                fprintf(stderr, "camera_capture: --method: '%s' is not one of tfi, tfp, stf, ltf, mahtf\n", argv[a]);
                return 1;
            }
        } else return usage();
    }
    if (cap.every < 1 || !(rate >= 0.0 && rate <= 1.0)) return usage();
    cd.vendor_id = (unsigned short)vid;
    cd.product_id = (unsigned short)pid;
    if (file) {
        if (camera_replay_open(&raw, file) != 0) { fprintf(stderr, "camera_capture: cannot open %s\n", file); return 2; }
        have_raw = 1;
        cd.read_fn = camera_replay_read; /* 0 at the end of the file: the reader returns */
        cd.read_user = &raw;
    }

#ifdef SPIKERECON_WITH_HIDAPI
    if (!file && hid_init() != 0) { /* the application owns hid_init / hid_exit */
        fprintf(stderr, "camera_capture: hid_init failed\n");
        return 2;
    }
#endif
    r = spkr_camera_open(&cam, &cd);
    if (r != SPKR_OK) {
        fprintf(stderr, "camera_capture: %s (%s)\n", spkr_camera_error(&cam), spkr_result_string(r));
        status = 2;
        goto done;
    }
    opened = 1;
    cap.want = frames;
    cap.out_format.width = cam.framer.dec.format.width;
    cap.out_format.height = cam.framer.dec.format.height;
    cap.out_format.orientation = cam.framer.dec.format.orientation; /* what reading OUT.dat undoes */
    if (spkr_format_frame_bytes(&cap.out_format, &cap.stored_bytes) != SPKR_OK ||
        !(cap.stored = (uint8_t *)malloc(cap.stored_bytes))) {
        fprintf(stderr, "camera_capture: out of memory\n");
        status = 2;
        goto done;
    }
    if (live) {
        rd.width = cap.out_format.width;
        rd.height = cap.out_format.height;
        rd.white_rate = (float)rate;
        if ((r = spkr_recon_init(&cap.r, &rd)) != SPKR_OK ||
            !(cap.gray = (uint8_t *)malloc((size_t)rd.width * rd.height))) {
            fprintf(stderr, "camera_capture: cannot reconstruct: %s\n", spkr_result_string(r == SPKR_OK ? SPKR_ERROR_OUT_OF_MEMORY : r));
            status = 2;
            goto done;
        }
        cap.live = 1;
        cap.r.want = 0; /* the first poll of the video */
    }
    if (!output_open(&cap.dat, dat) || !output_open(&cap.y4m, live)) {
        fprintf(stderr, "camera_capture: cannot write %s\n", cap.dat.name && !cap.dat.f ? cap.dat.tmp : cap.y4m.tmp);
        status = 2;
        goto done;
    }
    /* read until enough frames, a device error, or 3 s (a file: its end) without data */
    while (cap.frames < frames && cap.err == SPKR_OK && idle < (file ? 1 : 3)) {
        int got = 0;
        r = spkr_camera_read(&cam, on_frame, &cap, frames - cap.frames, 1000, &got);
        if (r != SPKR_OK) break;
        idle = got == 0 ? idle + 1 : 0;
    }
    if (cap.live && cap.err == SPKR_OK) { /* the stream ended: its last polls become ready */
        spkr_recon_finish(&cap.r);
        reconstruct_ready(&cap);
    }
    spkr_camera_stats(&cam, &st);
    camera_stats_text(text, sizeof(text), &st);
    printf("%s\n", text);
    if (r != SPKR_OK) {
        fprintf(stderr, "camera_capture: %s (%s)\n", spkr_camera_error(&cam), spkr_result_string(r));
        status = 2;
    } else if (cap.err != SPKR_OK) {
        fprintf(stderr, "camera_capture: cannot %s: %s\n", cap.what ? cap.what : "capture", spkr_result_string(cap.err));
        status = 2;
    } else if (cap.frames < frames) {
        fprintf(stderr, "camera_capture: only %d of %d frames arrived\n", cap.frames, frames);
        status = 2;
    }
done:
    ok = status == 0;
    if (!output_close(&cap.dat, ok) && dat && ok) { fprintf(stderr, "camera_capture: cannot write %s\n", dat); status = 2; ok = 0; }
    if (!output_close(&cap.y4m, ok) && live && ok) { fprintf(stderr, "camera_capture: cannot write %s\n", live); status = 2; }
    if (status == 0) {
        if (dat) printf("wrote %d frames to %s\n", cap.frames, dat);
        if (live) printf("reconstructed %d frames (%s, every %d polls, white %.4f) to %s\n", cap.y4m_frames,
                         spkr_method_name(rd.method), cap.every, cap.r.white_rate, live);
    }
    if (cap.live) spkr_recon_free(&cap.r);
    free(cap.gray);
    free(cap.stored);
    if (opened) spkr_camera_close(&cam);
#ifdef SPIKERECON_WITH_HIDAPI
    if (!file) hid_exit();
#endif
    if (have_raw) camera_replay_close(&raw);
    return status;
}
