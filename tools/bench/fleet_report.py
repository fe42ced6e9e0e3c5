#!/usr/bin/python3
# Turns the result folder of tools/bench/fleet_bench.sh into the fleet section of
# docs/BENCHMARKS.md (between its fleet markers) and prints the same table for docs/results/fleets.md.
# Standard library only.
import json
import os
import re
import sys

BEGIN = "<!-- fleet:begin (written by tools/bench/fleet_bench.sh; do not edit by hand) -->"
END = "<!-- fleet:end -->"


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def lines(path):
    rows = []
    try:
        with open(path) as f:
            for line in f:
                if line.strip():
                    rows.append(json.loads(line))
    except OSError:
        pass
    return rows


def ratio(num, den):
    return f"{num / den:.3f}" if den else "—"


def fmt_ms(v):
    if v is None:
        return "—"
    return f"{v:.3g} ms" if v < 1000 else f"{v / 1000:.3g} s"


ORDER = ("search", "fleet", "planner", "bounded")  # run-name suffixes, in table order


def outcomes(eps):
    """Episode outcomes in docs/SEARCH.md §4's order: unsolved (not flown), collision, all
    arrived, deadlock (the rest), so that the four counts sum to the episodes."""
    unsolved = sum(1 for e in eps if not e["planned"])
    collision = sum(1 for e in eps if e["planned"] and e["collisions"] > 0)
    arrived = sum(1 for e in eps if e["planned"] and e["collisions"] == 0 and
                  e["arrived"] == e["drones"])
    return arrived, len(eps) - unsolved - collision - arrived, unsolved, collision


def check_rates(name, summary, counts, n):
    """Warns when the per-episode counts disagree with the summary's rates."""
    for key, count in zip(("all_arrived_rate", "deadlock_rate", "unsolved_rate", "collision_rate"),
                          counts):
        if key in summary and n and abs(summary[key] * n - count) > 1e-6:
            print("fleet_report: %s: %s %s x %d episodes != %d counted" % (
                name, key, summary[key], n, count), file=sys.stderr)


def rows_for(out, name, cbs_lines):
    """Table rows for one run: (method, fields...)."""
    summary = load(os.path.join(out, name + ".json")) or {}
    eps = lines(os.path.join(out, name + ".jsonl"))
    method = name.rsplit("-", 1)[1]
    if summary.get("did_not_finish"):
        return [[method, "—", "did not finish in %d s" % summary["cap_s"]] + ["—"] * 6]
    opt = {e["episode"]: e.get("optimal_cost") for e in cbs_lines}
    done = [e for e in eps if e["arrived"] == e["drones"]]
    n = len(eps)
    cost = sum(e["team_cost"] for e in done)
    bound = sum(e["lower_bound"] for e in done)
    charged = sum(e["charged_cost"] for e in eps)
    bound_all = sum(e["lower_bound"] for e in eps)
    both = [e for e in done if opt.get(e["episode"]) is not None]
    at_opt = sum(1 for e in both if e["team_cost"] == opt[e["episode"]])
    counts = outcomes(eps)
    check_rates(name, summary, counts, n)
    arrived = sum(e["arrived"] for e in eps)
    drones = sum(e["drones"] for e in eps)
    if method == "planner":
        timing = "first plan %s, all %s (CPU, median)" % (
            fmt_ms(summary.get("planner_median_first_cpu_ms")),
            fmt_ms(summary.get("planner_median_cpu_ms")))
        if summary.get("planner_max_first_cpu_ms", 0) > 2 * summary.get("planner_median_first_cpu_ms", 1):
            timing += ", first plan max %s" % fmt_ms(summary.get("planner_max_first_cpu_ms"))
    elif method == "bounded":
        flown = [e for e in eps if "plan_cost" in e]
        timing = "%s median, %s max (CPU); cost / proven bound %s, max %s; within w %s, unproven %s" % (
            fmt_ms(summary.get("focal_median_cpu_ms")), fmt_ms(summary.get("focal_max_cpu_ms")),
            ratio(sum(e["plan_cost"] for e in flown), sum(e["proven_bound"] for e in flown)),
            "%.3f" % max(e["proven_suboptimality"] for e in flown)
            if flown and all("proven_suboptimality" in e for e in flown) else "—",
            summary.get("focal_within_weight", "—"), summary.get("focal_unproven", "—"))
    else:
        steps = sum(e["steps"] for e in eps)
        timing = "%s per step (median episode / mean steps)" % fmt_ms(
            summary["median_episode_ms"] / max(1e-9, steps / max(1, n)))
        if summary.get("gridlock_repair"):
            timing += "; %d gridlock repairs (%d failed)" % (
                summary.get("gridlock_repairs", 0), summary.get("gridlock_repairs_failed", 0))
    label = {"fleet": "search (fleet rule)", "bounded": "bounded CBS (w %s)" % summary.get(
        "focal_weight", "?")}.get(method, method)
    row = [label, str(n), f"{arrived / drones:.4f}" if drones else "—", "/".join(map(str, counts)),
           ratio(cost, bound), ratio(charged, bound_all),
           (ratio(sum(e["team_cost"] for e in both), sum(opt[e["episode"]] for e in both)) +
            f" ({len(both)})") if both else "—",
           f"{at_opt}/{len(both)}" if both else "—", timing]
    rows = [row]
    if method == "planner" and cbs_lines and "optimal_status" in cbs_lines[0]:
        solved = [e for e in cbs_lines if e.get("optimal_cost") is not None]
        cb = sum(e["lower_bound"] for e in solved)
        cc = sum(e["optimal_cost"] for e in solved)
        rows.append(["exact CBS", str(n),
                     f"{len(solved) / n:.4f} (tasks)" if n else "—",
                     "%d/—/%d/—" % (len(solved), n - len(solved)), ratio(cc, cb), "—",
                     "1.000 (%d)" % len(solved) if solved else "—",
                     "—", "%s median, %s max (CPU; not flown)" % (
                         fmt_ms(summary.get("optimal_median_cpu_ms", summary.get("optimal_median_ms"))),
                         fmt_ms(summary.get("optimal_max_cpu_ms", summary.get("optimal_max_ms"))))])
    return rows


