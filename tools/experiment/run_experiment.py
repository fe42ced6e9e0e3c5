#!/usr/bin/python3
"""The paper's experiment (§5) as one command: four maps, 3 drones, 3 rounds, every method,
3 repeats; learning curves as PNG (goal rate and team cost against episodes, moving average, one
line per method, one figure per map: the paper's Figs. 5 and 6) and a markdown results table with
the optimal reference.

Uses /usr/bin/python3 (Debian's, which has python3-matplotlib), not the python3 first on PATH.

  /usr/bin/python3 tools/experiment/run_experiment.py --quick            # minutes on 2 cores
  /usr/bin/python3 tools/experiment/run_experiment.py --episodes-per-round 30000   # the paper's

Everything else is passed to skylane-learner after `--`, e.g. `-- --input-skip 3`.

`--bounds` adds, per MARL-SA run and round, the round's exact bound: the best response of drone 0
against that round's other drones (round 1: the search module; round k: the frozen network of
round k - 1), from `skylane-eval --policy best-response --others search|dqn` on the same
evaluation tasks; the round table then shows each round's learner (drone 0 among that round's
other drones) next to its bound.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MAPS = ["near-grid9", "aoba18", "near-grid20", "aoba43"]
METHODS = ["search", "marl-sa", "independent", "shared"]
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


def run_dir(args, map_name, seed, method):
    return os.path.join(args.out, "runs", map_name, "seed%d" % seed, method)


def run_one(args, learner, map_name, seed, method, extra):
    """One learner process per (map, repeat, method), so that 2 jobs keep 2 cores busy."""
    out = run_dir(args, map_name, seed, method)
    os.makedirs(out, exist_ok=True)
    cmd = [learner, "--local", "--map", map_name, "--drones", str(args.drones),
           "--rounds", str(args.rounds), "--episodes-per-round", str(args.episodes_per_round),
           "--seed", str(seed), "--method", method, "--out", out,
           "--eval-episodes", str(args.eval_episodes), "--checkpoint-every", "0"] + extra
    if args.resume:
        cmd.append("--resume")
    t0 = time.time()
    with open(os.path.join(out, "learner.log"), "w") as log:
        r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=log)
    if r.returncode != 0:
        raise RuntimeError("%s failed (%d), see %s/learner.log" % (" ".join(cmd), r.returncode, out))
    print("  %-12s seed %d %-12s done in %.0fs" % (map_name, seed, method, time.time() - t0),
          flush=True)
    with open(os.path.join(out, "summary.json")) as f:
        return json.load(f)


def find_eval(learner):
    p = os.path.join(os.path.dirname(learner), "skylane-eval")
    if not os.path.exists(p):
        sys.exit("skylane-eval not found next to %s" % learner)
    return p


def run_bounds(args, learner, map_name, seed, summary):
    """Each round's bound for one MARL-SA run (skylane-eval best-response on its eval tasks)."""
    out = run_dir(args, map_name, seed, "marl-sa")
    m = summary.get("methods", {}).get("marl-sa")
    if not m:
        return summary
    episodes = min(args.bound_episodes, args.eval_episodes)
    for k, r in enumerate(m.get("rounds", []), start=1):
        cmd = [find_eval(learner), "--map", map_name, "--policy", "best-response",
               "--drones", str(args.drones), "--episodes", str(episodes),
               "--seed", str(summary["eval_seed"]), "--compare-optimal", "--json", "--quiet",
               "--best-response-states", str(args.bound_states)]
        if k == 1:
            cmd += ["--others", "search"]
        else:
            cmd += ["--others", "dqn", "--weights",
                    os.path.join(out, "marl-sa.round%d.weights" % (k - 1))]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError("%s failed: %s" % (" ".join(cmd), res.stderr[-500:]))
        b = json.loads(res.stdout.strip().splitlines()[-1])
        r["bound"] = {"cost_ratio": b.get("cost_ratio"), "goal_rate": b.get("goal_rate"),
                      "episodes": episodes, "limit_hit": b.get("best_response_limit_hit"),
                      "unsolvable": b.get("best_response_unsolvable")}
    print("  %-12s seed %d bounds: %s" % (map_name, seed, ", ".join(
        "round %d %s" % (k, r["bound"]["cost_ratio"]) for k, r in
        enumerate(m.get("rounds", []), start=1))), flush=True)
    return summary


def merge(summaries):
    """The per-method summaries of one (map, repeat) as one summary with every method."""
    merged = {"methods": {}}
    for s in summaries:
        for k, v in s.items():
            if k != "methods":
                merged.setdefault(k, v)
        merged["methods"].update(s.get("methods", {}))
    return merged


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


