#!/usr/bin/python3
"""Runs seed 000's three-tank study and writes docs/results.md, beside the paper's tables 3 and 4.

    scripts/study_report.py FDI STUDY > docs/results.md          (make study does it)

1. `FDI mc` on the grid study (three_tank_grid.study: the study once per setting of the seed 002
   evaluations' parameters, statistical bound delta, CUSUM allowance k and target ARL0), 100
   runs a cell;
2. for each of the two, the setting that minimises false alarms plus missed faults (seed 002,
   section 6.5): the false-alarm rate of the fault-free runs plus the mean missed rate of the
   faulty cells;
3. the final study with those settings, and the page: the paper's rates, ours, and the
   false-alarm rates the paper does not report;
4. the variant studies of seed 000's unstated assumptions (onset window, eta_max, rule table,
   adaptation switch, fault sign) against the paper's columns, and the parity study.
Every figure is computed from the per-run CSV of `fdi mc -o` (the printed tables only shown).
Standard library only.
"""
import csv
import math
import os
import subprocess
import tempfile
import sys
import time

# Seed 000, detection rates in percent over 100 runs; rows h1, h2, h3.
PAPER = {
    ("bias", "classical"): {4: (6, 6, 22), 5: (42, 42, 42), 6: (88, 80, 80), 7: (98, 100, 90), 8: (100, 100, 100)},
    ("bias", "fuzzy"): {4: (64, 76, 86), 5: (84, 92, 92), 6: (100, 98, 98), 7: (100, 100, 100), 8: (100, 100, 100)},
    ("calibration", "classical"): {0.99: (24, 2, 0), 0.98: (100, 84, 8), 0.97: (100, 100, 80), 0.96: (100, 100, 98)},
    ("calibration", "fuzzy"): {0.99: (70, 48, 36), 0.98: (100, 100, 68), 0.97: (100, 100, 92), 0.96: (100, 100, 100)},
}


def run_mc(fdi, study, sets, runs=None):
    """fdi mc on a study (runs a cell: the study's, or `runs`): its printed table, and its per-run
    CSV (fdi mc -o) as dicts."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "runs.csv")
        args = [fdi, "mc", "-o", path, study] + (["-n", str(runs)] if runs else [])
        for x in sets:
            args += ["--set", x]
        table = subprocess.run(args, check=True, capture_output=True, text=True).stdout
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    return table, rows


def tally(runs):
    """Per cell (scenario, block, value) and method: runs, detected, isolated, false alarms and
    the detection delays' sum, from the per-run rows (the fault-free cell's value is '-')."""
    t = {}
    for r in runs:
        value = r["value"] if r["fault"] != "0" else "-"
        k = (r["scenario"], r["block"], value, r["method"])
        c = t.setdefault(k, [0, 0, 0, 0, 0.0])
        c[0] += 1
        c[1] += int(r["detected"])
        c[2] += int(r["isolated"])
        c[3] += int(r["false_alarm"])
        if r["detected"] == "1":
            c[4] += float(r["delay"])
    return t


def cell_strings(c):
    """A cell's rates in per cent and its mean delay, as fdi mc prints them."""
    n, det, iso, fa, dsum = c
    return ("%.1f" % (100.0 * det / n), "%.1f" % (100.0 * iso / n), "%.1f" % (100.0 * fa / n),
            "%.2f" % (dsum / det) if det else "-")


def cells_of(runs):
    """tally() keyed by (scenario, value, block): the cells of a one-method study."""
    return {(scen, value, block): c for (scen, block, value, _), c in tally(runs).items()}


def worst_rate(cells, pick, col):
    """The smallest rate (%) of column col (1 detected, 2 isolated) over the cells picked."""
    return min(100.0 * c[col] / c[0] for k, c in cells.items() if pick(k))


def mean_delay(cells, pick):
    """The mean detection delay (s) over the detected runs of the cells picked."""
    det = sum(c[1] for k, c in cells.items() if pick(k))
    return sum(c[4] for k, c in cells.items() if pick(k)) / det if det else float("nan")


def mean_isolation_delay(runs, pick):
    """The mean isolation delay (s) over the isolated runs of the cells picked."""
    d = [float(r["isolation_delay"]) for r in runs
         if r["isolated"] == "1" and pick((r["scenario"], r["value"], r["block"]))]
    return sum(d) / len(d) if d else float("nan")


def false_alarm_rate(cells):
    """The fault-free cell's false alarms, %."""
    c = cells[("none", "-", "-")]
    return 100.0 * c[3] / c[0]


def bias_2mm(k):
    return k[0] == "bias" and abs(float(k[1])) == 2


def drifts(k):
    return k[0] == "drift"


def parse(result):
    """The rates of a three-tank study by (scenario, method, |value|, sensor), and the
    false alarms of its fault-free cell by method, from the per-run CSV."""
    rows, fa = {}, {}
    for (scen, block, value, method), c in tally(result[1]).items():
        det, iso, falarm, delay = cell_strings(c)
        if scen == "none":
            fa[method] = float(falarm)
            continue
        rows[(scen, method, abs(float(value)), int(block[-1]))] = (det, iso, falarm, delay)
    return rows, fa


def score(rows, fa, method):
    """False alarms plus mean missed rate, in percent."""
    missed = [100.0 - float(v[0]) for k, v in rows.items() if k[1] == method]
    extra_fa = [float(v[2]) for k, v in rows.items() if k[1] == method]
    return fa[method] + sum(extra_fa) / len(extra_fa) + sum(missed) / len(missed)


def arl_one_sided(d, k, h):
    """Siegmund's approximation of a one-sided CUSUM's average run length (sigmas)."""
    D, b = d - k, h + 1.166
    if abs(D) < 1e-9:
        return b * b
    return (math.exp(-2 * D * b) + 2 * D * b - 1) / (2 * D * D)


def arl(d, k, h):
    return 1.0 / (1.0 / arl_one_sided(d, k, h) + 1.0 / arl_one_sided(-d, k, h))


def h_for(arl0, k):
    lo, hi = 0.0, 60.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if arl(0.0, k, mid) < arl0 else (lo, mid)
    return 0.5 * (lo + hi)


VARIANTS = (
    ("onset", "three_tank_onset.study", "onset only"),
    ("eta10", "three_tank_eta10.study", "eta_max 10"),
    ("symmetric", "three_tank_symmetric.study", "symmetric rules"),
    ("switch", "three_tank_switch.study", "switch"),
    ("positive", "three_tank_positive.study", "+beta, 2 - gamma"),
)


