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
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include "fdi_alarm_command_t.h"
#include "fdi_alarm_t.h"
#include "fdi_commands_t.h"
#include "fdi_signals_t.h"
#include "fdi_write_reply_t.h"
#include "../live/auth.h"
#include "../live/udpm_rx.h"
#include "fdi/live.h"
#include "fdi/sim.h"
#include "support.h"

/* The run's key file (every child finds it in FDI_LCM_KEYS) and a forger's, with other keys
 * under the same names. The test signs what it sends as the peer it plays. */
static char keys_path[512], forger_path[512];
static fdi_auth *as_plant, *as_diagram, *as_forger;
static int64_t test_epoch, test_counter;

/* The auth trailer of the next message the test sends as `who`. */
static fdi_auth_t trailer(const char *who) {
  return (fdi_auth_t){.sender = (char *)who, .epoch = test_epoch, .counter = ++test_counter};
}

/* Signs an encoded message with `key` (NULL: sent unsigned) and publishes it. */
static void publish_signed(lcm_t *lcm, const fdi_auth *key, const char *channel, unsigned char *buf,
                           int n) {
  if (key) fdi_auth_sign(key, channel, buf, (size_t)n);
  lcm_publish(lcm, channel, buf, (unsigned)n);
}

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

/* Runs plant and diagram in lockstep from the given configs; extra options in `*_opts`. */
static void lockstep_configs(int test, const char *pcfg, const char *dcfg, const char *plant_opts,
                             const char *diagram_opts, int *plant_rc, int *diagram_rc) {
  char url[128], cmd[2048];
  url_for(test, url, sizeof url);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi plant --lcm '%s' --set fault1.bias=-8.0 -o %s/tests/live%d_plant.csv %s %s "
           "2> %s/tests/live%d_plant.log",
           build_dir(), url, build_dir(), test, plant_opts, pcfg, build_dir(), test);
  pid_t plant = spawn(cmd);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --lcm '%s' -o %s/tests/live%d_diagram.csv %s %s 2> "
           "%s/tests/live%d_diagram.log",
           build_dir(), url, build_dir(), test, diagram_opts, dcfg, build_dir(), test);
  pid_t diagram = spawn(cmd);
  *diagram_rc = wait_exit(diagram);
  *plant_rc = wait_exit(plant);
}

/* Runs plant and diagram in lockstep; the plant's extra options in `plant_opts`. */
static void lockstep_pair(int test, const char *plant_opts, const char *diagram_opts, int *plant_rc,
                          int *diagram_rc) {
  lockstep_configs(test, plant_cfg, diagram_cfg, plant_opts, diagram_opts, plant_rc, diagram_rc);
}

/* The lockstep run of test `test` against the same blocks in one engine
 * (configs/three_tank_fuzzy_rls.cfg), recorded the same way: byte for byte. */
static void assert_lockstep_equals_one_process(int test) {
  char cmd[1024], path[512], names[2][2][64];
  snprintf(cmd, sizeof cmd,
           "%s/fdi sim -n 500 -q --set fault1.bias=-8.0 configs/three_tank_fuzzy_rls.cfg tank.H1 "
           "tank.H2 tank.H3 fault1.OUT > %s/tests/live%d_ref_plant.csv && "
           "%s/fdi sim -n 500 -q --set fault1.bias=-8.0 configs/three_tank_fuzzy_rls.cfg "
           "est.LAMBDA[0] est.LAMBDA[1] est.LAMBDA[2] isolate.FAULT lq.U[0] lq.U[1] est.RPRIME[0] "
           "est.RPRIME[1] est.RPRIME[2] board.STATE[0] board.STATE[1] board.STATE[2] > "
           "%s/tests/live%d_ref_diagram.csv",
           build_dir(), build_dir(), test, build_dir(), build_dir(), test);
  assert_int_equal(system(cmd), 0);
  const char *side[2] = {"plant", "diagram"};
  for (int i = 0; i < 2; i++) {
    snprintf(names[i][0], sizeof names[i][0], "live%d_%s.csv", test, side[i]);
    snprintf(names[i][1], sizeof names[i][1], "live%d_ref_%s.csv", test, side[i]);
    snprintf(path, sizeof path, "%s/tests/%s", build_dir(), names[i][0]);
    char *live = read_text(path);
    snprintf(path, sizeof path, "%s/tests/%s", build_dir(), names[i][1]);
    char *ref = read_text(path);
    assert_non_null(live);
    assert_non_null(ref);
    assert_true(strlen(ref) > 10000); /* 500 rows of 17-digit numbers */
    if (strcmp(live, ref) != 0) fail_msg("%s differs from %s", names[i][0], names[i][1]);
    free(live), free(ref);
  }
  /* And the diagnosis: sensor 1 named one sample after the onset. */
  snprintf(path, sizeof path, "%s/tests/live%d_diagram.log", build_dir(), test);
  char *log = read_text(path);
  assert_non_null(strstr(log, "t = 204.68 s: ALARM from isolate: fault 1 (h1 sensor)"));
  assert_non_null(strstr(log, "0 messages lost, 0 rejected, 0 communication alarms"));
  free(log);
  /* Each side's share of a sample: from the peer's message to its own answer, over every
   * sample it answered (the diagram all but its first, the plant all but the first and the
   * last: the one it sends before the diagram's first answer, and the one after the end) */
  for (int i = 0; i < 2; i++) {
    snprintf(path, sizeof path, "%s/tests/live%d_%s.log", build_dir(), test, side[i]);
    log = read_text(path);
    const char *at = strstr(log, "us a sample from the peer's message to this process's answer");
    if (!at) fail_msg("%s: no answer time in the summary", path);
    while (at > log && at[-1] != '\n') at--; /* the line: "fdi plant: 15.9 us a sample ..." */
    double us = 0.0;
    long samples = 0;
    assert_int_equal(sscanf(at,
                            "%*[^:]: %lf us a sample from the peer's message to this "
                            "process's answer (%ld samples",
                            &us, &samples),
                     2);
    print_message("%s: %.1f us a sample answering, over %ld samples\n", side[i], us, samples);
    assert_true(us > 0.0 && us < 1e5);
    /* (a diagram restarted warm after 200 samples answers the other 300 but its first) */
    if (i ? samples != 499 && samples != 299 : samples != 498)
      fail_msg("%s answered %ld samples", side[i], samples);
    free(log);
  }
}

static void test_lockstep_over_udpm_is_bit_identical_to_one_process(void **state) {
  (void)state;
  int prc, drc;
  lockstep_pair(1, "", "", &prc, &drc);
  assert_int_equal(prc, 0);
  assert_int_equal(drc, 0);
  assert_lockstep_equals_one_process(1);
}

/* A copy of a config with `line` added at the start of its lcm group, in the build folder. */
static void config_with_lcm_line(const char *from, const char *to, const char *line) {
  char *text = read_text(from);
  assert_non_null(text);
  char *at = strstr(text, "lcm = {\n");
  assert_non_null(at);
  at += strlen("lcm = {\n");
  write_text(to, "%.*s%s\n%s", (int)(at - text), text, line, at);
  free(text);
}

/* LCM's own receive thread (lcm.receiver = "lcm"), and sleeping at once for each message
 * (spin = 0), give the same run as the direct receiver polling first. */
/* A warm restart in the middle of a live run: the diagram runs 200 samples and writes its
 * snapshot as it ends, a new diagram process restores it and runs the other 300, the plant in
 * lockstep waits for it meanwhile. Both diagrams' records together are the one-process run's,
 * byte for byte, the diagnosis included: nothing re-learnt, nothing lost. */
static void test_a_diagram_restarts_warm_from_its_snapshot(void **state) {
  (void)state;
  char url[128], cmd[2048], snap[512], part[512], joined[600];
  const char *b = build_dir();
  url_for(27, url, sizeof url);
  snprintf(snap, sizeof snap, "%s/tests/live27.snap", b);
  remove(snap);
  snprintf(
      cmd, sizeof cmd,
      "exec %s/fdi plant --lcm '%s' --set fault1.bias=-8.0 -n 500 -o %s/tests/live27_plant.csv "
      "%s 2> %s/tests/live27_plant.log",
      b, url, b, plant_cfg, b);
  pid_t plant = spawn(cmd);
  for (int half = 0; half < 2; half++) {
    snprintf(cmd, sizeof cmd,
             "exec %s/fdi run --lcm '%s' --no-view %s %s -o %s/tests/live27_d%d.csv %s 2> "
             "%s/tests/live27_d%d.log",
             b, url, half ? "--restore" : "-n 200 --snapshot", snap, b, half, diagram_cfg, b, half);
    assert_int_equal(wait_exit(spawn(cmd)), 0);
  }
  assert_int_equal(wait_exit(plant), 0);
  /* the second record after the first's rows, as one run's record */
  snprintf(
      cmd, sizeof cmd,
      "cd %s/tests && { cat live27_d0.csv; tail -n +2 live27_d1.csv; } > live27_diagram.csv && "
      "cp live27_d1.log live27_diagram.log && grep -q 'carrying on from scan 200' "
      "live27_d1.log",
      b);
  assert_int_equal(system(cmd), 0);
  snprintf(part, sizeof part, "%s/tests/live27_d0.log", b);
  char *log = read_text(part);
  assert_non_null(strstr(log, "snapshot written to"));
  free(log);
  snprintf(joined, sizeof joined, "%s.part", snap);
  assert_int_not_equal(access(joined, F_OK), 0); /* no half-written file left */
  assert_lockstep_equals_one_process(27);
}

/* On request: SIGUSR1 to a running diagram writes a snapshot between two scans, said in its log,
 * which a fresh engine of the same config restores. */
