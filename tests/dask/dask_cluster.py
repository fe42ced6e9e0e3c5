#!/usr/bin/python3
"""A real Dask cluster on loopback for the tests: one `dask-scheduler` and N `dask-worker`
processes (--nthreads 1, no nanny), on ports the kernel picks (the scheduler's address read from
its --scheduler-file), each started under `setpriv --pdeathsig KILL` so that they die with the
test even when it is killed, and stopped (SIGTERM, then SIGKILL) by stop() / the with block.

The workers run in a folder of their own with no PYTHONPATH: what they run reaches them with the
task (tools/experiment/executor.py ships itself by value), as on a machine of their own.

  with LoopbackCluster(work_dir, workers=2) as cluster:
      run(... "--scheduler", cluster.address ...)
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "service"))
from service_support import stop_all  # noqa: E402  (tests/service/service_support.py)

SKIP = 77  # ctest SKIP_RETURN_CODE of the Dask tests: Dask's distributed is not installed


def skip_without_distributed():
    try:
        import distributed  # noqa: F401
    except ImportError as e:
        print("SKIP: Dask's distributed is not importable by %s (%s); Debian: "
              "python3-distributed (scripts/setup.sh)" % (sys.executable, e))
        sys.exit(SKIP)
    for tool in ("dask-scheduler", "dask-worker"):
        if not shutil.which(tool) and not os.path.exists("/usr/bin/" + tool):
            print("SKIP: %s not found" % tool)
            sys.exit(SKIP)


def fail(msg):
    print("FAIL: " + msg, flush=True)
    sys.exit(1)


def begin(bound):
    """The start of a Dask test: (SOURCE_DIR, BIN_DIR, WORK_DIR) from argv, WORK_DIR made
    empty; exit 77 without Dask's distributed; the test fails once it has run `bound` seconds."""
    src, bin_dir, work = sys.argv[1:4]
    skip_without_distributed()
    signal.signal(signal.SIGALRM, lambda *_: fail("over %d s" % bound))
    signal.alarm(bound)
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    return src, bin_dir, work


def _tool(name):
    return shutil.which(name) or "/usr/bin/" + name


def _pdeathsig(cmd):
    setpriv = shutil.which("setpriv")
    return [setpriv, "--pdeathsig", "KILL", "--"] + cmd if setpriv else cmd


class LoopbackCluster:
    def __init__(self, work, workers=2, start_timeout=60):
        self.work, self.n, self.start_timeout = work, workers, start_timeout
        self.scheduler, self.workers, self.address = None, [], None
        self.env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}

    def __enter__(self):
        try:
            self.start()
        except BaseException:
            self.stop()
            raise
        return self

    def __exit__(self, *exc):
        self.stop()

    def _log(self, name):
        return open(os.path.join(self.work, name + ".log"), "w")

    def start(self):
        os.makedirs(self.work, exist_ok=True)
        self.file = os.path.join(self.work, "scheduler.json")
        if os.path.exists(self.file):
            os.remove(self.file)
        self.scheduler = subprocess.Popen(
            _pdeathsig([_tool("dask-scheduler"), "--host", "127.0.0.1", "--port", "0",
                        "--no-dashboard", "--scheduler-file", self.file]),
            cwd=self.work, env=self.env, stdout=subprocess.DEVNULL,
            stderr=self._log("scheduler"), start_new_session=True)
        deadline = time.time() + self.start_timeout
        while not os.path.exists(self.file) or not self._read_address():
            if self.scheduler.poll() is not None or time.time() > deadline:
                raise RuntimeError("dask-scheduler did not start: see %s/scheduler.log"
                                   % self.work)
            time.sleep(0.1)
        for _ in range(self.n):
            self.add_worker()
        self.wait_for_workers(self.n)

    def _read_address(self):
        try:
            with open(self.file) as f:
                self.address = json.load(f)["address"]
            return True
        except (ValueError, KeyError, OSError):
            return False

    def add_worker(self):
        i = len(self.workers)
        d = os.path.join(self.work, "worker%d" % i)
        os.makedirs(d, exist_ok=True)
        self.workers.append(subprocess.Popen(
            _pdeathsig([_tool("dask-worker"), self.address, "--nthreads", "1", "--no-nanny",
                        "--host", "127.0.0.1", "--no-dashboard", "--name", "w%d" % i,
                        "--local-directory", d]),
            cwd=d, env=self.env, stdout=subprocess.DEVNULL,
            stderr=self._log("worker%d" % i), start_new_session=True))
        return i

    def client(self):
        import distributed
        return distributed.Client(self.address, set_as_default=False, timeout=30)

    def wait_for_workers(self, n):
        deadline = time.time() + self.start_timeout
        with self.client() as c:
            while len(c.scheduler_info()["workers"]) < n:
                if time.time() > deadline:
                    raise RuntimeError("%d of %d dask-workers joined in %d s: see %s/worker*.log"
                                       % (len(c.scheduler_info()["workers"]), n,
                                          self.start_timeout, self.work))
                time.sleep(0.2)

    def kill_worker(self, i):
        """SIGKILL: the worker is lost as a machine that went away would be."""
        self.workers[i].kill()
        self.workers[i].wait()

    def stop(self):
        stop_all([p for p in self.workers + [self.scheduler] if p is not None], grace=10)
