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
   framer straight into the reconstructor (spkr_recon_push); memory does
   not grow with FRAMES. Both outputs go through the tool's checked output
   files (examples/cli.c): a temporary beside each, every write checked,
   renamed only when the whole capture succeeded; a failed or interrupted
   capture (SIGINT, SIGTERM) leaves neither behind and earlier files as they
   were. "-" for OUT.dat writes no .dat.
   Exit status: 0 all frames captured, 1 usage, 2 no device / capture failed /
   a write failed.

   Build (Debian: apt-get install libhidapi-dev libstb-dev):
     cc -DSPIKERECON_WITH_HIDAPI -I/usr/include/hidapi -isystem /usr/include/stb examples/camera_capture.c \
        examples/camera_io.c examples/cli.c examples/cli_image.c build/stb_impl.o -lhidapi-hidraw -lm -pthread
   Without SPIKERECON_WITH_HIDAPI only --file works. */
#define SPIKERECON_IMPLEMENTATION
#include "cli.h"
#include "camera_io.h" /* the replay transport and the statistics line, shared with `spikerecon camera` */
#ifdef SPIKERECON_WITH_HIDAPI
#include <hidapi.h> /* hid_init / hid_exit: the application's, not the library's */
#endif
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct capture {
    spkr_recon r;
    int live;                /* reconstructing */
    int64_t next;            /* next poll to reconstruct */
    int every;
    uint8_t *gray, *stored;
    size_t stored_bytes;
    spkr_format out_format;
    cli_out dat, y4m;
    int has_dat;
    int frames, want, y4m_frames, header_done;
    spkr_result err;
    const char *what;        /* what failed (a write failure is reported by cli_out) */
    int status;              /* CLI_DATA once a write failed */
} capture;

