/*
 * wire.c - checked decoding of the fdi vector messages.
 *
 * The LCM wire format (lcm-proj's type specification): an 8-byte big-endian fingerprint, then
 * the fields in order, integers and IEEE doubles big-endian, an array as its elements, a string
 * as an int32 byte count that includes the terminating NUL, then the bytes. For signals_t and
 * commands_t (whose `answers` takes the place of `seq`) that is
 *
 *   hash:8  utime:8  seq:8  t:8  n:4  values:8n  quality:n  names: n x (len:4, bytes:len)
 *
 * so a message of n elements needs at least 36 + 14 n bytes. The count is checked against the
 * caller's bound and the datagram's size before any element is read.
 */
#include "wire.h"

#include <string.h>

static const char *const texts[] = {
#define FDI_WIRE_TEXT(name, text) text,
    FDI_WIRE_ERROR_LIST(FDI_WIRE_TEXT)
#undef FDI_WIRE_TEXT
};

const char *fdi_wire_error_text(fdi_wire_error e) {
  return (unsigned)e < sizeof texts / sizeof texts[0] ? texts[e] : "unknown error";
}

static uint64_t be64(const unsigned char *p) {
  uint64_t x = 0;
  for (int i = 0; i < 8; i++) x = x << 8 | p[i];
  return x;
}

static uint32_t be32(const unsigned char *p) {
  return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* Two's complement to signed without implementation-defined conversions. */
static int64_t s64(uint64_t x) { return x <= INT64_MAX ? (int64_t)x : -(int64_t)(~x) - 1; }
static int32_t s32(uint32_t x) { return x <= INT32_MAX ? (int32_t)x : -(int32_t)(~x) - 1; }

enum { HEADER = 8 + 8 + 8 + 8 + 4 };

fdi_wire_error fdi_wire_decode_vector(const void *buf, size_t len, int64_t hash, int max_n,
                                      fdi_wire_vector *v, double *values, int8_t *quality) {
  const unsigned char *p = buf;
  if (!p || len < HEADER) return FDI_WIRE_SHORT;
  if (s64(be64(p)) != hash) return FDI_WIRE_TYPE;
  v->utime = s64(be64(p + 8));
  v->seq = s64(be64(p + 16));
  uint64_t tb = be64(p + 24);
  memcpy(&v->t, &tb, sizeof tb);
  v->n = s32(be32(p + 32));
  if (v->n < 0 || v->n > max_n) return FDI_WIRE_COUNT;
  size_t n = (size_t)v->n;
  if (len < FDI_WIRE_MIN_SIZE(n)) return FDI_WIRE_TRUNCATED;
  /* Names first: the message is refused whole before any value is stored. */
  size_t pos = HEADER + 9 * n;
  for (size_t i = 0; i < n; i++) {
    if (len - pos < 4) return FDI_WIRE_TRUNCATED;
    uint32_t sl = be32(p + pos);
    pos += 4;
    if (sl < 1 || sl > len - pos || p[pos + sl - 1] != '\0') return FDI_WIRE_STRING;
    pos += sl;
  }
  if (pos != len) return FDI_WIRE_TRAILING;
  if (v->seq < 0) return FDI_WIRE_SEQ;
  for (size_t i = 0; i < n; i++) {
    uint64_t bits = be64(p + HEADER + 8 * i);
    memcpy(&values[i], &bits, sizeof bits); /* IEEE 754 binary64, as LCM sends it */
    int q = p[HEADER + 8 * n + i];
    quality[i] = (int8_t)(q >= 128 ? q - 256 : q);
  }
  return FDI_WIRE_OK;
}
