/*
 * plant.three_tank - the three-tank benchmark (Amira DTS200 constants), tanks numbered along
 * the flow: pump 1 -> T1 -> T2 -> T3 -> outlet, pump 2 -> T3.
 *
 *   S dh1/dt = Q1 - q12
 *   S dh2/dt = q12 - q23
 *   S dh3/dt = Q2 + q23 - q3
 *   q12 = az12 Sn sgn(h1 - h2) sqrt(2 g |h1 - h2|)      (Torricelli, flow both ways)
 *   q23 = az23 Sn sgn(h2 - h3) sqrt(2 g |h2 - h3|)
 *   q3  = az3  Sn sqrt(2 g h3)
 *
 * Pumps saturate to [0, q_max]; a level cannot fall below 0 (its outflows vanish) nor rise above
 * h_max (the excess overflows and is counted). Three totalisers integrate the pumped, outlet and
 * overflow volumes, so the mass balance S (sum h - sum h0) = V_in - V_out - V_over can be
 * checked. With the default constants, (400, 300, 200) mm is held by Q1 = 35.0 ml/s and
 * Q2 = 31.8 ml/s.
 */
#include "fdi/plant.h"
#include "sim_types.h"

enum { X_H1, X_H2, X_H3, X_VIN, X_VOUT, X_VOVER, N_STATES };
enum { P_S = FDI_PLANT_N_COMMON, P_SN, P_AZ12, P_AZ23, P_AZ3, P_G, P_HMAX, P_QMAX, P_H0 };

static const double default_h0[] = {400.0, 300.0, 200.0};

#define COEFF(nm, text, value)                                                                     \
  {                                                                                                \
    .name = nm, .kind = FDI_PARAM_REAL, .def = value,                                              \
    .limits = FDI_HAS_MIN | FDI_HAS_MAX | FDI_MIN_OPEN, .min = 0.0, .max = 1.0,                    \
    .description = text                                                                            \
  }

static const fdi_param_desc params[] = {
    /* explicit Runge-Kutta: non-stiff, and its inputs change every sample (docs/plants.md) */
    FDI_PLANT_COMMON_PARAMS_WITH("erk"),
    FDI_REAL_PARAM(P_S, "section", 0.0154, "cross-section of each tank",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .unit = "m2"),
    FDI_REAL_PARAM(P_SN, "pipe_section", 5e-5, "section of the pipes",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .unit = "m2"),
    [P_AZ12] = COEFF("az12", "outflow coefficient T1 -> T2", 0.5),
    [P_AZ23] = COEFF("az23", "outflow coefficient T2 -> T3", 0.5),
    [P_AZ3] = COEFF("az3", "outflow coefficient T3 -> outlet", 0.675),
    FDI_REAL_PARAM(P_G, "g", 9.81, "gravity", .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .unit = "m/s2"),
    FDI_REAL_PARAM(P_HMAX, "h_max", 0.62, "tank height: the level overflows above it",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .unit = "m"),
    FDI_REAL_PARAM(P_QMAX, "q_max", 100.0, "pump capacity (pumps saturate to [0, q_max])",
                   .limits = FDI_HAS_MIN | FDI_MIN_OPEN, .unit = "ml/s"),
    [P_H0] = {.name = "h0",
              .kind = FDI_PARAM_REAL_ARRAY,
              .def_array = default_h0,
              .def_array_len = 3,
              .min_len = 3,
              .max_len = 3,
              .limits = FDI_HAS_MIN,
              .min = 0.0,
              .unit = "mm",
              .description = "initial levels h1, h2, h3"},
};

static const fdi_port_desc inputs[] = {
    {.name = "Q1", .unit = "ml/s", .description = "pump 1 flow command, into T1"},
    {.name = "Q2", .unit = "ml/s", .description = "pump 2 flow command, into T3"},
};
static const fdi_port_desc outputs[] = {
    {.name = "H1", .unit = "mm", .description = "level of T1"},
    {.name = "H2", .unit = "mm", .description = "level of T2"},
    {.name = "H3", .unit = "mm", .description = "level of T3"},
    {.name = "QOUT", .unit = "ml/s", .description = "outflow of T3"},
    {.name = "V_IN", .unit = "m3", .description = "pumped volume since t = 0"},
    {.name = "V_OUT", .unit = "m3", .description = "outlet volume since t = 0"},
    {.name = "V_OVER", .unit = "m3", .description = "overflowed volume since t = 0"},
};

static const char *const state_names[] = {"h1", "h2", "h3", "V_in", "V_out", "V_over"};
static const char *const state_units[] = {"m", "m", "m", "m3", "m3", "m3"};