static void test_sigusr1_asks_a_running_diagram_for_a_snapshot(void **state) {
  (void)state;
  char url[128], cmd[2048], snap[512], path[512];
  const char *b = build_dir();
  url_for(28, url, sizeof url);
  snprintf(snap, sizeof snap, "%s/tests/live28.snap", b);
  remove(snap);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi plant --lcm '%s' --pace 100 -n 500 %s 2> %s/tests/live28_plant.log", b, url,
           plant_cfg, b);
  pid_t plant = spawn(cmd);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --lcm '%s' --no-view --snapshot %s %s 2> %s/tests/live28_d.log", b, url,
           snap, diagram_cfg, b);
  pid_t diagram = spawn(cmd);
  sleep_ms(1500); /* 500 samples of 0.68 s at 100 times real time: 3.4 s */
  kill(diagram, SIGUSR1);
  assert_int_equal(wait_exit(diagram), 0);
  assert_int_equal(wait_exit(plant), 0);
  snprintf(path, sizeof path, "%s/tests/live28_d.log", b);
  char *log = read_text(path);
  if (!strstr(log, "(asked for)")) fail_msg("no snapshot on SIGUSR1: %s", log);
  free(log);
  char err[FDI_ERR_LEN];
  fdi_load_options lo = {.add_types = fdi_sim_add_types};
  fdi_engine *e = fdi_engine_load(diagram_cfg, &lo, err, sizeof err);
  assert_non_null(e);
  FILE *f = fopen(snap, "rb");
  assert_non_null(f);
  if (fdi_engine_restore(e, f, err, sizeof err) != FDI_OK) fail_msg("%s", err);
  fclose(f);
  assert_true(fdi_engine_time(e) > 0.0);
  fdi_engine_free(e);
}

