/*
 * plant.diesel_air - mean-value model of the air path of a turbocharged diesel with a
 * fixed-geometry turbine, an EGR valve and a throttle valve actuator (TVA), after the model
 * structure of Wahlstrom and Eriksson (2011, Proc. IMechE D 225(7)) with the turbine vanes held
 * fixed and a throttle added between intercooler and intake manifold; sized for the 2.8 l
 * four-cylinder engine of seed 002. docs/plants.md gives every equation and each constant's
 * origin.
 *
 *   dp_ic/dt = R_a T_ic / V_ic (W_c - W_th)                 boost volume (compressor to throttle)
 *   dp_im/dt = R_a T_im / V_im (W_th + W_egr - W_ei)        intake manifold
 *   dp_em/dt = R_e T_em / V_em (W_ei + W_f - W_egr - W_t)   exhaust manifold
 *   dw_t/dt  = (eta_m P_t - P_c) / (J_t w_t)                turbocharger shaft
 *   dx_egr/dt = (u_egr - x_egr) / tau_egr,  dx_tva/dt = (u_tva - x_tva) / (tau_tva * TVA_LAG)
 *   dT_oil/dt = (T_oil,ss(W_f) - T_oil) / tau_oil           engine warm-up
 *
 * States are scaled so that they are all of order one: pressures in bar, the shaft speed in
 * 1e4 rad/s, actuator positions in %, the oil temperature in degC. The measured output of seed
 * 002 is the fresh-air mass flow W_AIR = W_c (the hot-film sensor upstream of the compressor).
 */
#include "fdi/plant.h"
#include "sim_types.h"

enum { X_PIC, X_PIM, X_PEM, X_WT, X_EGR, X_TVA, X_OIL, N_STATES };
enum { U_N, U_FUEL, U_EGR, U_TVA, U_TAMB, U_COMP, U_LAG, N_INPUTS };
enum {
  Y_AIR,
  Y_TIM,
  Y_OIL,
  Y_PIC,
  Y_PIM,
  Y_PEM,
  Y_NTC,
  Y_WEGR,
  Y_TEM,
  Y_EGRPOS,
  Y_TVAPOS,
  Y_WCYL,
  Y_WTURB,
  Y_WFUEL,
  N_OUTPUTS
};
enum {
  P_TAU_TVA = FDI_PLANT_N_COMMON,
  P_TAU_EGR,
  P_VD,
  P_VIC,
  P_VIM,
  P_VEM,
  P_ETA_VOL,
  P_C_WALL,
  P_ETA_EX,
  P_RC,
  P_PHI_MAX,
  P_PSI_MAX,
  P_ETA_C,
  P_EPS_IC,
  P_A_TH,
  P_A_EGR,
  P_A_T,
  P_K_T,
  P_ETA_T,
  P_J_T,
  P_TAU_OIL,
  P_OIL0,
  P_N0,
  P_FUEL0,
  P_EGR0,
  P_TVA0,
  P_TAMB0,
  P_FOUL_EFF
};

#define REAL_POS(nm, dflt, u, text)                                                                \
  {                                                                                                \
    .name = nm, .kind = FDI_PARAM_REAL, .def = dflt, .limits = FDI_HAS_MIN | FDI_MIN_OPEN,         \
    .min = 0.0, .unit = u, .description = text                                                     \
  }
#define REAL_FRAC(nm, dflt, text)                                                                  \
  {                                                                                                \
    .name = nm, .kind = FDI_PARAM_REAL, .def = dflt, .limits = FDI_HAS_MIN | FDI_HAS_MAX,          \
    .min = 0.0, .max = 1.0, .description = text                                                    \
  }

