#!/usr/bin/python3
"""skylane.VectorEnv(mode="lifelong"): the same deliveries and service steps as skylane-eval's C++
run of the same episode, a hand-computed one-drone case, goals in the observations refreshed as
orders move on, reproducibility from the seed, and ValueError for bad arguments. One-shot mode is
checked unchanged by test_vector_env.py. Run with /usr/bin/python3."""

import heapq
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

sys.path.insert(0, os.environ.get("SKYLANE_PYTHON_DIR", "build/python"))
import skylane  # noqa: E402

BUILD = os.environ.get("SKYLANE_BUILD_DIR", "build")
EVAL = os.path.join(BUILD, "bin", "skylane-eval")

# Fixed orders on near-grid9 (nodes 0..8): (step, pickup, dropoff, deadline).
ORDERS = [(0, 8, 0, -1), (0, 2, 6, -1), (5, 4, 1, 60), (12, 6, 3, -1), (30, 1, 7, -1),
          (31, 5, 3, -1), (70, 0, 8, 90)]


def distances(m):
    """All-pairs shortest-path steps of a map, by Dijkstra over its (u, v, steps) edges."""
    adj = [[] for _ in range(m.num_nodes)]
    for u, v, steps in m.edges.tolist():
        adj[u].append((v, steps))
        adj[v].append((u, steps))
    dist = []
    for s in range(m.num_nodes):
        d = [float("inf")] * m.num_nodes
        d[s] = 0
        heap = [(0, s)]
        while heap:
            du, u = heapq.heappop(heap)
            if du > d[u]:
                continue
            for v, w in adj[u]:
                if du + w < d[v]:
                    d[v] = du + w
                    heapq.heappush(heap, (d[v], v))
        dist.append(d)
    return adj, dist


def shortest_path_actions(env, infos, adj, dist):
    """Each active drone takes the next hop of a shortest path to its current goal (on an edge,
    the far end: its only legal action)."""
    actions = np.full((env.num_envs, env.max_drones), -1, dtype=np.int32)
    for e in range(env.num_envs):
        states = env.world(e).states()
        for d in range(int(infos["num_drones"][e])):
            if not infos["active"][e, d]:
                continue
            node, nxt, goal = int(states[d, 0]), int(states[d, 1]), int(states[d, 4])
            if nxt >= 0:
                actions[e, d] = nxt
            elif node == goal:
                actions[e, d] = node
            else:
                actions[e, d] = min(adj[node], key=lambda vw: (vw[1] + dist[vw[0]][goal],
                                                               vw[0]))[0]
    return actions


def fly(env, seed, adj, dist, check_obs=None):
    """One episode of world(s) with the shortest-path policy; the stats at its end."""
    obs, infos = env.reset(seed=seed)
    while True:
        obs, rewards, terms, truncs, infos = env.step(shortest_path_actions(env, infos, adj, dist))
        if check_obs is not None:
            check_obs(obs, infos)
        if infos["done"].all():
            return env.lifelong_stats(), infos


class LifelongEnvTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.map = skylane.load_map("near-grid9")
        cls.adj, cls.dist = distances(cls.map)

    def make(self, **kw):
        args = dict(map="near-grid9", drones=1, mode="lifelong", horizon=200, orders=ORDERS)
        args.update(kw)
        return skylane.VectorEnv(1, **args)

    def test_matches_cpp_eval(self):
        """One drone: the search module flies shortest paths, so the C++ run of the same episode
        (the same orders, the same starts: task (seed, 0)) must give the same order book."""
        if not os.path.exists(EVAL):
            self.skipTest("skylane-eval not built: " + EVAL)
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "orders.csv")
            with open(path, "w") as f:
                f.write("step,pickup,dropoff,deadline\n")
                for o in ORDERS:
                    f.write("%d,%d,%d,%d\n" % o)
            for seed in (3, 11):
                out = subprocess.run(
                    [EVAL, "--map", "near-grid9", "--mode", "lifelong", "--orders", path,
                     "--policy", "search", "--drones", "1", "--episodes", "1", "--seed",
                     str(seed), "--horizon", "200", "--json", "--quiet"],
                    check=True, capture_output=True, text=True).stdout
                cpp = json.loads(out.strip().splitlines()[-1])
                for orders in (ORDERS, path):  # the list and the file give the same episode
                    env = self.make(orders=orders)
                    stats, _ = fly(env, seed, self.adj, self.dist)
                    s = stats[0]
                    self.assertEqual(s["deliveries"], cpp["deliveries"], (seed, cpp))
                    self.assertGreater(s["deliveries"], 3)
                    self.assertAlmostEqual(s["mean_service_steps"], cpp["mean_service_steps"])
                    self.assertAlmostEqual(s["mean_wait_steps"], cpp["mean_wait_steps"])
                    self.assertEqual(s["deadline_misses"], cpp["deadline_misses"])
                    self.assertEqual(s["orders_released"], cpp["orders_released"])
                    self.assertEqual(s["orders_open_at_end"], cpp["orders_open_at_end"])
                    self.assertEqual(s["steps"], 200)

    def test_hand_computed_single_order(self):
        """One drone, one order at step 0: delivered at dist(start, pickup) + dist(pickup,
        dropoff), the goal column switching from the pick-up to the drop-off on the way."""
        env = self.make(orders=[(0, 8, 0)], horizon=40)
        obs, infos = env.reset(seed=5)
        start = int(env.world(0).starts[0])
        self.assertNotEqual(start, 8)  # else the pick-up happens at once (fine, but not this case)
        self.assertEqual(env.world(0).states()[0, 4], 8)  # the goal is the pick-up
        self.assertEqual(env.order_events(0), [("assigned", 0, 0, start)])
        expect = self.dist[start][8] + self.dist[8][0]
        goals, delivered_at = [], None
        while not infos["done"][0]:
            obs, _, terms, truncs, infos = env.step(
                shortest_path_actions(env, infos, self.adj, self.dist))
            goals.append(int(env.world(0).states()[0, 4]))
            if ("delivered", 0, 0, 0) in env.order_events(0):
                delivered_at = int(infos["step"][0])
                self.assertEqual(infos["deliveries"][0], 1)
                self.assertFalse(infos["active"][0, 0])  # idle now ...
                self.assertFalse(terms[0, 0])  # ... but not terminated
        self.assertEqual(delivered_at, expect)
        self.assertEqual(goals[self.dist[start][8] - 1], 0)  # the drop-off once picked up
        self.assertEqual(goals[0], 8 if self.dist[start][8] > 1 else 0)
        s = env.lifelong_stats(0)
        self.assertEqual(s["service_steps"], [expect])
        self.assertEqual(s["wait_steps"], [self.dist[start][8]])
        self.assertTrue(truncs[0, 0])  # the horizon truncates
        self.assertEqual(infos["step"][0], 40)

    def test_observations_carry_current_goals(self):
        """Every step's observations equal the encoder's on the world's current states, whose
        goals follow the orders (so a learner sees the pick-up, then the drop-off)."""
        env = skylane.VectorEnv(2, map="near-grid9", drones=3, mode="lifelong", horizon=120,
                                order_rate=150, seed=2)
        enc = skylane._core.ObservationEncoder(self.map, "features", 3, False)
        goal_changes = []

        def check(obs, infos):
            for e in range(2):
                if infos["first"][e]:
                    continue
                states = env.world(e).states()
                want, _ = enc.encode(self.map, states, int(infos["step"][e]))
                np.testing.assert_array_equal(obs[e], want)
                goal_changes.append(tuple(states[:, 4]))

        fly(env, 2, self.adj, self.dist, check)
        self.assertGreater(len(set(goal_changes)), 3)

    def test_reproducible_from_seed(self):
        def run(seed, **kw):
            env = skylane.VectorEnv(3, map="near-grid9", drones=2, mode="lifelong", horizon=150,
                                    order_rate=100, seed=seed, num_threads=2, **kw)
            env.reset(seed=seed)
            orders = env.orders()  # episode 0's (a world may autoreset before the others end)
            stats, _ = fly(env, seed, self.adj, self.dist)
            return orders, [(s["deliveries"], s["service_steps"]) for s in stats]

        a, b, c = run(4), run(4), run(5)
        self.assertEqual(a, b)
        self.assertNotEqual(a[0], c[0])
        orders = a[0]
        self.assertNotEqual(orders[0], orders[1])  # each world its own stream
        self.assertGreater(len(orders[0]), 5)
        # World 1 of seed 4 is world 0 of seed 5 (world i is seeded seed + i).
        self.assertEqual(orders[1], c[0][0])
        # The next episode draws a new stream; reset(seed) restarts it.
        env = skylane.VectorEnv(1, map="near-grid9", drones=2, mode="lifelong", horizon=150,
                                order_rate=100, seed=4)
        env.reset(seed=4)
        first = env.orders(0)
        env.reset()
        self.assertNotEqual(env.orders(0), first)
        env.reset(seed=4)
        self.assertEqual(env.orders(0), first)
        # Depots: every pick-up is one of them.
        env = skylane.VectorEnv(1, map="near-grid9", drones=2, mode="lifelong", horizon=500,
                                order_rate=100, depots=[0, 4], seed=1)
        env.reset()
        self.assertTrue({o[1] for o in env.orders(0)} <= {0, 4})

    def test_collision_ends_episode(self):
        """Under end_episode a collision terminates every drone; the stats count it."""
        env = skylane.VectorEnv(1, map="near-grid9", drones=6, mode="lifelong", horizon=300,
                                order_rate=400, seed=1)
        obs, infos = env.reset()
        rng = np.random.default_rng(0)
        while not infos["done"][0]:
            obs, _, terms, truncs, infos = env.step(skylane.random_actions(infos, rng))
        s = env.lifelong_stats(0)
        self.assertTrue(s["ended_by_collision"])  # 6 random drones on 9 nodes collide early
        self.assertTrue(terms[0].all())
        self.assertFalse(truncs[0].any())
        self.assertGreater(s["collisions"], 0)
        self.assertLess(s["steps"], 300)
        self.assertEqual(infos["collisions"][0], s["collisions"])
        # The next step autoresets: a new episode, its own stats.
        obs, _, terms, truncs, infos = env.step(skylane.random_actions(infos, rng))
        self.assertTrue(infos["first"][0])
        self.assertEqual(env.lifelong_stats(0)["steps"], 0)

    def test_bad_arguments(self):
        def bad(pattern, **kw):
            args = dict(map="near-grid9", drones=2, mode="lifelong")
            args.update(kw)
            with self.assertRaisesRegex(ValueError, pattern):
                skylane.VectorEnv(1, **args)

        bad("mode must be 'oneshot' or 'lifelong'", mode="forever")
        bad("dropoff 99 is not a node of near-grid9", orders=[(0, 1, 99)])
        bad(r"orders\[1\]: step 0 comes before", orders=[(5, 1, 2), (0, 2, 3)])
        bad(r"orders\[0\]: dropoff 1 equals the pickup", orders=[(0, 1, 1)])
        bad(r"orders\[0\]: expected", orders=[(0, 1)])
        bad("no such file", orders="/nonexistent/orders.csv")
        bad("horizon must be 1..", horizon=0)
        bad("order rate must be in", order_rate=-1)
        bad("depots: 42 is not a node", depots=[42])
        bad("vanish_at_goal", vanish_at_goal=True)
        bad("horizon=, not max_steps=", max_steps=10)
        bad("orders or order_rate", orders=[(0, 1, 2)], order_rate=5)
        bad("assignment|assigner|nearest", assigner="hungarian")
        with self.assertRaisesRegex(ValueError, "only apply to mode='lifelong'"):
            skylane.VectorEnv(1, map="near-grid9", drones=2, horizon=10)
        with tempfile.NamedTemporaryFile("w", suffix=".csv") as f:
            f.write("step,pickup,dropoff\n0,1,99\n")
            f.flush()
            bad(r"\.csv:2: dropoff: 99 is not a node", orders=f.name)
        env = skylane.VectorEnv(2, map="near-grid9", drones=2, mode="lifelong", horizon=20)
        _, infos = env.reset()
        env.send(np.zeros((1, 2), dtype=np.int32), env_ids=[1])
        with self.assertRaisesRegex(RuntimeError, "world 1 was sent and not received"):
            env.lifelong_stats(1)
        env.lifelong_stats(0)  # world 0 is not in flight
        env.recv()
        self.assertEqual(env.lifelong_stats(1)["steps"], 1)
        one_shot = skylane.VectorEnv(1, map="near-grid9", drones=2)
        _, infos = one_shot.reset()
        self.assertNotIn("deliveries", infos)
        with self.assertRaisesRegex(RuntimeError, "not in mode='lifelong'"):
            one_shot.lifelong_stats()