def plot(args, summaries):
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
                p = os.path.join(run_dir(args, map_name, seed, method), method + ".csv")
                if os.path.exists(p):
                    g, c = read_curve(p)
                    curves_g.append(moving_average(g, window))
                    curves_c.append(moving_average(c, window))
            if not curves_g:
                continue
            n = min(len(c) for c in curves_g)
            mean = lambda cs, i: (lambda v: sum(v) / len(v) if v else float("nan"))(
                [c[i] for c in cs if c[i] == c[i]])
            g = [mean(curves_g, i) for i in range(n)]
            c = [mean(curves_c, i) for i in range(n)]
            for ax, y in ((maxes[0], g), (figs["goal_rate"][1][mi], g)):
                ax.plot(range(n), y, label=method, color=COLORS.get(method), lw=1.2)
            for ax, y in ((maxes[1], c), (figs["team_cost"][1][mi], c)):
                ax.plot(range(n), y, label=method, color=COLORS.get(method), lw=1.2)
        opt = summaries[map_name].get("optimal_mean")
        for ax in (maxes[1], figs["team_cost"][1][mi]):
            if opt:
                ax.axhline(opt, color="black", ls="--", lw=0.8, label="optimal (eval tasks)")
        for r in range(1, args.rounds):
            for ax in list(maxes) + [figs["goal_rate"][1][mi], figs["team_cost"][1][mi]]:
                ax.axvline(r * args.episodes_per_round, color="0.8", lw=0.8)
        for ax, title in ((maxes[0], "goal rate"), (maxes[1], "team cost (all arrived)")):
            ax.set_xlabel("episode")
            ax.set_title("%s: %s" % (map_name, title))
            ax.grid(alpha=0.3)
        maxes[0].set_ylim(0, 1.02)
        maxes[0].legend(fontsize=8)
        mfig.tight_layout()
        mfig.savefig(os.path.join(args.out, "curves_%s.png" % map_name), dpi=110)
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
        fig.suptitle("moving average over %d episodes, mean of %d repeats" % (window, args.repeats))
        fig.tight_layout()
        fig.savefig(os.path.join(args.out, "fig%s_%s.png" % ("5" if kind == "goal_rate" else "6",
                                                             kind)), dpi=110)
        plt.close(fig)


def aggregate(args, results):
    summaries = {}
    for map_name in args.maps:
        runs = [r for (m, _), r in results.items() if m == map_name]
        entry = {"methods": {}}
        opts = [r["optimal"]["mean_team_cost"] for r in runs if "optimal" in r]
        entry["optimal_mean"] = sum(opts) / len(opts) if opts else None
        for method in args.methods:
            vals = [r["methods"][method] for r in runs if method in r.get("methods", {})]
            if not vals:
                continue
            agg = {}
            for key in ["goal_rate", "mean_team_cost", "cost_ratio", "collision_rate",
                        "deadlock_rate", "train_seconds"]:
                xs = [v[key] for v in vals if v.get(key) is not None]
                if key == "mean_team_cost":  # a repeat where no episode finished has no cost
                    xs = [x for x in xs if x > 0]
                agg[key] = sum(xs) / len(xs) if xs else None
                agg[key + "_per_repeat"] = [v.get(key) for v in vals]
            if method == "marl-sa":
                agg["rounds"] = []
                for k in range(args.rounds):
                    rr = [v["rounds"][k] for v in vals if len(v.get("rounds", [])) > k]
                    ra = {}
                    for key in ["goal_rate", "cost_ratio", "collision_rate", "deadlock_rate"]:
                        xs = [x[key] for x in rr if x.get(key) is not None]
                        ra[key] = sum(xs) / len(xs) if xs else None
                    bs = [x["bound"]["cost_ratio"] for x in rr
                          if x.get("bound", {}).get("cost_ratio") is not None]
                    ra["bound"] = sum(bs) / len(bs) if bs else None
                    agg["rounds"].append(ra)
            entry["methods"][method] = agg
        summaries[map_name] = entry
    return summaries


