#!/usr/bin/python3
"""Two policies' team costs task by task, from `skylane-eval --per-episode` files of the same
tasks (same map, drones, seed and episodes): on the tasks both finished with every drone
arrived, how often the second is above, equal to or below the first, and its total team cost
over the first's. Used to check an empirical (rollout) bound against the exact best response
(run_experiment.py --bound-kind): the best response is optimal for drone 0, so the rollout is
never below it on a task both finished. Standard library only.

  /usr/bin/python3 tools/experiment/bound_per_task.py EXACT.jsonl ROLLOUT.jsonl
"""
import json
import sys


def read(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def done(e):
    return e["arrived"] == e["drones"]


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    first, second = read(argv[0]), read(argv[1])
    if len(first) != len(second) or any(
            a.get("starts") != b.get("starts") or a.get("goals") != b.get("goals")
            for a, b in zip(first, second)):
        sys.exit("%s and %s are not the same tasks" % (argv[0], argv[1]))
    both = [(a, b) for a, b in zip(first, second) if done(a) and done(b)]
    above = sum(1 for a, b in both if b["team_cost"] > a["team_cost"])
    below = sum(1 for a, b in both if b["team_cost"] < a["team_cost"])
    total_a = sum(a["team_cost"] for a, _ in both)
    total_b = sum(b["team_cost"] for _, b in both)
    print("%d tasks; finished: first %d, second %d, both %d; on those the second is above the "
          "first on %d, equal on %d, below on %d; team cost %d / %d = %s" % (
              len(first), sum(map(done, first)), sum(map(done, second)), len(both), above,
              len(both) - above - below, below, total_b, total_a,
              "%.4f" % (total_b / total_a) if total_a else "n/a"))
    return 1 if below else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