def pct(x):
    """A rate as fdi mc prints it (one decimal), shortest: 43.0 -> 43, 42.5 stays."""
    try:
        return "%g" % float(x)
    except ValueError:
        return x


def single_sample(beta, sd):
    """P(beta + N(0, sd^2) > 5.5): one sample at the onset against the classical threshold."""
    return 50.0 * math.erfc((5.5 - beta) / (sd * math.sqrt(2.0)))


def fidelity_section(fdi, study_dir, rows, fa, w):
    """Seed 000's unstated assumptions, one variant study each, against the paper's columns."""
    t0 = time.time()
    var = {"shipped": (rows, fa)}
    for key, name, _ in VARIANTS:
        r, f = parse(run_mc(fdi, os.path.join(study_dir, name), []))
        if key == "positive":  # key the cells by the mirrored fault: +beta as beta, gamma as 2 - gamma
            r = {(k[0], k[1], k[2] if k[0] == "bias" else round(2.0 - k[2], 6), k[3]): v
                 for k, v in r.items()}
        var[key] = (r, f)
    seconds = time.time() - t0
    keys = ["shipped"] + [k for k, _, _ in VARIANTS]
    label = dict([("shipped", "shipped")] + [(k, l) for k, _, l in VARIANTS])
    cells = [("bias", float(b), s) for b in (4, 5, 6, 7, 8) for s in (1, 2, 3)] + \
            [("calibration", g, s) for g in (0.99, 0.98, 0.97, 0.96) for s in (1, 2, 3)]

    def gap(key, method, scen):
        r = var[key][0]
        d = [abs(float(r[(sc, method, v, s)][0]) - PAPER[(sc, method)][v if sc == "calibration" else int(v)][s - 1])
             for sc, v, s in cells if sc == scen]
        return sum(d) / len(d)

    w("\n## Which assumption leaves which gap\n")
    w("Seed 000 does not state its evaluation window, its error sign, its rule table's use of the")
    w("sign, or whether its adaptation switch was on. Each assumption is a study of its own (%.0f s" % seconds)
    w("for the five, 100 runs a cell, the seeds of the shipped study), all in configs/study/:\n")
    w("- **onset only** (`three_tank_onset.study`, `window = 0`): a decision counts only at the")
    w("  onset sample, a later one is a miss; fault-free runs are watched as long (11 samples).")
    w("- **eta_max 10** (`three_tank_eta10.study`): the paper's breakpoint for a fully Negative or")
    w("  Positive error change, instead of the tuned 4.")
    w("- **symmetric rules** (`three_tank_symmetric.study`): a Negative error change lowers lambda")
    w("  as a Positive one does (the paper's table 1 keeps lambda on a Negative change).")
    w("- **switch** (`three_tank_switch.study`): the adaptation switch of eqs. 7-10 with S_u = 0.1")
    w("  of u_max = 100 (a move of 10 flow units, about 4 standard deviations of the loop's")
    w("  noise-driven moves) and S_y = 0.02 of y_n = the operating levels (misses of 8, 6, 4 mm),")
    w("  no trace cap: trace(P) never exceeds trace(P(0)) = 0.6 over 20000 fault-free samples,")
    w("  against more than 10^6 within 2000 without the switch (tests/test_rls.c).")
    w("- **+beta, 2 - gamma** (`three_tank_positive.study`): faults of the other sign, biases")
    w("  +4..+8 mm and gammas 1.01..1.04, listed under the paper's beta and gamma they mirror.\n")
    w("Mean absolute gap to the paper's column, in points of detection rate (15 bias cells, 12")
    w("calibration cells), and the false alarms of 100 fault-free runs:\n")
    w("| variant | classical: bias | classical: calibration | classical false alarms % | fuzzy: bias | fuzzy: calibration | fuzzy false alarms % |")
    w("|---|---|---|---|---|---|---|")
    for k in keys:
        w("| %s | %.1f | %.1f | %g | %.1f | %.1f | %g |" % (
            label[k], gap(k, "classical", "bias"), gap(k, "classical", "calibration"), var[k][1]["classical"],
            gap(k, "fuzzy", "bias"), gap(k, "fuzzy", "calibration"), var[k][1]["fuzzy"]))
    w("")
    w("Bias detection in percent per variant, beside the paper and, for the classical test, the")
    w("probability that a single sample at the onset passes the threshold, P(beta + N(0, s^2) >")
    w("5.5), for s = 1 (the sensor noise alone) and s = 1.4 mm (the one-step error's standard")
    w("deviation in our loop):\n")
    w("| method | sensor | beta | paper | " + " | ".join(label[k] for k in keys) + " | P, s = 1 | P, s = 1.4 |")
    w("|---|---|---|---|" + "---|" * len(keys) + "---|---|")
    for method in ("classical", "fuzzy"):
        for s in (1, 2, 3):
            for b in (4, 5, 6, 7, 8):
                ours = " | ".join(pct(var[k][0][("bias", method, float(b), s)][0]) for k in keys)
                p = ("%.0f | %.0f" % (single_sample(b, 1.0), single_sample(b, 1.4))) if method == "classical" else "- | -"
                w("| %s | h%d | %d | %d | %s | %s |" % (method, s, b, PAPER[("bias", method)][b][s - 1], ours, p))
    w("")
    # The reading, from the figures above.
    g = {k: {(m, sc): gap(k, m, sc) for m in ("classical", "fuzzy") for sc in ("bias", "calibration")} for k in keys}
    best_cl = min(keys, key=lambda k: g[k][("classical", "bias")])
    best_fz = min(keys, key=lambda k: g[k][("fuzzy", "bias")])
    p1 = [single_sample(b, 1.0) for b in (4, 5, 6, 7, 8)]
    w("Reading:\n")
    w("- The classical column: closest under **%s** (%.1f points on the biases, %.1f shipped)."
      % (label[best_cl], g[best_cl][("classical", "bias")], g["shipped"][("classical", "bias")]))
    onset_cl = [float(var["onset"][0][("bias", "classical", float(b), s)][0]) for s in (1, 2, 3)
                for b in (4, 5, 6, 7, 8)]
    p14 = [single_sample(b, 1.4) for s in (1, 2, 3) for b in (4, 5, 6, 7, 8)]
    follow = sum(abs(a - b) for a, b in zip(onset_cl, p14)) / len(p14)
    w("  Counting only the onset sample moves it from %.1f to %.1f points, and our onset-only rates"
      % (g["shipped"][("classical", "bias")], g["onset"][("classical", "bias")]))
    w("  follow P(beta + N(0, 1.4^2) > 5.5) within %.1f points on average: a single-sample test" % follow)
    w("  at the onset explains the paper's small-bias rates (6 %% at beta 4, against %s %% for"
      % "/".join("%.0f" % x for x in p1))
    w("  beta 4..8 with the sensor noise alone) better than a whole-run test, but not its rise to")
    w("  80-88 % at beta 6, steeper than either curve. The one-step error's spread (1.4 mm here)")
    w("  and the paper's window are not given; its 100 runs a cell leave about 5 points of")
    w("  binomial error at mid rates.")
    w("- The fuzzy column: closest under **%s** (%.1f points, %.1f shipped). The paper's"
      % (label[best_fz], g[best_fz][("fuzzy", "bias")], g["shipped"][("fuzzy", "bias")]))
    w("  eta_max = 10 leaves the fuzzy test nearly blind in our loop (%.1f points off): the error"
      % g["eta10"][("fuzzy", "bias")])
    w("  change of a 4-8 mm step divided by the window N = 2 is 2-4 mm a sample, well inside +/-10,")
    w("  hence the tuned 4. The symmetric table detects more (%.1f points off) at %g %% false alarms"
      % (g["symmetric"][("fuzzy", "bias")], var["symmetric"][1]["fuzzy"]))
    w("  (%g %% shipped)." % var["shipped"][1]["fuzzy"])
    more = sum(float(var["switch"][0][("bias", "classical", float(b), s)][0]) >
               float(rows[("bias", "classical", float(b), s)][0]) for s in (1, 2, 3) for b in (4, 5, 6, 7, 8))
    def mean_det(key, sensor):
        r = var[key][0]
        return sum(float(r[("bias", "classical", float(b), sensor)][0]) for b in (4, 5, 6, 7, 8)) / 5.0

    up = ["h%d" % x for x in (1, 2, 3) if mean_det("switch", x) > mean_det("shipped", x)]
    down = ["h%d" % x for x in (1, 2, 3) if mean_det("switch", x) < mean_det("shipped", x)]
    w("- The switch: the frozen model keeps the bias in the one-step error while it does not")
    w("  adapt, so the classical test detects more in %d of 15 bias cells (on average more on %s,"
      % (more, " and ".join(up) or "none"))
    w("  less on %s: the miss threshold S_y y_n is smallest there, 4 mm for h3, so the estimator"
      % (" and ".join(down) or "none"))
    w("  adapts to the bias at its onset): %.1f points from the paper's classical column, %.1f"
      % (g["switch"][("classical", "bias")], g["shipped"][("classical", "bias")]))
    w("  shipped. The fuzzy factor, which needs the estimator to adapt, detects less (%.1f points);"
      % g["switch"][("fuzzy", "bias")])
    w("  the seed 002 evaluations'")
    w("  sigma = 1.1 mm was measured on the adaptive estimator and no longer fits (false alarms:")
    w("  statistical %g %%, CUSUM %g %%). The shipped study keeps the switch off for that reason."
      % (var["switch"][1]["statistical"], var["switch"][1]["cusum"]))
    if g["positive"][("fuzzy", "bias")] > g["shipped"][("fuzzy", "bias")]:
        w("- The sign: with faults of the other sign the fuzzy test falls to %.1f points off (%.1f"
          % (g["positive"][("fuzzy", "bias")], g["shipped"][("fuzzy", "bias")]))
        w("  for the paper's sign), the classical test moves to %.1f: the rule table reacts to one"
          % g["positive"][("classical", "bias")])
        w("  sign of the error change, and error_sign = -1 points it at the paper's faults.")
    else:
        w("- The sign: faults of the other sign are detected as well (fuzzy %.1f points off, %.1f"
          % (g["positive"][("fuzzy", "bias")], g["shipped"][("fuzzy", "bias")]))
        w("  for the paper's sign).")
    if g[best_fz][("fuzzy", "bias")] > 10.0:
        w("- No single assumption closes the fuzzy gap at small faults (the best leaves %.1f points):"
          % g[best_fz][("fuzzy", "bias")])
        w("  the paper's 64-86 % at beta 4 needs a residual that reacts to a 4 mm step in 1.4 mm")
        w("  noise far more often than either test here does without false alarms.")
        w("- [results-fuzzy-search.md](results-fuzzy-search.md) searches these choices and five more")
        w("  together (about 1300 set-ups, `make fuzzy-search`): the paper's fuzzy column comes back")
        w("  within its binomial error with the sensor noise at 0.4 mm, a window N = 5 and breakpoints")
        w("  of 0.15 and 1 mm, and with no reading at the stated 1 mm.")


