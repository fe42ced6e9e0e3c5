#!/usr/bin/python3
"""The PyTorch DQN example over VectorEnv learns: with a fixed seed and 300 episodes on
near-grid9, the goal rate of its last episodes and of a greedy evaluation beat its first episodes
by a wide margin. Skips (with the reason) only when PyTorch is not installed."""

import os
import sys
import unittest

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
SOURCE = os.environ.get("SKYLANE_SOURCE_DIR",
                        os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
sys.path.insert(0, os.path.join(SOURCE, "tools", "python_dqn"))

try:
    import torch  # noqa: F401
    HAVE_TORCH = True
except ImportError:
    HAVE_TORCH = False


@unittest.skipUnless(HAVE_TORCH, "PyTorch is not installed (apt-get install python3-torch; "
                                 "scripts/setup.sh installs it)")
class DqnExampleTest(unittest.TestCase):
    def test_learns_on_near_grid9(self):
        import dqn
        s = dqn.main(["--episodes", "300", "--eval-episodes", "200", "--window", "50",
                      "--seed", "1"])
        self.assertEqual(s["episodes"], 300)
        self.assertGreater(s["updates"], 500)
        self.assertLess(s["goal_rate_first"], 0.5)  # it starts close to random
        self.assertGreater(s["goal_rate_last"], s["goal_rate_first"] + 0.3)
        self.assertGreater(s["goal_rate_greedy_eval"], s["goal_rate_first"] + 0.3)


if __name__ == "__main__":
    unittest.main()
