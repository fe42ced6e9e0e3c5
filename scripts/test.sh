#!/usr/bin/env bash
# Sets up, builds and runs the whole test suite (the README's second command; CI runs exactly this).
# --stress [N]: after the build, runs the suite N times (default 3) beside two CPU-burning
# processes (stress-ng when installed, else two shell loops), as on a busy shared machine; it
# stops at the first failing run.
set -euo pipefail
cd "$(dirname "$0")/.."
stress=0
if [ "${1:-}" = "--stress" ]; then stress=${2:-3}; fi
bash scripts/setup.sh
bash scripts/build.sh
cd build
if [ "$stress" -eq 0 ]; then
  ctest --output-on-failure -j "$(nproc)" --timeout 600
  exit
fi
if command -v stress-ng >/dev/null; then
  stress-ng --cpu 2 --timeout 0 --quiet & burners=($!)
else
  (while :; do :; done) & b1=$!
  (while :; do :; done) & b2=$!
  burners=($b1 $b2)
fi
trap 'kill "${burners[@]}" 2>/dev/null || true' EXIT
for run in $(seq 1 "$stress"); do
  echo "== stress run $run of $stress (two CPU burners beside the suite)"
  ctest --output-on-failure -j "$(nproc)" --timeout 600
done
echo "== the suite passed $stress time(s) in a row beside two CPU burners"
