#!/bin/sh
# The viewer page in headless Chromium from a live ti-serve (tests/web/web_viewer.mjs); the
# screenshot is kept in OUT_DIR (the build's tests/web-viewer.png) for a look.
#   tests/web/web_viewer.sh SOURCE_ROOT TI_SERVE OUT_DIR
# Skipped (exit 77) without node, web/node_modules or Chromium, unless CI=true, where that is a
# failure (scripts/install-deps.sh installs them).
set -eu
root=${1:?usage: web_viewer.sh SOURCE_ROOT TI_SERVE OUT_DIR}
serve=${2:?} out=${3:?}
needs="node modules chromium" test_name=web_viewer
# shellcheck source=tests/web/need_web.sh
. "$root/tests/web/need_web.sh"
mkdir -p "$out"
# Chromium writes its profile under HOME; keep it out of the user's.
HOME=$(mktemp -d "${TMPDIR:-/tmp}/web-viewer.XXXXXX")
export HOME
trap 'rm -rf "$HOME"' EXIT INT TERM
exec node "$root/tests/web/web_viewer.mjs" "$serve" "$out"
