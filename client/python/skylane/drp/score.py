"""The DRP challenge's scoring loop over the drop-in: a submission file defining policy(obs, env)
runs on every problem, and each problem gets the fields the challenge's scorer writes.

    /usr/bin/python3 -m skylane.drp.score --policy my_policy.py [--problems FILE] [--maps DIR]
        [--episodes 10] [--json-out FILE] [--actions]

Per problem, over its episodes: runtime (mean seconds per episode, policy and environment),
distance (mean of the summed distance_from_start of the episode's log), time_step (mean
termination step), goal_rate (mean fraction of drones on their goal node at the end, from
get_pos_list), goal_count (episodes in which all were), subtotal_cost (mean of the sum over drones
of the step at which the drone's reward was 100 — its arrival — or 100 if it never arrived; a
reward of -50 with no arrival yet also counts 100, as the challenge's scorer reads it), plus the
episodes with a collision. The final cost is the sum of the subtotal costs.
`skylane-drp score --policy FILE.py` runs this and adds the lower bounds.
"""

import argparse
import importlib.util
import json
import os
import stat
import sys
import time

from . import make
from .env import drp_maps_dir


def load_policy(path):
    """The policy(obs, env) function of a submission file (its folder goes on sys.path first,
    so the file may import its neighbours)."""
    path = os.path.abspath(path)
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such policy file")
    folder = os.path.dirname(path)
    if folder not in sys.path:
        sys.path.insert(0, folder)
    spec = importlib.util.spec_from_file_location("submitted_policy", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    if not callable(getattr(module, "policy", None)):
        raise ValueError(f"{path}: defines no policy(obs, env) function")
    return module


MAX_PROBLEMS_BYTES = 64 << 20  # a problems file larger than this is refused before it is read


def read_regular_file(path, max_bytes, what):
    """The text of a regular file of at most max_bytes, opened as the C++ loaders open theirs
    (common/core/file_read.h): without blocking on a FIFO, refusing anything that is not a
    regular file (/dev/zero, a FIFO, a directory) before reading. Raises ValueError naming it."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as e:
        raise ValueError(f"{path}: cannot open {what} ({e.strerror})") from e
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"{path}: {what} is not a regular file")
        if st.st_size > max_bytes:
            raise ValueError(f"{path}: {what} is larger than {max_bytes} bytes ({st.st_size})")
        chunks, left = [], st.st_size
        while left > 0:
            chunk = os.read(fd, left)
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    finally:
        os.close(fd)
    try:
        return b"".join(chunks).decode("utf-8")
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: {what} is not UTF-8 ({e})") from e


def read_problems(path):
    """The problems ({"instances": [{"id", "map", "drones" (or "drone_num"/"agent_num"),
    "start", "goal"}]})."""
    data = json.loads(read_regular_file(path, MAX_PROBLEMS_BYTES, "problems file"))
    if not isinstance(data, dict) or not isinstance(data.get("instances"), list):
        raise ValueError(f"{path}: expected an \"instances\" array")
    problems = []
    for k, p in enumerate(data["instances"]):
        try:
            drones = next(p[key] for key in ("drones", "drone_num", "agent_num") if key in p)
            problems.append({"id": p["id"], "map": p["map"], "drones": int(drones),
                             "start": list(p["start"]), "goal": list(p["goal"])})
        except (KeyError, StopIteration, TypeError) as e:
            raise ValueError(f"{path}: instances[{k}]: missing or bad field ({e})") from e
    return problems


def score_problem(problem, policy, episodes, maps_dir, record_actions=False):
    """One problem's line of the score (the challenge's loop, episode by episode)."""
    drones = problem["drones"]
    goal_arr = problem["goal"]
    env = make(f"drp_env:drp-{drones}agent_{problem['map']}-v2", state_repre_flag="onehot_fov",
               goal_array=goal_arr, start_ori_array=problem["start"], maps_dir=maps_dir)
    runtimes, goal_rates, costs, collided, actions_log = [], [], [], 0, []
    for epi in range(episodes):
        start = time.time()
        obs = env.reset()
        goal_step = [None] * drones
        any_collision = False
        done = [False] * drones
        while not all(done):
            actions = policy(obs, env)
            if record_actions and epi == 0:
                actions_log.append([int(a) for a in actions])
            obs, reward, done, info = env.step(actions)
            any_collision = any_collision or info["collision"]
            for i in range(drones):
                if reward[i] == 100:
                    goal_step[i] = info["step"]
                elif reward[i] == -50 and goal_step[i] is None:
                    goal_step[i] = 100
        goal_step = [100 if s is None else s for s in goal_step]
        pos = env.get_pos_list()
        on_goal = sum(1 for i, p in enumerate(pos) if p["type"] == "n" and p["pos"] == goal_arr[i])
        runtimes.append(time.time() - start)
        goal_rates.append(on_goal / drones)
        costs.append(sum(goal_step))
        collided += 1 if any_collision else 0
    logs = [env.get_log(epi + 1) for epi in range(episodes)]
    line = {
        "instance_id": problem["id"],
        "map": problem["map"],
        "drones": drones,
        "runtime": sum(runtimes) / episodes,
        "distance": sum(float(sum(log["distance_from_start"])) for log in logs) / episodes,
        "time_step": sum(log["termination_time"] for log in logs) / episodes,
        "goal_rate": sum(goal_rates) / episodes,
        "goal_count": goal_rates.count(1.0),
        "subtotal_cost": sum(costs) / episodes,
        "collision_episodes": collided,
    }
    if record_actions:
        line["actions"] = actions_log
    return line


def score(problems, policy, episodes=10, maps_dir=None, record_actions=False):
    """{"Score": [one line per problem], "final cost": the sum of the subtotal costs}."""
    maps_dir = maps_dir or drp_maps_dir()
    lines = [score_problem(p, policy, episodes, maps_dir, record_actions) for p in problems]
    return {"Score": lines, "final cost": sum(line["subtotal_cost"] for line in lines)}


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python3 -m skylane.drp.score", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", required=True, help="a file defining policy(obs, env)")
    parser.add_argument("--problems", default=os.path.join(drp_maps_dir(), "problems.json"))
    parser.add_argument("--maps", default=None, help="folder of map_NAME/ folders")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--json-out", default=None, help="write the score here (default: stdout)")
    parser.add_argument("--actions", action="store_true",
                        help="add each problem's first-episode joint actions")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes {args.episodes}: must be at least 1")
    try:
        module = load_policy(args.policy)
        problems = read_problems(args.problems)
        result = score(problems, module.policy, args.episodes, args.maps, args.actions)
    except (ValueError, OSError) as e:
        print(f"skylane.drp.score: {e}", file=sys.stderr)
        return 2
    result["Author"] = getattr(module, "TEAM_NAME", os.path.basename(args.policy))
    text = json.dumps(result, indent=1)
    if args.json_out:
        with open(args.json_out, "w", encoding="utf-8") as f:
            f.write(text + "\n")
    else:
        print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
