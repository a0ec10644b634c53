/*
 * registry.c - the block types known to an engine: the built-ins, listed explicitly, the types
 * a library adds (the plants of libfdi-sim, by fdi_sim_add_types), plus the types of plugins
 * loaded with dlopen(). No registry is process-wide. Plugins stay open until the registry is freed,
 * since their descriptors live in them.
 */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "internal.h"

struct fdi_registry {
  const fdi_block_type **types;
  int n, cap;
  void **handles; /* dlopen handles */
  int n_handles, cap_handles;
};

static int grow(void **array, int *cap, int need, size_t elem) {
  if (need <= *cap) return 0;
  int ncap = *cap ? *cap * 2 : 16;
  while (ncap < need) ncap *= 2;
  void *p = realloc(*array, (size_t)ncap * elem);
  if (!p) return -1;
  *array = p;
  *cap = ncap;
  return 0;
}

fdi_registry *fdi_registry_new(void) {
  fdi_registry *reg = calloc(1, sizeof *reg);
  if (!reg) return NULL;
  for (int i = 0; i < fdi_builtin_count; i++) {
    const fdi_block_type *t = fdi_builtin_types[i];
    if (fdi_registry_add(reg, t, NULL, 0) != FDI_OK) {
      fdi_registry_free(reg);
      return NULL;
    }
  }
  return reg;
}

void fdi_registry_free(fdi_registry *reg) {
  if (!reg) return;
  free(reg->types);
  for (int i = 0; i < reg->n_handles; i++) dlclose(reg->handles[i]);
  free(reg->handles);
  free(reg);
}

/* Checks that a descriptor is complete, so the engine never meets a NULL it would call. */
static fdi_status check_type(const fdi_block_type *t, char *err, size_t len) {
  const char *what = NULL;
  if (!t->name || !*t->name)
    what = "has no name";
  else if (!t->init || !t->step)
    what = "lacks an init or step function";
  else if ((t->n_inputs && !t->inputs) || (t->n_outputs && !t->outputs) ||
           (t->n_params && !t->params))
    what = "declares ports or parameters it does not list";
  else if (t->n_inputs < 0 || t->n_outputs < 0 || t->n_params < 0)
    what = "has a negative count";
  if (what) {
    fdi_fmt(err, len, "block type '%s' %s", t->name ? t->name : "?", what);
    return FDI_ERR_ARG;
  }
  for (int dir = 0; dir < 2; dir++)
    for (int i = 0; i < (dir ? t->n_outputs : t->n_inputs); i++)
      if (!(dir ? t->outputs : t->inputs)[i].name) {
        fdi_fmt(err, len, "block type '%s': %s %d has no name", t->name, dir ? "output" : "input",
                i);
        return FDI_ERR_ARG;
      }
  for (int i = 0; i < t->n_params; i++) {
    const fdi_param_desc *p = &t->params[i];
    if (!p->name || (p->kind == FDI_PARAM_ENUM && !p->enum_values)) {
      fdi_fmt(err, len, "block type '%s': parameter %d is incomplete", t->name, i);
      return FDI_ERR_ARG;
    }
  }
  return FDI_OK;
}

fdi_status fdi_registry_add(fdi_registry *reg, const fdi_block_type *type, char *err, size_t len) {
  if (!reg || !type) {
    fdi_fmt(err, len, "fdi_registry_add: NULL argument");
    return FDI_ERR_ARG;
  }
  fdi_status st = check_type(type, err, len);
  if (st != FDI_OK) return st;
  if (fdi_registry_find(reg, type->name)) {
    fdi_fmt(err, len, "duplicate block type '%s': a type of that name is already registered",
            type->name);
    return FDI_ERR_ARG;
  }
  if (grow((void **)&reg->types, &reg->cap, reg->n + 1, sizeof *reg->types)) {
    fdi_fmt(err, len, "out of memory");
    return FDI_ERR_NOMEM;
  }
  reg->types[reg->n++] = type;
  return FDI_OK;
}

