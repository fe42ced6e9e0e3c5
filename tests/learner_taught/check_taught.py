#!/usr/bin/python3
"""skylane-learner taught by the best response in every round (--teacher-every-round), with
DAgger and --shield-lookahead-auto, on near-grid9: the teacher's counts in summary.json add up,
the shield's H is the map's longest edge + 2, two runs with the same seed write the same weights,
--taught equals its flags spelled out, and the teacher's flags are refused without --teacher.
Also --plan-depth (the decision-time rollout of the frozen copies and the evaluation): it is
written into the weights, and round 1 (trained the same way, drone 0 among search drones, an
exact simulation) flies no costlier with it than without. Standard library only."""
import json
import os
import shutil
import subprocess
import sys

LEARNER, WORK = sys.argv[1], sys.argv[2]
ARGS = ["--local", "--map", "near-grid9", "--drones", "3", "--rounds", "2",
        "--episodes-per-round", "200", "--seed", "4", "--checkpoint-every", "0",
        "--eval-episodes", "50", "--no-optimal", "--hidden", "32", "--mask", "neighbors",
        "--learn-starts", "50",
        "--teacher", "best-response", "--teacher-episodes", "120", "--teacher-every-round",
        "--dagger", "--dagger-beta", "0.5", "--shield-lookahead-auto"]
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def run(out, args=ARGS):
    return subprocess.run([LEARNER, *args, "--out", out], capture_output=True, text=True,
                          timeout=300)


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
a, b = os.path.join(WORK, "a"), os.path.join(WORK, "b")
ra = run(a)
check(ra.returncode == 0,
      "the taught run exits 0" + ("" if ra.returncode == 0 else " (%d: %s)" % (
          ra.returncode, ra.stderr[-500:])))
if ra.returncode == 0:
    # near-grid9's longest edge is 6 steps.
    check("lookahead shield: H = 8 (longest edge 6 steps + 2)" in ra.stderr,
          "the automatic shield is H = longest edge + 2")
    with open(os.path.join(a, "summary.json")) as f:
        m = json.load(f)["methods"]["marl-sa"]
    t = m["teacher"]
    d = t["dagger"]
    check(t["every_round"] is True, "summary says the teacher taught every round")
    # 120 teacher episodes in each of the 2 rounds: flown by the teacher, by the learner under
    # its labels (DAgger), or unsolved (the learner flew them untaught).
    check(t["episodes"] + d["episodes"] + t["unsolved"] == 240,
          "teacher + DAgger + unsolved episodes = 2 x 120 (%d + %d + %d)"
          % (t["episodes"], d["episodes"], t["unsolved"]))
    check(t["episodes"] > 60 and d["episodes"] > 60,
          "beta 0.5 splits the episodes between teacher and learner (%d / %d)"
          % (t["episodes"], d["episodes"]))
    check(0 < d["disagreements"] <= d["labels"] <= t["demonstrations"],
          "0 < disagreements <= labels <= demonstrations (%d, %d, %d)"
          % (d["disagreements"], d["labels"], t["demonstrations"]))
    check(d["resolves"] - d["resolves_unsolved"] <= d["disagreements"],
          "each successful re-solve follows a disagreement")
    check(len(m["rounds"]) == 2, "both rounds evaluated")
    rb = run(b)
    same = rb.returncode == 0 and all(
        open(os.path.join(a, n), "rb").read() == open(os.path.join(b, n), "rb").read()
        for n in ("marl-sa.weights", "marl-sa.csv"))
    check(same, "the same seed gives the same weights and CSV")
    # --taught is the taught learner's flags in one: the same weights as spelling them out.
    common = ["--local", "--map", "near-grid9", "--rounds", "2", "--episodes-per-round", "150",
              "--seed", "2", "--eval-episodes", "20", "--no-optimal", "--checkpoint-every", "0",
              "--learn-starts", "50"]
    spelled = ["--teacher", "best-response", "--teacher-episodes", "150",
               "--teacher-every-round", "--demo-capacity", "200000", "--demo-weight", "10",
               "--mask", "neighbors", "--hidden", "128", "128", "--shield-lookahead-auto"]
    c, e = os.path.join(WORK, "preset"), os.path.join(WORK, "spelled")
    rc, re_ = run(c, common + ["--taught"]), run(e, common + spelled)
    check(rc.returncode == 0 and re_.returncode == 0 and
          open(os.path.join(c, "marl-sa.weights"), "rb").read() ==
          open(os.path.join(e, "marl-sa.weights"), "rb").read(),
          "--taught trains the same network as its flags spelled out")
    check(subprocess.run([LEARNER, "--local", "--taught", "--paper"], capture_output=True,
                         timeout=60).returncode != 0, "--taught with --paper is refused")
# --plan-depth: round 1 trains without planning (its other drones are the search module), so
# both runs have the same round-1 network; flown with the rollout it costs no more.
plan_args = ["--local", "--map", "near-grid9", "--drones", "3", "--rounds", "2",
             "--episodes-per-round", "150", "--seed", "5", "--checkpoint-every", "0",
             "--eval-episodes", "60", "--no-optimal", "--hidden", "32", "--mask", "neighbors",
             "--learn-starts", "50"]
g, p = os.path.join(WORK, "greedy"), os.path.join(WORK, "plan")
rg, rp = run(g, plan_args), run(p, plan_args + ["--plan-depth", "1"])
check(rg.returncode == 0 and rp.returncode == 0, "runs with and without --plan-depth exit 0")
if rg.returncode == 0 and rp.returncode == 0:
    check(b'"plan_depth":1' in open(os.path.join(p, "marl-sa.weights"), "rb").read(),
          "--plan-depth 1 is written into the weights' metadata")
    with open(os.path.join(g, "summary.json")) as f:
        r1g = json.load(f)["methods"]["marl-sa"]["rounds"][0]
    with open(os.path.join(p, "summary.json")) as f:
        r1p = json.load(f)["methods"]["marl-sa"]["rounds"][0]
    check(r1p["goal_rate"] >= r1g["goal_rate"] and
          r1p["mean_team_cost"] <= r1g["mean_team_cost"] + 1e-9,
          "round 1 with the rollout: goal %.4f >= %.4f, cost %.3f <= %.3f" % (
              r1p["goal_rate"], r1g["goal_rate"], r1p["mean_team_cost"], r1g["mean_team_cost"]))
# An evaluation seed equal to the training seed evaluates on training tasks: said, not silent.
r = subprocess.run([LEARNER, "--local", "--rounds", "1", "--episodes-per-round", "10",
                    "--eval-episodes", "5", "--seed", "3", "--eval-seed", "3", "--no-optimal",
                    "--out", os.path.join(WORK, "same-seed")], capture_output=True, text=True,
                   timeout=60)
check(r.returncode == 0 and "the evaluation tasks are the first 5 training tasks" in r.stderr,
      "--eval-seed equal to --seed is warned about")
for flag in ("--dagger", "--teacher-every-round"):
    r = subprocess.run([LEARNER, "--local", flag, "--out", os.path.join(WORK, "bad")],
                       capture_output=True, text=True, timeout=60)
    check(r.returncode != 0 and flag + " needs --teacher best-response" in r.stderr + r.stdout,
          flag + " without --teacher is refused with a message")
if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("all taught-learner checks passed")
