/*
 * auth.c - key files, tags and replay windows for authenticated live runs (auth.h).
 *
 * The cryptography is libsodium's: the tag is keyed BLAKE2b-256 (crypto_generichash with a
 * 32-byte key, BLAKE2's own MAC mode, RFC 7693), the state after the key kept from the load
 * so that a tag costs the message's blocks only; it measured 2-4x cheaper than
 * HMAC-SHA-512-256 (crypto_auth) on the same bytes in one run (`bench auth`), which kept it
 * under a microsecond a message. sodium_memcmp compares tags in constant time, randombytes_buf
 * draws new keys, sodium_memzero wipes what is let go.
 */
#define _POSIX_C_SOURCE 200809L
#include "auth.h"

#include <errno.h>
#include <fcntl.h>
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

typedef struct {
  char name[FDI_WIRE_MAX_SENDER + 1];
  crypto_generichash_state keyed; /* the state after the key: copied for every tag */
} key_entry;

struct fdi_auth {
  key_entry key[FDI_AUTH_MAX_KEYS];
  int n;
  int self; /* index of the identity's key, -1 none */
};

int64_t fdi_auth_now_us(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

static int find(const fdi_auth *a, const char *name) {
  for (int i = 0; name && i < a->n; i++)
    if (strcmp(a->key[i].name, name) == 0) return i;
  return -1;
}

static int valid_name(const char *s, size_t n) {
  if (n < 1 || n > FDI_WIRE_MAX_SENDER) return 0;
  for (size_t i = 0; i < n; i++) {
    unsigned char c = (unsigned char)s[i];
    if (c <= ' ' || c >= 127) return 0;
  }
  return 1;
}

static int hexval(int c) {
  return c >= '0' && c <= '9'   ? c - '0'
         : c >= 'a' && c <= 'f' ? c - 'a' + 10
         : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                : -1;
}

fdi_auth *fdi_auth_load(const char *path, const char *identity, char *err, size_t len) {
  if (sodium_init() < 0) {
    snprintf(err, len, "libsodium could not be initialised");
    return NULL;
  }
  int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    snprintf(err, len, "key file %s: %s", path, strerror(errno));
    return NULL;
  }
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    snprintf(err, len, "key file %s: not a regular file", path);
    close(fd);
    return NULL;
  }
  if (st.st_uid != geteuid() || (st.st_mode & (S_IRWXG | S_IRWXO))) {
    snprintf(err, len,
             "key file %s: readable or writable by others (mode %04o, owner %ld): it must be the "
             "user's own with mode 0600 or 0400 (chmod 600 %s)",
             path, (unsigned)(st.st_mode & 07777), (long)st.st_uid, path);
    close(fd);
    return NULL;
  }
  FILE *f = fdopen(fd, "r");
  fdi_auth *a = sodium_malloc(sizeof *a); /* guarded, locked memory: keys stay out of swap */
  if (!f || !a) {
    snprintf(err, len, "key file %s: out of memory", path);
    if (f)
      fclose(f);
    else
      close(fd);
    if (a) sodium_free(a);
    return NULL;
  }
  a->n = 0;
  a->self = -1;
  char line[512];
  int ln = 0, rc = 0;
  while (!rc && fgets(line, sizeof line, f)) {
    ln++;
    char *s = line;
    while (*s == ' ' || *s == '\t') s++;
    if (*s == '#' || *s == '\n' || *s == '\0') continue;
    size_t nl = strcspn(s, " \t\n");
    char *hex = s + nl;
    while (*hex == ' ' || *hex == '\t') hex++;
    size_t hl = strcspn(hex, " \t\r\n");
    uint8_t key[FDI_AUTH_KEY_BYTES];
    int ok = valid_name(s, nl) && hl == 2 * FDI_AUTH_KEY_BYTES;
    for (size_t i = 0; ok && i < FDI_AUTH_KEY_BYTES; i++) {
      int hi = hexval(hex[2 * i]), lo = hexval(hex[2 * i + 1]);
      if (hi < 0 || lo < 0)
        ok = 0;
      else
        key[i] = (uint8_t)(hi << 4 | lo);
    }
    if (!ok) {
      snprintf(err, len,
               "%s:%d: a key line is NAME (1 to %d printable characters) and %d hex digits", path,
               ln, FDI_WIRE_MAX_SENDER, 2 * FDI_AUTH_KEY_BYTES);
      rc = -1;
    } else if (a->n == FDI_AUTH_MAX_KEYS) {
      snprintf(err, len, "%s:%d: more than %d keys", path, ln, FDI_AUTH_MAX_KEYS);
      rc = -1;
    } else {
      s[nl] = '\0';
      if (find(a, s) >= 0) {
        snprintf(err, len, "%s:%d: a second key for '%s'", path, ln, s);
        rc = -1;
      } else {
        key_entry *k = &a->key[a->n++];
        snprintf(k->name, sizeof k->name, "%.63s", s);
        crypto_generichash_init(&k->keyed, key, sizeof key, FDI_WIRE_TAG);
      }
    }
    sodium_memzero(key, sizeof key);
    sodium_memzero(line, sizeof line);
  }
  fclose(f);
  if (!rc && a->n == 0) {
    snprintf(err, len, "key file %s: no keys in it (fdi keygen writes one)", path);
    rc = -1;
  }
  if (!rc && identity && (a->self = find(a, identity)) < 0) {
    snprintf(err, len, "key file %s: no key for '%s', the name this process signs as", path,
             identity);
    rc = -1;
  }
  if (rc) {
    sodium_free(a); /* sodium_free wipes it */
    return NULL;
  }
  return a;
}

