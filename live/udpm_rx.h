/*
 * udpm_rx.h - receives LCM's UDP multicast messages on the calling thread.
 *
 * LCM 1.3's udpm provider reads the group's socket in a thread of its own and hands every
 * message to the application's thread through a pipe and a mutex: two thread wake-ups and about
 * seven system calls a datagram, for every datagram of the group, subscribed or not. In a
 * lockstep run the sample goes back and forth once a scan and that hand-over was most of its
 * cost (docs/performance.md). This receiver binds its own socket to the group and port of a
 * udpm:// URL, as every LCM receiver on the host does, parses LCM's datagram format (short
 * messages and fragmented ones) and calls the handlers on the caller's thread; publishing stays
 * with lcm_publish, so the traffic is LCM's and lcm-spy, lcm-logger and other LCM programs see
 * it unchanged. Channels are matched by name, exactly; a socket filter has the kernel drop the
 * short messages of channels nobody here subscribed to before they are queued.
 */
#ifndef FDI_LIVE_UDPM_RX_H
#define FDI_LIVE_UDPM_RX_H

#include <stddef.h>

#include <lcm/lcm.h>

typedef struct fdi_udpm_rx fdi_udpm_rx;

/* 1 when url names LCM's udpm provider (udpm://group:port?options). */
int fdi_udpm_rx_applies(const char *url);
/* A receiver on the group and port of url; NULL with the reason in err. lcm is what the
 * handlers find in their lcm_recv_buf_t. */
fdi_udpm_rx *fdi_udpm_rx_open(const char *url, lcm_t *lcm, char *err, size_t len);
/* Calls handler for each message on channel (at most 32 channels, names of at most 63
 * characters, LCM's limit); -1 otherwise. */
int fdi_udpm_rx_subscribe(fdi_udpm_rx *rx, const char *channel, lcm_msg_handler_t handler,
                          void *user);
/* `on` nonzero (the default): the kernel drops short messages on channels not subscribed here,
 * before they are queued (where the system has socket filters); 0: every datagram is read and
 * judged here. Returns 1 when the kernel filters (from the first subscription on). A malformed
 * datagram that begins like a short message is then dropped unread too, and not counted by
 * fdi_udpm_rx_discarded. */
int fdi_udpm_rx_kernel_filter(fdi_udpm_rx *rx, int on);
/* Handles every datagram waiting; when none is, waits up to timeout_ms (0: does not wait) for
 * one. Returns the number of messages handed to handlers, -1 when the socket fails. */
int fdi_udpm_rx_handle(fdi_udpm_rx *rx, int timeout_ms);
/* Datagrams that were not LCM's, or fragments that did not make a whole message. */
long fdi_udpm_rx_discarded(const fdi_udpm_rx *rx);
void fdi_udpm_rx_close(fdi_udpm_rx *rx);

#endif
