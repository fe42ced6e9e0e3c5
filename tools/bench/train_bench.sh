#!/usr/bin/env bash
# Training wall time (issue 7, figure 4): MARL-SA with skylane-learner, 1,000 episodes per map
# (2 rounds x 500: round 1 = the learner among search drones, round 2 = among frozen copies),
# in process (--local) and, when the learner supports it, against a skylane-server on loopback.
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
    fi
    start=$(date +%s.%N)
    timeout 600 "$BIN/skylane-learner" "${args[@]}" >"$tmp/learner.out" 2>"$tmp/learner.err"
    rc=$?
    end=$(date +%s.%N)
    [ -n "$server_pid" ] && { kill "$server_pid" 2>/dev/null; wait "$server_pid" 2>/dev/null; }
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
