/*
 * fdi/fdi.h - the embedding API: load a diagram from a config file, bind signals by name,
 * run scans, read statistics.
 *
 *   char err[FDI_ERR_LEN];
 *   fdi_engine *e = fdi_engine_load("plant.cfg", NULL, err, sizeof err);
 *   if (!e) { fprintf(stderr, "%s\n", err); return 3; }
 *   fdi_ref level, pv;
 *   fdi_engine_find(e, "sensors.OUT[0]", &level);   // an `input` block, written by the host
 *   fdi_engine_find(e, "pid.OUT", &pv);
 *   for (;;) {
 *     fdi_engine_write(e, level, read_sensor(), FDI_GOOD);
 *     if (fdi_engine_tick(e) != FDI_OK) break;      // runs every task due at this tick
 *     fdi_signal u = fdi_engine_read(e, pv);
 *   }
 *   fdi_engine_free(e);
 *
 * The library never prints; every error comes back as a status and a message that names the
 * file, the line and the thing at fault.
 */
#ifndef FDI_FDI_H
#define FDI_FDI_H

#include "export.h"

#include "block.h"
#include "plugin.h"
#include "alarms.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FDI_ERR_LEN 512 /* a good size for error buffers */

/* ---- Registry of block types ---------------------------------------------------------------- */

typedef struct fdi_registry fdi_registry;

/* The library's version, "MAJOR.MINOR.PATCH" (the file VERSION; releases are tagged vVERSION). */
FDI_API const char *fdi_version(void);

/* A registry holding the built-in types; a library of types adds its own to it (libfdi-sim:
 * fdi_sim_add_types). There is no process-wide registry: each engine has the one its load
 * options give, or makes its own. NULL when out of memory. */
FDI_API fdi_registry *fdi_registry_new(void);
FDI_API void fdi_registry_free(fdi_registry *reg);
/* Adds one type; fails on a duplicate name or an incomplete descriptor. */
FDI_API fdi_status fdi_registry_add(fdi_registry *reg, const fdi_block_type *type, char *err,
                                    size_t len);
/* dlopen()s a plugin and adds its types (see plugin.h). The registry keeps it open. */
FDI_API fdi_status fdi_registry_load_plugin(fdi_registry *reg, const char *path, char *err,
                                            size_t len);
FDI_API int fdi_registry_count(const fdi_registry *reg);
FDI_API const fdi_block_type *fdi_registry_at(const fdi_registry *reg, int i);
FDI_API const fdi_block_type *fdi_registry_find(const fdi_registry *reg, const char *name);

/* ---- Engine --------------------------------------------------------------------------------- */

typedef struct fdi_engine fdi_engine;

typedef struct {
  /* Types to use. NULL: a registry of the built-in types, owned by the engine. When given, the
   * caller keeps it alive until fdi_engine_free(); plugins named by the config are added to it. */
  fdi_registry *registry;
  /* Without a registry: adds more types to the one the engine makes, after the built-ins, as
   * Lua's luaL_openlibs(L) does to a state (fdi_sim_add_types for libfdi-sim's plants). NULL:
   * the built-ins only. */
  fdi_status (*add_types)(fdi_registry *reg);
  /* Overrides the config's `seed` when use_seed is non-zero. */
  int use_seed;
  uint64_t seed;
  /* Parameter overrides "block.param=value", the value in config syntax ("0.5", "[1.0, 2.0]",
   * "\"adams\""); they replace what the config says, and are checked the same way. */
  const char *const *overrides;
  int n_overrides;
} fdi_load_options;

/* Loads and validates a config file; allocates every instance. NULL on error, with the message
 * ("FILE:LINE: what is wrong") in err. */
FDI_API fdi_engine *fdi_engine_load(const char *path, const fdi_load_options *opt, char *err,
                                    size_t len);
/* The same from a string; `name` stands for the file name in messages. Plugin paths are
 * relative to the current directory. */
FDI_API fdi_engine *fdi_engine_load_string(const char *text, const char *name,
                                           const fdi_load_options *opt, char *err, size_t len);
FDI_API void fdi_engine_free(fdi_engine *e);

/* A reference to one signal element: "block.PORT" (element 0) or "block.PORT[i]". */
typedef struct {
  int block;
  int port; /* >= 0 output port, < 0 input port -(port+1) */
  int element;
} fdi_ref;

