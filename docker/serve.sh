#!/bin/sh
# The compose demo's server: runs the command it is given (skylane-server ... --config FILE ...)
# after sizing room "marl" of FILE to 1 + SKYLANE_DRONE_REPLICAS drones (the learner flies drone 0,
# each drone replica claims one free drone), so `SKYLANE_DRONE_REPLICAS=N` scales the fleet.
set -eu
replicas=${SKYLANE_DRONE_REPLICAS:-2}
prev="" config=""
for a in "$@"; do [ "$prev" = "--config" ] && config=$a; prev=$a; done
[ -n "$config" ] || { echo "serve.sh: the command has no --config" >&2; exit 2; }
sized=/tmp/skylane-rooms.json
python3 - "$config" "$sized" "$replicas" <<'PY'
import json, sys
doc = json.load(open(sys.argv[1]))
rooms = [r for r in doc["rooms"] if r["name"] == "marl"]
if not rooms:
    sys.exit(f"serve.sh: {sys.argv[1]} has no room 'marl'")
rooms[0]["num_drones"] = 1 + int(sys.argv[3])
json.dump(doc, open(sys.argv[2], "w"))
PY
for a in "$@"; do
  shift
  if [ "$a" = "$config" ]; then set -- "$@" "$sized"; else set -- "$@" "$a"; fi
done
exec "$@"
