'use strict';
// The search module's default ("improved") rule, ported from common/policy/search_policy.cpp
// (docs/SEARCH.md): every drone simulates the same rule for all drones in priority order (fewer
// remaining steps first, then lower id), nodes a drone flies toward are reserved, a drone may
// follow one that is leaving, and a drone in the way of a waiting higher-priority drone steps
// aside. Given the same observation it names the same node as the C++ SearchPolicy (the
// paper's rule and the fleet rule are not ported).
//
// A drone state is {node, onEdge, next, progress, edgeSteps, status, goal} (status 0 active,
// 1 arrived, 2 crashed); an observation {drone, drones: [state...]}.

const { UNREACHABLE, NO_NODE, MinHeap } = require('./shortest_paths');

const STATUS_ACTIVE = 0;
const STATUS_ARRIVED = 1;
const NO_DRONE = -1;

function active(d) { return d.status === STATUS_ACTIVE; }

// common/core/rules.h OccupiesNode.
function occupiesNode(d, n, vanishAtGoal) {
  if (d.onEdge || d.node !== n) return false;
  if (d.status === STATUS_ACTIVE) return true;
  if (d.status === STATUS_ARRIVED) return !vanishAtGoal;
  return false;
}

function prioLess(a, b) { return a[0] < b[0] || (a[0] === b[0] && a[1] < b[1]); }

class SearchPolicy {
  // paths: ShortestPaths of the room's map; vanishAtGoal must match the room's config.
  constructor(paths, { vanishAtGoal = true, beta = 0 } = {}) {
    if (!(beta >= 0)) throw new RangeError(`search_policy.js: beta must be >= 0, got ${beta}`);
    this.paths = paths;
    this.graph = paths.graph;
    this.vanishAtGoal = vanishAtGoal;
    let maxK = 1;
    for (let u = 0; u < this.graph.numNodes; ++u) {
      for (const nb of this.graph.neighbors(u)) maxK = Math.max(maxK, nb.steps);
    }
    this.beta = beta > 0 ? beta : 2 * maxK + 1;
  }

  get name() { return 'search'; }

  // [remaining steps, id]: smaller first.
  priority(drones, j) {
    const d = drones[j];
    if (!active(d)) return [UNREACHABLE, j];
    if (d.onEdge) return [d.edgeSteps - d.progress + this.paths.distance(d.next, d.goal), j];
    return [this.paths.distance(d.node, d.goal), j];
  }

  // The node obs.drones[obs.drone] names this step (its own node = wait).
  act(obs) {
    const me = obs.drones[obs.drone];
    if (!active(me)) return me.node;
    if (me.onEdge) return me.next;
    return this.simulate(obs.drones).action[obs.drone];
  }

  // Every drone's decision under this rule.
  jointActions(obs) { return this.simulate(obs.drones).action; }

  escapeCost(drones, i, j, escape) {
    const g = this.graph;
    const numNodes = g.numNodes;
    const dj = drones[j];
    const pj = dj.node;
    const dgj = this.paths.distancesTo(dj.goal);
    const onPath = new Uint8Array(numNodes);
    const stack = [pj];
    onPath[pj] = 1;
    while (stack.length > 0) {
      const a = stack.pop();
      for (const nb of g.neighbors(a)) {
        if (!onPath[nb.node] && dgj[a] < UNREACHABLE && nb.steps + dgj[nb.node] === dgj[a]) {
          onPath[nb.node] = 1;
          stack.push(nb.node);
        }
      }
    }
    escape.length = numNodes;
    escape.fill(UNREACHABLE);
    const closed = new Uint8Array(numNodes);
    closed[pj] = 1;
    for (let k = 0; k < drones.length; ++k) {
      if (k !== i && k !== j && occupiesNode(drones[k], drones[k].node, this.vanishAtGoal)) {
        closed[drones[k].node] = 1;
      }
    }
    const heap = new MinHeap();
    for (let x = 0; x < numNodes; ++x) {
      if (!closed[x] && !onPath[x]) {
        escape[x] = 0;
        heap.push(0, x);
      }
    }
    while (heap.size > 0) {
      const [d, x] = heap.pop();
      if (d !== escape[x]) continue;
      for (const nb of g.neighbors(x)) {
        if (closed[nb.node] || d + nb.steps >= escape[nb.node]) continue;
        escape[nb.node] = d + nb.steps;
        heap.push(d + nb.steps, nb.node);
      }
    }
    const u = drones[i].node;
    let best = UNREACHABLE;
    for (const nb of g.neighbors(u)) {
      if (!closed[nb.node] && escape[nb.node] < UNREACHABLE) {
        best = Math.min(best, nb.steps + escape[nb.node]);
      }
    }
    return best;
  }

