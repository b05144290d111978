/* compile_check.c - the header compiles warning-free as C99 and C++, with
   SPIKERECON_STATIC and with SPKR_NO_STDIO (make compile-matrix). */
#define SPIKERECON_IMPLEMENTATION
#include "../spikerecon.h"
#include "../spikerecon.h" /* included twice on purpose: the guards must hold */

const char *compile_check_version(void);
const char *compile_check_version(void) { return spkr_version(); }
