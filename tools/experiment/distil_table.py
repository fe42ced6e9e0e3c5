#!/usr/bin/python3
"""The distillation table of docs/results/distillation.md: run_experiment.py results (one
results.json per setting), round by round, greedy and with the rollout, next to each round's
bound, and the 3-drone targets judged for the greedy networks. The table needs the standard
library only; --figure OUT.png also draws it (one panel per map: each setting's greedy cost ratio
round by round and deployed, solid, with the rollout dashed, and the round-1 bound dotted), which
needs matplotlib (Debian's /usr/bin/python3 has it).

  /usr/bin/python3 tools/experiment/distil_table.py [--figure OUT.png] NAME=DIR/results.json [NAME=...]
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


def series(path):
    """Per map of one results.json: the greedy and rollout cost ratios of rounds 1.. and the
    deployed team (None where not there), and the round-1 bound."""
    with open(path) as f:
        data = json.load(f)
    out = {}
    for cell in data.values():
        m = cell["methods"].get("marl-sa")
        if not m:
            continue
        rounds = m["rounds"]
        greedy = [r["cost_ratio"] for r in rounds] + [m["cost_ratio"]]
        rollout = [(r.get("rollout") or {}).get("cost_ratio") for r in rounds] + [
            (m.get("rollout") or {}).get("cost_ratio")]
        out[cell["map"]] = (greedy, rollout, rounds[0].get("bound"))
    return out


def figure(settings, out_png):
    """One panel per map: each setting's greedy line (solid) and rollout line (dashed) over rounds
    1.. and the deployed team, the round-1 bound dotted. settings: [(name, path)]."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        sys.exit("--figure needs matplotlib: run with Debian's /usr/bin/python3")
    per = [(name, series(path)) for name, path in settings]
    maps = [m for m in MAPS if any(m in s for _, s in per)]
    maps += sorted({m for _, s in per for m in s} - set(maps))
    if not maps:
        sys.exit("--figure: no MARL-SA results in %s" % ", ".join(p for _, p in settings))
    colors = {}  # one colour per setting name, whichever files it is in
    for name, _ in per:
        colors.setdefault(name, "C%d" % len(colors))
    fig, axes = plt.subplots(1, len(maps), figsize=(4.2 * len(maps), 3.6), squeeze=False)
    for ax, map_name in zip(axes[0], maps):
        bound_drawn = False
        for name, s in per:
            if map_name not in s:
                continue
            greedy, rollout, bound = s[map_name]
            labels = ["round %d" % (i + 1) for i in range(len(greedy) - 1)] + ["deployed"]
            x = list(range(len(greedy)))
            color = colors[name]
            ax.plot(x, greedy, "-o", color=color, label="%s: greedy" % name)
            pts = [(i, v) for i, v in zip(x, rollout) if v is not None]
            if pts:
                ax.plot([i for i, _ in pts], [v for _, v in pts], "--s", color=color,
                        label="%s: rollout" % name, alpha=0.8)
            if bound is not None and not bound_drawn:
                ax.axhline(bound, color="black", linestyle=":", label="round-1 bound")
                bound_drawn = True
            ax.set_xticks(x)
            ax.set_xticklabels(labels)
        ax.set_title(map_name)
        ax.set_ylabel("team cost / optimum")
        ax.grid(alpha=0.3)
    handles, names = [], []
    for ax in axes[0]:  # every setting and the bound once, whichever panel has them
        for h, label in zip(*ax.get_legend_handles_labels()):
            if label not in names:
                handles.append(h)
                names.append(label)
    fig.legend(handles, names, loc="lower center", ncol=min(4, len(names)), fontsize=8)
    fig.tight_layout(rect=(0, 0.08 + 0.04 * ((len(names) - 1) // 4), 1, 1))
    fig.savefig(out_png, dpi=90)
    print("wrote %s" % out_png, file=sys.stderr)


def main(argv):
    out_png = None
    if argv[:1] == ["--figure"]:
        if len(argv) < 2:
            sys.exit("--figure needs OUT.png")
        out_png, argv = argv[1], argv[2:]
    if not argv:
        sys.exit(__doc__)
    n = None
    body = []
    settings = []
    for order, item in enumerate(argv):
        name, sep, path = item.partition("=")
        if not sep:
            sys.exit("expected NAME=results.json, got '%s'" % item)
        settings.append((name, path))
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
    if out_png:
        figure(settings, out_png)


if __name__ == "__main__":
    main(sys.argv[1:])
