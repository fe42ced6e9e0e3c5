#!/usr/bin/python3
"""The PyTorch example (tools/drp/drp_dqn_torch.py) on the DRP challenge: one shared-parameter
DQN per (map, drones) pairing of the 30 problems, trained on seeded random tasks of that map and
drone count (never on the problems' own starts and goals), then scored by the challenge's loop.

    PYTHONPATH=build/python /usr/bin/python3 tools/drp/drp_dqn_challenge.py --out /tmp/dqn \
        [--steps 4000] [--configs map_3x3:2,map_aoba01:6] [--score-episodes 1]

Writes OUT/MAP-DRONES.pt (the network's state dict and its sizes), OUT/train.json (per pairing:
updates, transitions, training CPU seconds, the greedy and random goal rates on held-back tasks)
and OUT/policy.py, a challenge submission (policy(obs, env): the masked argmax of the pairing's
network over the drone's onehot_fov observation) that `skylane-drp score --policy OUT/policy.py`
scores. With --score it runs that scoring loop (python -m skylane.drp.score) on the problems of
the trained pairings and prints the final cost and collisions. Needs Debian's python3-torch.
"""

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "..", "..")

SUBMISSION = '''"""A DRP challenge submission written by tools/drp/drp_dqn_challenge.py: every drone flies the
masked argmax of its pairing's shared-parameter DQN over its onehot_fov observation (the networks
are the MAP-DRONES.pt files next to this file)."""

import os

import numpy as np
import torch
from torch import nn

TEAM_NAME = "skylane PyTorch DQN example"
_HERE = os.path.dirname(os.path.abspath(__file__))
_NETS = {}


def _net(map_name, drones):
    key = (map_name, drones)
    if key not in _NETS:
        path = os.path.join(_HERE, f"{map_name}-{drones}.pt")
        if not os.path.isfile(path):
            raise ValueError(f"{path}: no network trained for {map_name} with {drones} drones")
        saved = torch.load(path)
        net = nn.Sequential(nn.Linear(saved["inputs"], saved["hidden"]), nn.ReLU(),
                            nn.Linear(saved["hidden"], saved["hidden"]), nn.ReLU(),
                            nn.Linear(saved["hidden"], saved["actions"]))
        net.load_state_dict(saved["state_dict"])
        net.eval()
        _NETS[key] = net
    return _NETS[key]


def policy(obs, env):
    net = _net(env.map_name, env.agent_num)
    with torch.no_grad():
        q = net(torch.as_tensor(np.asarray(obs, dtype=np.float32))).numpy()
    actions = []
    for i in range(env.agent_num):
        _, avail = env.get_avail_agent_actions(i, env.n_actions)
        actions.append(int(max(avail, key=lambda a: q[i][a])))
    return actions
'''


