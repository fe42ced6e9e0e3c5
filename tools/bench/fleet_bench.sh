#!/usr/bin/env bash
# The fleet benchmark: goal rate, episode outcomes (all arrived / deadlock / unsolved / collision),
# cost over the lower bound (the sum of shortest paths) over complete episodes and over all
# episodes (a drone that never arrives charged the step limit), cost over the exact optimum where
# CBS proves it, and time per plan / per step, for the search module (the improved rule,
# `--search-rule improved`, and the default fleet rule with its gridlock repair, `--search-rule
# fleet --gridlock-repair on`), the fleet planner (prioritised SIPP), bounded CBS (focal,
# --focal-weight 1.02) and exact CBS, on aoba43 and near-grid20 with 5/10/15/20 drones and on
# generated road maps (1,000 nodes, seed 3: 30/100/300 drones of the planner and the fleet rule;
# the hold-out road map seed 211, eval seed 11, on which the gridlock repair was not tuned: 100/300
# drones; 10,000 nodes: 1,000 drones). Every run is `skylane-eval ... --json --per-episode FILE`;
# the report (tools/bench/fleet_report.py) writes the fleet section of docs/BENCHMARKS.md.
#
#   EPISODES=10 tools/bench/fleet_bench.sh     # the published run (build/bin, a few minutes)
#   EPISODES=5 tools/bench/fleet_bench.sh      # shorter
#   BIN=... OUT=... DOC=... override the binaries, result folder and document.
#
# A run that exceeds its wall-clock cap (RUN_CAP seconds, default 120) is killed and reported as
# "did not finish". CBS runs alongside the planner (--compare-optimal with --solver-time-ms);
# bounded CBS gets the same limit in CPU time (--focal-time-ms).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
BIN=${BIN:-$ROOT/build/bin}
OUT=${OUT:-$ROOT/build/fleet-results}
DOC=${DOC:-$ROOT/docs/BENCHMARKS.md}
EPISODES=${EPISODES:-20}
RUN_CAP=${RUN_CAP:-120}
CBS_MS=${CBS_MS:-1000}
PLANNER_MS=${PLANNER_MS:-1000}
PY=/usr/bin/python3
mkdir -p "$OUT"
rm -f "$OUT"/*.json "$OUT"/*.jsonl "$OUT"/*.cmd
t_start=$(date +%s)

# run NAME ARGS...: one skylane-eval run, its summary in NAME.json, episodes in NAME.jsonl
run() {
  local name=$1
  shift
  local cmd=("$BIN/skylane-eval" "$@" --json -q --per-episode "$OUT/$name.jsonl")
  echo "${cmd[*]}" | sed "s|$ROOT/||g" >"$OUT/$name.cmd"
  echo "fleet_bench: $name" >&2
  local t0 t1
  t0=$(date +%s.%N)
  if timeout "$RUN_CAP" "${cmd[@]}" >"$OUT/$name.out" 2>"$OUT/$name.err"; then
    t1=$(date +%s.%N)
    tail -n 1 "$OUT/$name.out" >"$OUT/$name.json"
  else
    t1=$(date +%s.%N)
    echo "{\"did_not_finish\": true, \"cap_s\": $RUN_CAP}" >"$OUT/$name.json"
  fi
  echo "$t0 $t1" >"$OUT/$name.time"
}

for map in aoba43 near-grid20; do
  for n in 5 10 15 20; do
    run "$map-$n-search" --map "$map" --policy search --search-rule improved --drones "$n" \
      --episodes "$EPISODES" --seed 1
    run "$map-$n-fleet" --map "$map" --policy search --search-rule fleet --gridlock-repair on \
      --drones "$n" --episodes "$EPISODES" --seed 1
    run "$map-$n-planner" --map "$map" --policy planner --drones "$n" --episodes "$EPISODES" \
      --seed 1 --planner-ms "$PLANNER_MS" --compare-optimal --solver-time-ms "$CBS_MS"
    run "$map-$n-bounded" --map "$map" --policy bounded-cbs --drones "$n" --episodes "$EPISODES" \
      --seed 1 --focal-time-ms "$CBS_MS"
  done
done

"$BIN/skylane-map" generate --kind road --nodes 1000 --seed 3 -o "$OUT/road1000.json" >/dev/null
"$BIN/skylane-map" generate --kind road --nodes 10000 --seed 3 -o "$OUT/road10000.json" >/dev/null
road_episodes=$((EPISODES < 5 ? EPISODES : 5))
for n in 30 100 300; do
  run "road1000-$n-planner" --map "$OUT/road1000.json" --policy planner --drones "$n" \
    --episodes "$road_episodes" --seed 1 --planner-ms "$PLANNER_MS"
done
for n in 30 100 300; do
  run "road1000-$n-fleet" --map "$OUT/road1000.json" --policy search --search-rule fleet \
    --gridlock-repair on --drones "$n" --episodes "$road_episodes" --seed 1
done
# Hold-out road map: the gridlock repair was tuned on road seeds 111..113 and is held out on
# 211..213 with eval seed 11; seed 211 here.
"$BIN/skylane-map" generate --kind road --nodes 1000 --seed 211 -o "$OUT/road1000-seed211.json" >/dev/null
for n in 100 300; do
  run "road1000-seed211-$n-fleet" --map "$OUT/road1000-seed211.json" --policy search \
    --search-rule fleet --gridlock-repair on --drones "$n" --episodes "$road_episodes" --seed 11
  run "road1000-seed211-$n-planner" --map "$OUT/road1000-seed211.json" --policy planner \
    --drones "$n" --episodes "$road_episodes" --seed 11 --planner-ms "$PLANNER_MS"
done
# The improved rule simulates every drone for every decision: 30 drones only, fewer episodes.
run "road1000-30-search" --map "$OUT/road1000.json" --policy search --search-rule improved \
  --drones 30 --episodes 2 --seed 1
run "road10000-1000-planner" --map "$OUT/road10000.json" --policy planner --drones 1000 \
  --episodes 1 --seed 1 --planner-ms 0

t_end=$(date +%s)
echo "{\"wall_s\": $((t_end - t_start)), \"episodes\": $EPISODES, \"cbs_ms\": $CBS_MS, \"planner_ms\": $PLANNER_MS, \"run_cap_s\": $RUN_CAP, \"date\": \"$(date -u +%Y-%m-%dT%H:%MZ)\", \"cpu\": \"$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)\", \"cores\": $(nproc), \"load\": \"$(cut -d' ' -f1-3 /proc/loadavg)\"}" >"$OUT/run.json"
$PY "$ROOT/tools/bench/fleet_report.py" "$OUT" "$DOC"
