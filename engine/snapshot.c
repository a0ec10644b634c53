/*
 * snapshot.c - a running diagram's state written to a file and read back into a fresh engine of
 * the same config: a warm restart (docs/engine.md, "Snapshots").
 *
 * The file (host byte order; the header says which, and a snapshot from a host of another order
 * or double size is refused):
 *   "FDISNAP\n", u32 format (1), u32 0x01020304, u32 sizeof(double), u32 blocks, u32 tasks,
 *   u64 fingerprint of the config, u64 tick, per task u64 scans, u32 writes and each write
 *   ("block.param=value" made while running, u32 length and the text; restore makes them
 *   again before it compares the fingerprint),
 *   per block: u32 name length and the name, u32 type length and the type, u64 state size,
 *   u64 extra size, u64 signals (inputs then outputs, each a double and a quality byte),
 *   the signals, the state, the extra memory, u64 capability size and its bytes.
 *
 * A block's state and memory are saved as bytes. What in them is an address (a pointer into the
 * block's memory or its parameters, set by init) belongs to the process that wrote it; restore
 * finds those words by initialising a shadow of the block, with every address init can see moved
 * (its memory, its parameters, its widths, its name), and comparing it with the fresh block: the
 * words that differ are addresses and keep the fresh block's values, every other byte is the
 * snapshot's. So a block needs nothing for its state to be saved, provided it follows the rule
 * of docs/writing-blocks.md: pointers set by init only, into what the engine gave it.
 */
#include <errno.h>
#include <stdlib.h>
#include <string.h>

#include "engine_internal.h"

static const char magic[8] = {'F', 'D', 'I', 'S', 'N', 'A', 'P', '\n'};
enum { FORMAT = 1 };

/* ---- the config's fingerprint: names, types, parameters, widths, tasks and wiring ----------- */

static void fnv(uint64_t *h, const void *p, size_t n) {
  const unsigned char *c = p;
  for (size_t i = 0; i < n; i++) *h = (*h ^ c[i]) * 0x100000001b3ull;
}
static void fnv_str(uint64_t *h, const char *s) { fnv(h, s ? s : "", strlen(s ? s : "") + 1); }

/* Where a copy's source lies: its block, port and element (the wiring, by index). */
static void source_of(const fdi_engine *e, const fdi_signal *src, int *blk, int *port, int *el) {
  *blk = *port = *el = -1;
  for (int i = 0; i < e->n_blocks; i++) {
    const fdi_block *b = &e->blocks[i];
    for (int p = 0; p < b->type->n_outputs; p++)
      if (src >= b->out[p] && src < b->out[p] + b->out_width[p]) {
        *blk = i, *port = p, *el = (int)(src - b->out[p]);
        return;
      }
  }
}

static uint64_t fingerprint(const fdi_engine *e) {
  uint64_t h = 0xcbf29ce484222325ull;
  fnv(&h, &e->base_tick, sizeof e->base_tick);
  fnv(&h, &e->seed, sizeof e->seed);
  for (int k = 0; k < e->n_tasks; k++) fnv(&h, &e->tasks[k].ticks, sizeof e->tasks[k].ticks);
  for (int i = 0; i < e->n_blocks; i++) {
    const fdi_block *b = &e->blocks[i];
    fnv_str(&h, b->name), fnv_str(&h, b->type->name);
    fnv(&h, &b->task, sizeof b->task);
    for (int p = 0; p < b->type->n_inputs; p++) fnv(&h, &b->in_width[p], sizeof(int));
    for (int p = 0; p < b->type->n_outputs; p++) fnv(&h, &b->out_width[p], sizeof(int));
    for (int j = 0; j < b->type->n_params; j++) {
      const fdi_param_value *v = &b->params[j];
      fnv(&h, &v->real, sizeof v->real), fnv(&h, &v->integer, sizeof v->integer);
      fnv_str(&h, v->string);
      if (v->array) fnv(&h, v->array, (size_t)v->len * sizeof(double));
      for (int k = 0; v->strings && k < v->len; k++) fnv_str(&h, v->strings[k]);
    }
  }
  for (int c = 0; c < e->n_copies; c++) {
    int src[3];
    source_of(e, e->copies[c].src, &src[0], &src[1], &src[2]);
    fnv(&h, src, sizeof src);
  }
  return h;
}

/* ---- writing ------------------------------------------------------------------------------- */

