/* observer_switch.c - the observer / parallel-model switch of seed 001 (see observer_switch.h). */
#include "observer_switch.h"

const char *const fdi_observer_modes[] = {"one_step", "simulation", "switched", 0};
const double fdi_observer_zero[1] = {0.0}, fdi_observer_one[1] = {1.0};

void fdi_observer_switch_init(fdi_observer_switch *sw, const fdi_param_value *p, int channel) {
  sw->mode = (int)p[0].integer;
  sw->gamma_f = p[1].real;
  sw->mu = fdi_param_elem(&p[2], channel);
  sw->inv_3sigma = 1.0 / (3.0 * fdi_param_elem(&p[3], channel));
  sw->limit = p[4].real;
  sw->persist = (int)p[5].integer;
  fdi_observer_switch_reset(sw);
}

fdi_status fdi_observer_switch_check(fdi_init_ctx *ctx, int mode_param, int channels) {
  if (fdi_param_one_or_n(ctx, mode_param + 2, channels) != FDI_OK) return FDI_ERR_PARAM;
  return fdi_param_one_or_n(ctx, mode_param + 3, channels);
}

void fdi_observer_switch_reset(fdi_observer_switch *sw) {
  sw->gamma = sw->mode == FDI_OBS_SIMULATION ? 1.0 : 0.0;
  sw->beyond = 0;
  sw->flagged = 0;
}

void fdi_observer_switch_step(fdi_observer_switch *sw, double r, uint8_t q, int settling,
                              const fdi_signal *reset, fdi_signal *rn, fdi_signal *gamma,
                              fdi_signal *flag) {
  double z = (r - sw->mu) * sw->inv_3sigma;
  int usable = q != FDI_BAD && isfinite(z);
  if (reset && fdi_usable(reset) && reset->v >= 0.5) {
    sw->flagged = 0; /* held released while the reset is high */
    sw->beyond = 0;
  } else if (usable && !settling) {
    sw->beyond = fabs(z) > sw->limit ? sw->beyond + 1 : 0;
    if (sw->beyond >= sw->persist) sw->flagged = 1;
  }
  if (sw->mode == FDI_OBS_SWITCHED) sw->gamma = sw->flagged ? sw->gamma_f : 0.0;
  if (usable)
    fdi_set(rn, z, q);
  else
    rn->q = FDI_BAD;
  fdi_observer_switch_hold(sw, gamma, flag);
}

void fdi_observer_switch_hold(const fdi_observer_switch *sw, fdi_signal *gamma, fdi_signal *flag) {
  fdi_set(gamma, sw->gamma, FDI_GOOD);
  fdi_set(flag, sw->flagged, FDI_GOOD);
}
