#!/usr/bin/python3
"""The parity study (configs/study/three_tank_parity.study) written as a user would write it in
numpy, vectorised over runs: every run of every cell advances together, one array element per
run. The same protocol as `fdi mc`: the three-tank plant (sim/three_tank.c's equations and
constants), the LQ servo with its integrators and anti-windup (blocks/lq_servo.c), Gaussian
sensor noise, the bias, calibration and drift faults from the onset, the parity residual of the
discrete model (blocks/parity.c), the two CUSUM banks (blocks/threshold.c, h from arl0 by
Siegmund's approximation), the signature isolation (blocks/signature.c), and the first event of
each run judged as fdi mc judges it (false alarm before the onset, detection and isolation after
it, their delays).

The plant is integrated by classical Runge-Kutta with `--substeps` fixed steps a sample,
vectorised over the runs; `--check` first shows the plant accuracy the tests demand of fdi's
(1e-6 mm): the levels of 1, 2 and 4 substeps against 64 over a closed-loop run.

  bench/parity_study_numpy.py [-n RUNS] [--all] [--substeps K] [--check] [--compare RUNS.csv]

prints the summary table of `fdi mc` (rates and mean delays per cell) and the wall time of the
simulation. --all puts every run of every cell in one set of arrays (2200 elements) instead of
one cell's runs at a time. The noise is numpy's, not fdi's: the rates and delays agree with fdi
mc's within their sampling error, not digit for digit; --compare reads `fdi mc -o RUNS.csv` of
the same study and -n and tests that, cell by cell (exit 1 if any differs: a detection rate by
more than 4 binomial standard errors, a mean delay by more than 4 standard errors of the
difference). tests/test_study.c runs it.
"""
import argparse
import math
import sys
import time

import numpy as np

# sim/three_tank.c's defaults
S, SN, AZ12, AZ23, AZ3, G, HMAX, QMAX = 0.0154, 5e-5, 0.5, 0.5, 0.675, 9.81, 0.62, 100.0
DT, TICKS, ONSET = 0.68, 410, 6.8
H0 = np.array([0.4, 0.3, 0.2])
# configs/three_tank_parity.cfg
Y_OP = np.array([400.0, 300.0, 200.0])
U_OP = np.array([35.01785259, 31.83782219])
KX = np.array([1.853618954, 0.197950278, 0.01625138695, 0.01622549314, 0.1938240998,
               1.712927144]).reshape(2, 3)
KI = np.array([0.09595625329, 0.0, 1.520497857e-05, -8.708381859e-05, 0.0,
               0.09626703861]).reshape(2, 3)
INTEGRATE = np.array([1.0, 0.0, 1.0])
A = np.array([0.9923281744, 0.007642245719, 2.950701052e-05, 0.007642245719, 0.9847154357,
              0.007614078499, 2.950701052e-05, 0.007614078499, 0.9850316524]).reshape(3, 3)
B = np.array([0.04398603053, 4.356901817e-07, 0.0001693771257, 0.0001689612184,
              4.356901817e-07, 0.04382432524]).reshape(3, 2)
SIGMA = 1.0
CUSUMS = ((1.0, 200000.0), (0.25, 1000000.0))  # (k, arl0): "steps" and "drifts"
CAP = 2.0  # each CUSUM sum capped at 2 h

# the study's cells: (scenario, fault kind, sensor 0..2 or -1, value)
CELLS = [("none", 0, 0, 0.0)]
CELLS += [("bias", 1, s, v) for v in (2.0, -2.0, 4.0, -4.0) for s in range(3)]
CELLS += [("calibration", 2, s, 0.99) for s in range(3)]
CELLS += [("drift", 3, s, v) for v in (0.01, -0.01) for s in range(3)]
BLOCK = {1: "bias", 2: "cal", 3: "drift"}


def arl_one_sided(d, k, h):
    D, b = d - k, h + 1.166
    if abs(D) < 1e-9:
        return b * b
    return (math.exp(-2.0 * D * b) + 2.0 * D * b - 1.0) / (2.0 * D * D)


