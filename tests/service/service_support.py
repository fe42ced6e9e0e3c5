"""Helpers of the service tests: start skylane-server and read the ports it prints, free ports,
HTTP GETs, and stopping every process the test started (by its own handle)."""
import os
import queue
import socket
import subprocess
import threading
import time
import urllib.request


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get(url, timeout=5):
    """(status, body) of a GET; status 0 when nothing answers."""
    try:
        with urllib.request.urlopen(url, timeout=timeout) as r:
            return r.status, r.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()
    except OSError:
        return 0, ""


class Server:
    """skylane-server with --port 0 --metrics-port 0 and `args`; its stderr goes to `log`."""

    def __init__(self, bin_dir, work, args, name="server"):
        self.log_path = os.path.join(work, name + ".log")
        self.log = open(self.log_path, "w")
        self.proc = subprocess.Popen(
            [os.path.join(bin_dir, "skylane-server"), "--port", "0", "--metrics-port", "0"] + args,
            stdout=subprocess.PIPE, stderr=self.log, text=True)
        lines = queue.Queue()
        threading.Thread(target=lambda: [lines.put(l) for l in self.proc.stdout], daemon=True).start()
        self.port = self.metrics_port = None
        deadline = time.time() + 20
        while (self.port is None or self.metrics_port is None) and time.time() < deadline:
            try:
                line = lines.get(timeout=0.5)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            if "listening on" in line:
                self.port = int(line.rsplit(":", 1)[1])
            elif "metrics at" in line:
                self.metrics_port = int(line.rsplit(":", 1)[1].split("/")[0])
        if self.port is None or self.metrics_port is None:
            self.stop()
            raise RuntimeError("skylane-server did not start: " + self.text())

    def metrics_url(self, path="/metrics"):
        return "http://127.0.0.1:%d%s" % (self.metrics_port, path)

    def text(self):
        self.log.flush()
        with open(self.log_path) as f:
            return f.read()

    def stop(self):
        stop_all([self.proc])


def stop_all(procs, grace=5):
    """Ends these processes (ours): SIGTERM, then SIGKILL after `grace` seconds."""
    for p in procs:
        if p.poll() is None:
            p.terminate()
    deadline = time.time() + grace
    for p in procs:
        try:
            p.wait(timeout=max(0.1, deadline - time.time()))
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()
