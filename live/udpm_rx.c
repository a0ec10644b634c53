/* udpm_rx.c - LCM's UDP multicast messages received on the caller's thread; see udpm_rx.h.
 *
 * The datagram format (LCM's "UDP multicast protocol"), all integers big-endian:
 *   short message  "LC02" magic, uint32 sequence number, the channel (NUL-terminated), payload
 *   fragment       "LC03" magic, uint32 sequence number, uint32 payload size, uint32 offset of
 *                  this fragment in the payload, uint16 fragment number, uint16 fragments;
 *                  fragment 0 starts with the channel (NUL-terminated), then its data
 */
#define _GNU_SOURCE /* recvmmsg */
#include "udpm_rx.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>
#ifdef __linux__
#include <linux/filter.h>
#endif

enum {
  MAX_CHANNELS = 32,
  MAX_PARTIAL = 4,  /* messages being reassembled at once, from different senders */
  BATCH = 8,        /* datagrams taken by one system call */
  DATAGRAM = 65536, /* the largest UDP payload, and one byte for a terminating NUL */
  SHORT_HEADER = 8, /* magic, sequence number */
  LONG_HEADER = 20, /* magic, sequence number, size, offset, number, count */
  /* A fragmented message above 1 MB is refused: no fdi message comes near it (64 named values
   * are 18 KB), and a forged fragment header can reserve no more than this a slot. */
  MAX_PAYLOAD = 1 << 20
};
static const uint32_t MAGIC_SHORT = 0x4c433032, MAGIC_LONG = 0x4c433033;

typedef struct {
  char name[LCM_MAX_CHANNEL_NAME_LENGTH + 1];
  lcm_msg_handler_t handler;
  void *user;
} channel_sub;

/* A fragmented message on its way: from one sender, one sequence number. */
typedef struct {
  int used;
  struct sockaddr_in from;
  uint32_t seq, size, remaining;
  int channel;
  unsigned char *data;
  uint64_t age; /* the datagram count when it last grew, to replace the stalest */
} partial;

struct fdi_udpm_rx {
  int fd;
  lcm_t *lcm;
  channel_sub sub[MAX_CHANNELS];
  int n_sub;
  partial part[MAX_PARTIAL];
  unsigned char *buf; /* BATCH datagrams of DATAGRAM bytes */
  uint64_t datagrams;
  long discarded;
  int filter_wanted, filtering; /* the kernel drops what nobody here subscribed to */
};

int fdi_udpm_rx_applies(const char *url) { return url && strncmp(url, "udpm://", 7) == 0; }

static uint32_t be32(const unsigned char *p) {
  return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}
static uint16_t be16(const unsigned char *p) { return (uint16_t)(p[0] << 8 | p[1]); }

static int64_t epoch_us(void) {
  struct timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return (int64_t)ts.tv_sec * 1000000 + ts.tv_nsec / 1000;
}

/* udpm://GROUP:PORT?options: LCM's defaults where a part is left out. */
static int parse_url(const char *url, struct in_addr *group, int *port, int *rcvbuf, char *err,
                     size_t len) {
  char host[64] = "239.255.76.67";
  const char *p = url + 7, *colon = strchr(p, ':'), *q = strchr(p, '?');
  size_t hlen = strcspn(p, ":?");
  if (hlen >= sizeof host) {
    snprintf(err, len, "%s: the group address is too long", url);
    return -1;
  }
  if (hlen > 0) memcpy(host, p, hlen), host[hlen] = '\0';
  *port = 7667;
  if (colon && (!q || colon < q)) {
    char *end;
    long v = strtol(colon + 1, &end, 10);
    if (end == colon + 1 || (*end && *end != '?') || v <= 0 || v > 65535) {
      snprintf(err, len, "%s: the port is not a number from 1 to 65535", url);
      return -1;
    }
    *port = (int)v;
  }
  if (inet_pton(AF_INET, host, group) != 1) {
    snprintf(err, len, "%s: '%s' is not an IPv4 multicast group address", url, host);
    return -1;
  }
  *rcvbuf = 2 << 20; /* what LCM asks for */
  const char *rb = q ? strstr(q, "recv_buf_size=") : NULL;
  if (rb) *rcvbuf = atoi(rb + 14);
  return 0;
}