static int put(FILE *f, const void *p, size_t n) { return n == 0 || fwrite(p, 1, n, f) == n; }
static int put32(FILE *f, uint32_t v) { return put(f, &v, sizeof v); }
static int put64(FILE *f, uint64_t v) { return put(f, &v, sizeof v); }

static int put_signals(FILE *f, fdi_signal *const *ports, const int *width, int n) {
  for (int p = 0; p < n; p++)
    for (int k = 0; k < width[p]; k++)
      if (!put(f, &ports[p][k].v, sizeof(double)) || !put(f, &ports[p][k].q, 1)) return 0;
  return 1;
}

static long signal_count(const fdi_block *b) {
  long n = 0;
  for (int p = 0; p < b->type->n_inputs; p++) n += b->in_width[p];
  for (int p = 0; p < b->type->n_outputs; p++) n += b->out_width[p];
  return n;
}

fdi_status fdi_engine_snapshot(fdi_engine *e, FILE *f, char *err, size_t len) {
  if (e->faulted) {
    fdi_fmt(err, len, "no snapshot of a run a block stopped: %s", e->error);
    return FDI_ERR_RUNTIME;
  }
  int ok = put(f, magic, sizeof magic) && put32(f, FORMAT) && put32(f, 0x01020304u) &&
           put32(f, (uint32_t)sizeof(double)) && put32(f, (uint32_t)e->n_blocks) &&
           put32(f, (uint32_t)e->n_tasks) && put64(f, fingerprint(e)) && put64(f, e->tick);
  for (int k = 0; ok && k < e->n_tasks; k++) ok = put64(f, e->tasks[k].scans);
  ok = ok && put32(f, (uint32_t)e->n_writes);
  for (int w = 0; ok && w < e->n_writes; w++)
    ok = put32(f, (uint32_t)strlen(e->writes[w])) && put(f, e->writes[w], strlen(e->writes[w]));
  for (int i = 0; ok && i < e->n_blocks; i++) {
    fdi_block *b = &e->blocks[i];
    const fdi_block_type *t = b->type;
    size_t cap = t->snapshot ? t->snapshot->size(b->state) : 0;
    void *buf = cap ? malloc(cap) : NULL;
    if (cap && !buf) {
      fdi_fmt(err, len, "block '%s': out of memory for its %zu bytes of snapshot", b->name, cap);
      return FDI_ERR_RUNTIME;
    }
    if (cap) t->snapshot->save(b->state, buf);
    ok = put32(f, (uint32_t)strlen(b->name)) && put(f, b->name, strlen(b->name)) &&
         put32(f, (uint32_t)strlen(t->name)) && put(f, t->name, strlen(t->name)) &&
         put64(f, t->state_size) && put64(f, b->extra_size) &&
         put64(f, (uint64_t)signal_count(b)) && put_signals(f, b->in, b->in_width, t->n_inputs) &&
         put_signals(f, b->out, b->out_width, t->n_outputs) && put(f, b->state, t->state_size) &&
         put(f, b->extra, b->extra_size) && put64(f, cap) && put(f, buf, cap);
    free(buf);
  }
  if (!ok || fflush(f) != 0 || ferror(f)) {
    fdi_fmt(err, len, "the snapshot could not be written (disk full?)");
    return FDI_ERR_IO;
  }
  return FDI_OK;
}

fdi_status fdi_engine_snapshot_file(fdi_engine *e, const char *path, char *err, size_t len) {
  size_t n = strlen(path);
  char *tmp = malloc(n + 6);
  if (!tmp) {
    fdi_fmt(err, len, "out of memory");
    return FDI_ERR_NOMEM;
  }
  memcpy(tmp, path, n), memcpy(tmp + n, ".part", 6);
  FILE *f = fopen(tmp, "wb");
  fdi_status st = FDI_ERR_IO;
  if (!f) {
    fdi_fmt(err, len, "%s: %s", tmp, strerror(errno));
  } else {
    st = fdi_engine_snapshot(e, f, err, len);
    if (fclose(f) != 0 && st == FDI_OK) {
      fdi_fmt(err, len, "%s: %s", tmp, strerror(errno));
      st = FDI_ERR_IO;
    }
    if (st == FDI_OK && rename(tmp, path) != 0) {
      fdi_fmt(err, len, "cannot rename %s over %s: %s", tmp, path, strerror(errno));
      st = FDI_ERR_IO;
    }
    if (st != FDI_OK) remove(tmp);
  }
  free(tmp);
  return st;
}

