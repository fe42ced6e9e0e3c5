#!/usr/bin/python3
"""A networked skylane-learner whose skylane-server is stopped (SIGSTOP: the socket stays open,
nothing arrives) gives up after --step-timeout-ms with a message naming the server and the
deadline, and exits 1, instead of waiting for ever. Before the room's first episode (the room
waits for all its drones) there is no deadline: the learner started first waits for its drones."""
import os
import re
import shutil
import signal
import subprocess
import sys
import time

BIN, WORK = sys.argv[1], sys.argv[2]
DEADLINE_MS = 1500


def wait_for(pred, seconds):
    end = time.time() + seconds
    while time.time() < end:
        if pred():
            return True
        time.sleep(0.05)
    return pred()


def read(path):
    try:
        with open(path, errors="replace") as f:
            return f.read()
    except FileNotFoundError:
        return ""


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    cfg = os.path.join(WORK, "cfg.json")
    with open(cfg, "w") as f:
        f.write('{"rooms": [{"name": "train", "map": "near-grid9", "num_drones": 3, "seed": 1}]}')
    server_out, server_err = os.path.join(WORK, "server.out"), os.path.join(WORK, "server.err")
    learner_err = os.path.join(WORK, "learner.err")
    with open(server_out, "w") as so, open(server_err, "w") as se:
        server = subprocess.Popen([os.path.join(BIN, "skylane-server"), "-c", cfg, "--port", "0"],
                                  stdout=so, stderr=se)
    learner = None
    drones = []
    try:
        if not wait_for(lambda: re.search(r"listening on 127\.0\.0\.1:(\d+)\n", read(server_out)),
                        30):
            print("FAIL: the server did not start:", read(server_err)[-2000:])
            return 1
        port = re.search(r"listening on 127\.0\.0\.1:(\d+)\n", read(server_out)).group(1)
        with open(learner_err, "w") as le:
            learner = subprocess.Popen(
                [os.path.join(BIN, "skylane-learner"), "--server", "127.0.0.1:" + port,
                 "--room", "train", "--rounds", "1", "--episodes-per-round", "1000000",
                 "--eval-episodes", "1", "--no-optimal", "--out", os.path.join(WORK, "out"),
                 "--step-timeout-ms", str(DEADLINE_MS)],
                stdout=subprocess.DEVNULL, stderr=le)
        # The room starts once all three drones are claimed. The learner waits for that without
        # a deadline: two skylane-drone processes join well after it has passed.
        if not wait_for(lambda: "waiting for the room's first episode" in read(learner_err)
                        or learner.poll() is not None, 60):
            print("FAIL: the learner does not wait for the room:", read(learner_err)[-2000:])
            return 1
        time.sleep(2 * DEADLINE_MS / 1000)
        for d in ("1", "2"):
            with open(os.path.join(WORK, "drone%s.log" % d), "w") as log:
                drones.append(subprocess.Popen(
                    [os.path.join(BIN, "skylane-drone"), "-p", port, "-r", "train",
                     "--drone-ids", d, "--name", "drone" + d], stdout=log, stderr=log))
        # Training runs: the room has finished a few episodes with the learner flying drone 0.
        if not wait_for(lambda: "room train: episode 3 " in read(server_err)
                        or learner.poll() is not None, 60):
            print("FAIL: the room did not fly 3 episodes:", read(learner_err)[-2000:],
                  read(server_err)[-2000:])
            return 1
        if learner.poll() is not None:
            print("FAIL: the learner exited", learner.returncode, "before the server was stopped:",
                  read(learner_err)[-2000:])
            return 1
        server.send_signal(signal.SIGSTOP)
        t0 = time.time()
        try:
            rc = learner.wait(timeout=60)
        except subprocess.TimeoutExpired:
            print("FAIL: the learner still waits 60 s after its server was stopped "
                  "(deadline", DEADLINE_MS, "ms):", read(learner_err)[-2000:])
            return 1
        waited = time.time() - t0
        err = read(learner_err)
        failures = 0
        if rc != 1:
            print("FAIL: exit code", rc, "expected 1:", err[-2000:])
            failures += 1
        server_name = "127.0.0.1:" + port
        line = next((l for l in err.splitlines() if "--step-timeout-ms" in l), "")
        if server_name not in line or str(DEADLINE_MS) + " ms" not in line:
            print("FAIL: no message naming the server", server_name, "and the deadline",
                  DEADLINE_MS, "ms:", err[-2000:])
            failures += 1
        if failures:
            return 1
        print("exit 1 after %.1f s: %s" % (waited, line.strip()))
        print("PASS")
        return 0
    finally:
        if learner is not None and learner.poll() is None:
            learner.kill()
            learner.wait()
        server.send_signal(signal.SIGCONT)
        server.kill()
        server.wait()
        for d in drones:
            d.kill()
            d.wait()


if __name__ == "__main__":
    sys.exit(main())
