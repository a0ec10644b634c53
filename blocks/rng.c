/* rng.c - xoshiro256** (Blackman and Vigna) with splitmix64 seeding; see fdi/rng.h. */
#include "fdi/rng.h"

#include <math.h>

uint64_t fdi_splitmix64(uint64_t *state) {
  uint64_t z = (*state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

void fdi_rng_seed(fdi_rng *r, uint64_t seed) {
  uint64_t sm = seed;
  for (int i = 0; i < 4; i++) r->s[i] = fdi_splitmix64(&sm);
  r->has_spare = 0;
  r->spare = 0.0;
}

static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

uint64_t fdi_rng_next(fdi_rng *r) {
  uint64_t *s = r->s;
  uint64_t result = rotl(s[1] * 5, 7) * 9;
  uint64_t t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return result;
}

double fdi_rng_uniform(fdi_rng *r) {
  /* 53 random bits, shifted to (0, 1]. */
  return ((double)(fdi_rng_next(r) >> 11) + 1.0) * 0x1.0p-53;
}

double fdi_rng_normal(fdi_rng *r) {
  if (r->has_spare) {
    r->has_spare = 0;
    return r->spare;
  }
  const double two_pi = 6.283185307179586476925286766559;
  double u1 = fdi_rng_uniform(r), u2 = fdi_rng_uniform(r);
  double rad = sqrt(-2.0 * log(u1));
  r->spare = rad * sin(two_pi * u2);
  r->has_spare = 1;
  return rad * cos(two_pi * u2);
}