static const fdi_param_desc params[] = {
    FDI_PLANT_COMMON_PARAMS,
    [P_TAU_TVA] = REAL_POS("tau_tva", 0.2, "s", "throttle actuator time constant"),
    [P_TAU_EGR] = REAL_POS("tau_egr", 0.1, "s", "EGR valve actuator time constant"),
    [P_VD] = REAL_POS("V_d", 2.776e-3, "m3", "displacement (seed 002: 2776 cc)"),
    [P_VIC] = REAL_POS("V_ic", 6e-3, "m3", "volume from compressor to throttle (intercooler)"),
    [P_VIM] = REAL_POS("V_im", 3e-3, "m3", "intake manifold volume"),
    [P_VEM] = REAL_POS("V_em", 2e-3, "m3", "exhaust manifold volume"),
    [P_ETA_VOL] = REAL_FRAC("eta_vol", 0.88, "volumetric efficiency"),
    [P_C_WALL] = REAL_FRAC("c_wall", 0.1,
                           "fraction of the wall-to-charge temperature difference "
                           "taken up by the charge (oil temperature as wall)"),
    [P_ETA_EX] = REAL_FRAC("eta_ex", 0.33, "share of the fuel heat left in the exhaust gas"),
    [P_RC] = REAL_POS("R_c", 0.035, "m", "compressor blade tip radius"),
    [P_PHI_MAX] = REAL_POS("Phi_max", 0.038, "", "compressor flow parameter at zero head"),
    [P_PSI_MAX] = REAL_POS("Psi_max", 1.05, "", "compressor head parameter at zero flow"),
    [P_ETA_C] = REAL_FRAC("eta_c", 0.70, "compressor isentropic efficiency"),
    [P_EPS_IC] = REAL_FRAC("eps_ic", 0.80, "intercooler effectiveness"),
    [P_A_TH] = REAL_POS("A_th", 8e-4, "m2", "throttle area, fully open"),
    [P_A_EGR] = REAL_POS("A_egr", 1.5e-4, "m2", "EGR valve area, fully open"),
    [P_A_T] = REAL_POS("A_t", 2.2e-4, "m2", "turbine effective area (fixed geometry)"),
    [P_K_T] = REAL_POS("K_t", 1.5, "", "turbine flow exponent"),
    [P_ETA_T] = REAL_FRAC("eta_tm", 0.62, "turbine efficiency times mechanical efficiency"),
    [P_J_T] = REAL_POS("J_t", 5e-5, "kg m2", "turbocharger inertia"),
    [P_TAU_OIL] = REAL_POS("tau_oil", 600.0, "s", "oil warm-up time constant"),
    FDI_REAL_PARAM(P_OIL0, "T_oil0", 85.0, "initial oil temperature", .unit = "degC"),
    [P_N0] = REAL_POS("n0", 1500.0, "rpm", "engine speed of the initial equilibrium"),
    [P_FUEL0] = REAL_POS("fuel0", 20.0, "mg/stroke", "fuelling of the initial equilibrium"),
    FDI_REAL_PARAM(P_EGR0, "egr0", 30.0, "EGR command of the initial equilibrium",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0.0, .max = 100.0, .unit = "%"),
    FDI_REAL_PARAM(P_TVA0, "tva0", 100.0, "TVA command of the initial equilibrium",
                   .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 0.0, .max = 100.0, .unit = "%"),
    FDI_REAL_PARAM(P_TAMB0, "T_amb0", 20.0, "ambient temperature of the initial equilibrium",
                   .unit = "degC"),
    FDI_REAL_PARAM(P_FOUL_EFF, "fouling_eff", 1.0,
                   "efficiency loss per unit of flow-capacity loss (COMP_FLOW)",
                   .limits = FDI_HAS_MIN, .min = 0.0),
};

