#!/bin/bash
# A networked MARL-SA run over loopback: skylane-server + two skylane-drone processes + the
# learner. Passes when both drones accept the learner's frozen network (policy version 1, format
# skylane.dqn.v1) and report it back, and the learner finishes its rounds.
set -u
BIN="$1"
WORK="$(mktemp -d)"
PORT=$((20000 + $$ % 20000))
cleanup() {
  for p in ${PIDS:-}; do kill "$p" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$WORK"
}
trap cleanup EXIT
cat > "$WORK/cfg.json" <<JSON
{"port": $PORT, "rooms": [{"name": "train", "map": "near-grid9", "num_drones": 3, "seed": 1}]}
JSON
"$BIN/skylane-server" -c "$WORK/cfg.json" > "$WORK/server.log" 2>&1 &
PIDS="$!"
for i in $(seq 50); do grep -q "listening" "$WORK/server.log" 2>/dev/null && break; sleep 0.1; done
"$BIN/skylane-drone" -p "$PORT" -r train --drone-ids 1 --name droneA > "$WORK/a.log" 2>&1 &
PIDS="$PIDS $!"
"$BIN/skylane-drone" -p "$PORT" -r train --drone-ids 2 --name droneB > "$WORK/b.log" 2>&1 &
PIDS="$PIDS $!"
timeout 120 "$BIN/skylane-learner" --server "127.0.0.1:$PORT" --room train --rounds 2 \
  --episodes-per-round 60 --learn-starts 50 --eval-episodes 20 --no-optimal \
  --out "$WORK/out" > "$WORK/learner.log" 2>&1
rc=$?
fail=0
[ $rc -eq 0 ] || { echo "learner exited with $rc"; fail=1; }
for d in droneA droneB; do
  grep -q "policy report from $d: skylane.dqn.v1 version 1 accepted" "$WORK/learner.log" \
    || { echo "$d did not report skylane.dqn.v1 version 1"; fail=1; }
done
grep -q "now flying skylane.dqn.v1 version 1" "$WORK/a.log" || { echo "droneA did not switch"; fail=1; }
grep -q "now flying skylane.dqn.v1 version 1" "$WORK/b.log" || { echo "droneB did not switch"; fail=1; }
grep -q '"marl-sa"' "$WORK/out/summary.json" || { echo "no summary"; fail=1; }
if [ $fail -ne 0 ]; then
  for f in server a b learner; do echo "== $f.log"; tail -20 "$WORK/$f.log"; done
fi
exit $fail
