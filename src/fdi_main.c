/*
 * fdi - the command-line program: subcommands in the manner of git.
 *
 * Exit status: 0 success, 1 a run stopped by a block fault or an output error, 2 wrong usage,
 * 3 an invalid config or plugin.
 */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <signal.h>
#include <unistd.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fdi/fdi.h"
#include "fdi/plant.h"
#include "fmea.h"
#include "tree.h"
#include "fdi/alarm_watch.h"
#include "fdi/csv.h"
#include "identify.h"
#include "fdi/live.h"
#include "fdi/sim.h"
#include "mc.h"

enum { EXIT_RUN = 1, EXIT_USAGE = 2, EXIT_CONFIG = 3 };

static const char *const main_usage =
    "usage: fdi <command> [options]\n"
    "\n"
    "Function blocks for control and model-based fault detection, wired by a config file.\n"
    "\n"
    "commands:\n"
    "  blocks     list the block types with their ports and parameters\n"
    "  check      validate a config and print the execution order of each task\n"
    "  sim        run a config in virtual time and write chosen signals as CSV\n"
    "  linearize  linearise a plant block at its initial state, as JSON\n"
    "  plant      run a plant config as its own process, exchanging signals over LCM\n"
    "  run        run a diagram live against a plant over LCM\n"
    "  alarm      acknowledge, shelve, ... a live diagram's alarms, or list them (over LCM)\n"
    "  keygen     write a key file for authenticated live runs (docs/security.md)\n"
    "  mc         run a Monte-Carlo study over fault scenarios and seeds, on all cores\n"
    "  identify   identify a Takagi-Sugeno (ts) or fuzzy relational (frm) model from CSV\n"
    "  fmea       fault sensitivity analysis (normalised sensitivities, seed 002 table 1)\n"
    "  tree       learn a symptom tree's weights from fdi mc's per-run CSV (seed 003 fig. 6)\n"
    "  help       show the help of a command (fdi help sim)\n"
    "\n"
    "options: -h, --help (this text), -V, --version (the version)\n"
    "\n"
    "exit status: 0 success, 1 run stopped by a block fault, 2 usage error, 3 invalid config\n";

static const char *const blocks_usage =
    "usage: fdi blocks [--markdown] [--plugin PATH]... [TYPE]...\n"
    "\n"
    "Lists the block types: ports (name, width, unit) and parameters (kind, default, range).\n"
    "  -m, --markdown     print the reference as Markdown (docs/blocks.md is made this way)\n"
    "  -p, --plugin PATH  load a plugin first and list its types too\n"
    "  TYPE               list only these types\n";

static const char *const check_usage =
    "usage: fdi check [--set B.P=V]... CONFIG\n"
    "\n"
    "Loads CONFIG, reports the first error with its file and line, or prints each task with\n"
    "its period and the order its blocks run in.\n"
    "  -D, --set B.P=V      set parameter P of block B to V (config syntax), repeatable\n";

static const char *const sim_usage =
    "usage: fdi sim [options] CONFIG [SIGNAL]...\n"
    "\n"
    "Runs CONFIG for a number of base ticks and writes a CSV row per tick: the time, then each\n"
    "SIGNAL (block.PORT or block.PORT[i]). Without SIGNALs, the config's sim.record is used.\n"
    "  -n, --ticks N        ticks to run (default: sim.ticks or sim.duration of the config)\n"
    "  -o, --output FILE    write the CSV to FILE (- or none: standard output); numbers in\n"
    "                       their shortest form that reads back exactly\n"
    "  -s, --seed N         override the config's seed\n"
    "  -q, --quality        add a quality column after each signal (0 GOOD, 1 UNCERTAIN, 2 BAD)\n"
    "  -r, --realtime[=X]   pace ticks by the wall clock, X times real time (default 1)\n"
    "  -S, --stats          print per-task scan statistics to standard error at the end\n"
    "  -v, --verbose        print each plant's CVODE statistics to standard error at the end\n"
    "  -D, --set B.P=V      set parameter P of block B to V (config syntax), repeatable\n"
    "      --onset S        a fault starts at S s: the alarm summary gives the delay after it\n"
    "                       and counts the alarms before it as false\n"
    "A run whose alarm blocks raised an alarm (or given --onset) ends with an alarm summary\n"
    "on standard error: the first alarm and the EEMUA 191 figures (docs/blocks/alarm.md).\n";

/* ---- fdi blocks ----------------------------------------------------------------------------- */

static const char *kind_str(fdi_param_kind k) {
  static const char *const names[] = {"real",   "int",    "bool",    "enum",
                                      "string", "real[]", "string[]"};
  return (unsigned)k < 7 ? names[k] : "?";
}

static void format_default(const fdi_param_desc *d, char *buf, size_t len) {
  if (d->required) {
    snprintf(buf, len, "required");
    return;
  }
  switch (d->kind) {
  case FDI_PARAM_REAL: snprintf(buf, len, "%g", d->def); break;
  case FDI_PARAM_INT: snprintf(buf, len, "%ld", (long)d->def); break;
  case FDI_PARAM_BOOL: snprintf(buf, len, "%s", d->def != 0.0 ? "true" : "false"); break;
  case FDI_PARAM_ENUM:
  case FDI_PARAM_STRING: snprintf(buf, len, "\"%s\"", d->def_str ? d->def_str : ""); break;
  case FDI_PARAM_REAL_ARRAY: {
    size_t n = (size_t)snprintf(buf, len, "[");
    for (int i = 0; i < d->def_array_len && n < len; i++)
      n += (size_t)snprintf(buf + n, len - n, "%s%g", i ? ", " : "", d->def_array[i]);
    if (n < len) snprintf(buf + n, len - n, "]");
    break;
  }
  case FDI_PARAM_STRING_ARRAY: snprintf(buf, len, "[]"); break;
  }
}

/* sep separates enum names: " | " in text, escaped for a Markdown table. */
static void format_range(const fdi_param_desc *d, char *buf, size_t len, const char *sep) {
  buf[0] = '\0';
  if (d->kind == FDI_PARAM_ENUM) {
    size_t n = 0;
    for (int i = 0; d->enum_values[i] && n < len; i++)
      n += (size_t)snprintf(buf + n, len - n, "%s%s", i ? sep : "", d->enum_values[i]);
    return;
  }
  int lo = d->limits & FDI_HAS_MIN, hi = d->limits & FDI_HAS_MAX;
  if (lo && hi)
    snprintf(buf, len, "%c%g, %g%c", d->limits & FDI_MIN_OPEN ? '(' : '[', d->min, d->max,
             d->limits & FDI_MAX_OPEN ? ')' : ']');
  else if (lo)
    snprintf(buf, len, "%s %g", d->limits & FDI_MIN_OPEN ? ">" : ">=", d->min);
  else if (hi)
    snprintf(buf, len, "%s %g", d->limits & FDI_MAX_OPEN ? "<" : "<=", d->max);
}