typedef struct {
  double S, Sn, az12, az23, az3, g, hmax, qmax;
} tank_data;

static double clampd(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

/* Torricelli flow through an orifice of coefficient az driven by the level difference dh. */
static double orifice(const tank_data *d, double az, double dh) {
  double q = az * d->Sn * sqrt(2.0 * d->g * fabs(dh));
  return dh >= 0.0 ? q : -q;
}

static fdi_status tank_setup(void *data, double *x0, double *u0, fdi_init_ctx *ctx) {
  tank_data *d = data;
  const fdi_param_value *p = ctx->params;
  *d = (tank_data){.S = p[P_S].real,
                   .Sn = p[P_SN].real,
                   .az12 = p[P_AZ12].real,
                   .az23 = p[P_AZ23].real,
                   .az3 = p[P_AZ3].real,
                   .g = p[P_G].real,
                   .hmax = p[P_HMAX].real,
                   .qmax = p[P_QMAX].real};
  if (d->Sn >= d->S)
    return fdi_param_error(ctx, P_SN, "pipe_section (%g m2) must be smaller than section (%g m2)",
                           d->Sn, d->S);
  for (int i = 0; i < 3; i++) {
    x0[i] = 1e-3 * p[P_H0].array[i];
    if (x0[i] > d->hmax)
      return fdi_param_error(ctx, P_H0, "h0[%d] = %g mm is above h_max = %g m", i, p[P_H0].array[i],
                             d->hmax);
  }
  x0[X_VIN] = x0[X_VOUT] = x0[X_VOVER] = 0.0;
  /* The pump flows that hold h0, where pumps can hold it: Q1 = q12, Q2 = q3 - q23. */
  u0[0] = clampd(1e6 * orifice(d, d->az12, x0[0] - x0[1]), 0.0, d->qmax);
  u0[1] =
      clampd(1e6 * (orifice(d, d->az3, x0[2]) - orifice(d, d->az23, x0[1] - x0[2])), 0.0, d->qmax);
  return FDI_OK;
}

/* Its derivative with respect to dh; |dh| is floored so the Jacobian stays finite. */
static double orifice_slope(const tank_data *d, double az, double dh) {
  return az * d->Sn * sqrt(2.0 * d->g) / (2.0 * sqrt(fmax(fabs(dh), 1e-6)));
}

typedef struct {
  double in1, in2, q12, q23, q3, net[3];
  int held[3]; /* derivative clipped at a bound */
} tank_flows;

static void flows(const tank_data *d, const double *x, const double *u, tank_flows *f) {
  double h1 = fmax(x[X_H1], 0.0), h2 = fmax(x[X_H2], 0.0), h3 = fmax(x[X_H3], 0.0);
  f->in1 = 1e-6 * clampd(u[0], 0.0, d->qmax);
  f->in2 = 1e-6 * clampd(u[1], 0.0, d->qmax);
  f->q12 = orifice(d, d->az12, h1 - h2);
  f->q23 = orifice(d, d->az23, h2 - h3);
  f->q3 = orifice(d, d->az3, h3);
  f->net[0] = f->in1 - f->q12;
  f->net[1] = f->q12 - f->q23;
  f->net[2] = f->in2 + f->q23 - f->q3;
  for (int i = 0; i < 3; i++) {
    f->held[i] = (x[i] >= d->hmax && f->net[i] > 0.0) || (x[i] <= 0.0 && f->net[i] < 0.0);
  }
}

static int tank_rhs(double t, const double *x, const double *u, double *dx, const void *data) {
  (void)t;
  const tank_data *d = data;
  tank_flows f;
  flows(d, x, u, &f);
  double over = 0.0;
  for (int i = 0; i < 3; i++) {
    if (f.held[i] && f.net[i] > 0.0) over += f.net[i];
    dx[i] = f.held[i] ? 0.0 : f.net[i] / d->S;
  }
  dx[X_VIN] = f.in1 + f.in2;
  dx[X_VOUT] = f.q3;
  dx[X_VOVER] = over;
  return 0;
}

static int tank_jac(double t, const double *x, const double *u, double *J, const void *data) {
  (void)t;
  const tank_data *d = data;
  tank_flows f;
  flows(d, x, u, &f);
  double h1 = fmax(x[X_H1], 0.0), h2 = fmax(x[X_H2], 0.0), h3 = fmax(x[X_H3], 0.0);
  double a12 = orifice_slope(d, d->az12, h1 - h2), a23 = orifice_slope(d, d->az23, h2 - h3);
  double a3 = orifice_slope(d, d->az3, h3);
  for (int i = 0; i < N_STATES * N_STATES; i++) J[i] = 0.0;
  const double rows[3][3] = {{-a12, a12, 0.0}, {a12, -a12 - a23, a23}, {0.0, a23, -a23 - a3}};
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) J[i * N_STATES + j] = f.held[i] ? 0.0 : rows[i][j] / d->S;
  J[X_VOUT * N_STATES + X_H3] = a3;
  return 0;
}

