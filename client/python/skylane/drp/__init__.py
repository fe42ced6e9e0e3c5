"""skylane.drp: a drop-in for the authors' drp_env (the DRP challenge's environment), stepped in
C++. See docs/DRP.md ("The Python drop-in").

    import skylane.drp
    env = skylane.drp.make("drp_env:drp-3agent_map_3x3-v2", state_repre_flag="onehot_fov",
                           start_ori_array=[0, 2, 6], goal_array=[8, 6, 0])
    obs = env.reset()
    done = [False] * env.agent_num
    while not all(done):
        actions = [env.get_avail_agent_actions(i, env.n_actions)[1][0]
                   for i in range(env.agent_num)]
        obs, rewards, done, info = env.step(actions)

make() takes the reference's ids (drp-{N}agent_{map}-v2, with or without the "drp_env:"
prefix) and its registered defaults; with server="host:port" the episode is flown in a DRP
room of a skylane-server instead (skylane.drp.remote). When gym or gymnasium is importable the
ids are registered with it too (register()). When gym cannot be imported, importing skylane.drp
installs a minimal stand-in for the parts a challenge submission uses (`import gym`,
gym.make("drp_env:..."), register, spaces; skylane.drp.gym_stand_in), so submissions run
unmodified; GYM_STAND_IN says whether it did.
"""

import re

from . import gym_stand_in
from .env import DEFAULT_REWARDS, DrpEnv, drp_maps_dir, reference_avail_order

# The reference's registered maps and drone counts (its drp_env/__init__.py).
MAP_NAMES = ("map_3x3", "map_5x4", "map_8x5", "map_10x6", "map_10x8", "map_10x10", "map_aoba00",
             "map_aoba01", "map_kyodai", "map_osaka", "map_paris", "map_shibuya", "map_shijo")
AGENT_NUMS = range(1, 30)
_ID = re.compile(r"^(?:drp_env:)?drp-(\d+)agent_(.+)-v2$")


def defaults(agent_num, map_name):
    """The keyword arguments the reference registers for drp-{agent_num}agent_{map_name}-v2."""
    return {"agent_num": agent_num, "speed": 5, "start_ori_array": [], "goal_array": [],
            "visu_delay": 0.3, "time_limit": 100, "collision": "terminated",
            "map_name": map_name, "reward_list": dict(DEFAULT_REWARDS)}


def parse_id(env_id):
    """(agent_num, map_name) of an id like "drp_env:drp-3agent_map_3x3-v2"; ValueError else."""
    m = _ID.match(env_id)
    if not m:
        raise ValueError(f"{env_id!r} is not a DRP id (expected drp_env:drp-{{N}}agent_{{map}}-v2)")
    return int(m.group(1)), m.group(2)


def make(env_id, server=None, **kwargs):
    """The environment of a reference id, the keywords overriding the registered defaults
    (state_repre_flag defaults to "onehot_fov"). server="host:port" (with room=..., optional)
    flies it in a DRP room of a skylane-server."""
    agent_num, map_name = parse_id(env_id)
    args = defaults(agent_num, map_name)
    args["state_repre_flag"] = "onehot_fov"
    args.update(kwargs)
    if server is not None:
        from .remote import RemoteDrpEnv  # pylint: disable=import-outside-toplevel
        return RemoteDrpEnv(server=server, **args)
    return DrpEnv(**args)


def register():
    """Registers every reference id with gym and/or gymnasium when they are importable (so
    gym.make("drp-3agent_map_3x3-v2", ...) works); returns the registries used."""
    used = []
    for name in ("gym", "gymnasium"):
        try:
            module = __import__(name + ".envs.registration", fromlist=["register"])
        except ImportError:
            continue
        registry = getattr(module, "registry", {})
        for an in AGENT_NUMS:
            for map_name in MAP_NAMES:
                env_id = f"drp-{an}agent_{map_name}-v2"
                if env_id in registry:
                    continue
                module.register(id=env_id, entry_point="skylane.drp.env:DrpEnv",
                                kwargs=defaults(an, map_name))
        used.append(name)
    return used


GYM_STAND_IN = gym_stand_in.install()
REGISTERED_WITH = register()

__all__ = ["DrpEnv", "make", "register", "parse_id", "defaults", "drp_maps_dir",
           "reference_avail_order", "MAP_NAMES", "REGISTERED_WITH", "GYM_STAND_IN"]
from .vector_env import VectorEnv  # noqa: E402  (skylane.drp.VectorEnv)
