#!/usr/bin/python3
"""skylane.drp.VectorEnv against the single-episode drop-in (skylane.drp.DrpEnv): n worlds and
n drop-in envs given the same tasks (fixed, or the seeded random draws) and the same random
actions (a tenth of them odd: a random node or -1) are equal step by step in every field, through
the autoresets; send/recv and 2 threads give the same rows as step() on 1 thread.
Run with /usr/bin/python3 on build/python (ctest python_drp_vector_env_test)."""

import os
import random
import sys
import unittest

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR",
                                  os.path.join(os.path.dirname(__file__), "../../build/python")))

import numpy as np  # noqa: E402

import skylane.drp  # noqa: E402
from skylane.drp.vector_env import OUTCOMES, random_actions  # noqa: E402


def dropin_envs(n, drones, map_name, collision, seed, starts, goals):
    """n drop-in envs; each with its own numpy global-generator state (the drop-in draws random
    tasks from np.random), seeded seed + i before it is built, as the VectorEnv documents."""
    envs, states = [], []
    for i in range(n):
        np.random.seed(seed + i)
        s = starts[i] if starts else []
        g = goals[i] if goals else []
        envs.append(skylane.drp.DrpEnv(drones, 5, s, g, 0.3, "onehot_fov", 100, collision,
                                       map_name=map_name))
        states.append(np.random.get_state())
    return envs, states


def reset_dropin(env, states, i):
    np.random.set_state(states[i])
    obs = env.reset()
    states[i] = np.random.get_state()
    return obs


class EqualityTest(unittest.TestCase):

    def compare_row(self, i, env, obs, infos, vobs, vinfos):
        self.assertTrue(np.array_equal(vobs[i], obs), f"world {i} obs")
        self.assertEqual(list(vinfos["starts"][i]), [int(v) for v in env.start_ori_array])
        self.assertEqual(list(vinfos["goals"][i]), [int(v) for v in env.goal_array])
        for d in range(env.agent_num):
            onehot, avail = env.get_avail_agent_actions(d, env.n_actions)
            k = vinfos["num_legal"][i, d]
            self.assertEqual(list(vinfos["legal_actions"][i, d, :k]), avail, f"world {i} drone {d}")
            self.assertTrue(np.array_equal(vinfos["avail_actions"][i, d], onehot.astype(bool)))

    def run_case(self, map_name, drones, collision, n, steps, seed, fixed=False, threads=1):
        rng = random.Random(seed)
        starts = goals = None
        if fixed:
            nodes = list(range(skylane.drp.DrpEnv(1, 5, [0], [1], 0, "onehot_fov", 100,
                                                  "terminated", map_name=map_name).n_nodes))
            starts, goals = [], []
            for _ in range(n):
                pick = rng.sample(nodes, 2 * drones)
                starts.append(pick[:drones])
                goals.append(pick[drones:])
            goals[0][0] = starts[0][0]  # a drone placed on its goal (pinned, case A)
        venv = skylane.drp.VectorEnv(n, map=map_name, drones=drones, collision=collision,
                                     starts=starts, goals=goals, seed=seed, num_threads=threads,
                                     parallel_min_us=0.0)
        envs, states = dropin_envs(n, drones, map_name, collision, seed, starts, goals)
        vobs, vinfos = venv.reset()
        obs = [reset_dropin(e, states, i) for i, e in enumerate(envs)]
        pending_reset = [False] * n
        episodes = 0
        for i, e in enumerate(envs):
            self.assertTrue(vinfos["first"][i])
            self.compare_row(i, e, obs[i], None, vobs, vinfos)
        for _ in range(steps):
            actions = np.zeros((n, drones), dtype=np.int32)
            for i, e in enumerate(envs):
                for d in range(drones):
                    r = rng.random()
                    if r < 0.05:
                        actions[i, d] = rng.randrange(e.n_nodes)
                    elif r < 0.1:
                        actions[i, d] = -1
                    else:
                        actions[i, d] = rng.choice(e.get_avail_agent_actions(d, e.n_actions)[1])
            vobs, vrew, vdone, vinfos = venv.step(actions)
            for i, e in enumerate(envs):
                if pending_reset[i]:
                    o = reset_dropin(e, states, i)
                    pending_reset[i] = False
                    self.assertTrue(vinfos["first"][i])
                    self.assertFalse(vinfos["done"][i])
                    self.assertTrue(np.all(vrew[i] == 0) and not np.any(vdone[i]))
                    self.compare_row(i, e, o, None, vobs, vinfos)
                    continue
                o, rew, done, info = e.step([int(a) for a in actions[i]])
                where = f"{map_name} world {i} step {info['step']}"
                self.assertFalse(vinfos["first"][i])
                self.assertEqual(list(vrew[i]), [float(r) for r in rew], where)
                self.assertEqual(list(vdone[i]), done, where)
                for key in ("goal", "collision", "timeup", "step"):
                    self.assertEqual(vinfos[key][i], info[key], f"{where}: {key}")
                for key in ("distance_from_start", "wait"):
                    self.assertTrue(np.array_equal(vinfos[key][i], info[key]), f"{where}: {key}")
                self.assertEqual(bool(vinfos["done"][i]), all(done), where)
                self.assertEqual(vinfos["episode"][i], e.episode_account - 1, where)
                self.compare_row(i, e, o, info, vobs, vinfos)
                if all(done):
                    log = e.get_log(e.episode_account)
                    self.assertEqual(OUTCOMES[vinfos["outcome"][i]], log["result"], where)
                    pending_reset[i] = True
                    episodes += 1
                else:
                    self.assertEqual(OUTCOMES[vinfos["outcome"][i]], "running")
        return episodes

    def test_random_tasks_terminated_map_3x3(self):
        self.assertGreater(self.run_case("map_3x3", 3, "terminated", 6, 300, seed=5), 20)

    def test_random_tasks_bounceback_aoba01_two_threads(self):
        self.assertGreater(self.run_case("map_aoba01", 4, "bounceback", 5, 250, seed=11,
                                         threads=2), 5)

    def test_fixed_tasks_shibuya(self):
        self.assertGreater(self.run_case("map_shibuya", 8, "terminated", 4, 200, seed=3,
                                         fixed=True), 4)

    def test_fixed_tasks_bounceback_aoba00(self):
        self.run_case("map_aoba00", 6, "bounceback", 3, 150, seed=8, fixed=True)

    def test_reset_seed_restarts_the_streams(self):
        env = skylane.drp.VectorEnv(3, map="map_3x3", drones=2, seed=4)
        _, a = env.reset()
        _, b = env.reset()
        _, c = env.reset(seed=4)
        self.assertTrue(np.array_equal(a["starts"], c["starts"]))
        self.assertFalse(np.array_equal(a["starts"], b["starts"]) and
                         np.array_equal(a["goals"], b["goals"]))
        self.assertTrue(np.all(c["episode"] == 0) and np.all(b["episode"] == 1))


