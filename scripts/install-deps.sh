#!/usr/bin/env bash
# Idempotent installation of everything PelletBPM needs to build and test on Debian 12.
# Fast (~1 s) when all packages are already present.
set -euo pipefail
pkgs=(build-essential cmake ninja-build ccache pkg-config
      libopenvdb-dev libinsighttoolkit5-dev libeigen3-dev libhdf5-dev libtbb-dev libgtest-dev
      libboost-iostreams-dev libblosc-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
      python3 python3-numpy python3-h5py  # the end-to-end tests read results files
      chromium)                           # Apps.report_screenshot renders porecompare's report headless
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#pkgs[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get -o DPkg::Lock::Timeout=600 -qq update
$SUDO apt-get -o DPkg::Lock::Timeout=600 -qq install -y --no-install-recommends "${missing[@]}"
