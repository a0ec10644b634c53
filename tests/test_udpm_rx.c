/* test_udpm_rx.c - the direct udpm receiver (live/udpm_rx.c) against messages LCM publishes:
 * short and fragmented ones byte for byte, unsubscribed channels left alone (dropped by the
 * kernel's filter), malformed datagrams counted and skipped, LCM's own receiver on the same group
 * unaffected, bad URLs refused. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <lcm/lcm.h>
#include <netinet/in.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "../live/udpm_rx.h"
#include "support.h"

/* A port of its own per test and process, as test_live does. */
static void url_for(int test, char *url, size_t len) {
  snprintf(url, len, "udpm://239.255.76.67:%d?ttl=0", 7900 + 10 * test + (int)(getpid() % 10));
}

typedef struct {
  int count;
  char channel[64];
  unsigned char *data;
  uint32_t size;
  lcm_t *lcm;
} got_t;

static void keep(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  got_t *g = user;
  g->count++;
  snprintf(g->channel, sizeof g->channel, "%s", channel);
  free(g->data);
  g->data = malloc(rb->data_size ? rb->data_size : 1);
  memcpy(g->data, rb->data, rb->data_size);
  g->size = rb->data_size;
  g->lcm = rb->lcm;
}

/* Handles until `want` messages have come to g or half a second has passed. */
static void handle_until(fdi_udpm_rx *rx, const got_t *g, int want) {
  for (int i = 0; i < 50 && g->count < want; i++) assert_true(fdi_udpm_rx_handle(rx, 10) >= 0);
}

static void pattern(unsigned char *p, size_t n, unsigned seed) {
  for (size_t i = 0; i < n; i++) p[i] = (unsigned char)((i * 2654435761u + seed) >> 13);
}

static void test_short_and_fragmented_messages_arrive_byte_for_byte(void **state) {
  (void)state;
  char url[128], err[256];
  url_for(1, url, sizeof url);
  lcm_t *lcm = lcm_create(url);
  assert_non_null(lcm);
  fdi_udpm_rx *rx = fdi_udpm_rx_open(url, lcm, err, sizeof err);
  assert_non_null(rx);
  got_t a = {0}, b = {0};
  assert_int_equal(fdi_udpm_rx_subscribe(rx, "FDI_A", keep, &a), 0);
  assert_int_equal(fdi_udpm_rx_subscribe(rx, "FDI_B", keep, &b), 0);
  /* short: one datagram; 300 000 bytes: LCM sends it in 5 fragments */
  const size_t sizes[] = {0, 37, 1400, 65000, 300000};
  for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
    unsigned char *msg = malloc(sizes[s] + 1);
    pattern(msg, sizes[s], (unsigned)s);
    assert_int_equal(lcm_publish(lcm, "FDI_OTHER", msg, (unsigned)sizes[s]), 0);
    assert_int_equal(lcm_publish(lcm, "FDI_B", msg, (unsigned)sizes[s]), 0);
    handle_until(rx, &b, (int)s + 1);
    assert_int_equal(b.count, (int)s + 1);
    assert_string_equal(b.channel, "FDI_B");
    assert_int_equal(b.size, sizes[s]);
    assert_memory_equal(b.data, msg, sizes[s]);
    assert_ptr_equal(b.lcm, lcm);
    free(msg);
  }
  assert_int_equal(a.count, 0); /* nothing published on FDI_A, FDI_OTHER not subscribed */
  assert_int_equal(fdi_udpm_rx_discarded(rx), 0);
  free(a.data), free(b.data);
  fdi_udpm_rx_close(rx);
  lcm_destroy(lcm);
}

/* A raw datagram to the group, as a broken or hostile sender would write it. */
static void send_raw(const char *url, const void *d, size_t n) {
  int port = atoi(strrchr(url, ':') + 1);
  int fd = socket(AF_INET, SOCK_DGRAM, 0);
  unsigned char ttl = 0, loop = 1;
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_TTL, &ttl, sizeof ttl);
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_LOOP, &loop, sizeof loop);
  struct sockaddr_in to = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
  inet_pton(AF_INET, "239.255.76.67", &to.sin_addr);
  assert_int_equal(sendto(fd, d, n, 0, (struct sockaddr *)&to, sizeof to), (ssize_t)n);
  close(fd);
}

