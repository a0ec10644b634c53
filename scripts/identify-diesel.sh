#!/usr/bin/env bash
# Identifies seed 002's bank of three Takagi-Sugeno estimators (figure 11) from recorded
# fault-free runs of configs/diesel/diesel_record.cfg: estimation, validation and test data are
# three drive cycles (seeds 11, 12, 13). Writes configs/diesel/r1.ts, r2.ts, r3.ts (the
# parameters of each `ts` block, with the PPCRE of table 6 in their header). With --variant
# open_loop, the same from configs/diesel/open_loop/ (the TVA open loop) into that folder.
#   scripts/identify-diesel.sh [--variant open_loop] [FDI] [extra options for fdi identify ts]
set -euo pipefail
variant=
if [ "${1:-}" = "--variant" ]; then
  variant=$2
  shift 2
fi
fdi=${1:-build/fdi}
shift || true
dir=configs/diesel${variant:+/$variant}
data=build/diesel${variant:+/$variant}
mkdir -p "$data"
# Estimation: three drive cycles' worth (6450 s) of a warm engine; validation and test:
# 2150 s each, as the bank runs. (A cold start in the estimation data makes r2 worse: the oil
# temperature then splits the clusters instead of the working points.)
"$fdi" sim --seed 11 -n 64500 "$dir/diesel_record.cfg" > "$data/record_11.csv"
for seed in 12 13; do
  "$fdi" sim --seed "$seed" "$dir/diesel_record.cfg" > "$data/record_$seed.csv"
done
# r1: y and u1, u2, u3, u5 (blind to the oil temperature u4 and the TVA u6)
# r2: y and u1 .. u5        (blind to u6)
# r3: y and u1, u2, u3, u5, u6 (blind to u4)
# Seed 002's K = 7 rules. The fuzziness is the tool's choice (2, lowered while prototypes
# coincide: 1.8 for r1, 1.6 for r3) except for r2, kept at 2 with two pairs of coinciding rules:
# its prototypes are distinct only at 1.6 (or with 6 rules), and its 30 s residual's fault-free
# bound is then 4.7 g/s (8.9 with 6 rules) against 3.1 at 2 (docs/results-diesel.md, Table 6).
declare -A fuzziness=([r1]= [r2]=2 [r3]=)
declare -A inputs=(
  [r1]="u1.OUT,u2.OUT,u3.OUT,u5.OUT"
  [r2]="u1.OUT,u2.OUT,u3.OUT,u4.OUT,u5.OUT"
  [r3]="u1.OUT,u2.OUT,u3.OUT,u5.OUT,u6.OUT"
)
for r in r1 r2 r3; do
  echo "== $r: y from ${inputs[$r]}" >&2
  "$fdi" identify ts --output y.OUT --inputs "${inputs[$r]}" --order 3 --rules 7 ${fuzziness[$r]:+--fuzziness ${fuzziness[$r]}} --skip 20 --output-error 30 --ridge 0.001 \
    --validate "$data/record_12.csv" --test "$data/record_13.csv" "$@" \
    -o "$dir/$r.ts" "$data/record_11.csv"
done
