/*
 * engine.c - execution order, block initialisation, the scan loop and the embedding API.
 *
 * A scan of a task: for each block in data-flow order, copy its inputs from their sources and
 * call step(); then, for the blocks with update() (no direct feedthrough), copy their inputs
 * again and call update(). Nothing here allocates after load.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "engine_internal.h"

static unsigned name_hash(const char *s) { /* FNV-1a */
  unsigned h = 2166136261u;
  for (; *s; s++) h = (h ^ (unsigned char)*s) * 16777619u;
  return h;
}

int fdi_engine_index_blocks(fdi_engine *e, int n) {
  unsigned cap = 16;
  while (cap < 2u * (unsigned)n) cap <<= 1;
  free(e->name_index);
  e->name_index = calloc(cap, sizeof *e->name_index);
  e->name_cap = e->name_index ? cap : 0;
  return e->name_index != NULL;
}

void fdi_engine_index_add(fdi_engine *e, int i) {
  if (!e->name_index) return;
  unsigned m = e->name_cap - 1, h = name_hash(e->blocks[i].name) & m;
  while (e->name_index[h]) h = (h + 1) & m;
  e->name_index[h] = i + 1;
}

/* By the name index where the loader made one (a diagram of 10 000 blocks resolves its
 * connections in linear time), else by a search. */
int fdi_engine_find_block(const fdi_engine *e, const char *name) {
  if (e->name_index) {
    unsigned m = e->name_cap - 1;
    for (unsigned h = name_hash(name) & m; e->name_index[h]; h = (h + 1) & m) {
      int i = e->name_index[h] - 1;
      if (i < e->n_blocks && e->blocks[i].name && strcmp(e->blocks[i].name, name) == 0) return i;
    }
    return -1;
  }
  for (int i = 0; i < e->n_blocks; i++)
    if (e->blocks[i].name && strcmp(e->blocks[i].name, name) == 0) return i;
  return -1;
}

/* ---- Execution order ------------------------------------------------------------------------ */

/* Writes one cycle among the blocks left unsorted (each has an unsorted predecessor), in
 * data-flow order starting from the block declared first, and the line of the connection that
 * closes it. */
static void describe_cycle(const fdi_engine *e, const int *done, const int *edge_src,
                           const int *edge_dst, const int *edge_line, int n_edges, int task,
                           char *err, size_t len, int *err_line) {
  int n = e->n_blocks, cur = -1;
  for (int i = 0; i < n && cur < 0; i++)
    if (e->blocks[i].task == task && !done[i]) cur = i;
  int *seen = calloc((size_t)n + 1, sizeof(int)), *path = calloc((size_t)n + 1, sizeof(int));
  int *via = calloc((size_t)n + 1, sizeof(int));
  fdi_fmt(err, len, "algebraic loop without a delay in task '%s'", e->tasks[task].name);
  if (!seen || !path || !via || cur < 0) goto out;
  /* Walk backwards along unsorted predecessors until a block repeats: path[i] is fed by
   * path[i+1] through the connection on line via[i]. */
  int m = 0;
  while (!seen[cur]) {
    seen[cur] = m + 1;
    path[m] = cur;
    int next = -1;
    for (int k = 0; k < n_edges && next < 0; k++)
      if (edge_dst[k] == cur && !done[edge_src[k]] && e->blocks[edge_src[k]].task == task) {
        next = edge_src[k];
        via[m] = edge_line[k];
      }
    m++;
    if (next < 0) goto out; /* not a cycle: cannot happen */
    cur = next;
  }
  int first = seen[cur] - 1, len_cycle = m - first;
  /* Data-flow order is path[] reversed; start from the block declared first. */
  int start = first;
  for (int i = first; i < m; i++)
    if (path[i] < path[start]) start = i;
  char buf[FDI_ERR_LEN] = "";
  for (int k = 0; k <= len_cycle; k++) {
    int i = first + ((start - first) - k + len_cycle * 2) % len_cycle;
    strncat(buf, e->blocks[path[i]].name, sizeof buf - strlen(buf) - 1);
    if (k < len_cycle) strncat(buf, " -> ", sizeof buf - strlen(buf) - 1);
  }
  *err_line = via[start]; /* the connection into the first block closes the loop */
  fdi_fmt(err, len,
          "algebraic loop without a delay in task '%s': %s (insert a `delay` block to break it)",
          e->tasks[task].name, buf);
out:
  free(seen), free(path), free(via);
}

