/*
 * auth.h - authenticated LCM messages for a live run (docs/security.md).
 *
 * A run shares a key file: one line per sender, `NAME HEX` with a 32-byte key in 64 hex digits,
 * readable by its owner only (as ssh asks of a private key). A process signs what it publishes
 * with the key of its own name (its identity) and accepts a message only when the sender it
 * names is one it allows, the tag verifies under that sender's key, the message was sent within
 * max_skew seconds of this host's clock, and its (epoch, counter) was not seen before on that
 * channel (a 64-message window, as IPsec's). The tag is libsodium's keyed BLAKE2b-256
 * (crypto_generichash with a key, RFC 7693's MAC mode) of the channel name, a NUL and the datagram
 * before the tag (lcm_types/auth_t.lcm).
 */
#ifndef FDI_LIVE_AUTH_H
#define FDI_LIVE_AUTH_H

#include <stddef.h>
#include <stdint.h>

#include "wire.h"

enum { FDI_AUTH_MAX_KEYS = 64, FDI_AUTH_KEY_BYTES = 32, FDI_AUTH_MAX_SENDERS = 16 };

/* The default of lcm.security.max_skew: the most seconds a message's send time may differ from
 * the receiver's clock (fdi run, fdi plant, fdi alarm list). */
#define FDI_AUTH_MAX_SKEW 30.0

typedef struct fdi_auth fdi_auth;

/* Reads the key file at path; identity is the name this process signs as (it must have a key
 * there), or NULL for a process that only verifies. NULL with the reason (file and line) in err:
 * no such file, readable by others, a malformed line, a repeated name, no key for identity. */
fdi_auth *fdi_auth_load(const char *path, const char *identity, char *err, size_t len);
void fdi_auth_free(fdi_auth *a);
/* The name this process signs as, or NULL. */
const char *fdi_auth_identity(const fdi_auth *a);
/* 1 when name has a key in the file. */
int fdi_auth_has_key(const fdi_auth *a, const char *name);
/* The names in the file, in its order. */
int fdi_auth_key_count(const fdi_auth *a);
const char *fdi_auth_key_name(const fdi_auth *a, int i);

/* Fills the tag: the datagram's last FDI_WIRE_TAG bytes, over everything before them. */
void fdi_auth_sign(const fdi_auth *a, const char *channel, uint8_t *datagram, size_t len);

typedef enum {
  FDI_AUTH_OK,
  FDI_AUTH_UNKNOWN_SENDER, /* no key for the sender it names */
  FDI_AUTH_BAD_TAG,        /* forged, altered, or moved from another channel */
} fdi_auth_result;

/* Verifies a decoded message's tag (w from the checked decoder, wire.h). */
fdi_auth_result fdi_auth_verify(const fdi_auth *a, const char *channel, const void *datagram,
                                const fdi_wire_auth *w);

/* Writes a new key file (mode 0600; refuses to overwrite) with a random key per name. */
int fdi_auth_keygen(const char *path, const char *const *names, int n, char *err, size_t len);

/* Wall clock, microseconds since the Unix epoch (LCM's utime). */
int64_t fdi_auth_now_us(void);

/* Replay protection for one channel: per sender, the newest epoch and a 64-message window of
 * counters in it. */
typedef struct {
  char sender[FDI_WIRE_MAX_SENDER + 1];
  int64_t epoch, top;
  uint64_t seen; /* bit i: counter top - i was accepted */
} fdi_replay_slot;

typedef struct {
  fdi_replay_slot slot[FDI_AUTH_MAX_SENDERS];
  int n;
} fdi_replay;

typedef enum {
  FDI_REPLAY_FRESH,       /* accepted: a counter not seen in the sender's current epoch */
  FDI_REPLAY_NEW_EPOCH,   /* accepted: the sender restarted (or is heard for the first time) */
  FDI_REPLAY_REPEATED,    /* refused: seen before */
  FDI_REPLAY_TOO_OLD,     /* refused: 64 or more behind the newest */
  FDI_REPLAY_OLD_EPOCH,   /* refused: from a run of the sender before its current one */
  FDI_REPLAY_BAD_COUNTER, /* refused: counter < 1 or epoch <= 0 */
  FDI_REPLAY_FULL,        /* refused: more senders than FDI_AUTH_MAX_SENDERS */
} fdi_replay_verdict;

/* Judges (epoch, counter) from sender and records it when accepted. first_contact is set to 1
 * when the sender had not been heard on this channel before (may be NULL). */
fdi_replay_verdict fdi_replay_admit(fdi_replay *r, const char *sender, int64_t epoch,
                                    int64_t counter, int *first_contact);
const char *fdi_replay_text(fdi_replay_verdict v);

#endif