fdi_udpm_rx *fdi_udpm_rx_open(const char *url, lcm_t *lcm, char *err, size_t len) {
  struct in_addr group;
  int port, rcvbuf;
  if (!fdi_udpm_rx_applies(url)) {
    snprintf(err, len, "%s: not a udpm:// URL", url);
    return NULL;
  }
  if (parse_url(url, &group, &port, &rcvbuf, err, len)) return NULL;
  fdi_udpm_rx *rx = calloc(1, sizeof *rx);
  if (rx) rx->buf = malloc((size_t)BATCH * DATAGRAM);
  if (!rx || !rx->buf) {
    free(rx);
    snprintf(err, len, "out of memory");
    return NULL;
  }
  rx->lcm = lcm;
  rx->filter_wanted = 1;
  rx->fd = socket(AF_INET, SOCK_DGRAM, 0);
  const char *step = "socket";
  int one = 1;
  struct sockaddr_in addr = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  struct ip_mreq mreq = {.imr_multiaddr = group};
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  /* every receiver on the host binds the group's port: LCM's, lcm-spy's, the peer's, ours */
  if (rx->fd < 0) goto fail;
  step = "SO_REUSEADDR";
  if (setsockopt(rx->fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0) goto fail;
#ifdef SO_REUSEPORT
  step = "SO_REUSEPORT";
  if (setsockopt(rx->fd, SOL_SOCKET, SO_REUSEPORT, &one, sizeof one) < 0) goto fail;
#endif
  if (rcvbuf > 0) setsockopt(rx->fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  step = "bind";
  if (bind(rx->fd, (struct sockaddr *)&addr, sizeof addr) < 0) goto fail;
  step = "IP_ADD_MEMBERSHIP";
  if (setsockopt(rx->fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) < 0) goto fail;
  step = "O_NONBLOCK";
  int fl = fcntl(rx->fd, F_GETFL);
  if (fl < 0 || fcntl(rx->fd, F_SETFL, fl | O_NONBLOCK) < 0) goto fail;
  return rx;
fail:
  snprintf(err, len, "%s: %s: %s", url, step, strerror(errno));
  fdi_udpm_rx_close(rx);
  return NULL;
}

/* The socket filter: every short message (LC02) whose channel is none of ours is dropped by the
 * kernel as it arrives, before it takes room in the socket's buffer or a system call to read.
 * The group carries everything published on it, our own messages and other programs' traffic
 * included: in a lockstep run two of the three datagrams of a sample reach each process for
 * nothing. The program compares the channel, its NUL included, with each subscribed name (in
 * words, then bytes, so that no load reads past a short datagram's end: a load out of bounds
 * ends a classic BPF program with "drop"). Fragments (LC03), datagrams too short for the
 * header and anything else pass, for datagram() to judge and count. Offsets count from the UDP
 * header (8 bytes): the magic is at 8, the channel at 16. */
#if defined(__linux__) && defined(SO_ATTACH_FILTER)
/* the header checks, then per channel a load and a jump for each word and each trailing byte
 * of its name and NUL (at most 64 bytes), and its accept; the final drop */
enum { FILTER_MAX = 7 + MAX_CHANNELS * (2 * ((LCM_MAX_CHANNEL_NAME_LENGTH + 1) / 4 + 3) + 1) };

static void put_insn(struct sock_filter *prog, int *n, uint16_t code, uint8_t jt, uint8_t jf,
                     uint32_t k) {
  prog[(*n)++] = (struct sock_filter){.code = code, .jt = jt, .jf = jf, .k = k};
}

static int attach_filter(fdi_udpm_rx *rx) {
  static const uint32_t ACCEPT = 0xffffffffu, DROP = 0, MAGIC_AT = 8, CHANNEL_AT = 16;
  struct sock_filter prog[FILTER_MAX];
  int n = 0;
  put_insn(prog, &n, BPF_LD | BPF_W | BPF_LEN, 0, 0, 0); /* too short for a header: pass */
  put_insn(prog, &n, BPF_JMP | BPF_JGE | BPF_K, 1, 0, CHANNEL_AT);
  put_insn(prog, &n, BPF_RET | BPF_K, 0, 0, ACCEPT);
  put_insn(prog, &n, BPF_LD | BPF_W | BPF_ABS, 0, 0, MAGIC_AT);
  put_insn(prog, &n, BPF_JMP | BPF_JEQ | BPF_K, 1, 0, MAGIC_SHORT);
  put_insn(prog, &n, BPF_RET | BPF_K, 0, 0, ACCEPT);
  for (int c = 0; c < rx->n_sub; c++) {
    const unsigned char *name = (const unsigned char *)rx->sub[c].name;
    int len = (int)strlen(rx->sub[c].name) + 1, words = len / 4, pieces = words + len % 4;
    for (int j = 0; j < pieces; j++) {
      int at = j < words ? 4 * j : 4 * words + (j - words);
      uint32_t v = j < words ? be32(name + at) : name[at];
      put_insn(prog, &n, BPF_LD | (j < words ? BPF_W : BPF_B) | BPF_ABS, 0, 0,
               CHANNEL_AT + (uint32_t)at);
      /* not this name: on to the next one, past the rest of this block and its accept */
      put_insn(prog, &n, BPF_JMP | BPF_JEQ | BPF_K, 0, (uint8_t)(2 * (pieces - j) - 1), v);
    }
    put_insn(prog, &n, BPF_RET | BPF_K, 0, 0, ACCEPT);
  }
  put_insn(prog, &n, BPF_RET | BPF_K, 0, 0, DROP);
  struct sock_fprog fp = {.len = (unsigned short)n, .filter = prog};
  return setsockopt(rx->fd, SOL_SOCKET, SO_ATTACH_FILTER, &fp, sizeof fp) == 0;
}

static void detach_filter(fdi_udpm_rx *rx) {
  int zero = 0;
  setsockopt(rx->fd, SOL_SOCKET, SO_DETACH_FILTER, &zero, sizeof zero);
}
#else
static int attach_filter(fdi_udpm_rx *rx) {
  (void)rx;
  return 0;
}
static void detach_filter(fdi_udpm_rx *rx) { (void)rx; }
#endif

/* A failed attach leaves the socket taking everything (an older filter would drop the channel
 * just subscribed): datagram() still skips what is not ours, only with more work. */
static void update_filter(fdi_udpm_rx *rx) {
  rx->filtering = rx->filter_wanted && rx->n_sub > 0 && attach_filter(rx);
  if (!rx->filtering) detach_filter(rx);
}

int fdi_udpm_rx_kernel_filter(fdi_udpm_rx *rx, int on) {
  rx->filter_wanted = on;
  update_filter(rx);
  return rx->filtering;
}

int fdi_udpm_rx_subscribe(fdi_udpm_rx *rx, const char *channel, lcm_msg_handler_t handler,
                          void *user) {
  if (rx->n_sub >= MAX_CHANNELS || strlen(channel) > LCM_MAX_CHANNEL_NAME_LENGTH) return -1;
  channel_sub *s = &rx->sub[rx->n_sub++];
  snprintf(s->name, sizeof s->name, "%s", channel);
  s->handler = handler;
  s->user = user;
  update_filter(rx);
  return 0;
}

static int find_channel(const fdi_udpm_rx *rx, const char *name) {
  for (int i = 0; i < rx->n_sub; i++)
    if (strcmp(rx->sub[i].name, name) == 0) return i;
  return -1;
}

/* The channel at p, NUL-terminated within n bytes and of LCM's length; its length, or -1. */
static int channel_at(const unsigned char *p, size_t n) {
  const unsigned char *nul = memchr(p, '\0', n);
  if (!nul || nul - p > LCM_MAX_CHANNEL_NAME_LENGTH) return -1;
  return (int)(nul - p);
}

static int deliver(fdi_udpm_rx *rx, int c, void *data, uint32_t size) {
  lcm_recv_buf_t rb = {.data = data, .data_size = size, .recv_utime = epoch_us(), .lcm = rx->lcm};
  rx->sub[c].handler(&rb, rx->sub[c].name, rx->sub[c].user);
  return 1;
}

static void drop_partial(partial *m) {
  free(m->data);
  memset(m, 0, sizeof *m);
}

/* A fragment: its part of the message copied in; the message handed on once whole. */
static int fragment(fdi_udpm_rx *rx, const struct sockaddr_in *from, unsigned char *d, size_t n) {
  uint32_t seq = be32(d + 4), size = be32(d + 8), offset = be32(d + 12);
  uint16_t number = be16(d + 16), count = be16(d + 18);
  unsigned char *piece = d + LONG_HEADER;
  size_t piece_len = n - LONG_HEADER;
  partial *m = NULL;
  for (int i = 0; i < MAX_PARTIAL; i++)
    if (rx->part[i].used && rx->part[i].from.sin_addr.s_addr == from->sin_addr.s_addr &&
        rx->part[i].from.sin_port == from->sin_port)
      m = &rx->part[i];
  if (m && (m->seq != seq || m->size != size)) { /* a new message: the old one lost a part */
    rx->discarded++;
    drop_partial(m);
    m = NULL;
  }
  if (!m) {
    if (number != 0) return 0; /* the middle of a message we are not collecting */
    int clen = channel_at(piece, piece_len), c = clen < 0 ? -1 : find_channel(rx, (char *)piece);
    if (clen < 0 || size > MAX_PAYLOAD || count == 0) {
      rx->discarded++;
      return 0;
    }
    if (c < 0) return 0; /* nobody here listens to it */
    partial *slot = &rx->part[0];
    for (int i = 0; i < MAX_PARTIAL; i++) {
      if (!rx->part[i].used) {
        slot = &rx->part[i];
        break;
      }
      if (rx->part[i].age < slot->age) slot = &rx->part[i];
    }
    if (slot->used) rx->discarded++, drop_partial(slot);
    slot->data = malloc(size ? size : 1);
    if (!slot->data) return 0;
    slot->used = 1, slot->from = *from, slot->seq = seq, slot->size = size, slot->channel = c;
    slot->remaining = count;
    m = slot;
    piece += clen + 1, piece_len -= (size_t)clen + 1;
  }
  if ((uint64_t)offset + piece_len > m->size) {
    rx->discarded++;
    drop_partial(m);
    return 0;
  }
  memcpy(m->data + offset, piece, piece_len);
  m->age = rx->datagrams;
  if (--m->remaining > 0) return 0;
  int c = m->channel, got = deliver(rx, c, m->data, m->size);
  drop_partial(m);
  return got;
}

/* One datagram: a short message handed on, or a fragment collected. */
static int datagram(fdi_udpm_rx *rx, unsigned char *d, const struct sockaddr_in *from, size_t n) {
  uint32_t magic = n >= SHORT_HEADER ? be32(d) : 0;
  if (magic == MAGIC_SHORT) {
    int clen = channel_at(d + SHORT_HEADER, n - SHORT_HEADER);
    if (clen < 0) {
      rx->discarded++;
      return 0;
    }
    int c = find_channel(rx, (char *)d + SHORT_HEADER);
    if (c < 0) return 0;
    size_t start = SHORT_HEADER + (size_t)clen + 1;
    return deliver(rx, c, d + start, (uint32_t)(n - start));
  }
  if (magic == MAGIC_LONG && n >= LONG_HEADER) return fragment(rx, from, d, n);
  rx->discarded++;
  return 0;
}

/* Up to BATCH datagrams waiting now, without blocking: how many (0: none), -1 on failure. */
static int receive_batch(fdi_udpm_rx *rx, struct sockaddr_in *from, size_t *len) {
#ifdef __linux__
  struct mmsghdr msg[BATCH];
  struct iovec iov[BATCH];
  for (int i = 0; i < BATCH; i++) {
    iov[i] = (struct iovec){.iov_base = rx->buf + (size_t)i * DATAGRAM, .iov_len = DATAGRAM - 1};
    msg[i] = (struct mmsghdr){.msg_hdr = {.msg_name = &from[i],
                                          .msg_namelen = sizeof from[i],
                                          .msg_iov = &iov[i],
                                          .msg_iovlen = 1}};
  }
  int n = recvmmsg(rx->fd, msg, BATCH, MSG_DONTWAIT, NULL);
  for (int i = 0; i < n; i++) len[i] = msg[i].msg_len;
#else
  socklen_t flen = sizeof from[0];
  ssize_t got = recvfrom(rx->fd, rx->buf, DATAGRAM - 1, 0, (struct sockaddr *)&from[0], &flen);
  int n = got < 0 ? -1 : 1;
  if (got >= 0) len[0] = (size_t)got;
#endif
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return 0;
  return n;
}

int fdi_udpm_rx_handle(fdi_udpm_rx *rx, int timeout_ms) {
  int handled = 0, waited = 0;
  for (;;) {
    struct sockaddr_in from[BATCH];
    size_t len[BATCH];
    int n = receive_batch(rx, from, len);
    if (n < 0) return handled ? handled : -1;
    for (int i = 0; i < n; i++) {
      rx->datagrams++;
      handled += datagram(rx, rx->buf + (size_t)i * DATAGRAM, &from[i], len[i]);
    }
    if (n == BATCH) continue; /* there may be more */
    /* nothing more now: done if anything came or we have waited once already */
    if (n > 0 || handled || waited || timeout_ms <= 0) return handled;
    struct pollfd p = {.fd = rx->fd, .events = POLLIN};
    int r = poll(&p, 1, timeout_ms);
    if (r <= 0) return r < 0 && errno != EINTR ? -1 : 0;
    waited = 1;
  }
}

long fdi_udpm_rx_discarded(const fdi_udpm_rx *rx) { return rx->discarded; }

void fdi_udpm_rx_close(fdi_udpm_rx *rx) {
  if (!rx) return;
  if (rx->fd >= 0) close(rx->fd);
  for (int i = 0; i < MAX_PARTIAL; i++) drop_partial(&rx->part[i]);
  free(rx->buf);
  free(rx);
}
