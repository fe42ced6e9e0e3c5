#!/usr/bin/python3
"""Example agent: flies its drones of a skylane room along shortest paths (step weights), waiting
when the next node is occupied. Uses /usr/bin/python3 (Debian's python3-protobuf).

    /usr/bin/python3 client/python/example_agent.py --port 7415 --room default --drones 1
"""

import argparse
import heapq
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from skylane_client import SkylaneParallelEnv, SkylaneError  # noqa: E402


def distances_to(env, goal):
    dist = {goal: 0}
    heap = [(0, goal)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist.get(u, float("inf")):
            continue
        for v, steps in env.neighbors[u]:
            if d + steps < dist.get(v, float("inf")):
                dist[v] = d + steps
                heapq.heappush(heap, (d + steps, v))
    return dist


def greedy_action(env, obs, cache):
    me = obs["self"]
    if me["on_edge"]:
        return me["next"]
    goal = me["goal"]
    if goal not in cache:
        cache[goal] = distances_to(env, goal)
    dist = cache[goal]
    occupied = {d["node"] for d in obs["drones"]
                if d["drone"] != obs["drone"] and d["status"] == "STATUS_ACTIVE"
                and not d["on_edge"]}
    incoming = {d["node"] for d in obs["drones"]
                if d["drone"] != obs["drone"] and d["status"] == "STATUS_ACTIVE"
                and d["on_edge"] and d["next"] == me["node"]}
    best, best_cost = me["node"], float("inf")
    for v, steps in sorted(env.neighbors[me["node"]]):
        if not obs["action_mask"][v] or v in occupied or v in incoming:
            continue
        cost = steps + dist.get(v, float("inf"))
        if cost < best_cost:
            best, best_cost = v, cost
    return best if best_cost < float("inf") else me["node"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=7415)
    parser.add_argument("--room", default="default")
    parser.add_argument("--drones", type=int, default=1)
    parser.add_argument("--episodes", type=int, default=0,
                        help="stop after this many episodes (0: until the room closes)")
    parser.add_argument("--name", default="python-example")
    parser.add_argument("--wait", type=float, default=10.0,
                        help="seconds to retry while the server or the room is not there yet")
    args = parser.parse_args()

    env = SkylaneParallelEnv(args.host, args.port, args.room, args.drones, args.name,
                             wait=args.wait)
    cache, episodes, steps, arrived, total = {}, 0, 0, 0, 0
    try:
        while args.episodes == 0 or episodes < args.episodes:
            try:
                observations, infos = env.reset()
            except SkylaneError as e:
                if env.closed_reason is not None:
                    break
                raise
            while env.agents:
                actions = {a: greedy_action(env, observations[a], cache) for a in env.agents}
                observations, rewards, terms, truncs, infos = env.step(actions)
                steps += 1
                for a, t in terms.items():
                    if t and observations[a]["self"]["status"] == "STATUS_ARRIVED":
                        arrived += 1
            total += len(env.possible_agents)
            episodes += 1
    finally:
        env.close()
    print("example_agent %s: %d episodes, %d steps, %d/%d drone-episodes arrived, %d server "
          "warnings%s" % (args.name, episodes, steps, arrived, total, len(env.errors),
                          "; room closed: " + env.closed_reason if env.closed_reason else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
