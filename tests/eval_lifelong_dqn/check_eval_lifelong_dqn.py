#!/usr/bin/python3
"""skylane-eval --mode lifelong --policy dqn against skylane-learner's own evaluation.

Trains a tiny lifelong MARL-SA network (aoba43, 8 drones, seed 3, 2 rounds x 4 episodes of 1,000
steps, 2 held-back evaluation episodes of 800 steps, eval seed 41; under a second of training),
then flies each round's weights with skylane-eval on the same episodes (--seed 41):

- every drone flying it gives the learner's roundK_team row, --dqn-among-search (drone 0 only)
  its roundK_drone row: deliveries, collisions, steps, orders released, mean service steps, and
  the network's decisions, deviations from the fleet rule, moves the shield refused and the
  deliveries of the drones flying it;
- in every one of these rows the learned drones leave the fleet rule and the shield refuses some
  of their moves (so the rows test the network and the shield, not the rule alone);
- one-shot weights in --mode lifelong and lifelong weights in one-shot mode are refused with a
  message naming the file and the encoder found; so are lifelong weights on a map of another
  size, the one-shot network's rollout flags in lifelong mode, a --search-rule other than the
  weights' search_rule (the weights' own rule given is accepted and flies the same row), any
  non-zero --search-beta (the learner trains at the automatic detour scale; --search-beta 0 is
  accepted) and --gridlock-repair on (lifelong drones fly without the repair).

Usage: check_eval_lifelong_dqn.py BIN_DIR WORK_DIR   (standard library only)
"""
import json
import subprocess
import sys
from pathlib import Path

bin_dir, work = Path(sys.argv[1]), Path(sys.argv[2])
work.mkdir(parents=True, exist_ok=True)
learner, evaluator = str(bin_dir / "skylane-learner"), str(bin_dir / "skylane-eval")
failures = []


