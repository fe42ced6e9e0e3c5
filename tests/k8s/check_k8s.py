#!/usr/bin/python3
# Checks the Kubernetes manifests (docker/k8s, a kustomize base) offline, with no cluster:
#  1. `kubectl kustomize docker/k8s` renders them;
#  2. every rendered object loads into the Kubernetes API models of the Python client
#     (python3-kubernetes): required fields present, and the model serialised back equals the
#     object, so a misspelt or misplaced field (which the models drop) fails;
#  3. the objects are the topology: the server Deployment and its Service, the drone Deployment,
#     the learner Job, the rooms ConfigMap, every reference (ConfigMap, PVC, Service selector and
#     target ports) resolving to a rendered object;
#  4. every container's command names a program of build/bin (or a script of the repo, after a
#     docker/*.sh wrapper) that documents each --flag it is given in --help, and every path it
#     names exists in the image (a repo file the Dockerfile copies, or a mounted ConfigMap key);
#  5. the probes: liveness GET /healthz and readiness GET /readyz on the port the server's
#     --metrics-port (or --http-port) opens, bound to all addresses (0.0.0.0: the kubelet probes
#     the pod IP), with Kubernetes' defaults (period 10 s, timeout 1 s, failure threshold 3);
#     terminationGracePeriodSeconds >= --drain-seconds; the clients reach the Service's ports;
#  6. room marl of the ConfigMap has a drone for the learner and for each drone replica, and every
#     container has CPU and memory requests and a memory limit;
#  7. the real server, started with the manifest's command (loopback, ports 0, the ConfigMap's
#     rooms), answers 200 on both probe paths, exposes the gauge the drones' init container waits
#     for on /metrics, and exits 0 on SIGTERM within the drain.
import argparse
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request

import yaml
from kubernetes import client as k8s

IMAGE_ROOT = "/opt/skylane/"
MODELS = {("v1", "ConfigMap"), ("v1", "Service"), ("v1", "PersistentVolumeClaim"),
          ("apps/v1", "Deployment"), ("batch/v1", "Job")}


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def ok(msg):
    print(f"ok: {msg}")


def flag(cmd, name, where):
    if name not in cmd:
        fail(f"{where}: the command has no {name}")
    return cmd[cmd.index(name) + 1]


def load_models(docs):
    api = k8s.ApiClient()
    for d in docs:
        key = (d.get("apiVersion"), d.get("kind"))
        if key not in MODELS:
            fail(f"unexpected object {key} {d.get('metadata', {}).get('name')}")
        try:
            model = api._ApiClient__deserialize(d, "V1" + d["kind"])
        except (ValueError, TypeError) as e:
            fail(f"{d['kind']} {d['metadata']['name']} does not load into V1{d['kind']}: {e}")
        back = api.sanitize_for_serialization(model)
        if back != d:
            fail(f"{d['kind']} {d['metadata']['name']}: fields the API model does not know "
                 f"(rendered {json.dumps(d, sort_keys=True)[:400]} ...; model "
                 f"{json.dumps(back, sort_keys=True)[:400]} ...)")
    ok(f"{len(docs)} objects load into the Kubernetes API models (client "
       f"{k8s.__version__ if hasattr(k8s, '__version__') else ''}) and serialise back unchanged")


def dockerfile_copies(root):
    text = open(os.path.join(root, "docker", "Dockerfile")).read()
    copies = []
    for src, dst in re.findall(r"^COPY\s+(?:--from=\S+\s+)?(\S+)\s+(\S+)", text, re.M):
        if dst.startswith(IMAGE_ROOT) and not src.startswith("/"):
            copies.append((dst[len(IMAGE_ROOT):].rstrip("/"), src.rstrip("/")))
    return copies


