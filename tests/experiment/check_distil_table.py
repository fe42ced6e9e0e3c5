#!/usr/bin/python3
"""tools/experiment/distil_table.py on hand-written results.json files (the shape run_experiment.py
writes): the rows in the experiment's map order then the settings' order, each round's greedy
(goal, collisions) / rollout / bound and the deployed team, the round-1 target judged (within 0.01
of the bound at goal rate >= 0.999 and no collision) and the last round against the round-1 bound;
an empirical bound marked with its legend; a malformed argument refused; --figure writes a PNG
(and names the files when none has MARL-SA results). Needs matplotlib (/usr/bin/python3).

Usage: check_distil_table.py SOURCE_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys

SRC, WORK = sys.argv[1], sys.argv[2]
SCRIPT = os.path.join(SRC, "tools/experiment/distil_table.py")
failures = []


def expect(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def cell(map_name, rounds, deployed, deployed_rollout):
    """One map's results.json entry: rounds = [(greedy, goal, collisions, rollout, bound)]."""
    return {"map": map_name, "drones": 3, "methods": {"marl-sa": {
        "cost_ratio": deployed, "goal_rate": 1.0, "collision_rate": 0.0,
        "cost_ratio_per_repeat": [deployed, deployed],
        "rollout": {"cost_ratio": deployed_rollout},
        "rounds": [dict({"cost_ratio": g, "goal_rate": goal, "collision_rate": c,
                         "rollout": {"cost_ratio": ro}}, **b)
                   for g, goal, c, ro, b in rounds]}}}


def run(*args):
    return subprocess.run(["/usr/bin/python3", SCRIPT, *args], capture_output=True, text=True,
                          timeout=120)


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
a, b, empty = (os.path.join(WORK, n) for n in ("a.json", "b.json", "empty.json"))
with open(a, "w") as f:  # meets the round-1 target; the last round below bound 1
    json.dump({"near-grid9:3d": cell("near-grid9", [
        (1.080, 1.0, 0.0, 1.074, {"bound": 1.072}), (1.050, 0.998, 0.002, 1.03, {"bound": 1.03}),
        (1.040, 1.0, 0.0, 1.02, {"bound": 1.02})], 1.030, 1.010)}, f)
with open(b, "w") as f:  # aoba18 first in the file; near-grid9 misses (too far, then goal rate)
    json.dump({"aoba18:3d": cell("aoba18", [
        (1.100, 1.0, 0.0, 1.06, {"bound": None, "bound_rollout": 1.058}),
        (1.09, 1.0, 0.0, None, {"bound": 1.05})], 1.095, 1.02),
        "near-grid9:3d": cell("near-grid9", [
            (1.081, 0.998, 0.0, 1.075, {"bound": 1.072}), (1.08, 1.0, 0.0, 1.07, {"bound": 1.07}),
            (1.075, 1.0, 0.0, 1.07, {"bound": 1.07})], 1.07, 1.02)}, f)
with open(empty, "w") as f:
    json.dump({"near-grid9:3d": {"map": "near-grid9", "methods": {"search": {}}}}, f)

r = run("A=" + a, "B=" + b)
expect(r.returncode == 0, "two settings: exit 0 (%d): %s" % (r.returncode, r.stderr[-500:]))
lines = [x for x in r.stdout.splitlines() if x.startswith("| ") and not x.startswith("| map")]
names = [(x.split(" | ")[0][2:], x.split(" | ")[1]) for x in lines]
expect(names == [("near-grid9", "A"), ("near-grid9", "B"), ("aoba18", "B")],
       "rows in map order, then setting order: %s" % names)
if len(lines) == 3:
    cols = [c.strip() for c in lines[0].strip("|").split("|")]
    expect(cols[3] == "1.080 (1.0000, 0.0000) / 1.074 / 1.072", "A round 1 cell: %s" % cols[3])
    expect(cols[4] == "1.050 (0.9980, 0.0020) / 1.030 / 1.030", "A round 2 cell: %s" % cols[4])
    expect(cols[6] == "1.030 (1.0000, 0.0000) / 1.010", "A deployed cell: %s" % cols[6])
    expect(cols[2] == "2" and cols[7:] == ["met", "yes"], "A: repeats 2, met, yes: %s" % cols)
    cols = [c.strip() for c in lines[1].strip("|").split("|")]
    expect(cols[7:] == ["missed", "no"], "B near-grid9 (goal rate 0.998): missed, no: %s" % cols)
    cols = [c.strip() for c in lines[2].strip("|").split("|")]
    expect(cols[3] == "1.100 (1.0000, 0.0000) / 1.060 / ≈1.058 (rollout)",
           "B aoba18 round 1 with an empirical bound: %s" % cols[3])
    expect(cols[4] == "1.090 (1.0000, 0.0000) / n/a / 1.050", "B aoba18 round 2: %s" % cols[4])
    expect(cols[-2:] == ["missed", "no"], "an empirical bound never meets the target: %s" % cols)
expect("≈x (rollout)" in r.stdout, "the empirical bound's legend is printed")

r = run("no-equals-sign")
expect(r.returncode != 0 and "expected NAME=results.json, got 'no-equals-sign'" in r.stderr,
       "a malformed argument is refused naming it: %s" % r.stderr[-300:])

png = os.path.join(WORK, "fig.png")
r = run("--figure", png, "A=" + a, "B=" + b)
expect(r.returncode == 0 and os.path.exists(png), "--figure: exit 0 and the file: %s" % r.stderr)
if os.path.exists(png):
    with open(png, "rb") as f:
        head = f.read(8)
    expect(head == b"\x89PNG\r\n\x1a\n" and os.path.getsize(png) > 5000,
           "--figure writes a PNG with something drawn (%d bytes)" % os.path.getsize(png))
r = run("--figure", os.path.join(WORK, "none.png"), "E=" + empty)
expect(r.returncode != 0 and "no MARL-SA results" in r.stderr and empty in r.stderr,
       "--figure with no MARL-SA results: refused naming the file: %s" % r.stderr[-300:])

if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("distil_table: all checks passed")
