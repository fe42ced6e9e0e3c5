#!/usr/bin/python3
"""A real Prometheus (Debian's prometheus package) scrapes skylane-server's /metrics every second
while skylane-drone processes fly a room; its HTTP API must answer a positive
rate(skylane_room_steps_total[...]), and `promtool check metrics` must find no problem in a scrape.
Everything on loopback, ephemeral ports, every process ended on exit; about 15 s.

    check_prometheus.py BIN_DIR WORK_DIR
"""
import json
import os
import shutil
import subprocess
import sys
import time
import urllib.parse

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from service_support import Server, free_port, get, stop_all  # noqa: E402

BIN, WORK = sys.argv[1], sys.argv[2]


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


def main():
    prometheus, promtool = shutil.which("prometheus"), shutil.which("promtool")
    if not prometheus or not promtool:
        fail("prometheus and promtool (Debian's prometheus package) are not installed: "
             "run scripts/setup.sh")
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    rooms = os.path.join(WORK, "rooms.json")
    with open(rooms, "w") as f:
        json.dump({"rooms": [{"name": "a", "map": "near-grid9", "num_drones": 2, "seed": 3},
                             {"name": "b", "map": "aoba18", "num_drones": 3, "seed": 4}]}, f)
    procs = []
    server = Server(BIN, WORK, ["--config", rooms])
    procs.append(server.proc)
    try:
        for room, n in (("a", 2), ("b", 3)):
            log = open(os.path.join(WORK, "drone-%s.log" % room), "w")
            procs.append(subprocess.Popen(
                [os.path.join(BIN, "skylane-drone"), "--port", str(server.port), "--room", room,
                 "--drones", str(n), "--name", "drone-" + room], stdout=log, stderr=log))
        web = free_port()
        config = os.path.join(WORK, "prometheus.yml")
        with open(config, "w") as f:
            f.write("global:\n  scrape_interval: 1s\n  evaluation_interval: 1s\n"
                    "scrape_configs:\n  - job_name: skylane\n    static_configs:\n"
                    "      - targets: ['127.0.0.1:%d']\n" % server.metrics_port)
        prom_log = open(os.path.join(WORK, "prometheus.log"), "w")
        procs.append(subprocess.Popen(
            [prometheus, "--config.file=" + config,
             "--storage.tsdb.path=" + os.path.join(WORK, "tsdb"),
             "--web.listen-address=127.0.0.1:%d" % web, "--log.level=warn"],
            stdout=prom_log, stderr=prom_log))
        api = "http://127.0.0.1:%d" % web
        deadline = time.time() + 40
        while get(api + "/-/ready")[0] != 200:
            if time.time() > deadline or procs[-1].poll() is not None:
                fail("prometheus did not become ready; see " + prom_log.name)
            time.sleep(0.2)

        def query(expr):
            status, body = get(api + "/api/v1/query?query=" + urllib.parse.quote(expr))
            if status != 200:
                return []
            return json.loads(body)["data"]["result"]

        rate = 'rate(skylane_room_steps_total{room="a"}[5s])'
        value = 0.0
        while time.time() < deadline:
            result = query(rate)
            if result:
                value = float(result[0]["value"][1])
                if value > 0:
                    break
            time.sleep(0.5)
        up = query('up{job="skylane"}')
        print("prometheus: %s = %.1f steps/s; up = %s" %
              (rate, value, up[0]["value"][1] if up else "none"))
        if value <= 0:
            fail("Prometheus saw no positive step rate; server log:\n" + server.text()[-2000:])
        if not up or up[0]["value"][1] != "1":
            fail("the scrape target is not up: %s" % up)
        steps_b = query('sum(skylane_room_steps_total{room="b"})')
        if not steps_b or float(steps_b[0]["value"][1]) <= 0:
            fail("no steps of room b in Prometheus: %s" % steps_b)
        buckets = query("histogram_quantile(0.5, rate(skylane_step_duration_seconds_bucket[5s]))")
        if not buckets:
            fail("the step latency histogram gives no quantile")
        print("prometheus: median step latency %.6f s" % float(buckets[0]["value"][1]))

        status, text = get(server.metrics_url())
        if status != 200:
            fail("GET /metrics answered %d" % status)
        lint = subprocess.run([promtool, "check", "metrics"], input=text, capture_output=True,
                              text=True, timeout=30)
        print("promtool check metrics: exit %d, %r" % (lint.returncode, lint.stdout + lint.stderr))
        if lint.returncode != 0 or (lint.stdout + lint.stderr).strip():
            fail("promtool check metrics reported problems:\n" + lint.stdout + lint.stderr)
        print("PASS")
    finally:
        stop_all(list(reversed(procs)))


if __name__ == "__main__":
    main()
