#!/usr/bin/python3
"""Differential tester: flies the reference DRP environment (the authors' drp_env, a folder given
with --reference) and skylane's Python drop-in (skylane.drp) side by side, with the same tasks and
the same joint actions, and compares everything either returns at every step.

    PYTHONPATH=build/python /usr/bin/python3 tools/drp/differential.py \\
        --reference /path/to/drp-env --episodes 1000 [--seed 1] [--maps all|public|constructed]

The reference folder holds drp_env/ (and, when gym is not installed, the gym stand-in gym/); it is
put on sys.path for this process only. Per episode: a map (the reference's public maps, or maps
this tool constructs to hit the rounding cases, see constructed_maps()), 2-8 drones, distinct
starts and goals (sometimes a drone whose start is its goal), `terminated` or `bounceback`, and an
action mode: `random` (uniform over the reference's available actions), `goal` (mostly the next
hop of a shortest path to the goal) or `invalid` (a fifth of the actions a random node, -1, None
or a numpy integer). Compared, exactly (floats bit for bit, types of scalars too): reset()'s
observations, every step's obs, rewards, dones, info (keys, order, values), every drone's
get_avail_agent_actions, get_pos_list() (all keys, the "obs" arrays too), current_start,
current_goal, the drones' points (env.obs), terminated, step_account, and each episode's get_log.
An episode stops at its first divergence (the states differ after it). Prints the number of
divergent episodes, the count per kind (the first differing field's name) and the first
divergence of each kind with a repro (a JSON task: --repro FILE replays it and prints both
sides step by step). --record FILE writes the reference's episodes in the golden recording format
of `skylane-drp replay` (docs/DRP.md); --record-maps DIR copies the constructed maps there.
Developer tool: needs numpy, networkx and matplotlib (Debian's /usr/bin/python3).
"""

import argparse
import contextlib
import io
import json
import math
import os
import random
import shutil
import sys
import tempfile

import numpy as np

PUBLIC_MAPS = ["map_3x3", "map_5x4", "map_aoba00", "map_aoba01", "map_shibuya"]


# --- the two environments --------------------------------------------------------------------

class Reference:
    """The reference drp_env from its folder, its prints swallowed."""

    def __init__(self, folder):
        folder = os.path.abspath(folder)
        if not os.path.isdir(os.path.join(folder, "drp_env")):
            sys.exit(f"--reference {folder}: no drp_env/ folder there")
        os.environ.setdefault("MPLBACKEND", "Agg")
        sys.path.insert(0, folder)
        with contextlib.redirect_stdout(io.StringIO()):
            import drp_env.drp_env as module  # pylint: disable=import-outside-toplevel
            import drp_env.EE_map as ee_map  # pylint: disable=import-outside-toplevel
            import drp_env.state_repre.wrapper.fov_wrapper as fov  # noqa  pylint: disable=C0415
        self.fov = fov
        self.module = module
        self.ee_map = ee_map
        self.map_root = os.path.join(os.path.dirname(ee_map.__file__), "map")
        self.plt = __import__("matplotlib.pyplot").pyplot

    def make(self, maps_dir, task):
        # The reference reads <its folder>/ + MAP_PARENT_DIR + name: point it at maps_dir.
        rel = os.path.relpath(maps_dir, os.path.dirname(self.ee_map.__file__))
        self.ee_map.MAP_PARENT_DIR = rel + "/"
        with contextlib.redirect_stdout(io.StringIO()):
            env = self.module.DrpEnv(task["drones"], task["speed"], list(task["starts"]),
                                     list(task["goals"]), 0, "onehot_fov", task["time_limit"],
                                     task["collision"], map_name=task["map"],
                                     reward_list=dict(task["reward_list"]))
        self.plt.close("all")  # each MapMake opens a figure
        return env

    @staticmethod
    def call(fn, *args):
        with contextlib.redirect_stdout(io.StringIO()):
            return fn(*args)


def skylane_env(maps_dir, task):
    import skylane.drp  # pylint: disable=import-outside-toplevel
    return skylane.drp.DrpEnv(task["drones"], task["speed"], list(task["starts"]),
                              list(task["goals"]), 0, "onehot_fov", task["time_limit"],
                              task["collision"], map_name=task["map"],
                              reward_list=dict(task["reward_list"]), maps_dir=maps_dir)


