/*
 * plant.jacket_reactor - the cooling loop of a batch reactor (seed 003, eq. 22): the valve sets
 * the cooling-water flow into the jacket, the jacket cools the reactor, and a temperature sensor
 * in the liquid reads it through a lag that grows as product fouls it:
 *
 *   T1 dxj/dt = K (v - v0) - xj          jacket, deviation from its operating temperature
 *   T2 dxr/dt = xj - xr                  reactor, deviation from T_op
 *   tau(f) dTm/dt = (T_op + xr) - Tm     sensor, tau(f) = tau_sensor + fouling_lag * f
 *
 * so T_REACTOR(s) / V(s) = K / ((T1 s + 1)(T2 s + 1)), with the common `dead_time` in front,
 * and the sensor adds a third lag whose time constant drifts with the FOULING input (a
 * dimensionless deposit thickness: wire a ramp, or a step per batch). The valve saturates to
 * [0, 100] %.
 *
 * The closed reactor's head-space pressure is the contents' vapour pressure at the true
 * temperature over an inert blanket (figure 5's temperature-pressure relation),
 *
 *   PRESSURE = p_inert + 10^(A - B / (C + T_reactor))      (Antoine: bar, degC)
 *
 * water's constants by default (1-100 degC: 0.4727 bar at 80 degC, the steam tables' 0.4739).
 */
#include "fdi/plant.h"
#include "sim_types.h"

enum { X_J, X_R, X_M, N_STATES };
enum {
  P_K = FDI_PLANT_N_COMMON,
  P_T1,
  P_T2,
  P_V0,
  P_TOP,
  P_TJOP,
  P_TAU,
  P_FOUL,
  P_ANT_A,
  P_ANT_B,
  P_ANT_C,
  P_INERT
};

static const fdi_param_desc params[] = {
    FDI_PLANT_COMMON_PARAMS,
    FDI_REAL_PARAM(P_K, "K", -0.5,
                   "gain from valve opening to reactor temperature (cooling: negative)",
                   .unit = "K/%"),
    FDI_REAL_PARAM(P_T1, "T1", 120.0, "jacket time constant", .limits = FDI_HAS_MIN | FDI_MIN_OPEN,
                   .unit = "s"),
    FDI_REAL_PARAM(P_T2, "T2", 900.0, "reactor time constant", .limits = FDI_HAS_MIN | FDI_MIN_OPEN,
                   .unit = "s"),
    FDI_REAL_PARAM(P_V0, "v0", 40.0, "valve opening at the operating point",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0.0, .max = 100.0, .unit = "%"),
    FDI_REAL_PARAM(P_TOP, "T_op", 80.0,
                   "reactor temperature at the operating point (initial state)", .unit = "degC"),
    FDI_REAL_PARAM(P_TJOP, "Tj_op", 60.0, "jacket temperature at the operating point",
                   .unit = "degC"),
    FDI_REAL_PARAM(P_TAU, "tau_sensor", 10.0, "lag of a clean sensor",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .unit = "s"),
    FDI_REAL_PARAM(P_FOUL, "fouling_lag", 30.0, "extra sensor lag per unit of FOULING",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "s"),
    /* water: log10(p / mmHg) = 8.07131 - 1730.63 / (233.426 + T), here in bar */
    FDI_REAL_PARAM(P_ANT_A, "antoine_A", 5.19621,
                   "Antoine A of the contents: log10(p_vap / bar) = A - B / (C + T / degC)"),
    FDI_REAL_PARAM(P_ANT_B, "antoine_B", 1730.63, "Antoine B", .unit = "degC"),
    FDI_REAL_PARAM(P_ANT_C, "antoine_C", 233.426, "Antoine C", .unit = "degC"),
    FDI_REAL_PARAM(P_INERT, "p_inert", 1.0, "inert gas blanket's partial pressure",
                   .limits = FDI_HAS_MIN, .min = 0.0, .unit = "bar"),
};