/* A min-heap of block indices (the ready blocks of the ordering, the smallest first). */
static void heap_push(int *heap, int *n, int v) {
  int at = (*n)++;
  heap[at] = v;
  while (at > 0 && heap[(at - 1) / 2] > heap[at]) {
    int p = (at - 1) / 2, t = heap[p];
    heap[p] = heap[at], heap[at] = t, at = p;
  }
}

static int heap_pop(int *heap, int *n) {
  int top = heap[0];
  heap[0] = heap[--*n];
  for (int at = 0;;) {
    int l = 2 * at + 1, r = l + 1, m = at;
    if (l < *n && heap[l] < heap[m]) m = l;
    if (r < *n && heap[r] < heap[m]) m = r;
    if (m == at) break;
    int t = heap[m];
    heap[m] = heap[at], heap[at] = t, at = m;
  }
  return top;
}

/* Kahn's algorithm, always taking the ready block declared first: the order is deterministic
 * and follows the config where the wiring leaves a choice. Edges into blocks with update()
 * are ignored, since such blocks read their inputs only at the end of the scan. Edges from
 * other tasks are ignored too: those inputs read the latest value of the other task. */
int fdi_order_task(fdi_engine *e, int task, const int *edge_src, const int *edge_dst,
                   const int *edge_line, int n_edges, char *err, size_t len, int *err_line) {
  int n = e->n_blocks;
  fdi_task *t = &e->tasks[task];
  int *indeg = calloc((size_t)n + 1, sizeof(int)), *done = calloc((size_t)n + 1, sizeof(int));
  t->order = calloc((size_t)n + 1, sizeof(int));
  t->latch = calloc((size_t)n + 1, sizeof(int));
  if (!indeg || !done || !t->order || !t->latch) {
    free(indeg), free(done);
    fdi_fmt(err, len, "out of memory");
    return -1;
  }
  int members = 0;
  for (int i = 0; i < n; i++) members += e->blocks[i].task == task;
  for (int k = 0; k < n_edges; k++) {
    const fdi_block *s = &e->blocks[edge_src[k]], *d = &e->blocks[edge_dst[k]];
    if (s->task == task && d->task == task && !d->type->update) indeg[edge_dst[k]]++;
  }
  /* Kahn's algorithm, the ready block declared first taken first (a min-heap of indices: the
   * order a scan from the first block would give, in O((n + edges) log n)); the edges by source
   * in CSR form. */
  int *first = calloc((size_t)n + 2, sizeof(int)),
      *out = malloc(((size_t)n_edges + 1) * sizeof(int));
  int *heap = malloc(((size_t)n + 1) * sizeof(int)), nh = 0;
  if (!first || !out || !heap) {
    free(indeg), free(done), free(first), free(out), free(heap);
    fdi_fmt(err, len, "out of memory");
    return -1;
  }
  for (int k = 0; k < n_edges; k++) first[edge_src[k] + 1]++;
  for (int i = 0; i < n; i++) first[i + 1] += first[i];
  for (int k = 0; k < n_edges; k++) out[first[edge_src[k]] + done[edge_src[k]]++] = edge_dst[k];
  memset(done, 0, ((size_t)n + 1) * sizeof(int));
  for (int i = 0; i < n; i++)
    if (e->blocks[i].task == task && indeg[i] == 0) heap_push(heap, &nh, i);
  t->n = 0;
  while (t->n < members) {
    if (nh == 0) {
      describe_cycle(e, done, edge_src, edge_dst, edge_line, n_edges, task, err, len, err_line);
      free(indeg), free(done), free(first), free(out), free(heap);
      return -1;
    }
    int pick = heap_pop(heap, &nh);
    done[pick] = 1;
    t->order[t->n++] = pick;
    if (e->blocks[pick].type->update) t->latch[t->n_latch++] = pick;
    for (int k = first[pick]; k < first[pick + 1]; k++) {
      int d = out[k];
      if (e->blocks[d].task == task && !e->blocks[d].type->update && --indeg[d] == 0 && !done[d])
        heap_push(heap, &nh, d);
    }
  }
  free(indeg), free(done), free(first), free(out), free(heap);
  return 0;
}

