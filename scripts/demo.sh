#!/usr/bin/env bash
# The README's first command: sets up, builds, and runs the networked demo on loopback: a
# skylane-server, two skylane-drone processes (search module, then the frozen copied DQN after
# each round), the Python example agent in a second room, and skylane-learner training MARL-SA on
# near-grid9. Stops everything at the end or on Ctrl-C and prints where the results are.
#   bash scripts/demo.sh [--episodes-per-round N] [--rounds R] [--map MAP] [--out DIR] [--port P]
set -euo pipefail
cd "$(dirname "$0")/.."
EPISODES=15000
ROUNDS=3
MAP=near-grid9
OUT=results/demo
PORT=0
while [ $# -gt 0 ]; do
  case "$1" in
    --episodes-per-round) EPISODES=$2; shift 2 ;;
    --rounds) ROUNDS=$2; shift 2 ;;
    --map) MAP=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --port) PORT=$2; shift 2 ;;
    --long) EPISODES=30000; shift ;;
    -h|--help) sed -n '2,7p' "$0"; exit 0 ;;
    *) echo "demo: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done

bash scripts/setup.sh
BUILD_TARGETS="skylane-server skylane-drone skylane-learner skylane_proto_python" bash scripts/build.sh
BIN="${BUILD_DIR:-build}/bin"
mkdir -p "$OUT"
LOGS="$OUT/logs"
mkdir -p "$LOGS"
PIDS=()
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  for pid in "${PIDS[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${PIDS[@]}"; do wait "$pid" 2>/dev/null || true; done
  exit $rc
}
trap cleanup EXIT
trap 'echo; echo "demo: interrupted, stopping the processes"; exit 130' INT TERM

echo "== skylane demo: MARL-SA on $MAP, $ROUNDS rounds x $EPISODES episodes, over loopback"
"$BIN/skylane-server" --port "$PORT" --config docker/demo-rooms.json > "$LOGS/server.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do
  PORT_FOUND=$(grep -oE 'listening on [0-9.]+:[0-9]+' "$LOGS/server.log" | grep -oE '[0-9]+$' | head -1 || true)
  [ -n "$PORT_FOUND" ] && break
  sleep 0.1
done
[ -n "${PORT_FOUND:-}" ] || { echo "demo: the server did not start; see $LOGS/server.log" >&2; cat "$LOGS/server.log" >&2; exit 1; }
echo "   server on 127.0.0.1:$PORT_FOUND (log: $LOGS/server.log)"
SERVER="127.0.0.1:$PORT_FOUND"

# Two search drones (drones 1 and 2 of room "marl"); they switch to the learner's frozen DQN when
# its policy update arrives at the end of each round.
for id in 1 2; do
  "$BIN/skylane-drone" --port "$PORT_FOUND" --room marl --drone-ids "$id" --name "drone-$id" \
    > "$LOGS/drone-$id.log" 2>&1 &
  PIDS+=($!)
done
# The Python example agent flies both drones of room "python" (any-language clients, side by side).
/usr/bin/python3 -u client/python/example_agent.py --port "$PORT_FOUND" --room python --drones 2 \
  --episodes 100000 > "$LOGS/python-agent.log" 2>&1 &
PIDS+=($!)
echo "   drones 1 and 2: skylane-drone (logs: $LOGS/drone-*.log); room python: Python agent"

# The learner flies drone 0 and shows its progress here.
# In the background with `wait`, so that Ctrl-C (or a TERM) interrupts at once and the trap stops
# every process.
"$BIN/skylane-learner" --map "$MAP" --drones 3 --rounds "$ROUNDS" --episodes-per-round "$EPISODES" \
  --seed 1 --method marl-sa --server "$SERVER" --room marl --out "$OUT" \
  > >(tee "$LOGS/learner.log") 2>&1 &
LEARNER=$!
PIDS+=("$LEARNER")
rc=0
wait "$LEARNER" || rc=$?
[ "$rc" -eq 0 ] || { echo "demo: the learner failed (rc=$rc); logs in $LOGS" >&2; exit "$rc"; }

echo
echo "== what the drones saw"
for id in 1 2; do tail -n 2 "$LOGS/drone-$id.log" | sed "s/^/   drone-$id: /"; done
tail -n 1 "$LOGS/python-agent.log" | sed 's/^/   python-agent: /'
/usr/bin/python3 tools/plot/plot_run.py "$OUT" --window 50 | sed 's/^/   /'
echo
echo "== results in $OUT"
ls -1 "$OUT" | grep -v '^logs$' | sed "s|^|   $OUT/|"
[ -f "$OUT/summary.json" ] && { echo "   summary:"; sed 's/^/     /' "$OUT/summary.json" | head -30; }
