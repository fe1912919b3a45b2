#!/bin/sh
# The sender scripts end by themselves, with and without a receiver listening
# (scripts/ending-times.sh, one run of each case): pipelines/site-sender.sh alone and to
# pipelines/site-receiver.sh, pipelines/cluster-sender.sh to a TCP receiver, and without one (it
# must fail at once). The bound is generous, 30 s after the last frame, so that a slow machine
# passes; the script measures the real figure (about 2 to 4 s, docs/reliability.md).
set -eu
root=$1
"$root/scripts/ending-times.sh" --runs 1 --frames 45 --limit 30 --port 24700
