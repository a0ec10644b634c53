/* wire.h - checked decoders of every fdi message the project receives, from raw LCM datagrams:
 * signals_t and commands_t (the vector channels), alarm_command_t (operators' commands),
 * alarm_t (what `fdi alarm list` hears) and alarm_reply_t (what `fdi alarm` waits for). Every
 * length is checked against the datagram's size before anything is read, every string must end in
 * its NUL within its bound, nothing is allocated (strings point into the datagram), and a message
 * is accepted whole or not at all (wire.c). lcm-gen's decoders trust the length fields (a forged
 * length crashes them, a string without its NUL is read past its end) and are not used for
 * receiving anywhere. */
#ifndef FDI_WIRE_H
#define FDI_WIRE_H

#include <stddef.h>
#include <stdint.h>

#define FDI_WIRE_ERROR_LIST(X)                                                                     \
  X(FDI_WIRE_OK, "ok")                                                                             \
  X(FDI_WIRE_SHORT, "shorter than a message header")                                               \
  X(FDI_WIRE_TYPE, "not a message of this channel's type (fingerprint differs)")                   \
  X(FDI_WIRE_COUNT, "element count n out of range")                                                \
  X(FDI_WIRE_TRUNCATED, "truncated: the datagram ends before its fields do")                       \
  X(FDI_WIRE_STRING, "a string has a bad length or no terminating NUL")                            \
  X(FDI_WIRE_TRAILING, "bytes after the end of the message")                                       \
  X(FDI_WIRE_SEQ, "negative sequence number")

typedef enum {
#define FDI_WIRE_ENUM(name, text) name,
  FDI_WIRE_ERROR_LIST(FDI_WIRE_ENUM)
#undef FDI_WIRE_ENUM
} fdi_wire_error;

/* The longest string accepted in a field (names, blocks, alarms, operators): 255 bytes. */
#define FDI_WIRE_MAX_STRING 255
/* The longest sender name: as LCM's channel names, 63. */
#define FDI_WIRE_MAX_SENDER 63
/* The authentication tag: the datagram's last bytes (lcm_types/auth_t.lcm). */
#define FDI_WIRE_TAG 32

/* The trailer every message ends with (auth_t). sender points into the datagram; the tag covers
 * the datagram's first signed_len bytes and is the FDI_WIRE_TAG bytes after them. */
typedef struct {
  const char *sender;
  int64_t epoch, counter;
  const uint8_t *tag;
  size_t signed_len;
} fdi_wire_auth;

/* The fewest bytes the trailer takes: an empty sender (4 + 1), epoch, counter, tag. */
#define FDI_WIRE_AUTH_MIN (5 + 8 + 8 + FDI_WIRE_TAG)
/* The fewest bytes a vector message of n elements takes: header 36, then per element a
 * double, a quality byte and a name of at least the 4-byte length and its NUL, then the
 * trailer. */
#define FDI_WIRE_MIN_SIZE(n) (36 + 14 * (size_t)(n) + FDI_WIRE_AUTH_MIN)

/* One decoded vector message; values and quality point into the caller's arrays. */
typedef struct {
  int64_t utime, seq; /* seq: commands_t's `answers` */
  double t;           /* the sample's time in the run */
  int32_t n;          /* as sent: on FDI_WIRE_COUNT the offending value */
  fdi_wire_auth auth;
} fdi_wire_vector;

/* Decodes a signals_t or commands_t datagram of `len` bytes whose fingerprint must be `hash`
 * (lcm-gen's __fdi_signals_t_get_hash()). At most max_n elements are accepted; values[] and
 * quality[] must hold max_n. Returns FDI_WIRE_OK or the reason for refusing it. */
fdi_wire_error fdi_wire_decode_vector(const void *buf, size_t len, int64_t hash, int max_n,
                                      fdi_wire_vector *v, double *values, int8_t *quality);

/* An operator's alarm command (alarm_command_t); the strings point into the datagram. */
typedef struct {
  int64_t utime;
  const char *block, *alarm, *command, *operator_id;
  double duration;
  fdi_wire_auth auth;
} fdi_wire_alarm_command;

fdi_wire_error fdi_wire_decode_alarm_command(const void *buf, size_t len, int64_t hash,
                                             fdi_wire_alarm_command *c);

/* An alarm event (alarm_t); block and name point into the datagram, the candidates are copied
 * into cand[] (at most max_cand; more is FDI_WIRE_COUNT). */
typedef struct {
  int64_t utime, seq;
  double t;
  const char *block, *name;
  int32_t index;
  int8_t state, priority, active;
  double t_raised, shelved_until;
  int32_t fault_id, n_candidates;
  fdi_wire_auth auth;
} fdi_wire_alarm;

fdi_wire_error fdi_wire_decode_alarm(const void *buf, size_t len, int64_t hash, fdi_wire_alarm *a,
                                     int32_t *cand, int max_cand);

/* A diagram's answer to an alarm command (alarm_reply_t); the strings point into the datagram. */
typedef struct {
  int64_t utime, command_epoch;
  const char *operator_id, *block, *alarm, *command, *reason;
  int8_t applied;
  double t;
  fdi_wire_auth auth;
} fdi_wire_alarm_reply;

fdi_wire_error fdi_wire_decode_alarm_reply(const void *buf, size_t len, int64_t hash,
                                           fdi_wire_alarm_reply *r);

/* A write to a running diagram's parameter (write_command_t); the strings point into the
 * datagram. */
typedef struct {
  int64_t utime;
  const char *block, *param, *value, *operator_id;
  fdi_wire_auth auth;
} fdi_wire_write_command;

fdi_wire_error fdi_wire_decode_write_command(const void *buf, size_t len, int64_t hash,
                                             fdi_wire_write_command *c);

/* A diagram's answer to a write (write_reply_t); the strings point into the datagram. */
typedef struct {
  int64_t utime, command_epoch, scan;
  const char *operator_id, *role, *block, *param, *value, *reason, *old, *now;
  int8_t applied;
  double t;
  fdi_wire_auth auth;
} fdi_wire_write_reply;

fdi_wire_error fdi_wire_decode_write_reply(const void *buf, size_t len, int64_t hash,
                                           fdi_wire_write_reply *r);

/* Text of a decode error. */
const char *fdi_wire_error_text(fdi_wire_error e);

#endif
