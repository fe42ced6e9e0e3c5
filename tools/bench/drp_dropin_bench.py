#!/usr/bin/python3
"""Steps per second of the Python drop-in skylane.drp, in process, with the workload the
reference drp_env was timed with: every drone picks uniformly among
env.get_avail_agent_actions(i, env.n_actions)[1] (random.choice, wait included) every step, and
a new random task (distinct starts and goals) whenever an episode ends, inside the timed loop.

It also times the parts of one step on their own (env.step with fixed actions, one
get_avail_agent_actions call, the random choice), so one sees where the time goes. Every figure is
the median of --repeats runs; process CPU time and wall time are both reported.

    PYTHONPATH=build/python /usr/bin/python3 tools/bench/drp_dropin_bench.py [--steps 300000]
        [--maps map_3x3,map_aoba00] [--drones 3] [--json out.json] [--server HOST:PORT]
"""

import argparse
import json
import os
import random
import statistics
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", os.path.join(ROOT, "build", "python")))
import skylane.drp  # noqa: E402

REFERENCE = {"map_3x3": 7300, "map_aoba00": 4200}  # steps/s of drp_env (the figures)


def random_loop(map_name, drones, steps, seed, server=None):
    """The reference's workload; returns (steps, cpu seconds, wall seconds, episodes). With
    `server`, the env is a DRP room of that skylane-server (one room, its drawn tasks)."""
    rng = random.Random(seed)
    n = skylane.drp.make(f"drp-1agent_{map_name}-v2", start_ori_array=[0], goal_array=[1]).n_nodes
    tasks = [rng.sample(range(n), 2 * drones) for _ in range(1 if server else 64)]
    envs = [skylane.drp.make(f"drp_env:drp-{drones}agent_{map_name}-v2", server=server,
                             start_ori_array=[] if server else t[:drones],
                             goal_array=[] if server else t[drones:]) for t in tasks]
    agents = range(drones)
    choice = rng.choice
    episodes = 0
    c0, w0 = time.process_time(), time.perf_counter()
    env = envs[0]
    env.reset()
    done = [False]
    for _ in range(steps):
        if all(done):
            episodes += 1
            env = envs[episodes % len(envs)]
            env.reset()
        avail = env.get_avail_agent_actions
        n_actions = env.n_actions
        actions = [choice(avail(i, n_actions)[1]) for i in agents]
        _obs, _rewards, done, _info = env.step(actions)
    return steps, time.process_time() - c0, time.perf_counter() - w0, episodes


def part_times(map_name, drones, calls):
    """Microseconds per call of env.step (drones waiting in place: no episode ends early), of
    get_avail_agent_actions and of the random choice over its list."""
    env = skylane.drp.make(f"drp_env:drp-{drones}agent_{map_name}-v2",
                           start_ori_array=list(range(drones)),
                           goal_array=list(range(drones, 2 * drones)), time_limit=10 ** 9)
    env.reset()
    waits = list(range(drones))
    t = time.process_time()
    for _ in range(calls):
        env.step(waits)
    step_us = (time.process_time() - t) / calls * 1e6
    t = time.process_time()
    for _ in range(calls):
        env.get_avail_agent_actions(0, env.n_actions)
    avail_us = (time.process_time() - t) / calls * 1e6
    lst = env.get_avail_agent_actions(0, env.n_actions)[1]
    rng = random.Random(0)
    t = time.process_time()
    for _ in range(calls):
        rng.choice(lst)
    choice_us = (time.process_time() - t) / calls * 1e6
    return step_us, avail_us, choice_us


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--maps", default="map_3x3,map_aoba00")
    parser.add_argument("--drones", type=int, default=3)
    parser.add_argument("--steps", type=int, default=300000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", default=None)
    parser.add_argument("--server", default=None,
                        help="host:port of a skylane-server: time the networked drop-in instead "
                             "(a DRP room; the parts are not timed)")
    args = parser.parse_args()
    results = []
    for map_name in args.maps.split(","):
        random_loop(map_name, args.drones, args.steps // 10, 99, args.server)  # warm-up
        runs = [random_loop(map_name, args.drones, args.steps, seed, args.server)
                for seed in range(1, args.repeats + 1)]
        cpu = statistics.median(r[0] / r[1] for r in runs)
        wall = statistics.median(r[0] / r[2] for r in runs)
        if args.server:
            step_us = avail_us = choice_us = float("nan")
        else:
            parts = [part_times(map_name, args.drones, args.steps // 3) for _ in range(3)]
            step_us, avail_us, choice_us = (statistics.median(p[k] for p in parts)
                                            for k in range(3))
        row = {"map": map_name, "drones": args.drones, "steps": args.steps,
               "steps_per_cpu_second": cpu, "steps_per_wall_second": wall,
               "episodes_per_run": statistics.median(r[3] for r in runs),
               "step_us": step_us, "avail_us": avail_us, "choice_us": choice_us}
        ref = REFERENCE.get(map_name)
        if ref:
            row["reference_steps_per_second"] = ref
            row["ratio"] = cpu / ref
        results.append(row)
        print(f"{map_name}, {args.drones} drones, random available actions"
              + (f", a DRP room of {args.server}" if args.server else "") + ": "
              f"{cpu / 1e3:.1f} k steps per CPU second ({wall / 1e3:.1f} k per wall second, "
              f"{row['episodes_per_run']:.0f} episodes per run)"
              + (f", x{cpu / ref:.1f} the reference's {ref:,}" if ref else "")
              + ("" if args.server else
                 f"; parts: env.step {step_us:.2f} us, get_avail_agent_actions {avail_us:.2f} us,"
                 f" random.choice {choice_us:.2f} us"))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
