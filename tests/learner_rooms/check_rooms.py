#!/usr/bin/python3
"""A learner fed by many rooms (skylane-learner --server A --server B --rooms N), over loopback.

  check_rooms.py BIN WORK many         2 servers x 2 rooms train to the end: every episode index
                                       once, every room's episodes counted, each room's own seed
                                       and room episodes 0..n-1, every room's drones on version 1
  check_rooms.py BIN WORK drop-drones  one room's skylane-drone is killed mid-run: that room is
                                       dropped and reported, its episode in flight flown again,
                                       the run finishes on the others
  check_rooms.py BIN WORK drop-server  one of the two servers is killed mid-run: its two rooms
                                       are dropped and reported, the run finishes on the others
  check_rooms.py BIN WORK slow         one room's skylane-drone is stopped (SIGSTOP) mid-run: the
                                       other rooms fly on meanwhile (100 episodes while it flies
                                       none), and after SIGCONT the run finishes
  check_rooms.py BIN WORK stall-server one of the two servers is stopped (SIGSTOP) late in round 1:
                                       the other server's rooms wait at the round's barrier
                                       longer than that server's eviction (5 step timeouts of
                                       0.5 s) without being evicted (they fly their started
                                       episodes out untrained), the stopped server's rooms are
                                       dropped after --step-timeout-ms, the run finishes
  check_rooms.py BIN WORK resume       SIGTERM mid-run: the episodes in flight end, the checkpoint
                                       is written, exit 143; --resume joins the same rooms (now
                                       mid-way through their episodes) and ends the run: every
                                       episode index once
  check_rooms.py BIN WORK single       --rooms 1 writes the same CSV, weights, checkpoint and
                                       evaluation as the single-room learner (--room) on a room
                                       seeded alike

Servers pick their ports (--port 0); every process started is killed at the end. Run with
Debian's /usr/bin/python3 (no package beyond the standard library is needed).
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

BIN, WORK, MODE = sys.argv[1], sys.argv[2], sys.argv[3]
PROCS = []
DEADLINE = time.time() + 150  # each mode ends well within the ctest timeout


def fail(msg):
    print("FAIL:", msg)
    for name in sorted(os.listdir(WORK)):
        if name.endswith(".log"):
            with open(os.path.join(WORK, name), errors="replace") as f:
                lines = f.readlines()
            print("== %s (last 15 lines)" % name)
            sys.stdout.writelines(lines[-15:])
    sys.exit(1)


def start(name, args):
    log = open(os.path.join(WORK, name + ".log"), "w")
    p = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT)
    PROCS.append(p)
    return p


def start_server(name, rooms=(), limits=None):
    cfg = os.path.join(WORK, name + ".json")
    with open(cfg, "w") as f:
        json.dump(dict({"rooms": list(rooms)}, **({"limits": limits} if limits else {})), f)
    out = open(os.path.join(WORK, name + ".port"), "w")
    log = open(os.path.join(WORK, name + ".log"), "w")
    p = subprocess.Popen([os.path.join(BIN, "skylane-server"), "-c", cfg, "--port", "0"],
                         stdout=out, stderr=log)
    PROCS.append(p)
    for _ in range(100):
        with open(os.path.join(WORK, name + ".port")) as f:
            line = f.read().strip()
        if "listening on" in line:
            return p, line.rsplit(" ", 1)[1]
        time.sleep(0.05)
    fail(name + " did not print its port")


def start_drones(name, address, room):
    port = address.rsplit(":", 1)[1]
    return start(name, [os.path.join(BIN, "skylane-drone"), "-p", port, "-r", room,
                        "--drone-ids", "1", "2", "--name", name, "--wait", "60"])


def learner(out, args, timeout=120):
    log = open(os.path.join(WORK, "learner-%s.log" % os.path.basename(out)), "w")
    p = subprocess.Popen([os.path.join(BIN, "skylane-learner")] + args +
                         ["--map", "near-grid9", "--drones", "3", "--learn-starts", "50",
                          "--eval-episodes", "20", "--no-optimal", "--out", out],
                         stdout=log, stderr=subprocess.STDOUT)
    PROCS.append(p)
    return p


def wait(p, what, timeout=None):
    try:
        return p.wait(timeout=max(1, (DEADLINE - time.time()) if timeout is None else timeout))
    except subprocess.TimeoutExpired:
        fail(what + " did not end in time")


def rows(path):
    with open(path) as f:
        lines = f.read().splitlines()
    header = lines[0].split(",")
    return [dict(zip(header, l.split(","))) for l in lines[1:] if l]


def log_of(out):
    with open(os.path.join(WORK, "learner-%s.log" % os.path.basename(out)), errors="replace") as f:
        return f.read()


def check_run(out, rounds, per_round, rooms):
    """Common checks of a multi-room run; returns (summary entry, rooms csv rows)."""
    with open(os.path.join(out, "summary.json")) as f:
        entry = json.load(f)["methods"]["marl-sa"]
    total = rounds * per_round
    csv = rows(os.path.join(out, "marl-sa.csv"))
    episodes = sorted(int(r["episode"]) for r in csv)
    if episodes != list(range(total)):
        fail("marl-sa.csv does not hold every episode index 0..%d once: %d rows" %
             (total - 1, len(episodes)))
    for r in csv:
        if int(r["round"]) != int(r["episode"]) // per_round + 1:
            fail("episode %s in round %s" % (r["episode"], r["round"]))
    reports = entry["rooms"]
    if len(reports) != rooms:
        fail("%d room reports for %d rooms" % (len(reports), rooms))
    if sum(r["episodes"] for r in reports) != total:
        fail("the rooms' episodes add up to %d, not %d" %
             (sum(r["episodes"] for r in reports), total))
    rcsv = rows(os.path.join(out, "marl-sa.rooms.csv"))
    if sorted(int(r["episode"]) for r in rcsv) != list(range(total)):
        fail("marl-sa.rooms.csv does not hold every episode once")
    for rep in reports:
        mine = [r for r in rcsv if r["room"] == rep["name"]]
        if len(mine) != rep["episodes"]:
            fail("room %s: %d rows in rooms.csv, %d in the summary" %
                 (rep["name"], len(mine), rep["episodes"]))
        if any(r["room_seed"] != str(rep["seed"]) for r in mine):
            fail("room %s: a row with another seed" % rep["name"])
    if len({r["seed"] for r in reports}) != rooms:
        fail("rooms share a seed: %s" % [r["seed"] for r in reports])
    return entry, rcsv


def room_episodes_contiguous(rcsv, name):
    eps = [int(r["room_episode"]) for r in rcsv if r["room"] == name]
    return eps == list(range(len(eps)))


def many():
    rounds, per_round = 2, 150
    _, a = start_server("serverA")
    _, b = start_server("serverB")
    servers = [a, b]
    for k in range(4):
        start_drones("drones-%d" % k, servers[k % 2], "t-%d" % k)
    out = os.path.join(WORK, "many")
    p = learner(out, ["--server", a, "--server", b, "--rooms", "4", "--room", "t",
                      "--rounds", str(rounds), "--episodes-per-round", str(per_round)])
    if wait(p, "the learner") != 0:
        fail("the learner exited with %d" % p.returncode)
    entry, rcsv = check_run(out, rounds, per_round, 4)
    for k, rep in enumerate(entry["rooms"]):
        if rep["name"] != "t-%d" % k or rep["server"] != servers[k % 2]:
            fail("room %d is %s on %s" % (k, rep["name"], rep["server"]))
        if rep["dropped"] is not None or not rep["created"] or rep["episodes"] <= 0:
            fail("room %s: %s" % (rep["name"], rep))
        if not room_episodes_contiguous(rcsv, rep["name"]):
            fail("room %s did not fly its room episodes 0..n-1 in order" % rep["name"])
        # One skylane-drone flies both drones and reports once per update; round 1's search
        # policy may leave before it joined: round 2's network at least.
        if rep["policy_accepted"] < 1:
            fail("room %s: %d policy reports accepted" % (rep["name"], rep["policy_accepted"]))
        with open(os.path.join(WORK, "drones-%d.log" % k), errors="replace") as f:
            if "now flying skylane.dqn.v1 version 1" not in f.read():
                fail("room %s's drones did not switch to the round-2 network" % rep["name"])
    if entry["rooms"][0]["seed"] != 1:
        fail("room 0's seed is %s, not the run's seed 1" % entry["rooms"][0]["seed"])
    print("many: 4 rooms on 2 servers, episodes per room:",
          [r["episodes"] for r in entry["rooms"]])


def wait_rows(out, room, n, procs):
    path = os.path.join(out, "marl-sa.rooms.csv")
    while time.time() < DEADLINE:
        if os.path.exists(path):
            with open(path) as f:
                if sum(1 for l in f if (",%s," % room) in l) >= n:
                    return
        for p in procs:
            if p.poll() is not None:
                fail("the learner ended (%d) before room %s flew %d episodes" %
                     (p.returncode, room, n))
        time.sleep(0.02)
    fail("room %s did not fly %d episodes in time" % (room, n))


def drop(kind):
    rounds, per_round = 2, 1500
    serverA, a = start_server("serverA")
    serverB, b = start_server("serverB")
    servers = [a, b]
    drones = [start_drones("drones-%d" % k, servers[k % 2], "t-%d" % k) for k in range(4)]
    out = os.path.join(WORK, kind)
    p = learner(out, ["--server", a, "--server", b, "--rooms", "4", "--room", "t",
                      "--rounds", str(rounds), "--episodes-per-round", str(per_round),
                      "--step-timeout-ms", "5000"])
    if kind == "drop-drones":
        watched = "t-0"
        wait_rows(out, watched, 20, [p])
        drones[0].send_signal(signal.SIGKILL)
        dropped = {"t-0"}
    else:
        watched = "t-1"
        wait_rows(out, watched, 20, [p])
        serverB.send_signal(signal.SIGKILL)
        dropped = {"t-1", "t-3"}
    if wait(p, "the learner") != 0:
        fail("the learner exited with %d" % p.returncode)
    entry, rcsv = check_run(out, rounds, per_round, 4)
    for rep in entry["rooms"]:
        if rep["name"] in dropped:
            if rep["dropped"] is None:
                fail("room %s was not reported dropped" % rep["name"])
            if rep["episodes"] < (20 if rep["name"] == watched else 0) or \
                    rep["episodes"] >= rounds * per_round:
                fail("room %s flew %d episodes" % (rep["name"], rep["episodes"]))
        elif rep["dropped"] is not None:
            fail("room %s dropped too: %s" % (rep["name"], rep["dropped"]))
    if entry["rooms_alive"] != 4 - len(dropped):
        fail("rooms_alive %s" % entry["rooms_alive"])
    log = log_of(out)
    for name in dropped:
        if ("room %s on" % name) not in log or "dropped after" not in log:
            fail("the learner's log does not report room %s dropped" % name)
    # The survivors still got round 2's network.
    for k in range(4):
        if "t-%d" % k in dropped:
            continue
        with open(os.path.join(WORK, "drones-%d.log" % k), errors="replace") as f:
            if "now flying skylane.dqn.v1 version 1" not in f.read():
                fail("room t-%d's drones did not switch to the round-2 network" % k)
    print("%s: dropped %s; episodes per room: %s; reasons: %s" %
          (kind, sorted(dropped), [r["episodes"] for r in entry["rooms"]],
           [r["dropped"] for r in entry["rooms"] if r["dropped"]]))


def counts(out):
    with open(os.path.join(out, "marl-sa.rooms.csv")) as f:
        rs = [l.split(",")[1] for l in f.read().splitlines()[1:] if l.count(",") >= 7]
    return {k: rs.count("t-%d" % k) for k in range(4)}


def slow():
    rounds, per_round = 2, 1500
    _, a = start_server("serverA")
    _, b = start_server("serverB")
    servers = [a, b]
    drones = [start_drones("drones-%d" % k, servers[k % 2], "t-%d" % k) for k in range(4)]
    out = os.path.join(WORK, "slow")
    p = learner(out, ["--server", a, "--server", b, "--rooms", "4", "--room", "t",
                      "--rounds", str(rounds), "--episodes-per-round", str(per_round)])
    wait_rows(out, "t-0", 20, [p])
    drones[0].send_signal(signal.SIGSTOP)
    time.sleep(0.05)  # what was in the pipe when it stopped arrives
    before = counts(out)
    while time.time() < DEADLINE:
        now = counts(out)
        if sum(now[k] - before[k] for k in (1, 2, 3)) >= 100:
            break
        if p.poll() is not None:
            fail("the learner ended (%d) while room t-0 was stopped" % p.returncode)
        time.sleep(0.02)
    else:
        fail("the other rooms did not fly 100 episodes while room t-0 was stopped")
    if now[0] - before[0] > 1:
        fail("room t-0 flew %d episodes while its drones were stopped" % (now[0] - before[0]))
    drones[0].send_signal(signal.SIGCONT)
    if wait(p, "the learner") != 0:
        fail("the learner exited with %d" % p.returncode)
    entry, _ = check_run(out, rounds, per_round, 4)
    print("slow: while t-0 was stopped the others flew %s episodes, t-0 %d; at the end: %s" %
          ([now[k] - before[k] for k in (1, 2, 3)], now[0] - before[0],
           [(r["episodes"], r["dropped"]) for r in entry["rooms"]]))


def stall_server():
    rounds, per_round = 2, 400
    _, a = start_server("serverA", limits={"step_timeout_ms": 500})
    serverB, b = start_server("serverB")
    servers = [a, b]
    drones = [start_drones("drones-%d" % k, servers[k % 2], "t-%d" % k) for k in range(4)]
    out = os.path.join(WORK, "stall-server")
    p = learner(out, ["--server", a, "--server", b, "--rooms", "4", "--room", "t",
                      "--rounds", str(rounds), "--episodes-per-round", str(per_round),
                      "--step-timeout-ms", "6000"])
    path = os.path.join(out, "marl-sa.rooms.csv")
    while time.time() < DEADLINE:  # three quarters of round 1
        if os.path.exists(path) and sum(1 for _ in open(path)) > 3 * per_round // 4:
            break
        if p.poll() is not None:
            fail("the learner ended (%d) early" % p.returncode)
        time.sleep(0.01)
    serverB.send_signal(signal.SIGSTOP)
    try:
        rc = wait(p, "the learner")
    finally:
        serverB.send_signal(signal.SIGCONT)
    if rc != 0:
        fail("the learner exited with %d" % rc)
    entry, _ = check_run(out, rounds, per_round, 4)
    dropped = sorted(r["name"] for r in entry["rooms"] if r["dropped"])
    if dropped != ["t-1", "t-3"]:
        fail("dropped %s, not the stopped server's rooms t-1, t-3" % dropped)
    skipped = sum(r["skipped"] for r in entry["rooms"] if r["name"] in ("t-0", "t-2"))
    if skipped < 1:
        fail("the waiting rooms flew no episode out at the barrier")
    print("stall-server: dropped %s; the other rooms flew %d episodes out while waiting; %s" %
          (dropped, skipped, [(r["name"], r["episodes"], r["skipped"]) for r in entry["rooms"]]))


def resume():
    rounds, per_round = 2, 1500
    _, a = start_server("serverA")
    for k in range(2):
        start_drones("drones-%d" % k, a, "t-%d" % k)
    out = os.path.join(WORK, "resume")
    flags = ["--server", a, "--rooms", "2", "--room", "t", "--rounds", str(rounds),
             "--episodes-per-round", str(per_round)]
    p = learner(out, flags)
    wait_rows(out, "t-0", 100, [p])
    p.send_signal(signal.SIGTERM)
    if wait(p, "the stopped learner") != 143:
        fail("the stopped learner exited with %d, not 143" % p.returncode)
    first = log_of(out)
    if "stopped by signal 15" not in first:
        fail("the learner did not log its stop")
    p = learner(out, flags + ["--resume"])
    if wait(p, "the resumed learner") != 0:
        fail("the resumed learner exited with %d" % p.returncode)
    if "resumed at episode" not in log_of(out):
        fail("the learner did not resume")
    csv = rows(os.path.join(out, "marl-sa.csv"))
    if sorted(int(r["episode"]) for r in csv) != list(range(rounds * per_round)):
        fail("after the resume marl-sa.csv does not hold every episode index once")
    with open(os.path.join(out, "summary.json")) as f:
        entry = json.load(f)["methods"]["marl-sa"]
    if any(r["dropped"] or r["created"] for r in entry["rooms"]):
        fail("the resumed run did not fly on in the joined rooms: %s" % entry["rooms"])
    print("resume: stopped, resumed in the same rooms, %d episodes" % len(csv))


def single():
    rounds, per_round = 2, 60
    results = {}
    for name, room, extra in (("old", "train", ["--room", "train"]),
                              ("rooms1", "train-0", ["--rooms", "1", "--room", "train"])):
        server, addr = start_server("server-" + name, [
            {"name": room, "map": "near-grid9", "num_drones": 3, "seed": 1}])
        d1 = start(name + "-droneA", [os.path.join(BIN, "skylane-drone"), "-p",
                                      addr.rsplit(":", 1)[1], "-r", room, "--drone-ids", "1",
                                      "--name", "droneA"])
        d2 = start(name + "-droneB", [os.path.join(BIN, "skylane-drone"), "-p",
                                      addr.rsplit(":", 1)[1], "-r", room, "--drone-ids", "2",
                                      "--name", "droneB"])
        out = os.path.join(WORK, name)
        p = learner(out, ["--server", addr, "--rounds", str(rounds), "--episodes-per-round",
                          str(per_round)] + extra)
        if wait(p, "the %s learner" % name) != 0:
            fail("the %s learner exited with %d" % (name, p.returncode))
        for q in (d1, d2, server):
            q.kill()
            q.wait()
        results[name] = out
    old, new = results["old"], results["rooms1"]
    for f in ("marl-sa.csv", "marl-sa.weights", "marl-sa.round1.weights", "marl-sa.round2.weights",
              "marl-sa.ckpt"):
        with open(os.path.join(old, f), "rb") as x, open(os.path.join(new, f), "rb") as y:
            if x.read() != y.read():
                fail("%s differs between the single-room learner and --rooms 1" % f)
    with open(os.path.join(old, "summary.json")) as x, open(os.path.join(new, "summary.json")) as y:
        a, b = json.load(x), json.load(y)
    ma, mb = a["methods"]["marl-sa"], b["methods"]["marl-sa"]
    for m in (ma, mb):
        m.pop("train_seconds")
    mb.pop("rooms")
    mb.pop("rooms_alive")
    if ma != mb or a["seed"] != b["seed"]:
        fail("summary.json differs: %s vs %s" % (ma, mb))
    print("single: --rooms 1 = the single-room learner (CSV, weights, checkpoint, evaluation)")


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    try:
        {"many": many, "drop-drones": lambda: drop("drop-drones"),
         "drop-server": lambda: drop("drop-server"), "slow": slow, "stall-server": stall_server, "resume": resume, "single": single}[MODE]()
    finally:
        for p in PROCS:
            if p.poll() is None:
                p.kill()
        for p in PROCS:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass


main()
