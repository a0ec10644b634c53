#!/usr/bin/env bash
# `make run`: the three-tank plant and its FDI diagram as two processes over LCM, in real time
# at 25 times the wall clock (340 s of plant time in about 14 s). A -8 mm bias appears on the
# h1 sensor at t = 204 s (sample 300). On a terminal the diagram shows its live view (signals,
# residuals against their bound, the alarm list); otherwise a status line every 25 samples.
# Either way each alarm change is logged and the run ends with its own summary (first alarm and
# its delay after the onset, false alarms, messages lost); the plot goes to build/run/.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD=${BUILD:-build}
FDI=$BUILD/fdi
OUT=$BUILD/run
SPEED=${SPEED:-25}
BIAS=${BIAS:--8.0}
ONSET=204.0
mkdir -p "$OUT"
# A port of this run's own (from its process id), so that another user's run, a test or a second
# `make run` on the host does not cross it; LCM_URL chooses another provider (make run LCM_URL=...).
URL=${LCM_URL:-"udpm://239.255.76.67:$((20000 + $$ % 20000))?ttl=0"}

# Every message is signed and checked (docs/security.md): the run's key file, made once, with a
# key for the plant, the diagram and this user as the operator (fdi alarm signs with it).
OPERATOR=${USER:-operator}
KEYS=${FDI_LCM_KEYS:-$OUT/fdi.keys}
if [ ! -f "$KEYS" ]; then
  "$FDI" keygen "$KEYS" plant diagram "$OPERATOR"
fi
export FDI_LCM_KEYS="$KEYS"

echo "three-tank plant and FDI diagram over LCM ($URL), real time x$SPEED;"
echo "a ${BIAS} mm bias on the h1 sensor from t = ${ONSET} s; from another terminal, acknowledge with"
echo "  FDI_LCM_KEYS=$KEYS $FDI alarm --lcm '$URL' ack board 'h1 sensor'"
"$FDI" plant --lcm "$URL" --realtime="$SPEED" --set fault1.bias="$BIAS" --set fault1.t_start="$ONSET" \
  -o "$OUT/plant.csv" configs/live/three_tank_plant.cfg 2> "$OUT/plant.log" &
plant=$!
trap 'kill $plant 2>/dev/null || true' EXIT INT TERM
"$FDI" run --lcm "$URL" --realtime="$SPEED" -o "$OUT/diagram.csv" --every 25 --onset "$ONSET" \
  --show h1=meas.OUT[0] --show h2=meas.OUT[1] --show h3=meas.OUT[2] \
  --show "| r'1=est.RPRIME[0]" --show "r'2=est.RPRIME[1]" --show "r'3=est.RPRIME[2]" \
  --show "(t' 0.1) | alarm=board.FIRST_OUT" \
  configs/live/three_tank_diagram.cfg
wait $plant
trap - EXIT INT TERM

if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  paste -d, "$OUT/plant.csv" <(cut -d, -f2- "$OUT/diagram.csv") > "$OUT/run.csv"
  scripts/plot_csv.py "$OUT/run.csv" "$OUT/run.png" --quality \
    --panel "h1 true [mm],h1 [mm]" --panel "h2 true [mm],h3 true [mm]" \
    --panel "r'1 (h1),r'2 (h2),r'3 (h3)" --panel "h1 alarm,h2 alarm,h3 alarm" --states 3 \
    --ylabel "faulty sensor (mm)" --ylabel "level (mm)" --ylabel "r' = 1 - lambda" \
    --ylabel "alarm state" --hline "2:0.1:t' = 0.1" --vline "${ONSET}:fault onset" \
    --title "three-tank, fuzzy RLS diagnosis, ${BIAS} mm bias on h1 at ${ONSET} s"
  echo "plot of the run: $OUT/run.png; signals: $OUT/plant.csv, $OUT/diagram.csv"
fi