def table(args, summaries, seconds, command):
    f = lambda x, d=3: "n/a" if x is None else ("%.*f" % (d, x))
    lines = ["# skylane: the paper's experiment (MARL-SA and baselines)", "",
             "Command: `%s`" % command, "",
             "Every skylane-learner run also got `%s` (the script's defaults plus what came"
             " after `--`)." % " ".join(args.learner_flags), "",
             "%d drones, %d rounds x %d episodes per round, %d repeats (seeds 1..%d); greedy "
             "evaluation of each method's final policy on %d held-back seeded tasks per repeat; "
             "cost ratio = method team cost / optimal team cost on the tasks both finished. "
             "Wall time %.0f s." % (args.drones, args.rounds, args.episodes_per_round,
                                    args.repeats, args.repeats, args.eval_episodes, seconds), "",
             "| map | method | goal rate | mean team cost | cost ratio | collision rate | "
             "deadlock rate | train s |", "|---|---|---|---|---|---|---|---|"]
    for map_name in args.maps:
        s = summaries[map_name]
        for method in args.methods:
            m = s["methods"].get(method)
            if not m:
                continue
            lines.append("| %s | %s | %s | %s | %s | %s | %s | %s |" % (
                map_name, method, f(m["goal_rate"], 4), f(m["mean_team_cost"], 2),
                f(m["cost_ratio"], 3), f(m["collision_rate"], 4), f(m["deadlock_rate"], 4),
                f(m["train_seconds"], 0)))
        lines.append("| %s | optimal (CBS) | 1.0000 | %s | 1.000 | 0 | 0 | - |" % (
            map_name, f(s["optimal_mean"], 2)))
    if "marl-sa" in args.methods:
        lines += ["", "MARL-SA per round: drone 0 flies the round's network among that round's "
                  "other drones (round 1: the search module; round k: round k - 1's frozen copy); "
                  "bound = the best response of drone 0 against the same other drones "
                  "(`--bounds`; n/a: not run).", "",
                  "| map | round | others | goal rate | cost ratio | bound | collision rate | "
                  "deadlock rate |", "|---|---|---|---|---|---|---|---|"]
        for map_name in args.maps:
            m = summaries[map_name]["methods"].get("marl-sa")
            for k, r in enumerate((m or {}).get("rounds", []), start=1):
                lines.append("| %s | %d | %s | %s | %s | %s | %s | %s |" % (
                    map_name, k, "search" if k == 1 else "round %d copy" % (k - 1),
                    f(r["goal_rate"], 4), f(r["cost_ratio"], 3), f(r["bound"], 3),
                    f(r["collision_rate"], 4), f(r["deadlock_rate"], 4)))
    lines += ["", "Mean team cost and cost ratio average the repeats in which at least one "
              "evaluation episode finished with every drone arrived (n/a: none did).", "",
              "Figures: `fig5_goal_rate.png`, `fig6_team_cost.png` (all maps) and "
              "`curves_MAP.png` (one per map).", ""]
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
    ap.add_argument("--quick", action="store_true", help="episodes per round 300, eval 200")
    ap.add_argument("--episodes-per-round", type=int, default=30000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--drones", type=int, default=3)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--eval-episodes", type=int, default=1000)
    ap.add_argument("--maps", nargs="+", default=MAPS)
    ap.add_argument("--methods", nargs="+", default=METHODS)
    ap.add_argument("--jobs", type=int, default=2, help="learner processes in parallel")
    ap.add_argument("--out", default=os.path.join(ROOT, "experiment-out"))
    ap.add_argument("--learner", default=None)
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--plot-only", action="store_true", help="re-plot existing runs")
    ap.add_argument("--bounds", action="store_true",
                    help="each MARL-SA round's exact bound (skylane-eval best-response)")
    ap.add_argument("--bound-episodes", type=int, default=1000,
                    help="evaluation tasks the bounds are computed on (the first N)")
    ap.add_argument("--bound-states", type=int, default=300000,
                    help="best-response states per task before it gives up")
    args = ap.parse_args(argv)
    if args.quick:
        if "--episodes-per-round" not in argv:
            args.episodes_per_round = 300
        if "--eval-episodes" not in argv:
            args.eval_episodes = 200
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
    args.learner_flags = extra
    learner = find_learner(args.learner)
    os.makedirs(args.out, exist_ok=True)
    command = "/usr/bin/python3 tools/experiment/run_experiment.py " + " ".join(sys.argv[1:])
    t0 = time.time()
    # Largest maps first: the longest jobs start first and the short ones fill in.
    order = sorted(args.maps, key=lambda m: -MAPS.index(m) if m in MAPS else 0)
    slow_first = sorted(args.methods, key=lambda x: ["independent", "shared", "marl-sa",
                                                     "search"].index(x) if x in METHODS else 0)
    jobs = [(m, s, meth) for m in order for meth in slow_first
            for s in range(1, args.repeats + 1)]
    per_run = {}
    if args.plot_only:
        for m, s, meth in jobs:
            with open(os.path.join(run_dir(args, m, s, meth), "summary.json")) as f:
                per_run.setdefault((m, s), []).append(json.load(f))
    else:
        print("running %d learner jobs (%d at a time) into %s" % (len(jobs), args.jobs, args.out))
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = {j: pool.submit(run_one, args, learner, j[0], j[1], j[2], extra)
                       for j in jobs}
            for j, fut in futures.items():
                per_run.setdefault((j[0], j[1]), []).append(fut.result())
    results = {k: merge(v) for k, v in per_run.items()}
    if args.bounds and "marl-sa" in args.methods:
        with ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = {k: pool.submit(run_bounds, args, learner, k[0], k[1], r)
                       for k, r in results.items()}
            results = {k: fut.result() for k, fut in futures.items()}
    seconds = time.time() - t0
    summaries = aggregate(args, results)
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump(summaries, f, indent=2)
    plot(args, summaries)
    table(args, summaries, seconds, command)


if __name__ == "__main__":
    main()
