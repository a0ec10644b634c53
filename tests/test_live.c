/* test_live.c - plant and diagram as two processes over LCM (udpm on this host): lockstep is
 * bit-identical to one process; lost, delayed, malformed messages; peer loss; log replay. */
#define _POSIX_C_SOURCE 200809L
#include <time.h>
#include <lcm/lcm.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "support.h"

static const char *plant_cfg = "configs/live/three_tank_plant.cfg";
static const char *diagram_cfg = "configs/live/three_tank_diagram.cfg";

/* A multicast port of its own per test, so that runs do not hear each other. */
static void url_for(int test, char *url, size_t len) {
  snprintf(url, len, "udpm://239.255.76.67:%d?ttl=0", 7700 + 10 * test + (int)(getpid() % 10));
}

static void sleep_ms(long ms) {
  struct timespec ts = {.tv_sec = ms / 1000, .tv_nsec = (ms % 1000) * 1000000L};
  nanosleep(&ts, NULL);
}

/* Starts a command in the background; returns its pid. */
static pid_t spawn(const char *cmd) {
  pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd, (char *)NULL);
    _exit(127);
  }
  return pid;
}

static int wait_exit(pid_t pid) {
  int st = 0;
  waitpid(pid, &st, 0);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Runs plant and diagram in lockstep; the plant's extra options in `plant_opts`. */
static void lockstep_pair(int test, const char *plant_opts, const char *diagram_opts, int *plant_rc,
                          int *diagram_rc) {
  char url[128], cmd[2048];
  url_for(test, url, sizeof url);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi plant --lcm '%s' --set fault1.bias=-8.0 -o %s/tests/live%d_plant.csv %s %s "
           "2> %s/tests/live%d_plant.log",
           build_dir(), url, build_dir(), test, plant_opts, plant_cfg, build_dir(), test);
  pid_t plant = spawn(cmd);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --lcm '%s' -o %s/tests/live%d_diagram.csv %s %s 2> "
           "%s/tests/live%d_diagram.log",
           build_dir(), url, build_dir(), test, diagram_opts, diagram_cfg, build_dir(), test);
  pid_t diagram = spawn(cmd);
  *diagram_rc = wait_exit(diagram);
  *plant_rc = wait_exit(plant);
}

static void test_lockstep_over_udpm_is_bit_identical_to_one_process(void **state) {
  (void)state;
  int prc, drc;
  lockstep_pair(1, "", "", &prc, &drc);
  assert_int_equal(prc, 0);
  assert_int_equal(drc, 0);
  /* The same blocks in one engine (configs/three_tank_fuzzy_rls.cfg), recorded the same way. */
  char cmd[1024], path[512];
  snprintf(cmd, sizeof cmd,
           "%s/fdi sim -n 500 -q --set fault1.bias=-8.0 configs/three_tank_fuzzy_rls.cfg tank.H1 "
           "tank.H2 tank.H3 fault1.OUT > %s/tests/live1_ref_plant.csv && "
           "%s/fdi sim -n 500 -q --set fault1.bias=-8.0 configs/three_tank_fuzzy_rls.cfg "
           "est.LAMBDA[0] est.LAMBDA[1] est.LAMBDA[2] isolate.FAULT lq.U[0] lq.U[1] > "
           "%s/tests/live1_ref_diagram.csv",
           build_dir(), build_dir(), build_dir(), build_dir());
  assert_int_equal(system(cmd), 0);
  const char *pairs[2][2] = {{"live1_plant.csv", "live1_ref_plant.csv"},
                             {"live1_diagram.csv", "live1_ref_diagram.csv"}};
  for (int i = 0; i < 2; i++) {
    snprintf(path, sizeof path, "%s/tests/%s", build_dir(), pairs[i][0]);
    char *live = read_text(path);
    snprintf(path, sizeof path, "%s/tests/%s", build_dir(), pairs[i][1]);
    char *ref = read_text(path);
    assert_non_null(live);
    assert_non_null(ref);
    assert_true(strlen(ref) > 10000); /* 500 rows of 17-digit numbers */
    if (strcmp(live, ref) != 0) fail_msg("%s differs from %s", pairs[i][0], pairs[i][1]);
    free(live), free(ref);
  }
  /* And the diagnosis: sensor 1 named one sample after the onset. */
  snprintf(path, sizeof path, "%s/tests/live1_diagram.log", build_dir());
  char *log = read_text(path);
  assert_non_null(strstr(log, "t = 204.68 s: ALARM from isolate: fault 1 (h1 sensor)"));
  assert_non_null(strstr(log, "0 messages lost, 0 rejected, 0 communication alarms"));
  free(log);
}