def parity_section(fdi, study_dir, rows, w):
    """The parallel-model residual with sequential tests (issue 16), from its own study."""
    study = os.path.join(study_dir, "three_tank_parity.study")
    t0 = time.time()
    table, runs = run_mc(fdi, study, [])
    seconds = time.time() - t0
    # per cell, from the per-run CSV: [scenario, block, value, method, detected %, isolated %,
    # false alarms %, -, mean delay (s)] (the columns of the printed table it is shown beside)
    cells = {}
    for (scen, block, value, method), c in tally(runs).items():
        det, iso, falarm, delay = cell_strings(c)
        cells[(scen, value, block)] = [scen, block, value, method, det, iso, falarm, "-", delay]
    fa = float(cells[("none", "-", "-")][6])
    ts = 0.68
    d2 = [float(c[8]) / ts for k, c in cells.items() if k[0] == "bias" and abs(float(k[1])) == 2]
    d4 = [float(c[8]) / ts for k, c in cells.items() if k[0] == "bias" and abs(float(k[1])) == 4]
    # the best CUSUM at a false-alarm rate per 400-sample run on 3 residuals: k = d / 2 = 1,
    # h from Siegmund's approximation; the measured rate and the 1 % target
    def best_at(rate):
        a0 = -400 * 3 / math.log(1 - rate)
        return a0, arl(2.0, 1.0, h_for(a0, 1.0)) - 1.0

    arl0, best = best_at(max(fa, 0.05) / 100.0)
    arl0_target, best_target = best_at(0.01)
    w("\n## The parallel-model parity residual at the detection limit\n")
    w("`configs/study/three_tank_parity.study` (%.0f s): the parity residual of" % seconds)
    w("configs/three_tank_parity.cfg (the tanks' model running beside the loop, driven by the flows")
    w("applied, as in configs/three_tank_drift.cfg) under the same protocol (closed loop, N(0, 1)")
    w("mm noise, the fault from sample 10 on one sensor), 1000 runs a cell of 410 samples, with two")
    w("CUSUMs per residual: one tuned for steps (k = 1, ARL0 2 x 10^5) and the drift-tuned one")
    w("(k = 0.25, ARL0 10^6); either names the sensor. Delays in seconds (0.68 s a sample).\n")
    w(table.strip())
    w("")
    w("- False alarms: %.1f %% of 1000 fault-free runs of 410 samples (the target: at most 1 %%)." % fa)
    def worst(pick, col):
        return min(float(c[col]) for k, c in cells.items() if pick(k))

    two = lambda k: k[0] == "bias" and abs(float(k[1])) == 2  # noqa: E731
    w("- Biases of +-2 mm: detected in at least %.1f %% and the sensor named in at least %.1f %% of"
      % (worst(two, 4), worst(two, 5)))
    w("  the runs of every cell; mean delay %.1f to %.1f samples." % (min(d2), max(d2)))
    w("  The best a single CUSUM can do there at the measured false-alarm rate per 400-sample run")
    w("  on three residuals: ARL0 = 400 x 3 / -ln(1 - %.3f) = %.0f samples per residual, k = d / 2"
      % (fa / 100.0, arl0))
    w("  = 1 for d = 2 sigma (the optimal allowance), h from Siegmund's approximation of the ARL,")
    w("  ARL1 - 1 = %.2f samples after the onset (the onset sample counts 0, as fdi mc counts it);"
      % best)
    w("  the mean measured delay, %.2f samples, is %+.0f %% from it. At the 1 %% target the bound"
      % (sum(d2) / len(d2), 100.0 * (sum(d2) / len(d2) / best - 1.0)))
    w("  is %.2f samples (ARL0 %.0f), %+.0f %% from the measured delay; the drift tests use part of"
      % (best_target, arl0_target, 100.0 * (sum(d2) / len(d2) / best_target - 1.0)))
    w("  the budget, and Siegmund's formula is itself an approximation (a few per cent).")
    w("- Biases of +-4 mm: mean delay %.2f to %.2f samples (the target: at most 1.5)." % (min(d4), max(d4)))
    w("- Calibration 0.99: detected in at least %.1f %%, named in at least %.1f %%."
      % (worst(lambda k: k[0] == "calibration", 4), worst(lambda k: k[0] == "calibration", 5)))
    w("- Drifts of +-0.6 mm/min: the drift-tuned test catches them in at least %.1f %% of the runs"
      % worst(lambda k: k[0] == "drift", 4))
    w("  (named in %.1f %%), in about 75 s." % worst(lambda k: k[0] == "drift", 5))
    sizes = {}
    for method in ("classical", "fuzzy", "statistical", "cusum"):
        full = [b for b in (4, 5, 6, 7, 8)
                if all(float(rows[("bias", method, float(b), s)][0]) >= 100.0 for s in (1, 2, 3))]
        sizes[method] = "%d mm" % full[0] if full else "above 8 mm"
    w("- The bias at which each method detects every run on every sensor: the RLS residual with")
    w("  the classical bound %s, fuzzy forgetting %s, the statistical bound %s, its CUSUM %s;"
      % (sizes["classical"], sizes["fuzzy"], sizes["statistical"], sizes["cusum"]))
    w("  the parity residual %s. The one-step RLS residual sees a bias only"
      % ("2 mm, the smallest tested" if worst(two, 4) >= 100.0 else "not at 2 mm"))
    w("  as a jump at its onset (SPEC.md section 3); the parallel model keeps it for as long as it")
    w("  lasts.")


