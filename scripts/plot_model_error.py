#!/usr/bin/python3
"""Seed 003's figures 3 and 4 for configs/three_tank_model_error.cfg: the h3 parity residual
fault-free with the matched model (outlet coefficient as linearised) and with the 10 % mismatch,
then with the h3 sensor 8 mm low from 3000 s, against the fixed 5 mm bound and against the
bound around the tracked mean.

    scripts/plot_model_error.py [--fdi build/fdi] [--out docs/images/model_error.png]
"""
import argparse
import csv
import io
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--out", default="docs/images/model_error.png")
a = ap.parse_args()
cfg = "configs/three_tank_model_error.cfg"


def run(*sets):
    cmd = [a.fdi, "sim"] + [x for s in sets for x in ("--set", s)] + [cfg]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(io.StringIO(out))]


matched, mismatched = run("tank.az3=0.675"), run()
faulty = run("bias3.bias=-8.0")
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
for ax, rows, title in ((axes[0], matched, "fault-free, model matched"),
                        (axes[1], mismatched, "fault-free, outlet 10 % off")):
    ax.plot([r["t"] for r in rows], [r["model.R[2]"] for r in rows], color="0.3", lw=0.5)
    for s in (-1, 1):
        ax.axhline(5.0 * s, color="tab:red", ls=":", lw=0.8)
    ax.set_title("Figure 3: " + title, fontsize=9)
    ax.set_xlabel("t (s)")
axes[0].set_ylabel("h3 residual (mm)")
t = [r["t"] for r in faulty]
ax = axes[2]
ax.plot(t, [r["model.R[2]"] for r in faulty], color="0.3", lw=0.5, label="residual")
c = [r["tracked.CENTRE[2]"] for r in faulty]
ax.plot(t, [x + 5.0 for x in c], color="tab:blue", lw=0.6, label="tracked centre +- 5 mm")
ax.plot(t, [x - 5.0 for x in c], color="tab:blue", lw=0.6)
for s in (-1, 1):
    ax.axhline(5.0 * s, color="tab:red", ls=":", lw=0.8, label="fixed bound" if s > 0 else None)
ax.axvline(3000.0, color="tab:red", ls="--", lw=0.8, label="h3 sensor -8 mm")
ax.set_xlim(2900, 3100)
ax.set_ylim(min(r["model.R[2]"] for r in faulty if 2900 < r["t"] < 3100) - 6,
            max(r["model.R[2]"] for r in faulty if 2900 < r["t"] < 3100) + 6)
ax.set_title("Figure 4: the fault under the mismatch (zoom)", fontsize=9)
ax.set_xlabel("t (s)")
ax.legend(fontsize=7)
fig.tight_layout()
fig.savefig(a.out, dpi=80, metadata={"Software": None})  # reproducible bytes
on = sum(r["fixed.SYMPTOM[2]"] > 0 for r in mismatched if r["t"] < 3000)
n = sum(1 for r in mismatched if r["t"] < 3000)
print("mismatch: residual %.1f to %.1f mm, fixed bound raised %.1f %% of the fault-free time; "
      "matched: %.1f to %.1f mm" % (min(r["model.R[2]"] for r in mismatched),
                                    max(r["model.R[2]"] for r in mismatched), 100.0 * on / n,
                                    min(r["model.R[2]"] for r in matched),
                                    max(r["model.R[2]"] for r in matched)))
