#!/usr/bin/python3
"""Training throughput of a learner fed by many rooms, on loopback (docs/SCALE_OUT.md).

  rooms_bench.py BIN_DIR [--map aoba43] [--episodes-per-round 500] [--configs local,1,r1,r4x2]

Each configuration trains MARL-SA for 2 rounds x E episodes (seed 1, 3 drones) and prints one
JSON line with the learner's own train_seconds (summary.json) and episodes per second:
  local   skylane-learner --local (in process)
  1       the single-room networked learner: one server, one room, two skylane-drone processes
          of one drone each (as tools/bench/train_bench.sh)
  1p      the same with one skylane-drone process flying both other drones
  rN      --rooms N on one server, one skylane-drone process per room flying its two drones
  rNxS    --rooms N round-robin over S servers
Every process is started here and killed at the end. Run under `nice -n 10` on a shared machine.
"""
import argparse
import json
import os
import resource
import shutil
import subprocess
import tempfile
import time

ap = argparse.ArgumentParser()
ap.add_argument("bin")
ap.add_argument("--map", default="aoba43")
ap.add_argument("--episodes-per-round", type=int, default=500)
ap.add_argument("--configs", default="local,1,r1,r4x2")
ap.add_argument("--extra", default="", help="more learner flags, one string")
args = ap.parse_args()
BIN = args.bin
tmp = tempfile.mkdtemp(prefix="rooms-bench-")
procs = []


def server(name, rooms):
    cfg = os.path.join(tmp, name + ".json")
    with open(cfg, "w") as f:
        json.dump({"rooms": rooms}, f)
    out = os.path.join(tmp, name + ".out")
    p = subprocess.Popen([os.path.join(BIN, "skylane-server"), "-c", cfg, "--port", "0",
                          "--log-level", "warn"], stdout=open(out, "w"),
                         stderr=subprocess.DEVNULL)
    procs.append(p)
    for _ in range(100):
        line = open(out).read().strip()
        if "listening on" in line:
            return line.rsplit(" ", 1)[1]
        time.sleep(0.05)
    raise RuntimeError(name + " did not start")


def drones(addr, room, ids):
    p = subprocess.Popen([os.path.join(BIN, "skylane-drone"), "-p", addr.rsplit(":", 1)[1],
                          "-r", room, "--drone-ids"] + [str(i) for i in ids] +
                         ["--log-level", "warn", "--wait", "60"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    procs.append(p)


def run(config):
    out = os.path.join(tmp, "out-" + config)
    learner = [os.path.join(BIN, "skylane-learner"), "--map", args.map, "--drones", "3",
               "--method", "marl-sa", "--rounds", "2", "--episodes-per-round",
               str(args.episodes_per_round), "--seed", "1", "--eval-episodes", "1",
               "--no-optimal", "--checkpoint-every", "0", "--out", out] + args.extra.split()
    room = {"map": args.map, "num_drones": 3, "seed": 1}
    if config == "local":
        learner.append("--local")
    elif config in ("1", "1p"):
        addr = server("s-" + config, [dict(room, name="train")])
        if config == "1":
            drones(addr, "train", [1])
            drones(addr, "train", [2])
        else:
            drones(addr, "train", [1, 2])
        learner += ["--server", addr, "--room", "train"]
    else:
        n, _, s = config[1:].partition("x")
        n, s = int(n), int(s or 1)
        addrs = [server("s%d-%s" % (j, config), []) for j in range(s)]
        for k in range(n):
            drones(addrs[k % s], "b-%d" % k, [1, 2])
        for a in addrs:
            learner += ["--server", a]
        learner += ["--rooms", str(n), "--room", "b"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.time()
    rc = subprocess.call(learner, stdout=subprocess.DEVNULL,
                         stderr=open(os.path.join(tmp, "learner-%s.log" % config), "w"))
    wall = time.time() - start
    mid = resource.getrusage(resource.RUSAGE_CHILDREN)  # the learner's alone (the only one waited)
    for p in procs:
        p.kill()
        p.wait()
    procs.clear()
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    # CPU of every process of the run (learner, servers, drones): what the 2 cores had to give.
    cpu_user = after.ru_utime - before.ru_utime
    cpu_sys = after.ru_stime - before.ru_stime
    row = {"config": config, "map": args.map, "rc": rc, "process_wall_s": round(wall, 2),
           "cpu_user_s": round(cpu_user, 2), "cpu_sys_s": round(cpu_sys, 2),
           "cores_busy": round((cpu_user + cpu_sys) / wall, 2),
           "learner_cpu_s": round(mid.ru_utime + mid.ru_stime - before.ru_utime - before.ru_stime,
                                  2),
           "load_avg_1min": os.getloadavg()[0]}
    try:
        s = json.load(open(os.path.join(out, "summary.json")))["methods"]["marl-sa"]
        row.update({"episodes": s["train_episodes"], "train_s": round(s["train_seconds"], 3),
                    "episodes_per_s": round(s["train_episodes"] / s["train_seconds"], 1),
                    "s_per_1000_episodes": round(s["train_seconds"] * 1000 / s["train_episodes"],
                                                 3),
                    "updates": s["updates"], "goal_rate": s["goal_rate"]})
        if "rooms" in s:
            row["room_episodes"] = [r["episodes"] for r in s["rooms"]]
    except (OSError, KeyError, ValueError) as e:
        row["not_measured"] = str(e)
    print(json.dumps(row), flush=True)


try:
    for c in args.configs.split(","):
        run(c)
finally:
    for p in procs:
        p.kill()
    shutil.rmtree(tmp, ignore_errors=True)