/* ---- reading ------------------------------------------------------------------------------- */

static int get(FILE *f, void *p, size_t n) { return n == 0 || fread(p, 1, n, f) == n; }
static int get32(FILE *f, uint32_t *v) { return get(f, v, sizeof *v); }
static int get64(FILE *f, uint64_t *v) { return get(f, v, sizeof *v); }

/* A deep copy of a block's parameters: every array and string at a new address. */
static fdi_param_value *copy_params(const fdi_block *b) {
  int n = b->type->n_params;
  fdi_param_value *c = calloc((size_t)(n ? n : 1), sizeof *c);
  if (!c) return NULL;
  for (int j = 0; j < n; j++) {
    const fdi_param_value *v = &b->params[j];
    c[j] = *v;
    if (v->array) {
      double *a = malloc((size_t)(v->len ? v->len : 1) * sizeof(double));
      if (a) memcpy(a, v->array, (size_t)v->len * sizeof(double));
      c[j].array = a;
    }
    if (v->string) {
      char *s = malloc(strlen(v->string) + 1);
      if (s) strcpy(s, v->string);
      c[j].string = s;
    }
    if (v->strings) {
      const char **ss = calloc((size_t)(v->len ? v->len : 1), sizeof *ss);
      for (int k = 0; ss && k < v->len; k++) {
        char *s = malloc(strlen(v->strings[k]) + 1);
        if (s) strcpy(s, v->strings[k]);
        ss[k] = s;
      }
      c[j].strings = (const char *const *)ss;
    }
  }
  return c;
}

static void free_params(fdi_param_value *c, int n) {
  for (int j = 0; c && j < n; j++) {
    free((void *)c[j].array), free((void *)c[j].string);
    for (int k = 0; c[j].strings && k < c[j].len; k++) free((void *)c[j].strings[k]);
    free((void *)c[j].strings);
  }
  free(c);
}

/* Marks in mask (one byte per byte of state, then of extra) the words that hold addresses: those
 * a shadow initialisation, with every address moved, sets differently. 0, or -1 when the shadow
 * could not be made. */
static int address_words(const fdi_block *b, unsigned char *mask) {
  const fdi_block_type *t = b->type;
  size_t ns = t->state_size, nx = b->extra_size;
  int nin = t->n_inputs, nout = t->n_outputs, ok = 0;
  void *state = calloc(1, ns ? ns : 1), *extra = nx ? calloc(1, nx) : NULL;
  fdi_param_value *params = copy_params(b);
  int *inw = calloc((size_t)nin + 1, sizeof(int)), *outw = calloc((size_t)nout + 1, sizeof(int));
  fdi_signal **out = calloc((size_t)nout + 1, sizeof *out);
  char *name = malloc(strlen(b->name) + 1);
  int good = state && (!nx || extra) && params && inw && outw && out && name;
  for (int p = 0; good && p < nout; p++)
    good = (out[p] = calloc((size_t)b->out_width[p] + 1, sizeof(fdi_signal))) != NULL;
  if (good) {
    memcpy(inw, b->in_width, (size_t)nin * sizeof(int));
    memcpy(outw, b->out_width, (size_t)nout * sizeof(int));
    strcpy(name, b->name);
    char msg[8];
    fdi_init_ctx ctx = {.instance = name,
                        .params = params,
                        .in_width = inw,
                        .out_width = outw,
                        .dt = b->io.dt,
                        .seed = b->seed,
                        .extra = extra,
                        .out = out,
                        .bad_param = -1,
                        .msg = msg,
                        .msg_len = sizeof msg};
    if (t->init(state, &ctx) == FDI_OK) {
      const unsigned char *fresh[2] = {b->state, b->extra}, *shadow[2] = {state, extra};
      size_t size[2] = {ns, nx};
      for (int r = 0, at = 0; r < 2; at += (int)size[r], r++)
        for (size_t w = 0; w + sizeof(void *) <= size[r]; w += sizeof(void *))
          if (memcmp(fresh[r] + w, shadow[r] + w, sizeof(void *)) != 0)
            memset(mask + at + w, 1, sizeof(void *));
      if (t->destroy) t->destroy(state);
      ok = 1;
    }
  }
  for (int p = 0; out && p < nout; p++) free(out[p]);
  free(out), free(inw), free(outw), free(name), free(state), free(extra);
  free_params(params, t->n_params);
  return ok ? 0 : -1;
}

