#!/usr/bin/python3
"""skylane-learner killed with SIGKILL in round 2 (after round 1's checkpoint), then --resume:
summary.json equals an uninterrupted run's, rounds[] included (every round, numbered and labelled
as in the uninterrupted run). Only train_seconds, a wall-clock time, is left out of the
comparison."""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

LEARNER, WORK = sys.argv[1], sys.argv[2]
EPISODES_PER_ROUND = 3000
ARGS = ["--local", "--map", "near-grid9", "--drones", "3", "--rounds", "3",
        "--episodes-per-round", str(EPISODES_PER_ROUND), "--seed", "11",
        "--checkpoint-every", "100", "--eval-episodes", "20", "--no-optimal"]
# Wall-clock fields: the resumed run measures only its own part.
TIMING = {"train_seconds"}


def run(out, extra=()):
    return subprocess.run([LEARNER, *ARGS, "--out", out, *extra], capture_output=True, text=True,
                          timeout=500)


def comparable(summary):
    for m in summary.get("methods", {}).values():
        for k in TIMING:
            m.pop(k, None)
    return summary


def mtime(path):
    try:
        return os.stat(path).st_mtime_ns
    except FileNotFoundError:
        return None


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    whole = os.path.join(WORK, "whole")
    r = run(whole)
    if r.returncode != 0:
        print("FAIL: uninterrupted run exited", r.returncode, r.stderr[-2000:])
        return 1
    with open(os.path.join(whole, "summary.json")) as f:
        expected = json.load(f)
    rounds = expected["methods"]["marl-sa"]["rounds"]
    if [x["round"] for x in rounds] != [1, 2, 3]:
        print("FAIL: the uninterrupted run's rounds[] is", rounds)
        return 1

    # Round 1 is over (its weights are on disk) and a checkpoint has been written since it was
    # seen (round 1's last one, or one in round 2): kill -9. A learner that finished round 2
    # before the kill (a race this test lost) is tried again.
    for attempt in range(3):
        out = os.path.join(WORK, "killed%d" % attempt)
        p = subprocess.Popen([LEARNER, *ARGS, "--out", out], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        round1 = os.path.join(out, "marl-sa.round1.weights")
        round2 = os.path.join(out, "marl-sa.round2.weights")
        ckpt = os.path.join(out, "marl-sa.ckpt")
        deadline = time.time() + 300
        while p.poll() is None and time.time() < deadline and mtime(round1) is None:
            time.sleep(0.001)
        seen = mtime(ckpt)
        while p.poll() is None and time.time() < deadline and mtime(ckpt) == seen:
            time.sleep(0.001)
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=60)
        if p.returncode == -signal.SIGKILL and mtime(round1) is not None \
                and not os.path.exists(round2):
            break
        print("attempt", attempt, ": not killed in round 2 (exit", p.returncode, "), again")
    else:
        print("FAIL: could not kill the learner in round 2 in 3 attempts")
        return 1
    r = run(out, ["--resume"])
    if r.returncode != 0 or "resumed at episode" not in r.stderr:
        print("FAIL: --resume exited", r.returncode, r.stderr[-2000:])
        return 1
    resumed_at = int(r.stderr.split("resumed at episode ")[1].split()[0])
    if not EPISODES_PER_ROUND <= resumed_at < 2 * EPISODES_PER_ROUND:
        print("FAIL: resumed at episode", resumed_at, "not in round 2")
        return 1
    with open(os.path.join(out, "summary.json")) as f:
        got = json.load(f)
    a, b = comparable(expected), comparable(got)
    if a != b:
        print("FAIL: summary.json after kill -9 at episode", resumed_at,
              "and --resume differs from the uninterrupted run's")
        print("uninterrupted rounds:", json.dumps(a["methods"]["marl-sa"].get("rounds")))
        print("resumed rounds:      ", json.dumps(b["methods"]["marl-sa"].get("rounds")))
        for k in sorted(set(a["methods"]["marl-sa"]) | set(b["methods"]["marl-sa"])):
            x, y = a["methods"]["marl-sa"].get(k), b["methods"]["marl-sa"].get(k)
            if x != y:
                print("  differs:", k, x, "vs", y)
        return 1
    print("killed after episode", resumed_at, "; --resume: summary.json identical but",
          sorted(TIMING))
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
