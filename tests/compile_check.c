/* compile_check.c - the header compiles warning-free as C99 and C++, with
   SPIKERECON_STATIC and with SPKR_NO_STDIO (make compile-matrix), and every
   desc zero-initialises with SPKR_ZERO_INIT in both languages. */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include "../spikerecon.h" /* included twice on purpose: the guards must hold */

const char *compile_check_version(void);
const char *compile_check_version(void) { return spkr_version(); }

/* One of each struct a caller fills, zeroed the documented way. */
int compile_check_zero_init(void);
int compile_check_zero_init(void) {
    spkr_allocator al = SPKR_ZERO_INIT;
    spkr_format fm = SPKR_ZERO_INIT;
    spkr_stream_desc sd = SPKR_ZERO_INIT;
    spkr_decode_desc dd = SPKR_ZERO_INIT;
    spkr_decoder_desc ded = SPKR_ZERO_INIT;
    spkr_image im = SPKR_ZERO_INIT;
    spkr_motion mo = SPKR_ZERO_INIT;
    spkr_pose po = SPKR_ZERO_INIT;
    spkr_sim_desc sim = SPKR_ZERO_INIT;
    spkr_tfp_desc tp = SPKR_ZERO_INIT;
    spkr_tfi_desc ti = SPKR_ZERO_INIT;
    spkr_flow_desc fl = SPKR_ZERO_INIT;
    spkr_mahtf_desc md = SPKR_ZERO_INIT;
    spkr_recon_desc rd = SPKR_ZERO_INIT;
    spkr_framer_desc frd = SPKR_ZERO_INIT;
    spkr_camera_desc cd = SPKR_ZERO_INIT;
    return (al.alloc_fn == NULL) + fm.width + sd.width + dd.max_frames + ded.format.width + im.width + (int)mo.vx +
           (int)po.scale + sim.width + tp.window + ti.cycles + fl.levels + md.window + rd.width + frd.strict +
           cd.report_bytes;
}