static fdi_status refuse(char *err, size_t len, const char *what) {
  fdi_fmt(err, len, "%s", what);
  return FDI_ERR_CONFIG;
}

static int get_signals(FILE *f, fdi_signal *const *ports, const int *width, int n) {
  for (int p = 0; p < n; p++)
    for (int k = 0; k < width[p]; k++)
      if (!get(f, &ports[p][k].v, sizeof(double)) || !get(f, &ports[p][k].q, 1)) return 0;
  return 1;
}

/* One block's record, checked against the block, into it; mask: its address words (computed
 * before the snapshot's writes were made again, from the block as loaded). */
static fdi_status restore_block(FILE *f, fdi_block *b, const unsigned char *mask, char *err,
                                size_t len) {
  const fdi_block_type *t = b->type;
  char name[256], type[256];
  uint32_t nl, tl;
  uint64_t ss, xs, sig, cap;
  if (!get32(f, &nl) || nl >= sizeof name || !get(f, name, nl) || !get32(f, &tl) ||
      tl >= sizeof type || !get(f, type, tl))
    return refuse(err, len, "the snapshot is truncated or damaged");
  name[nl] = type[tl] = '\0';
  if (strcmp(name, b->name) != 0 || strcmp(type, t->name) != 0) {
    fdi_fmt(err, len,
            "the snapshot has block '%s' (%s) where this config has '%s' (%s): it was "
            "taken of another configuration",
            name, type, b->name, t->name);
    return FDI_ERR_CONFIG;
  }
  if (!get64(f, &ss) || !get64(f, &xs) || !get64(f, &sig))
    return refuse(err, len, "the snapshot is truncated or damaged");
  if (ss != t->state_size) {
    fdi_fmt(err, len,
            "block '%s' (%s): its state is %zu bytes in this build, %llu in the "
            "snapshot: another version of the block",
            b->name, t->name, t->state_size, (unsigned long long)ss);
    return FDI_ERR_CONFIG;
  }
  if (xs != b->extra_size || sig != (uint64_t)signal_count(b)) {
    fdi_fmt(err, len,
            "block '%s' (%s): its memory is %zu bytes and %ld signals here, %llu and "
            "%llu in the snapshot: another configuration or version",
            b->name, t->name, b->extra_size, signal_count(b), (unsigned long long)xs,
            (unsigned long long)sig);
    return FDI_ERR_CONFIG;
  }
  unsigned char *bytes = malloc(ss + xs + 1);
  if (!mask || !bytes) {
    free(bytes);
    fdi_fmt(err, len, "block '%s' (%s): cannot rebuild its addresses", b->name, t->name);
    return FDI_ERR_RUNTIME;
  }
  fdi_status st = FDI_OK;
  if (!get_signals(f, b->in, b->in_width, t->n_inputs) ||
      !get_signals(f, b->out, b->out_width, t->n_outputs) || !get(f, bytes, ss + xs) ||
      !get64(f, &cap)) {
    st = refuse(err, len, "the snapshot is truncated or damaged");
  } else {
    unsigned char *state = b->state, *extra = b->extra;
    for (size_t i = 0; i < ss; i++)
      if (!mask[i]) state[i] = bytes[i];
    for (size_t i = 0; i < xs; i++)
      if (!mask[ss + i]) extra[i] = bytes[ss + i];
    if (cap && !t->snapshot) {
      st = refuse(err, len, "the snapshot carries solver state a block here does not take");
    } else if (t->snapshot) {
      void *buf = malloc(cap ? cap : 1);
      if (!buf || !get(f, buf, cap))
        st = refuse(err, len, "the snapshot is truncated or damaged");
      else
        st = t->snapshot->restore(b->state, buf, cap, err, len);
      free(buf);
    }
  }
  free(bytes);
  return st;
}

/* Every block's address words, from the blocks as loaded (NULL entries: out of memory). */
static unsigned char **all_masks(const fdi_engine *e) {
  unsigned char **m = calloc((size_t)e->n_blocks + 1, sizeof *m);
  for (int i = 0; m && i < e->n_blocks; i++) {
    const fdi_block *b = &e->blocks[i];
    m[i] = calloc(1, b->type->state_size + b->extra_size + 1);
    if (m[i] && address_words(b, m[i]) != 0) free(m[i]), m[i] = NULL;
  }
  return m;
}

