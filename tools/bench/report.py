#!/usr/bin/python3
# Turns the result files of tools/bench/run_all.sh (one folder) into the Markdown figures of
# docs/BENCHMARKS.md: replaces the text between the results markers of that file.
# Run with Debian's /usr/bin/python3 (only the standard library is used).
import json
import os
import re
import sys

BEGIN = "<!-- results:begin (written by tools/bench/run_all.sh; do not edit by hand) -->"
END = "<!-- results:end -->"


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def load_lines(path):
    """A file of one JSON object per line (the bench tools' output)."""
    rows = []
    try:
        with open(path) as f:
            for line in f:
                line = line.strip()
                if line.startswith("{"):
                    rows.append(json.loads(line))
    except OSError:
        pass
    return rows


def command(out, name):
    try:
        with open(os.path.join(out, name + ".cmd")) as f:
            return f.read().strip()
    except OSError:
        return "(not run)"


def gbench(out, name):
    """Google Benchmark JSON -> {run_name: entry}, medians when repetitions were used."""
    data = load_json(os.path.join(out, name + ".json"))
    if not data:
        return {}, None
    runs = {}
    for b in data.get("benchmarks", []):
        if b.get("error_occurred"):
            continue
        agg = b.get("aggregate_name")
        if agg and agg != "median":
            continue
        key = b.get("run_name", b["name"])
        if agg == "median" or key not in runs:
            runs[key] = b
    return runs, data.get("context")


def find(runs, prefix, **args):
    """The run whose name starts with prefix and has every nodes:N/drones:M/... argument."""
    for name, b in runs.items():
        if not name.startswith(prefix + "/"):
            continue
        parts = dict(p.split(":", 1) for p in name.split("/")[1:] if ":" in p)
        if all(parts.get(k) == str(v) for k, v in args.items()):
            return b
    return None


def si(x, unit=""):
    if x is None:
        return "—"
    for div, suffix in ((1e9, " G"), (1e6, " M"), (1e3, " k")):
        if abs(x) >= div:
            return f"{x / div:.3g}{suffix}{unit}"
    return f"{x:.3g} {unit}".rstrip()


def us(ns):
    return "—" if ns is None else (f"{ns / 1000:.3g} µs" if ns >= 1000 else f"{ns:.3g} ns")


def machine(out):
    m = load_json(os.path.join(out, "machine.json")) or {}
    lines = ["| | |", "|---|---|"]
    for k in ("date", "commit", "cpu", "nproc", "memory", "kernel", "compiler", "build",
              "load_before", "load_after", "reruns", "torch", "blas"):
        if k in m:
            lines.append(f"| {k} | {m[k]} |")
    return "\n".join(lines)