def check_command(cmd, where, a, copies, mounts):
    """Checks one container command; returns the command without its docker/*.sh wrapper."""
    if not isinstance(cmd, list) or not cmd:
        fail(f"{where}: no command")
    if cmd[0] == "sh":
        wrapper = cmd[1]
        if not wrapper.startswith(IMAGE_ROOT + "docker/"):
            fail(f"{where}: wrapper {wrapper} is not one of the image's docker/*.sh")
        if not os.path.exists(os.path.join(a.root, wrapper[len(IMAGE_ROOT):])):
            fail(f"{where}: wrapper {wrapper} is not in the repo")
        cmd = cmd[2:]
    if cmd[0] == "python3":
        script = cmd[1]
        if not script.startswith(IMAGE_ROOT):
            fail(f"{where}: script {script} not under {IMAGE_ROOT}")
        prog = ["/usr/bin/python3", os.path.join(a.root, script[len(IMAGE_ROOT):])]
        args = cmd[2:]
    else:
        exe = os.path.join(a.bin, cmd[0])
        if not os.access(exe, os.X_OK):
            fail(f"{where}: {cmd[0]} is not in {a.bin}")
        prog, args = [exe], cmd[1:]
    h = subprocess.run(prog + ["--help"], capture_output=True, text=True, timeout=30)
    if h.returncode != 0:
        fail(f"{where}: {' '.join(prog)} --help exited {h.returncode}")
    for f in [x for x in args if x.startswith("--")]:
        if not re.search(re.escape(f) + r"\b", h.stdout + h.stderr):
            fail(f"{where}: {cmd[0]} does not document {f}")
    for value in cmd:
        if value.startswith(IMAGE_ROOT):
            rel = value[len(IMAGE_ROOT):]
            src = None
            for dst, s in copies:
                if rel == dst or rel.startswith(dst + "/"):
                    src = s + rel[len(dst):]
            if src is None and rel.startswith("build/bin/"):
                src = "build"  # the build stage's output
            if src is None:
                fail(f"{where}: {value} is not copied into the image by docker/Dockerfile")
            if src != "build" and not os.path.exists(os.path.join(a.root, src)):
                fail(f"{where}: {value} is {src} in the repo, which does not exist")
        elif value.startswith("/") and not value.startswith(("/results", "/tmp")):
            mount = [m for m in mounts if value.startswith(m.rstrip("/") + "/")]
            if not mount:
                fail(f"{where}: {value} is neither in the image nor under a volume mount")
            key = value[len(mount[0].rstrip("/")) + 1:]
            if key not in mounts[mount[0]]:
                fail(f"{where}: {value}: the ConfigMap mounted at {mount[0]} has no key {key}")
    ok(f"{where}: {cmd[0]} accepts {[x for x in args if x.startswith('--')]}")
    return cmd


def pod_mounts(spec, container, configmaps):
    """mountPath -> keys of the ConfigMap mounted there."""
    volumes = {v["name"]: v for v in spec.get("volumes", [])}
    out = {}
    for m in container.get("volumeMounts", []):
        v = volumes.get(m["name"])
        if v is None:
            fail(f"{container['name']}: mounts {m['name']}, which is no volume of the pod")
        if "configMap" in v:
            name = v["configMap"]["name"]
            if name not in configmaps:
                fail(f"volume {v['name']} names ConfigMap {name}, which is not rendered")
            out[m["mountPath"]] = set(configmaps[name].get("data", {}))
    return out


def http_get(url):
    try:
        with urllib.request.urlopen(url, timeout=10) as r:
            return r.status, r.read().decode("utf-8", "replace")
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode("utf-8", "replace")


