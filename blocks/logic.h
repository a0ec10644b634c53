/*
 * logic.h - the boolean signal convention of the IEC 61131-3 blocks (docs/engine.md, "Boolean
 * signals"): a value >= 0.5 is TRUE, below it FALSE; outputs are exactly 0 or 1. A BAD (or
 * non-finite) input makes a logic output BAD, holding its last value, and stops timers and
 * counters (their state stands still) until it is usable again; an UNCERTAIN input passes its
 * quality on.
 */
#ifndef FDI_BLOCKS_LOGIC_H
#define FDI_BLOCKS_LOGIC_H

#include "fdi/block.h"

static inline int fdi_true(const fdi_signal *s) { return s->v >= 0.5; }

/* A boolean output: 0 or 1 with quality q. */
static inline void fdi_set_bool(fdi_signal *out, int b, uint8_t q) {
  *out = (fdi_signal){.v = b ? 1.0 : 0.0, .q = q};
}

#endif
