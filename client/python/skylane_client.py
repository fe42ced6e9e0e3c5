"""A Python client for skylane-server, shaped like a PettingZoo ParallelEnv.

Run it with /usr/bin/python3: Debian's python3-protobuf (3.21) lives there; a `python3` earlier on
PATH (a venv, conda) may not have it. python3-protobuf 3.21 has no delimited-message helper, so
the 4-byte big-endian length prefix is written and read here by hand (see docs/PROTOCOL.md).

The generated module skylane_pb2.py is not checked in. It is found, in order: next to this file
(build/python and an installed package hold both); in the directory named by $SKYLANE_PB2_DIR; in <repo>/build*/python/ (CMake generates it there at build time);
otherwise protoc is run on proto/skylane.proto into a temporary directory.

    env = SkylaneParallelEnv(port=7415, room="default", drones=1)
    observations, infos = env.reset()
    while env.agents:
        actions = {a: policy(observations[a]) for a in env.agents}
        observations, rewards, terminations, truncations, infos = env.step(actions)
"""

import glob
import importlib
import os
import socket
import struct
import subprocess
import sys
import tempfile
import time

_HERE = os.path.dirname(os.path.abspath(__file__))
_REPO = os.path.normpath(os.path.join(_HERE, "..", ".."))


def _load_pb2():
    candidates = [_HERE]  # next to this file (build/python, an installed package)
    if os.environ.get("SKYLANE_PB2_DIR"):
        candidates.append(os.environ["SKYLANE_PB2_DIR"])
    candidates += sorted(glob.glob(os.path.join(_REPO, "build*", "python")))
    for directory in candidates:
        if os.path.exists(os.path.join(directory, "skylane_pb2.py")):
            sys.path.insert(0, directory)
            return importlib.import_module("skylane_pb2")
    out = tempfile.mkdtemp(prefix="skylane_pb2_")
    proto_dir = os.path.join(_REPO, "proto")
    subprocess.run(["protoc", "--python_out=" + out, "-I", proto_dir,
                    os.path.join(proto_dir, "skylane.proto")], check=True)
    sys.path.insert(0, out)
    return importlib.import_module("skylane_pb2")


pb = _load_pb2()

PROTOCOL_MAJOR = pb.PROTOCOL_MAJOR
PROTOCOL_MINOR = 4  # swarm observations (docs/PROTOCOL.md section 4a)
HEADER = struct.Struct(">I")  # 4-byte big-endian payload length
# How a client asks for its drones' observations (ClaimDrones.observations, minor 4).
OBSERVATION_MESSAGES = {"per_drone": pb.OBSERVE_PER_DRONE, "swarm": pb.OBSERVE_SWARM,
                        "swarm_deltas": pb.OBSERVE_SWARM_DELTAS}


class SkylaneError(Exception):
    """An Error message from the server (code is a pb.ErrorCode value) or a broken connection."""

    def __init__(self, message, code=pb.ERROR_NONE, fatal=True):
        super().__init__(message)
        self.code = code
        self.fatal = fatal

    @property
    def code_name(self):
        return pb.ErrorCode.Name(self.code)