  simulate(drones) {
    const g = this.graph;
    const n = drones.length;
    const numNodes = g.numNodes;
    const beta = this.beta;
    const plan = {
      decided: new Uint8Array(n),
      action: new Array(n).fill(NO_NODE),
      target: new Array(n).fill(NO_NODE),
    };
    const order = [];
    const occupant = new Array(numNodes).fill(NO_DRONE);
    for (let j = 0; j < n; ++j) {
      const d = drones[j];
      if (occupiesNode(d, d.node, this.vanishAtGoal) && occupant[d.node] === NO_DRONE) {
        occupant[d.node] = j;
      }
      if (!active(d)) {
        plan.decided[j] = 1;
        plan.action[j] = d.node;
        continue;
      }
      if (d.onEdge) {
        plan.decided[j] = 1;
        plan.action[j] = d.next;
        plan.target[j] = d.next;
        continue;
      }
      order.push(j);
    }
    const prio = [];
    for (let j = 0; j < n; ++j) prio.push(this.priority(drones, j));
    order.sort((a, b) => (prioLess(prio[a], prio[b]) ? -1 : prioLess(prio[b], prio[a]) ? 1 : 0));
    const hop = new Array(n).fill(NO_NODE);
    for (const j of order) hop[j] = this.paths.nextHop(drones[j].node, drones[j].goal);
    // Stay-at-goal: parked drones never move again, so decisions route around them.
    const around = Array.from({ length: n }, () => null);
    if (!this.vanishAtGoal) {
      const parked = new Uint8Array(numNodes);
      let any = false;
      for (const d of drones) {
        if (d.status === STATUS_ARRIVED && !d.onEdge) {
          parked[d.node] = 1;
          any = true;
        }
      }
      for (const j of any ? order : []) {
        const dist = new Int32Array(numNodes).fill(UNREACHABLE);
        const heap = new MinHeap();
        dist[drones[j].goal] = 0;
        heap.push(0, drones[j].goal);
        while (heap.size > 0) {
          const [d, x] = heap.pop();
          if (d !== dist[x]) continue;
          for (const nb of g.neighbors(x)) {
            if (parked[nb.node] || d + nb.steps >= dist[nb.node]) continue;
            dist[nb.node] = d + nb.steps;
            heap.push(d + nb.steps, nb.node);
          }
        }
        around[j] = dist;
        const u = drones[j].node;
        hop[j] = NO_NODE;
        for (const nb of g.neighbors(u)) {
          if (dist[u] < UNREACHABLE && dist[nb.node] < UNREACHABLE &&
              nb.steps + dist[nb.node] === dist[u]) {
            hop[j] = nb.node;
            break;
          }
        }
      }
    }

    const reservedFor = new Array(numNodes).fill(NO_DRONE);
    const decide = (i, mayRedecide) => {
      const me = drones[i];
      const u = me.node;
      const goal = me.goal;
      const dg = this.paths.distancesTo(goal);

      const blocked = (v) => {
        if (reservedFor[v] !== NO_DRONE && reservedFor[v] !== i) return true;
        const occ = occupant[v];
        if (occ !== NO_DRONE && occ !== i) {
          // Following a drone that is leaving v (not toward u) is safe.
          const leaving = plan.decided[occ] && plan.target[occ] !== NO_NODE &&
                          plan.target[occ] !== u && active(drones[occ]);
          if (!leaving) return true;
        }
        for (let j = 0; j < n; ++j) {
          if (j === i) continue;
          const d = drones[j];
          if (!active(d)) continue;
          if (d.onEdge) {
            if (d.node === v && d.next === u) return true; // head-on on the nearest edge
            if (d.next === v) return true;                 // v is reserved for that drone
            continue;
          }
          if (plan.decided[j] && plan.target[j] === v) return true; // a higher-priority drone flies there
        }
        return false;
      };

      const vc = new Array(numNodes).fill(-1.0);
      const specHop = this.paths.nextHop(u, goal);
      const open = []; // unblocked neighbours, by id
      for (const nb of g.neighbors(u)) {
        const v = nb.node;
        if (dg[v] >= UNREACHABLE || blocked(v)) continue;
        open.push(v);
        if (v === specHop) {
          vc[v] = 0.0;
        } else {
          const extra = nb.steps + dg[v] - dg[u];
          vc[v] = extra === 0 ? 0.0 : -extra / beta;
        }
      }
      let waitSafe = true;
      for (let j = 0; j < n; ++j) {
        if (j !== i && active(drones[j]) && plan.decided[j] && plan.target[j] === u) {
          waitSafe = false; // someone is flying into u: staying means a collision
        }
      }
      // Yield. Head-on: i wants j's node and j wants u; the one that can get off the other's
      // shortest paths sooner steps aside (ties: the lower priority). Otherwise: a
      // higher-priority drone waits because it wants u.
      let yieldTo = NO_DRONE;
      const escape = [];
      for (const j of order) {
        if (j === i || hop[i] !== drones[j].node || hop[j] !== u) continue;
        const mine = this.escapeCost(drones, i, j, escape);
        const theirs = this.escapeCost(drones, j, i, []);
        if (mine < theirs || (mine === theirs && prioLess(prio[j], prio[i]))) yieldTo = j;
        break;
      }
      if (yieldTo === NO_DRONE) {
        for (const j of order) {
          if (j === i || !plan.decided[j] || !prioLess(prio[j], prio[i])) continue;
          if (plan.target[j] === NO_NODE && hop[j] === u) {
            yieldTo = j;
            this.escapeCost(drones, i, j, escape);
            break;
          }
        }
      }
      if (yieldTo !== NO_DRONE && open.length > 0) waitSafe = false;
      vc[u] = waitSafe ? -1.0 / beta : -1.0;

      let choice = u;
      if (yieldTo !== NO_DRONE && open.length > 0) {
        // Step aside along the quickest way off the yielded-to drone's shortest paths:
        // the least (escape steps, -coll, id).
        const key = (v) => [escape[v] >= UNREACHABLE ? UNREACHABLE : g.steps(u, v) + escape[v],
                            -vc[v], v];
        let bestKey = null;
        for (const v of open) {
          const k = key(v);
          if (bestKey === null || k[0] < bestKey[0] || (k[0] === bestKey[0] &&
              (k[1] < bestKey[1] || (k[1] === bestKey[1] && k[2] < bestKey[2])))) {
            bestKey = k;
            choice = v;
          }
        }
      } else {
        // The decision score is coll(V), except around parked drones (stay-at-goal).
        const score = vc.slice();
        if (around[i] !== null) {
          const da = around[i];
          for (const v of open) {
            const extra = da[u] >= UNREACHABLE || da[v] >= UNREACHABLE
              ? UNREACHABLE : g.steps(u, v) + da[v] - da[u];
            score[v] = v === hop[i] ? 0.0 : extra >= UNREACHABLE ? -1.0 : -extra / beta;
          }
        }
        let best = score[u];
        let moving = false;
        for (const v of open) {
          // Ties prefer moving over waiting (progress frees the node), then the lower id.
          if (score[v] > best || (score[v] === best && !moving)) {
            best = score[v];
            choice = v;
            moving = true;
          }
        }
      }
      plan.decided[i] = 1;
      plan.action[i] = choice;
      plan.target[i] = choice === u ? NO_NODE : choice;
      if (yieldTo !== NO_DRONE && choice !== u) {
        reservedFor[u] = yieldTo;
        // The drone it makes way for already decided to wait: let it follow in this very step.
        if (mayRedecide && plan.decided[yieldTo] && plan.target[yieldTo] === NO_NODE &&
            active(drones[yieldTo]) && !drones[yieldTo].onEdge) {
          decide(yieldTo, false);
        }
      }
    };
    for (const i of order) decide(i, true);
    return plan;
  }
}

// The simplest policy: along the lowest-id shortest-path neighbour, waiting at the goal (no
// collision avoidance).
class ShortestPathPolicy {
  constructor(paths) { this.paths = paths; }
  get name() { return 'shortest-path'; }
  act(obs) {
    const me = obs.drones[obs.drone];
    if (me.status !== STATUS_ACTIVE) return me.node;
    if (me.onEdge) return me.next;
    const hop = this.paths.nextHop(me.node, me.goal);
    return hop === NO_NODE ? me.node : hop;
  }
}

module.exports = { SearchPolicy, ShortestPathPolicy, occupiesNode };
