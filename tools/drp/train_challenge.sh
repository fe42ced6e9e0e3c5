#!/bin/bash
# MARL-SA under DRP rules on the DRP challenge: trains one network per map x drone count of the
# 30 problems (skylane-learner --rules drp), then scores the deployed team greedily on them
# (skylane-drp score --policy dqn --weights DIR). docs/DRP.md, "MARL-SA under DRP rules".
#
#   bash tools/drp/train_challenge.sh [OUT]     (default OUT: results/drp-marl-sa)
#
# Environment: BIN (build/bin), ROUNDS (3), EPISODES (episodes per round, 10000), SEED (1),
# EVAL (held-back tasks per run, 200), PAIRS ("map_3x3:2 map_3x3:3 ..."), EXTRA (more learner
# flags). Each run is niced (nice -n 10).
set -euo pipefail
cd "$(dirname "$0")/../.."
BIN=${BIN:-build/bin}
OUT=${1:-results/drp-marl-sa}
ROUNDS=${ROUNDS:-3}
EPISODES=${EPISODES:-10000}
SEED=${SEED:-1}
EVAL=${EVAL:-200}
PAIRS=${PAIRS:-"map_3x3:2 map_3x3:3 map_3x3:4 map_aoba01:4 map_aoba01:6 map_aoba01:8 map_shibuya:8 map_shibuya:10 map_shibuya:12"}
mkdir -p "$OUT/weights"
for pair in $PAIRS; do
  map=${pair%%:*}
  drones=${pair##*:}
  run="$OUT/$map-${drones}d"
  echo "== $map, $drones drones: $ROUNDS rounds x $EPISODES episodes -> $run"
  start=$(date +%s)
  # shellcheck disable=SC2086
  nice -n 10 "$BIN/skylane-learner" --rules drp --local --map "$map" --drones "$drones" \
    --rounds "$ROUNDS" --episodes-per-round "$EPISODES" --seed "$SEED" --eval-episodes "$EVAL" \
    --out "$run" ${EXTRA:-} > "$run.log" 2>&1 || { tail -5 "$run.log"; exit 1; }
  grep "greedy team" "$run.log" | sed 's/^.*\] //' || true
  echo "   $(( $(date +%s) - start )) s"
  cp "$run/marl-sa.weights" "$OUT/weights/$map-${drones}d.weights"
done
echo "== the challenge's 30 problems, the deployed team greedy (one episode each: it is deterministic)"
"$BIN/skylane-drp" score --policy dqn --weights "$OUT/weights" --episodes 1 | tee "$OUT/score.txt"
"$BIN/skylane-drp" score --policy dqn --weights "$OUT/weights" --episodes 1 --json > "$OUT/score.json"