/* Resolves "block.PORT" or "block.PORT[i]". On failure the reason is fdi_engine_error(e). */
FDI_API fdi_status fdi_engine_find(fdi_engine *e, const char *name, fdi_ref *ref);
/* Reads an output or input element. */
FDI_API fdi_signal fdi_engine_read(const fdi_engine *e, fdi_ref ref);
/* The config's label of a signal element ("h1 [mm]", from `labels`), NULL when it has none. */
FDI_API const char *fdi_engine_label(const fdi_engine *e, fdi_ref ref);
/* Width of the port a reference points into (1 for a scalar port, 0 for a bad reference). */
FDI_API int fdi_engine_port_width(const fdi_engine *e, fdi_ref ref);
/* Writes an output of an `input` block: how a host feeds the diagram. Refused elsewhere. A value
 * that is not finite, or outside the block's lo/hi, is stored with quality BAD (read it back to
 * see whether it was taken). */
FDI_API fdi_status fdi_engine_write(fdi_engine *e, fdi_ref ref, double value, fdi_quality q);

/* Advances one base tick: runs every task due at this tick, in the order the config declares
 * them. FDI_ERR_RUNTIME when a block raised a fault (message in fdi_engine_error()). */
FDI_API fdi_status fdi_engine_tick(fdi_engine *e);
/* A tick in two halves, for hosts that exchange signals between them (a plant process that
 * publishes its sensors, then waits for the commands of the same sample): _begin runs the
 * steps of every task due, _end the updates of blocks without direct feedthrough (plants,
 * delays) and advances the tick. fdi_engine_tick is _begin then _end. */
FDI_API fdi_status fdi_engine_tick_begin(fdi_engine *e);
FDI_API fdi_status fdi_engine_tick_end(fdi_engine *e);
/* Runs one scan of one task now, whatever the tick. */
FDI_API fdi_status fdi_engine_run_task(fdi_engine *e, int task);
/* Runs n ticks, in virtual time (speed <= 0: as fast as possible) or paced by the wall clock
 * (speed > 0: 1 = real time, 2 = twice as fast). Stops early on a fault. A paced schedule
 * carries over from the previous call when this one continues it (same speed, next tick), so
 * calling it one tick at a time is paced too. */
FDI_API fdi_status fdi_engine_run(fdi_engine *e, uint64_t n_ticks, double speed);
/* Back to the state after load: every block reset, time zero, statistics cleared. A block that
 * cannot be initialised again (one without a reset of its own, whose init now refuses) stops
 * the engine as a fault does: ticks are refused and fdi_engine_error names it. */
FDI_API void fdi_engine_reset(fdi_engine *e);
/* fdi_engine_reset to the state after a load with this seed instead (fdi mc's next run of a cell):
 * the blocks' seeds drawn again and every block initialised again, so the run that follows is
 * the one a freshly loaded engine would make with that seed (parameters written while running
 * stay written). FDI_ERR_RUNTIME when a block's init refuses, as fdi_engine_reset. */
FDI_API fdi_status fdi_engine_reseed(fdi_engine *e, uint64_t seed);

/* A warm restart (docs/engine.md, "Snapshots"): fdi_engine_snapshot writes the run's state (the
 * tick, every block's state, memory and signals, a plant's integrator state) to f, between
 * ticks; fdi_engine_restore reads it into an engine freshly loaded from the same config, which
 * then carries on as the saved one would have. A snapshot of another config, of other builds of
 * its blocks, or of another format is refused with the reason in err. */
FDI_API fdi_status fdi_engine_snapshot(fdi_engine *e, FILE *f, char *err, size_t len);
FDI_API fdi_status fdi_engine_restore(fdi_engine *e, FILE *f, char *err, size_t len);
/* fdi_engine_snapshot into the file at path, whole or not at all: written to path + ".part",
 * then renamed over path, so that a reader (a restart) never finds half a snapshot. */
FDI_API fdi_status fdi_engine_snapshot_file(fdi_engine *e, const char *path, char *err, size_t len);

