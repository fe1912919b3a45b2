# Sourced by the web tests (decoder_agrees.sh, web_viewer.sh) with $root set, what they need in
# $needs ("node", "modules" for web/node_modules, "chromium") and their name in $test_name: skips
# (exit 77) when something is missing, unless CI=true, where that is a failure
# (scripts/install-deps.sh installs them all).
missing=""
for need in $needs; do
  case "$need" in
    node) command -v node >/dev/null 2>&1 || missing="${missing:+$missing, }node" ;;
    modules) [ -d "$root/web/node_modules/fflate" ] && [ -d "$root/web/node_modules/playwright-core" ] ||
      missing="${missing:+$missing, }web/node_modules (npm ci in web/)" ;;
    chromium) [ -x "${TI_CHROMIUM:-/usr/bin/chromium}" ] || missing="${missing:+$missing, }chromium" ;;
  esac
done
if [ -n "$missing" ]; then
  if [ "${CI:-}" = "true" ]; then
    echo "$test_name: FAIL: $missing missing (CI=true: not skipped)" >&2
    exit 1
  fi
  echo "$test_name: SKIP: $missing missing" >&2
  exit 77
fi
