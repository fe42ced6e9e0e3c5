#!/usr/bin/python3
"""skylane-learner --distil rollout on near-grid9: the distillation's counts in summary.json add
up (every --distil-every-th episode of each round labelled, the teacher flying the others), two
runs with the same seed write the same weights, --distil none writes the weights of a run without
the flag, and bad values or companion flags without --distil rollout are refused with a message
naming the flag; the label filters (--distil-min-gain, --distil-anchor, --distil-greedy-only,
--distil-search-base) show in the summary with their counts. Standard library only."""
import json
import os
import shutil
import subprocess
import sys

LEARNER, WORK = sys.argv[1], sys.argv[2]
BASE = ["--local", "--map", "near-grid9", "--drones", "3", "--rounds", "2",
        "--episodes-per-round", "90", "--seed", "4", "--checkpoint-every", "0",
        "--eval-episodes", "30", "--no-optimal", "--hidden", "32", "--mask", "neighbors",
        "--learn-starts", "50"]
DISTIL = BASE + ["--teacher", "best-response", "--teacher-episodes", "90",
                 "--teacher-every-round", "--distil", "rollout", "--distil-every", "3",
                 "--distil-weight", "5", "--distil-margin", "0.5"]
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def run(out, args):
    return subprocess.run([LEARNER, *args, "--out", out], capture_output=True, text=True,
                          timeout=300)


def weights(out):
    with open(os.path.join(out, "marl-sa.weights"), "rb") as f:
        return f.read()


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
a, b = os.path.join(WORK, "a"), os.path.join(WORK, "b")
ra = run(a, DISTIL)
check(ra.returncode == 0, "the distilled run exits 0" + (
    "" if ra.returncode == 0 else " (%d: %s)" % (ra.returncode, ra.stderr[-500:])))
if ra.returncode == 0:
    with open(os.path.join(a, "summary.json")) as f:
        m = json.load(f)["methods"]["marl-sa"]
    d, t = m.get("distil", {}), m.get("teacher", {})
    check(d.get("source") == "rollout" and d.get("every") == 3 and d.get("depth") == 1,
          "summary names the distillation's settings (%s)" % d)
    check(d.get("weight") == 5 and d.get("margin") == 0.5,
          "--distil-weight and --distil-margin set the large-margin loss")
    # Episodes 0, 3, ..., 87 of each of the 2 rounds: 30 a round.
    check(d.get("episodes") == 60, "every 3rd episode of each round is labelled (%s)"
          % d.get("episodes"))
    check(t.get("episodes", 0) + t.get("unsolved", 0) == 120,
          "the teacher flies the other 2 x 60 episodes (%s + %s)"
          % (t.get("episodes"), t.get("unsolved")))
    check(0 < d.get("disagreements", 0) < d.get("labels", 0),
          "some of the labels correct the learner (%s of %s)"
          % (d.get("disagreements"), d.get("labels")))
    rb = run(b, DISTIL)
    check(rb.returncode == 0 and weights(a) == weights(b),
          "the same seed writes the same weights")

# The filters: --distil-min-gain with --distil-anchor, --distil-greedy-only and
# --distil-search-base are named in the summary with their counts, and change the weights.
if ra.returncode == 0:
    f = os.path.join(WORK, "f")
    rf = run(f, DISTIL + ["--distil-min-gain", "1", "--distil-anchor", "--distil-greedy-only",
                          "--distil-search-base"])
    check(rf.returncode == 0, "the filtered run exits 0" + (
        "" if rf.returncode == 0 else " (%d: %s)" % (rf.returncode, rf.stderr[-500:])))
    if rf.returncode == 0:
        with open(os.path.join(f, "summary.json")) as fh:
            df = json.load(fh)["methods"]["marl-sa"].get("distil", {})
        check(df.get("min_gain") == 1 and df.get("anchor") is True
              and df.get("greedy_only") is True and df.get("search_base") is True,
              "summary names the filters (%s)" % df)
        check(df.get("unlabelled", 0) > 0 and df.get("labels", 0) > 0,
              "explored decisions are left unlabelled, the others labelled (%s, %s)"
              % (df.get("unlabelled"), df.get("labels")))
        check(df.get("anchored", -1) >= 0, "the anchored labels are counted (%s)"
              % df.get("anchored"))
        check(weights(f) != weights(a), "the filters change what the learner learns")

# --distil none is the run without the flag, byte for byte.
c, e = os.path.join(WORK, "c"), os.path.join(WORK, "e")
rc, re_ = run(c, BASE), run(e, BASE + ["--distil", "none"])
check(rc.returncode == 0 and re_.returncode == 0 and weights(c) == weights(e),
      "--distil none writes the weights of a run without it")
if rc.returncode == 0:
    with open(os.path.join(c, "summary.json")) as f:
        check("distil" not in json.load(f)["methods"]["marl-sa"],
              "a run without distillation has no distil entry")

REFUSED = [
    (["--distil", "teacher"], "--distil: expected none or rollout, got 'teacher'"),
    (["--distil", "rollout", "--distil-every", "0"], "--distil-every"),
    (["--distil", "rollout", "--distil-depth", "5"], "--distil-depth"),
    (["--distil", "rollout", "--distil-weight", "-1"], "--distil-weight"),
    (["--distil", "rollout", "--distil-margin", "-0.5"], "--distil-margin"),
    (["--distil-every", "2"], "--distil-every needs --distil rollout"),
    (["--distil-weight", "3"], "--distil-weight needs --distil rollout"),
    (["--distil-min-gain", "1"], "--distil-min-gain needs --distil rollout"),
    (["--distil-anchor"], "--distil-anchor needs --distil rollout"),
    (["--distil-greedy-only"], "--distil-greedy-only needs --distil rollout"),
    (["--distil-search-base"], "--distil-search-base needs --distil rollout"),
    (["--distil", "rollout", "--distil-min-gain", "-1"], "--distil-min-gain"),
    (["--distil", "rollout", "--distil-anchor"], "--distil-anchor needs --distil-min-gain"),
    (["--distil", "rollout", "--distil-min-gain", "1", "--distil-depth", "2"],
     "--distil-min-gain compares depth-1 rollouts: not with --distil-depth 2"),
    (["--distil", "rollout", "--distil-weight", "3", "--demo-weight", "4"],
     "--distil-weight 3.000000 and --demo-weight 4.000000 set the same large-margin loss"),
    (["--distil", "rollout", "--distil-margin", "1", "--margin", "2"],
     "--distil-margin 1.000000 and --margin 2.000000 set the same large-margin loss"),
]
for extra, message in REFUSED:
    r = run(os.path.join(WORK, "refused"), BASE + extra)
    said = r.stderr + r.stdout
    check(r.returncode != 0 and message in said,
          "refused: %s (exit %d, says '%s')" % (" ".join(extra), r.returncode,
                                                said.strip().splitlines()[-1] if said.strip()
                                                else ""))
r = subprocess.run([LEARNER, "--server", "127.0.0.1:1", "--server", "127.0.0.1:2", "--rooms", "2",
                    "--distil", "rollout", "--out", os.path.join(WORK, "rooms")],
                   capture_output=True, text=True, timeout=60)
check(r.returncode != 0 and "not with --rooms > 1" in r.stderr,
      "--distil with --rooms 2 is refused (%s)" % r.stderr.strip()[-120:])

if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("all checks passed")
