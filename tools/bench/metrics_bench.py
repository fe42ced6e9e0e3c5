#!/usr/bin/python3
"""What /metrics costs the server: 1,000 drones (ROOMS rooms of DRONES drones on a generated road
map, one skylane-drone process per room) fly while the server's CPU time is read from
/proc/PID/task/*/schedstat (nanoseconds) in three phases:

  fly      SECONDS without scraping: the server's CPU use while 1,000 drones fly;
  scrape   SECONDS with a GET /metrics every second (as Prometheus at scrape_interval 1s);
  cost     SCRAPES back-to-back GETs on the idle server (the drones stopped): CPU per scrape.

The figure is (CPU per scrape x 1 scrape/s) / (CPU per second while flying), the share of the
server's CPU that a 1 Hz scrape takes; the fly/scrape phases give the same figure as a (noisier)
direct difference. Not a test: run it on a quiet machine.

    /usr/bin/python3 tools/bench/metrics_bench.py [BIN_DIR] [--json]
    ROOMS=10 DRONES=100 SECONDS=10 SCRAPES=2000 ...  override the defaults
"""
import glob
import json
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "../../tests/service"))
from service_support import Server, get, stop_all  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "../.."))
BIN = next((a for a in sys.argv[1:] if not a.startswith("--")), os.path.join(ROOT, "build/bin"))
ROOMS = int(os.environ.get("ROOMS", 10))
DRONES = int(os.environ.get("DRONES", 100))
SECONDS = float(os.environ.get("SECONDS", 10))
SCRAPES = int(os.environ.get("SCRAPES", 2000))


def cpu_ns(pid):
    """CPU time of every thread of `pid` so far, nanoseconds."""
    total = 0
    for f in glob.glob("/proc/%d/task/*/schedstat" % pid):
        with open(f) as s:
            total += int(s.read().split()[0])
    return total


def steps(server):
    status, text = get(server.metrics_url())
    return sum(float(l.split()[-1]) for l in text.splitlines()
               if l.startswith("skylane_room_steps_total{"))


def main():
    work = tempfile.mkdtemp(prefix="skylane-metrics-bench-")
    road = os.path.join(work, "road.json")
    subprocess.run([os.path.join(BIN, "skylane-map"), "generate", "--kind", "road", "--nodes",
                    str(max(300, 3 * DRONES)), "--seed", "3", "-o", road], check=True,
                   stdout=subprocess.DEVNULL)
    config = os.path.join(work, "rooms.json")
    with open(config, "w") as f:
        json.dump({"limits": {"max_drones_per_room": DRONES},
                   "rooms": [{"name": "r%d" % i, "map": road, "num_drones": DRONES, "seed": i}
                             for i in range(ROOMS)]}, f)
    server = Server(BIN, work, ["--config", config, "--log-level", "warn"])
    drones = []
    try:
        for i in range(ROOMS):
            drones.append(subprocess.Popen(
                [os.path.join(BIN, "skylane-drone"), "--port", str(server.port), "--room",
                 "r%d" % i, "--drones", str(DRONES), "--log-level", "warn"],
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        time.sleep(3)  # every room claimed and flying
        pid = server.proc.pid
        url = server.metrics_url()
        size = len(get(url)[1])

        s0, c0, t0 = steps(server), cpu_ns(pid), time.time()
        time.sleep(SECONDS)
        s1, c1, t1 = steps(server), cpu_ns(pid), time.time()
        fly_cpu = (c1 - c0) / 1e9 / (t1 - t0)  # server CPU seconds per second
        fly_steps = (s1 - s0) / (t1 - t0)

        c2, t2 = cpu_ns(pid), time.time()
        n = 0
        while time.time() - t2 < SECONDS:
            get(url)
            n += 1
            time.sleep(max(0.0, t2 + n - time.time()))
        s3, c3, t3 = steps(server), cpu_ns(pid), time.time()
        scrape_cpu = (c3 - c2) / 1e9 / (t3 - t2)
        scrape_steps = (s3 - s1) / (t3 - t1)

        stop_all(drones)
        drones = []
        time.sleep(1)
        idle0, ti0 = cpu_ns(pid), time.time()
        time.sleep(1)
        idle_rate = (cpu_ns(pid) - idle0) / 1e9 / (time.time() - ti0)
        c4, t4 = cpu_ns(pid), time.time()
        for _ in range(SCRAPES):
            get(url)
        c5, t5 = cpu_ns(pid), time.time()
        per_scrape = ((c5 - c4) / 1e9 - idle_rate * (t5 - t4)) / SCRAPES
        result = {
            "rooms": ROOMS, "drones": ROOMS * DRONES, "metrics_bytes": size,
            "fly": {"server_cpu": round(fly_cpu, 4), "steps_per_s": round(fly_steps)},
            "fly_scraped_1hz": {"server_cpu": round(scrape_cpu, 4),
                                "steps_per_s": round(scrape_steps), "scrapes": n},
            "cpu_per_scrape_us": round(per_scrape * 1e6, 1),
            "share_of_server_cpu_at_1hz": per_scrape / fly_cpu if fly_cpu > 0 else None,
        }
        if "--json" in sys.argv:
            print(json.dumps(result))
        else:
            print("%d drones in %d rooms: server CPU %.1f%% of a core, %d steps/s (no scrape)" %
                  (ROOMS * DRONES, ROOMS, 100 * fly_cpu, fly_steps))
            print("  scraped at 1 Hz: server CPU %.1f%% of a core, %d steps/s (%d scrapes)" %
                  (100 * scrape_cpu, scrape_steps, n))
            print("  one scrape (%d bytes): %.1f us of server CPU -> %.4f%% of the server's CPU "
                  "at 1 Hz" % (size, per_scrape * 1e6, 100 * result["share_of_server_cpu_at_1hz"]))
    finally:
        stop_all(drones + [server.proc])


if __name__ == "__main__":
    main()