def expect(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


common = ["--map", "aoba43", "--drones", "8", "--horizon", "800", "--order-rate", "60"]
out = work / "lifelong"
r = subprocess.run([learner, "--local", "--mode", "lifelong", "--method", "marl-sa", "--seed", "3",
                    "--rounds", "2", "--episodes-per-round", "4", "--train-horizon", "1000",
                    "--eval-episodes", "2", "--eval-seed", "41", "--out", str(out)] + common,
                   capture_output=True, text=True, timeout=240)
expect(r.returncode == 0, f"learner exits 0: {r.stderr[-400:]}")
if r.returncode != 0:
    sys.exit(1)
marl = json.loads((out / "summary.json").read_text())["methods"]["marl-sa"]
ev, rule = marl["eval"], marl["search_rule"]
other_rule = "improved" if rule != "improved" else "fleet"


def fly(weights, *extra):
    return subprocess.run([evaluator, "--mode", "lifelong", "--policy", "dqn", "--weights",
                           str(weights), "--episodes", "2", "--seed", "41", "--json", "--quiet"]
                          + common + list(extra), capture_output=True, text=True, timeout=240)


for k in (1, 2):
    weights = out / f"marl-sa.round{k}.weights"
    # Round 2's team also names the weights' own rule and the automatic detour scale
    # (--search-rule as trained, --search-beta 0: accepted).
    team_extra = ["--search-rule", rule, "--search-beta", "0"] if k == 2 else []
    for row, extra in ((f"round{k}_team", team_extra),
                       (f"round{k}_drone", ["--dqn-among-search"])):
        e = fly(weights, *extra)
        expect(e.returncode == 0, f"{row}: skylane-eval exits 0: {e.stderr[-400:]}")
        if e.returncode != 0:
            continue
        got = json.loads(e.stdout.strip().splitlines()[-1])
        want = ev[row]
        for f in ("deliveries", "collisions", "steps", "orders_released", "mean_service_steps",
                  "longest_stuck_steps"):
            expect(got[f] == want[f], f"{row} {f}: eval {got[f]} = learner {want[f]}")
        dqn = got["dqn"]
        for f, g in (("decisions", "decisions"), ("deviations", "deviations"),
                     ("shield_refused", "shield_refused"),
                     ("network_deliveries", "seat_deliveries")):
            expect(dqn[f] == want[g], f"{row} {f}: eval {dqn[f]} = learner {g} {want[g]}")
        expect(dqn["encoder"] == "lifelong-v1", f"{row}: encoder {dqn['encoder']}")
        expect(want["deviations"] > 0 and want["shield_refused"] > 0,
               f"{row}: the learned drones deviate ({want['deviations']}) and the shield refuses "
               f"({want['shield_refused']})")


# Weights trained with --shield-lookahead H and --deviation-margin M fly with them: the metadata
# names both (shield_lookahead, deviation_margin) and skylane-eval reproduces the learner's rows
# (under the defaults, the map's longest edge + 2 and no margin, they differ).
tuned = work / "tuned"
r = subprocess.run([learner, "--local", "--mode", "lifelong", "--method", "marl-sa", "--seed", "3",
                    "--rounds", "2", "--episodes-per-round", "4", "--train-horizon", "1000",
                    "--eval-episodes", "2", "--eval-seed", "41", "--shield-lookahead", "20",
                    "--deviation-margin", "0.05", "--out", str(tuned)] + common,
                   capture_output=True, text=True, timeout=240)
expect(r.returncode == 0, f"tuned learner exits 0: {r.stderr[-400:]}")
if r.returncode == 0:
    tuned_ev = json.loads((tuned / "summary.json").read_text())["methods"]["marl-sa"]["eval"]
    for row, extra in (("round2_team", []), ("round2_drone", ["--dqn-among-search"])):
        e = fly(tuned / "marl-sa.round2.weights", *extra)
        expect(e.returncode == 0, f"tuned {row}: skylane-eval exits 0: {e.stderr[-400:]}")
        if e.returncode != 0:
            continue
        got = json.loads(e.stdout.strip().splitlines()[-1])
        dqn, want = got["dqn"], tuned_ev[row]
        expect(dqn["shield_lookahead"] == 20 and dqn["deviation_margin"] == 0.05,
               f"tuned {row}: flown with look-ahead {dqn['shield_lookahead']} and margin "
               f"{dqn['deviation_margin']} (trained with 20 and 0.05)")
        for f, g in (("deliveries", "deliveries"), ("decisions", "decisions"),
                     ("deviations", "deviations"), ("shield_refused", "shield_refused")):
            have = got[f] if f == "deliveries" else dqn[f]
            expect(have == want[g], f"tuned {row} {f}: eval {have} = learner {want[g]}")

# One-shot weights (a tiny one-shot MARL-SA run on near-grid9).
one = work / "oneshot"
r = subprocess.run([learner, "--local", "--map", "near-grid9", "--drones", "2", "--method",
                    "marl-sa", "--rounds", "1", "--episodes-per-round", "5", "--seed", "3",
                    "--out", str(one)], capture_output=True, text=True, timeout=120)
expect(r.returncode == 0, f"one-shot learner exits 0: {r.stderr[-400:]}")
lifelong_w, oneshot_w = out / "marl-sa.weights", one / "marl-sa.weights"
for args, words, what in (
        (["--mode", "lifelong", "--map", "near-grid9", "--drones", "2", "--weights",
          str(oneshot_w)], [str(oneshot_w), "tau-v1", "lifelong-v1"],
         "one-shot weights in --mode lifelong"),
        (["--map", "aoba43", "--drones", "8", "--weights", str(lifelong_w)],
         [str(lifelong_w), "lifelong-v1", "--mode lifelong"], "lifelong weights in one-shot mode"),
        (["--map", "near-grid9", "--drones", "2", "--weights", str(oneshot_w), "--others-weights",
          str(lifelong_w)], [str(lifelong_w), "lifelong-v1"],
         "lifelong --others-weights in one-shot mode"),
        (["--mode", "lifelong", "--map", "near-grid9", "--drones", "2", "--weights",
          str(lifelong_w)], [str(lifelong_w), "43 nodes", "9"], "lifelong weights on another map"),
        (["--mode", "lifelong", "--map", "aoba43", "--drones", "8", "--weights", str(lifelong_w),
          "--plan-depth", "2"], ["--plan-depth", "one-shot"], "--plan-depth in lifelong mode"),
        (["--mode", "lifelong", "--map", "aoba43", "--drones", "8", "--weights", str(lifelong_w),
          "--search-rule", other_rule],
         [str(lifelong_w), "search_rule", rule, "--search-rule says " + other_rule],
         "--search-rule other than the weights' in lifelong mode"),
        (["--mode", "lifelong", "--map", "aoba43", "--drones", "8", "--weights", str(lifelong_w),
          "--search-beta", "1.5"], [str(lifelong_w), "--search-beta", "drop --search-beta"],
         "--search-beta with lifelong weights"),
        (["--mode", "lifelong", "--map", "aoba43", "--drones", "8", "--weights", str(lifelong_w),
          "--gridlock-repair", "on"], ["--gridlock-repair on", "without the gridlock repair"],
         "--gridlock-repair on in lifelong mode"),
        (["--mode", "lifelong", "--map", "aoba43", "--drones", "8"], ["--weights"],
         "no --weights")):
    r = subprocess.run([evaluator, "--policy", "dqn", "--episodes", "1", "--quiet"] + args,
                       capture_output=True, text=True, timeout=60)
    said = r.stdout + r.stderr
    expect(r.returncode != 0 and all(w in said for w in words),
           f"refused: {what} (says {words}): {said.strip()[-300:]}")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("eval lifelong dqn: all checks passed")