def cusum_h(arl0, k):
    """The decision interval whose two-sided in-control ARL is arl0 (bisection)."""
    def arl(h):  # two-sided: the one-sided schemes for +0 and -0 race
        return 1.0 / (1.0 / arl_one_sided(0.0, k, h) + 1.0 / arl_one_sided(-0.0, k, h))

    lo, hi = 0.0, 1.0
    while arl(hi) < arl0 and hi < 1e3:
        hi *= 2.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if arl(mid) < arl0 else (lo, mid)
    return 0.5 * (lo + hi)


def orifice(az, dh):
    return az * SN * np.sign(dh) * np.sqrt(2.0 * G * np.abs(dh))


def rhs(h, q1, q2):
    """dh/dt of the three levels (m), pump flows in ml/s; h is (3, runs)."""
    hp = np.maximum(h, 0.0)
    in1 = 1e-6 * np.clip(q1, 0.0, QMAX)
    in2 = 1e-6 * np.clip(q2, 0.0, QMAX)
    q12 = orifice(AZ12, hp[0] - hp[1])
    q23 = orifice(AZ23, hp[1] - hp[2])
    q3 = AZ3 * SN * np.sqrt(2.0 * G * hp[2])
    net = np.stack((in1 - q12, q12 - q23, in2 + q23 - q3))
    held = ((h >= HMAX) & (net > 0.0)) | ((h <= 0.0) & (net < 0.0))
    return np.where(held, 0.0, net / S)


def rk4(h, q1, q2, substeps):
    dt = DT / substeps
    for _ in range(substeps):
        k1 = rhs(h, q1, q2)
        k2 = rhs(h + 0.5 * dt * k1, q1, q2)
        k3 = rhs(h + 0.5 * dt * k2, q1, q2)
        k4 = rhs(h + dt * k3, q1, q2)
        h = h + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return h


def lq_control(y, z):
    """u = u_op - Kx (y - y_op) - Ki z, per run: y, z are (3, runs)."""
    return U_OP[:, None] - KX @ (y - Y_OP[:, None]) - KI @ z


