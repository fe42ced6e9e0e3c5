#!/usr/bin/python3
# PyTorch side of the DQN benchmark (issue 7): the same MLP, batch, loss and optimiser as the
# skylane DQN update, timed in one process. Run with Debian's /usr/bin/python3 (python3-torch;
# the `python3` first on PATH lacks Debian packages). scripts/setup-bench.sh installs torch and
# makes OpenBLAS (pthread) the BLAS it loads.
#
# Network: Linear(input, hidden) -> ReLU -> Linear(hidden, output), float32.
# Update: sample 64 indices from a replay memory held as one dense tensor, Q(s) for the batch,
# gather Q(s, a); target y = r + discount * max_a' Q_target(s', a') under no_grad (discount 0
# beyond a terminal); MSE loss; Adam step; target network synced every 500 updates.
# Inputs: with --states FILE (written by `skylane-bench-dqn --dump_states=DIR`) the very τ
# transitions the C++ side trains on, as dense float32 tensors (torch.nn.Linear has no sparse
# input path); without it, synthetic dense tensors with the encoder's non-zero pattern.
# Forward pass: one state (batch 1), no_grad, argmax -- what an acting drone does each step.
# Prints one JSON object.
import argparse
import json
import os
import re
import sys
import time


def _threads_from_argv(default=1):
    for i, arg in enumerate(sys.argv):
        if arg == "--threads" and i + 1 < len(sys.argv):
            return sys.argv[i + 1]
        if arg.startswith("--threads="):
            return arg.split("=", 1)[1]
    return str(default)


# torch.set_num_threads does not reach Debian's torch's BLAS (it is linked as a generic
# libblas.so.3): OpenBLAS would start one thread per core on its own. Pin it before torch loads.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
    os.environ[_var] = _threads_from_argv()

import torch  # noqa: E402


def loaded_blas():
    libs = set()
    with open("/proc/self/maps") as f:
        for line in f:
            m = re.search(r"/\S*(openblas|blas|mkl|blis)\S*\.so\S*", line)
            if m:
                libs.add(m.group(0))
    return sorted(libs)