def kalman_section(fdi, study_dir, w):
    """The Kalman-innovation detector beside the parity residual (issue 32), from its study, and
    how its state noise Q trades following the plant against seeing a fault."""
    study = os.path.join(study_dir, "three_tank_kalman.study")
    t0 = time.time()
    table, runs = run_mc(fdi, study, [])
    seconds = time.time() - t0
    cells = cells_of(runs)
    two, drift = bias_2mm, drifts

    def worst_det(cs, pick):
        return worst_rate(cs, pick, 1)

    fa = false_alarm_rate(cells)
    # the same study at other Q, 200 runs a cell: the price of a filter that follows the plant
    sweep = []
    for q in ("0.01", "0.001", "0.0001", "1e-06"):
        cs = cells_of(run_mc(fdi, study, ["model.Q=%s" % q], 200)[1])
        sweep.append((q, false_alarm_rate(cs), worst_det(cs, two), mean_delay(cs, two),
                      worst_det(cs, drift), mean_delay(cs, drift)))
    w("\n## A Kalman-innovation detector beside it\n")
    w("`configs/study/three_tank_kalman.study` (%.0f s): the same protocol and the same two CUSUMs" % seconds)
    w("per residual, on the normalised innovations Z of a steady-state [kalman](blocks/kalman.md)")
    w("filter of the same linearised model (configs/three_tank_kalman.cfg: R = 1 mm^2 for the")
    w("sensors, Q = 10^-4 mm^2 a sample standing for what the linearisation misses), 1000 runs a")
    w("cell.\n")
    w(table.strip())
    w("")
    w("- False alarms: %.1f %% of 1000 fault-free runs (the parity residual's budget, 1 %%)." % fa)
    w("- Biases of +-2 mm: detected in at least %.1f %% of the runs of every cell, mean delay %.2f s;"
      % (worst_det(cells, two), mean_delay(cells, two)))
    w("  drifts of +-0.6 mm/min in at least %.1f %%, mean delay %.1f s."
      % (worst_det(cells, drift), mean_delay(cells, drift)))
    w("- What Q does (the same study, 200 runs a cell): a filter that trusts its model less follows")
    w("  the measurements, a sensor fault with them, and its innovations show the fault only until")
    w("  the estimate has absorbed it. Q -> 0 is the parallel model of the parity residual (K -> 0),")
    w("  the best detector for a plant the model describes this well.\n")
    w("| Q (mm^2 a sample) | false alarms % | bias +-2 mm: worst detected % | its mean delay (s) | drift: worst detected % | its mean delay (s) |")
    w("|---|---|---|---|---|---|")
    for q, f, d2, t2, dd, td in sweep:
        w("| %s | %.1f | %.1f | %.2f | %.1f | %.1f |" % (q, f, d2, t2, dd, td))