/* df/du: a pump's flow (ml/s, within [0, qmax]) fills its tank at 1e-6 / S m/s per ml/s, and
 * counts into V_IN. */
static int tank_jac_u(double t, const double *x, const double *u, double *Bu, const void *data) {
  (void)t;
  const tank_data *d = data;
  tank_flows f;
  flows(d, x, u, &f);
  for (int i = 0; i < N_STATES * 2; i++) Bu[i] = 0.0;
  const int tank_of[2] = {X_H1, X_H3};
  for (int k = 0; k < 2; k++) {
    double on = u[k] > 0.0 && u[k] < d->qmax ? 1e-6 : 0.0; /* a clamped pump does not respond */
    Bu[tank_of[k] * 2 + k] = f.held[tank_of[k]] ? 0.0 : on / d->S;
    Bu[X_VIN * 2 + k] = on;
  }
  return 0;
}

/* dy/dx: levels in mm (1000 per m), the outflow Q3 in ml/s through the orifice's slope, the
 * totals as they are; no output depends on u directly. */
static int tank_output_jac(double t, const double *x, const double *u, double *Cx, double *Du,
                           const void *data) {
  (void)t, (void)u;
  const tank_data *d = data;
  for (int i = 0; i < 7 * N_STATES; i++) Cx[i] = 0.0;
  for (int i = 0; i < 7 * 2; i++) Du[i] = 0.0;
  for (int i = 0; i < 3; i++) Cx[i * N_STATES + i] = 1e3;
  Cx[3 * N_STATES + X_H3] = x[X_H3] > 0.0 ? 1e6 * orifice_slope(d, d->az3, x[X_H3]) : 0.0;
  Cx[4 * N_STATES + X_VIN] = Cx[5 * N_STATES + X_VOUT] = Cx[6 * N_STATES + X_VOVER] = 1.0;
  return 0;
}

static void tank_output(double t, const double *x, const double *u, double *y, const void *data) {
  (void)t, (void)u;
  const tank_data *d = data;
  for (int i = 0; i < 3; i++) y[i] = 1e3 * x[i];
  y[3] = 1e6 * orifice(d, d->az3, fmax(x[X_H3], 0.0));
  y[4] = x[X_VIN];
  y[5] = x[X_VOUT];
  y[6] = x[X_VOVER];
}

/* The switching surfaces: each level at h_max (it overflows from there) and at 0 (its outflows
 * stop), where the right-hand side changes form. They sit a nanometre beyond the bounds, where
 * the projection puts nothing: a level resting on a bound (projected onto it) is not a crossing
 * every step, only a step that overshoots it is (a tank near empty would chatter otherwise). */
static int tank_roots(double t, const double *x, const double *u, double *g, const void *data) {
  (void)t, (void)u;
  const tank_data *d = data;
  for (int i = 0; i < 3; i++) g[2 * i] = x[i] - d->hmax - 1e-9, g[2 * i + 1] = x[i] + 1e-9;
  return 0;
}

static int tank_project(double *x, const void *data) {
  const tank_data *d = data;
  int moved = 0;
  for (int i = 0; i < 3; i++) {
    double c = clampd(x[i], 0.0, d->hmax);
    moved |= c != x[i];
    x[i] = c;
  }
  return moved;
}

static const fdi_plant_model three_tank = {
    .name = "three_tank",
    .n_states = N_STATES,
    .n_dynamic = 3,
    .state_names = state_names,
    .state_units = state_units,
    .n_inputs = FDI_COUNT(inputs),
    .n_outputs = FDI_COUNT(outputs),
    .data_size = sizeof(tank_data),
    .setup = tank_setup,
    .rhs = tank_rhs,
    .jac = tank_jac,
    .output = tank_output,
    .project = tank_project,
    .jac_u = tank_jac_u,
    .output_jac = tank_output_jac,
    .n_roots = 6,
    .roots = tank_roots,
};

FDI_PLANT_TYPE(fdi_type_plant_three_tank, "plant.three_tank",
               "Three-tank benchmark (DTS200): levels in mm from two pump flows", three_tank,
               inputs, outputs, params);