static const fdi_port_desc inputs[] = {
    [U_N] = {.name = "N", .unit = "rpm", .description = "engine speed"},
    [U_FUEL] = {.name = "FUEL", .unit = "mg/stroke", .description = "fuel per cylinder and cycle"},
    [U_EGR] = {.name = "EGR", .unit = "%", .description = "EGR valve command"},
    [U_TVA] = {.name = "TVA", .unit = "%", .description = "throttle valve command (100 = open)"},
    [U_TAMB] = {.name = "T_AMB",
                .unit = "degC",
                .optional = 1,
                .description = "ambient (intake air) temperature"},
    [U_COMP] = {.name = "COMP_FLOW",
                .optional = 1,
                .description = "compressor flow factor (1 = clean; fouling lowers it)"},
    [U_LAG] = {.name = "TVA_LAG",
               .optional = 1,
               .description = "factor on the TVA time constant (1 = healthy; wear raises it)"},
};
static const fdi_port_desc outputs[] = {
    [Y_AIR] = {.name = "W_AIR", .unit = "g/s", .description = "fresh-air mass flow (MAF)"},
    [Y_TIM] = {.name = "T_IM", .unit = "degC", .description = "intake manifold temperature"},
    [Y_OIL] = {.name = "T_OIL", .unit = "degC", .description = "engine oil temperature"},
    [Y_PIC] = {.name = "P_IC", .unit = "bar", .description = "boost pressure before the throttle"},
    [Y_PIM] = {.name = "P_IM", .unit = "bar", .description = "intake manifold pressure"},
    [Y_PEM] = {.name = "P_EM", .unit = "bar", .description = "exhaust manifold pressure"},
    [Y_NTC] = {.name = "N_TC", .unit = "krpm", .description = "turbocharger speed"},
    [Y_WEGR] = {.name = "W_EGR", .unit = "g/s", .description = "EGR mass flow"},
    [Y_TEM] = {.name = "T_EM", .unit = "degC", .description = "exhaust manifold temperature"},
    [Y_EGRPOS] = {.name = "EGR_POS", .unit = "%", .description = "EGR valve position"},
    [Y_TVAPOS] = {.name = "TVA_POS", .unit = "%", .description = "throttle position"},
    [Y_WCYL] = {.name = "W_CYL", .unit = "g/s", .description = "gas flow into the cylinders"},
    [Y_WTURB] = {.name = "W_TURB", .unit = "g/s", .description = "gas flow through the turbine"},
    [Y_WFUEL] = {.name = "W_FUEL", .unit = "g/s", .description = "fuel mass flow"},
};
static const char *const state_names[] = {"p_ic", "p_im", "p_em", "w_t", "x_egr", "x_tva", "T_oil"};
static const char *const state_units[] = {"bar", "bar", "bar", "1e4 rad/s", "%", "%", "degC"};

/* Gas properties (Heywood, Internal Combustion Engine Fundamentals, 1988, tables 4.x and
 * appendix D): air and burnt gas as ideal gases with constant specific heats. */
#define R_A     287.0
#define GAMMA_A 1.4
#define CP_A    1005.0
#define R_E     286.0
#define GAMMA_E 1.30
#define CP_E    1239.0 /* R_e gamma_e / (gamma_e - 1) */
#define Q_HV    42.9e6 /* lower heating value of diesel fuel, J/kg */
#define P_AMB   1.013e5
#define N_CYL   4.0
#define KELVIN  273.15
#define BAR     1e5
#define W_SCALE 1e4  /* state w_t in 1e4 rad/s */
#define W_MIN   0.02 /* floor on w_t (200 rad/s) in the maps */
#define PI_LIN  0.97
#define PI                                                                                         \
  3.14159265358979323846 /* orifice: linear in the pressure drop above this ratio (finite slope)   \
                          */

typedef struct {
  double tau_tva, tau_egr, Vd, Vic, Vim, Vem, eta_vol, c_wall, eta_ex, Rc, phi_max, psi_max, eta_c,
      eps_ic, A_th, A_egr, A_t, K_t, eta_tm, J_t, tau_oil, foul_eff;
} diesel_data;

/* Everything the right-hand side and the outputs need, from a state and an input. */
typedef struct {
  double T_amb, T_c, T_ic, T_im, T_em, W_c, W_th, W_egr, W_ei, W_f, W_t, P_c, P_t, T_oil_ss;
} diesel_flows;

/* Isentropic flow function of an orifice, Psi(Pi) with Pi = p_down / p_up in (0, 1]: choked
 * below the critical ratio, linearised to zero over the last 3 % so that its slope is finite. */
static double orifice_psi(double pr, double gamma) {
  double crit = pow(2.0 / (gamma + 1.0), gamma / (gamma - 1.0));
  if (pr < crit) pr = crit;
  double p = pr > PI_LIN ? PI_LIN : pr;
  double psi =
      sqrt(2.0 * gamma / (gamma - 1.0) * (pow(p, 2.0 / gamma) - pow(p, (gamma + 1.0) / gamma)));
  if (pr > PI_LIN) psi *= (1.0 - pr) / (1.0 - PI_LIN);
  return psi;
}