/* ---- Initialisation ------------------------------------------------------------------------- */

static void preset_outputs(fdi_block *b) {
  for (int p = 0; p < b->type->n_outputs; p++)
    for (int i = 0; i < b->out_width[p]; i++) b->out[p][i] = (fdi_signal){.v = 0.0, .q = FDI_BAD};
}

fdi_status fdi_init_blocks(fdi_engine *e, char *err, size_t len, int *err_line, int *err_block,
                           int *err_param) {
  *err_param = -1;
  for (int i = 0; i < e->n_blocks; i++) {
    *err_block = i;
    fdi_block *b = &e->blocks[i];
    fdi_task *t = &e->tasks[b->task];
    b->io = (fdi_io){.in = (const fdi_signal *const *)b->in,
                     .out = b->out,
                     .in_width = b->in_width,
                     .out_width = b->out_width,
                     .in_connected = b->in_connected,
                     .dt = t->period,
                     .fault = &b->fault};
    preset_outputs(b);
    if (b->type->extra_size) {
      b->extra_size = b->type->extra_size(b->params, t->period);
      if (b->extra_size && !(b->extra = calloc(1, b->extra_size))) {
        *err_line = b->line;
        fdi_fmt(err, len, "block '%s' (%s): out of memory for %zu bytes of buffers", b->name,
                b->type->name, b->extra_size);
        return FDI_ERR_CONFIG;
      }
    }
    char msg[FDI_ERR_LEN] = "";
    fdi_init_ctx ctx = {.instance = b->name,
                        .params = b->params,
                        .in_width = b->in_width,
                        .out_width = b->out_width,
                        .dt = t->period,
                        .seed = b->seed,
                        .extra = b->extra,
                        .out = b->out,
                        .bad_param = -1,
                        .msg = msg,
                        .msg_len = sizeof msg};
    if (b->type->init(b->state, &ctx) != FDI_OK) {
      int p = ctx.bad_param;
      if (p >= 0 && p < b->type->n_params) {
        *err_param = p;
        *err_line = b->param_line[p] ? b->param_line[p] : b->line;
        fdi_fmt(err, len, "block '%s' (%s): parameter '%s': %s", b->name, b->type->name,
                b->type->params[p].name, msg[0] ? msg : "invalid");
      } else {
        *err_line = b->line;
        fdi_fmt(err, len, "block '%s' (%s): %s", b->name, b->type->name,
                msg[0] ? msg : "initialisation failed");
      }
      return FDI_ERR_PARAM;
    }
    b->initialized = 1;
  }
  return FDI_OK;
}

/* Block b initialised again as the loader left it: destroyed, its state and memory cleared, its
 * init called with its parameters and seed. 0 when its init refuses (a file or a device gone
 * since the load), the reason in msg. */
static int reinit_block(fdi_engine *e, fdi_block *b, char *msg, size_t len) {
  if (b->type->destroy && b->initialized) b->type->destroy(b->state);
  memset(b->state, 0, b->type->state_size ? b->type->state_size : 1);
  if (b->extra) memset(b->extra, 0, b->extra_size);
  msg[0] = '\0';
  fdi_init_ctx ctx = {.instance = b->name,
                      .params = b->params,
                      .in_width = b->in_width,
                      .out_width = b->out_width,
                      .dt = e->tasks[b->task].period,
                      .seed = b->seed,
                      .extra = b->extra,
                      .out = b->out,
                      .bad_param = -1,
                      .msg = msg,
                      .msg_len = len};
  b->initialized = b->type->init(b->state, &ctx) == FDI_OK;
  return b->initialized;
}

