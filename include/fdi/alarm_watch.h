/*
 * fdi/alarm_watch.h - what a host (fdi sim, fdi run, a program of yours) tells the operator
 * about a run's alarms, public on purpose (libfdi): it
 * follows every alarm block of a diagram scan by scan, reports each state change, and prints
 * the run's summary at the end (first alarm, its delay after a known fault onset, false alarms
 * before it, and the EEMUA 191 figures). Host-side: it allocates at creation only.
 */
#ifndef FDI_ALARM_WATCH_H
#define FDI_ALARM_WATCH_H

#include "export.h"

#include <stdio.h>

#include "alarms.h"
#include "fdi.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fdi_alarm_watch fdi_alarm_watch;

/* Called for each alarm whose state (or condition) changed in the scan just run. */
typedef void (*fdi_alarm_change_fn)(void *user, int block, int index, const fdi_alarm_info *a,
                                    double t);

/* onset: the time a fault is known to start (a test, a demonstration), NAN when unknown. NULL
 * when out of memory; a diagram without alarm blocks gives a watch that reports nothing. */
FDI_API fdi_alarm_watch *fdi_alarm_watch_new(const fdi_engine *e, double onset);
FDI_API void fdi_alarm_watch_free(fdi_alarm_watch *w);
/* After each tick: t is the time of the scan that ran. */
FDI_API void fdi_alarm_watch_scan(fdi_alarm_watch *w, double t, fdi_alarm_change_fn fn, void *user);
FDI_API int fdi_alarm_watch_boards(const fdi_alarm_watch *w);  /* alarm blocks followed */
FDI_API long fdi_alarm_watch_raised(const fdi_alarm_watch *w); /* annunciations seen so far */
/* The summary, lines starting with prefix ("fdi run: "). Nothing when there are no boards. */
FDI_API void fdi_alarm_watch_report(const fdi_alarm_watch *w, FILE *out, const char *prefix);

#ifdef __cplusplus
}
#endif
#endif