/* Mass flow through an orifice of area A from (p_up, T_up) to p_down, in kg/s (p in Pa). */
static double orifice_flow(double A, double p_up, double T_up, double p_down, double R,
                           double gamma) {
  return A * p_up / sqrt(R * T_up) * orifice_psi(p_down / p_up, gamma);
}

static double clamp(double v, double lo, double hi) { return v < lo ? lo : v > hi ? hi : v; }

/* Throttle area against its position: the projected area of a butterfly, 1 - cos, with a
 * small leak when closed. */
static double throttle_area(const diesel_data *d, double pos) {
  double a = 1.0 - cos(clamp(pos, 0.0, 100.0) / 100.0 * PI / 2.0);
  return d->A_th * (0.01 + 0.99 * a);
}

static void flows(const diesel_data *d, const double *x, const double *u, diesel_flows *f) {
  double p_ic = x[X_PIC] * BAR, p_im = x[X_PIM] * BAR, p_em = x[X_PEM] * BAR;
  double w = fmax(x[X_WT], W_MIN) * W_SCALE;
  double n = fmax(u[U_N], 0.0), fuel = fmax(u[U_FUEL], 0.0);
  f->T_amb = u[U_TAMB] + KELVIN;
  /* Compressor: ellipse-free parabolic speed line between the head parameter Psi and the flow
   * parameter Phi (Wahlstrom-Eriksson's Phi-Psi form). */
  double pic = fmax(p_ic / P_AMB, 1.0);
  double head = pow(pic, (GAMMA_A - 1.0) / GAMMA_A) - 1.0;
  double psi = 2.0 * CP_A * f->T_amb * head / (d->Rc * d->Rc * w * w);
  double phi = d->phi_max * fmax(0.0, 1.0 - (psi / d->psi_max) * (psi / d->psi_max));
  double k_flow = P_AMB * (4.0 / 3.0) * PI * d->Rc * d->Rc * d->Rc * w / (R_A * f->T_amb);
  /* Fouling (COMP_FLOW < 1) lowers the flow capacity and, by fouling_eff times as much, the
   * efficiency: with the flow alone the free-running turbo would spin up and hide it. */
  double cf = fmax(u[U_COMP], 0.0);
  double eta_c = d->eta_c * fmax(1.0 - d->foul_eff * (1.0 - cf), 0.05);
  f->W_c = phi * k_flow * cf;
  f->P_c = f->W_c * CP_A * f->T_amb * head / eta_c;
  f->T_c = f->T_amb * (1.0 + head / eta_c);
  f->T_ic = f->T_c - d->eps_ic * (f->T_c - f->T_amb);
  /* Throttle: compressible flow either way. */
  double A_th = throttle_area(d, x[X_TVA]);
  f->W_th = p_ic >= p_im ? orifice_flow(A_th, p_ic, f->T_ic, p_im, R_A, GAMMA_A)
                         : -orifice_flow(A_th, p_im, f->T_ic, p_ic, R_A, GAMMA_A);
  /* Cylinders: speed-density flow; the charge picks up part of the wall (oil) temperature. */
  double T_oil = x[X_OIL] + KELVIN;
  f->W_f = fuel * 1e-6 * N_CYL * n / 120.0;
  f->T_im = f->T_ic; /* isothermal intake manifold (cooled EGR) */
  double T_ch = f->T_im + d->c_wall * (T_oil - f->T_im);
  f->W_ei = d->eta_vol * p_im * n * d->Vd / (120.0 * R_A * T_ch);
  f->T_em = T_ch + d->eta_ex * Q_HV * f->W_f / (CP_E * (f->W_ei + f->W_f) + 1e-9);
  /* EGR valve: exhaust to intake only (no backflow of fresh air). */
  double A_egr = d->A_egr * clamp(x[X_EGR], 0.0, 100.0) / 100.0;
  f->W_egr = p_em > p_im ? orifice_flow(A_egr, p_em, f->T_em, p_im, R_E, GAMMA_E) : 0.0;
  /* Turbine: W-E's flow form sqrt(1 - Pi^K_t), fixed geometry; isentropic power. */
  double pit = p_em > P_AMB ? P_AMB / p_em : 1.0;
  f->W_t = d->A_t * p_em / sqrt(R_E * f->T_em) * sqrt(fmax(0.0, 1.0 - pow(pit, d->K_t)));
  f->P_t = d->eta_tm * f->W_t * CP_E * f->T_em * (1.0 - pow(pit, (GAMMA_E - 1.0) / GAMMA_E));
  f->T_oil_ss = 80.0 + 0.15e-3 * Q_HV * f->W_f; /* +0.15 K per kW of fuel power */
}

