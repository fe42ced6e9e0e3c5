"""RemoteDrpEnv: the drop-in's interface flying a DRP room of a skylane-server (protocol 1.2; with a
server of 1.4 one SwarmObservation per step instead of an Observation per drone; from 1.5 the
places and current_goal come from the reference's one-hot position, as in process).

skylane.drp.make(id, server="host:port", room=NAME, ...) creates the room (rules drp, the map,
the drones, the collision mode, the time limit, the fixed starts and goals; empty arrays let the
server draw each episode's task), claims every drone, and returns an env with the same methods
and results as the in-process DrpEnv: the server steps the C++ DRP world and sends each drone's
point, DRP state and every drone's onehot_fov observation (docs/PROTOCOL.md). The server has the
challenge's speed (5) and reward table only.
"""

import itertools
import os

import numpy as np

from ..parallel_env import _import_client
from .env import (DEFAULT_REWARDS, checked_arguments, reference_avail_order,
                  reference_graph)

_rooms = itertools.count()


class RemoteDrpEnv:  # pylint: disable=too-many-instance-attributes
    """DrpEnv's interface on a DRP room of a skylane-server (see the module's doc)."""

    def __init__(self, agent_num, speed, start_ori_array, goal_array, visu_delay,
                 state_repre_flag, time_limit, collision, map_name="map_3x3", reward_list=None,
                 server=None, room=None, timeout=30.0, maps_dir=None,
                 observation_messages="swarm"):
        del maps_dir  # the server's maps
        if observation_messages not in ("swarm", "per_drone"):
            raise ValueError(f"observation_messages: expected 'swarm' or 'per_drone', got "
                             f"{observation_messages!r}")
        self._swarm = observation_messages == "swarm"  # once the server offers minor 4
        reward_list = checked_arguments(state_repre_flag, collision, reward_list)
        if speed != 5 or reward_list != DEFAULT_REWARDS:
            raise ValueError("a DRP room of a skylane-server flies at speed 5 with the default "
                             "reward table")
        host, _, port = str(server).rpartition(":")
        if not host or not port.isdigit():
            raise ValueError(f"server: expected host:port, got {server!r}")
        _import_client()
        import skylane_client  # pylint: disable=import-outside-toplevel
        self._client = skylane_client
        self._pb = skylane_client.pb
        self.agent_num = self.n_agents = int(agent_num)
        self.speed, self.visu_delay, self.time_limit = speed, visu_delay, time_limit
        self.state_repre_flag, self.collision, self.map_name = state_repre_flag, collision, map_name
        self.reward_list = reward_list
        self.input_start_ori_array = [int(v) for v in start_ori_array]
        self.input_goal_array = [int(v) for v in goal_array]
        self.room = room or f"drp-{os.getpid()}-{next(_rooms)}"
        self._conn = None
        self._pending = []
        self._connect(host, int(port), timeout)
        self.episode_account = 0
        self.log = {}
        self._views = None
        self._obs_rows = None
        self._episode = None
        self._step = 0
        self._done = True
        self._prev_done = [False] * self.agent_num

    # --- the connection --------------------------------------------------------------------

    def _connect(self, host, port, timeout):
        pb = self._pb
        self._conn = self._client.Connection(host, port, timeout)
        hello = pb.Envelope()
        hello.hello.protocol_major = pb.PROTOCOL_MAJOR
        hello.hello.protocol_minor = 5
        hello.hello.client_name = "skylane.drp"
        hello.hello.role = pb.ROLE_DRONE
        self._conn.send(hello)
        welcome = self._await("welcome").welcome
        self._swarm = self._swarm and welcome.protocol_minor >= 4
        self._hot = welcome.protocol_minor >= 5  # the one-hot position on the wire
        env = pb.Envelope()
        c = env.create_room.config
        c.name = self.room
        c.map = self.map_name
        c.num_drones = self.agent_num
        c.rules = pb.RULES_DRP
        c.drp_collision = pb.DRP_BOUNCEBACK if self.collision == "bounceback" else pb.DRP_TERMINATED
        c.max_steps = int(self.time_limit)
        c.starts.extend(self.input_start_ori_array)
        c.goals.extend(self.input_goal_array)
        self._conn.send(env)
        joined = self._await("room_joined").room_joined
        nodes = sorted(joined.map.nodes, key=lambda n: n.id)
        self.n_nodes = self.n_actions = len(nodes)
        self.pos = {n.id: [n.x, n.y] for n in nodes}
        self._edges = [(e.u, e.v) for e in joined.map.edges]
        self._order = reference_avail_order(self.n_nodes, self._edges)
        self._graph = None
        claim = pb.Envelope()
        claim.claim_drones.count = self.agent_num
        if self._swarm:  # full frames: a DRP room sends no deltas
            claim.claim_drones.observations = pb.OBSERVE_SWARM
        self._conn.send(claim)
        claimed = self._await("claimed").claimed
        if len(claimed.drones) != self.agent_num:
            raise self._client.SkylaneError(f"claimed {len(claimed.drones)} of "
                                            f"{self.agent_num} drones of room {self.room}")

    def _await(self, kind):
        while True:
            env = self._conn.recv()
            which = env.WhichOneof("body")
            if which == kind:
                return env
            self._check(env)
            self._pending.append(env)

    def _check(self, env):
        which = env.WhichOneof("body")
        pb = self._pb
        if which == "error" and (env.error.fatal or env.error.code != pb.INVALID_NODE):
            raise self._client.SkylaneError(
                f"{pb.ErrorCode.Name(env.error.code)}: {env.error.message}", env.error.code, True)
        if which in ("room_closed", "goodbye"):
            raise self._client.SkylaneError(f"room {self.room} closed")

    def _next(self):
        return self._pending.pop(0) if self._pending else self._conn.recv()

    def _frame(self, step):
        """Reads until this episode's SwarmObservation of `step`; returns it."""
        while True:
            env = self._next()
            which = env.WhichOneof("body")
            if which == "swarm_observation":
                f = env.swarm_observation
                if f.episode == self._episode and f.step == step:
                    return f
            elif which not in ("observation", "step_result"):
                self._check(env)

    def _take_frame(self, frame):
        """The views, joint observation and acting drones of a SwarmObservation (always full)."""
        self._views = list(frame.drones)
        self._obs_rows = self._rows(frame.drp_obs)
        return {a.drone: (frame.episode, frame.step) for a in frame.acting}

    def _observations(self):
        """Reads this step's Observations (one per drone that must act); returns them."""
        wanted = {i for i, v in enumerate(self._views)
                  if v.status == self._pb.STATUS_ACTIVE}
        got = {}
        while wanted - set(got):
            env = self._next()
            if env.WhichOneof("body") == "observation":
                o = env.observation
                if o.episode == self._episode and o.step == self._step:
                    got[o.drone] = (o.episode, o.step)
            else:
                self._check(env)
        return got

    def _rows(self, flat):
        return np.array(flat, dtype=np.float64).reshape(self.agent_num, 2 * self.n_nodes)

    # --- the reference's methods -----------------------------------------------------------

    def reset(self):
        """Waits for the room's next episode; returns the observations."""
        while True:
            env = self._next()
            if env.WhichOneof("body") == "episode_start":
                start = env.episode_start
                break
            self._check(env)
        self._episode = start.episode
        self.start_ori_array = list(start.starts)
        self.goal_array = list(start.goals)
        self._step = 0
        self._done = False
        self._prev_done = [False] * self.agent_num
        self.episode_account += 1
        self._wait = np.zeros(self.agent_num)
        self._distance = np.zeros(self.agent_num)
        if self._swarm:
            self._acting = self._take_frame(self._frame(0))
            return self._obs_rows.copy()
        # Every drone acts at step 0: the first Observation carries the joint observation.
        self._views = [None] * self.agent_num
        got = {}
        while len(got) < self.agent_num:
            env = self._next()
            if env.WhichOneof("body") == "observation" and \
                    env.observation.episode == self._episode:
                got[env.observation.drone] = env.observation
            else:
                self._check(env)
        self._acting = {d: (o.episode, o.step) for d, o in got.items()}
        first = got[min(got)]
        self._views = list(first.drones)
        self._obs_rows = self._rows(first.drp_obs)
        return self._obs_rows.copy()

    def step(self, joint_action):
        """One step in the room: (obs, rewards, dones, info) as the in-process DrpEnv."""
        if self._done:
            raise RuntimeError("DrpEnv.step called after the episode ended; call reset()")
        if len(joint_action) < self.agent_num:
            raise IndexError(f"step: {len(joint_action)} actions for {self.agent_num} drones")
        pb = self._pb
        batch = []
        for d, (episode, step) in sorted(self._acting.items()):
            env = pb.Envelope()
            env.action.episode = episode
            env.action.step = step
            env.action.drone = d
            env.action.target = _node(joint_action[d], self.n_nodes)
            batch.append(env)
        self._conn.send_many(batch)
        while True:
            env = self._next()
            if env.WhichOneof("body") == "step_result" and \
                    env.step_result.episode == self._episode and \
                    env.step_result.step == self._step + 1:
                result = env.step_result
                break
            if env.WhichOneof("body") not in ("observation", "step_result",
                                              "swarm_observation"):
                self._check(env)
        before = self._views
        self._step = result.step
        if self._swarm:  # the state after the step and who acts next, in one frame
            acting = self._take_frame(self._frame(result.step))
        else:
            self._views = list(result.drones)
            self._obs_rows = self._rows(result.drp_obs)
        int_rewards = all(isinstance(v, int) for v in self.reward_list.values())
        rewards = [int(r) if int_rewards and float(r).is_integer() else float(r)
                   for r in result.rewards]
        dones = [bool(v.drp_done) for v in self._views]
        goal = not result.drp_collision
        for i, v in enumerate(self._views):
            self._wait[i] = v.drp_wait
            self._distance[i] = v.drp_distance
            arrived_now = (v.status == pb.STATUS_ARRIVED and
                           before[i].status != pb.STATUS_ARRIVED)
            goal = goal and v.status == pb.STATUS_ARRIVED and (arrived_now or self._prev_done[i])
        self._prev_done = dones
        info = {"goal": goal, "collision": bool(result.drp_collision),
                "timeup": bool(result.drp_timeup), "distance_from_start": self._distance,
                "step": result.step, "wait": self._wait}
        self._done = all(dones)
        if self._done:
            self.log[self.episode_account] = {
                "result": ("goal" if goal else "collision" if info["collision"]
                           else "timeup" if info["timeup"] else "exception"),
                "termination_time": result.step, "distance_from_start": self._distance}
        elif self._swarm:
            self._acting = acting
        else:
            self._acting = self._observations()
        return self._obs_rows.copy(), rewards, dones, info

    def get_avail_agent_actions(self, agent_id, n_actions):
        v = self._views[agent_id]
        goal = self.goal_array[agent_id]
        if v.status == self._pb.STATUS_ARRIVED or [v.x, v.y] == self.pos[goal]:
            avail = [goal]
        elif v.kind == self._pb.ON_EDGE and self._hot:  # its current_goal, None: nothing
            avail = [] if v.drp_current_goal < 0 else [int(v.drp_current_goal)]
        elif v.kind == self._pb.ON_EDGE:
            avail = [v.drp_target]
        else:
            avail = list(self._order[v.node])
        onehot = np.zeros(n_actions)
        onehot[[a for a in avail if a < n_actions]] = 1
        return onehot, avail

    def get_obs(self):
        return self.obs

    def get_pos_list(self):
        if self._hot:
            return [self._place(v) for v in self._views]
        out = []  # a server of minor < 5: the place from the drone's kind (cases B-D differ)
        for i, v in enumerate(self._views):
            if v.kind == self._pb.AT_NODE:
                out.append({"type": "n", "pos": v.node})
                continue
            row = self._obs_rows[i][:self.n_nodes]
            s, g = v.drp_start, v.drp_target
            half = np.zeros(self.n_nodes)
            half[s] = row[s]
            half[g] = round(1.0 - row[s], 2)  # g may carry the -1 mark; r = 1 - (1 - r)
            out.append({"type": "e", "pos": (min(s, g), max(s, g)), "current_goal": g,
                        "current_start": s, "obs": half})
        return out

    def _place(self, v):
        """get_pos_list's entry from the reference's one-hot position (minor 5)."""
        nodes = [int(n) for n in v.drp_hot_nodes]
        if len(nodes) == 1:
            return {"type": "n", "pos": nodes[0]}
        half = np.zeros(self.n_nodes)
        for n, value in zip(nodes, v.drp_hot_values):
            half[n] = value
        return {"type": "e", "pos": tuple(nodes),
                "current_goal": None if v.drp_current_goal < 0 else int(v.drp_current_goal),
                "current_start": int(v.drp_start), "obs": half}

    def get_log(self, epi):
        return self.log[epi]

    def close(self):
        if self._conn is not None:
            self._conn.close()
            self._conn = None

    # --- attributes ------------------------------------------------------------------------

    @property
    def obs(self):
        return tuple(np.array([v.x, v.y, self.start_ori_array[i], self.goal_array[i]])
                     for i, v in enumerate(self._views))

    @property
    def current_start(self):
        return [v.drp_start for v in self._views]

    @property
    def current_goal(self):
        if self._hot:
            return [None if v.drp_current_goal < 0 else int(v.drp_current_goal)
                    for v in self._views]
        return [None if v.drp_target < 0 else v.drp_target for v in self._views]

    @property
    def terminated(self):
        return [bool(v.drp_done) for v in self._views]

    @property
    def step_account(self):
        return self._step

    @property
    def G(self):  # pylint: disable=invalid-name
        if self._graph is None:
            self._graph = reference_graph(self.n_nodes, self._edges, self.pos)
        return self._graph


def _node(action, n_nodes):
    """The node id an action names, else -1 (the server then lets the drone wait)."""
    try:
        value = float(action)
    except (TypeError, ValueError):
        return -1
    if value != value or not value.is_integer() or not 0 <= value < n_nodes:
        return -1
    return int(value)
