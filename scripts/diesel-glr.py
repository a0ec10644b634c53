#!/usr/bin/python3
"""The noise model and thresholds of the diesel bank's likelihood-ratio test (the `glr` block of
configs/diesel/glr_bank.inc), written as configs/diesel/glr.inc.

1. Fault-free drive cycles (--fit seeds) are run and their residuals r1.R, r2.R, r3.R and the
   block's regressors averaged over `decimate` scans, as the block does; a vector
   autoregression of order p with the regressors as exogenous inputs is fitted to them
   (var_noise.py): the block's `ar`, `phi_gain`, `noise` (the innovations' covariance) and
   `mu` (the fault-free mean, (I - sum A_j)^-1 c).
2. Other fault-free cycles (--calibrate seeds) are run with that model and no threshold; the
   largest G of each hypothesis over each cycle is fitted by a Gumbel law, and h_f is its
   1 - alpha / F quantile: alpha false alarms per cycle over the F hypotheses together. A
   generalised extreme-value law is fitted too, and where its quantile is higher (a tail
   heavier than Gumbel's: on the diesel bank, r2's model error where the oil temperature
   leaves the range it was identified on) it is taken. The number of calibration cycles whose
   maximum exceeds h_f is printed beside it.

  scripts/diesel-glr.py [--config configs/diesel/diesel_glr.cfg] [--order 24] [--decimate 5]
      [--clip 2] [--fit 1:20] [--calibrate 1001:1100] [--alpha 0.002] [--out FILE]
  scripts/diesel-glr.py --signatures      # the signature models' fit (after a calibration)
"""
import argparse
import concurrent.futures
import io
import os
import subprocess
import sys

import numpy as np
from scipy.stats import genextreme, gumbel_r

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import var_noise  # noqa: E402

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--config", default="configs/diesel/diesel_glr.cfg")
ap.add_argument("--block", default="glr", help="the glr block's name")
ap.add_argument("--residuals", default="r1.R,r2.R,r3.R", help="its R inputs, in order")
ap.add_argument("--regressors", default="r1.YHAT,s2.OUT,s3.OUT", help="its PHI inputs, in order "
                "('' when PHI is not wired)")
ap.add_argument("--out", default="", help="include to write (default: glr.inc beside --config)")
ap.add_argument("--order", type=int, default=24, help="order of the autoregression")
ap.add_argument("--decimate", type=int, default=5, help="scans per sample of the test")
ap.add_argument("--clip", type=float, default=2.0, help="the block's clip (0: off)")
ap.add_argument("--skip", type=float, default=100.0, help="s left out of the fit at the start")
ap.add_argument("--fit", default="1:20", help="fault-free seeds for the noise model, A:B")
ap.add_argument("--calibrate", default="1001:1100", help="fault-free seeds for h, A:B")
ap.add_argument("--alpha", type=float, default=0.002, help="false alarms per cycle")
ap.add_argument("--save", default="build/diesel/glr_calibration.csv",
                help="where the calibration cycles' largest G go ('' for nowhere)")
ap.add_argument("--signatures", action="store_true",
                help="print how well each case's signature model fits, and case 2's fault-free "
                "look-alike, then stop")
ap.add_argument("--signature-seeds", default="2001:2005", help="seeds for --signatures, A:B")
ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
a = ap.parse_args()
out = a.out or os.path.join(os.path.dirname(a.config), "glr.inc")
signals = a.residuals.split(",")
regressors = [r for r in a.regressors.split(",") if r]


def die(msg):
    sys.exit("diesel-glr.py: " + msg)


def seeds(spec):
    lo, hi = (int(x) for x in spec.split(":"))
    return list(range(lo, hi + 1))


def sim(seed, wanted, sets=()):
    cmd = [a.fdi, "sim", "--seed", str(seed)]
    for s in sets:
        cmd += ["--set", s]
    p = subprocess.run(cmd + [a.config] + wanted, capture_output=True, text=True)
    if p.returncode:
        die("%s: %s" % (" ".join(cmd), p.stderr.strip()))
    return np.loadtxt(io.StringIO(p.stdout), delimiter=",", skiprows=1, ndmin=2)


def parallel(fn, items):
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        return list(pool.map(fn, items))




def r_squared(y, x):
    """R^2 of y (samples x channels) fitted by x times one coefficient per channel"""
    theta = (x @ y) / (x @ x)
    return 1.0 - np.sum((y - np.outer(x, theta)) ** 2, 0) / np.sum(y ** 2, 0)


