"""ParallelEnv: one skylane world with PettingZoo's parallel API, in process or in a server room.

Agents are "drone_<index>". An observation is a float32 array (observation="features": 8 numbers
per drone, the agent's own first, see docs/PYTHON.md; observation="tau": the paper's input τ) and
infos[agent]["action_mask"] is an int8 array over node ids (1 = a legal target: its own node, i.e.
wait, and its neighbours; on an edge only the far end). An action is a node id; a live agent left
out of the actions waits. Agents that arrive, crash or run out of steps leave env.agents.

Tasks are seeded the same way in process and on a server: episode k of seed s is
GenerateTask(|V|, drones, s, k). reset(seed=s) starts episode 0 of seed s; reset() goes on with
the next episode. Over the network the room's seed decides: a room this env creates (create=True) is
created at the first reset, seeded by that reset's seed (else the constructor's); later seeds are
ignored, as a shared room cannot be reseeded by one client.
"""

import operator
import os
import sys
from collections.abc import Mapping

import numpy as np

from . import _core
from .maps import load_map
from .render import render_rgb
from .spaces import Box, Discrete

_STATUS = {"STATUS_ACTIVE": 0, "STATUS_ARRIVED": 1, "STATUS_CRASHED": 2}


class ParallelEnv:
    metadata = {"name": "skylane_parallel_v1", "render_modes": ["rgb_array"],
                "is_parallelizable": True}

    def __init__(self, map=None, drones=3, max_steps=0, vanish_at_goal=True,
                 on_collision="end_episode", observation="features", seed=1, render_mode=None,
                 server=None, room="default", create=False, max_episodes=0,
                 name="skylane-python", timeout=30.0, wait=0.0,
                 observation_messages="swarm_deltas", mode="oneshot", horizon=None,
                 order_rate=None, orders=None, depots=None, deadline_steps=None, assigner=None):
        """In process: `map` (a shipped name or a file; default near-grid9), `drones`, the world
        rules (max_steps 0 = the map's default) and the observation kind.

        Behind a server: server="host:port" and room=NAME; `drones` is how many of the room's
        drones this env claims. create=True creates the room with `map`, the room's drone count
        `drones`, the rules and `max_episodes` (0 = unlimited) first. observation_messages: what
        the server sends (protocol 1.4): "swarm_deltas" (default), "swarm" (one SwarmObservation
        per step, full) or "per_drone" (an Observation per drone, as servers before 1.4); the
        results are the same.

        mode="lifelong" (in process): orders keep arriving for `horizon` steps and every drone
        stays an agent for the whole episode (skylane/lifelong_parallel.py; the arguments are
        VectorEnv's: horizon, order_rate, orders, depots, deadline_steps, assigner).
        """
        if render_mode not in (None, "rgb_array"):
            raise ValueError("render_mode: unknown value %r (expected None or 'rgb_array')"
                             % (render_mode,))
        self.render_mode = render_mode
        self.observation_kind = observation
        self._net = None
        self._core = None
        self._ll = None
        if mode not in ("oneshot", "lifelong"):
            raise ValueError("ParallelEnv: mode must be 'oneshot' or 'lifelong', got %r" % (mode,))
        if mode == "lifelong":
            if server is not None:
                raise ValueError("ParallelEnv: mode='lifelong' runs in process; a server room's "
                                 "mode is the room's own (its config)")
            if max_steps:
                raise ValueError("ParallelEnv: mode='lifelong' takes horizon=, not max_steps=")
            from .lifelong_parallel import LifelongBackend
            args = {"horizon": horizon, "order_rate": order_rate, "orders": orders,
                    "depots": depots, "deadline_steps": deadline_steps, "assigner": assigner}
            self._ll = LifelongBackend(map or "near-grid9", drones, on_collision, observation,
                                       seed, {k: v for k, v in args.items() if v is not None})
            self.map = self._ll.map
            self._possible = list(self._ll.possible_agents)
            self._obs_size = self._ll.obs_size
            self.step = self._ll.step
        elif server is None:
            self.map = load_map(map or "near-grid9")
            self._core = _core.ParallelCore(self.map, int(drones), int(max_steps),
                                            bool(vanish_at_goal), on_collision, observation,
                                            int(seed))
            self.step = self._core.step  # straight to C++: no Python frame per step
            self._possible = list(self._core.possible_agents)
            self._obs_size = self._core.obs_size
        else:
            self._net = _NetworkBackend(server, room, int(drones), create, map, max_steps,
                                        vanish_at_goal, on_collision, max_episodes, name,
                                        timeout, wait, observation, seed, observation_messages)
            self._possible = None
            self._obs_size = None
        self._spaces = {}

    # -- the PettingZoo parallel API --------------------------------------------------------------
    @property
    def agents(self):
        if self._ll is not None:
            return list(self._ll.agents)
        return self._core.agents if self._core is not None else list(self._net.agents)

    @property
    def possible_agents(self):
        if self._possible is None:
            self._net.prepare()
            self._possible = list(self._net.possible_agents)
            self.map = self._net.map
            self._obs_size = self._net.encoder.size
        return self._possible

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    def reset(self, seed=None, options=None):
        if self._ll is not None:
            return self._ll.reset(seed)
        if self._core is not None:
            return self._core.reset(seed)
        self.possible_agents
        return self._net.reset(seed)

    def step(self, actions):  # replaced per instance by the C++ step when in process
        return self._net.step(actions)

    def observation_space(self, agent):
        return self._agent_spaces(agent)[0]

    def action_space(self, agent):
        return self._agent_spaces(agent)[1]

    def _agent_spaces(self, agent):
        if agent not in self._spaces:
            if agent not in self.possible_agents:
                raise KeyError("ParallelEnv: unknown agent %r" % (agent,))
            index = int(agent.rsplit("_", 1)[1])
            self._spaces[agent] = (
                Box(low=0.0, high=_obs_high(self.observation_kind, self._num_drones()),
                    shape=(self._obs_size,), dtype=np.float32),
                Discrete(self.map.num_nodes), index)
        return self._spaces[agent]

    def _num_drones(self):
        """Drones in the world (over the network: the room's, not only the claimed ones)."""
        self.possible_agents
        return len(self._possible) if self._net is None else self._net.num_drones

    def lifelong_stats(self):
        """mode="lifelong": the current episode's figures (VectorEnv.lifelong_stats of its world:
        deliveries, mean_service_steps, ...)."""
        if self._ll is None:
            raise RuntimeError("ParallelEnv.lifelong_stats: only with mode='lifelong'")
        return self._ll.stats()

    def state(self):
        """Every drone's state [drones, 7]: node, next (-1 at a node), progress, edge_steps, goal,
        status (0 active, 1 arrived, 2 crashed), start."""
        if self._ll is not None:
            return self._ll.states()
        if self._core is not None:
            return self._core.world.states()
        return self._net.states

    def render(self):
        """An RGB picture of the map and the drones (uint8 [H, W, 3]), or None without
        render_mode="rgb_array"."""
        if self.render_mode != "rgb_array":
            return None
        self.possible_agents
        return render_rgb(self.map, self.state())

    def close(self):
        if self._net is not None:
            self._net.close()

    @property
    def world(self):
        """The in-process world (step, team_cost, arrived, total_collisions, ...)."""
        if self._ll is not None:
            return self._ll.venv.world(0)
        return self._core.world if self._core is not None else None

    @property
    def unwrapped(self):
        return self


