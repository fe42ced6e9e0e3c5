#!/usr/bin/python3
"""The Python client against the real skylane-server: ParallelEnv shapes, masks, rewards, errors.
Run with /usr/bin/python3 (Debian's python3-protobuf). Argument: path of skylane-server."""

import os
import subprocess
import sys
import threading
import time
import unittest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                "client", "python"))
import skylane_client  # noqa: E402
from skylane_client import SkylaneParallelEnv, SkylaneError, pb  # noqa: E402

SERVER = sys.argv.pop(1) if len(sys.argv) > 1 else "build/bin/skylane-server"


class PythonEnvTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = subprocess.Popen([SERVER, "--port", "0", "--log-level", "warn"],
                                      stdout=subprocess.PIPE, text=True)
        line = cls.server.stdout.readline()
        assert "listening on" in line, line
        cls.port = int(line.strip().rsplit(":", 1)[1])

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        assert cls.server.wait(timeout=10) == 0
        cls.server.stdout.close()

    def test_parallel_env_episodes(self):
        env = SkylaneParallelEnv(port=self.port, room="py", drones=2, name="py-test",
                                 create={"map": "near-grid9", "num_drones": 2, "max_steps": 60,
                                         "vanish_at_goal": True, "max_episodes": 5})
        episodes = 0
        for _ in range(5):
            observations, infos = env.reset(seed=17)
            self.assertEqual(sorted(observations), ["drone_0", "drone_1"])
            self.assertEqual(env.agents, env.possible_agents)
            for agent, obs in observations.items():
                self.assertEqual(len(obs["action_mask"]), 9)
                self.assertEqual(obs["action_mask"][obs["self"]["node"]], 1)  # waiting is allowed
                self.assertEqual(obs["self"]["start"], infos[agent]["task"]["starts"][obs["drone"]])
                self.assertEqual(len(obs["drones"]), 2)
            steps = 0
            while env.agents:
                # Every drone always waits (always valid), so each episode truncates.
                actions = {a: observations[a]["self"]["node"] for a in env.agents}
                observations, rewards, terms, truncs, infos = env.step(actions)
                steps += 1
                for a in rewards:
                    self.assertEqual(rewards[a], -1.0)
                    self.assertIn("team_reward", infos[a])
            self.assertEqual(steps, 60)
            self.assertTrue(all(truncs.values()))
            self.assertFalse(any(terms.values()))
            episodes += 1
        with self.assertRaises(SkylaneError):
            env.reset()  # the room closed after max_episodes
        self.assertEqual([e.episode for e in env.episode_ends], [0, 1, 2, 3, 4])
        self.assertIn("finished 5 episode", env.closed_reason)
        env.close()

    def test_greedy_agent_arrives(self):
        sys.path.insert(0, os.path.join(os.path.dirname(skylane_client.__file__)))
        import example_agent
        env = SkylaneParallelEnv(port=self.port, room="py-greedy", drones=1, name="greedy",
                                 create={"map": "aoba18", "num_drones": 1, "max_episodes": 3})
        cache, arrived = {}, 0
        for _ in range(3):
            observations, _ = env.reset(seed=3)
            while env.agents:
                actions = {a: example_agent.greedy_action(env, observations[a], cache)
                           for a in env.agents}
                observations, rewards, terms, truncs, infos = env.step(actions)
                if terms.get("drone_0"):
                    arrived += observations["drone_0"]["self"]["status"] == "STATUS_ARRIVED"
        self.assertEqual(arrived, 3)  # alone on the map, shortest paths always arrive
        env.close()

    def test_waits_for_a_room_created_later(self):
        kept = []

        def create_later():
            time.sleep(0.3)
            conn = skylane_client.Connection("127.0.0.1", self.port)
            hello = pb.Envelope()
            hello.hello.protocol_major = skylane_client.PROTOCOL_MAJOR
            hello.hello.client_name = "creator"
            hello.hello.role = pb.ROLE_OBSERVER
            conn.send(hello)
            create = pb.Envelope()
            create.create_room.config.name = "py-late"
            create.create_room.config.map = "near-grid9"
            create.create_room.config.num_drones = 1
            conn.send(create)
            while conn.recv().WhichOneof("body") != "room_joined":
                pass
            kept.append(conn)

        creator = threading.Thread(target=create_later)
        creator.start()
        env = SkylaneParallelEnv(port=self.port, room="py-late", drones=1, wait=20.0)
        observations, _ = env.reset()
        self.assertEqual(list(observations), ["drone_0"])
        env.close()
        creator.join()
        for conn in kept:
            conn.close()

    def test_errors_are_typed(self):
        with self.assertRaises(SkylaneError) as ctx:
            SkylaneParallelEnv(port=self.port, room="no-such-room").reset()
        self.assertEqual(ctx.exception.code, pb.UNKNOWN_ROOM)
        env = SkylaneParallelEnv(port=self.port, room="py-bad", drones=1,
                                 create={"map": "near-grid9", "num_drones": 1, "max_steps": 5})
        observations, _ = env.reset()
        env.step({"drone_0": 12345})  # out of range: the drone waits, a warning arrives
        env.step({"drone_0": observations["drone_0"]["self"]["node"]})
        self.assertIn(pb.INVALID_NODE, [e.code for e in env.errors])
        env.close()


if __name__ == "__main__":
    unittest.main(verbosity=2)
