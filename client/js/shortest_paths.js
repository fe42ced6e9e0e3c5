'use strict';
// The map a client plans on (from RoomJoined.map) and shortest step distances on it: per-goal
// Dijkstra on k(e) = MapEdge.steps, rows computed when first asked for, as
// common/paths/shortest_paths.h does above 256 nodes (the distances are the same either way).

const UNREACHABLE = Math.floor(2147483647 / 4); // common/paths/shortest_paths.h kUnreachable
const NO_NODE = -1;

// A min-heap of [distance, node] pairs.
class MinHeap {
  constructor() { this.items = []; }
  get size() { return this.items.length; }
  push(d, x) {
    const a = this.items;
    a.push([d, x]);
    let i = a.length - 1;
    while (i > 0) {
      const p = (i - 1) >> 1;
      if (!less(a[i], a[p])) break;
      [a[i], a[p]] = [a[p], a[i]];
      i = p;
    }
  }
  pop() {
    const a = this.items;
    const top = a[0];
    const last = a.pop();
    if (a.length > 0) {
      a[0] = last;
      let i = 0;
      for (;;) {
        const l = 2 * i + 1;
        const r = l + 1;
        let m = i;
        if (l < a.length && less(a[l], a[m])) m = l;
        if (r < a.length && less(a[r], a[m])) m = r;
        if (m === i) break;
        [a[i], a[m]] = [a[m], a[i]];
        i = m;
      }
    }
    return top;
  }
}
function less(x, y) { return x[0] < y[0] || (x[0] === y[0] && x[1] < y[1]); }

// Nodes 0..n-1 and undirected edges; neighbours of each node sorted by node id (as
// common/core/graph.h keeps them), each {node, steps}.
class Graph {
  constructor(numNodes, edges) {
    this.numNodes = numNodes;
    this.adjacency = Array.from({ length: numNodes }, () => []);
    this.stepsOf = new Map(); // u * n + v -> steps
    for (const { u, v, steps } of edges) {
      if (!(u >= 0 && u < numNodes && v >= 0 && v < numNodes) || u === v) {
        throw new RangeError(`shortest_paths.js Graph: edge ${u}-${v} among ${numNodes} nodes`);
      }
      if (!(Number.isInteger(steps) && steps >= 1)) {
        throw new RangeError(`shortest_paths.js Graph: edge ${u}-${v} has ${steps} steps`);
      }
      this.adjacency[u].push({ node: v, steps });
      this.adjacency[v].push({ node: u, steps });
      this.stepsOf.set(u * numNodes + v, steps);
      this.stepsOf.set(v * numNodes + u, steps);
    }
    for (const list of this.adjacency) list.sort((a, b) => a.node - b.node);
  }

  // From a decoded MapInfo: node ids must be dense, as the protocol promises.
  static fromMapInfo(map) {
    map.nodes.forEach((n, i) => {
      if (n.id !== i) {
        throw new RangeError(`shortest_paths.js Graph.fromMapInfo: map '${map.name}' node ${i} ` +
                             `has id ${n.id} (ids must be dense)`);
      }
    });
    return new Graph(map.nodes.length, map.edges.map((e) => ({ u: e.u, v: e.v, steps: e.steps })));
  }

  neighbors(u) { return this.adjacency[u]; }
  adjacent(u, v) { return this.stepsOf.has(u * this.numNodes + v); }
  steps(u, v) {
    const k = this.stepsOf.get(u * this.numNodes + v);
    if (k === undefined) throw new RangeError(`shortest_paths.js: nodes ${u} and ${v} are not adjacent`);
    return k;
  }
}

class ShortestPaths {
  constructor(graph) {
    this.graph = graph;
    this.rows = new Array(graph.numNodes).fill(null);
  }

  // d(v, to) for every v (an Int32Array).
  distancesTo(to) {
    if (!(to >= 0 && to < this.graph.numNodes)) {
      throw new RangeError(`shortest_paths.js distancesTo: unknown node ${to}`);
    }
    let row = this.rows[to];
    if (row === null) {
      row = new Int32Array(this.graph.numNodes).fill(UNREACHABLE);
      row[to] = 0;
      const heap = new MinHeap();
      heap.push(0, to);
      while (heap.size > 0) {
        const [d, x] = heap.pop();
        if (d !== row[x]) continue;
        for (const nb of this.graph.neighbors(x)) {
          if (d + nb.steps < row[nb.node]) {
            row[nb.node] = d + nb.steps;
            heap.push(d + nb.steps, nb.node);
          }
        }
      }
      this.rows[to] = row;
    }
    return row;
  }

  distance(from, to) { return this.distancesTo(to)[from]; }

  // Lowest-id neighbour of `from` on a shortest path to `to`; NO_NODE when from == to or
  // unreachable.
  nextHop(from, to) {
    const row = this.distancesTo(to);
    if (from === to || row[from] >= UNREACHABLE) return NO_NODE;
    for (const nb of this.graph.neighbors(from)) {
      if (row[nb.node] < UNREACHABLE && nb.steps + row[nb.node] === row[from]) return nb.node;
    }
    return NO_NODE;
  }
}

module.exports = { UNREACHABLE, NO_NODE, MinHeap, Graph, ShortestPaths };