def simulate(kind, sensor, value, runs, rng, substeps, record=None):
    """Runs together, one array element each: kind (0 none, 1 bias, 2 gain, 3 drift), sensor
    and value are one per run (arrays) or one for all. Returns the first event's time and value
    and the first fault named after the onset, per run (time -1 where none)."""
    kind = np.broadcast_to(np.asarray(kind), (runs,))
    sensor = np.broadcast_to(np.asarray(sensor), (runs,))
    value = np.broadcast_to(np.asarray(value, dtype=float), (runs,))
    onehot = (np.arange(3)[:, None] == sensor[None, :])  # the faulty sensor of each run
    bias = np.where(onehot & (kind == 1), value, 0.0)
    gain = np.where(onehot & (kind == 2), value, 1.0)
    rate = np.where(onehot & (kind == 3), value, 0.0)
    h = np.repeat(H0[:, None], runs, axis=1)
    z = np.zeros((3, runs))
    xm = np.zeros((3, runs))  # the parity model's state, a deviation from the operating point
    h_steps = [cusum_h(a, k) for k, a in CUSUMS]
    sp = np.zeros((2, 3, runs))
    sn = np.zeros((2, 3, runs))
    symptom = np.zeros((2, 3, runs), dtype=bool)
    t_event = np.full(runs, -1.0)
    v_event = np.zeros(runs)
    t_iso = np.full(runs, -1.0)
    v_iso = np.zeros(runs)
    ks = np.array([k for k, _ in CUSUMS])[:, None, None]
    hs = np.array(h_steps)[:, None, None]
    for tick in range(TICKS):
        t = tick * DT
        y = 1e3 * h + SIGMA * rng.standard_normal((3, runs))
        if t >= ONSET - 1e-6 * DT:  # noise, then bias, calibration and drift, as wired
            y = (y + bias) * gain + rate * (t - ONSET)
        # LQ servo, conditional integration
        v = lq_control(y, z)
        u = np.clip(v, 0.0, 100.0)
        excess = np.maximum(0.0, np.maximum(-v, v - 100.0))
        z_new = z + DT * INTEGRATE[:, None] * (y - Y_OP[:, None])
        v2 = lq_control(y, z_new)
        take = np.all(np.maximum(0.0, np.maximum(-v2, v2 - 100.0)) <= excess, axis=0)
        z = np.where(take, z_new, z)
        # parity residual, then the model's next state
        du = u - U_OP[:, None]
        r = y - (Y_OP[:, None] + xm)
        xm = A @ xm + B @ du
        # two CUSUM banks on the three residuals
        zr = r / SIGMA
        cap = CAP * hs
        sp = np.minimum(cap, np.maximum(0.0, sp + np.minimum(zr, cap) - ks))
        sn = np.minimum(cap, np.maximum(0.0, sn - np.maximum(zr, -cap) - ks))
        level = np.maximum(sp, sn) / hs
        raise_ = ~symptom & (level > 1.0)
        clear = symptom & (level <= 1.0)
        symptom = (symptom | raise_) & ~clear
        sp = np.where(clear, 0.0, sp)
        sn = np.where(clear, 0.0, sn)
        # signature: fault j when a symptom is active and none of the other sensors' is
        per_sensor = symptom.any(axis=0)  # (3, runs)
        active = per_sensor.any(axis=0)
        matches = np.stack([per_sensor[j] & ~per_sensor[np.arange(3) != j].any(axis=0)
                            for j in range(3)])
        n_match = matches.sum(axis=0)
        which = np.argmax(matches, axis=0) + 1
        fault = np.where(~active, 0.0, np.where(n_match == 1, which, np.where(n_match > 1, -1.0,
                                                                                 -2.0)))
        new = (t_event < 0.0) & (fault != 0.0)
        t_event = np.where(new, t, t_event)
        v_event = np.where(new, fault, v_event)
        iso = (t_iso < 0.0) & (fault > 0.0) & (t >= ONSET - 1e-9)
        t_iso = np.where(iso, t, t_iso)
        v_iso = np.where(iso, fault, v_iso)
        if record is not None:
            record.append(1e3 * h[:, 0].copy())
        # the plant over the sample with this scan's command
        h = rk4(h, u[0], u[1], substeps)
    return t_event, v_event, t_iso, v_iso


def check_accuracy():
    ref = []
    simulate(3, 0, 0.01, 1, np.random.default_rng(7), 64, ref)
    ref = np.array(ref)
    for k in (1, 2, 4):
        got = []
        simulate(3, 0, 0.01, 1, np.random.default_rng(7), k, got)
        print("plant levels with %d RK4 step(s) a sample against 64: max |difference| %.2g mm" %
              (k, np.max(np.abs(np.array(got) - ref))))