/* reinit: every block initialised again, its own reset passed over (it keeps the seed it had).
 * A block that cannot be initialised again stops the engine as a fault does, with the reason. */
static fdi_status reset_engine(fdi_engine *e, int reinit) {
  if (!e) return FDI_ERR_ARG;
  e->pace_anchor = 0.0; /* a paced run after a reset starts a new schedule */
  char first[FDI_ERR_LEN] = "";
  for (int i = 0; e->blocks && i < e->n_blocks; i++) {
    fdi_block *b = &e->blocks[i];
    preset_outputs(b);
    for (int p = 0; p < b->type->n_inputs; p++)
      for (int k = 0; k < b->in_width[p]; k++) b->in[p][k] = (fdi_signal){.v = 0.0, .q = FDI_BAD};
    b->fault.code = 0;
    b->fault.msg[0] = '\0';
    char msg[FDI_ERR_LEN];
    if (b->type->reset && !reinit && b->initialized) /* one that did not start: init again */
      b->type->reset(b->state);
    else if (!reinit_block(e, b, msg, sizeof msg) && !first[0])
      fdi_fmt(first, sizeof first, "block '%s' (%s): cannot be initialised again: %s", b->name,
              b->type->name, msg[0] ? msg : "its init refused");
  }
  for (int k = 0; k < e->n_tasks; k++) {
    fdi_task *t = &e->tasks[k];
    t->scans = t->overruns = t->timed = 0;
    t->exec_min = t->exec_max = t->exec_sum = t->worst_late = 0.0;
  }
  e->tick = 0;
  fdi_fmt(e->error, sizeof e->error, "%s", first);
  e->faulted = first[0] != '\0';
  return e->faulted ? FDI_ERR_RUNTIME : FDI_OK;
}

void fdi_engine_reset(fdi_engine *e) { reset_engine(e, 0); }

fdi_status fdi_engine_reseed(fdi_engine *e, uint64_t seed) {
  if (!e) return FDI_ERR_ARG;
  e->seed = seed;
  fdi_seed_blocks(e);
  return reset_engine(e, 1);
}

/* ---- Scans ---------------------------------------------------------------------------------- */

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static inline void copy_inputs(const fdi_engine *e, const fdi_block *b) {
  const fdi_copy *c = &e->copies[b->copy_first];
  for (int k = 0; k < b->copy_count; k++) *c[k].dst = *c[k].src;
}

static fdi_status check_fault(fdi_engine *e, fdi_block *b) {
  if (!b->fault.code) return FDI_OK;
  b->fault.msg[sizeof b->fault.msg - 1] = '\0';
  fdi_fmt(e->error, sizeof e->error, "t = %.9g s: block '%s' (%s): %s", b->io.t, b->name,
          b->type->name, b->fault.msg[0] ? b->fault.msg : "fault");
  e->faulted = 1;
  return FDI_ERR_RUNTIME;
}

/* The two phases of a task's scan: steps in data-flow order, then the latches. A scan's
 * execution time runs from the start of its steps to the end of its latches; when the two
 * halves are run apart (split), the time between them is not the task's and is left out. */
static fdi_status scan_steps(fdi_engine *e, int k, int split) {
  fdi_task *t = &e->tasks[k];
  /* Timing costs two clock reads a scan, more than a small block: every `every`-th scan is
   * timed (the first always), an unbiased sample of the execution time. */
  t->timing = t->every <= 1 || t->scans % (uint64_t)t->every == 0;
  double t0 = t->timing ? now_s() : 0.0, time = (double)e->tick * e->base_tick;
  t->exec_start = t0;
  fdi_status st = FDI_OK;
  for (int i = 0; i < t->n && st == FDI_OK; i++) {
    fdi_block *b = &e->blocks[t->order[i]];
    b->io.t = time;
    b->io.scan = t->scans;
    if (!b->type->update) copy_inputs(e, b);
    b->type->step(b->state, &b->io);
    st = check_fault(e, b);
  }
  t->exec_cur = split && t->timing ? now_s() - t0 : 0.0;
  return st;
}

