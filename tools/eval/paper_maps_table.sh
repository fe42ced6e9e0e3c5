#!/usr/bin/env bash
# Measures the search module and the optimal solver on the four paper maps with skylane-eval and
# prints a markdown table (docs/SEARCH.md and docs/results/search-module.md hold its output).
#   usage: tools/eval/paper_maps_table.sh [BIN_DIR] [EPISODES] [SEED] [DRONES]
#   e.g.   tools/eval/paper_maps_table.sh build/bin 1000 1 3
# Uses /usr/bin/python3 (the Debian one) only to read the JSON lines.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
bin="${1:-$root/build/bin}"
episodes="${2:-1000}"
seed="${3:-1}"
drones="${4:-3}"
eval_bin="$bin/skylane-eval"
[[ -x "$eval_bin" ]] || { echo "error: $eval_bin not found (build the skylane-eval target)" >&2; exit 1; }
py=/usr/bin/python3
[[ -x "$py" ]] || py=python3

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
for map in near-grid9 aoba18 near-grid20 aoba43; do
  echo "measuring $map ..." >&2
  "$eval_bin" --map "$root/maps/$map.json" --policy search --search-rule improved --drones "$drones" \
    --episodes "$episodes" --seed "$seed" --compare-optimal --json -q | tail -n 1 > "$tmp/$map.search.json"
  "$eval_bin" --map "$root/maps/$map.json" --policy search --search-rule paper --drones "$drones" \
    --episodes "$episodes" --seed "$seed" --json -q | tail -n 1 > "$tmp/$map.paper.json"
done

"$py" - "$tmp" "$episodes" "$seed" "$drones" <<'PY'
import json, sys
tmp, episodes, seed, drones = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4]
print(f"{drones} drones, {episodes} seeded episodes per map (seed {seed}), vanish at goal, "
      f"collisions end the episode.\n")
print("| map | search goal rate | deadlocks | collisions | search mean cost | optimal mean cost "
      "| cost ratio | optimal solved | optimal median ms | optimal p95 ms | optimal max ms "
      "| optimal max CPU ms "
      "| paper-rule goal rate | paper-rule collisions |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for m in ["near-grid9", "aoba18", "near-grid20", "aoba43"]:
    s = json.load(open(f"{tmp}/{m}.search.json"))
    p = json.load(open(f"{tmp}/{m}.paper.json"))
    print(f"| {m} | {100*s['goal_rate']:.2f}% | {100*s['deadlock_rate']:.1f}% "
          f"| {100*s['collision_rate']:.1f}% | {s['mean_team_cost']:.1f} "
          f"| {s['mean_optimal_cost']:.1f} | {s['cost_ratio']:.3f} "
          f"| {s['optimal_solved']}/{s['episodes']} | {s['optimal_median_ms']:.3f} "
          f"| {s['optimal_p95_ms']:.2f} | {s['optimal_max_ms']:.1f} "
          f"| {s['optimal_max_cpu_ms']:.1f} "
          f"| {100*p['goal_rate']:.1f}% | {100*p['collision_rate']:.1f}% |")
PY
