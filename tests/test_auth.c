/* test_auth.c - message authentication (live/auth.c) and the checked decoders of every channel
 * (live/wire.c): key files and their refusals, tags against tampering and moved channels, the
 * replay window case by case, and each decoder against lcm-gen's encoder, with the malformed
 * messages outside checks found (a string length of -1, of 2^31 - 1, no NUL, every truncation). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "../live/auth.h"
#include "../live/wire.h"
#include "fdi_alarm_command_t.h"
#include "fdi_alarm_reply_t.h"
#include "fdi_alarm_t.h"
#include "fdi_signals_t.h"
#include "support.h"

static void path_for(const char *name, char *path, size_t len) {
  snprintf(path, len, "%s/tests/%s", build_dir(), name);
  remove(path);
}

static fdi_auth *load_text(const char *name, const char *text, const char *identity, char *err,
                           size_t len) {
  char path[512];
  path_for(name, path, sizeof path);
  write_text(path, text);
  chmod(path, 0600);
  return fdi_auth_load(path, identity, err, len);
}

static void test_key_files_load_and_their_faults_are_named(void **state) {
  (void)state;
  char path[512], err[512];
  path_for("auth_ok.keys", path, sizeof path);
  const char *names[] = {"plant", "diagram", "alice"};
  assert_int_equal(fdi_auth_keygen(path, names, 3, err, sizeof err), 0);
  struct stat st;
  assert_int_equal(stat(path, &st), 0);
  assert_int_equal(st.st_mode & 0777, 0600);
  /* never over an existing file */
  assert_int_equal(fdi_auth_keygen(path, names, 3, err, sizeof err), -1);
  assert_non_null(strstr(err, "never overwritten"));
  fdi_auth *a = fdi_auth_load(path, "alice", err, sizeof err);
  assert_non_null(a);
  assert_string_equal(fdi_auth_identity(a), "alice");
  assert_int_equal(fdi_auth_key_count(a), 3);
  assert_string_equal(fdi_auth_key_name(a, 1), "diagram");
  assert_true(fdi_auth_has_key(a, "plant"));
  assert_false(fdi_auth_has_key(a, "mallory"));
  fdi_auth_free(a);
  assert_null(fdi_auth_load(path, "mallory", err, sizeof err));
  assert_non_null(strstr(err, "no key for 'mallory'"));
  chmod(path, 0644);
  assert_null(fdi_auth_load(path, NULL, err, sizeof err));
  assert_non_null(strstr(err, "readable or writable by others (mode 0644"));
  assert_non_null(strstr(err, "chmod 600"));
  assert_null(fdi_auth_load("/nonexistent/fdi.keys", NULL, err, sizeof err));
  assert_non_null(strstr(err, "key file /nonexistent/fdi.keys: No such file"));
  const char *k64 = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";
  char text[1024];
  snprintf(text, sizeof text, "# comment\n\nplant %s\nbad %.63s\n", k64, k64);
  assert_null(load_text("auth_short.keys", text, NULL, err, sizeof err));
  assert_non_null(strstr(err, "auth_short.keys:4: a key line is NAME"));
  snprintf(text, sizeof text, "plant %s\nplant %s\n", k64, k64);
  assert_null(load_text("auth_twice.keys", text, NULL, err, sizeof err));
  assert_non_null(strstr(err, "auth_twice.keys:2: a second key for 'plant'"));
  snprintf(text, sizeof text, "plant %.62szz\n", k64);
  assert_null(load_text("auth_hex.keys", text, NULL, err, sizeof err));
  assert_non_null(strstr(err, "auth_hex.keys:1:"));
  assert_null(load_text("auth_empty.keys", "# nothing\n", NULL, err, sizeof err));
  assert_non_null(strstr(err, "no keys in it"));
}

/* A signals_t of three values from `who`, encoded by lcm-gen and signed. */
static int signed_sample(const fdi_auth *key, const char *channel, const char *who, int64_t counter,
                         unsigned char *buf, int len) {
  double v[3] = {1.0, 2.0, 3.0};
  int8_t q[3] = {0, 1, 2};
  char *names[3] = {"a", "bb", "ccc"};
  fdi_signals_t m = {.utime = 1,
                     .seq = 7,
                     .t = 0.5,
                     .n = 3,
                     .values = v,
                     .quality = q,
                     .names = names,
                     .auth = {.sender = (char *)who, .epoch = 99, .counter = counter}};
  int n = fdi_signals_t_encode(buf, 0, len, &m);
  assert_true(n > 0);
  fdi_auth_sign(key, channel, buf, (size_t)n);
  return n;
}

