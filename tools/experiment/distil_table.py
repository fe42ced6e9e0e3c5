#!/usr/bin/python3
"""The distillation table of docs/results/distillation.md: run_experiment.py results (one
results.json per setting), round by round, greedy and with the rollout, next to each round's
bound, and the 3-drone targets judged for the greedy networks. Standard library only.

  /usr/bin/python3 tools/experiment/distil_table.py NAME=DIR/results.json [NAME=...]
"""
import json
import sys

MAPS = ["near-grid9", "aoba18", "near-grid20", "aoba43"]  # the experiment's order


def fmt(x):
    return "n/a" if x is None else "%.3f" % x


def fmt_bound(r):
    """A round's bound: the exact one as before; an empirical (rollout) bound of run_experiment.py
    --bound-kind rollout|auto as "≈1.234 (rollout)", never in the form of an exact one."""
    if r.get("bound_rollout") is None:
        return fmt(r.get("bound"))
    rollout = "≈%s (rollout)" % fmt(r["bound_rollout"])
    return rollout if r.get("bound") is None else "%s (exact); %s" % (fmt(r["bound"]), rollout)


LEGEND = ("≈x (rollout): an empirical bound where the exact one is not there (run_experiment.py "
          "--bound-kind rollout|auto): drone 0 flown with the decision-time rollout against the "
          "round's frozen others; an achieved cost, so an upper bound on the best response, not a "
          "lower bound. The targets are judged against exact bounds only.")


def rows(name, path):
    with open(path) as f:
        data = json.load(f)
    out = []
    for key, cell in sorted(data.items()):
        m = cell["methods"].get("marl-sa")
        if not m:
            continue
        rounds = m["rounds"]
        repeats = len(m["cost_ratio_per_repeat"])
        cells = []
        for r in rounds:
            ro = r.get("rollout") or {}
            cells.append("%s (%.4f, %.4f) / %s / %s" % (
                fmt(r["cost_ratio"]), r["goal_rate"], r["collision_rate"],
                fmt(ro.get("cost_ratio")), fmt_bound(r)))
        dep = m.get("rollout") or {}
        cells.append("%s (%.4f, %.4f) / %s" % (fmt(m["cost_ratio"]), m["goal_rate"],
                                               m["collision_rate"], fmt(dep.get("cost_ratio"))))
        r1, last = rounds[0], rounds[-1]
        met1 = (r1.get("bound") is not None and r1["cost_ratio"] <= r1["bound"] + 0.01
                and r1["goal_rate"] >= 0.999 and r1["collision_rate"] == 0)
        below = r1.get("bound") is not None and last["cost_ratio"] < r1["bound"]
        out.append("| %s | %s | %d | %s | %s | %s |" % (
            cell["map"], name, repeats, " | ".join(cells), "met" if met1 else "missed",
            "yes" if below else "no"))
    return out


def main(argv):
    if not argv:
        sys.exit(__doc__)
    n = None
    body = []
    for order, item in enumerate(argv):
        name, sep, path = item.partition("=")
        if not sep:
            sys.exit("expected NAME=results.json, got '%s'" % item)
        for r in rows(name, path):
            body.append((MAPS.index(r.split(" | ")[0][2:]) if r.split(" | ")[0][2:] in MAPS
                         else len(MAPS), order, r))
            n = r.count("|") - 1
    body = [r for _, _, r in sorted(body)]
    rounds = (n - 6) if n else 3
    head = ["map", "setting", "repeats"] + [
        "round %d: greedy (goal, collisions) / rollout / bound" % (k + 1) for k in range(rounds)
    ] + ["deployed: greedy (goal, collisions) / rollout", "round-1 target (greedy)",
         "last round < bound 1 (greedy)"]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    print("\n".join(body))
    if any("≈" in r for r in body):
        print("\n" + LEGEND)


if __name__ == "__main__":
    main(sys.argv[1:])
