/* fuzz_decode.c - libFuzzer harness for spkr_decode_memory (and, through the
   round trip, spkr_encoded_size / spkr_encode_memory).

   HOW TO RUN
       make fuzz FUZZ_SECONDS=60                  # every harness, clang + ASan/UBSan
       build/fuzz/fuzz_decode -max_len=4096 -dict=fuzz/spkr.dict fuzz/corpus/decode
       build/replay_decode fuzz/corpus/decode     # replay without libFuzzer (gcc)
   INPUT
       byte 0, 1   width, height (fz_dimension: 1..64 or a special value)
       byte 2      orientation (-1..4, out-of-range values included)
       byte 3      bit 0: keep_whole_frames
       byte 4      max_frames as a signed byte (0 = all, negative = invalid)
       byte 5      allocation to fail (0 = none)
       byte 6, 7   first frame and count for the re-encoding
       the rest    the stream bytes
   CHECKS
       result and info as documented; frames equal an independent bit-by-bit
       decoder; outputs untouched on failure; no leaked block; encoding gives
       back the input bytes. */
#define SPIKERECON_IMPLEMENTATION
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    fz_reader rd;
    spkr_decode_desc desc;
    rd.p = data;
    rd.n = size;
    memset(&desc, 0, sizeof(desc));
    desc.format.width = fz_dimension(fz_byte(&rd));
    desc.format.height = fz_dimension(fz_byte(&rd));
    fz_decode_rest(&rd, desc);
    return 0;
}