static void test_tags_verify_and_any_change_breaks_them(void **state) {
  (void)state;
  const char *k1 = "plant 0101010101010101010101010101010101010101010101010101010101010101\n"
                   "diagram 0202020202020202020202020202020202020202020202020202020202020202\n";
  const char *k2 = "plant 0303030303030303030303030303030303030303030303030303030303030303\n";
  char err[512];
  fdi_auth *a = load_text("auth_a.keys", k1, "plant", err, sizeof err);
  fdi_auth *forger = load_text("auth_b.keys", k2, "plant", err, sizeof err);
  assert_non_null(a);
  assert_non_null(forger);
  unsigned char buf[512];
  int n = signed_sample(a, "FDI_SENSORS", "plant", 1, buf, sizeof buf);
  double v[64];
  int8_t q[64];
  fdi_wire_vector m;
  assert_int_equal(fdi_wire_decode_vector(buf, (size_t)n, __fdi_signals_t_get_hash(), 64, &m, v, q),
                   FDI_WIRE_OK);
  assert_string_equal(m.auth.sender, "plant");
  assert_int_equal(m.auth.epoch, 99);
  assert_int_equal(m.auth.counter, 1);
  assert_int_equal(m.auth.signed_len, (size_t)n - FDI_WIRE_TAG);
  assert_int_equal(fdi_auth_verify(a, "FDI_SENSORS", buf, &m.auth), FDI_AUTH_OK);
  /* moved to another channel */
  assert_int_equal(fdi_auth_verify(a, "FDI_SENSORS2", buf, &m.auth), FDI_AUTH_BAD_TAG);
  /* every single bit flipped anywhere before the tag, or in it, breaks it */
  int broken = 0;
  for (int i = 8; i < n; i++)
    for (int bit = 0; bit < 8; bit++) {
      buf[i] ^= (unsigned char)(1u << bit);
      fdi_wire_vector m2;
      if (fdi_wire_decode_vector(buf, (size_t)n, __fdi_signals_t_get_hash(), 64, &m2, v, q) !=
              FDI_WIRE_OK ||
          fdi_auth_verify(a, "FDI_SENSORS", buf, &m2.auth) != FDI_AUTH_OK)
        broken++;
      buf[i] ^= (unsigned char)(1u << bit);
    }
  assert_int_equal(broken, 8 * (n - 8));
  /* signed with another key under the same name, or naming a sender without a key */
  n = signed_sample(forger, "FDI_SENSORS", "plant", 2, buf, sizeof buf);
  assert_int_equal(fdi_wire_decode_vector(buf, (size_t)n, __fdi_signals_t_get_hash(), 64, &m, v, q),
                   FDI_WIRE_OK);
  assert_int_equal(fdi_auth_verify(a, "FDI_SENSORS", buf, &m.auth), FDI_AUTH_BAD_TAG);
  n = signed_sample(forger, "FDI_SENSORS", "mallory", 3, buf, sizeof buf);
  assert_int_equal(fdi_wire_decode_vector(buf, (size_t)n, __fdi_signals_t_get_hash(), 64, &m, v, q),
                   FDI_WIRE_OK);
  assert_int_equal(fdi_auth_verify(a, "FDI_SENSORS", buf, &m.auth), FDI_AUTH_UNKNOWN_SENDER);
  fdi_auth_free(a);
  fdi_auth_free(forger);
}

static void test_the_replay_window_takes_each_counter_once(void **state) {
  (void)state;
  fdi_replay r = {.n = 0};
  int first;
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 1, &first), FDI_REPLAY_NEW_EPOCH);
  assert_int_equal(first, 1);
  for (int64_t c = 2; c <= 100; c++)
    if (c != 50) assert_int_equal(fdi_replay_admit(&r, "plant", 10, c, &first), FDI_REPLAY_FRESH);
  assert_int_equal(first, 0);
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 100, NULL), FDI_REPLAY_REPEATED);
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 60, NULL), FDI_REPLAY_REPEATED);
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 50, NULL), FDI_REPLAY_FRESH); /* late */
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 50, NULL), FDI_REPLAY_REPEATED);
  /* 63 behind the newest: still in the window, and seen; 64 behind: out of it */
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 37, NULL), FDI_REPLAY_REPEATED);
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 36, NULL), FDI_REPLAY_TOO_OLD);
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 1000, NULL), FDI_REPLAY_FRESH);
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 937, NULL), FDI_REPLAY_FRESH);   /* 63 back */
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 936, NULL), FDI_REPLAY_TOO_OLD); /* 64 */
  assert_int_equal(fdi_replay_admit(&r, "plant", 11, 1, NULL), FDI_REPLAY_NEW_EPOCH);
  assert_int_equal(fdi_replay_admit(&r, "plant", 10, 2000, NULL), FDI_REPLAY_OLD_EPOCH);
  assert_int_equal(fdi_replay_admit(&r, "plant", 11, 0, NULL), FDI_REPLAY_BAD_COUNTER);
  assert_int_equal(fdi_replay_admit(&r, "plant", 0, 5, NULL), FDI_REPLAY_BAD_COUNTER);
  /* another sender has a window of its own */
  assert_int_equal(fdi_replay_admit(&r, "alice", 5, 1, &first), FDI_REPLAY_NEW_EPOCH);
  assert_int_equal(first, 1);
  for (int i = 2; i < FDI_AUTH_MAX_SENDERS; i++) {
    char nm[16];
    snprintf(nm, sizeof nm, "s%d", i);
    assert_int_equal(fdi_replay_admit(&r, nm, 1, 1, NULL), FDI_REPLAY_NEW_EPOCH);
  }
  assert_int_equal(fdi_replay_admit(&r, "one too many", 1, 1, NULL), FDI_REPLAY_FULL);
}

