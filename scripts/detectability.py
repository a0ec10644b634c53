#!/usr/bin/python3
"""The smallest fault a diagram's residuals can reveal: a detectability bound from measured
residual statistics (seed 002's gaps, docs/results-diesel.md "Detectability bound").

For each fault case the fault's signature in the residuals is measured exactly: the same drive
cycle (seed) run with and without the fault gives the same noise, so the difference of the two
runs' residuals is the fault's effect alone, m(k). The residuals' fault-free noise is modelled
as a Gaussian vector autoregression (order p, fitted by least squares on the fault-free runs),
whose whitening filter turns the signature into e(k) = m(k) - sum_j A_j m(k - j). The best test
there is for a fault of known shape, onset and direction (Neyman-Pearson on the whitened data)
detects it within T seconds with probability Phi(d - z_alpha) at a false-alarm probability
alpha, where d^2 = sum_k e(k)' S^-1 e(k) over the T seconds after the onset. d grows in
proportion to the fault's rate (the signature is linear in it: checked at twice the rate), so
the smallest rate whose detection probability, averaged over the drive cycles, reaches 1 - beta
is found by bisection. No test on these residuals that must also find the onset and the shape
does better: a rate below the bound is undetectable at those error rates with that noise, under
the Gaussian model of it.

  scripts/detectability.py --config configs/diesel/diesel_bank.cfg --residuals r1.R,r2.R,r3.R \\
      --onset 850 --case case1:fouling.rate=-10 --case case2:oil_decal.rate=50 \\
      --case case3:tva_wear.rate=20000 --horizon 750,1300 [--cycles 20] [--order 30]

Prints a Markdown table: per case and horizon, the smallest detectable rate (in the unit of the
case's parameter), the rate its signature was measured at, the signature's departure from
linearity, the median d per cycle at the measured rate, and a check of the noise model where it
matters: the matched statistic of each fault-free cycle (its whitened residuals against the
whitened signature, over the same horizon) in units of its model standard deviation is N(0, 1)
if the model holds; kappa, the mean of its square over the cycles, says how much more the
fault-free residuals move along the fault's own signature than the model allows (a model error
that looks like the fault), and the bound with that spread (d / sqrt(kappa), kappa below 1
taken as 1) is the last column.
"""
import argparse
import concurrent.futures
import io
import math
import os
import subprocess
import sys

import numpy as np
from scipy.stats import norm

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import var_noise  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--config", required=True)
ap.add_argument("--residuals", required=True, help="comma-separated residual signals B.P")
ap.add_argument("--onset", type=float, required=True, help="s: the fault blocks' t_start")
ap.add_argument("--case", action="append", required=True,
                help="NAME:BLOCK.PARAM=RATE, the fault's rate parameter and a first rate")
ap.add_argument("--horizon", default="", help="comma-separated s after the onset (default: "
                "to the end of the run)")
ap.add_argument("--cycles", type=int, default=20, help="drive cycles (seeds 1..N)")
ap.add_argument("--ticks", type=int, default=0, help="samples per run (default: the config's)")
ap.add_argument("--skip", type=float, default=100.0, help="s left out of the noise fit at the "
                "start (filters filling)")
ap.add_argument("--order", type=int, default=30, help="order of the noise autoregression")
ap.add_argument("--alpha", type=float, default=0.002, help="false-alarm probability per run")
ap.add_argument("--beta", type=float, default=0.003, help="missed-fault probability")
ap.add_argument("--set", action="append", default=[], help="B.P=V for every run")
ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
a = ap.parse_args()

signals = a.residuals.split(",")
q = len(signals)


def die(msg):
    sys.exit("detectability.py: " + msg)


def run(seed, sets):
    cmd = [a.fdi, "sim", "--seed", str(seed)]
    if a.ticks:
        cmd += ["-n", str(a.ticks)]
    for s in a.set + sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd + [a.config] + signals, capture_output=True, text=True)
    if p.returncode:
        die("%s: %s" % (" ".join(cmd), p.stderr.strip()))
    data = np.loadtxt(io.StringIO(p.stdout), delimiter=",", skiprows=1, ndmin=2)
    return data[:, 0], data[:, 1:]


def runs(sets_per_seed):
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        return list(pool.map(lambda x: run(*x), sets_per_seed))


seeds = list(range(1, a.cycles + 1))
healthy = runs([(s, []) for s in seeds])
t = healthy[0][0]
ts = t[1] - t[0]
if not np.all(np.isfinite(np.concatenate([r for _, r in healthy]))):
    die("a fault-free residual is not finite")

# The noise: a vector autoregression of order p on the fault-free residuals (var_noise.py).
p = a.order
k0 = int(round(a.skip / ts))
A, c0, S, _ = var_noise.fit([r[k0:] for _, r in healthy], p)
count = sum(len(r) - k0 - p for _, r in healthy)  # the samples the fit explains
S_inv = np.linalg.inv(S)


def whiten(m):
    """e(k) = m(k) - sum_j A_j m(k-1-j), m zero before the run"""
    e = m.copy()
    for j in range(p):
        e[j + 1:] -= m[:len(m) - j - 1] @ A[j].T
    return e


