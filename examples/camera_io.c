/* camera_io.c - see camera_io.h. POSIX: poll() gives the read its timeout. */
#define _POSIX_C_SOURCE 200809L
#include "camera_io.h"
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

int camera_replay_open(camera_replay *r, const char *path) {
    r->ended = 0;
    r->fd = open(path, O_RDONLY);
    return r->fd < 0 ? -1 : 0;
}

int camera_replay_read(void *user, uint8_t *buf, int size, int timeout_ms) {
    camera_replay *r = (camera_replay *)user;
    struct pollfd p;
    ssize_t n;
    int ready;
    if (r->ended) return 0;
    p.fd = r->fd;
    p.events = POLLIN;
    p.revents = 0;
    ready = poll(&p, 1, timeout_ms < 0 ? -1 : timeout_ms);
    if (ready < 0) return errno == EINTR ? 0 : -1; /* a signal: the caller looks at why */
    if (ready == 0) return 0;                        /* nothing within timeout_ms */
    n = read(r->fd, buf, (size_t)size);
    if (n < 0) return errno == EINTR || errno == EAGAIN ? 0 : -1;
    if (n == 0) r->ended = 1;
    return (int)n;
}

void camera_replay_close(camera_replay *r) {
    if (r->fd >= 0) close(r->fd);
    r->fd = -1;
}

void camera_stats_text(char *out, size_t size, const spkr_capture_stats *st) {
    snprintf(out, size, "frames %lld, bytes %llu, dropped bytes %llu, resyncs %lld, frames lost (estimate) %lld",
             (long long)st->frames_out, (unsigned long long)st->bytes_in, (unsigned long long)st->bytes_dropped,
             (long long)st->resyncs, (long long)st->frames_dropped);
}

int camera_recording_format(const spkr_camera *cam, spkr_format *format, uint8_t **stored, size_t *stored_bytes) {
    memset(format, 0, sizeof(*format));
    format->width = cam->framer.dec.format.width;
    format->height = cam->framer.dec.format.height;
    format->orientation = cam->framer.dec.format.orientation; /* what reading OUT.dat undoes */
    *stored = NULL;
    if (spkr_format_frame_bytes(format, stored_bytes) != SPKR_OK || !(*stored = (uint8_t *)malloc(*stored_bytes))) return -1;
    return 0;
}
