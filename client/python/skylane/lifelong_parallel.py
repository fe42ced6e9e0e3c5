"""ParallelEnv(mode="lifelong"): one lifelong world with PettingZoo's parallel API, in process.

It is a one-world VectorEnv(mode="lifelong") seen agent by agent, so both fly the same episodes:
episode k of seed s places the drones at GenerateTask(|V|, drones, s, k)'s starts and draws its
orders from the stream of seed MixSeed(s, k) (docs/LIFELONG.md). Every drone stays an agent for the
whole horizon: an idle drone (no order) is inactive (infos[agent]["active"] False, its mask all
zeros, its action ignored) but not terminated. The episode ends at the horizon (every agent
truncated) or at a collision under on_collision="end_episode"; env.agents is then empty until
reset(). infos[agent] also carries "order" (its current order's index, -1 when idle) and
"goal" (the order's pick-up, then its drop-off).
"""

import numpy as np

from .vector_env import VectorEnv


class LifelongBackend:
    """The one-world VectorEnv behind a lifelong ParallelEnv, and the dict views of its arrays."""

    def __init__(self, map, drones, on_collision, observation, seed, lifelong_args):
        self.venv = VectorEnv(1, map=map, drones=int(drones), on_collision=on_collision,
                              observation=observation, seed=int(seed), mode="lifelong",
                              **lifelong_args)
        self.map = self.venv.maps[0]
        self.num_drones = int(drones)
        self.possible_agents = ["drone_%d" % d for d in range(self.num_drones)]
        self.agents = []
        self.obs_size = self.venv.single_observation_space.shape[0]
        self._started = False
        self._held = {}  # drone -> the order it holds

    def reset(self, seed):
        obs, infos = self.venv.reset(seed if seed is not None or self._started else None)
        self._started = True
        self.agents = list(self.possible_agents)
        self._held = {}
        self._follow_orders()
        return self._obs(obs), self._infos(infos)

    def step(self, actions):
        if not self.agents:
            raise RuntimeError("ParallelEnv.step: the episode is over; reset()")
        if not hasattr(actions, "keys"):
            raise TypeError("ParallelEnv.step: actions must map agents to node ids, got %s"
                            % type(actions).__name__)
        states = self.venv.world(0).states()
        row = np.array([int(states[d, 0]) if states[d, 1] < 0 else int(states[d, 1])
                        for d in range(self.num_drones)], dtype=np.int32)  # default: wait
        for agent, value in actions.items():
            if agent not in self.agents:
                raise KeyError("ParallelEnv.step: %r is not a live agent" % (agent,))
            row[int(agent.rsplit("_", 1)[1])] = int(value)
        obs, rewards, terms, truncs, infos = self.venv.step(row.reshape(1, -1))
        self._follow_orders()
        done = bool(infos["done"][0])
        names = self.agents
        out = (self._obs(obs), {a: float(rewards[0, i]) for i, a in enumerate(names)},
               {a: bool(terms[0, i]) for i, a in enumerate(names)},
               {a: bool(truncs[0, i]) for i, a in enumerate(names)}, self._infos(infos))
        if done:
            self.agents = []
        return out

    def states(self):
        return self.venv.world(0).states()

    def stats(self):
        return self.venv.lifelong_stats(0)

    def _obs(self, obs):
        return {a: obs[0, i] for i, a in enumerate(self.possible_agents)}

    def _infos(self, infos):
        states = self.venv.world(0).states()
        out = {}
        for i, a in enumerate(self.possible_agents):
            out[a] = {"action_mask": infos["action_mask"][0, i].astype(np.int8),
                      "active": bool(infos["active"][0, i]), "order": self._held.get(i, -1),
                      "goal": int(states[i, 4])}
        return out

    def _follow_orders(self):
        """Applies the last reset's or step's order events to the order each drone holds."""
        for kind, order, drone, _node in self.venv.order_events(0):
            if kind == "assigned":
                self._held[drone] = order
            elif kind in ("delivered", "dropped") and self._held.get(drone) == order:
                del self._held[drone]