class LifelongParallelEnvTest(unittest.TestCase):
    """ParallelEnv(mode="lifelong"): the agent-by-agent view of a one-world lifelong VectorEnv."""

    @classmethod
    def setUpClass(cls):
        cls.map = skylane.load_map("near-grid9")
        cls.adj, cls.dist = distances(cls.map)

    def policy(self, env, infos):
        states = env.state()
        actions = {}
        for agent in env.agents:
            d = int(agent.rsplit("_", 1)[1])
            if not infos[agent]["active"]:
                continue  # idle: left out, it waits
            node, nxt, goal = int(states[d, 0]), int(states[d, 1]), int(states[d, 4])
            if nxt >= 0:
                actions[agent] = nxt
            elif node != goal:
                actions[agent] = min(self.adj[node], key=lambda vw: (
                    vw[1] + self.dist[vw[0]][goal], vw[0]))[0]
        return actions

    def test_same_episode_as_the_vector_env_and_agents_stay(self):
        for drones in (3, 1):  # 3: a collision may end it early; 1: it runs to the horizon
            with self.subTest(drones=drones):
                self.fly_beside_the_vector_env(drones)

    def fly_beside_the_vector_env(self, drones):
        kw = dict(map="near-grid9", drones=drones, mode="lifelong", horizon=150, order_rate=120)
        env = skylane.ParallelEnv(seed=6, **kw)
        venv = skylane.VectorEnv(1, seed=6, **kw)
        obs, infos = env.reset(seed=6)
        _, vinfos = venv.reset(seed=6)
        names = ["drone_%d" % d for d in range(drones)]
        self.assertEqual(env.possible_agents, names)
        steps, held = 0, {}
        while env.agents:
            self.assertEqual(len(env.agents), drones)  # nobody leaves before the end
            actions = self.policy(env, infos)
            obs, rewards, terms, truncs, infos = env.step(actions)
            vactions = shortest_path_actions(venv, vinfos, self.adj, self.dist)
            vobs, vrewards, _, _, vinfos = venv.step(vactions)
            steps += 1
            self.assertEqual(bool(vinfos["done"][0]), not env.agents)
            for i, agent in enumerate(names):
                np.testing.assert_array_equal(obs[agent], vobs[0, i])
                self.assertEqual(rewards[agent], float(vrewards[0, i]))
            for kind, order, drone, _ in venv.order_events(0):
                if kind == "assigned":
                    held[drone] = order
                elif kind in ("delivered", "dropped"):
                    held.pop(drone, None)
            for i, agent in enumerate(names):
                self.assertEqual(infos[agent]["order"], held.get(i, -1))
        self.assertEqual(steps, int(vinfos["step"][0]))
        if drones == 1:
            self.assertEqual(steps, 150)
            self.assertTrue(all(truncs.values()))  # the horizon truncates every agent
        self.assertEqual(env.lifelong_stats()["deliveries"], venv.lifelong_stats(0)["deliveries"])
        if drones == 1:
            self.assertGreater(env.lifelong_stats()["deliveries"], 3)
        with self.assertRaises(RuntimeError):
            env.step({})
        env.reset()  # the next episode
        self.assertEqual(len(env.agents), drones)
        self.assertEqual(env.world.step, 0)

    def test_bad_arguments(self):
        with self.assertRaises(ValueError):
            skylane.ParallelEnv(mode="lifelong", server="127.0.0.1:1")
        with self.assertRaises(ValueError):
            skylane.ParallelEnv(mode="forever")
        with self.assertRaises(ValueError):
            skylane.ParallelEnv(mode="lifelong", max_steps=100)  # the horizon is horizon=
        with self.assertRaises(RuntimeError):
            skylane.ParallelEnv().lifelong_stats()

if __name__ == "__main__":
    unittest.main()