static int diesel_rhs(double t, const double *x, const double *u, double *dx, const void *data) {
  (void)t;
  const diesel_data *d = data;
  if (!(x[X_PIC] > 0.0 && x[X_PIM] > 0.0 && x[X_PEM] > 0.0)) return 1; /* retry smaller step */
  diesel_flows f;
  flows(d, x, u, &f);
  double w = fmax(x[X_WT], W_MIN) * W_SCALE;
  dx[X_PIC] = R_A * f.T_ic / d->Vic * (f.W_c - f.W_th) / BAR;
  dx[X_PIM] = R_A * f.T_im / d->Vim * (f.W_th + f.W_egr - f.W_ei) / BAR;
  dx[X_PEM] = R_E * f.T_em / d->Vem * (f.W_ei + f.W_f - f.W_egr - f.W_t) / BAR;
  dx[X_WT] = (f.P_t - f.P_c) / (d->J_t * w) / W_SCALE;
  dx[X_EGR] = (clamp(u[U_EGR], 0.0, 100.0) - x[X_EGR]) / d->tau_egr;
  dx[X_TVA] = (clamp(u[U_TVA], 0.0, 100.0) - x[X_TVA]) / (d->tau_tva * fmax(u[U_LAG], 1e-3));
  dx[X_OIL] = (f.T_oil_ss - x[X_OIL]) / d->tau_oil;
  return 0;
}

static void diesel_output(double t, const double *x, const double *u, double *y, const void *data) {
  (void)t;
  diesel_flows f;
  flows(data, x, u, &f);
  y[Y_AIR] = 1e3 * f.W_c;
  y[Y_TIM] = f.T_im - KELVIN;
  y[Y_OIL] = x[X_OIL];
  y[Y_PIC] = x[X_PIC];
  y[Y_PIM] = x[X_PIM];
  y[Y_PEM] = x[X_PEM];
  y[Y_NTC] = x[X_WT] * W_SCALE * 60.0 / (2.0 * PI) / 1e3;
  y[Y_WEGR] = 1e3 * f.W_egr;
  y[Y_TEM] = f.T_em - KELVIN;
  y[Y_EGRPOS] = x[X_EGR];
  y[Y_TVAPOS] = x[X_TVA];
  y[Y_WCYL] = 1e3 * f.W_ei;
  y[Y_WTURB] = 1e3 * f.W_t;
  y[Y_WFUEL] = 1e3 * f.W_f;
}

/* The initial state: the equilibrium at (n0, fuel0, egr0, tva0, T_amb0), found by integrating
 * the model at rest with a damped explicit scheme is fragile; Newton on the four gas states
 * with a finite-difference Jacobian converges in a few steps from a generous guess. */
static int equilibrium(const diesel_data *d, double *x, const double *u) {
  enum { NG = 4 };
  for (int it = 0; it < 100; it++) {
    double f0[N_STATES], J[NG][NG], r[NG];
    if (diesel_rhs(0.0, x, u, f0, d)) return -1;
    double norm = 0.0;
    for (int i = 0; i < NG; i++) norm = fmax(norm, fabs(f0[i]));
    if (norm < 1e-12) return 0;
    for (int j = 0; j < NG; j++) {
      double xs[N_STATES], f1[N_STATES], h = 1e-7 * fmax(fabs(x[j]), 1.0);
      for (int i = 0; i < N_STATES; i++) xs[i] = x[i];
      xs[j] += h;
      if (diesel_rhs(0.0, xs, u, f1, d)) return -1;
      for (int i = 0; i < NG; i++) J[i][j] = (f1[i] - f0[i]) / h;
    }
    for (int i = 0; i < NG; i++) r[i] = -f0[i];
    /* Gaussian elimination with partial pivoting on the 4 x 4 system. */
    for (int c = 0; c < NG; c++) {
      int piv = c;
      for (int i = c + 1; i < NG; i++)
        if (fabs(J[i][c]) > fabs(J[piv][c])) piv = i;
      if (fabs(J[piv][c]) < 1e-300) return -1;
      for (int j = 0; j < NG; j++) {
        double tmp = J[c][j];
        J[c][j] = J[piv][j];
        J[piv][j] = tmp;
      }
      double tmp = r[c];
      r[c] = r[piv];
      r[piv] = tmp;
      for (int i = c + 1; i < NG; i++) {
        double m = J[i][c] / J[c][c];
        for (int j = c; j < NG; j++) J[i][j] -= m * J[c][j];
        r[i] -= m * r[c];
      }
    }
    double dxs[NG];
    for (int i = NG - 1; i >= 0; i--) {
      double s = r[i];
      for (int j = i + 1; j < NG; j++) s -= J[i][j] * dxs[j];
      dxs[i] = s / J[i][i];
    }
    /* Damped: no state may move by more than a fifth of itself per iteration. */
    double lambda = 1.0;
    for (int i = 0; i < NG; i++)
      if (fabs(dxs[i]) > 0.2 * x[i]) lambda = fmin(lambda, 0.2 * x[i] / fabs(dxs[i]));
    for (int i = 0; i < NG; i++) x[i] += lambda * dxs[i];
  }
  return -1;
}