static void format_width(const fdi_port_desc *p, char *buf, size_t len) {
  if (p->width_of)
    snprintf(buf, len, "derived");
  else if (p->width_param)
    snprintf(buf, len, "%s", p->width_param);
  else
    snprintf(buf, len, "%d", p->width > 0 ? p->width : 1);
}

static const char *or_empty(const char *s) { return s ? s : ""; }

static void print_ports_md(const char *title, const fdi_port_desc *ports, int n, int inputs) {
  if (n == 0) return;
  printf("\n%s:\n\n| port | width | unit | %s | description |\n|---|---|---|---|---|\n", title,
         inputs ? "required" : "kind");
  for (int i = 0; i < n; i++) {
    char w[64];
    format_width(&ports[i], w, sizeof w);
    printf("| `%s` | %s | %s | %s | %s |\n", ports[i].name, w, or_empty(ports[i].unit),
           inputs ? (ports[i].optional ? "no" : "yes") : "output", or_empty(ports[i].description));
  }
}

static void print_type_md(const fdi_block_type *t) {
  printf("\n## `%s`\n\n%s.%s\n", t->name, t->summary,
         t->update ? " No direct feedthrough: may close a loop." : "");
  print_ports_md("Inputs", t->inputs, t->n_inputs, 1);
  print_ports_md("Outputs", t->outputs, t->n_outputs, 0);
  if (t->n_params) {
    printf("\nParameters:\n\n| name | kind | default | range | unit | description |\n"
           "|---|---|---|---|---|---|\n");
    for (int i = 0; i < t->n_params; i++) {
      const fdi_param_desc *d = &t->params[i];
      char def[128], range[256];
      format_default(d, def, sizeof def);
      format_range(d, range, sizeof range, " \\| ");
      printf("| `%s` | %s | %s | %s | %s | %s |\n", d->name, kind_str(d->kind), def, range,
             or_empty(d->unit), or_empty(d->description));
    }
  }
}

static void print_type_text(const fdi_block_type *t) {
  printf("%s - %s%s\n", t->name, t->summary, t->update ? " (no direct feedthrough)" : "");
  for (int dir = 0; dir < 2; dir++) {
    int n = dir ? t->n_outputs : t->n_inputs;
    for (int i = 0; i < n; i++) {
      const fdi_port_desc *p = dir ? &t->outputs[i] : &t->inputs[i];
      char w[64];
      format_width(p, w, sizeof w);
      printf("  %-3s %-10s [%s]%s%s%s  %s\n", dir ? "out" : "in", p->name, w,
             p->unit && *p->unit ? " " : "", or_empty(p->unit),
             !dir && p->optional ? " (optional)" : "", or_empty(p->description));
    }
  }
  for (int i = 0; i < t->n_params; i++) {
    const fdi_param_desc *d = &t->params[i];
    char def[128], range[256];
    format_default(d, def, sizeof def);
    format_range(d, range, sizeof range, " | ");
    printf("  par %-10s %-6s = %s%s%s%s%s  %s\n", d->name, kind_str(d->kind), def,
           range[0] ? " " : "", range, d->unit && *d->unit ? " " : "", or_empty(d->unit),
           or_empty(d->description));
  }
}

