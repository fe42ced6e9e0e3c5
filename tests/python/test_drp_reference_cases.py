#!/usr/bin/python3
"""skylane.drp against the reference drp_env on the cases A-E of docs/DRP.md ("Where the
reference surprised us"): the recordings tests/data/drp/reference-cases/case-{a..e}.jsonl.gz
(made by the reference environment on the small maps beside them) replayed through the drop-in
with every returned field compared exactly (obs, rewards and their types, dones, info,
get_pos_list with current_start/current_goal, the points); the two repros of the differential
test (A on map_3x3, E on a two-node map); and the gym stand-in a challenge submission meets when
gym is not installed. Run with /usr/bin/python3."""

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
CASES = os.path.join(SOURCE, "tests", "data", "drp", "reference-cases")
MAPS = os.path.join(SOURCE, "maps", "drp")


def recorded(case):
    with gzip.open(os.path.join(CASES, f"case-{case}.jsonl.gz"), "rt") as f:
        return [json.loads(line) for line in f if line.strip()]


def places(pos_list):
    out = []
    for p in pos_list:
        if p["type"] == "n":
            out.append({"type": "n", "pos": int(p["pos"])})
        else:
            out.append({"type": "e", "pos": [int(v) for v in p["pos"]],
                        "current_start": int(p["current_start"]),
                        "current_goal": None if p["current_goal"] is None
                        else int(p["current_goal"])})
    return out


class RecordedCasesTest(unittest.TestCase):
    def replay(self, case):
        episodes = recorded(case)
        self.assertTrue(episodes)
        for k, e in enumerate(episodes, start=1):
            where = f"case {case} episode {k} ({e['map']}, {e['collision']})"
            env = skylane.drp.DrpEnv(e["drones"], e["speed"], e["starts"], e["goals"], 0,
                                     e["state_repre"], e["time_limit"], e["collision"],
                                     map_name=e["map"], reward_list=e["reward_list"],
                                     maps_dir=CASES)
            self.assertEqual([env.pos[v] for v in range(env.n_nodes)],
                             [e["node_xy"][str(v)] for v in range(env.n_nodes)], where)
            self.assertEqual(env.reset().tolist(), e["reset"]["obs"], where)
            self.assertEqual(places(env.get_pos_list()), e["reset"]["pos_list"], where)
            for t, s in enumerate(e["steps"], start=1):
                at = f"{where} step {t}"
                obs, rewards, dones, info = env.step(s["actions"])
                self.assertEqual(obs.tolist(), s["obs"], f"{at} obs")
                self.assertEqual(rewards, s["rewards"], f"{at} rewards")
                self.assertEqual([type(r) for r in rewards], [type(r) for r in s["rewards"]],
                                 f"{at} reward types")
                self.assertEqual(dones, s["dones"], f"{at} dones")
                for key in ("goal", "collision", "timeup", "step"):
                    self.assertEqual(info[key], s["info"][key], f"{at} info.{key}")
                self.assertEqual(info["wait"].tolist(), s["info"]["wait"], f"{at} wait")
                self.assertEqual(info["distance_from_start"].tolist(),
                                 s["info"]["distance_from_start"], f"{at} distance")
                self.assertEqual([o[:2].tolist() for o in env.obs], s["xy"], f"{at} xy")
                self.assertEqual(places(env.get_pos_list()), s["pos_list"], f"{at} pos_list")
            self.assertEqual(env.get_log(1)["result"], e["result"]["result"], where)
            self.assertEqual(env.get_log(1)["termination_time"], e["result"]["termination_time"])

    def test_a_start_on_goal(self):
        self.replay("a")

    def test_b_landing_without_arrival(self):
        self.replay("b")

    def test_c_landed_drones_observation(self):
        self.replay("c")

    def test_d_turning_back_after_a_landing(self):
        self.replay("d")

    def test_e_numpy_rounding(self):
        self.replay("e")


class ReprosTest(unittest.TestCase):
    def test_a_parked_at_its_start_earns_zero(self):
        env = skylane.drp.make("drp_env:drp-2agent_map_3x3-v2", maps_dir=MAPS,
                               start_ori_array=[0, 1], goal_array=[0, 8])
        env.reset()
        _, rewards, dones, _ = env.step([0, 1])
        self.assertEqual(rewards, [0, -50])
        self.assertEqual(dones, [False, False])

    def test_e_a_flight_point_rounds_as_numpy_does(self):
        with tempfile.TemporaryDirectory() as tmp:
            folder = os.path.join(tmp, "map_two")
            os.makedirs(folder)
            with open(os.path.join(folder, "node.csv"), "w", encoding="utf-8") as f:
                f.write("node_id,x,y\n0,139.7,35.6\n1,139.7001672,35.6022843\n")
            with open(os.path.join(folder, "edge.csv"), "w", encoding="utf-8") as f:
                f.write("source,target\n0,1\n")
            env = skylane.drp.DrpEnv(1, 5, [0], [1], 0, "onehot_fov", 100, "terminated",
                                     map_name="map_two", maps_dir=tmp)
            self.assertEqual(env.pos, {0: [13970000.0, 3560000.0], 1: [13970016.72, 3560228.43]})
            env.reset()
            env.step([1])
            x = env.obs[0][0]
            self.assertEqual(x, 13970000.36)  # CPython's round() on a float gives 13970000.37
            self.assertEqual(x, round(np.float64(13970000.0) + 5 * np.float64(16.72) /
                                      np.sqrt(np.float64(16.72) ** 2 + np.float64(228.43) ** 2), 2))


class GymStandInTest(unittest.TestCase):
    """A submission's `import gym` and the challenge scorer's gym.make work without gym."""

    def run_python(self, code):
        env = dict(os.environ, PYTHONPATH=os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
        return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              env=env, timeout=120, check=False)

    def test_stand_in_is_installed_only_without_gym(self):
        try:
            __import__("gym")
            real = not skylane.drp.GYM_STAND_IN
        except ImportError:
            real = False
        if real:
            self.skipTest("a real gym is installed")
        self.assertTrue(skylane.drp.GYM_STAND_IN)
        run = self.run_python(
            "import skylane.drp, gym\n"
            f"env = gym.make('drp_env:drp-3agent_map_3x3-v2', state_repre_flag='onehot_fov',"
            f" maps_dir={MAPS!r}, start_ori_array=[0, 2, 6], goal_array=[8, 6, 0])\n"
            "obs = env.reset()\n"
            "env2 = gym.make('drp-2agent_map_3x3-v2', maps_dir=%r, state_repre_flag='onehot_fov',"
            " start_ori_array=[0, 1],"
            " goal_array=[8, 7])\n"
            "print(type(env).__name__, obs.shape, env2.agent_num, isinstance(env, object),"
            " len(env.action_space), gym.spaces.Discrete(3).n)\n" % MAPS)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertEqual(run.stdout.split(), ["DrpEnv", "(3,", "18)", "2", "True", "3", "3"])
        run = self.run_python("import skylane.drp, gym\ngym.make('CartPole-v1')")
        self.assertNotEqual(run.returncode, 0)
        self.assertIn("no environment registered as 'CartPole-v1'", run.stderr)


if __name__ == "__main__":
    unittest.main()