static fdi_status scan_latches(fdi_engine *e, int k, int split) {
  fdi_task *t = &e->tasks[k];
  double t0 = !t->timing ? 0.0 : split ? now_s() : t->exec_start;
  fdi_status st = FDI_OK;
  for (int i = 0; i < t->n_latch && st == FDI_OK; i++) {
    fdi_block *b = &e->blocks[t->latch[i]];
    copy_inputs(e, b);
    b->type->update(b->state, &b->io);
    st = check_fault(e, b);
  }
  if (t->timing) {
    double dt = t->exec_cur + now_s() - t0;
    if (t->timed == 0 || dt < t->exec_min) t->exec_min = dt;
    if (dt > t->exec_max) t->exec_max = dt;
    t->exec_sum += dt;
    t->timed++;
  }
  t->scans++;
  return st;
}

fdi_status fdi_engine_run_task(fdi_engine *e, int task) {
  if (!e || task < 0 || task >= e->n_tasks) return FDI_ERR_ARG;
  fdi_status st = scan_steps(e, task, 0);
  return st == FDI_OK ? scan_latches(e, task, 0) : st;
}

static fdi_status tick_begin(fdi_engine *e, int split) {
  if (!e) return FDI_ERR_ARG;
  if (e->faulted) return FDI_ERR_RUNTIME; /* a faulted run stays stopped until reset */
  for (int k = 0; k < e->n_tasks; k++) {
    if (e->tick % e->tasks[k].ticks) continue;
    fdi_status st = scan_steps(e, k, split);
    if (st != FDI_OK) return st;
  }
  return FDI_OK;
}

static fdi_status tick_end(fdi_engine *e, int split) {
  if (!e) return FDI_ERR_ARG;
  if (e->faulted) return FDI_ERR_RUNTIME;
  for (int k = 0; k < e->n_tasks; k++) {
    if (e->tick % e->tasks[k].ticks) continue;
    fdi_status st = scan_latches(e, k, split);
    if (st != FDI_OK) return st;
  }
  e->tick++;
  return FDI_OK;
}

fdi_status fdi_engine_tick_begin(fdi_engine *e) { return tick_begin(e, 1); }
fdi_status fdi_engine_tick_end(fdi_engine *e) { return tick_end(e, 1); }

fdi_status fdi_engine_tick(fdi_engine *e) {
  if (!e) return FDI_ERR_ARG;
  /* With several tasks due, each one's steps and latches are timed apart (two more clock
   * reads), so that one task's time does not include another's. */
  int due = 0;
  for (int k = 0; k < e->n_tasks; k++) due += e->tick % e->tasks[k].ticks == 0;
  fdi_status st = tick_begin(e, due > 1);
  return st == FDI_OK ? tick_end(e, due > 1) : st;
}

static void sleep_until(double when) {
  struct timespec ts;
  ts.tv_sec = (time_t)when;
  ts.tv_nsec = (long)((when - (double)ts.tv_sec) * 1e9);
  if (ts.tv_nsec >= 1000000000L) ts.tv_sec++, ts.tv_nsec -= 1000000000L;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
  }
}

fdi_status fdi_engine_run(fdi_engine *e, uint64_t n_ticks, double speed) {
  if (!e) return FDI_ERR_ARG;
  if (!(speed > 0.0)) {
    for (uint64_t i = 0; i < n_ticks; i++) {
      fdi_status st = fdi_engine_tick(e);
      if (st != FDI_OK) return st;
    }
    return FDI_OK;
  }
  /* Paced: tick i is released at anchor + i * P. A task released at r has until r + its period;
   * finishing later is an overrun. After a lateness of more than one base tick the schedule is
   * re-anchored rather than run in a burst to catch up, as a PLC's cyclic task does. The
   * schedule carries over from the previous call when it continues it (same speed, next tick). */
  double P = e->base_tick / speed;
  if (e->pace_speed != speed || e->pace_next != e->tick || e->pace_anchor == 0.0) {
    e->pace_anchor = now_s();
    e->pace_tick0 = e->tick;
    e->pace_speed = speed;
  }
  for (uint64_t i = 0; i < n_ticks; i++) {
    uint64_t tick = e->tick;
    double release = e->pace_anchor + (double)(tick - e->pace_tick0) * P;
    sleep_until(release);
    fdi_status st = fdi_engine_tick(e);
    double end = now_s();
    e->pace_next = e->tick;
    for (int k = 0; k < e->n_tasks; k++) {
      fdi_task *t = &e->tasks[k];
      if (tick % t->ticks) continue;
      double late = end - (release + (double)t->ticks * P);
      if (late > 0.0) {
        t->overruns++;
        if (late > t->worst_late) t->worst_late = late;
      }
    }
    if (st != FDI_OK) return st;
    if (end > release + 2.0 * P) {
      e->pace_anchor = end;
      e->pace_tick0 = e->tick;
    }
  }
  return FDI_OK;
}

