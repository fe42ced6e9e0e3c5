#!/usr/bin/python3
"""skylane.drp.make(..., server="host:port") flies a DRP room of a real skylane-server on
loopback: recorded golden-1 episodes (both collision modes) replayed through the networked env
return exactly what the in-process drop-in returns (obs, rewards, dones, info, positions,
get_pos_list, available actions, the log), and a bad DRP room is refused on the wire. So do the
reference's recordings of the cases A-E (tests/data/drp/reference-cases), among them a 5-unit move
that rounding lands on a node (B-D), which the wire reports from the reference's one-hot position
(protocol minor 5).
$SKYLANE_SERVER is the server binary; run with /usr/bin/python3."""

import gzip
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
import skylane.drp  # noqa: E402

SOURCE = os.environ.get("SKYLANE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SERVER = os.environ.get("SKYLANE_SERVER", "build/bin/skylane-server")
GOLDEN = os.path.join(SOURCE, "tests", "data", "drp", "golden-1.jsonl.gz")
MAPS = os.path.join(SOURCE, "maps", "drp")
CASES = os.path.join(SOURCE, "tests", "data", "drp", "reference-cases")
EPISODES = 12  # of golden-1, bounded: a few hundred steps over loopback


def recorded(count):
    out = []
    with gzip.open(GOLDEN, "rt") as f:
        for line in f:
            e = json.loads(line)
            out.append(e)
            if len(out) == count:
                break
    return out


class DrpRoomTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = subprocess.Popen([SERVER, "--port", "0", "--log-level", "warn",
                                       "--maps-dir", os.path.join(SOURCE, "maps")],
                                      stdout=subprocess.PIPE, text=True)
        line = cls.server.stdout.readline()
        assert "listening on" in line, line
        cls.address = "127.0.0.1:" + line.strip().rsplit(":", 1)[1]

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        assert cls.server.wait(timeout=10) == 0
        cls.server.stdout.close()

    def pair(self, e):
        kwargs = {"start_ori_array": e["starts"], "goal_array": e["goals"],
                  "collision": e["collision"], "time_limit": e["time_limit"]}
        env_id = f"drp_env:drp-{e['drones']}agent_{e['map']}-v2"
        local = skylane.drp.make(env_id, maps_dir=MAPS, **kwargs)
        remote = skylane.drp.make(env_id, server=self.address, **kwargs)
        self.addCleanup(remote.close)
        return local, remote

    def same(self, a, b, where):
        if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
            self.assertEqual(np.asarray(a).shape, np.asarray(b).shape, where)
            self.assertTrue(np.array_equal(np.asarray(a), np.asarray(b)), f"{where}: {a} {b}")
        elif isinstance(a, dict):
            self.assertEqual(list(a), list(b), where)
            for k in a:
                self.same(a[k], b[k], f"{where}.{k}")
        elif isinstance(a, (list, tuple)):
            self.assertEqual(len(a), len(b), where)
            for i, (x, y) in enumerate(zip(a, b)):
                self.same(x, y, f"{where}[{i}]")
        else:
            self.assertEqual(a, b, where)
            self.assertEqual(type(a), type(b), where)

    def replay(self, k, e, local, remote):
        where = f"episode {k} ({e['map']}, {e['collision']})"
        self.same(local.reset(), remote.reset(), f"{where} reset")
        self.same(local.get_pos_list(), remote.get_pos_list(), f"{where} reset pos_list")
        for t, s in enumerate(e["steps"], start=1):
            for i in range(local.agent_num):
                self.same(local.get_avail_agent_actions(i, local.n_actions),
                          remote.get_avail_agent_actions(i, remote.n_actions),
                          f"{where} step {t} avail {i}")
            self.same(local.step(s["actions"]), remote.step(s["actions"]), f"{where} step {t}")
            self.same(local.get_pos_list(), remote.get_pos_list(), f"{where} step {t} pos")
            self.same(local.obs, remote.obs, f"{where} step {t} env.obs")
            self.same(local.current_start, remote.current_start, f"{where} step {t} start")
            self.same(local.current_goal, remote.current_goal, f"{where} step {t} goal")
        self.same(local.get_log(1), remote.get_log(1), f"{where} log")

    def test_recorded_episodes_equal_in_process(self):
        modes = set()
        for k, e in enumerate(recorded(EPISODES), start=1):
            modes.add(e["collision"])
            local, remote = self.pair(e)
            self.replay(k, e, local, remote)
        self.assertEqual(modes, {"terminated", "bounceback"})

    def test_reference_cases_equal_in_process(self):
        """The recordings of the cases A-E on their small maps (a second server whose maps
        folder's drp/ is the cases' folder): the landed drone of B-D included."""
        with tempfile.TemporaryDirectory() as maps:
            os.symlink(CASES, os.path.join(maps, "drp"))
            server = subprocess.Popen([SERVER, "--port", "0", "--log-level", "warn",
                                       "--maps-dir", maps], stdout=subprocess.PIPE, text=True)
            try:
                line = server.stdout.readline()
                self.assertIn("listening on", line)
                address = "127.0.0.1:" + line.strip().rsplit(":", 1)[1]
                for case in "abcde":
                    with gzip.open(os.path.join(CASES, f"case-{case}.jsonl.gz"), "rt") as f:
                        episodes = [json.loads(x) for x in f if x.strip()]
                    self.assertTrue(episodes, case)
                    for k, e in enumerate(episodes, start=1):
                        kwargs = {"start_ori_array": e["starts"], "goal_array": e["goals"],
                                  "collision": e["collision"], "time_limit": e["time_limit"]}
                        env_id = f"drp_env:drp-{e['drones']}agent_{e['map']}-v2"
                        local = skylane.drp.make(env_id, maps_dir=CASES, **kwargs)
                        remote = skylane.drp.make(env_id, server=address, **kwargs)
                        try:
                            self.replay(f"{case}{k}", e, local, remote)
                        finally:
                            remote.close()
            finally:
                server.terminate()
                self.assertEqual(server.wait(timeout=10), 0)
                server.stdout.close()

    def test_room_goes_on_with_the_next_episode(self):
        e = recorded(1)[0]
        local, remote = self.pair(e)
        for episode in (1, 2):
            self.same(local.reset(), remote.reset(), f"reset {episode}")
            for s in e["steps"]:
                self.same(local.step(s["actions"]), remote.step(s["actions"]), "step")
            self.same(local.get_log(episode), remote.get_log(episode), f"log {episode}")

    def test_bad_rooms_are_refused(self):
        import skylane.drp.remote  # noqa: F401  (puts skylane_client on the path)
        import skylane_client  # pylint: disable=import-outside-toplevel
        with self.assertRaises(skylane_client.SkylaneError) as c:
            skylane.drp.make("drp-2agent_map_nowhere-v2", server=self.address,
                             start_ori_array=[0, 1], goal_array=[2, 3])
        message = str(c.exception)
        self.assertIn("BAD_ROOM_CONFIG", message)
        self.assertIn("'map_nowhere'", message)
        for leak in (os.path.abspath(SOURCE), "node.csv", "/maps"):  # no server path on the wire
            self.assertNotIn(leak, message)
        with self.assertRaises(skylane_client.SkylaneError) as c:
            skylane.drp.make("drp-2agent_map_3x3-v2", server=self.address,
                             start_ori_array=[0, 99], goal_array=[2, 3])
        self.assertIn("out of range", str(c.exception))
        with self.assertRaises(ValueError):
            skylane.drp.make("drp-2agent_map_3x3-v2", server=self.address, speed=3)
        with self.assertRaises(ValueError) as v:
            skylane.drp.make("drp-2agent_map_3x3-v2", server=self.address, collision="bounce")
        self.assertIn("'bounce'", str(v.exception))

    def test_graph_is_the_in_process_envs(self):
        local, remote = self.pair(recorded(1)[0])
        self.assertEqual(sorted(local.G.nodes), sorted(remote.G.nodes))
        self.assertEqual(sorted(local.G.edges(data="weight")),
                         sorted(remote.G.edges(data="weight")))
        self.assertGreater(local.G.number_of_edges(), 0)


if __name__ == "__main__":
    unittest.main()
