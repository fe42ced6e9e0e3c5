#!/usr/bin/python3
"""tools/experiment/bound_per_task.py on small hand-written skylane-eval --per-episode files
(standard library only; well under a second). Checks:

* the same tasks: the summary line (tasks, finished, above / equal / below, team cost ratio),
  exit 0, and exit 1 when the second is below the first on a task;
* not the same tasks: the message names the task (its index and episode) and both values, for
  starts, goals and the episode field, and the two counts when they differ;
* a line that is not JSON, not an object or lacks a field: the message names the file and the
  line, and no Python traceback.

usage: check_bound_per_task.py SOURCE_DIR WORK_DIR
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
    src, work = sys.argv[1:3]
    tool = os.path.join(src, "tools/experiment/bound_per_task.py")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)

    def task(i, cost, arrived=2, starts=None, goals=None):
        return {"episode": i, "drones": 2, "arrived": arrived, "team_cost": cost,
                "starts": starts or [i, i + 1], "goals": goals or [i + 2, i + 3]}

    def write(name, episodes, raw=None):
        path = os.path.join(work, name)
        with open(path, "w") as f:
            for e in episodes:
                f.write(json.dumps(e) + "\n")
            if raw is not None:
                f.write(raw)
        return path

    def run(a, b):
        r = subprocess.run(["/usr/bin/python3", tool, a, b], capture_output=True, text=True,
                           timeout=60)
        if "Traceback" in r.stderr:
            fail("a traceback for %s %s:\n%s" % (a, b, r.stderr))
        return r.returncode, r.stdout + r.stderr

    exact = write("exact.jsonl", [task(0, 10), task(1, 12), task(2, 0, arrived=1)])
    above = write("above.jsonl", [task(0, 11), task(1, 12), task(2, 9)])
    rc, out = run(exact, above)
    want = ("3 tasks; finished: first 2, second 3, both 2; on those the second is above the first "
            "on 1, equal on 1, below on 0; team cost 23 / 22 = 1.0455")
    if rc != 0 or out.strip() != want:
        fail("same tasks: exit %d, %r; expected 0, %r" % (rc, out, want))
    below = write("below.jsonl", [task(0, 9), task(1, 12), task(2, 9)])
    rc, out = run(exact, below)
    if rc != 1 or "below on 1;" not in out:
        fail("second below the first: exit %d, %r" % (rc, out))

    for name, episodes, needle in (
            ("starts.jsonl", [task(0, 10), task(1, 12, starts=[7, 8]), task(2, 0)],
             "task 1 (episode 1): starts [1, 2] against [7, 8]"),
            ("goals.jsonl", [task(0, 10), task(1, 12), task(2, 0, goals=[0, 1])],
             "task 2 (episode 2): goals [4, 5] against [0, 1]"),
            ("episode.jsonl", [task(0, 10), dict(task(1, 12), episode=5), task(2, 0)],
             "task 1 (episode 1): episode 1 against 5"),
            ("short.jsonl", [task(0, 10), task(1, 12)], "3 tasks against 2")):
        path = write(name, episodes)
        rc, out = run(exact, path)
        if rc == 0 or "are not the same tasks: " + needle not in out:
            fail("%s: exit %d, %r; expected '%s'" % (name, rc, out, needle))

    for name, raw, needle in (("broken.jsonl", "{\"episode\": 1, \n", "line 2: not JSON"),
                              ("list.jsonl", "[1, 2]\n", "line 2: not a JSON object"),
                              ("field.jsonl", json.dumps({"episode": 1, "drones": 2}) + "\n",
                               "line 2: no arrived, team_cost")):
        path = write(name, [task(0, 10)], raw)
        rc, out = run(path, above)
        if rc == 0 or path + " " + needle not in out:
            fail("%s: exit %d, %r; expected '%s %s'" % (name, rc, out, path, needle))
    print("ok: bound_per_task.py's summary, mismatch and malformed-line messages")


if __name__ == "__main__":
    main()
