#!/usr/bin/env bash
# Installs the Debian 12 packages skylane needs (idempotent). Run as root (or with sudo).
#   bash scripts/setup.sh            everything: build, tests, benchmarks, fuzzing, the Python package
#   bash scripts/setup.sh --minimal  only what a test-free build needs (-DSKYLANE_BUILD_TESTS=OFF
#                                    -DSKYLANE_BUILD_BENCHMARKS=OFF, the Python package included):
#                                    the container image's build stage (docker/Dockerfile)
set -euo pipefail
MINIMAL_PKGS=(build-essential cmake ninja-build pkg-config
      libboost-dev libprotobuf-dev protobuf-compiler nlohmann-json3-dev libeigen3-dev
      libcli11-dev libspdlog-dev zlib1g-dev python3-protobuf
      python3-dev pybind11-dev python3-pybind11 python3-numpy)
PKGS=(build-essential cmake ninja-build pkg-config
      libboost-dev libprotobuf-dev protobuf-compiler nlohmann-json3-dev libeigen3-dev
      libgtest-dev libgmock-dev libcli11-dev libspdlog-dev libbenchmark-dev
      zlib1g-dev python3-protobuf python3-matplotlib docker-compose
      chromium
      python3-dev pybind11-dev python3-pybind11 python3-numpy python3-torch libopenblas0-pthread
      python3-networkx
      clang-14 libclang-rt-14-dev  # these two: fuzz/run.sh (libFuzzer) only
      prometheus  # tests/service: a real Prometheus scrapes the server, promtool lints /metrics
      kubernetes-client python3-kubernetes  # these two: tests/k8s (kubectl kustomize, the models)
      python3-distributed)  # tests/dask: sweeps on a real local Dask scheduler and workers
case "${1:-}" in
  "") ;;
  --minimal) PKGS=("${MINIMAL_PKGS[@]}") ;;
  *) echo "setup: unknown option '$1' (usage: setup.sh [--minimal])" >&2; exit 2 ;;
esac
# The Node.js client's dependencies (client/js: protobufjs, pinned in package-lock.json), for the
# tests/js ctest: `npm ci` when npm is present and node_modules is missing or was installed from
# another lock file (the stamp holds the lock file's sha256). Not in --minimal. As the invoking
# user under sudo, so the checkout's node_modules is not root's.
if [ "${1:-}" != --minimal ]; then
  js_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/client/js"
  js_stamp="$js_dir/node_modules/.skylane-lock.sha256"
  js_lock="$(sha256sum "$js_dir/package-lock.json" | cut -d' ' -f1)"
  if ! command -v npm >/dev/null; then
    echo "setup: npm not found: tests/js (the Node.js client) needs Node.js >= 18 and npm" >&2
  elif [ "$(cat "$js_stamp" 2>/dev/null)" = "$js_lock" ]; then
    echo "setup: client/js/node_modules is current"
  else
    as_user=(); [ "$(id -u)" -eq 0 ] && [ -n "${SUDO_USER:-}" ] && as_user=(sudo -u "$SUDO_USER")
    "${as_user[@]}" npm ci --prefix "$js_dir" --no-audit --no-fund
    echo "$js_lock" | "${as_user[@]}" tee "$js_stamp" >/dev/null
  fi
fi
missing=()
for p in "${PKGS[@]}"; do
  # A kubectl from another package (e.g. the Google Cloud SDK's) owns /usr/bin/kubectl, and
  # kubernetes-client would fail on that file: the kubectl present is used instead.
  if [ "$p" = kubernetes-client ] && command -v kubectl >/dev/null; then continue; fi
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
