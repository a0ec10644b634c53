/*
 * calc - OUT = an arithmetic and logic expression over the inputs A, B, C, .. (IN[0], IN[1], ..),
 * EPICS's calc record for a diagram: "A*B + max(C, 0)", "A > B ? A - B : 0", "(A - 32) / 1.8".
 *
 * The expression is parsed once at init, by recursive descent, into a program for a small stack
 * machine in the block's memory; the step runs the program with no allocation and a bounded
 * stack. The grammar (docs/blocks/calc.md), loosest binding first:
 *
 *   expr    := or [ '?' expr ':' expr ]                 the conditional, right-associative
 *   or      := and { '||' and }                         1 or 0, the right side only when needed
 *   and     := cmp { '&&' cmp }
 *   cmp     := sum [ ('<' | '<=' | '>' | '>=' | '==' | '!=') sum ]   1 or 0; no chains
 *   sum     := product { ('+' | '-') product }
 *   product := unary { ('*' | '/' | '%') unary }        % is fmod (the sign of the dividend)
 *   unary   := ('-' | '+' | '!') unary | power
 *   power   := primary [ '^' unary ]                    right-associative: -A^2 = -(A^2)
 *   primary := number | A..L | 'pi' | name '(' expr { ',' expr } ')' | '(' expr ')'
 *
 * Functions: abs sqrt exp ln log10 sin cos tan asin acos atan floor ceil (one argument), atan2
 * pow hypot fmod (two), min max (two or more). Quality: an operation's result carries the worst
 * of its operands' qualities; the conditional carries the condition's and the chosen branch's,
 * && and || the left side's alone when it decides, so an input the expression did not use this
 * scan cannot spoil OUT. An input that is BAD or not finite, used, makes OUT BAD; an operation
 * with no finite answer (a division by zero, sqrt(-1), an overflow) too: OUT then holds the last
 * good value, marked BAD, never a NaN or an infinity.
 */
#include <string.h>

#include "builtin.h"

enum { P_EXPR, P_N };
enum { MAX_INPUTS = 12, MAX_STACK = 32, MAX_ARGS = 16 };

static const fdi_param_desc params[] = {
    [P_EXPR] = {.name = "expr",
                .kind = FDI_PARAM_STRING,
                .required = 1,
                .description = "the expression over A, B, .. (IN[0], IN[1], ..); grammar in "
                               "docs/blocks/calc.md"},
    FDI_INT_PARAM(P_N, "n", 1, "number of inputs (the IN width, A to L)",
                  .limits = FDI_HAS_MIN | FDI_HAS_MAX, .min = 1, .max = MAX_INPUTS),
};
static const fdi_port_desc inputs[] = {
    {.name = "IN", .width_param = "n", .description = "A = IN[0], B = IN[1], .."}};
static const fdi_port_desc outputs[] = {{.name = "OUT", .description = "the expression's value"}};

typedef enum {
  OP_CONST, /* push k */
  OP_VAR,   /* push IN[arg] */
  OP_NEG,
  OP_NOT,
  OP_ADD,
  OP_SUB,
  OP_MUL,
  OP_DIV,
  OP_MOD,
  OP_POW,
  OP_LT,
  OP_LE,
  OP_GT,
  OP_GE,
  OP_EQ,
  OP_NE,
  OP_FUNC1,  /* arg: the function */
  OP_FUNC2,  /* arg: the function */
  OP_MINMAX, /* arg: the argument count, k: 0 min, 1 max */
  OP_JF,     /* pop; jump to arg when false (the conditional's branch) */
  OP_JMP,    /* jump to arg */
  OP_ANDSC,  /* top false: becomes 0, jump to arg; else kept for OP_LOGEND */
  OP_ORSC,   /* top true: becomes 1, jump to arg; else kept for OP_LOGEND */
  OP_LOGEND, /* pop b and a: push truth(b), the quality of both */
  OP_JOIN    /* the conditional's end: the chosen branch with the condition's quality */
} calc_op;

typedef struct {
  int op, arg;
  double k;
} calc_insn;

typedef struct {
  calc_insn *prog; /* the block's memory */
  int len, n;
  double last;
} calc_state;

