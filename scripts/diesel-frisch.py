#!/usr/bin/python3
"""Seed 002's Table 5 on the simulated diesel: the measurement noise of every signal estimated by
`fdi identify ts --frisch` (a variance per signal) from the estimation cycle (seed 11, 6450 s,
as scripts/identify-diesel.sh records it), beside the noise injected (configs/diesel/engine.inc,
as a percentage of each signal's standard deviation on that cycle without noise) and the
paper's tables 4 and 5. r2's inputs give u1 .. u5, r3's give u6 (the others twice). The same
estimate on the same cycle recorded without noise is the model-error floor: what the scheme
attributes to noise when there is none; removing it in quadrature, sqrt(est^2 - floor^2),
shows how much of a gap it explains.

    scripts/diesel-frisch.py [--fdi build/fdi] [--variant open_loop] [--data DIR]

Prints the Markdown table of docs/results-diesel.md (Table 5).
"""
import argparse
import os
import re
import subprocess
import sys

import numpy as np

ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--variant", default="")
ap.add_argument("--data", help="folder of the recorded cycles (default build/diesel[/VARIANT]; "
                "recorded when missing)")
a = ap.parse_args()

cfg_dir = os.path.join("configs/diesel", a.variant)
data = a.data or os.path.join("build/diesel", a.variant)
os.makedirs(data, exist_ok=True)
record = os.path.join(cfg_dir, "diesel_record.cfg")
signals = ["u1", "u2", "u3", "u4", "u5", "u6", "y"]
noisy, clean = os.path.join(data, "record_11.csv"), os.path.join(data, "record_11_clean.csv")


def sim(path, sets):
    if os.path.exists(path):
        return
    cmd = [a.fdi, "sim", "--seed", "11", "-n", "64500"]
    for s in sets:
        cmd += ["--set", s]
    with open(path, "w") as f:
        subprocess.run(cmd + [record], stdout=f, check=True)


sim(noisy, [])
sim(clean, ["%s.sigma=0" % s for s in signals])

# the injected sigmas, from the engine's noise blocks
text = open("configs/diesel/engine.inc").read()
sigma = {}
for s in signals:
    m = re.search(r'name = "%s";\s+type = "fault.noise";\s+sigma = ([0-9.e+-]+);' % s, text)
    if not m:
        sys.exit("diesel-frisch.py: no noise block '%s' in configs/diesel/engine.inc" % s)
    sigma[s] = float(m.group(1))
cols = open(clean).readline().strip().split(",")
raw = np.loadtxt(clean, delimiter=",", skiprows=1)
raw = raw[raw[:, 0] >= 20.0]
injected = {s: 100.0 * sigma[s] / raw[:, cols.index(s + ".OUT")].std() for s in signals}

models = {"r2": (["u1", "u2", "u3", "u4", "u5"], ["--fuzziness", "2"]),
          "r3": (["u1", "u2", "u3", "u5", "u6"], [])}


def blas_env():
    """The environment for fdi identify. OpenBLAS chooses its kernels by processor, and the
    noise-free floor's r2 column is ill-conditioned enough to move with them (docs/results-
    diesel.md gives it by kernel): the page is computed with the Haswell kernels, which every
    x86-64 processor with AVX2 and FMA runs. OPENBLAS_CORETYPE set by the caller wins."""
    env = dict(os.environ)
    if "OPENBLAS_CORETYPE" not in env:
        try:
            with open("/proc/cpuinfo") as f:
                cpu = f.read()
        except OSError:
            cpu = ""
        if re.search(r"\bavx2\b", cpu) and re.search(r"\bfma\b", cpu):
            env["OPENBLAS_CORETYPE"] = "Haswell"
    return env


identify_env = blas_env()


def estimate(path, inputs, extra):
    cmd = [a.fdi, "identify", "ts", "--output", "y.OUT", "--inputs",
           ",".join(u + ".OUT" for u in inputs), "--order", "3", "--rules", "7", "--skip", "20",
           "--frisch", "-o", "/dev/null"] + extra + [path]
    p = subprocess.run(cmd, capture_output=True, text=True, env=identify_env)
    if p.returncode:
        sys.exit("diesel-frisch.py: %s: %s" % (" ".join(cmd), p.stderr.strip()))
    line = next((l for l in p.stderr.splitlines() if "Frisch scheme per signal" in l), None)
    if not line:
        sys.exit("diesel-frisch.py: no per-signal estimate in:\n" + p.stderr)
    values = [float(v) for v in re.findall(r"(?:output|input \d+) ([0-9.]+)", line)]
    return dict(zip(["y"] + inputs, values))


est = {r: estimate(noisy, *models[r]) for r in models}
floor = {r: estimate(clean, *models[r]) for r in models}
table4 = {"u1": 7, "u2": 4, "u3": 2, "u4": 2, "u5": 6, "u6": 4, "y": 4}
table5 = {"u1": 7.06, "u2": 3.99, "u3": 1.81, "u4": 1.93, "u5": 5.78, "u6": 3.82, "y": 3.96}
names = {"u1": "u1 fuelling", "u2": "u2 speed", "u3": "u3 intake air temperature",
         "u4": "u4 oil temperature", "u5": "u5 EGR command", "u6": "u6 TVA command",
         "y": "y fresh-air flow"}
print("| signal | table 4 | injected, % of this cycle's standard deviation | ours: r2 | ours: r3 "
      "| model-error floor (noise-free cycle): r2; r3 | ours less the floor, in quadrature | "
      "paper: table 5 |")
print("|---|---|---|---|---|---|---|---|")
for s in signals:
    def cell(d):
        return "%.2f" % d[s] if s in d else "-"
    own = [r for r in models if s in est[r]]
    less = "; ".join("%.2f" % np.sqrt(max(est[r][s] ** 2 - floor[r][s] ** 2, 0.0)) for r in own)
    print("| %s | %g %% | %.2f | %s | %s | %s; %s | %s | %.2f |"
          % (names[s], table4[s], injected[s], cell(est["r2"]), cell(est["r3"]),
             cell(floor["r2"]), cell(floor["r3"]), less, table5[s]))
