#!/usr/bin/python3
"""The empirical (rollout) bound of tools/experiment/run_experiment.py (--bound-kind) on
near-grid9 with 3 drones, a fixed seed and a tiny budget (MARL-SA, 2 rounds x 40 episodes, 30
evaluation tasks); a few seconds. Checks:

* --bound-kind rollout or auto without --bounds is refused (naming --bounds) before anything runs;
* --bound-kind rollout (with --resume after an exact run on the same tasks) writes each round's
  bound_roundK.json as kind "rollout" (depth, flags, seconds, the exact record kept beside it),
  and --resume again keeps it as it is; without --resume (the run made again) round 1's exact
  bound, from --bound-cache, is still kept beside it (round 2's went with the old run folder);
  its cost ratio is a real number at a goal rate of 1 and never below the exact bound of the
  same round on the same tasks (the best response is optimal for drone 0: rollout >= exact,
  tolerance 1e-9; task by task too, by tools/experiment/bound_per_task.py), and it is what
  skylane-eval says for drone 0 flown with the rollout (--plan-depth 2 --plan-search-base)
  against the round's frozen others;
* RESULTS.md marks it (≈x (rollout)) with its legend, and --plot-only --bound-kind exact shows
  the kept exact bound, never the rollout one (and runs nothing: skylane-eval is not there);
* --bound-kind auto with a tiny --bound-timeout: the exact bound times out, the rollout bound
  stands in for it (the same figure), the timeout is recorded beside it, --bound-cache gets no
  rollout entry, and --plot-only rebuilds the same tables; auto on a run whose exact bound
  finished keeps the exact one; auto --resume after a rollout-only run keeps its rollout bound
  and records the exact attempt (timed out) beside it.

usage: check_rollout_bound.py SOURCE_DIR BIN_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def run(cmd, what):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if r.returncode != 0:
        fail("%s failed:\n%s%s" % (what, r.stdout[-2000:], r.stderr[-2000:]))
    return r.stdout


def read(path):
    with open(path) as f:
        return json.load(f) if path.endswith(".json") else f.read()


def main():
    src, bin_dir, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    alone = os.path.join(work, "learner-alone")  # a learner without skylane-eval beside it
    os.makedirs(alone)
    shutil.copy(os.path.join(bin_dir, "skylane-learner"), alone)

    def experiment(out, *flags, learner=os.path.join(bin_dir, "skylane-learner")):
        return ["/usr/bin/python3", os.path.join(src, "tools/experiment/run_experiment.py"),
                "--learner", learner, "--maps", "near-grid9", "--methods", "marl-sa",
                "--drones", "3", "--repeats", "1", "--rounds", "2", "--episodes-per-round", "40",
                "--eval-episodes", "30", "--bounds", "--out", out, "--jobs", "2"] + list(flags)

    base = os.path.join(work, "exact")
    marl = os.path.join(base, "runs/near-grid9/3d/seed1/marl-sa")
    run(experiment(base), "the exact run")
    exact = [read(os.path.join(marl, "bound_round%d.json" % k)) for k in (1, 2)]
    for k, e in enumerate(exact, start=1):
        if "kind" in e["params"] or "kind" in e["bound"] or e["bound"]["cost_ratio"] is None:
            fail("round %d: the exact run's bound is not a plain exact bound: %s" % (k, e))
        # How many of its tasks the optimum was proven on (the cost ratio's denominator).
        solved = e["bound"].get("optimal_solved")
        if not isinstance(solved, int) or not 0 < solved <= 30:
            fail("round %d: the exact bound does not record optimal_solved in 1..30: %s" % (k, e))

    # --bound-kind rollout|auto without --bounds: refused, naming --bounds, nothing run.
    for kind in ("rollout", "auto"):
        cmd = [a for a in experiment(os.path.join(work, "no-bounds"), "--bound-kind", kind)
               if a != "--bounds"]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        if r.returncode == 0 or "--bound-kind %s needs --bounds" % kind not in r.stderr or \
                os.path.exists(os.path.join(work, "no-bounds")):
            fail("--bound-kind %s without --bounds was not refused (exit %d):\n%s%s" % (
                kind, r.returncode, r.stdout[-1000:], r.stderr[-1000:]))

    # The rollout bound on the same tasks, the exact bound kept.
    run(experiment(base, "--resume", "--bound-kind", "rollout"), "--bound-kind rollout")
    summary = read(os.path.join(marl, "summary.json"))
    results = read(os.path.join(base, "results.json"))["near-grid9:3d"]["methods"]["marl-sa"]
    text = read(os.path.join(base, "RESULTS.md"))
    rollout = []
    for k in (1, 2):
        data = read(os.path.join(marl, "bound_round%d.json" % k))
        b = data["bound"]
        if data["params"].get("kind") != "rollout" or b.get("kind") != "rollout":
            fail("round %d: bound_round%d.json is not kind rollout: %s" % (k, k, data))
        if b.get("depth") != 2 or "--plan-search-base" not in b.get("flags", []) or \
                not isinstance(b.get("seconds"), float):
            fail("round %d: the rollout bound lacks its depth 2, flags or seconds: %s" % (k, b))
        if b.get("exact") != exact[k - 1]:
            fail("round %d: the rollout bound does not keep the exact record beside it: %s" % (
                k, b.get("exact")))
        ratio, bound = b["cost_ratio"], exact[k - 1]["bound"]["cost_ratio"]
        if not isinstance(ratio, float) or not 1.0 <= ratio < 2.0 or b["goal_rate"] != 1.0:
            fail("round %d: rollout bound %s at goal rate %s is not a cost ratio" % (
                k, ratio, b["goal_rate"]))
        if ratio < bound - 1e-9:
            fail("round %d: rollout bound %.9f below the exact best response %.9f" % (
                k, ratio, bound))
        # The same figure from skylane-eval: drone 0 on round k's network with the rollout
        # among round k's others (round 1 the search module, round 2 round 1's copy).
        others = ["--dqn-among-search"] if k == 1 else [
            "--others-weights", os.path.join(marl, "marl-sa.round1.weights")]
        line = run([os.path.join(bin_dir, "skylane-eval"), "--map", "near-grid9", "--policy",
                    "dqn", "--weights", os.path.join(marl, "marl-sa.round%d.weights" % k),
                    "--plan-depth", "2", "--plan-search-base", "--drones", "3", "--episodes",
                    "30", "--seed", str(summary["eval_seed"]), "--compare-optimal", "--json",
                    "--quiet"] + others, "skylane-eval").strip().splitlines()[-1]
        direct = json.loads(line)["cost_ratio"]
        if abs(direct - ratio) > 1e-12:
            fail("round %d: rollout bound %.9f, skylane-eval says %.9f" % (k, ratio, direct))
        # Task by task (tools/experiment/bound_per_task.py): never below the best response.
        per = {}
        for name, flags in (("exact", ["--policy", "best-response"] + (
                ["--others", "search", "--search-rule", summary["search_rule"]] if k == 1 else
                ["--others", "dqn", "--weights", os.path.join(marl, "marl-sa.round1.weights")])),
                            ("rollout", ["--policy", "dqn", "--weights",
                                         os.path.join(marl, "marl-sa.round%d.weights" % k),
                                         "--plan-depth", "2", "--plan-search-base"] + others)):
            per[name] = os.path.join(work, "round%d_%s.jsonl" % (k, name))
            run([os.path.join(bin_dir, "skylane-eval"), "--map", "near-grid9", "--drones", "3",
                 "--episodes", "30", "--seed", str(summary["eval_seed"]), "--quiet",
                 "--per-episode", per[name]] + flags, "skylane-eval --per-episode " + name)
        line = run(["/usr/bin/python3", os.path.join(src, "tools/experiment/bound_per_task.py"),
                    per["exact"], per["rollout"]], "bound_per_task.py")
        if "both 30;" not in line or " below on 0;" not in line:
            fail("round %d: per task: %s" % (k, line))
        rd = results["rounds"][k - 1]
        if rd.get("bound_rollout") != ratio or rd.get("bound") != bound:
            fail("round %d: results.json bound %s / rollout %s, expected %s / %s" % (
                k, rd.get("bound"), rd.get("bound_rollout"), bound, ratio))
        cell = "≈%.3f (rollout)" % ratio
        if cell not in text:
            fail("RESULTS.md lacks '%s':\n%s" % (cell, text))
        rollout.append(ratio)
    for needle in ("≈x (rollout): an empirical bound", "upper bound on the best response",
                   "not a lower bound"):
        if needle not in text:
            fail("RESULTS.md lacks the legend '%s'" % needle)
    # --resume --bound-kind rollout: the kept rollout bounds, not computed again, exact beside.
    kept = [read(os.path.join(marl, "bound_round%d.json" % k)) for k in (1, 2)]
    run(experiment(base, "--resume", "--bound-kind", "rollout"), "--resume --bound-kind rollout")
    for k in (1, 2):
        if read(os.path.join(marl, "bound_round%d.json" % k)) != kept[k - 1]:
            fail("round %d: --resume --bound-kind rollout changed the kept bound" % k)

    # --plot-only --bound-kind exact: the exact bounds, no rollout cell, nothing run.
    run(experiment(base, "--plot-only", learner=os.path.join(alone, "skylane-learner")),
        "--plot-only --bound-kind exact")
    text = read(os.path.join(base, "RESULTS.md"))
    if "≈" in text or "(rollout)" in text:
        fail("--bound-kind exact shows a rollout bound:\n" + text)
    rd = read(os.path.join(base, "results.json"))["near-grid9:3d"]["methods"]["marl-sa"]
    if [r["bound"] for r in rd["rounds"]] != [e["bound"]["cost_ratio"] for e in exact]:
        fail("--plot-only --bound-kind exact: bounds %s, expected the exact %s" % (
            [r["bound"] for r in rd["rounds"]], [e["bound"]["cost_ratio"] for e in exact]))
    # auto where the exact bound finished: the exact one, not the kept rollout one.
    run(experiment(base, "--plot-only", "--bound-kind", "auto",
                   learner=os.path.join(alone, "skylane-learner")), "--plot-only auto (exact)")
    if "≈" in read(os.path.join(base, "RESULTS.md")):
        fail("--bound-kind auto shows a rollout bound where the exact bound finished")
    # --bound-kind rollout without --resume (round 1 only, to save time): the learner makes the
    # run folder again (the same seeds), so round 2's bound file, exact bound against the previous
    # run's round-1 network, is gone; round 1's exact bound, from --bound-cache (the same tasks),
    # is kept beside the new rollout bound.
    run(experiment(base, "--bound-kind", "rollout", "--bound-rounds", "1"),
        "--bound-kind rollout without --resume")
    b = read(os.path.join(marl, "bound_round1.json"))["bound"]
    if b.get("kind") != "rollout" or b["cost_ratio"] != rollout[0] or b.get("exact") != exact[0]:
        fail("--bound-kind rollout without --resume: %s (exact beside: %s, expected %s)" % (
            b, b.get("exact"), exact[0]))
    if os.path.exists(os.path.join(marl, "bound_round2.json")):
        fail("without --resume the run folder was not made again (bound_round2.json is there)")

    # auto with a timeout the best response cannot meet: the rollout bound in its place.
    auto = os.path.join(work, "auto")
    run(experiment(auto, "--bound-kind", "auto", "--bound-timeout", "0.0001"), "auto")
    marl = os.path.join(auto, "runs/near-grid9/3d/seed1/marl-sa")
    for k in (1, 2):
        b = read(os.path.join(marl, "bound_round%d.json" % k))["bound"]
        if b.get("kind") != "rollout" or b["cost_ratio"] != rollout[k - 1]:
            fail("auto round %d: %s, expected the rollout bound %s" % (k, b, rollout[k - 1]))
        if (b.get("exact") or {}).get("bound", {}).get("timeout") != 0.0001:
            fail("auto round %d: the exact bound's timeout is not kept: %s" % (k, b.get("exact")))
    cache = os.path.join(auto, "bounds")
    if os.path.isdir(cache) and os.listdir(cache):
        fail("auto: --bound-cache holds %s (a rollout bound or a timeout)" % os.listdir(cache))
    text = read(os.path.join(auto, "RESULTS.md"))
    if "≈%.3f (rollout)" % rollout[0] not in text or "1 timed out" not in text:
        fail("auto: RESULTS.md does not show the rollout bound and the timeout:\n" + text)
    os.rename(os.path.join(auto, "RESULTS.md"), os.path.join(auto, "RESULTS.first.md"))
    run(experiment(auto, "--plot-only", "--bound-kind", "auto", "--bound-timeout", "0.0001",
                   learner=os.path.join(alone, "skylane-learner")), "--plot-only auto")
    strip = lambda t: [l for l in t.splitlines()
                       if "drones, 2 rounds" not in l and "Command:" not in l]
    if strip(read(os.path.join(auto, "RESULTS.md"))) != strip(text):
        fail("auto: --plot-only tables differ from the run's")
    # A rollout bound first (no exact attempt), then auto --resume: the exact attempt times out
    # and is kept beside the kept rollout bound, which stays (and is not computed again).
    later = os.path.join(work, "rollout-then-auto")
    run(experiment(later, "--bound-kind", "rollout"), "rollout (fresh)")
    marl = os.path.join(later, "runs/near-grid9/3d/seed1/marl-sa")
    first = read(os.path.join(marl, "bound_round1.json"))["bound"]
    if first.get("kind") != "rollout" or first.get("exact") is not None:
        fail("a fresh --bound-kind rollout bound: %s" % first)
    run(experiment(later, "--resume", "--bound-kind", "auto", "--bound-timeout", "0.0001"),
        "auto --resume after rollout")
    for k in (1, 2):
        b = read(os.path.join(marl, "bound_round%d.json" % k))["bound"]
        if b.get("kind") != "rollout" or b["cost_ratio"] != rollout[k - 1] or \
                (b.get("exact") or {}).get("bound", {}).get("timeout") != 0.0001:
            fail("auto --resume after rollout, round %d: %s" % (k, b))
        if k == 1 and b["seconds"] != first["seconds"]:
            fail("auto --resume computed the kept rollout bound again")
    text = read(os.path.join(later, "RESULTS.md"))
    if "≈%.3f (rollout)" % rollout[0] not in text or "1 timed out" not in text:
        fail("auto --resume after rollout: RESULTS.md:\n" + text)
    print("ok: rollout bounds %s >= exact %s, marked, kept apart from the exact ones" % (
        ["%.4f" % x for x in rollout], ["%.4f" % e["bound"]["cost_ratio"] for e in exact]))


if __name__ == "__main__":
    main()
