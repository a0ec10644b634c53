#!/usr/bin/env bash
# The shared libraries export exactly what include/fdi/ declares with FDI_API: no back door (a
# symbol exported but not declared) and no promise broken (declared but exported by none).
# AddressSanitizer adds its own (__odr_asan.NAME for each exported object): they are not ours.
# Usage: scripts/check-exports.sh BUILD_DIR
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
declared=$(mktemp) exported=$(mktemp)
trap 'rm -f "$declared" "$exported"' EXIT
# The name a declaration declares: the identifier before its '(' or '[' (the first one).
sed -n 's/^FDI_API[^(\[]*[^A-Za-z0-9_(\[]\([A-Za-z_][A-Za-z0-9_]*\)[(\[;].*/\1/p' include/fdi/*.h |
  sort -u >"$declared"
for lib in libfdi libfdi-sim libfdi-lcm; do
  nm -D --defined-only "$build/$lib.so" | awk '$2 ~ /^[TDRB]$/ {print $3}'
done | grep -v -E '^(_init|_fini|_edata|_end|__bss_start|__odr_asan\..*|__asan_.*)$' | sort >"$exported"
status=0
# A declaration at file scope without FDI_API would be hidden: a host could not link it.
if bare=$(grep -n -E '^[A-Za-z_][A-Za-z0-9_ *]*[ *]fdi_[A-Za-z0-9_]+[(\[;]' include/fdi/*.h |
  grep -v -E ':(FDI_API|static|typedef|struct [A-Za-z_]+;|#)') && [ -n "$bare" ]; then
  echo "check-exports: declared without FDI_API:" >&2
  echo "$bare" >&2
  status=1
fi
if dups=$(uniq -d "$exported") && [ -n "$dups" ]; then
  echo "check-exports: exported by two libraries: $dups" >&2
  status=1
fi
sort -u -o "$exported" "$exported"
if extra=$(comm -13 "$declared" "$exported") && [ -n "$extra" ]; then
  echo "check-exports: exported but declared without FDI_API in include/fdi/:" $extra >&2
  status=1
fi
if missing=$(comm -23 "$declared" "$exported") && [ -n "$missing" ]; then
  echo "check-exports: declared FDI_API but exported by no library:" $missing >&2
  status=1
fi
[ $status -eq 0 ] && echo "check-exports: the libraries export the $(wc -l <"$declared") FDI_API declarations and nothing else"
exit $status
