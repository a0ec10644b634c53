#!/usr/bin/env bash
# Seed 002's table 1 (fault sensitivity, eqs. 1-5) on the simulated diesel: one drive cycle
# (seed 5) of configs/diesel/diesel_record.cfg fault-free and with each fault case at the rate of
# table 8, through `fdi fmea`. With --variant open_loop, the engine with the TVA open loop.
# docs/results-diesel.md shows both tables; tests/test_study.c checks them.
#   scripts/diesel-fmea.sh [--variant open_loop] [FDI]
set -euo pipefail
variant=
if [ "${1:-}" = "--variant" ]; then
  variant=$2
  shift 2
fi
fdi=${1:-build/fdi}
cfg=configs/diesel${variant:+/$variant}/diesel_record.cfg
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$fdi" sim --seed 5 "$cfg" > "$tmp/healthy.csv"
"$fdi" sim --seed 5 --set fouling.rate=-10 "$cfg" > "$tmp/case1.csv"
"$fdi" sim --seed 5 --set oil_decal.rate=50 "$cfg" > "$tmp/case2.csv"
"$fdi" sim --seed 5 --set tva_wear.rate=20000 "$cfg" > "$tmp/case3.csv"
"$fdi" fmea -s u1.OUT,u2.OUT,u3.OUT,u4.OUT,u5.OUT,u6.OUT,y.OUT --names "case 1,case 2,case 3" \
  "$tmp/healthy.csv" "$tmp/case1.csv" "$tmp/case2.csv" "$tmp/case3.csv"
