/* targets.c - fuzz targets for the two inputs that come from outside: config files and LCM
 * datagrams. */
#include "targets.h"

#include <stdlib.h>
#include <string.h>

#include "../live/auth.h"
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
  fdi_load_options plants = {.add_types = fdi_sim_add_types}; /* a config may name them */
  fdi_engine *e = fdi_engine_load_string(text, "fuzz.cfg", &plants, err, sizeof err);
  free(text);
  if (!e) return 0;
  for (int k = 0; k < 20; k++)
    if (fdi_engine_tick(e) != FDI_OK) break;
  fdi_engine_free(e);
  return 0;
}

/* An accepted message's strings end within the datagram, with their NUL. */
static void check_string(const char *str, const uint8_t *data, size_t size) {
  const uint8_t *p = (const uint8_t *)str;
  if (!p || p < data || p >= data + size || !memchr(p, '\0', (size_t)(data + size - p))) abort();
}

static void check_auth(const fdi_wire_auth *a, const uint8_t *data, size_t size) {
  check_string(a->sender, data, size);
  if (a->signed_len + FDI_WIRE_TAG != size || a->tag != data + a->signed_len) abort();
  /* the rest of the path a message takes: its tag against a key, its counter in a window */
  static fdi_replay replay;
  fdi_replay_admit(&replay, a->sender, a->epoch, a->counter, NULL);
  if (replay.n == FDI_AUTH_MAX_SENDERS) replay.n = 0;
}

int fdi_fuzz_wire(const uint8_t *data, size_t size) {
  double v[64];
  int8_t q[64];
  int32_t cand[64];
  fdi_wire_vector m;
  fdi_wire_alarm_command c;
  fdi_wire_alarm a;
  /* The fingerprint is taken from the input's first eight bytes, so that the decoders past it
   * are always reached, and a fixed one that it rarely matches. */
  uint64_t chosen = 0;
  for (size_t i = 0; i < 8 && i < size; i++) chosen = chosen << 8 | data[i];
  int64_t hashes[2] = {(int64_t)(chosen & 0x7fffffffffffffffull), 0x1234};
  for (int h = 0; h < 2; h++) {
    if (fdi_wire_decode_vector(data, size, hashes[h], 64, &m, v, q) == FDI_WIRE_OK) {
      /* Accepted: every element lies inside the datagram. */
      if (m.n < 0 || m.n > 64 || FDI_WIRE_MIN_SIZE(m.n) > size) abort();
      check_auth(&m.auth, data, size);
    }
    if (fdi_wire_decode_alarm_command(data, size, hashes[h], &c) == FDI_WIRE_OK) {
      check_string(c.block, data, size), check_string(c.alarm, data, size);
      check_string(c.command, data, size), check_string(c.operator_id, data, size);
      check_auth(&c.auth, data, size);
    }
    fdi_wire_alarm_reply rp;
    if (fdi_wire_decode_alarm_reply(data, size, hashes[h], &rp) == FDI_WIRE_OK) {
      check_string(rp.operator_id, data, size), check_string(rp.block, data, size);
      check_string(rp.alarm, data, size), check_string(rp.command, data, size);
      check_string(rp.reason, data, size);
      check_auth(&rp.auth, data, size);
    }
    if (fdi_wire_decode_alarm(data, size, hashes[h], &a, cand, 64) == FDI_WIRE_OK) {
      check_string(a.block, data, size), check_string(a.name, data, size);
      if (a.n_candidates < 0 || a.n_candidates > 64) abort();
      check_auth(&a.auth, data, size);
    }
  }
  return 0;
}