static void test_lockstep_with_lcms_receive_thread_and_no_spin_is_the_same(void **state) {
  (void)state;
  char pcfg[512], dcfg[512];
  snprintf(pcfg, sizeof pcfg, "%s/tests/plant_lcm_receiver.cfg", build_dir());
  snprintf(dcfg, sizeof dcfg, "%s/tests/diagram_lcm_receiver.cfg", build_dir());
  config_with_lcm_line(plant_cfg, pcfg, "  receiver = \"lcm\";\n  spin = 0.0;");
  config_with_lcm_line(diagram_cfg, dcfg, "  receiver = \"lcm\";\n  spin = 0.0;");
  int prc, drc;
  lockstep_configs(13, pcfg, dcfg, "", "", &prc, &drc);
  assert_int_equal(prc, 0);
  assert_int_equal(drc, 0);
  assert_lockstep_equals_one_process(13);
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
  /* And a datagram on the group that is not LCM's at all: skipped, and said in the summary. */
  int fd = socket(AF_INET, SOCK_DGRAM, 0);
  unsigned char ttl = 0;
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  struct sockaddr_in to = {.sin_family = AF_INET,
                           .sin_port = htons((uint16_t)atoi(strrchr(url, ':') + 1))};
  inet_pton(AF_INET, "239.255.76.67", &to.sin_addr);
  assert_int_equal(sendto(fd, "not lcm", 7, 0, (struct sockaddr *)&to, sizeof to), 7);
  close(fd);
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
  assert_non_null(strstr(log, "1 datagrams on the group were not LCM messages or not whole ones"));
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

/* ---- Fault injection: the test plays the plant or the diagram ----------------------------- */

static const char *echo_diagram = "tests/data/live_echo_diagram.cfg";
static const char *echo_plant = "tests/data/live_echo_plant.cfg";

typedef struct {
  int64_t last_seq; /* of the newest message heard, -1 none */
  int count;
  int64_t utime; /* of the newest commands message */
  double t;
  char name[32]; /* its first element's name */
} heard;

static void on_commands(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  heard *h = user;
  fdi_commands_t c;
  if (fdi_commands_t_decode(rb->data, 0, (int)rb->data_size, &c) < 0) return;
  h->last_seq = c.answers;
  h->utime = c.utime, h->t = c.t;
  if (c.n > 0) snprintf(h->name, sizeof h->name, "%s", c.names[0]);
  h->count++;
  fdi_commands_t_decode_cleanup(&c);
}

static void on_signals(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  heard *h = user;
  fdi_signals_t s;
  if (fdi_signals_t_decode(rb->data, 0, (int)rb->data_size, &s) < 0) return;
  h->last_seq = s.seq;
  h->count++;
  fdi_signals_t_decode_cleanup(&s);
}

/* Sample seq of the echo diagram's sensors, encoded by lcm-gen: values (v0, v1). */
static int encode_sample(unsigned char *buf, int len, int64_t seq, double v0, double v1, int n) {
  double v[3] = {v0, v1, 0.0};
  int8_t q[3] = {0, 0, 0};
  char *names[3] = {"a", "b", "c"};
  fdi_signals_t m = {.utime = fdi_auth_now_us(),
                     .seq = seq,
                     .t = 0.05 * (double)seq,
                     .n = n,
                     .values = v,
                     .quality = q,
                     .names = names,
                     .auth = trailer("plant")};
  return fdi_signals_t_encode(buf, 0, len, &m);
}

static void send_sample(lcm_t *lcm, int64_t seq, double v0, double v1) {
  unsigned char buf[256];
  int n = encode_sample(buf, sizeof buf, seq, v0, v1, 2);
  publish_signed(lcm, as_plant, "FDI_SENSORS", buf, n);
}

static void put_be(unsigned char *p, uint64_t x, int bytes) {
  for (int i = bytes - 1; i >= 0; i--) p[i] = (unsigned char)(x & 0xff), x >>= 8;
}

/* Every kind of bad datagram, each a valid message mutated in one place. Returns how many. */
static int send_forgeries(lcm_t *lcm, int64_t seq) {
  unsigned char buf[256];
  int n = encode_sample(buf, sizeof buf, seq, 1.0, 2.0, 2), sent = 0;
  const uint32_t counts[] = {0x7fffffffu, 0xffffffffu, 1u << 20}; /* huge, negative, 8 MB */
  for (int i = 0; i < 3; i++) {
    unsigned char m[256];
    memcpy(m, buf, (size_t)n);
    put_be(m + 32, counts[i], 4); /* n, after hash, utime, seq and t */
    publish_signed(lcm, as_plant, "FDI_SENSORS", m, n), sent++;
  }
  lcm_publish(lcm, "FDI_SENSORS", buf, (unsigned)n - 5), sent++; /* truncated (not signed:
                                                                  * that would write into buf) */
  unsigned char longer[260];
  memcpy(longer, buf, (size_t)n);
  memset(longer + n, 0, 4);
  lcm_publish(lcm, "FDI_SENSORS", longer, (unsigned)n + 4), sent++; /* trailing bytes */
  const uint64_t seqs[] = {0x7fffffffffffffffull, (uint64_t)-5};    /* INT64_MAX, negative */
  for (int i = 0; i < 2; i++) {
    unsigned char m[256];
    memcpy(m, buf, (size_t)n);
    put_be(m + 16, seqs[i], 8);
    publish_signed(lcm, as_plant, "FDI_SENSORS", m, n), sent++;
  }
  n = encode_sample(buf, sizeof buf, seq, 1.0, 2.0, 3); /* three values for a width of two */
  publish_signed(lcm, as_plant, "FDI_SENSORS", buf, n), sent++;
  /* a commands message on the sensors' channel: the same layout, another fingerprint */
  double v[2] = {1.0, 2.0};
  int8_t q[2] = {0, 0};
  char *names[2] = {"a", "b"};
  fdi_commands_t c = {.utime = 0,
                      .answers = seq,
                      .t = 0.0,
                      .n = 2,
                      .values = v,
                      .quality = q,
                      .names = names,
                      .auth = trailer("plant")};
  n = fdi_commands_t_encode(buf, 0, sizeof buf, &c);
  publish_signed(lcm, as_plant, "FDI_SENSORS", buf, n), sent++;
  return sent;
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void sleep_until_s(double when) {
  double left = when - now_s();
  if (left > 0) sleep_ms((long)(left * 1000.0));
}

/* The handshake of a real-time run: sample 0 until the diagram answers it. */
static void handshake(lcm_t *lcm, heard *h) {
  for (int i = 0; i < 100 && h->count == 0; i++) {
    send_sample(lcm, 0, 0.0, 0.0);
    lcm_handle_timeout(lcm, 100);
  }
  assert_true(h->count > 0);
}

/* One row of an echo CSV: t, v0, q0, v1, q1. */
typedef struct {
  double t, v[2];
  int q[2];
} echo_row;

static int read_echo_csv(const char *path, echo_row *rows, int max) {
  char *text = read_text(path);
  int n = 0;
  for (char *line = strchr(text, '\n'); line && line[1] && n < max; line = strchr(line + 1, '\n')) {
    echo_row *r = &rows[n++];
    r->v[1] = NAN, r->q[1] = -1;
    int got = sscanf(line + 1, "%lf,%lf,%d,%lf,%d", &r->t, &r->v[0], &r->q[0], &r->v[1], &r->q[1]);
    assert_true(got == 5 || got == 3);
  }
  free(text);
  return n;
}

/* Starts the echo diagram in real time on test's own port and plays its plant up to the
 * handshake; csv and log get the run's record and its log. */
static lcm_t *start_echo_diagram(int test, pid_t *diagram, char *csv, char *log, size_t len,
                                 heard *h) {
  char url[128], cmd[2048];
  url_for(test, url, sizeof url);
  snprintf(csv, len, "%s/tests/live%d.csv", build_dir(), test);
  snprintf(log, len, "%s/tests/live%d.log", build_dir(), test);
  snprintf(cmd, sizeof cmd, "exec %s/fdi run --realtime --lcm '%s' -o %s %s 2> %s", build_dir(),
           url, csv, echo_diagram, log);
  *diagram = spawn(cmd);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  *h = (heard){.last_seq = -1};
  lcm_subscribe(lcm, "FDI_COMMANDS", on_commands, h);
  handshake(lcm, h);
  return lcm;
}

static void
test_real_time_samples_land_by_sequence_despite_loss_reordering_and_forgery(void **state) {
  (void)state;
  char path[512], csv[512];
  pid_t diagram;
  heard h;
  lcm_t *lcm = start_echo_diagram(7, &diagram, csv, path, sizeof csv, &h);
  /* The answer to the handshake: utime is the wall clock (microseconds since the Unix epoch, as
   * LCM's tools expect), t the run's time of the sample answered (sample 0: t = 0). */
  assert_true(llabs(h.utime / 1000000 - (int64_t)time(NULL)) < 60);
  assert_near(h.t, 0.0, 0.0);
  assert_string_equal(h.name, "u [%]"); /* the configured name, not the port g.OUT */
  /* Samples 1..49 at 0.05 s, then the plant "dies". */
  double start = now_s();
  int forged = 0;
  for (int k = 1; k < 50; k++) {
    sleep_until_s(start + 0.05 * (k - 1));
    if (k == 5 || (k >= 40 && k <= 42) || k == 10) continue; /* lost (10 comes late) */
    if (k == 11) {
      send_sample(lcm, 11, 11.0, 22.0);
      send_sample(lcm, 10, 10.0, 20.0); /* reordered */
      continue;
    }
    double v0 = k, v1 = 2.0 * k;
    if (k == 20) v0 = 1e300; /* outside hi = 1e6 */
    if (k == 22) v1 = NAN;   /* not finite, sent as GOOD */
    send_sample(lcm, k, v0, v1);
    if (k == 15) send_sample(lcm, k, v0, v1); /* duplicate */
    if (k == 25) forged += send_forgeries(lcm, k);
    if (k == 30) { /* one forged far-ahead sequence number: refused, changes nothing */
      unsigned char buf[256];
      int n = encode_sample(buf, sizeof buf, 1000000000000LL, 7.0, 7.0, 2);
      publish_signed(lcm, as_plant, "FDI_SENSORS", buf, n), forged++;
    }
    lcm_handle_timeout(lcm, 0);
  }
  int rc = wait_exit(diagram);
  lcm_destroy(lcm);
  assert_int_equal(rc, 1); /* the peer fell silent: "peer lost" */
  echo_row rows[100];
  int n = read_echo_csv(csv, rows, 100);
  assert_true(n >= 50);
  for (int k = 0; k < n; k++) {
    assert_near(rows[k].t, 0.05 * k, 1e-9); /* scan k is sample k's time, whatever came */
    int lost = k == 5 || (k >= 40 && k <= 42) || k >= 50;
    if (lost) {
      assert_int_equal(rows[k].q[0], 2);
      assert_int_equal(rows[k].q[1], 2);
      continue;
    }
    if (k == 0) continue;
    if (k == 20)
      assert_int_equal(rows[k].q[0], 2);
    else {
      assert_int_equal(rows[k].q[0], 0);
      assert_near(rows[k].v[0], k, 0.0); /* sample k landed in scan k */
    }
    if (k == 22)
      assert_int_equal(rows[k].q[1], 2);
    else {
      assert_int_equal(rows[k].q[1], 0);
      assert_near(rows[k].v[1], 2.0 * k, 0.0);
    }
  }
  char *log = read_text(path);
  char want[256];
  assert_non_null(strstr(log, "t = 0.25 s: COMMUNICATION ALARM: FDI_SENSORS: sample 5 missing"));
  assert_non_null(strstr(log, "sample 20: element 0 = 1e+300 refused by 'meas'"));
  assert_non_null(strstr(log, "sample 22: element 1 = nan refused by 'meas'"));
  assert_non_null(strstr(log, "n = 2147483647 values; at most 64 are carried"));
  assert_non_null(strstr(log, "element count n out of range"));
  assert_non_null(strstr(log, "truncated"));
  assert_non_null(strstr(log, "bytes after the end of the message"));
  assert_non_null(strstr(log, "sample 9223372036854775807 is ahead of any the peer can have sent"));
  assert_non_null(strstr(log, "sample 1000000000000 is ahead of any the peer can have sent"));
  assert_non_null(strstr(log, "negative sequence number"));
  assert_non_null(strstr(log, "not a message of this channel's type (fingerprint differs)"));
  assert_true(__fdi_signals_t_get_hash() != __fdi_commands_t_get_hash());
  assert_non_null(strstr(log, "wrong number of values: 3, the input block has 2"));
  assert_non_null(strstr(log, "nothing received for 2 s: peer lost"));
  snprintf(want, sizeof want, "%d messages lost, %d rejected", 4 + (n - 50), forged);
  if (!strstr(log, want)) fail_msg("no '%s' in:\n%s", want, log);
  free(log);
}

static void test_a_stalled_diagram_reports_its_overruns_and_catches_up(void **state) {
  (void)state;
  char path[512], csv[512];
  pid_t diagram;
  heard h;
  lcm_t *lcm = start_echo_diagram(8, &diagram, csv, path, sizeof csv, &h);
  double start = now_s();
  for (int k = 1; k < 60; k++) {
    sleep_until_s(start + 0.05 * (k - 1));
    if (k == 20) kill(diagram, SIGSTOP); /* the diagram misses six periods */
    if (k == 26) kill(diagram, SIGCONT);
    send_sample(lcm, k, k, 2.0 * k);
    lcm_handle_timeout(lcm, 0);
  }
  assert_int_equal(wait_exit(diagram), 0);
  lcm_destroy(lcm);
  echo_row rows[100];
  assert_int_equal(read_echo_csv(csv, rows, 100), 60);
  for (int k = 1; k < 60; k++) assert_near(rows[k].v[0], k, 0.0); /* nothing lost */
  char *log = read_text(path);
  long overruns = -1;
  const char *s = strstr(log, "values refused, ");
  assert_non_null(s);
  assert_int_equal(sscanf(s, "values refused, %ld overruns", &overruns), 1);
  /* Stopped for six periods from sample 20: samples 20 to 25 queued, and those whose scan ended
   * more than a period after they were due (20 to 23; 24 and 25 are caught up in time) are
   * overruns. */
  if (overruns < 3 || overruns > 6) fail_msg("%ld overruns:\n%s", overruns, log);
  assert_non_null(strstr(log, "OVERRUN: sample 20 finished"));
  free(log);
}

static void test_a_real_time_plant_holds_stale_commands_then_falls_back(void **state) {
  (void)state;
  char url[128], cmd[2048], path[512], csv[512];
  url_for(9, url, sizeof url);
  snprintf(csv, sizeof csv, "%s/tests/live9.csv", build_dir());
  snprintf(path, sizeof path, "%s/tests/live9.log", build_dir());
  snprintf(cmd, sizeof cmd, "exec %s/fdi plant --realtime --lcm '%s' -o %s %s 2> %s", build_dir(),
           url, csv, echo_plant, path);
  pid_t plant = spawn(cmd);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  heard h = {.last_seq = -1};
  lcm_subscribe(lcm, "FDI_SENSORS", on_signals, &h);
  /* The diagram: answer samples 0..15 with 100 + k, forge one from the future, then silence. */
  int64_t answered = -1;
  double until = now_s() + 10.0;
  while (now_s() < until && answered < 15) {
    lcm_handle_timeout(lcm, 50);
    if (h.count == 0 || h.last_seq <= answered) continue;
    answered = h.last_seq;
    double v = 100.0 + (double)answered;
    int8_t q = 0;
    char *names[1] = {"u"};
    fdi_commands_t c = {.utime = fdi_auth_now_us(),
                        .answers = answered,
                        .t = 0.0,
                        .n = 1,
                        .values = &v,
                        .quality = &q,
                        .names = names,
                        .auth = trailer("diagram")};
    unsigned char buf[256];
    int n = fdi_commands_t_encode(buf, 0, sizeof buf, &c);
    publish_signed(lcm, as_diagram, "FDI_COMMANDS", buf, n);
    if (answered == 10) {
      c.answers = 1010;
      c.auth = trailer("diagram");
      n = fdi_commands_t_encode(buf, 0, sizeof buf, &c);
      publish_signed(lcm, as_diagram, "FDI_COMMANDS", buf, n);
    }
  }
  assert_int_equal(wait_exit(plant), 0);
  lcm_destroy(lcm);
  echo_row rows[100];
  int n = read_echo_csv(csv, rows, 100);
  assert_int_equal(n, 40);
  int held = 0;
  for (int k = 1; k < n; k++) {
    if (k <= 16) { /* the answer to the previous sample; on a slow turn the one before, on a fast
                    * one (answered before the plant looked) this sample's own */
      assert_int_equal(rows[k].q[0], 0);
      assert_true(rows[k].v[0] >= 98.0 + k && rows[k].v[0] <= 100.0 + k);
    } else if (rows[k].q[0] == 1 && rows[k].v[0] == 115.0) {
      held++;
    } else {
      assert_int_equal(rows[k].q[0], 1);
      assert_near(rows[k].v[0], -5.0, 0.0); /* the fallback */
    }
  }
  /* Held while at most lcm.timeout = 0.25 s (5 samples) old, then the fallback. */
  if (held < 4 || held > 6) fail_msg("held %d samples", held);
  assert_near(rows[n - 1].v[0], -5.0, 0.0);
  char *log = read_text(path);
  assert_non_null(strstr(log, "answers sample 1010, not yet sent"));
  assert_non_null(strstr(log, "COMMUNICATION ALARM: FDI_COMMANDS: commands stale: the newest "
                              "answers sample 15"));
  assert_non_null(strstr(log, "fallback applied"));
  free(log);
}

static void test_fdi_sim_realtime_paces_by_the_wall_clock(void **state) {
  (void)state;
  char cmd[512], out[4096];
  snprintf(cmd, sizeof cmd, "%s/fdi sim --realtime -n 20 -q %s meas.OUT[0] 2>&1", build_dir(),
           echo_diagram);
  double t0 = now_s();
  assert_int_equal(run_command(cmd, out, sizeof out), 0);
  double took = now_s() - t0;
  /* 20 ticks of 0.05 s: ticks 0..19 are released at 0, 0.05, ..., 0.95 s. */
  if (took < 0.95) fail_msg("20 ticks of 0.05 s in %.3f s", took);
}

/* ---- Alarms: the operator's round trip, and the terminal view ---------------------------- */

static const char *alarm_diagram = "tests/data/live_alarm_diagram.cfg";

typedef struct {
  int states[64]; /* the states of board alarm 0, in the order they changed */
  int n, refreshes, last;
  char name[64];
  int priority;
} alarm_trace;

static void on_alarm(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  alarm_trace *a = user;
  fdi_alarm_t m;
  if (fdi_alarm_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
  if (m.index == 0 && strcmp(m.block, "board") == 0) {
    if (m.state != a->last && a->n < 64)
      a->states[a->n++] = m.state;
    else
      a->refreshes++;
    a->last = m.state;
    snprintf(a->name, sizeof a->name, "%s", m.name);
    a->priority = m.priority;
  }
  fdi_alarm_t_decode_cleanup(&m);
}

/* Plays the plant of the alarm diagram for its 200 samples (0.05 s): the level is 20 (above
 * h = 10) in [20, 60) and from 80 on; at the samples in `at` it runs the operator's commands
 * `cmds` (fdi alarm ..., in the background). */
static void play_alarm_plant(lcm_t *lcm, heard *h, const char *url, const int *at,
                             const char *const *cmds, int n_cmds, pid_t *pids, double period) {
  handshake(lcm, h);
  double start = now_s();
  for (int k = 1; k < 200; k++) {
    sleep_until_s(start + period * (k - 1));
    double level = (k >= 20 && k < 60) || k >= 80 ? 20.0 : 0.0;
    send_sample(lcm, k, level, 0.0);
    if (n_cmds && k == 10) lcm_publish(lcm, "FDI_ALARM_COMMANDS", "junk", 4); /* refused */
    for (int c = 0; c < n_cmds; c++)
      if (at[c] == k) {
        char cmd[1024];
        snprintf(cmd, sizeof cmd, "exec %s/fdi alarm --lcm '%s' %s", build_dir(), url, cmds[c]);
        pids[c] = spawn(cmd);
      }
    lcm_handle_timeout(lcm, 0);
  }
}

static void test_an_operator_acknowledges_and_shelves_over_lcm(void **state) {
  (void)state;
  char url[128], cmd[2048], log[512], out[512], listed[512];
  url_for(11, url, sizeof url);
  snprintf(log, sizeof log, "%s/tests/live11.log", build_dir());
  snprintf(out, sizeof out, "%s/tests/live11.out", build_dir());
  snprintf(listed, sizeof listed, "%s/tests/live11_list.txt", build_dir());
  snprintf(cmd, sizeof cmd, "exec %s/fdi run --realtime --lcm '%s' --onset 1.0 %s > %s 2> %s",
           build_dir(), url, alarm_diagram, out, log);
  pid_t diagram = spawn(cmd);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  heard h = {.last_seq = -1};
  alarm_trace a = {.last = -1};
  lcm_subscribe(lcm, "FDI_COMMANDS", on_commands, &h);
  /* LCM keeps 30 messages a subscription by default and drops the rest: under load (make check
   * on a busy machine) a refresh burst crowded a change out once. Keep them all. */
  lcm_subscription_set_queue_capacity(lcm_subscribe(lcm, "FDI_ALARMS", on_alarm, &a), 100000);
  char list_cmd[600], ack_cmd[600], nosuch_cmd[600], ack_out[512], nosuch_out[512];
  snprintf(list_cmd, sizeof list_cmd, "--wait 1.2 list > %s", listed);
  snprintf(ack_out, sizeof ack_out, "%s/tests/live11_ack.txt", build_dir());
  snprintf(nosuch_out, sizeof nosuch_out, "%s/tests/live11_nosuch.txt", build_dir());
  snprintf(ack_cmd, sizeof ack_cmd, "-u tester ack board 'level high' > %s 2>&1", ack_out);
  snprintf(nosuch_cmd, sizeof nosuch_cmd, "-u tester ack board nosuch > %s 2>&1", nosuch_out);
  const int at[] = {30, 90, 125, 130, 160, 165};
  const char *const cmds[] = {ack_cmd,
                              "-u tester --for 1.0 shelve board 0",
                              nosuch_cmd,
                              list_cmd,
                              "-u tester remove board",
                              "--for 5 ack board"};
  pid_t pids[6];
  play_alarm_plant(lcm, &h, url, at, cmds, 6, pids, 0.05);
  int rc = wait_exit(diagram);
  for (int c = 0; c < 6; c++) pids[c] = wait_exit(pids[c]);
  /* take what is still queued: until nothing more comes for 0.3 s, not for a fixed time */
  while (lcm_handle_timeout(lcm, 300) > 0) {
  }
  lcm_destroy(lcm);
  char *text = read_text(log);
  if (rc != 0) fail_msg("fdi run exited %d:\n%s", rc, text);
  assert_int_equal(pids[0], 0);
  assert_int_equal(pids[2], 1); /* the diagram refuses it, and says so in its answer */
  assert_int_equal(pids[5], 2); /* --for goes with shelve: a usage error, nothing sent */
  /* normal, annunciated at 1 s, acknowledged, back to normal at 3 s; again at 4 s, shelved for
   * 1 s, annunciated again when the shelve ran out, then removed from service */
  const int want[] = {FDI_ALARM_UNACK,   FDI_ALARM_ACKED, FDI_ALARM_NORMAL,        FDI_ALARM_UNACK,
                      FDI_ALARM_SHELVED, FDI_ALARM_UNACK, FDI_ALARM_OUT_OF_SERVICE};
  int from = a.n > 0 && a.states[0] == FDI_ALARM_NORMAL; /* the first refresh may come first */
  if (a.n - from != 7) fail_msg("%d state changes heard:\n%s", a.n - from, text);
  for (int i = 0; i < 7; i++) assert_int_equal(a.states[from + i], want[i]);
  assert_true(a.refreshes >= 10); /* the whole list every 0.5 s over 10 s */
  assert_string_equal(a.name, "level high");
  assert_int_equal(a.priority, 1);
  assert_non_null(strstr(text, "alarm 'level high' (board, critical): unack, active"));
  assert_non_null(strstr(text, "operator 'tester' (authenticated): ack 'level high' (board)"));
  assert_non_null(strstr(text, "operator 'tester' (authenticated): shelve '0' (board)"));
  assert_non_null(strstr(
      text, "operator 'tester' (authenticated): ack 'nosuch' (board): refused: block 'board' "
            "has no alarm 'nosuch'"));
  assert_non_null(strstr(text, "operator 'tester' (authenticated): remove every alarm (board)"));
  assert_non_null(strstr(text, "FDI_ALARM_COMMANDS: refused an alarm command (4 bytes): not an "
                               "alarm command"));
  assert_non_null(strstr(text, "3 operator alarm commands applied, 2 refused"));
  assert_non_null(strstr(text, "first alarm after the onset at 1.00 s: 'level high' (board) at "
                               "t = 1.00 s, 0.00 s (0 samples) later"));
  assert_non_null(strstr(text, "no false alarm before the onset"));
  assert_non_null(strstr(text, "alarms of 'board': 3 annunciated"));
  free(text);
  /* each command answered: the station says what the diagram did */
  text = read_text(ack_out);
  assert_non_null(strstr(text, "fdi alarm: ack board level high: applied at t = "));
  assert_non_null(strstr(text, " (answered by 'diagram', authenticated)"));
  free(text);
  text = read_text(nosuch_out);
  assert_non_null(strstr(text, "fdi alarm: the diagram refused at t = "));
  assert_non_null(strstr(text, ": block 'board' has no alarm 'nosuch' (answered by 'diagram', "
                               "authenticated)"));
  free(text);
  text = read_text(listed);
  assert_non_null(strstr(text, "level high"));
  assert_non_null(strstr(text, "critical"));
  free(text);
  text = read_text(out); /* standard output was no terminal: no view, no escape codes */
  assert_null(strchr(text, '\x1b'));
  free(text);
}

/* A shelve's --for is the operator's wall clock: a diagram at twice real time shelves for 1 s
 * of wall clock = 2 s of its run, and the alarm comes back 2 s of run time later (it came back
 * after 1 s of run time, half a second of wall clock, before). */
/* Parameters written over LCM while the diagram runs (fdi set, fdi get): an operator writes the
 * setpoint; the operator's write of the gain is refused by role, the engineer's applied; a read
 * gives the value back; a parameter that is not tunable is refused with the reason; an unsigned
 * write is not taken and gets no answer. Every authenticated write is answered on the reply
 * channel (the audit trail) and logged with who and what. */
static int write_replies, write_applied;
static void on_write_reply(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch, (void)user;
  fdi_write_reply_t r;
  if (fdi_write_reply_t_decode(rb->data, 0, (int)rb->data_size, &r) < 0) return;
  write_replies++;
  write_applied += r.applied != 0;
  fdi_write_reply_t_decode_cleanup(&r);
}

static void test_parameters_written_live_with_roles(void **state) {
  (void)state;
  char url[128], cmd[2048], log[512], out[7][512], arg[7][700];
  url_for(29, url, sizeof url);
  snprintf(log, sizeof log, "%s/tests/live29.log", build_dir());
  /* lcm-logger records the run, writes and answers included, for the replay at the end */
  char lcmlog[512];
  snprintf(lcmlog, sizeof lcmlog, "%s/tests/live29.lcmlog", build_dir());
  remove(lcmlog);
  snprintf(cmd, sizeof cmd, "exec lcm-logger --lcm-url='%s' -q -f %s > /dev/null 2>&1", url,
           lcmlog);
  pid_t logger = spawn(cmd);
  for (int i = 0; i < 100 && access(lcmlog, F_OK) != 0; i++) sleep_ms(50);
  sleep_ms(300);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --realtime --lcm '%s' -o %s/tests/live29_diagram.csv %s > /dev/null "
           "2> %s",
           build_dir(), url, build_dir(), "tests/data/live_write_diagram.cfg", log);
  pid_t diagram = spawn(cmd);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  heard h = {.last_seq = -1};
  lcm_subscribe(lcm, "FDI_COMMANDS", on_commands, &h);
  lcm_subscribe(lcm, "FDI_WRITES_REPLY", on_write_reply, NULL);
  static const char *const what[7] = {"set -u tester pid.sp=5.0",
                                      "set -u tester pid.K=2.0",
                                      "set -u chief pid.K=2.0",
                                      "get -u tester pid.K",
                                      "set -u chief 'pid.form=\"parallel\"'",
                                      "set -u tester --wait 0.5 pid.sp=9.0",
                                      "get -u tester pid.SP"};
  const int at[7] = {20, 40, 60, 80, 100, 120, 140};
  const char *cmds[7];
  for (int i = 0; i < 7; i++) {
    snprintf(out[i], sizeof out[i], "%s/tests/live29_%d.txt", build_dir(), i);
    /* the unsigned one: no key file at all for it */
    snprintf(arg[i], sizeof arg[i], "%s > %s 2>&1", what[i], out[i]);
    cmds[i] = arg[i];
  }
  pid_t pids[7];
  /* fdi alarm's player spawns `fdi alarm ARGS`: these are `fdi set`/`fdi get`, so spawn here */
  handshake(lcm, &h);
  double start = now_s();
  for (int k = 1; k < 200; k++) {
    sleep_until_s(start + 0.05 * (k - 1));
    send_sample(lcm, k, 1.0, 0.0);
    for (int c = 0; c < 7; c++)
      if (at[c] == k) {
        char line[1200];
        snprintf(line, sizeof line, "%sexec %s/fdi %s", c == 5 ? "FDI_LCM_KEYS= " : "", build_dir(),
                 cmds[c]);
        /* --lcm after the command word */
        char full[1400];
        const char *sp = strchr(cmds[c], ' ');
        snprintf(full, sizeof full, "%sexec %s/fdi %.*s --lcm '%s'%s",
                 c == 5 ? "FDI_LCM_KEYS= " : "", build_dir(), (int)(sp - cmds[c]), cmds[c], url,
                 sp);
        (void)line;
        pids[c] = spawn(full);
      }
    lcm_handle_timeout(lcm, 0);
  }
  int rc = wait_exit(diagram);
  int st[7];
  for (int c = 0; c < 7; c++) st[c] = wait_exit(pids[c]);
  while (lcm_handle_timeout(lcm, 300) > 0) {
  }
  lcm_destroy(lcm);
  char *text = read_text(log);
  if (rc != 0) fail_msg("fdi run exited %d:\n%s", rc, text);
  const int want_status[7] = {0, 1, 0, 0, 1, 1, 1};
  for (int c = 0; c < 7; c++)
    if (st[c] != want_status[c]) {
      char *o = read_text(out[c]);
      fail_msg("fdi %s: exit %d, expected %d:\n%s\n--- diagram:\n%s", what[c], st[c],
               want_status[c], o, text);
    }
  assert_non_null(strstr(text, "operator 'tester' (authenticated): pid.sp = 5.0 (was 0), from the "
                               "next scan"));
  assert_non_null(strstr(text, "operator 'tester' (authenticated): pid.K = 2.0: refused: block "
                               "'pid' (pid): parameter 'K' is an engineer's to write"));
  assert_non_null(strstr(text, "engineer 'chief' (authenticated): pid.K = 2.0 (was 0.5), from "
                               "the next scan"));
  assert_non_null(strstr(text, "is not tunable while the diagram runs"));
  assert_non_null(strstr(text, "lcm: FDI_WRITES: refused a parameter write")); /* unsigned */
  assert_non_null(strstr(text, "2 parameter writes applied, 3 refused")); /* reads not counted */
  char *o = read_text(out[3]);
  assert_string_equal(o, "pid.K = 2\n");
  free(o);
  o = read_text(out[0]);
  assert_non_null(strstr(o, "fdi set: pid.sp = 5 (was 0) at t = "));
  assert_non_null(strstr(o, "as operator (answered by 'diagram', authenticated)"));
  free(o);
  o = read_text(out[6]);
  assert_non_null(strstr(o, "has no parameter 'SP' (did you mean 'sp'?)"));
  free(o);
  /* answered: the 6 authenticated ones (2 applied, 1 read, 3 refused), not the unsigned one */
  assert_int_equal(write_replies, 6);
  assert_int_equal(write_applied, 3);
  free(text);
  /* The log replayed through the diagram alone makes the recorded writes again where they
   * were: the same record, the setpoint and gain changes included. */
  sleep_ms(300);
  kill(logger, SIGINT);
  wait_exit(logger);
  snprintf(cmd, sizeof cmd,
           "%s/fdi run --lcm 'file://%s?speed=0' --no-view -o %s/tests/live29_replay.csv %s 2> "
           "%s/tests/live29_replay.log",
           build_dir(), lcmlog, build_dir(), "tests/data/live_write_diagram.cfg", build_dir());
  assert_int_equal(system(cmd), 0);
  char path[600];
  snprintf(path, sizeof path, "%s/tests/live29_diagram.csv", build_dir());
  char *live = read_text(path);
  snprintf(path, sizeof path, "%s/tests/live29_replay.csv", build_dir());
  char *replay = read_text(path);
  if (strcmp(live, replay) != 0) {
    size_t i = 0;
    while (live[i] && live[i] == replay[i]) i++;
    fail_msg("the replay differs from the live run at byte %zu: ...%.80s... vs ...%.80s...", i,
             live + (i > 20 ? i - 20 : 0), replay + (i > 20 ? i - 20 : 0));
  }
  assert_non_null(strstr(live, ",5,0")); /* the written setpoint is in the record */
  free(live), free(replay);
  snprintf(path, sizeof path, "%s/tests/live29_replay.log", build_dir());
  text = read_text(path);
  /* from the scan the live run took it at (61 or 62, as the write came between the samples) */
  assert_non_null(strstr(text, "replayed write: pid.K=2.0 (was 0.5), from scan 6"));
  assert_non_null(strstr(text, "2 parameter writes applied, 0 refused"));
  free(text);
}

static void test_a_shelve_lasts_wall_clock_seconds_at_any_speed(void **state) {
  (void)state;
  char url[128], cmd[2048], log[512];
  url_for(19, url, sizeof url);
  snprintf(log, sizeof log, "%s/tests/live19.log", build_dir());
  snprintf(cmd, sizeof cmd, "exec %s/fdi run --realtime=2 --lcm '%s' %s > /dev/null 2> %s",
           build_dir(), url, alarm_diagram, log);
  pid_t diagram = spawn(cmd);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  heard h = {.last_seq = -1};
  lcm_subscribe(lcm, "FDI_COMMANDS", on_commands, &h);
  const int at[] = {85};
  const char *const cmds[] = {"-u tester --for 1.0 shelve board 0 > /dev/null 2>&1"};
  pid_t pids[1];
  play_alarm_plant(lcm, &h, url, at, cmds, 1, pids, 0.025); /* the diagram's pace: 2x */
  int rc = wait_exit(diagram);
  assert_int_equal(wait_exit(pids[0]), 0);
  lcm_destroy(lcm);
  char *text = read_text(log);
  if (rc != 0) fail_msg("fdi run exited %d:\n%s", rc, text);
  const char *shelve = strstr(text, "shelve '0' (board) for 2 s of run time (1 s of wall clock at "
                                    "2x)");
  if (!shelve) fail_msg("no scaled shelve in:\n%s", text);
  const char *line = shelve;
  while (line > text && line[-1] != '\n') line--;
  double t_shelve = -1.0, t_back = -1.0;
  assert_int_equal(sscanf(line, "t = %lf", &t_shelve), 1);
  const char *back = strstr(shelve, "alarm 'level high' (board, critical): unack, active");
  assert_non_null(back);
  while (back > text && back[-1] != '\n') back--;
  assert_int_equal(sscanf(back, "t = %lf", &t_back), 1);
  print_message("shelved at %.2f s, back at %.2f s of run time\n", t_shelve, t_back);
  assert_true(t_back - t_shelve >= 1.95 && t_back - t_shelve <= 2.15);
  free(text);
}

typedef struct {
  double at[16]; /* when each copy of sample 0 was heard */
  int n;
} first_sample;

static void on_first_sample(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  first_sample *f = user;
  fdi_signals_t m;
  if (fdi_signals_t_decode(rb->data, 0, (int)rb->data_size, &m) < 0) return;
  if (m.seq == 0 && f->n < 16) f->at[f->n++] = now_s();
  fdi_signals_t_decode_cleanup(&m);
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* A plant with no diagram yet says its first sample again soon (2, 4, 8 ms, then every 10 ms),
 * so that a diagram started a moment later begins the run at once: the gaps between the copies
 * heard are milliseconds, not the 0.1 s of the repeats for later samples. */
static void test_the_first_sample_is_repeated_within_milliseconds(void **state) {
  (void)state;
  char url[128], cmd[2048];
  url_for(15, url, sizeof url);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  first_sample f = {.n = 0};
  lcm_subscribe(lcm, "FDI_SENSORS", on_first_sample, &f);
  char log[512];
  snprintf(log, sizeof log, "%s/tests/live15_plant.log", build_dir());
  snprintf(cmd, sizeof cmd, "exec %s/fdi plant --lcm '%s' -n 10 %s 2> %s", build_dir(), url,
           plant_cfg, log);
  pid_t plant = spawn(cmd);
  double until = now_s() + 3.0;
  while (f.n < 11 && now_s() < until) lcm_handle_timeout(lcm, 10);
  kill(plant, SIGTERM);
  /* the program's handler asks the run to stop (the library installs none): a clean end, 0 */
  assert_int_equal(wait_exit(plant), 0);
  char *text = read_text(log);
  assert_non_null(strstr(text, "fdi plant: stopped after"));
  free(text);
  lcm_destroy(lcm);
  if (f.n < 11) fail_msg("%d copies of sample 0 heard in 3 s", f.n);
  double gap[10];
  for (int i = 0; i < 10; i++) gap[i] = f.at[i + 1] - f.at[i];
  qsort(gap, 10, sizeof gap[0], cmp_double);
  if (gap[5] > 0.05) fail_msg("median gap between copies of sample 0: %.3f s", gap[5]);
}

static void count_message(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)rb, (void)ch;
  ++*(int *)user;
}

/* The board's whole list goes out every `refresh` s of the wall clock, for a station that joins
 * late: a fault-free lockstep run of 5000 samples (3400 s of process time) takes a fraction of
 * a second and sends it once (counted by the process time, every 10 s, it was 340 lists of 6
 * alarms: most of the run's traffic after the samples and commands). */
static void test_alarm_lists_follow_the_wall_clock_in_lockstep(void **state) {
  (void)state;
  char url[128], cmd[2048];
  url_for(14, url, sizeof url);
  /* heard through the direct receiver: its kernel filter keeps the run's other 15 000
   * datagrams out of its buffer, so none of the lists can be lost to them */
  char err[256];
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  fdi_udpm_rx *rx = fdi_udpm_rx_open(url, lcm, err, sizeof err);
  assert_non_null(rx);
  int alarms = 0;
  assert_int_equal(fdi_udpm_rx_subscribe(rx, "FDI_ALARMS", count_message, &alarms), 0);
  double t0 = now_s();
  snprintf(cmd, sizeof cmd, "exec %s/fdi plant --lcm '%s' -n 5000 %s 2> %s/tests/live14_plant.log",
           build_dir(), url, plant_cfg, build_dir());
  pid_t plant = spawn(cmd);
  snprintf(cmd, sizeof cmd, "exec %s/fdi run --lcm '%s' -n 5000 %s 2> %s/tests/live14_diagram.log",
           build_dir(), url, diagram_cfg, build_dir());
  pid_t diagram = spawn(cmd);
  int st[2] = {-1, -1}, done = 0;
  pid_t pid[2] = {plant, diagram};
  while (done < 2) {
    fdi_udpm_rx_handle(rx, 10);
    for (int i = 0; i < 2; i++)
      if (pid[i] > 0 && waitpid(pid[i], &st[i], WNOHANG) == pid[i]) pid[i] = 0, done++;
  }
  double took = now_s() - t0;
  for (int i = 0; i < 20; i++) fdi_udpm_rx_handle(rx, 10); /* what is still on its way */
  fdi_udpm_rx_close(rx);
  lcm_destroy(lcm);
  assert_true(WIFEXITED(st[0]) && WEXITSTATUS(st[0]) == 0);
  assert_true(WIFEXITED(st[1]) && WEXITSTATUS(st[1]) == 0);
  char path[512];
  snprintf(path, sizeof path, "%s/tests/live14_diagram.log", build_dir());
  char *log = read_text(path);
  assert_non_null(strstr(log, "no alarm was raised")); /* so every FDI_ALARMS message is a list */
  free(log);
  /* whole lists of 6 (3 alarms and their bad-quality ones), the first at the first scan, then
   * one every 10 s of the wall clock */
  int lists_due = 1 + (int)(took / 10.0);
  if (alarms < 6 || alarms > 6 * lists_due || alarms % 6)
    fail_msg("%d alarm messages in %.2f s: 1 to %d list(s) of 6 were due", alarms, took, lists_due);
}

/* The same run on a pseudo-terminal (script(1) gives it one): the view draws in place. */
static void test_the_terminal_view_draws_in_a_pseudo_terminal(void **state) {
  (void)state;
  if (system("command -v script > /dev/null") != 0) skip();
  char url[128], cmd[2048], out[512];
  url_for(12, url, sizeof url);
  snprintf(out, sizeof out, "%s/tests/live12_tty.txt", build_dir());
  snprintf(cmd, sizeof cmd,
           "exec script -qefc \"%s/fdi run --realtime --lcm '%s' -w '| level=meas.OUT[0]' %s\" "
           "/dev/null > %s 2>&1 < /dev/null",
           build_dir(), url, alarm_diagram, out);
  pid_t diagram = spawn(cmd);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  heard h = {.last_seq = -1};
  lcm_subscribe(lcm, "FDI_COMMANDS", on_commands, &h);
  play_alarm_plant(lcm, &h, url, NULL, NULL, 0, NULL, 0.05);
  int rc = wait_exit(diagram);
  lcm_destroy(lcm);
  char *text = read_text(out);
  if (rc != 0) fail_msg("the run on a pty exited %d:\n%s", rc, text);
  int homes = 0;
  for (const char *p = text; (p = strstr(p, "\x1b[H")) != NULL; p++) homes++;
  if (homes < 20) fail_msg("the view was drawn %d times:\n%s", homes, text);
  assert_non_null(strstr(text, "SIGNALS"));
  assert_null(strstr(text, "| level")); /* the status line's separator is not the view's */
  assert_non_null(strstr(text, "  level "));
  assert_non_null(strstr(text, " mm ")); /* the config's unit beside the value */
  assert_non_null(strstr(text, "RESIDUALS"));
  assert_non_null(strstr(text, "level [mm]"));
  assert_non_null(strstr(text, " SYMPTOM "));
  assert_non_null(strstr(text, "ALARMS"));
  assert_non_null(strstr(text, "critical  unack"));
  assert_non_null(strstr(text, "level high"));
  /* the messages kept while the view was up come out after its last drawing, then the summary */
  const char *after = NULL;
  for (const char *p = text; (p = strstr(p, "\x1b[J")) != NULL; p++) after = p;
  assert_non_null(after);
  const char *kept = strstr(after, "alarm 'level high' (board, critical): rtn-unack");
  assert_non_null(kept);
  assert_non_null(strstr(kept, "fdi run: ended"));
  free(text);
}

/* ---- Attacks, restarts and stalls (docs/security.md) ----------------------------------- */

/* The first datagrams of the run's channels, as a third process on the port heard them. */
typedef struct {
  unsigned char data[2][4096];
  unsigned size[2];
  int64_t newest_seq; /* of the sensors heard */
} capture;

static void capture_raw(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  capture *c = user;
  int i = strcmp(ch, "FDI_SENSORS") == 0 ? 0 : 1;
  if (c->size[i] == 0 && rb->data_size <= sizeof c->data[i]) {
    memcpy(c->data[i], rb->data, rb->data_size);
    c->size[i] = rb->data_size;
  }
  if (i == 0 && rb->data_size > 24) {
    const unsigned char *p = rb->data;
    int64_t seq = 0;
    for (int b = 16; b < 24; b++) seq = seq << 8 | p[b];
    if (seq > c->newest_seq) c->newest_seq = seq;
  }
}

/* A three-tank sample (three levels) from `who`, signed with key (NULL: unsigned). */
static void send_three(lcm_t *lcm, const fdi_auth *key, const char *who, int64_t seq, double v) {
  double vals[3] = {v, v, v};
  int8_t q[3] = {0, 0, 0};
  char *names[3] = {"h1 [mm]", "h2 [mm]", "h3 [mm]"};
  fdi_signals_t m = {.utime = fdi_auth_now_us(),
                     .seq = seq,
                     .t = 0.68 * (double)seq,
                     .n = 3,
                     .values = vals,
                     .quality = q,
                     .names = names,
                     .auth = trailer(who)};
  unsigned char buf[512];
  int n = fdi_signals_t_encode(buf, 0, sizeof buf, &m);
  publish_signed(lcm, key, "FDI_SENSORS", buf, n);
}

/* Pump commands answering sample seq from `who`, signed with key. */
static void send_pumps(lcm_t *lcm, const fdi_auth *key, const char *who, int64_t seq, double v) {
  double vals[2] = {v, v};
  int8_t q[2] = {0, 0};
  char *names[2] = {"Q1 [ml/s]", "Q2 [ml/s]"};
  fdi_commands_t c = {.utime = fdi_auth_now_us(),
                      .answers = seq,
                      .t = 0.68 * (double)seq,
                      .n = 2,
                      .values = vals,
                      .quality = q,
                      .names = names,
                      .auth = trailer(who)};
  unsigned char buf[512];
  int n = fdi_commands_t_encode(buf, 0, sizeof buf, &c);
  publish_signed(lcm, key, "FDI_COMMANDS", buf, n);
}

/* An operator's command from `who` (signed with key), encoded by lcm-gen. */
static void send_alarm_command(lcm_t *lcm, const fdi_auth *key, const char *who,
                               const char *command) {
  int64_t now = fdi_auth_now_us();
  fdi_alarm_command_t c = {.utime = now,
                           .block = "board",
                           .alarm = "*",
                           .command = (char *)command,
                           .duration = 0.0,
                           .operator_id = (char *)who,
                           .auth = {.sender = (char *)who, .epoch = now, .counter = 1}};
  unsigned char buf[512];
  int n = fdi_alarm_command_t_encode(buf, 0, sizeof buf, &c);
  publish_signed(lcm, key, "FDI_ALARM_COMMANDS", buf, n);
}

/* The malformed alarm commands outside checks found: a string length of -1 in 26 bytes, one of
 * 2^31 - 1 in 32, a string without its NUL, a message cut short. */
static void send_bad_alarm_commands(lcm_t *lcm) {
  unsigned char m[64];
  memset(m, 'x', sizeof m);
  put_be(m, (uint64_t)__fdi_alarm_command_t_get_hash(), 8);
  put_be(m + 8, 0, 8);
  put_be(m + 16, 0xffffffffu, 4); /* block: length -1 */
  lcm_publish(lcm, "FDI_ALARM_COMMANDS", m, 26);
  put_be(m + 16, 0x7fffffffu, 4); /* block: 2^31 - 1 bytes promised */
  lcm_publish(lcm, "FDI_ALARM_COMMANDS", m, 32);
  put_be(m + 16, 6, 4); /* "xxxxxx" with no NUL */
  lcm_publish(lcm, "FDI_ALARM_COMMANDS", m, 40);
  unsigned char buf[512];
  int64_t now = fdi_auth_now_us();
  fdi_alarm_command_t c = {.utime = now,
                           .block = "board",
                           .alarm = "*",
                           .command = "remove",
                           .operator_id = "tester",
                           .auth = {.sender = "tester", .epoch = now, .counter = 1}};
  int n = fdi_alarm_command_t_encode(buf, 0, sizeof buf, &c);
  lcm_publish(lcm, "FDI_ALARM_COMMANDS", buf, (unsigned)n - 7); /* truncated */
}

/* A third process on the port, while a lockstep run lasts: replays the run's own datagrams,
 * forges samples one and 900 ahead under the plant's name (with another key, and unsigned),
 * sends samples as an operator, forges pump commands, forged, unsigned and malformed alarm
 * commands. The run's record must be the clean run's, byte for byte. */
static void test_forged_replayed_and_malformed_messages_change_nothing(void **state) {
  (void)state;
  char url[128], cmd[2048], path[512];
  const int test = 16;
  url_for(test, url, sizeof url);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi plant --lcm '%s' --pace 400 --set fault1.bias=-8.0 -o "
           "%s/tests/live%d_plant.csv %s 2> %s/tests/live%d_plant.log",
           build_dir(), url, build_dir(), test, plant_cfg, build_dir(), test);
  pid_t plant = spawn(cmd);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --lcm '%s' --no-view -o %s/tests/live%d_diagram.csv %s 2> "
           "%s/tests/live%d_diagram.log",
           build_dir(), url, build_dir(), test, diagram_cfg, build_dir(), test);
  pid_t diagram = spawn(cmd);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  capture cap = {.newest_seq = -1};
  lcm_subscribe(lcm, "FDI_SENSORS", capture_raw, &cap);
  lcm_subscribe(lcm, "FDI_COMMANDS", capture_raw, &cap);
  int rounds = 0, st = 0, done = 0;
  while (!done) {
    lcm_handle_timeout(lcm, 2);
    if (cap.size[0] && cap.size[1]) {
      int64_t s = cap.newest_seq;
      lcm_publish(lcm, "FDI_SENSORS", cap.data[0], cap.size[0]);  /* replayed */
      lcm_publish(lcm, "FDI_COMMANDS", cap.data[1], cap.size[1]); /* replayed */
      send_three(lcm, as_forger, "plant", s + 1, 999.0);          /* one ahead, forged tag */
      send_three(lcm, as_forger, "plant", s + 900, 999.0);        /* blinding, forged tag */
      send_three(lcm, NULL, "plant", s + 1, 999.0);               /* unsigned */
      send_three(lcm, as_diagram, "diagram", s + 1, 999.0);       /* a sender not allowed */
      send_pumps(lcm, as_forger, "diagram", s, 1000.0);           /* drive the pumps */
      send_pumps(lcm, NULL, "diagram", s, 1000.0);
      send_alarm_command(lcm, as_forger, "tester", "remove"); /* forged operator */
      send_alarm_command(lcm, NULL, "tester", "remove");      /* unsigned */
      send_bad_alarm_commands(lcm);
      rounds++;
    }
    if (waitpid(diagram, &st, WNOHANG) == diagram) done = 1;
  }
  lcm_destroy(lcm);
  assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
  assert_int_equal(wait_exit(plant), 0);
  if (rounds < 20) fail_msg("only %d rounds of attacks during the run", rounds);
  print_message("%d rounds of forged, replayed and malformed messages\n", rounds);
  /* the record of both sides, byte for byte the clean run's in one process */
  char ref[1024];
  snprintf(ref, sizeof ref,
           "%s/fdi sim -n 500 -q --set fault1.bias=-8.0 configs/three_tank_fuzzy_rls.cfg tank.H1 "
           "tank.H2 tank.H3 fault1.OUT > %s/tests/live%d_ref_plant.csv && "
           "%s/fdi sim -n 500 -q --set fault1.bias=-8.0 configs/three_tank_fuzzy_rls.cfg "
           "est.LAMBDA[0] est.LAMBDA[1] est.LAMBDA[2] isolate.FAULT lq.U[0] lq.U[1] est.RPRIME[0] "
           "est.RPRIME[1] est.RPRIME[2] board.STATE[0] board.STATE[1] board.STATE[2] > "
           "%s/tests/live%d_ref_diagram.csv",
           build_dir(), build_dir(), test, build_dir(), build_dir(), test);
  assert_int_equal(system(ref), 0);
  const char *side[2] = {"plant", "diagram"};
  for (int i = 0; i < 2; i++) {
    snprintf(path, sizeof path, "%s/tests/live%d_%s.csv", build_dir(), test, side[i]);
    char *got = read_text(path);
    snprintf(path, sizeof path, "%s/tests/live%d_ref_%s.csv", build_dir(), test, side[i]);
    char *want = read_text(path);
    assert_non_null(got);
    assert_non_null(want);
    if (strcmp(got, want) != 0)
      fail_msg("the attacked %s's record differs from the clean run's", side[i]);
    free(got), free(want);
  }
  snprintf(path, sizeof path, "%s/tests/live%d_diagram.log", build_dir(), test);
  char *log = read_text(path);
  assert_non_null(strstr(log, "t = 204.68 s: ALARM from isolate: fault 1 (h1 sensor)"));
  assert_non_null(strstr(log, "its tag does not verify"));
  assert_non_null(strstr(log, "sender 'diagram' may not send on this channel"));
  assert_non_null(strstr(log, "replayed: its counter was seen before"));
  assert_non_null(
      strstr(log, "not an alarm command: a string has a bad length or no terminating NUL"));
  assert_non_null(strstr(log, "0 operator alarm commands applied"));
  assert_null(strstr(log, "operator 'tester' (authenticated): remove"));
  free(log);
  snprintf(path, sizeof path, "%s/tests/live%d_plant.log", build_dir(), test);
  log = read_text(path);
  assert_non_null(strstr(log, "its tag does not verify"));
  free(log);
}

