/* camera_capture.c - capture frames from a spike camera on USB HID (or from a
   raw capture file) into a .dat file, and say what was lost on the way.

   usage: camera_capture VID:PID FRAMES OUT.dat [options]
          camera_capture --file RAW.bin FRAMES OUT.dat [options]
     VID:PID           hex USB ids of the device (e.g. 1d6b:0104)
     --path P          open this hidapi device path instead of VID:PID
     --serial S        the device with this serial number
     --file RAW        read raw tagged rows from a file instead (no device)
     --report-skip N   leading bytes of each HID report that are not data (e.g. 1: a report id)
     --no-tags         the source sends plain .dat frames (no row tags)
     --strict          also drop the first frame after lost bytes (see docs/camera.md)
   The stream is raw 400x250 with 16 tag bits per row (52-byte rows), tags
   holding the row number (the library's default check). OUT.dat is written in
   the PKU layout (no tags, first row = bottom), which `spikerecon info` reads.
   Exit status: 0 all frames captured, 1 usage, 2 no device / capture failed.

   Build (Debian: apt-get install libhidapi-dev):
     cc -DSPIKERECON_WITH_HIDAPI -I/usr/include/hidapi examples/camera_capture.c -lhidapi-hidraw -lm
   Without SPIKERECON_WITH_HIDAPI only --file works. */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#ifdef SPIKERECON_WITH_HIDAPI
#include <hidapi.h> /* hid_init / hid_exit: the application's, not the library's */
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct capture { spkr_stream s; int want; spkr_result r; } capture;

static int on_frame(void *user, const uint8_t *frame, int64_t index) {
    capture *c = (capture *)user;
    (void)index;
    c->r = spkr_stream_append(&c->s, frame);
    return c->r != SPKR_OK || c->s.frames >= c->want;
}

static int file_read(void *user, uint8_t *buf, int size, int timeout_ms) {
    FILE *f = (FILE *)user;
    size_t got = fread(buf, 1, (size_t)size, f);
    (void)timeout_ms;
    if (got == 0 && ferror(f)) return -1;
    return (int)got; /* 0 at the end: the reader returns */
}

static int usage(void) {
    fprintf(stderr, "usage: camera_capture VID:PID FRAMES OUT.dat [--path P] [--serial S] [--report-skip N] [--no-tags] [--strict]\n"
                    "       camera_capture --file RAW.bin FRAMES OUT.dat [--no-tags] [--strict]\n");
    return 1;
}

int main(int argc, char **argv) {
    spkr_camera_desc cd;
    spkr_camera cam;
    spkr_capture_stats st;
    spkr_format out_format;
    capture cap;
    spkr_result r;
    FILE *raw = NULL;
    const char *file = NULL;
    unsigned vid = 0, pid = 0;
    int frames, a, idle = 0, status = 0;

    if (argc < 4) return usage();
    memset(&cd, 0, sizeof(cd));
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
    for (a = 4; a < argc; a++) {
        if (!strcmp(argv[a], "--path") && a + 1 < argc) cd.path = argv[++a];
        else if (!strcmp(argv[a], "--serial") && a + 1 < argc) cd.serial = argv[++a];
        else if (!strcmp(argv[a], "--report-skip") && a + 1 < argc) cd.report_skip_bytes = atoi(argv[++a]);
        else if (!strcmp(argv[a], "--no-tags")) cd.framer.format.row_tag_bits = 0;
        else if (!strcmp(argv[a], "--strict")) cd.framer.strict = 1;
        else return usage();
    }
    cd.vendor_id = (unsigned short)vid;
    cd.product_id = (unsigned short)pid;
    if (file) {
        raw = fopen(file, "rb");
        if (!raw) { fprintf(stderr, "camera_capture: cannot open %s\n", file); return 2; }
        cd.read_fn = file_read;
        cd.read_user = raw;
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

    memset(&cap, 0, sizeof(cap));
    cap.want = frames;
    if (spkr_stream_init(&cap.s, cam.framer.dec.format.width, cam.framer.dec.format.height, NULL) != SPKR_OK ||
        spkr_stream_reserve(&cap.s, frames) != SPKR_OK) {
        fprintf(stderr, "camera_capture: out of memory for %d frames\n", frames);
        spkr_camera_close(&cam);
        status = 2;
        goto done;
    }
    /* read until enough frames, a device error, or 3 s (a file: its end) without data */
    while (cap.s.frames < frames && cap.r == SPKR_OK && idle < (file ? 1 : 3)) {
        int got = 0;
        r = spkr_camera_read(&cam, on_frame, &cap, frames - cap.s.frames, 1000, &got);
        if (r != SPKR_OK) break;
        idle = got == 0 ? idle + 1 : 0;
    }
    spkr_camera_stats(&cam, &st);
    printf("frames %lld, bytes %llu, dropped bytes %llu, resyncs %lld, frames lost (estimate) %lld\n",
           (long long)st.frames_out, (unsigned long long)st.bytes_in, (unsigned long long)st.bytes_dropped,
           (long long)st.resyncs, (long long)st.frames_dropped);
    if (r != SPKR_OK) {
        fprintf(stderr, "camera_capture: %s (%s)\n", spkr_camera_error(&cam), spkr_result_string(r));
        status = 2;
    } else if (cap.r != SPKR_OK) {
        fprintf(stderr, "camera_capture: %s\n", spkr_result_string(cap.r));
        status = 2;
    } else if (cap.s.frames < frames) {
        fprintf(stderr, "camera_capture: only %d of %d frames arrived\n", cap.s.frames, frames);
        status = 2;
    }
    memset(&out_format, 0, sizeof(out_format));
    out_format.orientation = cam.framer.dec.format.orientation; /* what reading OUT.dat undoes */
    spkr_camera_close(&cam);
    if (cap.s.frames > 0) {
        r = spkr_encode_file(argv[3], &cap.s, &out_format, 0, -1);
        if (r != SPKR_OK) {
            fprintf(stderr, "camera_capture: %s: %s\n", argv[3], spkr_result_string(r));
            status = 2;
        } else {
            printf("wrote %d frames to %s\n", cap.s.frames, argv[3]);
        }
    }
    spkr_stream_free(&cap.s);
done:
#ifdef SPIKERECON_WITH_HIDAPI
    if (!file) hid_exit();
#endif
    if (raw) fclose(raw);
    return status;
}
