#!/usr/bin/python3
"""The experiment on a real Dask cluster: tools/experiment/run_experiment.py --setting tiny
(near-grid9 and aoba18, every method, 2 repeats, 2 rounds; with --bounds --rollout-depth 1:
16 learner runs, 8 bounds, 12 rollouts, each one task) once on this machine
(--jobs 2) and once through a dask-scheduler and two dask-workers on loopback (--scheduler),
one worker killed (SIGKILL) while it holds a task and a new one started in its place.

Checks:
* both runs end with exit 0 and every learner run done;
* the killed worker held a task when it went (the scheduler's own record), so that task was
  run again elsewhere;
* the results are the same: results.json, every run's summary, bound, rollout and reference file
  equal but for the figures of time, every curve, weight and checkpoint file byte for byte, the
  figures byte for byte, the same files in both (no attempt's leftovers), and RESULTS.md the
  same but for its command, wall time and training seconds.
(--references is left out: its bounded-CBS reference stops at a CPU-time limit on some aoba18
tasks, so its node counts and proven bounds differ from one run to the next on any machine.)

Exit 77 (ctest SKIP_RETURN_CODE) when Dask's distributed is not importable.

usage: check_dask_experiment.py SOURCE_DIR BIN_DIR WORK_DIR
"""
import os
import re
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from dask_cluster import LoopbackCluster, begin, fail  # noqa: E402
from same_outputs import differences  # noqa: E402

BOUND = 240  # seconds for the whole test; past it every process is killed and it fails


def experiment(src, bin_dir, out, scheduler=None):
    cmd = ["/usr/bin/python3", os.path.join(src, "tools/experiment/run_experiment.py"),
           "--setting", "tiny", "--bounds", "--rollout-depth", "1",
           "--learner", os.path.join(bin_dir, "skylane-learner"), "--out", out]
    return cmd + (["--scheduler", scheduler] if scheduler else ["--jobs", "2"])


def results_md(path):
    """RESULTS.md without its command, wall time and training seconds (the last cell of the
    methods table)."""
    with open(path) as f:
        lines = f.read().splitlines()
    return [re.sub(r"\| \d+ \|$", "| |", l) for l in lines
            if not l.startswith("Command:") and "Wall time" not in l]


def main():
    src, bin_dir, work = begin(BOUND)
    local, dask = os.path.join(work, "local"), os.path.join(work, "dask")

    t0 = time.time()
    r = subprocess.run(experiment(src, bin_dir, local), capture_output=True, text=True)
    if r.returncode != 0:
        fail("local run failed:\n" + r.stdout[-2000:] + r.stderr[-2000:])
    local_s = time.time() - t0

    with LoopbackCluster(os.path.join(work, "cluster"), workers=2) as cluster:
        t0 = time.time()
        p = subprocess.Popen(experiment(src, bin_dir, dask, cluster.address),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines, err = [], []
        readers = [threading.Thread(target=lambda: lines.extend(iter(p.stdout.readline, ""))),
                   threading.Thread(target=lambda: err.extend(iter(p.stderr.readline, "")))]
        for t in readers:
            t.start()
        # Once two learner runs are done, kill the worker w0 while the scheduler has a task of
        # its: the scheduler hands that task to the other worker; a new worker joins.
        held = None
        with cluster.client() as c:
            while held is None and p.poll() is None:
                if sum(" done in " in l for l in lines) >= 2:
                    names = {a: w["name"] for a, w in c.scheduler_info()["workers"].items()}
                    held = [k for a, ks in c.processing().items() if names.get(a) == "w0"
                            for k in ks]
                    if held:
                        cluster.kill_worker(0)
                    else:
                        held = None
                time.sleep(0.05)
        if held is None:
            fail("the experiment ended before worker w0 could be killed holding a task")
        cluster.add_worker()
        p.wait()
        for t in readers:
            t.join()
        dask_s = time.time() - t0
    if p.returncode != 0:
        fail("run through Dask failed:\n" + "".join(lines)[-2000:] + "".join(err)[-3000:])
    done = sum(" done in " in l for l in lines)
    if done != 16:
        fail("%d learner runs reported done through Dask, expected 16:\n%s" % (done, "".join(lines)))
    print("killed w0 holding %s; local %.0f s, Dask %.0f s" % (held, local_s, dask_s))

    diffs = differences(local, dask, skip=lambda rel: rel == "RESULTS.md")
    if diffs:
        fail("the Dask run's results differ from the local run's:\n" + "\n".join(diffs[:40]))
    if results_md(os.path.join(local, "RESULTS.md")) != results_md(os.path.join(dask,
                                                                                "RESULTS.md")):
        fail("RESULTS.md differs between the local and the Dask run")
    print("ok: the tiny experiment through a 2-worker Dask cluster (one worker lost) gives the "
          "local run's results")


if __name__ == "__main__":
    main()
