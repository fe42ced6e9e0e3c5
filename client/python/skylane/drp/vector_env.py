"""skylane.drp.VectorEnv: N DRP episodes stepped by one call, numpy arrays in and out.

Each world is the drop-in's episode (skylane.drp.DrpEnv) on the same C++ core
(common/drp/drp_episode.h; batched in common/env/drp_vector_env.h), observations in the
reference's representation, with next-step autoreset and send()/recv() with the GIL released,
as skylane.VectorEnv. See docs/PYTHON.md ("DRP VectorEnv").

    import numpy as np, skylane.drp
    env = skylane.drp.VectorEnv(64, map="map_shibuya", drones=8, seed=1)
    obs, infos = env.reset()                      # obs: float64 [64, 8, 2 |V|]
    rng = np.random.default_rng(0)
    for _ in range(100):
        obs, rewards, dones, infos = env.step(skylane.drp.vector_env.random_actions(infos, rng))
"""

import os

import numpy as np

from .. import _core
from .env import checked_arguments, drp_maps_dir, reference_avail_order

# DrpOutcome (common/drp/drp_episode.h): infos["outcome"] codes, the log's `result`.
OUTCOMES = ("running", "goal", "collision", "timeup")


def _task_lists(value, num_envs, what):
    """None / [] (random), one list of nodes (every world), or num_envs lists."""
    if value is None or len(value) == 0:
        return []
    first = value[0]
    if np.ndim(first) == 0:
        return [[int(v) for v in value]]
    if len(value) != num_envs:
        raise ValueError(f"VectorEnv: {what} has {len(value)} lists for {num_envs} worlds")
    return [[int(v) for v in row] for row in value]


def random_actions(infos, rng):
    """One available action per drone, uniformly among infos["legal_actions"] (vectorised):
    int32 [num_envs, drones]."""
    legal = infos["legal_actions"]
    num = infos["num_legal"]
    pick = (rng.random(num.shape) * num).astype(np.int64)
    out = np.take_along_axis(legal, pick[..., None], axis=-1)[..., 0]
    return out.astype(np.int32, copy=False)


class VectorEnv:
    """N DRP worlds on one map with the same drone count and rules.

    VectorEnv(num_envs, map="map_3x3", drones=3, collision="terminated", obs="onehot_fov",
              starts=None, goals=None, seed=1, speed=5, time_limit=100, reward_list=None,
              num_threads=1, batch_size=None, spin_us=200, maps_dir=None)

    starts / goals: None for random tasks, one list of `drones` nodes for every world, or one
    list per world. Random tasks are the drop-in's draws: world i's episodes are those of
    `np.random.seed(seed + i); env = skylane.drp.DrpEnv(drones, ..., [], [], ...)` and one
    env.reset() per episode (reset(seed=s) restarts every world that way with seed s + i).
    """

    metadata = {"autoreset_mode": "next_step"}

    def __init__(self, num_envs, map="map_3x3", drones=3, collision="terminated",  # noqa: A002
                 obs="onehot_fov", starts=None, goals=None, seed=1, speed=5, time_limit=100,
                 reward_list=None, num_threads=1, batch_size=None, spin_us=200, maps_dir=None,
                 parallel_min_us=50.0):
        reward_list = checked_arguments(obs, collision, reward_list)
        self.num_envs = int(num_envs)
        self.map_name = map
        self.obs_kind = obs
        self.collision = collision
        self.speed = speed
        self.time_limit = time_limit
        self.reward_list = reward_list
        self.maps_dir = maps_dir or drp_maps_dir()
        folder = os.path.join(self.maps_dir, map)
        if not os.path.isdir(folder):
            raise ValueError(f"VectorEnv: map {map!r}: no folder {folder}")
        # The reference's listing order of available actions, from the drop-in's own rule.
        probe = _core.DrpCore(folder, map, float(speed), collision, int(time_limit), 0.0, 0.0,
                              0.0, 0.0, 0)
        order = reference_avail_order(probe.num_nodes, probe.edges)
        self.node_xy = probe.node_xy
        self.edges = probe.edges
        self._core = _core.DrpVectorCore(
            folder, map, self.num_envs, int(drones), float(speed), collision, int(time_limit),
            float(reward_list["goal"]), float(reward_list["collision"]),
            float(reward_list["wait"]), float(reward_list["move"]),
            _task_lists(starts, self.num_envs, "starts"),
            _task_lists(goals, self.num_envs, "goals"), int(seed), order, int(num_threads),
            0 if batch_size is None else int(batch_size), int(spin_us), float(parallel_min_us))
        self.num_drones = self._core.num_drones
        self.num_nodes = self._core.num_nodes
        self.n_actions = self.num_nodes
        self.obs_size = self._core.obs_size
        self.batch_size = self._core.batch_size
        self.num_threads = self._core.num_threads

    def reset(self, seed=None):
        """Starts an episode in every world; (obs, infos). With a seed, world i restarts its task
        stream with seed + i."""
        return self._core.reset(None if seed is None else int(seed))

    def step(self, actions):
        """One step of every world: (obs [n, drones, obs_size] float64, rewards [n, drones]
        float64, dones [n, drones] bool (the per-drone done flags), infos). A world whose
        episode ended at the previous step ignores its actions and starts its next episode."""
        return self._core.step(np.asarray(actions, dtype=np.int32))

    def send(self, actions, env_ids=None):
        """Queues one step of the worlds env_ids (default all), actions row r for env_ids[r]."""
        ids = None if env_ids is None else np.asarray(env_ids, dtype=np.int32)
        self._core.send(np.asarray(actions, dtype=np.int32), ids)

    def recv(self):
        """Waits for batch_size sent worlds; the step() tuple for them (infos["env_id"])."""
        return self._core.recv()

    def close(self):
        return None
