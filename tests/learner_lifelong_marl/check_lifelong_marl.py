#!/usr/bin/python3
"""skylane-learner --local --mode lifelong --method marl-sa on aoba43 (10 drones, 60 orders per
1,000 steps, seed 5, 2 rounds x 6 episodes of 2,000 steps, 3 held-back evaluation episodes):

- no collision in any training episode or evaluation row (the shield);
- the round-1 network flown by drone 0 among fleet-rule drones delivers at least 0.85 x what
  drone 0 delivers under the fleet rule on the same episodes, and more than twice what drone 0
  delivers flying random legal moves through the same shield;
- a team of copies keeps at least 0.9 x the fleet rule's deliveries;
- the fleet-rule row is skylane-eval --mode lifelong --policy search on the same episodes (so the
  learned rows are measured on the baselines' episodes);
- every row has its per-episode deliveries, and the learned rows their ratio to the fleet rule
  (x_fleet) with the paired standard error;
- the weights' metadata names the lifelong encoder; the input size is the same with 4 drones;
- --eval-last-round evaluates the last round's rows only; --deviation-margin 1000 keeps every
  learned drone on the fleet rule's moves (no deviation; the team row is the fleet row episode by
  episode), margin 0 does not;
- --fleet-cost 2 charges the learner's deviations (fleet_cost_steps counted, 0 without it) and
  trains another network than --fleet-cost 0, with no collision;
- bad combinations are refused with a message naming the flag.

Usage: check_lifelong_marl.py BIN_DIR WORK_DIR   (standard library only)
"""
import json
import struct
import subprocess
import sys
from pathlib import Path

bin_dir, work = Path(sys.argv[1]), Path(sys.argv[2])
work.mkdir(parents=True, exist_ok=True)
failures = []