/* Reconstructs every wanted poll that is ready and appends it to the video. */
static void reconstruct_ready(capture *c) {
    while (c->err == SPKR_OK && spkr_recon_ready(&c->r, c->next) == SPKR_OK) {
        size_t n = (size_t)c->r.width * c->r.height;
        if ((c->err = spkr_recon_frame_gray(&c->r, c->next, c->gray)) != SPKR_OK) { c->what = "reconstruct"; return; }
        if (!c->header_done) {
            char head[96];
            int len = snprintf(head, sizeof(head), "YUV4MPEG2 W%d H%d F25:1 Ip A1:1 Cmono\n", c->r.width, c->r.height);
            if ((c->status = cli_out_write(&c->y4m, head, (size_t)len)) != CLI_OK) { c->err = SPKR_ERROR_IO; return; }
            c->header_done = 1;
        }
        if ((c->status = cli_out_write(&c->y4m, "FRAME\n", 6)) != CLI_OK ||
            (c->status = cli_out_write(&c->y4m, c->gray, n)) != CLI_OK) {
            c->err = SPKR_ERROR_IO;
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
    if (cli_interrupted()) { c->err = SPKR_ERROR_CANCELLED; c->what = "capture (interrupted)"; return 1; }
    if (c->has_dat) {
        if ((c->err = spkr_encode_frame(&c->out_format, frame, c->stored)) != SPKR_OK) { c->what = "encode a frame"; return 1; }
        if ((c->status = cli_out_write(&c->dat, c->stored, c->stored_bytes)) != CLI_OK) { c->err = SPKR_ERROR_IO; return 1; }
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
    return cli_usage_error("usage: camera_capture VID:PID FRAMES OUT.dat [--path P] [--serial S] [--report-skip N] [--no-tags] [--strict]\n"
                           "                      [--live OUT.y4m [--every N] [--method M] [--rate R]]\n"
                           "       camera_capture --file RAW.bin FRAMES OUT.dat [same options]   (OUT.dat may be -)\n"
                           "  FRAMES and --every 1..2147483647, --report-skip 0..64, --rate 0..1 (0: estimated)");
}

int main(int argc, char **argv) {
    spkr_camera_desc cd = SPKR_ZERO_INIT;
    spkr_camera cam;
    spkr_capture_stats st;
    spkr_recon_desc rd = SPKR_ZERO_INIT;
    static capture cap;
    static cli_files files;
    spkr_result r = SPKR_OK;
    camera_replay raw;
    char text[256];
    const char *file = NULL, *live = NULL, *dat;
    unsigned vid = 0, pid = 0;
    int frames = 0, a, idle = 0, status = CLI_OK, opened = 0, used = 0, have_raw = 0;
    double rate = 0.0;

    cli_program = "camera_capture";
    if (argc < 4) return usage();
    rd.method = SPKR_METHOD_TFP;
    cap.every = 100;
    cd.framer.format.row_tag_bits = 16; /* raw 400x250 camera rows: 50 data bytes + 2 tag bytes */
    if (!strcmp(argv[1], "--file")) {
        if (argc < 5) return usage();
        file = argv[2];
        argv++;
        argc--;
    } else if (sscanf(argv[1], "%x:%x%n", &vid, &pid, &used) != 2 || argv[1][used] || vid > 0xFFFF || pid > 0xFFFF)
        return cli_usage_error("'%s' is not VID:PID (hex, e.g. 1d6b:0104)", argv[1]);
    if (!cli_parse_int("FRAMES", argv[2], 1, CLI_MAX_POLL, &frames)) return CLI_USAGE;
    dat = strcmp(argv[3], "-") ? argv[3] : NULL;
    for (a = 4; a < argc; a++) {
        const char *o = argv[a], *val = a + 1 < argc ? argv[a + 1] : NULL;
        int ok = 1, takes = 1;
        if (!strcmp(o, "--no-tags")) { cd.framer.format.row_tag_bits = 0; takes = 0; }
        else if (!strcmp(o, "--strict")) { cd.framer.strict = 1; takes = 0; }
        else if (!val) return usage();
        else if (!strcmp(o, "--path")) cd.path = val;
        else if (!strcmp(o, "--serial")) cd.serial = val;
        else if (!strcmp(o, "--live")) live = val;
        else if (!strcmp(o, "--report-skip")) ok = cli_parse_int(o, val, 0, 64, &cd.report_skip_bytes);
        else if (!strcmp(o, "--every")) ok = cli_parse_int(o, val, 1, CLI_MAX_POLL, &cap.every);
        else if (!strcmp(o, "--rate")) ok = cli_parse_double(o, val, 0.0, 1.0, &rate);
        else if (!strcmp(o, "--method")) {
            if (spkr_method_parse(val, &rd.method) != SPKR_OK)
                return cli_usage_error("--method: '%s' is not one of tfi, tfp, stf, ltf, mahtf", val);
        } else return usage();
        if (!ok) return CLI_USAGE;
        a += takes;
    }
    if (live && !strcmp(live, "-")) return cli_usage_error("--live: give a file (stdout carries the statistics)");
    /* nothing read is replaced, and the two outputs are two files */
    cli_files_init(&files);
    cli_files_input(&files, "the raw capture being read", file);
    if (dat) cli_files_output(&files, "OUT.dat", dat, -1, 0, 1);
    if (live) cli_files_output(&files, "--live", live, -1, 0, 1);
    if ((status = cli_files_check(&files)) != CLI_OK) return status;
    cd.vendor_id = (unsigned short)vid;
    cd.product_id = (unsigned short)pid;
    if (file) {
        if (camera_replay_open(&raw, file) != 0) return cli_data_error("%s: cannot read: %s", file, strerror(errno));
        have_raw = 1;
        cd.read_fn = camera_replay_read; /* 0 at the end of the file: the reader returns */
        cd.read_user = &raw;
    }
    cli_catch_signals(); /* a stopped capture removes its temporaries, then dies of the signal */

#ifdef SPIKERECON_WITH_HIDAPI
    if (!file && hid_init() != 0) { /* the application owns hid_init / hid_exit */
        if (have_raw) camera_replay_close(&raw);
        return cli_data_error("hid_init failed");
    }
#endif
    r = spkr_camera_open(&cam, &cd);
    if (r != SPKR_OK) {
        status = cli_data_error("%s (%s)", spkr_camera_error(&cam), spkr_result_string(r));
        goto done;
    }
    opened = 1;
    cap.want = frames;
    if (camera_recording_format(&cam, &cap.out_format, &cap.stored, &cap.stored_bytes) != 0) {
        status = cli_data_error("out of memory");
        goto done;
    }
    if (live) {
        rd.width = cap.out_format.width;
        rd.height = cap.out_format.height;
        rd.white_rate = (float)rate;
        if ((r = spkr_recon_init(&cap.r, &rd)) != SPKR_OK ||
            !(cap.gray = (uint8_t *)malloc((size_t)rd.width * rd.height))) {
            status = cli_data_error("cannot reconstruct: %s", spkr_result_string(r == SPKR_OK ? SPKR_ERROR_OUT_OF_MEMORY : r));
            goto done;
        }
        cap.live = 1;
        cap.r.want = 0; /* the first poll of the video */
    }
    cap.has_dat = dat != NULL;
    if ((dat && (status = cli_out_open(&cap.dat, dat, -1)) != CLI_OK) ||
        (live && (status = cli_out_open(&cap.y4m, live, -1)) != CLI_OK))
        goto done;
    /* read until enough frames, a device error, or 3 s (a file: its end) without data */
    while (cap.frames < frames && cap.err == SPKR_OK && idle < (file ? 1 : 3) && !cli_interrupted()) {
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
    if (cap.status != CLI_OK) status = cap.status; /* a write failed: cli_out said so */
    else if (r != SPKR_OK) status = cli_data_error("%s (%s)", spkr_camera_error(&cam), spkr_result_string(r));
    else if (cap.err != SPKR_OK)
        status = cli_data_error("cannot %s: %s", cap.what ? cap.what : "capture", spkr_result_string(cap.err));
    else if (cli_interrupted()) status = cli_data_error("interrupted");
    else if (cap.frames < frames) status = cli_data_error("only %d of %d frames arrived", cap.frames, frames);
    if (status == CLI_OK && dat) status = cli_out_close(&cap.dat);
    if (status == CLI_OK && live) status = cli_out_close(&cap.y4m);
    status = cli_finish(status); /* both files in place, or neither */
    if (status == CLI_OK) {
        if (dat) printf("wrote %d frames to %s\n", cap.frames, dat);
        if (live) printf("reconstructed %d frames (%s, every %d polls, white %.4f) to %s\n", cap.y4m_frames,
                         spkr_method_name(rd.method), cap.every, cap.r.white_rate, live);
    }
done:
    status = cli_finish(status);
    if (cap.live) spkr_recon_free(&cap.r);
    free(cap.gray);
    free(cap.stored);
    if (opened) spkr_camera_close(&cam);
#ifdef SPIKERECON_WITH_HIDAPI
    if (!file) hid_exit();
#endif
    if (have_raw) camera_replay_close(&raw);
    cli_reraise();
    return status;
}
