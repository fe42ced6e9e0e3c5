#!/usr/bin/python3
"""tools/sweep/sweep.py on this machine and through a real Dask cluster (a dask-scheduler and two
dask-workers on loopback): a grid of 2 maps x 2 policies ("search", "search --search-rule fleet")
x 2 drone counts x 2 seeds, 16 skylane-eval cells, each cell's first attempt killed (SIGKILL, by a
wrapper in front of skylane-eval) so that every cell runs only on its retry.

Checks:
* both sweeps exit 0 with one line per cell, in grid order (maps, policies, drones, seeds), each
  with its parameters;
* every cell ran twice (its first attempt killed, the retry flown), on both;
* each cell's "eval" equals a direct `skylane-eval ... --json` of that cell, and the Dask sweep's
  lines equal the local sweep's (but for the figures of time);
* a cell that cannot run (a map that does not exist) makes the sweep exit non-zero, naming it,
  after its retries.

Exit 77 (ctest SKIP_RETURN_CODE) when Dask's distributed is not importable.

usage: check_dask_sweep.py SOURCE_DIR BIN_DIR WORK_DIR
"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from dask_cluster import LoopbackCluster, begin, fail  # noqa: E402
from same_outputs import strip_timing  # noqa: E402

BOUND = 150  # seconds for the whole test; past it every process is killed and it fails
MAPS = ["near-grid9", "aoba18"]
POLICIES = ["search", "search --search-rule fleet"]
DRONES = [3, 5]
SEEDS = [1, 2]
EPISODES = 30

# The first attempt of each cell (by its arguments) kills itself, as a process killed under its
# worker would end; the next attempt runs skylane-eval.
FLAKY = """#!/bin/sh
key=$(printf '%%s\\n' "$@" | md5sum | cut -c1-32)
if mkdir "%s/$key" 2>/dev/null; then kill -KILL $$; fi
exec %s "$@"
"""


def flaky_eval(work, name, real):
    markers = os.path.join(work, name + "-attempts")
    os.makedirs(markers)
    path = os.path.join(work, name + "-eval.sh")
    with open(path, "w") as f:
        f.write(FLAKY % (markers, real))
    os.chmod(path, 0o755)
    return path, markers


def sweep(src, skylane_eval, out, maps=MAPS, scheduler=None):
    cmd = ["/usr/bin/python3", os.path.join(src, "tools/sweep/sweep.py"), "--maps"] + maps + \
          ["--policies"] + POLICIES + ["--drones"] + [str(d) for d in DRONES] + \
          ["--seeds"] + [str(s) for s in SEEDS] + ["--episodes", str(EPISODES),
                                                   "--eval", skylane_eval, "--out", out]
    cmd += ["--scheduler", scheduler] if scheduler else ["--jobs", "2"]
    return subprocess.run(cmd, capture_output=True, text=True)


def read_lines(path):
    with open(path) as f:
        return [json.loads(l) for l in f if l.strip()]


def main():
    src, bin_dir, work = begin(BOUND)
    real = os.path.abspath(os.path.join(bin_dir, "skylane-eval"))
    grid = [(m, p, d, s) for m in MAPS for p in POLICIES for d in DRONES for s in SEEDS]

    runs = {}
    local_eval, local_markers = flaky_eval(work, "local", real)
    r = sweep(src, local_eval, os.path.join(work, "local.jsonl"))
    if r.returncode != 0:
        fail("local sweep failed:\n" + r.stdout[-2000:] + r.stderr[-2000:])
    runs["local"] = (read_lines(os.path.join(work, "local.jsonl")), local_markers)
    with LoopbackCluster(os.path.join(work, "cluster"), workers=2) as cluster:
        dask_eval, dask_markers = flaky_eval(work, "dask", real)
        r = sweep(src, dask_eval, os.path.join(work, "dask.jsonl"), scheduler=cluster.address)
        if r.returncode != 0:
            fail("sweep through Dask failed:\n" + r.stdout[-2000:] + r.stderr[-3000:])
        runs["dask"] = (read_lines(os.path.join(work, "dask.jsonl")), dask_markers)
        bad = sweep(src, real, os.path.join(work, "bad.jsonl"), maps=["no-such-map"],
                    scheduler=cluster.address)
    if bad.returncode == 0 or "no-such-map" not in bad.stderr:
        fail("a sweep over a map that does not exist exited %d:\n%s" % (
            bad.returncode, bad.stderr[-2000:]))

    for name, (lines, markers) in runs.items():
        cells = [(l["map"], l["policy"], l["drones"], l["seed"]) for l in lines]
        if cells != grid:
            fail("%s sweep: cells %s, expected the grid %s" % (name, cells, grid))
        if any(l["episodes"] != EPISODES or "eval" not in l for l in lines):
            fail("%s sweep: a line without its episodes or eval: %s" % (name, lines))
        attempts = len(os.listdir(markers))
        if attempts != len(grid):
            fail("%s sweep: %d cells had a first attempt killed, expected %d" % (
                name, attempts, len(grid)))
    for (m, p, d, s), line in zip(grid, runs["local"][0]):
        direct = subprocess.run(
            [real, "--map", m, "--policy"] + p.split() + ["--drones", str(d), "--seed", str(s),
                                                          "--episodes", str(EPISODES), "--json",
                                                          "--quiet"],
            capture_output=True, text=True, check=True)
        want = json.loads(direct.stdout.strip().splitlines()[-1])
        if strip_timing(line["eval"]) != strip_timing(want):
            fail("cell %s: the sweep's eval %s != skylane-eval's %s" % ((m, p, d, s), line, want))
    if strip_timing(runs["local"][0]) != strip_timing(runs["dask"][0]):
        fail("the Dask sweep's lines differ from the local sweep's")
    print("ok: %d cells, each retried once, the same on this machine and through Dask" % len(grid))


if __name__ == "__main__":
    main()