def compare(path, results):
    """fdi mc's runs (its CSV) against ours, cell by cell; 0 when every cell agrees."""
    import csv
    rows = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            key = (r["scenario"], r["block"], float(r["value"]))
            rows.setdefault(key, []).append(r)
    bad = 0
    for (name, kind, s, v), (te, ve, ti, vi) in zip(CELLS, results):
        key = (name, "-" if kind == 0 else "%s%d" % (BLOCK[kind], s + 1), v)
        theirs = rows.get(key)
        if not theirs:
            print("compare: %s %s %g: not in %s" % (key + (path,)))
            return 1
        n = len(te)
        if len(theirs) != n:
            print("compare: %s has %d runs of %s %s %g, we have %d (the same -n?)" %
                  (path, len(theirs), name, key[1], v, n))
            return 1
        det = (te >= ONSET - 1e-9) & (kind != 0)
        fa = (te >= 0.0) & ((te < ONSET - 1e-9) | (kind == 0))
        line = "%-11s %-6s %5g:" % key
        # counts of two samples of n runs: 4 standard deviations of their difference
        # (binomial, pooled), at least 4 runs
        for what, ours, col in (("detected", det.sum(), "detected"),
                                ("false alarms", fa.sum(), "false_alarm")):
            k_fdi = sum(int(r[col]) for r in theirs)
            p = (ours + k_fdi) / (2.0 * n)
            tol = 4.0 * math.sqrt(max(2.0 * n * p * (1.0 - p), 1.0))
            line += " %s %d (fdi %d)" % (what, ours, k_fdi)
            if abs(ours - k_fdi) > tol:
                line += " DIFFERS"
                bad += 1
        d_fdi = np.array([float(r["delay"]) for r in theirs if r["detected"] == "1"])
        d_ours = te[det] - ONSET
        if len(d_fdi) > 1 and len(d_ours) > 1:
            se = math.sqrt(d_ours.var(ddof=1) / len(d_ours) + d_fdi.var(ddof=1) / len(d_fdi))
            z = (d_ours.mean() - d_fdi.mean()) / max(se, 1e-12)
            line += "; delay %6.2f s (fdi %6.2f s, z %+.1f)" % (d_ours.mean(), d_fdi.mean(), z)
            if abs(z) > 4.0:
                line += "  DIFFERS"
                bad += 1
        print(line)
    print("compare: %d differences in %d cells" % (bad, len(CELLS)))
    return 1 if bad else 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("-n", type=int, default=100, help="runs a cell (fdi mc -n)")
    ap.add_argument("--substeps", type=int, default=1, help="RK4 steps a sample")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--check", action="store_true", help="the plant's accuracy first")
    ap.add_argument("--compare", metavar="RUNS.csv", help="fdi mc -o's runs to test against")
    ap.add_argument("--all", action="store_true",
                    help="every run of every cell in one set of arrays (default: a cell at a time)")
    args = ap.parse_args()
    if args.check:
        check_accuracy()
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    if args.all:
        cols = [np.repeat([c[i] for c in CELLS], args.n) for i in (1, 2, 3)]
        out = simulate(cols[0], cols[1], cols[2], len(CELLS) * args.n, rng, args.substeps)
        results = [tuple(a[i * args.n:(i + 1) * args.n] for a in out) for i in range(len(CELLS))]
    else:
        results = [simulate(kind, s, v, args.n, rng, args.substeps) for _, kind, s, v in CELLS]
    wall = time.perf_counter() - t0
    print("| scenario | block | value | detected % | isolated % | false alarms % | "
          "mean delay (s) | mean isolation delay (s) |")
    print("|---|---|---|---|---|---|---|---|")
    for (name, kind, s, v), (te, ve, ti, vi) in zip(CELLS, results):
        n = len(te)
        fa = (te >= 0.0) & ((te < ONSET - 1e-9) | (kind == 0))
        det = (te >= ONSET - 1e-9) & (kind != 0)
        iso = det & (ti >= 0.0) & (vi == s + 1)
        md = "%.2f" % np.mean(te[det] - ONSET) if det.any() else "-"
        mi = "%.2f" % np.mean(ti[iso] - ONSET) if iso.any() else "-"
        block = "-" if kind == 0 else "%s%d" % (BLOCK[kind], s + 1)
        print("| %s | %s | %s | %.1f | %.1f | %.1f | %s | %s |" %
              (name, block, "-" if kind == 0 else "%g" % v, 100.0 * det.sum() / n,
               100.0 * iso.sum() / n, 100.0 * fa.sum() / n, md, mi))
    if args.compare:
        sys.exit(compare(args.compare, results))
    print("numpy%s: %d runs of %d samples in %.3f s (%.3f us a sample)" %
          (" --all" if args.all else "", len(CELLS) * args.n, TICKS, wall,
           wall / (len(CELLS) * args.n * TICKS) * 1e6), file=sys.stderr)


if __name__ == "__main__":
    main()
