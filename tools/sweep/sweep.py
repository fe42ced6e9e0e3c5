#!/usr/bin/python3
"""A grid of skylane-eval runs: map x policy x drones x seed, each cell one
`skylane-eval --map M --policy P --drones D --seed S --episodes N --json --quiet` process,
run --jobs at a time on this machine or, with --scheduler tcp://HOST:8786, each as a task of
that Dask cluster (retried when it fails or its worker is lost; docs/SCALE_OUT.md). Writes one
JSON line per cell, in grid order (maps, then policies, drones, seeds), with the cell's
parameters and the eval's JSON summary:

  {"map": ..., "policy": ..., "drones": ..., "seed": ..., "episodes": ..., "flags": [...],
   "eval": {...skylane-eval --json...}}

A policy may carry its own flags, quoted as one word: `--policies search "search --search-rule
fleet" "dqn --weights /shared/marl-sa.weights"` (the cell's "policy" is the whole word); the
flags after `--` go to every cell. A cell over --timeout seconds has "timed_out": true and no
"eval".

  /usr/bin/python3 tools/sweep/sweep.py --maps near-grid9 aoba18 --policies search planner \\
      --drones 3 5 --seeds 1 2 --episodes 100 --out sweep.jsonl
  /usr/bin/python3 tools/sweep/sweep.py ... --scheduler tcp://10.0.0.5:8786

Uses /usr/bin/python3 (Debian's python3-distributed for --scheduler).
"""
import argparse
import json
import os
import shlex
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools", "experiment"))
from executor import Executor, Task  # noqa: E402  (tools/experiment/executor.py)


def find_eval(explicit):
    if explicit:
        return os.path.abspath(explicit)
    for d in ["build", "build-release"]:
        p = os.path.join(ROOT, d, "bin", "skylane-eval")
        if os.path.exists(p):
            return p
    sys.exit("skylane-eval not found: build it or pass --eval PATH")


def cells(args):
    """The grid in its order: (map, policy word, drones, seed)."""
    return [(m, p, d, s) for m in args.maps for p in args.policies for d in args.drones
            for s in args.seeds]


class InOrder:
    """Writes the cells' lines to a file in grid order as they finish (a finished cell waits
    for the ones before it)."""

    def __init__(self, f, n):
        self.f, self.lines, self.next = f, [None] * n, 0

    def put(self, i, line):
        self.lines[i] = line
        while self.next < len(self.lines) and self.lines[self.next] is not None:
            self.f.write(self.lines[self.next] + "\n")
            self.f.flush()
            self.next += 1


def cell_task(args, skylane_eval, i, cell, out):
    map_name, policy, drones, seed = cell
    words = shlex.split(policy)
    flags = words[1:] + args.eval_flags
    cmd = [skylane_eval, "--map", map_name, "--policy", words[0], "--drones", str(drones),
           "--seed", str(seed), "--episodes", str(args.episodes), "--json", "--quiet"] + flags
    row = {"map": map_name, "policy": policy, "drones": drones, "seed": seed,
           "episodes": args.episodes, "flags": flags}

    def finish(res):
        if res["timed_out"]:
            row["timed_out"] = True
        else:
            row["eval"] = json.loads(res["stdout"].strip().splitlines()[-1])
        out.put(i, json.dumps(row, sort_keys=True))
        e = row.get("eval", {})
        print("  %-12s %-28s %3d drones seed %-4d goal %s cost %s (%.1fs)" % (
            map_name, policy, drones, seed, e.get("goal_rate", "-"),
            e.get("mean_team_cost", "-"), res["seconds"]), flush=True)
        return row
    return Task("eval-%s-%s-%dd-seed%d" % (map_name, words[0], drones, seed), cmd, finish,
                timeout=args.timeout)


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--maps", nargs="+", required=True, help="map files or shipped map names")
    ap.add_argument("--policies", nargs="+", required=True,
                    help='skylane-eval policies, each optionally with its own flags ("search '
                    '--search-rule fleet")')
    ap.add_argument("--drones", type=int, nargs="+", required=True)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--episodes", type=int, default=100, help="seeded episodes per cell")
    ap.add_argument("--out", required=True, help="the JSON-lines file, one line per cell")
    ap.add_argument("--eval", default=None, help="skylane-eval (default: build/bin/)")
    ap.add_argument("--jobs", type=int, default=2,
                    help="processes in parallel on this machine (not with --scheduler)")
    ap.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786",
                    help="run each cell as a task on this Dask cluster (its workers need "
                    "skylane-eval and the maps at the same paths)")
    ap.add_argument("--retries", type=int, default=2,
                    help="times a failed cell (its process exited non-zero or was killed) is run again")
    ap.add_argument("--timeout", type=float, default=0,
                    help="seconds one cell may take (0 = no limit)")
    args = ap.parse_args(argv)
    args.eval_flags = extra
    skylane_eval = find_eval(args.eval)
    # Shipped map names stay names; a map given as a file is given to the workers by its path.
    args.maps = [os.path.abspath(m) if os.path.exists(m) else m for m in args.maps]
    grid = cells(args)
    t0 = time.time()
    out_path = os.path.abspath(args.out)
    os.makedirs(os.path.dirname(out_path), exist_ok=True)
    with open(out_path + ".part", "w") as f, \
            Executor(args.scheduler, args.jobs, args.retries) as ex:
        print("sweeping %d cells (%s) into %s" % (len(grid), ex.describe(), out_path), flush=True)
        writer = InOrder(f, len(grid))
        try:
            rows = ex.run([cell_task(args, skylane_eval, i, c, writer)
                           for i, c in enumerate(grid)])
        except RuntimeError as e:  # a cell failed on every attempt
            sys.exit("sweep.py: %s" % e)
    os.replace(out_path + ".part", out_path)
    timed_out = sum(1 for r in rows if r.get("timed_out"))
    print("%d cells in %.1f s%s: %s" % (len(rows), time.time() - t0,
                                       ", %d timed out" % timed_out if timed_out else "",
                                       out_path))


if __name__ == "__main__":
    main()
