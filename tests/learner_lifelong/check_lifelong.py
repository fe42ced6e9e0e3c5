#!/usr/bin/python3
"""skylane-learner --mode lifelong --method search flies the search baseline in lifelong episodes:
its summary must equal skylane-eval --mode lifelong --policy search on the same map, drones, seed,
horizon, rate and episodes (the same episodes: drones at GenerateTask(seed, k)'s starts, orders
from the stream seeded MixSeed(seed, k)), for the default rule and a named one; a method other than
search or marl-sa,
a networked run and lifelong flags without the mode are refused with a message naming them.

Usage: check_lifelong.py BIN_DIR WORK_DIR   (standard library only)
"""
import json
import subprocess
import sys
from pathlib import Path

bin_dir, work = Path(sys.argv[1]), Path(sys.argv[2])
work.mkdir(parents=True, exist_ok=True)
failures = []


def expect(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


FIELDS = ["deliveries", "deliveries_per_1000_steps", "mean_service_steps", "p95_service_steps",
          "mean_wait_steps", "collisions", "longest_stuck_steps", "idle_fraction", "steps",
          "orders_released"]
for rule in ([], ["--search-rule", "improved"]):
    common = ["--map", "aoba43", "--drones", "6", "--horizon", "1500", "--order-rate", "40",
              "--seed", "3"] + rule
    out = work / ("run" + "".join(rule))
    r = subprocess.run([str(bin_dir / "skylane-learner"), "--local", "--mode", "lifelong",
                        "--method", "search", "--eval-episodes", "2", "--out", str(out)] + common,
                       capture_output=True, text=True, timeout=240)
    expect(r.returncode == 0, f"learner --mode lifelong {rule} exits 0: {r.stderr[-300:]}")
    if r.returncode != 0:
        continue
    learned = json.loads((out / "summary.json").read_text())["methods"]["search"]
    # The learner's baseline flies the plain rule: when skylane-eval has a gridlock repair on top
    # of the fleet rule, compare with the repair off.
    helptext = subprocess.run([str(bin_dir / "skylane-eval"), "--help"], capture_output=True,
                              text=True, timeout=60).stdout
    plain = ["--gridlock-repair", "off"] if "--gridlock-repair" in helptext else []
    e = subprocess.run([str(bin_dir / "skylane-eval"), "--mode", "lifelong", "--policy", "search",
                        "--episodes", "2", "--json", "--quiet"] + common + plain,
                       capture_output=True, text=True, timeout=240, check=True)
    ev = json.loads(e.stdout.strip().splitlines()[-1])
    for f in FIELDS:
        expect(learned[f] == ev[f], f"{rule or 'default rule'}: {f} learner {learned[f]} = eval {ev[f]}")
    expect(learned["deliveries"] > 20, f"{rule or 'default rule'}: it delivers ({learned['deliveries']})")
    expect(learned["search_rule"] == (rule[1] if rule else "fleet"), "the rule is named")

for bad, word in ((["--local", "--mode", "lifelong", "--method", "independent"], "--method search"),
                  (["--mode", "lifelong", "--method", "search"], "--local"),
                  (["--local", "--method", "search", "--horizon", "100"], "--mode lifelong")):
    r = subprocess.run([str(bin_dir / "skylane-learner"), "--map", "near-grid9",
                        "--out", str(work / "bad")] + bad,
                       capture_output=True, text=True, timeout=60)
    expect(r.returncode != 0 and word in (r.stdout + r.stderr),
           f"refused: {' '.join(bad)} (says {word!r})")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("learner lifelong baseline: all checks passed")
