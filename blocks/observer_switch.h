/*
 * observer_switch.h - seed 001's switch between observer and parallel-model operation (section
 * 3), shared by the estimators whose regressor holds past outputs (frm, ts):
 *
 *   fed back into the regressor:  (1 - gamma) y_measured + gamma y_estimated
 *   normalised residual:          r_n = (r - mu) / (3 sigma)       (mu, sigma from validation)
 *
 * mode one_step keeps gamma = 0 (a one-step predictor), simulation gamma = 1 (a parallel model),
 * switched starts at 0 and moves to gamma_f (0.8 to 0.9 in the seed) on the first scan with
 * |r_n| > limit (or after `persist` such scans in a row: the seed switches on the first, which
 * noise alone does every few hundred scans), so that the estimator does not learn the fault; it
 * stays there until the
 * operator resets (RESET >= 0.5, good), which brings it back to 0 and holds it there while RESET
 * is high. A block declares the parameters with FDI_OBSERVER_SWITCH_PARAMS, the RESET input
 * with FDI_OBSERVER_SWITCH_RESET and the RN and GAMMA outputs with FDI_OBSERVER_SWITCH_OUTPUTS.
 */
#ifndef FDI_BLOCKS_OBSERVER_SWITCH_H
#define FDI_BLOCKS_OBSERVER_SWITCH_H

#include "fdi/block.h"

enum { FDI_OBS_ONE_STEP, FDI_OBS_SIMULATION, FDI_OBS_SWITCHED };

extern const char *const fdi_observer_modes[]; /* "one_step", "simulation", "switched" */
extern const double fdi_observer_zero[1], fdi_observer_one[1];

/* The parameter descriptors, at indices MODE .. MODE + FDI_OBSERVER_SWITCH_N_PARAMS - 1. */
enum { FDI_OBSERVER_SWITCH_N_PARAMS = 6 };
#define FDI_OBSERVER_SWITCH_PARAMS(MODE)                                                           \
  [(MODE)] = {.name = "mode",                                                                      \
              .kind = FDI_PARAM_ENUM,                                                              \
              .def_str = "one_step",                                                               \
              .enum_values = fdi_observer_modes,                                                   \
              .description = "one_step (measured Y fed back, gamma 0), simulation (the estimate, " \
                             "gamma 1) or switched (0, then gamma_f once |RN| > limit)"},          \
  [(MODE) + 1] = {.name = "gamma_f",                                                               \
                  .kind = FDI_PARAM_REAL,                                                          \
                  .def = 0.85,                                                                     \
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX,                                             \
                  .min = 0.0,                                                                      \
                  .max = 1.0,                                                                      \
                  .description = "switched: share of the estimate fed back once a fault is "       \
                                 "flagged"},                                                       \
  FDI_ONE_OR_N_PARAM((MODE) + 2, "mu", fdi_observer_zero, 0, 0, 0, NULL,                           \
                     "mean of the nominal residual (RN = (R - mu) / (3 sigma)); one value, or "    \
                     "one per output"),                                                            \
  FDI_ONE_OR_N_PARAM((MODE) + 3, "sigma", fdi_observer_one, FDI_HAS_MIN | FDI_MIN_OPEN, 0.0, 0,    \
                     NULL,                                                                         \
                     "standard deviation of the nominal residual; one value, or one per "          \
                     "output"),                                                                    \
  [(MODE) + 4] = {.name = "limit",                                                                 \
                  .kind = FDI_PARAM_REAL,                                                          \
                  .def = 1.0,                                                                      \
                  .limits = FDI_HAS_MIN | FDI_MIN_OPEN,                                            \
                  .min = 0.0,                                                                      \
                  .description = "switched: |RN| above which the estimator goes parallel"},        \
  [(MODE) + 5] = {.name = "persist",                                                               \
                  .kind = FDI_PARAM_INT,                                                           \
                  .def = 1,                                                                        \
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX,                                             \
                  .min = 1,                                                                        \
                  .max = 1000,                                                                     \
                  .description = "switched: successive scans beyond the limit before the switch "  \
                                 "(1 = the seed's rule)"}

/* The reset input, named (RESET for frm and ts; rls calls it ACK, its RESET restarts the
 * identification). */
#define FDI_OBSERVER_SWITCH_RESET_NAMED(NAME)                                                      \
  {                                                                                                \
    .name = NAME, .optional = 1,                                                                   \
    .description = "operator reset: >= 0.5 clears FLAG and brings a switched estimator back to "   \
                   "gamma 0"                                                                       \
  }
#define FDI_OBSERVER_SWITCH_RESET FDI_OBSERVER_SWITCH_RESET_NAMED("RESET")

/* RN, GAMMA and FLAG, WIDTH wide (an int parameter's name, or NULL for one element). */
#define FDI_OBSERVER_SWITCH_OUTPUTS_OF(WIDTH)                                                      \
  {.name = "RN", .width_param = WIDTH, .description = "normalised residual (R - mu) / (3 sigma)"}, \
      {.name = "GAMMA",                                                                            \
       .width_param = WIDTH,                                                                       \
       .description = "share of the estimate fed back into the regressor"},                        \
  {                                                                                                \
    .name = "FLAG", .width_param = WIDTH,                                                          \
    .description = "1 once |RN| stayed beyond the limit `persist` scans in a row, until reset "    \
                   "(in every mode)"                                                               \
  }
#define FDI_OBSERVER_SWITCH_OUTPUTS FDI_OBSERVER_SWITCH_OUTPUTS_OF(NULL)

typedef struct {
  int mode;
  double gamma_f, mu, inv_3sigma, limit;
  int persist, beyond; /* scans needed beyond the limit, and so far */
  int flagged;
  double gamma; /* now */
} fdi_observer_switch;

/* Output `channel`'s switch from the parameters starting at p[0] (mu and sigma: that channel's
 * element, or the one value); gamma starts at its mode's initial value. */
void fdi_observer_switch_init(fdi_observer_switch *sw, const fdi_param_value *p, int channel);

/* FDI_OK when mu and sigma (parameters MODE + 2 and + 3) have one value or `channels`. */
fdi_status fdi_observer_switch_check(fdi_init_ctx *ctx, int mode_param, int channels);

/* Back to the state after init (gamma 0 when switched). */
void fdi_observer_switch_reset(fdi_observer_switch *sw);

/* The value fed back into the regressor for this scan. */
static inline double fdi_observer_feedback(const fdi_observer_switch *sw, double y_meas,
                                           double y_est) {
  if (sw->gamma == 0.0) return y_meas;
  if (sw->gamma == 1.0) return y_est; /* exactly: y + (yhat - y) can differ in the last bit */
  return y_meas + sw->gamma * (y_est - y_meas);
}

/* Updates the flag and gamma from residual r of quality q (`persist` usable residuals beyond
 * the limit in a row latch the flag, and gamma_f when switched; a usable RESET >= 0.5 releases
 * both; reset may be NULL when not connected) and writes RN, GAMMA and FLAG. While `settling` (a
 * regressor still filling from the assumed rest) the residual moves nothing. Call it after the
 * estimate and before feeding this scan's output back, so that the sample that shows the fault
 * already enters the regressor mostly as its estimate. */
void fdi_observer_switch_step(fdi_observer_switch *sw, double r, uint8_t q, int settling,
                              const fdi_signal *reset, fdi_signal *rn, fdi_signal *gamma,
                              fdi_signal *flag);

/* The GAMMA and FLAG outputs as they stand (a scan without an estimate). */
void fdi_observer_switch_hold(const fdi_observer_switch *sw, fdi_signal *gamma, fdi_signal *flag);

#endif
