#!/usr/bin/env bash
# Installs every Debian 12 package umbrella-fab needs to build, test and run. Idempotent:
# packages already present are skipped, so a second run does nothing.
set -euo pipefail
PACKAGES=(
  g++ cmake ninja-build ccache pkg-config git
  libeigen3-dev libsuitesparse-dev libspectra-dev
  libcgal-dev libgmp-dev libmpfr-dev libboost-dev
  libocct-data-exchange-dev libocct-modeling-algorithms-dev libocct-foundation-dev
  libassimp-dev libnlopt-cxx-dev libnest2d-dev libpolyclipping-dev libdxflib-dev lib3mf-dev
  libtbb-dev libgtest-dev libgmock-dev libbenchmark-dev libcli11-dev nlohmann-json3-dev libspdlog-dev zlib1g-dev
  chromium fonts-dejavu-core libjs-three
  python3-dev pybind11-dev python3-numpy python3-pytest
  jq unzip  # scripts/sample-fingerprint.sh (issue 23: outputs identical before and after a change)
)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
