#!/usr/bin/python3
"""skylane.ParallelEnv behind a real skylane-server on loopback: the same conformance checks as in
process, the same seed giving the same whole trajectory, and the very same trajectory as the
in-process world. $SKYLANE_SERVER is the server binary; run with /usr/bin/python3."""

import itertools
import os
import subprocess
import sys
import unittest

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import skylane  # noqa: E402
from conformance import (parallel_api_check, parallel_seed_check, same_trajectory,  # noqa: E402
                         trajectory)

SERVER = os.environ.get("SKYLANE_SERVER", "build/bin/skylane-server")
_rooms = itertools.count()


class NetworkEnvTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = subprocess.Popen([SERVER, "--port", "0", "--log-level", "warn"],
                                      stdout=subprocess.PIPE, text=True)
        line = cls.server.stdout.readline()
        assert "listening on" in line, line
        cls.address = "127.0.0.1:" + line.strip().rsplit(":", 1)[1]

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        assert cls.server.wait(timeout=10) == 0
        cls.server.stdout.close()

    def env(self, **kw):
        kw.setdefault("map", "near-grid9")
        kw.setdefault("drones", 3)
        e = skylane.ParallelEnv(server=self.address, room="r%d" % next(_rooms), create=True,
                                timeout=10.0, **kw)
        self.addCleanup(e.close)
        return e

    def test_api(self):
        env = self.env(map="aoba18", max_steps=80)
        self.assertEqual(env.possible_agents, ["drone_0", "drone_1", "drone_2"])
        self.assertEqual(env.observation_space("drone_0").shape, (24,))
        self.assertEqual(env.action_space("drone_0").n, 18)
        self.assertGreater(parallel_api_check(env, num_cycles=300), 0)

    def test_seed_gives_the_same_whole_trajectory(self):
        parallel_seed_check(lambda: self.env(map="near-grid9"), seed=4, episodes=3)

    def test_same_trajectory_as_in_process(self):
        for map_name, observation in (("aoba18", "features"), ("near-grid9", "tau")):
            net = trajectory(self.env(map=map_name, observation=observation), 12, 3)
            local = trajectory(skylane.ParallelEnv(map=map_name, drones=3,
                                                   observation=observation), 12, 3)
            self.assertGreater(len(net), 10)
            same_trajectory(net, local)

    def test_render_and_state(self):
        env = self.env(render_mode="rgb_array")
        env.reset(seed=1)
        self.assertEqual(env.state().shape, (3, 7))
        self.assertEqual(env.render().shape, (480, 480, 3))

    def test_bad_server_address(self):
        with self.assertRaises(ValueError):
            skylane.ParallelEnv(server="no-port", room="x")


if __name__ == "__main__":
    unittest.main()