/* ---- Signals -------------------------------------------------------------------------------- */

static const char *port_name_at(const void *names, int i) {
  return ((const char *const *)names)[i];
}

fdi_status fdi_engine_find(fdi_engine *e, const char *name, fdi_ref *ref) {
  char bname[128], pname[128];
  int idx;
  const char *why;
  if (!e || !name || !ref) return FDI_ERR_ARG;
  if (fdi_parse_ref(name, bname, sizeof bname, pname, sizeof pname, &idx, &why)) {
    fdi_fmt(e->error, sizeof e->error, "signal '%s': %s", name, why);
    return FDI_ERR_ARG;
  }
  int bi = fdi_engine_find_block(e, bname);
  if (bi < 0) {
    fdi_fmt(e->error, sizeof e->error, "signal '%s': unknown block '%s'", name, bname);
    return FDI_ERR_NOT_FOUND;
  }
  const fdi_block *b = &e->blocks[bi];
  int width = 0, port = 0;
  for (int p = 0; p < b->type->n_outputs && !width; p++)
    if (strcmp(b->type->outputs[p].name, pname) == 0) port = p, width = b->out_width[p];
  for (int p = 0; p < b->type->n_inputs && !width; p++)
    if (strcmp(b->type->inputs[p].name, pname) == 0) port = -(p + 1), width = b->in_width[p];
  if (!width) {
    /* the nearest port name, outputs first: a slip (sp.OUTT) is named */
    int n_out = b->type->n_outputs, n = n_out + b->type->n_inputs;
    const char *names[64];
    for (int p = 0; p < n && p < 64; p++)
      names[p] = p < n_out ? b->type->outputs[p].name : b->type->inputs[p - n_out].name;
    const char *near = fdi_nearest(pname, n < 64 ? n : 64, port_name_at, names);
    fdi_fmt(e->error, sizeof e->error, "signal '%s': block '%s' (%s) has no port '%s'%s%s%s", name,
            bname, b->type->name, pname, near ? " (did you mean '" : "", near ? near : "",
            near ? "'?)" : "");
    return FDI_ERR_NOT_FOUND;
  }
  if (idx < 0) idx = 0;
  if (idx >= width) {
    fdi_fmt(e->error, sizeof e->error, "signal '%s': index %d out of range (width %d)", name, idx,
            width);
    return FDI_ERR_NOT_FOUND;
  }
  *ref = (fdi_ref){.block = bi, .port = port, .element = idx};
  return FDI_OK;
}

const char *fdi_engine_label(const fdi_engine *e, fdi_ref r) {
  for (int i = 0; e && i < e->n_labels; i++) {
    const fdi_ref *l = &e->labels[i].ref;
    if (l->block == r.block && l->port == r.port && l->element == r.element)
      return e->labels[i].text;
  }
  return NULL;
}

int fdi_engine_port_width(const fdi_engine *e, fdi_ref r) {
  if (!e || r.block < 0 || r.block >= e->n_blocks) return 0;
  const fdi_block *b = &e->blocks[r.block];
  if (r.port >= 0) return r.port < b->type->n_outputs ? b->out_width[r.port] : 0;
  int in = -r.port - 1;
  return in < b->type->n_inputs ? b->in_width[in] : 0;
}

