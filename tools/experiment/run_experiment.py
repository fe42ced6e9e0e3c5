#!/usr/bin/python3
"""The paper's experiment (§5) as one command: four maps, 3 drones, 3 rounds, every method,
3 repeats; learning curves as PNG (goal rate and team cost against episodes, moving average, one
line per method, one figure per map: the paper's Figs. 5 and 6) and a markdown results table with
the optimal reference.

Uses /usr/bin/python3 (Debian's, which has python3-matplotlib), not the python3 first on PATH.

  /usr/bin/python3 tools/experiment/run_experiment.py --quick            # minutes on 2 cores
  /usr/bin/python3 tools/experiment/run_experiment.py --episodes-per-round 30000   # the paper's

Everything else is passed to skylane-learner after `--`, e.g. `-- --input-skip 3`.
`--setting tiny` is every stage on two maps in seconds (the tests); `--quick` is `--setting quick`.

Every learner run, bound, rollout and reference is one task (one process of the built
binaries, with its own seed): --jobs of them at a time on this machine, or with
`--scheduler tcp://HOST:8786` each a task of that Dask cluster (retried when it fails or its
worker is lost; the same seeds give the same results); tools/experiment/executor.py,
docs/SCALE_OUT.md.

`--bounds` adds, per MARL-SA run and round, the round's exact bound: the best response of drone 0
against that round's other drones (round 1: the search module; round k: the frozen network of
round k - 1), from `skylane-eval --policy best-response --others search|dqn` on the same
evaluation tasks; the round table then shows each round's learner (drone 0 among that round's
other drones) next to its bound. Each bound is one skylane-eval process on every evaluation
task of the run (fewer with --bound-episodes; --eval-episodes-for MAP=N gives a map fewer tasks,
which keeps the learner and its bound on the same tasks where the bound is slow), kept in the
run's folder as it finishes; all round-1 bounds run first, the cheap maps first.

Where the best response is too slow (many drones: it does not finish within --bound-timeout),
`--bound-kind auto` adds an empirical bound in its place, and `--bound-kind rollout` computes only
that one: drone 0 flies the round's network with the decision-time rollout (`skylane-eval
--policy dqn --plan-depth D --plan-search-base`, D = --bound-rollout-depth, 2 by default) against
the round's frozen other drones (round 1: the search module, --dqn-among-search; round k: round
k - 1's network, --others-weights) on the bound's tasks. It is an achieved cost, so an upper bound
on the best response (the exact bound is at most it), not a lower bound on what a learner can
reach. It is kept in bound_roundK.json as `"kind": "rollout"` (depth, flags, seconds, and the
exact attempt it stands in for, or with --bound-kind rollout the exact bound already known: the
run's file's with --resume, round 1's from --bound-cache also without it; neither kind overwrites
the other), never in --bound-cache, and the tables show it as
`≈1.234 (rollout)` with a legend line; the targets are judged against exact bounds only.
--bound-kind exact (the default) is what it was before; rollout and auto are refused without
--bounds.

`--rollout-depth D` adds, per MARL-SA run, each round's network and the deployed team flown with
the decision-time rollout (`skylane-eval --policy dqn --plan-depth D`): drone 0 tries each valid
action in a copy of the world, the network greedy after it, and flies the cheapest for the team.
Round 1 flies among search drones (`--dqn-among-search`, simulated exactly), round k among round
k - 1's frozen copy (`--others-weights`, simulated with a second instance of it), the deployed team
with every drone rolling out (the others simulated as the network without rollout). Each is kept in
the run's folder (rollout_roundK_dD.json, rollout_deployed_dD.json); the tables show them next to
the greedy figures and the targets are judged for both.

`--drones 5 10 15` runs every size; `--references` adds, per task of each size, the reference
cost (the CBS optimum where it proves it within --solver-time-ms, else the best proven lower
bound), the search module with the fleet rule and MARL-SA's deployed network, each as its cost
over the reference. `--resume` keeps what finished (runs, bounds, references); `--plot-only`
re-makes the tables and figures from it.
"""
import argparse
import csv
import json
import os
import sys
import time

from executor import PART, Executor, Task

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MAPS = ["near-grid9", "aoba18", "near-grid20", "aoba43"]
METHODS = ["search", "marl-sa", "independent", "shared"]
# The budgets of --setting (each flag given explicitly wins). tiny: two maps, 2 repeats, 2 rounds,
# every method: every stage of the experiment in seconds, for the tests.
SETTINGS = {
    "paper": {"maps": MAPS, "repeats": 3, "rounds": 3, "episodes_per_round": 30000,
              "eval_episodes": 1000},
    "quick": {"maps": MAPS, "repeats": 3, "rounds": 3, "episodes_per_round": 300,
              "eval_episodes": 200},
    "tiny": {"maps": ["near-grid9", "aoba18"], "repeats": 2, "rounds": 2,
             "episodes_per_round": 150, "eval_episodes": 50},
}
COLORS = {"search": "tab:gray", "marl-sa": "tab:red", "independent": "tab:blue",
          "shared": "tab:green"}


def find_learner(explicit):
    if explicit:
        return explicit
    for d in ["build", "build-learn", "build-release"]:
        p = os.path.join(ROOT, d, "bin", "skylane-learner")
        if os.path.exists(p):
            return p
    sys.exit("skylane-learner not found: build it or pass --learner PATH")


def run_dir(args, map_name, drones, seed, method):
    return os.path.join(args.out, "runs", map_name, "%dd" % drones, "seed%d" % seed, method)


def eval_episodes(args, map_name, drones):
    """Evaluation tasks of one (map, drone count): --eval-episodes unless --eval-episodes-for
    names the map (MAP=N) or the map and drone count (MAP:DRONES=N, which wins)."""
    n = args.eval_episodes
    for key in (map_name, "%s:%d" % (map_name, drones)):
        if key in args.eval_for:
            n = args.eval_for[key]
    return n


def parse_eval_for(items):
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not value.isdigit() or int(value) <= 0:
            sys.exit("--eval-episodes-for: expected MAP=N or MAP:DRONES=N with N > 0, got '%s'"
                     % item)
        out[key] = int(value)
    return out


def learner_task(args, learner, map_name, drones, seed, method, extra):
    """One learner process per (map, drones, repeat, method), so that 2 jobs keep 2 cores busy (or
    a cluster's workers): its Task, or with --resume a finished run's summary, kept as it is."""
    out = run_dir(args, map_name, drones, seed, method)
    summary = os.path.join(out, "summary.json")
    if args.resume and os.path.exists(summary):
        return read_json(summary)
    cmd = [learner, "--local", "--map", map_name, "--drones", str(drones),
           "--rounds", str(args.rounds), "--episodes-per-round", str(args.episodes_per_round),
           "--seed", str(seed), "--method", method, "--out", PART,
           "--eval-episodes", str(eval_episodes(args, map_name, drones)),
           "--checkpoint-every", "0"] + extra + (["--resume"] if args.resume else [])

    def finish(res):
        print("  %-12s %2d drones seed %d %-12s done in %.0fs" % (
            map_name, drones, seed, method, res["seconds"]), flush=True)
        return read_json(summary)
    return Task("learner-%s-%dd-seed%d-%s" % (map_name, drones, seed, method), cmd, finish,
                stage=out, resume=args.resume, log=os.path.join(PART, "learner.log"))


def read_json(path):
    with open(path) as f:
        return json.load(f)