typedef double (*fn1)(double);
typedef double (*fn2)(double, double);
static double ln(double x) { return log(x); }
static const struct {
  const char *name;
  fn1 f;
} funcs1[] = {{"abs", fabs},  {"sqrt", sqrt},   {"exp", exp},  {"ln", ln},     {"log10", log10},
              {"sin", sin},   {"cos", cos},     {"tan", tan},  {"asin", asin}, {"acos", acos},
              {"atan", atan}, {"floor", floor}, {"ceil", ceil}};
static const struct {
  const char *name;
  fn2 f;
} funcs2[] = {{"atan2", atan2}, {"pow", pow}, {"hypot", hypot}, {"fmod", fmod}};

/* ---- the parser ----------------------------------------------------------------------------- */

typedef struct {
  const char *src, *p;
  calc_insn *prog;
  int len, cap, depth, max_depth, n, nest;
  char err[160];
  int err_col;
} parser;

static int fail(parser *ps, const char *at, const char *fmt, const char *what) {
  if (ps->err[0]) return 0; /* the first mistake is the one to report */
  ps->err_col = (int)(at - ps->src) + 1;
  snprintf(ps->err, sizeof ps->err, fmt, what);
  return 0;
}

static void skip(parser *ps) {
  while (*ps->p == ' ' || *ps->p == '\t' || *ps->p == '\n' || *ps->p == '\r') ps->p++;
}

/* the next token is s (skipping blanks); consumed when it is */
static int accept(parser *ps, const char *s) {
  skip(ps);
  size_t n = strlen(s);
  if (strncmp(ps->p, s, n) != 0) return 0;
  /* '<' is not '<=', '&' alone is no operator, '=' alone neither */
  if (n == 1 && (s[0] == '<' || s[0] == '>' || s[0] == '!') && ps->p[1] == '=') return 0;
  ps->p += n;
  return 1;
}

/* Appends an instruction and tracks the stack's depth by what it pushes (+) or pops (-). */
static int emit(parser *ps, int op, int arg, double k, int stack_change) {
  if (ps->len >= ps->cap) return fail(ps, ps->p, "%s", "the expression is too long");
  ps->prog[ps->len++] = (calc_insn){op, arg, k};
  ps->depth += stack_change;
  if (ps->depth > ps->max_depth) ps->max_depth = ps->depth;
  if (ps->max_depth > MAX_STACK)
    return fail(ps, ps->p, "%s", "the expression nests too deeply (32 pending values)");
  return 1;
}

static int parse_expr(parser *ps);

/* A decimal number, digits [. digits] [e [+-] digits], without the C library's locale: the
 * digits as an integer m and a power of ten, m 10^e. With m below 2^53 and |e| <= 22 both are
 * exact doubles and one multiplication or division rounds correctly (Clinger's fast path): the
 * numbers one writes in a diagram. Others are within an ulp or two. Returns the end, or NULL. */
static const char *read_number(const char *p, double *v) {
  static const double pow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  double m = 0.0;
  int e = 0, digits = 0;
  for (; *p >= '0' && *p <= '9'; p++, digits++) {
    if (m < 9007199254740992.0 / 10.0)
      m = 10.0 * m + (*p - '0');
    else
      e++; /* beyond 2^53: the digit's place only */
  }
  if (*p == '.')
    for (p++; *p >= '0' && *p <= '9'; p++, digits++)
      if (m < 9007199254740992.0 / 10.0) m = 10.0 * m + (*p - '0'), e--;
  if (digits == 0) return NULL;
  if (*p == 'e' || *p == 'E') {
    const char *q = p + 1;
    int sign = 1, x = 0, xd = 0;
    if (*q == '+' || *q == '-') sign = *q++ == '-' ? -1 : 1;
    for (; *q >= '0' && *q <= '9'; q++, xd++)
      if (x < 100000) x = 10 * x + (*q - '0');
    if (xd == 0) return NULL; /* "1e" is no number */
    e += sign * x, p = q;
  }
  if (m == 0.0)
    *v = 0.0;
  else if (e >= 0 && e <= 22)
    *v = m * pow10[e];
  else if (e < 0 && e >= -22)
    *v = m / pow10[-e];
  else
    *v = m * pow(10.0, e);
  return p;
}

