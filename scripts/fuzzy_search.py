#!/usr/bin/python3
"""Searches the set-ups seed 000 leaves open for the one whose fuzzy column comes closest to the
paper's tables 3 and 4, and writes docs/results-fuzzy-search.md.

    scripts/fuzzy_search.py FDI [--quick] > docs/results-fuzzy-search.md   (make fuzzy-search)

Each set-up is the shipped study (configs/study/three_tank_study.cfg, 100 runs a cell, seeds 1 to
100, the fuzzy decision only) with some parameters set; `fdi mc` runs up to 64 of them as one grid
study. Its score is the chi-square distance of its 27 detection rates to the paper's,
    chi2 = sum over cells (ours - paper)^2 / (pbar (1 - pbar) (1/100 + 1/100)),
pbar the two rates' mean (at least 0.5 %: a cell where both are 0 or 100 costs nothing), the
difference of two binomial rates of 100 runs each. A set-up is admissible when its 100 fault-free
runs give no false alarm (the paper's implied rate; one is allowed in a second ranking).

Stage 1 is the full grid over the fuzzy box's reading of the error (window N, breakpoints eta_min
and eta_max, the error's sign, the paper's or the symmetric rule table) and the sensor noise;
stage 2 varies, around the five best of stage 1, the choices that change the estimator or the
run (P(0) = G I, the universe of lambda, the adaptation switch, the error the box reads, the
fault's onset); stage 3 refines the noise, N and the breakpoints around the two best so far. The sensitivity of a choice is the spread of its profile: for each value, the
best admissible score with that value. Studies already run by the same build/fdi are read back
from their CSVs in $FDI_SEARCH_DIR (default build/search), not run again.
Standard library only.
"""
import csv
import itertools
import math
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from study_report import PAPER  # noqa: E402  (the paper's tables, one copy)

RUNS = 100
BIAS = [4, 5, 6, 7, 8]
GAMMA = [0.99, 0.98, 0.97, 0.96]
WORK = os.environ.get("FDI_SEARCH_DIR", "build/search")  # the studies and their CSVs

# Stage 1: the box's input, as the paper leaves it open.
WINDOWS = [1, 2, 3, 5]
ETA = [(a, b) for a in (0.25, 0.5, 1.25, 2.5) for b in (1.0, 2.0, 4.0, 6.0, 10.0) if a < b]
SIGNS = [1, -1]
RULES = {"paper": "[0, 1, 2,  1, 2, 2,  0, 0, 1]", "symmetric": "[0, 0, 1,  1, 2, 2,  0, 0, 1]"}
# Stage 2: the estimator and the decision.
G = [0.01, 0.1, 1.0]
LAMBDA_POINTS = {"0.8-1": "[0.8, 0.85, 0.9, 0.95, 1.0]", "0.85-1": "[0.85, 0.8875, 0.925, 0.9625, 1.0]"}
SWITCH = {"off": [], "on": ["est.su=0.1", "est.sy=0.02", "est.u_max=[100.0, 100.0]",
                          "est.y_n=[400.0, 300.0, 200.0]", "est.trace_max=1e300"]}
RESIDUAL = {"one-step": "one_step", "simulation": "simulation"}
# The sensor noise: the stated N(0, 1), and the levels at which the one-step error has about unit
# variance (0.7: the classical column's reading, below) or less.
NOISE = [1.0, 0.7, 0.5]
ONSET = [10, 60]  # the sample the fault starts at (60: the estimator settled for 50 more)
FAULT_BLOCKS = ["bias1", "bias2", "bias3", "cal1", "cal2", "cal3"]


# the stage-2 choices and the value stage 1 holds them at
STAGE2 = {"G": 0.1, "lambda": "0.8-1", "switch": "off", "residual": "one-step", "onset": 10}


def base_sets(c):
    """The --set strings of a set-up's stage-1 choices."""
    return ("est.window=%d" % c["N"], "est.eta_min=%g" % c["eta_min"],
            "est.eta_max=%g" % c["eta_max"], "est.error_sign=%d" % c["error_sign"],
            "est.rules=%s" % RULES[c["rules"]]) + tuple(
                "noise%d.sigma=%g" % (i, c["noise"]) for i in (1, 2, 3))


def all_sets(c):
    """The --set strings of a set-up, stage-2 choices included."""
    return base_sets(c) + ("est.G=%g" % c["G"], "est.lambda_points=%s" % LAMBDA_POINTS[c["lambda"]],
                           'est.mode="%s"' % RESIDUAL[c["residual"]]) + tuple(SWITCH[c["switch"]])


