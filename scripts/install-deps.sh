#!/usr/bin/env bash
# Installs every Debian 12 package RealBrush needs, once. The one list of system dependencies.
set -euo pipefail
PACKAGES=(
  cmake ninja-build g++ pkg-config make git
  libopencv-dev libopencv-contrib-dev
  qt6-base-dev qt6-base-dev-tools
  libgphoto2-dev gphoto2 libv4l-dev v4l-utils
  libeigen3-dev libsqlite3-dev sqlite3 libssl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  nlohmann-json3-dev libcli11-dev libraw-dev libnanoflann-dev libtiff-dev libexif-dev libjpeg-dev libzip-dev
  xvfb xauth imagemagick xdotool
  clang-16 libclang-rt-16-dev  # make fuzz: libFuzzer, ASan, UBSan (clang 14 lacks C++20 binding captures)
)
missing=()
for p in "${PACKAGES[@]}"; do
  # No pipe into grep -q here: under pipefail its early exit can fail the pipeline.
  [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)" = "install ok installed" ] || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "[deps] all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "[deps] installing: ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
