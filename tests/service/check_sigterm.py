#!/usr/bin/python3
"""skylane-server on SIGTERM, the real binary: /readyz turns 503 while /healthz stays 200, the
episode running finishes (none is cut: the log's drain line says 0 cut), the drone process gets
its goodbye and exits 0, the server exits 0. A second SIGTERM during a drain (a drone stopped with
SIGSTOP holds its episode) exits at once with status 1. About 5 s.

    check_sigterm.py BIN_DIR WORK_DIR
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from service_support import Server, get, stop_all  # noqa: E402

BIN, WORK = sys.argv[1], sys.argv[2]


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


def wait_for(predicate, seconds, what):
    deadline = time.time() + seconds
    while not predicate():
        if time.time() > deadline:
            fail("timed out waiting for " + what)
        time.sleep(0.05)


def drone(server, name, *args):
    log = open(os.path.join(WORK, name + ".log"), "w")
    return subprocess.Popen([os.path.join(BIN, "skylane-drone"), "--port", str(server.port),
                             "--room", "a", "--name", name] + list(args),
                            stdout=log, stderr=subprocess.STDOUT), log.name


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    rooms = os.path.join(WORK, "rooms.json")
    with open(rooms, "w") as f:
        json.dump({"drain_seconds": 30, "limits": {"step_timeout_ms": 60000},
                   "rooms": [{"name": "a", "map": "aoba18", "num_drones": 3, "seed": 3}]}, f)

    # 1. The drain: episodes finish, the drone is told goodbye, both exit 0.
    server = Server(BIN, WORK, ["--config", rooms], name="drain")
    procs = [server.proc]
    try:
        d, d_log = drone(server, "flier", "--drones", "3")
        procs.append(d)
        wait_for(lambda: "room a: episode 0 " in server.text(), 30, "the first episode")
        if get(server.metrics_url("/readyz"))[0] != 200:
            fail("not ready before SIGTERM")
        server.proc.send_signal(signal.SIGTERM)
        try:
            rc = server.proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            fail("the server did not drain within 30 s:\n" + server.text()[-2000:])
        log = server.text()
        if rc != 0:
            fail("the drained server exited %d:\n%s" % (rc, log[-2000:]))
        m = re.search(r"drain \(SIGTERM\): (\d+) episode\(s\) finished, (\d+) cut", log)
        if not m or m.group(2) != "0":
            fail("expected a drain line with 0 episodes cut:\n" + log[-2000:])
        if "shutting down (SIGTERM)" not in log:
            fail("no shutdown line:\n" + log[-2000:])
        drc = d.wait(timeout=20)
        with open(d_log) as f:
            out = f.read()
        if drc != 0 or "server shutting down: SIGTERM" not in out:
            fail("the drone (exit %s) did not get the goodbye:\n%s" % (drc, out))
        print("drain: %s episode(s) finished, 0 cut; server and drone exited 0" % m.group(1))
    finally:
        stop_all(procs)

    # 2. A second SIGTERM exits at once.
    server = Server(BIN, WORK, ["--config", rooms], name="twice")
    procs = [server.proc]
    try:
        d, _ = drone(server, "stalled", "--drones", "3")
        procs.append(d)
        wait_for(lambda: "room a: episode 0 " in server.text(), 30, "the first episode")
        d.send_signal(signal.SIGSTOP)  # its episode cannot finish (60 s step timeout)
        time.sleep(0.2)
        server.proc.send_signal(signal.SIGTERM)
        wait_for(lambda: "draining (SIGTERM)" in server.text(), 10, "the drain")
        status, body = get(server.metrics_url("/readyz"))
        if status != 503 or "draining: yes" not in body:
            fail("/readyz while draining: %d %r" % (status, body))
        if get(server.metrics_url("/healthz"))[0] != 200:
            fail("/healthz must stay 200 while draining")
        if server.proc.poll() is not None:
            fail("the server exited before its episode finished")
        t0 = time.time()
        server.proc.send_signal(signal.SIGTERM)
        try:
            rc = server.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            fail("a second SIGTERM did not exit at once")
        if rc != 1:
            fail("a second SIGTERM: exit %d, expected 1:\n%s" % (rc, server.text()[-2000:]))
        print("second SIGTERM: exited %d in %.2f s" % (rc, time.time() - t0))
        d.send_signal(signal.SIGCONT)
    finally:
        stop_all(procs)
    print("PASS")


if __name__ == "__main__":
    main()
