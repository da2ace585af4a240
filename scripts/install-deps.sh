#!/usr/bin/env bash
# Installs every Debian 12 package formsim needs to build, test and run.
# Idempotent: packages already present are skipped. Needs root (or sudo).
set -euo pipefail

PKGS=(
  build-essential cmake ninja-build git pkg-config clang-format
  libeigen3-dev libode-dev liboctomap-dev nlohmann-json3-dev libtclap-dev
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox jq libcairo2-dev libfontconfig-dev libgif-dev libpng-dev fonts-dejavu-core
  poppler-utils
  libmrpt-core-dev libmrpt-system-dev libmrpt-config-dev libmrpt-poses-dev
  libmrpt-math-dev libmrpt-random-dev libmrpt-serialization-dev libmrpt-io-dev
  libmrpt-obs-dev libmrpt-maps-dev libmrpt-nav-dev libmrpt-opengl-dev
  libmrpt-img-dev libmrpt-tclap-dev libmrpt-kinematics-dev libmrpt-slam-dev
  libmrpt-gui-dev libx11-dev xvfb xauth
  mrpt-apps mrpt-common
  libopenmpi-dev openmpi-bin
)

missing=()
for p in "${PKGS[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PKGS[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${#missing[@]} missing packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