void fdi_auth_free(fdi_auth *a) {
  if (a) sodium_free(a);
}

const char *fdi_auth_identity(const fdi_auth *a) {
  return a && a->self >= 0 ? a->key[a->self].name : NULL;
}

int fdi_auth_has_key(const fdi_auth *a, const char *name) { return a && find(a, name) >= 0; }

int fdi_auth_key_count(const fdi_auth *a) { return a ? a->n : 0; }

const char *fdi_auth_key_name(const fdi_auth *a, int i) {
  return a && i >= 0 && i < a->n ? a->key[i].name : NULL;
}

static void tag_of(const key_entry *k, const char *channel, const uint8_t *data, size_t n,
                   uint8_t out[FDI_WIRE_TAG]) {
  crypto_generichash_state st = k->keyed;
  crypto_generichash_update(&st, (const unsigned char *)channel, strlen(channel) + 1);
  crypto_generichash_update(&st, data, n);
  crypto_generichash_final(&st, out, FDI_WIRE_TAG);
  sodium_memzero(&st, sizeof st);
}

void fdi_auth_sign(const fdi_auth *a, const char *channel, uint8_t *datagram, size_t len) {
  if (!a || a->self < 0 || len < FDI_WIRE_TAG) return;
  tag_of(&a->key[a->self], channel, datagram, len - FDI_WIRE_TAG, datagram + len - FDI_WIRE_TAG);
}

fdi_auth_result fdi_auth_verify(const fdi_auth *a, const char *channel, const void *datagram,
                                const fdi_wire_auth *w) {
  int i = find(a, w->sender);
  if (i < 0) return FDI_AUTH_UNKNOWN_SENDER;
  uint8_t want[FDI_WIRE_TAG];
  tag_of(&a->key[i], channel, datagram, w->signed_len, want);
  /* constant time: a forger learns nothing from how long the refusal took */
  return sodium_memcmp(want, w->tag, FDI_WIRE_TAG) == 0 ? FDI_AUTH_OK : FDI_AUTH_BAD_TAG;
}