fdi_status fdi_registry_load_plugin(fdi_registry *reg, const char *path, char *err, size_t len) {
  /* dlopen() searches the library path for a bare name; make a relative path explicit. */
  char buf[4096];
  if (!strchr(path, '/')) {
    snprintf(buf, sizeof buf, "./%s", path);
    path = buf;
  }
  void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (!h) {
    fdi_fmt(err, len, "cannot load plugin '%s': %s", path, dlerror());
    return FDI_ERR_PLUGIN;
  }
  for (int i = 0; i < reg->n_handles; i++)
    if (reg->handles[i] == h) { /* already loaded into this registry (a config loaded again) */
      dlclose(h);
      return FDI_OK;
    }
  fdi_plugin_entry_fn entry;
  /* POSIX sanctions this conversion for dlsym() results. */
  *(void **)&entry = dlsym(h, FDI_PLUGIN_ENTRY);
  if (!entry) {
    fdi_fmt(err, len, "plugin '%s' has no entry point %s()", path, FDI_PLUGIN_ENTRY);
    dlclose(h);
    return FDI_ERR_PLUGIN;
  }
  const fdi_plugin *pl = entry();
  if (!pl) {
    fdi_fmt(err, len, "plugin '%s': %s() returned NULL", path, FDI_PLUGIN_ENTRY);
    dlclose(h);
    return FDI_ERR_PLUGIN;
  }
  if (pl->abi_version != FDI_ABI_VERSION) {
    fdi_fmt(err, len,
            "plugin '%s' was built for block ABI version %u, this program has %u: rebuild it", path,
            (unsigned)pl->abi_version, (unsigned)FDI_ABI_VERSION);
    dlclose(h);
    return FDI_ERR_PLUGIN;
  }
  /* What the plugin hands back is checked before it is used: a count without a table, or a
   * count no table could have, is refused. */
  if (pl->n_types < 0 || pl->n_types > 4096 || (pl->n_types > 0 && !pl->types)) {
    fdi_fmt(err, len, "plugin '%s': %s() returned %d types and %s", path, FDI_PLUGIN_ENTRY,
            pl->n_types, pl->types ? "a table" : "no table of them (types = NULL)");
    dlclose(h);
    return FDI_ERR_PLUGIN;
  }
  /* Check every type before adding any, so a refused plugin leaves the registry unchanged. */
  for (int i = 0; i < pl->n_types; i++) {
    const fdi_block_type *t = pl->types[i];
    char sub[FDI_ERR_LEN];
    fdi_status st = t ? check_type(t, sub, sizeof sub) : FDI_ERR_ARG;
    if (st == FDI_OK && fdi_registry_find(reg, t->name)) {
      snprintf(sub, sizeof sub,
               "duplicate block type '%s': a type of that name is already registered", t->name);
      st = FDI_ERR_ARG;
    }
    for (int j = 0; st == FDI_OK && j < i; j++)
      if (strcmp(pl->types[j]->name, t->name) == 0) {
        snprintf(sub, sizeof sub, "block type '%s' is listed twice", t->name);
        st = FDI_ERR_ARG;
      }
    if (st != FDI_OK) {
      fdi_fmt(err, len, "plugin '%s': %s", path, t ? sub : "NULL type pointer");
      dlclose(h);
      return FDI_ERR_PLUGIN;
    }
  }
  if (grow((void **)&reg->handles, &reg->cap_handles, reg->n_handles + 1, sizeof(void *)) ||
      grow((void **)&reg->types, &reg->cap, reg->n + pl->n_types, sizeof *reg->types)) {
    fdi_fmt(err, len, "out of memory");
    dlclose(h);
    return FDI_ERR_NOMEM;
  }
  reg->handles[reg->n_handles++] = h;
  for (int i = 0; i < pl->n_types; i++) reg->types[reg->n++] = pl->types[i];
  return FDI_OK;
}

int fdi_registry_count(const fdi_registry *reg) { return reg ? reg->n : 0; }

const fdi_block_type *fdi_registry_at(const fdi_registry *reg, int i) {
  return reg && i >= 0 && i < reg->n ? reg->types[i] : NULL;
}

const fdi_block_type *fdi_registry_find(const fdi_registry *reg, const char *name) {
  if (!reg || !name) return NULL;
  for (int i = 0; i < reg->n; i++)
    if (strcmp(reg->types[i]->name, name) == 0) return reg->types[i];
  return NULL;
}
