#!/usr/bin/env python3
"""Replay files end to end: record with skylane-eval, check through the World (and catch a
tampered file), render still and animated SVG, and play the file in the viewer page in headless
Chromium (drones drawn, steps advancing, no JavaScript error; a screenshot is kept).

Usage: check_viewer.py BIN_DIR SOURCE_DIR WORK_DIR   (standard library only)
"""
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

bin_dir, src, work = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
work.mkdir(parents=True, exist_ok=True)
failures = []


def expect(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


def run(*args, **kw):
    return subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=120, **kw)


rec = work / "search.jsonl"
r = run(bin_dir / "skylane-eval", "--map", "aoba18", "--policy", "search", "--drones", "3",
        "--episodes", "5", "--seed", "1", "--record", rec, "--quiet", "--json")
expect(r.returncode == 0 and rec.exists(), "skylane-eval --record writes a replay")
lines = rec.read_text().splitlines()
header = json.loads(lines[0])
expect(header["format"] == "skylane.replay.v1" and len(header["nodes"]) == 18, "header: format, map")

# A DRP world records too: header rules "drp", every step with each drone's DRP point; it checks.
drp_rec = work / "drp.jsonl"
r = run(bin_dir / "skylane-eval", "--rules", "drp", "--map", src / "maps" / "drp" / "map_3x3",
        "--policy", "search", "--drones", "2", "--episodes", "3", "--seed", "2", "--record", drp_rec,
        "--quiet", "--json")
expect(r.returncode == 0 and drp_rec.exists(), "skylane-eval --rules drp --record writes a replay")
if drp_rec.exists():
    drp_lines = drp_rec.read_text().splitlines()
    drp_header = json.loads(drp_lines[0])
    drp_step = next(json.loads(l) for l in drp_lines if '"t":' in l)
    expect(drp_header["rules"] == "drp" and "drp_speed" in drp_header
           and len(drp_step["drp"]) == 2, "DRP header and per-step DRP points")
    r = run(bin_dir / "skylane-replay", "check", drp_rec)
    expect(r.returncode == 0 and "3/3 episodes identical" in r.stdout, "check: DRP 3/3 identical")

r = run(bin_dir / "skylane-replay", "check", rec)
expect(r.returncode == 0 and "5/5 episodes identical" in r.stdout, "check: 5/5 identical")

# A tampered recording: drone 1 somewhere else at one step. The check must name it.
bad = work / "tampered.jsonl"
out, done = [], False
for line in lines:
    j = json.loads(line)
    if not done and j.get("t") == 4 and "drones" in j:
        j["drones"][1][0] = (j["drones"][1][0] + 1) % 18
        done = True
    out.append(json.dumps(j))
bad.write_text("\n".join(out) + "\n")
r = run(bin_dir / "skylane-replay", "check", bad)
expect(r.returncode == 1 and re.search(r"episode 0 step 4: drone 1", r.stdout) is not None,
       "check: a tampered step is found (" + r.stdout.strip().splitlines()[-1] + ")")

# Malformed input is refused with file and line.
junk = work / "junk.jsonl"
junk.write_text(lines[0] + "\n" + "[" * 50 + "\n")
r = run(bin_dir / "skylane-replay", "check", junk)
expect(r.returncode == 1 and "junk.jsonl:2" in r.stderr, "check: deep nesting refused by line")

still, anim = work / "still.svg", work / "animated.svg"
r1 = run(bin_dir / "skylane-render", rec, "-o", still, "--episode", "1")
r2 = run(bin_dir / "skylane-render", rec, "-o", anim, "--episode", "1", "--animate")
expect(r1.returncode == 0 and still.read_text().startswith("<svg"), "render: still SVG")
expect(r2.returncode == 0 and anim.read_text().count('attributeName="cx"') == 3,
       "render: animated SVG moves 3 drones")

# The learner records every N-th training episode; the file replays identically.
learn = work / "learn"
r = run(bin_dir / "skylane-learner", "--local", "--map", "near-grid9", "--drones", "3", "--rounds",
        "1", "--episodes-per-round", "30", "--eval-episodes", "10", "--record-every", "10",
        "--seed", "2", "--out", learn)
expect(r.returncode == 0, "skylane-learner --record-every runs" + ("" if r.returncode == 0 else r.stderr[-500:]))
lrec = learn / "marl-sa.replay.jsonl"
r = run(bin_dir / "skylane-replay", "check", lrec)
expect(r.returncode == 0 and "3/3 episodes identical" in r.stdout,
       "learner recording: episodes 0, 10, 20 replay identically (" + r.stdout.strip() + ")")
if lrec.exists():
    eps = [json.loads(line)["episode"] for line in lrec.read_text().splitlines() if '"episode"' in line[:12]]
    expect(eps == [0, 10, 20], f"learner recording: episodes {eps}")

