#!/usr/bin/env bash
# Identifies the linear counterpart of seed 002's bank (section 6.4, the UIKF comparison): three
# state-space models of the fresh-air flow y by subspace identification (`fdi identify ss`,
# N4SID), with the same inputs as the Takagi-Sugeno bank of scripts/identify-diesel.sh (r1 blind
# to u4 and u6, r2 to u6, r3 to u4), from the same drive cycles (estimation seed 11, validation
# 12). Writes configs/diesel/k1.ss, k2.ss, k3.ss (kalman block parameters; the singular values
# and the simulation fit in their headers). The order is the singular values' largest gap.
#   scripts/identify-diesel-ss.sh [FDI]
set -euo pipefail
fdi=${1:-build/fdi}
dir=configs/diesel
data=build/diesel
mkdir -p "$data"
[ -f "$data/record_11.csv" ] || "$fdi" sim --seed 11 -n 64500 "$dir/diesel_record.cfg" > "$data/record_11.csv"
[ -f "$data/record_12.csv" ] || "$fdi" sim --seed 12 "$dir/diesel_record.cfg" > "$data/record_12.csv"
declare -A inputs=(
  [k1]="u1.OUT,u2.OUT,u3.OUT,u5.OUT"
  [k2]="u1.OUT,u2.OUT,u3.OUT,u4.OUT,u5.OUT"
  [k3]="u1.OUT,u2.OUT,u3.OUT,u5.OUT,u6.OUT"
)
for k in k1 k2 k3; do
  echo "== $k: y from ${inputs[$k]}" >&2
  "$fdi" identify ss --output y.OUT --inputs "${inputs[$k]}" --skip 20 \
    --validate "$data/record_12.csv" -o "$dir/$k.ss" "$data/record_11.csv"
done
