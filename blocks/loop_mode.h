/*
 * loop_mode.h - what the controllers (pfc, pid) share as a DCS operator sees them: the modes
 * MAN / AUTO / CAS with IMAN while a slave does not follow, the setpoint in use, the output
 * limits and rate, and the parameters and ports that configure them. One implementation, so
 * that every controller changes mode, sheds and tracks alike (docs/engine.md, "Controller modes").
 *
 *   MAN   OUT = MAN_OUT (held when unwired), clamped; with pv_tracking the local SP follows PV,
 *         else the SP in use is the one AUTO will take (the SP input, else the local `sp`)
 *   AUTO  SP from the SP input (else the local `sp`)
 *   CAS   SP from CAS_SP, which the local SP tracks; a BAD or unwired CAS_SP sheds to AUTO on
 *         the last remote SP (MODE_OUT 1, SP_USED UNCERTAIN) and returns when it is good again
 *   IMAN  shown while BKCAL_IN is UNCERTAIN (the slave is not in CAS): OUT tracks BKCAL_IN
 * A bad PV drops to MAN when bad_pv = manual (else the controller holds OUT, UNCERTAIN).
 * A PV outside [pv_lo, pv_hi] (the transmitter's engineering range) is a bad PV: a finite glitch
 * (a 1e308 from a broken link) reaches neither the law nor the integral. A setpoint (SP, CAS_SP)
 * outside [sp_lo, sp_hi] (default: the PV range) is not taken: the last good one is kept. A
 * BKCAL_IN more than one output span outside the output limits is implausible and not taken.
 */
#ifndef FDI_BLOCKS_LOOP_MODE_H
#define FDI_BLOCKS_LOOP_MODE_H

#include "fdi/block.h"

enum { FDI_LOOP_MAN, FDI_LOOP_AUTO, FDI_LOOP_CAS, FDI_LOOP_IMAN };

extern const char *const fdi_loop_modes[];  /* "man", "auto", "cas" */
extern const char *const fdi_loop_bad_pv[]; /* "hold", "manual" */

/* Parameter descriptors every controller has (designated initialisers of its params[]). */
#define FDI_LOOP_PARAM_MODE                                                                        \
  {                                                                                                \
    .name = "mode", .kind = FDI_PARAM_ENUM, .def_str = "auto", .enum_values = fdi_loop_modes,      \
    .description = "mode when the MODE input is unwired: man, auto, cas",                          \
    .tunable = FDI_TUNE_OPERATOR                                                                   \
  }
#define FDI_LOOP_PARAM_SP                                                                          \
  {                                                                                                \
    .name = "sp", .kind = FDI_PARAM_REAL, .def = 0.0,                                              \
    .description = "local setpoint when the SP input is unwired", .tunable = FDI_TUNE_OPERATOR     \
  }
#define FDI_LOOP_PARAM_MAN_OUT                                                                     \
  {                                                                                                \
    .name = "man_out", .kind = FDI_PARAM_REAL, .def = 0.0,                                         \
    .description = "MAN: the operator's output when MAN_OUT is unwired, written while running "    \
                   "(until then OUT holds where MAN found it)",                                    \
    .tunable = FDI_TUNE_OPERATOR                                                                   \
  }
#define FDI_LOOP_PARAM_PV_TRACKING                                                                 \
  {                                                                                                \
    .name = "pv_tracking", .kind = FDI_PARAM_BOOL, .def = 1,                                       \
    .description = "in MAN the local setpoint follows PV (bumpless return to AUTO)"                \
  }
#define FDI_LOOP_PARAM_BAD_PV                                                                      \
  {                                                                                                \
    .name = "bad_pv", .kind = FDI_PARAM_ENUM, .def_str = "hold", .enum_values = fdi_loop_bad_pv,   \
    .description = "on a BAD PV: hold OUT, or switch to MAN"                                       \
  }

#define FDI_LOOP_PARAM_PV_LO                                                                       \
  {                                                                                                \
    .name = "pv_lo", .kind = FDI_PARAM_REAL, .def = -INFINITY,                                     \
    .description = "PV engineering range, low end: a PV below it is BAD for the law"               \
  }
#define FDI_LOOP_PARAM_PV_HI                                                                       \
  {                                                                                                \
    .name = "pv_hi", .kind = FDI_PARAM_REAL, .def = INFINITY,                                      \
    .description = "PV engineering range, high end: a PV above it is BAD for the law"              \
  }
#define FDI_LOOP_PARAM_SP_LO                                                                       \
  {                                                                                                \
    .name = "sp_lo", .kind = FDI_PARAM_REAL, .def = -INFINITY,                                     \
    .description = "lowest setpoint taken (SP, CAS_SP; default pv_lo): beyond, the last is kept"   \
  }
#define FDI_LOOP_PARAM_SP_HI                                                                       \
  {                                                                                                \
    .name = "sp_hi", .kind = FDI_PARAM_REAL, .def = INFINITY,                                      \
    .description = "highest setpoint taken (SP, CAS_SP; default pv_hi): beyond, the last is kept"  \
  }

