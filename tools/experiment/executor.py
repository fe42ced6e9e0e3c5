#!/usr/bin/python3
"""Where the experiment's and the sweep's tasks run: one submit / run over a local pool of
threads (each task one process of the built binaries, --jobs at a time) or a Dask cluster
(--scheduler tcp://HOST:8786, each task on a worker, retried there when it fails or its worker
is lost).

A task is one process (run_process): its command, the seconds it may take, where its stderr goes
and, for a task that writes a folder or a file, where that goes. Such a task writes into a fresh
PART path of its own (`{part}` in the command) that is renamed onto the final path only when the
process exits 0, so an attempt that died (its worker lost, the process killed) never leaves half
a run where a retry or a later --resume would read it, and two attempts never share a folder.
The process gets SIGKILL when the thread that started it dies (a Dask worker killed mid-task
takes its processes with it).

Dask workers need the same binaries and maps at the same paths, and the same output folder
(a shared file system), as the machine that submits: see docs/SCALE_OUT.md. This module is
shipped to the workers with each task (cloudpickle by value), so workers need Dask only.

Uses /usr/bin/python3 (Debian's python3-distributed for --scheduler).
"""
import os
import shutil
import subprocess
import sys
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import as_completed as _pool_as_completed

PART = "{part}"  # in a command: the attempt's own folder or file, renamed onto `stage` on success


def _die_with_parent(cmd):
    """cmd under `setpriv --pdeathsig KILL` where it exists (util-linux): the process is killed
    when the thread that started it goes, so a lost Dask worker leaves no orphan writing."""
    setpriv = shutil.which("setpriv")
    return [setpriv, "--pdeathsig", "KILL", "--"] + cmd if setpriv else cmd


def run_process(cmd, timeout=None, stage=None, resume=False, log=None):
    """Runs cmd (a list; every PART in it becomes this attempt's own path) and returns
    {"stdout", "seconds", "timed_out"}. stage: the folder or file the command writes as PART,
    renamed onto stage when it exits 0 (a folder replaces the folder there; with resume=True the
    attempt starts from a copy of it). log: stderr to this file (PART allowed in it), else kept
    for the error message. Raises RuntimeError when the process fails (a Dask retry then runs it
    again); a timeout is not a failure: timed_out True, stdout empty."""
    part = None
    if stage is not None:
        part = "%s.part-%s" % (stage, uuid.uuid4().hex[:12])
        parent = os.path.dirname(stage)
        if parent:
            os.makedirs(parent, exist_ok=True)
        if resume and os.path.isdir(stage):
            shutil.copytree(stage, part)
    sub = lambda s: s.replace(PART, part) if part is not None else s
    cmd = [sub(c) for c in cmd]
    log = sub(log) if log else None
    if log:
        os.makedirs(os.path.dirname(log), exist_ok=True)
    t0 = time.time()
    err = open(log, "w") if log else subprocess.PIPE
    try:
        res = subprocess.run(_die_with_parent(cmd), stdout=subprocess.PIPE, stderr=err,
                             text=True, timeout=timeout or None)
    except subprocess.TimeoutExpired:
        _remove(part)
        return {"stdout": "", "seconds": time.time() - t0, "timed_out": True}
    finally:
        if log:
            err.close()
    seconds = time.time() - t0
    if res.returncode != 0:
        if log:
            with open(log) as f:
                tail = f.read()[-800:]
        else:
            tail = (res.stderr or "")[-800:]
        where = ""
        if part is not None and os.path.isdir(part):  # kept for a look, beside the run
            failed = stage + ".failed"
            _remove(failed)
            os.replace(part, failed)
            where = " (its folder: %s)" % failed
        else:
            _remove(part)
        raise RuntimeError("%s exited %d%s on %s: %s" % (
            " ".join(cmd), res.returncode, where, os.uname().nodename, tail))
    if part is not None:
        if os.path.isdir(stage) and not os.path.islink(stage):
            old = "%s.old-%s" % (stage, uuid.uuid4().hex[:12])
            os.replace(stage, old)
            os.replace(part, stage)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(part, stage)
        # What attempts before this one left (a lost worker's PART, an earlier failure) goes.
        prefix = os.path.basename(stage)
        for name in os.listdir(os.path.dirname(stage) or "."):
            if name.startswith(prefix + ".part-") or name == prefix + ".failed":
                _remove(os.path.join(os.path.dirname(stage), name))
    return {"stdout": res.stdout, "seconds": seconds, "timed_out": False}


