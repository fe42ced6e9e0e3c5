"""DrpEnv: the reference drp_env's DrpEnv interface on skylane's C++ DRP episode.

Same constructor keywords, reset() returning the observations, step() returning the 4-tuple
(obs, rewards, dones, info), get_avail_agent_actions, get_pos_list, get_log, get_obs, and the
attributes a submission reads. The rules live in C++ (common/drp/drp_episode.h); this class only
holds the set-up and the views a submission looks at. See docs/DRP.md ("The Python drop-in").
"""

import copy
import math
import os

import numpy as np

from .. import _core
from ..spaces import Box, Discrete

DEFAULT_REWARDS = {"goal": 100, "collision": -10, "wait": -10, "move": -1}
STATE_REPRESENTATIONS = ("onehot_fov",)


def drp_maps_dir():
    """Where map_NAME/ folders are looked up: $SKYLANE_DRP_MAPS_DIR, the installed package's
    maps/drp, else the source tree's maps/drp."""
    env = os.environ.get("SKYLANE_DRP_MAPS_DIR")
    if env:
        return env
    packaged = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                            "maps", "drp")
    if os.path.isdir(packaged):
        return packaged
    return _core.drp_maps_dir()


def reference_avail_order(num_nodes, edges):
    """For each node, its available actions in the order the reference lists them: it walks
    networkx's Graph.edges() (nodes in id order, each node's neighbours in the order edge.csv
    introduced them, every edge once from its first end) and collects the node's neighbours,
    then appends the node itself."""
    adjacency = [[] for _ in range(num_nodes)]
    for u, v in edges:
        if v not in adjacency[u]:
            adjacency[u].append(v)
        if u not in adjacency[v]:
            adjacency[v].append(u)
    order = []
    for node in range(num_nodes):
        before = sorted(n for n in adjacency[node] if n < node)  # edges (n, node), n seen first
        after = [n for n in adjacency[node] if n > node]         # edges (node, n)
        order.append(before + after + [node])
    return order


def checked_arguments(state_repre_flag, collision, reward_list):
    """The reward table to use (the default where reward_list is None), after checking the
    constructor's arguments both DrpEnv and RemoteDrpEnv take; ValueError naming the bad one."""
    if state_repre_flag not in STATE_REPRESENTATIONS:
        raise ValueError(f"state_repre_flag {state_repre_flag!r}: only "
                         f"{', '.join(STATE_REPRESENTATIONS)} is offered")
    if collision not in ("terminated", "bounceback"):
        raise ValueError(f"collision {collision!r}: expected 'terminated' or 'bounceback'")
    reward_list = dict(DEFAULT_REWARDS if reward_list is None else reward_list)
    for key in DEFAULT_REWARDS:
        if key not in reward_list:
            raise ValueError(f"reward_list has no {key!r} entry")
    return reward_list


def reference_graph(num_nodes, edges, pos):
    """The map as a networkx Graph (nodes 0..num_nodes-1, edges with their Euclidean `weight`),
    built as the reference builds it; needs networkx (python3-networkx)."""
    import networkx as nx  # pylint: disable=import-outside-toplevel
    graph = nx.Graph()
    graph.add_nodes_from(range(num_nodes))
    graph.add_edges_from(edges)
    graph.add_weighted_edges_from(
        (u, v, np.sqrt((pos[u][0] - pos[v][0]) ** 2 + (pos[u][1] - pos[v][1]) ** 2))
        for u, v in edges)
    return graph


def _spaces(num_nodes, agent_num):
    try:  # the reference's types when gym is there
        import gym  # noqa: F401  pylint: disable=import-outside-toplevel
        action = gym.spaces.Tuple(tuple([gym.spaces.Discrete(num_nodes)] * agent_num))
        box = gym.spaces.Box(np.zeros(num_nodes * 2), np.array([100] * (num_nodes * 2)))
        return action, gym.spaces.Tuple(tuple([box] * agent_num))
    except ImportError:
        return (tuple(Discrete(num_nodes) for _ in range(agent_num)),
                tuple(Box(0.0, 100.0, (num_nodes * 2,), dtype=np.float64)
                      for _ in range(agent_num)))