/* Input and output ports every controller has. */
#define FDI_LOOP_IN_SP                                                                             \
  { .name = "SP", .optional = 1, .description = "local setpoint (else parameter sp)" }
#define FDI_LOOP_IN_CAS                                                                            \
  { .name = "CAS_SP", .optional = 1, .description = "remote setpoint, used in CAS" }
#define FDI_LOOP_IN_MODE                                                                           \
  { .name = "MODE", .optional = 1, .description = "0 MAN, 1 AUTO, 2 CAS" }
#define FDI_LOOP_IN_MAN                                                                            \
  { .name = "MAN_OUT", .optional = 1, .description = "operator output in MAN" }
#define FDI_LOOP_OUT_SP                                                                            \
  { .name = "SP_USED", .description = "setpoint in use" }
#define FDI_LOOP_OUT_MODE                                                                          \
  {                                                                                                \
    .name = "MODE_OUT",                                                                            \
    .description = "mode in force: 0 MAN, 1 AUTO, 2 CAS, 3 IMAN (tracking its slave)"              \
  }

typedef struct {
  int mode_param, mode, pv_tracking, bad_manual;
  double sp_local, out_min, out_max, rate; /* rate: most OUT may move in one scan (0: none) */
  double pv_lo, pv_hi, sp_lo, sp_hi;       /* engineering ranges (+-inf: none) */
  double sp_last;                          /* the last setpoint taken from SP */
  double man_value;                        /* a manual output written in this MAN spell */
  int man_written;
  int shed, iman; /* this scan's: CAS shed to AUTO, tracking a slave */
} fdi_loop;

/* From the shared parameters' values; rate_per_s is converted with the task period dt. */
void fdi_loop_init(fdi_loop *l, long mode, long pv_tracking, long bad_pv, double sp, double out_min,
                   double out_max, double rate_per_s, double dt);
/* The engineering ranges from the parameters pv_lo, pv_hi, sp_lo, sp_hi, which a controller
 * lists in that order from index first (sp_lo, sp_hi infinite: the PV's); FDI_OK, or the
 * parameter error naming what is wrong. */
fdi_status fdi_loop_init_ranges(fdi_loop *l, fdi_init_ctx *ctx, int first);
/* Whether pv is usable and inside the PV range (outside it, the controller holds as for a BAD
 * PV: OUT is then UNCERTAIN, the status a glitch leaves). */
int fdi_loop_pv_ok(const fdi_loop *l, const fdi_signal *pv);
/* Whether a BKCAL_IN is usable and plausible: within one output span of the output limits. */
int fdi_loop_bkcal_ok(const fdi_loop *l, const fdi_signal *bkcal);
/* Back to the configured mode (a block's reset). */
void fdi_loop_reset(fdi_loop *l);
/* The scan's mode: the MODE input when wired and good (0..2; anything else is ignored, a wild
 * value never converted to int), MAN on a bad PV with bad_pv = manual; whether a slave does not
 * follow (IMAN: BKCAL_IN wired, usable and UNCERTAIN, not in MAN); and the setpoint in use: CAS,
 * shed, AUTO or local, and in MAN or IMAN with pv_tracking the PV (which the local SP takes).
 * mode, sp, cas, bkcal: NULL when unwired; pv_ok: whether pv is usable. */
double fdi_loop_begin(fdi_loop *l, const fdi_signal *mode, const fdi_signal *sp,
                      const fdi_signal *cas, const fdi_signal *bkcal, const fdi_signal *pv,
                      int pv_ok);
/* The number of an output span that a law's one-scan demand may not exceed: beyond it the
 * inputs that made it are implausible (a finite glitch), and the scan holds OUT instead. */
#define FDI_LOOP_PLAUSIBLE_SPANS 100.0
/* OUT clamped to [out_min, out_max]; fdi_loop_limit also to the rate from prev. */
double fdi_loop_clamp(const fdi_loop *l, double out);
double fdi_loop_limit(const fdi_loop *l, double prev, double out);
/* MAN: the operator's output (man NULL or unusable: prev held), clamped. */
double fdi_loop_manual(const fdi_loop *l, const fdi_signal *man, double prev);
/* MODE_OUT's value, and BKCAL_OUT's quality: GOOD in CAS (not shed), else UNCERTAIN ("I do not
 * follow your OUT": the master's IMAN). */
double fdi_loop_mode_out(const fdi_loop *l);
/* A write while running (a block's retune): the limits, rate and ranges of `fresh` (the loop as
 * init sets it up from the new parameters); the local setpoint only when it is the one written
 * (else it keeps what it has tracked), the mode when it is (from the next scan; the block's own
 * rules make the change bumpless). */
void fdi_loop_retune(fdi_loop *l, const fdi_loop *fresh, int sp_written, int mode_written);
/* The manual output written while running (parameter man_out): taken in MAN when MAN_OUT is
 * unwired, until the loop leaves MAN; refused (FDI_ERR_PARAM, with the reason) in another
 * mode. */
fdi_status fdi_loop_write_manual(fdi_loop *l, fdi_init_ctx *ctx, int param);
uint8_t fdi_loop_bkcal_quality(const fdi_loop *l);

#endif