chromium = shutil.which("chromium") or shutil.which("chromium-browser")
expect(chromium is not None, "chromium is installed (scripts/setup.sh)")
if chromium:
    page = (src / "tools/viewer/index.html").as_uri()
    base = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--allow-file-access-from-files",
            "--virtual-time-budget=4000"]

    def status(url):
        r = run(*base, "--dump-dom", url)
        m = re.search(r'<div id="status"[^>]*>', r.stdout)
        return dict(re.findall(r'data-([a-z-]+)="([^"]*)"', m.group(0))) if m else {}

    s = status(f"{page}?replay={rec.as_uri()}&speed=10")
    print("   viewer status:", s)
    expect(s.get("errors") == "0", "viewer: no JavaScript error")
    expect(s.get("max-drawn") == "3" and s.get("drones") == "3", "viewer: 3 drones drawn")
    expect(int(s.get("step", "0")) > 0, "viewer: the step counter advances while playing")
    paused = status(f"{page}?replay={rec.as_uri()}&play=0")
    expect(paused.get("step") == "0" and paused.get("drawn") == "3", "viewer: paused stays at 0")
    if drp_rec.exists():  # a DRP recording: drones drawn at their DRP points, mid-episode
        d = status(f"{page}?replay={drp_rec.as_uri()}&play=0&t=1")
        print("   DRP viewer status:", d)
        expect(d.get("errors") == "0" and d.get("rules") == "drp" and d.get("drawn") == "2",
               "viewer: a DRP recording plays, 2 drones drawn")
    # A lifelong recording: the orders, each drone's current order and the deliveries chart. The
    # page's counts at a time must equal those counted here from the file's order events (the
    # reset's at time 0, a step's at its t) and, at the end, the eval's own summary.
    ll = work / "lifelong.jsonl"
    r = run(bin_dir / "skylane-eval", "--map", "aoba43", "--mode", "lifelong", "--policy",
            "search", "--drones", "10", "--horizon", "1500", "--order-rate", "40", "--episodes",
            "1", "--seed", "3", "--record", ll, "--quiet", "--json")
    expect(r.returncode == 0 and ll.exists(), "skylane-eval --mode lifelong --record")
    if ll.exists():
        summary = json.loads(r.stdout.strip().splitlines()[-1])
        rows = [json.loads(x) for x in ll.read_text().splitlines()]
        start = next(x for x in rows if "episode" in x)
        steps = [x for x in rows if "t" in x]

        def counted(k):  # (arrived, delivered, open, carried) at time k
            events = [(0, e) for e in start["start_orders"]]
            events += [(x["t"], e) for x in steps if x["t"] <= k for e in x["orders"]]
            done = {e[1] for _, e in events if e[0] in ("delivered", "dropped")}
            arrived = sum(1 for o in start["orders"] if o[0] <= k)
            delivered = sum(1 for _, e in events if e[0] == "delivered")
            owner = {}
            for _, e in events:
                if e[0] == "assigned" and e[1] not in done:
                    owner[e[1]] = e[2]
            return arrived, delivered, arrived - len(done), len(owner)

        for k in (900, 1500):
            v = status(f"{page}?replay={ll.as_uri()}&play=0&t={k}")
            print(f"   lifelong viewer status at t={k}:", v)
            got = tuple(int(v.get(f, "-1")) for f in
                        ("orders-arrived", "deliveries", "orders-open", "carrying"))
            expect(v.get("errors") == "0" and v.get("lifelong") == "1"
                   and got == counted(k) and int(v.get("chart-points", "0")) > 0,
                   f"viewer: lifelong counts at t={k} {got} = the file's {counted(k)}, chart drawn")
        expect(int(v.get("deliveries", "-1")) == summary["deliveries"]
               and abs(float(v.get("mean-service", "-1")) - summary["mean_service_steps"]) < 0.01,
               "viewer: deliveries and mean service at the end = skylane-eval's summary")
        shot3 = work / "viewer-lifelong.png"
        run(*base, "--window-size=1400,900", f"--screenshot={shot3}",
            f"{page}?replay={ll.as_uri()}&play=0&t=900")
        expect(shot3.exists() and shot3.stat().st_size > 10000, f"viewer: screenshot {shot3}")
    missing = status(f"{page}?replay={(work / 'nope.jsonl').as_uri()}")
    expect(missing.get("errors") == "1", "viewer: a missing replay is reported")
    # Two replays side by side on the same seed: search against the optimum, same episode.
    opt = work / "optimal.jsonl"
    r = run(bin_dir / "skylane-eval", "--map", "aoba18", "--policy", "optimal", "--drones", "3",
            "--episodes", "5", "--seed", "1", "--record", opt, "--quiet", "--json")
    expect(r.returncode == 0 and opt.exists(), "skylane-eval --record of the optimum")
    both = status(f"{page}?replay={rec.as_uri()}&compare={opt.as_uri()}&episode=2&play=0&t=3")
    print("   compare status:", both)
    expect(both.get("errors") == "0" and both.get("compared") == "2"
           and both.get("compared-drawn") == "3" and both.get("drawn") == "3",
           "viewer: a second replay beside the first, on the same episode")
    shot2 = work / "viewer-compare.png"
    run(*base, "--window-size=1600,900", f"--screenshot={shot2}",
        f"{page}?replay={rec.as_uri()}&compare={opt.as_uri()}&episode=2&play=0&t=6")
    expect(shot2.exists() and shot2.stat().st_size > 10000, f"viewer: screenshot {shot2}")
    png = work / "still.png"
    r = run(bin_dir / "skylane-render", rec, "-o", png, "--episode", "1")
    expect(r.returncode == 0 and png.exists() and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n",
           "render: PNG through headless chromium")
    shot = work / "viewer.png"
    run(*base, "--window-size=1360,900", f"--screenshot={shot}",
        f"{page}?replay={rec.as_uri()}&speed=30")
    expect(shot.exists() and shot.stat().st_size > 10000, f"viewer: screenshot {shot}")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("replay and viewer: all checks passed")
