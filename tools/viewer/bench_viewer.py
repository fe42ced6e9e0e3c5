#!/usr/bin/env python3
"""Page load and frame times of the viewer in headless Chromium at 10, 100 and 1,000 drones.

Records one episode per size with skylane-eval (the fleet planner on a generated road map),
opens each in tools/viewer/index.html?replay=...&bench=N and prints the page's own figures
(performance.now(), real time: the replay is read with a synchronous request so that the DOM is
dumped after the measurement: navigation to the first drawn frame, then the median and p95 of N
frames drawn at evenly spaced times of the episode; a frame is one draw() call: map, drones,
Marey strip and side panels, with Chromium's software canvas). Usage (standard library only):

    python3 tools/viewer/bench_viewer.py [BIN_DIR] [WORK_DIR]
"""
import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

root = Path(__file__).resolve().parents[2]
bin_dir = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "build/bin"
work = Path(sys.argv[2]) if len(sys.argv) > 2 else Path("/tmp/skylane-viewer-bench")
work.mkdir(parents=True, exist_ok=True)
chromium = shutil.which("chromium") or shutil.which("chromium-browser")
if not chromium:
    sys.exit("bench_viewer: needs chromium")

SIZES = [(10, 1000), (100, 1000), (1000, 10000)]  # drones, road-map nodes
FRAMES = 60


def run(*args):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=900)
    if r.returncode != 0:
        sys.exit(f"{args[0]} failed: {r.stderr[-2000:]}")
    return r


rows = []
for drones, nodes in SIZES:
    road = work / f"road{nodes}.json"
    if not road.exists():
        run(bin_dir / "skylane-map", "generate", "--kind", "road", "--nodes", nodes, "--seed", 3,
            "-o", road)
    rec = work / f"planner-{drones}.jsonl"
    if not rec.exists():
        run(bin_dir / "skylane-eval", "--map", road, "--policy", "planner", "--drones", drones,
            "--episodes", 1, "--seed", 1, "--record", rec, "--quiet", "--json")
    steps = sum(1 for line in rec.open() if line.startswith('{"actions"'))
    page = (root / "tools/viewer/index.html").as_uri()
    t0 = time.time()
    r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu",
                        "--allow-file-access-from-files", "--window-size=1360,900",
                        "--dump-dom",
                        f"{page}?replay={rec.as_uri()}&play=0&bench={FRAMES}"],
                       capture_output=True, text=True, timeout=900)
    wall = time.time() - t0
    m = re.search(r'<div id="status"[^>]*>', r.stdout)
    s = dict(re.findall(r'data-([a-z0-9-]+)="([^"]*)"', m.group(0))) if m else {}
    row = {"drones": drones, "nodes": nodes, "steps": steps,
           "replay_mb": round(rec.stat().st_size / 1e6, 1), "load_ms": s.get("bench-load-ms"),
           "frame_median_ms": s.get("bench-median-ms"), "frame_p95_ms": s.get("bench-p95-ms"),
           "errors": s.get("errors"), "chromium_wall_s": round(wall, 1)}
    rows.append(row)
    print(json.dumps(row), flush=True)
