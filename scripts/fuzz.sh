#!/usr/bin/env bash
# The libFuzzer targets of tests/fuzz (docs/reliability.md, "Fuzzing"): configures a clang build
# with AddressSanitizer and UndefinedBehaviorSanitizer (once), builds only the targets and what
# they link, and runs them.
#
# Usage: scripts/fuzz.sh build             configure and build the targets
#        scripts/fuzz.sh seeds             build, then run every target once over its seeds
#                                          (what scripts/test.sh does: a crash on a seed fails)
#        scripts/fuzz.sh run TARGET [ARGS] build, then fuzz TARGET with its seeds and dictionary,
#                                          new inputs kept in build-fuzz/corpus/TARGET; ARGS go
#                                          to libFuzzer (e.g. -runs=10000000 or -max_total_time=600)
# Environment: FUZZ_BUILD (default: build-fuzz).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${FUZZ_BUILD:-"$root/build-fuzz"}
targets=(fuzz_ply fuzz_cloud_layout fuzz_bvh fuzz_documents fuzz_calibration fuzz_rgbd_rlez
  fuzz_rgbd_stream fuzz_skel fuzz_skel_rtp fuzz_guard fuzz_srtp)
# UBSan stops the run at its first report, as ASan does.
sanitize="-fsanitize=address,undefined -fno-sanitize-recover=all"
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}

configure() {
  if [ ! -f "$build/build.ninja" ]; then
    # Meson takes CC and CXX as they are: ccache must be named.
    local ccache=""
    if command -v ccache >/dev/null; then
      ccache="ccache "
    fi
    CC="${ccache}clang" CXX="${ccache}clang++" CFLAGS="-fsanitize=fuzzer-no-link $sanitize" \
      CXXFLAGS="-fsanitize=fuzzer-no-link $sanitize" LDFLAGS="$sanitize" \
      meson setup "$build" "$root" --werror -Dfuzzing=true -Dtests=disabled \
      -Dbenchmarks=disabled >/dev/null
  fi
  ninja -C "$build" "${targets[@]/#/tests/fuzz/}"
}

# The libFuzzer arguments of a target: its dictionary, when it has one.
dict_args() {
  local dict="$root/tests/fuzz/$1.dict"
  if [ -f "$dict" ]; then
    echo "-dict=$dict"
  fi
}

case ${1:-} in
  build)
    configure
    ;;
  seeds)
    configure
    for t in "${targets[@]}"; do
      # -runs=0: each seed once, no mutation; the last line has the coverage of the seeds.
      # shellcheck disable=SC2046 # no dictionary gives no argument
      if ! out=$("$build/tests/fuzz/$t" -runs=0 $(dict_args "$t") -artifact_prefix="$build/$t-" \
        "$root/tests/fuzz/corpus/$t" 2>&1); then
        echo "$out"
        echo "fuzz.sh: $t failed on its seeds" >&2
        exit 1
      fi
      seeds=$(find "$root/tests/fuzz/corpus/$t" -type f | wc -l)
      echo "$t: $(echo "$out" | grep -o 'cov: [0-9]*' | tail -1) over $seeds seeds"
    done
    ;;
  run)
    t=${2:?usage: scripts/fuzz.sh run TARGET [ARGS]}
    shift 2
    configure
    mkdir -p "$build/corpus/$t"
    # A finding is written to build-fuzz/TARGET-crash-* (or -leak-, -timeout-, -oom-).
    # shellcheck disable=SC2046
    exec nice -n 15 "$build/tests/fuzz/$t" $(dict_args "$t") -artifact_prefix="$build/$t-" "$@" \
      "$build/corpus/$t" \
      "$root/tests/fuzz/corpus/$t"
    ;;
  *)
    sed -n 2,12p "$0"
    exit 2
    ;;
esac
