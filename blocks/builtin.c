/* builtin.c - the explicit list of built-in block types (no registration by constructors). */
#include "builtin.h"

const fdi_block_type *const fdi_builtin_types[] = {
    /* signals and arithmetic */
    &fdi_type_constant,
    &fdi_type_input,
    &fdi_type_gain,
    &fdi_type_sum,
    &fdi_type_product,
    &fdi_type_limit,
    &fdi_type_lag,
    &fdi_type_delay,
    &fdi_type_moving_average,
    &fdi_type_lead_lag,
    &fdi_type_dead_time,
    &fdi_type_rate_limit,
    &fdi_type_ramp_sp,
    &fdi_type_deadband,
    &fdi_type_integrator,
    &fdi_type_characteriser,
    &fdi_type_split_range,
    &fdi_type_scale,
    &fdi_type_abs,
    &fdi_type_min,
    &fdi_type_max,
    &fdi_type_div,
    &fdi_type_sqrt,
    /* sources */
    &fdi_type_source_step,
    &fdi_type_source_ramp,
    &fdi_type_source_sine,
    &fdi_type_source_profile,
    /* fault injection */
    &fdi_type_fault_bias,
    &fdi_type_fault_gain,
    &fdi_type_fault_drift,
    &fdi_type_fault_ramp_rel,
    &fdi_type_fault_stuck,
    &fdi_type_fault_noise,
    /* control */
    &fdi_type_lq_servo,
    &fdi_type_pfc,
    &fdi_type_pid,
    /* identification */
    &fdi_type_rls,
    &fdi_type_ts,
    &fdi_type_frm,
    &fdi_type_param_estimate,
    &fdi_type_static_limits,
    /* residual generation and evaluation, isolation, alarms */
    &fdi_type_parity,
    &fdi_type_parity_space,
    &fdi_type_threshold,
    &fdi_type_signature,
    &fdi_type_symptom_tree,
    &fdi_type_alarm,
};

const int fdi_builtin_count = FDI_COUNT(fdi_builtin_types);