def dqn_section(out):
    runs, _ = gbench(out, "dqn")
    torch = {r["name"]: r for r in load_lines(os.path.join(out, "dqn_torch.jsonl"))}
    lines = [
        "| map | input (nnz/state) | skylane updates/s (exact Adam) | PyTorch updates/s | ratio |"
        " skylane lazy Adam / default / paper updates/s | skylane dense path updates/s |"
        " skylane forwards/s | PyTorch forwards/s | ratio |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for m, name in ((0, "near-grid9"), (1, "aoba43")):
        ex = find(runs, "BM_DqnUpdate", map=m, variant=0)
        others = [find(runs, "BM_DqnUpdate", map=m, variant=v) for v in (1, 2, 3)]
        dense = find(runs, "BM_DenseUpdate", map=m)
        fwd = find(runs, "BM_DqnForward", map=m)
        t = torch.get(name, {})
        su = ex and ex.get("updates/s")
        tu = t.get("updates_per_s")
        sf = fwd and fwd.get("forwards/s")
        tf = t.get("forwards_per_s")
        inp = f"{int(ex['input'])} ({ex['nnz/state']:.1f})" if ex else "—"
        ratio_u = f"**{su / tu:.1f}×**" if su and tu else "—"
        ratio_f = f"**{sf / tf:.0f}×**" if sf and tf else "—"
        oth = " / ".join(si(o and o.get("updates/s")) for o in others)
        lines.append(
            f"| {name} | {inp} | {si(su)} | {si(tu)} | {ratio_u} | {oth} |"
            f" {si(dense and dense.get('updates/s'))} | {si(sf)} | {si(tf)} | {ratio_f} |")
    if torch:
        lines += ["", "PyTorch per wall-clock second (the machine is shared): " + "; ".join(
            f"{n}: {t.get('updates_per_wall_s', 0):.4g} updates/s, {t.get('forwards_per_wall_s', 0):.4g}"
            f" forwards/s, {t.get('os_threads', '?')} OS thread(s)" for n, t in torch.items()) + "."]
    ref = load_lines(os.path.join(out, "dqn_torch_refblas.jsonl"))
    if ref and torch.get("aoba43"):
        r, t = ref[0], torch["aoba43"]
        lines += ["", f"With Debian's default reference BLAS instead of OpenBLAS, PyTorch does "
                  f"{r['updates_per_s']:.4g} updates/s at aoba43 ({t['updates_per_s'] / r['updates_per_s']:.1f}× "
                  f"slower than with OpenBLAS): beating that would prove nothing."]
    lines += ["", "Commands: `" + command(out, "dqn") + "`; `" + command(out, "dqn_torch") + "`"]
    return "\n".join(lines)


def world_section(out):
    runs, _ = gbench(out, "world")
    lines = ["| map | nodes | 3 drones | 30 drones | 300 drones | ns per drone-step (3 / 30 / 300) |",
             "|---|---|---|---|---|---|"]
    for kind, label in ((1, "road"), (0, "near-grid")):
        for nodes in (43, 1000, 10000):
            cells, per = [], []
            for d in (3, 30, 300):
                b = find(runs, "BM_WorldStepRandom", nodes=nodes, drones=d, kind=kind)
                cells.append(si(b and b.get("drone_steps/s"), "/s") if b else "n/a")
                per.append(f"{1e9 / b['drone_steps/s']:.0f}" if b else "n/a")
            lines.append(f"| {label} | {nodes} | " + " | ".join(cells) + " | " + " / ".join(per) + " |")
    lines += ["", "Command: `" + command(out, "world") + "`"]
    return "\n".join(lines)


def search_section(out):
    runs, _ = gbench(out, "search")
    lines = ["| rule | nodes | drones | drone-steps/s | µs per drone-step | decision (Act) per drone |"
             " goal rate | collisions/episode | Dijkstra ms/episode |",
             "|---|---|---|---|---|---|---|---|---|"]
    for rule, label in ((1, "improved (default)"), (0, "paper")):
        for nodes in (43, 1000, 10000):
            for d in (3, 30, 300):
                b = find(runs, "BM_SearchStep", nodes=nodes, drones=d, rule=rule)
                dec = find(runs, "BM_SearchDecision", nodes=nodes, drones=d, rule=rule)
                if not b and not dec:
                    continue
                def num(key, fmt):
                    v = b.get(key) if b else None
                    return "—" if v is None else format(v, fmt)

                lines.append(" | ".join([
                    f"| {label}", str(nodes), str(d),
                    si(b and b.get("drone_steps/s"), "/s"), ("—" if not b else format(1e6 / b["drone_steps/s"], ".3g")),
                    us(dec and dec.get("cpu_time")), num("goal_rate", ".2f"),
                    num("collisions/ep", ".2f"), num("dijkstra_ms/ep", ".3g")]) + " |")
    lines += ["", "Command: `" + command(out, "search") + "`"]
    return "\n".join(lines)


def paths_section(out):
    rows = load_lines(os.path.join(out, "paths.jsonl"))
    lines = ["| nodes | method | build | rows for min(300, nodes) goals | total | memory added (peak) |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        note = " (extrapolated)" if r.get("extrapolated") else ""
        lines.append(
            f"| {r['nodes']} | {'Floyd–Warshall' if r['method'] == 'fw' else 'Dijkstra (lazy)'} |"
            f" {r['build_ms']:.4g} ms{note} | {r['rows_ms']:.4g} ms | {r['total_ms']:.4g} ms{note} |"
            f" {r['peak_added_mib']:.3g} MiB{note} |")
    lines += ["", "Command: `" + command(out, "paths") + "` (one fresh process per row)"]
    return "\n".join(lines)


def generic_section(out, name, title):
    """Sections whose tools print one JSON object per line with a 'figure' and 'value'."""
    rows = load_lines(os.path.join(out, name + ".jsonl"))
    if not rows:
        reason = ""
        try:
            with open(os.path.join(out, name + ".skipped")) as f:
                reason = f.read().strip()
        except OSError:
            reason = "not run"
        return f"Not measured in this run: {reason}"
    keys = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(
            (f"{r[k]:.4g}" if isinstance(r.get(k), float) else str(r.get(k, ""))) for k in keys) + " |")
    lines += ["", "Command: `" + command(out, name) + "`"]
    return "\n".join(lines)


def train_section(out):
    rows = load_lines(os.path.join(out, "train.jsonl"))
    if not rows:
        return generic_section(out, "train", "training")
    lines = ["| map | mode | episodes | training s | s per 1,000 episodes | DQN updates | updates/s |",
             "|---|---|---|---|---|---|---|"]
    missing = []
    for r in rows:
        if "not_measured" in r:
            missing.append(f"{r['map']} {r['mode']}: {r['not_measured']}")
            continue
        lines.append(f"| {r['map']} | {r['mode']} | {r['episodes']} | {r['train_s']:.3g} |"
                     f" **{r['s_per_1000_episodes']:.3g}** | {r['updates']} | {r['updates_per_s']} |")
    if missing:
        lines += ["", "Not measured:", ""] + [f"- {m}" for m in missing]
    lines += ["", "Command: `" + command(out, "train") + "`"]
    return "\n".join(lines)


def net_section(out):
    rows = load_lines(os.path.join(out, "net.jsonl"))
    if not rows:
        return generic_section(out, "net", "network")
    lines = []
    pps = [r for r in rows if r["figure"].startswith("loopback")]
    threes = [r for r in rows if r["figure"].startswith("3-drone")]
    if threes:
        t0 = threes[0]
        lines += [
            f"**{t0['figure']}**: the same seeded episodes in process (World + SearchPolicy,"
            f" {t0['in_process_episodes_per_s']:.4g} episodes/s, step median"
            f" {t0['in_process_step_us_median']:.3g} µs, p99 {t0['in_process_step_us_p99']:.3g} µs)"
            " and over the server. *Added per step* = networked step time − in-process step time"
            " (median with median, p99 with p99). Target: ≤ 30 µs added per step (median).",
            "",
            "| clients × drones | busy polling | episodes/s | step median | step p99 |"
            " added per step, median | added, p99 | target | server CPU | clients' CPU |",
            "|---|---|---|---|---|---|---|---|---|---|"]
        for t in threes:
            busy = t.get("busy_poll_us", 0)
            added = t["added_us_per_step_median"]
            lines.append(
                f"| {t.get('clients', 3)} × {t.get('drones_per_client', 1)} |"
                f" {str(busy) + ' µs' if busy else 'off (default)'} |"
                f" {t['network_episodes_per_s']:.4g} | {t['network_step_us_median']:.4g} µs |"
                f" {t['network_step_us_p99']:.4g} µs | **{added:.4g} µs** |"
                f" {t['added_us_per_step_p99']:.4g} µs | {'met' if added <= 30 else 'missed'} |"
                f" {t['server_cpu_percent']:.3g} % | {t.get('clients_cpu_percent', float('nan')):.3g} % |")
        lines.append("")
    for pp in pps:
        how = "both sides busy-poll" if pp.get("busy_poll") else "blocking reads"
        lines += [f"Floor on this machine ({how}): a 16-byte TCP ping-pong between two threads over"
                  f" loopback takes {pp['rtt_us_median']:.3g} µs (median), {pp['rtt_us_p99']:.3g} µs"
                  " (p99) per round trip.", ""]
    bigs = [r for r in rows if r["figure"].startswith("100 ")]
    if bigs:
        lines += ["**One server, 100 drones over 10 clients** (1,000-node road map, one client thread "
                  "per client in one process):", "",
                  "| clients | seconds | steps | actions/s | step period median | p90 | p99 |"
                  " server CPU | clients' CPU |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for big in bigs:
            lines.append(
                f"| {big['figure'].split(', ')[-1]} | {big['seconds']:.3g} | {big['steps']} |"
                f" {big['actions_per_s']:.4g} | {big['step_us_median'] / 1000:.3g} ms |"
                f" {big['step_us_p90'] / 1000:.3g} ms | {big['step_us_p99'] / 1000:.3g} ms |"
                f" {big['server_cpu_percent']:.3g} % | {big.get('clients_cpu_percent', 0):.3g} % |")
        lines += ["", "CPU is % of one core (utime+stime from /proc/PID/stat for the server).", ""]
    lines.append("Command: `" + command(out, "net") + "`")
    return "\n".join(lines)


def main():
    out, doc = sys.argv[1], sys.argv[2]
    body = "\n\n".join([
        "### Machine and run\n\n" + machine(out),
        "### 1. DQN update and forward pass: skylane vs PyTorch (1 thread each)\n\n" + dqn_section(out),
        "### 2a. World stepping, random actions (drone-steps per second of CPU)\n\n" + world_section(out),
        "### 2b. World stepping with search drones, and one search decision\n\n" + search_section(out),
        "### 2c. ShortestPaths: Floyd–Warshall vs per-goal Dijkstra (road maps)\n\n" + paths_section(out),
        "### 3. Network cost (loopback)\n\n" + net_section(out),
        "### 4. Training wall time (MARL-SA, per 1,000 episodes)\n\n" + train_section(out),
    ])
    text = open(doc).read() if os.path.exists(doc) else f"# Benchmarks\n\n{BEGIN}\n{END}\n"
    if BEGIN not in text or END not in text:
        text += f"\n{BEGIN}\n{END}\n"
    pre, rest = text.split(BEGIN, 1)
    _, post = rest.split(END, 1)
    with open(doc, "w") as f:
        f.write(pre + BEGIN + "\n\n" + body + "\n\n" + END + post)
    print(f"report: wrote figures to {doc}")


if __name__ == "__main__":
    main()
