#!/usr/bin/python3
# Checks docker/docker-compose.yml and docker/Dockerfile without a Docker engine:
#  1. `docker-compose config -q` accepts the file;
#  2. every service command (after a docker/*.sh wrapper) names a binary that exists in build/bin
#     (or a script in the repo) and every --flag it passes is listed by that program's --help;
#  3. every COPY source of the Dockerfile exists, and the files the commands read are copied;
#  4. the demo can end by itself (`up --exit-code-from learner`: no other service ends first) and
#     room marl has a drone for the learner and for each drone replica.
# It does not run anything: scripts/container-demo.sh builds the image and runs it with podman.
# Uses /usr/bin/python3 (python3-yaml comes with Debian's docker-compose).
import argparse
import json
import os
import re
import subprocess
import sys

import yaml


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--docker-compose", default="docker-compose")
    a = ap.parse_args()
    compose = os.path.join(a.root, "docker", "docker-compose.yml")
    r = subprocess.run([a.docker_compose, "-f", compose, "config", "-q"], capture_output=True, text=True)
    if r.returncode != 0:
        fail(f"docker-compose config -q: {r.stderr.strip()}")
    print("ok: docker-compose config -q")
    doc = yaml.safe_load(open(compose))
    image_root = "/opt/skylane/"
    checked = 0
    for name, svc in doc["services"].items():
        cmd = svc.get("command")
        if not cmd:
            fail(f"service {name} has no command")
        if isinstance(cmd, str):
            cmd = cmd.split()
        if cmd[0] == "sh":
            # a wrapper of the image (docker/serve.sh, docker/learn.sh) that runs the rest
            wrapper = cmd[1]
            if not wrapper.startswith(image_root):
                fail(f"{name}: wrapper {wrapper} not under {image_root}")
            if not os.path.exists(os.path.join(a.root, wrapper[len(image_root):])):
                fail(f"{name}: wrapper {wrapper} does not exist in the repo")
            cmd = cmd[2:]
        if cmd[0] == "python3":
            script = cmd[1]
            if not script.startswith(image_root):
                fail(f"{name}: script {script} not under {image_root}")
            local = os.path.join(a.root, script[len(image_root):])
            if not os.path.exists(local):
                fail(f"{name}: {local} does not exist")
            prog = ["/usr/bin/python3", local]
            args = cmd[2:]
        else:
            exe = os.path.join(a.bin, cmd[0])
            if not os.access(exe, os.X_OK):
                fail(f"{name}: {cmd[0]} is not in {a.bin}")
            prog = [exe]
            args = cmd[1:]
        h = subprocess.run(prog + ["--help"], capture_output=True, text=True, timeout=30)
        if h.returncode != 0:
            fail(f"{name}: {' '.join(prog)} --help exited {h.returncode}")
        for flag in [x for x in args if x.startswith("--")]:
            if not re.search(re.escape(flag) + r"\b", h.stdout + h.stderr):
                fail(f"{name}: {cmd[0]} does not document {flag}")
        for value in args:
            if value.startswith(image_root):
                local = os.path.join(a.root, value[len(image_root):])
                if not os.path.exists(local):
                    fail(f"{name}: {value} maps to {local}, which does not exist")
        checked += 1
        print(f"ok: service {name}: {cmd[0]} accepts {[x for x in args if x.startswith('--')]}")
    # The demo ends with `up --exit-code-from learner`, which stops at the first service to exit:
    # nothing but the learner may end by itself (a finite --episodes would end first).
    if "learner" not in doc["services"]:
        fail("no learner service: `up --exit-code-from learner` needs one")
    for name, svc in doc["services"].items():
        cmd = svc["command"]
        if name != "learner" and "--episodes" in cmd and cmd[cmd.index("--episodes") + 1] != "0":
            fail(f"{name}: --episodes {cmd[cmd.index('--episodes') + 1]} ends before the learner")
    # Each drone replica claims one free drone after the learner took drone 0: room marl of the
    # config has 1 + replicas drones (docker/serve.sh resizes it for SKYLANE_DRONE_REPLICAS).
    rooms = json.load(open(os.path.join(a.root, "docker", "demo-rooms.json")))["rooms"]
    marl = [r for r in rooms if r["name"] == "marl"][0]
    drone = doc["services"]["drone"]
    env = {k: v for k, v in os.environ.items() if k != "SKYLANE_DRONE_REPLICAS"}
    r = subprocess.run([a.docker_compose, "-f", compose, "config"], capture_output=True, text=True,
                       env=env)
    resolved = yaml.safe_load(r.stdout)["services"]["drone"]  # ${SKYLANE_DRONE_REPLICAS:-2} -> 2
    replicas = int(resolved.get("deploy", {}).get("replicas", 1))
    per = int(drone["command"][drone["command"].index("--drones") + 1])
    if marl["num_drones"] != 1 + replicas * per:
        fail(f"room marl has {marl['num_drones']} drones, but the learner and {replicas} drone "
             f"replicas of {per} claim {1 + replicas * per}")
    print(f"ok: room marl = learner + {replicas} drone replicas x {per}; only the learner ends")
    dockerfile = open(os.path.join(a.root, "docker", "Dockerfile")).read()
    for src in re.findall(r"^COPY\s+(?!--from)(\S+)\s", dockerfile, re.M):
        if not os.path.exists(os.path.join(a.root, src)):
            fail(f"Dockerfile copies {src}, which does not exist")
    if "scripts/setup.sh" not in dockerfile:
        fail("the Dockerfile must use scripts/setup.sh, the README's set-up script")
    print(f"ok: {checked} services, Dockerfile sources present")


if __name__ == "__main__":
    main()
