"""VectorEnv: N skylane worlds stepped by one call, numpy in and out, on a C++ thread pool with the
GIL released.

Arrays are world-major with one row per drone slot (max_drones = the most drones of any world):
observations [B, max_drones, obs_size] float32, rewards [B, max_drones] float32, terminations and
truncations [B, max_drones] bool, and infos with "action_mask" [B, max_drones, max_nodes] bool,
"legal_actions" [B, max_drones, max_legal] (the same as node ids, -1 padded) with
"num_legal" [B, max_drones], "active" [B, max_drones] (the drone acts at this observation), per-world "team_reward", "done"
(the episode ended at this step), "first" (this row starts an episode), "episode", "step",
"team_cost", "arrived", "collisions", "num_drones" and "env_id". B is num_envs for reset/step and
batch_size for recv. A slot beyond a world's drones is inactive and terminated.

Autoreset follows Gymnasium's "next_step" mode: the step that ends an episode returns its last
observation with the terminal flags; the world's next step ignores its actions and returns the
first observation of the next episode (reward 0, flags false, infos["first"] true).

World i is seeded `seed + i`: its episode k is GenerateTask(|V|, drones, seed + i, k), so world 0
replays exactly what ParallelEnv(seed=seed) does.

mode="lifelong" (docs/LIFELONG.md, docs/PYTHON.md#lifelong-delivery): orders keep arriving for
`horizon` steps and each drone's goal is its order's pick-up, then its drop-off; an idle drone is
inactive (its action is ignored) but not terminated. infos carry "deliveries" per world, and
env.lifelong_stats(), env.order_events() and env.orders() read each world's order book.
"""

import os

import numpy as np

from . import _core
from .maps import load_map
from .spaces import Box, Discrete


class VectorEnv:
    metadata = {"autoreset_mode": "next_step"}

    def __init__(self, num_envs=1, map="near-grid9", drones=3, maps=None, max_steps=0,
                 vanish_at_goal=None, on_collision="end_episode", observation="features",
                 seed=1, num_threads=1, batch_size=None, spin_us=200, mode="oneshot",
                 horizon=None, order_rate=None, orders=None, depots=None, deadline_steps=None,
                 assigner=None):
        """maps: one map (name, file or Map) per world (else num_envs copies of `map`); drones:
        an int or one count per world. num_threads: threads that step worlds (step() runs on the
        caller and num_threads - 1 workers; send() queues on num_threads workers). batch_size:
        worlds recv() returns (default all).

        mode="lifelong": horizon (steps per episode, default 1000), order_rate (orders per 1,000
        steps of world i's seeded stream, default 50; episode k of world i draws its stream from
        seed MixSeed(seed + i, k)), or orders: a list of (step, pickup, dropoff[, deadline])
        sorted by step, or the path of a CSV / JSON-lines orders file, flown by every world in
        every episode; depots: pick-up nodes of the stream; deadline_steps (stream deadlines);
        assigner ("nearest")."""
        lifelong_args = {"horizon": horizon, "order_rate": order_rate, "orders": orders,
                         "depots": depots, "deadline_steps": deadline_steps,
                         "assigner": assigner}
        if mode not in ("oneshot", "lifelong"):
            raise ValueError("VectorEnv: mode must be 'oneshot' or 'lifelong', got %r" % (mode,))
        lifelong = mode == "lifelong"
        if not lifelong:
            given = [k for k, v in lifelong_args.items() if v is not None]
            if given:
                raise ValueError("VectorEnv: %s only apply to mode='lifelong'" % ", ".join(given))
        else:
            if vanish_at_goal:
                raise ValueError("VectorEnv: mode='lifelong' keeps drones in the world; "
                                 "vanish_at_goal must be False or left out")
            if max_steps:
                raise ValueError("VectorEnv: mode='lifelong' takes horizon=, not max_steps=")
            if orders is not None and order_rate is not None:
                raise ValueError("VectorEnv: give orders or order_rate, not both")
        orders_list, orders_file = _orders_argument(orders)
        if maps is None:
            maps = [map] * int(num_envs)
        loaded = [load_map(m) for m in maps]
        if isinstance(drones, (int, np.integer)):
            drones = [int(drones)] * len(loaded)
        self._core = _core.VectorCore(
            loaded, [int(d) for d in drones], int(max_steps),
            True if vanish_at_goal is None else bool(vanish_at_goal), on_collision, observation,
            int(seed), int(num_threads), int(batch_size or 0), int(spin_us), mode=mode,
            horizon=_int_arg("horizon", 1000 if horizon is None else horizon),
            order_rate=_float_arg("order_rate", 50.0 if order_rate is None else order_rate),
            orders=orders_list, orders_file=orders_file,
            depots=[_int_arg("depots", d) for d in (depots or [])],
            deadline_steps=_int_arg("deadline_steps", deadline_steps or 0),
            assigner=assigner or "nearest")
        self.mode = mode
        self.maps = loaded
        self.num_envs = self._core.num_envs
        self.max_drones = self._core.max_drones
        self.max_nodes = self._core.max_nodes
        self.batch_size = self._core.batch_size
        self.num_threads = self._core.num_threads
        high = 1.0 if observation == "features" else float(self.max_drones)
        self.single_observation_space = Box(low=0.0, high=high, shape=(self._core.obs_size,),
                                            dtype=np.float32)
        self.single_action_space = Discrete(self.max_nodes)
        self.observation_space = Box(low=0.0, high=high,
                                     shape=(self.num_envs, self.max_drones, self._core.obs_size),
                                     dtype=np.float32)
        self.step = self._core.step  # straight to C++
        self.send = self._core.send
        self.recv = self._core.recv

    def reset(self, seed=None, options=None):
        """(observations, infos) of every world's next episode; with seed, world i restarts at
        episode 0 with seed + i."""
        return self._core.reset(seed)

    def step(self, actions):  # replaced per instance by the C++ step
        """actions [num_envs, max_drones] node ids -> (obs, rewards, terminations, truncations,
        infos)."""
        return self._core.step(actions)

    def send(self, actions, env_ids=None):  # replaced per instance
        """Queues one step of the worlds env_ids (actions row r for env_ids[r]); returns at once."""
        return self._core.send(actions, env_ids)

    def recv(self):  # replaced per instance
        """The first batch_size sent worlds to finish: the step() tuple for them, infos["env_id"]
        saying which."""
        return self._core.recv()

    def world(self, env):
        """World env (step, team_cost, arrived, total_collisions, states(), ...)."""
        return self._core.world(env)

    def lifelong_stats(self, env=None):
        """mode="lifelong": per world (or world `env`) a dict of its current episode's figures:
        steps, deliveries, deliveries_per_1000_steps, mean_service_steps, mean_wait_steps,
        service_steps, wait_steps, deadline_misses, orders_released / _assigned / _picked_up /
        _open_at_end / _dropped / _waiting, collisions, ended_by_collision, idle_fraction,
        longest_stuck_steps (docs/LIFELONG.md#metrics). Right after a step with done these are the
        ended episode's, until the world's autoreset."""
        return self._core.lifelong_stats(env)

    def order_events(self, env=None):
        """mode="lifelong": per world (or world `env`) the order events of its last reset or
        step: (kind, order, drone, node) with kind "assigned", "picked_up", "delivered" or
        "dropped"; order is an index into orders(env)."""
        return self._core.order_events(env)

    def orders(self, env=None):
        """mode="lifelong": per world (or world `env`) its current episode's orders as
        (step, pickup, dropoff, deadline) tuples (deadline -1: none)."""
        return self._core.orders(env)

    def close(self):
        pass


