/* camera_io.h - what the camera example (camera_capture.c) and the tool's
   `camera` command share: a raw capture replayed through the library's
   transport interface (spkr_transport_fn), and the line that says what was
   lost on the way. */
#ifndef SPKR_CAMERA_IO_H
#define SPKR_CAMERA_IO_H
#include "../spikerecon.h"
#include <stddef.h>

/* A raw capture file, or a FIFO fed by another program, read as a camera
   would deliver it: at most `size` bytes a read, waiting at most timeout_ms
   for them. */
typedef struct camera_replay {
    int fd;
    int ended;                  /* the data ended (end of file, or the FIFO's writer closed it) */
} camera_replay;
/* Returns 0, or -1 with errno set. */
int camera_replay_open(camera_replay *r, const char *path);
/* An spkr_transport_fn with user = the camera_replay: the bytes read, 0 when
   none came within timeout_ms (or the data ended: r->ended; or a signal
   arrived), -1 when the read failed. */
int camera_replay_read(void *user, uint8_t *buf, int size, int timeout_ms);
void camera_replay_close(camera_replay *r);

/* The .dat layout a capture is recorded in: the camera's frame size and the
   orientation reading undoes (no row tags), with a buffer for one stored
   frame (*stored, free() it). 0, or -1 when out of memory. */
int camera_recording_format(const spkr_camera *cam, spkr_format *format, uint8_t **stored, size_t *stored_bytes);

/* "frames F, bytes B, dropped bytes D, resyncs R, frames lost (estimate) L" */
void camera_stats_text(char *out, size_t size, const spkr_capture_stats *st);

#endif
