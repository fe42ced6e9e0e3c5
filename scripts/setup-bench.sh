#!/usr/bin/env bash
# Installs the extra Debian 12 packages that only the benchmarks (tools/bench/) need:
# python3-torch (the PyTorch side of the DQN comparison, run with /usr/bin/python3) and an
# optimised BLAS. With Debian's default reference BLAS, torch is ~9x slower on these GEMMs, so a
# comparison against it proves nothing: we install OpenBLAS (pthread flavour) and make it the
# libblas.so.3 / liblapack.so.3 alternative that torch loads. Idempotent. Run as root (or sudo).
# Note: torch.set_num_threads does not reach this BLAS; tools/bench/dqn_torch.py pins
# OPENBLAS_NUM_THREADS itself so that both sides of the comparison use the same thread count.
set -euo pipefail
PKGS=(python3-torch libopenblas0-pthread libbenchmark-dev)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup-bench: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup-bench: all ${#PKGS[@]} packages present"
fi

# Point the BLAS/LAPACK alternatives at OpenBLAS (pthread), whatever else is installed.
arch_dir=/usr/lib/x86_64-linux-gnu
[ -d "$arch_dir" ] || arch_dir=$(dirname "$(readlink -f /usr/lib/*/libblas.so.3 | head -n1)")/..
triplet=$(basename "$arch_dir")
for lib in blas lapack; do
  alt="lib${lib}.so.3-${triplet}"
  target="${arch_dir}/openblas-pthread/lib${lib}.so.3"
  if [ -e "$target" ] && update-alternatives --list "$alt" 2>/dev/null | grep -qx "$target"; then
    $SUDO update-alternatives --set "$alt" "$target" >/dev/null
  fi
done

# Verify which BLAS torch actually loads (it links libblas.so.3 through the alternative).
/usr/bin/python3 - <<'PY'
import re, torch
torch.zeros(64, 64) @ torch.zeros(64, 64)  # make sure the BLAS is loaded
libs = sorted({m.group(0) for line in open("/proc/self/maps")
               for m in [re.search(r"/\S*(blas|lapack)\S*", line)] if m})
print("setup-bench: torch", torch.__version__, "threads", torch.get_num_threads())
for lib in libs:
    print("setup-bench: loaded", lib)
if not any("openblas" in lib for lib in libs):
    raise SystemExit("setup-bench: torch does not load OpenBLAS; see update-alternatives --display libblas.so.3-*")
PY
