#!/bin/bash
# skylane-learner --rules drp -> weights -> skylane-drp score --policy dqn; and the refusals.
# Usage: check_score.sh BIN_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
BIN=$1
SRC=$2
WORK=$3
rm -rf "$WORK"
mkdir -p "$WORK"
fail() { echo "FAIL: $*"; exit 1; }

# The challenge's three map_3x3 problems with 2 drones (ids 1-3).
/usr/bin/python3 - "$SRC/maps/drp/problems.json" "$WORK/problems.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
keep = [x for x in p["instances"] if x["map"] == "map_3x3" and x["drones"] == 2]
assert len(keep) == 3, keep
json.dump({"instances": keep}, open(sys.argv[2], "w"))
PY

"$BIN/skylane-learner" --rules drp --local --map map_3x3 --drones 2 --rounds 2 \
  --episodes-per-round 300 --seed 1 --eval-episodes 50 --out "$WORK/drp" > "$WORK/drp.log" 2>&1 \
  || { cat "$WORK/drp.log"; fail "skylane-learner --rules drp"; }
[ -s "$WORK/drp/marl-sa.weights" ] || fail "no marl-sa.weights"
grep -q '"rules": "drp"' "$WORK/drp/summary.json" || fail "summary.json does not say rules drp"

# The deployed team on the three problems: every drone arrives, no collision.
"$BIN/skylane-drp" score --problems "$WORK/problems.json" --policy dqn \
  --weights "$WORK/drp/marl-sa.weights" --episodes 1 --json > "$WORK/score.json" \
  || fail "score --policy dqn"
/usr/bin/python3 - "$WORK/score.json" <<'PY' || exit 1
import json, sys
s = json.load(open(sys.argv[1]))
assert s["policy"] == "dqn", s["policy"]
probs = s["Score"]
assert len(probs) == 3, len(probs)
for p in probs:
    assert p["collision_episodes"] == 0, p
    assert p["goal_count"] == 1, p
    assert p["subtotal_cost"] < 200, p
print("score --policy dqn: final cost", s["final cost"], "lower bound", s["lower_bound"])
PY
# A folder: MAP-DRONESd.weights per problem.
mkdir -p "$WORK/team"
cp "$WORK/drp/marl-sa.weights" "$WORK/team/map_3x3-2d.weights"
"$BIN/skylane-drp" score --problems "$WORK/problems.json" --policy dqn --weights "$WORK/team" \
  --episodes 1 > "$WORK/score-dir.txt" || fail "score --weights DIR"
grep -q "final cost" "$WORK/score-dir.txt" || fail "no final cost"

# Weights trained under skylane's rules are refused, saying so.
"$BIN/skylane-learner" --local --map near-grid9 --drones 2 --rounds 1 --episodes-per-round 20 \
  --eval-episodes 0 --no-optimal --out "$WORK/skylane" > "$WORK/skylane.log" 2>&1 \
  || { cat "$WORK/skylane.log"; fail "skylane-learner"; }
if "$BIN/skylane-drp" score --problems "$WORK/problems.json" --policy dqn \
  --weights "$WORK/skylane/marl-sa.weights" --episodes 1 > "$WORK/refused.txt" 2>&1; then
  fail "score --policy dqn took weights trained under skylane rules"
fi
grep -q "trained under skylane rules" "$WORK/refused.txt" || { cat "$WORK/refused.txt"; fail "message"; }
# And skylane-eval refuses the DRP weights.
if "$BIN/skylane-eval" --map near-grid9 --policy dqn --weights "$WORK/drp/marl-sa.weights" \
  --drones 2 --episodes 1 > "$WORK/eval-refused.txt" 2>&1; then
  fail "skylane-eval took DRP weights"
fi
grep -q "trained under DRP rules" "$WORK/eval-refused.txt" || { cat "$WORK/eval-refused.txt"; fail "eval message"; }
echo "PASS"
