#!/usr/bin/python3
"""skylane.VectorEnv: numpy shapes, world 0 replaying ParallelEnv exactly (through autoresets),
Gymnasium's next-step autoreset, send/recv batches, mixed maps. Run with /usr/bin/python3."""

import os
import subprocess
import sys
import threading
import unittest

import numpy as np

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
import skylane  # noqa: E402


class VectorEnvTest(unittest.TestCase):
    def test_shapes_and_types(self):
        v = skylane.VectorEnv(8, map="aoba43", drones=3, num_threads=2)
        obs, infos = v.reset(seed=1)
        self.assertEqual(obs.shape, (8, 3, 24))
        self.assertEqual(obs.dtype, np.float32)
        self.assertEqual(infos["action_mask"].shape, (8, 3, 43))
        self.assertEqual(infos["action_mask"].dtype, np.bool_)
        self.assertTrue(infos["first"].all())
        self.assertEqual(infos["env_id"].tolist(), list(range(8)))
        rng = np.random.default_rng(0)
        a = skylane.random_actions(infos["action_mask"], rng)
        self.assertEqual(a.shape, (8, 3))
        obs, rewards, terms, truncs, infos = v.step(a)
        self.assertEqual(rewards.shape, (8, 3))
        self.assertEqual(rewards.dtype, np.float32)
        self.assertEqual(terms.dtype, np.bool_)
        self.assertEqual(truncs.shape, (8, 3))
        for key in ("team_reward", "done", "first", "episode", "step", "team_cost", "arrived",
                    "collisions", "num_drones", "active"):
            self.assertIn(key, infos)
        self.assertEqual(v.metadata["autoreset_mode"], "next_step")
        self.assertTrue(v.single_observation_space.contains(obs[0, 0]))
        with self.assertRaises(ValueError):
            v.step(np.zeros((7, 3), dtype=np.int32))

    def test_random_actions_are_legal(self):
        v = skylane.VectorEnv(16, map="aoba18", drones=3)
        obs, infos = v.reset(seed=3)
        rng = np.random.default_rng(1)
        for _ in range(300):
            mask, active = infos["action_mask"], infos["active"]
            self.assertTrue(np.array_equal(mask.sum(axis=-1), infos["num_legal"]))
            self.assertTrue(np.array_equal(active, infos["num_legal"] > 0))
            for source in (mask, infos):
                a = skylane.random_actions(source, rng)
                picked = np.take_along_axis(mask, np.maximum(a, 0)[..., None].astype(np.int64),
                                            axis=-1)[..., 0]
                self.assertTrue(picked[active].all())
            obs, rewards, terms, truncs, infos = v.step(a)

    def test_world_zero_replays_parallel_env_through_autoresets(self):
        for observation in ("features", "tau"):
            v = skylane.VectorEnv(3, map="near-grid9", drones=3, observation=observation,
                                  num_threads=2)
            p = skylane.ParallelEnv(map="near-grid9", drones=3, observation=observation)
            vobs, vinfo = v.reset(seed=21)
            pobs, pinfo = p.reset(seed=21)
            rng = np.random.default_rng(5)
            episodes = 0
            for _ in range(400):
                for i, agent in enumerate(p.possible_agents):
                    if agent in pobs:
                        self.assertTrue(np.array_equal(vobs[0, i], pobs[agent]))
                    if agent in p.agents:
                        self.assertTrue(np.array_equal(vinfo["action_mask"][0, i],
                                                       pinfo[agent]["action_mask"] == 1))
                actions = skylane.random_actions(vinfo["action_mask"], rng)
                if not p.agents:  # the vector world resets at this step, ignoring actions
                    vobs, vrew, vterm, vtrunc, vinfo = v.step(actions)
                    pobs, pinfo = p.reset()
                    episodes += 1
                    self.assertTrue(vinfo["first"][0])
                    self.assertEqual(vrew[0].tolist(), [0.0, 0.0, 0.0])
                    self.assertFalse(vterm[0].any() or vtrunc[0].any())
                    self.assertEqual(vinfo["episode"][0], episodes)
                    continue
                live = list(p.agents)
                pobs, prew, pterm, ptrunc, pinfo = p.step(
                    {a: int(actions[0, int(a.split("_")[1])]) for a in live})
                vobs, vrew, vterm, vtrunc, vinfo = v.step(actions)
                for agent in live:
                    i = int(agent.split("_")[1])
                    self.assertEqual(vrew[0, i], prew[agent])
                    self.assertEqual(vterm[0, i], pterm[agent])
                    self.assertEqual(vtrunc[0, i], ptrunc[agent])
                self.assertEqual(bool(vinfo["done"][0]), not p.agents)
                self.assertEqual(vinfo["team_cost"][0], p.world.team_cost)
            self.assertGreater(episodes, 5)

    def test_send_recv_batches(self):
        v = skylane.VectorEnv(6, map="near-grid9", drones=2, num_threads=2, batch_size=4)
        sync = skylane.VectorEnv(6, map="near-grid9", drones=2)
        obs, infos = v.reset(seed=8)
        sobs, sinfos = sync.reset(seed=8)
        with self.assertRaises(RuntimeError):
            v.recv()  # nothing in flight
        rng = np.random.default_rng(2)
        latest = {i: obs[i] for i in range(6)}
        masks = infos["action_mask"]
        for _ in range(50):
            actions = skylane.random_actions(masks, rng)
            v.send(actions)
            with self.assertRaises(ValueError):
                v.send(actions[:1], np.array([2]))  # still in flight
            seen = []
            for want in (4, 2):  # batch_size, then what is left
                obs, rewards, terms, truncs, infos = v.recv()
                self.assertEqual(len(infos["env_id"]), want)
                for row, env_id in enumerate(infos["env_id"]):
                    latest[int(env_id)] = obs[row]
                seen += infos["env_id"].tolist()
            self.assertEqual(sorted(seen), list(range(6)))
            sobs, _, _, _, sinfos = sync.step(actions)
            for i in range(6):
                self.assertTrue(np.array_equal(latest[i], sobs[i]))
            masks = sinfos["action_mask"]
        # Part of the worlds, by id.
        v.send(np.zeros((2, 2), dtype=np.int64), env_ids=[5, 1])
        obs, rewards, terms, truncs, infos = v.recv()
        self.assertEqual(sorted(infos["env_id"].tolist()), [1, 5])
        with self.assertRaises(ValueError):
            v.send(np.zeros((1, 2), dtype=np.int32), env_ids=[6])

    def test_recv_releases_the_gil(self):
        # Another Python thread keeps running while recv() waits for the workers.
        v = skylane.VectorEnv(64, map="aoba43", drones=3, num_threads=1, batch_size=64)
        obs, infos = v.reset(seed=1)
        ticks, stop = [0], threading.Event()

        def spin():
            while not stop.is_set():
                ticks[0] += 1

        t = threading.Thread(target=spin)
        t.start()
        try:
            total = 0
            for _ in range(200):
                v.send(skylane.random_actions(infos["action_mask"], np.random.default_rng(0)))
                before = ticks[0]
                obs, rewards, terms, truncs, infos = v.recv()
                total += ticks[0] - before
        finally:
            stop.set()
            t.join()
        self.assertGreater(total, 0)

    def test_mixed_maps_and_drone_counts(self):
        v = skylane.VectorEnv(maps=["near-grid9", "aoba18", "near-grid20"], drones=[1, 3, 2])
        self.assertEqual((v.max_drones, v.max_nodes), (3, 20))
        obs, infos = v.reset(seed=2)
        self.assertEqual(infos["num_drones"].tolist(), [1, 3, 2])
        self.assertEqual(infos["active"].tolist(),
                         [[True, False, False], [True, True, True], [True, True, False]])
        self.assertFalse(infos["action_mask"][0, 0, 9:].any())  # beyond near-grid9's nodes
        rng = np.random.default_rng(0)
        for _ in range(100):
            obs, rewards, terms, truncs, infos = v.step(
                skylane.random_actions(infos["action_mask"], rng))
            self.assertTrue(terms[0, 1:].all())  # padding slots
            self.assertEqual(rewards[0, 1:].tolist(), [0.0, 0.0])
        with self.assertRaises(ValueError):
            skylane.VectorEnv(maps=["near-grid9"], drones=[1, 2])


    def test_wide_integer_actions_wait_and_are_never_truncated(self):
        v = skylane.VectorEnv(2, map="near-grid9", drones=2)
        obs, infos = v.reset(seed=1)
        states = np.stack([v.world(i).states() for i in range(2)])
        # A neighbour per slot (or the node itself when it has none): what 2**32 + n became.
        mask = infos["action_mask"]
        target = np.array([[next((n for n in np.flatnonzero(mask[e, d]) if n != states[e, d, 0]),
                                 states[e, d, 0]) for d in range(2)] for e in range(2)])
        self.assertTrue((target != states[:, :, 0]).any())
        for wide in (target.astype(np.int64) + 2 ** 32, target.astype(np.int64) - 2 ** 32,
                     target.astype(np.uint64) + np.uint64(2 ** 32), (target + 2 ** 32).tolist()):
            v.step(wide)
            now = np.stack([v.world(i).states() for i in range(2)])
            self.assertTrue(np.array_equal(now[:, :, :2], states[:, :, :2]), wide)
        obs, rewards, terms, truncs, infos = v.step(target.astype(np.int64))
        now = np.stack([v.world(i).states() for i in range(2)])
        self.assertFalse(np.array_equal(now[:, :, :2], states[:, :, :2]))
        v.send(target.astype(np.int8))
        self.assertEqual(sorted(v.recv()[4]["env_id"].tolist()), [0, 1])
        with self.assertRaises(ValueError):  # env id 2**32 is not world 0
            v.send(target[:1], np.array([2 ** 32], dtype=np.int64))

    def test_actions_of_the_wrong_type_raise_type_error(self):
        v = skylane.VectorEnv(2, map="near-grid9", drones=2)
        v.reset(seed=1)
        for bad in (np.zeros((2, 2), dtype=np.float64), np.zeros((2, 2), dtype=bool), None,
                    "north", [[1, 2], [3]]):
            with self.assertRaises(TypeError, msg=repr(bad)):
                v.step(bad)
        with self.assertRaises(ValueError):
            v.step(np.zeros((3, 2), dtype=np.int32))
        with self.assertRaises(ValueError):
            skylane.VectorEnv(2, map="near-grid9", max_steps=-5)

    def test_a_thread_that_cannot_start_raises_without_hanging(self):
        # Under an address-space cap, thread creation fails part-way; the interpreter hung in
        # ThreadPool's cleanup. In a child process (a hang fails by the timeout).
        code = ("import resource, sys\n"
                "sys.path.insert(0, %r)\n"
                "import skylane\n"
                "size = int(open('/proc/self/status').read().split('VmSize:')[1].split()[0])\n"
                "cap = size * 1024 + (1 << 30)\n"
                "resource.setrlimit(resource.RLIMIT_AS, (cap, cap))\n"
                "try:\n"
                "    skylane.VectorEnv(2, map='near-grid9', num_threads=1000)\n"
                "    print('constructed')\n"
                "except RuntimeError as e:\n"
                "    print('RuntimeError', e)\n"
                "v = skylane.VectorEnv(2, map='near-grid9', num_threads=2)\n"
                "v.reset(seed=1)\n"
                "print('still works')\n" % os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
        done = subprocess.run(["/usr/bin/python3", "-c", code], capture_output=True, text=True,
                              timeout=120)
        self.assertIn("RuntimeError ThreadPool: cannot start worker thread", done.stdout,
                      done.stdout + done.stderr)
        self.assertIn("still works", done.stdout)
        self.assertEqual(done.returncode, 0, done.stderr)


if __name__ == "__main__":
    unittest.main()