def load_example():
    spec = importlib.util.spec_from_file_location("drp_dqn_torch",
                                                  os.path.join(HERE, "drp_dqn_torch.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def pairings(problems_path, only):
    with open(problems_path, encoding="utf-8") as f:
        instances = json.load(f)["instances"]
    seen = []
    for p in instances:
        key = (p["map"], int(p["drones"]))
        if key not in seen:
            seen.append(key)
    if only:
        wanted = []
        for item in only.split(","):
            name, sep, drones = item.partition(":")
            if not sep or not drones.isdigit():
                raise SystemExit(f"--configs: {item!r} is not MAP:DRONES")
            if (name, int(drones)) not in seen:
                raise SystemExit(f"--configs: {item!r} is not a pairing of {problems_path} "
                                 f"(pairings: {', '.join(f'{m}:{d}' for m, d in seen)})")
            wanted.append((name, int(drones)))
        seen = wanted
    return instances, seen


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--out", required=True, help="output folder (networks, train.json, policy.py)")
    p.add_argument("--problems", default=os.path.join(SOURCE, "maps/drp/problems.json"))
    p.add_argument("--configs", default="", help="MAP:DRONES,... (default: every pairing)")
    p.add_argument("--steps", type=int, default=4000, help="VectorEnv steps per pairing")
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--hidden", type=int, default=128)
    p.add_argument("--collision", default="terminated")
    p.add_argument("--eval-envs", type=int, default=100)
    p.add_argument("--score", action="store_true", help="score the trained pairings' problems")
    p.add_argument("--score-episodes", type=int, default=1)
    args = p.parse_args(argv)
    example = load_example()
    import torch  # after load_example, which exits with a message when PyTorch is missing
    import numpy as np
    from skylane.drp.vector_env import random_actions

    os.makedirs(args.out, exist_ok=True)
    instances, pairs_to_train = pairings(args.problems, args.configs)
    report = {}
    for map_name, drones in pairs_to_train:
        t0 = time.perf_counter()
        targs = argparse.Namespace(
            map=map_name, drones=drones, collision=args.collision, envs=args.envs,
            steps=args.steps, seed=args.seed, hidden=args.hidden, lr=1e-3, gamma=0.95,
            batch=128, replay=50000, train_every=1, target_every=200, eps_end=0.05,
            eps_decay=0.6, eval_envs=args.eval_envs, eval_seed=100000 + args.seed,
            goal_reward=100.0)
        net, stats = example.train(targs)
        rng = np.random.default_rng(targs.eval_seed)
        random_goal, _ = example.evaluate(targs, lambda o, i: random_actions(i, rng))
        dqn_goal, _ = example.evaluate(targs, lambda o, i: example.greedy(net, o,
                                                                          i["avail_actions"]))
        inputs = net[0].in_features
        actions = net[-1].out_features
        torch.save({"state_dict": net.state_dict(), "inputs": inputs, "hidden": args.hidden,
                    "actions": actions, "map": map_name, "drones": drones},
                   os.path.join(args.out, f"{map_name}-{drones}.pt"))
        report[f"{map_name}:{drones}"] = dict(stats, dqn_goal_rate=dqn_goal,
                                              random_goal_rate=random_goal,
                                              wall_s=round(time.perf_counter() - t0, 1))
        print(f"[drp_dqn_challenge] {map_name} with {drones} drones: {json.dumps(report[f'{map_name}:{drones}'])}",
              file=sys.stderr, flush=True)
    with open(os.path.join(args.out, "policy.py"), "w", encoding="utf-8") as f:
        f.write(SUBMISSION)
    result = {"steps": args.steps, "envs": args.envs, "seed": args.seed, "pairings": report}
    if args.score:
        chosen = [q for q in instances if (q["map"], int(q["drones"])) in pairs_to_train]
        problems = os.path.join(args.out, "problems.json")
        with open(problems, "w", encoding="utf-8") as f:
            json.dump({"instances": chosen}, f)
        scored = os.path.join(args.out, "score.json")
        import skylane  # the package the example trained on; the scorer runs the same one
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(
            [os.path.dirname(os.path.dirname(os.path.abspath(skylane.__file__)))] +
            [x for x in os.environ.get("PYTHONPATH", "").split(os.pathsep) if x]))
        subprocess.run([sys.executable, "-m", "skylane.drp.score", "--policy",
                        os.path.join(args.out, "policy.py"), "--problems", problems,
                        "--episodes", str(args.score_episodes), "--json-out", scored],
                       check=True, stdout=subprocess.DEVNULL, env=env)
        with open(scored, encoding="utf-8") as f:
            s = json.load(f)
        result["score"] = s
        result["final_cost"] = s["final cost"]
        result["collision_episodes"] = sum(line["collision_episodes"] for line in s["Score"])
        result["problems"] = len(s["Score"])
    with open(os.path.join(args.out, "train.json"), "w", encoding="utf-8") as f:
        json.dump(result, f, indent=1)
    print(json.dumps({k: v for k, v in result.items() if k != "score"}))
    return result


if __name__ == "__main__":
    main()