def run_server(a, server_cmd, rooms_path, drain, metric):
    """Starts skylane-server with the manifest's flags on loopback and checks the probe paths."""
    cmd = list(server_cmd)
    for name, value in (("--host", "127.0.0.1"), ("--port", "0"), ("--http-host", "127.0.0.1"),
                        ("--http-port", "0"), ("--metrics-host", "127.0.0.1"),
                        ("--metrics-port", "0"), ("--config", rooms_path),
                        ("--maps-dir", os.path.join(a.root, "maps"))):
        if name in cmd:
            cmd[cmd.index(name) + 1] = value
    probe_line = "metrics at" if "--metrics-port" in cmd else "viewer at"
    cmd[0] = os.path.join(a.bin, cmd[0])
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        http = None
        deadline = time.time() + 60
        while http is None and time.time() < deadline:
            line = proc.stdout.readline()
            if not line:
                fail(f"the server exited {proc.wait()}: {proc.stderr.read()[-2000:]}")
            m = re.search(probe_line + r" (http://[\d.]+:\d+)/", line)
            if m:
                http = m.group(1)
        if http is None:
            fail("the server did not print its HTTP address")
        for path in ("/healthz", "/readyz"):
            status, body = http_get(http + path)
            if status != 200:
                fail(f"the server answers GET {path} with {status}: {body[:200]}")
        ok(f"the server started with the manifest's flags answers 200 on /healthz and /readyz "
           f"({probe_line.split()[0]} port)")
        status, body = http_get(http + "/metrics")
        if status != 200 or not re.search(r"^" + re.escape(metric) + r"[ {]", body, re.M):
            fail(f"/metrics ({status}) has no {metric}, which the drones' init container reads")
        ok(f"/metrics exposes {metric}")
        t = time.time()
        proc.send_signal(signal.SIGTERM)
        try:
            rc = proc.wait(timeout=drain + 30)
        except subprocess.TimeoutExpired:
            fail(f"the server did not exit within --drain-seconds {drain} + 30 s of SIGTERM")
        if rc != 0:
            fail(f"the server exited {rc} on SIGTERM (the drain must exit 0)")
        ok(f"SIGTERM: exit 0 after {time.time() - t:.1f} s (--drain-seconds {drain})")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--kubectl", default="kubectl")
    a = ap.parse_args()
    k8s_dir = os.path.join(a.root, "docker", "k8s")

    r = subprocess.run([a.kubectl, "kustomize", k8s_dir], capture_output=True, text=True,
                       timeout=120)
    if r.returncode != 0:
        fail(f"kubectl kustomize {k8s_dir}: {r.stderr.strip()}")
    docs = [d for d in yaml.safe_load_all(r.stdout) if d]
    ok(f"kubectl kustomize renders {len(docs)} objects")
    load_models(docs)

    by = {(d["kind"], d["metadata"]["name"]): d for d in docs}
    configmaps = {d["metadata"]["name"]: d for d in docs if d["kind"] == "ConfigMap"}
    pvcs = {d["metadata"]["name"] for d in docs if d["kind"] == "PersistentVolumeClaim"}
    for key in (("Deployment", "skylane-server"), ("Service", "skylane-server"),
                ("Deployment", "skylane-drone"), ("Job", "skylane-learner")):
        if key not in by:
            fail(f"no {key[0]} {key[1]} rendered")
    copies = dockerfile_copies(a.root)

    # Commands, paths and resources of every container.
    commands = {}
    for d in docs:
        if d["kind"] not in ("Deployment", "Job"):
            continue
        spec = d["spec"]["template"]["spec"]
        for v in spec.get("volumes", []):
            if "persistentVolumeClaim" in v and v["persistentVolumeClaim"]["claimName"] not in pvcs:
                fail(f"{d['metadata']['name']}: PVC {v['persistentVolumeClaim']['claimName']} "
                     "is not rendered")
        for c in spec.get("initContainers", []) + spec["containers"]:
            where = f"{d['kind']} {d['metadata']['name']} container {c['name']}"
            if c.get("args"):
                fail(f"{where}: give the whole command in `command` (args are not checked)")
            mounts = pod_mounts(spec, c, configmaps)
            commands[(d["metadata"]["name"], c["name"])] = check_command(
                c["command"], where, a, copies, mounts)
            res = c.get("resources", {})
            for kind, what in (("requests", "cpu"), ("requests", "memory"), ("limits", "memory")):
                if what not in res.get(kind, {}):
                    fail(f"{where}: no resources.{kind}.{what}")
    ok("every container has CPU and memory requests and a memory limit")

    # The server: ports, probes, drain.
    dep = by[("Deployment", "skylane-server")]
    pod = dep["spec"]["template"]
    spec = pod["spec"]
    server = [c for c in spec["containers"] if c["command"][0] == "skylane-server"]
    if len(server) != 1:
        fail("the server Deployment needs exactly one skylane-server container")
    server = server[0]
    cmd = server["command"]
    ports = {p["name"]: p["containerPort"] for p in server.get("ports", [])}
    proto_port = int(flag(cmd, "--port", "server"))
    # The probes' port: --metrics-port (only /healthz, /readyz, /metrics) or else --http-port.
    probe_flag = "--metrics-port" if "--metrics-port" in cmd else "--http-port"
    host_flag = "--metrics-host" if probe_flag == "--metrics-port" else "--http-host"
    http_port = int(flag(cmd, probe_flag, "server"))
    if flag(cmd, "--host", "server") != "0.0.0.0" or flag(cmd, host_flag, "server") != "0.0.0.0":
        fail(f"the server must bind --host and {host_flag} 0.0.0.0 (probes and clients come "
             "from other addresses than loopback)")
    if proto_port not in ports.values() or http_port not in ports.values():
        fail(f"container ports {ports} lack --port {proto_port} or {probe_flag} {http_port}")
    for probe, path in (("livenessProbe", "/healthz"), ("readinessProbe", "/readyz")):
        p = server.get(probe)
        if not p or "httpGet" not in p:
            fail(f"the server has no HTTP {probe}")
        port = p["httpGet"]["port"]
        port = ports.get(port) if isinstance(port, str) else port
        if port != http_port:
            fail(f"{probe} probes port {p['httpGet']['port']}, not {probe_flag} {http_port}")
        if p["httpGet"]["path"] != path:
            fail(f"{probe} probes {p['httpGet']['path']}, expected {path}")
        timing = (p.get("periodSeconds", 10), p.get("timeoutSeconds", 1),
                  p.get("failureThreshold", 3))
        if timing != (10, 1, 3):
            fail(f"{probe}: period/timeout/threshold {timing}, not Kubernetes' defaults "
                 "(10, 1, 3): justify other values in server.yaml and here")
    ok(f"probes: GET /healthz and /readyz on port {http_port} ({probe_flag}), 10 s / 1 s / 3")
    drain = int(flag(cmd, "--drain-seconds", "server"))
    grace = spec.get("terminationGracePeriodSeconds", 30)
    if grace < drain:
        fail(f"terminationGracePeriodSeconds {grace} < --drain-seconds {drain}")
    ok(f"terminationGracePeriodSeconds {grace} >= --drain-seconds {drain}")
    if dep["spec"].get("replicas", 1) != 1:
        fail("one server: a room's learner and drones must meet on the same server")

    # The Service reaches the server's ports, and the clients use the Service.
    svc = by[("Service", "skylane-server")]
    labels = pod["metadata"]["labels"]
    if any(labels.get(k) != v for k, v in svc["spec"]["selector"].items()):
        fail(f"Service selector {svc['spec']['selector']} does not select the server's pods")
    svc_ports = {}
    for p in svc["spec"]["ports"]:
        target = p.get("targetPort", p["port"])
        target = ports.get(target) if isinstance(target, str) else target
        if target not in ports.values():
            fail(f"Service port {p['port']} targets {p.get('targetPort')}, no server port")
        svc_ports[p["port"]] = target
    name = svc["metadata"]["name"]

    def reaches(host, port, want, where):
        if host != name or svc_ports.get(int(port)) != want:
            fail(f"{where}: {host}:{port} is not Service {name}'s port to {want}")

    drone_cmd = commands[("skylane-drone", "drone")]
    reaches(flag(drone_cmd, "--host", "drone"), flag(drone_cmd, "--port", "drone"), proto_port,
            "drone")
    learner_cmd = commands[("skylane-learner", "learner")]
    host, port = flag(learner_cmd, "--server", "learner").rsplit(":", 1)
    reaches(host, port, proto_port, "learner")
    metric = None
    for (owner, cname), c in commands.items():
        if c[0] == "python3" and "--url" in c:
            m = re.match(r"http://([^:/]+):(\d+)(/\S*)$", flag(c, "--url", cname))
            if not m or m.group(3) != "/metrics":
                fail(f"{owner}/{cname}: --url {flag(c, '--url', cname)} is not the /metrics URL")
            reaches(m.group(1), m.group(2), http_port, f"{owner}/{cname}")
            metric = flag(c, "--metric", cname)
    ok(f"drones, learner and the init container reach Service {name} on the server's ports")

    # The rooms: the ConfigMap the server's --config reads, sized for the learner and the drones.
    config = flag(cmd, "--config", "server")
    mounts = pod_mounts(spec, server, configmaps)
    mount = [m for m in mounts if config.startswith(m.rstrip("/") + "/")][0]
    cm = [configmaps[v["configMap"]["name"]] for v in spec["volumes"] if "configMap" in v][0]
    rooms_text = cm["data"][config[len(mount.rstrip("/")) + 1:]]
    rooms = {r["name"]: r for r in json.loads(rooms_text)["rooms"]}
    room = flag(learner_cmd, "--room", "learner")
    if room not in rooms or flag(drone_cmd, "--room", "drone") != room:
        fail(f"the learner's room {room} and the drones' room must be a room of the ConfigMap")
    replicas = by[("Deployment", "skylane-drone")]["spec"].get("replicas", 1)
    per = int(flag(drone_cmd, "--drones", "drone"))
    if rooms[room]["num_drones"] != 1 + replicas * per:
        fail(f"room {room} has {rooms[room]['num_drones']} drones; the learner and {replicas} "
             f"replicas x {per} claim {1 + replicas * per}")
    if int(flag(learner_cmd, "--drones", "learner")) != rooms[room]["num_drones"]:
        fail("the learner's --drones differs from the room's num_drones")
    ok(f"room {room}: {rooms[room]['num_drones']} drones = the learner + {replicas} replicas x "
       f"{per}")

    if metric is None:
        fail("no init container waits for the learner (a drone replica could take drone 0)")
    with tempfile.TemporaryDirectory() as tmp:
        rooms_path = os.path.join(tmp, "rooms.json")
        with open(rooms_path, "w") as f:
            f.write(rooms_text)
        run_server(a, cmd, rooms_path, drain, metric)
    print("ok: the Kubernetes manifests")


if __name__ == "__main__":
    main()