def find_eval(learner):
    p = os.path.join(os.path.dirname(learner), "skylane-eval")
    if not os.path.exists(p):
        sys.exit("skylane-eval not found next to %s" % learner)
    return p


def eval_json(res):
    """The JSON summary line of one skylane-eval run's result (run_process), or None when it ran
    out of its time (--bound-timeout)."""
    if res["timed_out"]:
        return None
    return json.loads(res["stdout"].strip().splitlines()[-1])


def search_rule(summary):
    """The search rule the run's other drones flew in round 1 (summaries written before the
    learner recorded it: the improved rule, then the default)."""
    return summary.get("search_rule", "improved")


def bound_params(args, map_name, drones, summary):
    return {"map": map_name, "drones": drones, "eval_seed": summary["eval_seed"],
            "episodes": min(args.bound_episodes, eval_episodes(args, map_name, drones)),
            "states": args.bound_states, "search_rule": search_rule(summary)}


def load_cached(paths, params, key):
    """data[key] of the first of these JSON files whose "params" equal `params`, else None."""
    for p in paths:
        if os.path.exists(p):
            with open(p) as f:
                data = json.load(f)
            if data.get("params") == params:
                return data[key]
    return None


def save_cached(path, params, key, value):
    """Writes {"params": params, key: value} to path atomically."""
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path + ".tmp", "w") as f:
        json.dump({"params": params, key: value}, f, indent=1)
    os.replace(path + ".tmp", path)


def kept_exact(path, params):
    """The exact bound kept in a run's bound_roundK.json for these params: the file's own bound
    when its params are the exact bound's, or the exact attempt a rollout bound keeps beside it
    ("exact", see rollout_bound_task); None when neither matches."""
    if not os.path.exists(path):
        return None
    data = read_json(path)
    if data.get("params") == params and data["bound"].get("kind", "exact") == "exact":
        return data["bound"]
    exact = data["bound"].get("exact") if data["bound"].get("kind") == "rollout" else None
    if exact and exact.get("params") == params:
        return exact["bound"]
    return None


def bound_cache_path(args, map_name, drones, summary, params):
    """Where --bound-cache keeps a round-1 exact bound (it depends on the tasks only)."""
    return os.path.join(args.bound_cache, "round1_%s_%dd_seed%d_%d_%d_%s.json" % (
        map_name, drones, summary["eval_seed"], params["episodes"], params["states"],
        params["search_rule"]))


def known_exact(args, map_name, drones, seed, summary, k):
    """The exact bound already known for round k of one MARL-SA run, without computing it (what
    --bound-kind rollout keeps beside its rollout bound, as bound_task keeps a rollout bound beside
    an exact one): the run's bound_roundK.json (its own exact bound, or the one kept beside a
    rollout bound; with --resume the run folder is the one it was computed for), else in round 1
    the --bound-cache entry for the same tasks. Without --resume the learner makes the run folder
    again, so a round k >= 2 exact bound of the previous run (computed against its round k - 1
    network) is not there any more, and rightly not kept. None when none is known."""
    params = bound_params(args, map_name, drones, summary)
    exact = kept_exact(os.path.join(run_dir(args, map_name, drones, seed, "marl-sa"),
                                    "bound_round%d.json" % k), params)
    if exact is None and k == 1:
        exact = load_cached([bound_cache_path(args, map_name, drones, summary, params)], params,
                            "bound")
    return exact


def bound_task(args, learner, map_name, drones, seed, summary, k):
    """Round k's bound of one MARL-SA run: the best response of drone 0 on the run's evaluation
    tasks (skylane-eval best-response) against round k's other drones (round 1: the search module;
    round k: round k - 1's frozen network). Kept in the run's bound_roundK.json (re-used by
    --resume and --plot-only; --plot-only never computes one); the round-1 bound depends on the
    tasks only, so it is also kept in --bound-cache, where another setting's run on the same tasks
    finds it. Its Task, or the kept bound (None when it is not there: --plot-only)."""
    out = run_dir(args, map_name, drones, seed, "marl-sa")
    params = bound_params(args, map_name, drones, summary)
    path = os.path.join(out, "bound_round%d.json" % k)
    cache = bound_cache_path(args, map_name, drones, summary, params)
    cached = kept_exact(path, params) if args.plot_only or args.resume else None
    if cached is None and k == 1:
        cached = load_cached([cache], params, "bound")
    if cached is not None or args.plot_only:
        return cached
    cmd = [find_eval(learner), "--map", map_name, "--policy", "best-response",
           "--drones", str(drones), "--episodes", str(params["episodes"]),
           "--seed", str(summary["eval_seed"]), "--compare-optimal", "--json", "--quiet",
           "--best-response-states", str(args.bound_states),
           "--solver-time-ms", str(args.solver_time_ms)]
    if k == 1:
        cmd += ["--others", "search", "--search-rule", params["search_rule"]]
    else:
        cmd += ["--others", "dqn", "--weights",
                os.path.join(out, "marl-sa.round%d.weights" % (k - 1))]

    def finish(res):
        b = eval_json(res)
        if b is None:
            bound = {"cost_ratio": None, "episodes": params["episodes"],
                     "timeout": args.bound_timeout}
        else:
            bound = {"cost_ratio": b.get("cost_ratio"), "goal_rate": b.get("goal_rate"),
                     "episodes": params["episodes"], "limit_hit": b.get("best_response_limit_hit"),
                     "unsolvable": b.get("best_response_unsolvable"),
                     "optimal_solved": b.get("optimal_solved"), "seconds": res["seconds"]}
        for p in [path] + ([cache] if k == 1 and b is not None else []):
            kept = read_json(p) if p == path and os.path.exists(p) else None
            if kept is not None and kept["bound"].get("kind") == "rollout":
                # The run's file holds a rollout bound (--bound-kind rollout, then auto or
                # exact): this exact attempt goes beside it, so that neither is lost.
                kept["bound"]["exact"] = {"params": params, "bound": bound}
                save_cached(p, kept["params"], "bound", kept["bound"])
            else:
                save_cached(p, params, "bound", bound)
        print("  %-12s %2d drones seed %d round %d bound %s (%.0fs)" % (
            map_name, drones, seed, k, bound["cost_ratio"], res["seconds"]), flush=True)
        return bound
    return Task("bound-%s-%dd-seed%d-round%d" % (map_name, drones, seed, k), cmd, finish,
                timeout=args.bound_timeout)


def rollout_bound_params(args, map_name, drones, summary, k):
    """What a rollout bound depends on (never equal to an exact bound's params: "kind")."""
    return {"kind": "rollout", "map": map_name, "drones": drones,
            "eval_seed": summary["eval_seed"],
            "episodes": min(args.bound_episodes, eval_episodes(args, map_name, drones)),
            "search_rule": search_rule(summary), "round": k, "depth": args.bound_rollout_depth,
            "plan_search_base": True}