# --- constructed maps ------------------------------------------------------------------------

def numpy_flight(sx, sy, tx, ty, speed=5.0):
    """The reference's points flying from (sx, sy) to (tx, ty) (numpy float64 rounding), and
    whether a 5-unit move landed on the target without arriving."""
    x, y = np.float64(sx), np.float64(sy)
    landed = False
    for _ in range(1000):
        dx, dy = tx - x, ty - y
        dist = np.sqrt(np.square(dx) + np.square(dy))
        if dist <= speed:
            return landed
        x = round(round(x + speed * dx / dist, 2), 2)
        y = round(round(y + speed * dy / dist, 2), 2)
        if x == tx and y == ty:
            landed = True
    return landed


def rounding_splits(sx, sy, tx, ty, speed=5.0):
    """Whether flying (sx, sy) -> (tx, ty) meets a move whose CPython rounding differs from the
    numpy rounding the reference applies (case E)."""
    x, y = np.float64(sx), np.float64(sy)
    for _ in range(1000):
        dx, dy = tx - x, ty - y
        dist = np.sqrt(np.square(dx) + np.square(dy))
        if dist <= speed:
            return False
        vx, vy = x + speed * dx / dist, y + speed * dy / dist
        nx, ny = round(round(vx, 2), 2), round(round(vy, 2), 2)
        if (round(float(vx), 2), round(float(vy), 2)) != (float(nx), float(ny)):
            return True
        x, y = nx, ny
    return False


def write_map(folder, name, xy, edges):
    """map_NAME/{node,edge}.csv in the reference's layout; coordinates are stored divided by 1e5
    (a map name the reference does not know is scaled by 1e5 and rounded to 2 decimals). Returns
    the positions the reference's rule gives, checked against the intended ones."""
    path = os.path.join(folder, name)
    os.makedirs(path, exist_ok=True)
    with open(os.path.join(path, "node.csv"), "w", encoding="utf-8") as f:
        f.write("node_id,x,y\n")
        for v, (x, y) in enumerate(xy):
            sx, sy = repr(x / 1e5), repr(y / 1e5)
            if round(float(sx) * 1e5, 2) != x or round(float(sy) * 1e5, 2) != y:
                raise ValueError(f"{name}: node {v} ({x}, {y}) does not survive the 1e5 rule")
            f.write(f"{v},{sx},{sy}\n")
    with open(os.path.join(path, "edge.csv"), "w", encoding="utf-8") as f:
        f.write("source,target\n")
        for u, v in edges:
            f.write(f"{u},{v}\n")


def landing_spokes(rng, hub, count, length=25.0):
    """Nodes about `length` from hub whose flight to hub lands on it with a 5-unit move."""
    spokes = []
    tries = 0
    while len(spokes) < count and tries < 200000:
        tries += 1
        angle = rng.uniform(0, 2 * math.pi)
        dist = length + rng.uniform(0.0, 0.01)
        sx = round(hub[0] + dist * math.cos(angle), 2)
        sy = round(hub[1] + dist * math.sin(angle), 2)
        if any(math.hypot(sx - a, sy - b) < 12 for a, b in spokes):
            continue
        if numpy_flight(sx, sy, hub[0], hub[1]):
            spokes.append((sx, sy))
    return spokes


