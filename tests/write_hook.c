/* write_hook.c - linked into a test build of the spikerecon tool
   (build/spikerecon_hooked): replaces the system calls of the checked output
   module (cli_sys, examples/cli.c) as the environment variable SPKR_TEST_IO
   says, so that tests/write_fail_test.sh can make every output fail at every
   byte offset without root, a full disk or LD_PRELOAD.

   SPKR_TEST_IO=
     write=N    the first N bytes written (all outputs together) go through;
                the write that crosses N writes up to it, the next one fails
                with ENOSPC (a disk that fills up at byte N)
     short      every write writes at most 3 bytes
     eintr      every other write fails with EINTR before writing
     zero       every write returns 0 (writes nothing)
     fsync      fsync fails with EIO
     close      close fails with EIO (the descriptor is closed all the same)
     rename=K   the K-th rename fails with EIO
     ids        the temporaries are named 0000000000001111, ...2222, ...3333, ...
   Anything else (or nothing) leaves the real calls. */
#define _POSIX_C_SOURCE 200809L
#include "../examples/cli.h"
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static long hook_budget = -1, hook_renames = -1;
static int hook_calls;

static long hook_write(int fd, const void *data, size_t size) {
    if (hook_budget >= 0) {
        if (hook_budget == 0) { errno = ENOSPC; return -1; }
        if ((long)size > hook_budget) size = (size_t)hook_budget;
        hook_budget -= (long)size;
    }
    return (long)write(fd, data, size);
}
static long hook_short(int fd, const void *data, size_t size) { return (long)write(fd, data, size < 3 ? size : 3); }
static long hook_eintr(int fd, const void *data, size_t size) {
    if (hook_calls++ % 2 == 0) { errno = EINTR; return -1; }
    return (long)write(fd, data, size);
}
static long hook_zero(int fd, const void *data, size_t size) { (void)fd; (void)data; (void)size; return 0; }
static int hook_fsync(int fd) { (void)fd; errno = EIO; return -1; }
static int hook_close(int fd) { close(fd); errno = EIO; return -1; }
static int hook_rename(const char *from, const char *to) {
    if (--hook_renames == 0) { errno = EIO; return -1; }
    return rename(from, to);
}
static uint64_t hook_ids(void) { return 0x1111u * (uint64_t)++hook_calls; }

__attribute__((constructor)) static void hook_install(void) {
    const char *m = getenv("SPKR_TEST_IO");
    if (!m) return;
    if (!strncmp(m, "write=", 6)) { hook_budget = atol(m + 6); cli_sys.write = hook_write; }
    else if (!strcmp(m, "short")) cli_sys.write = hook_short;
    else if (!strcmp(m, "eintr")) cli_sys.write = hook_eintr;
    else if (!strcmp(m, "zero")) cli_sys.write = hook_zero;
    else if (!strcmp(m, "fsync")) cli_sys.fsync = hook_fsync;
    else if (!strcmp(m, "close")) cli_sys.close = hook_close;
    else if (!strncmp(m, "rename=", 7)) { hook_renames = atol(m + 7); cli_sys.rename = hook_rename; }
    else if (!strcmp(m, "ids")) cli_sys.temp_id = hook_ids;
}
