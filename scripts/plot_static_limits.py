#!/usr/bin/python3
"""Seed 003's figure 5 for configs/three_tank_static_limits.cfg: the settled points (Q2, h3) of
normal operation and of the biased h3 sensor, against the learnt limit curves, and h3 against
time with its own normal range, which the biased readings never leave.

    scripts/plot_static_limits.py [--fdi build/fdi] [--out docs/images/static_limits.png]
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
ap.add_argument("--out", default="docs/images/static_limits.png")
a = ap.parse_args()

out = subprocess.run([a.fdi, "sim", "configs/three_tank_static_limits.cfg"], check=True,
                     capture_output=True, text=True).stdout
rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(io.StringIO(out))]
T_LEARN, T_FAULT = 180000.0, 240000.0
fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4.4))
learn = [r for r in rows if r["t"] < T_LEARN and r["limits.SETTLED"] > 0]
normal = [r for r in rows if T_LEARN <= r["t"] < T_FAULT and r["limits.SETTLED"] > 0]
faulty = [r for r in rows if r["t"] >= T_FAULT and r["limits.SETTLED"] > 0]
curve = sorted((r for r in rows if r["t"] >= T_LEARN), key=lambda r: r["q2.OUT"])
ax.plot([r["q2.OUT"] for r in curve], [r["limits.UPPER"] for r in curve], color="black", lw=0.8,
        label="learnt limits")
ax.plot([r["q2.OUT"] for r in curve], [r["limits.LOWER"] for r in curve], color="black", lw=0.8)
ax.scatter([r["q2.OUT"] for r in learn[::20]], [r["fault3.OUT"] for r in learn[::20]], s=4,
           color="tab:green", label="learning (settled)")
ax.scatter([r["q2.OUT"] for r in normal[::20]], [r["fault3.OUT"] for r in normal[::20]], s=4,
           color="tab:blue", label="normal, judged")
ax.scatter([r["q2.OUT"] for r in faulty[::20]], [r["fault3.OUT"] for r in faulty[::20]], s=4,
           color="tab:red", label="h3 sensor -8 mm, judged")
ax.set_xlabel("Q2 (ml/s)")
ax.set_ylabel("measured h3 (mm)")
ax.set_title("Figure 5: h3 against Q2, settled points and limits")
ax.legend(fontsize=7)
t = [r["t"] / 3600 for r in rows]
ax2.plot(t, [r["fault3.OUT"] for r in rows], color="0.4", lw=0.6, label="measured h3")
lo = min(r["fault3.OUT"] for r in rows if r["t"] < T_LEARN)
hi = max(r["fault3.OUT"] for r in rows if r["t"] < T_LEARN)
ax2.axhspan(lo, hi, color="tab:green", alpha=0.12, label="h3's own range while learning")
ax2.plot(t, [100 + 40 * r["limits.OUT"] for r in rows], color="tab:red", lw=0.8,
         label="OUT (offset)")
ax2.axvline(T_FAULT / 3600, color="tab:red", ls="--", lw=0.8, label="bias from t = %.1f h" % (T_FAULT / 3600))
ax2.set_xlabel("t (h)")
ax2.set_ylabel("mm")
ax2.set_title("h3 stays in its own range; the point leaves the band")
ax2.legend(fontsize=7, loc="upper left")
fig.tight_layout()
fig.savefig(a.out, dpi=80, metadata={"Software": None})  # reproducible bytes
print("settled points: learning %d, normal %d (out %d), faulty %d (out %d); h3 range while "
      "learning %.1f-%.1f mm, faulty readings %.1f-%.1f mm"
      % (len(learn), len(normal), sum(r["limits.OUT"] > 0 for r in normal), len(faulty),
         sum(r["limits.OUT"] > 0 for r in faulty), lo, hi,
         min(r["fault3.OUT"] for r in rows if r["t"] >= T_FAULT),
         max(r["fault3.OUT"] for r in rows if r["t"] >= T_FAULT)))