def gos_section(fdi, study_dir, w):
    """The generalised observer scheme: a bank of Kalman filters, each blind to one sensor."""
    study = os.path.join(study_dir, "three_tank_gos.study")
    t0 = time.time()
    table, runs = run_mc(fdi, study, [])
    seconds = time.time() - t0
    cells = cells_of(runs)
    two, drift = bias_2mm, drifts
    fa = false_alarm_rate(cells)
    w("\n## The generalised observer scheme\n")
    w("`configs/study/three_tank_gos.study` (%.0f s): three steady-state Kalman filters of the same" % seconds)
    w("model, observer i fed with every sensor but h_i (configs/three_tank_gos.cfg), each with the")
    w("two CUSUMs on its two normalised innovations at twice the ARL0 above (twelve tests share the")
    w("budget of six). A fault on sensor j shows in every observer but the j-th; the signature names")
    w("the sensor whose observer stays quiet while the others fire. 1000 runs a cell.\n")
    w(table.strip())
    w("")
    w("- False alarms: %.1f %% of 1000 fault-free runs." % fa)
    w("- Biases of +-2 mm: isolated in at least %.1f %% of the runs of every cell; detected after"
      % worst_rate(cells, two, 2))
    w("  %.2f s, isolated after %.2f s on average (the second observer must fire too)."
      % (mean_delay(cells, two), mean_isolation_delay(runs, two)))
    w("- Drifts of +-0.6 mm/min: isolated in at least %.1f %%, detected after %.1f s, isolated after"
      % (worst_rate(cells, drift, 2), mean_delay(cells, drift)))
    w("  %.1f s. Against the dedicated residuals (one per sensor) the bank pays a few seconds to"
      % mean_isolation_delay(runs, drift))
    w("  isolate, and gains an estimate of the plant that a single faulty sensor cannot corrupt:")
    w("  the observer without it.")


def noise_section(fdi, study_dir, w):
    """Section 4.4's question: the fuzzy test as the sensor noise changes, with the breakpoints
    fixed in mm and set from the noise (rls eta_unit = noise)."""
    study = os.path.join(study_dir, "three_tank_noise.study")
    t0 = time.time()
    table, runs = run_mc(fdi, study, [])
    seconds = time.time() - t0
    cells = {}  # (sigma, units, method) -> scenario/value -> [runs, detected, false alarms]
    for r in runs:
        sigma = float(r["setting"].split(" ")[0].split("=")[1])
        units = "noise" if "eta_unit" in r["setting"] else "mm"
        key = "none" if r["fault"] == "0" else (r["scenario"], abs(float(r["value"])))
        c = cells.setdefault((sigma, units, r["method"]), {}).setdefault(key, [0, 0, 0])
        c[0] += 1
        c[1] += int(r["detected"])
        c[2] += int(r["false_alarm"])
    faults = [("bias", 4.0), ("bias", 6.0), ("bias", 8.0), ("calibration", 0.98),
              ("calibration", 0.96)]

    def rate(c, col):
        return 100.0 * c[col] / c[0]

    w("\n## The sensor noise changes: breakpoints fixed or set from the noise\n")
    w("Seed 000's section 4.4 asks what the fuzzy test does when the noise changes, and its")
    w("conclusion proposes eta_min and eta_max set from the sensor noise. The rls block's")
    w("`eta_unit = \"noise\"` reads them in standard deviations of d_eps, its RMS over the first")
    w("`calibrate` samples (here 50; lambda is held and UNCERTAIN until then; NOISE shows it), so")
    w("the test stays where its false-alarm rate was set. `configs/study/three_tank_noise.study`")
    w("(%.0f s): the shipped study with N(0, sigma^2) on every level sensor, sigma = 0.5 to 3 mm," % seconds)
    w("each sigma twice: the shipped breakpoints in mm (1.25 and 4, tuned at 1 mm) and in noise units")
    w("(1.5 and 4.7: the same at 1 mm, where d_eps's RMS is 0.85 mm); the fault from sample 60, after")
    w("the calibration, 100 samples after it, so a fault-free run is watched for 160 samples.")
    w("Detection in percent, the mean of the three sensors; the classical test (t = 5.5 mm) beside")
    w("it on the same runs:\n")
    w("| sigma (mm) | method | breakpoints | false alarms %% | %s | mean detected %% |" %
      " | ".join(("bias %g" if k[0] == "bias" else "gamma %g") % k[1] for k in faults))
    w("|---|---|---|---|%s---|" % ("---|" * len(faults)))
    fa_of = {}
    for (sigma, units, method) in sorted(cells, key=lambda k: (k[0], k[2], k[1])):
        if method == "classical" and units == "noise":
            continue  # the classical test does not read the breakpoints: the same runs twice
        c = cells[(sigma, units, method)]
        per = []
        for f in faults:
            hit = [v for k, v in c.items() if k == f]
            per.append(rate(hit[0], 1) if hit else float("nan"))
        det = [rate(v, 1) for k, v in c.items() if k != "none"]
        fa_of[(sigma, units, method)] = rate(c["none"], 2)
        w("| %g | %s | %s | %.0f | %s | %.1f |" % (
            sigma, method, "-" if method == "classical" else ("noise units" if units == "noise"
                                                               else "mm"),
            rate(c["none"], 2), " | ".join("%.0f" % x for x in per), sum(det) / len(det)))
    sigmas = sorted({k[0] for k in cells})
    w("")
    w("- Breakpoints in mm: false alarms %s %% at sigma = %s mm. In noise units: %s %%." % (
        ", ".join("%.0f" % fa_of[(x, "mm", "fuzzy")] for x in sigmas),
        ", ".join("%g" % x for x in sigmas),
        ", ".join("%.0f" % fa_of[(x, "noise", "fuzzy")] for x in sigmas)))
    w("  Set from the noise, the test keeps its false-alarm rate (within the 1-2 % a 50-sample")
    w("  calibration's 10 % error on the RMS costs) while the noise grows six-fold; fixed in mm it")
    w("  fires on the noise itself from 2 mm on, as the classical test with its fixed t does.")
    w("- What a fault of a given size leaves to detect falls with the noise either way: the")
    w("  detection rates at 2 and 3 mm are those of faults of 4-8 mm in 2-3 mm of noise, no longer")
    w("  a tuning matter. Below the tuning noise (0.5 mm) the noise units gain most: the same")
    w("  breakpoints in mm are too wide for the smaller d_eps.")
    w("")
    w("The grid as `fdi mc` prints it:\n")
    w(table.strip())
    noise_step(fdi, study_dir, w)


