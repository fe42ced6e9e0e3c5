#!/usr/bin/env python3
"""The viewer page against a LIVE room: skylane-server --http-port serves the page and a room
flown by a paced Python agent (one step every 40 ms); headless Chromium opens /?room=live and must
draw the drones, see them move, follow the room's step counter and log no JavaScript error. A
screenshot is kept. Also: GET /rooms lists the room with its step.

Usage: check_live_viewer.py BIN_DIR SOURCE_DIR WORK_DIR   (Debian's /usr/bin/python3: protobuf)
"""
import json
import re
import shutil
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

bin_dir, src, work = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
work.mkdir(parents=True, exist_ok=True)
sys.path.insert(0, str(src / "client/python"))
import example_agent  # noqa: E402
from skylane_client import SkylaneParallelEnv  # noqa: E402

failures = []


def expect(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        failures.append(what)


config = work / "rooms.json"
config.write_text(json.dumps({"rooms": [{"name": "live", "map": "aoba18", "num_drones": 3,
                                          "seed": 4, "step_timeout_ms": 2000}]}))
server = subprocess.Popen([str(bin_dir / "skylane-server"), "--port", "0", "--http-port", "0",
                           "--config", str(config)], stdout=subprocess.PIPE,
                          stderr=open(work / "server.log", "w"), text=True)
try:
    port = int(re.search(r"listening on [0-9.]+:(\d+)", server.stdout.readline()).group(1))
    http = re.search(r"viewer at (http://[0-9.]+:\d+/)", server.stdout.readline()).group(1)

    flown = {"episode": -1, "step": 0, "steps": 0}
    stop = threading.Event()

    def fly():  # the example agent's shortest-path rule, one step every 40 ms
        env = SkylaneParallelEnv("127.0.0.1", port, "live", 3, "paced-agent")
        cache = {}
        while not stop.is_set():
            observations, _ = env.reset()
            flown["episode"] += 1
            flown["step"] = 0
            while env.agents and not stop.is_set():
                actions = {a: example_agent.greedy_action(env, observations[a], cache)
                           for a in env.agents}
                observations, _, _, _, _ = env.step(actions)
                flown["step"] += 1
                flown["steps"] += 1
                time.sleep(0.04)
        env.close()

    agent = threading.Thread(target=fly, daemon=True)
    agent.start()
    deadline = time.time() + 30
    while flown["steps"] < 5 and time.time() < deadline:
        time.sleep(0.05)
    expect(flown["steps"] >= 5, "the paced agent flies the room")

    rooms = json.loads(urllib.request.urlopen(http + "rooms", timeout=10).read())["rooms"]
    expect(len(rooms) == 1 and rooms[0]["name"] == "live" and rooms[0]["map"] == "aoba18"
           and rooms[0]["running"] and rooms[0]["step"] >= 0, f"GET /rooms: {rooms}")

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    expect(chromium is not None, "chromium is installed (scripts/setup.sh)")
    if chromium:
        base = [chromium, "--headless", "--no-sandbox", "--disable-gpu"]
        budget = ["--virtual-time-budget=3000"]  # virtual time; the stream arrives in real time
        status = {}
        for attempt in range(3):  # a loaded machine may start Chromium too late for the timeout
            r = subprocess.run(base + budget + ["--dump-dom", http + "?room=live"], capture_output=True,
                               text=True, timeout=120)
            at = dict(flown)
            m = re.search(r'<div id="status"[^>]*>', r.stdout)
            status = dict(re.findall(r'data-([a-z-]+)="([^"]*)"', m.group(0))) if m else {}
            if int(status.get("live-steps", "0")) > 10:
                break
        print("   viewer status:", status, "agent at", at)
        expect(status.get("errors") == "0", "live viewer: no JavaScript error")
        expect(status.get("room") == "live" and status.get("rooms") == "1",
               "live viewer: the room list and the followed room")
        expect(status.get("drones") == "3" and status.get("max-drawn") == "3",
               "live viewer: 3 drones drawn")
        expect(int(status.get("live-steps", "0")) > 10, "live viewer: steps arrive as the room runs")
        expect(int(status.get("moves", "0")) >= 3, "live viewer: the drones move on the canvas")
        # The step counter follows the room: the page shows the latest step it received (or the
        # one before, mid-animation) of an episode the agent flew.
        step, live_step = int(status.get("step", "-1")), int(status.get("live-step", "-2"))
        expect(0 <= live_step - step <= 1, f"live viewer: drawn step {step} follows the stream's "
               f"{live_step}")
        expect(0 <= int(status.get("live-episode", "-1")) <= at["episode"],
               "live viewer: the episode is the room's")
        shot = work / "live-viewer.png"
        subprocess.run(base + budget + ["--window-size=1360,900", f"--screenshot={shot}", http + "?room=live"],
                       capture_output=True, timeout=120)
        expect(shot.exists() and shot.stat().st_size > 10000, f"live viewer: screenshot {shot}")
    stop.set()
    agent.join(timeout=10)
finally:
    server.terminate()
    server.wait(timeout=10)

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("live viewer: all checks passed")
