#!/usr/bin/python3
"""Python-side throughput of skylane: VectorEnv (batched, in process), ParallelEnv.step (one world
in process) and the same ParallelEnv behind a skylane-server on loopback. Random valid actions
chosen in Python; every figure is the median of --repeats timed runs.

    PYTHONPATH=build/python /usr/bin/python3 tools/bench/python_env_bench.py [--json out.json]
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", os.path.join(ROOT, "build", "python")))
import skylane  # noqa: E402


def vector_env(args, threads, batch=None):
    env = skylane.VectorEnv(args.envs, map=args.map, drones=args.drones, num_threads=threads,
                            batch_size=batch)
    rng = np.random.default_rng(0)
    obs, infos = env.reset(seed=1)
    runs = []
    for _ in range(args.repeats):
        t = time.perf_counter()
        if batch is None:
            for _ in range(args.calls):
                obs, rewards, terms, truncs, infos = env.step(skylane.random_actions(infos, rng))
            drone_steps = args.calls * args.envs * args.drones
        else:  # EnvPool style: keep every world in flight, act on whichever batch comes back
            env.send(skylane.random_actions(infos, rng))
            for _ in range(args.calls):
                obs, rewards, terms, truncs, infos = env.recv()
                env.send(skylane.random_actions(infos, rng), infos["env_id"])
            obs, rewards, terms, truncs, infos = env.recv()
            while True:  # drain
                try:
                    env.recv()
                except RuntimeError:
                    break
            drone_steps = (args.calls + 1) * batch * args.drones
            obs, infos = env.reset()
        runs.append(drone_steps / (time.perf_counter() - t))
    return statistics.median(runs)


def parallel_steps(env, steps, rng, state):
    """Seconds spent inside env.step over `steps` steps (random valid actions chosen outside).
    The episode goes on from the previous run (a server room's episode cannot be skipped)."""
    obs, infos = state
    spent = 0.0
    clock = time.perf_counter
    for _ in range(steps):
        if not env.agents:
            obs, infos = env.reset()
        actions = {}
        for a in env.agents:
            legal = np.flatnonzero(infos[a]["action_mask"])
            actions[a] = int(legal[rng.integers(legal.size)])
        t = clock()
        obs, rewards, terms, truncs, infos = env.step(actions)
        spent += clock() - t
    state[:] = [obs, infos]
    return spent


def timer_overhead(n=100000):
    clock = time.perf_counter
    spent = 0.0
    for _ in range(n):
        t = clock()
        spent += clock() - t
    return spent / n


def parallel_env(args, env, steps):
    rng = np.random.default_rng(0)
    state = list(env.reset(seed=1))
    overhead = timer_overhead()
    runs = [parallel_steps(env, steps, rng, state) / steps - overhead
            for _ in range(args.repeats)]
    return statistics.median(runs) * 1e6


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--map", default="aoba43")
    p.add_argument("--drones", type=int, default=3)
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--calls", type=int, default=2000, help="VectorEnv calls per timed run")
    p.add_argument("--steps", type=int, default=20000, help="ParallelEnv steps per timed run")
    p.add_argument("--net-steps", type=int, default=3000, help="network steps per timed run")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--server", default=os.path.join(ROOT, "build", "bin", "skylane-server"))
    p.add_argument("--json")
    args = p.parse_args()
    out = {"map": args.map, "drones": args.drones, "envs": args.envs, "repeats": args.repeats}
    for threads in (1, 2):
        key = "vector_env_drone_steps_per_s_%dthreads" % threads
        out[key] = vector_env(args, threads)
        print("VectorEnv %d x %d drones %s, %d thread(s), step(): %.3g drone-steps/s"
              % (args.envs, args.drones, args.map, threads, out[key]), flush=True)
    out["vector_env_send_recv_drone_steps_per_s_2threads_batch32"] = vector_env(args, 2, 32)
    print("VectorEnv send/recv, 2 threads, batch 32: %.3g drone-steps/s"
          % out["vector_env_send_recv_drone_steps_per_s_2threads_batch32"], flush=True)
    local = skylane.ParallelEnv(map=args.map, drones=args.drones)
    out["parallel_env_step_us"] = parallel_env(args, local, args.steps)
    print("ParallelEnv.step in process, %d drones: %.2f us" % (args.drones,
                                                              out["parallel_env_step_us"]),
          flush=True)
    server = subprocess.Popen([args.server, "--port", "0", "--log-level", "warn"],
                              stdout=subprocess.PIPE, text=True)
    try:
        line = server.stdout.readline()
        port = int(line.strip().rsplit(":", 1)[1])
        net = skylane.ParallelEnv(server="127.0.0.1:%d" % port, room="bench", create=True,
                                  map=args.map, drones=args.drones)
        out["network_parallel_env_step_us"] = parallel_env(args, net, args.net_steps)
        net.close()
    finally:
        server.terminate()
        server.wait(timeout=10)
    print("ParallelEnv.step over the network (loopback, default blocking server), %d drones: "
          "%.1f us" % (args.drones, out["network_parallel_env_step_us"]), flush=True)
    for k in ("parallel_env_step_us", "network_parallel_env_step_us"):
        out[k.replace("_step_us", "_drone_steps_per_s")] = args.drones * 1e6 / out[k]
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
