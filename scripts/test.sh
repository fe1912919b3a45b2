#!/usr/bin/env bash
# The README's second command: set up everything, build, and run the whole test suite
# (unit, element, pipeline and lint tests), then build the fuzz targets with clang and run each
# once over its seeds (scripts/fuzz.sh seeds). .ci/run calls exactly this.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build"

"$root/scripts/build.sh" "$build"
meson test -C "$build" --print-errorlogs --num-processes "$(nproc)" "$@"
"$root/scripts/fuzz.sh" seeds
