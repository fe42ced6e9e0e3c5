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

FIELDS = ("arrived", "drones", "team_cost")  # what the comparison reads from each line


def read(path):
    """The file's episodes, one JSON object a line (blank lines skipped); a line that is not a
    JSON object with the fields above exits naming the file, the line and what is wrong."""
    episodes = []
    with open(path) as f:
        for n, line in enumerate(f, start=1):
            if not line.strip():
                continue
            try:
                e = json.loads(line)
            except ValueError as err:
                sys.exit("%s line %d: not JSON (%s): %.80s" % (path, n, err, line.strip()))
            if not isinstance(e, dict):
                sys.exit("%s line %d: not a JSON object: %.80s" % (path, n, line.strip()))
            missing = [k for k in FIELDS if k not in e]
            if missing:
                sys.exit("%s line %d: no %s (expected skylane-eval --per-episode lines)" % (
                    path, n, ", ".join(missing)))
            episodes.append(e)
    return episodes


def done(e):
    return e["arrived"] == e["drones"]


def mismatch(first, second):
    """Why two episode lists are not the same tasks (None when they are): the count, or the first
    task (its episode index) whose episode, starts or goals differ, with both values."""
    if len(first) != len(second):
        return "%d tasks against %d" % (len(first), len(second))
    for i, (a, b) in enumerate(zip(first, second)):
        for key in ("episode", "starts", "goals"):
            if a.get(key) != b.get(key):
                return "task %d (episode %s): %s %s against %s" % (
                    i, a.get("episode", i), key, a.get(key), b.get(key))
    return None


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    first, second = read(argv[0]), read(argv[1])
    why = mismatch(first, second)
    if why is not None:
        sys.exit("%s and %s are not the same tasks: %s" % (argv[0], argv[1], why))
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