static size_t put32(unsigned char *p, uint32_t v) {
  p[0] = (unsigned char)(v >> 24), p[1] = (unsigned char)(v >> 16);
  p[2] = (unsigned char)(v >> 8), p[3] = (unsigned char)v;
  return 4;
}

/* The six malformed datagrams below, then a good message, to a receiver with the kernel's
 * filter on or off: the good message arrives, and only it; returns how many were discarded. */
static long malformed_then_good(int test, int filter) {
  char url[128], err[256];
  url_for(test, url, sizeof url);
  lcm_t *lcm = lcm_create(url);
  fdi_udpm_rx *rx = fdi_udpm_rx_open(url, lcm, err, sizeof err);
  assert_non_null(rx);
  got_t g = {0};
  fdi_udpm_rx_subscribe(rx, "FDI_A", keep, &g);
  assert_int_equal(fdi_udpm_rx_kernel_filter(rx, filter), filter);
  unsigned char d[128];
  /* 1: too short for a header; 2: a wrong magic; 3: a channel without its NUL; 4: a channel of
   * 70 characters; 5: a fragment that says it lies beyond its message's end; 6: the first
   * fragment of a message that says it is 2 GB (nothing reserved for it) */
  send_raw(url, "LC0", 3);
  size_t n = put32(d, 0x12345678) + put32(d + 4, 1);
  memcpy(d + n, "FDI_A\0xyz", 9);
  send_raw(url, d, n + 9);
  n = put32(d, 0x4c433032) + put32(d + 4, 2);
  memcpy(d + n, "FDI_A", 5);
  send_raw(url, d, n + 5);
  n = put32(d, 0x4c433032) + put32(d + 4, 3);
  memset(d + n, 'A', 70), d[n + 70] = '\0';
  send_raw(url, d, n + 71);
  n = put32(d, 0x4c433033) + put32(d + 4, 4) + put32(d + 8, 10) + put32(d + 12, 0);
  d[n++] = 0, d[n++] = 0, d[n++] = 0, d[n++] = 2; /* fragment 0 of 2 */
  memcpy(d + n, "FDI_A\0", 6), n += 6;
  memset(d + n, 7, 20), n += 20; /* 20 bytes of a 10-byte message */
  send_raw(url, d, n);
  n = put32(d, 0x4c433033) + put32(d + 4, 5) + put32(d + 8, 0x7fffffffu) + put32(d + 12, 0);
  d[n++] = 0, d[n++] = 0, d[n++] = 0, d[n++] = 2;
  memcpy(d + n, "FDI_A\0", 6), n += 6;
  memset(d + n, 7, 20), n += 20;
  send_raw(url, d, n);
  /* then a good message: it still arrives, and only it */
  assert_int_equal(lcm_publish(lcm, "FDI_A", "ok", 2), 0);
  handle_until(rx, &g, 1);
  for (int i = 0; i < 5; i++) fdi_udpm_rx_handle(rx, 10); /* anything still on its way */
  assert_int_equal(g.count, 1);
  assert_int_equal(g.size, 2);
  assert_memory_equal(g.data, "ok", 2);
  long discarded = fdi_udpm_rx_discarded(rx);
  free(g.data);
  fdi_udpm_rx_close(rx);
  lcm_destroy(lcm);
  return discarded;
}

/* Read here, all six are counted; with the kernel's filter the two that look like short
 * messages on a channel not subscribed (3 and 4) never reach the socket. */
static void test_malformed_datagrams_are_counted_and_skipped(void **state) {
  (void)state;
  assert_int_equal(malformed_then_good(2, 0), 6);
  assert_int_equal(malformed_then_good(4, 1), 4);
}

/* Traffic on channels nobody here listens to (another program's, our own publications) is
 * dropped by the kernel: a flood of it, never read, leaves room in the socket's buffer for the
 * one message that matters. Read here, the flood would fill the buffer (a few hundred small
 * datagrams with the usual limits) and that message would be lost. */