static void test_lost_sample_turns_inputs_bad_and_raises_a_communication_alarm(void **state) {
  (void)state;
  int prc, drc;
  lockstep_pair(2, "--drop 100", "--timeout 0.2", &prc, &drc);
  assert_int_equal(prc, 0);
  assert_int_equal(drc, 0);
  char path[512];
  snprintf(path, sizeof path, "%s/tests/live2_diagram.log", build_dir());
  char *log = read_text(path);
  assert_non_null(strstr(
      log,
      "t = 68.00 s: COMMUNICATION ALARM: FDI_SENSORS: sample 100 missing, inputs of 'meas' BAD"));
  assert_non_null(strstr(log, "communication on FDI_SENSORS restored"));
  assert_non_null(strstr(log, "1 messages lost, 0 rejected, 1 communication alarms"));
  free(log);
  /* In the recorded CSV the estimator's outputs are BAD at that sample only (quality 2). */
  snprintf(path, sizeof path, "%s/tests/live2_diagram.csv", build_dir());
  char *csv = read_text(path);
  char *row = strstr(csv, "\n68,");
  assert_non_null(row);
  assert_non_null(strstr(row, ",2,"));
  char *next = strchr(row + 1, '\n');
  char line[1024];
  snprintf(line, sizeof line, "%.*s", (int)(strchr(next + 1, '\n') - next - 1), next + 1);
  assert_null(strstr(line, ",2,")); /* the next sample is GOOD again */
  free(csv);
}

static void test_malformed_messages_are_counted_and_rejected(void **state) {
  (void)state;
  char url[128], cmd[1024], path[512];
  url_for(3, url, sizeof url);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --lcm '%s' -n 20 --peer-timeout 10 %s 2> %s/tests/live3_diagram.log",
           build_dir(), url, diagram_cfg, build_dir());
  pid_t diagram = spawn(cmd);
  sleep_ms(300);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  /* Garbage, a truncated message, and a message of another type (a wrong fingerprint). */
  const unsigned char garbage[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17};
  lcm_publish(lcm, "FDI_SENSORS", garbage, sizeof garbage);
  lcm_publish(lcm, "FDI_SENSORS", garbage, 3);
  unsigned char other[64] = {0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77, 0x88};
  lcm_publish(lcm, "FDI_SENSORS", other, sizeof other);
  lcm_destroy(lcm);
  /* Then a plant, and the run goes on normally. */
  snprintf(cmd, sizeof cmd, "exec %s/fdi plant --lcm '%s' -n 20 %s 2> %s/tests/live3_plant.log",
           build_dir(), url, plant_cfg, build_dir());
  pid_t plant = spawn(cmd);
  assert_int_equal(wait_exit(diagram), 0);
  assert_int_equal(wait_exit(plant), 0);
  snprintf(path, sizeof path, "%s/tests/live3_diagram.log", build_dir());
  char *log = read_text(path);
  assert_non_null(strstr(log, "rejected a message (17 bytes): shorter than a message header"));
  assert_non_null(strstr(log, "0 messages lost, 3 rejected, 0 communication alarms"));
  free(log);
}

static void test_a_lost_peer_ends_the_run_with_status_1(void **state) {
  (void)state;
  char url[128], cmd[1024], out[4096];
  url_for(4, url, sizeof url);
  snprintf(cmd, sizeof cmd, "%s/fdi run --lcm '%s' --peer-timeout 0.5 %s 2>&1", build_dir(), url,
           diagram_cfg);
  assert_int_equal(run_command(cmd, out, sizeof out), 1);
  assert_non_null(strstr(out, "fdi run: nothing received for 0.5 s: peer lost"));
  snprintf(cmd, sizeof cmd, "%s/fdi plant --lcm '%s' --peer-timeout 0.5 %s 2>&1", build_dir(), url,
           plant_cfg);
  assert_int_equal(run_command(cmd, out, sizeof out), 1);
  assert_non_null(strstr(out, "no commands for sample 0 on FDI_COMMANDS within 0.5 s: peer lost"));
}