static void put_be(unsigned char *p, uint64_t x, int bytes) {
  for (int i = bytes - 1; i >= 0; i--) p[i] = (unsigned char)(x & 0xff), x >>= 8;
}

static void
test_alarm_commands_decode_as_lcm_gen_encodes_them_and_malformed_ones_are_refused(void **state) {
  (void)state;
  int64_t hash = __fdi_alarm_command_t_get_hash();
  fdi_alarm_command_t c = {.utime = 123456789,
                           .block = "board",
                           .alarm = "h1 sensor",
                           .command = "shelve",
                           .duration = 60.5,
                           .operator_id = "alice",
                           .auth = {.sender = "alice", .epoch = 5, .counter = 9}};
  unsigned char buf[512];
  int n = fdi_alarm_command_t_encode(buf, 0, sizeof buf, &c);
  fdi_wire_alarm_command w;
  assert_int_equal(fdi_wire_decode_alarm_command(buf, (size_t)n, hash, &w), FDI_WIRE_OK);
  assert_int_equal(w.utime, 123456789);
  assert_string_equal(w.block, "board");
  assert_string_equal(w.alarm, "h1 sensor");
  assert_string_equal(w.command, "shelve");
  assert_string_equal(w.operator_id, "alice");
  assert_true(w.duration == 60.5);
  assert_string_equal(w.auth.sender, "alice");
  assert_int_equal(w.auth.counter, 9);
  /* every truncation, and one byte more */
  for (int len = 0; len < n; len++)
    assert_int_not_equal(fdi_wire_decode_alarm_command(buf, (size_t)len, hash, &w), FDI_WIRE_OK);
  assert_int_equal(fdi_wire_decode_alarm_command(buf, (size_t)n + 1, hash, &w), FDI_WIRE_TRAILING);
  assert_int_equal(fdi_wire_decode_alarm_command(buf, (size_t)n, hash ^ 1, &w), FDI_WIRE_TYPE);
  /* the outside checks' messages: length -1 in 26 bytes, 2^31 - 1 in 32, no NUL, inner NUL */
  unsigned char m[64];
  memset(m, 'x', sizeof m);
  put_be(m, (uint64_t)hash, 8);
  put_be(m + 16, 0xffffffffu, 4);
  assert_int_equal(fdi_wire_decode_alarm_command(m, 26, hash, &w), FDI_WIRE_STRING);
  put_be(m + 16, 0x7fffffffu, 4);
  assert_int_equal(fdi_wire_decode_alarm_command(m, 32, hash, &w), FDI_WIRE_STRING);
  put_be(m + 16, 6, 4);
  assert_int_equal(fdi_wire_decode_alarm_command(m, 40, hash, &w), FDI_WIRE_STRING);
  m[20 + 5] = '\0', m[20 + 2] = '\0';
  assert_int_equal(fdi_wire_decode_alarm_command(m, 40, hash, &w), FDI_WIRE_STRING);
  /* a string of 256 bytes is over the bound even when the datagram holds it */
  char longer[300];
  memset(longer, 'b', 256);
  longer[256] = '\0';
  c.block = longer;
  n = fdi_alarm_command_t_encode(buf, 0, sizeof buf, &c);
  assert_int_equal(fdi_wire_decode_alarm_command(buf, (size_t)n, hash, &w), FDI_WIRE_STRING);
  longer[255] = '\0';
  n = fdi_alarm_command_t_encode(buf, 0, sizeof buf, &c);
  assert_int_equal(fdi_wire_decode_alarm_command(buf, (size_t)n, hash, &w), FDI_WIRE_OK);
}

