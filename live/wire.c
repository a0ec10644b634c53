/*
 * wire.c - checked decoding of the fdi messages.
 *
 * The LCM wire format (lcm-proj's type specification): an 8-byte big-endian fingerprint, then
 * the fields in order, integers and IEEE doubles big-endian, an array as its elements, a string
 * as an int32 byte count that includes the terminating NUL, then the bytes; a nested struct as
 * its fields, without a fingerprint. For signals_t and commands_t (whose `answers` takes the
 * place of `seq`) that is
 *
 *   hash:8  utime:8  seq:8  t:8  n:4  values:8n  quality:n  names: n x (len:4, bytes:len)  auth
 *
 * and every message ends with auth_t: sender (len:4, bytes), epoch:8, counter:8, tag:32. A
 * reader walks the datagram; the first field that does not fit stops it, and nothing that
 * depends on a length is read or stored before that length has been checked.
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
static int8_t s8(unsigned char x) { return (int8_t)(x >= 128 ? (int)x - 256 : (int)x); }

static double f64(const unsigned char *p) {
  uint64_t bits = be64(p);
  double d;
  memcpy(&d, &bits, sizeof d); /* IEEE 754 binary64, as LCM sends it */
  return d;
}

/* A cursor over one datagram: err is the first failure, and once set every read returns 0. */
typedef struct {
  const unsigned char *p;
  size_t len, pos;
  fdi_wire_error err;
} reader;

static const unsigned char *take(reader *r, size_t n) {
  if (r->err) return NULL;
  if (r->len - r->pos < n) {
    r->err = FDI_WIRE_TRUNCATED;
    return NULL;
  }
  const unsigned char *at = r->p + r->pos;
  r->pos += n;
  return at;
}

static int64_t get_i64(reader *r) {
  const unsigned char *at = take(r, 8);
  return at ? s64(be64(at)) : 0;
}
static double get_f64(reader *r) {
  const unsigned char *at = take(r, 8);
  return at ? f64(at) : 0.0;
}
static int32_t get_i32(reader *r) {
  const unsigned char *at = take(r, 4);
  return at ? s32(be32(at)) : 0;
}
static int8_t get_i8(reader *r) {
  const unsigned char *at = take(r, 1);
  return at ? s8(*at) : 0;
}

/* A string of at most max bytes before its NUL; it points into the datagram. */
static const char *get_string(reader *r, size_t max) {
  const unsigned char *at = take(r, 4);
  if (!at) return NULL;
  uint32_t sl = be32(at);
  /* the count includes the NUL: 1 .. max + 1, within the datagram, and the NUL is the last
   * byte and the only one */
  if (sl < 1 || sl > max + 1 || sl > r->len - r->pos) {
    r->err = FDI_WIRE_STRING;
    return NULL;
  }
  const unsigned char *s = r->p + r->pos;
  if (s[sl - 1] != '\0' || memchr(s, '\0', sl - 1) != NULL) {
    r->err = FDI_WIRE_STRING;
    return NULL;
  }
  r->pos += sl;
  return (const char *)s;
}

static fdi_wire_error begin(reader *r, const void *buf, size_t len, int64_t hash, size_t header) {
  *r = (reader){.p = buf, .len = len};
  if (!buf || len < header) return r->err = FDI_WIRE_SHORT;
  if (get_i64(r) != hash) return r->err = FDI_WIRE_TYPE;
  return FDI_WIRE_OK;
}

/* The auth_t trailer, then the end of the datagram. */
static fdi_wire_error finish(reader *r, fdi_wire_auth *a) {
  a->sender = get_string(r, FDI_WIRE_MAX_SENDER);
  a->epoch = get_i64(r);
  a->counter = get_i64(r);
  a->signed_len = r->pos;
  a->tag = take(r, FDI_WIRE_TAG);
  if (r->err) return r->err;
  if (r->pos != r->len) return FDI_WIRE_TRAILING;
  return FDI_WIRE_OK;
}

enum { HEADER = 8 + 8 + 8 + 8 + 4 };