static const fdi_port_desc inputs[] = {
    {.name = "VALVE", .unit = "%", .description = "cooling valve opening"},
    {.name = "FOULING", .optional = 1, .description = "sensor deposit thickness (0 = clean)"},
};
static const fdi_port_desc outputs[] = {
    {.name = "T_MEAS", .unit = "degC", .description = "reactor temperature as the sensor reads it"},
    {.name = "T_REACTOR", .unit = "degC", .description = "true reactor temperature"},
    {.name = "T_JACKET", .unit = "degC", .description = "jacket temperature"},
    {.name = "TAU", .unit = "s", .description = "current sensor lag"},
    {.name = "PRESSURE",
     .unit = "bar",
     .description = "head-space pressure: p_inert plus the vapour pressure at T_REACTOR"},
};
static const char *const state_names[] = {"x_jacket", "x_reactor", "T_meas"};
static const char *const state_units[] = {"K", "K", "degC"};

typedef struct {
  double K, T1, T2, v0, T_op, Tj_op, tau, foul, A, B, C, inert;
} reactor_data;

static fdi_status reactor_setup(void *data, double *x0, double *u0, fdi_init_ctx *ctx) {
  reactor_data *d = data;
  const fdi_param_value *p = ctx->params;
  *d = (reactor_data){.K = p[P_K].real,
                      .T1 = p[P_T1].real,
                      .T2 = p[P_T2].real,
                      .v0 = p[P_V0].real,
                      .T_op = p[P_TOP].real,
                      .Tj_op = p[P_TJOP].real,
                      .tau = p[P_TAU].real,
                      .foul = p[P_FOUL].real,
                      .A = p[P_ANT_A].real,
                      .B = p[P_ANT_B].real,
                      .C = p[P_ANT_C].real,
                      .inert = p[P_INERT].real};
  if (!(d->C + d->T_op > 0.0))
    return fdi_param_error(ctx, P_ANT_C, "is %g; C + T_op must be > 0 (%g)", d->C, d->C + d->T_op);
  x0[X_J] = x0[X_R] = 0.0;
  x0[X_M] = d->T_op;
  u0[0] = d->v0; /* at rest at the operating point; FOULING defaults to 0 (clean) */
  return FDI_OK;
}

static double sensor_lag(const reactor_data *d, double fouling) {
  return d->tau + d->foul * fmax(fouling, 0.0);
}

static int reactor_rhs(double t, const double *x, const double *u, double *dx, const void *data) {
  (void)t;
  const reactor_data *d = data;
  double v = fmin(fmax(u[0], 0.0), 100.0);
  dx[X_J] = (d->K * (v - d->v0) - x[X_J]) / d->T1;
  dx[X_R] = (x[X_J] - x[X_R]) / d->T2;
  dx[X_M] = (d->T_op + x[X_R] - x[X_M]) / sensor_lag(d, u[1]);
  return 0;
}

static int reactor_jac(double t, const double *x, const double *u, double *J, const void *data) {
  (void)t, (void)x;
  const reactor_data *d = data;
  double tau = sensor_lag(d, u[1]);
  const double j[N_STATES * N_STATES] = {-1.0 / d->T1, 0.0,          0.0, //
                                         1.0 / d->T2,  -1.0 / d->T2, 0.0, //
                                         0.0,          1.0 / tau,    -1.0 / tau};
  for (int i = 0; i < N_STATES * N_STATES; i++) J[i] = j[i];
  return 0;
}

static void reactor_output(double t, const double *x, const double *u, double *y,
                           const void *data) {
  (void)t;
  const reactor_data *d = data;
  y[0] = x[X_M];
  y[1] = d->T_op + x[X_R];
  y[2] = d->Tj_op + x[X_J];
  y[3] = sensor_lag(d, u[1]);
  double T = d->T_op + x[X_R];
  /* below -C the Antoine form has no meaning: no vapour pressure */
  y[4] = d->inert + (T + d->C > 0.0 ? pow(10.0, d->A - d->B / (d->C + T)) : 0.0);
}

static const fdi_plant_model jacket_reactor = {
    .name = "jacket_reactor",
    .n_states = N_STATES,
    .state_names = state_names,
    .state_units = state_units,
    .n_inputs = FDI_COUNT(inputs),
    .n_outputs = FDI_COUNT(outputs),
    .data_size = sizeof(reactor_data),
    .setup = reactor_setup,
    .rhs = reactor_rhs,
    .jac = reactor_jac,
    .output = reactor_output,
};

FDI_PLANT_TYPE(fdi_type_plant_jacket_reactor, "plant.jacket_reactor",
               "Jacketed batch reactor cooling loop, with a fouling temperature sensor",
               jacket_reactor, inputs, outputs, params);