def make_states(n, nodes, drones, obs_size, gen):
    """Dense tensors with the encoder's sparsity pattern (values do not change torch's cost)."""
    v = nodes
    input_size = obs_size + 2 * v + v * v
    x = torch.zeros(n, input_size)
    for row in range(n):
        off = 0
        # observation block: positions of the drones (one-hot-like, `drones` entries)
        for j in torch.randint(0, obs_size, (drones,), generator=gen).tolist():
            x[row, off + j] = 1.0
        off += obs_size
        # own start and goal, one-hot each
        x[row, off + int(torch.randint(0, v, (1,), generator=gen))] = 1.0
        off += v
        x[row, off + int(torch.randint(0, v, (1,), generator=gen))] = 1.0
        off += v
        # all drones' starts x goals matrix: `drones` ones
        for j in torch.randint(0, v * v, (drones,), generator=gen).tolist():
            x[row, off + j] = 1.0
    return x


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--name", default="net")
    p.add_argument("--states", help="transitions file from skylane-bench-dqn --dump_states")
    p.add_argument("--nodes", type=int, default=0, help="|V| (from --states when given)")
    p.add_argument("--input", type=int, default=0, help="input size (default |V|+2|V|+|V|^2)")
    p.add_argument("--hidden", type=int, default=0, help="hidden units (default |V|)")
    p.add_argument("--drones", type=int, default=3)
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--gamma", type=float, default=0.9)
    p.add_argument("--seconds", type=float, default=1.0, help="time per measurement block")
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()

    torch.set_num_threads(a.threads)
    torch.manual_seed(1)
    gen = torch.Generator().manual_seed(2)
    data = None
    if a.states:
        with open(a.states) as f:
            data = json.load(f)
        a.nodes, a.input, a.name = data["nodes"], data["input"], data["map"]
    v = a.nodes
    if v <= 0:
        raise SystemExit("give --states or --nodes")
    hidden = a.hidden or v
    input_size = a.input or (v + 2 * v + v * v)
    obs_size = input_size - 2 * v - v * v
    assert obs_size >= 0, "input smaller than 2|V|+|V|^2"

    def net():
        return torch.nn.Sequential(
            torch.nn.Linear(input_size, hidden), torch.nn.ReLU(), torch.nn.Linear(hidden, v))

    online, target = net(), net()
    target.load_state_dict(online.state_dict())
    opt = torch.optim.Adam(online.parameters(), lr=a.lr)

    if data:
        rows = data["transitions"]
        n = len(rows)
        S = torch.zeros(n, input_size)
        S2 = torch.zeros(n, input_size)
        for i, t in enumerate(rows):
            S[i, t["si"]] = torch.tensor(t["sv"])
            S2[i, t["ni"]] = torch.tensor(t["nv"])
        ACT = torch.tensor([t["a"] for t in rows]).view(n, 1)
        REW = torch.tensor([t["r"] for t in rows])
        DISC = torch.tensor([t["d"] for t in rows])
    else:
        n = 4096
        S = make_states(n, v, a.drones, obs_size, gen)
        S2 = make_states(n, v, a.drones, obs_size, gen)
        ACT = torch.randint(0, v, (n, 1), generator=gen)
        REW = -torch.rand(n, generator=gen) * 3
        DISC = a.gamma * (torch.rand(n, generator=gen) >= 0.05).float()
    updates = [0]

    def update(k):
        idx = torch.randint(0, n, (a.batch,))  # replay sampling, uniform with replacement
        q = online(S[idx]).gather(1, ACT[idx]).squeeze(1)
        with torch.no_grad():
            y = REW[idx] + DISC[idx] * target(S2[idx]).max(1).values
        loss = torch.nn.functional.mse_loss(q, y)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        updates[0] += 1
        if updates[0] % 500 == 0:
            target.load_state_dict(online.state_dict())

    def forward(k):
        with torch.no_grad():
            return int(online(S[k : k + 1]).argmax(1))

    def rate(fn):
        """Median over blocks of calls per second of process CPU time (as Google Benchmark's
        rates are), with the wall-clock rate beside it."""
        cpu_rates, wall_rates = [], []
        for _ in range(a.repeats):
            count = 0
            c0, t0 = time.process_time(), time.perf_counter()
            while True:
                for _ in range(16):
                    fn(count % n)
                    count += 1
                t = time.perf_counter() - t0
                if t >= a.seconds:
                    break
            cpu_rates.append(count / max(time.process_time() - c0, 1e-9))
            wall_rates.append(count / t)
        cpu_rates.sort()
        wall_rates.sort()
        return cpu_rates[len(cpu_rates) // 2], wall_rates[len(wall_rates) // 2]

    for k in range(50):  # warm-up
        update(k)
        forward(k)
    ups, ups_wall = rate(update)
    fps, fps_wall = rate(forward)
    nnz = float((S != 0).sum()) / n
    print(json.dumps({
        "name": a.name, "framework": "torch " + torch.__version__, "threads": torch.get_num_threads(),
        "os_threads": len(os.listdir("/proc/self/task")),
        "nodes": v, "input": input_size, "hidden": hidden, "output": v, "batch": a.batch,
        "inputs": "skylane encoder transitions" if data else "synthetic pattern",
        "input_nonzeros_per_state": round(nnz, 1), "updates_per_s": round(ups, 1),
        "us_per_update": round(1e6 / ups, 2), "forwards_per_s": round(fps, 1),
        "us_per_forward": round(1e6 / fps, 2), "updates_per_wall_s": round(ups_wall, 1),
        "forwards_per_wall_s": round(fps_wall, 1), "blas": loaded_blas()}))


if __name__ == "__main__":
    main()
