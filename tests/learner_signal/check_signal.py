#!/usr/bin/python3
"""skylane-learner on SIGTERM (and SIGINT): writes its checkpoint, exits with 128 + the signal,
and --resume then produces the same CSV and weights as a run that was never interrupted."""
import os
import shutil
import signal
import subprocess
import sys
import time

LEARNER, WORK = sys.argv[1], sys.argv[2]
ARGS = ["--local", "--map", "near-grid9", "--drones", "3", "--rounds", "2",
        "--episodes-per-round", "1500", "--seed", "7", "--checkpoint-every", "0",
        "--eval-episodes", "20", "--no-optimal"]


def run(out, extra=()):
    return subprocess.run([LEARNER, *ARGS, "--out", out, *extra], capture_output=True, text=True,
                          timeout=500)


def rows(path):
    try:
        with open(path) as f:
            return sum(1 for _ in f) - 1
    except FileNotFoundError:
        return 0


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    whole = os.path.join(WORK, "whole")
    r = run(whole)
    if r.returncode != 0:
        print("FAIL: uninterrupted run exited", r.returncode, r.stderr[-2000:])
        return 1
    failures = 0
    for sig in (signal.SIGTERM, signal.SIGINT):
        out = os.path.join(WORK, "stopped-" + sig.name)
        p = subprocess.Popen([LEARNER, *ARGS, "--out", out], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        csv = os.path.join(out, "marl-sa.csv")
        deadline = time.time() + 300
        # Wait until some training has happened: the CSV reaches disk in buffer-sized pieces.
        while p.poll() is None and time.time() < deadline:
            if os.path.exists(csv) and os.path.getsize(csv) >= 16384:
                break
            time.sleep(0.01)
        if p.poll() is not None:
            print("FAIL: the learner ended before", sig.name, "could be sent")
            return 1
        p.send_signal(sig)
        _, err = p.communicate(timeout=300)
        ckpt = os.path.join(out, "marl-sa.ckpt")
        if p.returncode != 128 + sig:
            print("FAIL:", sig.name, "exit code", p.returncode, "expected", 128 + sig, err[-2000:])
            failures += 1
        if "stopped by signal" not in err or not os.path.exists(ckpt):
            print("FAIL:", sig.name, "no checkpoint message or file:", err[-2000:])
            failures += 1
            continue
        stopped_at = rows(csv)
        if not 0 < stopped_at < 3000:
            print("FAIL:", sig.name, "stopped after", stopped_at, "episodes")
            failures += 1
        r = run(out, ["--resume"])
        if r.returncode != 0 or "resumed at episode" not in r.stderr:
            print("FAIL: --resume after", sig.name, "exited", r.returncode, r.stderr[-2000:])
            failures += 1
            continue
        for name in ("marl-sa.csv", "marl-sa.weights"):
            with open(os.path.join(whole, name), "rb") as a, open(os.path.join(out, name), "rb") as b:
                if a.read() != b.read():
                    print("FAIL:", name, "after", sig.name, "at episode", stopped_at,
                          "and --resume differs from the uninterrupted run")
                    failures += 1
        print(sig.name, "at episode", stopped_at, ": checkpointed, exit", p.returncode,
              "; --resume identical")
    if failures:
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