def fine_grid(c, quick):
    """Stage 3's values around a set-up: the noise, N and the breakpoints a step either side."""
    def around(v, steps):
        return sorted({round(v * f, 4) for f in steps})
    return (around(c["noise"], (0.8, 1.0, 1.2)),
            sorted({max(1, c["N"] + d) for d in ((0,) if quick else (-1, 0, 1, 3))}),
            around(c["eta_min"], (0.6, 1.0, 1.4)), around(c["eta_max"], (0.75, 1.0, 1.25)))


def fz(r):
    return r[1]["fuzzy"]


def cl(r):
    return r[1]["classical"]


def admissible(r, allowed=0.0):
    """No false alarm of the fuzzy test in the fault-free runs (or at most `allowed`)."""
    return fz(r)[("none", 0, 0)] <= allowed


def study_text(config, onset, grid=None, sets=()):
    """A study of both decisions on the shipped cells, the fault from sample `onset` (every fault
    block's t_start set in every run), 100 samples after it; `sets` in every run, and one entry
    per set-up of `grid`."""
    sets = (onset_sets(onset) if onset != 10 else ()) + tuple(sets)
    lines = [
        'config = "%s";' % config, "runs = %d;" % RUNS, "ticks = %d;" % (onset + 100),
        "onset = %.4f;" % (0.68 * onset),
        'methods = ( { name = "fuzzy"; fault = "isolate.FAULT"; },',
        '            { name = "classical"; fault = "classic_iso.FAULT"; } );',
        "scenarios = (", '  { name = "none"; },',
        '  { name = "bias"; blocks = ["bias1", "bias2", "bias3"]; param = "bias";',
        "    values = [%s]; }," % ", ".join("%.1f" % -b for b in BIAS),
        '  { name = "calibration"; blocks = ["cal1", "cal2", "cal3"]; param = "gamma";',
        "    values = [%s]; }" % ", ".join("%.2f" % g for g in GAMMA), ");"]
    if sets:
        lines.append("set = [%s];" % quoted(sets))
    if grid is not None:
        lines.append("grid = (\n%s\n);" % ",\n".join("  [%s]" % quoted(g) for g in grid))
    return "\n".join(lines) + "\n"


def onset_sets(onset):
    return tuple("%s.t_start=%.4f" % (b, 0.68 * onset) for b in FAULT_BLOCKS)


def quoted(sets):
    """--set strings as the elements of a libconfig list."""
    return ", ".join('"%s"' % s.replace('"', '\\"') for s in sets)