def constructed_maps(folder, rng):
    """Writes the constructed maps into folder; returns their names.

    map_landing*: hubs joined by ~25-long edges whose flights rounding lands on the far node one
    5-unit move early (cases B, C, D: the landed drone, its observation, turning back); two hubs
    joined, so drones meet there. map_bigxy: nodes near (13970000, 3560000) as map_shibuya's
    scaled coordinates are, with the 0 -> 1 edge of case E (numpy's rounding of x = 13970000.365
    gives .36, CPython's .37). map_casea is map_3x3's layout (case A's repro)."""
    names = []
    for k in range(3):
        hub_a = (100.0, 100.0)
        hub_b = (100.0 + 25.0, 100.0 + 0.0)
        xy = [hub_a, hub_b]
        edges = [(0, 1)]
        for h, hub in enumerate((hub_a, hub_b)):
            for s in landing_spokes(rng, hub, 3 + k):
                if any(math.hypot(s[0] - a, s[1] - b) < 12 for a, b in xy):
                    continue
                xy.append(s)
                edges.append((h, len(xy) - 1))
        # A ring through the spokes, so drones can go round and come back.
        spoke_ids = list(range(2, len(xy)))
        for a, b in zip(spoke_ids, spoke_ids[1:]):
            if math.hypot(xy[a][0] - xy[b][0], xy[a][1] - xy[b][1]) < 40:
                edges.append((a, b))
        name = f"map_landing{k}"
        write_map(folder, name, xy, edges)
        names.append(name)
    base = (13970000.0, 3560000.0)
    xy = [base, (13970016.72, 3560228.43)]
    edges = [(0, 1)]
    tries = 0
    while len(xy) < 12 and tries < 100000:  # each new node: a flight to or from it splits
        tries += 1
        u = rng.randrange(len(xy))
        p = (round(xy[u][0] + rng.uniform(-120, 120), 2),
             round(xy[u][1] + rng.uniform(-120, 120), 2))
        if any(math.hypot(p[0] - a, p[1] - b) < 40 for a, b in xy):
            continue
        if rounding_splits(*xy[u], *p) or rounding_splits(*p, *xy[u]):
            xy.append(p)
            edges.append((u, len(xy) - 1))
    write_map(folder, "map_bigxy", xy, edges)
    names.append("map_bigxy")
    return names


# --- actions ---------------------------------------------------------------------------------

def choose_actions(rng, ref, mode, paths):
    actions = []
    for i in range(ref.agent_num):
        _, avail = Reference.call(ref.get_avail_agent_actions, i, ref.n_actions)
        action = rng.choice(avail)
        if mode == "goal" and rng.random() < 0.8 and len(avail) > 1:
            here = ref.current_start[i] if ref.current_goal[i] is None else ref.current_goal[i]
            path = paths.get((int(here), int(ref.goal_array[i])))
            if path and len(path) > 1 and path[1] in avail:
                action = path[1]
        if mode == "invalid" and rng.random() < 0.2:
            action = rng.choice([rng.randrange(ref.n_nodes), -1, None,
                                 np.int64(rng.choice(avail))])
        actions.append(action)
    return actions


# --- which of the cases A-E an episode met (read from the reference's state) ------------------

def cases_after_step(reference, ref, before, speed):
    """The cases this step met: B a drone whose point is a node's while its one-hot says edge;
    C such a drone whose marks would differ were it read as at that node; D a drone of type
    "n" whose current_goal is set (turned back after a landing); E a move whose CPython rounding
    differs from the numpy rounding the reference applied."""
    found = set()
    pos_list = Reference.call(ref.get_pos_list)
    points = {(str(v[0]), str(v[1])): k for k, v in sorted(ref.pos.items(), reverse=True)}
    for i, p in enumerate(pos_list):
        x, y = ref.obs[i][0], ref.obs[i][1]
        node = points.get((str(x), str(y)))
        if p["type"] == "e" and node is not None:
            found.add("B")
            if marks_differ(reference, ref, pos_list, i, node):
                found.add("C")
        if p["type"] == "n" and ref.current_goal[i] is not None:
            found.add("D")
        px, py = float(before[i][0]), float(before[i][1])
        if (px, py) != (float(x), float(y)) and node is None:
            tx, ty = [float(v) for v in ref.pos[int(ref.current_goal[i])]]
            dx, dy = tx - px, ty - py
            dist = math.sqrt(dx * dx + dy * dy)
            if (round(px + speed * dx / dist, 2), round(py + speed * dy / dist, 2)) != \
                    (float(x), float(y)):
                found.add("E")
    return found


def marks_differ(reference, ref, pos_list, i, node):
    fov = reference.fov
    onehot = np.array(ref.obs_onehot)[:, :ref.n_actions]
    state = [0] * ref.n_actions
    for j, p in enumerate(pos_list):
        state += onehot[j] * ref.agent_num if p["type"] == "n" else onehot[j]
    as_node = list(pos_list)
    as_node[i] = {"type": "n", "pos": node}
    a = fov.calc_neighbor_filter(pos_list, ref.G, state, ref.n_actions, ref.agent_num)[i]
    b = fov.calc_neighbor_filter(as_node, ref.G, state, ref.n_actions, ref.agent_num)[i]
    return a != b


# --- comparison ------------------------------------------------------------------------------

class Divergence(Exception):
    def __init__(self, kind, reference, skylane):
        super().__init__(kind)
        self.step = 0
        self.actions = None
        self.kind = kind
        self.reference = reference
        self.skylane = skylane