/* Kill the plant in the middle of a lockstep run and start it again: the diagram rejoins it
 * (a new run epoch), marks the scans it missed BAD and completes. Then kill the diagram: a new
 * one joins the running plant where it is. */
static void test_a_restarted_peer_rejoins_and_the_run_completes(void **state) {
  (void)state;
  char url[128], cmd[2048], path[512];
  const int test = 17;
  url_for(test, url, sizeof url);
  const char *fmt_plant = "exec %s/fdi plant --lcm '%s' --pace 300 -n %d -P 2 -o "
                          "%s/tests/live%d_plant%d.csv %s 2> %s/tests/live%d_plant%d.log";
  snprintf(cmd, sizeof cmd, fmt_plant, build_dir(), url, 500, build_dir(), test, 1, plant_cfg,
           build_dir(), test, 1);
  pid_t plant = spawn(cmd);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --lcm '%s' --no-view -o %s/tests/live%d_diagram1.csv %s 2> "
           "%s/tests/live%d_diagram1.log",
           build_dir(), url, build_dir(), test, diagram_cfg, build_dir(), test);
  pid_t diagram = spawn(cmd);
  sleep_ms(400);
  kill(plant, SIGKILL);
  wait_exit(plant);
  sleep_ms(1300); /* longer than lcm.timeout: the diagram runs scans BAD meanwhile */
  snprintf(cmd, sizeof cmd, fmt_plant, build_dir(), url, 100000, build_dir(), test, 2, plant_cfg,
           build_dir(), test, 2);
  plant = spawn(cmd);
  int drc = wait_exit(diagram);
  int prc = wait_exit(plant); /* peer lost once the diagram has done its 500 scans */
  snprintf(path, sizeof path, "%s/tests/live%d_diagram1.log", build_dir(), test);
  char *log = read_text(path);
  if (drc != 0) fail_msg("the diagram exited %d:\n%s", drc, log);
  assert_int_equal(prc, 1);
  assert_non_null(strstr(log, "the peer restarted (a new run epoch)"));
  assert_non_null(strstr(log, "1 rejoins of a restarted peer"));
  assert_non_null(strstr(log, "COMMUNICATION ALARM: FDI_SENSORS"));
  assert_non_null(strstr(log, "communication on FDI_SENSORS restored"));
  free(log);
  snprintf(path, sizeof path, "%s/tests/live%d_diagram1.csv", build_dir(), test);
  log = read_text(path);
  int rows = 0;
  for (const char *p = log; (p = strchr(p, '\n')); p++) rows++;
  assert_int_equal(rows, 501); /* header and 500 scans */
  free(log);

  /* The diagram dies; a new one joins the plant where it is. */
  snprintf(cmd, sizeof cmd, fmt_plant, build_dir(), url, 100000, build_dir(), test, 3, plant_cfg,
           build_dir(), test, 3);
  plant = spawn(cmd);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --lcm '%s' --no-view -o %s/tests/live%d_diagram2.csv %s 2> /dev/null",
           build_dir(), url, build_dir(), test, diagram_cfg);
  diagram = spawn(cmd);
  sleep_ms(400);
  kill(diagram, SIGKILL);
  wait_exit(diagram);
  sleep_ms(300);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi run --lcm '%s' --no-view -n 100 -o %s/tests/live%d_diagram3.csv %s 2> "
           "%s/tests/live%d_diagram3.log",
           build_dir(), url, build_dir(), test, diagram_cfg, build_dir(), test);
  diagram = spawn(cmd);
  drc = wait_exit(diagram);
  prc = wait_exit(plant);
  snprintf(path, sizeof path, "%s/tests/live%d_diagram3.log", build_dir(), test);
  log = read_text(path);
  if (drc != 0) fail_msg("the second diagram exited %d:\n%s", drc, log);
  assert_non_null(strstr(log, "the peer was already running"));
  assert_non_null(strstr(log, "0 messages lost, 0 rejected"));
  free(log);
  snprintf(path, sizeof path, "%s/tests/live%d_plant3.log", build_dir(), test);
  log = read_text(path);
  assert_null(strstr(log, "fdi plant: no commands for sample 0 ")); /* the plant went on */
  free(log);
}

