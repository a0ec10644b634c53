#!/usr/bin/python3
"""Plots columns of an `fdi sim` CSV into a PNG, one panel per --panel.

    scripts/plot_csv.py run.csv run.png --panel "reactor.T_MEAS,ctl.SP_USED" --panel "ctl.OUT" \
        --title "PFC on the reactor" [--ylabel "degC" --ylabel "%"]

Each --panel is a comma-separated list of column names sharing an axis (the labels of the
config's `labels`, "h1 [mm]", or block.PORT[i]); the x axis is `t`.

    --vline 204:onset        a vertical marker on every panel (a fault's onset); several get
                             distinct colours and dashes
    --hline 2:0.1:"t' 0.1"   a horizontal line on one panel (0-based): a threshold; two on a
                             panel get two styles
    --quality                shade where a plotted signal was BAD (red) or UNCERTAIN (amber),
                             from its ".q" column (fdi sim -q, fdi run -o)
    --states 3               panel 3 shows alarm states (alarm.STATE): drawn as steps, the
                             y axis naming them (normal, unack, acked, ...)

Needs matplotlib (Debian python3-matplotlib; scripts/install-deps.sh). Runs without a display.
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


# ISA-18.2 alarm states, as the alarm block's STATE output codes them (fdi/alarms.h)
STATES = ["normal", "unack", "acked", "rtn-unack", "latched", "shelved", "suppressed",
          "out of service"]


# Distinct styles for markers and thresholds: the n-th one on a figure (or panel) takes the n-th.
VLINE_STYLES = [("black", ":"), ("tab:purple", "-."), ("tab:brown", "--"), ("tab:gray", (0, (1, 3)))]
HLINE_STYLES = [("red", "--"), ("tab:orange", "-."), ("tab:olive", ":"), ("tab:pink", (0, (5, 2)))]
BANDS = {2: ("red", "BAD"), 1: ("orange", "UNCERTAIN")}


def shade(ax, t, q):
    """Shades the spans where quality q is BAD (2) or UNCERTAIN (1); returns the levels shaded."""
    start = None
    seen = set()
    for k in range(len(t) + 1):
        level = q[k] if k < len(t) else 0
        if start is not None and (level != q[start]):
            end = t[k] if k < len(t) else t[-1]
            ax.axvspan(t[start], end, color=BANDS.get(q[start], BANDS[2])[0], alpha=0.15,
                       linewidth=0)
            seen.add(2 if q[start] >= 2 else 1)
            start = None
        if start is None and level != 0:
            start = k
    return seen


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("csv")
    ap.add_argument("png")
    ap.add_argument("--panel", action="append", required=True)
    ap.add_argument("--ylabel", action="append", default=[])
    ap.add_argument("--title", default="")
    ap.add_argument("--hline", action="append", default=[],
                    help="PANEL:VALUE:LABEL, a horizontal line (a threshold) on panel PANEL (0-based)")
    ap.add_argument("--vline", action="append", default=[],
                    help="T:LABEL, a vertical marker at time T on every panel")
    ap.add_argument("--quality", action="store_true",
                    help="shade where a signal's quality column says BAD or UNCERTAIN")
    ap.add_argument("--states", action="append", type=int, default=[],
                    help="a panel (0-based) of ISA-18.2 alarm states, drawn as steps")
    args = ap.parse_args()
    with open(args.csv) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit("plot_csv: %s has no rows" % args.csv)
    t = [float(r["t"]) for r in rows]
    fig, axes = plt.subplots(len(args.panel), 1, sharex=True, figsize=(8, 2.4 * len(args.panel)),
                             squeeze=False)
    for i, panel in enumerate(args.panel):
        ax = axes[i][0]
        states = i in args.states
        shaded = set()
        for name in panel.split(","):
            if name not in rows[0]:
                sys.exit("plot_csv: no column '%s'; columns: %s" % (name, ", ".join(rows[0])))
            ax.plot(t, [float(r[name]) for r in rows], label=name, linewidth=1.2,
                    drawstyle="steps-post" if states else "default")
            if args.quality and name + ".q" in rows[0]:
                shaded |= shade(ax, t, [int(float(r[name + ".q"])) for r in rows])
        for level in sorted(shaded, reverse=True):  # every band drawn is in the legend
            colour, what = BANDS[level]
            ax.axvspan(t[0], t[0], color=colour, alpha=0.15, linewidth=0,
                       label="a plotted signal %s" % what)
        if states:
            ax.set_yticks(range(len(STATES)))
            ax.set_yticklabels(STATES, fontsize=7)
            ax.set_ylim(-0.5, len(STATES) - 0.5)
        if i < len(args.ylabel):
            ax.set_ylabel(args.ylabel[i])
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    on_panel = {}
    for h in args.hline:
        panel, value, label = (h.split(":", 2) + [""])[:3]
        n = on_panel.get(int(panel), 0)
        on_panel[int(panel)] = n + 1
        colour, dash = HLINE_STYLES[n % len(HLINE_STYLES)]
        axes[int(panel)][0].axhline(float(value), color=colour, linestyle=dash, linewidth=1,
                                    label=label)
        axes[int(panel)][0].legend(loc="best", fontsize=8)
    for n, v in enumerate(args.vline):
        when, label = (v.split(":", 1) + [""])[:2]
        colour, dash = VLINE_STYLES[n % len(VLINE_STYLES)]
        for k, row in enumerate(axes):
            row[0].axvline(float(when), color=colour, linestyle=dash, linewidth=1.2,
                           label=label if k == 0 and label else None)
        if label:
            axes[0][0].legend(loc="best", fontsize=8)
    axes[-1][0].set_xlabel("t (s)")
    if args.title:
        axes[0][0].set_title(args.title)
    fig.tight_layout()
    # no version or date in the file: the same data give the same bytes (make plots reproduces
    # the committed figures)
    fig.savefig(args.png, dpi=90, metadata={"Software": None})


if __name__ == "__main__":
    main()