class DrpEnv:
    """The DRP environment with the reference's interface, stepped in C++.

    DrpEnv(agent_num, speed, start_ori_array, goal_array, visu_delay, state_repre_flag,
           time_limit, collision, map_name="map_3x3", reward_list=None, maps_dir=None)

    start_ori_array / goal_array: one node per drone, or [] for random distinct nodes drawn
    with numpy's global generator at every reset (as the reference does). collision:
    "terminated" or "bounceback". state_repre_flag: "onehot_fov". maps_dir: a folder of
    map_NAME/{node,edge}.csv folders (default: drp_maps_dir()). visu_delay is accepted and
    unused (there is no window).
    """

    metadata = {"render_modes": []}

    def __init__(self, agent_num, speed, start_ori_array, goal_array, visu_delay,
                 state_repre_flag, time_limit, collision, map_name="map_3x3", reward_list=None,
                 maps_dir=None):
        reward_list = checked_arguments(state_repre_flag, collision, reward_list)
        self.agent_num = int(agent_num)
        self.n_agents = self.agent_num
        self.speed = speed
        self.visu_delay = visu_delay
        self.state_repre_flag = state_repre_flag
        self.time_limit = time_limit
        self.collision = collision
        self.map_name = map_name
        self.reward_list = reward_list
        self.r_goal = reward_list["goal"]
        self.r_coll = reward_list["collision"]
        self.r_wait = reward_list["wait"]
        self.r_move = reward_list["move"]
        # Which rewards are Python ints, as the reference's expressions give them: bit k for
        # DrpRewardKind k (collision, goal, parked = the literal 0, wait, move).
        rewards = [self.r_coll * speed, self.r_goal, 0, self.r_wait * speed, self.r_move * speed]
        int_rewards = sum(1 << k for k, r in enumerate(rewards)
                          if isinstance(r, (int, np.integer)))
        self.maps_dir = maps_dir or drp_maps_dir()
        folder = os.path.join(self.maps_dir, map_name)
        if not os.path.isdir(folder):
            raise ValueError(f"map {map_name!r}: no folder {folder} (map_NAME/node.csv, edge.csv)")
        self._core = _core.DrpCore(folder, map_name, float(speed), collision, int(time_limit),
                                   float(self.r_goal), float(self.r_coll), float(self.r_wait),
                                   float(self.r_move), int_rewards)
        self.n_nodes = self._core.num_nodes
        self.n_actions = self.n_nodes
        if self.agent_num < 1 or self.agent_num > self.n_nodes:
            raise ValueError(f"agent_num {agent_num}: the map has {self.n_nodes} nodes")
        self._edges = self._core.edges
        self._core.set_avail_order(reference_avail_order(self.n_nodes, self._edges))
        self.pos = {v: [x, y] for v, (x, y) in enumerate(self._core.node_xy)}
        self.input_start_ori_array = copy.deepcopy(list(start_ori_array))
        self.input_goal_array = copy.deepcopy(list(goal_array))
        self._check_nodes(self.input_start_ori_array, "start_ori_array")
        self._check_nodes(self.input_goal_array, "goal_array")
        self.start_ori_array = list(self.input_start_ori_array)
        self.goal_array = list(self.input_goal_array)
        self._draw_missing()
        self.action_space, self.observation_space = _spaces(self.n_nodes, self.agent_num)
        self._graph = None
        self.episode_account = 0
        self._obs = None
        # Straight to C++ unless a subclass overrides them (a Python frame less per call).
        if type(self).step is DrpEnv.step:
            self.step = self._core.step
        if type(self).get_avail_agent_actions is DrpEnv.get_avail_agent_actions:
            self.get_avail_agent_actions = self._core.avail

    def _check_nodes(self, nodes, what):
        if nodes and len(nodes) != self.agent_num:
            raise ValueError(f"{what} has {len(nodes)} nodes for {self.agent_num} drones")
        for v in nodes:
            if not 0 <= int(v) < self.n_nodes:
                raise ValueError(f"{what}: node {v} is not a node of {self.map_name} "
                                 f"(0..{self.n_nodes - 1})")

    def _draw_missing(self):
        nodes = list(range(self.n_nodes))
        if not self.start_ori_array:
            self.start_ori_array = []
            for _ in range(self.agent_num):
                v = int(np.random.choice(nodes))
                self.start_ori_array.append(v)
                nodes.remove(v)
        else:
            nodes = [v for v in nodes if v not in self.start_ori_array]
        if not self.goal_array:
            self.goal_array = []
            for _ in range(self.agent_num):
                v = int(np.random.choice(nodes))
                self.goal_array.append(v)
                nodes.remove(v)

    # --- the reference's methods -----------------------------------------------------------

    def reset(self):
        """Starts an episode (new random starts/goals where the constructor got []) and returns
        the observations, a float array [agent_num, 2 * n_nodes]."""
        self.start_ori_array = copy.deepcopy(self.input_start_ori_array)
        self.goal_array = copy.deepcopy(self.input_goal_array)
        self._draw_missing()
        self.episode_account += 1
        return self._core.reset([int(v) for v in self.start_ori_array],
                                [int(v) for v in self.goal_array])

    def step(self, joint_action):
        """One simultaneous step: (obs, rewards, dones, info) exactly as the reference returns
        them; info = {goal, collision, timeup, distance_from_start, step, wait}."""
        return self._core.step(joint_action)

    def get_avail_agent_actions(self, agent_id, n_actions):
        """(one-hot float array of n_actions, list of node ids) of the drone's available
        actions, in the reference's order."""
        return self._core.avail(agent_id, n_actions)

    def _get_avail_agent_actions(self, agent_id, n_actions):
        return self._core.avail(agent_id, n_actions)

    def get_obs(self):
        """The drones' (x, y, start, goal) as the reference keeps them (its `obs`)."""
        return self.obs

    def get_pos_list(self):
        """Per drone {"type": "n", "pos": node} or {"type": "e", "pos": (a, b), "current_goal",
        "current_start", "obs"}."""
        return self._core.pos_list()

    def get_log(self, epi):
        """The log of episode epi (1 = the first reset): result, termination_time,
        distance_from_start."""
        return self._core.log[epi]

    @property
    def log(self):
        return self._core.log

    def render(self, mode="human"):  # pylint: disable=unused-argument
        return None

    def close(self):
        return None

    # --- the attributes a submission reads -------------------------------------------------

    @property
    def obs(self):
        return tuple(np.array([x, y, self.start_ori_array[i], self.goal_array[i]])
                     for i, (x, y, *_rest) in enumerate(self._core.states()))

    @property
    def current_start(self):
        return [s[3] for s in self._core.states()]

    @property
    def current_goal(self):
        return [None if s[4] < 0 else s[4] for s in self._core.states()]

    @property
    def terminated(self):
        return [bool(s[7]) for s in self._core.states()]

    @property
    def step_account(self):
        return self._core.step_count

    @property
    def G(self):  # pylint: disable=invalid-name
        """The map as a networkx Graph (nodes, edges with their Euclidean `weight`), built as the
        reference builds it; needs networkx (python3-networkx)."""
        if self._graph is None:
            self._graph = reference_graph(self.n_nodes, self._edges, self.pos)
        return self._graph

    @property
    def edge_labels(self):
        return {(u, v): int(math.sqrt((self.pos[u][0] - self.pos[v][0]) ** 2 +
                                      (self.pos[u][1] - self.pos[v][1]) ** 2))
                for u, v in self._edges}

    @property
    def unwrapped(self):
        return self
