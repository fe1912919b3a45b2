# Sourced by the distributed-capture tests (tests/pipelines/distributed.sh,
# tests/faults/sender_restart.sh): the fusion receiver and the 12 cluster senders on 127.0.0.1,
# each in a session of its own (setsid), so that cleanup can kill a gst-launch-1.0 child along
# with its script. Needs root, out, base (the run's port range), frames and groups (the process
# groups to kill) set, and optionally link (options of both scripts, e.g. --passphrase-file FILE
# for SRT); kills those groups and removes $out on exit; defines:
#   listens C          whether the receiver listens on cluster C's port (/proc/net/tcp: state 0A;
#                      with SRT, whether its UDP port is bound: /proc/net/udp)
#   start_receiver     the receiver, writing clouds to $out/dist; waits until it listens on every
#                      port (30 s at most); sets receiver
#   start_senders V    the 12 senders, cluster V endless (100000 frames), the others $frames
#                      frames; sets endless to V's pid
#   fuse_reference     the same 12 sources fused in one process, into $out/ref (to compare with)
#   clouds             how many clouds the receiver has written
#   wait_clouds N      waits (120 s at most) until it has written N; fails the test otherwise

cleanup() {
  for g in $groups; do kill -9 "-$g" 2>/dev/null || true; done
  [ -n "${KEEP_OUT:-}" ] || rm -rf "$out"
}
trap cleanup EXIT
trap 'exit 1' INT TERM HUP

listens() {
  hex=$(printf '%04X' $((base + $1)))
  case ${link:-} in
    *--passphrase-file*) grep -q ":$hex 00000000:0000 07" /proc/net/udp ;;
    *) grep -q ":$hex 00000000:0000 0A" /proc/net/tcp ;;
  esac
}

start_receiver() {
  # shellcheck disable=SC2086  # $link is a list of words
  setsid "$root/pipelines/fusion-receiver.sh" --base-port "$base" --out "$out/dist" ${link:-} \
    >"$out/receiver.log" 2>&1 &
  receiver=$!
  groups="$groups $receiver"
  i=0
  until listening_all; do
    i=$((i + 1))
    [ "$i" -lt 300 ] || { echo "the receiver does not listen on ports $base.."; cat "$out/receiver.log"; exit 1; }
    sleep 0.1
  done
}

listening_all() {
  for c in $(seq 0 11); do listens "$c" || return 1; done
}

start_senders() {
  for c in $(seq 0 11); do
    if [ "$c" -eq "$1" ]; then
      # shellcheck disable=SC2086
      setsid "$root/pipelines/cluster-sender.sh" "$c" --truth --frames 100000 \
        --base-port "$base" ${link:-} >"$out/sender-$c.log" 2>&1 &
      endless=$!
    else
      # shellcheck disable=SC2086
      setsid "$root/pipelines/cluster-sender.sh" "$c" --truth --frames "$frames" --base-port "$base" \
        ${link:-} >"$out/sender-$c.log" 2>&1 &
    fi
    groups="$groups $!"
  done
}

fuse_reference() {
  ref="tifuse name=f ! tiplyenc ! multifilesink location=$out/ref/cloud-%05d.ply"
  for c in $(seq 0 11); do
    ref="$ref tistudiosrc cluster=$c output=rgbd empty-frames=10 num-buffers=$((frames + 10)) ! queue ! f.sink_$c"
  done
  mkdir -p "$out/ref"
  # shellcheck disable=SC2086
  gst-launch-1.0 -q $ref
}

clouds() { ls "$out/dist" 2>/dev/null | wc -l; }
wait_clouds() {
  i=0
  while [ "$(clouds)" -lt "$1" ]; do
    i=$((i + 1))
    [ "$i" -lt 1200 ] || { echo "the receiver wrote $(clouds) clouds, not $1"; cat "$out/receiver.log"; exit 1; }
    sleep 0.1
  done
}
