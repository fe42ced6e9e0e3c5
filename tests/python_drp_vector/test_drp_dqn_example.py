#!/usr/bin/python3
"""tools/drp/drp_dqn_torch.py (independent DQN, shared parameters, over skylane.drp.VectorEnv)
learns: with seed 1 and 1,500 training steps of 16 worlds on map_3x3 (2 drones, terminated), its
greedy policy beats random available actions on the same 200 fixed evaluation tasks by 0.2 of goal
rate and by 100 of mean episode reward per drone. Skips only when PyTorch is missing.
Run with /usr/bin/python3 on build/python (ctest python_drp_dqn_example_test)."""

import importlib.util
import os
import sys
import unittest

SOURCE = os.environ.get("SKYLANE_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "../.."))
sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", os.path.join(SOURCE, "build/python")))

try:
    import torch  # noqa: F401
    HAVE_TORCH = True
except ImportError:
    HAVE_TORCH = False


@unittest.skipUnless(HAVE_TORCH, "PyTorch is not installed (apt-get install python3-torch)")
class DrpDqnExampleTest(unittest.TestCase):

    def test_beats_random(self):
        spec = importlib.util.spec_from_file_location(
            "drp_dqn_torch", os.path.join(SOURCE, "tools/drp/drp_dqn_torch.py"))
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        out = mod.main(["--steps", "1500", "--seed", "1"])
        self.assertGreater(out["updates"], 1000)
        self.assertGreaterEqual(out["dqn_goal_rate"], out["random_goal_rate"] + 0.2, out)
        self.assertGreaterEqual(out["dqn_mean_reward"], out["random_mean_reward"] + 100, out)


if __name__ == "__main__":
    unittest.main(verbosity=2)