static fdi_status diesel_setup(void *data, double *x0, double *u0, fdi_init_ctx *ctx) {
  diesel_data *d = data;
  const fdi_param_value *p = ctx->params;
  *d = (diesel_data){.tau_tva = p[P_TAU_TVA].real,
                     .tau_egr = p[P_TAU_EGR].real,
                     .Vd = p[P_VD].real,
                     .Vic = p[P_VIC].real,
                     .Vim = p[P_VIM].real,
                     .Vem = p[P_VEM].real,
                     .eta_vol = p[P_ETA_VOL].real,
                     .c_wall = p[P_C_WALL].real,
                     .eta_ex = p[P_ETA_EX].real,
                     .Rc = p[P_RC].real,
                     .phi_max = p[P_PHI_MAX].real,
                     .psi_max = p[P_PSI_MAX].real,
                     .eta_c = p[P_ETA_C].real,
                     .eps_ic = p[P_EPS_IC].real,
                     .A_th = p[P_A_TH].real,
                     .A_egr = p[P_A_EGR].real,
                     .A_t = p[P_A_T].real,
                     .K_t = p[P_K_T].real,
                     .eta_tm = p[P_ETA_T].real,
                     .J_t = p[P_J_T].real,
                     .tau_oil = p[P_TAU_OIL].real,
                     .foul_eff = p[P_FOUL_EFF].real};
  u0[U_N] = p[P_N0].real;
  u0[U_FUEL] = p[P_FUEL0].real;
  u0[U_EGR] = p[P_EGR0].real;
  u0[U_TVA] = p[P_TVA0].real;
  u0[U_TAMB] = p[P_TAMB0].real;
  u0[U_COMP] = 1.0;
  u0[U_LAG] = 1.0;
  double guess[N_STATES] = {1.3, 1.3, 1.5, 1.0, u0[U_EGR], u0[U_TVA], p[P_OIL0].real};
  for (int i = 0; i < N_STATES; i++) x0[i] = guess[i];
  if (equilibrium(d, x0, u0))
    return fdi_param_error(ctx, P_N0,
                           "no equilibrium of the air path at n0 = %g rpm, fuel0 = %g mg, "
                           "egr0 = %g %%, tva0 = %g %%: check the sizes (A_t, Phi_max, Psi_max)",
                           u0[U_N], u0[U_FUEL], u0[U_EGR], u0[U_TVA]);
  return FDI_OK;
}

static const fdi_plant_model diesel_air = {
    .name = "diesel_air",
    .n_states = N_STATES,
    .state_names = state_names,
    .state_units = state_units,
    .n_inputs = N_INPUTS,
    .n_outputs = N_OUTPUTS,
    .data_size = sizeof(diesel_data),
    .setup = diesel_setup,
    .rhs = diesel_rhs,
    .output = diesel_output,
};

FDI_PLANT_TYPE(fdi_type_plant_diesel_air, "plant.diesel_air",
               "Turbocharged diesel air path (mean value): fixed turbine, EGR, throttle",
               diesel_air, inputs, outputs, params);