static void test_a_run_recorded_by_lcm_logger_replays_to_the_same_diagnosis(void **state) {
  (void)state;
  char url[128], cmd[2048], path[512];
  url_for(5, url, sizeof url);
  snprintf(path, sizeof path, "%s/tests/live5.lcmlog", build_dir());
  remove(path);
  snprintf(cmd, sizeof cmd, "exec lcm-logger --lcm-url='%s' -q -f %s > /dev/null 2>&1", url, path);
  pid_t logger = spawn(cmd);
  /* The logger creates its file once it listens; start the run only then. */
  for (int i = 0; i < 100; i++) {
    FILE *f = fopen(path, "rb");
    if (f) {
      fclose(f);
      break;
    }
    sleep_ms(50);
  }
  sleep_ms(300);
  /* Lockstep, paced (--pace): flat out, 20 000 messages a second overflow the logger's socket
   * when the machine is busy, and a recording with holes replays with BAD samples. */
  int prc, drc;
  struct timespec t0, t1;
  clock_gettime(CLOCK_MONOTONIC, &t0);
  lockstep_pair(5, "--pace 250", "", &prc, &drc);
  clock_gettime(CLOCK_MONOTONIC, &t1);
  assert_int_equal(prc, 0);
  assert_int_equal(drc, 0);
  /* 500 samples of 0.68 s at no more than 250 times real time take at least 1.36 s (a lower
   * bound: the pace is a limit, not a speed). */
  double took = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
  assert_true(took >= 499 * 0.68 / 250.0);
  sleep_ms(300);
  kill(logger, SIGINT);
  wait_exit(logger);
  /* The diagram alone, reading the log: the same lambdas and the same diagnosis. */
  snprintf(cmd, sizeof cmd,
           "%s/fdi run --lcm 'file://%s?speed=0' -o %s/tests/live5_replay.csv %s 2> "
           "%s/tests/live5_replay.log",
           build_dir(), path, build_dir(), diagram_cfg, build_dir());
  assert_int_equal(system(cmd), 0);
  snprintf(path, sizeof path, "%s/tests/live5_diagram.csv", build_dir());
  char *live = read_text(path);
  snprintf(path, sizeof path, "%s/tests/live5_replay.csv", build_dir());
  char *replay = read_text(path);
  assert_non_null(live);
  assert_non_null(replay);
  if (strcmp(live, replay) != 0) {
    size_t i = 0;
    while (live[i] && live[i] == replay[i]) i++;
    fail_msg("the replay differs from the live run at byte %zu: ...%.60s... vs ...%.60s...", i,
             live + (i > 20 ? i - 20 : 0), replay + (i > 20 ? i - 20 : 0));
  }
  free(live), free(replay);
  snprintf(path, sizeof path, "%s/tests/live5_replay.log", build_dir());
  char *log = read_text(path);
  assert_non_null(strstr(log, "t = 204.68 s: ALARM from isolate: fault 1 (h1 sensor)"));
  free(log);
}

static void test_a_plant_model_runs_by_name(void **state) {
  (void)state;
  char url[128], cmd[2048], path[512], csv[512];
  url_for(6, url, sizeof url);
  /* A diagram that holds the command at 1 and records what the plant sends. */
  snprintf(path, sizeof path, "%s/tests/live6_ctl.cfg", build_dir());
  FILE *f = fopen(path, "w");
  assert_non_null(f);
  fputs("base_tick = 0.5;\n"
        "blocks = ( { name = \"y\"; type = \"input\"; }, { name = \"u\"; type = \"constant\"; "
        "value = 1.0; } );\n"
        "lcm = { subscribe = ( { channel = \"FDI_SENSORS\"; block = \"y\"; } );\n"
        "  publish = ( { channel = \"FDI_COMMANDS\"; type = \"commands\"; signals = [\"u.OUT\"]; } "
        "); };\n"
        "sim = { ticks = 8; record = [\"y.OUT\"]; };\n",
        f);
  fclose(f);
  snprintf(
      cmd, sizeof cmd,
      "exec %s/fdi plant --lcm '%s' -n 8 --period 0.5 --set plant.T=2.0 first_order 2>/dev/null",
      build_dir(), url);
  pid_t plant = spawn(cmd);
  snprintf(csv, sizeof csv, "%s/tests/live6.csv", build_dir());
  snprintf(cmd, sizeof cmd, "%s/fdi run --lcm '%s' -o %s %s 2>/dev/null", build_dir(), url, csv,
           path);
  assert_int_equal(system(cmd), 0);
  assert_int_equal(wait_exit(plant), 0);
  /* The model alone, a unit step through 1 / (2 s + 1): y(t) = 1 - exp(-t / 2). */
  char *text = read_text(csv);
  assert_non_null(text);
  int rows = 0;
  for (char *line = strchr(text, '\n'); line && line[1]; line = strchr(line + 1, '\n')) {
    double t, y;
    int q;
    assert_int_equal(sscanf(line + 1, "%lf,%lf,%d", &t, &y, &q), 3);
    assert_near(y, 1.0 - exp(-t / 2.0), 1e-6);
    rows++;
  }
  assert_int_equal(rows, 8);
  free(text);
}

int main(void) {
  signal(SIGPIPE, SIG_IGN);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lockstep_over_udpm_is_bit_identical_to_one_process),
      cmocka_unit_test(test_lost_sample_turns_inputs_bad_and_raises_a_communication_alarm),
      cmocka_unit_test(test_malformed_messages_are_counted_and_rejected),
      cmocka_unit_test(test_a_lost_peer_ends_the_run_with_status_1),
      cmocka_unit_test(test_a_run_recorded_by_lcm_logger_replays_to_the_same_diagnosis),
      cmocka_unit_test(test_a_plant_model_runs_by_name),
  };
  return cmocka_run_group_tests_name("live", tests, NULL, NULL);
}