static int parse_primary(parser *ps) {
  skip(ps);
  const char *at = ps->p;
  if (accept(ps, "(")) {
    if (!parse_expr(ps)) return 0;
    return accept(ps, ")") || fail(ps, ps->p, "%s", "expected ')'");
  }
  if ((*at >= '0' && *at <= '9') || (*at == '.' && at[1] >= '0' && at[1] <= '9')) {
    double v;
    const char *end = read_number(at, &v);
    if (!end) return fail(ps, at, "%s", "a number that does not read");
    if (!isfinite(v)) return fail(ps, at, "%s", "a number too large for a double");
    ps->p = end;
    if ((*end >= 'a' && *end <= 'z') || (*end >= 'A' && *end <= 'Z') || *end == '_')
      return fail(ps, end, "%s", "a number runs into a name");
    return emit(ps, OP_CONST, 0, v, 1);
  }
  if (*at >= 'A' && *at <= 'Z' &&
      !((at[1] >= 'A' && at[1] <= 'Z') || (at[1] >= 'a' && at[1] <= 'z') ||
        (at[1] >= '0' && at[1] <= '9') || at[1] == '_')) {
    int i = *at - 'A';
    ps->p++;
    if (i >= ps->n) {
      char what[64];
      snprintf(what, sizeof what, "%c is not an input (n = %d: A to %c)", *at, ps->n,
               'A' + ps->n - 1);
      return fail(ps, at, "%s", what);
    }
    return emit(ps, OP_VAR, i, 0.0, 1);
  }
  char name[16];
  size_t len = 0;
  while (((at[len] >= 'a' && at[len] <= 'z') || (at[len] >= '0' && at[len] <= '9')) &&
         len + 1 < sizeof name)
    len++;
  if (len == 0) {
    char what[32];
    snprintf(what, sizeof what, *at ? "unexpected '%c'" : "the expression ends early", *at);
    return fail(ps, at, "%s", what);
  }
  memcpy(name, at, len), name[len] = '\0';
  ps->p = at + len;
  if (strcmp(name, "pi") == 0) return emit(ps, OP_CONST, 0, 3.14159265358979323846, 1);
  int f1 = -1, f2 = -1, mm = -1;
  for (int i = 0; i < FDI_COUNT(funcs1); i++)
    if (strcmp(name, funcs1[i].name) == 0) f1 = i;
  for (int i = 0; i < FDI_COUNT(funcs2); i++)
    if (strcmp(name, funcs2[i].name) == 0) f2 = i;
  if (strcmp(name, "min") == 0 || strcmp(name, "max") == 0) mm = name[1] == 'a';
  if (f1 < 0 && f2 < 0 && mm < 0) {
    char what[64];
    snprintf(what, sizeof what, "'%s' is no function, input or constant", name);
    return fail(ps, at, "%s", what);
  }
  if (!accept(ps, "(")) return fail(ps, ps->p, "expected '(' after %s", name);
  int args = 0;
  do {
    if (!parse_expr(ps)) return 0;
    args++;
  } while (accept(ps, ","));
  if (!accept(ps, ")")) return fail(ps, ps->p, "%s", "expected ',' or ')'");
  int want = f1 >= 0 ? 1 : f2 >= 0 ? 2 : -1;
  if ((want > 0 && args != want) || (want < 0 && (args < 2 || args > MAX_ARGS))) {
    char what[64];
    snprintf(what, sizeof what, "%s takes %s argument%s, not %d", name,
             want == 1   ? "one"
             : want == 2 ? "two"
                         : "2 to 16",
             want == 1 ? "" : "s", args);
    return fail(ps, at, "%s", what);
  }
  if (f1 >= 0) return emit(ps, OP_FUNC1, f1, 0.0, 0);
  if (f2 >= 0) return emit(ps, OP_FUNC2, f2, 0.0, -1);
  return emit(ps, OP_MINMAX, args, mm, 1 - args);
}

static int parse_unary(parser *ps);

static int parse_power(parser *ps) {
  if (!parse_primary(ps)) return 0;
  if (accept(ps, "^")) {
    if (!parse_unary(ps)) return 0;
    return emit(ps, OP_POW, 0, 0.0, -1);
  }
  return 1;
}

/* Every level of nesting passes here: the recursion is bounded before the C stack is. */
static int parse_unary(parser *ps) {
  if (++ps->nest > 200)
    return fail(ps, ps->p, "%s", "the expression nests too deeply (200 levels)");
  int ok;
  if (accept(ps, "-"))
    ok = parse_unary(ps) && emit(ps, OP_NEG, 0, 0.0, 0);
  else if (accept(ps, "+"))
    ok = parse_unary(ps);
  else if (accept(ps, "!"))
    ok = parse_unary(ps) && emit(ps, OP_NOT, 0, 0.0, 0);
  else
    ok = parse_power(ps);
  ps->nest--;
  return ok;
}

