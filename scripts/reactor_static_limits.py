#!/usr/bin/python3
"""Seed 003's figure 5 on the batch reactor (configs/reactor_static_limits.cfg): the settled
points (measured temperature, measured pressure) against the band static_limits learnt, the
phases' counts, the smallest temperature-sensor bias the band can see (computed), and a sweep of
the bias that measures what the computation predicts.

The bound: under the loop a reading b low makes the product run b hot at the same reading, so
the pressure at that reading rises by p_vap(T + b) - p_vap(T); the mean point leaves the band
when that equals the band's half-width w(T) (k learnt standard deviations): b_min(T) solves
p_vap(T + b) - p_vap(T) = w(T). Per settled point, with the learnt sd = w / k, the chance to be
outside is Phi(k (m - 1)) + Phi(-k (m + 1)), m = (p_vap(T + b) - p_vap(T)) / w: the sweep's
predicted fraction, from the fault-free run's band alone.

    scripts/reactor_static_limits.py [--fdi build/fdi] [--out docs/images/reactor_static_limits.png]
                                     [--check]

--check exits 1 when a phase count or a sweep cell leaves what docs/results-seed003.md states:
no normal settled point out, at least 99 % of the 1 K faulty ones, and of those whose readings
are both inside their learnt ranges (at least 80 % of them), and every swept bias's measured fraction within 0.1 of the prediction.
"""
import argparse
import csv
import io
import math
import re
import subprocess
import sys

ap = argparse.ArgumentParser()
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--out", default="docs/images/reactor_static_limits.png")
ap.add_argument("--check", action="store_true")
a = ap.parse_args()

CFG = "configs/reactor_static_limits.cfg"
text = open(CFG).read()


def number(name, default, where=text):
    m = re.search(r"\b%s = ([-0-9.e]+);" % name, where)
    return float(m.group(1)) if m else default


reactor = re.search(r'name = "reactor";[^}]*', text).group(0)
A, B, C = (number("antoine_" + n, d, reactor) for n, d in
           (("A", 5.19621), ("B", 1730.63), ("C", 233.426)))
limits = re.search(r'name = "limits";[^}]*', text).group(0)
K_BAND = number("k", 4.0, limits)
T_LEARN = number("t0", 0.0, re.search(r'name = "learn";[^}]*', text).group(0))
BIAS_BLOCK = re.search(r'name = "tbias";[^}]*', text).group(0)
T_FAULT, BIAS = number("t_start", 0.0, BIAS_BLOCK), number("bias", 0.0, BIAS_BLOCK)


def p_vap(T):
    return 10.0 ** (A - B / (C + T))


def run(*sets):
    cmd = [a.fdi, "sim", CFG]
    for s in sets:
        cmd += ["-D", s]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(io.StringIO(out))]


def settled(rows, lo, hi):
    return [r for r in rows if lo <= r["t"] < hi and r["limits.SETTLED"] > 0.5]


def outside(sel):
    return sum(1 for r in sel if r["limits.OUT"] > 0.5)


def phi(x):
    return 0.5 * math.erfc(-x / math.sqrt(2.0))


failures = []
rows = run()
learn, normal = settled(rows, 0, T_LEARN), settled(rows, T_LEARN, T_FAULT)
faulty = settled(rows, T_FAULT, math.inf)
x_range = (min(r["tbias.OUT"] for r in learn), max(r["tbias.OUT"] for r in learn))
y_range = (min(r["pnoise.OUT"] for r in learn), max(r["pnoise.OUT"] for r in learn))
print("phase                                 settled points  outside the band")
print("normal, %6.0f-%6.0f s                %6d          %6d" % (T_LEARN, T_FAULT, len(normal),
                                                              outside(normal)))
print("sensor %+.1f K, from %6.0f s           %6d          %6d" % (BIAS, T_FAULT, len(faulty),
                                                              outside(faulty)))
inside = [r for r in faulty if x_range[0] <= r["tbias.OUT"] <= x_range[1]
          and y_range[0] <= r["pnoise.OUT"] <= y_range[1]]
print("learnt ranges: T %.2f-%.2f degC, p %.4f-%.4f bar; faulty points with both readings inside"
      " them: %d, of those outside the band: %d" % (*x_range, *y_range, len(inside),
                                                   outside(inside)))
if outside(normal) != 0:
    failures.append("normal points outside: %d" % outside(normal))
