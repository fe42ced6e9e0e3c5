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
"""

import numpy as np

from . import _core
from .maps import load_map
from .spaces import Box, Discrete


class VectorEnv:
    metadata = {"autoreset_mode": "next_step"}

    def __init__(self, num_envs=1, map="near-grid9", drones=3, maps=None, max_steps=0,
                 vanish_at_goal=True, on_collision="end_episode", observation="features",
                 seed=1, num_threads=1, batch_size=None, spin_us=200):
        """maps: one map (name, file or Map) per world (else num_envs copies of `map`); drones:
        an int or one count per world. num_threads: threads that step worlds (step() runs on the
        caller and num_threads - 1 workers; send() queues on num_threads workers). batch_size:
        worlds recv() returns (default all)."""
        if maps is None:
            maps = [map] * int(num_envs)
        loaded = [load_map(m) for m in maps]
        if isinstance(drones, (int, np.integer)):
            drones = [int(drones)] * len(loaded)
        self._core = _core.VectorCore(loaded, [int(d) for d in drones], int(max_steps),
                                      bool(vanish_at_goal), on_collision, observation, int(seed),
                                      int(num_threads), int(batch_size or 0), int(spin_us))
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

    def close(self):
        pass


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