def rollout_bound_task(args, learner, map_name, drones, seed, summary, k, exact):
    """Round k's empirical bound of one MARL-SA run, where the exact one is not there (it timed
    out, or --bound-kind rollout): drone 0 flies round k's network with the decision-time rollout
    (--bound-rollout-depth, --plan-search-base) against round k's other drones (round 1: the search
    module, --dqn-among-search; round k: round k - 1's frozen network, --others-weights, which the
    rollout simulates exactly) on the bound's tasks. An achieved cost, so an upper bound on the
    best response (the exact bound is never above it where both finish the same tasks), not a
    lower bound. Kept in the run's bound_roundK.json as kind "rollout", with the exact attempt
    (`exact`: its params and record, e.g. the timeout) beside it so that neither is lost; never
    in --bound-cache (it depends on the run's network, not only on the tasks). Its Task, or the
    kept bound (None when it is not there: --plot-only)."""
    out = run_dir(args, map_name, drones, seed, "marl-sa")
    params = rollout_bound_params(args, map_name, drones, summary, k)
    path = os.path.join(out, "bound_round%d.json" % k)
    exact_params = bound_params(args, map_name, drones, summary)
    kept_beside = None if exact is None else {"params": exact_params, "bound": exact}
    if args.plot_only or args.resume:
        cached = load_cached([path], params, "bound")
        if cached is not None and cached.get("kind") == "rollout":
            if (kept_beside is not None and cached.get("exact") != kept_beside
                    and not args.plot_only):
                # An exact attempt made in this pass (auto, --resume) that did not finish: kept
                # beside the kept rollout bound, which the file goes on holding.
                cached["exact"] = kept_beside
                save_cached(path, params, "bound", cached)
            return cached
    if args.plot_only:
        return None
    d = args.bound_rollout_depth
    flags = ["--plan-depth", str(d), "--plan-search-base"]
    if k == 1:
        flags += ["--dqn-among-search"]
    else:
        flags += ["--others-weights", os.path.join(out, "marl-sa.round%d.weights" % (k - 1))]
    cmd = [find_eval(learner), "--map", map_name, "--policy", "dqn", "--weights",
           os.path.join(out, "marl-sa.round%d.weights" % k), "--drones", str(drones),
           "--episodes", str(params["episodes"]), "--seed", str(summary["eval_seed"]),
           "--compare-optimal", "--json", "--quiet",
           "--solver-time-ms", str(args.solver_time_ms)] + flags

    def finish(res):
        r = eval_json(res)
        bound = {"kind": "rollout", "cost_ratio": r.get("cost_ratio"),
                 "goal_rate": r.get("goal_rate"), "collision_rate": r.get("collision_rate"),
                 "deadlock_rate": r.get("deadlock_rate"), "episodes": params["episodes"],
                 "optimal_solved": r.get("optimal_solved"), "depth": d,
                 "flags": [os.path.basename(x) if x.startswith(out) else x for x in flags],
                 "seconds": res["seconds"],
                 "exact": kept_beside}
        save_cached(path, params, "bound", bound)
        print("  %-12s %2d drones seed %d round %d rollout bound (depth %d) %s (%.0fs)" % (
            map_name, drones, seed, k, d, bound["cost_ratio"], res["seconds"]), flush=True)
        return bound
    return Task("rbound-%s-%dd-seed%d-round%d-d%d" % (map_name, drones, seed, k, d), cmd, finish)


def run_bounds(args, ex, learner, results):
    """Every MARL-SA run's bounds: all round-1 bounds first, the cheap maps first (the round-1
    bound is what the targets need), then the later rounds. --bound-kind exact: the exact bound
    (best response); rollout: the empirical bound (rollout_bound_task) instead; auto: the exact
    bound, then the empirical one for each whose exact bound did not finish (timed out, or every
    task over the state limit)."""
    runs = [key for key in results if "marl-sa" in results[key].get("methods", {})]
    pending = [(key, k) for k in range(1, min(args.rounds, args.bound_rounds) + 1) for key in runs
               if len(results[key]["methods"]["marl-sa"].get("rounds", [])) >= k]
    order = {"near-grid9": 0, "near-grid20": 1, "aoba18": 2, "aoba43": 3}  # cheapest first
    pending.sort(key=lambda t: (t[1], t[0][1], order.get(t[0][0], len(order)), t[0][2]))
    if args.bound_kind == "exact":
        bounds = ex.run([bound_task(args, learner, *key, results[key], k) for key, k in pending])
    else:
        bounds = [None] * len(pending)
        if args.bound_kind == "auto":
            # A rollout bound kept by --resume / --plot-only stands for its round where it keeps
            # an exact attempt that did not finish (else the exact bound is looked up or run).
            bounds = [rollout_bound_task(args, learner, *key, results[key], k, None)
                      if args.plot_only or args.resume else None for key, k in pending]
            bounds = [b if isinstance(b, dict) and b.get("exact") and
                      b["exact"]["bound"].get("cost_ratio") is None else None for b in bounds]
            unknown = [i for i, b in enumerate(bounds) if b is None]
            exact = ex.run([bound_task(args, learner, *pending[i][0], results[pending[i][0]],
                                       pending[i][1]) for i in unknown])
            for i, b in zip(unknown, exact):
                bounds[i] = b
        redo = [i for i, b in enumerate(bounds) if b is None or (
            b.get("kind", "exact") == "exact" and b.get("cost_ratio") is None)]
        tasks = []
        for i in redo:
            (key, k), exact = pending[i], bounds[i]
            if exact is None:  # --bound-kind rollout: the exact bound known for the round
                exact = known_exact(args, *key, results[key], k)
            tasks.append(rollout_bound_task(args, learner, *key, results[key], k, exact))
        for i, b in zip(redo, ex.run(tasks)):
            if b is not None:
                bounds[i] = b
    for (key, k), bound in zip(pending, bounds):
        if bound is not None:
            results[key]["methods"]["marl-sa"]["rounds"][k - 1]["bound"] = bound
    return results


def rollout_task(args, learner, map_name, drones, seed, summary, k):
    """One MARL-SA run's round-k network (k = 0: the deployed team) flown with the decision-time
    rollout of depth --rollout-depth on the run's evaluation tasks. Kept in the run's folder
    (re-used by --resume and --plot-only; --plot-only never computes one). Its Task, or the kept
    figures (None when they are not there: --plot-only)."""
    out = run_dir(args, map_name, drones, seed, "marl-sa")
    d = args.rollout_depth
    params = {"map": map_name, "drones": drones, "eval_seed": summary["eval_seed"],
              "episodes": eval_episodes(args, map_name, drones), "depth": d}
    name = "rollout_deployed_d%d.json" % d if k == 0 else "rollout_round%d_d%d.json" % (k, d)
    path = os.path.join(out, name)
    cached = load_cached([path], params, "rollout")
    if cached is not None or args.plot_only:
        return cached
    weights = os.path.join(out, "marl-sa.weights" if k == 0 else "marl-sa.round%d.weights" % k)
    cmd = [find_eval(learner), "--map", map_name, "--policy", "dqn", "--weights", weights,
           "--plan-depth", str(d), "--drones", str(drones), "--episodes",
           str(params["episodes"]), "--seed", str(summary["eval_seed"]), "--compare-optimal",
           "--json", "--quiet", "--solver-time-ms", str(args.solver_time_ms)]
    if k == 0:
        cmd += ["--plan-others", "network"]
    elif k == 1:
        cmd += ["--dqn-among-search"]
    else:
        cmd += ["--others-weights", os.path.join(out, "marl-sa.round%d.weights" % (k - 1))]

    def finish(res):
        r = eval_json(res)
        rollout = {key: r.get(key) for key in ["goal_rate", "cost_ratio", "collision_rate",
                                               "deadlock_rate", "mean_team_cost"]}
        rollout["seconds"] = res["seconds"]
        save_cached(path, params, "rollout", rollout)
        print("  %-12s %2d drones seed %d %s rollout d%d: goal %.4f ratio %s (%.0fs)" % (
            map_name, drones, seed, "deployed" if k == 0 else "round %d" % k, d,
            rollout["goal_rate"], rollout["cost_ratio"], res["seconds"]), flush=True)
        return rollout
    return Task("rollout-%s-%dd-seed%d-%s-d%d" % (
        map_name, drones, seed, "deployed" if k == 0 else "round%d" % k, d), cmd, finish)