static int cmd_blocks(int argc, char **argv) {
  static const struct option opts[] = {{"markdown", no_argument, 0, 'm'},
                                       {"plugin", required_argument, 0, 'p'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
  int markdown = 0, c;
  fdi_registry *reg = fdi_registry_new();
  if (reg && fdi_sim_add_types(reg) != FDI_OK) fdi_registry_free(reg), reg = NULL;
  if (!reg) return EXIT_RUN;
  char err[FDI_ERR_LEN];
  while ((c = getopt_long(argc, argv, "mp:h", opts, NULL)) != -1) {
    switch (c) {
    case 'm': markdown = 1; break;
    case 'p':
      if (fdi_registry_load_plugin(reg, optarg, err, sizeof err) != FDI_OK) {
        fprintf(stderr, "fdi blocks: %s\n", err);
        fdi_registry_free(reg);
        return EXIT_CONFIG;
      }
      break;
    case 'h':
      fputs(blocks_usage, stdout);
      fdi_registry_free(reg);
      return 0;
    default:
      fputs(blocks_usage, stderr);
      fdi_registry_free(reg);
      return EXIT_USAGE;
    }
  }
  for (int i = optind; i < argc; i++)
    if (!fdi_registry_find(reg, argv[i])) {
      fprintf(stderr, "fdi blocks: unknown type '%s'\n", argv[i]);
      fdi_registry_free(reg);
      return EXIT_USAGE;
    }
  if (markdown)
    printf("# Block reference\n\nGenerated by `fdi blocks --markdown`; do not edit by hand.\n"
           "Widths name the parameter that sets them. Every block marks its outputs BAD when an\n"
           "input it needs is BAD or not finite; each type's module documents how it holds.\n");
  int first = 1;
  for (int i = 0; i < fdi_registry_count(reg); i++) {
    const fdi_block_type *t = fdi_registry_at(reg, i);
    int wanted = optind >= argc;
    for (int j = optind; j < argc; j++) wanted |= strcmp(argv[j], t->name) == 0;
    if (!wanted) continue;
    if (markdown) {
      print_type_md(t);
    } else {
      if (!first) putchar('\n');
      print_type_text(t);
    }
    first = 0;
  }
  fdi_registry_free(reg);
  return 0;
}

/* ---- fdi check ------------------------------------------------------------------------------ */

static int cmd_check(int argc, char **argv) {
  static const struct option opts[] = {
      {"set", required_argument, 0, 'D'}, {"help", no_argument, 0, 'h'}, {0, 0, 0, 0}};
  const char **sets = calloc((size_t)argc + 1, sizeof *sets);
  int n_sets = 0, c;
  if (!sets) return EXIT_RUN;
  while ((c = getopt_long(argc, argv, "D:h", opts, NULL)) != -1) {
    switch (c) {
    case 'D': sets[n_sets++] = optarg; break;
    case 'h':
      fputs(check_usage, stdout);
      free(sets);
      return 0;
    default:
      fputs(check_usage, stderr);
      free(sets);
      return EXIT_USAGE;
    }
  }
  if (argc - optind != 1) {
    fputs(check_usage, stderr);
    free(sets);
    return EXIT_USAGE;
  }
  const char *path = argv[optind];
  char err[FDI_ERR_LEN];
  fdi_load_options lo = {.overrides = sets, .n_overrides = n_sets, .add_types = fdi_sim_add_types};
  fdi_engine *e = fdi_engine_load(path, &lo, err, sizeof err);
  free(sets);
  if (!e) {
    fprintf(stderr, "%s\n", err);
    return EXIT_CONFIG;
  }
  printf("%s: ok: %d blocks, %d task%s, base tick %g s, seed %" PRIu64 "\n", path,
         fdi_engine_block_count(e), fdi_engine_task_count(e),
         fdi_engine_task_count(e) == 1 ? "" : "s", fdi_engine_base_tick(e), fdi_engine_seed(e));
  for (int k = 0; k < fdi_engine_task_count(e); k++) {
    fdi_task_info ti;
    fdi_engine_task_info(e, k, &ti);
    printf("task %s: period %g s (%" PRIu64 " tick%s), order:", ti.name, ti.period, ti.ticks,
           ti.ticks == 1 ? "" : "s");
    for (int i = 0; i < ti.n_blocks; i++)
      printf("%s %s", i ? " ->" : "", fdi_engine_block_name(e, ti.order[i]));
    putchar('\n');
  }
  fdi_engine_free(e);
  return 0;
}

/* ---- fdi sim -------------------------------------------------------------------------------- */

static int parse_u64(const char *s, uint64_t *out) {
  char *end;
  if (!s || !*s || *s == '-') return -1;
  unsigned long long v = strtoull(s, &end, 10);
  if (*end) return -1;
  *out = (uint64_t)v;
  return 0;
}

static int cmd_sim(int argc, char **argv) {
  static const struct option opts[] = {{"ticks", required_argument, 0, 'n'},
                                       {"output", required_argument, 0, 'o'},
                                       {"seed", required_argument, 0, 's'},
                                       {"quality", no_argument, 0, 'q'},
                                       {"realtime", optional_argument, 0, 'r'},
                                       {"stats", no_argument, 0, 'S'},
                                       {"verbose", no_argument, 0, 'v'},
                                       {"set", required_argument, 0, 'D'},
                                       {"onset", required_argument, 0, 'O'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
  uint64_t ticks = 0, seed = 0;
  const char **sets = calloc((size_t)argc + 1, sizeof *sets);
  int n_sets = 0;
  if (!sets) return EXIT_RUN;
  int have_ticks = 0, have_seed = 0, quality = 0, stats = 0, verbose = 0, c;
  double speed = 0.0, onset = NAN;
  const char *output = NULL;
  while ((c = getopt_long(argc, argv, "n:o:s:qr::SvD:O:h", opts, NULL)) != -1) {
    switch (c) {
    case 'v': verbose = 1; break;
    case 'O': {
      char *end;
      onset = strtod(optarg, &end);
      if (*end || !isfinite(onset)) {
        fprintf(stderr, "fdi sim: --onset wants a time in seconds, not '%s'\n", optarg);
        free(sets);
        return EXIT_USAGE;
      }
      break;
    }
    case 'D': sets[n_sets++] = optarg; break;
    case 'n':
      if (parse_u64(optarg, &ticks)) {
        fprintf(stderr, "fdi sim: --ticks wants a non-negative integer, not '%s'\n", optarg);
        free(sets);
        return EXIT_USAGE;
      }
      have_ticks = 1;
      break;
    case 'o': output = optarg; break;
    case 's':
      if (parse_u64(optarg, &seed)) {
        fprintf(stderr, "fdi sim: --seed wants a non-negative integer, not '%s'\n", optarg);
        free(sets);
        return EXIT_USAGE;
      }
      have_seed = 1;
      break;
    case 'q': quality = 1; break;
    case 'r':
      speed = optarg ? strtod(optarg, NULL) : 1.0;
      if (!(speed > 0.0)) {
        fprintf(stderr, "fdi sim: --realtime wants a positive speed factor\n");
        free(sets);
        return EXIT_USAGE;
      }
      break;
    case 'S': stats = 1; break;
    case 'h':
      fputs(sim_usage, stdout);
      free(sets);
      return 0;
    default:
      fputs(sim_usage, stderr);
      free(sets);
      return EXIT_USAGE;
    }
  }
  if (optind >= argc) {
    fputs(sim_usage, stderr);
    free(sets);
    return EXIT_USAGE;
  }
  const char *path = argv[optind++];
  char err[FDI_ERR_LEN];
  fdi_load_options lo = {.use_seed = have_seed,
                         .seed = seed,
                         .overrides = sets,
                         .n_overrides = n_sets,
                         .add_types = fdi_sim_add_types};
  fdi_engine *e = fdi_engine_load(path, &lo, err, sizeof err);
  free(sets);
  if (!e) {
    fprintf(stderr, "%s\n", err);
    return EXIT_CONFIG;
  }
  /* A vector port named without [i] stands for all its elements, one column each. */
  int n_given = optind < argc ? argc - optind : fdi_engine_record_count(e), n_sig = 0, cap = 0;
  fdi_ref *refs = NULL;
  char **names = NULL;
  int rc = 0;
  FILE *out = stdout;
  fdi_alarm_watch *watch = NULL;
  for (int i = 0; i < n_given; i++) {
    const char *given = optind < argc ? argv[optind + i] : fdi_engine_record_name(e, i);
    fdi_ref r;
    if (fdi_engine_find(e, given, &r) != FDI_OK) {
      fprintf(stderr, "fdi sim: %s\n", fdi_engine_error(e));
      rc = EXIT_USAGE;
      goto done;
    }
    int w = strchr(given, '[') ? 1 : fdi_engine_port_width(e, r);
    if (n_sig + w > cap) {
      cap = 2 * (n_sig + w);
      fdi_ref *nr = realloc(refs, (size_t)cap * sizeof *refs);
      char **nn = nr ? realloc(names, (size_t)cap * sizeof *names) : NULL;
      if (nr) refs = nr;
      if (nn) names = nn;
      if (!nr || !nn) {
        fprintf(stderr, "fdi sim: out of memory\n");
        rc = EXIT_RUN;
        goto done;
      }
    }
    for (int j = 0; j < w; j++) {
      char name[300];
      if (w > 1)
        snprintf(name, sizeof name, "%s[%d]", given, j);
      else
        snprintf(name, sizeof name, "%s", given);
      refs[n_sig] = r;
      refs[n_sig].element = w > 1 ? j : r.element;
      const char *label = fdi_engine_label(e, refs[n_sig]); /* the config's name for it */
      names[n_sig] = strdup(label ? label : name);
      if (!names[n_sig]) {
        fprintf(stderr, "fdi sim: out of memory\n");
        rc = EXIT_RUN;
        goto done;
      }
      n_sig++;
    }
  }
  if (!have_ticks) ticks = fdi_engine_sim_ticks(e);
  if (!have_ticks && ticks == 0) {
    fprintf(stderr, "fdi sim: %s gives no sim.ticks or sim.duration; use --ticks N\n", path);
    rc = EXIT_USAGE;
    goto done;
  }
  if (output && !(out = fdi_open_out(output))) {
    perror(output);
    rc = EXIT_RUN;
    out = stdout;
    goto done;
  }
  fprintf(out, "t");
  for (int i = 0; i < n_sig; i++) {
    fprintf(out, ",%s", names[i]);
    if (quality) fprintf(out, ",%s.q", names[i]);
  }
  fputc('\n', out);
  watch = fdi_alarm_watch_new(e, onset);
  for (uint64_t k = 0; k < ticks; k++) {
    double t = fdi_engine_time(e);
    fdi_status st = fdi_engine_run(e, 1, speed);
    if (st != FDI_OK) {
      fprintf(stderr, "fdi sim: %s\n", fdi_engine_error(e));
      rc = EXIT_RUN;
      break;
    }
    fdi_alarm_watch_scan(watch, t, NULL, NULL);
    char num[32];
    fputs(fdi_shortest(num, t), out);
    for (int i = 0; i < n_sig; i++) {
      fdi_signal s = fdi_engine_read(e, refs[i]);
      fputc(',', out);
      fputs(fdi_shortest(num, s.v), out);
      if (quality) fprintf(out, ",%d", s.q);
    }
    fputc('\n', out);
  }
  for (int b = 0; verbose && b < fdi_engine_block_count(e); b++) {
    /* the integrator's work per plant block: a cost that shows only here */
    const fdi_block_type *t = fdi_engine_block_type(e, b);
    fdi_plant_stats ps;
    if (!t || !t->plant || !t->plant->stats ||
        t->plant->stats(fdi_engine_block_state(e, b), &ps) != FDI_OK)
      continue;
    fprintf(stderr,
            "plant %s (%s): %s %ld steps, %ld rhs evaluations, %ld Jacobian evaluations, "
            "%ld linear-solver setups, %ld error-test and %ld convergence failures, %ld restarts "
            "(an input changed or a switching surface was crossed: %ld of those)\n",
            fdi_engine_block_name(e, b), t->name, ps.solver, ps.steps, ps.rhs_evals, ps.jac_evals,
            ps.lin_setups, ps.err_test_fails, ps.conv_fails, ps.restarts, ps.root_events);
  }
  /* a quiet run of a diagram with alarm blocks says nothing more, unless an onset was given */
  if (isfinite(onset) || fdi_alarm_watch_raised(watch) > 0)
    fdi_alarm_watch_report(watch, stderr, "fdi sim: ");
  if (stats || speed > 0.0) {
    /* A paced run always says whether it kept its periods. */
    for (int k = 0; k < fdi_engine_task_count(e); k++) {
      fdi_task_info ti;
      fdi_task_stats ts;
      fdi_engine_task_info(e, k, &ti);
      fdi_engine_task_stats(e, k, &ts);
      fprintf(stderr,
              "task %s: %" PRIu64 " scans, exec min/mean/max %.3g/%.3g/%.3g us (%" PRIu64
              " scans timed), %" PRIu64 " overruns, worst lateness %.3g us\n",
              ti.name, ts.scans, 1e6 * ts.exec_min, 1e6 * ts.exec_mean, 1e6 * ts.exec_max, ts.timed,
              ts.overruns, 1e6 * ts.worst_late);
    }
  }
done:
  if (out != stdout && fclose(out) != 0) {
    perror(output);
    rc = EXIT_RUN;
  }
  free(refs);
  for (int i = 0; i < n_sig; i++) free(names[i]);
  free(names);
  fdi_alarm_watch_free(watch);
  fdi_engine_free(e);
  return rc;
}

/* ---- fdi linearize ------------------------------------------------------------------------- */

static const char *const linearize_usage =
    "usage: fdi linearize [--u U1,U2,...] CONFIG BLOCK\n"
    "\n"
    "Linearises the plant block BLOCK of CONFIG at its initial state (its parameters, e.g. h0)\n"
    "by central differences: dx/dt = A dx + B du, dy = C dx + D du over the dynamic states.\n"
    "The input is the one that holds the state at rest (found by Gauss-Newton), or --u.\n"
    "Prints JSON: names and units, x, u, the residual |dx/dt| at (x, u), and A, B, C, D.\n"
    "scripts/lq_design.py reads it to compute LQ gains.\n";

static void print_json_strings(const char *key, const char *const *v, int n, int last) {
  printf("  \"%s\": [", key);
  for (int i = 0; i < n; i++) printf("%s\"%s\"", i ? ", " : "", v[i]);
  printf("]%s\n", last ? "" : ",");
}

static void print_json_vector(const char *key, const double *v, int n) {
  printf("  \"%s\": [", key);
  char num[32];
  for (int i = 0; i < n; i++) printf("%s%s", i ? ", " : "", fdi_shortest(num, v[i]));
  printf("],\n");
}

static void print_json_matrix(const char *key, const double *M, int rows, int cols, int last) {
  printf("  \"%s\": [", key);
  for (int i = 0; i < rows; i++) {
    printf("%s[", i ? ",\n        " : "");
    for (int j = 0; j < cols; j++) {
      char num[32];
      printf("%s%s", j ? ", " : "", fdi_shortest(num, M[i * cols + j]));
    }
    printf("]");
  }
  printf("]%s\n", last ? "" : ",");
}

static int cmd_linearize(int argc, char **argv) {
  static const struct option opts[] = {
      {"u", required_argument, 0, 'u'}, {"help", no_argument, 0, 'h'}, {0, 0, 0, 0}};
  const char *u_arg = NULL;
  int c;
  while ((c = getopt_long(argc, argv, "u:h", opts, NULL)) != -1) {
    switch (c) {
    case 'u': u_arg = optarg; break;
    case 'h': fputs(linearize_usage, stdout); return 0;
    default: fputs(linearize_usage, stderr); return EXIT_USAGE;
    }
  }
  if (argc - optind != 2) {
    fputs(linearize_usage, stderr);
    return EXIT_USAGE;
  }
  char err[FDI_ERR_LEN];
  fdi_load_options plants = {.add_types = fdi_sim_add_types};
  fdi_engine *e = fdi_engine_load(argv[optind], &plants, err, sizeof err);
  if (!e) {
    fprintf(stderr, "%s\n", err);
    return EXIT_CONFIG;
  }
  int rc = 0, bi = fdi_engine_find_block(e, argv[optind + 1]);
  const fdi_block_type *t = fdi_engine_block_type(e, bi);
  if (!t || !t->plant || !t->plant->model || !t->plant->data || !t->plant->x || !t->plant->u) {
    fprintf(stderr, "fdi linearize: %s has no plant block '%s'\n", argv[optind], argv[optind + 1]);
    fdi_engine_free(e);
    return EXIT_USAGE;
  }
  const void *st = fdi_engine_block_state(e, bi);
  const fdi_plant_model *m = t->plant->model(st);
  const void *data = t->plant->data(st);
  int n = m->n_states, nd = m->n_dynamic > 0 ? m->n_dynamic : n, nu = m->n_inputs;
  int ny = m->n_outputs;
  double *x = calloc((size_t)n, sizeof *x), *u = calloc((size_t)nu + 1, sizeof *u);
  double *A = calloc((size_t)(nd * nd), sizeof *A), *B = calloc((size_t)(nd * nu) + 1, sizeof *B);
  double *C = calloc((size_t)(ny * nd) + 1, sizeof *C),
         *D = calloc((size_t)(ny * nu) + 1, sizeof *D);
  double *f = calloc((size_t)n, sizeof *f);
  const char **unames = calloc((size_t)nu + 1, sizeof *unames);
  const char **ynames = calloc((size_t)ny + 1, sizeof *ynames);
  if (!x || !u || !A || !B || !C || !D || !f || !unames || !ynames) {
    fprintf(stderr, "fdi linearize: out of memory\n");
    rc = EXIT_RUN;
    goto done;
  }
  memcpy(x, t->plant->x(st), (size_t)n * sizeof *x);
  memcpy(u, t->plant->u(st), (size_t)nu * sizeof *u);
  double residual;
  if (u_arg) {
    const char *p = u_arg;
    for (int i = 0; i < nu; i++) {
      char *end;
      u[i] = strtod(p, &end);
      if (end == p || (i < nu - 1 && *end != ',') || (i == nu - 1 && *end)) {
        fprintf(stderr, "fdi linearize: --u wants %d comma-separated numbers\n", nu);
        rc = EXIT_USAGE;
        goto done;
      }
      p = end + 1;
    }
    m->rhs(0.0, x, u, f, data);
    residual = 0.0;
    for (int i = 0; i < nd; i++) residual += f[i] * f[i];
    residual = sqrt(residual);
  } else {
    residual = fdi_plant_equilibrium(m, data, x, u);
  }
  int analytic[4];
  if (fdi_plant_linearize_how(m, data, x, u, A, B, C, D, analytic) != FDI_OK) {
    fprintf(stderr, "fdi linearize: the right-hand side failed at the operating point\n");
    rc = EXIT_RUN;
    goto done;
  }
  for (int i = 0; i < nu; i++) unames[i] = t->inputs[i].name;
  for (int i = 0; i < ny; i++) ynames[i] = t->outputs[i].name;
  printf("{\n  \"block\": \"%s\",\n  \"type\": \"%s\",\n", argv[optind + 1], t->name);
  print_json_strings("states", m->state_names, nd, 0);
  print_json_strings("state_units", m->state_units, nd, 0);
  print_json_strings("inputs", unames, nu, 0);
  print_json_strings("outputs", ynames, ny, 0);
  print_json_vector("x", x, nd);
  print_json_vector("u", u, nu);
  printf("  \"residual\": %.17g,\n", residual);
  /* which matrices came from the model's Jacobians (exact) and which from differences */
  printf("  \"analytic\": {\"A\": %s, \"B\": %s, \"C\": %s, \"D\": %s},\n",
         analytic[0] ? "true" : "false", analytic[1] ? "true" : "false",
         analytic[2] ? "true" : "false", analytic[3] ? "true" : "false");
  print_json_matrix("A", A, nd, nd, 0);
  print_json_matrix("B", B, nd, nu, 0);
  print_json_matrix("C", C, ny, nd, 0);
  print_json_matrix("D", D, ny, nu, 1);
  printf("}\n");
done:
  free(x), free(u), free(A), free(B), free(C), free(D), free(f), free(unames), free(ynames);
  fdi_engine_free(e);
  return rc;
}

/* ---- fdi plant, fdi run ------------------------------------------------------------------- */

static const char *const plant_usage =
    "usage: fdi plant [options] CONFIG | MODEL\n"
    "\n"
    "Runs CONFIG's plant as its own process: publishes its sensors each sample and takes its\n"
    "commands from LCM, as the config's `lcm` group says (docs/live.md). A plant type instead\n"
    "of a file (plant.three_tank, or three_tank) runs that model alone: all its outputs on\n"
    "FDI_SENSORS, its inputs from FDI_COMMANDS, at --period S (default 1 s); set its\n"
    "parameters with --set plant.PARAM=V.\n"
    "  -l, --lcm URL        LCM provider (default: lcm.url, else udpm on loopback)\n"
    "  -r, --realtime[=X]   pace by the wall clock, X times real time; default lockstep\n"
    "  -p, --pace X         lockstep, but at most X times real time (so that lcm-logger and\n"
    "                       lcm-spy keep up; fdi plant only)\n"
    "  -n, --ticks N        samples to run (default: sim.ticks; none: until stopped)\n"
    "  -t, --timeout S      override lcm.timeout\n"
    "  -P, --peer-timeout S override lcm.peer_timeout\n"
    "  -T, --period S       sample period of a plant run by model name\n"
    "  -o, --record FILE    CSV of the config's sim.record signals, with qualities (-: stdout)\n"
    "  -w, --show SIGNAL    show this signal on a status line (repeatable)\n"
    "  -e, --every N        status line every N samples\n"
    "  -D, --set B.P=V      set a parameter (repeatable);  -s, --seed N  override the seed\n"
    "      --drop K         do not publish sample K (to test loss handling; repeatable)\n"
    "      --loss F         do not publish a fraction F of the samples, at random (seeded)\n"
    "      --onset S        a fault starts at S s: the summary gives the first alarm's delay\n"
    "                       after it and counts the alarms before it as false\n"
    "      --view, --no-view  the live terminal view (signals, residuals against their bounds,\n"
    "                       the alarm list): fdi run's is on when standard output is a terminal\n"
    "  -k, --keys FILE      the run's key file (default $FDI_LCM_KEYS, else lcm.security.keys):\n"
    "                       every message signed and every one received checked "
    "(docs/security.md)\n"
    "  -i, --identity NAME  the name this process signs as (default $FDI_LCM_IDENTITY, else\n"
    "                       lcm.security.identity, else plant or diagram)\n"
    "      --insecure       without a key, take commands from the network anyway (a plant's\n"
    "                       actuator commands, a diagram's operator commands): a trusted network "
    "only\n"
    "The run ends with a summary on standard error: messages lost and rejected, and for a\n"
    "diagram with alarm blocks the first alarm and the EEMUA 191 figures.\n"
    "Ctrl-C stops cleanly. Exit status: 0 done, 1 peer lost or run failed, 2 usage, 3 config.\n";

static const char *const run_usage =
    "usage: fdi run [options] CONFIG\n"
    "\n"
    "Runs CONFIG's diagram live: subscribes to the plant's sensors, runs a scan per sample and\n"
    "publishes commands, residuals and alarms, as the config's `lcm` group says (docs/live.md).\n"
    "A sample that does not come within lcm.timeout runs the scan with BAD inputs and raises a\n"
    "communication alarm; nothing at all for lcm.peer_timeout ends the run with status 1.\n"
    "A log recorded by lcm-logger replays through the diagram with\n"
    "--lcm 'file:///path/to/log?speed=0'. Options as for `fdi plant`.\n";

/* Writes a config that runs plant type `model` alone over LCM into a temporary file. */
static int plant_config_for(const char *model, double period, char *path, size_t len) {
  fdi_registry *reg = fdi_registry_new();
  if (reg && fdi_sim_add_types(reg) != FDI_OK) fdi_registry_free(reg), reg = NULL;
  char name[128];
  snprintf(name, sizeof name, "%s%s", strncmp(model, "plant.", 6) ? "plant." : "", model);
  const fdi_block_type *t = reg ? fdi_registry_find(reg, name) : NULL;
  if (!t || !t->plant) {
    fprintf(stderr,
            "fdi plant: '%s' is neither a config file nor a plant type (fdi blocks lists them)\n",
            model);
    fdi_registry_free(reg);
    return -1;
  }
  snprintf(path, len, "/tmp/fdi_plant_XXXXXX");
  int fd = mkstemp(path);
  FILE *f = fd >= 0 ? fdopen(fd, "w") : NULL;
  if (!f) {
    fprintf(stderr, "fdi plant: cannot write a temporary config\n");
    fdi_registry_free(reg);
    return -1;
  }
  fprintf(f,
          "base_tick = %.17g;\nblocks = ( { name = \"cmd\"; type = \"input\"; width = %d; },\n"
          "  { name = \"plant\"; type = \"%s\"; } );\nconnections = [",
          period, t->n_inputs, t->name);
  for (int i = 0; i < t->n_inputs; i++)
    fprintf(f, "%s\"cmd.OUT[%d] -> plant.%s\"", i ? ", " : " ", i, t->inputs[i].name);
  fprintf(f, " ];\nlcm = {\n  subscribe = ( { channel = \"FDI_COMMANDS\"; type = \"commands\"; "
             "block = \"cmd\"; } );\n"
             "  publish = ( { channel = \"FDI_SENSORS\"; type = \"signals\"; signals = [");
  for (int i = 0; i < t->n_outputs; i++)
    fprintf(f, "%s\"plant.%s\"", i ? ", " : "", t->outputs[i].name);
  fprintf(f, "]; } );\n};\n");
  fclose(f);
  fdi_registry_free(reg);
  return 0;
}

/* Ctrl-C and SIGTERM ask a live run to stop after its current sample (fdi_live_options.stop). */
static volatile sig_atomic_t live_stop;
static void on_stop_signal(int sig) {
  (void)sig;
  live_stop = 1;
}

static int cmd_live(int argc, char **argv, int is_plant) {
  static const struct option opts[] = {{"lcm", required_argument, 0, 'l'},
                                       {"realtime", optional_argument, 0, 'r'},
                                       {"pace", required_argument, 0, 'p'},
                                       {"ticks", required_argument, 0, 'n'},
                                       {"timeout", required_argument, 0, 't'},
                                       {"record", required_argument, 0, 'o'},
                                       {"show", required_argument, 0, 'w'},
                                       {"every", required_argument, 0, 'e'},
                                       {"set", required_argument, 0, 'D'},
                                       {"seed", required_argument, 0, 's'},
                                       {"drop", required_argument, 0, 'X'},
                                       {"loss", required_argument, 0, 'L'},
                                       {"peer-timeout", required_argument, 0, 'P'},
                                       {"period", required_argument, 0, 'T'},
                                       {"onset", required_argument, 0, 'O'},
                                       {"view", no_argument, 0, 'V'},
                                       {"no-view", no_argument, 0, 'N'},
                                       {"keys", required_argument, 0, 'k'},
                                       {"identity", required_argument, 0, 'i'},
                                       {"insecure", no_argument, 0, 'I'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
  const char *usage = is_plant ? plant_usage : run_usage;
  const char **sets = calloc((size_t)argc + 1, sizeof *sets);
  const char **show = calloc((size_t)argc + 1, sizeof *show);
  int *drop = calloc((size_t)argc + 1, sizeof *drop);
  /* the view is the diagram's; a plant shows it only when asked (two on one terminal clash) */
  fdi_live_options o = {.lockstep = 1, .speed = 1.0, .view = is_plant ? 0 : -1};
  double period = 1.0;
  int c, rc = -1;
  if (!sets || !show || !drop) rc = EXIT_RUN;
  while (rc < 0 &&
         (c = getopt_long(argc, argv, "l:r::p:n:t:o:w:e:D:s:P:T:k:i:h", opts, NULL)) != -1) {
    switch (c) {
    case 'k': o.keys = optarg; break;
    case 'i': o.identity = optarg; break;
    case 'I': o.insecure = 1; break;
    case 'l': o.url = optarg; break;
    case 'r':
      o.lockstep = 0;
      o.speed = optarg ? strtod(optarg, NULL) : 1.0;
      if (!(o.speed > 0.0))
        fprintf(stderr, "fdi: --realtime wants a positive speed\n"), rc = EXIT_USAGE;
      break;
    case 'p':
      o.pace = strtod(optarg, NULL);
      if (!(o.pace > 0.0))
        fprintf(stderr, "fdi: --pace wants a positive speed factor\n"), rc = EXIT_USAGE;
      else if (!is_plant)
        fprintf(stderr,
                "fdi run: --pace is for fdi plant, which sets the pace of a lockstep run\n"),
            rc = EXIT_USAGE;
      break;
    case 'n':
      if (parse_u64(optarg, &o.ticks))
        fprintf(stderr, "fdi: --ticks wants an integer\n"), rc = EXIT_USAGE;
      break;
    case 't': o.timeout = strtod(optarg, NULL); break;
    case 'P': o.peer_timeout = strtod(optarg, NULL); break;
    case 'T':
      period = strtod(optarg, NULL);
      if (!(period > 0.0))
        fprintf(stderr, "fdi: --period wants a positive number of seconds\n"), rc = EXIT_USAGE;
      break;
    case 'o': o.record = optarg; break;
    case 'w': show[o.n_status++] = optarg; break;
    case 'e': o.status_every = atoi(optarg); break;
    case 'D': sets[o.n_overrides++] = optarg; break;
    case 's':
      if (parse_u64(optarg, &o.seed))
        fprintf(stderr, "fdi: --seed wants an integer\n"), rc = EXIT_USAGE;
      o.use_seed = 1;
      break;
    case 'X': drop[o.n_drop++] = atoi(optarg); break;
    case 'O': {
      char *end;
      o.onset = strtod(optarg, &end);
      o.has_onset = 1;
      if (*end || !isfinite(o.onset))
        fprintf(stderr, "fdi: --onset wants a time in seconds, not '%s'\n", optarg),
            rc = EXIT_USAGE;
      break;
    }
    case 'V': o.view = 1; break;
    case 'N': o.view = 0; break;
    case 'L':
      o.loss = strtod(optarg, NULL);
      if (!(o.loss >= 0.0 && o.loss < 1.0))
        fprintf(stderr, "fdi: --loss wants a fraction in [0, 1)\n"), rc = EXIT_USAGE;
      break;
    case 'h':
      fputs(usage, stdout);
      rc = 0;
      break;
    default: fputs(usage, stderr); rc = EXIT_USAGE;
    }
  }
  if (rc < 0 && o.pace > 0 && !o.lockstep)
    fprintf(stderr, "fdi plant: --pace limits a lockstep run; --realtime paces by itself\n"),
        rc = EXIT_USAGE;
  if (rc < 0 && argc - optind != 1) fputs(usage, stderr), rc = EXIT_USAGE;
  char generated[64] = "";
  if (rc < 0 && is_plant && access(argv[optind], F_OK) != 0) {
    /* Not a file: a plant model by name, wired to the default channels. */
    if (plant_config_for(argv[optind], period, generated, sizeof generated)) rc = EXIT_USAGE;
  }
  if (rc < 0) {
    o.config = generated[0] ? generated : argv[optind];
    o.overrides = sets;
    o.status = show;
    o.drop = drop;
    if (o.n_status && !o.status_every) o.status_every = 10;
    o.add_types = fdi_sim_add_types; /* a plant config names plant types */
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_stop_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    o.stop = &live_stop;
    rc = fdi_live_main(is_plant, &o);
  }
  free(sets), free(show), free(drop);
  if (generated[0]) remove(generated);
  return rc;
}

/* ---- fdi alarm ---------------------------------------------------------------------------- */

static const char *const alarm_usage =
    "usage: fdi alarm [options] COMMAND BLOCK [ALARM]\n"
    "       fdi alarm [options] list\n"
    "\n"
    "An operator's station over LCM. COMMAND goes to the alarm block BLOCK of a live diagram\n"
    "(`fdi run` with lcm.alarm_commands): ack (acknowledge; resets a latched alarm), reset,\n"
    "shelve (for --for S, at most the block's shelve_time), unshelve, remove (out of service),\n"
    "restore. ALARM is an alarm's name or 0-based index; without it, every alarm of BLOCK.\n"
    "The diagram applies it at its next scan, answers on the channel + _REPLY (applied, or\n"
    "refused and why) and publishes the alarm's new state; fdi alarm waits for the answer. `list`\n"
    "listens to the alarms channel for --wait S and prints the latest state of each alarm.\n"
    "  -l, --lcm URL        LCM provider (default: LCM's, as fdi run without --lcm)\n"
    "  -c, --channel C      the channel (default FDI_ALARM_COMMANDS; list: FDI_ALARMS)\n"
    "  -f, --for S          shelve: for S seconds of wall clock, as an operator counts them (a\n"
    "                       diagram at --realtime=X shelves for X S s of its run; in lockstep, "
    "run\n"
    "                       time); default and most: the block's shelve_time (run time)\n"
    "  -u, --operator NAME  who acts: the name signed as and logged (default: $USER)\n"
    "  -k, --keys FILE      key file with the operator's key (default $FDI_LCM_KEYS): the\n"
    "                       command is signed with it, and `list` shows only alarms it verifies\n"
    "  -w, --wait S         list: how long to listen (default 11 s: a board's refresh is 10 s);\n"
    "                       a command: how long to wait for the answer (default 2 s; 0: none)\n"
    "Exit status: 0 applied (list: something heard), 1 refused, not sent or no answer (list:\n"
    "nothing heard), 2 usage.\n";

static int cmd_alarm(int argc, char **argv) {
  static const struct option opts[] = {
      {"lcm", required_argument, 0, 'l'},  {"channel", required_argument, 0, 'c'},
      {"for", required_argument, 0, 'f'},  {"operator", required_argument, 0, 'u'},
      {"wait", required_argument, 0, 'w'}, {"keys", required_argument, 0, 'k'},
      {"help", no_argument, 0, 'h'},       {0, 0, 0, 0}};
  const char *url = NULL, *channel = NULL, *who = getenv("USER"), *keys = NULL;
  double duration = 0.0, wait = -1.0; /* list: 11 s, a command's answer: 2 s */
  int c;
  while ((c = getopt_long(argc, argv, "l:c:f:u:w:k:h", opts, NULL)) != -1) {
    char *end = NULL;
    switch (c) {
    case 'k': keys = optarg; break;
    case 'l': url = optarg; break;
    case 'c': channel = optarg; break;
    case 'u': who = optarg; break;
    case 'f':
      duration = strtod(optarg, &end);
      if (*end || !(duration > 0.0)) {
        fprintf(stderr, "fdi alarm: --for wants a positive number of seconds, not '%s'\n", optarg);
        return EXIT_USAGE;
      }
      break;
    case 'w':
      wait = strtod(optarg, &end);
      if (*end || !(wait >= 0.0)) {
        fprintf(stderr, "fdi alarm: --wait wants a number of seconds, not '%s'\n", optarg);
        return EXIT_USAGE;
      }
      break;
    case 'h': fputs(alarm_usage, stdout); return 0;
    default: fputs(alarm_usage, stderr); return EXIT_USAGE;
    }
  }
  char err[FDI_ERR_LEN];
  int left = argc - optind;
  if (left == 1 && !strcmp(argv[optind], "list")) {
    if (wait < 0.0) wait = 11.0;
    if (!(wait > 0.0)) {
      fprintf(stderr, "fdi alarm: list listens for a positive --wait\n");
      return EXIT_USAGE;
    }
    int n = fdi_live_list_alarms(url, channel, keys, wait, stdout, err, sizeof err);
    if (n < 0) fprintf(stderr, "fdi alarm: %s\n", err);
    if (n == 0) fprintf(stderr, "fdi alarm: no alarm heard within %g s\n", wait);
    return n > 0 ? 0 : EXIT_RUN;
  }
  if (left < 2 || left > 3) {
    fputs(alarm_usage, stderr);
    return EXIT_USAGE;
  }
  if (duration > 0.0 && strcmp(argv[optind], "shelve") != 0) {
    fprintf(stderr, "fdi alarm: --for goes with shelve, not %s\n", argv[optind]);
    return EXIT_USAGE;
  }
  int rc = fdi_live_send_alarm_command(
      url, channel, argv[optind + 1], left == 3 ? argv[optind + 2] : NULL, argv[optind], duration,
      who ? who : "", keys, wait < 0.0 ? 2.0 : wait, err, sizeof err);
  if (rc == 0) {
    printf("fdi alarm: %s %s %s: %s\n", argv[optind], argv[optind + 1],
           left == 3 ? argv[optind + 2] : "(every alarm)", err);
    return 0;
  }
  fprintf(stderr, "fdi alarm: %s%s\n", rc > 0 ? "the diagram " : "", err);
  return strstr(err, "unknown alarm command") ? EXIT_USAGE : EXIT_RUN;
}

/* ---- fdi keygen --------------------------------------------------------------------------- */

static const char *const keygen_usage =
    "usage: fdi keygen FILE NAME...\n"
    "\n"
    "Writes a key file for authenticated live runs (docs/security.md): a random 32-byte key for\n"
    "each NAME (plant, diagram, each operator), mode 0600. It never overwrites a file. Give it\n"
    "to the processes with --keys FILE or FDI_LCM_KEYS=FILE; a station that only sends needs\n"
    "only its own line.\n"
    "Exit status: 0 written, 1 not written, 2 usage.\n";

static int cmd_keygen(int argc, char **argv) {
  if (argc >= 2 && (!strcmp(argv[1], "-h") || !strcmp(argv[1], "--help"))) {
    fputs(keygen_usage, stdout);
    return 0;
  }
  if (argc < 3) {
    fputs(keygen_usage, stderr);
    return EXIT_USAGE;
  }
  char err[FDI_ERR_LEN];
  if (fdi_live_keygen(argv[1], (const char *const *)argv + 2, argc - 2, err, sizeof err)) {
    fprintf(stderr, "fdi keygen: %s\n", err);
    return EXIT_RUN;
  }
  fprintf(stderr, "fdi keygen: wrote %d keys to %s (mode 0600)\n", argc - 2, argv[1]);
  return 0;
}

static const char *const mc_usage =
    "usage: fdi mc [-o RUNS.csv] [-n RUNS] [-j WORKERS] [--set B.P=V]... [--table8]\n"
    "              [--roc B.P=V1,V2,..] [--shard I/N] STUDY\n"
    "       fdi mc --merge [-o RUNS.csv] [-n RUNS] [--table8] STUDY SHARD.csv...\n"
    "\n"
    "Runs the config of STUDY for every fault scenario and seed, on all cores, and prints a\n"
    "table per cell and decision method: detection, isolation and false-alarm rates and the\n"
    "mean detection delay (docs/results.md). A study with a grid runs once per grid entry.\n"
    "A study with alarms = \"BOARD\" also gives that alarm block's EEMUA 191 load per run and\n"
    "per cell (docs/cli.md).\n"
    "  -o, --output FILE    one CSV row per run and method (- for standard output)\n"
    "  -n, --runs N         runs per cell (default: the study's)\n"
    "  -j, --jobs N         worker processes (default: all cores)\n"
    "  -D, --set B.P=V      set a parameter in every run (repeatable): for threshold sweeps\n"
    "      --table8         also print seed 002's table 8: per fault cell and method the\n"
    "                       false-alarm rate of the fault-free cell, the missed-fault, true\n"
    "                       detection and isolation rates (fractions) and the mean delays\n"
    "      --roc B.P=V1,..  the study once per value of B.P: false alarms of the fault-free\n"
    "                       cells against the mean detection and isolation of the fault cells\n"
    "      --shard I/N      run only the I-th of N deterministic shares of the jobs (1 <= I\n"
    "                       <= N) and write their rows with -o; no summary\n"
    "      --merge          read the shards' CSVs (all N of them, the same -n and --set) and\n"
    "                       print the summary of the whole study, as one run prints it\n"
    "Exit status: 0 done; 1 a run failed or the CSV could not be written; 2 usage; 3 an\n"
    "invalid study or config, and --merge's shards that do not make the study (one missing,\n"
    "repeated or from another study, another -n or --set), each named with its file and line.\n";

static int cmd_mc(int argc, char **argv) {
  static const struct option opts[] = {
      {"output", required_argument, 0, 'o'}, {"runs", required_argument, 0, 'n'},
      {"jobs", required_argument, 0, 'j'},   {"set", required_argument, 0, 'D'},
      {"table8", no_argument, 0, '8'},       {"roc", required_argument, 0, 'R'},
      {"shard", required_argument, 0, 'S'},  {"merge", no_argument, 0, 'M'},
      {"help", no_argument, 0, 'h'},         {0, 0, 0, 0}};
  fdi_mc_options o = {0};
  const char *sets[65];
  int c, merge = 0;
  while ((c = getopt_long(argc, argv, "o:n:j:D:h", opts, NULL)) != -1) {
    switch (c) {
    case 'D':
      if (o.n_overrides < 64) sets[o.n_overrides++] = optarg;
      break;
    case 'o': o.output = optarg; break;
    case 'n': o.runs = atoi(optarg); break;
    case 'j': o.workers = atoi(optarg); break;
    case '8': o.table8 = 1; break;
    case 'R': o.roc = optarg; break;
    case 'S': {
      char tail;
      if (sscanf(optarg, "%d/%d%c", &o.shard_i, &o.shard_n, &tail) != 2 || o.shard_n < 1 ||
          o.shard_i < 1 || o.shard_i > o.shard_n) {
        fprintf(stderr, "fdi mc: --shard wants I/N with 1 <= I <= N (got '%s')\n", optarg);
        return EXIT_USAGE;
      }
      break;
    }
    case 'M': merge = 1; break;
    case 'h': fputs(mc_usage, stdout); return 0;
    default: fputs(mc_usage, stderr); return EXIT_USAGE;
    }
  }
  if (merge ? argc - optind < 2 : argc - optind != 1) {
    fputs(mc_usage, stderr);
    return EXIT_USAGE;
  }
  if (merge && (o.shard_n || o.roc)) {
    fprintf(stderr, "fdi mc: --merge takes neither --shard nor --roc\n");
    return EXIT_USAGE;
  }
  o.study = argv[optind];
  o.overrides = sets;
  if (merge) o.inputs = (const char *const *)argv + optind + 1, o.n_inputs = argc - optind - 1;
  return fdi_mc_main(&o);
}

static int cmd_plant(int argc, char **argv) { return cmd_live(argc, argv, 1); }
static int cmd_run(int argc, char **argv) { return cmd_live(argc, argv, 0); }

/* ---- main ----------------------------------------------------------------------------------- */

typedef struct {
  const char *name;
  int (*run)(int, char **);
  const char *const *usage; /* a pointer: the other modules' usage texts are not constants */
} command;

static const command commands[] = {
    {"blocks", cmd_blocks, &blocks_usage},
    {"check", cmd_check, &check_usage},
    {"sim", cmd_sim, &sim_usage},
    {"linearize", cmd_linearize, &linearize_usage},
    {"plant", cmd_plant, &plant_usage},
    {"run", cmd_run, &run_usage},
    {"alarm", cmd_alarm, &alarm_usage},
    {"keygen", cmd_keygen, &keygen_usage},
    {"mc", cmd_mc, &mc_usage},
    {"identify", fdi_identify_main, &fdi_identify_usage},
    {"fmea", fdi_fmea_main, &fdi_fmea_usage},
    {"tree", fdi_tree_main, &fdi_tree_usage},
};

static const char *command_at(const void *ctx, int i) {
  (void)ctx;
  return commands[i].name;
}

static const char *usage_of(const char *name) {
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
    if (!strcmp(name, commands[i].name)) return *commands[i].usage;
  return NULL;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fputs(main_usage, stderr);
    return EXIT_USAGE;
  }
  const char *cmd = argv[1];
  if (!strcmp(cmd, "-h") || !strcmp(cmd, "--help")) {
    fputs(main_usage, stdout);
    return 0;
  }
  if (!strcmp(cmd, "-V") || !strcmp(cmd, "--version")) {
    printf("fdi %s\n", fdi_version());
    return 0;
  }
  if (!strcmp(cmd, "help")) {
    const char *u = argc > 2 ? usage_of(argv[2]) : main_usage;
    if (!u) {
      fprintf(stderr, "fdi: no command '%s'\n", argv[2]);
      return EXIT_USAGE;
    }
    fputs(u, stdout);
    return 0;
  }
  for (size_t i = 0; i < sizeof commands / sizeof commands[0]; i++)
    if (!strcmp(cmd, commands[i].name)) return commands[i].run(argc - 1, argv + 1);
  const char *near =
      fdi_nearest(cmd, (int)(sizeof commands / sizeof commands[0]), command_at, NULL);
  fprintf(stderr, "fdi: '%s' is not a command%s%s%s; see 'fdi --help'\n", cmd,
          near ? " (did you mean '" : "", near ? near : "", near ? "'?)" : "");
  return EXIT_USAGE;
}