static int parse_product(parser *ps) {
  if (!parse_unary(ps)) return 0;
  for (;;) {
    int op = accept(ps, "*") ? OP_MUL : accept(ps, "/") ? OP_DIV : accept(ps, "%") ? OP_MOD : -1;
    if (op < 0) return 1;
    if (!parse_unary(ps) || !emit(ps, op, 0, 0.0, -1)) return 0;
  }
}

static int parse_sum(parser *ps) {
  if (!parse_product(ps)) return 0;
  for (;;) {
    int op = accept(ps, "+") ? OP_ADD : accept(ps, "-") ? OP_SUB : -1;
    if (op < 0) return 1;
    if (!parse_product(ps) || !emit(ps, op, 0, 0.0, -1)) return 0;
  }
}

static int comparison(parser *ps) {
  static const struct {
    const char *tok;
    int op;
  } ops[] = {{"<=", OP_LE}, {">=", OP_GE}, {"==", OP_EQ},
             {"!=", OP_NE}, {"<", OP_LT},  {">", OP_GT}};
  for (int i = 0; i < FDI_COUNT(ops); i++)
    if (accept(ps, ops[i].tok)) return ops[i].op;
  return -1;
}

static int parse_cmp(parser *ps) {
  if (!parse_sum(ps)) return 0;
  int op = comparison(ps);
  if (op < 0) return 1;
  if (!parse_sum(ps) || !emit(ps, op, 0, 0.0, -1)) return 0;
  skip(ps);
  const char *at = ps->p;
  if (comparison(ps) >= 0)
    return fail(ps, at, "%s", "comparisons do not chain: use parentheses or &&");
  return 1;
}

/* a && b && c, a || b: each right side behind a short-circuit jump to the end of its pair */
static int parse_logic(parser *ps, int is_or) {
  if (!(is_or ? parse_logic(ps, 0) : parse_cmp(ps))) return 0;
  while (accept(ps, is_or ? "||" : "&&")) {
    int at = ps->len;
    if (!emit(ps, is_or ? OP_ORSC : OP_ANDSC, 0, 0.0, 0)) return 0;
    if (!(is_or ? parse_logic(ps, 0) : parse_cmp(ps)) || !emit(ps, OP_LOGEND, 0, 0.0, -1)) return 0;
    ps->prog[at].arg = ps->len;
  }
  return 1;
}

static int parse_expr(parser *ps) {
  if (!parse_logic(ps, 1)) return 0;
  if (!accept(ps, "?")) return 1;
  int jf = ps->len;
  if (!emit(ps, OP_JF, 0, 0.0, 0)) return 0; /* the condition stays, for its quality */
  if (!parse_expr(ps)) return 0;
  if (!accept(ps, ":")) return fail(ps, ps->p, "%s", "expected ':' of the conditional");
  int jmp = ps->len;
  if (!emit(ps, OP_JMP, 0, 0.0, -1)) return 0; /* one branch's value is on the stack */
  ps->prog[jf].arg = ps->len;
  if (!parse_expr(ps)) return 0;
  ps->prog[jmp].arg = ps->len;
  return emit(ps, OP_JOIN, 0, 0.0, -1);
}

/* Room for the program: at most an instruction per character, and one more per conditional
 * (its '?' and ':' give three), so twice the length bounds it. */
static int capacity(const fdi_param_value *p) {
  return 2 * (int)strlen(p[P_EXPR].string ? p[P_EXPR].string : "") + 4;
}

static size_t calc_extra(const fdi_param_value *p, double dt) {
  (void)dt;
  return (size_t)capacity(p) * sizeof(calc_insn);
}

static fdi_status calc_init(void *state, fdi_init_ctx *ctx) {
  calc_state *s = state;
  const char *src = ctx->params[P_EXPR].string;
  parser ps = {.src = src,
               .p = src,
               .prog = ctx->extra,
               .cap = capacity(ctx->params),
               .n = (int)ctx->params[P_N].integer};
  int ok = parse_expr(&ps);
  skip(&ps);
  if (ok && *ps.p) {
    char what[32];
    snprintf(what, sizeof what, "unexpected '%c'", *ps.p);
    ok = fail(&ps, ps.p, "%s", what);
  }
  if (!ok) return fdi_param_error(ctx, P_EXPR, "column %d: %s", ps.err_col, ps.err);
  *s = (calc_state){.prog = ctx->extra, .len = ps.len, .n = ps.n, .last = 0.0};
  return FDI_OK;
}

