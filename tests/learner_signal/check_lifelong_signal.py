#!/usr/bin/python3
"""skylane-learner --mode lifelong on SIGTERM and SIGINT: MARL-SA's learner stopped in training
and in its evaluation, and the search baseline, each exit with 128 + the signal within a bounded
time, say where they stopped, keep the rounds already trained (marl-sa.roundK.weights) and leave
no summary (an earlier run's summary.json in the folder is removed when a run starts). Lifelong
runs do not resume. Runs the real binary on aoba43; a few seconds."""
import os
import selectors
import shutil
import signal
import subprocess
import sys
import time

LEARNER, WORK = sys.argv[1], sys.argv[2]
COMMON = ["--local", "--mode", "lifelong", "--map", "aoba43", "--drones", "10", "--order-rate",
          "60", "--seed", "5"]


def stop_at(name, args, marker, sig):
    """Starts the learner, waits (up to 300 s) for a stderr line containing `marker`, sends `sig`;
    returns (exit code, stderr, out dir, seconds from the signal to the exit). The folder starts
    with a stale summary.json (an earlier run's), which the run must remove."""
    out = os.path.join(WORK, name)
    os.makedirs(out)
    with open(os.path.join(out, "summary.json"), "w") as f:
        f.write("{}\n")
    p = subprocess.Popen([LEARNER, *COMMON, *args, "--out", out], stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    sel = selectors.DefaultSelector()
    sel.register(p.stderr, selectors.EVENT_READ)
    text, found = b"", False
    deadline = time.time() + 300
    while not found and time.time() < deadline:
        if not sel.select(timeout=max(0.0, deadline - time.time())):
            break
        chunk = os.read(p.stderr.fileno(), 65536)
        if not chunk:
            break  # the learner closed stderr: it ended
        text += chunk
        found = marker.encode() in text
    sel.close()
    if not found or p.poll() is not None:
        p.kill()
        p.wait()
        print("FAIL: %s: the learner ended or never logged %r within 300 s, before %s:\n%s" % (
            name, marker, sig.name, text.decode(errors="replace")[-2000:]))
        sys.exit(1)
    t = time.time()
    p.send_signal(sig)
    try:
        _, err = p.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        p.kill()
        print("FAIL: %s: still running 300 s after %s" % (name, sig.name))
        sys.exit(1)
    return p.returncode, (text + err).decode(errors="replace"), out, time.time() - t


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    failures = []

    def expect(ok, what):
        if not ok:
            failures.append(what)
            print("FAIL:", what)

    def check(name, args, marker, sig, where):
        """stop_at, then: exit 128 + sig, the log names `where`, no summary in the folder.
        Returns the folder's files."""
        code, err, out, secs = stop_at(name, args, marker, sig)
        expect(code == 128 + sig, "%s, %s: exit %d, expected %d:\n%s" % (
            name, sig.name, code, 128 + sig, err[-2000:]))
        expect(where in err, "%s, %s: no %r in the log:\n%s" % (name, sig.name, where, err[-2000:]))
        files = sorted(os.listdir(out))
        expect("summary.json" not in files,
               "%s, %s: a summary is in the folder (written, or the stale one kept)" % (
                   name, sig.name))
        print("%s: %s -> exit %d after %.1f s" % (name, sig.name, code, secs))
        return files

    # MARL-SA stopped in its evaluation: one short round trained, a long evaluation; the trained
    # round's weights are kept.
    files = check("marl-sa-eval",
                  ["--method", "marl-sa", "--rounds", "1", "--episodes-per-round", "1",
                   "--train-horizon", "200", "--horizon", "5000", "--eval-episodes", "200"],
                  "evaluating on 200 held-back episodes", signal.SIGTERM,
                  "stopped by signal 15 in evaluation of fleet, episode ")
    expect("marl-sa.round1.weights" in files,
           "evaluation, SIGTERM: the trained round's weights are not kept: %s" % files)

    # MARL-SA stopped in round 1's training: no round finished, so no weights.
    files = check("marl-sa-train",
                  ["--method", "marl-sa", "--rounds", "2", "--episodes-per-round", "1000",
                   "--train-horizon", "2000", "--eval-episodes", "1"],
                  "round 1/2 episode 1/1000", signal.SIGINT,
                  "stopped by signal 2 in round 1/2, training episode ")
    expect(not any(f.endswith(".weights") for f in files),
           "training, SIGINT: weights written: %s" % files)

    # The search baseline.
    check("search", ["--method", "search", "--horizon", "5000", "--eval-episodes", "10000"],
          "the search baseline", signal.SIGTERM,
          "lifelong search baseline: stopped by signal 15 in episode ")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
