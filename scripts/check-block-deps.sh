#!/usr/bin/env bash
# Blocks must port to a controller: they may include only C standard headers and the block API.
set -euo pipefail
cd "$(dirname "$0")/.."
allowed='^(math|stddef|stdint|stdbool|string|stdio|stdarg|float|limits|assert)\.h$'
status=0
for f in blocks/*.c blocks/*.h; do
  while read -r hdr; do
    # The block API and the headers of blocks/ itself are fine.
    [ "$hdr" = fdi/block.h ] && continue
    [ "$hdr" = fdi/alarms.h ] && continue # types and declarations only
    [ "$hdr" = fdi/rng.h ] && continue    # the generator the blocks implement (blocks/rng.c)
    [ "$hdr" = fdi/frm.h ] && continue    # the relational model blocks/frm.c implements
    [ "$hdr" = export.h ] && continue      # FDI_API, a macro (fdi/export.h)
    [ -f "blocks/$hdr" ] && continue
    if ! [[ "$hdr" =~ $allowed ]]; then
      echo "check-block-deps: $f includes <$hdr>: blocks may use the C standard library and libm only" >&2
      status=1
    fi
  done < <(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*[<"]\([^>"]*\)[>"].*/\1/p' "$f")
done
[ $status -eq 0 ] && echo "check-block-deps: blocks/ uses the C standard library and libm only"
exit $status
