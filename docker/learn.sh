#!/bin/sh
# The compose demo's learner: waits until the server accepts connections (HOST:PORT of --server),
# runs the command it is given (skylane-learner ...), then draws the learning curves of the --out
# folder into OUT/curves.png with tools/plot/plot_run.py. Exits with the learner's status.
set -eu
out="" server=""
prev=""
for a in "$@"; do
  [ "$prev" = "--out" ] && out=$a
  [ "$prev" = "--server" ] && server=$a
  prev=$a
done
[ -n "$out" ] || { echo "learn.sh: the command has no --out" >&2; exit 2; }
if [ -n "$server" ]; then
  python3 - "$server" <<'PY'
import socket, sys, time
host, port = sys.argv[1].rsplit(":", 1)
deadline = time.time() + 60
while True:
    try:
        socket.create_connection((host, int(port)), timeout=2).close()
        break
    except OSError as e:
        if time.time() > deadline:
            sys.exit(f"learn.sh: {sys.argv[1]} not reachable after 60 s: {e}")
        time.sleep(0.5)
PY
fi
"$@"
python3 /opt/skylane/tools/plot/plot_run.py "$out" --window 50
ls -l "$out"
