/*
 * fdi/block.h - the block API: what a function block type declares and what the engine hands it.
 *
 * A block type is data (fdi_block_type): its ports, its parameters and four entry points.
 * The engine owns all memory. At load it allocates `state_size` bytes (plus `extra_size()` for
 * blocks whose memory depends on parameters), validates parameter kinds and ranges, then calls
 * init, which checks what the descriptors cannot express and names the parameter at fault.
 *
 * Cyclic execution, once per task scan (IEC 61131-3 style):
 *   1. the engine copies each connected input from its source output (copy-in),
 *   2. step() computes the outputs from the inputs and the state,
 *   3. for types with update() (no direct feedthrough, e.g. the unit delay and plants), the
 *      engine copies their inputs again after every block of the task has stepped and calls
 *      update(); such blocks may close a loop.
 *
 * step() and update() never allocate, block, print or fail: trouble is reported through the
 * quality of the outputs, and, for a fault that must stop the run (a plant's solver failure),
 * through io->fault.
 *
 * This header depends on the C standard library only, so a block ports to a controller, and it
 * is self-contained: a plugin built against it needs no symbol from the fdi library.
 */
#ifndef FDI_BLOCK_H
#define FDI_BLOCK_H

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ABI version of this header; plugins are refused when theirs differs. 5: fdi_block_type has
 * the capability tables (alarm_board, host_input, plant); 6: and snapshot. */
#define FDI_ABI_VERSION 6u

/* Status codes: success is 0, errors negative. One list gives the enum and the strings. */
#define FDI_STATUS_LIST(X)                                                                         \
  X(FDI_OK, 0, "ok")                                                                               \
  X(FDI_ERR_PARAM, -1, "invalid parameter")                                                        \
  X(FDI_ERR_CONFIG, -2, "invalid configuration")                                                   \
  X(FDI_ERR_NOMEM, -3, "out of memory")                                                            \
  X(FDI_ERR_PLUGIN, -4, "plugin error")                                                            \
  X(FDI_ERR_NOT_FOUND, -5, "not found")                                                            \
  X(FDI_ERR_IO, -6, "input/output error")                                                          \
  X(FDI_ERR_ARG, -7, "invalid argument")                                                           \
  X(FDI_ERR_RUNTIME, -8, "block fault during a scan")

typedef enum {
#define FDI_STATUS_ENUM(name, value, text) name = value,
  FDI_STATUS_LIST(FDI_STATUS_ENUM)
#undef FDI_STATUS_ENUM
} fdi_status;

/* Signal quality, as in DCS and EPICS practice. Ordered: a larger value is worse. */
typedef enum { FDI_GOOD = 0, FDI_UNCERTAIN = 1, FDI_BAD = 2 } fdi_quality;

/* A signal element: a value and its quality. */
typedef struct {
  double v;
  uint8_t q; /* fdi_quality */
} fdi_signal;

/* True when a signal may be used in a computation: not BAD and finite. */
static inline int fdi_usable(const fdi_signal *s) { return s->q != FDI_BAD && isfinite(s->v); }

/* The worse of two qualities. */
static inline uint8_t fdi_worst(uint8_t a, uint8_t b) { return a > b ? a : b; }

/* Quality of an input as a block should treat it: a non-finite value counts as BAD. */
static inline uint8_t fdi_effective_quality(const fdi_signal *s) {
  return isfinite(s->v) ? s->q : (uint8_t)FDI_BAD;
}

/* True when all n elements are usable; *worst gets their worst quality. */
static inline int fdi_all_usable(const fdi_signal *s, int n, uint8_t *worst) {
  uint8_t q = FDI_GOOD;
  for (int i = 0; i < n; i++) {
    if (!fdi_usable(&s[i])) return 0;
    q = fdi_worst(q, s[i].q);
  }
  *worst = q;
  return 1;
}

/* Sets an output: a non-finite result keeps the previous value and marks it BAD. */
static inline void fdi_set(fdi_signal *out, double v, uint8_t q) {
  if (isfinite(v)) {
    out->v = v;
    out->q = q;
  } else {
    out->q = FDI_BAD;
  }
}

/* ---- Ports ---------------------------------------------------------------------------------- */

struct fdi_param_value;

typedef struct {
  const char *name;        /* PV, SP, OUT, IN, ... */
  int width;               /* number of elements; 0 means 1 unless width_param is set */
  const char *width_param; /* width taken from this int parameter or real-array length */
  int (*width_of)(const struct fdi_param_value *params); /* or computed from parameters */
  const char *unit; /* "" when dimensionless or inherited from the input */
  const char *description;
  int optional; /* inputs only: may be left unconnected */
} fdi_port_desc;