def _remove(path):
    if path is None or not os.path.lexists(path):
        return
    if os.path.isdir(path) and not os.path.islink(path):
        shutil.rmtree(path, ignore_errors=True)
    else:
        os.remove(path)


def _with_retries(retries, fn, *args, **kwargs):
    """fn(*args, **kwargs), run again up to `retries` times while it raises (what Dask's
    retries= does on a cluster)."""
    for attempt in range(retries + 1):
        try:
            return fn(*args, **kwargs)
        except Exception:
            if attempt == retries:
                raise


class Task:
    """One process to run: run_process's arguments, a name (the Dask key's prefix) and finish,
    called on the submitting machine with run_process's result as the task ends."""

    def __init__(self, name, cmd, finish, timeout=None, stage=None, resume=False, log=None):
        self.name, self.cmd, self.finish = name, cmd, finish
        self.kwargs = {"timeout": timeout, "stage": stage, "resume": resume, "log": log}


class Executor:
    """submit / run over a local thread pool (scheduler None: `jobs` processes at a time) or a Dask
    cluster (scheduler "tcp://HOST:PORT": as many at a time as its workers have threads; a task
    whose worker is lost is rescheduled by the scheduler, up to its allowed-failures). On both a
    task that fails (raises: its process exited non-zero or was killed) is run again up to
    `retries` times."""

    def __init__(self, scheduler=None, jobs=2, retries=2, connect_timeout=30):
        self.scheduler, self.jobs, self.retries = scheduler, jobs, retries
        self.count = 0
        if scheduler:
            try:
                import cloudpickle
                import distributed
            except ImportError as e:
                sys.exit("--scheduler %s needs Dask's distributed (Debian: python3-distributed; "
                         "run with /usr/bin/python3): %s" % (scheduler, e))
            cloudpickle.register_pickle_by_value(sys.modules[__name__])
            self._distributed = distributed
            try:
                self.client = distributed.Client(scheduler, set_as_default=False,
                                                 timeout=connect_timeout)
            except OSError as e:
                sys.exit("no Dask scheduler answers at %s: %s" % (scheduler, e))
            self.pool = None
        else:
            self.client = None
            self.pool = ThreadPoolExecutor(max_workers=jobs)

    def describe(self):
        if self.client is None:
            return "%d at a time on this machine" % self.jobs
        info = self.client.scheduler_info()
        threads = sum(w.get("nthreads", 1) for w in info.get("workers", {}).values())
        return "on the Dask cluster at %s (%d workers, %d threads)" % (
            self.scheduler, len(info.get("workers", {})), threads)

    def submit(self, fn, *args, name="task", **kwargs):
        if self.client is None:
            return self.pool.submit(_with_retries, self.retries, fn, *args, **kwargs)
        # The key starts with the task's kind and a number ("learner-0007-aoba18-..."): Dask
        # groups tasks by that prefix, so a stage's tasks form one group that the scheduler
        # queues and hands out in order of submission as workers free up (rather than assigning
        # them all to workers up front, where one worker may end a stage with a queue of its
        # own while another idles).
        kind, _, rest = name.partition("-")
        self.count += 1
        key = "%s-%04d-%s-%s" % (kind, self.count, rest, uuid.uuid4().hex[:12])
        return self.client.submit(fn, *args, key=key, pure=False, retries=self.retries, **kwargs)

    def as_completed(self, futures):
        if self.client is None:
            return _pool_as_completed(futures)
        return self._distributed.as_completed(futures, loop=self.client.loop)

    def run(self, items):
        """Runs every Task of items (at once, in this order of priority) and returns each one's
        finish(result) in the order of items; finish runs here, as each task ends. An item that
        is not a Task (a result kept from before) is returned as it is."""
        out = list(items)
        futures = {}
        for i, t in enumerate(items):
            if isinstance(t, Task):
                futures[self.submit(run_process, t.cmd, name=t.name, **t.kwargs)] = i
        if not futures:
            return out
        for fut in self.as_completed(list(futures)):
            i = futures[fut]
            out[i] = items[i].finish(fut.result())
        return out

    def close(self):
        if self.client is not None:
            self.client.close()
        else:
            self.pool.shutdown(wait=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