static fdi_signal *ref_ptr(const fdi_engine *e, fdi_ref r) {
  if (!e || r.block < 0 || r.block >= e->n_blocks) return NULL;
  const fdi_block *b = &e->blocks[r.block];
  if (r.port >= 0) {
    if (r.port >= b->type->n_outputs || r.element < 0 || r.element >= b->out_width[r.port])
      return NULL;
    return &b->out[r.port][r.element];
  }
  int p = -(r.port + 1);
  if (p >= b->type->n_inputs || r.element < 0 || r.element >= b->in_width[p]) return NULL;
  return &b->in[p][r.element];
}

fdi_signal fdi_engine_read(const fdi_engine *e, fdi_ref ref) {
  const fdi_signal *s = ref_ptr(e, ref);
  return s ? *s : (fdi_signal){.v = NAN, .q = FDI_BAD};
}

fdi_status fdi_engine_write(fdi_engine *e, fdi_ref ref, double value, fdi_quality q) {
  fdi_signal *s = ref_ptr(e, ref);
  if (!s) return FDI_ERR_ARG;
  const fdi_host_input_ops *hi = e->blocks[ref.block].type->host_input;
  if (!hi || ref.port < 0) {
    fdi_fmt(e->error, sizeof e->error,
            "block '%s' is not an `input` block (a host input): only their outputs "
            "are written by the host",
            e->blocks[ref.block].name);
    return FDI_ERR_ARG;
  }
  if ((unsigned)q > FDI_BAD) return FDI_ERR_ARG;
  s->v = value;
  s->q = (uint8_t)q;
  /* Not finite, or outside the block's lo/hi: stored, but BAD, so that no block takes it. */
  if (hi->refuses && hi->refuses(e->blocks[ref.block].params, ref.element, value)) s->q = FDI_BAD;
  return FDI_OK;
}

/* ---- Introspection -------------------------------------------------------------------------- */

double fdi_engine_time(const fdi_engine *e) { return (double)e->tick * e->base_tick; }
double fdi_engine_base_tick(const fdi_engine *e) { return e->base_tick; }
uint64_t fdi_engine_seed(const fdi_engine *e) { return e->seed; }
const char *fdi_engine_error(const fdi_engine *e) { return e ? e->error : "no engine"; }
int fdi_engine_block_count(const fdi_engine *e) { return e ? e->n_blocks : 0; }

size_t fdi_engine_block_memory(const fdi_engine *e, int block) {
  if (!e || block < 0 || block >= e->n_blocks) return 0;
  const fdi_block *b = &e->blocks[block];
  const fdi_block_type *t = b->type;
  size_t n = sizeof *b + (t->state_size ? t->state_size : 1) + b->extra_size + strlen(b->name) + 1;
  n += (size_t)t->n_params * (sizeof(fdi_param_value) + sizeof(int));
  for (int p = 0; p < t->n_params; p++)
    if (b->param_line[p] && t->params[p].kind == FDI_PARAM_REAL_ARRAY)
      n += (size_t)b->params[p].len * sizeof(double);
  for (int p = 0; p < t->n_inputs; p++)
    n += (size_t)b->in_width[p] * sizeof(fdi_signal) + sizeof(int) + sizeof(void *) + 1;
  for (int p = 0; p < t->n_outputs; p++)
    n += (size_t)b->out_width[p] * sizeof(fdi_signal) + sizeof(int) + sizeof(void *);
  n += (size_t)b->copy_count * sizeof(fdi_copy);
  return n;
}

void *fdi_engine_block_state(const fdi_engine *e, int block) {
  return e && block >= 0 && block < e->n_blocks ? e->blocks[block].state : NULL;
}

const char *fdi_engine_block_name(const fdi_engine *e, int block) {
  return e && block >= 0 && block < e->n_blocks ? e->blocks[block].name : NULL;
}

const fdi_block_type *fdi_engine_block_type(const fdi_engine *e, int block) {
  return e && block >= 0 && block < e->n_blocks ? e->blocks[block].type : NULL;
}