class Connection:
    """One framed TCP connection: send(envelope), recv(timeout) -> envelope."""

    def __init__(self, host, port, timeout=30.0):
        self.sock = socket.create_connection((host, port), timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.timeout = timeout
        self.buffer = b""

    def send(self, envelope):
        self.send_many([envelope])

    def send_many(self, envelopes):
        """Several envelopes in one write (one TCP segment for a step's actions)."""
        frames = []
        for envelope in envelopes:
            payload = envelope.SerializeToString()
            frames.append(HEADER.pack(len(payload)) + payload)
        self.sock.sendall(b"".join(frames))

    def _read_exact(self, n, deadline):
        while len(self.buffer) < n:
            left = deadline - time.monotonic()
            if left <= 0:
                raise SkylaneError("timed out waiting for the server", fatal=False)
            self.sock.settimeout(left)
            try:
                chunk = self.sock.recv(65536)
            except socket.timeout:
                raise SkylaneError("timed out waiting for the server", fatal=False)
            if not chunk:
                raise SkylaneError("the server closed the connection")
            self.buffer += chunk
        data, self.buffer = self.buffer[:n], self.buffer[n:]
        return data

    def recv(self, timeout=None):
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        (length,) = HEADER.unpack(self._read_exact(HEADER.size, deadline))
        envelope = pb.Envelope()
        envelope.ParseFromString(self._read_exact(length, deadline))
        return envelope

    def close(self):
        try:
            self.sock.close()
        except OSError:
            pass


def _drone_dict(view):
    return {
        "drone": view.drone,
        "on_edge": view.kind == pb.ON_EDGE,
        "node": view.node,
        "next": view.next if view.kind == pb.ON_EDGE else -1,
        "progress": view.progress,
        "edge_steps": view.edge_steps,
        "status": pb.DroneStatus.Name(view.status),
        "start": view.start,
        "goal": view.goal,
        "cost": view.cost,
    }


def _predicted(d):
    """The view a SwarmObservation delta assumes for a drone it leaves out (skylane.proto): an
    active drone's cost grows by 1 and, on an edge, its progress (AT the far end once done).
    Inactive drones keep their dict (shared between the states of two steps)."""
    if d["status"] != "STATUS_ACTIVE":
        return d
    d = dict(d)
    d["cost"] += 1
    if d["on_edge"]:
        d["progress"] += 1
        if d["progress"] >= d["edge_steps"]:
            d.update(on_edge=False, node=d["next"], next=-1, progress=0, edge_steps=0)
    return d


class SwarmState:
    """A client's copy of the swarm (protocol 1.4): kept current by SwarmObservation full frames
    and deltas. apply(frame) returns False on a gap (a delta that does not follow the last frame
    applied); the state is then stale until a full frame, which the client asks for with
    SwarmResync. `drones` is a new list (of _drone_dict dicts) after every frame."""

    def __init__(self):
        self.valid = False
        self.seq = 0
        self.episode = None
        self.step = -1
        self.drones = []
        self.gaps = 0
        self.frames = 0

    def apply(self, f):
        if not f.full:
            if (not self.valid or f.base_seq != self.seq or f.episode != self.episode or
                    f.num_drones != len(self.drones)):
                self.valid = False
                self.gaps += 1
                return False
            drones = [_predicted(d) for d in self.drones]
        else:
            if f.num_drones != len(f.drones):
                raise SkylaneError("a full SwarmObservation of %d views for %d drones"
                                   % (len(f.drones), f.num_drones))
            drones = [None] * f.num_drones
        for v in f.drones:
            if not 0 <= v.drone < len(drones):
                raise SkylaneError("SwarmObservation: drone %d of %d" % (v.drone, len(drones)))
            drones[v.drone] = _drone_dict(v)
        self.drones = drones
        self.valid = True
        self.seq, self.episode, self.step = f.seq, f.episode, f.step
        self.frames += 1
        return True


class _SwarmDroneObservation:
    """One acting drone of a SwarmObservation, shaped like the Observation message it replaces."""

    __slots__ = ("episode", "step", "drone", "states", "legal")

    def __init__(self, frame, states, acting):
        self.episode, self.step, self.drone = frame.episode, frame.step, acting.drone
        self.states = states
        self.legal = list(acting.legal)


def _event_dict(event):
    return {"type": pb.EventType.Name(event.type), "drone": event.drone, "other": event.other,
            "node": event.node, "node2": event.node2}


class SkylaneParallelEnv:
    """The drones this client controls in one room of a skylane-server, as a ParallelEnv.

    Agents are named "drone_<index>". Each observation is a dict: step, episode, drone, self (its
    own state: node, or edge node->next with progress/edge_steps; start, goal), drones (every
    drone's state), and action_mask (|V| ints, 1 = a node it may name: its own node = wait, and
    its neighbours; on an edge only `next`). An action is a node id.

    reset(seed) joins the room (creating it first when `create` is given; `seed` then seeds the
    room) and claims `drones` drones the first time, then waits for the next episode. The room's
    seed decides the tasks: episode k is GenerateTask(|V|, N, seed, k) on the server, so `seed`
    on later resets is ignored (a shared room cannot be reseeded by one client).
    """

    metadata = {"name": "skylane_parallel_v1", "render_modes": []}

    def __init__(self, host="127.0.0.1", port=7415, room="default", drones=1,
                 name="python-env", create=None, timeout=30.0, wait=0.0,
                 observation_messages="swarm_deltas"):
        self.host, self.port, self.room, self.num_claim = host, port, room, drones
        self.name, self.create, self.timeout = name, create, timeout
        self.wait = wait  # seconds to retry while the server or the room is not there yet
        if observation_messages not in OBSERVATION_MESSAGES:
            raise ValueError("observation_messages: expected one of %s, got %r"
                             % (sorted(OBSERVATION_MESSAGES), observation_messages))
        # With a server of minor >= 4: one SwarmObservation per step instead of an Observation
        # per drone ("per_drone": the old messages). The results are the same.
        self.observation_messages = observation_messages
        self.swarm = None         # SwarmState once the server serves swarm observations
        self.conn = None
        self.map = None
        self.num_nodes = 0
        self.neighbors = {}
        self.possible_agents = []
        self.agents = []
        self.errors = []          # non-fatal server errors (warnings), in order
        self.policy_updates = []  # relayed PolicyUpdate messages
        self.episode = None
        self.episode_ends = []    # EpisodeEnd messages seen
        self.closed_reason = None
        self._obs = {}            # agent -> latest Observation message
        self._step = 0

    # -- connection -----------------------------------------------------------------------
    def _connect(self, seed):
        self.conn = Connection(self.host, self.port, self.timeout)
        hello = pb.Envelope()
        hello.hello.protocol_major = PROTOCOL_MAJOR
        hello.hello.protocol_minor = PROTOCOL_MINOR
        hello.hello.client_name = self.name
        hello.hello.role = pb.ROLE_DRONE
        self.conn.send(hello)
        self.welcome = self._await("welcome").welcome
        env = pb.Envelope()
        if self.create is not None:
            config = env.create_room.config
            config.name = self.room
            for key, value in self.create.items():
                if key == "on_collision":
                    value = (pb.COLLISION_REMOVE_DRONES if value == "remove_drones"
                             else pb.COLLISION_END_EPISODE)
                setattr(config, key, value)
            if seed is not None:
                config.seed = seed
        else:
            env.join_room.room = self.room
        self.conn.send(env)
        joined = self._await("room_joined").room_joined
        self.room_info, self.map = joined.room, joined.map
        self.num_nodes = len(self.map.nodes)
        self.neighbors = {n.id: [] for n in self.map.nodes}
        for e in self.map.edges:
            self.neighbors[e.u].append((e.v, e.steps))
            self.neighbors[e.v].append((e.u, e.steps))
        claim = pb.Envelope()
        claim.claim_drones.count = self.num_claim
        mode = OBSERVATION_MESSAGES[self.observation_messages]
        if self.welcome.protocol_minor >= 4 and mode != pb.OBSERVE_PER_DRONE:
            claim.claim_drones.observations = mode
            self.swarm = SwarmState()
        self.conn.send(claim)
        claimed = self._await("claimed").claimed
        self.possible_agents = ["drone_%d" % d for d in claimed.drones]

    def _await(self, kind):
        """Reads until a message of `kind`; keeps others for later; raises on an Error reply."""
        while True:
            env = self.conn.recv()
            which = env.WhichOneof("body")
            if which == kind:
                return env
            if which == "error" and (env.error.fatal or env.error.code not in _ASYNC_ERRORS):
                raise SkylaneError("%s: %s" % (pb.ErrorCode.Name(env.error.code),
                                               env.error.message), env.error.code, True)
            self._pending.append(env)

    def _next(self):
        if self._pending:
            return self._pending.pop(0)
        return self.conn.recv()

    def _handle_async(self, env):
        """Messages that are not part of the lockstep; returns False when the room is over."""
        which = env.WhichOneof("body")
        if which == "error":
            if env.error.fatal:
                raise SkylaneError("%s: %s" % (pb.ErrorCode.Name(env.error.code),
                                               env.error.message), env.error.code, True)
            self.errors.append(env.error)
        elif which == "policy_update":
            self.policy_updates.append(env.policy_update)
        elif which == "episode_end":
            self.episode_ends.append(env.episode_end)
        elif which in ("room_closed", "goodbye"):
            self.closed_reason = (env.room_closed.reason if which == "room_closed"
                                  else env.goodbye.reason)
            return False
        return True

    # -- observations ---------------------------------------------------------------------
    def _observation(self, msg):
        if isinstance(msg, _SwarmDroneObservation):
            mask = [0] * self.num_nodes
            for v in msg.legal:
                mask[v] = 1
            # "drones" is the step's state, one list shared by the agents of this step
            return {"episode": msg.episode, "step": msg.step, "drone": msg.drone,
                    "self": dict(msg.states[msg.drone]), "drones": msg.states,
                    "action_mask": mask}
        me = msg.drones[msg.drone]
        return {
            "episode": msg.episode,
            "step": msg.step,
            "drone": msg.drone,
            "self": _drone_dict(me),
            "drones": [_drone_dict(v) for v in msg.drones],
            "action_mask": [1 if b else 0 for b in msg.action_mask],
        }

    def _final_observation(self, result, drone):
        view = result.drones[drone]
        return {"episode": result.episode, "step": result.step, "drone": drone,
                "self": _drone_dict(view), "drones": [_drone_dict(v) for v in result.drones],
                "action_mask": [0] * self.num_nodes}

    def _apply_swarm(self, frame):
        """Applies a SwarmObservation; on a gap asks for a full frame and returns False."""
        if self.swarm.apply(frame):
            self._resync_sent = False
            return True
        if not getattr(self, "_resync_sent", False):
            env = pb.Envelope()
            env.swarm_resync.SetInParent()
            self.conn.send(env)
            self._resync_sent = True
        return False

    def _swarm_observations(self, frame):
        return {"drone_%d" % a.drone: _SwarmDroneObservation(frame, self.swarm.drones, a)
                for a in frame.acting}

    def _next_swarm_frame(self, step):
        """Reads until a SwarmObservation of this episode at `step` or later is applied."""
        while True:
            env = self._next()
            which = env.WhichOneof("body")
            if which == "swarm_observation":
                f = env.swarm_observation
                if self._apply_swarm(f) and f.episode == self.episode and f.step >= step:
                    return f
            elif which in ("step_result", "observation"):
                pass
            elif which == "episode_start":
                raise SkylaneError("episode %d started while waiting for the swarm of episode "
                                   "%s" % (env.episode_start.episode, self.episode), fatal=False)
            elif not self._handle_async(env):
                raise SkylaneError("room closed: %s" % self.closed_reason)

    def _collect_observations(self, wanted):
        """Reads until an Observation arrived for every agent in `wanted` (a set)."""
        got = {}
        if self.swarm is not None:
            while wanted - set(got):
                frame = self._next_swarm_frame(self._step)
                got.update(self._swarm_observations(frame))
            return got
        while wanted - set(got):
            env = self._next()
            which = env.WhichOneof("body")
            if which == "observation":
                agent = "drone_%d" % env.observation.drone
                if env.observation.episode == self.episode:
                    got[agent] = env.observation
            elif which == "step_result":
                pass  # a step we were not part of
            elif which == "episode_start":
                raise SkylaneError("episode %d started while waiting for observations of "
                                   "episode %s" % (env.episode_start.episode, self.episode),
                                   fatal=False)
            elif not self._handle_async(env):
                raise SkylaneError("room closed: %s" % self.closed_reason)
        return got

    # -- the ParallelEnv API --------------------------------------------------------------
    def connect(self, seed=None):
        """Joins (or creates) the room and claims the drones, once; reset() calls it."""
        if self.conn is None:
            deadline = time.monotonic() + self.wait
            while True:
                self._pending = []
                try:
                    self._connect(seed)
                    break
                except (OSError, SkylaneError) as e:
                    if self.conn is not None:
                        self.conn.close()
                        self.conn = None
                    retry = isinstance(e, OSError) or e.code == pb.UNKNOWN_ROOM
                    if not retry or time.monotonic() >= deadline:
                        raise
                    time.sleep(0.2)

    def reset(self, seed=None, options=None):
        self.connect(seed)
        while True:  # wait for the next episode
            env = self._next()
            which = env.WhichOneof("body")
            if which == "episode_start":
                start = env.episode_start
                break
            if which in ("observation", "step_result"):
                continue
            if which == "swarm_observation":
                self._apply_swarm(env.swarm_observation)
                continue
            if not self._handle_async(env):
                raise SkylaneError("room closed: %s" % self.closed_reason)
        self.episode = start.episode
        self._step = 0
        self.task = {"starts": list(start.starts), "goals": list(start.goals)}
        self.agents = list(self.possible_agents)
        self._obs = self._collect_observations(set(self.agents))
        self._step = next(iter(self._obs.values())).step if self._obs else 0
        observations = {a: self._observation(m) for a, m in self._obs.items()}
        infos = {a: {"task": self.task} for a in self.agents}
        return observations, infos

    def step(self, actions):
        batch = []
        for agent, msg in self._obs.items():
            env = pb.Envelope()
            env.action.episode = msg.episode
            env.action.step = msg.step
            env.action.drone = msg.drone
            node = (msg.states[msg.drone]["node"] if isinstance(msg, _SwarmDroneObservation)
                    else msg.drones[msg.drone].node)
            env.action.target = int(actions.get(agent, node))
            batch.append(env)
        self.conn.send_many(batch)  # every drone's action of this step in one write
        # The result of this step.
        while True:
            env = self._next()
            which = env.WhichOneof("body")
            if which == "step_result" and env.step_result.episode == self.episode and \
                    env.step_result.step == self._step + 1:
                result = env.step_result
                break
            if which in ("observation", "step_result", "episode_start"):
                continue
            if which == "swarm_observation":
                self._apply_swarm(env.swarm_observation)
                continue
            if not self._handle_async(env):
                raise SkylaneError("room closed: %s" % self.closed_reason)
        done = result.terminated or result.truncated
        frame = None
        if self.swarm is not None:  # the state after the step, and who acts next
            frame = self._next_swarm_frame(result.step)
            after = self.swarm.drones

            def status_of(d):
                return pb.DroneStatus.Value(after[d]["status"])
        else:
            def status_of(d):
                return result.drones[d].status
        observations, rewards, terminations, truncations, infos = {}, {}, {}, {}, {}
        live = []
        for agent in self.agents:
            d = int(agent.split("_")[1])
            status = status_of(d)
            rewards[agent] = result.rewards[d]
            terminations[agent] = result.terminated or status != pb.STATUS_ACTIVE
            truncations[agent] = result.truncated and not terminations[agent]
            infos[agent] = {
                "team_reward": result.team_reward,
                "events": [_event_dict(e) for e in result.events
                           if e.drone == d or e.other == d],
                "timed_out": any(e.type == pb.EVENT_TIMEOUT and e.drone == d
                                 for e in result.events),
            }
            if not (terminations[agent] or truncations[agent]):
                live.append(agent)
        self._step = result.step
        if done:
            live = []
        if frame is not None:
            got = self._swarm_observations(frame) if live else {}
            self._obs = {a: got[a] for a in live if a in got}
            if set(self._obs) != set(live):
                self._obs.update(self._collect_observations(set(live) - set(self._obs)))
        else:
            self._obs = self._collect_observations(set(live)) if live else {}
        for agent in self.agents:
            if agent in self._obs:
                observations[agent] = self._observation(self._obs[agent])
            elif frame is not None:
                d = int(agent.split("_")[1])
                observations[agent] = {"episode": result.episode, "step": result.step,
                                       "drone": d, "self": dict(after[d]), "drones": after,
                                       "action_mask": [0] * self.num_nodes}
            else:
                observations[agent] = self._final_observation(result, int(agent.split("_")[1]))
        self.agents = live
        return observations, rewards, terminations, truncations, infos

    def action_mask(self, agent):
        return self._observation(self._obs[agent])["action_mask"]

    def close(self):
        if self.conn is not None:
            bye = pb.Envelope()
            bye.goodbye.reason = "python client done"
            try:
                self.conn.send(bye)
            except OSError:
                pass
            self.conn.close()
            self.conn = None


_ASYNC_ERRORS = {pb.STEP_TIMEOUT, pb.STALE_ACTION, pb.DUPLICATE_ACTION, pb.INVALID_NODE}
