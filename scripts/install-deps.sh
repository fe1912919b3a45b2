#!/usr/bin/env bash
# Installs every Debian 12 package the project needs to build, test and
# benchmark. Installs only what is missing; uses sudo when not root.
# Safe to run repeatedly: when everything is present it does nothing.
set -euo pipefail

packages=(
  # build tools
  build-essential pkg-config meson ninja-build ccache clang-format
  # the fuzz targets (scripts/fuzz.sh): clang with libFuzzer and the sanitizers
  clang libclang-rt-14-dev
  # GStreamer: development files, tools and the plugin sets used by pipelines
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev
  gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-good
  gstreamer1.0-plugins-bad gstreamer1.0-plugins-ugly gstreamer1.0-libav
  # the main job's window on X11 (ximagesink)
  gstreamer1.0-x
  # libraries used by lib/
  libeigen3-dev libopencv-dev libpcl-dev zlib1g-dev libturbojpeg0-dev libpng-dev
  # SRTP and SRTCP on the site link (lib/secure)
  libsrtp2-dev
  # nearest-neighbour search (k-d tree) for the quality metrics
  libnanoflann-dev
  # IIDC (IEEE 1394) cameras: tidragonflysrc's bus check and trigger set-up
  libdc1394-dev
  # tests and benchmarks; Google Draco is a baseline of the codec benchmark
  libgtest-dev libgmock-dev libbenchmark-dev libdraco-dev
  # the site link's tests: what is on the wire
  tcpdump
  # ti-serve: many viewers over RTSP (gst-rtsp-server) and the browser viewer's page and
  # stream (libsoup's HTTP and WebSocket server)
  libgstrtspserver-1.0-dev libsoup-3.0-dev
  # the browser viewer's tests (headless Chromium, driven by playwright-core from npm) and the
  # page's libraries (three.js, fflate: npm, web/package.json)
  chromium
  # the Python example (docs/examples/receive.py): PyGObject, GStreamer's bindings and numpy
  python3-gi python3-gst-1.0 python3-numpy
  # the browser viewer's JavaScript decoder and its test (web/, tests/web)
  nodejs
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

sudo=()
if [ "$(id -u)" -ne 0 ]; then
  sudo=(sudo)
fi

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages are present"
else
  echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -q
  "${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The web page's packages (web/package-lock.json: three, fflate, playwright-core) from the npm
# registry; Debian's nodejs comes without npm, some node builds bring their own.
root=$(cd "$(dirname "$0")/.." && pwd)
if ! command -v npm >/dev/null 2>&1; then
  echo "install-deps: installing npm"
  export DEBIAN_FRONTEND=noninteractive
  "${sudo[@]}" apt-get update -q
  "${sudo[@]}" apt-get install -y -q --no-install-recommends npm
fi
if [ ! -f "$root/web/node_modules/.package-lock.json" ] ||
   [ "$root/web/package-lock.json" -nt "$root/web/node_modules/.package-lock.json" ]; then
  echo "install-deps: npm ci in web/"
  (cd "$root/web" && npm ci --no-audit --no-fund)
fi