int fdi_engine_task_count(const fdi_engine *e) { return e ? e->n_tasks : 0; }

int fdi_engine_find_task(const fdi_engine *e, const char *name) {
  for (int k = 0; e && name && k < e->n_tasks; k++)
    if (strcmp(e->tasks[k].name, name) == 0) return k;
  return -1;
}

fdi_status fdi_engine_task_info(const fdi_engine *e, int task, fdi_task_info *info) {
  if (!e || !info || task < 0 || task >= e->n_tasks) return FDI_ERR_ARG;
  const fdi_task *t = &e->tasks[task];
  *info = (fdi_task_info){
      .name = t->name, .period = t->period, .ticks = t->ticks, .n_blocks = t->n, .order = t->order};
  return FDI_OK;
}

fdi_status fdi_engine_task_stats(const fdi_engine *e, int task, fdi_task_stats *st) {
  if (!e || !st || task < 0 || task >= e->n_tasks) return FDI_ERR_ARG;
  const fdi_task *t = &e->tasks[task];
  *st = (fdi_task_stats){.scans = t->scans,
                         .exec_min = t->exec_min,
                         .exec_mean = t->timed ? t->exec_sum / (double)t->timed : 0.0,
                         .exec_max = t->exec_max,
                         .overruns = t->overruns,
                         .worst_late = t->worst_late,
                         .timed = t->timed};
  return FDI_OK;
}

int fdi_engine_record_count(const fdi_engine *e) { return e ? e->n_record : 0; }

const char *fdi_engine_record_name(const fdi_engine *e, int i) {
  return e && i >= 0 && i < e->n_record ? e->record[i] : NULL;
}

uint64_t fdi_engine_sim_ticks(const fdi_engine *e) { return e ? e->sim_ticks : 0; }

/* ---- Freeing -------------------------------------------------------------------------------- */

void fdi_engine_free(fdi_engine *e) {
  if (!e) return;
  free(e->name_index);
  for (int i = 0; i < e->n_writes; i++) free(e->writes[i]);
  free(e->writes);
  for (int i = 0; i < e->n_retired; i++) free(e->retired[i]);
  free(e->retired);
  /* A load that ran out of memory may leave a count set and its array NULL: each is checked. */
  for (int i = 0; e->labels && i < e->n_labels; i++) free(e->labels[i].text);
  free(e->labels);
  for (int i = 0; e->blocks && i < e->n_blocks; i++) {
    fdi_block *b = &e->blocks[i];
    if (b->params && b->param_line && b->type) { /* a load that ran out of memory may
                                                  * have left either one NULL */
      for (int p = 0; p < b->type->n_params; p++) {
        const fdi_param_desc *d = &b->type->params[p];
        if (!b->param_line[p]) continue; /* defaults point into the descriptor */
        if (d->kind == FDI_PARAM_REAL_ARRAY) free((void *)b->params[p].array);
        if (d->kind == FDI_PARAM_STRING_ARRAY) free((void *)b->params[p].strings);
        if (d->kind == FDI_PARAM_STRING || d->kind == FDI_PARAM_ENUM)
          free((void *)b->params[p].string);
      }
    }
    if (b->initialized && b->type->destroy) b->type->destroy(b->state);
    if (b->in)
      for (int p = 0; p < b->type->n_inputs; p++) free(b->in[p]);
    if (b->out)
      for (int p = 0; p < b->type->n_outputs; p++) free(b->out[p]);
    free(b->name), free(b->params), free(b->param_line), free(b->in_width), free(b->out_width);
    free(b->in), free(b->out), free(b->in_connected), free(b->state), free(b->extra);
  }
  free(e->blocks);
  free(e->copies);
  for (int k = 0; e->tasks && k < e->n_tasks; k++)
    free(e->tasks[k].name), free(e->tasks[k].order), free(e->tasks[k].latch);
  free(e->tasks);
  for (int i = 0; e->record && i < e->n_record; i++) free(e->record[i]);
  free(e->record);
  if (e->own_reg) fdi_registry_free(e->reg);
  free(e);
}
