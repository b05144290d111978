/* fuzz_rowtag.c - libFuzzer harness for decoding raw camera rows with line
   tags (spkr_format.row_tag_bits > 0: every stored row is followed by tag bits
   that decoding drops and writing zeroes), through spkr_decode_memory and
   spkr_encode_memory.

   HOW TO RUN
       make fuzz FUZZ_SECONDS=60
       build/fuzz/fuzz_rowtag -max_len=4096 -dict=fuzz/spkr.dict fuzz/corpus/rowtag
       build/replay_rowtag fuzz/corpus/rowtag
   INPUT
       byte 0      width: 8 * (1 + b % 16) for b < 240, else a special value
                   (not a multiple of 8, 0 = 400, negative, too big)
       byte 1      height: 1..64 or a special value
       byte 2      row_tag_bits: 8 * (1 + b % 8) for b < 240, else one of
                   4, 12, 4096, 4104, -8, 16, 0 (invalid values included)
       byte 3      orientation (-1..4)
       byte 4      bit 0: keep_whole_frames
       byte 5      max_frames as a signed byte
       byte 6      allocation to fail (0 = none)
       byte 7, 8   first frame and count for the re-encoding
       the rest    the stream bytes
   CHECKS
       as fuzz_decode.c, with the tags dropped on decoding and written as zero. */
#define SPIKERECON_IMPLEMENTATION
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    static const int odd_width[16] = {1, 7, 9, 12, 0, -8, 400, 16384, 16392, 15, 1000, 24, 3, 5, 6, 2};
    static const int odd_tag[16] = {4, 12, 4096, 4104, -8, 16, 0, 1, 7, 9, 2048, 8, 24, 4088, 32, 20};
    fz_reader rd;
    spkr_decode_desc desc;
    unsigned b;
    rd.p = data;
    rd.n = size;
    memset(&desc, 0, sizeof(desc));
    b = fz_byte(&rd);
    desc.format.width = b >= 0xF0u ? odd_width[b & 15u] : 8 * (1 + (int)(b % 16u));
    desc.format.height = fz_dimension(fz_byte(&rd));
    b = fz_byte(&rd);
    desc.format.row_tag_bits = b >= 0xF0u ? odd_tag[b & 15u] : 8 * (1 + (int)(b % 8u));
    fz_decode_rest(&rd, desc);
    return 0;
}
