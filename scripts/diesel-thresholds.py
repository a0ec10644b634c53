#!/usr/bin/env python3
"""Thresholds of the diesel bank from fault-free data, as seed 002 sections 5 and 6.5 set them:
eq. 18's mean and standard deviation of each filtered residual of configs/diesel/diesel_bank.cfg,
pooled over drive cycles the Monte-Carlo study does not use (seeds 1001..1000+N), from t = 100 s
(the filters full) to the end; and, since these residuals are heavy-tailed (a working point
visited rarely), the tolerance delta chosen by simulation for a target false-alarm rate per
drive cycle (section 6.5): a symptom needs n_on = 20 consecutive samples beyond the bound, so
per cycle and residual the statistic is M = max_k min_{20 samples to k} |r - rbar|; its 40
values are fitted by a Gumbel law (method of moments) and the bound is its quantile
1 - alpha / 3 (alpha the target rate per cycle, shared by the three residuals). The bound is
written as sigma_eff = bound / delta (delta = 4.6 in the diagram), so the block's
rbar +/- delta sigma_eff is that bound; the plain sigma and the delta it amounts to go in the
comment. r1 and r3 see a fault on y with the same sensitivity (the whole fault is in y - yhat),
so they share one bound, the larger of their two: with different bounds a growing fault on y
raises one symptom minutes before the other, and the partial pattern is another fault's
(r3 alone: the TVA). Writes configs/diesel/thresholds.inc.

    scripts/diesel-thresholds.py [--fdi build/fdi] [--cycles 40] [--alpha 0.002]
        [--config configs/diesel/diesel_bank.cfg] [--out configs/diesel/thresholds.inc]
"""
import argparse
import csv
import io
import math
import subprocess

ap = argparse.ArgumentParser()
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--cycles", type=int, default=40)
ap.add_argument("--alpha", type=float, default=0.002)
ap.add_argument("--n-on", type=int, default=20)
ap.add_argument("--delta", type=float, default=4.6)
ap.add_argument("--out", default="configs/diesel/thresholds.inc")
ap.add_argument("--config", default="configs/diesel/diesel_bank.cfg",
                help="the bank whose filtered residuals f1.OUT .. f3.OUT are thresholded")
a = ap.parse_args()

names = ["f1.OUT", "f2.OUT", "f3.OUT"]
n, s1, s2, rows, cycles = 0, [0.0] * 3, [0.0] * 3, [], []
for seed in range(1001, 1001 + a.cycles):
    start = len(rows)
    out = subprocess.run([a.fdi, "sim", "--seed", str(seed), a.config] + names,
                         check=True, capture_output=True, text=True).stdout
    for row in csv.DictReader(io.StringIO(out)):
        if float(row["t"]) < 100.0:
            continue
        n += 1
        v = [float(row[k]) for k in names]
        rows.append(v)
        for i in range(3):
            s1[i] += v[i]
            s2[i] += v[i] * v[i]
    cycles.append((start, len(rows)))
mu = [x / n for x in s1]
sd = [math.sqrt(max(s2[i] / n - mu[i] ** 2, 0.0)) for i in range(3)]
def sustained_max(i, lo, hi):
    """max over the cycle of the smallest |r - rbar| over n_on consecutive samples"""
    best = 0.0
    for k in range(lo + a.n_on - 1, hi):
        best = max(best, min(abs(rows[j][i] - mu[i]) for j in range(k - a.n_on + 1, k + 1)))
    return best


q = 1.0 - a.alpha / 3.0
bound, peak = [], []
for i in range(3):
    m = [sustained_max(i, lo, hi) for lo, hi in cycles]
    mean = sum(m) / len(m)
    sdev = math.sqrt(sum((x - mean) ** 2 for x in m) / (len(m) - 1))
    beta = sdev * math.sqrt(6.0) / math.pi
    loc = mean - 0.5772156649 * beta
    bound.append(loc - beta * math.log(-math.log(q)))
    peak.append(max(m))
bound[0] = bound[2] = max(bound[0], bound[2])
eff = [b / a.delta for b in bound]
with open(a.out, "w") as f:
    f.write("# written by scripts/diesel-thresholds.py for %s: %d fault-free drive cycles (seeds 1001..%d),\n"
            "# %d samples per residual. Eq. 18: rbar = [%s], sigma = [%s];\n"
            "# largest sustained fault-free excursion per residual [%s]; Gumbel bounds for %.3g false\n"
            "# alarms per cycle = [%s], i.e. delta = [%s] plain sigmas, written as sigma = bound / %.2f.\n"
            % (a.config, a.cycles, 1000 + a.cycles, n, ", ".join("%.4g" % x for x in mu),
               ", ".join("%.4g" % x for x in sd), ", ".join("%.4g" % x for x in peak), a.alpha,
               ", ".join("%.4g" % x for x in bound),
               ", ".join("%.3g" % (bound[i] / sd[i]) for i in range(3)), a.delta))
    f.write("mu = [%s];\n" % ", ".join("%.6g" % x for x in mu))
    f.write("sigma = [%s];\n" % ", ".join("%.6g" % x for x in eff))
print("mu", mu, "sigma", sd, "bound", bound)