def noise_step(fdi, study_dir, w):
    """The noise doubling during a run: the breakpoints in mm, calibrated once, or following it."""
    study = os.path.join(study_dir, "three_tank_noise_step.study")
    t0 = time.time()
    table, runs = run_mc(fdi, study, [])
    seconds = time.time() - t0
    c = {}  # (setting, method) -> [fault-free runs, false alarms, fault runs, detected]
    for r in runs:
        k = c.setdefault((r["setting"], r["method"]), [0, 0, 0, 0])
        if r["fault"] == "0":
            k[0] += 1
            k[1] += int(r["false_alarm"])
        else:
            k[2] += 1
            k[3] += int(r["detected"])

    def label(setting):
        if "eta_unit" not in setting:
            return "mm (1.25, 4)"
        rate = [x.split("=")[1] for x in setting.split(" ") if x.startswith("est.noise_rate=")]
        return "noise units, " + ("calibrated once" if not rate else "noise_rate " + rate[0])
    w("\n### The noise grows during a run\n")
    w("`configs/study/three_tank_noise_step.study` (%.0f s, 100 runs a cell): from sample 60 a" % seconds)
    w("second noise source (the `more_noise` blocks, sigma sqrt(3) mm) takes every level sensor from")
    w("1 to 2 mm; a -8 mm bias from sample 160 tests what detection is left, and every decision")
    w("before it is a false alarm. The breakpoints in noise units either keep the calibration of the")
    w("first 50 samples or follow the noise (`noise_rate`, the exponential mean of d_eps^2 over the")
    w("samples within 4 NOISE):\n")
    w("| method | breakpoints | false alarms % (260 samples, the noise doubled at 60) | -8 mm bias "
      "from 160: detected % (mean of h1, h2, h3) |")
    w("|---|---|---|---|")
    fa_of = {}
    for (setting, method), (nf, fa, nd, det) in sorted(c.items(), key=lambda x: (x[0][1], x[0][0])):
        if method == "classical" and "eta_unit" in setting:
            continue  # the classical test does not read the breakpoints
        fa_of[(label(setting), method)] = 100.0 * fa / nf
        w("| %s | %s | %.0f | %.0f |" % (method, "-" if method == "classical" else label(setting),
                                        100.0 * fa / nf, 100.0 * det / nd))
    w("")
    w("- Calibrated once, the breakpoints in noise units are the breakpoints in mm of the")
    w("  calibration's noise: when the noise doubles they fire as those do (%.0f %% and %.0f %%)." % (
        fa_of[("noise units, calibrated once", "fuzzy")], fa_of[("mm (1.25, 4)", "fuzzy")]))
    w("- Following the noise, they cut the false alarms to %.0f %%, %.0f %% and %.0f %% (noise_rate" % (
        fa_of[("noise units, noise_rate 0.02", "fuzzy")], fa_of[("noise units, noise_rate 0.1", "fuzzy")],
        fa_of[("noise units, noise_rate 0.3", "fuzzy")]))
    w("  0.02, 0.1, 0.3), not to the 0-2 % of a calibration at the right noise (the table above):")
    w("  until the estimate has caught up, the doubled noise reaches the box as a change, and a")
    w("  faster rate makes the estimate itself noisy. A sudden doubling of a sensor's noise is a")
    w("  change of the sensor, and the test reports it in a quarter of the runs at best; what the")
    w("  breakpoints in noise units hold is the false-alarm rate of a noise they were calibrated on,")
    w("  whatever its level.")
    w("")
    w("As `fdi mc` prints it:\n")
    w(table.strip())


E_SPREAD = 1.1  # mm: the one-step error's standard deviation, fault-free (sigma = 1.1 above)


