#!/usr/bin/env bash
# Every shipped config through `fdi sim` under valgrind memcheck, TICKS scans each (default 300:
# the loading, every block's init and the first scans), and one small study through `fdi mc`:
# the fdi processes the test programs start are not under make valgrind's wrapper.
#   VALGRIND="valgrind ..." scripts/valgrind-configs.sh [FDI]    (make valgrind sets VALGRIND,
#   its one list of memcheck options; TICKS in the environment)
set -uo pipefail
fdi=${1:-build/fdi}
ticks=${TICKS:-300}
if [ -z "${VALGRIND:-}" ]; then
  echo "valgrind-configs: VALGRIND (the memcheck command) not set; run make valgrind" >&2
  exit 2
fi
read -r -a vg <<< "$VALGRIND"
failed=0
run() { # a description, then the command; prints valgrind's report when it finds something
  local what=$1 out
  shift
  out=$("${vg[@]}" "$@" 2>&1 >/dev/null </dev/null)
  local rc=$?
  if [ $rc -ne 0 ]; then
    echo "!! $what (rc=$rc)"
    echo "$out" | head -60
    failed=1
  fi
}
n=0
while IFS= read -r cfg; do
  run "$cfg" "$fdi" sim -n "$ticks" "$cfg"
  n=$((n + 1))
done < <(find configs -name '*.cfg' ! -path 'configs/live/*' ! -path 'configs/io/*' | sort)
run "fdi mc configs/study/three_tank_parity.study" "$fdi" mc -j 1 -n 2 configs/study/three_tank_parity.study
echo "valgrind-configs: $n configs ($ticks scans each) and one study through fdi: $([ $failed = 0 ] && echo clean || echo FAILED)"
exit $failed
