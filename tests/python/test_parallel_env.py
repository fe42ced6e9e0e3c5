#!/usr/bin/python3
"""skylane.ParallelEnv in process: the PettingZoo parallel contract, seeds, masks, agents leaving,
spaces, render and bad input. Run with /usr/bin/python3; $SKYLANE_PYTHON_DIR is build/python."""

import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import skylane  # noqa: E402
from conformance import parallel_api_check, parallel_seed_check, trajectory  # noqa: E402


class ParallelEnvTest(unittest.TestCase):
    def test_api_on_every_shipped_map(self):
        for name in ("near-grid9", "aoba18", "near-grid20", "aoba43"):
            env = skylane.ParallelEnv(map=name, drones=3)
            episodes = parallel_api_check(env, num_cycles=400)
            self.assertGreater(episodes, 0, name)

    def test_api_with_tau_and_remove_drones(self):
        env = skylane.ParallelEnv(map="near-grid9", drones=4, observation="tau",
                                  on_collision="remove_drones", max_steps=30)
        self.assertEqual(env.observation_space("drone_0").shape, (5 * 9 + 81,))
        parallel_api_check(env, num_cycles=300)

    def test_seed_gives_the_same_whole_trajectory(self):
        parallel_seed_check(lambda: skylane.ParallelEnv(map="aoba18", drones=3), seed=5)
        parallel_seed_check(lambda: skylane.ParallelEnv(map="near-grid9", drones=2,
                                                        observation="tau"), seed=9)

    def test_reset_without_seed_continues_with_the_next_episode(self):
        a = trajectory(skylane.ParallelEnv(map="near-grid9"), 3, 2)
        env = skylane.ParallelEnv(map="near-grid9", seed=3)
        env.reset()  # episode 0 of the constructor's seed
        first = env.world.starts
        env.reset(seed=3)
        self.assertEqual(env.world.starts, first)
        self.assertEqual(len(a), len(trajectory(skylane.ParallelEnv(map="near-grid9"), 3, 2)))

    def test_agents_leave_when_they_arrive(self):
        env = skylane.ParallelEnv(map="near-grid9", drones=3, max_steps=200)
        obs, infos = env.reset(seed=1)
        left = []
        while env.agents:
            before = list(env.agents)
            # Everyone flies toward its goal along the legal action closest to it.
            actions = {}
            states = env.state()
            xy = env.map.node_xy
            for a in before:
                d = int(a.split("_")[1])
                legal = np.flatnonzero(infos[a]["action_mask"])
                goal = xy[states[d, 4]]
                actions[a] = int(legal[np.argmin(np.hypot(*(xy[legal] - goal).T))])
            obs, rewards, terms, truncs, infos = env.step(actions)
            for a in before:
                if a not in env.agents:
                    left.append(a)
                    self.assertTrue(terms[a] or truncs[a])
        self.assertEqual(sorted(left), env.possible_agents)
        self.assertEqual(env.state()[:, 5].tolist().count(0), 0)  # nobody is active

    def test_masks_and_invalid_actions(self):
        env = skylane.ParallelEnv(map="aoba43", drones=3)
        obs, infos = env.reset(seed=2)
        states = env.state()
        for i, a in enumerate(env.agents):
            mask = infos[a]["action_mask"]
            self.assertEqual(mask[states[i, 0]], 1)  # waiting is legal
            self.assertEqual(mask.sum(), 1 + sum(1 for u, v, _ in env.map.edges
                                                 if states[i, 0] in (u, v)))
        # A non-neighbour or out-of-range target waits; a missing action waits too.
        obs, rewards, terms, truncs, infos = env.step({"drone_0": 10 ** 6, "drone_1": -5})
        self.assertTrue(np.array_equal(env.state()[:, :2], states[:, :2]))
        self.assertEqual(rewards, {a: -1.0 for a in env.possible_agents})
        with self.assertRaises(TypeError):
            env.step({"drone_0": "north"})

    def test_step_after_the_end_raises(self):
        env = skylane.ParallelEnv(map="near-grid9", drones=1, max_steps=3)
        env.reset(seed=1)
        wait = {"drone_0": int(env.state()[0, 0])}
        for _ in range(3):
            env.step(wait)
        self.assertEqual(env.agents, [])
        with self.assertRaises(RuntimeError):
            env.step(wait)

    def test_observation_features(self):
        env = skylane.ParallelEnv(map="near-grid9", drones=3)
        obs, _ = env.reset(seed=4)
        o = obs["drone_1"]
        self.assertEqual(o.shape, (3 * skylane.FEATURES_PER_DRONE,))
        self.assertEqual(o[0], 1.0)  # active
        xy = env.map.node_xy
        node = env.state()[1, 0]
        span = xy.max(axis=0) - xy.min(axis=0)
        self.assertAlmostEqual(o[1], (xy[node, 0] - xy[:, 0].min()) / span[0], places=6)
        self.assertEqual(obs["drone_0"][8:16].tolist(), o[0:8].tolist())  # drone 1 is 2nd there

    def test_render(self):
        env = skylane.ParallelEnv(map="aoba18", drones=3, render_mode="rgb_array")
        env.reset(seed=1)
        img = env.render()
        self.assertEqual(img.dtype, np.uint8)
        self.assertEqual(img.shape, (480, 480, 3))
        self.assertTrue((img == 255).any() and (img != 255).any())
        colours = {tuple(c) for c in img.reshape(-1, 3)}
        self.assertIn((230, 25, 75), colours)  # drone 0's colour
        self.assertIsNone(skylane.ParallelEnv(map="aoba18").render())
        with self.assertRaises(ValueError):
            skylane.ParallelEnv(render_mode="human")

    def test_bad_maps_and_arguments(self):
        with self.assertRaises(ValueError) as e:
            skylane.ParallelEnv(map="/nonexistent/dir/m.json")
        self.assertIn("m.json", str(e.exception))
        with self.assertRaises(ValueError):
            skylane.ParallelEnv(map="near-grid9", drones=10)
        with self.assertRaises(ValueError):
            skylane.ParallelEnv(map="near-grid9", observation="pixels")
        with self.assertRaises(ValueError):
            skylane.ParallelEnv(map="near-grid9", on_collision="bounce")
        with self.assertRaises(KeyError):
            skylane.ParallelEnv(map="near-grid9").action_space("drone_7")
        # max_steps 0 is the map's default; a negative one was silently 100.
        for bad in (-5, -1, 10 ** 7 + 1):
            with self.assertRaises(ValueError):
                skylane.ParallelEnv(map="near-grid9", max_steps=bad)
        self.assertEqual(skylane.ParallelEnv(map="near-grid9", max_steps=0).world.max_steps,
                         skylane.load_map("near-grid9").default_max_steps)

    def test_map_from_parts_refuses_non_finite_coordinates(self):
        edges = [(0, 1, 1.0)]
        for x in (float("nan"), float("inf"), -float("inf")):
            with self.assertRaises(ValueError) as e:
                skylane._core.Map.from_parts("x", 1.0, [(0.0, 0.0), (x, 1.0)], edges)
            self.assertIn("nodes[1]", str(e.exception))
            with self.assertRaises(ValueError):
                skylane._core.Map.from_parts("x", 1.0, [(0.0, x), (1.0, 1.0)], edges)
        self.assertEqual(skylane._core.Map.from_parts("x", 1.0, [(0, 0), (1, 0)], edges).num_nodes,
                         2)

    def test_step_refuses_what_is_not_a_dict(self):
        env = skylane.ParallelEnv(map="near-grid9", drones=3)
        env.reset(seed=1)
        for bad in ([1, 2, 3], None, 4, "drone_0", (1, 2, 3)):
            with self.assertRaises(TypeError, msg=repr(bad)):
                env.step(bad)
        with self.assertRaises(TypeError):
            env.step({"drone_0": 1.0})
        with self.assertRaises(TypeError):
            env.step({"drone_0": None})

    def test_out_of_range_actions_wait_and_are_never_truncated(self):
        env = skylane.ParallelEnv(map="near-grid9", drones=1, max_steps=50)
        obs, infos = env.reset(seed=1)
        for big in (2 ** 32, -(2 ** 32), 2 ** 63, 2 ** 70, -(2 ** 70)):
            at = int(env.state()[0, 0])
            neighbour = next(int(v) for v in np.flatnonzero(infos["drone_0"]["action_mask"])
                             if v != at)
            # 2**32 + n was flown as node n (its low 32 bits).
            for action in (big + neighbour, np.int64(big + neighbour) if abs(big) < 2 ** 62 else
                           big + neighbour):
                obs, rewards, terms, truncs, infos = env.step({"drone_0": action})
                self.assertEqual(env.state()[0, 0], at, (big, action))
                self.assertEqual(env.state()[0, 1], -1, (big, action))  # waited: not on an edge
        obs, _, _, _, infos = env.step({"drone_0": np.int64(neighbour)})
        self.assertTrue(env.state()[0, 0] == neighbour or env.state()[0, 1] == neighbour)

    def test_devices_and_fifos_are_refused_at_once(self):
        # /dev/zero grew memory about 150 MB/s; a FIFO blocked for ever. In a child process with
        # an address-space cap and a timeout, so a regression fails instead of taking the machine.
        folder = tempfile.mkdtemp()
        fifo = os.path.join(folder, "map.json")
        os.mkfifo(fifo)
        try:
            for path in ("/dev/zero", fifo):
                out = _run_capped("import skylane\n"
                                  "try:\n"
                                  "    skylane.ParallelEnv(map=%r)\n"
                                  "except ValueError as e:\n"
                                  "    print('ValueError', e)\n" % path)
                self.assertIn("ValueError %s: map file is not a regular file" % path, out)
        finally:
            os.unlink(fifo)
            os.rmdir(folder)


def _run_capped(code, extra_bytes=1 << 30, timeout=60):
    """Runs code in a child /usr/bin/python3 whose address space is capped at what importing
    skylane takes plus extra_bytes; returns its stdout (a timeout fails the test)."""
    prelude = ("import resource, sys\n"
               "sys.path.insert(0, %r)\n"
               "import skylane\n"
               "size = int(open('/proc/self/status').read().split('VmSize:')[1].split()[0]) * 1024\n"
               "resource.setrlimit(resource.RLIMIT_AS, (size + %d, size + %d))\n"
               % (os.environ.get("SKYLANE_PYTHON_DIR", "build/python"), extra_bytes, extra_bytes))
    done = subprocess.run(["/usr/bin/python3", "-c", prelude + code], capture_output=True,
                          text=True, timeout=timeout)
    return done.stdout + done.stderr


if __name__ == "__main__":
    unittest.main()