static void
test_alarms_decode_as_lcm_gen_encodes_them_and_malformed_ones_are_refused(void **state) {
  (void)state;
  int64_t hash = __fdi_alarm_t_get_hash();
  int32_t cands[3] = {1, 3, -7};
  fdi_alarm_t a = {.utime = 42,
                   .seq = 300,
                   .t = 204.68,
                   .block = "isolate",
                   .index = -1,
                   .name = "h1 sensor",
                   .state = 1,
                   .priority = 2,
                   .active = 1,
                   .t_raised = 204.68,
                   .shelved_until = -1.0,
                   .fault_id = 1,
                   .n_candidates = 3,
                   .candidates = cands,
                   .auth = {.sender = "diagram", .epoch = 1, .counter = 2}};
  unsigned char buf[512];
  int n = fdi_alarm_t_encode(buf, 0, sizeof buf, &a);
  fdi_wire_alarm w;
  int32_t got[64];
  assert_int_equal(fdi_wire_decode_alarm(buf, (size_t)n, hash, &w, got, 64), FDI_WIRE_OK);
  assert_int_equal(w.seq, 300);
  assert_string_equal(w.block, "isolate");
  assert_string_equal(w.name, "h1 sensor");
  assert_int_equal(w.index, -1);
  assert_int_equal(w.state, 1);
  assert_int_equal(w.priority, 2);
  assert_true(w.t == 204.68 && w.shelved_until == -1.0);
  assert_int_equal(w.n_candidates, 3);
  assert_int_equal(got[0], 1), assert_int_equal(got[1], 3), assert_int_equal(got[2], -7);
  assert_int_equal(fdi_wire_decode_alarm(buf, (size_t)n, hash, &w, got, 2), FDI_WIRE_COUNT);
  for (int len = 0; len < n; len++)
    assert_int_not_equal(fdi_wire_decode_alarm(buf, (size_t)len, hash, &w, got, 64), FDI_WIRE_OK);
  /* the 42-byte alarm_t that killed fdi alarm list: a name promising 2^31 - 1 bytes */
  unsigned char m[64];
  memcpy(m, buf, 42);
  put_be(m + 32, 0x7fffffffu, 4);
  assert_int_equal(fdi_wire_decode_alarm(m, 42, hash, &w, got, 64), FDI_WIRE_STRING);
  /* a candidate count of -1 or 2^31 - 1 */
  int at = n - FDI_WIRE_AUTH_MIN - 7 /* "diagram" */ - 3 * 4 - 4;
  put_be(buf + at, 0xffffffffu, 4);
  assert_int_equal(fdi_wire_decode_alarm(buf, (size_t)n, hash, &w, got, 64), FDI_WIRE_COUNT);
  put_be(buf + at, 0x7fffffffu, 4);
  assert_int_equal(fdi_wire_decode_alarm(buf, (size_t)n, hash, &w, got, 64), FDI_WIRE_COUNT);
}

static void test_alarm_replies_decode_as_lcm_gen_encodes_them(void **state) {
  (void)state;
  int64_t hash = __fdi_alarm_reply_t_get_hash();
  fdi_alarm_reply_t r = {.utime = 7,
                         .operator_id = "alice",
                         .command_epoch = 123456,
                         .block = "board",
                         .alarm = "h1 sensor",
                         .command = "ack",
                         .applied = 0,
                         .reason = "block 'board' has no alarm 'h1 sensor'",
                         .t = 3.25,
                         .auth = {.sender = "diagram", .epoch = 9, .counter = 3}};
  unsigned char buf[512];
  int n = fdi_alarm_reply_t_encode(buf, 0, sizeof buf, &r);
  fdi_wire_alarm_reply w;
  assert_int_equal(fdi_wire_decode_alarm_reply(buf, (size_t)n, hash, &w), FDI_WIRE_OK);
  assert_string_equal(w.operator_id, "alice");
  assert_int_equal(w.command_epoch, 123456);
  assert_string_equal(w.reason, "block 'board' has no alarm 'h1 sensor'");
  assert_int_equal(w.applied, 0);
  assert_true(w.t == 3.25);
  assert_string_equal(w.auth.sender, "diagram");
  for (int len = 0; len < n; len++)
    assert_int_not_equal(fdi_wire_decode_alarm_reply(buf, (size_t)len, hash, &w), FDI_WIRE_OK);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_key_files_load_and_their_faults_are_named),
      cmocka_unit_test(test_tags_verify_and_any_change_breaks_them),
      cmocka_unit_test(test_the_replay_window_takes_each_counter_once),
      cmocka_unit_test(
          test_alarm_commands_decode_as_lcm_gen_encodes_them_and_malformed_ones_are_refused),
      cmocka_unit_test(test_alarms_decode_as_lcm_gen_encodes_them_and_malformed_ones_are_refused),
      cmocka_unit_test(test_alarm_replies_decode_as_lcm_gen_encodes_them),
  };
  return cmocka_run_group_tests_name("auth", tests, NULL, NULL);
}