/* ---- Parameters ----------------------------------------------------------------------------- */

typedef enum {
  FDI_PARAM_REAL,
  FDI_PARAM_INT,
  FDI_PARAM_BOOL,
  FDI_PARAM_ENUM,
  FDI_PARAM_STRING,
  FDI_PARAM_REAL_ARRAY,
  FDI_PARAM_STRING_ARRAY /* a list of strings; the default is the empty list */
} fdi_param_kind;

/* Range flags for fdi_param_desc.limits. */
enum {
  FDI_HAS_MIN = 1 << 0,
  FDI_HAS_MAX = 1 << 1,
  FDI_MIN_OPEN = 1 << 2, /* value must be strictly greater than min */
  FDI_MAX_OPEN = 1 << 3  /* value must be strictly less than max */
};

typedef struct {
  const char *name;
  fdi_param_kind kind;
  int required;                   /* no default: the config must give it */
  double def;                     /* default for real, int, bool */
  const char *def_str;            /* default for string and enum (the enum's name) */
  const double *def_array;        /* default for a real array */
  int def_array_len;              /* its length */
  int limits;                     /* FDI_HAS_MIN | ... ; for arrays, applies to every element */
  double min, max;                /* range, as set by limits */
  int min_len, max_len;           /* arrays: allowed length (max_len 0 = unbounded) */
  const char *const *enum_values; /* enums: NULL-terminated list of names */
  const char *unit;
  const char *description;
  /* Whether it may be written while the diagram runs (fdi_engine_set_param), and by whom:
   * FDI_TUNE_OPERATOR (setpoints, modes, manual outputs), FDI_TUNE_ENGINEER (tuning, limits);
   * 0: fixed at load (it sizes memory, or the block cannot take it bumplessly). A type with a
   * tunable parameter has a retune function. */
  int tunable;
} fdi_param_desc;

enum { FDI_TUNE_OPERATOR = 1, FDI_TUNE_ENGINEER = 2 };

/* A parameter value after validation, indexed like the type's params[]. */
typedef struct fdi_param_value {
  double real;                /* real, and int/bool converted */
  long integer;               /* int, bool (0/1), enum (index into enum_values) */
  const char *string;         /* string, enum (its name) */
  const double *array;        /* real array (a scalar in the config gives a 1-element array) */
  int len;                    /* real or string array length */
  const char *const *strings; /* string array (a single string gives a 1-element array) */
} fdi_param_value;

/* ---- What the engine passes to a block ------------------------------------------------------ */

typedef struct {
  const char *instance;          /* instance name, for messages */
  const fdi_param_value *params; /* indexed like the type's params[] */
  const int *in_width;           /* resolved widths, indexed like inputs[] */
  const int *out_width;
  double dt;              /* task period, s */
  uint64_t seed;          /* per-instance seed derived from the run seed and the instance name */
  void *extra;            /* extra_size() bytes, zeroed, 8-byte aligned; NULL when none */
  fdi_signal *const *out; /* outputs, preset to {0, BAD}; init may set initial values */
  /* Written by init on failure: */
  int bad_param; /* index of the parameter at fault, or -1 */
  char *msg;     /* message buffer */
  size_t msg_len;
} fdi_init_ctx;

/* Set by a block whose step cannot go on (e.g. a solver failure); the engine stops the run. */
typedef struct {
  int code; /* 0 = no fault */
  char msg[200];
} fdi_block_fault;

typedef struct {
  const fdi_signal *const *in; /* in[port][element] */
  fdi_signal *const *out;      /* out[port][element] */
  const int *in_width;
  const int *out_width;
  const unsigned char *in_connected; /* per input port: 1 when wired */
  double t;                          /* time of this scan, s (tick * base tick) */
  double dt;                         /* task period, s */
  uint64_t scan;                     /* scans of this task so far (0 on the first) */
  fdi_block_fault *fault;
} fdi_io;

/* ---- Capabilities ---------------------------------------------------------------------------
 * What a type can do for the host beyond its scan. The engine and the fronts ask a type for a
 * capability instead of comparing it with a built-in one, so that a plugin can provide an alarm
 * board, a host input or a plant too (docs/writing-blocks.md). Each is optional (NULL: none). */
struct fdi_alarm_info;
struct fdi_alarm_metrics;
struct fdi_plant_model;
struct fdi_plant_stats;

