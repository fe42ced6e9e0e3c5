#!/usr/bin/python3
"""`cmake --install` gives a working package: installed into a temporary prefix, `import skylane`
works from there alone (no build tree on the path, no source maps dir), shipped map names resolve
from the package and the network client's skylane_pb2 is found next to skylane_client."""

import os
import subprocess
import sys
import tempfile
import unittest

BUILD = os.environ.get("SKYLANE_BUILD_DIR", "build")

CHECK = r"""
import os, sys
import skylane, skylane_client
here = os.path.dirname(skylane.__file__)
assert here.startswith(sys.argv[1]), here
assert os.path.exists(os.path.join(here, "maps", "aoba18.json"))
env = skylane.ParallelEnv(map="aoba18", drones=3)
obs, infos = env.reset(seed=1)
assert sorted(obs) == ["drone_0", "drone_1", "drone_2"]
v = skylane.VectorEnv(4, map="near-grid9")
o, i = v.reset(seed=1)
v.step(skylane.random_actions(i, __import__("numpy").random.default_rng(0)))
assert os.path.dirname(skylane_client.pb.__file__).startswith(sys.argv[1])
print("installed ok")
"""


class InstallTest(unittest.TestCase):
    def test_import_from_the_install_tree(self):
        with tempfile.TemporaryDirectory(prefix="skylane-install-") as prefix:
            subprocess.run(["cmake", "--install", BUILD, "--prefix", prefix], check=True,
                           stdout=subprocess.DEVNULL)
            py = "python%d.%d" % sys.version_info[:2]
            site = os.path.join(prefix, "lib", py, "dist-packages")
            self.assertTrue(os.path.isdir(os.path.join(site, "skylane")), os.listdir(prefix))
            env = {k: v for k, v in os.environ.items()
                   if k not in ("PYTHONPATH", "SKYLANE_MAPS_DIR", "SKYLANE_PB2_DIR")}
            env["PYTHONPATH"] = site
            out = subprocess.run([sys.executable, "-c", CHECK, site], env=env, cwd=prefix,
                                 capture_output=True, text=True, timeout=60)
            self.assertEqual(out.returncode, 0, out.stderr)
            self.assertIn("installed ok", out.stdout)


if __name__ == "__main__":
    unittest.main()
