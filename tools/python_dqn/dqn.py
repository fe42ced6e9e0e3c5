#!/usr/bin/python3
"""DQN in PyTorch over skylane.VectorEnv: one Q-network shared by every drone (each drone an
independent learner with the same weights), masked ε-greedy actions, a replay memory, a target
network. Input: the paper's τ (observation="tau"), which holds the search module's coll(V); the reward
is the drone's own (-1 a step, +1 on arrival) with a collision penalty and, by default, a shaping
bonus of coll(V)+1 for the action taken (--hint-bonus 0 turns it off).

    PYTHONPATH=build/python /usr/bin/python3 tools/python_dqn/dqn.py --episodes 3000

Prints the goal rate (arrived / drones) of the first training episodes, of the last ones, and of
a greedy evaluation on held-back seeds; --json FILE writes them. Needs Debian's python3-torch.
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
    sys.exit("dqn.py needs PyTorch: apt-get install python3-torch (scripts/setup.sh does)")

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", os.path.join(
    os.path.dirname(os.path.abspath(__file__)), "..", "..", "build", "python")))
import skylane  # noqa: E402


def make_net(inputs, actions, hidden):
    return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, hidden),
                         nn.ReLU(), nn.Linear(hidden, actions))


class Replay:
    """A ring buffer of (s, a, r, s', legal mask of s', terminal)."""

    def __init__(self, capacity, obs_size, actions):
        self.s = np.zeros((capacity, obs_size), np.float32)
        self.s2 = np.zeros((capacity, obs_size), np.float32)
        self.m2 = np.zeros((capacity, actions), np.bool_)
        self.a = np.zeros(capacity, np.int64)
        self.r = np.zeros(capacity, np.float32)
        self.done = np.zeros(capacity, np.float32)
        self.capacity, self.size, self.pos = capacity, 0, 0

    def add(self, s, a, r, s2, m2, done):
        n = len(a)
        idx = (self.pos + np.arange(n)) % self.capacity
        self.s[idx], self.a[idx], self.r[idx] = s, a, r
        self.s2[idx], self.m2[idx], self.done[idx] = s2, m2, done
        self.pos = (self.pos + n) % self.capacity
        self.size = min(self.capacity, self.size + n)

    def sample(self, rng, batch):
        i = rng.integers(0, self.size, batch)
        return (torch.from_numpy(self.s[i]), torch.from_numpy(self.a[i]),
                torch.from_numpy(self.r[i]), torch.from_numpy(self.s2[i]),
                torch.from_numpy(self.m2[i]), torch.from_numpy(self.done[i]))


def greedy(q, obs, mask):
    with torch.no_grad():
        values = q(torch.from_numpy(obs))
        values[~torch.from_numpy(mask)] = -float("inf")
        return values.argmax(dim=1).numpy().astype(np.int32)


def run_episodes(env, q, episodes, rng, epsilon=0.0, learn=None):
    """Steps the vector env until `episodes` episodes ended; returns their goal rates in order.
    `learn(obs, actions, rewards, obs2, info, info2)` is called after every step when given."""
    obs, info = env.reset()
    rates = []
    while len(rates) < episodes:
        active, mask = info["active"], info["action_mask"]
        actions = np.full(active.shape, -1, np.int32)
        if active.any():
            chosen = greedy(q, obs[active], mask[active])
            explore = rng.random(chosen.shape) < epsilon(len(rates)) if callable(epsilon) \
                else rng.random(chosen.shape) < epsilon
            chosen[explore] = skylane.random_actions(info, rng)[active][explore]
            actions[active] = chosen
        obs2, rewards, terms, truncs, info2 = env.step(actions)
        if learn is not None:
            learn(obs, actions, rewards, terms, obs2, info, info2)
        for e in np.flatnonzero(info2["done"]):
            rates.append(info2["arrived"][e] / info2["num_drones"][e])
        obs, info = obs2, info2
    return rates[:episodes]


def train(args):
    torch.manual_seed(args.seed)
    torch.set_num_threads(1)
    rng = np.random.default_rng(args.seed)
    env = skylane.VectorEnv(args.envs, map=args.map, drones=args.drones, observation="tau",
                            seed=args.seed, num_threads=args.threads)
    obs_size, actions = env.single_observation_space.shape[0], env.max_nodes
    q = make_net(obs_size, actions, args.hidden)
    target = make_net(obs_size, actions, args.hidden)
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=args.lr)
    memory = Replay(args.replay, obs_size, actions)
    updates = [0]

    def learn(obs, acts, rewards, terms, obs2, info, info2):
        active = info["active"]
        if not active.any():
            return
        r = rewards.copy()
        # A collision ends the episode and so stops the step costs: make it cost more than any
        # detour instead, for every drone of the world.
        crashed = (info2["collisions"] > info["collisions"]) & ~info2["first"]
        r[crashed] -= args.collision_penalty
        # Shaping from the search module's opinion: τ starts with coll(V) + 1 (1 for the
        # neighbour on a shortest path, less for a detour or waiting, 0 when blocked).
        if args.hint_bonus:
            n = env.max_nodes
            coll = obs[..., :n]
            r += args.hint_bonus * np.take_along_axis(coll, np.maximum(acts, 0)[..., None],
                                                      axis=-1)[..., 0]
        m2 = info2["action_mask"][active]
        done = terms[active] | ~m2.any(axis=1)
        memory.add(obs[active], acts[active], r[active], obs2[active], m2,
                   done.astype(np.float32))
        if memory.size < args.batch:
            return
        for _ in range(args.updates_per_step):
            s, a, rr, s2, mm2, dd = memory.sample(rng, args.batch)
            with torch.no_grad():
                next_q = target(s2)
                next_q[~mm2] = -float("inf")
                best = next_q.max(dim=1).values
                best[dd > 0] = 0.0
                y = rr + args.gamma * best
            pred = q(s).gather(1, a[:, None])[:, 0]
            loss = nn.functional.smooth_l1_loss(pred, y)
            opt.zero_grad()
            loss.backward()
            opt.step()
            updates[0] += 1
            if updates[0] % args.target_every == 0:
                target.load_state_dict(q.state_dict())

    def epsilon(done_episodes):
        f = min(1.0, done_episodes / max(1.0, args.explore_fraction * args.episodes))
        return 1.0 + f * (args.epsilon_end - 1.0)

    t0 = time.time()
    rates = run_episodes(env, q, args.episodes, rng, epsilon, learn)
    train_s = time.time() - t0
    k = max(1, min(args.window, len(rates) // 4))
    evaluation = skylane.VectorEnv(args.envs, map=args.map, drones=args.drones,
                                   observation="tau", seed=args.seed + 10 ** 6)
    eval_rates = run_episodes(evaluation, q, args.eval_episodes, rng, 0.0)
    summary = {
        "map": args.map, "drones": args.drones, "episodes": len(rates), "seed": args.seed,
        "updates": updates[0], "train_seconds": round(train_s, 2),
        "goal_rate_first": float(np.mean(rates[:k])), "goal_rate_last": float(np.mean(rates[-k:])),
        "goal_rate_greedy_eval": float(np.mean(eval_rates)), "window": k,
        "eval_episodes": len(eval_rates),
    }
    return summary


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--map", default="near-grid9")
    p.add_argument("--drones", type=int, default=3)
    p.add_argument("--episodes", type=int, default=3000, help="training episodes")
    p.add_argument("--eval-episodes", type=int, default=500)
    p.add_argument("--envs", type=int, default=8, help="worlds in the VectorEnv")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--gamma", type=float, default=0.95)
    p.add_argument("--batch", type=int, default=128)
    p.add_argument("--replay", type=int, default=50000)
    p.add_argument("--updates-per-step", type=int, default=1)
    p.add_argument("--target-every", type=int, default=100)
    p.add_argument("--explore-fraction", type=float, default=0.3)
    p.add_argument("--epsilon-end", type=float, default=0.02)
    p.add_argument("--collision-penalty", type=float, default=20.0)
    p.add_argument("--hint-bonus", type=float, default=1.0,
                   help="reward bonus times coll(V)+1 of the chosen action (0: none)")
    p.add_argument("--window", type=int, default=100, help="episodes averaged for first/last")
    p.add_argument("--json", help="write the summary here")
    args = p.parse_args(argv)
    summary = train(args)
    print(json.dumps(summary, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(summary, f, indent=2)
    return summary


if __name__ == "__main__":
    main()
