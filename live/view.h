/*
 * view.h - the live terminal view of `fdi run` and `fdi plant`: chosen signals, residuals
 * against their bounds, the alarm list with states, and the latest messages, redrawn in place
 * with ANSI escapes (no curses needed). The host's messages go to fdi_view_log() while the view
 * is up, and are all written out, in order, when it closes: nothing is lost.
 */
#ifndef FDI_LIVE_VIEW_H
#define FDI_LIVE_VIEW_H

#include <stdio.h>

#include "fdi/fdi.h"

typedef struct fdi_view fdi_view;

fdi_view *fdi_view_new(FILE *tty, const fdi_engine *e, const char *title);
void fdi_view_add_signal(fdi_view *v, const char *label, fdi_ref ref);
/* A residual with the bound it is judged against (NAN: none) and, when has_symptom, the
 * symptom that says it is beyond. */
void fdi_view_add_residual(fdi_view *v, const char *name, fdi_ref value, double bound,
                           int has_symptom, fdi_ref symptom);
FILE *fdi_view_log(fdi_view *v); /* where the host writes its messages while the view is up */
/* Redraws (at most ten times a second of wall time, unless force). */
void fdi_view_update(fdi_view *v, double t, int force);
/* A last drawing, then the messages to rest; frees the view. */
void fdi_view_close(fdi_view *v, double t, FILE *rest);

#endif
