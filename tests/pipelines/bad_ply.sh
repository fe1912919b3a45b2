#!/usr/bin/env bash
# Malformed PLY input through gst-launch-1.0: every case must end with gst-launch's error exit
# (1) and a message naming the problem; never a crash (134, 139), a hang (124) or success.
set -u
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

header='ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n'
printf "${header}0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n" >"$tmp/good.ply"

# Binary copy of the good file, made by the elements under test.
timeout 60 gst-launch-1.0 -q multifilesrc location="$tmp/good.ply" stop-index=0 caps=application/x-ply ! \
  tiplydec ! tiplyenc format=binary-little-endian ! multifilesink location="$tmp/good-bin.ply" || {
  echo "FAIL: could not make the binary reference file"; exit 1; }

head -c -5 "$tmp/good-bin.ply" >"$tmp/truncated-bin.ply"
printf "${header}0 0 0 255 0 0\n1 0 0 0 2" >"$tmp/truncated-ascii.ply"
head -c 60 "$tmp/good.ply" >"$tmp/truncated-header.ply"
sed 's/element vertex 3/element vertex 4000000000/' "$tmp/good-bin.ply" >"$tmp/absurd-count.ply"
sed 's/element vertex 3/element vertex 2/' "$tmp/good-bin.ply" >"$tmp/short-count.ply"
sed 's/property float z/property float w/' "$tmp/good.ply" >"$tmp/no-z.ply"
printf 'GIF89a not a ply at all' >"$tmp/garbage.ply"
printf "${header}0 0 0 255 0 0\n1 0 0 0 999 0\n0 1 0 0 0 255\n" >"$tmp/bad-value.ply"

# gst-launch-1.0 (1.22 and later) can hang after printing an error that arrives before its main
# loop starts: its bus sync handler calls g_main_loop_quit() before g_main_loop_run(), and the
# quit is lost. That is a race in the tool, not in the element (which has posted its error), and
# it shows up only on a loaded machine, so a hang *after* the expected message is retried.
check() {  # name expected-substring gst-launch-args...
  local name=$1 want=$2
  shift 2
  local rc attempt
  for attempt in 1 2 3 4 5; do
    timeout 15 gst-launch-1.0 "$@" >"$tmp/$name.log" 2>&1
    rc=$?
    if [ "$rc" -eq 124 ] && grep -qF -- "$want" "$tmp/$name.log"; then
      echo "note: $name: gst-launch-1.0 hung after the error message (attempt $attempt); retrying"
      continue
    fi
    break
  done
  if [ "$rc" -ne 1 ]; then
    echo "FAIL: $name: exit code $rc (want 1)"; sed 's/^/    /' "$tmp/$name.log"; fail=1
  elif ! grep -qF -- "$want" "$tmp/$name.log"; then
    echo "FAIL: $name: no '$want' in the output"; sed 's/^/    /' "$tmp/$name.log"; fail=1
  else
    echo "ok: $name: $(grep -m1 -F -- "$want" "$tmp/$name.log" | sed 's/^ERROR: from element .*tiplydec[0-9]*: //')"
  fi
}

files() { echo multifilesrc location="$tmp/$1" stop-index=0 caps=application/x-ply; }

# shellcheck disable=SC2046
{
check truncated-bin "truncated: the header declares 'element vertex 3'" $(files truncated-bin.ply) ! tiplydec ! fakesink
check truncated-ascii "truncated" $(files truncated-ascii.ply) ! tiplydec ! fakesink
check truncated-header "truncated: the file ends inside the PLY header" $(files truncated-header.ply) ! tiplydec ! fakesink
check absurd-count "declares 'element vertex 4000000000'" $(files absurd-count.ply) ! tiplydec ! fakesink
check short-count "bytes follow the data the header declares" $(files short-count.ply) ! tiplydec ! fakesink
check no-z "lacks a scalar 'z' property" $(files no-z.ply) ! tiplydec ! fakesink
check garbage "not a PLY file" $(files garbage.ply) ! tiplydec ! fakesink
check bad-value "property 'green': bad value '999'" $(files bad-value.ply) ! tiplydec ! fakesink
check stream-truncated "truncated" filesrc location="$tmp/truncated-bin.ply" ! tiplydec ! fakesink
}

# The good files still decode, so the failures above are about the input.
for f in good.ply good-bin.ply; do
  if ! timeout 60 gst-launch-1.0 -q multifilesrc location="$tmp/$f" stop-index=0 caps=application/x-ply ! \
      tiplydec ! fakesink >"$tmp/$f.log" 2>&1; then
    echo "FAIL: $f did not decode"; cat "$tmp/$f.log"; fail=1
  fi
done
exit $fail
