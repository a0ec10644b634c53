/*
 * fdi/rng.h - the library's seeded pseudo-random generator, public on purpose: the noise and
 * profile blocks draw from it, the loader derives each instance's seed with it, and a host that
 * must reproduce a run's randomness (fdi run's --loss, a test harness) uses the same one.
 * xoshiro256** seeded through splitmix64, Gaussian variates by Box-Muller (bounded time, unlike
 * rejection methods). The same seed gives the same sequence on every platform.
 */
#ifndef FDI_RNG_H
#define FDI_RNG_H

#include "export.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
  uint64_t s[4];
  double spare; /* second Box-Muller variate */
  int has_spare;
} fdi_rng;

FDI_API void fdi_rng_seed(fdi_rng *r, uint64_t seed);
FDI_API uint64_t fdi_rng_next(fdi_rng *r);
/* Uniform on (0, 1]: never 0, so log() is safe. */
FDI_API double fdi_rng_uniform(fdi_rng *r);
/* Standard normal N(0, 1). */
FDI_API double fdi_rng_normal(fdi_rng *r);
/* splitmix64 step: also used to derive per-instance seeds. */
FDI_API uint64_t fdi_splitmix64(uint64_t *state);

#ifdef __cplusplus
}
#endif
#endif
