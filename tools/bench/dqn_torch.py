#!/usr/bin/python3
# PyTorch side of the DQN benchmark (issue 7): the same MLP, batch, loss and optimiser as the
# skylane DQN update, timed in one process. Run with Debian's /usr/bin/python3 (python3-torch;
# the `python3` first on PATH lacks Debian packages). scripts/setup-bench.sh installs torch and
# makes OpenBLAS (pthread) the BLAS it loads.
#
# Network: Linear(input, hidden) -> ReLU -> Linear(hidden, output), float32.
# Update: Q(s) for a batch of 64, gather Q(s, a); target y = r + gamma * max_a' Q_target(s', a')
# (0 beyond a terminal) under no_grad; MSE loss; Adam step. Inputs are dense tensors holding the
# encoder's non-zero pattern (coll(V) block dense, one-hots, N ones in the |V|x|V| block).
# Forward pass: one state (batch 1), no_grad, argmax -- what an acting drone does each step.
# Prints one JSON object.
import argparse
import json
import re
import time

import torch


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
    p.add_argument("--nodes", type=int, required=True, help="|V|")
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
    v = a.nodes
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

    pool = 16  # distinct minibatches cycled through (sampling from a replay memory)
    s = make_states(pool * a.batch, v, a.drones, obs_size, gen).view(pool, a.batch, input_size)
    s2 = make_states(pool * a.batch, v, a.drones, obs_size, gen).view(pool, a.batch, input_size)
    act = torch.randint(0, v, (pool, a.batch, 1), generator=gen)
    rew = -torch.rand(pool, a.batch, generator=gen) * 3
    done = (torch.rand(pool, a.batch, generator=gen) < 0.05).float()
    single = make_states(pool, v, a.drones, obs_size, gen)

    def update(k):
        q = online(s[k]).gather(1, act[k]).squeeze(1)
        with torch.no_grad():
            y = rew[k] + a.gamma * target(s2[k]).max(1).values * (1.0 - done[k])
        loss = torch.nn.functional.mse_loss(q, y)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    def forward(k):
        with torch.no_grad():
            return int(online(single[k : k + 1]).argmax(1))

    def rate(fn):
        best = []
        for _ in range(a.repeats):
            n = 0
            t0 = time.perf_counter()
            while True:
                for _ in range(16):
                    fn(n % pool)
                    n += 1
                t = time.perf_counter() - t0
                if t >= a.seconds:
                    break
            best.append(n / t)
        best.sort()
        return best[len(best) // 2]  # median of the blocks

    for k in range(50):  # warm-up
        update(k % pool)
        forward(k % pool)
    ups = rate(update)
    fps = rate(forward)
    nnz = float((s != 0).sum()) / (pool * a.batch)
    print(json.dumps({
        "name": a.name, "framework": "torch " + torch.__version__, "threads": torch.get_num_threads(),
        "nodes": v, "input": input_size, "hidden": hidden, "output": v, "batch": a.batch,
        "input_nonzeros_per_state": round(nnz, 1), "updates_per_s": round(ups, 1),
        "us_per_update": round(1e6 / ups, 2), "forwards_per_s": round(fps, 1),
        "us_per_forward": round(1e6 / fps, 2), "blas": loaded_blas()}))


if __name__ == "__main__":
    main()
