/* engine_internal.h - the engine's data, shared by the loader and the scan loop. */
#ifndef FDI_ENGINE_INTERNAL_H
#define FDI_ENGINE_INTERNAL_H

#include "internal.h"

/* One element copied from a source output to a destination input before a block runs. */
typedef struct {
  const fdi_signal *src;
  fdi_signal *dst;
} fdi_copy;

typedef struct {
  /* What a scan touches, together at the start (two cache lines): in a diagram of thousands of
   * blocks the scan walks them from memory, and the fault's message is cold. */
  const fdi_block_type *type;
  void *state;
  int copy_first, copy_count; /* range in engine->copies */
  fdi_io io;
  fdi_block_fault fault; /* code read every scan, the message only on a fault */
  int initialized;       /* init succeeded: destroy is owed (here: no padding after fault) */
  char *name;
  int line;                /* of the block's entry in the config */
  int task;                /* index of the task that runs it */
  fdi_param_value *params; /* type->n_params */
  int *param_line;         /* config line of each parameter, 0 when defaulted */
  int *in_width, *out_width;
  fdi_signal **in, **out; /* per port, `width` elements each */
  unsigned char *in_connected;
  void *extra;
  size_t extra_size;
  uint64_t seed; /* per-instance seed */
} fdi_block;

typedef struct {
  char *name;
  int line;
  double period;
  uint64_t ticks; /* period in base ticks */
  int *order;     /* block indices in execution order */
  int n;
  int *latch; /* blocks with update(), in execution order */
  int n_latch;
  uint64_t scans, timed;
  int every, timing; /* time every every-th scan (stats_every); the scan in progress is timed */
  double exec_min, exec_max, exec_sum;
  double exec_start, exec_cur; /* start of the scan in progress; its steps' time when split */
  uint64_t overruns;
  double worst_late;
} fdi_task;

/* The name index of e's blocks (engine.c): made for n blocks; adds block i (its name set);
 * 0 when out of memory. */
struct fdi_engine;
int fdi_engine_index_blocks(struct fdi_engine *e, int n);
void fdi_engine_index_add(struct fdi_engine *e, int i);

struct fdi_engine {
  fdi_registry *reg;
  int own_reg;
  fdi_block *blocks;
  int n_blocks;
  /* The blocks by name: open addressing, name_cap a power of two, entries block index + 1
   * (0 empty); NULL until the loader makes it (fdi_engine_find_block then searches). */
  int *name_index;
  unsigned name_cap;
  fdi_copy *copies;
  int n_copies;
  fdi_task *tasks;
  int n_tasks;
  double base_tick;
  uint64_t tick;
  /* Paced runs: tick pace_tick0 + i is released at pace_anchor + i * base_tick / pace_speed.
   * Kept between calls of fdi_engine_run, so a caller that runs one tick at a time is paced too. */
  double pace_anchor, pace_speed;
  uint64_t pace_tick0, pace_next;
  uint64_t seed;
  char **record;
  int n_record;
  /* labels = ( { signal = ...; label = ...; unit = ...; } ): what people call a signal */
  struct fdi_label {
    fdi_ref ref;
    char *text; /* "h1 [mm]" */
  } * labels;
  int n_labels;
  uint64_t sim_ticks;
  char **writes; /* "block.param=value" written while running, in order */
  int n_writes;
  void **retired; /* parameter memory a write replaced: a block may still point into it */
  int n_retired;
  char error[FDI_ERR_LEN]; /* last message: a block fault, or a failed lookup */
  int faulted;             /* a block raised a fault: ticks refused until reset */
};

/* Execution order of one task by a deterministic topological sort; on a loop without a delay,
 * writes the blocks of one cycle into err and returns -1. */
int fdi_order_task(fdi_engine *e, int task, const int *edge_src, const int *edge_dst,
                   const int *edge_line, int n_edges, char *err, size_t len, int *err_line);
/* Resets outputs to {0, BAD} and calls every block's init; on failure err names the block. */
/* Allocates each block's extra memory (its size may depend on the task period) and runs its
 * init. On failure: the message, its config line, and the block and parameter
 * at fault (-1 when none), so the loader can name a --set that gave the parameter. */
fdi_status fdi_init_blocks(fdi_engine *e, char *err, size_t len, int *err_line, int *err_block,
                           int *err_param);

/* Each block's seed from the run's seed and the block's name (load.c). */
void fdi_seed_blocks(fdi_engine *e);

/* A snapshot's write made again at restore (snapshot.c): checked as any write, stored even if
 * the block's state-dependent retune refuses it (the snapshot's state follows). */
fdi_status fdi_restore_param(fdi_engine *e, const char *assignment, char *err, size_t len);

#endif