def run_rollouts(args, ex, learner, results):
    """Every MARL-SA run's rounds and deployed team with the rollout (--rollout-depth)."""
    runs = [key for key in results if "marl-sa" in results[key].get("methods", {})]
    pending = [(key, k) for key in runs for k in
               range(0, len(results[key]["methods"]["marl-sa"].get("rounds", [])) + 1)]
    rollouts = ex.run([rollout_task(args, learner, *key, results[key], k) for key, k in pending])
    for (key, k), r in zip(pending, rollouts):
        if r is None:
            continue
        m = results[key]["methods"]["marl-sa"]
        if k == 0:
            m["rollout"] = r
        else:
            m["rounds"][k - 1]["rollout"] = r
    return results


def merge(summaries):
    """The per-method summaries of one (map, drones, repeat) as one summary with every method."""
    merged = {"methods": {}}
    for s in summaries:
        for k, v in s.items():
            if k != "methods":
                merged.setdefault(k, v)
        merged["methods"].update(s.get("methods", {}))
    return merged


def read_lines(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def reference_tasks(args, learner, map_name, drones, seed, summary):
    """The reference runs of one (map, drones, repeat) (see run_references): per policy its
    per-episode file and its Task, or None where the file is kept (--resume, --plot-only)."""
    out = os.path.join(run_dir(args, map_name, drones, seed, "marl-sa"
                               if "marl-sa" in args.methods else "search"), "references")
    episodes = eval_episodes(args, map_name, drones)
    base = ["--map", map_name, "--drones", str(drones), "--episodes",
            str(episodes), "--seed", str(summary["eval_seed"]), "--json", "--quiet"]
    policies = {"reference": ["--policy", "bounded-cbs", "--compare-optimal",
                              "--solver-time-ms", str(args.solver_time_ms),
                              "--focal-time-ms", str(args.solver_time_ms)],
                "search": ["--policy", "search"],
                "search (fleet)": ["--policy", "search", "--search-rule", "fleet"]}
    weights = os.path.join(run_dir(args, map_name, drones, seed, "marl-sa"), "marl-sa.weights")
    if "marl-sa" in args.methods and os.path.exists(weights):
        policies["marl-sa deployed"] = ["--policy", "dqn", "--weights", weights]
    rows = []
    for name, flags in policies.items():
        path = os.path.join(out, name.replace(" ", "_").replace("(", "").replace(")", "")
                            + ".jsonl")
        if args.plot_only and not os.path.exists(path):
            continue
        if (args.plot_only or args.resume) and os.path.exists(path):
            rows.append((name, path, None))
            continue

        def finish(res, name=name):
            print("  %-12s %2d drones seed %d reference %-16s %.0fs" % (
                map_name, drones, seed, name, res["seconds"]), flush=True)
        rows.append((name, path, Task(
            "reference-%s-%dd-seed%d-%s" % (map_name, drones, seed, os.path.basename(path)[:-6]),
            [find_eval(learner)] + base + flags + ["--per-episode", PART], finish, stage=path)))
    return rows


def run_references(args, ex, learner, results):
    """Every (map, drones, repeat)'s references (reference_tasks; every run at once), then each
    one's summary (reference_summary)."""
    rows = {key: reference_tasks(args, learner, *key, r) for key, r in results.items()}
    ex.run([t for key in rows for _, _, t in rows[key] if t is not None])
    return {key: reference_summary(r, {name: path for name, path, _ in rows[key]})
            for key, r in results.items()}


def reference_summary(summary, paths):
    """The many-drone references of one (map, drones, repeat), on the run's evaluation tasks, per
    task from `skylane-eval --per-episode` (paths: policy name -> its file): the reference cost
    (the CBS optimum where it proves it within --solver-time-ms, else the best proven lower
    bound: the lower bound of --policy bounded-cbs or the sum of shortest paths, whichever is
    larger), the search module with the default and the fleet rule, and MARL-SA's deployed
    network (every drone flies it). Each policy's cost ratio is its total team cost over the
    reference's total, on the tasks it finished with every drone arrived; where the reference is
    a lower bound the ratio is an upper bound of the ratio to the optimum."""
    lines = {name: read_lines(path) for name, path in paths.items()}
    if "reference" not in lines:
        return summary
    ref = []
    for e in lines["reference"]:
        if e.get("optimal_cost") is not None:
            ref.append((e["optimal_cost"], True))
        else:
            ref.append((max(e.get("proven_bound") or 0, e["lower_bound"]), False))
    refs = {"tasks": len(ref), "optimal_proven": sum(1 for _, exact in ref if exact),
            "mean_reference": sum(c for c, _ in ref) / len(ref) if ref else None,
            "policies": {}}
    for name, eps in lines.items():
        if name == "reference":
            continue
        n = len(eps)
        done = [k for k, e in enumerate(eps) if e["arrived"] == e["drones"]]
        cost = sum(eps[k]["team_cost"] for k in done)
        bound = sum(ref[k][0] for k in done)
        refs["policies"][name] = {
            "goal_rate": sum(e["arrived"] for e in eps) / max(1, sum(e["drones"] for e in eps)),
            "collision_rate": sum(1 for e in eps if e["collisions"] > 0) / max(1, n),
            "deadlock_rate": sum(1 for e in eps if e["deadlock"]) / max(1, n),
            "cost_over_reference": cost / bound if bound > 0 else None,
            "finished": len(done)}
    summary["references"] = refs
    return summary


def mean(xs):
    xs = [x for x in xs if x is not None]
    return sum(xs) / len(xs) if xs else None


def read_curve(path):
    goal, cost = [], []
    with open(path) as f:
        for row in csv.DictReader(f):
            goal.append(float(row["goal_rate"]))
            cost.append(float(row["team_cost"]) if row["all_arrived"] == "1" else float("nan"))
    return goal, cost


def moving_average(values, window):
    """Trailing mean over the last `window` finite values at each episode."""
    out, buf, total = [], [], 0.0
    for v in values:
        if v == v:  # not NaN
            buf.append(v)
            total += v
            if len(buf) > window:
                total -= buf.pop(0)
        out.append(total / len(buf) if buf else float("nan"))
    return out


def suffix(drones):
    """File-name suffix of a drone count: none for the paper's 3 drones."""
    return "" if drones == 3 else "_%dd" % drones


def plot(args, summaries, drones):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    window = max(10, args.episodes_per_round * args.rounds // 50)
    figs = {}
    for kind in ["goal_rate", "team_cost"]:
        fig, axes = plt.subplots(1, len(args.maps), figsize=(4.2 * len(args.maps), 3.4),
                                 squeeze=False)
        figs[kind] = (fig, axes[0])
    for mi, map_name in enumerate(args.maps):
        mfig, maxes = plt.subplots(1, 2, figsize=(10, 3.6))
        for method in args.methods:
            curves_g, curves_c = [], []
            for seed in range(1, args.repeats + 1):
                p = os.path.join(run_dir(args, map_name, drones, seed, method), method + ".csv")
                if os.path.exists(p):
                    g, c = read_curve(p)
                    curves_g.append(moving_average(g, window))
                    curves_c.append(moving_average(c, window))
            if not curves_g:
                continue
            n = min(len(c) for c in curves_g)
            g = [mean([c[i] for c in curves_g if c[i] == c[i]]) for i in range(n)]
            c = [mean([c[i] for c in curves_c if c[i] == c[i]]) for i in range(n)]
            g = [float("nan") if x is None else x for x in g]
            c = [float("nan") if x is None else x for x in c]
            for ax, y in ((maxes[0], g), (figs["goal_rate"][1][mi], g)):
                ax.plot(range(n), y, label=method, color=COLORS.get(method), lw=1.2)
            for ax, y in ((maxes[1], c), (figs["team_cost"][1][mi], c)):
                ax.plot(range(n), y, label=method, color=COLORS.get(method), lw=1.2)
        opt = summaries[(map_name, drones)].get("optimal_mean")
        for ax in (maxes[1], figs["team_cost"][1][mi]):
            if opt:
                ax.axhline(opt, color="black", ls="--", lw=0.8, label="optimal (eval tasks)")
        for r in range(1, args.rounds):
            for ax in list(maxes) + [figs["goal_rate"][1][mi], figs["team_cost"][1][mi]]:
                ax.axvline(r * args.episodes_per_round, color="0.8", lw=0.8)
        for ax, title in ((maxes[0], "goal rate"), (maxes[1], "team cost (all arrived)")):
            ax.set_xlabel("episode")
            ax.set_title("%s, %d drones: %s" % (map_name, drones, title))
            ax.grid(alpha=0.3)
        maxes[0].set_ylim(0, 1.02)
        maxes[0].legend(fontsize=8)
        mfig.tight_layout()
        mfig.savefig(os.path.join(args.out, "curves_%s%s.png" % (map_name, suffix(drones))),
                     dpi=110)
        plt.close(mfig)
        figs["goal_rate"][1][mi].set_title(map_name)
        figs["team_cost"][1][mi].set_title(map_name)
        figs["goal_rate"][1][mi].set_ylim(0, 1.02)
    for kind, (fig, axes) in figs.items():
        axes[0].legend(fontsize=8)
        for ax in axes:
            ax.set_xlabel("episode")
            ax.grid(alpha=0.3)
        axes[0].set_ylabel("goal rate" if kind == "goal_rate" else "team cost (all arrived)")
        fig.suptitle("%d drones, moving average over %d episodes, mean of %d repeats" % (
            drones, window, args.repeats))
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "fig%s_%s%s.png" % (
            "5" if kind == "goal_rate" else "6", kind, suffix(drones))), dpi=110)
        plt.close(fig)