/* A real-time plant stopped for 1.5 s resumes on the wall clock's schedule (re-anchored), not
 * in a burst through stale commands; the diagnosis is the clean run's. */
static void test_a_stalled_plant_re_anchors_instead_of_bursting(void **state) {
  (void)state;
  char url[128], cmd[2048], path[512];
  const int test = 18;
  url_for(test, url, sizeof url);
  snprintf(cmd, sizeof cmd,
           "exec %s/fdi plant --lcm '%s' --realtime=50 --set fault1.bias=-8.0 %s 2> "
           "%s/tests/live%d_plant.log",
           build_dir(), url, plant_cfg, build_dir(), test);
  pid_t plant = spawn(cmd);
  snprintf(
      cmd, sizeof cmd,
      "exec %s/fdi run --lcm '%s' --realtime=50 --no-view -t 0.5 %s 2> %s/tests/live%d_diagram.log",
      build_dir(), url, diagram_cfg, build_dir(), test);
  pid_t diagram = spawn(cmd);
  sleep_ms(1500);
  kill(plant, SIGSTOP);
  sleep_ms(1500);
  kill(plant, SIGCONT);
  int drc = wait_exit(diagram), prc = wait_exit(plant);
  snprintf(path, sizeof path, "%s/tests/live%d_plant.log", build_dir(), test);
  char *log = read_text(path);
  if (prc != 0) fail_msg("the plant exited %d:\n%s", prc, log);
  assert_non_null(strstr(log, "STALL: "));
  assert_non_null(strstr(log, "re-anchored to the wall clock, no burst"));
  assert_non_null(strstr(log, "fdi plant: 1 stalls"));
  free(log);
  snprintf(path, sizeof path, "%s/tests/live%d_diagram.log", build_dir(), test);
  log = read_text(path);
  if (drc != 0) fail_msg("the diagram exited %d:\n%s", drc, log);
  /* the stall's gap is BAD (its sensors' bad-quality alarms), and the fault is found when the
   * clean run finds it */
  assert_non_null(strstr(log, "alarm 'h1 sensor bad quality' (board, high): unack, active"));
  assert_non_null(strstr(log, "t = 204.68 s: ALARM from isolate: fault 1 (h1 sensor)"));
  assert_non_null(strstr(log, "t = 204.68 s: alarm 'h1 sensor' (board, high): unack, active"));
  /* the diagram follows the plant's new schedule: one overrun for the stall, not one a scan (a
   * burst through the 1.5 s would overrun on each of its some 100 samples); on a loaded machine
   * a few scans are late by a millisecond or two besides */
  assert_non_null(strstr(log, "the peer's samples come"));
  int overruns = 0;
  for (const char *p = log; (p = strstr(p, "OVERRUN")); p++) overruns++;
  if (overruns > 10) fail_msg("%d overruns after the stall:\n%s", overruns, log);
  free(log);
}

