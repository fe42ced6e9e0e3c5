"""Checks of our own mirroring PettingZoo's parallel_api_test and parallel_seed_test (PettingZoo is
not installable here): dict keys and types, spaces, agents leaving, masks honoured, and the same
seed giving the same whole trajectory, step by step."""

import numpy as np


def _assert(cond, message):
    if not cond:
        raise AssertionError(message)


def parallel_api_check(env, num_cycles=300):
    """Runs num_cycles steps of masked random actions (resetting when every agent is done) and
    checks the ParallelEnv contract at every step. Returns the number of episodes finished."""
    possible = list(env.possible_agents)
    _assert(len(possible) > 0 and len(set(possible)) == len(possible), "possible_agents")
    obs, infos = env.reset(seed=42)
    episodes = 0
    _check_reset(env, obs, infos, possible)
    for agent in possible:
        env.action_space(agent).seed(7)
    for _ in range(num_cycles):
        if not env.agents:
            episodes += 1
            obs, infos = env.reset()
            _check_reset(env, obs, infos, possible)
        before = list(env.agents)
        actions = {}
        for agent in before:
            mask = infos[agent]["action_mask"]
            _assert(mask.dtype == np.int8 and mask.shape == (env.action_space(agent).n,),
                    "mask dtype/shape of %s: %s %s" % (agent, mask.dtype, mask.shape))
            _assert(mask.sum() >= 1, "a live agent has a legal action")
            a = env.action_space(agent).sample(mask)
            _assert(mask[a] == 1, "sample(mask) honours the mask")
            _assert(env.action_space(agent).contains(a), "action in action_space")
            actions[agent] = a
        obs, rewards, terms, truncs, infos = env.step(actions)
        for name, d in (("observations", obs), ("rewards", rewards), ("terminations", terms),
                        ("truncations", truncs), ("infos", infos)):
            _assert(isinstance(d, dict), "%s is a dict" % name)
            _assert(set(d) == set(before), "%s keys %s != agents before the step %s"
                    % (name, sorted(d), sorted(before)))
        for agent in before:
            _assert(isinstance(rewards[agent], (int, float, np.floating)), "reward is a number")
            _assert(isinstance(terms[agent], (bool, np.bool_)), "termination is a bool")
            _assert(isinstance(truncs[agent], (bool, np.bool_)), "truncation is a bool")
            _assert(not (terms[agent] and truncs[agent]), "terminated and truncated at once")
            _assert(env.observation_space(agent).contains(obs[agent]),
                    "observation of %s in its space" % agent)
            _assert("action_mask" in infos[agent], "infos carry the action mask")
            if terms[agent] or truncs[agent]:
                _assert(agent not in env.agents, "a done agent leaves env.agents")
                _assert(infos[agent]["action_mask"].sum() == 0, "a done agent has no action")
            else:
                _assert(agent in env.agents, "a live agent stays")
        _assert(set(env.agents) <= set(before), "no agent joins mid-episode")
        _assert(env.num_agents == len(env.agents), "num_agents")
    return episodes


def _check_reset(env, obs, infos, possible):
    _assert(isinstance(obs, dict) and isinstance(infos, dict), "reset returns two dicts")
    _assert(list(env.agents) == possible, "agents == possible_agents after reset")
    _assert(set(obs) == set(env.agents) and set(infos) == set(env.agents), "reset keys")
    for agent in env.agents:
        _assert(env.observation_space(agent) is env.observation_space(agent), "same space object")
        _assert(env.action_space(agent) is env.action_space(agent), "same space object")
        _assert(env.observation_space(agent).contains(obs[agent]), "reset observation in space")
        _assert(obs[agent].dtype == np.float32, "float32 observation")


def trajectory(env, seed, episodes):
    """Every step of `episodes` episodes with masked random actions whose generator is seeded by
    `seed` too: [(observations, rewards, terminations, truncations, masks), ...]."""
    out = []
    obs, infos = env.reset(seed=seed)
    for agent in env.possible_agents:
        env.action_space(agent).seed(seed)
    for e in range(episodes):
        if e > 0:
            obs, infos = env.reset()
        out.append(("reset", _copy(obs), _masks(infos)))
        while env.agents:
            actions = {a: env.action_space(a).sample(infos[a]["action_mask"]) for a in env.agents}
            obs, rewards, terms, truncs, infos = env.step(actions)
            out.append((actions, _copy(obs), dict(rewards), dict(terms), dict(truncs),
                        _masks(infos)))
    return out


def _copy(obs):
    return {a: np.array(o, copy=True) for a, o in obs.items()}


def _masks(infos):
    return {a: np.array(i["action_mask"], copy=True) for a, i in infos.items()}


def same_trajectory(a, b):
    """Raises AssertionError naming the first step where two trajectories differ."""
    _assert(len(a) == len(b), "trajectories have %d and %d steps" % (len(a), len(b)))
    for t, (x, y) in enumerate(zip(a, b)):
        _assert(len(x) == len(y), "step %d: different kinds" % t)
        for part, (u, v) in enumerate(zip(x, y)):
            if isinstance(u, dict):
                _assert(set(u) == set(v), "step %d part %d: keys %s != %s" % (t, part, u, v))
                for k in u:
                    _assert(np.array_equal(np.asarray(u[k]), np.asarray(v[k])),
                            "step %d part %d agent %s: %s != %s" % (t, part, k, u[k], v[k]))
            else:
                _assert(u == v, "step %d part %d: %s != %s" % (t, part, u, v))


def parallel_seed_check(make_env, seed=0, episodes=3):
    """Two fresh envs with the same seed give the same whole trajectory; a different seed gives a
    different one."""
    a = trajectory(make_env(), seed, episodes)
    b = trajectory(make_env(), seed, episodes)
    same_trajectory(a, b)
    c = trajectory(make_env(), seed + 1, episodes)
    try:
        same_trajectory(a, c)
    except AssertionError:
        return a
    raise AssertionError("seeds %d and %d gave the same trajectory" % (seed, seed + 1))
