#!/usr/bin/env bash
# Training wall time (issue 7, figure 4): MARL-SA with skylane-learner, 1,000 episodes per map
# (2 rounds x 500: round 1 = the learner among search drones, round 2 = among frozen copies),
# in process (--local) and networked: a skylane-server on loopback with one 3-drone room, the
# learner flying drone 0 and two skylane-drone processes flying drones 1 and 2.
# Usage: train_bench.sh BIN_DIR OUT.jsonl QUICK(0|1). One JSON object per line.
set -uo pipefail
BIN=$1; OUT=$2; QUICK=${3:-0}
PY=/usr/bin/python3
EPR=500; [ "$QUICK" = 1 ] && EPR=50
maps="near-grid9 aoba18 near-grid20 aoba43"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
: >>"$OUT"
for map in $maps; do
  for mode in local network; do
    dir="$tmp/$map-$mode"
    args=(--map "$map" --method marl-sa --rounds 2 --episodes-per-round "$EPR" --seed 1
          --eval-episodes 1 --no-optimal --checkpoint-every 0 --out "$dir")
    server_pid=""
    if [ "$mode" = local ]; then
      args+=(--local)
    elif [ ! -x "$BIN/skylane-drone" ]; then
      echo "{\"map\": \"$map\", \"mode\": \"network\", \"not_measured\": \"skylane-drone not built\"}" >>"$OUT"
      continue
    else
      # A server on a free loopback port with one 3-drone room on this map.
      cfg="$tmp/$map-server.json"
      printf '{"rooms":[{"name":"train","map":"%s","num_drones":3,"seed":1}]}\n' "$map" >"$cfg"
      "$BIN/skylane-server" --config "$cfg" --port 0 --log-level warn >"$tmp/srv.out" 2>"$tmp/srv.err" &
      server_pid=$!
      port=""
      for _ in $(seq 50); do
        port=$(sed -n 's/.*listening on .*:\([0-9]*\)$/\1/p' "$tmp/srv.out")
        [ -n "$port" ] && break
        sleep 0.1
      done
      args+=(--server "127.0.0.1:$port" --room train)
      # The two other drones: skylane-drone processes (search module, then the learner's frozen
      # network relayed by the server between rounds).
      for id in 1 2; do
        "$BIN/skylane-drone" -p "$port" -r train --drone-ids "$id" --name "drone$id" \
          --log-level warn >"$tmp/drone$id.log" 2>&1 &
        drone_pids="${drone_pids:-} $!"
      done
    fi
    start=$(date +%s.%N)
    timeout 300 "$BIN/skylane-learner" "${args[@]}" >"$tmp/learner.out" 2>"$tmp/learner.err"
    rc=$?
    end=$(date +%s.%N)
    for p in ${drone_pids:-} $server_pid; do kill "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
    drone_pids=""
    $PY - "$dir/summary.json" "$map" "$mode" "$rc" "$start" "$end" "$tmp/learner.err" <<'PY' >>"$OUT"
import json, sys
summary, m, mode, rc, start, end, err = sys.argv[1:]
row = {"map": m, "mode": mode}
try:
    s = json.load(open(summary))["methods"]["marl-sa"]
    eps = s["train_episodes"]
    row.update({"episodes": eps, "train_s": round(s["train_seconds"], 2),
                "s_per_1000_episodes": round(s["train_seconds"] * 1000 / eps, 2),
                "updates": s["updates"],
                "updates_per_s": round(s["updates"] / max(s["train_seconds"], 1e-9)),
                "process_wall_s": round(float(end) - float(start), 2)})
except Exception:
    lines = [l.strip() for l in open(err) if l.strip()]
    row["not_measured"] = (f"exit {rc}: " + (lines[-1] if lines else "no output"))[:160]
print(json.dumps(row))
PY
  done
done
