#!/usr/bin/python3
"""Seed 003's eqs. 20-21 on configs/reactor_batches.cfg: back from the model parameters
Theta = [K, T_fast, T_slow] to the physical ones p = [K, T_reactor, T_sensor] beside the
jacket's known lag, two ways, both independent of the param_estimate block's code:

  direct    the batch's samples fitted to the physical structure
            K e^(-s Td) / ((T_known s + 1)(T_reactor s + 1)(T_sensor s + 1)) by output error
            (scipy: expm for the exact zero-order hold, lstsq for the linear part, least_squares
            for the two lags): the reference for the block's PHYS output;
  inverse   p = f^-1(Theta_hat): f(p) is the second-order output-error fit of p's noise-free
            response to the batch's own valve record (what the estimator would return without
            noise); solved for (T_reactor, T_sensor) by least squares on f(p) - Theta_hat, K
            from the gain ratio.

Prints a table per batch: the true sensor lag, the block's PHYS, both references, and the
largest difference between the block and the direct reference (K relative to K, the lags
relative to T_reactor). --check TOL exits 1
when that difference exceeds TOL.

    scripts/reactor_physical.py [--fdi build/fdi] [--config configs/reactor_batches.cfg]
                                [--check 1e-3]
"""
import argparse
import csv
import io
import os
import re
import subprocess
import sys

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # 3 x 3 matrices: threads only cost
import numpy as np  # noqa: E402
import scipy.linalg as sl  # noqa: E402
import scipy.optimize as so  # noqa: E402
import scipy.signal as ss  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--config", default="configs/reactor_batches.cfg")
ap.add_argument("--check", type=float, default=None)
ap.add_argument("--inverse", action="store_true", help="also f^-1(Theta_hat) (minutes)")
a = ap.parse_args()

text = open(a.config).read()
pe = re.search(r'name = "pe";[^}]*', text).group(0)
known = float(re.search(r"known_lag = ([0-9.]+)", pe).group(1))
dead = float(re.search(r"dead_time = ([0-9.]+)", pe).group(1))
period = float(re.search(r"tasks = \(.*?\bperiod = ([0-9.]+)", text, re.S).group(1))
D = int(round(dead / period))
out = subprocess.run([a.fdi, "sim", a.config], check=True, capture_output=True, text=True).stdout
rows = list(csv.DictReader(io.StringIO(out)))
valve = "ctl.OUT" if "ctl.OUT" in rows[0] else "batch.OUT[0]"


def zoh(lags):
    """The cascade of first-order lags (input into the first, output the last), exactly
    discretised: Phi, Gamma."""
    n = len(lags)
    A = np.zeros((n, n))
    for i, T in enumerate(lags):
        A[i, i] = -1.0 / T
        if i:
            A[i, i - 1] = 1.0 / T
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A * period
    M[0, n] = period / lags[0]
    E = sl.expm(M)
    return E[:n, :n], E[:n, n]


def basis(lags, u):
    """Columns: 1, the forced response (from rest, to u - u[0]), the n free responses; rows are
    the outputs from sample D on (the first D answer inputs from before the batch)."""
    P, G = zoh(lags)
    n, m = len(lags), len(u) - D
    C = np.eye(n)[-1:]
    B = np.empty((m, 2 + n))
    B[:, 0] = 1.0
    num, den = ss.ss2tf(P, G[:, None], C, np.zeros((1, 1)))
    B[:, 1] = ss.lfilter(num[0], den, u[:m] - u[0])  # its first sample 0: the input acts later
    impulse = np.zeros(m + 1)
    impulse[0] = 1.0
    for i in range(n):  # C Phi^k e_i: the impulse response through e_i, one step on
        num, den = ss.ss2tf(P, np.eye(n)[:, i:i + 1], C, np.zeros((1, 1)))
        B[:, 2 + i] = ss.lfilter(num[0], den, impulse)[1:]
    return B


def fit(u, y, lags_of, q0):
    """Output error by variable projection: lags_of(q) the lags for log-parameters q."""
    yy = y[D:]

    def res(q):
        B = basis(lags_of(q), u)
        c = np.linalg.lstsq(B, yy, rcond=None)[0]
        return yy - B @ c

    q = so.least_squares(res, q0, method="trf", bounds=(np.log(0.01 * period), np.log(1e5)),
                         xtol=1e-12, ftol=1e-12).x
    c = np.linalg.lstsq(basis(lags_of(q), u), yy, rcond=None)[0]
    return c[1], np.exp(q)


def second_order(u, y, start):
    K, T = fit(u, y, lambda q: np.exp(q), np.log(start))
    return np.array([K, T.min(), T.max()])


def direct(u, y, theta):
    start = np.log([theta[2], max(theta[1] - known, 0.5 * period)])
    K, T = fit(u, y, lambda q: [known, *np.exp(q)], start)
    return np.array([K, T.max(), T.min()])


def inverse(u, theta, start):
    """f^-1(theta): the physical lags whose noise-free response the second-order fit maps to
    theta's time constants; K by the gain ratio (f is linear in K)."""
    def f(q):
        yp = basis([known, *np.exp(q)], u)[:, 1]
        return second_order(u, np.concatenate([np.zeros(D), yp]), theta[1:][::-1])

    r = so.least_squares(lambda q: np.log(f(q)[1:] / theta[1:]), np.log(start[1:]),
                         method="trf", bounds=(np.log(0.01 * period), np.log(1e5)), xtol=1e-10)
    th = f(r.x)
    return np.array([theta[0] / th[0], *np.exp(r.x)]), np.abs(r.fun).max()


batches, last, first = [], 0, 0
for i, r in enumerate(rows):
    high = float(r["batch.OUT[1]"]) >= 0.5
    if high and (i == 0 or float(rows[i - 1]["batch.OUT[1]"]) < 0.5):
        first = i
    c = int(float(r["pe.COUNT"]))
    if c != last:
        last = c
        sel = rows[first:i]
        u = np.array([float(s[valve]) for s in sel])
        y = np.array([float(s["sensor.OUT"]) for s in sel])
        theta = np.array([float(r["pe.THETA[%d]" % j]) for j in range(3)])
        phys = np.array([float(r["pe.PHYS[%d]" % j]) for j in range(3)])
        batches.append((c, float(r["reactor.TAU"]), theta, phys, u, y))

worst = 0.0
print("batch  sensor lag  block PHYS (K, T_reactor, T_sensor)  direct (scipy)"
      "               f^-1(Theta_hat)            |f(p)/Theta - 1|")
for c, tau, theta, phys, u, y in batches:
    ref = direct(u, y, theta)
    # K relative to itself, the lags to the slow one (a lag of a second at 10 s sampling sits in
    # a flat minimum: its own relative error says nothing)
    worst = max(worst, abs(phys[0] / ref[0] - 1.0), *(abs(phys[1:] - ref[1:]) / ref[1]))
    inv, miss = inverse(u, theta, ref) if a.inverse else (np.full(3, np.nan), np.nan)
    print("%5d  %10.0f  %7.4f %7.1f %6.1f             %7.4f %7.1f %6.1f        "
          "%7.4f %7.1f %6.1f    %.1e" % (c, tau, *phys, *ref, *inv, miss))
print("block against the direct reference: largest difference %.2e (K relative, lags against"
      " T_reactor)" % worst)
if a.check is not None and not worst <= a.check:
    sys.exit(1)