def actuator_section(fdi, study_dir, w):
    """Pump faults beside sensor faults: what each test detects, and which sensor it names."""
    study = os.path.join(study_dir, "three_tank_actuator.study")
    t0 = time.time()
    table, runs = run_mc(fdi, study, [])
    seconds = time.time() - t0
    cells = tally(runs)  # (scenario, block, value, method) -> runs, detected, isolated, fa, delays
    fired = {}  # pump cells: the fuzzy residuals raised, per pattern
    for r in runs:
        if r["method"] == "fuzzy" and r["scenario"].startswith("pump"):
            raised = tuple(i for i in (1, 2, 3) if r.get("symptom_%d" % i) == "1")
            k = (r["scenario"], r["value"])
            fired.setdefault(k, {})
            fired[k][raised] = fired[k].get(raised, 0) + 1

    def cell(scen, block, value, method):
        n, det, iso, fa, dsum = cells[(scen, block, value, method)]
        return 100.0 * det / n, 100.0 * iso / n, dsum / det if det else float("nan")

    # the one-step error the pump's loss leaves: its mean over the 100 samples after the onset,
    # 20 seeds, against the fault-free runs of the same seeds
    cfg = os.path.join(study_dir, "three_tank_study.cfg")

    def mean_error(sets, j):
        total, n = 0.0, 0
        for seed in range(1, 21):
            out = subprocess.run([fdi, "sim", "--seed", str(seed), "--ticks", "110"] +
                                 [x for s in sets for x in ("--set", s)] + [cfg, "est.E[%d]" % j],
                                 check=True, capture_output=True, text=True).stdout.split("\n")
            for line in out[12:]:
                if line:
                    total += float(line.split(",")[1])
                    n += 1
        return total / n
    shift1 = mean_error(["pump1.gamma=0.7"], 0) - mean_error([], 0)
    w("\n## Actuator faults: the pumps losing efficiency\n")
    w("Seed 000's conclusion proposes the fuzzy forgetting factor for actuator faults. In")
    w("`configs/study/three_tank_actuator.study` (%.0f s, 100 runs a cell) pump 1 or pump 2 delivers" % seconds)
    w("gamma times its command from sample 10 (the `pump1`, `pump2` fault blocks between the LQ servo")
    w("and the tanks; the estimators read the command, as a DCS would), beside a -6 mm bias on each")
    w("sensor; the three decisions of the shipped study on the same runs. \"Named\" is the share of")
    w("runs whose first decision names the sensor of the tank the pump fills (h1 for pump 1, h3 for")
    w("pump 2): a pump fault taken for that sensor's fault.\n")
    w("| fault | fuzzy: detected % | named % | classical: detected % | CUSUM: detected % | named % | "
      "its mean delay (s) |")
    w("|---|---|---|---|---|---|---|")
    for scen, block, values in (("pump1", "pump1", ["0.9", "0.8", "0.7", "0.5"]),
                                ("pump2", "pump2", ["0.9", "0.8", "0.7", "0.5"]),
                                ("bias", "bias1", ["-6"]), ("bias", "bias2", ["-6"]),
                                ("bias", "bias3", ["-6"])):
        for v in values:
            fd, fn, _ = cell(scen, block, v, "fuzzy")
            cd, _, _ = cell(scen, block, v, "classical")
            ud, un, ut = cell(scen, block, v, "cusum")
            label = "%s gamma %s" % (block, v) if scen != "bias" else "%s %s mm" % (block, v)
            w("| %s | %.0f | %.0f | %.0f | %.0f | %.0f | %.2f |" % (label, fd, fn, cd, ud, un, ut))
    fa = {m: 100.0 * cells[("none", "-", "-", m)][3] / cells[("none", "-", "-", m)][0]
          for m in ("fuzzy", "classical", "cusum")}
    w("")
    w("False alarms in the 100 fault-free runs: fuzzy %.0f %%, classical %.0f %%, CUSUM %.0f %%." % (
        fa["fuzzy"], fa["classical"], fa["cusum"]))
    worst_fz = max(cell(s, s, v, "fuzzy")[0] for s in ("pump1", "pump2")
                   for v in ("0.9", "0.8", "0.7", "0.5"))
    cusum_min = min(cell(s, s, v, "cusum")[0] for s in ("pump1", "pump2")
                    for v in ("0.9", "0.8", "0.7", "0.5"))
    pumps = [(sc, v) for sc in ("pump1", "pump2") for v in ("0.9", "0.8", "0.7", "0.5")]
    det_n = sum(cells[(sc, sc, v, m)][1] for sc, v in pumps for m in ("fuzzy", "classical", "cusum"))
    named_n = sum(cells[(sc, sc, v, m)][2] for sc, v in pumps for m in ("fuzzy", "classical",
                                                                          "cusum"))
    pump_delay = [cell(sc, sc, v, "cusum")[2] for sc, v in pumps]
    bias_delay = [cell("bias", b, "-6", "cusum")[2] for b in ("bias1", "bias2", "bias3")]
    pats = {}
    for k, d in fired.items():
        for p, n in d.items():
            if p:
                pats[p] = pats.get(p, 0) + n
    w("")
    w("- The fuzzy test detects at most %.0f %% of any pump cell, even at half the flow; the" % worst_fz)
    w("  CUSUM of the same one-step errors at least %.0f %%. A pump's loss is no step in the" % cusum_min)
    w("  error: the LQ servo's integral action raises the command until the level is back, and the")
    w("  estimator of the pump's tank sees a flow that no longer gives the level it learnt. At gamma")
    w("  0.7 on pump 1 the mean one-step error of h1 over the 100 samples after the onset moves by")
    w("  %.2f mm (20 seeds, against the same seeds fault-free), %.2f of the one-step error's %.1f mm" %
      (shift1, abs(shift1) / E_SPREAD, E_SPREAD))
    w("  spread: a small persistent shift, which d_eps (a difference of errors N samples apart)")
    w("  cancels, and which a CUSUM accumulates (its mean delays %.0f to %.0f s on the pumps, %.1f to" %
      (min(pump_delay), max(pump_delay), min(bias_delay)))
    w("  %.1f s on the sensor steps)." % max(bias_delay))
    w("- Where any test fires on a pump fault it names the sensor of the pump's tank (%d of the %d" %
      (named_n, det_n))
    w("  detections of the three tests; fuzzy residuals raised: %s): each pump feeds one tank, so its" %
      (", ".join("%s in %d runs" % (" + ".join("r'%d" % i for i in p), n)
                 for p, n in sorted(pats.items())) or "none"))
    w("  fault shows in that tank's residual alone, the signature of that level sensor's fault. The")
    w("  per-output lambdas cannot separate them; what differs is the time course (a step at the")
    w("  onset against a slow shift), which a residual of the pump itself, a flow measurement or the")
    w("  mass balance of the totalisers, would have to provide.")
    w("")
    w("The study as `fdi mc` prints it:\n")
    w(table.strip())