/* An alarm board (fdi/alarms.h lists, reads and commands it): its alarms by index. */
typedef struct fdi_alarm_board_ops {
  int (*count)(const void *state);
  /* alarm i (0 .. count - 1) as fdi/alarms.h describes it; FDI_ERR_NOT_FOUND for another i */
  fdi_status (*get)(const void *state, int i, struct fdi_alarm_info *info);
  /* the EEMUA 191 figures at run time t (the last scan's) */
  void (*metrics)(const void *state, double t, struct fdi_alarm_metrics *m);
  /* an operator's command: "ack", "reset", "shelve" (duration s, 0: the board's own),
   * "unshelve", "remove", "restore", on alarm i or every one (-1), applied at the next scan;
   * FDI_OK, or the reason in err */
  fdi_status (*command)(void *state, const char *verb, int i, double duration, char *err,
                        size_t len);
} fdi_alarm_board_ops;

/* A host input: outputs the host writes between scans (fdi_engine_write), as the `input` block's.
 * refuses (optional): whether a value is stored BAD (outside the block's span, not finite). */
typedef struct fdi_host_input_ops {
  int (*refuses)(const fdi_param_value *params, int element, double value);
} fdi_host_input_ops;

/* A plant model integrated by libfdi-sim (fdi/plant.h): linearised, and its solver's work
 * reported, by the tools (fdi linearize, fdi sim -v). */
typedef struct fdi_plant_ops {
  const struct fdi_plant_model *(*model)(const void *state);
  const void *(*data)(const void *state); /* the model's parameters, for its functions */
  const double *(*x)(const void *state);  /* the current state */
  const double *(*u)(const void *state);  /* the input applied */
  fdi_status (*stats)(const void *state, struct fdi_plant_stats *st);
} fdi_plant_ops;

/* A block that keeps state outside the engine's memory (a plant's solver) saves and restores it
 * for a snapshot (fdi_engine_snapshot). Everything in the block's state and extra memory is
 * saved by the engine itself; a block without such state needs none of this. save may treat the
 * snapshot as a restart point (a plant's integrator restarts there, in the run that saves as in
 * the one restored); restore gets what save wrote, into a block just initialised from the same
 * parameters, and says why it cannot take it. */
typedef struct fdi_snapshot_ops {
  size_t (*size)(const void *state);
  void (*save)(void *state, void *buf);
  fdi_status (*restore)(void *state, const void *buf, size_t len, char *err, size_t err_len);
} fdi_snapshot_ops;

typedef struct fdi_block_type {
  const char *name;    /* e.g. "lag"; plugins should prefix theirs ("acme.valve") */
  const char *summary; /* one line */
  const fdi_port_desc *inputs;
  int n_inputs;
  const fdi_port_desc *outputs;
  int n_outputs;
  const fdi_param_desc *params;
  int n_params;
  size_t state_size;
  /* Optional: more memory, sized from the parameters and the task period dt in s (windows,
   * buffers, a dead time in seconds). Called once at load, after the block joined its task. */
  size_t (*extra_size)(const fdi_param_value *params, double dt);
  /* Validates parameters and sets the initial state. Returns FDI_OK or FDI_ERR_PARAM. */
  fdi_status (*init)(void *state, fdi_init_ctx *ctx);
  /* One scan: inputs to outputs. */
  void (*step)(void *state, const fdi_io *io);
  /* Optional: latch inputs at the end of the scan (no direct feedthrough; may close loops). */
  void (*update)(void *state, const fdi_io *io);
  /* Optional: back to the state right after init, cheaper than init. When NULL the engine
   * calls destroy (when set), zeroes the state and calls init again (outputs are preset to
   * {0, BAD} either way). */
  void (*reset)(void *state);
  /* Optional: releases what init acquired beyond the engine's memory (a plant's solver). Called
   * once for every block whose init succeeded, when the engine is freed. */
  void (*destroy)(void *state);
  /* Optional: a tunable parameter was written while running (fdi_engine_set_param), between two
   * scans: ctx->params holds every parameter with the new value at index `changed`, and outputs
   * and extra memory that are not the block's (scratch); the block takes it from the next scan,
   * bumplessly where it has a rule for it, or refuses with fdi_param_error (the old value
   * stays). */
  fdi_status (*retune)(void *state, fdi_init_ctx *ctx, int changed);
  /* Optional capabilities (above). */
  const fdi_alarm_board_ops *alarm_board;
  const fdi_host_input_ops *host_input;
  const fdi_plant_ops *plant;
  const fdi_snapshot_ops *snapshot;
} fdi_block_type;

#define FDI_COUNT(array) ((int)(sizeof(array) / sizeof((array)[0])))