/* Key files for the run and for a forger; FDI_LCM_KEYS names the run's to every child. */
static void make_keys(void) {
  char err[256];
  const char *names[] = {"plant", "diagram", "tester", "chief"};
  snprintf(keys_path, sizeof keys_path, "%s/tests/live.keys", build_dir());
  snprintf(forger_path, sizeof forger_path, "%s/tests/live_forger.keys", build_dir());
  remove(keys_path), remove(forger_path);
  if (fdi_auth_keygen(keys_path, names, 4, err, sizeof err) ||
      fdi_auth_keygen(forger_path, names, 4, err, sizeof err)) {
    fprintf(stderr, "test_live: %s\n", err);
    exit(1);
  }
  setenv("FDI_LCM_KEYS", keys_path, 1);
  as_plant = fdi_auth_load(keys_path, "plant", err, sizeof err);
  as_diagram = fdi_auth_load(keys_path, "diagram", err, sizeof err);
  as_forger = fdi_auth_load(forger_path, "plant", err, sizeof err);
  if (!as_plant || !as_diagram || !as_forger) {
    fprintf(stderr, "test_live: %s\n", err);
    exit(1);
  }
  test_epoch = fdi_auth_now_us();
}

/* The library says nothing itself: every line goes to the host's report function, by kind, and
 * the status says how the run ended (a config refused, a lost peer). */