def main():
    out, doc = sys.argv[1], sys.argv[2]
    run = load(os.path.join(out, "run.json")) or {}
    names = sorted(f[:-5] for f in os.listdir(out)
                   if f.endswith(".json") and f[:-5].rsplit("-", 1)[-1] in ORDER)
    def key(name):
        m = re.match(r"(.*)-(\d+)-(\w+)$", name)
        return (m.group(1), int(m.group(2)), ORDER.index(m.group(3)))
    names.sort(key=key)
    table = ["| map | drones | method | episodes | goal rate | all arrived / deadlock / unsolved / "
             "collision (episodes) | cost / lower bound (complete episodes) | cost / lower bound "
             "(all episodes, step limit charged) | cost / optimum (tasks compared) | at the optimum "
             "| time |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for name in names:
        mp, n, _ = key(name)
        cbs = lines(os.path.join(out, f"{mp}-{n}-planner.jsonl"))
        for r in rows_for(out, name, cbs):
            table.append("| %s | %d | %s |" % (mp, n, " | ".join(r)))
    cbs_ms = run.get("cbs_ms", "?")
    text = [BEGIN, "",
            "Run %s, %s s wall on %s (%s cores, load %s while other work ran), %s episodes per "
            "aoba43 / near-grid20 row (seed 1), planner budget %s ms CPU per task, CBS limits %s ms CPU "
            "per task. Commands: `%s` and the exact `skylane-eval` line of every row in "
            "`build/fleet-results/*.cmd`." % (
                run.get("date", "?"), run.get("wall_s", "?"), run.get("cpu", "?"),
                run.get("cores", "?"), run.get("load", "?"), run.get("episodes", "?"),
                run.get("planner_ms", "?"), cbs_ms, "tools/bench/fleet_bench.sh"),
            "", *table, "", END]
    with open(doc) as f:
        body = f.read()
    block = "\n".join(text)
    if BEGIN in body:
        body = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda m: block, body, flags=re.S)
    else:
        body = body.rstrip("\n") + "\n\n" + block + "\n"
    with open(doc, "w") as f:
        f.write(body)
    print("\n".join(table))


if __name__ == "__main__":
    main()