/* A descriptor on a line or two: the parameter's index, name and default (the enum's value
 * names too), then its description and any other field by name (.limits = FDI_HAS_MIN,
 * .min = 0.0, .unit = "s", .required = 1, ...), e.g.
 *   FDI_REAL_PARAM(P_TI, "Ti", 10.0, "integral time", .limits = FDI_HAS_MIN | FDI_MIN_OPEN,
 *                  .unit = "s"),
 * The description opens the variable part, so every use passes at least one argument there. */
#define FDI_REAL_PARAM(id, nm, d, ...)                                                             \
  [id] = {.name = nm, .kind = FDI_PARAM_REAL, .def = d, .description = __VA_ARGS__}
#define FDI_INT_PARAM(id, nm, d, ...)                                                              \
  [id] = {.name = nm, .kind = FDI_PARAM_INT, .def = d, .description = __VA_ARGS__}
#define FDI_BOOL_PARAM(id, nm, d, ...)                                                             \
  [id] = {.name = nm, .kind = FDI_PARAM_BOOL, .def = d, .description = __VA_ARGS__}
#define FDI_STRING_PARAM(id, nm, d, ...)                                                           \
  [id] = {.name = nm, .kind = FDI_PARAM_STRING, .def_str = d, .description = __VA_ARGS__}
#define FDI_ENUM_PARAM(id, nm, d, values, ...)                                                     \
  [id] = {.name = nm,                                                                              \
          .kind = FDI_PARAM_ENUM,                                                                  \
          .def_str = d,                                                                            \
          .enum_values = values,                                                                   \
          .description = __VA_ARGS__}

/* The descriptor of a real-array parameter given either as one value for every element or as
 * one value per element: the one way to declare it (check the length with fdi_param_one_or_n at
 * init, read element i with fdi_param_elem). def: a one-element default; lim, lo, hi: the range
 * of every element (fdi_param_desc.limits, min, max); unit may be NULL; after the description
 * any other field by name (.tunable = FDI_TUNE_ENGINEER). */
#define FDI_ONE_OR_N_PARAM(id, nm, def, lim, lo, hi, un, ...)                                      \
  FDI_ONE_OR_N_DESC_(id, nm, lim, lo, hi, un, __VA_ARGS__, .def_array = def, .def_array_len = 1)

/* The same without a default: the config must give it. */
#define FDI_ONE_OR_N_REQUIRED(id, nm, lim, lo, hi, un, text)                                       \
  FDI_ONE_OR_N_DESC_(id, nm, lim, lo, hi, un, text, .required = 1)

#define FDI_ONE_OR_N_DESC_(id, nm, lim, lo, hi, un, text, ...)                                     \
  [id] = {.name = nm,                                                                              \
          .kind = FDI_PARAM_REAL_ARRAY,                                                            \
          .min_len = 1,                                                                            \
          .limits = lim,                                                                           \
          .min = lo,                                                                               \
          .max = hi,                                                                               \
          .unit = un,                                                                              \
          .description = text,                                                                     \
          __VA_ARGS__}

/* Element i of a real-array parameter given either as one value for all elements or as one
 * value per element (check the length with fdi_param_one_or_n at init). */
static inline double fdi_param_elem(const fdi_param_value *v, int i) {
  return v->array[v->len == 1 ? 0 : i];
}

/* Writes a message for init failures: names the parameter (by index) in ctx. Inline, like every
 * helper here, so that a plugin needs no symbol from the library it is loaded into (a host
 * linked statically, without -rdynamic, exports none). */
static inline fdi_status fdi_param_error(fdi_init_ctx *ctx, int param, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static inline fdi_status fdi_param_error(fdi_init_ctx *ctx, int param, const char *fmt, ...) {
  ctx->bad_param = param;
  if (ctx->msg && ctx->msg_len > 0) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(ctx->msg, ctx->msg_len, fmt, ap);
    va_end(ap);
  }
  return FDI_ERR_PARAM;
}

/* FDI_OK when real-array parameter `param` has 1 or n elements, else the error, named. */
static inline fdi_status fdi_param_one_or_n(fdi_init_ctx *ctx, int param, int n) {
  int len = ctx->params[param].len;
  if (len == 1 || len == n) return FDI_OK;
  if (n == 1) return fdi_param_error(ctx, param, "needs 1 element, not %d", len);
  return fdi_param_error(ctx, param, "needs 1 or %d elements, not %d", n, len);
}

#ifdef __cplusplus
}
#endif
#endif /* FDI_BLOCK_H */
