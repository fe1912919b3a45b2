# Sourced by the tests that run ti-serve (tests/pipelines/serve_viewers.sh,
# tests/docs/receive_example.sh): a work directory $out removed at the end with every process in
# $pids killed, fail, and waits on ti-serve's log.
out=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$out"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }
# Waits for ti-serve's "serving" line in its log $1 (its servers listen; up to 30 s).
wait_serving() {
  for _ in $(seq 300); do
    grep -q '^ti-serve: serving' "$1" 2>/dev/null && return 0
    sleep 0.1
  done
  cat "$1"
  fail "ti-serve did not start"
}
# Records $2 frames of the studio's twelve clusters (true depth), fused and coded with tiskelenc
# options $3, into the recording $1 (gdppay, as ti-serve --replay reads it).
record_studio() {
  local src="" i
  for i in $(seq 0 11); do src="$src tistudiosrc cluster=$i output=rgbd num-buffers=$2 ! queue ! f.sink_$i"; done
  # shellcheck disable=SC2086 # the options and sources split into words
  timeout 120 gst-launch-1.0 -q tifuse name=f ! tiskelenc $3 ! gdppay ! filesink location="$1" $src ||
    fail "recording $1"
}