def scalar_kind(v):
    if isinstance(v, (bool, np.bool_)):
        return "bool"
    if isinstance(v, (int, np.integer)):
        return "int"
    if isinstance(v, (float, np.floating)):
        return "float"
    return type(v).__name__


def same(kind, a, b):
    """Raises Divergence(kind) unless a and b are equal: exactly, recursively, floats bit for bit
    up to the sign of zero (which decides the reference's str() comparisons, so compared too)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        if not (isinstance(a, np.ndarray) and isinstance(b, np.ndarray)):
            raise Divergence(kind + ".type", type(a).__name__, type(b).__name__)
        if a.shape != b.shape or a.dtype != b.dtype:
            raise Divergence(kind + ".shape", f"{a.dtype}{a.shape}", f"{b.dtype}{b.shape}")
        if not np.array_equal(a, b) or not np.array_equal(np.signbit(a), np.signbit(b)):
            where = np.argwhere((a != b) | (np.signbit(a) != np.signbit(b)))[0]
            raise Divergence(f"{kind}{list(where)}", repr(a[tuple(where)]),
                             repr(b[tuple(where)]))
        return
    if isinstance(a, dict) or isinstance(b, dict):
        if not (isinstance(a, dict) and isinstance(b, dict)):
            raise Divergence(kind + ".type", type(a).__name__, type(b).__name__)
        if list(a) != list(b):
            raise Divergence(kind + ".keys", list(a), list(b))
        for k in a:
            same(f"{kind}.{k}", a[k], b[k])
        return
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)):
        if type(a) is not type(b):
            raise Divergence(kind + ".type", type(a).__name__, type(b).__name__)
        if len(a) != len(b):
            raise Divergence(kind + ".len", len(a), len(b))
        for k, (x, y) in enumerate(zip(a, b)):
            same(f"{kind}[{k}]", x, y)
        return
    if a is None or b is None:
        if a is not b:
            raise Divergence(kind, repr(a), repr(b))
        return
    if scalar_kind(a) != scalar_kind(b):
        raise Divergence(kind + ".type", type(a).__name__, type(b).__name__)
    if a != b or (scalar_kind(a) == "float" and math.copysign(1, a) != math.copysign(1, b)):
        raise Divergence(kind, repr(a), repr(b))


def compare_state(ref, sky, where):
    n = ref.agent_num
    for i in range(n):
        same(f"{where}.avail[{i}]", Reference.call(ref.get_avail_agent_actions, i, ref.n_actions),
             sky.get_avail_agent_actions(i, sky.n_actions))
    same(f"{where}.pos_list", Reference.call(ref.get_pos_list), sky.get_pos_list())
    same(f"{where}.current_start", [int(v) for v in ref.current_start],
         [int(v) for v in sky.current_start])
    same(f"{where}.current_goal", [None if v is None else int(v) for v in ref.current_goal],
         [None if v is None else int(v) for v in sky.current_goal])
    same(f"{where}.xy", [(o[0], o[1]) for o in ref.obs], [(o[0], o[1]) for o in sky.obs])
    same(f"{where}.terminated", [bool(v) for v in ref.terminated],
         [bool(v) for v in sky.terminated])
    same(f"{where}.step_account", ref.step_account, sky.step_account)


def plain_pos_list(pos_list):
    out = []
    for p in pos_list:
        if p["type"] == "n":
            out.append({"type": "n", "pos": int(p["pos"])})
        else:
            out.append({"type": "e", "pos": [int(v) for v in p["pos"]],
                        "current_start": int(p["current_start"]),
                        "current_goal": None if p["current_goal"] is None
                        else int(p["current_goal"])})
    return out


def plain_action(a):
    if isinstance(a, np.integer):
        return int(a)
    return a


def run_episode(reference, maps_dir, task, rng, mode, paths, record=None, cases=None):
    """Flies one episode in both; returns the actions flown; adds the cases met to `cases`.
    Raises Divergence."""
    ref = reference.make(maps_dir, task)
    sky = skylane_env(maps_dir, task)
    same("node_xy", {v: list(ref.pos[v]) for v in sorted(ref.pos)},
         {v: list(sky.pos[v]) for v in sorted(sky.pos)})
    obs_r = Reference.call(ref.reset)
    obs_s = sky.reset()
    same("reset.obs", obs_r, obs_s)
    compare_state(ref, sky, "reset")
    if record is not None:
        record.update({"node_xy": {str(v): list(ref.pos[v]) for v in sorted(ref.pos)},
                       "reset": {"obs": obs_r.tolist(),
                                 "pos_list": plain_pos_list(Reference.call(ref.get_pos_list))},
                       "steps": []})
    actions_flown = []
    try:
        step_both(reference, ref, sky, task, rng, mode, paths, record, actions_flown,
                  set() if cases is None else cases)
    except Divergence as d:
        d.step = len(actions_flown)
        d.actions = actions_flown[-1] if actions_flown else None
        raise
    return actions_flown


def step_both(reference, ref, sky, task, rng, mode, paths, record, actions_flown, cases):
    if any(s == g for s, g in zip(task["starts"], task["goals"])):
        cases.add("A")
    done = [False]
    while not all(done):
        before = [(o[0], o[1]) for o in ref.obs]
        actions = choose_actions(rng, ref, mode, paths)
        actions_flown.append([plain_action(a) for a in actions])
        out_r = Reference.call(ref.step, list(actions))
        out_r = (out_r[0], list(out_r[1]), list(out_r[2]), dict(out_r[3]))
        info_r = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in out_r[3].items()}
        out_s = sky.step(list(actions))
        t = len(actions_flown)
        same("step.obs", out_r[0], out_s[0])
        same("step.rewards", out_r[1], list(out_s[1]))
        same("step.dones", [bool(v) for v in out_r[2]], list(out_s[2]))
        same("step.info", info_r, dict(out_s[3]))
        compare_state(ref, sky, "step")
        if not info_r["collision"]:
            cases |= cases_after_step(reference, ref, before, task["speed"])
        done = out_r[2]
        if record is not None:
            record["cases"] = sorted(cases)
            record["steps"].append({
                "actions": [plain_action(a) for a in actions], "obs": out_r[0].tolist(),
                "rewards": list(out_r[1]), "dones": [bool(v) for v in out_r[2]],
                "info": {"goal": info_r["goal"], "collision": info_r["collision"],
                         "timeup": info_r["timeup"], "step": info_r["step"],
                         "wait": info_r["wait"].tolist(),
                         "distance_from_start": info_r["distance_from_start"].tolist()},
                "xy": [[float(o[0]), float(o[1])] for o in ref.obs],
                "pos_list": plain_pos_list(Reference.call(ref.get_pos_list))})
        if t > task["time_limit"] + 5:
            raise Divergence("episode.length", "ended", "still running")
    same("log", ref.get_log(ref.episode_account), sky.get_log(sky.episode_account))
    if record is not None:
        log = ref.get_log(ref.episode_account)
        record["result"] = {"result": log["result"], "termination_time": log["termination_time"]}


# --- tasks -----------------------------------------------------------------------------------

def map_nodes(maps_dir, name):
    with open(os.path.join(maps_dir, name, "node.csv"), encoding="utf-8") as f:
        return len([line for line in f.read().splitlines()[1:] if line.strip()])


def shortest_paths(ref):
    import networkx as nx  # pylint: disable=import-outside-toplevel
    return {(u, v): p for u, targets in nx.all_pairs_dijkstra_path(ref.G, weight="weight")
            for v, p in targets.items()}


def random_task(rng, name, n_nodes, args):
    drones = rng.randint(2, min(8, max(2, n_nodes // 2)))
    starts = rng.sample(range(n_nodes), drones)
    rest = [v for v in range(n_nodes) if v not in starts]
    goals = rng.sample(rest, drones) if len(rest) >= drones else rng.sample(range(n_nodes), drones)
    if rng.random() < 0.2:  # case A: a drone whose start is its goal
        k = rng.randrange(drones)
        goals[k] = starts[k]
    speed = 5 if rng.random() < 0.85 else rng.choice([3, 4.5, 7])
    return {"map": name, "drones": drones, "starts": starts, "goals": goals,
            "collision": rng.choice(["terminated", "bounceback"]), "speed": speed,
            "time_limit": args.time_limit,
            "reward_list": {"goal": 100, "collision": -10, "wait": -10, "move": -1},
            "state_repre": "onehot_fov"}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--reference", required=True, help="the reference drp-env folder")
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--maps", choices=["all", "public", "constructed"], default="all")
    parser.add_argument("--time-limit", type=int, default=100)
    parser.add_argument("--skylane", default=os.environ.get("SKYLANE_PYTHON_DIR"),
                        help="folder holding the skylane package (default: $SKYLANE_PYTHON_DIR, "
                             "else build/python)")
    parser.add_argument("--record", help="write the reference's episodes here (golden format)")
    parser.add_argument("--record-maps", help="copy the constructed maps into this folder")
    parser.add_argument("--repro", help="replay one repro (the JSON as printed, or a file "
                                            "holding it) and stop")
    args = parser.parse_args()
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, args.skylane or os.path.join(here, "..", "..", "build", "python"))
    reference = Reference(args.reference)
    rng = random.Random(args.seed)
    tmp = tempfile.mkdtemp(prefix="drp-differential-")
    task = load_repro(args.repro) if args.repro else None
    map_seed = task.get("map_seed", args.seed) if task else args.seed
    try:
        constructed = constructed_maps(tmp, random.Random(map_seed + 1000))
        if args.record_maps:
            for name in constructed:
                shutil.copytree(os.path.join(tmp, name), os.path.join(args.record_maps, name),
                                dirs_exist_ok=True)
        if task:
            return repro(reference, tmp, task)
        maps = []
        if args.maps in ("all", "public"):
            maps += [(reference.map_root, m) for m in PUBLIC_MAPS]
        if args.maps in ("all", "constructed"):
            maps += [(tmp, m) for m in constructed]
        return sweep(reference, maps, rng, args)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def sweep(reference, maps, rng, args):
    counts, first, met = {}, {}, {}
    divergent = steps = 0
    record = open(args.record, "w", encoding="utf-8") if args.record else None
    path_cache = {}
    for k in range(args.episodes):
        maps_dir, name = maps[k % len(maps)]
        task = random_task(rng, name, map_nodes(maps_dir, name), args)
        mode = rng.choice(["random", "goal", "invalid"])
        seed = rng.randrange(1 << 30)
        if name not in path_cache:
            path_cache[name] = shortest_paths(reference.make(maps_dir, task))
        rec = dict(task) if record else None
        cases = set()
        try:
            flown = run_episode(reference, maps_dir, task, random.Random(seed), mode,
                                path_cache[name], rec, cases)
            steps += len(flown)
            if record:
                record.write(json.dumps(rec) + "\n")
        except Divergence as d:
            divergent += 1
            if record:
                record.write(json.dumps(dict(rec, diverged=d.kind)) + "\n")
            kind = strip_indices(d.kind)
            counts[kind] = counts.get(kind, 0) + 1
            if kind not in first:
                first[kind] = (d, dict(task, mode=mode, seed=seed, map_seed=args.seed,
                                       public=maps_dir == reference.map_root))
        for case in cases:
            met[case] = met.get(case, 0) + 1
    if record:
        record.close()
    print(f"{args.episodes} episodes ({steps} steps in the identical ones), "
          f"{divergent} divergent")
    print("episodes meeting each case (before any divergence): " +
          ", ".join(f"{c} {met.get(c, 0)}" for c in "ABCDE"))
    for kind in sorted(counts, key=lambda q: -counts[q]):
        d, task = first[kind]
        print(f"  {counts[kind]:5d}  {kind}: first at step {d.step} (actions {d.actions}), "
              f"field {d.kind}: reference {d.reference}, skylane {d.skylane}")
        print(f"         repro: {json.dumps(task)}")
    return 1 if divergent else 0


def strip_indices(kind):
    out, depth = [], 0
    for ch in kind:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def load_repro(path_or_json):
    if os.path.exists(path_or_json):
        with open(path_or_json, encoding="utf-8") as f:
            return json.load(f)
    return json.loads(path_or_json)


def repro(reference, constructed_dir, task):
    maps_dir = reference.map_root if task.get("public") else constructed_dir
    paths = shortest_paths(reference.make(maps_dir, task))
    try:
        flown = run_episode(reference, maps_dir, task, random.Random(task["seed"]), task["mode"],
                            paths)
        print(f"identical: {len(flown)} steps")
        return 0
    except Divergence as d:
        print(f"divergence at step {d.step} (actions {d.actions}), field {d.kind}: "
              f"reference {d.reference}, skylane {d.skylane}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
