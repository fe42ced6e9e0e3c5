#!/usr/bin/python3
# The drone pods' init container (docker/k8s/drones.yaml): polls the server's /metrics until a
# gauge reaches a value (skylane_sessions >= 1: the learner is connected and claims drone 0 before
# any drone replica, all still waiting here, claims the lowest free drone), then exits 0; exits 1
# after --timeout seconds (the kubelet then restarts the init container).
import argparse
import re
import sys
import time
import urllib.request


def gauge(text, name):
    for line in text.splitlines():
        m = re.match(re.escape(name) + r"(?:\{[^}]*\})?\s+(\S+)$", line)
        if m:
            return float(m.group(1))
    return None


def main():
    ap = argparse.ArgumentParser(description="wait until a /metrics gauge reaches a value")
    ap.add_argument("--url", required=True, help="the server's /metrics URL")
    ap.add_argument("--metric", default="skylane_sessions", help="gauge to read")
    ap.add_argument("--at-least", type=float, default=1.0, help="value to wait for")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds before giving up")
    ap.add_argument("--interval", type=float, default=0.5, help="seconds between polls")
    a = ap.parse_args()
    deadline = time.monotonic() + a.timeout
    last = "no answer yet"
    while time.monotonic() < deadline:
        try:
            with urllib.request.urlopen(a.url, timeout=2) as r:
                value = gauge(r.read().decode("utf-8", "replace"), a.metric)
            if value is None:
                last = f"{a.url} has no {a.metric}"
            elif value >= a.at_least:
                print(f"wait_for_learner: {a.metric} = {value:g} >= {a.at_least:g}")
                return 0
            else:
                last = f"{a.metric} = {value:g}"
        except OSError as e:
            last = f"{a.url}: {e}"
        time.sleep(a.interval)
    print(f"wait_for_learner: gave up after {a.timeout:g} s ({last})", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
