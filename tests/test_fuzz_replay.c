/* test_fuzz_replay.c - replays the fuzz corpus (tests/fuzz/config, tests/fuzz/wire): the seeds
 * and every input that ever crashed a target. A crash, a leak or a sanitizer report (make
 * check, make valgrind) fails the run. New crashers found by `make fuzz` go into these folders. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../fuzz/targets.h"
#include "support.h"

static int replay_dir(const char *dir, int (*target)(const uint8_t *, size_t)) {
  DIR *d = opendir(dir);
  if (!d) fail_msg("cannot open %s", dir);
  int n = 0;
  struct dirent *ent;
  while ((ent = readdir(d))) {
    if (ent->d_name[0] == '.') continue;
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", dir, ent->d_name);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static uint8_t buf[1 << 16];
    size_t len = fread(buf, 1, sizeof buf, f);
    fclose(f);
    target(buf, len);
    n++;
  }
  closedir(d);
  return n;
}

static void test_config_corpus_replays_cleanly(void **state) {
  (void)state;
  int n = replay_dir("tests/fuzz/config", fdi_fuzz_config);
  print_message("%d config inputs\n", n);
  assert_true(n >= 10);
}

/* Files in dir whose name begins with prefix. */
static int count_prefix(const char *dir, const char *prefix) {
  DIR *d = opendir(dir);
  assert_non_null(d);
  int n = 0;
  struct dirent *ent;
  while ((ent = readdir(d))) n += strncmp(ent->d_name, prefix, strlen(prefix)) == 0;
  closedir(d);
  return n;
}

static void test_wire_corpus_replays_cleanly(void **state) {
  (void)state;
  int n = replay_dir("tests/fuzz/wire", fdi_fuzz_wire);
  print_message("%d datagrams\n", n);
  assert_true(n >= 20);
  /* every channel the project receives has its malformed messages here */
  assert_true(count_prefix("tests/fuzz/wire", "alarm_command_") >= 4);
  assert_true(count_prefix("tests/fuzz/wire", "alarm_") -
                  count_prefix("tests/fuzz/wire", "alarm_command_") >=
              3);
  assert_true(count_prefix("tests/fuzz/wire", "signals_") >= 3);
  assert_true(count_prefix("tests/fuzz/wire", "commands_") +
                  count_prefix("tests/fuzz/wire", "crash_commands_") >=
              2);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_config_corpus_replays_cleanly),
      cmocka_unit_test(test_wire_corpus_replays_cleanly),
  };
  return cmocka_run_group_tests_name("fuzz_replay", tests, NULL, NULL);
}
