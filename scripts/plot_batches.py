#!/usr/bin/python3
"""Seed 003's figures 7 and 8 for configs/reactor_batches.cfg: the per-batch estimates of
[K, T_fast, T_slow] in parameter space (drawn in the T_fast, T_slow plane, where they move) (the 8 clean batches that define the normal cluster,
the fouled batches 9-32, the cleaned batches 33-40), and the distance from the nominal
parameters against the batch number with its limit. Prints the per-batch table quoted in
docs/results-seed003.md.

    scripts/plot_batches.py [--fdi build/fdi] [--out docs/images/reactor_batches.png]
"""
import argparse
import csv
import io
import re
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--fdi", default="build/fdi")
ap.add_argument("--out", default="docs/images/reactor_batches.png")
a = ap.parse_args()

cfg = "configs/reactor_batches.cfg"
out = subprocess.run([a.fdi, "sim", cfg], check=True, capture_output=True, text=True).stdout
rows = list(csv.DictReader(io.StringIO(out)))
limit = float(re.search(r"limit = ([0-9.]+);", open(cfg).read()).group(1))
batches, last = [], 0
for r in rows:
    c = int(float(r["pe.COUNT"]))
    if c != last:
        last = c
        batches.append((c, float(r["pe.THETA[0]"]), float(r["pe.THETA[1]"]),
                        float(r["pe.THETA[2]"]), float(r["pe.DIST"]), float(r["reactor.TAU"])))
print("batch  K        T_fast   T_slow   distance  sensor lag (s)")
for b in batches:
    print("%5d  %7.4f  %7.1f  %7.1f  %8.2f  %5.0f" % b)

fig = plt.figure(figsize=(11, 4.6))
ax = fig.add_subplot(1, 2, 1)
groups = [("batches 1-8 (clean: Theta_0)", lambda n: n <= 8, "tab:green"),
          ("batches 9-32 (fouling)", lambda n: 9 <= n <= 32, "tab:red"),
          ("batches 33-40 (cleaned)", lambda n: n >= 33, "tab:blue")]
for label, pick, colour in groups:
    sel = [b for b in batches if pick(b[0])]
    ax.scatter([b[2] for b in sel], [b[3] for b in sel], color=colour, label=label, s=18)
    for b in sel:
        ax.annotate(str(b[0]), (b[2], b[3]), fontsize=6, xytext=(2, 2), textcoords="offset points")
ax.set_xlabel("T_fast (s)")
ax.set_ylabel("T_slow (s)")
ax.set_title("Figure 7: estimates in parameter space (K in the table)")
ax.legend(fontsize=7)
ax2 = fig.add_subplot(1, 2, 2)
judged = [b for b in batches if b[0] >= 8]  # the 8th closes the learning: its distance is the first
ax2.plot([b[0] for b in judged], [b[4] for b in judged], "o-", color="black", ms=3)
ax2.axhline(limit, color="tab:red", ls=":", label="limit %.1f" % limit)
ax2.axvline(32.5, color="tab:blue", ls="--", label="sensor cleaned after batch 32")
ax2.axvspan(0.5, 8.5, color="tab:green", alpha=0.15, label="learning Theta_0")
ax2.set_yscale("log")
ax2.set_xlabel("batch")
ax2.set_ylabel("Mahalanobis distance from Theta_0")
ax2.set_title("Figure 8: distance from the nominal parameters")
ax2.legend(fontsize=7)
fig.tight_layout()
fig.savefig(a.out, dpi=80, metadata={"Software": None})  # reproducible bytes