def main():
    fdi, study = sys.argv[1], sys.argv[2]
    t0 = time.time()
    grid_study = os.path.join(os.path.dirname(study), "three_tank_grid.study")
    grid = {"statistical": [], "cusum": []}
    prefix = {"statistical": "stat.", "cusum": "cusum."}
    # the grid study's per-run CSV: per setting and method, the fault-free cell's false alarms
    # and the detection rate over the fault cells
    counts = {}
    for r in run_mc(fdi, grid_study, [])[1]:
        if r["method"] not in grid or not r["setting"].startswith(prefix[r["method"]]):
            continue
        c = counts.setdefault((int(r["grid"]), r["setting"], r["method"]), [0, 0, 0, 0])
        if r["fault"] == "0":
            c[0] += 1
            c[1] += int(r["false_alarm"])
        else:
            c[2] += 1
            c[3] += int(r["detected"])
    for (_, setting, method), (nf, fa_n, nd, det) in sorted(counts.items()):
        fa_pct, det_pct = 100.0 * fa_n / nf, 100.0 * det / nd
        # false alarms plus the mean missed rate: fa + (100 - mean detected)
        grid[method].append((setting.split(" "), fa_pct, fa_pct + 100.0 - det_pct))
    chosen, sweep_lines = [], []
    for method, settings in grid.items():
        best = None
        for sets, f, sc in settings:
            sweep_lines.append("| %s | `%s` | %.1f | %.1f |" % (method, " ".join(sets), f, sc))
            if best is None or sc < best[0]:
                best = (sc, sets)
        chosen += best[1]
    rows, fa = parse(run_mc(fdi, study, chosen))
    shipped, _ = parse(run_mc(fdi, study, []))
    if shipped != rows:
        sys.stderr.write("study_report: the study as shipped does not give the chosen tuning's "
                         "figures: write %s into %s\n" % (" ".join(chosen), study))
        sys.exit(1)
    seconds = time.time() - t0
    table_methods = ("classical", "fuzzy", "statistical", "cusum")
    out = []
    w = out.append
    w("# Results: seed 000's three-tank study, reproduced\n")
    w("Regenerate: `make study` (`scripts/study_report.py` runs `build/fdi mc` on all cores and")
    w("rewrites this page). The last run took %.0f s of wall time on the 2-core machine of" % seconds)
    w("[performance.md](performance.md): %d studies of 2800 runs of 110 samples each (the grid" %
      (len(grid["statistical"]) + len(grid["cusum"]) + 2))
    w("study, the chosen tuning and the study as shipped), then the variant and parity studies.\n")
    w("Setup (`configs/study/three_tank_study.cfg`): the three-tank closed loop with LQ servo and")
    w("N(0, 1 mm^2) sensor noise; RLS estimators y(k+1) = A y(k) + B u(k) + c per level, started")
    w("from the batch least-squares fit of 150 nominal samples, fuzzy forgetting as in")
    w("[blocks/rls.md](blocks/rls.md); the fault from sample 10 on one sensor, 100 runs per cell")
    w("(seeds 1 to 100, the same for every cell), 100 samples after the onset. Classical: |y - yhat|")
    w("> t = 5.5; fuzzy: 1 - lambda > t' = 0.1; both with the \"exactly one residual\" rule. A run")
    w("counts as detected when its first event comes after the onset, isolated when that event names")
    w("the faulty sensor; fault-free runs of the same length give the false-alarm rate, which the")
    w("paper does not report.\n")
    w("Seed 002's evaluations of the same residual e = y - yhat (mu = 0, sigma = 1.1 mm from")
    w("fault-free runs): a statistical bound |e - mu| > delta sigma, and a two-sided CUSUM of")
    w("e / sigma, with their parameters chosen by minimising false alarms plus missed faults over")
    w("the grid below. Chosen: `%s`.\n" % " ".join("--set " + c for c in chosen))
    w("False alarms in 100 fault-free runs of 110 samples:\n")
    w("| method | false alarms % |")
    w("|---|---|")
    for m in table_methods:
        w("| %s | %g |" % (m, fa[m]))
    w("")
    for scen, title, values in (("bias", "Table 3: bias beta (mm)", [4, 5, 6, 7, 8]),
                                ("calibration", "Table 4: calibration gamma", [0.99, 0.98, 0.97, 0.96])):
        w("## %s\n" % title)
        w("Detection rate in percent, paper / ours (ours isolated, mean delay in s):\n")
        w("| method | sensor | " + " | ".join(str(v) for v in values) + " |")
        w("|---|---|" + "---|" * len(values))
        for method in table_methods:
            for sensor in (1, 2, 3):
                cells = []
                for v in values:
                    paper = PAPER[(scen, method)][v][sensor - 1] if (scen, method) in PAPER else "-"
                    det, iso, _, delay = rows.get((scen, method, float(v), sensor), ("?", "?", "?", "?"))
                    cells.append("%s / **%s** (%s, %s)" % (paper, pct(det), pct(iso), delay))
                w("| %s | h%d | %s |" % (method, sensor, " | ".join(cells)))
        w("")
    w("## Residuals of one run\n")
    w("The h1 residuals of run 1 with a -4 mm bias from sample 10, against the fault-free run of the")
    w("same seed, with the thresholds (dashed): the one-step error e1 with delta sigma and t, the")
    w("fuzzy residual r'1 with t', and the CUSUM statistic over h.\n")
    w("![residuals](images/study_residuals.png)\n")
    w("## The grid of seed 002's evaluations\n")
    w("`configs/study/three_tank_grid.study` (the study once per setting):\n")
    w("| method | setting | false alarms % | false alarms + mean missed % |")
    w("|---|---|---|---|")
    out.extend(sweep_lines)
    w("")
    w("## Reading\n")
    # The target: match or beat the paper's fuzzy detection rate in every cell, <= 1 % false alarms.
    for m in table_methods:
        if fa[m] > 1.0:
            w("- %s: %g %% false alarms, above the 1 %% the target allows." % (m, fa[m]))
            continue
        short = []
        cells = 0
        for (scen, values) in (("bias", [4, 5, 6, 7, 8]), ("calibration", [0.99, 0.98, 0.97, 0.96])):
            for v in values:
                for sensor in (1, 2, 3):
                    cells += 1
                    paper = PAPER[(scen, "fuzzy")][v][sensor - 1]
                    ours = float(rows[(scen, m, float(v), sensor)][0])
                    if ours < paper:
                        short.append("%s %g h%d (%g %% against %d %%)" % (scen, v, sensor, ours, paper))
        if not short:
            w("- **%s** meets the target: at least the paper's fuzzy detection rate in all %d cells, with"
              " %g %% false alarms." % (m, cells, fa[m]))
        else:
            w("- %s: at least the paper's fuzzy rate in %d of %d cells, %g %% false alarms; short in %s."
              % (m, cells - len(short), cells, fa[m], "; ".join(short)))
    w("- Against the paper's own two methods: our fuzzy method falls short of the paper's at small")
    w("  faults and matches it at large ones; our classical method detects small biases far more")
    w("  often than the paper's classical method.")
    w("- Why, as far as measured: our estimators see the bias mainly as a step in the one-step")
    w("  prediction error at its onset (SPEC.md section 3); with a threshold of 5.5 mm on a")
    w("  prediction error of about 1.4 mm standard deviation, the classical test catches that step")
    w("  in proportion to beta. The fuzzy factor needs the error change d_eps to be Positive for")
    w("  two samples in a row to fall below 0.9 (the rule table goes Great -> Mean -> Small), which")
    w("  a single step gives only when it is large. The paper's exact error definition, window N and")
    w("  sign convention are not given; see [blocks/rls.md](blocks/rls.md) for the tuning used.")
    w("- The pattern across sensors matches the paper's for calibration faults: h1 (400 mm) is the")
    w("  easiest, h3 (200 mm) the hardest, since gamma scales the level.")
    w("- Seed 002's evaluations: the statistical bound with its delta chosen is the classical test")
    w("  with another threshold (the residual is the same). The CUSUM accumulates what is left of")
    w("  the fault in the residual after its onset step, a small persistent shift, and so detects")
    w("  small faults that a bound on single samples misses, at the price of a longer delay (2 to")
    w("  7 s against well under 1 s). The residuals of a closed-loop RLS are correlated: the")
    w("  false-alarm rates are well above what an ARL design for independent samples promises,")
    w("  hence the grid rather than the design formula.")
    fidelity_section(fdi, os.path.dirname(study), rows, fa, w)
    parity_section(fdi, os.path.dirname(study), rows, w)
    kalman_section(fdi, os.path.dirname(study), w)
    gos_section(fdi, os.path.dirname(study), w)
    noise_section(fdi, os.path.dirname(study), w)
    actuator_section(fdi, os.path.dirname(study), w)
    print("\n".join(out))


if __name__ == "__main__":
    main()