class ThreadsAndAsyncTest(unittest.TestCase):

    def trajectory(self, mode, threads):
        n = 8
        env = skylane.drp.VectorEnv(n, map="map_aoba01", drones=5, seed=2, num_threads=threads,
                                    batch_size=n // 2 if mode == "async" else None,
                                    parallel_min_us=0.0)
        rng = np.random.default_rng(1)
        obs, infos = env.reset()
        rows = {i: [] for i in range(n)}
        pending = {i: (infos["legal_actions"][i], infos["num_legal"][i]) for i in range(n)}
        if mode == "step":
            for _ in range(120):
                actions = np.zeros((n, 5), dtype=np.int32)
                for i in range(n):
                    legal, num = pending[i]
                    actions[i] = legal[np.arange(5), (rng.random(5) * num).astype(int)]
                obs, rew, done, infos = env.step(actions)
                for i in range(n):
                    rows[i].append((obs[i].tobytes(), rew[i].tobytes(), done[i].tobytes(),
                                    int(infos["step"][i])))
                    pending[i] = (infos["legal_actions"][i], infos["num_legal"][i])
            return rows
        # async: the same per-world action stream; each world's draws happen in its own order.
        world_rng = [np.random.default_rng([1, i]) for i in range(n)]
        counts = [0] * n

        def act(i):
            legal, num = pending[i]
            return legal[np.arange(5), (world_rng[i].random(5) * num).astype(int)]

        env.send(np.stack([act(i) for i in range(n)]))
        while min(counts) < 120:
            obs, rew, done, infos = env.recv()
            ids = infos["env_id"]
            again = []
            for r, i in enumerate(ids):
                rows[i].append((obs[r].tobytes(), rew[r].tobytes(), done[r].tobytes(),
                                int(infos["step"][r])))
                counts[i] += 1
                pending[i] = (infos["legal_actions"][r], infos["num_legal"][r])
                if counts[i] < 120:
                    again.append(i)
            if again:
                env.send(np.stack([act(i) for i in again]), again)
            elif env._core.in_flight == 0:
                break
        return rows

    def test_async_and_threads_equal_serial(self):
        a = self.trajectory("async", 1)
        b = self.trajectory("async", 2)
        self.assertEqual(a, b)
        # step() on 1 and 2 threads (every batch on the threads: parallel_min_us=0)
        self.assertEqual(self.trajectory("step", 1), self.trajectory("step", 2))

    def test_errors(self):
        env = skylane.drp.VectorEnv(2, map="map_3x3", drones=2)
        env.reset()
        with self.assertRaises(ValueError):
            env.step(np.zeros((2, 3), dtype=np.int32))
        with self.assertRaises(RuntimeError):
            env.recv()
        env.send(np.zeros((1, 2), dtype=np.int32), [0])
        with self.assertRaises(ValueError):
            env.send(np.zeros((1, 2), dtype=np.int32), [0])
        env.recv()
        with self.assertRaises(ValueError):
            skylane.drp.VectorEnv(2, map="map_3x3", drones=2, obs="nope")
        with self.assertRaises(ValueError):
            skylane.drp.VectorEnv(2, map="map_3x3", drones=2, starts=[0, 99], goals=[1, 2])
        with self.assertRaises(ValueError):
            skylane.drp.VectorEnv(2, map="map_3x3", drones=2, collision="bounce")


if __name__ == "__main__":
    unittest.main(verbosity=2)
