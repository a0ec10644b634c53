#!/usr/bin/python3
"""PID (SIMC) against PFC on the FOPDT process of configs/fopdt_pid_pfc*.cfg: IAE of the setpoint
step and of the load, and the overshoot, per case. Prints the Markdown table of docs/blocks/pid.md.

    scripts/compare_pid_pfc.py build/fdi

Standard library only; tests/test_pid.c computes the same figures through the engine and checks
the page.
"""
import csv
import io
import subprocess
import sys

CASES = (
    # (config, theta / T, case, overrides)
    ("configs/fopdt_pid_pfc.cfg", "0.5", "same speed (tau_ref = tau_c = theta)", []),
    ("configs/fopdt_pid_pfc.cfg", "0.5", "plant dead time +20 %", ["p_pid.dead_time=12.0", "p_pfc.dead_time=12.0"]),
    ("configs/fopdt_pid_pfc_long.cfg", "2", "same speed (tau_ref = tau_c = theta)", []),
    ("configs/fopdt_pid_pfc_long.cfg", "2", "plant dead time +20 %", ["p_pid.dead_time=48.0", "p_pfc.dead_time=48.0"]),
    ("configs/fopdt_pid_pfc_long.cfg", "2", "PFC faster: tau_ref = 10 s", ["pfc.cltr=30.0"]),
    ("configs/fopdt_pid_pfc_long.cfg", "2", "PFC faster, dead time +20 %", ["pfc.cltr=30.0", "p_pid.dead_time=48.0", "p_pfc.dead_time=48.0"]),
)


def figures(rows, col):
    """IAE over the setpoint step [10, 400) s and the load [400, 800) s (1 s samples), overshoot."""
    err = [(float(r["t"]), abs(float(r["sp.OUT"]) - float(r[col]))) for r in rows]
    sp = sum(e for t, e in err if 10.0 <= t < 400.0)
    load = sum(e for t, e in err if t >= 400.0)
    over = max(float(r[col]) for r in rows if 10.0 <= float(r["t"]) < 400.0) - 1.0
    return sp, load, max(over, 0.0)


def main():
    fdi = sys.argv[1]
    print("| theta / T | case | PID IAE setpoint | PID IAE load | PID overshoot % | "
          "PFC IAE setpoint | PFC IAE load | PFC overshoot % |")
    print("|---|---|---|---|---|---|---|---|")
    for cfg, ratio, case, sets in CASES:
        args = [fdi, "sim"]
        for s in sets:
            args += ["--set", s]
        out = subprocess.run(args + [cfg], check=True, capture_output=True, text=True).stdout
        rows = list(csv.DictReader(io.StringIO(out)))
        a, b = figures(rows, "p_pid.Y"), figures(rows, "p_pfc.Y")
        print("| %s | %s | %.1f | %.1f | %.1f | %.1f | %.1f | %.1f |"
              % (ratio, case, a[0], a[1], 100 * a[2], b[0], b[1], 100 * b[2]))


if __name__ == "__main__":
    main()
