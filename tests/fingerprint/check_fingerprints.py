#!/usr/bin/env python3
"""Behaviour fingerprints: two seeded runs whose figures must not change when code is moved.

A refactor that changes any figure below changed behaviour (the order of random draws, a rule,
a tie-break): either it is a bug, or a deliberate change that updates these numbers in the same
commit and says why. Usage: check_fingerprints.py BIN_DIR WORK_DIR (standard library only).
"""
import json
import subprocess
import sys
from pathlib import Path

bin_dir, work = Path(sys.argv[1]), Path(sys.argv[2])
work.mkdir(parents=True, exist_ok=True)
failures = []


def expect(what, got, want, exact=False):
    ok = got == want if exact else abs(got - want) <= 1e-9 * max(1.0, abs(want))
    print(f"{'ok  ' if ok else 'FAIL'} {what}: {got!r} (pinned {want!r})")
    if not ok:
        failures.append(what)


# MARL-SA, 2 rounds x 1,500 episodes on near-grid9, seed 5, with the optimal comparison: with
# the improved search rule (the default until the fleet rule replaced it; these figures are the
# ones every earlier table was measured with), then with today's default (the fleet rule).
def learner(name, extra):
    out = work / name
    subprocess.run([str(bin_dir / "skylane-learner"), "--local", "--map", "near-grid9", "--drones",
                    "3", "--rounds", "2", "--episodes-per-round", "1500", "--seed", "5", "--out",
                    str(out)] + extra,
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=300)
    return json.loads((out / "summary.json").read_text())["methods"]["marl-sa"]


m = learner("learner", ["--search-rule", "improved"])
expect("learner goal_rate", m["goal_rate"], 0.9956666666666667)
expect("learner mean_team_cost", m["mean_team_cost"], 29.41105527638191)
expect("learner cost_ratio", m["cost_ratio"], 1.12988416988417)
expect("learner updates", m["updates"], 7515, exact=True)
m = learner("learner-fleet", [])
expect("learner (fleet default) goal_rate", m["goal_rate"], 0.989)
expect("learner (fleet default) mean_team_cost", m["mean_team_cost"], 28.12348178137652)
expect("learner (fleet default) cost_ratio", m["cost_ratio"], 1.0829793038936741)
expect("learner (fleet default) updates", m["updates"], 6635, exact=True)

# The search module, 300 episodes of 3 drones on aoba43, seed 9: the improved rule (the earlier
# default), then the default (the fleet rule).
def search(extra):
    r = subprocess.run([str(bin_dir / "skylane-eval"), "--map", "aoba43", "--policy", "search",
                        "--drones", "3", "--episodes", "300", "--seed", "9", "--json", "--quiet"]
                       + extra, check=True, capture_output=True, text=True, timeout=300)
    return json.loads(r.stdout.strip().splitlines()[-1])


e = search(["--search-rule", "improved"])
expect("eval mean_team_cost", e["mean_team_cost"], 172.84)
expect("eval goal_rate", e["goal_rate"], 1.0)
expect("eval mean_steps", e["mean_steps"], 84.84333333333333)
e = search([])
expect("eval (fleet default) search_rule", e["search_rule"], "fleet", exact=True)
expect("eval (fleet default) mean_team_cost", e["mean_team_cost"], 173.05666666666667)
expect("eval (fleet default) goal_rate", e["goal_rate"], 1.0)
expect("eval (fleet default) mean_steps", e["mean_steps"], 86.42)

if failures:
    print(f"{len(failures)} fingerprint(s) changed: {', '.join(failures)}")
    sys.exit(1)
print("all fingerprints unchanged")