def expect(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


learner = str(bin_dir / "skylane-learner")
common = ["--map", "aoba43", "--drones", "10", "--horizon", "2000", "--order-rate", "60"]
out = work / "run"
r = subprocess.run([learner, "--local", "--mode", "lifelong", "--method", "marl-sa", "--seed", "5",
                    "--rounds", "2", "--episodes-per-round", "6", "--train-horizon", "2000",
                    "--eval-episodes", "3", "--eval-seed", "77", "--out", str(out)] + common,
                   capture_output=True, text=True, timeout=240)
expect(r.returncode == 0, f"learner exits 0: {r.stderr[-400:]}")
if r.returncode == 0:
    m = json.loads((out / "summary.json").read_text())["methods"]["marl-sa"]
    ev = m["eval"]
    expect(len(m["training"]) == 12, f"12 training episodes ({len(m['training'])})")
    expect(all(t["collisions"] == 0 for t in m["training"]), "no collision in training")
    for name, row in ev.items():
        expect(row["collisions"] == 0, f"{name}: no collision ({row['collisions']})")
    fleet0 = ev["fleet"]["drone0_deliveries"]
    learned = ev["round1_drone"]["seat_deliveries"]
    rand = ev["random_drone"]["seat_deliveries"]
    expect(fleet0 > 10, f"drone 0 delivers under the fleet rule ({fleet0})")
    expect(learned >= 0.85 * fleet0,
           f"learned drone 0 delivers {learned} >= 0.85 x the fleet rule's drone 0 ({fleet0})")
    expect(learned > 2 * rand, f"learned drone 0 delivers {learned} > 2 x a random drone ({rand})")
    expect(ev["round1_drone"]["deviations"] > 0 and ev["round1_drone"]["shield_refused"] > 0,
           "the learned drone leaves the fleet rule and the shield refuses some of its moves "
           f"({ev['round1_drone']['deviations']}, {ev['round1_drone']['shield_refused']})")
    for team in ("round1_team", "round2_team"):
        expect(ev[team]["deliveries"] >= 0.9 * ev["fleet"]["deliveries"],
               f"{team} delivers {ev[team]['deliveries']} >= 0.9 x the fleet rule's "
               f"{ev['fleet']['deliveries']}")
    # The learner's other drones fly the plain fleet rule: when skylane-eval has a gridlock
    # repair on top of it, compare with the repair off.
    helptext = subprocess.run([str(bin_dir / "skylane-eval"), "--help"], capture_output=True,
                              text=True, timeout=60).stdout
    plain = ["--gridlock-repair", "off"] if "--gridlock-repair" in helptext else []
    e = subprocess.run([str(bin_dir / "skylane-eval"), "--mode", "lifelong", "--policy", "search",
                        "--episodes", "3", "--seed", "77", "--json", "--quiet"] + common + plain,
                       capture_output=True, text=True, timeout=240, check=True)
    base = json.loads(e.stdout.strip().splitlines()[-1])
    for f in ("deliveries", "mean_service_steps", "steps", "orders_released",
              "longest_stuck_steps"):
        expect(ev["fleet"][f] == base[f], f"fleet row {f}: {ev['fleet'][f]} = eval {base[f]}")
    # Every learned row is compared with the fleet rule on the same episodes, paired.
    for name, row in ev.items():
        expect(row["episode_deliveries"] and sum(row["episode_deliveries"]) == row["deliveries"]
               and len(row["episode_deliveries"]) == 3, f"{name}: per-episode deliveries")
        if name != "fleet":
            ratio = row["deliveries"] / ev["fleet"]["deliveries"]
            expect(abs(row["x_fleet"] - ratio) < 1e-9 and row["x_fleet_paired_se"] >= 0,
                   f"{name}: x_fleet {row['x_fleet']} = {ratio}, se {row['x_fleet_paired_se']}")
    blob = (out / "marl-sa.weights").read_bytes()
    expect(blob[:8] == b"SKYDQN01", "weights magic")
    (length,) = struct.unpack_from("<Q", blob, 12)
    meta = json.loads(blob[20:20 + length])
    expect(meta["encoder"] == "lifelong-v1" and meta["input_size"] == m["input_size"],
           f"metadata: {meta}")
    r4 = subprocess.run([learner, "--local", "--mode", "lifelong", "--method", "marl-sa",
                         "--map", "aoba43", "--drones", "4", "--rounds", "1",
                         "--episodes-per-round", "1", "--train-horizon", "200", "--horizon", "200",
                         "--eval-episodes", "1", "--out", str(work / "four")],
                        capture_output=True, text=True, timeout=120)
    expect(r4.returncode == 0, "4 drones: exits 0")
    if r4.returncode == 0:
        m4 = json.loads((work / "four" / "summary.json").read_text())["methods"]["marl-sa"]
        expect(m4["input_size"] == m["input_size"],
               f"input size {m4['input_size']} with 4 drones = {m['input_size']} with 10")

# --deviation-margin: a margin no Q can clear keeps every learned drone on the fleet rule's moves,
# so the team row is the fleet row; --eval-last-round evaluates the last round's rows only.
short = [learner, "--local", "--mode", "lifelong", "--method", "marl-sa", "--seed", "5",
         "--episodes-per-round", "2", "--train-horizon", "1000", "--eval-episodes", "2",
         "--eval-seed", "77", "--eval-last-round"] + common
for margin in ("0", "1000"):
    r = subprocess.run(short + ["--rounds", "2", "--deviation-margin", margin, "--out", str(work / f"m{margin}")],
                       capture_output=True, text=True, timeout=240)
    expect(r.returncode == 0, f"--deviation-margin {margin}: exits 0 {r.stderr[-300:]}")
    if r.returncode != 0:
        continue
    ev = json.loads((work / f"m{margin}" / "summary.json").read_text())["methods"]["marl-sa"]["eval"]
    expect(sorted(ev) == ["fleet", "random_drone", "round2_drone", "round2_team"],
           f"--eval-last-round: rows {sorted(ev)}")
    dev = ev["round2_team"]["deviations"] + ev["round2_drone"]["deviations"]
    same = ev["round2_team"]["episode_deliveries"] == ev["fleet"]["episode_deliveries"]
    if margin == "0":
        expect(dev > 0, f"margin 0: the learned drones leave the fleet rule ({dev} deviations)")
    else:
        expect(dev == 0 and same and ev["round2_team"]["decisions"] > 0,
               f"margin {margin}: no deviation ({dev}) among {ev['round2_team']['decisions']} "
               f"decisions, team = fleet rule per episode ({same})")

# --fleet-cost: the learner's deviations are charged what they cost the others over the
# lookahead, and that charge is in its reward (the network trained with it is another one).
fc = {}
for cost in ("0", "2"):
    r = subprocess.run([learner, "--local", "--mode", "lifelong", "--method", "marl-sa",
                        "--seed", "5", "--rounds", "1", "--episodes-per-round", "6",
                        "--train-horizon", "2000", "--eval-episodes", "1", "--eval-seed", "77",
                        "--fleet-cost", cost, "--out", str(work / f"fc{cost}")] + common,
                       capture_output=True, text=True, timeout=240)
    expect(r.returncode == 0, f"--fleet-cost {cost}: exits 0 {r.stderr[-300:]}")
    if r.returncode == 0:
        m = json.loads((work / f"fc{cost}" / "summary.json").read_text())["methods"]["marl-sa"]
        fc[cost] = (sum(abs(t["fleet_cost_steps"]) for t in m["training"]),
                    sum(t["deviations"] for t in m["training"]),
                    (work / f"fc{cost}" / "marl-sa.weights").read_bytes(),
                    all(row["collisions"] == 0 for row in m["eval"].values()))
if len(fc) == 2:
    expect(fc["0"][0] == 0 and fc["2"][0] > 0 and fc["2"][1] > 0,
           f"fleet cost counted only with the flag ({fc['0'][0]}, {fc['2'][0]} over "
           f"{fc['2'][1]} deviations)")
    expect(fc["0"][2] != fc["2"][2], "--fleet-cost 2 trains another network than 0")
    expect(fc["0"][3] and fc["2"][3], "--fleet-cost: no collision")

lifelong = ["--mode", "lifelong"]
for bad, word in ((lifelong + ["--method", "marl-sa"], "--local"),
                  (["--local"] + lifelong + ["--method", "marl-sa,search"], "one at a time"),
                  (["--local"] + lifelong + ["--method", "marl-sa", "--teacher", "best-response"],
                   "--teacher"),
                  (["--local"] + lifelong + ["--method", "marl-sa", "--paper"], "--paper"),
                  (["--local"] + lifelong + ["--method", "search", "--team-share", "0.5"],
                   "--team-share"),
                  (["--local", "--method", "marl-sa", "--step-cost", "0.1"], "--mode lifelong"),
                  (["--local"] + lifelong + ["--method", "marl-sa", "--team-share", "2"],
                   "--team-share"),
                  (["--local"] + lifelong + ["--method", "search", "--fleet-cost", "1"],
                   "--fleet-cost"),
                  (["--local"] + lifelong + ["--method", "search", "--eval-last-round"],
                   "--eval-last-round"),
                  (["--local", "--method", "marl-sa", "--deviation-margin", "1"],
                   "--mode lifelong")):
    r = subprocess.run([learner, "--map", "aoba43", "--out", str(work / "bad")] + bad,
                       capture_output=True, text=True, timeout=60)
    expect(r.returncode != 0 and word in (r.stdout + r.stderr),
           f"refused: {' '.join(bad)} (says {word!r})")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("learner lifelong marl-sa: all checks passed")
