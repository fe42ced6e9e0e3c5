#!/usr/bin/python3
"""Every command-line loader refuses a device and a FIFO at once with a message naming the file.

    check_loaders.py BIN_DIR DRP_MAPS_DIR WORK_DIR

/dev/zero used to stream into memory (a map, weights) and a FIFO with no writer to block for ever
(a map, weights, a replay, the config). Each command runs with a timeout and an address-space cap.
"""

import os
import resource
import shutil
import subprocess
import sys

TIMEOUT = 30
ADDRESS_SPACE = 2 << 30


def cap():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def main():
    bin_dir, drp_maps, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    fifo = os.path.join(work, "fifo.json")
    os.mkfifo(fifo)
    problems = os.path.join(drp_maps, "problems.json")
    resume = os.path.join(work, "resume")
    os.makedirs(resume)
    os.mkfifo(os.path.join(resume, "marl-sa.ckpt"))

    def b(name):
        return os.path.join(bin_dir, name)

    # (command, the path its message must name): F stands for the hostile file.
    cases = [
        ([b("skylane-map"), "info", "F"], "map file"),
        ([b("skylane-eval"), "--map", "F", "--episodes", "1"], "map file"),
        ([b("skylane-eval"), "--map", "near-grid9", "--scenario", "F"], "scenario file"),
        ([b("skylane-eval"), "--map", "near-grid9", "--policy", "dqn", "--weights", "F",
          "--episodes", "1"], "weights file"),
        ([b("skylane-replay"), "check", "F"], "replay file"),
        ([b("skylane-render"), "F", "-o", os.path.join(work, "out.svg")], "replay file"),
        ([b("skylane-server"), "--config", "F", "--port", "0"], "config file"),
        ([b("skylane-drp"), "replay", "F", "--maps", drp_maps], "recording"),
        ([b("skylane-drp"), "score", "--policy", "search", "--problems", "F", "--maps", drp_maps],
         "problems file"),
        ([b("skylane-drp"), "check-actions", "F", "--problems", problems, "--maps", drp_maps],
         "actions file"),
    ]
    failures = []
    for command, what in cases:
        for hostile in ("/dev/zero", fifo):
            argv = [hostile if a == "F" else a for a in command]
            failures += check(argv, "%s: %s is not a regular file" % (hostile, what))
    # --resume with a FIFO as the checkpoint (the only hostile file is the run's own).
    argv = [b("skylane-learner"), "--local", "--map", "near-grid9", "--rounds", "1",
            "--episodes-per-round", "10", "--eval-episodes", "10", "--no-optimal", "--resume",
            "--out", resume]
    failures += check(argv, "marl-sa.ckpt: weights file is not a regular file")
    for f in failures:
        print("FAIL:", f)
    print("%d loader checks, %d failed" % (2 * len(cases) + 1, len(failures)))
    return 1 if failures else 0


def check(argv, expect):
    try:
        done = subprocess.run(argv, capture_output=True, text=True, timeout=TIMEOUT,
                              preexec_fn=cap, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return ["%s: still running after %d s" % (" ".join(argv), TIMEOUT)]
    out = done.stdout + done.stderr
    if done.returncode == 0 or expect not in out:
        return ["%s: exit %d, expected a failure saying %r, got: %s"
                % (" ".join(argv), done.returncode, expect, out.strip()[-400:])]
    return []


if __name__ == "__main__":
    sys.exit(main())
