/* wire.h - a checked decoder of the fdi vector messages (signals_t, commands_t) from raw LCM
 * datagrams. Every length is validated against the datagram's size before anything is read,
 * nothing is allocated, and a message is accepted whole or not at all (wire.c). Used by the live
 * runs instead of lcm-gen's decoders, which trust the length fields (a forged n crashes them). */
#ifndef FDI_WIRE_H
#define FDI_WIRE_H

#include <stddef.h>
#include <stdint.h>

#define FDI_WIRE_ERROR_LIST(X)                                                                     \
  X(FDI_WIRE_OK, "ok")                                                                             \
  X(FDI_WIRE_SHORT, "shorter than a message header")                                               \
  X(FDI_WIRE_TYPE, "not a message of this channel's type (fingerprint differs)")                   \
  X(FDI_WIRE_COUNT, "element count n out of range")                                                \
  X(FDI_WIRE_TRUNCATED, "truncated: the datagram ends before its n elements")                      \
  X(FDI_WIRE_STRING, "a name has a bad length or no terminating NUL")                              \
  X(FDI_WIRE_TRAILING, "bytes after the end of the message")                                       \
  X(FDI_WIRE_SEQ, "negative sequence number")

typedef enum {
#define FDI_WIRE_ENUM(name, text) name,
  FDI_WIRE_ERROR_LIST(FDI_WIRE_ENUM)
#undef FDI_WIRE_ENUM
} fdi_wire_error;

/* The fewest bytes a vector message of n elements takes: header 36, then per element a
 * double, a quality byte and a name of at least the 4-byte length and its NUL. */
#define FDI_WIRE_MIN_SIZE(n) (36 + 14 * (size_t)(n))

/* One decoded vector message; values and quality point into the caller's arrays. */
typedef struct {
  int64_t utime, seq; /* seq: commands_t's `answers` */
  double t;           /* the sample's time in the run */
  int32_t n;          /* as sent: on FDI_WIRE_COUNT the offending value */
} fdi_wire_vector;

/* Decodes a signals_t or commands_t datagram of `len` bytes whose fingerprint must be `hash`
 * (lcm-gen's __fdi_signals_t_get_hash()). At most max_n elements are accepted; values[] and
 * quality[] must hold max_n. Returns FDI_WIRE_OK or the reason for refusing it. */
fdi_wire_error fdi_wire_decode_vector(const void *buf, size_t len, int64_t hash, int max_n,
                                      fdi_wire_vector *v, double *values, int8_t *quality);

/* Text of a decode error. */
const char *fdi_wire_error_text(fdi_wire_error e);

#endif
