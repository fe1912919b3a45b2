#!/usr/bin/env bash
# Installs what is missing, configures the build directory (once) and builds everything.
# Usage: scripts/build.sh [BUILD_DIR]   (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-"$root/build"}

"$root/scripts/install-deps.sh"
if [ ! -f "$build/build.ninja" ]; then
  meson setup "$build" "$root" --werror
fi
ninja -C "$build"
