#!/usr/bin/python3
"""Drone-steps per second of skylane.drp.VectorEnv from Python (random available actions chosen
vectorised in numpy from infos["legal_actions"]), beside the single-env drop-in
(skylane.drp.DrpEnv, actions through get_avail_agent_actions and random.choice).

  PYTHONPATH=build/python nice -n 10 /usr/bin/python3 tools/bench/drp_vector_bench.py \
      [--map map_shibuya] [--drones 8] [--envs 256] [--threads 1 2] [--seconds 3] [--repeat 5]

Prints per configuration the median (and min..max) of --repeat runs, wall clock and the
process's CPU time, and the load average. Needs /usr/bin/python3 (numpy, the skylane module).
"""

import argparse
import os
import random
import statistics
import time

import numpy as np

import skylane.drp
from skylane.drp.vector_env import random_actions


def run_vector(args, threads):
    env = skylane.drp.VectorEnv(args.envs, map=args.map, drones=args.drones, seed=1,
                                num_threads=threads)
    rng = np.random.default_rng(0)
    _, infos = env.reset()
    for _ in range(20):  # warm-up
        _, _, _, infos = env.step(random_actions(infos, rng))
    steps = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < args.seconds:
        for _ in range(10):
            _, _, _, infos = env.step(random_actions(infos, rng))
        steps += 10
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    drone_steps = steps * args.envs * args.drones
    return drone_steps / wall, drone_steps / cpu


def run_dropin(args):
    env = skylane.drp.make(f"drp_env:drp-{args.drones}agent_{args.map}-v2")
    rng = random.Random(0)
    env.reset()
    steps = 0
    t0, c0 = time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < args.seconds:
        actions = [rng.choice(env.get_avail_agent_actions(i, env.n_actions)[1])
                   for i in range(env.agent_num)]
        _, _, dones, _ = env.step(actions)
        steps += 1
        if all(dones):
            env.reset()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return steps * args.drones / wall, steps * args.drones / cpu


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--map", default="map_shibuya")
    p.add_argument("--drones", type=int, default=8)
    p.add_argument("--envs", type=int, default=256)
    p.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    p.add_argument("--seconds", type=float, default=3.0)
    p.add_argument("--repeat", type=int, default=5)
    args = p.parse_args()
    print(f"{args.map}, {args.drones} drones, {args.envs} worlds, {args.seconds} s per run, "
          f"median of {args.repeat}; load average before {os.getloadavg()}")
    configs = [(f"VectorEnv, {t} thread(s)", lambda t=t: run_vector(args, t))
               for t in args.threads]
    configs.append(("drop-in DrpEnv, 1 env", lambda: run_dropin(args)))
    results = {name: [] for name, _ in configs}
    for _ in range(args.repeat):  # interleaved, so a load change hits every configuration
        for name, fn in configs:
            results[name].append(fn())
    for name, runs in results.items():
        wall = sorted(r[0] for r in runs)
        cpu = sorted(r[1] for r in runs)
        print(f"{name:28s} drone-steps/s wall {statistics.median(wall) / 1e6:6.3f} M "
              f"({wall[0] / 1e6:.3f}..{wall[-1] / 1e6:.3f}), per CPU second "
              f"{statistics.median(cpu) / 1e6:6.3f} M")
    print(f"load average after {os.getloadavg()}")


if __name__ == "__main__":
    main()
