#!/usr/bin/env bash
# The documented stand-alone reader (docs/examples/read_cloud.py) reads what tiplydec emits:
# proof that docs/media-types.md describes the real application/x-ti-cloud layout.
# Usage: doc_reader.sh SOURCE_ROOT
set -u
root=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar cluster\nend_header\n0.25 1.5 -2 10 20 30 0\n-1 0 0.125 40 50 60 3\n2 3 4 70 80 90 3\n0 -0.5 1 0 0 0 11\n' >"$tmp/in.ply"
gst-launch-1.0 -q multifilesrc location="$tmp/in.ply" stop-index=0 caps=application/x-ply ! tiplydec ! \
  multifilesink location="$tmp/cloud%05d.bin" || { echo "FAIL: pipeline"; exit 1; }
got=$(python3 "$root/docs/examples/read_cloud.py" "$tmp/cloud00000.bin") || { echo "FAIL: reader: $got"; exit 1; }
want="$tmp/cloud00000.bin: 4 points, first (0.25, 1.5, -2) rgb (10, 20, 30), x [-1.000, 2.000] y [-0.500, 3.000] z [-2.000, 4.000], mean rgb (30.0, 37.5, 45.0), clusters 3"
if [ "$got" != "$want" ]; then
  printf 'FAIL:\n  got:  %s\n  want: %s\n' "$got" "$want"
  exit 1
fi
# A cut buffer is refused.
head -c 70 "$tmp/cloud00000.bin" >"$tmp/cut.bin"
if python3 "$root/docs/examples/read_cloud.py" "$tmp/cut.bin" >/dev/null; then
  echo "FAIL: the reader accepted a cut buffer"; exit 1
fi
echo "ok: $got"
