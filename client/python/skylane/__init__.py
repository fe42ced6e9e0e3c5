"""skylane in Python: the C++ world in process, shaped like a PettingZoo ParallelEnv, and many
worlds stepped by one call (VectorEnv). See docs/PYTHON.md.

    import skylane
    env = skylane.ParallelEnv(map="near-grid9", drones=3)
    observations, infos = env.reset(seed=1)
    while env.agents:
        actions = {a: env.action_space(a).sample(infos[a]["action_mask"]) for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)

The same class flies drones of a skylane-server room: ParallelEnv(server="127.0.0.1:7415",
room="default", drones=1). Run with /usr/bin/python3 (Debian's numpy, protobuf, torch).
"""

from . import _core
from .maps import load_map
from .parallel_env import ParallelEnv
from .render import render_rgb
from .spaces import Box, Discrete
from .vector_env import VectorEnv, random_actions

FEATURES_PER_DRONE = 8
__version__ = "0.1.0"
__all__ = ["ParallelEnv", "VectorEnv", "Box", "Discrete", "load_map", "random_actions",
           "render_rgb", "FEATURES_PER_DRONE"]
