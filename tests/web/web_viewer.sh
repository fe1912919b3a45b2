#!/bin/sh
# The viewer page in headless Chromium from a live ti-serve (tests/web/web_viewer.mjs); the
# screenshot is kept in OUT_DIR (the build's tests/web-viewer.png) for a look.
#   tests/web/web_viewer.sh SOURCE_ROOT TI_SERVE OUT_DIR
# Skipped (exit 77) without node, web/node_modules or Chromium, unless CI=true, where that is a
# failure (scripts/install-deps.sh installs them).
set -eu
root=${1:?usage: web_viewer.sh SOURCE_ROOT TI_SERVE OUT_DIR}
serve=${2:?} out=${3:?}
missing=""
command -v node >/dev/null 2>&1 || missing="node"
[ -d "$root/web/node_modules/playwright-core" ] || missing="${missing:+$missing, }web/node_modules (npm ci in web/)"
[ -x "${TI_CHROMIUM:-/usr/bin/chromium}" ] || missing="${missing:+$missing, }chromium"
if [ -n "$missing" ]; then
  if [ "${CI:-}" = "true" ]; then
    echo "web_viewer: FAIL: $missing missing (CI=true: not skipped)" >&2
    exit 1
  fi
  echo "web_viewer: SKIP: $missing missing" >&2
  exit 77
fi
mkdir -p "$out"
# Chromium writes its profile under HOME; keep it out of the user's.
HOME=$(mktemp -d "${TMPDIR:-/tmp}/web-viewer.XXXXXX")
export HOME
trap 'rm -rf "$HOME"' EXIT INT TERM
exec node "$root/tests/web/web_viewer.mjs" "$serve" "$out"