def aggregate(args, results):
    """Per (map, drones): every method's mean over the repeats (and the per-repeat values)."""
    summaries = {}
    for map_name in args.maps:
        for drones in args.drones:
            runs = [r for (m, d, _), r in sorted(results.items()) if m == map_name and d == drones]
            entry = {"map": map_name, "drones": drones, "methods": {},
                     "eval_episodes": eval_episodes(args, map_name, drones)}
            entry["optimal_mean"] = mean([r["optimal"]["mean_team_cost"] for r in runs
                                          if r.get("optimal", {}).get("solved")])
            entry["optimal_solved"] = [r.get("optimal", {}).get("solved") for r in runs]
            for method in args.methods:
                vals = [r["methods"][method] for r in runs if method in r.get("methods", {})]
                if not vals:
                    continue
                agg = {}
                for key in ["goal_rate", "mean_team_cost", "cost_ratio", "collision_rate",
                            "deadlock_rate", "train_seconds"]:
                    xs = [v.get(key) for v in vals]
                    if key == "mean_team_cost":  # a repeat where no episode finished has no cost
                        xs = [x for x in xs if x is not None and x > 0]
                    agg[key] = mean(xs)
                    agg[key + "_per_repeat"] = [v.get(key) for v in vals]
                if method == "marl-sa":
                    agg["among_search"] = {
                        key: mean([v.get("among_search", {}).get(key) for v in vals])
                        for key in ["goal_rate", "cost_ratio", "collision_rate", "deadlock_rate"]}
                    agg["rounds"] = []
                    for k in range(args.rounds):
                        rr = [v["rounds"][k] for v in vals if len(v.get("rounds", [])) > k]
                        ra = {}
                        for key in ["goal_rate", "cost_ratio", "collision_rate", "deadlock_rate"]:
                            ra[key] = mean([x.get(key) for x in rr])
                            ra[key + "_per_repeat"] = [x.get(key) for x in rr]
                        bs = [x["bound"] for x in rr if "bound" in x]
                        # "bound": the exact bound only (each repeat's exact attempt, also the
                        # one a rollout bound keeps); the rollout bounds apart ("bound_rollout").
                        ro = [b for b in bs if b.get("kind") == "rollout"]
                        xs = [b if b.get("kind", "exact") == "exact" else b["exact"]["bound"]
                              for b in bs if b.get("kind", "exact") == "exact" or b.get("exact")]
                        ra["bound"] = mean([b.get("cost_ratio") for b in xs])
                        ra["bound_per_repeat"] = [b.get("cost_ratio") for b in xs]
                        ra["bound_goal_rate"] = mean([b.get("goal_rate") for b in xs])
                        ra["bound_limit_hit"] = sum(b.get("limit_hit") or 0 for b in xs)
                        ra["bound_timeouts"] = sum(1 for b in xs if "timeout" in b)
                        ra["bound_episodes"] = bs[0]["episodes"] if bs else None
                        ra["bound_seconds"] = [b.get("seconds") for b in xs]
                        if ro:
                            ra["bound_rollout"] = mean([b.get("cost_ratio") for b in ro])
                            ra["bound_rollout_per_repeat"] = [b.get("cost_ratio") for b in ro]
                            ra["bound_rollout_goal_rate"] = mean([b.get("goal_rate") for b in ro])
                            ra["bound_rollout_depth"] = ro[0]["depth"]
                            ra["bound_rollout_flags"] = ro[0]["flags"]
                            ra["bound_rollout_seconds"] = [b.get("seconds") for b in ro]
                        ro = [x["rollout"] for x in rr if "rollout" in x]
                        if ro:
                            ra["rollout"] = {key: mean([x.get(key) for x in ro]) for key in
                                             ["goal_rate", "cost_ratio", "collision_rate",
                                              "deadlock_rate"]}
                            ra["rollout"]["cost_ratio_per_repeat"] = [x.get("cost_ratio")
                                                                      for x in ro]
                        agg["rounds"].append(ra)
                    ro = [v["rollout"] for v in vals if "rollout" in v]
                    if ro:
                        agg["rollout"] = {key: mean([x.get(key) for x in ro]) for key in
                                          ["goal_rate", "cost_ratio", "collision_rate",
                                           "deadlock_rate"]}
                    teach = [v["teacher"] for v in vals if "teacher" in v]
                    if teach:
                        agg["teacher"] = teach
                entry["methods"][method] = agg
            refs = [r["references"] for r in runs if "references" in r]
            if refs:
                entry["references"] = {
                    "tasks": sum(x["tasks"] for x in refs),
                    "optimal_proven": sum(x["optimal_proven"] for x in refs),
                    "mean_reference": mean([x["mean_reference"] for x in refs]),
                    "policies": {}}
                for name in refs[0]["policies"]:
                    ps = [x["policies"][name] for x in refs if name in x["policies"]]
                    entry["references"]["policies"][name] = {
                        key: mean([q.get(key) for q in ps]) for key in
                        ["goal_rate", "collision_rate", "deadlock_rate", "cost_over_reference"]}
                    entry["references"]["policies"][name]["finished"] = sum(
                        q["finished"] for q in ps)
            summaries[(map_name, drones)] = entry
    return summaries


