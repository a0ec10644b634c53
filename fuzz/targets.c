/* targets.c - fuzz targets for the two inputs that come from outside: config files and LCM
 * datagrams. */
#include "targets.h"

#include <stdlib.h>
#include <string.h>

#include "../live/wire.h"
#include "fdi/fdi.h"
#include "fdi/sim.h"

int fdi_fuzz_config(const uint8_t *data, size_t size) {
  if (size > 1 << 16) return 0; /* a config is text of a few kB; keep runs fast */
  char *text = malloc(size + 1);
  if (!text) return 0;
  memcpy(text, data, size);
  text[size] = '\0';
  char err[FDI_ERR_LEN];
  fdi_sim_init(); /* the plants too: a config may name them (idempotent) */
  fdi_engine *e = fdi_engine_load_string(text, "fuzz.cfg", NULL, err, sizeof err);
  free(text);
  if (!e) return 0;
  for (int k = 0; k < 20; k++)
    if (fdi_engine_tick(e) != FDI_OK) break;
  fdi_engine_free(e);
  return 0;
}

int fdi_fuzz_wire(const uint8_t *data, size_t size) {
  double v[64];
  int8_t q[64];
  fdi_wire_vector m;
  /* The fingerprint is taken from the input's first eight bytes, so that the decoder past it is
   * always reached, and a fixed one that it rarely matches. */
  uint64_t chosen = 0;
  for (size_t i = 0; i < 8 && i < size; i++) chosen = chosen << 8 | data[i];
  int64_t hashes[2] = {(int64_t)(chosen & 0x7fffffffffffffffull), 0x1234};
  for (int h = 0; h < 2; h++)
    if (fdi_wire_decode_vector(data, size, hashes[h], 64, &m, v, q) == FDI_WIRE_OK) {
      /* Accepted: every element lies inside the datagram. */
      if (m.n < 0 || m.n > 64 || FDI_WIRE_MIN_SIZE(m.n) > size) abort();
    }
  return 0;
}
