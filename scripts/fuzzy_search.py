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
and eta_max, the error's sign, the paper's or the symmetric rule table); stage 2 varies, around the
five best of stage 1, the choices that change the estimator or the decision (P(0) = G I, the
universe of lambda, the adaptation switch, the error the box reads, the decision window, the
fault's onset). The sensitivity of a
choice is the spread of its profile: for each value, the best admissible score with that value.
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
WORK = "build/search"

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
DECISION = {"whole run": None, "onset + 5 samples": 5 * 0.68}
ONSET = [10, 60]  # the sample the fault starts at (60: the estimator settled for 50 more)
FAULT_BLOCKS = ["bias1", "bias2", "bias3", "cal1", "cal2", "cal3"]


# the stage-2 choices and the value stage 1 holds them at
STAGE2 = {"G": 0.1, "lambda": "0.8-1", "switch": "off", "residual": "one-step",
          "decision": "whole run", "onset": 10}


def study_text(config, grid, window, onset):
    """A grid study of the fuzzy decision: the shipped cells, one entry per set-up; the fault from
    sample `onset`, 100 samples after it."""
    lines = [
        'config = "%s";' % config, "runs = %d;" % RUNS, "ticks = %d;" % (onset + 100),
        "onset = %.4f;" % (0.68 * onset),
        'methods = ( { name = "fuzzy"; fault = "isolate.FAULT"; } );',
        "scenarios = (", '  { name = "none"; },',
        '  { name = "bias"; blocks = ["bias1", "bias2", "bias3"]; param = "bias";',
        "    values = [%s]; }," % ", ".join("%.1f" % -b for b in BIAS),
        '  { name = "calibration"; blocks = ["cal1", "cal2", "cal3"]; param = "gamma";',
        "    values = [%s]; }" % ", ".join("%.2f" % g for g in GAMMA), ");"]
    if window is not None:
        lines.append("window = %.4f;" % window)
    lines.append("grid = (\n%s\n);" % ",\n".join(
        "  [%s]" % ", ".join('"%s"' % s for s in sets) for sets in grid))
    return "\n".join(lines) + "\n"


def run_grid(fdi, setups, window, tag, onset=10):
    """Per set-up (a tuple of --set strings), {cell: detected fraction} with cell ('none', 0, 0)
    the false-alarm fraction; up to 64 set-ups per fdi mc."""
    os.makedirs(WORK, exist_ok=True)
    config = os.path.relpath("configs/study/three_tank_study.cfg", WORK)
    out = {}
    for start in range(0, len(setups), 64):
        chunk = setups[start:start + 64]
        path = os.path.join(WORK, "%s_%d.study" % (tag, start // 64))
        text, csv_path = study_text(config, chunk, window, onset), path + ".csv"
        # a study already run by this fdi is not run again (the runs are deterministic)
        fresh = os.path.exists(csv_path) and os.path.getmtime(csv_path) > os.path.getmtime(fdi)
        if not fresh or open(path).read() != text:
            with open(path, "w") as f:
                f.write(text)
            subprocess.run([fdi, "mc", "-o", csv_path, path], check=True, capture_output=True)
        with open(csv_path, newline="") as f:
            for r in csv.DictReader(f):
                setup = chunk[int(r["grid"])]
                if r["scenario"] == "none":
                    key, hit = ("none", 0, 0), int(r["false_alarm"])
                else:
                    v = abs(float(r["value"]))
                    key, hit = (r["scenario"], round(v, 2), int(r["fault"])), int(r["detected"])
                c = out.setdefault(setup, {}).setdefault(key, [0, 0])
                c[0] += 1
                c[1] += hit
        print("fuzzy_search: %s %d of %d" % (tag, min(start + 64, len(setups)), len(setups)),
              file=sys.stderr)
    return {s: {k: h / n for k, (n, h) in cells.items()} for s, cells in out.items()}


def paper_cells():
    cells = {}
    for (scen, method), table in PAPER.items():
        if method != "fuzzy":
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
    etas = [(0.5, 2.0), (1.25, 4.0), (1.25, 10.0), (2.5, 6.0)] if quick else ETA
    stage1 = []
    for n, (lo, hi), sign, rules in itertools.product(windows, etas, SIGNS, RULES):
        choice = {"N": n, "eta_min": lo, "eta_max": hi, "error_sign": sign, "rules": rules,
                  "G": 0.1, "lambda": "0.8-1", "switch": "off", "residual": "one-step",
                  "decision": "whole run", "onset": 10}
        sets = ("est.window=%d" % n, "est.eta_min=%g" % lo, "est.eta_max=%g" % hi,
                "est.error_sign=%d" % sign, "est.rules=%s" % RULES[rules])
        stage1.append((choice, sets))
    rates = run_grid(fdi, [s for _, s in stage1], None, "stage1")
    results += [(c, rates[s]) for c, s in stage1]

    # stage 2, around the five best admissible set-ups of stage 1
    ranked = sorted((r for r in results if r[1][("none", 0, 0)] == 0.0),
                    key=lambda r: chi2(r[1], paper))
    stage2 = {}
    for base, _ in ranked[:2 if quick else 5]:
        base_sets = ("est.window=%d" % base["N"], "est.eta_min=%g" % base["eta_min"],
                     "est.eta_max=%g" % base["eta_max"], "est.error_sign=%d" % base["error_sign"],
                     "est.rules=%s" % RULES[base["rules"]])
        for g, lam, sw, res, dec, on in itertools.product(G, LAMBDA_POINTS, SWITCH, RESIDUAL,
                                                          DECISION, ONSET):
            if (g, lam, sw, res, dec, on) == (0.1, "0.8-1", "off", "one-step", "whole run", 10):
                continue  # stage 1 ran it
            choice = dict(base, G=g, switch=sw, residual=res, decision=dec, onset=on,
                          **{"lambda": lam})
            sets = base_sets + ("est.G=%g" % g, "est.lambda_points=%s" % LAMBDA_POINTS[lam],
                                "est.mode=%s" % RESIDUAL[res]) + tuple(SWITCH[sw])
            if on != 10:
                sets += tuple("%s.t_start=%.4f" % (b, 0.68 * on) for b in FAULT_BLOCKS)
            stage2.setdefault((dec, on), []).append((choice, sets))
    for (dec, on), entries in stage2.items():
        rates = run_grid(fdi, [s for _, s in entries], DECISION[dec],
                         "stage2_%s_%d" % (dec.split()[0], on), on)
        results += [(c, rates[s]) for c, s in entries]

    w = sys.stdout.write
    w("# Seed 000's fuzzy column: a search of the set-ups the paper leaves open\n\n")
    w("Regenerate: `make fuzzy-search` (`scripts/fuzzy_search.py` runs `build/fdi mc` on all cores "
      "and rewrites this page; %d set-ups of 2800 runs of 110 samples each).\n\n" % len(results))
    w("Every set-up is the study of [results.md](results.md) (the three-tank loop, 100 runs a cell, "
      "seeds 1 to 100, the fault from sample 10) with the fuzzy decision r' = 1 - lambda > t' = "
      "0.1 and some of its open choices set. Its score is the chi-square distance of its 27 "
      "detection rates to the paper's, each difference over the binomial variance of two rates of "
      "100 runs: a set-up that reproduced the paper would score about 27 (the number of cells; "
      "above 40 is outside the paper's binomial error at the 5 % level). Admissible: no false "
      "alarm in 100 fault-free runs (the paper's implied rate).\n\n")
    w("## What the paper leaves open\n\n")
    w("| choice | the paper | searched | stage |\n|---|---|---|---|\n")
    w("| N, the window of d_eps = (eps(k) - eps(k-N)) / N | not given | %s | 1 |\n" %
      ", ".join(map(str, WINDOWS)))
    w("| eta_min, eta_max, the breakpoints of d_eps against the noise | 1.25 and 10 in figure 2's "
      "example, \"a study of the observed process\" | %d pairs, eta_min %s, eta_max %s | 1 |\n" %
      (len(ETA), "/".join("%g" % a for a in sorted({a for a, _ in ETA})),
       "/".join("%g" % b for b in sorted({b for _, b in ETA}))))
    w("| the sign of eps | not given | y - yhat, yhat - y | 1 |\n")
    w("| the rule table on a Negative d_eps | table 1 (keeps lambda) | table 1, symmetric | 1 |\n")
    w("| P(0) = G I | \"small G\" | %s | 2 |\n" % ", ".join("%g" % g for g in G))
    w("| the universe of lambda | [0.8, 1], \"can be reduced\" | %s | 2 |\n" %
      ", ".join("[%s]" % k.replace("-", ", ") for k in LAMBDA_POINTS))
    w("| the adaptation switch (eqs. 7-10) | given, thresholds not | off, on (S_u 0.1, S_y 0.02) "
      "| 2 |\n")
    w("| the error the box reads | the model's error, of a model said to be identified on line | "
      "one-step prediction error (ARX), simulation error (the estimate fed back, an output-error "
      "model; `mode = simulation`) | 2 |\n")
    w("| the decision window | the algorithm stops at its first decision | whole run (100 "
      "samples), onset + 5 samples | 2 |\n")
    w("| the fault's onset against the estimator's start | sample 10 | sample 10, sample 60 (50 "
      "more samples to settle; 100 after it either way) | 2 |\n")
    w("| t', lambda(0), the noise | 0.1, 0.96, N(0, 1) on each sensor | held as given | - |\n\n")
    w("How a run counts (its first decision after the onset) is held: with no false alarm in the "
      "fault-free runs, a decision before the onset is rare enough not to move a rate.\n\n")

    admissible = sorted((r for r in results if r[1][("none", 0, 0)] == 0.0),
                        key=lambda r: chi2(r[1], paper))
    one_fa = sorted((r for r in results if r[1][("none", 0, 0)] <= 0.01),
                    key=lambda r: chi2(r[1], paper))
    shipped = next(r for r in results if r[0]["N"] == 2 and r[0]["eta_min"] == 1.25 and
                   r[0]["eta_max"] == 4.0 and r[0]["error_sign"] == -1 and
                   r[0]["rules"] == "paper" and r[0]["G"] == 0.1 and
                   r[0]["decision"] == "whole run" and r[0]["switch"] == "off" and
                   r[0]["lambda"] == "0.8-1" and r[0]["residual"] == "one-step" and
                   r[0]["onset"] == 10)
    w("## The best set-ups\n\n")
    w("| rank | set-up | chi2 | mean gap, points | false alarms % |\n|---|---|---|---|---|\n")
    for i, (c, r) in enumerate(admissible[:10], 1):
        w("| %d | %s | %.0f | %.1f | %.0f |\n" % (i, describe(c), chi2(r, paper),
                                                 mean_gap(r, paper), 100 * r[("none", 0, 0)]))
    w("| shipped | %s | %.0f | %.1f | %.0f |\n" % (describe(shipped[0]), chi2(shipped[1], paper),
                                                  mean_gap(shipped[1], paper),
                                                  100 * shipped[1][("none", 0, 0)]))
    if one_fa and one_fa[0] is not admissible[0]:
        c, r = one_fa[0]
        w("| best with one false alarm | %s | %.0f | %.1f | %.0f |\n" % (
            describe(c), chi2(r, paper), mean_gap(r, paper), 100 * r[("none", 0, 0)]))
    best_c, best = admissible[0]
    w("\n## The best set-up, cell by cell\n\n")
    w("Detection rate in percent: paper / best / shipped, and the best's share of chi2.\n\n")
    w("| fault | sensor | paper | best | shipped | (best - paper)^2 / var |\n"
      "|---|---|---|---|---|---|\n")
    for k in sorted(paper, key=lambda k: (k[0], -k[1] if k[0] == "calibration" else k[1], k[2])):
        p, o = paper[k], best[k]
        pbar = min(max(0.5 * (o + p), 0.005), 0.995)
        w("| %s %g | h%d | %.0f | %.0f | %.0f | %.1f |\n" % (
            "bias" if k[0] == "bias" else "gamma", k[1], k[2], 100 * p, 100 * o,
            100 * shipped[1][k], (o - p) ** 2 / (pbar * (1 - pbar) * 2 / RUNS)))

    w("\n## Which choices matter\n\n")
    w("For each choice and value, the best admissible chi2 among the set-ups with that value "
      "(stage-2 choices over stage 2 and the stage-1 set-ups it started from); a choice matters as "
      "much as its profile spreads.\n\n")
    w("| choice | value: best chi2 | spread |\n|---|---|---|\n")
    profiles = []
    for key in ["N", "eta_min", "eta_max", "error_sign", "rules"] + list(STAGE2):
        pool = admissible
        if key in STAGE2:
            bases = {tuple(sorted((k, v) for k, v in c.items() if k in
                                  ("N", "eta_min", "eta_max", "error_sign", "rules")))
                     for c, _ in results if any(c[k] != STAGE2[k] for k in STAGE2)}
            pool = [r for r in admissible if tuple(sorted(
                (k, v) for k, v in r[0].items()
                if k in ("N", "eta_min", "eta_max", "error_sign", "rules"))) in bases]
        best_of = {}
        for c, r in pool:
            v = c[key]
            best_of[v] = min(best_of.get(v, float("inf")), chi2(r, paper))
        values = sorted(best_of, key=lambda v: str(v))
        spread = max(best_of.values()) - min(best_of.values()) if best_of else 0.0
        profiles.append((spread, key, values, best_of))
    for spread, key, values, best_of in sorted(profiles, reverse=True):
        w("| %s | %s | %.0f |\n" % (key, "; ".join("%s: %.0f" % (v, best_of[v]) for v in values),
                                     spread))

    bias4 = [best[("bias", 4.0, s)] for s in (1, 2, 3)]
    w("\n## Reading\n\n")
    w("- The best admissible set-up scores chi2 = %.0f over 27 cells (%.1f points of mean gap), "
      "the shipped one %.0f (%.1f points). %s\n" % (
          chi2(best, paper), mean_gap(best, paper), chi2(shipped[1], paper),
          mean_gap(shipped[1], paper),
          "That is within the paper's binomial error." if chi2(best, paper) <= 40 else
          "No set-up of the %d comes within the paper's binomial error (40 at the 5 %% level): "
          "the fuzzy column as published is not reproduced by any reading of its open choices "
          "searched here." % len(results)))
    w("- At the smallest bias (4 mm) the best set-up detects %s %% on h1, h2, h3, against the "
      "paper's 64, 76, 86 %%.\n" % ", ".join("%.0f" % (100 * b) for b in bias4))
    w("- The best set-up is shipped as `configs/study/three_tank_fuzzy_best.study`; "
      "test_study checks the table below against a smaller run of it.\n")
    w("\n## The best set-up as `fdi mc` prints it\n\n")
    w("`build/fdi mc configs/study/three_tank_fuzzy_best.study`:\n\n```\n")
    best_study = "configs/study/three_tank_fuzzy_best.study"
    if os.path.exists(best_study):
        w(subprocess.run([fdi, "mc", best_study], check=True, capture_output=True,
                         text=True).stdout)
    w("```\n")
    sys.stderr.write("fuzzy_search: best %s: chi2 %.1f\n" % (describe(best_c), chi2(best, paper)))


if __name__ == "__main__":
    main()
