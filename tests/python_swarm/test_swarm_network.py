#!/usr/bin/python3
"""Swarm observations (protocol 1.4) from Python, against a real skylane-server on loopback: the
network ParallelEnv flies the very same trajectories over the old messages (an Observation per
drone) and the new ones (one SwarmObservation per step, full or deltas) as in process; skylane.drp's
remote mode returns the same as the in-process drop-in over both; the client's SwarmState refuses
a delta after a lost frame and a SwarmResync brings a full frame. $SKYLANE_SERVER is the server
binary; run with /usr/bin/python3."""

import gzip
import itertools
import json
import os
import subprocess
import sys
import unittest

import numpy as np

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
import skylane  # noqa: E402
import skylane.drp  # noqa: E402
from conformance import same_trajectory, trajectory  # noqa: E402
from skylane.parallel_env import _import_client  # noqa: E402

_import_client()
import skylane_client  # noqa: E402

pb = skylane_client.pb
SOURCE = os.environ.get("SKYLANE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SERVER = os.environ.get("SKYLANE_SERVER", "build/bin/skylane-server")
GOLDEN = os.path.join(SOURCE, "tests", "data", "drp", "golden-1.jsonl.gz")
MESSAGES = ("per_drone", "swarm", "swarm_deltas")
_rooms = itertools.count()


class SwarmNetworkTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = subprocess.Popen([SERVER, "--port", "0", "--log-level", "warn",
                                       "--maps-dir", os.path.join(SOURCE, "maps")],
                                      stdout=subprocess.PIPE, text=True)
        line = cls.server.stdout.readline()
        assert "listening on" in line, line
        cls.port = int(line.strip().rsplit(":", 1)[1])
        cls.address = "127.0.0.1:%d" % cls.port

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        assert cls.server.wait(timeout=10) == 0
        cls.server.stdout.close()

    def env(self, messages, **kw):
        e = skylane.ParallelEnv(server=self.address, room="s%d" % next(_rooms), create=True,
                                timeout=10.0, observation_messages=messages, **kw)
        self.addCleanup(e.close)
        return e

    def test_parallel_env_same_trajectory_over_old_and_new_messages(self):
        for map_name, observation, drones in (("aoba18", "features", 3), ("near-grid9", "tau", 3),
                                               ("aoba43", "features", 8)):
            local = trajectory(skylane.ParallelEnv(map=map_name, drones=drones,
                                                   observation=observation), 12, 3)
            self.assertGreater(len(local), 10)
            for messages in MESSAGES:
                env = self.env(messages, map=map_name, drones=drones, observation=observation)
                net = trajectory(env, 12, 3)
                same_trajectory(net, local)
                swarm = env._net.client.swarm  # pylint: disable=protected-access
                if messages == "per_drone":
                    self.assertIsNone(swarm)
                else:
                    # one frame per step and one of the final state per episode
                    self.assertGreaterEqual(swarm.frames, len(local), messages)
                    self.assertEqual(swarm.gaps, 0, messages)

    def test_raw_observation_dicts_are_equal(self):
        """skylane_client's own dicts (every drone, masks) over both message kinds."""
        runs = {}
        for messages in ("per_drone", "swarm_deltas"):
            c = skylane_client.SkylaneParallelEnv(
                port=self.port, room="raw%d" % next(_rooms), drones=4, timeout=10.0,
                create={"map": "aoba18", "num_drones": 4, "vanish_at_goal": False,
                        "on_collision": "remove_drones", "max_steps": 60, "seed": 3},
                observation_messages=messages)
            self.addCleanup(c.close)
            seen = []
            obs, _ = c.reset()
            seen.append(obs)
            while c.agents:
                acts = {a: max(i for i, m in enumerate(o["action_mask"]) if m)
                        for a, o in obs.items() if a in c.agents}
                obs, rewards, terms, truncs, infos = c.step(acts)
                seen.append((obs, rewards, terms, truncs,
                             {a: (i["events"], i["timed_out"]) for a, i in infos.items()}))
            runs[messages] = seen
        self.assertGreater(len(runs["per_drone"]), 5)
        self.assertEqual(runs["per_drone"], runs["swarm_deltas"])

    def test_drp_remote_same_as_in_process_over_old_and_new_messages(self):
        episodes = []
        with gzip.open(GOLDEN, "rt") as f:
            for line in f:
                episodes.append(json.loads(line))
                if len(episodes) == 6:
                    break
        for e in episodes:
            kwargs = {"start_ori_array": e["starts"], "goal_array": e["goals"],
                      "collision": e["collision"], "time_limit": e["time_limit"]}
            env_id = f"drp_env:drp-{e['drones']}agent_{e['map']}-v2"
            envs = [skylane.drp.make(env_id, maps_dir=os.path.join(SOURCE, "maps", "drp"),
                                     **kwargs)]
            for messages in ("per_drone", "swarm"):
                remote = skylane.drp.make(env_id, server=self.address,
                                          observation_messages=messages, **kwargs)
                self.addCleanup(remote.close)
                envs.append(remote)
            results = [[env.reset(), env.get_pos_list()] for env in envs]
            for s in e["steps"]:
                for env, out in zip(envs, results):
                    out.append([env.get_avail_agent_actions(i, env.n_actions)
                                for i in range(env.agent_num)])
                    out.append(env.step(s["actions"]))
                    out.append(env.get_pos_list())
                    out.append(env.obs)
            for other in results[1:]:
                _same(self, results[0], other, f"{e['map']} {e['collision']}")

    def test_a_lost_delta_is_detected_and_resynchronised(self):
        conn = skylane_client.Connection("127.0.0.1", self.port, 10.0)
        self.addCleanup(conn.close)

        def send(**fields):
            env = pb.Envelope()
            for name, value in fields.items():
                getattr(env, name).CopyFrom(value)
            conn.send(env)

        def until(kind):
            while True:
                env = conn.recv()
                self.assertNotEqual(env.WhichOneof("body"), "error", env)
                if env.WhichOneof("body") == kind:
                    return getattr(env, kind)

        send(hello=pb.Hello(protocol_major=1, protocol_minor=4, client_name="py-raw"))
        self.assertGreaterEqual(until("welcome").protocol_minor, 4)
        send(create_room=pb.CreateRoom(config=pb.RoomConfig(
            name="gap%d" % next(_rooms), map="aoba18", num_drones=3, seed=2, max_steps=80,
            on_collision=pb.COLLISION_REMOVE_DRONES)))
        until("room_joined")
        send(claim_drones=pb.ClaimDrones(count=3, observations=pb.OBSERVE_SWARM_DELTAS))
        state = skylane_client.SwarmState()
        lost = resynced = False
        for _ in range(40):
            frame = until("swarm_observation")
            if not lost and not frame.full and frame.step >= 1:
                lost = True  # not applied; its legal actions still answer the step
            elif not state.apply(frame):
                self.assertTrue(lost)
                self.assertEqual(state.gaps, 1)
                send(swarm_resync=pb.SwarmResync())
                full = until("swarm_observation")
                self.assertTrue(full.full)
                self.assertEqual((full.step, full.seq), (frame.step, frame.seq + 1))
                self.assertTrue(state.apply(full))
                frame, resynced = full, True
            if not frame.acting:
                break
            for a in frame.acting:
                send(action=pb.Action(episode=frame.episode, step=frame.step, drone=a.drone,
                                      target=a.legal[-1]))
        self.assertTrue(resynced)


def _same(test, a, b, where):
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        test.assertTrue(np.array_equal(np.asarray(a), np.asarray(b)), f"{where}: {a} {b}")
    elif isinstance(a, dict):
        test.assertEqual(list(a), list(b), where)
        for k in a:
            _same(test, a[k], b[k], f"{where}.{k}")
    elif isinstance(a, (list, tuple)):
        test.assertEqual(len(a), len(b), where)
        for i, (x, y) in enumerate(zip(a, b)):
            _same(test, x, y, f"{where}[{i}]")
    else:
        test.assertEqual(a, b, where)
        test.assertEqual(type(a), type(b), where)


if __name__ == "__main__":
    unittest.main()