typedef struct {
  int n[FDI_LIVE_SUMMARY + 1], odd; /* odd: a kind out of range, or a newline in a line */
  char error[1024], summary[4096];
} heard_lines;

/* No assertion in here: a failure would jump out with stderr still captured. */
static void on_report(void *user, fdi_live_report kind, const char *line) {
  heard_lines *h = user;
  if (kind < FDI_LIVE_EVENT || kind > FDI_LIVE_SUMMARY || strchr(line, '\n')) {
    h->odd++;
    return;
  }
  h->n[kind]++;
  if (kind == FDI_LIVE_ERROR) snprintf(h->error, sizeof h->error, "%s", line);
  if (kind == FDI_LIVE_SUMMARY) {
    size_t used = strlen(h->summary);
    snprintf(h->summary + used, sizeof h->summary - used, "%s\n", line);
  }
}

/* fdi_live_run with stderr captured: what the library wrote there, if anything. */
static fdi_status run_reporting(const fdi_live_options *o, char *stderr_text, size_t len) {
  stderr_capture cap = capture_stderr_begin();
  fdi_status st = fdi_live_run(0, o);
  capture_stderr_end(cap, stderr_text, len);
  return st;
}

static void test_the_library_reports_through_the_host_and_returns_a_status(void **state) {
  (void)state;
  char url[128], err_text[4096];
  url_for(19, url, sizeof url);
  heard_lines h = {0};
  fdi_live_options o = {.config = "no/such/diagram.cfg",
                        .url = url,
                        .lockstep = 1,
                        .speed = 1.0,
                        .add_types = fdi_sim_add_types,
                        .report = on_report,
                        .report_user = &h};
  assert_int_equal(run_reporting(&o, err_text, sizeof err_text), FDI_ERR_CONFIG);
  assert_string_equal(err_text, "");
  assert_int_equal(h.odd, 0);
  assert_int_equal(h.n[FDI_LIVE_ERROR], 1);
  assert_non_null(strstr(h.error, "no/such/diagram.cfg"));
  /* no plant: the diagram gives up after peer_timeout, says why and sums up, all through us */
  memset(&h, 0, sizeof h);
  o.config = diagram_cfg;
  o.keys = keys_path;
  o.peer_timeout = 0.3;
  o.ticks = 5;
  assert_int_equal(run_reporting(&o, err_text, sizeof err_text), FDI_ERR_IO);
  assert_string_equal(err_text, "");
  assert_non_null(strstr(h.error, "peer lost"));
  assert_true(h.n[FDI_LIVE_EVENT] >= 1); /* "messages signed as 'diagram' ..." */
  assert_non_null(strstr(h.summary, "fdi run: ended after"));
  assert_non_null(strstr(h.summary, "0 messages lost, 0 rejected"));
  assert_int_equal(h.odd, 0);
}

