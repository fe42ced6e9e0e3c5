#!/usr/bin/env bash
# Measures the steps per second of a 3-drone room over loopback with search drones:
# one skylane-drone flying all 3 drones, and 3 skylane-drone processes flying one each.
# Usage: client/loopback_bench.sh [BIN_DIR (default build/bin)] [EPISODES (default 2000)]
#        BUSY=50 client/loopback_bench.sh ...   # server and drones busy-poll 50 µs (--busy-poll-us)
set -euo pipefail
BIN=${1:-build/bin}
EPISODES=${2:-2000}
BUSY=${BUSY:-0}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

run() {  # map processes
  local map=$1 procs=$2
  cat > "$TMP/rooms.json" <<JSON
{"rooms": [{"name": "bench", "map": "$map", "num_drones": 3, "seed": 1,
            "max_episodes": $EPISODES}]}
JSON
  "$BIN/skylane-server" --config "$TMP/rooms.json" --port 0 --log-level warn --busy-poll-us "$BUSY" \
      > "$TMP/server.out" 2> "$TMP/server.err" &
  local server=$!
  for _ in $(seq 100); do grep -q "listening on" "$TMP/server.out" && break; sleep 0.05; done
  local port
  port=$(sed -n 's/.*:\([0-9]*\)$/\1/p' "$TMP/server.out")
  local pids=() start end
  start=$(date +%s.%N)
  if [ "$procs" = 1 ]; then
    "$BIN/skylane-drone" --port "$port" --room bench --drones 3 --log-level warn \
        --busy-poll-us "$BUSY" > "$TMP/d0.out" &
    pids+=($!)
  else
    for i in 0 1 2; do
      "$BIN/skylane-drone" --port "$port" --room bench --drones 1 --name "d$i" --busy-poll-us "$BUSY" \
          --log-level warn > "$TMP/d$i.out" &
      pids+=($!)
    done
  fi
  for p in "${pids[@]}"; do wait "$p"; done
  end=$(date +%s.%N)
  kill -TERM "$server"; wait "$server" || true
  local line steps
  line=$(cat "$TMP/d0.out")
  steps=$(echo "$line" | sed -n 's/.* episodes, \([0-9]*\) steps in.*/\1/p')
  printf '%-11s %d process(es): %6d episodes, %7d steps, %8.0f steps/s (wall, incl. start-up)\n' \
      "$map" "$procs" "$EPISODES" "$steps" "$(awk -v s="$steps" -v a="$start" -v b="$end" 'BEGIN { print s / (b - a) }')"
  echo "    drone: $line"
}

for map in near-grid9 aoba18; do
  run "$map" 1
  run "$map" 3
done