def _obs_high(kind, drones):
    """Features lie in [0, 1]; τ's block of the other drones' positions sums over drones."""
    return 1.0 if kind == "features" else float(max(1, drones))


class _NetworkBackend:
    """The drones this env claims in a skylane-server room, with in-process observations."""

    def __init__(self, server, room, drones, create, map, max_steps, vanish_at_goal,
                 on_collision, max_episodes, name, timeout, wait, observation, seed,
                 observation_messages="swarm_deltas"):
        host, _, port = str(server).rpartition(":")
        if not host or not port.isdigit():
            raise ValueError("server: expected host:port, got %r" % (server,))
        _import_client()
        import skylane_client
        self.skylane_client = skylane_client
        config = None
        if create:
            config = {"map": map or "near-grid9", "num_drones": drones,
                      "max_steps": int(max_steps), "vanish_at_goal": bool(vanish_at_goal),
                      "on_collision": on_collision, "max_episodes": int(max_episodes)}
        self.client = skylane_client.SkylaneParallelEnv(
            host=host, port=int(port), room=room, drones=drones, name=name, create=config,
            timeout=timeout, wait=wait, observation_messages=observation_messages)
        self.create = config
        self.observation = observation
        self.seed = seed
        self.map = None
        self.connected = False
        self.agents = []
        self.states = None

    def prepare(self):
        """Agents, map and encoder: known locally for a room this env creates (it is created at
        the first reset, with that reset's seed), else by joining the room now."""
        if self.connected or getattr(self, "map", None) is not None:
            return
        if self.create is not None:
            self.map = load_map(self.create["map"])
            self.num_drones = self.create["num_drones"]
            self.encoder = _core.ObservationEncoder(self.map, self.observation, self.num_drones,
                                                    self.create["vanish_at_goal"])
            self.possible_agents = ["drone_%d" % d for d in range(self.num_drones)]
        else:
            self.connect(None)

    def connect(self, seed):
        if self.connected:
            return
        self.client.connect(self.seed if seed is None else seed)
        if self.create is not None and list(self.client.possible_agents) != self.possible_agents:
            raise RuntimeError("room %s: claimed %s, expected %s" % (
                self.client.room, self.client.possible_agents, self.possible_agents))
        self.possible_agents = list(self.client.possible_agents)
        info = self.client.map
        self.map = _core.Map.from_parts(info.name, info.step_length,
                                        [(n.x, n.y) for n in info.nodes],
                                        [(e.u, e.v, e.cost) for e in info.edges])
        self.num_drones = self.client.room_info.config.num_drones
        vanish = self.client.room_info.config.vanish_at_goal
        self.encoder = _core.ObservationEncoder(self.map, self.observation, self.num_drones,
                                                vanish)
        self.connected = True

    def _convert(self, observations, masks_from_wire):
        out, infos = {}, {}
        encoded_by_state = {}  # agents of one SwarmObservation share their drones list
        for agent, obs in observations.items():
            key = (id(obs["drones"]), obs["step"])
            if key not in encoded_by_state:
                states = np.array([[d["node"], d["next"], d["progress"], d["edge_steps"],
                                    d["goal"], _STATUS[d["status"]], d["start"]]
                                   for d in obs["drones"]], dtype=np.int32)
                encoded_by_state[key] = (states, self.encoder.encode(self.map, states,
                                                                     obs["step"]))
            states, (encoded, masks) = encoded_by_state[key]
            self.states = states
            index = obs["drone"]
            out[agent] = encoded[index]
            mask = np.asarray(obs["action_mask"], dtype=np.int8)
            infos[agent] = {"action_mask": mask if masks_from_wire else masks[index]}
        return out, infos

    def reset(self, seed=None):
        self.connect(seed)
        observations, infos = self.client.reset(seed)
        out, extra = self._convert(observations, True)
        for agent in infos:
            infos[agent].update(extra[agent])
        self.agents = list(self.client.agents)
        return out, infos

    def step(self, actions):
        if not isinstance(actions, Mapping):
            raise TypeError("ParallelEnv.step: actions must be a dict {agent name: node id}, got "
                            + type(actions).__name__)
        observations, rewards, terms, truncs, infos = self.client.step(
            {a: _node_id(a, v) for a, v in actions.items()})
        out, extra = self._convert(observations, True)
        for agent in infos:
            infos[agent].update(extra[agent])
        self.agents = list(self.client.agents)
        return out, rewards, terms, truncs, infos

    def close(self):
        self.client.close()


_INT32_MIN, _INT32_MAX = -2 ** 31, 2 ** 31 - 1


def _node_id(agent, value):
    """An action as the wire's int32, as the in-process step reads it: an integer of any size (a
    float raises TypeError), one outside int32 saturated to an id no map has, so the server
    treats it as the invalid action it is (the drone waits) instead of flying to value mod 2**32."""
    try:
        v = operator.index(value)
    except TypeError:
        raise TypeError("ParallelEnv.step: the action of %s must be an integer node id, got %s"
                        % (agent, type(value).__name__)) from None
    return min(max(v, _INT32_MIN), _INT32_MAX)


def _import_client():
    """skylane_client.py sits next to the package (build/python, an install) or in client/python
    of the source tree."""
    try:
        import skylane_client  # noqa: F401
        return
    except ImportError:
        pass
    here = os.path.dirname(os.path.abspath(__file__))
    for candidate in (os.path.dirname(here), os.path.join(here, "..", "..", "..", "client",
                                                          "python")):
        if os.path.exists(os.path.join(candidate, "skylane_client.py")):
            sys.path.insert(0, os.path.normpath(candidate))
            return
    raise ImportError("skylane_client.py not found next to the skylane package")
