#!/usr/bin/env bash
# The README's first command: set up everything, build, and run the main job on the embedded
# default input (the synthetic studio): two sites, two processes, over RTP on 127.0.0.1. Extra
# arguments go to ti-demo (--frames N, --width W, --truth, --loss F, --latency MS, --no-window,
# --motion FILE.bvh, --body DIR, --seed S, --out DIR).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="$root/build"

"$root/scripts/build.sh" "$build"
# Use the plugin from the build tree, with a registry of its own.
export GST_PLUGIN_PATH="$build/plugins"
export GST_REGISTRY="$build/registry.bin"
exec "$build/pipelines/ti-demo" --out "$build/demo-output" "$@"