/* Writing a running diagram (docs/engine.md, "Writing parameters while running"):
 * fdi_engine_set_param takes "block.param=value" (config syntax), between two ticks, checks the
 * value as the loader does (kind, range, enum), refuses a parameter its block does not declare
 * tunable, and hands it to the block, which takes it from the next scan. The old value in
 * config syntax goes to old (may be NULL), the reason for a refusal to err. role: the writer's
 * (FDI_TUNE_OPERATOR or FDI_TUNE_ENGINEER; an engineer may write what an operator may), 0: any.
 * fdi_engine_get_param writes a parameter's current value, in config syntax, to buf. */
FDI_API fdi_status fdi_engine_set_param(fdi_engine *e, const char *assignment, int role, char *old,
                                        size_t old_len, char *err, size_t len);
FDI_API fdi_status fdi_engine_get_param(const fdi_engine *e, const char *name, char *buf,
                                        size_t len);
/* The writes applied since load, in order, as "block.param=value" (a snapshot carries them). */
FDI_API int fdi_engine_write_count(const fdi_engine *e);
FDI_API const char *fdi_engine_write_at(const fdi_engine *e, int i);

FDI_API double fdi_engine_time(const fdi_engine *e);      /* time of the next tick, s */
FDI_API double fdi_engine_base_tick(const fdi_engine *e); /* s */
FDI_API uint64_t fdi_engine_seed(const fdi_engine *e);
FDI_API const char *fdi_engine_error(const fdi_engine *e); /* last runtime error, "" when none */

/* ---- Introspection -------------------------------------------------------------------------- */

FDI_API int fdi_engine_block_count(const fdi_engine *e);
FDI_API const char *fdi_engine_block_name(const fdi_engine *e, int block);
FDI_API const fdi_block_type *fdi_engine_block_type(const fdi_engine *e, int block);
FDI_API int fdi_engine_find_block(const fdi_engine *e, const char *name); /* -1 when none */
/* Bytes the engine holds for one block instance: its state, its extra memory, its signal
 * buffers, parameters and bookkeeping (not what a block's init may allocate itself, such as a
 * plant's solver). */
FDI_API size_t fdi_engine_block_memory(const fdi_engine *e, int block);
/* A block's state, for analysis tools that know its type (see plant.h). */
FDI_API void *fdi_engine_block_state(const fdi_engine *e, int block);

typedef struct {
  const char *name;
  double period;  /* s */
  uint64_t ticks; /* period in base ticks */
  int n_blocks;
  const int *order; /* block indices in execution order */
} fdi_task_info;

typedef struct {
  uint64_t scans;
  double exec_min, exec_mean, exec_max; /* execution time of one scan, s, over the timed scans */
  uint64_t overruns;                    /* scans that ended after their deadline (paced runs) */
  double worst_late;                    /* largest lateness past a deadline, s */
  uint64_t timed; /* scans whose execution time was measured: every stats_every-th (config) */
} fdi_task_stats;

FDI_API int fdi_engine_task_count(const fdi_engine *e);
FDI_API fdi_status fdi_engine_task_info(const fdi_engine *e, int task, fdi_task_info *info);
FDI_API fdi_status fdi_engine_task_stats(const fdi_engine *e, int task, fdi_task_stats *stats);
FDI_API int fdi_engine_find_task(const fdi_engine *e, const char *name);

/* Signals the config asks `fdi sim` to record (sim.record), and how many scans (sim.ticks). */
FDI_API int fdi_engine_record_count(const fdi_engine *e);
FDI_API const char *fdi_engine_record_name(const fdi_engine *e, int i);
FDI_API uint64_t fdi_engine_sim_ticks(const fdi_engine *e); /* 0 when the config gives none */

FDI_API const char *fdi_status_str(fdi_status s);
FDI_API const char *fdi_quality_str(fdi_quality q);

#ifdef __cplusplus
}
#endif
/* The name among n (name_at(ctx, i)) closest to word by edit distance (case-insensitive;
 * insertions, deletions, substitutions, transpositions), when close enough to be a slip: at
 * most one edit for short words, a third of the length for long ones. NULL when none is. For a
 * host's own "did you mean" (the fdi program's commands use it, as the loader does for names). */
FDI_API const char *fdi_nearest(const char *word, int n, const char *(*name_at)(const void *, int),
                                const void *ctx);

#endif /* FDI_FDI_H */