static void free_masks(unsigned char **m, int n) {
  for (int i = 0; m && i < n; i++) free(m[i]);
  free(m);
}

fdi_status fdi_engine_restore(fdi_engine *e, FILE *f, char *err, size_t len) {
  char m[sizeof magic];
  uint32_t format, order, dsize, nb, nt;
  uint64_t fp, tick;
  if (e->tick != 0)
    return refuse(err, len, "a snapshot is restored into a freshly loaded diagram (this one ran)");
  if (!get(f, m, sizeof m) || memcmp(m, magic, sizeof magic) != 0)
    return refuse(err, len, "not a snapshot of this program (no FDISNAP header)");
  if (!get32(f, &format) || format != FORMAT) {
    fdi_fmt(err, len, "snapshot format %u: this program reads format %d", format, FORMAT);
    return FDI_ERR_CONFIG;
  }
  if (!get32(f, &order) || order != 0x01020304u || !get32(f, &dsize) || dsize != sizeof(double))
    return refuse(err, len, "the snapshot was written on a host of another byte order");
  if (!get32(f, &nb) || !get32(f, &nt) || !get64(f, &fp) || !get64(f, &tick))
    return refuse(err, len, "the snapshot is truncated or damaged");
  if (nb != (uint32_t)e->n_blocks || nt != (uint32_t)e->n_tasks) {
    fdi_fmt(err, len,
            "the snapshot has %u blocks in %u tasks, this config %d in %d: it was taken "
            "of another configuration",
            nb, nt, e->n_blocks, e->n_tasks);
    return FDI_ERR_CONFIG;
  }
  uint64_t *scans = calloc(nt + 1, sizeof *scans);
  if (!scans) return refuse(err, len, "out of memory");
  for (uint32_t k = 0; k < nt; k++)
    if (!get64(f, &scans[k])) {
      free(scans);
      return refuse(err, len, "the snapshot is truncated or damaged");
    }
  /* the addresses first, from the blocks as loaded; then the writes made while the saved run
   * ran, made again: its parameters are the config's then */
  unsigned char **masks = all_masks(e);
  if (!masks) {
    free(scans);
    return refuse(err, len, "out of memory");
  }
  uint32_t nw;
  fdi_status ws = get32(f, &nw) ? FDI_OK : FDI_ERR_CONFIG;
  for (uint32_t w = 0; ws == FDI_OK && w < nw; w++) {
    uint32_t wl;
    char text[4096], why[FDI_ERR_LEN];
    if (!get32(f, &wl) || wl >= sizeof text || !get(f, text, wl)) {
      ws = FDI_ERR_CONFIG;
      break;
    }
    text[wl] = '\0';
    if (fdi_restore_param(e, text, why, sizeof why) != FDI_OK) {
      fdi_fmt(err, len, "the snapshot's write %s is refused here: %s", text, why);
      fdi_engine_reset(e);
      free(scans), free_masks(masks, e->n_blocks);
      return FDI_ERR_CONFIG;
    }
  }
  if (ws != FDI_OK) {
    free(scans), free_masks(masks, e->n_blocks);
    return refuse(err, len, "the snapshot is truncated or damaged");
  }
  if (fp != fingerprint(e)) {
    /* name the first difference a block record shows, else say the parameters or wiring */
    fdi_status st = FDI_OK;
    for (int i = 0; i < e->n_blocks && st == FDI_OK; i++)
      st = restore_block(f, &e->blocks[i], masks[i], err, len);
    if (st == FDI_OK)
      fdi_fmt(err, len,
              "the snapshot was taken of another configuration: the parameters, the "
              "seed or the wiring differ");
    fdi_engine_reset(e);
    free(scans), free_masks(masks, e->n_blocks);
    return FDI_ERR_CONFIG;
  }
  for (int i = 0; i < e->n_blocks; i++) {
    fdi_status st = restore_block(f, &e->blocks[i], masks[i], err, len);
    if (st != FDI_OK) {
      fdi_engine_reset(e); /* nothing half restored */
      free(scans), free_masks(masks, e->n_blocks);
      return st;
    }
  }
  free_masks(masks, e->n_blocks);
  e->tick = tick;
  for (uint32_t k = 0; k < nt; k++) e->tasks[k].scans = scans[k];
  free(scans);
  return FDI_OK;
}
