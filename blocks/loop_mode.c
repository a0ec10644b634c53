/* loop_mode.c - the controllers' shared modes, setpoint and limits (loop_mode.h). */
#include "loop_mode.h"

const char *const fdi_loop_modes[] = {"man", "auto", "cas", 0};
const char *const fdi_loop_bad_pv[] = {"hold", "manual", 0};

void fdi_loop_init(fdi_loop *l, long mode, long pv_tracking, long bad_pv, double sp, double out_min,
                   double out_max, double rate_per_s, double dt) {
  *l = (fdi_loop){.mode_param = (int)mode,
                  .mode = (int)mode,
                  .pv_tracking = pv_tracking != 0,
                  .bad_manual = bad_pv == 1,
                  .sp_local = sp,
                  .out_min = out_min,
                  .out_max = out_max,
                  .rate = rate_per_s * dt,
                  .pv_lo = -INFINITY,
                  .pv_hi = INFINITY,
                  .sp_lo = -INFINITY,
                  .sp_hi = INFINITY,
                  .sp_last = NAN};
}

void fdi_loop_reset(fdi_loop *l) {
  l->mode = l->mode_param;
  l->sp_last = NAN;
}

fdi_status fdi_loop_init_ranges(fdi_loop *l, fdi_init_ctx *ctx, int first) {
  const fdi_param_value *p = ctx->params + first;
  double pv_lo = p[0].real, pv_hi = p[1].real, sp_lo = p[2].real, sp_hi = p[3].real;
  if (!(pv_lo < pv_hi)) return fdi_param_error(ctx, first + 1, "pv_hi must exceed pv_lo");
  if (isinf(sp_lo) && sp_lo < 0.0) sp_lo = pv_lo;
  if (isinf(sp_hi) && sp_hi > 0.0) sp_hi = pv_hi;
  if (!(sp_lo < sp_hi)) return fdi_param_error(ctx, first + 3, "sp_hi must exceed sp_lo");
  l->pv_lo = pv_lo, l->pv_hi = pv_hi, l->sp_lo = sp_lo, l->sp_hi = sp_hi;
  return FDI_OK;
}

int fdi_loop_pv_ok(const fdi_loop *l, const fdi_signal *pv) {
  return fdi_usable(pv) && pv->v >= l->pv_lo && pv->v <= l->pv_hi;
}

int fdi_loop_bkcal_ok(const fdi_loop *l, const fdi_signal *bkcal) {
  double span = l->out_max - l->out_min;
  return bkcal && fdi_usable(bkcal) && bkcal->v >= l->out_min - span &&
         bkcal->v <= l->out_max + span;
}

/* A setpoint input is taken when usable and within the setpoint range. */
static int sp_ok(const fdi_loop *l, const fdi_signal *sp) {
  return sp && fdi_usable(sp) && sp->v >= l->sp_lo && sp->v <= l->sp_hi;
}

double fdi_loop_begin(fdi_loop *l, const fdi_signal *mode, const fdi_signal *sp,
                      const fdi_signal *cas, const fdi_signal *bkcal, const fdi_signal *pv,
                      int pv_ok) {
  if (mode && fdi_usable(mode)) {
    /* Compared as a double first: a wild MODE (1e308) is ignored, never converted to int. */
    double m = floor(mode->v + 0.5);
    if (m >= FDI_LOOP_MAN && m <= FDI_LOOP_CAS) l->mode = (int)m;
  }
  if (!pv_ok && l->bad_manual) l->mode = FDI_LOOP_MAN;
  if (l->mode != FDI_LOOP_MAN) l->man_written = 0; /* a written output lasts one MAN spell */
  double used = l->sp_local;
  l->shed = 0;
  if (l->mode == FDI_LOOP_CAS) {
    if (sp_ok(l, cas))
      used = l->sp_local = cas->v; /* the local SP tracks it, for a bumpless shed */
    else
      l->shed = 1;
  } else if (sp) {
    /* the wired SP in AUTO, and in MAN the one AUTO will take (unless pv_tracking makes it the
     * PV, below); one outside its range, or bad, keeps the last one taken from it */
    if (sp_ok(l, sp)) l->sp_last = sp->v;
    if (isfinite(l->sp_last)) used = l->sp_last;
  }
  l->iman = l->mode != FDI_LOOP_MAN && fdi_loop_bkcal_ok(l, bkcal) && bkcal->q == FDI_UNCERTAIN;
  if ((l->mode == FDI_LOOP_MAN || l->iman) && l->pv_tracking && pv_ok) used = l->sp_local = pv->v;
  return used;
}

double fdi_loop_clamp(const fdi_loop *l, double out) {
  return fmin(fmax(out, l->out_min), l->out_max);
}

double fdi_loop_limit(const fdi_loop *l, double prev, double out) {
  if (l->rate > 0.0) out = fmin(fmax(out, prev - l->rate), prev + l->rate);
  return fdi_loop_clamp(l, out);
}

double fdi_loop_manual(const fdi_loop *l, const fdi_signal *man, double prev) {
  double v = man && fdi_usable(man) ? man->v : l->man_written ? l->man_value : prev;
  return fdi_loop_clamp(l, v);
}

fdi_status fdi_loop_write_manual(fdi_loop *l, fdi_init_ctx *ctx, int param) {
  if (l->mode != FDI_LOOP_MAN)
    return fdi_param_error(ctx, param,
                           "a manual output is taken in MAN, and the loop is in %s: write "
                           "mode = \"man\" first",
                           l->mode == FDI_LOOP_CAS ? "CAS" : "AUTO");
  l->man_value = ctx->params[param].real, l->man_written = 1;
  return FDI_OK;
}

double fdi_loop_mode_out(const fdi_loop *l) {
  return l->iman ? FDI_LOOP_IMAN : l->shed ? FDI_LOOP_AUTO : l->mode;
}

uint8_t fdi_loop_bkcal_quality(const fdi_loop *l) {
  return l->mode == FDI_LOOP_CAS && !l->shed ? FDI_GOOD : FDI_UNCERTAIN;
}

void fdi_loop_retune(fdi_loop *l, const fdi_loop *fresh, int sp_written, int mode_written) {
  l->out_min = fresh->out_min, l->out_max = fresh->out_max, l->rate = fresh->rate;
  l->pv_lo = fresh->pv_lo, l->pv_hi = fresh->pv_hi, l->sp_lo = fresh->sp_lo,
  l->sp_hi = fresh->sp_hi;
  if (sp_written) l->sp_local = fresh->sp_local;
  if (mode_written) l->mode_param = l->mode = fresh->mode_param;
}