int main(void) {
  signal(SIGPIPE, SIG_IGN);
  make_keys();
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lockstep_over_udpm_is_bit_identical_to_one_process),
      cmocka_unit_test(test_a_diagram_restarts_warm_from_its_snapshot),
      cmocka_unit_test(test_sigusr1_asks_a_running_diagram_for_a_snapshot),
      cmocka_unit_test(test_lockstep_with_lcms_receive_thread_and_no_spin_is_the_same),
      cmocka_unit_test(test_alarm_lists_follow_the_wall_clock_in_lockstep),
      cmocka_unit_test(test_the_first_sample_is_repeated_within_milliseconds),
      cmocka_unit_test(test_lost_sample_turns_inputs_bad_and_raises_a_communication_alarm),
      cmocka_unit_test(test_malformed_messages_are_counted_and_rejected),
      cmocka_unit_test(test_a_lost_peer_ends_the_run_with_status_1),
      cmocka_unit_test(test_a_run_recorded_by_lcm_logger_replays_to_the_same_diagnosis),
      cmocka_unit_test(test_a_plant_model_runs_by_name),
      cmocka_unit_test(test_real_time_samples_land_by_sequence_despite_loss_reordering_and_forgery),
      cmocka_unit_test(test_a_stalled_diagram_reports_its_overruns_and_catches_up),
      cmocka_unit_test(test_a_real_time_plant_holds_stale_commands_then_falls_back),
      cmocka_unit_test(test_fdi_sim_realtime_paces_by_the_wall_clock),
      cmocka_unit_test(test_an_operator_acknowledges_and_shelves_over_lcm),
      cmocka_unit_test(test_parameters_written_live_with_roles),
      cmocka_unit_test(test_a_shelve_lasts_wall_clock_seconds_at_any_speed),
      cmocka_unit_test(test_the_terminal_view_draws_in_a_pseudo_terminal),
      cmocka_unit_test(test_forged_replayed_and_malformed_messages_change_nothing),
      cmocka_unit_test(test_a_restarted_peer_rejoins_and_the_run_completes),
      cmocka_unit_test(test_a_stalled_plant_re_anchors_instead_of_bursting),
      cmocka_unit_test(test_the_library_reports_through_the_host_and_returns_a_status),
  };
  return cmocka_run_group_tests_name("live", tests, NULL, NULL);
}
