#!/usr/bin/env bash
# Lifelong delivery benchmark: the search module's rules and the windowed planner flown lifelong on
# aoba43 and a generated 1,000-node road map at several order rates, against the free-flow ceiling
# (the same orders with collisions off, every drone on its shortest path). Prints a markdown table
# (docs/LIFELONG.md holds its output).
# Usage: [RULES="improved fleet fleet+make-way windowed"] [ROAD_RATES="50 100 200 300 400"]
#        tools/bench/lifelong_table.sh [BUILD_DIR] [HORIZON]
# Rules: improved / fleet = --policy search --search-rule R; fleet+make-way = the fleet rule with
# idle drones pushed out of the way (--make-way on); windowed = --policy windowed (its defaults:
# --window 60 --replan 10 --step-budget-ms 500; extra flags in WINDOWED_FLAGS).
# Runs under nice -n 10. Needs /usr/bin/python3 (standard library only) to read the JSON summaries.
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD=${1:-build}
HORIZON=${2:-10000}
EVAL="$BUILD/bin/skylane-eval"
MAPGEN="$BUILD/bin/skylane-map"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$MAPGEN" generate --kind road --nodes 1000 --seed 81 -o "$work/road1k-s81.json" >/dev/null
echo "| map | drones | orders / 1,000 steps | rule | deliveries / 1,000 steps | ceiling | share of ceiling | mean service (steps) | p95 service | collisions | longest stuck (steps) | idle | plan CPU ms / step (mean, p99, max) | steps not on a fresh plan (last plan, fleet rule) |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
run() {  # map label drones rate rule
  local flags
  case "$5" in
    improved | fleet) flags="--policy search --search-rule $5" ;;
    fleet+make-way) flags="--policy search --search-rule fleet --make-way on" ;;
    windowed) flags="--policy windowed ${WINDOWED_FLAGS:-}" ;;
    *) echo "unknown rule $5" >&2; exit 2 ;;
  esac
  # shellcheck disable=SC2086
  nice -n 10 "$EVAL" --map "$1" --mode lifelong --drones "$3" --horizon "$HORIZON" \
    --order-rate "$4" --episodes 1 --seed 1 --ceiling $flags --json -q | tail -1 |
    /usr/bin/python3 -c "
import json, sys
d = json.load(sys.stdin); c = d['ceiling']; w = d.get('windowed')
fallback = '%d, %d' % (w['steps_on_last_plan'], w['steps_on_fleet_rule']) if w else '-'
print('| $2 | $3 | $4 | $5 | %.1f | %.1f | %.2f | %.0f | %.0f | %d | %d | %.2f | %.3f, %.3f, %.2f | %s |' % (
    d['deliveries_per_1000_steps'], c['deliveries_per_1000_steps'], d['deliveries_over_ceiling'],
    d['mean_service_steps'], d['p95_service_steps'], d['collisions'], d['longest_stuck_steps'],
    d['idle_fraction'], d['plan_cpu_ms_mean'], d['plan_cpu_ms_p99'], d['plan_cpu_ms_max'],
    fallback))"
}
# The improved rule (the search default) only on aoba43: at 100 drones it simulates every drone
# in priority order for each decision, minutes per row here, and it gridlocks on aoba43 already.
for rule in ${RULES:-improved fleet fleet+make-way windowed}; do
  for rate in 20 50 100; do run aoba43 aoba43 10 $rate $rule; done
  for rate in 50 100 200; do run aoba43 aoba43 20 $rate $rule; done
  [ "$rule" = improved ] && continue
  for rate in ${ROAD_RATES:-50 100 200 300 400}; do
    run "$work/road1k-s81.json" "road 1,000 (seed 81)" 100 $rate $rule
  done
done
