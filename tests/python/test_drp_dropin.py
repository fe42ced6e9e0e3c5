#!/usr/bin/python3
"""skylane.drp, the drop-in for the reference drp_env: golden-1's 150 recorded episodes replayed
through make()/reset()/step() with every returned field compared (obs, rewards, dones, info,
positions, get_pos_list, get_log), the reference's order of available actions, and what happens
to odd actions. Run with /usr/bin/python3."""

import gzip
import json
import os
import random
import subprocess
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
import skylane.drp  # noqa: E402

SOURCE = os.environ.get("SKYLANE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
GOLDEN = os.path.join(SOURCE, "tests", "data", "drp", "golden-1.jsonl.gz")
MAPS = os.path.join(SOURCE, "maps", "drp")
BUILD = os.environ.get("SKYLANE_BUILD_DIR", os.path.join(SOURCE, "build"))
REPLAY_TOOL = os.path.join(BUILD, "bin", "skylane-drp")
TOL = 1e-6


def episodes():
    with gzip.open(GOLDEN, "rt") as f:
        for line in f:
            if line.strip():
                yield json.loads(line)


class GoldenReplayTest(unittest.TestCase):
    def assert_close(self, recorded, got, where):
        recorded = np.asarray(recorded, dtype=float)
        got = np.asarray(got, dtype=float)
        self.assertEqual(recorded.shape, got.shape, where)
        if recorded.size:
            self.assertLessEqual(float(np.max(np.abs(recorded - got))), TOL,
                                 f"{where}: recorded {recorded.tolist()}, drop-in {got.tolist()}")

    def assert_places(self, recorded, got, where):
        self.assertEqual(len(recorded), len(got), where)
        for i, (r, g) in enumerate(zip(recorded, got)):
            self.assertEqual(r["type"], g["type"], f"{where}[{i}].type")
            if r["type"] == "n":
                self.assertEqual(r["pos"], g["pos"], f"{where}[{i}].pos")
            else:
                self.assertEqual(tuple(r["pos"]), g["pos"], f"{where}[{i}].pos")
                self.assertEqual(r["current_start"], g["current_start"], f"{where}[{i}]")
                self.assertEqual(r["current_goal"], g["current_goal"], f"{where}[{i}]")

    def test_every_recorded_step(self):
        count = steps = 0
        for k, e in enumerate(episodes(), start=1):
            where = f"episode {k} ({e['map']}, {e['collision']})"
            env = skylane.drp.make(
                f"drp_env:drp-{e['drones']}agent_{e['map']}-v2", maps_dir=MAPS,
                state_repre_flag=e["state_repre"], start_ori_array=e["starts"],
                goal_array=e["goals"], collision=e["collision"], speed=e["speed"],
                time_limit=e["time_limit"], reward_list=e["reward_list"])
            self.assertEqual(env.agent_num, e["drones"])
            self.assertEqual(sorted(int(v) for v in e["node_xy"]), list(range(env.n_nodes)))
            self.assert_close([e["node_xy"][str(v)] for v in range(env.n_nodes)],
                              [env.pos[v] for v in range(env.n_nodes)], f"{where} node_xy")
            obs = env.reset()
            self.assertIsInstance(obs, np.ndarray)
            self.assert_close(e["reset"]["obs"], obs, f"{where} reset.obs")
            self.assert_places(e["reset"]["pos_list"], env.get_pos_list(), f"{where} reset")
            for t, s in enumerate(e["steps"], start=1):
                at = f"{where} step {t}"
                obs, rewards, dones, info = env.step(s["actions"])
                self.assert_close(s["obs"], obs, f"{at} obs")
                self.assert_close(s["rewards"], rewards, f"{at} rewards")
                self.assertEqual(s["dones"], dones, f"{at} dones")
                self.assertEqual(list(info), ["goal", "collision", "timeup",
                                              "distance_from_start", "step", "wait"])
                for key in ("goal", "collision", "timeup", "step"):
                    self.assertEqual(s["info"][key], info[key], f"{at} info.{key}")
                self.assert_close(s["info"]["wait"], info["wait"], f"{at} info.wait")
                self.assert_close(s["info"]["distance_from_start"], info["distance_from_start"],
                                  f"{at} info.distance_from_start")
                self.assert_close(s["xy"], [o[:2] for o in env.obs], f"{at} xy")
                self.assert_places(s["pos_list"], env.get_pos_list(), f"{at} pos_list")
                steps += 1
            self.assertTrue(all(dones), f"{where}: not done after the recorded steps")
            log = env.get_log(1)
            self.assertEqual(e["result"]["result"], log["result"], f"{where} result")
            self.assertEqual(e["result"]["termination_time"], log["termination_time"], where)
            count += 1
        self.assertEqual(count, 150)
        self.assertEqual(steps, 6709)


def tiny_map(folder, points, edges):
    """A map_NAME/ folder of a hand-made map. Named map_3x3, one of the reference's maps whose
    coordinates are not scaled, so the points stay as given."""
    path = os.path.join(folder, "map_3x3")
    os.makedirs(path)
    with open(os.path.join(path, "node.csv"), "w", encoding="utf-8") as f:
        f.write("ID(ignored),x,y,z,station\n")
        for v, (x, y) in enumerate(points):
            f.write(f"{v}, {x}, {y}, 0, 0\n")
    with open(os.path.join(path, "edge.csv"), "w", encoding="utf-8") as f:
        f.write("from,to\n")
        for a, b in edges:
            f.write(f"{a}, {b}\n")


class ReferenceCasesTest(unittest.TestCase):
    """The three cases golden-1 does not cover, on the maps of tests/drp_episode_test.cpp: the
    drop-in gives what the C++ core decides."""

    def env(self, points, edges, starts, goals, collision="bounceback", time_limit=100):
        tmp = tempfile.TemporaryDirectory()  # pylint: disable=consider-using-with
        self.addCleanup(tmp.cleanup)
        tiny_map(tmp.name, points, edges)
        return skylane.drp.DrpEnv(len(starts), 5, starts, goals, 0, "onehot_fov", time_limit,
                                  collision, map_name="map_3x3", maps_dir=tmp.name)

    def run_to_end(self, env, actions):
        infos = []
        done = [False]
        while not all(done):
            _, _, done, info = env.step(actions)
            infos.append(dict(info))
        return infos

    def test_bounceback_whose_collisions_stopped_ends_timeup(self):
        env = self.env([(0, 0), (4, 0), (30, 0)], [(0, 1), (1, 2)], [1, 2], [0, 1])
        env.reset()
        for _ in range(6):
            _, _, _, info = env.step([0, 1])
        self.assertTrue(info["collision"])
        infos = self.run_to_end(env, [0, 2])  # drone 1 waits mid-edge
        self.assertFalse(any(i["collision"] or i["goal"] for i in infos))
        self.assertEqual(env.get_log(1)["result"], "timeup")
        self.assertEqual(env.get_log(1)["termination_time"], 100)

    def test_goal_needs_every_done_flag(self):
        env = self.env([(0, 0), (0, -4), (8, 0), (30, 0)], [(1, 0), (0, 2), (2, 3)], [1, 2],
                       [0, 3])
        env.reset()
        env.step([0, 2])
        _, _, dones, info = env.step([0, 0])
        self.assertTrue(info["collision"])
        self.assertEqual(dones, [False, False])
        infos = self.run_to_end(env, [0, 3])
        self.assertEqual([o[:2].tolist() for o in env.obs], [[0.0, 0.0], [30.0, 0.0]])
        self.assertFalse(any(i["goal"] for i in infos))
        self.assertEqual(infos[-1]["step"], 100)
        self.assertEqual(env.get_log(1)["result"], "timeup")

    def test_a_drone_starting_on_its_goal_is_pinned(self):
        env = self.env([(0, 0), (12, 0)], [(0, 1)], [0], [0], collision="terminated",
                       time_limit=3)
        env.reset()
        onehot, avail = env.get_avail_agent_actions(0, env.n_actions)
        self.assertEqual(avail, [0])
        self.assertEqual(onehot.tolist(), [1.0, 0.0])
        _, rewards, dones, info = env.step([1])  # asks to leave: it stays
        self.assertEqual(env.get_pos_list()[0]["pos"], 0)
        self.assertEqual(rewards, [0])  # parked at its goal: 0, as the reference pays
        self.assertEqual(dones, [False])
        self.assertEqual(info["wait"].tolist(), [1.0])
        self.run_to_end(env, [1])
        self.assertEqual(env.get_log(1)["result"], "timeup")


def places(pos_list):
    out = []
    for p in pos_list:
        if p["type"] == "n":
            out.append({"type": "n", "pos": int(p["pos"])})
        else:
            out.append({"type": "e", "pos": [int(v) for v in p["pos"]],
                        "current_start": int(p["current_start"]),
                        "current_goal": int(p["current_goal"])})
    return out


class RandomEpisodesTest(unittest.TestCase):
    """A property test: random episodes (fixed seeds; both collision modes; three maps; 2-6
    drones, some placed on their goal; mostly random available actions, some unavailable ones)
    stepped through the drop-in are written in golden-1's format, and `skylane-drp replay` steps
    them through the C++ DRP episode and compares every field: all must be identical."""

    def record(self, rng, map_name, collision):
        probe = skylane.drp.DrpEnv(2, 5, [0, 1], [1, 0], 0, "onehot_fov", 100, collision,
                                   map_name=map_name, maps_dir=MAPS)
        n_nodes = probe.n_nodes
        drones = rng.randint(2, min(6, n_nodes // 2))
        starts = rng.sample(range(n_nodes), drones)
        goals = rng.sample(range(n_nodes), drones)
        if rng.random() < 0.3:  # a drone placed on its goal
            k = rng.randrange(drones)
            if starts[k] not in goals:
                goals[k] = starts[k]
        env = skylane.drp.DrpEnv(drones, 5, starts, goals, 0, "onehot_fov", 100, collision,
                                 map_name=map_name, maps_dir=MAPS)
        e = {"map": map_name, "drones": drones, "starts": starts, "goals": goals,
             "collision": collision, "speed": 5, "time_limit": 100,
             "reward_list": dict(env.reward_list), "state_repre": "onehot_fov",
             "node_xy": {str(v): list(env.pos[v]) for v in range(n_nodes)}}
        obs = env.reset()
        e["reset"] = {"obs": obs.tolist(), "pos_list": places(env.get_pos_list())}
        e["steps"] = []
        done = [False]
        while not all(done):
            actions = []
            for i in range(drones):
                _, avail = env.get_avail_agent_actions(i, env.n_actions)
                u = rng.random()
                actions.append(rng.randrange(n_nodes) if u < 0.1 else rng.choice(avail))
            obs, rewards, done, info = env.step(actions)
            e["steps"].append({
                "actions": actions, "obs": obs.tolist(), "rewards": list(rewards),
                "dones": list(done),
                "info": {"goal": info["goal"], "collision": info["collision"],
                         "timeup": info["timeup"], "step": info["step"],
                         "wait": info["wait"].tolist(),
                         "distance_from_start": info["distance_from_start"].tolist()},
                "xy": [o[:2].tolist() for o in env.obs],
                "pos_list": places(env.get_pos_list())})
        log = env.get_log(1)
        e["result"] = {"result": log["result"], "termination_time": log["termination_time"]}
        return e

    def test_random_episodes_equal_the_cpp_episode(self):
        if not os.path.exists(REPLAY_TOOL):
            self.skipTest(f"{REPLAY_TOOL} is not built")
        rng = random.Random(13)
        recorded = []
        for seed_round in range(8):
            for map_name in ("map_3x3", "map_aoba01", "map_shibuya"):
                for collision in ("terminated", "bounceback"):
                    recorded.append(self.record(rng, map_name, collision))
        results = {r["result"]["result"] for r in recorded}
        self.assertEqual(results, {"goal", "collision", "timeup"}, "every result occurs")
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "random.jsonl")
            with open(path, "w", encoding="utf-8") as f:
                for r in recorded:
                    f.write(json.dumps(r) + "\n")
            run = subprocess.run([REPLAY_TOOL, "replay", path, "--maps", MAPS],
                                 capture_output=True, text=True, timeout=120, check=False)
        self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
        self.assertIn(f"{len(recorded)}/{len(recorded)} episodes identical", run.stdout)


class InterfaceTest(unittest.TestCase):
    def make(self, **kwargs):
        args = {"maps_dir": MAPS, "start_ori_array": [0, 2, 6], "goal_array": [8, 6, 0]}
        args.update(kwargs)
        return skylane.drp.make("drp_env:drp-3agent_map_3x3-v2", **args)

    def test_ids_and_defaults(self):
        self.assertEqual(skylane.drp.parse_id("drp_env:drp-12agent_map_shibuya-v2"),
                         (12, "map_shibuya"))
        self.assertEqual(skylane.drp.parse_id("drp-2agent_map_3x3-v2"), (2, "map_3x3"))
        with self.assertRaises(ValueError):
            skylane.drp.parse_id("drp_env:drpDT-2agent_map_3x3-v2")
        env = self.make()
        self.assertEqual((env.agent_num, env.n_actions, env.n_nodes), (3, 9, 9))
        self.assertEqual((env.speed, env.time_limit, env.collision), (5, 100, "terminated"))
        self.assertEqual(env.goal_array, [8, 6, 0])
        self.assertEqual(len(env.action_space), 3)
        with self.assertRaises(ValueError):
            self.make(state_repre_flag="coordinate")
        with self.assertRaises(ValueError):
            self.make(map_name="map_nowhere")
        with self.assertRaises(ValueError):
            self.make(collision="bounce")
        with self.assertRaises(ValueError) as v:
            self.make(reward_list={"goal": 100})
        self.assertIn("reward_list has no", str(v.exception))

    def test_attributes_after_reset(self):
        env = self.make()
        env.reset()
        self.assertEqual(env.current_start, [0, 2, 6])
        self.assertEqual(env.current_goal, [None, None, None])
        self.assertEqual([list(o) for o in env.obs],
                         [env.pos[0] + [0, 8], env.pos[2] + [2, 6], env.pos[6] + [6, 0]])
        onehot, avail = env.get_avail_agent_actions(0, env.n_actions)
        self.assertEqual(avail[-1], 0)
        self.assertEqual(sorted(np.flatnonzero(onehot).tolist()), sorted(avail))
        _, _, _, info = env.step([avail[0], 2, 6])
        self.assertEqual(env.current_goal[0], avail[0])
        self.assertEqual(env.get_avail_agent_actions(0, env.n_actions)[1], [avail[0]])
        self.assertEqual(info["wait"].tolist(), [0.0, 1.0, 1.0])

    def test_avail_order_is_networkx_edges_walk(self):
        import importlib.util
        if importlib.util.find_spec("networkx") is None:
            self.skipTest("networkx is not installed (python3-networkx)")
        for name in sorted(os.listdir(MAPS)):
            if not name.startswith("map_"):
                continue
            env = skylane.drp.DrpEnv(1, 5, [0], [0], 0.3, "onehot_fov", 100, "terminated",
                                     map_name=name, maps_dir=MAPS)
            graph = env.G
            self.assertEqual(graph.number_of_nodes(), env.n_nodes)
            for node in graph.nodes():
                # How the reference collects a node's actions from G.edges().
                expected = []
                for edge in graph.edges():
                    if node in edge:
                        for end in edge:
                            if end not in expected and end != node:
                                expected.append(end)
                expected.append(node)
                self.assertEqual(skylane.drp.reference_avail_order(
                    env.n_nodes, list(graph.edges()))[node], expected, f"{name} node {node}")
                # ... and what get_avail_agent_actions says for a drone standing there.
                here = skylane.drp.DrpEnv(1, 5, [node], [(node + 1) % env.n_nodes], 0.3,
                                          "onehot_fov", 100, "terminated", map_name=name,
                                          maps_dir=MAPS)
                here.reset()
                self.assertEqual(here.get_avail_agent_actions(0, here.n_actions)[1], expected)

    def test_odd_actions_wait(self):
        env = self.make()
        env.reset()
        obs, rewards, dones, info = env.step([None, 2.5, -1])
        self.assertEqual(rewards, [-50, -50, -50])
        self.assertEqual(info["wait"].tolist(), [1.0, 1.0, 1.0])
        self.assertEqual(env.current_start, [0, 2, 6])
        nxt = env.get_avail_agent_actions(0, env.n_actions)[1][0]
        env.step(np.array([nxt, 2, 6], dtype=np.int64))
        self.assertEqual(env.current_goal[0], nxt)
        env.step((float(nxt), 2, 6))  # 3.0 == 3, as in the reference's `in` test
        self.assertNotEqual(env.obs[0][0], env.pos[0][0])
        with self.assertRaises(IndexError):
            env.step([nxt])

    def test_episode_end_and_log(self):
        env = self.make(time_limit=3)
        for episode in (1, 2):
            env.reset()
            dones = [False]
            while not all(dones):
                _, _, dones, info = env.step([0, 2, 6])
            self.assertTrue(info["timeup"])
            self.assertEqual(env.get_log(episode)["result"], "timeup")
            self.assertEqual(env.get_log(episode)["termination_time"], 3)
        with self.assertRaises(RuntimeError):
            env.step([0, 2, 6])

    def test_registers_the_ids_with_gym_when_it_imports(self):
        # Neither gym nor gymnasium is packaged in Debian 12: a stand-in registry module records
        # what register() hands to gym.envs.registration.register.
        import importlib
        import types
        calls = []
        fake = {name: types.ModuleType(name) for name in ("gym", "gym.envs",
                                                          "gym.envs.registration")}
        fake["gym.envs.registration"].register = lambda **kw: calls.append(kw)
        fake["gym.envs.registration"].registry = {}
        saved = {name: sys.modules.get(name) for name in fake}
        sys.modules.update(fake)
        try:
            used = skylane.drp.register()
        finally:
            for name, module in saved.items():
                if module is None:
                    del sys.modules[name]
                else:
                    sys.modules[name] = module
        self.assertIn("gym", used)
        ids = {c["id"]: c for c in calls}
        self.assertEqual(len(ids), 29 * 13)
        c = ids["drp-3agent_map_3x3-v2"]
        module, _, cls = c["entry_point"].partition(":")
        env_class = getattr(importlib.import_module(module), cls)
        env = env_class(state_repre_flag="onehot_fov", maps_dir=MAPS,
                        **dict(c["kwargs"], start_ori_array=[0, 2, 6], goal_array=[8, 6, 0]))
        self.assertEqual(env.reset().shape, (3, 18))
        self.assertEqual(c["kwargs"]["collision"], "terminated")
        self.assertEqual(c["kwargs"]["time_limit"], 100)

    def test_random_starts_and_goals(self):
        np.random.seed(3)
        env = skylane.drp.make("drp-4agent_map_aoba01-v2", maps_dir=MAPS)
        for _ in range(5):
            env.reset()
            nodes = env.start_ori_array + env.goal_array
            self.assertEqual(len(set(nodes)), 8)
            self.assertEqual(env.current_start, env.start_ori_array)


if __name__ == "__main__":
    unittest.main()
