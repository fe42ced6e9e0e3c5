#!/usr/bin/python3
# Draws the learning curves of one skylane-learner --out folder (every METHOD.csv in it): goal
# rate and team cost against episodes, moving average, round boundaries dashed. Writes
# OUT/curves.png. Needs Debian's python3-matplotlib: run with /usr/bin/python3.
import argparse
import csv
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def moving_average(values, window):
    out, acc, q = [], 0.0, []
    for v in values:
        q.append(v)
        acc += v
        if len(q) > window:
            acc -= q.pop(0)
        out.append(acc / len(q))
    return out


def main():
    ap = argparse.ArgumentParser(description="plot the learning curves of a skylane-learner run")
    ap.add_argument("out", help="the learner's --out folder")
    ap.add_argument("--window", type=int, default=100, help="moving-average window (episodes)")
    ap.add_argument("-o", "--output", default=None, help="PNG to write (default OUT/curves.png)")
    a = ap.parse_args()
    files = sorted(glob.glob(os.path.join(a.out, "*.csv")))
    if not files:
        sys.exit(f"plot_run: no METHOD.csv in {a.out}")
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    for path in files:
        rows = list(csv.DictReader(open(path)))
        if not rows or "goal_rate" not in rows[0]:
            continue
        method = os.path.splitext(os.path.basename(path))[0]
        ep = [int(r["episode"]) for r in rows]
        goal = moving_average([float(r["goal_rate"]) for r in rows], a.window)
        cost_rows = [(int(r["episode"]), float(r["team_cost"])) for r in rows if r["all_arrived"] == "1"]
        ax1.plot(ep, goal, label=method)
        if cost_rows:
            ax2.plot([e for e, _ in cost_rows], moving_average([c for _, c in cost_rows], a.window),
                     label=method)
        rounds = [int(r["round"]) for r in rows]
        for i in range(1, len(rounds)):
            if rounds[i] != rounds[i - 1]:
                for ax in (ax1, ax2):
                    ax.axvline(ep[i], color="#999", ls="--", lw=0.8)
    ax1.set_title(f"goal rate (moving average, {a.window} episodes)")
    ax1.set_xlabel("episode")
    ax1.set_ylim(0, 1.02)
    ax2.set_title("team cost of episodes where every drone arrived")
    ax2.set_xlabel("episode")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend()
    fig.tight_layout()
    target = a.output or os.path.join(a.out, "curves.png")
    fig.savefig(target, dpi=100)
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
