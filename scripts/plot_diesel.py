#!/usr/bin/python3
"""Seed 002's figures 21-26 for the diesel bank: the three filtered residuals, fault-free
(black) and faulty (grey, dashed), for each fault case at the rate of configs/study/
diesel_bank.study, with the thresholds (dotted) and the onset (850 s). One drive cycle (seed).

    scripts/plot_diesel.py [--fdi build/fdi] [--seed 7] [--out docs/images/diesel_residuals.png]

Figure 27 (the linear Kalman-filter bank of section 6.4, the same cycle and rates):

    scripts/plot_diesel.py --config configs/diesel/diesel_kalman.cfg \
        --thresholds configs/diesel/thresholds_kalman.inc --out docs/images/diesel_kalman_residuals.png
"""
import argparse
import csv
import io
import os
import re
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--seed", type=int, default=7)
ap.add_argument("--out", default="docs/images/diesel_residuals.png")
ap.add_argument("--config", default="configs/diesel/diesel_bank.cfg")
ap.add_argument("--thresholds", default="configs/diesel/thresholds.inc")
a = ap.parse_args()

cfg = a.config
kalman = "kalman" in cfg  # the linear bank's residuals are normalised innovations
cases = [("case 1: compressor fouling, -10 %/h", "fouling.rate=-10"),
         ("case 2: oil thermocouple, +50 %/h", "oil_decal.rate=50"),
         ("case 3: sluggish TVA, +20000 %/h", "tva_wear.rate=20000")]
names = ["f1.OUT", "f2.OUT", "f3.OUT"]


def run(extra):
    cmd = [a.fdi, "sim", "--seed", str(a.seed)] + extra + [cfg] + names
    rows = list(csv.DictReader(io.StringIO(subprocess.run(cmd, check=True, capture_output=True,
                                                          text=True).stdout)))
    return [float(r["t"]) for r in rows], [[float(r[n]) for r in rows] for n in names]


inc = open(a.thresholds).read()
mu = [float(x) for x in re.search(r"^mu = \[(.*)\];", inc, re.M).group(1).split(",")]
sg = [float(x) for x in re.search(r"^sigma = \[(.*)\];", inc, re.M).group(1).split(",")]
def config_text(path, top_dir=None):
    """the config with its @include files expanded (libconfig's: relative to the top file)"""
    top_dir = top_dir or os.path.dirname(path)
    out = []
    for line in open(path):
        m = re.match(r'\s*@include "([^"]+)"', line)
        out.append(config_text(os.path.join(top_dir, m.group(1)), top_dir) if m else line)
    return "".join(out)


delta = float(re.search(r"delta = ([0-9.]+);", config_text(cfg)).group(1))
t, healthy = run([])
fig, axes = plt.subplots(3, 3, sharex=True, figsize=(11, 7.5))
for i, (title, setting) in enumerate(cases):
    _, faulty = run(["--set", setting])
    for j in range(3):
        ax = axes[i][j]
        ax.plot(t, healthy[j], color="black", lw=0.6, label="fault-free")
        ax.plot(t, faulty[j], color="0.55", lw=0.8, ls="--", label="faulty")
        for sgn in (-1, 1):
            ax.axhline(mu[j] + sgn * delta * sg[j], color="black", lw=0.8, ls=":")
        ax.axvline(850.0, color="tab:red", lw=0.8)
        ax.set_ylim(-3.0 * delta * sg[j], 3.0 * delta * sg[j])
        if i == 0:
            ax.set_title("r%d (30 s mean, %s)" % (j + 1, "normalised" if kalman else "g/s"))
        if j == 0:
            ax.set_ylabel(title.split(":")[0])
        if i == 2:
            ax.set_xlabel("t (s)")
    axes[i][1].text(0.02, 0.9, title, transform=axes[i][1].transAxes, fontsize=8)
axes[0][0].legend(loc="lower left", fontsize=7)
fig.suptitle("%s residuals, drive cycle %d: fault from 850 s (red), thresholds dotted"
             % ("Linear Kalman bank" if kalman else "Diesel bank", a.seed))
fig.tight_layout()
fig.savefig(a.out, dpi=80, metadata={"Software": None})  # reproducible bytes