/* ---- the machine ------------------------------------------------------------------------------
 */

typedef struct {
  double v;
  uint8_t q;
} calc_value;

static int truth(double v) { return v != 0.0; }

static void calc_step(void *state, const fdi_io *io) {
  calc_state *s = state;
  calc_value st[MAX_STACK + 1];
  int top = -1, ok = 1;
  const fdi_signal *in = io->in[0];
  for (int pc = 0; pc < s->len && ok; pc++) {
    const calc_insn *c = &s->prog[pc];
    /* the top two (an instruction that pops has them: the parser counted) */
    calc_value *a = top >= 1 ? &st[top - 1] : st, *b = top >= 0 ? &st[top] : st;
    double r = 0.0;
    switch (c->op) {
    case OP_CONST: st[++top] = (calc_value){c->k, FDI_GOOD}; continue;
    case OP_VAR:
      ok = fdi_usable(&in[c->arg]);
      st[++top] = (calc_value){in[c->arg].v, in[c->arg].q};
      continue;
    case OP_NEG: b->v = -b->v; continue;
    case OP_NOT: b->v = !truth(b->v); continue;
    case OP_FUNC1:
      r = b->v = funcs1[c->arg].f(b->v);
      ok = isfinite(r);
      continue;
    case OP_JF:
      if (!truth(b->v)) pc = c->arg - 1;
      continue; /* the condition stays below the branch */
    case OP_JMP: pc = c->arg - 1; continue;
    case OP_ANDSC:
    case OP_ORSC: {
      int t = truth(b->v);
      if (t == (c->op == OP_ORSC)) { /* decided by the left side alone */
        b->v = t;
        pc = c->arg - 1;
      }
      continue;
    }
    case OP_MINMAX: {
      calc_value *first = &st[top - c->arg + 1];
      for (int i = 1; i < c->arg; i++) {
        first->v = c->k != 0.0 ? fmax(first->v, first[i].v) : fmin(first->v, first[i].v);
        first->q = fdi_worst(first->q, first[i].q);
      }
      top -= c->arg - 1;
      continue;
    }
    default: break;
    }
    /* the binary operations: a op b into a */
    switch (c->op) {
    case OP_ADD: r = a->v + b->v; break;
    case OP_SUB: r = a->v - b->v; break;
    case OP_MUL: r = a->v * b->v; break;
    case OP_DIV:
      ok = b->v != 0.0;
      r = ok ? a->v / b->v : 0.0;
      break;
    case OP_MOD:
      ok = b->v != 0.0;
      r = ok ? fmod(a->v, b->v) : 0.0;
      break;
    case OP_POW: r = pow(a->v, b->v); break;
    case OP_LT: r = a->v < b->v; break;
    case OP_LE: r = a->v <= b->v; break;
    case OP_GT: r = a->v > b->v; break;
    case OP_GE: r = a->v >= b->v; break;
    case OP_EQ: r = a->v == b->v; break;
    case OP_NE: r = a->v != b->v; break;
    case OP_FUNC2: r = funcs2[c->arg].f(a->v, b->v); break;
    case OP_LOGEND: r = truth(b->v); break;
    case OP_JOIN: r = b->v; break; /* a: the condition */
    default: ok = 0;
    }
    ok = ok && isfinite(r);
    a->v = r, a->q = fdi_worst(a->q, b->q);
    top--;
  }
  fdi_signal *y = &io->out[0][0];
  if (ok && top == 0 && isfinite(st[0].v) && st[0].q != FDI_BAD) {
    *y = (fdi_signal){.v = st[0].v, .q = st[0].q};
    s->last = st[0].v;
  } else {
    *y = (fdi_signal){.v = s->last, .q = FDI_BAD};
  }
}

const fdi_block_type fdi_type_calc = {
    .name = "calc",
    .summary = "OUT = an arithmetic and logic expression over the inputs A, B, .. (parsed once)",
    .inputs = inputs,
    .n_inputs = FDI_COUNT(inputs),
    .outputs = outputs,
    .n_outputs = FDI_COUNT(outputs),
    .params = params,
    .n_params = FDI_COUNT(params),
    .state_size = sizeof(calc_state),
    .extra_size = calc_extra,
    .init = calc_init,
    .step = calc_step,
};