def targets(args, summaries, drones, rollout=False):
    """The issue's 3-drone targets, met or missed: round 1 within 0.01 of its bound at a goal
    rate >= 0.999 with no more collisions than search (per map); the final round below the
    round-1 bound on at least two maps. With rollout=True, judged on the rounds' figures with the
    decision-time rollout (maps without them are left out)."""
    rows, below = [], 0
    for map_name in args.maps:
        m = summaries[(map_name, drones)]["methods"].get("marl-sa")
        s = summaries[(map_name, drones)]["methods"].get("search")
        if not m or not m["rounds"] or m["rounds"][0]["bound"] is None:
            continue
        if rollout and not all("rollout" in r for r in m["rounds"]):
            continue
        pick = (lambda r: r["rollout"]) if rollout else (lambda r: r)
        bound1 = m["rounds"][0]["bound"]
        r1, last = pick(m["rounds"][0]), pick(m["rounds"][-1])
        ok = (r1["cost_ratio"] is not None and r1["cost_ratio"] <= bound1 + 0.01
              and r1["goal_rate"] >= 0.999
              and (s is None or r1["collision_rate"] <= s["collision_rate"]))
        fin = last["cost_ratio"] is not None and last["cost_ratio"] < bound1
        below += fin
        rows.append((map_name, dict(r1, bound=bound1), last, ok, fin, len(m["rounds"])))
    return rows, below


def target_lines(args, rows, below, drones, what):
    f = lambda x, d=3: "n/a" if x is None else ("%.*f" % (d, x))
    lines = ["", "Targets (%d drones, %s): round 1 within 0.01 of its bound at a goal rate "
             ">= 0.999 and no more collisions than search; round %d (the final round, "
             "its learner among round %d's copies) below the round-1 bound on at least "
             "two maps." % (drones, what, args.rounds, args.rounds - 1), "",
             "| map | round 1 | bound 1 | round 1 goal rate | round 1 target | round %d |"
             " below bound 1 |" % args.rounds, "|---|---|---|---|---|---|---|"]
    for map_name, r1, last, ok, fin, _ in rows:
        lines.append("| %s | %s | %s | %s | %s | %s | %s |" % (
            map_name, f(r1["cost_ratio"]), f(r1["bound"]), f(r1["goal_rate"], 4),
            "met" if ok else "missed", f(last["cost_ratio"]), "yes" if fin else "no"))
    lines += ["", "Final round below the round-1 bound on %d of %d maps: %s." % (
        below, len(rows), "met" if below >= 2 else "missed")]
    return lines


def bound_cell(r, d=3):
    """A round's bound as a table cell: the exact bound as before; an empirical (rollout) bound
    as "≈1.234 (rollout)", never in the form of an exact one; both where a run has both."""
    f = lambda x: "n/a" if x is None else ("%.*f" % (d, x))
    if r.get("bound_rollout_per_repeat") is None:
        return f(r["bound"])
    rollout = "≈%s (rollout)" % f(r["bound_rollout"])
    if r["bound"] is None:
        return rollout
    n_exact = sum(1 for x in r["bound_per_repeat"] if x is not None)
    n_rollout = len(r["bound_rollout_per_repeat"])
    if n_exact == n_rollout:
        return "%s (exact); %s" % (f(r["bound"]), rollout)
    plural = lambda n: "%d repeat%s" % (n, "" if n == 1 else "s")
    return "%s (exact, %s); %s, %s" % (f(r["bound"]), plural(n_exact), rollout[:-1],
                                        plural(n_rollout) + ")")


def rollout_legend(summaries):
    """The legend line of the empirical bounds, when a table shows one (else no line)."""
    depths = sorted(set(r["bound_rollout_depth"] for s in summaries.values()
                        for m in [s["methods"].get("marl-sa")] if m
                        for r in m["rounds"] if r.get("bound_rollout_per_repeat") is not None))
    if not depths:
        return []
    return ["", "≈x (rollout): an empirical bound, where the exact one is not there (the best "
            "response did not finish within --bound-timeout or the state limit, or "
            "`--bound-kind rollout`): drone 0 flies the round's network with the decision-time "
            "rollout (`skylane-eval --policy dqn --plan-depth %s --plan-search-base`) against the "
            "round's frozen other drones on the bound's tasks. It is an achieved cost, so an "
            "upper bound on the best response (the exact bound is at most it), not a lower bound "
            "on what a learner can reach; the targets are judged against exact bounds only." %
            "/".join(str(x) for x in depths)]