int fdi_auth_keygen(const char *path, const char *const *names, int n, char *err, size_t len) {
  if (sodium_init() < 0) {
    snprintf(err, len, "libsodium could not be initialised");
    return -1;
  }
  for (int i = 0; i < n; i++) {
    if (!valid_name(names[i], strlen(names[i]))) {
      snprintf(err, len, "'%s' is not a sender name: 1 to %d printable characters, no spaces",
               names[i], FDI_WIRE_MAX_SENDER);
      return -1;
    }
    for (int j = 0; j < i; j++)
      if (!strcmp(names[i], names[j])) {
        snprintf(err, len, "'%s' is named twice", names[i]);
        return -1;
      }
  }
  int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) {
    snprintf(err, len, "%s: %s%s", path, strerror(errno),
             errno == EEXIST ? " (a key file is never overwritten: remove it first)" : "");
    return -1;
  }
  FILE *f = fdopen(fd, "w");
  if (!f) {
    close(fd);
    snprintf(err, len, "%s: %s", path, strerror(errno));
    return -1;
  }
  fprintf(f, "# fdi key file (docs/security.md): NAME and a 32-byte key in hex, one per line.\n"
             "# Keep it readable by its owner only; give each station only the keys it needs.\n");
  for (int i = 0; i < n; i++) {
    uint8_t key[FDI_AUTH_KEY_BYTES];
    char hex[2 * FDI_AUTH_KEY_BYTES + 1];
    randombytes_buf(key, sizeof key);
    sodium_bin2hex(hex, sizeof hex, key, sizeof key);
    fprintf(f, "%s %s\n", names[i], hex);
    sodium_memzero(key, sizeof key);
    sodium_memzero(hex, sizeof hex);
  }
  if (fclose(f) != 0) {
    snprintf(err, len, "%s: %s", path, strerror(errno));
    return -1;
  }
  return 0;
}

/* ---- Replay windows ------------------------------------------------------------------------ */

enum { WINDOW = 64 };

fdi_replay_verdict fdi_replay_admit(fdi_replay *r, const char *sender, int64_t epoch,
                                    int64_t counter, int *first_contact) {
  if (first_contact) *first_contact = 0;
  if (counter < 1 || epoch <= 0) return FDI_REPLAY_BAD_COUNTER;
  fdi_replay_slot *s = NULL;
  for (int i = 0; i < r->n && !s; i++)
    if (strcmp(r->slot[i].sender, sender) == 0) s = &r->slot[i];
  if (!s) {
    if (r->n == FDI_AUTH_MAX_SENDERS) return FDI_REPLAY_FULL;
    s = &r->slot[r->n++];
    snprintf(s->sender, sizeof s->sender, "%s", sender);
    s->epoch = epoch, s->top = counter, s->seen = 1;
    if (first_contact) *first_contact = 1;
    return FDI_REPLAY_NEW_EPOCH;
  }
  if (epoch < s->epoch) return FDI_REPLAY_OLD_EPOCH;
  if (epoch > s->epoch) {
    s->epoch = epoch, s->top = counter, s->seen = 1;
    return FDI_REPLAY_NEW_EPOCH;
  }
  if (counter > s->top) {
    uint64_t shift = (uint64_t)(counter - s->top);
    s->seen = shift >= WINDOW ? 1 : s->seen << shift | 1;
    s->top = counter;
    return FDI_REPLAY_FRESH;
  }
  uint64_t back = (uint64_t)(s->top - counter);
  if (back >= WINDOW) return FDI_REPLAY_TOO_OLD;
  if (s->seen >> back & 1) return FDI_REPLAY_REPEATED;
  s->seen |= (uint64_t)1 << back;
  return FDI_REPLAY_FRESH;
}

const char *fdi_replay_text(fdi_replay_verdict v) {
  switch (v) {
  case FDI_REPLAY_FRESH: return "fresh";
  case FDI_REPLAY_NEW_EPOCH: return "a new run of its sender";
  case FDI_REPLAY_REPEATED: return "replayed: its counter was seen before";
  case FDI_REPLAY_TOO_OLD: return "replayed or too late: 64 or more messages behind its sender";
  case FDI_REPLAY_OLD_EPOCH: return "from an earlier run of its sender (replayed)";
  case FDI_REPLAY_BAD_COUNTER: return "counter or epoch not positive";
  case FDI_REPLAY_FULL: return "more senders on the channel than a run allows";
  }
  return "?";
}