def innovations(r):
    """the fault-free residual's innovations under the model, zero for its first p samples"""
    e = r - c0
    for j in range(p):
        e[j + 1:] -= r[:len(r) - j - 1] @ A[j].T
    e[:p] = 0.0
    return e


innov = [innovations(r) for _, r in healthy]
k_on = int(np.searchsorted(t, a.onset - 1e-9))
horizons = [float(h) for h in a.horizon.split(",")] if a.horizon else [t[-1] + ts - a.onset]
if k_on >= len(t):
    die("the onset %g s is after the run's end (%g s)" % (a.onset, t[-1]))


def d_per_cycle(faulty):
    """d per cycle and horizon, the matched statistic of the fault-free cycle in units of its
    model standard deviation (N(0, 1) if the noise model holds), and the signature before the
    onset (should be 0)"""
    d, before = np.zeros((len(seeds), len(horizons))), 0.0
    tn = np.zeros_like(d)
    for i, ((_, rh), (_, rf)) in enumerate(zip(healthy, faulty)):
        m = rf - rh
        before = max(before, float(np.max(np.abs(m[:k_on]))) if k_on else 0.0)
        w = whiten(m) @ S_inv
        c = np.einsum("ki,ki->k", w, whiten(m))
        mt = np.einsum("ki,ki->k", w, innov[i])
        for h, T in enumerate(horizons):
            k1 = min(len(t), k_on + int(round(T / ts)))
            d[i, h] = math.sqrt(float(np.sum(c[k_on:k1])))
            tn[i, h] = float(np.sum(mt[k_on:k1])) / max(d[i, h], 1e-300)
    return d, tn, before


za = norm.ppf(1.0 - a.alpha)


def smallest_rate(d, rate):
    """the rate whose detection probability, averaged over cycles, is 1 - beta (d at `rate`)"""
    def pd(x):
        return float(np.mean(norm.cdf(x / abs(rate) * d - za)))
    if not np.any(d > 0):
        return math.inf
    lo, hi = 0.0, abs(rate)
    while pd(hi) < 1.0 - a.beta:
        hi *= 2.0
        if hi > 1e12 * abs(rate):
            return math.inf
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if pd(mid) < 1.0 - a.beta else (lo, mid)
    return math.copysign(hi, rate)


print("| case | horizon after the onset (s) | smallest detectable rate | signature measured at | "
      "departure from linearity | median d per cycle there | largest signature before the "
      "onset | fault-free spread of the matched statistic (kappa) | the bound with that spread |")
print("|---|---|---|---|---|---|---|---|---|")
for spec in a.case:
    if ":" not in spec or "=" not in spec:
        die("--case %r is not NAME:BLOCK.PARAM=RATE" % spec)
    name, setting = spec.split(":", 1)
    param, value = setting.split("=", 1)
    first = float(value)
    cache = {}

    def faulty_runs(rate):
        if rate not in cache:
            cache[rate] = runs([(s, ["%s=%.17g" % (param, rate)]) for s in seeds])
        return cache[rate]

    def measured(rate):
        return d_per_cycle(faulty_runs(rate))
    # per horizon, measure the signature where the bound lies: at the first rate, then again at
    # the bound found, until the two agree within a factor of 1.5 (the signature is close to
    # linear in the rate there; its departure from linearity is measured at twice the rate)
    for h, T in enumerate(horizons):
        rate = first
        for _ in range(4):
            d, tn, before = measured(rate)
            found = smallest_rate(d[:, h], rate)
            if not math.isfinite(found) or 1 / 1.5 < found / rate < 1.5:
                break
            rate = float("%.3g" % found)
        double = runs([(s, ["%s=%.17g" % (param, 2 * rate)]) for s in seeds[:3]])
        faulty = faulty_runs(rate)[:3]
        dev = 0.0
        for (_, rh), (_, r1), (_, r2) in zip(healthy, faulty, double):
            m1, m2 = r1 - rh, r2 - rh
            dev = max(dev, float(np.max(np.abs(m2 - 2 * m1)) / max(np.max(np.abs(m2)), 1e-300)))
        # the matched statistic's measured fault-free spread: kappa = mean t^2, 1 if the noise
        # model held; a model error that looks like the fault makes it larger, and the best
        # test's bound then grows by sqrt(kappa)
        kappa = float(np.mean(tn[:, h] ** 2))
        spread = smallest_rate(d[:, h] / math.sqrt(max(kappa, 1.0)), rate)
        print("| %s | %g | %.3g | %.3g | %.1f %% | %.3g | %.2g | %.2f | %.3g |"
              % (name, T, found, rate, 100 * dev, float(np.median(d[:, h])), before, kappa,
                 spread))
        sys.stdout.flush()
print("\n%d drive cycles, residuals %s, noise: a vector autoregression of order %d on %d "
      "fault-free samples; alpha %g, beta %g (z = %.3f + %.3f)."
      % (len(seeds), ", ".join(signals), p, count, a.alpha, a.beta, za, norm.ppf(1 - a.beta)))