def _int_arg(name, value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise ValueError("VectorEnv: %s must be an integer, got %r" % (name, value))
    return int(value)


def _float_arg(name, value):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer,
                                                                      np.floating)):
        raise ValueError("VectorEnv: %s must be a number, got %r" % (name, value))
    return float(value)


def _orders_argument(orders):
    """(list of 4-tuples, file path) from the orders argument: None, a path, or a list of
    (step, pickup, dropoff[, deadline])."""
    if orders is None:
        return [], ""
    if isinstance(orders, (str, os.PathLike)):
        path = os.fspath(orders)
        if not os.path.isfile(path):
            raise ValueError("VectorEnv: orders: no such file %r" % (path,))
        return [], path
    out = []
    for k, row in enumerate(orders):
        try:
            fields = tuple(row)
        except TypeError:
            raise ValueError("VectorEnv: orders[%d]: expected (step, pickup, dropoff[, deadline]), "
                             "got %r" % (k, row)) from None
        if len(fields) not in (3, 4):
            raise ValueError("VectorEnv: orders[%d]: expected (step, pickup, dropoff[, deadline]), "
                             "got %r" % (k, row))
        if len(fields) == 3:
            fields = fields + (-1,)
        out.append(tuple(_int_arg("orders[%d]" % k, f) for f in fields))
    if not out:
        raise ValueError("VectorEnv: orders: the list is empty")
    return out, ""


def random_actions(infos, rng):
    """A uniformly random legal action per drone slot, from the infos of reset/step/recv (their
    "legal_actions" and "num_legal") or from an action mask [..., max_nodes]. Slots with no legal
    action (not active; their action is ignored) get -1 from infos, 0 from a mask."""
    if isinstance(infos, dict):
        legal, count = infos["legal_actions"], infos["num_legal"]
        pick = (rng.random(count.shape, dtype=np.float32) * count).astype(np.intp)
        np.minimum(pick, np.maximum(count - 1, 0), out=pick)
        return np.take_along_axis(legal, pick[..., None], axis=-1)[..., 0]
    scores = rng.random(infos.shape, dtype=np.float32)
    scores += 1.0  # so that a legal action always scores above an illegal one
    scores *= infos
    return scores.argmax(axis=-1).astype(np.int32)
