#!/usr/bin/python3
"""Whether two runs of the experiment or the sweep gave the same results: every JSON and JSON-lines
file equal once the figures of time (keys naming seconds, "_s" or "_ms": train_seconds, wall_s,
plan_ms, ...) are left out, every other file byte for byte (curves, weights, checkpoints), the
same files in both folders; the learners' logs are not compared."""
import json
import os
import re

TIMING = re.compile(r"seconds|(^|_)m?s$")


def strip_timing(x):
    if isinstance(x, dict):
        return {k: strip_timing(v) for k, v in x.items() if not TIMING.search(k)}
    if isinstance(x, list):
        return [strip_timing(v) for v in x]
    return x


def read_json_or_lines(path):
    with open(path) as f:
        text = f.read()
    try:
        return [json.loads(text)]
    except ValueError:
        return [json.loads(line) for line in text.splitlines() if line.strip()]


def same_file(a, b):
    if a.endswith((".json", ".jsonl")):
        return strip_timing(read_json_or_lines(a)) == strip_timing(read_json_or_lines(b))
    with open(a, "rb") as fa, open(b, "rb") as fb:
        return fa.read() == fb.read()


def files(root, skip):
    out = set()
    for d, _, names in os.walk(root):
        for n in names:
            rel = os.path.relpath(os.path.join(d, n), root)
            if not skip(rel):
                out.add(rel)
    return out


def differences(a, b, skip=lambda rel: False):
    """The files that differ between folders a and b (or are in one only), [] when the same."""
    skip_all = lambda rel: skip(rel) or os.path.basename(rel) == "learner.log"
    fa, fb = files(a, skip_all), files(b, skip_all)
    out = ["only in %s: %s" % (a, r) for r in sorted(fa - fb)]
    out += ["only in %s: %s" % (b, r) for r in sorted(fb - fa)]
    out += ["differs: %s" % r for r in sorted(fa & fb)
            if not same_file(os.path.join(a, r), os.path.join(b, r))]
    return out
