#!/usr/bin/python3
"""A challenge-style submission through the drop-in equals the C++ run: `skylane-drp score
--policy search` (and `random`) plays the challenge's 30 problems in C++ and writes its joint actions; an
unmodified submission file (policy(obs, env), checking every action against
env.get_avail_agent_actions) replays them through skylane.drp under the challenge's scoring loop
(skylane.drp.score), and every problem's distance, time_step, goal_rate, goal_count,
subtotal_cost and collisions equal the C++ tool's. Then `skylane-drp score --policy FILE.py`
scores a Python submission (seeded random available actions) with the same fields and JSON as a
built-in policy, and equal to the Python scorer run directly. Run with /usr/bin/python3."""

import json
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
import skylane.drp.score as drp_score  # noqa: E402

SOURCE = os.environ.get("SKYLANE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BUILD = os.environ.get("SKYLANE_BUILD_DIR", os.path.join(SOURCE, "build"))
TOOL = os.path.join(BUILD, "bin", "skylane-drp")
MAPS = os.path.join(SOURCE, "maps", "drp")
PROBLEMS = os.path.join(MAPS, "problems.json")
FIELDS = ("distance", "time_step", "goal_rate", "goal_count", "subtotal_cost",
          "collision_episodes")

# A submission in the challenge's form. It replays the joint actions of a C++ run (the file
# named by ACTIONS), one per step, and insists that each is available to its drone.
REPLAY_SUBMISSION = '''
import json

TEAM_NAME = "cpp-search-replay"
ACTIONS = {actions!r}
PROBLEMS = {problems!r}

with open(ACTIONS) as f:
    _plans = {{p["id"]: p["actions"] for p in json.load(f)["problems"]}}
with open(PROBLEMS) as f:
    _ids = {{(p["map"], tuple(p["start"]), tuple(p["goal"])): p["id"]
             for p in json.load(f)["instances"]}}
unavailable = 0


def policy(obs, env):
    global unavailable
    plan = _plans[_ids[(env.map_name, tuple(env.start_ori_array), tuple(env.goal_array))]]
    t = env.step_account
    joint = plan[t] if t < len(plan) else list(env.goal_array)
    for i in range(env.agent_num):
        onehot, avail = env.get_avail_agent_actions(i, env.n_actions)
        if joint[i] not in avail or onehot[joint[i]] != 1:
            unavailable += 1
    return joint
'''

# The random baseline of the challenge's examples, with its own seeded generator.
RANDOM_SUBMISSION = '''
import random

TEAM_NAME = "random"
_rng = random.Random(7)


def policy(obs, env):
    actions = []
    for i in range(env.agent_num):
        _, avail = env.get_avail_agent_actions(i, env.n_actions)
        actions.append(_rng.choice(avail))
    return actions
'''


class SubmissionTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="skylane-drp-submission-")
        self.addCleanup(self.tmp.cleanup)

    def run_tool(self, *args):
        out = subprocess.run([TOOL, "score", "--json", "--maps", MAPS, "--problems", PROBLEMS,
                              *args], check=True, capture_output=True, text=True, timeout=240)
        return json.loads(out.stdout)

    def replay_cpp_run(self, policy):
        actions = os.path.join(self.tmp.name, f"{policy}-actions.json")
        cpp = self.run_tool("--policy", policy, "--episodes", "1", "--actions-out", actions)
        path = os.path.join(self.tmp.name, f"replay_{policy}.py")
        with open(path, "w", encoding="utf-8") as f:
            f.write(REPLAY_SUBMISSION.format(actions=actions, problems=PROBLEMS))
        module = drp_score.load_policy(path)
        problems = drp_score.read_problems(PROBLEMS)
        py = drp_score.score(problems, module.policy, episodes=1, maps_dir=MAPS)
        self.assertEqual(module.unavailable, 0, "an action of the C++ run was not available")
        self.assertEqual(len(py["Score"]), 30)
        self.assertEqual(len(cpp["Score"]), 30)
        for c, p in zip(cpp["Score"], py["Score"]):
            self.assertEqual(c["instance_id"], p["instance_id"])
            for key in FIELDS:
                self.assertAlmostEqual(c[key], p[key], places=9,
                                       msg=f"{policy}: problem {c['instance_id']} {key}")
        self.assertAlmostEqual(cpp["final cost"], py["final cost"], places=9)
        return py["Score"]

    def test_cpp_search_actions_replayed_by_a_submission(self):
        lines = self.replay_cpp_run("search")
        # Not a trivial run: most problems end with every drone home, some at the step limit.
        self.assertGreaterEqual(sum(line["goal_count"] for line in lines), 10)
        self.assertGreater(sum(1 for line in lines if line["time_step"] == 100), 5)

    def test_cpp_random_actions_replayed_by_a_submission(self):
        lines = self.replay_cpp_run("random")  # collisions end most of these episodes
        self.assertGreater(sum(line["collision_episodes"] for line in lines), 15)

    def test_tool_scores_a_python_file(self):
        path = os.path.join(self.tmp.name, "random_policy.py")
        with open(path, "w", encoding="utf-8") as f:
            f.write(RANDOM_SUBMISSION)
        tool = self.run_tool("--policy", path, "--episodes", "2")
        builtin = self.run_tool("--policy", "random", "--episodes", "1")
        self.assertEqual(tool["policy"], path)
        self.assertEqual(set(tool), set(builtin))
        self.assertEqual(len(tool["Score"]), 30)
        for t, b in zip(tool["Score"], builtin["Score"]):
            self.assertEqual(set(t), set(b))
            self.assertEqual(t["lower_bound"], b["lower_bound"])
        self.assertEqual(tool["lower_bound"], 7304)
        module = drp_score.load_policy(path)  # a fresh module: the same seeded generator
        direct = drp_score.score(drp_score.read_problems(PROBLEMS), module.policy, episodes=2,
                                 maps_dir=MAPS)
        for t, d in zip(tool["Score"], direct["Score"]):
            for key in FIELDS:
                self.assertAlmostEqual(t[key], d[key], places=9, msg=f"{t['instance_id']} {key}")
        self.assertAlmostEqual(tool["final cost"], direct["final cost"], places=9)

    def test_tool_names_a_bad_policy_file(self):
        path = os.path.join(self.tmp.name, "no_policy.py")
        with open(path, "w", encoding="utf-8") as f:
            f.write("TEAM_NAME = 'nothing'\n")
        out = subprocess.run([TOOL, "score", "--policy", path, "--maps", MAPS], check=False,
                             capture_output=True, text=True, timeout=60)
        self.assertNotEqual(out.returncode, 0)
        self.assertIn("no_policy.py", out.stderr)
        self.assertIn("policy(obs, env)", out.stderr)


if __name__ == "__main__":
    unittest.main()
