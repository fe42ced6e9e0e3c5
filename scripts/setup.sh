#!/usr/bin/env bash
# Installs the Debian 12 packages skylane needs (idempotent). Run as root (or with sudo).
set -euo pipefail
PKGS=(build-essential cmake ninja-build pkg-config
      libboost-dev libprotobuf-dev protobuf-compiler nlohmann-json3-dev libeigen3-dev
      libgtest-dev libgmock-dev libcli11-dev libspdlog-dev libbenchmark-dev
      zlib1g-dev python3-protobuf python3-matplotlib docker-compose
      chromium
      python3-dev pybind11-dev python3-pybind11 python3-numpy python3-torch libopenblas0-pthread
      python3-networkx
      clang-14 libclang-rt-14-dev)  # the last two: fuzz/run.sh (libFuzzer) only
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PKGS[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
