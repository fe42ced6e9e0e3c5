#!/usr/bin/env bash
# Steps per second of a 3-drone room over loopback flown by the Node.js client (fly.js, the
# search module's improved rule, one process for the 3 drones), beside skylane-drone (C++, the
# same rule) under the same conditions, one after the other.
# Usage: client/js/loopback_bench.sh [BIN_DIR (default build/bin)] [EPISODES (default 2000)]
set -euo pipefail
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
BIN=${1:-$HERE/../../build/bin}
EPISODES=${2:-2000}
TMP=$(mktemp -d)
server=""
trap '[ -n "$server" ] && kill "$server" 2>/dev/null; rm -rf "$TMP"' EXIT

run() {  # map client
  local map=$1 client=$2
  cat > "$TMP/rooms.json" <<JSON
{"rooms": [{"name": "bench", "map": "$map", "num_drones": 3, "seed": 1,
            "max_episodes": $EPISODES}]}
JSON
  "$BIN/skylane-server" --config "$TMP/rooms.json" --port 0 --log-level warn \
      > "$TMP/server.out" 2> "$TMP/server.err" &
  server=$!
  for _ in $(seq 100); do grep -q "listening on" "$TMP/server.out" && break; sleep 0.05; done
  local port start end steps
  port=$(sed -n 's/.*:\([0-9]*\)$/\1/p' "$TMP/server.out")
  start=$(date +%s.%N)
  if [ "$client" = node ]; then
    node "$HERE/fly.js" --port "$port" --room bench --drones 3 > "$TMP/out"
    steps=$(sed -n 's/.*"steps":\([0-9]*\).*/\1/p' "$TMP/out")
  else
    "$BIN/skylane-drone" --port "$port" --room bench --drones 3 --search-rule improved \
        --log-level warn > "$TMP/out"
    steps=$(sed -n 's/.* episodes, \([0-9]*\) steps in.*/\1/p' "$TMP/out")
  fi
  end=$(date +%s.%N)
  kill -TERM "$server"; wait "$server" || true
  server=""
  printf '%-11s %-5s 1 process x 3 drones: %6d episodes, %7d steps, %8.0f steps/s (wall, incl. start-up)\n' \
      "$map" "$client" "$EPISODES" "$steps" \
      "$(awk -v s="$steps" -v a="$start" -v b="$end" 'BEGIN { print s / (b - a) }')"
  echo "    $(cat "$TMP/out")"
}

for map in near-grid9 aoba18; do
  run "$map" node
  run "$map" cpp
done
