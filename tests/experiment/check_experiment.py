#!/usr/bin/python3
"""Runs tools/experiment/run_experiment.py on near-grid9 with a tiny budget (search + MARL-SA,
2 rounds x 40 episodes, 1 repeat, 3 and 4 drones, 30 evaluation tasks, --bounds --references
--rollout-depth 1) and checks what it reports against what the tools say:

* every round has its bound, and round 1's bound (the best response among search drones) is
  never worse than the search module on the same tasks;
* round 1 with the decision-time rollout (drone 0 among search drones, simulated exactly) is
  never worse than the greedy round-1 network and never better than round 1's bound; every round
  and the deployed team have a rollout figure;
* with 3 and 4 drones on near-grid9 the optimal solver proves every task, so the references'
  search cost over the reference equals the learner's search cost ratio (two tools, one figure);
* the tables (round table, targets, references) are in RESULTS.md and --plot-only rebuilds them
  from the saved runs and bounds without running anything new.

usage: check_experiment.py SOURCE_DIR BIN_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def main():
    src, bin_dir, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    cmd = ["/usr/bin/python3", os.path.join(src, "tools/experiment/run_experiment.py"),
           "--learner", os.path.join(bin_dir, "skylane-learner"), "--maps", "near-grid9",
           "--methods", "search", "marl-sa", "--drones", "3", "4", "--repeats", "1",
           "--rounds", "2", "--episodes-per-round", "40", "--eval-episodes", "30",
           "--eval-episodes-for", "near-grid9:4=20", "--bounds", "--references",
           "--rollout-depth", "1",
           "--out", work, "--jobs", "2"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=240)
    if r.returncode != 0:
        fail("run_experiment.py failed:\n" + r.stdout[-2000:] + r.stderr[-2000:])
    with open(os.path.join(work, "results.json")) as f:
        res = json.load(f)
    for key, tasks in (("near-grid9:3d", 30), ("near-grid9:4d", 20)):
        e = res.get(key)
        if e is None:
            fail("results.json has no entry " + key)
        if e["eval_episodes"] != tasks:
            fail("%s: %s evaluation tasks, expected %d" % (key, e["eval_episodes"], tasks))
        m = e["methods"]["marl-sa"]
        if len(m["rounds"]) != 2:
            fail("%s: %d rounds, expected 2" % (key, len(m["rounds"])))
        for k, rd in enumerate(m["rounds"], start=1):
            if rd["bound"] is None or rd["bound_episodes"] != tasks:
                fail("%s round %d: no bound on %d tasks: %s" % (key, k, tasks, rd))
            if not 1.0 <= rd["bound"] < 2.0:
                fail("%s round %d: bound %s is not a cost ratio" % (key, k, rd["bound"]))
            if rd.get("rollout", {}).get("cost_ratio") is None:
                fail("%s round %d: no rollout figure: %s" % (key, k, rd))
        if m.get("rollout", {}).get("goal_rate") is None:
            fail("%s: no deployed rollout figure" % key)
        r1 = m["rounds"][0]
        if r1["goal_rate"] == 1.0 and r1["rollout"]["goal_rate"] == 1.0:
            if r1["rollout"]["cost_ratio"] > r1["cost_ratio"] + 1e-9:
                fail("%s: round 1 with the rollout %.4f worse than greedy %.4f" % (
                    key, r1["rollout"]["cost_ratio"], r1["cost_ratio"]))
        if r1["rollout"]["cost_ratio"] < r1["bound"] - 1e-9:
            fail("%s: round 1 with the rollout %.4f below its bound %.4f" % (
                key, r1["rollout"]["cost_ratio"], r1["bound"]))
        search = e["methods"]["search"]
        if m["rounds"][0]["bound"] > search["cost_ratio"] + 1e-9:
            fail("%s: round-1 bound %.4f above the search module's %.4f" % (
                key, m["rounds"][0]["bound"], search["cost_ratio"]))
        ref = e["references"]
        if ref["tasks"] != tasks or ref["optimal_proven"] != tasks:
            fail("%s: references %s, expected %d tasks all proven" % (key, ref, tasks))
        rs = ref["policies"]["search"]
        if abs(rs["cost_over_reference"] - search["cost_ratio"]) > 1e-9:
            fail("%s: search cost over the reference %.6f != the learner's search ratio %.6f" % (
                key, rs["cost_over_reference"], search["cost_ratio"]))
        if abs(rs["goal_rate"] - search["goal_rate"]) > 1e-9:
            fail("%s: search goal rate %.6f (eval) != %.6f (learner)" % (
                key, rs["goal_rate"], search["goal_rate"]))
        for name in ("search (fleet)", "marl-sa deployed"):
            if ref["policies"].get(name, {}).get("goal_rate") is None:
                fail("%s: no %s reference row" % (key, name))
    with open(os.path.join(work, "RESULTS.md")) as f:
        text = f.read()
    for needle in ("| near-grid9 | 3 | 1 | search |", "| near-grid9 | 4 | 2 | round 1 copy |",
                   "Targets (3 drones, greedy networks)", "With the decision-time rollout",
                   "Targets (3 drones, with the rollout of depth 1)",
                   "References per map and drone count",
                   "| near-grid9 | 4 | 20 (20) |"):
        if needle not in text:
            fail("RESULTS.md lacks '%s':\n%s" % (needle, text))
    if "Targets (4 drones" in text:
        fail("RESULTS.md has a targets table for 4 drones (the targets are for 3)")
    for png in ("fig5_goal_rate.png", "fig6_team_cost_4d.png", "curves_near-grid9_4d.png"):
        if not os.path.exists(os.path.join(work, png)):
            fail("no " + png)
    # --plot-only re-reads the runs, the bounds, the rollouts and the references: same tables, no new runs
    # (the learner is given from a folder without skylane-eval, so any bound or reference run
    # would fail).
    os.rename(os.path.join(work, "RESULTS.md"), os.path.join(work, "RESULTS.first.md"))
    alone = os.path.join(work, "learner-alone")
    os.makedirs(alone)
    shutil.copy(os.path.join(bin_dir, "skylane-learner"), alone)
    cmd[cmd.index("--learner") + 1] = os.path.join(alone, "skylane-learner")
    r = subprocess.run(cmd + ["--plot-only"], capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        fail("--plot-only failed:\n" + r.stdout[-2000:] + r.stderr[-2000:])
    with open(os.path.join(work, "RESULTS.md")) as f:
        again = f.read()
    strip = lambda t: [l for l in t.splitlines()
                       if "drones, 2 rounds" not in l and "Command:" not in l]
    if strip(again) != strip(text):
        fail("--plot-only tables differ from the first run's")
    print("ok: bounds, rollouts, references and tables for 3 and 4 drones")


if __name__ == "__main__":
    main()