static void test_unsubscribed_traffic_does_not_crowd_out_a_subscribed_message(void **state) {
  (void)state;
  char url[128], err[256];
  url_for(5, url, sizeof url);
  lcm_t *lcm = lcm_create(url);
  fdi_udpm_rx *rx = fdi_udpm_rx_open(url, lcm, err, sizeof err);
  assert_non_null(rx);
  got_t mine = {0}, others = {0};
  fdi_udpm_rx_subscribe(rx, "FDI_MINE", keep, &mine);
  unsigned char payload[200] = {0};
  for (int k = 0; k < 5000; k++) assert_int_equal(lcm_publish(lcm, "FDI_OTHER", payload, 200), 0);
  assert_int_equal(lcm_publish(lcm, "FDI_MINE", "here", 4), 0);
  fdi_udpm_rx_subscribe(rx, "FDI_LATE", keep, &others); /* the filter, rebuilt, keeps MINE */
  assert_int_equal(lcm_publish(lcm, "FDI_MINE", "again", 5), 0);
  handle_until(rx, &mine, 2);
  assert_int_equal(mine.count, 2);
  assert_memory_equal(mine.data, "again", 5);
  assert_int_equal(others.count, 0);
  assert_int_equal(fdi_udpm_rx_discarded(rx), 0);
  free(mine.data);
  fdi_udpm_rx_close(rx);
  lcm_destroy(lcm);
}

static void on_lcm(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  keep(rb, channel, user);
}

/* Another program's LCM receiver on the same group (lcm-spy, lcm-logger, a second diagram)
 * still gets every message: the port is shared. */
static void test_lcm_receivers_on_the_group_still_hear_everything(void **state) {
  (void)state;
  char url[128], err[256];
  url_for(3, url, sizeof url);
  lcm_t *pub = lcm_create(url), *other = lcm_create(url);
  assert_non_null(other);
  got_t theirs = {0}, ours = {0};
  lcm_subscribe(other, "FDI_A", on_lcm, &theirs);
  fdi_udpm_rx *rx = fdi_udpm_rx_open(url, pub, err, sizeof err);
  assert_non_null(rx);
  fdi_udpm_rx_subscribe(rx, "FDI_A", keep, &ours);
  for (int k = 0; k < 20; k++) assert_int_equal(lcm_publish(pub, "FDI_A", &k, sizeof k), 0);
  for (int i = 0; i < 100 && (theirs.count < 20 || ours.count < 20); i++) {
    lcm_handle_timeout(other, 5);
    fdi_udpm_rx_handle(rx, 5);
  }
  assert_int_equal(theirs.count, 20);
  assert_int_equal(ours.count, 20);
  int last;
  memcpy(&last, ours.data, sizeof last);
  assert_int_equal(last, 19);
  free(theirs.data), free(ours.data);
  fdi_udpm_rx_close(rx);
  lcm_destroy(other);
  lcm_destroy(pub);
}

static void test_bad_urls_are_refused_with_the_reason(void **state) {
  (void)state;
  char err[256];
  const char *bad[][2] = {{"udpm://239.255.76.67:0?ttl=0", "port"},
                          {"udpm://239.255.76.67:99999", "port"},
                          {"udpm://239.255.76.67:76x7", "port"},
                          {"udpm://not.an.address:7667", "not an IPv4"},
                          {"file:///tmp/x.log", "not a udpm"}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    err[0] = '\0';
    assert_null(fdi_udpm_rx_open(bad[i][0], NULL, err, sizeof err));
    assert_non_null(strstr(err, bad[i][1]));
    assert_non_null(strstr(err, bad[i][0])); /* the message names the URL */
  }
  assert_true(fdi_udpm_rx_applies("udpm://239.255.76.67:7667"));
  assert_false(fdi_udpm_rx_applies("memq://"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_short_and_fragmented_messages_arrive_byte_for_byte),
      cmocka_unit_test(test_malformed_datagrams_are_counted_and_skipped),
      cmocka_unit_test(test_unsubscribed_traffic_does_not_crowd_out_a_subscribed_message),
      cmocka_unit_test(test_lcm_receivers_on_the_group_still_hear_everything),
      cmocka_unit_test(test_bad_urls_are_refused_with_the_reason),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