if not outside(faulty) >= 0.99 * len(faulty):
    failures.append("faulty points outside: %d of %d" % (outside(faulty), len(faulty)))
if not (len(inside) >= 0.8 * len(faulty) and outside(inside) >= 0.99 * len(inside)):
    failures.append("faulty points inside both ranges: %d of %d, %d of them out"
                    % (len(inside), len(faulty), outside(inside)))

# the band's half-width at the judged points (the fault-free run's), the bound at each setpoint
judged = settled(run("tbias.bias=0.0"), T_LEARN, math.inf)
print("\nsmallest bias the band sees, b_min(T): p_vap(T + b) - p_vap(T) = w(T)")
print("  T (degC)   half-width w (bar)   dp/dT (bar/K)   b_min (K)")
for centre in (72.0, 76.0, 80.0, 84.0, 88.0):
    near = [r for r in judged if abs(r["tbias.OUT"] - centre) < 2.0]
    if not near:
        continue
    w = sum((r["limits.UPPER"] - r["limits.LOWER"]) / 2 for r in near) / len(near)
    b = w / (p_vap(centre + 0.5) - p_vap(centre - 0.5))
    for _ in range(20):  # Newton on p_vap(T + b) - p_vap(T) = w
        f = p_vap(centre + b) - p_vap(centre) - w
        b -= f / (p_vap(centre + b + 1e-6) - p_vap(centre + b - 1e-6)) * 2e-6
    slope = (p_vap(centre + 1e-4) - p_vap(centre - 1e-4)) / 2e-4
    print("  %6.1f     %.5f              %.5f         %.3f" % (centre, w, slope, b))

print("\nsweep of the bias: settled points from %.0f s outside the band" % T_FAULT)
print("  bias (K)   measured   predicted")
sweep = []
for bias in (-0.2, -0.3, -0.4, -0.5, -0.6, -0.8, -1.0):
    # the config's own bias is the first run's (the same seeds): not run again
    sel = settled(rows if bias == BIAS else run("tbias.bias=%g" % bias), T_FAULT, math.inf)
    measured = outside(sel) / len(sel)
    pred = 0.0
    ref = [r for r in judged if r["t"] >= T_FAULT]
    for r in ref:
        w = (r["limits.UPPER"] - r["limits.LOWER"]) / 2
        m = (p_vap(r["tbias.OUT"] - bias) - p_vap(r["tbias.OUT"])) / w
        pred += phi(K_BAND * (m - 1.0)) + phi(-K_BAND * (m + 1.0))
    pred /= len(ref)
    sweep.append((bias, measured, pred))
    print("  %6.1f     %6.3f     %6.3f" % (bias, measured, pred))
    if not abs(measured - pred) <= 0.1:
        failures.append("bias %g: measured %.3f, predicted %.3f" % (bias, measured, pred))

if not a.check:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.4))
    curve = sorted((r for r in rows if r["t"] >= T_LEARN and r["limits.SETTLED"] > 0.5),
                   key=lambda r: r["tbias.OUT"])
    ax.plot([r["tbias.OUT"] for r in curve], [r["limits.UPPER"] for r in curve], color="black",
            lw=0.8, label="learnt limits")
    ax.plot([r["tbias.OUT"] for r in curve], [r["limits.LOWER"] for r in curve], color="black",
            lw=0.8)
    for sel, colour, label in ((learn, "tab:green", "learning (settled)"),
                               (normal, "tab:blue", "normal, judged"),
                               (faulty, "tab:red", "sensor %+.0f K, judged" % BIAS)):
        ax.scatter([r["tbias.OUT"] for r in sel[::10]], [r["pnoise.OUT"] for r in sel[::10]], s=4,
                   color=colour, label=label)
    ax.set_xlabel("measured temperature (degC)")
    ax.set_ylabel("measured pressure (bar)")
    ax.set_title("Figure 5 on the reactor: pressure against temperature")
    ax.legend(fontsize=7)
    ax2.plot([s[0] for s in sweep], [s[1] for s in sweep], "o", color="black", label="measured")
    ax2.plot([s[0] for s in sweep], [s[2] for s in sweep], "-", color="tab:red",
             label="predicted from the band")
    ax2.set_xlabel("temperature sensor bias (K)")
    ax2.set_ylabel("settled faulty points outside")
    ax2.set_title("The smallest bias the band sees")
    ax2.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)
    print("wrote", a.out)

for f in failures:
    print("CHECK:", f, file=sys.stderr)
sys.exit(1 if a.check and failures else 0)
