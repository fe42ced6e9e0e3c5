#!/usr/bin/python3
"""tools/drp/drp_dqn_challenge.py (the PyTorch example trained per pairing and written out as a
challenge submission) scores through the challenge's loop: with seed 1 and 1,500 training steps of
16 worlds on map_3x3 with 2 drones, the submission it writes loads its network by the env's map
and drone count and costs at most half what seeded random available actions cost on the same
three challenge problems (10 episodes each). Skips only when PyTorch is missing.
Run with /usr/bin/python3 on build/python (ctest python_drp_dqn_challenge_test)."""

import importlib.util
import os
import sys
import tempfile
import unittest

SOURCE = os.environ.get("SKYLANE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "../.."))
sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", os.path.join(SOURCE, "build/python")))

try:
    import torch  # noqa: F401
    HAVE_TORCH = True
except ImportError:
    HAVE_TORCH = False

RANDOM_POLICY = '''import random
_rng = random.Random(1)


def policy(obs, env):
    return [_rng.choice(env.get_avail_agent_actions(i, env.n_actions)[1])
            for i in range(env.agent_num)]
'''


@unittest.skipUnless(HAVE_TORCH, "PyTorch is not installed (apt-get install python3-torch)")
class DrpDqnChallengeTest(unittest.TestCase):

    def test_submission_beats_random_on_its_problems(self):
        spec = importlib.util.spec_from_file_location(
            "drp_dqn_challenge", os.path.join(SOURCE, "tools/drp/drp_dqn_challenge.py"))
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        with tempfile.TemporaryDirectory() as out:
            result = mod.main(["--out", out, "--configs", "map_3x3:2", "--steps", "1500",
                               "--score", "--score-episodes", "10"])
            self.assertEqual(result["problems"], 3)
            self.assertTrue(os.path.isfile(os.path.join(out, "map_3x3-2.pt")))
            from skylane.drp import score
            random_file = os.path.join(out, "random_policy.py")
            with open(random_file, "w", encoding="utf-8") as f:
                f.write(RANDOM_POLICY)
            problems = score.read_problems(os.path.join(out, "problems.json"))
            random_cost = score.score(problems, score.load_policy(random_file).policy,
                                      10)["final cost"]
        self.assertLessEqual(result["final_cost"], 0.5 * random_cost, (result, random_cost))

    def test_an_unknown_pairing_is_refused_with_the_known_ones(self):
        spec = importlib.util.spec_from_file_location(
            "drp_dqn_challenge", os.path.join(SOURCE, "tools/drp/drp_dqn_challenge.py"))
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        with tempfile.TemporaryDirectory() as out:
            with self.assertRaises(SystemExit) as e:
                mod.main(["--out", out, "--configs", "map_3x3:7"])
        self.assertIn("map_3x3:2", str(e.exception))


if __name__ == "__main__":
    unittest.main(verbosity=2)
