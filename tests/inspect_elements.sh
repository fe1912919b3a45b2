#!/usr/bin/env bash
# Runs gst-inspect-1.0 on the teleimmersion plugin and on every element it registers; fails on
# any warning or critical, on a missing expected element, on missing metadata and on a property
# without a description. Usage: inspect_elements.sh EXPECTED_ELEMENT...
set -u
export G_DEBUG=fatal-warnings,fatal-criticals
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
problem() { echo "FAIL: $*"; fail=1; }

if ! gst-inspect-1.0 teleimmersion >"$tmp/plugin.out" 2>"$tmp/plugin.err"; then
  cat "$tmp/plugin.out" "$tmp/plugin.err"
  echo "FAIL: gst-inspect-1.0 teleimmersion failed (is GST_PLUGIN_PATH the build tree?)"
  exit 1
fi
[ -s "$tmp/plugin.err" ] && problem "gst-inspect-1.0 teleimmersion printed on stderr: $(cat "$tmp/plugin.err")"
grep -qiE 'warning|critical' "$tmp/plugin.out" && problem "warning in plugin output"

# Element lines look like "  tiplydec: PLY point cloud decoder"; typefinders contain a '/'.
elements=$(sed -nE 's/^  ([a-z0-9]+): .*/\1/p' "$tmp/plugin.out")
for want in "$@"; do
  grep -qx "$want" <<<"$elements" || problem "element '$want' is not registered"
done
[ -n "$elements" ] || problem "the plugin registers no element"

for e in $elements; do
  out="$tmp/$e.out" err="$tmp/$e.err"
  if ! gst-inspect-1.0 "$e" >"$out" 2>"$err"; then
    problem "gst-inspect-1.0 $e failed: $(cat "$err")"
    continue
  fi
  [ -s "$err" ] && problem "$e: stderr: $(cat "$err")"
  grep -qiE 'warning|critical' "$out" && problem "$e: warning in output"
  for field in "Long-name" "Klass" "Description" "Author"; do
    grep -qE "^  $field +[^ ]" "$out" || problem "$e: no $field"
  done
  # Every property line "  name : blurb" needs a real description.
  awk '/^Element Properties:/{p=1; next} /^[A-Z]/{p=0}
       p && /^  [a-z][a-z0-9-]* +: / {
         name = $1; sub(/^  [a-z][a-z0-9-]* +: /, ""); if (length($0) < 12) print "  " name }' \
    "$out" >"$tmp/$e.undoc"
  [ -s "$tmp/$e.undoc" ] && problem "$e: properties without a description:$(tr '\n' ' ' <"$tmp/$e.undoc")"
  echo "ok: $e"
done
exit $fail
