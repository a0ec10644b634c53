/*
 * builtin.h - the block types that ship with the library. Each lives in its own module here;
 * fdi_builtin_types[] is the explicit list the registry starts from.
 */
#ifndef FDI_BLOCKS_BUILTIN_H
#define FDI_BLOCKS_BUILTIN_H

#include "fdi/block.h"

extern const fdi_block_type fdi_type_constant;
extern const fdi_block_type fdi_type_input;
/* Whether the input block refuses value v for element elem (not finite, or outside lo/hi). */
int fdi_input_refuses(const fdi_param_value *p, int elem, double v);
extern const fdi_block_type fdi_type_gain;
extern const fdi_block_type fdi_type_sum;
extern const fdi_block_type fdi_type_product;
extern const fdi_block_type fdi_type_limit;
extern const fdi_block_type fdi_type_lag;
extern const fdi_block_type fdi_type_delay;
extern const fdi_block_type fdi_type_moving_average;
extern const fdi_block_type fdi_type_source_step;
extern const fdi_block_type fdi_type_source_ramp;
extern const fdi_block_type fdi_type_source_sine;
extern const fdi_block_type fdi_type_source_profile;
extern const fdi_block_type fdi_type_fault_bias;
extern const fdi_block_type fdi_type_fault_gain;
extern const fdi_block_type fdi_type_fault_drift;
extern const fdi_block_type fdi_type_fault_ramp_rel;
extern const fdi_block_type fdi_type_fault_stuck;
extern const fdi_block_type fdi_type_fault_noise;
extern const fdi_block_type fdi_type_lq_servo;
extern const fdi_block_type fdi_type_pfc;
extern const fdi_block_type fdi_type_pid;
extern const fdi_block_type fdi_type_lead_lag;
extern const fdi_block_type fdi_type_dead_time;
extern const fdi_block_type fdi_type_rate_limit;
extern const fdi_block_type fdi_type_ramp_sp;
extern const fdi_block_type fdi_type_deadband;
extern const fdi_block_type fdi_type_integrator;
extern const fdi_block_type fdi_type_characteriser;
extern const fdi_block_type fdi_type_split_range;
extern const fdi_block_type fdi_type_scale;
extern const fdi_block_type fdi_type_abs;
extern const fdi_block_type fdi_type_min;
extern const fdi_block_type fdi_type_max;
extern const fdi_block_type fdi_type_div;
extern const fdi_block_type fdi_type_sqrt;
extern const fdi_block_type fdi_type_calc;
extern const fdi_block_type fdi_type_parity;
extern const fdi_block_type fdi_type_kalman;
extern const fdi_block_type fdi_type_uio;
extern const fdi_block_type fdi_type_parity_space;
extern const fdi_block_type fdi_type_threshold;
extern const fdi_block_type fdi_type_signature;
extern const fdi_block_type fdi_type_diagnosis;
extern const fdi_block_type fdi_type_glr;
extern const fdi_block_type fdi_type_select;
extern const fdi_block_type fdi_type_voter;
extern const fdi_block_type fdi_type_symptom_tree;
extern const fdi_block_type fdi_type_alarm;
extern const fdi_block_type fdi_type_limit_alarm;
extern const fdi_block_type fdi_type_and;
extern const fdi_block_type fdi_type_or;
extern const fdi_block_type fdi_type_xor;
extern const fdi_block_type fdi_type_not;
extern const fdi_block_type fdi_type_ton;
extern const fdi_block_type fdi_type_tof;
extern const fdi_block_type fdi_type_tp;
extern const fdi_block_type fdi_type_r_trig;
extern const fdi_block_type fdi_type_f_trig;
extern const fdi_block_type fdi_type_sr;
extern const fdi_block_type fdi_type_rs;
extern const fdi_block_type fdi_type_ctu;
extern const fdi_block_type fdi_type_ctd;
extern const fdi_block_type fdi_type_ctud;
extern const fdi_block_type fdi_type_gt;
extern const fdi_block_type fdi_type_ge;
extern const fdi_block_type fdi_type_lt;
extern const fdi_block_type fdi_type_le;
extern const fdi_block_type fdi_type_eq;
extern const fdi_block_type fdi_type_ne;
extern const fdi_block_type fdi_type_rls;
extern const fdi_block_type fdi_type_ts;
extern const fdi_block_type fdi_type_frm;
extern const fdi_block_type fdi_type_param_estimate;
extern const fdi_block_type fdi_type_static_limits;

/* Solves R x = r (R symmetric positive definite, n x n, row-major) by Cholesky, L an n x n work
 * array; 0 on success, -1 when R is not (numerically) positive definite. No allocation. */
int fdi_cholesky_solve(const double *R, const double *r, double *x, int n, double *L);

/* A matrix parameter (rows x cols, row-major) into dst; the empty one (one 0) gives zeros when
 * may_be_empty. Else the error names the parameter and the shape ("n x m"). */
fdi_status fdi_take_matrix(fdi_init_ctx *ctx, int param, double *dst, int rows, int cols,
                           int may_be_empty, const char *shape);

/* A fault decision confirmed over time (the signature and glr blocks): a raw decision `fault`
 * (0 none) stands once it has been the same for `confirm` s; until then -3 while nothing was
 * confirmed yet, else the last confirmed one. The state is kept in c (zero it to start). */
typedef struct {
  double pattern, since, named;
} fdi_confirmation;
double fdi_confirm(fdi_confirmation *c, double fault, double confirm, double t, double dt);

/* A covariance parameter (n <= FDI_LINALG_MAX): full (n x n, symmetric), diagonal (n values) or
 * one value times I; positive definite when strict, else semidefinite. The error names it. */
fdi_status fdi_take_covariance(fdi_init_ctx *ctx, int param, double *dst, int n, int strict);

/* The descriptor of a matrix parameter, row-major, with a one-element default (fdi_zero_default:
 * one 0); its length is checked at init (fdi_take_matrix). */
#define FDI_MATRIX_PARAM(id, nm, def, text)                                                        \
  [id] = {.name = nm,                                                                              \
          .kind = FDI_PARAM_REAL_ARRAY,                                                            \
          .def_array = def,                                                                        \
          .def_array_len = 1,                                                                      \
          .min_len = 1,                                                                            \
          .description = text}
extern const double fdi_zero_default[1];

extern const fdi_block_type *const fdi_builtin_types[];
extern const int fdi_builtin_count;

#endif
