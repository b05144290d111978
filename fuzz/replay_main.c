/* replay_main.c - runs fuzz inputs through a harness without libFuzzer, so the
   corpus doubles as a regression suite with any C compiler (gcc, ASan/UBSan).

   HOW TO RUN
       make fuzz-replay                       # every harness on its corpus
       gcc -std=c99 -fsanitize=address,undefined fuzz/replay_main.c fuzz/fuzz_decode.c -lm -o replay_decode
       ./replay_decode fuzz/corpus/decode crash-1234   # files and directories
   Each file is one input; a directory means every regular file in it (not
   recursive). Prints the number of inputs run; exits 1 when a path cannot be
   read. A failing check aborts, as it would under libFuzzer. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int run_file(const char *path) {
    FILE *f = fopen(path, "rb");
    uint8_t *buf;
    long len;
    size_t got;
    if (!f) { fprintf(stderr, "replay: cannot open %s\n", path); return 0; }
    if (fseek(f, 0, SEEK_END) != 0 || (len = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fprintf(stderr, "replay: cannot size %s\n", path);
        fclose(f);
        return 0;
    }
    buf = (uint8_t *)malloc((size_t)len + 1); /* +1: a zero-byte file still gets a valid pointer */
    if (!buf) { fclose(f); fprintf(stderr, "replay: out of memory for %s\n", path); return 0; }
    got = fread(buf, 1, (size_t)len, f);
    fclose(f);
    if (got != (size_t)len) { free(buf); fprintf(stderr, "replay: cannot read %s\n", path); return 0; }
    LLVMFuzzerTestOneInput(buf, got);
    free(buf);
    return 1;
}

int main(int argc, char **argv) {
    int a, runs = 0, bad = 0;
    for (a = 1; a < argc; a++) {
        struct stat st;
        if (stat(argv[a], &st) != 0) { fprintf(stderr, "replay: no such path %s\n", argv[a]); bad = 1; continue; }
        if (S_ISDIR(st.st_mode)) {
            DIR *d = opendir(argv[a]);
            struct dirent *e;
            if (!d) { fprintf(stderr, "replay: cannot list %s\n", argv[a]); bad = 1; continue; }
            while ((e = readdir(d)) != NULL) {
                char path[4096];
                struct stat fst;
                if (e->d_name[0] == '.') continue;
                if (snprintf(path, sizeof(path), "%s/%s", argv[a], e->d_name) >= (int)sizeof(path)) continue;
                if (stat(path, &fst) != 0 || !S_ISREG(fst.st_mode)) continue;
                if (run_file(path)) runs++; else bad = 1;
            }
            closedir(d);
        } else if (run_file(argv[a])) runs++;
        else bad = 1;
    }
    printf("replay: %d inputs ran without a finding\n", runs);
    return bad;
}