def signatures():
    """how well each case's signature model fits its measured signature, and the fault-free
    look-alike of case 2 (docs/results-diesel.md, "Nearer the bound")"""
    cases = [("case1", "fouling.rate=-2", [0, 1, 2], "r1.YHAT"),
             ("case2", "oil_decal.rate=5", [1], "s2.OUT"),
             ("case3", "tva_wear.rate=1000", [2], "s3.OUT")]
    onset = 850.0
    print("| case | rate | residuals | regressor | R^2, ramp x regressor | R^2, ramp alone |")
    print("|---|---|---|---|---|---|")
    for name, setting, channels, reg in cases:
        fit_r, ramp_r = [], []
        for seed in seeds(a.signature_seeds):
            h = sim(seed, signals + [reg])
            f = sim(seed, signals, ["%s" % setting])
            t, m = h[:, 0], f[:, 1:1 + q][:, channels] - h[:, 1:1 + q][:, channels]
            u = np.maximum(t - onset, 0.0)
            fit_r.append(float(np.min(r_squared(m, u * h[:, 1 + q]))))
            ramp_r.append(float(np.min(r_squared(m, u))))
        print("| %s | %s | %s | %s | %.2f-%.2f | %.2f-%.2f |"
              % (name, setting, " ".join(signals[c] for c in channels), reg, min(fit_r),
                 max(fit_r), min(ramp_r), max(ramp_r)))
    if not os.path.exists(a.save):
        die("%s: run the calibration first (it names the cycles below)" % a.save)
    cal = np.loadtxt(a.save, delimiter=",", skiprows=1, ndmin=2)
    worst = cal[np.argsort(cal[:, 2])[-3:][::-1]]
    print("\nFault-free cycles with the largest G_2 (case 2): r2 - r1 against s2 (u4 / mean u4 - 1),"
          " 5 s means after 100 s\n")
    print("| seed | largest G_2 | u4 range | coefficient | R^2 |")
    print("|---|---|---|---|---|")
    for row in worst:
        x = sim(int(row[0]), ["r1.R", "r2.R", "s2.OUT", "u4.OUT"])[1000:, 1:]
        n = len(x) // 50
        x = x[:n * 50].reshape(n, 50, -1).mean(axis=1)
        y, reg = x[:, 1] - x[:, 0], x[:, 2] * (x[:, 3] / np.mean(x[:, 3]) - 1.0)
        theta = float(reg @ y / (reg @ reg))
        r2 = 1.0 - float(np.sum((y - theta * reg) ** 2) / np.sum((y - y.mean()) ** 2))
        print("| %d | %.1f | %.1f-%.1f | %.2f | %.2f |"
              % (row[0], row[2], x[:, 3].min(), x[:, 3].max(), theta, r2))


q = len(signals)
if a.signatures:
    signatures()
    sys.exit(0)
fit_runs = parallel(lambda s: sim(s, signals + regressors), seeds(a.fit))
ts = fit_runs[0][1, 0] - fit_runs[0][0, 0]
D, p = a.decimate, a.order


def decimate(x):
    n = len(x) // D
    return x[:n * D].reshape(n, D, -1).mean(axis=1)


k0 = int(round(a.skip / (ts * D)))
z = [decimate(r[:, 1:1 + q])[k0:] for r in fit_runs]
phi = [decimate(r[:, 1 + q:])[k0:] for r in fit_runs] if regressors else None
if not all(np.all(np.isfinite(x)) for x in z + (phi or [])):
    die("a fault-free residual or regressor is not finite")
A, c, S, B = var_noise.fit(z, p, phi)
mu = np.linalg.solve(np.eye(q) - sum(A), c) if p else c
samples = sum(len(x) for x in z)


def vec(x):
    return ", ".join("%.10g" % v for v in np.ravel(x))


def write(h, note):
    with open(out, "w") as f:
        f.write("  # written by scripts/diesel-glr.py for %s: the noise of %s, %d samples\n"
                "  # of %g s (the mean of %d scans) from fault-free drive cycles %s, a vector\n"
                "  # autoregression of order %d with %s as exogenous inputs;\n"
                % (a.config, " ".join(signals), samples, ts * D, D, a.fit, p,
                   " ".join(regressors) or "none"))
        f.write("  # %s\n" % note)
        f.write("  decimate = %d; order = %d; clip = %g;\n" % (D, p, a.clip))
        if p:
            f.write("  ar = [ %s ];\n" % vec(np.array(A)))
        if B is not None:
            f.write("  phi_gain = [ %s ];\n" % vec(B))
        f.write("  noise = [ %s ];\n  mu = [ %s ];\n  h = [ %s ];\n" % (vec(S), vec(mu), vec(h)))


# the model, no threshold yet: the calibration cycles' largest G per hypothesis
write([1e300], "thresholds: not yet calibrated")
cal = np.array(parallel(lambda s: sim(s, ["%s.G" % a.block]).max(axis=0)[1:],
                       seeds(a.calibrate)))
if a.save:
    os.makedirs(os.path.dirname(a.save) or ".", exist_ok=True)
    np.savetxt(a.save, np.column_stack([seeds(a.calibrate), cal]), delimiter=",", fmt="%.10g",
               header="seed," + ",".join("max G_%d" % (f + 1) for f in range(cal.shape[1])),
               comments="")
F = cal.shape[1]
q_gumbel = np.array([gumbel_r.ppf(1.0 - a.alpha / F, *gumbel_r.fit(cal[:, f]))
                     for f in range(F)])
q_gev = np.array([genextreme.ppf(1.0 - a.alpha / F, *genextreme.fit(cal[:, f])) for f in range(F)])
h = np.maximum(q_gumbel, q_gev)
over = [int(np.sum(cal[:, f] >= h[f])) for f in range(F)]
note = ("h_f: the 1 - %g / %d quantile of the largest G_f of %d fault-free cycles %s, the\n"
        "  # larger of a Gumbel law's (%s) and a generalised extreme-value law's (%s) fitted to\n"
        "  # them (the GEV's for a tail heavier than Gumbel's); their medians %s, largest %s;\n"
        "  # cycles over h_f: %s"
        % (a.alpha, F, len(cal), a.calibrate, vec(np.round(q_gumbel, 1)), vec(np.round(q_gev, 1)),
           vec(np.round(np.median(cal, 0), 1)), vec(np.round(cal.max(0), 1)),
           ", ".join(str(o) for o in over)))
write(h, note)
print("wrote %s: order %d at %g s, h = [%s];\n%s" % (out, p, ts * D, vec(np.round(h, 2)),
                                                    note.replace("  # ", "")))