fdi_wire_error fdi_wire_decode_vector(const void *buf, size_t len, int64_t hash, int max_n,
                                      fdi_wire_vector *v, double *values, int8_t *quality) {
  reader r;
  if (begin(&r, buf, len, hash, HEADER)) return r.err;
  v->utime = get_i64(&r);
  v->seq = get_i64(&r);
  v->t = get_f64(&r);
  v->n = get_i32(&r);
  if (v->n < 0 || v->n > max_n) return FDI_WIRE_COUNT;
  size_t n = (size_t)v->n;
  if (len < FDI_WIRE_MIN_SIZE(n)) return FDI_WIRE_TRUNCATED;
  /* Names and trailer first: the message is refused whole before any value is stored. */
  r.pos = HEADER + 9 * n;
  for (size_t i = 0; i < n && !r.err; i++) get_string(&r, FDI_WIRE_MAX_STRING);
  fdi_wire_error e = finish(&r, &v->auth);
  if (e) return e;
  if (v->seq < 0) return FDI_WIRE_SEQ;
  const unsigned char *p = buf;
  for (size_t i = 0; i < n; i++) {
    values[i] = f64(p + HEADER + 8 * i);
    quality[i] = s8(p[HEADER + 8 * n + i]);
  }
  return FDI_WIRE_OK;
}

fdi_wire_error fdi_wire_decode_alarm_command(const void *buf, size_t len, int64_t hash,
                                             fdi_wire_alarm_command *c) {
  reader r;
  if (begin(&r, buf, len, hash, 16)) return r.err;
  c->utime = get_i64(&r);
  c->block = get_string(&r, FDI_WIRE_MAX_STRING);
  c->alarm = get_string(&r, FDI_WIRE_MAX_STRING);
  c->command = get_string(&r, FDI_WIRE_MAX_STRING);
  c->duration = get_f64(&r);
  c->operator_id = get_string(&r, FDI_WIRE_MAX_STRING);
  return finish(&r, &c->auth);
}

fdi_wire_error fdi_wire_decode_alarm(const void *buf, size_t len, int64_t hash, fdi_wire_alarm *a,
                                     int32_t *cand, int max_cand) {
  reader r;
  if (begin(&r, buf, len, hash, 16)) return r.err;
  a->utime = get_i64(&r);
  a->seq = get_i64(&r);
  a->t = get_f64(&r);
  a->block = get_string(&r, FDI_WIRE_MAX_STRING);
  a->index = get_i32(&r);
  a->name = get_string(&r, FDI_WIRE_MAX_STRING);
  a->state = get_i8(&r);
  a->priority = get_i8(&r);
  a->active = get_i8(&r);
  a->t_raised = get_f64(&r);
  a->shelved_until = get_f64(&r);
  a->fault_id = get_i32(&r);
  a->n_candidates = get_i32(&r);
  if (r.err) return r.err;
  if (a->n_candidates < 0 || a->n_candidates > max_cand) return FDI_WIRE_COUNT;
  size_t at = r.pos;
  if (!take(&r, 4 * (size_t)a->n_candidates)) return r.err;
  fdi_wire_error e = finish(&r, &a->auth);
  if (e) return e;
  const unsigned char *p = buf;
  for (int32_t i = 0; i < a->n_candidates; i++) cand[i] = s32(be32(p + at + 4 * (size_t)i));
  return FDI_WIRE_OK;
}

fdi_wire_error fdi_wire_decode_write_command(const void *buf, size_t len, int64_t hash,
                                             fdi_wire_write_command *c) {
  reader r;
  if (begin(&r, buf, len, hash, 16)) return r.err;
  c->utime = get_i64(&r);
  c->block = get_string(&r, FDI_WIRE_MAX_STRING);
  c->param = get_string(&r, FDI_WIRE_MAX_STRING);
  c->value = get_string(&r, FDI_WIRE_MAX_STRING);
  c->operator_id = get_string(&r, FDI_WIRE_MAX_STRING);
  return finish(&r, &c->auth);
}

fdi_wire_error fdi_wire_decode_write_reply(const void *buf, size_t len, int64_t hash,
                                           fdi_wire_write_reply *r) {
  reader rd;
  if (begin(&rd, buf, len, hash, 16)) return rd.err;
  r->utime = get_i64(&rd);
  r->operator_id = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->role = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->command_epoch = get_i64(&rd);
  r->block = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->param = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->value = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->applied = get_i8(&rd);
  r->reason = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->old = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->now = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->t = get_f64(&rd);
  r->scan = get_i64(&rd);
  return finish(&rd, &r->auth);
}

fdi_wire_error fdi_wire_decode_alarm_reply(const void *buf, size_t len, int64_t hash,
                                           fdi_wire_alarm_reply *r) {
  reader rd;
  if (begin(&rd, buf, len, hash, 16)) return rd.err;
  r->utime = get_i64(&rd);
  r->operator_id = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->command_epoch = get_i64(&rd);
  r->block = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->alarm = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->command = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->applied = get_i8(&rd);
  r->reason = get_string(&rd, FDI_WIRE_MAX_STRING);
  r->t = get_f64(&rd);
  return finish(&rd, &r->auth);
}