def run_grid(fdi, setups, tag, onset=10):
    """Per set-up (a tuple of --set strings) and method, {cell: detected fraction} with cell
    ('none', 0, 0) the false-alarm fraction; up to 64 set-ups per fdi mc."""
    os.makedirs(WORK, exist_ok=True)
    config = os.path.relpath("configs/study/three_tank_study.cfg", WORK)
    out = {}
    for start in range(0, len(setups), 64):
        chunk = setups[start:start + 64]
        path = os.path.join(WORK, "%s_%d.study" % (tag, start // 64))
        text, csv_path = study_text(config, onset, chunk), path + ".csv"
        # a study already run by this fdi is not run again (the runs are deterministic)
        fresh = os.path.exists(csv_path) and os.path.getmtime(csv_path) > os.path.getmtime(fdi)
        if not fresh or open(path).read() != text:
            with open(path, "w") as f:
                f.write(text)
            # to a temporary name first: an interrupted run leaves no CSV to be read back
            subprocess.run([fdi, "mc", "-o", csv_path + ".part", path], check=True,
                           capture_output=True)
            os.replace(csv_path + ".part", csv_path)
        with open(csv_path, newline="") as f:
            for r in csv.DictReader(f):
                setup = chunk[int(r["grid"])]
                if r["scenario"] == "none":
                    key, hit = ("none", 0, 0), int(r["false_alarm"])
                else:
                    v = abs(float(r["value"]))
                    key, hit = (r["scenario"], round(v, 2), int(r["fault"])), int(r["detected"])
                c = out.setdefault(setup, {}).setdefault(r["method"], {}).setdefault(key, [0, 0])
                c[0] += 1
                c[1] += hit
        print("fuzzy_search: %s %d of %d" % (tag, min(start + 64, len(setups)), len(setups)),
              file=sys.stderr)
    return {s: {m: {k: h / n for k, (n, h) in cells.items()} for m, cells in methods.items()}
            for s, methods in out.items()}


def paper_cells(which="fuzzy"):
    cells = {}
    for (scen, method), table in PAPER.items():
        if method != which:
            continue
        for value, rates in table.items():
            for sensor, rate in enumerate(rates, 1):
                cells[(scen, round(float(value), 2), sensor)] = rate / 100.0
    return cells


def chi2(rates, paper):
    total = 0.0
    for k, p in paper.items():
        o = rates[k]
        pbar = min(max(0.5 * (o + p), 0.005), 0.995)
        total += (o - p) ** 2 / (pbar * (1.0 - pbar) * 2.0 / RUNS)
    return total


CHI2_54 = 72.2  # the 95 % point of chi-square with 54 degrees of freedom


def chi2_sf(x, k):
    """P(X > x) for X chi-square with k degrees of freedom (the series of the lower incomplete
    gamma function)."""
    a, t = k / 2.0, x / 2.0
    term = total = 1.0 / a
    n = 1
    while term > 1e-15 * total:
        term *= t / (a + n)
        total += term
        n += 1
    return max(0.0, 1.0 - math.exp(a * math.log(t) - t - math.lgamma(a)) * total)


def mean_gap(rates, paper):
    return 100.0 * sum(abs(rates[k] - p) for k, p in paper.items()) / len(paper)


def describe(choice):
    return ", ".join("%s %s" % (k, v) for k, v in choice.items())


def main():
    fdi = sys.argv[1]
    quick = "--quick" in sys.argv[2:]
    paper = paper_cells()
    results = []  # (choice dict, rates)

    # stage 1
    windows = WINDOWS[:2] if quick else WINDOWS
    noises = NOISE[:2] if quick else NOISE
    etas = [(0.5, 2.0), (1.25, 4.0), (1.25, 10.0), (2.5, 6.0)] if quick else ETA
    stage1 = []
    for sigma, n, (lo, hi), sign, rules in itertools.product(noises, windows, etas, SIGNS, RULES):
        choice = dict(STAGE2, N=n, eta_min=lo, eta_max=hi, error_sign=sign, rules=rules,
                      noise=sigma)
        stage1.append((choice, base_sets(choice)))
    rates = run_grid(fdi, [s for _, s in stage1], "stage1")
    results += [(c, rates[s]) for c, s in stage1]

    # stage 2, around the five best admissible set-ups of stage 1
    ranked = sorted((r for r in results if admissible(r)), key=lambda r: chi2(fz(r), paper))
    stage2 = {}
    for base, _ in ranked[:2 if quick else 5]:
        for g, lam, sw, res, on in itertools.product(G, LAMBDA_POINTS, SWITCH, RESIDUAL, ONSET):
            choice = dict(base, G=g, switch=sw, residual=res, onset=on, **{"lambda": lam})
            if choice == base:
                continue  # stage 1 ran it
            stage2.setdefault(on, []).append((choice, all_sets(choice)))
    for on, entries in stage2.items():
        rates = run_grid(fdi, [s for _, s in entries], "stage2_%d" % on, on)
        results += [(c, rates[s]) for c, s in entries]

    # stage 3: a finer grid of the box's reading and the noise around the two best so far
    ranked = sorted((r for r in results if admissible(r)), key=lambda r: chi2(fz(r), paper))
    seen = [r[0] for r in results]
    stage3 = {}
    for base, _ in ranked[:1 if quick else 2]:
        for sigma, n, lo, hi in itertools.product(*fine_grid(base, quick)):
            choice = dict(base, noise=sigma, N=n, eta_min=lo, eta_max=hi)
            if lo < hi and choice not in seen:
                seen.append(choice)
                stage3.setdefault(choice["onset"], []).append((choice, all_sets(choice)))
    for on, entries in stage3.items():
        rates = run_grid(fdi, [s for _, s in entries], "stage3_%d" % on, on)
        results += [(c, rates[s]) for c, s in entries]

    # a quick run (a check of this script) leaves the shipped study alone
    report(fdi, results, paper, paper_cells("classical"),
           os.path.join(WORK, "best.study") if quick else
           "configs/study/three_tank_fuzzy_best.study")


def cell_order(k):
    return (k[0], -k[1] if k[0] == "calibration" else k[1], k[2])


def cell_name(k):
    return "%s %g h%d" % ("bias" if k[0] == "bias" else "gamma", k[1], k[2])


def study_of(c, config):
    """A set-up as a variant study of the shipped one (@include and its settings)."""
    sets = all_sets(c)
    head = ("# Written by scripts/fuzzy_search.py (make fuzzy-search): the set-up of seed 000's open\n"
            "# choices whose fuzzy column comes closest to the paper's tables 3 and 4\n"
            "# (docs/results-fuzzy-search.md): %s.\n" % describe(c))
    return head + study_text(config, c["onset"], None, sets)


def report(fdi, results, paper, paper_cl, best_study):
    w = sys.stdout.write
    ok = sorted((r for r in results if admissible(r)), key=lambda r: chi2(fz(r), paper))
    one_fa = sorted((r for r in results if admissible(r, 0.01)), key=lambda r: chi2(fz(r), paper))
    shipped = next(r for r in results if r[0] == dict(STAGE2, N=2, eta_min=1.25, eta_max=4.0,
                                                      error_sign=-1, rules="paper", noise=1.0))
    stated = [r for r in ok if r[0]["noise"] == 1.0]
    best_c, best = ok[0][0], ok[0][1]
    w("# Seed 000's fuzzy column: a search of the set-ups the paper leaves open\n\n")
    w("Regenerate: `make fuzzy-search` (`scripts/fuzzy_search.py` runs `build/fdi mc` on all cores, "
      "rewrites this page and `configs/study/three_tank_fuzzy_best.study`; %d set-ups of 2800 "
      "runs each).\n\n" % len(results))
    w("Every set-up is the study of [results.md](results.md) (the three-tank loop, 100 runs a cell, "
      "seeds 1 to 100, 100 samples after the fault) with the fuzzy decision r' = 1 - lambda > t' "
      "= 0.1, the classical |e| > 5.5 beside it on the same runs, and some of the open choices "
      "set. A set-up's score is the chi-square distance of its 27 fuzzy detection rates to the "
      "paper's, each difference over the binomial variance of two rates of 100 runs: a set-up that "
      "reproduced the paper would score about 27, the number of cells (above 40 it is outside the "
      "paper's binomial error at the 5 % level). The same distance for the classical column is "
      "shown beside it: a reading of the paper must fit both. Admissible: no fuzzy false alarm "
      "in 100 fault-free runs (the paper's implied rate).\n\n")
    w("## What the paper leaves open\n\n")
    w("| choice | the paper | searched | stage |\n|---|---|---|---|\n")
    w("| N, the window of d_eps = (eps(k) - eps(k-N)) / N | not given | %s | 1 |\n" %
      ", ".join(map(str, WINDOWS)))
    w("| eta_min, eta_max, the breakpoints of d_eps against the noise | 1.25 and 10 in figure 2's "
      "example, \"a study of the observed process\" | %d pairs, eta_min %s, eta_max %s mm | 1 |\n" %
      (len(ETA), "/".join("%g" % a for a in sorted({a for a, _ in ETA})),
       "/".join("%g" % b for b in sorted({b for _, b in ETA}))))
    w("| the sign of eps | not given | y - yhat, yhat - y | 1 |\n")
    w("| the rule table on a Negative d_eps | table 1 (keeps lambda) | table 1, symmetric | 1 |\n")
    w("| the sensor noise | N(0, 1) | sigma %s mm (0.7: the one-step error of unit variance that "
      "the classical column's rates follow, results.md) | 1 |\n" % ", ".join("%g" % x for x in NOISE))
    w("| P(0) = G I | \"small G\" | %s | 2 |\n" % ", ".join("%g" % g for g in G))
    w("| the universe of lambda | [0.8, 1], \"can be reduced\" | %s | 2 |\n" %
      ", ".join("[%s]" % k.replace("-", ", ") for k in LAMBDA_POINTS))
    w("| the adaptation switch (eqs. 7-10) | given, thresholds not | off, on (S_u 0.1, S_y 0.02) "
      "| 2 |\n")
    w("| the error the box reads | the model's error, the model identified on line | one-step "
      "prediction error (ARX), simulation error (the estimate fed back: an output-error model, "
      "`mode = simulation`) | 2 |\n")
    w("| the fault's onset against the estimator's start | sample 10 | sample 10, sample 60 (50 "
      "more samples to settle; 100 after it either way) | 2 |\n")
    w("| t', lambda(0) | 0.1, 0.96 | held as given | - |\n\n")
    w("Stage 1 is the full grid (%d set-ups); stage 2 varies its choices around the five best "
      "admissible set-ups of stage 1; stage 3 refines the noise, N and the breakpoints a step either "
      "side of the two best so far (noise x 0.8, 1, 1.2; N - 1, N, N + 1, N + 3; eta_min x 0.6, 1, "
      "1.4; eta_max x 0.75, 1, 1.25). How a run counts (its first decision after the onset, within "
      "the 100 samples) is held: with no false alarm in the fault-free runs a decision before the "
      "onset is rare enough not to move a rate.\n\n" %
      (len(NOISE) * len(WINDOWS) * len(ETA) * len(SIGNS) * len(RULES)))

    w("## The best set-ups\n\n")
    w("| rank | set-up | fuzzy chi2 | mean gap, points | classical chi2 | fuzzy false alarms % |\n"
      "|---|---|---|---|---|---|\n")

    def line(name, r):
        w("| %s | %s | %.0f | %.1f | %.0f | %.0f |\n" % (
            name, describe(r[0]), chi2(fz(r), paper), mean_gap(fz(r), paper), chi2(cl(r), paper_cl),
            100 * fz(r)[("none", 0, 0)]))
    for i, r in enumerate(ok[:10], 1):
        line(str(i), r)
    if stated and stated[0] is not ok[0]:
        line("best at the stated noise", stated[0])
    line("shipped (results.md)", shipped)
    if one_fa and one_fa[0] is not ok[0]:
        line("best with one false alarm", one_fa[0])
    joint = min(ok, key=lambda r: chi2(fz(r), paper) + chi2(cl(r), paper_cl))
    line("best for both columns (the sum of the two)", joint)

    w("\n## The best set-up, cell by cell\n\n")
    w("Detection rate in percent: the paper's fuzzy and classical columns, the best set-up's "
      "(rank 1) and the shipped study's, both methods on the same runs; and the best's share of "
      "the fuzzy chi2.\n\n")
    w("| cell | paper fuzzy | best fuzzy | shipped fuzzy | paper classical | best classical | "
      "shipped classical | (best - paper)^2 / var |\n|---|---|---|---|---|---|---|---|\n")
    for k in sorted(paper, key=cell_order):
        p, o = paper[k], best["fuzzy"][k]
        pbar = min(max(0.5 * (o + p), 0.005), 0.995)
        w("| %s | %.0f | %.0f | %.0f | %.0f | %.0f | %.0f | %.1f |\n" % (
            cell_name(k), 100 * p, 100 * o, 100 * fz(shipped)[k], 100 * paper_cl[k],
            100 * best["classical"][k], 100 * cl(shipped)[k],
            (o - p) ** 2 / (pbar * (1 - pbar) * 2 / RUNS)))

    # the method at its best: the admissible set-up at the stated noise that detects most
    top = max(stated, key=lambda r: sum(fz(r)[k] for k in paper))
    w("\n## The fuzzy test at its best against the classical test\n\n")
    w("The admissible set-up at the stated noise that detects most (mean over the 27 cells): %s. "
      "Both tests on the same runs, in percent:\n\n" % describe(top[0]))
    w("| cell | fuzzy | classical | fuzzy - classical |\n|---|---|---|---|\n")
    wins = 0
    for k in sorted(paper, key=cell_order):
        f, c = 100 * fz(top)[k], 100 * cl(top)[k]
        wins += f > c
        w("| %s | %.0f | %.0f | %+.0f |\n" % (cell_name(k), f, c, f - c))
    w("| mean | %.1f | %.1f | %+.1f |\n" % tuple(
        [100 * sum(fz(top)[k] for k in paper) / 27, 100 * sum(cl(top)[k] for k in paper) / 27,
         100 * sum(fz(top)[k] - cl(top)[k] for k in paper) / 27]))

    w("\n## Which choices matter\n\n")
    w("For each choice and value, the best admissible fuzzy chi2 among the set-ups with that value "
      "(a stage-2 choice over stage 2 and the stage-1 set-ups it started from); a choice matters "
      "as much as its profile spreads.\n\n")
    w("| choice | value: best chi2 | spread |\n|---|---|---|\n")
    stage1_keys = ("N", "eta_min", "eta_max", "error_sign", "rules", "noise")
    bases = {tuple(sorted((k, v) for k, v in c.items() if k in stage1_keys))
             for c, _ in results if any(c[k] != STAGE2[k] for k in STAGE2)}
    profiles = []
    for key in list(stage1_keys) + list(STAGE2):
        pool = ok
        if key in STAGE2:
            pool = [r for r in ok if tuple(sorted(
                (k, v) for k, v in r[0].items() if k in stage1_keys)) in bases]
        best_of = {}
        for r in pool:
            v = r[0][key]
            best_of[v] = min(best_of.get(v, float("inf")), chi2(fz(r), paper))
        spread = max(best_of.values()) - min(best_of.values()) if best_of else 0.0
        profiles.append((spread, key, sorted(best_of, key=str), best_of))
    for spread, key, values, best_of in sorted(profiles, reverse=True):
        w("| %s | %s | %.0f |\n" % (key, "; ".join("%s: %.0f" % (v, best_of[v]) for v in values),
                                     spread))

    b4 = [100 * best["fuzzy"][("bias", 4.0, s)] for s in (1, 2, 3)]
    t4 = [100 * fz(top)[("bias", 4.0, s)] for s in (1, 2, 3)]
    x2, x2_stated = chi2(best["fuzzy"], paper), chi2(fz(stated[0]), paper)
    best_wins = sum(best["fuzzy"][k] > best["classical"][k] for k in paper)
    best_ties = sum(best["fuzzy"][k] == best["classical"][k] for k in paper)
    ranked_choices = [key for _, key, _, _ in sorted(profiles, reverse=True)]
    w("\n## Reading\n\n")
    w("- The best admissible set-up scores a fuzzy chi2 of %.0f over 27 cells (P = %.3f that two "
      "studies of the same set-up differ as much; %.1f points of mean gap), %s. Its classical "
      "column scores %.0f; the best set-up for both columns %.0f + %.0f over 54 cells (%.0f at the "
      "5 %% level).\n" % (
          x2, chi2_sf(x2, 27), mean_gap(best["fuzzy"], paper),
          "within the paper's binomial error (40 at the 5 % level)" if x2 <= 40.1 else
          "just outside the paper's binomial error (40 at the 5 % level)" if x2 <= 60 else
          "far outside the paper's binomial error (40 at the 5 % level)",
          chi2(best["classical"], paper_cl), chi2(fz(joint), paper), chi2(cl(joint), paper_cl),
          CHI2_54))
    w("- It needs a sensor noise of %g mm. At the stated N(0, 1) the best admissible set-up is "
      "%s, chi2 %.0f (%.1f points): there the fuzzy column is not reproduced; at its best there "
      "(the table above) the fuzzy test detects %s %% of the 4 mm biases (the paper 64, 76, 86 %%) "
      "and beats the classical test on the same runs in %d of the 27 cells. At %g mm the fuzzy "
      "test beats the classical one in %d cells and ties in %d, as the paper reports.\n" % (
          best_c["noise"], "the shipped one" if stated[0] is shipped else describe(stated[0][0]),
          x2_stated, mean_gap(fz(stated[0]), paper), ", ".join("%.0f" % x for x in t4), wins,
          best_c["noise"], best_wins, best_ties))
    w("- The paper's classical column follows P(beta + N(0, 1) > 5.5), a one-step error of unit "
      "spread (results.md), where our loop's one-step error at 1 mm of sensor noise spreads 1.1 to "
      "1.4 mm: the paper's noise reached its estimator smaller than ours, by about the factor the "
      "search finds. The noise and the breakpoints relative to it matter most here (%s, in that "
      "order); the rest moves chi2 by less.\n" % ", ".join(ranked_choices[:3]))
    w("- At the smallest bias (4 mm) the best set-up detects %s %% on h1, h2, h3, the paper 64, 76, "
      "86 %%.\n" % ", ".join("%.0f" % x for x in b4))
    w("- `configs/study/three_tank_fuzzy_best.study` is the rank-1 set-up as a variant of the "
      "shipped study; test_study checks the table below against a smaller run of it.\n")
    w("\n## The best set-up as `fdi mc` prints it\n\n")
    w("`build/fdi mc configs/study/three_tank_fuzzy_best.study`:\n\n")
    with open(best_study, "w") as f:
        f.write(study_of(best_c, os.path.relpath("configs/study/three_tank_study.cfg",
                                                 os.path.dirname(best_study))))
    w(subprocess.run([fdi, "mc", best_study], check=True, capture_output=True,
                     text=True).stdout.strip() + "\n")
    sys.stderr.write("fuzzy_search: best %s: chi2 %.1f\n" % (describe(best_c),
                                                            chi2(best["fuzzy"], paper)))


if __name__ == "__main__":
    main()
