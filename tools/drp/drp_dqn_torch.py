#!/usr/bin/python3
"""Independent DQN with shared parameters in PyTorch over skylane.drp.VectorEnv (DRP rules).

Every drone is an independent learner with the same Q-network: input its onehot_fov observation
(its one-hot position with the -1 marks of neighbours other drones hold, and its goal's one-hot),
output one Q-value per node, masked by infos["avail_actions"]; masked epsilon-greedy actions, a
replay memory of per-drone transitions, a target network. The reward is the DRP reward / 100
(arrival +1, move -0.05, wait and collision -0.5). A drone's transition ends when its done flag
is set (it arrived, or a collision ended the episode); steps of a drone already parked at its goal
and the autoreset steps are not stored.

    PYTHONPATH=build/python /usr/bin/python3 tools/drp/drp_dqn_torch.py --steps 1500

Prints the goal rate (drones that arrived / drones) and the mean episode reward per drone of the
greedy policy and of random available actions on the same fixed evaluation tasks (the seeded
draws of --eval-seed, one episode per world). Needs Debian's python3-torch.
"""

import argparse
import json
import os
import sys
import time

import numpy as np

try:
    import torch
    from torch import nn
except ImportError:  # pragma: no cover
    sys.exit("drp_dqn_torch.py needs PyTorch: apt-get install python3-torch")

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..", "build", "python")))
import skylane.drp  # noqa: E402
from skylane.drp.vector_env import random_actions  # noqa: E402


def make_net(inputs, actions, hidden):
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, hidden),
                         nn.ReLU(), nn.Linear(hidden, actions))


def greedy(net, obs, mask):
    """Masked argmax per drone: int32 [envs, drones]."""
    with torch.no_grad():
        q = net(torch.as_tensor(obs, dtype=torch.float32))
    q[~torch.as_tensor(mask)] = -1e9
    return q.argmax(-1).numpy().astype(np.int32)


def evaluate(args, policy):
    """Goal rate and mean reward per drone of the first episode of each of --eval-envs worlds
    whose tasks are the seeded draws of --eval-seed (the same tasks for every policy)."""
    env = skylane.drp.VectorEnv(args.eval_envs, map=args.map, drones=args.drones,
                                collision=args.collision, seed=args.eval_seed)
    obs, infos = env.reset()
    n, d = args.eval_envs, args.drones
    arrived = np.zeros((n, d), dtype=bool)
    total = np.zeros((n, d))
    finished = np.zeros(n, dtype=bool)
    while not finished.all():
        obs, rew, dones, infos = env.step(policy(obs, infos))
        live = ~finished & ~infos["first"]
        total[live] += rew[live]
        arrived[live] |= rew[live] == args.goal_reward
        finished |= infos["done"] & (infos["episode"] == 0)
    return float(arrived.mean()), float(total.mean())


def train(args):
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    env = skylane.drp.VectorEnv(args.envs, map=args.map, drones=args.drones,
                                collision=args.collision, seed=args.seed)
    n, d, nv, size = args.envs, args.drones, env.num_nodes, env.obs_size
    net = make_net(size, nv, args.hidden)
    target = make_net(size, nv, args.hidden)
    target.load_state_dict(net.state_dict())
    opt = torch.optim.Adam(net.parameters(), lr=args.lr)
    cap = args.replay
    mem_s = np.zeros((cap, size), np.float32)
    mem_a = np.zeros(cap, np.int64)
    mem_r = np.zeros(cap, np.float32)
    mem_s2 = np.zeros((cap, size), np.float32)
    mem_m2 = np.zeros((cap, nv), bool)
    mem_t = np.zeros(cap, np.float32)
    count = 0
    obs, infos = env.reset()
    done_before = np.zeros((n, d), bool)  # the drones' done flags at `obs`
    updates = 0
    t0 = time.process_time()
    for step in range(args.steps):
        eps = max(args.eps_end, 1.0 - step / (args.eps_decay * args.steps))
        actions = greedy(net, obs, infos["avail_actions"])
        explore = rng.random((n, d)) < eps
        actions[explore] = random_actions(infos, rng)[explore]
        obs2, rew, dones, infos2 = env.step(actions)
        # Real transitions: not an autoreset step, drone not parked (done) before it.
        keep = ~infos2["first"][:, None] & ~done_before
        k = int(keep.sum())
        if k:
            idx = (np.arange(count, count + k) % cap)
            mem_s[idx] = obs[keep]
            mem_a[idx] = actions[keep]
            mem_r[idx] = rew[keep] / 100.0
            mem_s2[idx] = obs2[keep]
            mem_m2[idx] = infos2["avail_actions"][keep]
            mem_t[idx] = dones[keep]
            count += k
        done_before = dones & ~infos2["first"][:, None]
        obs, infos = obs2, infos2
        if count >= args.batch and step % args.train_every == 0:
            b = rng.integers(0, min(count, cap), args.batch)
            s = torch.as_tensor(mem_s[b])
            s2 = torch.as_tensor(mem_s2[b])
            with torch.no_grad():
                q2 = target(s2)
                q2[~torch.as_tensor(mem_m2[b])] = -1e9
                y = torch.as_tensor(mem_r[b]) + args.gamma * (1 - torch.as_tensor(mem_t[b])) * \
                    q2.max(-1).values
            q = net(s).gather(1, torch.as_tensor(mem_a[b])[:, None])[:, 0]
            loss = nn.functional.smooth_l1_loss(q, y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            updates += 1
            if updates % args.target_every == 0:
                target.load_state_dict(net.state_dict())
    return net, {"updates": updates, "transitions": count,
                 "train_cpu_s": round(time.process_time() - t0, 2)}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--map", default="map_3x3")
    p.add_argument("--drones", type=int, default=2)
    p.add_argument("--collision", default="terminated")
    p.add_argument("--envs", type=int, default=16)
    p.add_argument("--steps", type=int, default=1500, help="VectorEnv steps of training")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--hidden", type=int, default=128)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--gamma", type=float, default=0.95)
    p.add_argument("--batch", type=int, default=128)
    p.add_argument("--replay", type=int, default=50000)
    p.add_argument("--train-every", type=int, default=1)
    p.add_argument("--target-every", type=int, default=200)
    p.add_argument("--eps-end", type=float, default=0.05)
    p.add_argument("--eps-decay", type=float, default=0.6, help="fraction of --steps")
    p.add_argument("--eval-envs", type=int, default=200)
    p.add_argument("--eval-seed", type=int, default=100000)
    p.add_argument("--goal-reward", type=float, default=100.0)
    p.add_argument("--json", help="write the results to this file")
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    net, stats = train(args)
    eval_rng = np.random.default_rng(args.eval_seed)
    random_goal, random_reward = evaluate(args, lambda obs, infos: random_actions(infos, eval_rng))
    dqn_goal, dqn_reward = evaluate(args, lambda obs, infos: greedy(net, obs,
                                                                    infos["avail_actions"]))
    out = dict(stats, random_goal_rate=random_goal, random_mean_reward=random_reward,
               dqn_goal_rate=dqn_goal, dqn_mean_reward=dqn_reward,
               wall_s=round(time.perf_counter() - t0, 2))
    print(json.dumps(out))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(out, f)
    return out


if __name__ == "__main__":
    main()