def table(args, summaries, seconds, command):
    f = lambda x, d=3: "n/a" if x is None else ("%.*f" % (d, x))
    lines = ["# skylane: the paper's experiment (MARL-SA and baselines)", "",
             "Command: `%s`" % command, "",
             "Every skylane-learner run also got `%s` (the script's defaults plus what came"
             " after `--`)." % " ".join(args.learner_flags), ""]
    ev = sorted(set(summaries[k]["eval_episodes"] for k in summaries))
    repeats = "1 repeat (seed 1)" if args.repeats == 1 else "%d repeats (seeds 1..%d)" % (
        args.repeats, args.repeats)
    lines += ["%s drones, %d rounds x %d episodes per round, %s; greedy "
              "evaluation of each method's final policy on %s held-back seeded tasks per repeat "
              "(per map: %s); cost ratio = method team cost / optimal team cost on the tasks both "
              "finished. %s" % (
                  " / ".join(str(d) for d in args.drones), args.rounds, args.episodes_per_round,
                  repeats, " / ".join(str(e) for e in ev), ", ".join(
                      "%s %d drones %d" % (m, d, summaries[(m, d)]["eval_episodes"])
                      for m in args.maps for d in args.drones),
                  "Re-made from the saved runs (--plot-only)." if seconds is None else
                  ("Resumed (--resume): this pass took %.0f s; the finished runs were kept "
                   "(their training seconds are in the table)." % seconds) if args.resume else
                  "Wall time %.0f s." % seconds), ""]
    lines += ["| map | drones | method | goal rate | mean team cost | cost ratio | collision rate |"
              " deadlock rate | train s |", "|---|---|---|---|---|---|---|---|---|"]
    for drones in args.drones:
        for map_name in args.maps:
            s = summaries[(map_name, drones)]
            for method in args.methods:
                m = s["methods"].get(method)
                if not m:
                    continue
                lines.append("| %s | %d | %s | %s | %s | %s | %s | %s | %s |" % (
                    map_name, drones, method, f(m["goal_rate"], 4), f(m["mean_team_cost"], 2),
                    f(m["cost_ratio"], 3), f(m["collision_rate"], 4), f(m["deadlock_rate"], 4),
                    f(m["train_seconds"], 0)))
            lines.append("| %s | %d | optimal (CBS) | 1.0000 | %s | 1.000 | 0 | 0 | - |" % (
                map_name, drones, f(s["optimal_mean"], 2)))
    if "marl-sa" in args.methods:
        lines += ["", "Per map: the search module, MARL-SA's learner after each round (drone 0 "
                  "flies the round's network among that round's other drones: round 1 the search "
                  "module, round k round k - 1's frozen copy), each round's bound (the best "
                  "response of drone 0 against the same other drones, `--bounds`; n/a: not run) "
                  "and the optimum (1.000 by definition of the ratio; its mean team cost in "
                  "brackets). Goal rate, collisions and deadlocks: MARL-SA deployed (every drone "
                  "flies the final network).", "",
                  "| map | drones | search | " + " | ".join(
                      "round %d | bound %d" % (k, k) for k in range(1, args.rounds + 1)) +
                  " | optimum | MARL-SA deployed | goal rate | collision rate | deadlock rate |",
                  "|---|---|---|" + "---|---|" * args.rounds + "---|---|---|---|---|"]
        for drones in args.drones:
            for map_name in args.maps:
                s = summaries[(map_name, drones)]
                m = s["methods"].get("marl-sa")
                if not m:
                    continue
                srch = s["methods"].get("search", {})
                cells = []
                for r in m["rounds"]:
                    cells += [f(r["cost_ratio"]), bound_cell(r)]
                lines.append("| %s | %d | %s | %s | 1.000 (%s) | %s | %s | %s | %s |" % (
                    map_name, drones, f(srch.get("cost_ratio")), " | ".join(cells),
                    f(s["optimal_mean"], 2), f(m["cost_ratio"]), f(m["goal_rate"], 4),
                    f(m["collision_rate"], 4), f(m["deadlock_rate"], 4)))
        lines += rollout_legend(summaries)
        lines += ["", "Each round's learner among its round's other drones, with its bound:", "",
                  "| map | drones | round | others | goal rate | cost ratio | bound | bound: tasks,"
                  " over the state limit | collision rate | deadlock rate |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for drones in args.drones:
            for map_name in args.maps:
                m = summaries[(map_name, drones)]["methods"].get("marl-sa")
                for k, r in enumerate((m or {}).get("rounds", []), start=1):
                    ro = r.get("bound_rollout_seconds")
                    bnote = "-" if r["bound_episodes"] is None else "%d x %d repeats, %d%s%s" % (
                        r["bound_episodes"], max(len(r["bound_per_repeat"]), len(ro or [])),
                        r["bound_limit_hit"],
                        ", %d timed out" % r["bound_timeouts"] if r["bound_timeouts"] else "",
                        "" if ro is None else "; rollout depth %d, %s s" % (
                            r["bound_rollout_depth"], " / ".join("%.0f" % x for x in ro)))
                    lines.append("| %s | %d | %d | %s | %s | %s | %s | %s | %s | %s |" % (
                        map_name, drones, k, "search" if k == 1 else "round %d copy" % (k - 1),
                        f(r["goal_rate"], 4), f(r["cost_ratio"], 3), bound_cell(r), bnote,
                        f(r["collision_rate"], 4), f(r["deadlock_rate"], 4)))
        for drones in [d for d in args.drones if d == 3]:  # the targets are for 3 drones
            rows, below = targets(args, summaries, drones)
            if rows:
                lines += target_lines(args, rows, below, drones, "greedy networks")
        if args.rollout_depth:
            lines += ["", "With the decision-time rollout (`--rollout-depth %d`: skylane-eval "
                      "--policy dqn --plan-depth %d): each round's network in its round's "
                      "configuration (round 1 among search drones, round k among round k - 1's "
                      "copy, both simulated exactly) and the deployed team (every drone rolling "
                      "out, the others simulated as the network without rollout), on the same "
                      "tasks. Cells: cost ratio (goal rate, collision rate)." % (
                          args.rollout_depth, args.rollout_depth), "",
                      "| map | drones | " + " | ".join(
                          "round %d greedy | round %d rollout | bound %d" % (k, k, k)
                          for k in range(1, args.rounds + 1)) +
                      " | deployed greedy | deployed rollout |",
                      "|---|---|" + "---|---|---|" * args.rounds + "---|---|"]
            cellr = lambda r: "n/a" if r is None else "%s (%s, %s)" % (
                f(r["cost_ratio"]), f(r["goal_rate"], 4), f(r["collision_rate"], 4))
            for drones in args.drones:
                for map_name in args.maps:
                    m = summaries[(map_name, drones)]["methods"].get("marl-sa")
                    if not m:
                        continue
                    cells = []
                    for r in m["rounds"]:
                        cells += [cellr(r), cellr(r.get("rollout")), bound_cell(r)]
                    lines.append("| %s | %d | %s | %s | %s |" % (
                        map_name, drones, " | ".join(cells), cellr(m), cellr(m.get("rollout"))))
            lines += rollout_legend(summaries)
            for drones in [d for d in args.drones if d == 3]:
                rows, below = targets(args, summaries, drones, rollout=True)
                if rows:
                    lines += target_lines(args, rows, below, drones,
                                          "with the rollout of depth %d" % args.rollout_depth)
    if any("references" in summaries[k] for k in summaries):
        lines += ["", "References per map and drone count (`--references`), per task from "
                  "`skylane-eval --per-episode` on the same evaluation tasks: reference = the CBS "
                  "optimum where it proves it within %d ms, else the best proven lower bound "
                  "(bounded-cbs's or the sum of shortest paths); cost = total team cost / total "
                  "reference on the tasks the policy finished with every drone arrived (an upper "
                  "bound of the ratio to the optimum where the reference is a lower bound). "
                  "Cells: goal rate / collision rate / deadlock rate / cost." % args.solver_time_ms,
                  "", "| map | drones | tasks (optimum proven) | search | search (fleet) | "
                  "MARL-SA deployed | MARL-SA round 1 among search: goal / ratio | bound 1 |",
                  "|---|---|---|---|---|---|---|---|"]
        cell = lambda p: "n/a" if p is None else "%s / %s / %s / %s" % (
            f(p["goal_rate"], 4), f(p["collision_rate"], 3), f(p["deadlock_rate"], 3),
            f(p["cost_over_reference"]))
        for drones in args.drones:
            for map_name in args.maps:
                s = summaries[(map_name, drones)]
                ref = s.get("references")
                if not ref:
                    continue
                m = s["methods"].get("marl-sa")
                r1 = m["rounds"][0] if m and m["rounds"] else None
                lines.append("| %s | %d | %d (%d) | %s | %s | %s | %s | %s |" % (
                    map_name, drones, ref["tasks"], ref["optimal_proven"],
                    cell(ref["policies"].get("search")),
                    cell(ref["policies"].get("search (fleet)")),
                    cell(ref["policies"].get("marl-sa deployed")),
                    "n/a" if not r1 else "%s / %s" % (f(r1["goal_rate"], 4), f(r1["cost_ratio"])),
                    "n/a" if not r1 else bound_cell(r1) + (
                        " (%d over the limit, %d timed out)" % (r1["bound_limit_hit"],
                                                               r1["bound_timeouts"])
                        if r1["bound_limit_hit"] or r1["bound_timeouts"] else "")))
        lines += rollout_legend(summaries)
    lines += ["", "Mean team cost and cost ratio average the repeats in which at least one "
              "evaluation episode finished with every drone arrived (n/a: none did); the learner's "
              "cost ratios are over the tasks the optimal solver proved (with many drones not "
              "all: see `optimal_solved` in results.json).", "",
              "Figures: `fig5_goal_rate.png`, `fig6_team_cost.png` (all maps) and "
              "`curves_MAP.png` (one per map); `_Nd` before `.png` for N drones other than 3.", ""]
    with open(os.path.join(args.out, "RESULTS.md"), "w") as fh:
        fh.write("\n".join(lines))
    print("\n".join(lines))


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1:]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--setting", choices=sorted(SETTINGS), default="paper",
                    help="the budget (each flag given explicitly wins):\n" + "\n".join(
                        "%s: %s" % (k, " ".join("--%s %s" % (f.replace("_", "-"), " ".join(
                            map(str, v)) if isinstance(v, list) else v)
                            for f, v in SETTINGS[k].items())) for k in sorted(SETTINGS)))
    ap.add_argument("--quick", action="store_true", help="the same as --setting quick")
    ap.add_argument("--episodes-per-round", type=int, default=None)
    ap.add_argument("--rounds", type=int, default=None)
    ap.add_argument("--drones", type=int, nargs="+", default=[3])
    ap.add_argument("--repeats", type=int, default=None)
    ap.add_argument("--eval-episodes", type=int, default=None)
    ap.add_argument("--eval-episodes-for", nargs="+", default=[], metavar="MAP[:DRONES]=N",
                    help="fewer (or more) evaluation tasks for a map or a map and drone count")
    ap.add_argument("--maps", nargs="+", default=None)
    ap.add_argument("--methods", nargs="+", default=METHODS)
    ap.add_argument("--jobs", type=int, default=2,
                    help="processes in parallel on this machine (not with --scheduler)")
    ap.add_argument("--scheduler", default=None, metavar="tcp://HOST:8786",
                    help="run every learner run, bound, rollout and reference as a task on this "
                    "Dask cluster (its workers need the binaries, the maps and --out at the same "
                    "paths: docs/SCALE_OUT.md)")
    ap.add_argument("--retries", type=int, default=2,
                    help="times a failed task (its process exited non-zero or was killed) is run again")
    ap.add_argument("--out", default=os.path.join(ROOT, "experiment-out"))
    ap.add_argument("--learner", default=None)
    ap.add_argument("--resume", action="store_true",
                    help="keep finished runs, their bounds and references; resume the others")
    ap.add_argument("--plot-only", action="store_true", help="re-plot existing runs")
    ap.add_argument("--bounds", action="store_true",
                    help="each MARL-SA round's exact bound (skylane-eval best-response)")
    ap.add_argument("--rollout-depth", type=int, default=0,
                    help="also fly each MARL-SA round's network and the deployed team with the "
                    "decision-time rollout of this depth (skylane-eval --plan-depth; 0 = not)")
    ap.add_argument("--bound-episodes", type=int, default=1000,
                    help="evaluation tasks the bounds are computed on (the first N)")
    ap.add_argument("--bound-states", type=int, default=300000,
                    help="best-response states per task before it gives up")
    ap.add_argument("--bound-rounds", type=int, default=1000,
                    help="bounds for the first K rounds only")
    ap.add_argument("--bound-timeout", type=float, default=0,
                    help="seconds one bound may take (0 = no limit); over it: not finished")
    ap.add_argument("--bound-kind", choices=["exact", "rollout", "auto"], default="exact",
                    help="with --bounds (refused without it): exact (the best response; the default), rollout (an "
                    "empirical bound instead: drone 0 flies the round's network with the "
                    "decision-time rollout, --bound-rollout-depth and --plan-search-base, against "
                    "the round's frozen other drones on the same tasks; an achieved cost, so an "
                    "upper bound on the best response, shown as '≈x (rollout)') or auto (the exact "
                    "bound, and the rollout where it did not finish: timed out, or every task over "
                    "the state limit)")
    ap.add_argument("--bound-rollout-depth", type=int, default=2, choices=range(1, 5),
                    metavar="1..4", help="the rollout depth of the empirical bound (default 2)")
    ap.add_argument("--bound-cache", default=None,
                    help="folder of round-1 bounds shared between settings (default OUT/bounds)")
    ap.add_argument("--references", action="store_true",
                    help="per task references (optimum or proven lower bound), the search module "
                    "with the fleet rule and the deployed network, from skylane-eval")
    ap.add_argument("--solver-time-ms", type=int, default=1000,
                    help="the optimal solver's limit per task (bounds, references)")
    args = ap.parse_args(argv)
    if args.bound_kind != "exact" and not args.bounds:
        ap.error("--bound-kind %s needs --bounds (it chooses which bound --bounds computes; "
                 "without --bounds no bound is computed)" % args.bound_kind)
    args.eval_for = parse_eval_for(args.eval_episodes_for)
    if args.bound_cache is None:
        args.bound_cache = os.path.join(args.out, "bounds")
    for flag, value in SETTINGS["quick" if args.quick else args.setting].items():
        if getattr(args, flag) is None:
            setattr(args, flag, value)
    args.out = os.path.abspath(args.out)
    args.bound_cache = os.path.abspath(args.bound_cache)
    # Training episodes stop at 0.35 of the step limit (untrained baselines fly to the limit
    # otherwise). Above 1,000 episodes per round the baselines also update only after every 4th
    # transition (DQN's update frequency of Mnih et al. 2015); MARL-SA keeps one update per
    # transition. Without these the full setting takes hours on 2 cores; with 300 episodes per
    # round every update counts and they are cheap. Override after `--`.
    if not any(a.startswith("--train-max-steps-scale") for a in extra):
        extra = ["--train-max-steps-scale", "0.35"] + extra
    if not any(a.startswith("--baseline-train-every") for a in extra):
        every = "4" if args.episodes_per_round > 1000 else "1"
        extra = ["--baseline-train-every", every] + extra
    if not any(a.startswith("--solver-time-ms") for a in extra):
        extra = extra + ["--solver-time-ms", str(args.solver_time_ms)]
    args.learner_flags = extra
    learner = os.path.abspath(find_learner(args.learner))
    os.makedirs(args.out, exist_ok=True)
    command = "/usr/bin/python3 tools/experiment/run_experiment.py " + " ".join(sys.argv[1:])
    t0 = time.time()
    # Largest maps and fleets first: the longest jobs start first and the short ones fill in.
    order = sorted(args.maps, key=lambda m: -MAPS.index(m) if m in MAPS else 0)
    slow_first = sorted(args.methods, key=lambda x: ["independent", "shared", "marl-sa",
                                                     "search"].index(x) if x in METHODS else 0)
    jobs = [(m, d, s, meth) for d in sorted(args.drones, reverse=True) for m in order
            for meth in slow_first for s in range(1, args.repeats + 1)]
    per_run = {}
    # One path for every run: each learner run, bound, rollout and reference is a task of the
    # executor (this machine's --jobs processes, or the Dask cluster of --scheduler); --plot-only
    # makes none (only what is kept is read).
    with Executor(None if args.plot_only else args.scheduler, args.jobs, args.retries) as ex:
        if args.plot_only:
            summaries = [read_json(os.path.join(run_dir(args, *j), "summary.json")) for j in jobs]
        else:
            print("running %d learner jobs (%s) into %s" % (len(jobs), ex.describe(), args.out))
            summaries = ex.run([learner_task(args, learner, *j, extra) for j in jobs])
        for j, summary in zip(jobs, summaries):
            per_run.setdefault(j[:3], []).append(summary)
        results = {k: merge(v) for k, v in per_run.items()}
        if args.bounds and "marl-sa" in args.methods:
            results = run_bounds(args, ex, learner, results)
        if args.rollout_depth and "marl-sa" in args.methods:
            results = run_rollouts(args, ex, learner, results)
        if args.references:
            results = run_references(args, ex, learner, results)
    seconds = None if args.plot_only else time.time() - t0
    summaries = aggregate(args, results)
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump({"%s:%dd" % k: v for k, v in summaries.items()}, f, indent=2)
    for drones in args.drones:
        plot(args, summaries, drones)
    table(args, summaries, seconds, command)


if __name__ == "__main__":
    main()
