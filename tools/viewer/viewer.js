// skylane viewer: reads a skylane.replay.v1 file (JSON lines: header, then per episode a start
// line, one line per step and an end line; docs/REPLAY.md) and plays it on a canvas. A lifelong
// file (header "mode": "lifelong") also shows its orders, each drone's current order and a
// deliveries and service-time chart in place of the time-distance strip.
"use strict";

const $ = (id) => document.getElementById(id);
const statusEl = $("status");
window.addEventListener("error", (e) => {
  statusEl.dataset.errors = String(Number(statusEl.dataset.errors) + 1);
  statusEl.dataset.lastError = String(e.message);
});

const PALETTE = ["#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4", "#f032e6",
  "#9a6324", "#469990", "#800000", "#808000", "#000075", "#bfef45", "#fabed4", "#dcbeff"];
const color = (i) => (i < PALETTE.length ? PALETTE[i] : `hsl(${(i * 137) % 360},70%,45%)`);
const STATUS = ["active", "arrived", "crashed"];

let replay = null;   // {header, episodes: [{episode, starts, goals, steps: [...], end}]}
let ep = null;       // the episode shown
let t = 0;           // time in steps (fractional while playing)
let playing = false;
let selected = -1;
let frames = 0;
let view = null;     // map -> canvas transform

function parseReplay(text) {
  const lines = text.split("\n").filter((l) => l.trim().length > 0);
  if (lines.length === 0) throw new Error("empty replay file");
  const header = JSON.parse(lines[0]);
  if (header.format !== "skylane.replay.v1") throw new Error("not a skylane.replay.v1 file");
  const episodes = [];
  let open = null;
  for (let i = 1; i < lines.length; ++i) {
    const j = JSON.parse(lines[i]);
    if ("episode" in j) { open = episodeOf(j); episodes.push(open); }
    else if ("t" in j) { if (!open) throw new Error(`line ${i + 1}: step outside an episode`); open.steps.push(j); }
    else if ("end" in j) { if (open) open.end = j; open = null; }
  }
  return { header, episodes };
}

// An episode from its start line (a lifelong one keeps its orders and the reset's order events).
function episodeOf(j) {
  return { episode: j.episode, starts: j.starts, goals: j.goals, steps: [], end: null,
    orders: j.orders || null, startOrders: j.start_orders || [] };
}
const isLifelong = () => replay && replay.header.mode === "lifelong";

function load(text, name) {
  replay = parseReplay(text);
  fillEpisodes();
  $("drop").hidden = true;
  $("app").hidden = false;
  $("title").textContent = `${name}: ${replay.header.map}, policy ${replay.header.policy}, ${replay.episodes.length} episode(s)`;
  statusEl.dataset.episodes = String(replay.episodes.length);
  statusEl.dataset.rules = replay.header.rules || "skylane";
  showEpisode(0);
}

function fillEpisodes() {
  const sel = $("episode");
  sel.innerHTML = "";
  replay.episodes.forEach((e, k) => {
    const o = document.createElement("option");
    o.value = String(k);
    o.textContent = `${e.episode} (${e.steps.length} steps)`;
    sel.appendChild(o);
  });
}

function showEpisode(k) {
  ep = replay.episodes[k];
  t = 0;
  selected = -1;
  statusEl.dataset.drones = String(ep.starts.length);
  fit();
  matchCompared();
  summary();
  draw();
}

// The compared replay shows the episode of the same index (same seed: the same task).
function matchCompared() {
  let length = ep.steps.length;
  if (cmp) {
    cmp.ep = cmp.replay.episodes.find((e) => e.episode === ep.episode) || null;
    if (cmp.ep) {
      withCompared(() => { fit($("map2")); cmp.view = view; });
      length = Math.max(length, cmp.ep.steps.length);
    }
    statusEl.dataset.compared = cmp.ep ? String(cmp.ep.episode) : "none";
  }
  $("scrub").max = String(length);
  return length;
}

// A length for playback: the longer of the two episodes.
const endOf = () => (cmp && cmp.ep ? Math.max(ep.steps.length, cmp.ep.steps.length) : ep.steps.length);

let cmp = null;  // {replay, ep, view}: a second replay drawn beside the first, same episode index
function loadCompared(text, name) {
  cmp = { replay: parseReplay(text), ep: null, view: null, name };
  $("pane2").hidden = false;
  if (ep) { matchCompared(); draw(); }
}

function summary() {
  const end = ep.end || {};
  let text =
    `map ${replay.header.map} (${replay.header.nodes.length} nodes)\n` +
    `policy ${replay.header.policy}, seed ${replay.header.seed}\n` +
    `${ep.starts.length} drones, ${ep.steps.length} steps${live && !ep.end ? " so far" : ""}\n`;
  if (isLifelong() && ep.orders) {
    const k = Math.min(Math.floor(t), ep.steps.length), o = ordersAt(k);
    text += `orders: ${o.arrived} arrived, ${o.delivered} delivered, ${o.open} open\n` +
      `service (arrival to drop-off): mean ${o.meanService.toFixed(1)}, p95 ${o.p95Service} steps\n` +
      `deliveries per 1,000 steps: ${o.arrived ? (1000 * o.delivered / Math.max(1, k)).toFixed(1) : "0"} so far` +
      `${replay.header.collisions === false ? "\n(collisions off: the free-flow ceiling)" : ""}`;
  } else {
    text += `team cost ${end.team_cost ?? "?"}${end.truncated ? ", step limit" : ""}${end.aborted ? ", aborted" : ""}`;
  }
  $("summary").textContent = text;
}

// Lifelong episodes: every order's story from the order events (docs/REPLAY.md): the reset's
// events happen at time 0, a step's at its time t (assignments made after the step included).
// Per episode and length (a live episode grows), computed once.
function orderIndex() {
  if (ep._orders && ep._orders.length === ep.steps.length) return ep._orders;
  const n = ep.orders ? ep.orders.length : 0;
  const info = [];
  for (let o = 0; o < n; ++o) {
    const [arrival, pickup, dropoff, deadline] = ep.orders[o];
    info.push({ arrival, pickup, dropoff, deadline, assigned: [], picked: -1, delivered: -1, dropped: -1 });
  }
  const apply = (events, time) => {
    for (const [kind, o, drone] of events) {
      const x = info[o];
      if (!x) continue;
      if (kind === "assigned") x.assigned.push([time, drone]);
      else if (kind === "picked_up") x.picked = time;
      else if (kind === "delivered") x.delivered = time;
      else if (kind === "dropped") x.dropped = time;
    }
  };
  apply(ep.startOrders || [], 0);
  ep.steps.forEach((st, q) => apply(st.orders || [], q + 1));
  const deliveries = info.filter((x) => x.delivered >= 0).map((x) => [x.delivered, x.delivered - x.arrival])
    .sort((a, b) => a[0] - b[0]);
  ep._orders = { length: ep.steps.length, info, deliveries };
  return ep._orders;
}

// The orders at time k: counts, service times so far, and per drone its current order.
function ordersAt(k) {
  const { info, deliveries } = orderIndex();
  let arrived = 0, open = 0;
  const current = new Map();  // drone -> order
  const waiting = [];         // open orders no drone has yet
  info.forEach((x, o) => {
    if (x.arrival > k) return;
    ++arrived;
    const done = (x.delivered >= 0 && x.delivered <= k) || (x.dropped >= 0 && x.dropped <= k);
    if (done) return;
    ++open;
    let drone = -1;
    for (const [time, d] of x.assigned) if (time <= k) drone = d;
    if (drone >= 0) current.set(drone, o); else waiting.push(o);
  });
  const service = deliveries.filter((d) => d[0] <= k).map((d) => d[1]).sort((a, b) => a - b);
  const meanService = service.length ? service.reduce((a, b) => a + b, 0) / service.length : 0;
  const p95Service = service.length ? service[Math.min(service.length - 1, Math.floor(0.95 * service.length))] : 0;
  return { arrived, open, delivered: service.length, current, waiting, meanService, p95Service };
}

function caption(rep, e) {
  const end = e.end || {};
  return `${rep.header.policy}: episode ${e.episode}, ${e.steps.length} steps, team cost ${end.team_cost ?? "?"}`;
}

function fit(c = $("map")) {
  const xs = replay.header.nodes.map((n) => n[0]);
  const ys = replay.header.nodes.map((n) => n[1]);
  const minX = Math.min(...xs), maxX = Math.max(...xs), minY = Math.min(...ys), maxY = Math.max(...ys);
  const m = 30;
  const s = Math.min((c.width - 2 * m) / Math.max(maxX - minX, 1e-9), (c.height - 2 * m) / Math.max(maxY - minY, 1e-9));
  const ox = m + ((c.width - 2 * m) - (maxX - minX) * s) / 2;
  const oy = m + ((c.height - 2 * m) - (maxY - minY) * s) / 2;
  view = { X: (x) => ox + (x - minX) * s, Y: (y) => oy + (maxY - y) * s };
  return view;
}

// The drone's drawn position at step k (0 = the start): at its node, or along its edge (a DRP
// recording's drone at its exact continuous point).
function placeAt(i, k) {
  const nodes = replay.header.nodes;
  if (k <= 0 || ep.steps.length === 0) { const n = nodes[ep.starts[i]]; return [view.X(n[0]), view.Y(n[1])]; }
  const step = ep.steps[Math.min(k, ep.steps.length) - 1];
  if (step.drp) { const p = step.drp[i]; return [view.X(p[0]), view.Y(p[1])]; }  // DRP: its point
  const d = step.drones[i];
  const a = nodes[d[0]];
  if (d[1] < 0 || d[3] <= 0) return [view.X(a[0]), view.Y(a[1])];
  const b = nodes[d[1]];
  const f = d[2] / d[3];
  return [view.X(a[0] + f * (b[0] - a[0])), view.Y(a[1] + f * (b[1] - a[1]))];
}

function stateAt(i, k) {
  if (k <= 0 || ep.steps.length === 0) return [ep.starts[i], -1, 0, 0, 0];
  return ep.steps[Math.min(k, ep.steps.length) - 1].drones[i];
}

function edgeUse(upTo) {  // drone-steps spent on each edge (either direction) until step upTo
  const use = new Map();
  for (let k = 0; k < Math.min(upTo, ep.steps.length); ++k) {
    for (const d of ep.steps[k].drones) {
      if (d[1] < 0) continue;
      const key = Math.min(d[0], d[1]) + "-" + Math.max(d[0], d[1]);
      use.set(key, (use.get(key) || 0) + 1);
    }
  }
  return use;
}

// The map without drones (edges, their lengths, nodes), drawn once per canvas, replay, view and
// label setting into an offscreen canvas: a frame then copies it (10,000 edges stay cheap).
const layers = new Map();
function mapLayer(c) {
  const key = [replay, view, $("labels").checked, c.width, c.height];
  const old = layers.get(c.id);
  if (old && old.key.every((x, i) => x === key[i])) return old.canvas;
  const layer = document.createElement("canvas");
  layer.width = c.width; layer.height = c.height;
  const g = layer.getContext("2d");
  const H = replay.header, nodes = H.nodes;
  g.lineCap = "round"; g.strokeStyle = "#b8c4d0"; g.lineWidth = H.edges.length > 3000 ? 1 : 3;
  g.beginPath();
  for (const [u, v] of H.edges) {
    const a = nodes[u], b = nodes[v];
    g.moveTo(view.X(a[0]), view.Y(a[1])); g.lineTo(view.X(b[0]), view.Y(b[1]));
  }
  g.stroke();
  if ($("labels").checked && H.edges.length <= 3000) {  // more labels than that are unreadable
    g.fillStyle = "#789"; g.font = "10px sans-serif"; g.textAlign = "center";
    for (const [u, v, , steps] of H.edges) {
      const a = nodes[u], b = nodes[v];
      g.fillText(String(steps), view.X((a[0] + b[0]) / 2), view.Y((a[1] + b[1]) / 2) - 4);
    }
  }
  const small = nodes.length > 300;
  g.fillStyle = "#fff"; g.strokeStyle = "#567"; g.lineWidth = 1;
  if (small) {  // one path for all
    g.beginPath();
    for (const [x0, y0] of nodes) { const x = view.X(x0), y = view.Y(y0); g.moveTo(x + 2, y); g.arc(x, y, 2, 0, 2 * Math.PI); }
    g.fill(); g.stroke();
  } else {
    for (let v = 0; v < nodes.length; ++v) {
      const x = view.X(nodes[v][0]), y = view.Y(nodes[v][1]);
      g.fillStyle = "#fff"; g.beginPath(); g.arc(x, y, 7, 0, 2 * Math.PI); g.fill(); g.stroke();
      g.fillStyle = "#345"; g.font = "8px sans-serif"; g.textAlign = "center"; g.fillText(String(v), x, y + 3);
    }
  }
  layers.set(c.id, { key, canvas: layer });
  return layer;
}

// Per episode and length (a live episode grows): the collisions and the event lines, computed
// once instead of per frame.
function episodeIndex() {
  if (ep._index && ep._index.length === ep.steps.length) return ep._index;
  const collisions = [], events = [];
  ep.steps.forEach((st, q) => {
    for (const e of st.events) {
      if (e[0] === "vertex_collision" || e[0] === "edge_collision") collisions.push([q, e]);
      events.push([q, `t${q + 1} ${e[0]} drone ${e[1]}${e[2] >= 0 ? " & " + e[2] : ""} @${e[3]}`]);
    }
    for (const [kind, o, d, node] of st.orders || []) {  // lifelong: what happened to orders
      events.push([q, `t${q + 1} order ${o} ${kind.replace("_", " ")} drone ${d} @${node}`]);
    }
  });
  ep._index = { length: ep.steps.length, collisions, events };
  return ep._index;
}

// Draws the map, goals, collisions and drones of the current replay/episode/view (the globals)
// on canvas `c` at time `at`; returns [drone, x, y] of every drone drawn.
function drawMap(c, at) {
  const g = c.getContext("2d");
  const H = replay.header, nodes = H.nodes;
  g.clearRect(0, 0, c.width, c.height);
  const k0 = Math.floor(at), frac = at - k0;
  g.drawImage(mapLayer(c), 0, 0);
  if ($("heat").checked) {  // used edges on top of the plain map, by drone-steps so far
    const heat = edgeUse(k0);
    const maxUse = Math.max(1, ...heat.values());
    g.lineCap = "round";
    for (const [u, v] of H.edges) {
      const use = heat.get(Math.min(u, v) + "-" + Math.max(u, v)) || 0;
      if (!use) continue;
      const a = nodes[u], b = nodes[v];
      g.strokeStyle = `rgba(220,80,0,${0.25 + 0.75 * use / maxUse})`;
      g.lineWidth = 3 + 6 * use / maxUse;
      g.beginPath(); g.moveTo(view.X(a[0]), view.Y(a[1])); g.lineTo(view.X(b[0]), view.Y(b[1])); g.stroke();
    }
  }
  const n = ep.starts.length;
  const r = n > 200 ? 2.5 : 6;
  const lifelong = isLifelong() && ep.orders;
  const orders = lifelong ? ordersAt(Math.min(k0, ep.steps.length)) : null;
  if (lifelong) {  // open orders nobody has yet: an orange diamond at the pick-up
    g.fillStyle = "#f0a020"; g.strokeStyle = "#8a5a00"; g.lineWidth = 1;
    for (const o of orders.waiting) {
      const p = nodes[ep.orders[o][1]], x = view.X(p[0]), y = view.Y(p[1]), d = r + 2;
      g.beginPath(); g.moveTo(x, y - d); g.lineTo(x + d, y); g.lineTo(x, y + d); g.lineTo(x - d, y); g.closePath(); g.fill(); g.stroke();
    }
  } else {
    for (let i = 0; i < n; ++i) {  // goals
      const gq = nodes[ep.goals[i]];
      g.strokeStyle = color(i); g.lineWidth = 2;
      g.strokeRect(view.X(gq[0]) - r - 3, view.Y(gq[1]) - r - 3, 2 * r + 6, 2 * r + 6);
    }
  }
  // Collision markers up to now.
  for (const [k, e] of episodeIndex().collisions) {
    if (k >= Math.min(k0, ep.steps.length)) break;
    let [x, y] = [view.X(nodes[e[3]][0]), view.Y(nodes[e[3]][1])];
    if (e[0] === "edge_collision" && e[4] >= 0) { x = (x + view.X(nodes[e[4]][0])) / 2; y = (y + view.Y(nodes[e[4]][1])) / 2; }
    g.strokeStyle = "#d00"; g.lineWidth = 3; g.beginPath(); g.arc(x, y, 14, 0, 2 * Math.PI); g.stroke();
  }
  const drawn = [];
  for (let i = 0; i < n; ++i) {
    const s0 = stateAt(i, k0), s1 = stateAt(i, k0 + 1);
    const gone = (s) => s[4] === 2 || (s[4] === 1 && H.vanish_at_goal);
    if (gone(s0) && k0 > 0) continue;
    const [x0, y0] = placeAt(i, k0), [x1, y1] = placeAt(i, Math.min(k0 + 1, ep.steps.length));
    const x = x0 + (k0 < ep.steps.length ? frac : 0) * (x1 - x0), y = y0 + (k0 < ep.steps.length ? frac : 0) * (y1 - y0);
    if (lifelong && orders.current.has(i)) {  // its order: a dashed line to where it goes next
      const o = orders.current.get(i), x_ = orderIndex().info[o];
      const carrying = x_.picked >= 0 && x_.picked <= k0;
      const target = nodes[carrying ? x_.dropoff : x_.pickup], tx = view.X(target[0]), ty = view.Y(target[1]);
      g.strokeStyle = color(i); g.lineWidth = n > 200 ? 0.7 : 1.5; g.setLineDash([4, 3]);
      g.beginPath(); g.moveTo(x, y); g.lineTo(tx, ty); g.stroke(); g.setLineDash([]);
      g.lineWidth = 2;  // the drop-off: a square in the drone's colour
      const dq = nodes[x_.dropoff];
      g.strokeRect(view.X(dq[0]) - r - 3, view.Y(dq[1]) - r - 3, 2 * r + 6, 2 * r + 6);
      if (!carrying) { g.fillStyle = "#f0a020"; g.fillRect(tx - 3, ty - 3, 6, 6); }
    }
    const waiting = k0 > 0 && s0[1] < 0 && s1[1] < 0 && s0[0] === s1[0] && s1[4] === 0;
    g.fillStyle = color(i); g.strokeStyle = i === selected ? "#000" : "#222"; g.lineWidth = i === selected ? 3 : 1;
    g.beginPath(); g.arc(x, y, r, 0, 2 * Math.PI); g.fill(); g.stroke();
    if (waiting && r > 3) { g.fillStyle = "#fff"; g.fillRect(x - 2, y - 3, 1.5, 6); g.fillRect(x + 0.5, y - 3, 1.5, 6); }
    drawn.push([i, x, y]);
  }
  return drawn;
}

// Runs `f` with the compared replay's episode and view as the globals.
function withCompared(f) {
  const saved = [replay, ep, view, selected];
  [replay, ep, view] = [cmp.replay, cmp.ep, cmp.view];
  try { return f(); } finally { [replay, ep, view, selected] = saved; }
}

function draw() {
  if (!ep) return;
  const k0 = Math.floor(t), frac = t - k0;
  const drawn = drawMap($("map"), t);
  window.__drawn = drawn;  // for tests: where each drone is on the canvas
  if (cmp && cmp.ep) {
    const other = withCompared(() => drawMap($("map2"), Math.min(t, ep.steps.length)));
    statusEl.dataset.comparedDrawn = String(other.length);
    $("cap2").textContent = caption(cmp.replay, cmp.ep);
  }
  $("cap1").textContent = caption(replay, ep);
  drawMarey(k0 + frac);
  $("scrub").value = String(t);
  $("clock").textContent = `step ${k0} / ${ep.steps.length}${cmp && cmp.ep ? ` (other: ${cmp.ep.steps.length})` : ""}`;
  statusEl.dataset.step = String(k0);
  statusEl.dataset.frames = String(++frames);
  statusEl.dataset.drawn = String(drawn.length);
  if (isLifelong() && ep.orders) {
    const o = ordersAt(Math.min(k0, ep.steps.length));
    statusEl.dataset.lifelong = "1";
    statusEl.dataset.ordersArrived = String(o.arrived);
    statusEl.dataset.ordersOpen = String(o.open);
    statusEl.dataset.deliveries = String(o.delivered);
    statusEl.dataset.carrying = String(o.current.size);
    statusEl.dataset.meanService = o.meanService.toFixed(2);
  }
  statusEl.dataset.maxDrawn = String(Math.max(Number(statusEl.dataset.maxDrawn || 0), drawn.length));
  if (drawn.length > 0) {
    const first = `${drawn[0][1].toFixed(1)},${drawn[0][2].toFixed(1)}`;
    if (first !== statusEl.dataset.first) statusEl.dataset.moves = String(Number(statusEl.dataset.moves || 0) + 1);
    statusEl.dataset.first = first;
  }
  showDrone(k0);
  showEvents(k0);
  if (isLifelong()) summary();  // its counts follow the time shown
}

// Time-distance (Marey) strip: each drone's distance flown (in steps of edge length) over time.
function drawMarey(now) {
  const c = $("marey"), g = c.getContext("2d");
  if (isLifelong() && ep.orders) { drawDeliveries(c, g, now); return; }
  const T = Math.max(1, ep.steps.length);
  const X = (k) => 40 + (c.width - 50) * k / T;
  g.clearRect(0, 0, c.width, c.height);
  g.drawImage(mareyLayer(c), 0, 0);
  g.strokeStyle = "#000"; g.lineWidth = 1; g.beginPath(); g.moveTo(X(now), 10); g.lineTo(X(now), c.height - 20); g.stroke();
}

// The strip without the time cursor, drawn once per episode, length and selection.
let mareyCache = null;
function mareyLayer(c) {
  if (mareyCache && mareyCache.ep === ep && mareyCache.length === ep.steps.length && mareyCache.selected === selected) return mareyCache.canvas;
  const layer = document.createElement("canvas");
  layer.width = c.width; layer.height = c.height;
  const g = layer.getContext("2d");
  const T = Math.max(1, ep.steps.length), n = ep.starts.length;
  const flown = [];
  let maxD = 1;
  for (let i = 0; i < n; ++i) {
    const pts = [0];
    let d = 0;
    for (let k = 0; k < ep.steps.length; ++k) {
      const a = stateAt(i, k), b = stateAt(i, k + 1);
      if (a[4] === 0 && !(a[1] < 0 && b[1] < 0 && a[0] === b[0])) d += 1;
      pts.push(d);
    }
    maxD = Math.max(maxD, d);
    flown.push(pts);
  }
  const X = (k) => 40 + (c.width - 50) * k / T, Y = (d) => c.height - 20 - (c.height - 30) * d / maxD;
  g.strokeStyle = "#ccd"; g.beginPath(); g.moveTo(40, 10); g.lineTo(40, c.height - 20); g.lineTo(c.width - 10, c.height - 20); g.stroke();
  g.fillStyle = "#567"; g.font = "10px sans-serif"; g.textAlign = "left";
  g.fillText("steps flown (flat = waiting)", 44, 12); g.textAlign = "right"; g.fillText(`t = ${T}`, c.width - 10, c.height - 6);
  const shown = Math.min(n, 300);  // more lines than that are a blur; the selected one is added
  for (let i = 0; i < n; ++i) {
    if (i >= shown && i !== selected) continue;
    g.strokeStyle = color(i); g.lineWidth = i === selected ? 3 : 1.2; g.beginPath();
    flown[i].forEach((d, k) => (k ? g.lineTo(X(k), Y(d)) : g.moveTo(X(k), Y(d))));
    g.stroke();
  }
  mareyCache = { ep, length: ep.steps.length, selected, canvas: layer };
  return layer;
}

// Lifelong: deliveries per 1,000 steps over a sliding window (the line) and each delivery's
// service time, arrival to drop-off (the dots, right axis), up to time `now`.
function drawDeliveries(c, g, now) {
  const T = Math.max(1, ep.steps.length), { deliveries } = orderIndex();
  const W = Math.min(1000, T);  // the window, in steps
  const X = (k) => 40 + (c.width - 90) * k / T;
  const k1 = Math.min(Math.floor(now), T);
  const rate = [];  // [k, deliveries in (k - W, k] per 1,000 steps]
  const stride = Math.max(1, Math.floor(T / 400));
  let lo = 0, hi = 0;
  for (let k = stride; k <= k1; k += stride) {
    while (hi < deliveries.length && deliveries[hi][0] <= k) ++hi;
    while (lo < hi && deliveries[lo][0] <= k - W) ++lo;
    rate.push([k, (1000 * (hi - lo)) / Math.min(W, k)]);
  }
  const shown = deliveries.filter((d) => d[0] <= k1);
  const maxRate = Math.max(1, ...rate.map((p) => p[1]));
  const maxService = Math.max(1, ...shown.map((d) => d[1]));
  const top = 14, bottom = c.height - 20;
  const Y = (v) => bottom - (bottom - top) * v / maxRate, S = (v) => bottom - (bottom - top) * v / maxService;
  g.clearRect(0, 0, c.width, c.height);
  g.strokeStyle = "#ccd"; g.lineWidth = 1; g.beginPath(); g.moveTo(40, top); g.lineTo(40, bottom);
  g.lineTo(c.width - 50, bottom); g.lineTo(c.width - 50, top); g.stroke();
  g.font = "10px sans-serif"; g.textAlign = "left"; g.fillStyle = "#1f5fa0";
  g.fillText(`deliveries per 1,000 steps (last ${W} steps), max ${maxRate.toFixed(0)}`, 44, 10);
  g.fillStyle = "#b05000"; g.textAlign = "right";
  g.fillText(`service time (arrival to drop-off), max ${maxService} steps`, c.width - 52, 10);
  g.fillStyle = "#567"; g.fillText(`t = ${T}`, c.width - 50, c.height - 6);
  g.fillStyle = "rgba(200,90,0,0.45)";
  for (const [k, sv] of shown) g.fillRect(X(k) - 1, S(sv) - 1, 2.5, 2.5);
  g.strokeStyle = "#1f5fa0"; g.lineWidth = 2; g.beginPath();
  rate.forEach(([k, v], q) => (q ? g.lineTo(X(k), Y(v)) : g.moveTo(X(k), Y(v))));
  g.stroke();
  g.strokeStyle = "#000"; g.lineWidth = 1; g.beginPath(); g.moveTo(X(now), top); g.lineTo(X(now), bottom); g.stroke();
  statusEl.dataset.chartPoints = String(rate.length + shown.length);
}

function showDrone(k) {
  if (selected < 0) { $("drone").textContent = "-"; return; }
  const s = stateAt(selected, k);
  const path = [ep.starts[selected]];
  for (let q = 1; q <= Math.min(k, ep.steps.length); ++q) {
    const d = stateAt(selected, q), at = d[1] < 0 ? d[0] : null;
    if (at !== null && path[path.length - 1] !== at) path.push(at);
  }
  const next = k < ep.steps.length ? ep.steps[k].actions[selected] : "-";
  let order = `start ${ep.starts[selected]}, goal ${ep.goals[selected]}\n`;
  if (isLifelong() && ep.orders) {
    const o = ordersAt(Math.min(k, ep.steps.length)).current.get(selected);
    if (o === undefined) order = "idle (no order)\n";
    else {
      const x = orderIndex().info[o];
      order = `order ${o}: pick-up ${x.pickup} -> drop-off ${x.dropoff}, ` +
        `${x.picked >= 0 && x.picked <= k ? "carrying" : "to the pick-up"}, arrived t${x.arrival}` +
        `${x.deadline >= 0 ? `, due t${x.deadline}` : ""}\n`;
    }
  }
  $("drone").textContent =
    `drone ${selected}: ${STATUS[s[4]]}\n` +
    (s[1] < 0 ? `at node ${s[0]}\n` : `on edge ${s[0]} -> ${s[1]}, ${s[2]}/${s[3]} steps\n`) +
    order + `next action: ${next}\npath so far: ${path.join(" ")}`;
}

function showEvents(k) {
  const out = [];
  const events = episodeIndex().events;
  for (let j = events.length - 1; j >= 0 && out.length < 12; --j) {
    if (events[j][0] < Math.min(k, ep.steps.length)) out.unshift(events[j][1]);
  }
  $("events").textContent = out.join("\n") || "-";
}

// Playback runs on a timer (about 60 frames per second) rather than on animation frames, so it
// also advances in background tabs and under headless browsers' virtual time.
let last = null;
function tick() {
  const ts = performance.now();
  if (live && ep && live.follow && ep === replay.episodes[replay.episodes.length - 1]) {
    // Follow the room: move smoothly towards its latest step, never more than a step behind.
    const target = ep.steps.length;
    if (last !== null && t < target) t = Math.max(target - 1, Math.min(target, t + (ts - last) / 1000 * Math.max(Number($("speed").value), 10)));
    if (t > target) t = target;
    if (live.dirty || t !== live.drawnAt) { live.dirty = false; live.drawnAt = t; summary(); draw(); }
  } else if (playing && ep) {
    if (last !== null) t = Math.min(endOf(), t + (ts - last) / 1000 * Number($("speed").value));
    if (t >= endOf()) { playing = false; $("play").textContent = "play"; }
    draw();
  }
  last = ts;
  setTimeout(tick, 16);
}

$("play").onclick = () => { if (!ep) return; if (live) { live.follow = !live.follow; $("play").textContent = live.follow ? "pause" : "follow"; return; } if (t >= endOf()) t = 0; playing = !playing; $("play").textContent = playing ? "pause" : "play"; };
$("back").onclick = () => { playing = false; if (live) { live.follow = false; $("play").textContent = "follow"; } t = Math.max(0, Math.ceil(t) - 1); draw(); };
$("fwd").onclick = () => { playing = false; if (live) { live.follow = false; $("play").textContent = "follow"; } t = Math.min(endOf(), Math.floor(t) + 1); draw(); };
$("scrub").oninput = (e) => { playing = false; if (live) { live.follow = false; $("play").textContent = "follow"; } t = Number(e.target.value); draw(); };
$("episode").onchange = (e) => { if (live) { live.follow = Number(e.target.value) === replay.episodes.length - 1; $("play").textContent = live.follow ? "pause" : "follow"; } showEpisode(Number(e.target.value)); };
$("rec").onclick = () => { if (live && live.socket && live.socket.readyState === 1) live.socket.send(JSON.stringify({ record: 5 })); };
$("room").onchange = (e) => { if (e.target.value) goLive(e.target.value); };
$("heat").onchange = draw;
$("labels").onchange = draw;
$("map").onclick = (e) => {
  const c = $("map"), rect = c.getBoundingClientRect();
  const x = (e.clientX - rect.left) * c.width / rect.width, y = (e.clientY - rect.top) * c.height / rect.height;
  let best = -1, bd = 15 * 15;
  for (const [i, dx, dy] of window.__drawn || []) { const d = (dx - x) ** 2 + (dy - y) ** 2; if (d < bd) { bd = d; best = i; } }
  selected = best;
  draw();
};
$("file2").onchange = (e) => { const f = e.target.files[0]; if (f) f.text().then((txt) => loadCompared(txt, f.name)); };
$("file").onchange = (e) => { const f = e.target.files[0]; if (f) f.text().then((txt) => load(txt, f.name)); };
document.body.ondragover = (e) => e.preventDefault();
document.body.ondrop = (e) => { e.preventDefault(); const f = e.dataTransfer.files[0]; if (f) f.text().then((txt) => load(txt, f.name)); };

// Live mode: follows a server room through its WebSocket stream (/ws?room=NAME), whose messages
// are the lines of a replay file: the header (the map), then each episode's start, steps and end.
const MAX_LIVE_EPISODES = 20;  // older episodes are forgotten
let live = null;  // {room, socket, follow, dirty}
function goLive(room) {
  if (live && live.socket) live.socket.close();
  playing = false;
  live = { room, socket: null, follow: true, dirty: true, drawnAt: -1, steps: 0 };
  statusEl.dataset.room = room;
  statusEl.dataset.liveSteps = "0";
  const proto = location.protocol === "https:" ? "wss:" : "ws:";
  const socket = new WebSocket(`${proto}//${location.host}/ws?room=${encodeURIComponent(room)}`);
  live.socket = socket;
  const mine = live;
  socket.onmessage = (m) => { if (live === mine) onLive(JSON.parse(m.data)); };
  socket.onclose = () => { if (live === mine) { $("title").textContent += " (stream ended)"; statusEl.dataset.closed = "1"; } };
}

function onLive(j) {
  if (j.error) { $("title").textContent = "live: " + j.error; statusEl.dataset.liveError = j.error; return; }
  if (j.recording) { $("title").textContent += ` (recording into ${j.recording}: /replay?path=${j.recording})`; return; }
  if (j.record_error) { $("title").textContent += ` (no recording: ${j.record_error})`; return; }
  if (j.format) {
    replay = { header: j, episodes: [] };
    $("drop").hidden = true;
    $("app").hidden = false;
    $("title").textContent = `live: room ${j.room}, map ${j.map} (${j.nodes.length} nodes)`;
    return;
  }
  if (!replay) return;
  if ("episode" in j) {
    replay.episodes.push(episodeOf(j));
    if (replay.episodes.length > MAX_LIVE_EPISODES) replay.episodes.shift();
    fillEpisodes();
    statusEl.dataset.episodes = String(replay.episodes.length);
    statusEl.dataset.rules = replay.header.rules || "skylane";
    statusEl.dataset.liveEpisode = String(j.episode);
    statusEl.dataset.liveStep = "0";
    const sel = $("episode");
    if (live.follow || !ep) { sel.value = String(replay.episodes.length - 1); showEpisode(replay.episodes.length - 1); }
    else if (!replay.episodes.includes(ep)) { live.follow = true; showEpisode(replay.episodes.length - 1); }
    return;
  }
  const open = replay.episodes[replay.episodes.length - 1];
  if (!open) return;
  if ("t" in j) {
    open.steps.push(j);
    statusEl.dataset.liveStep = String(j.t);
    statusEl.dataset.liveSteps = String(++live.steps);
    if (open === ep) {
      $("scrub").max = String(ep.steps.length);
      live.dirty = true;
      // Following: never more than a step behind the stream, even when the timer that animates
      // the last step runs late (a loaded machine, a throttled tab).
      if (live.follow && t < ep.steps.length - 1) { t = ep.steps.length - 1; live.drawnAt = t; summary(); draw(); }
    }
  } else if ("end" in j) {
    open.end = j;
    const sel = $("episode");
    const k = replay.episodes.indexOf(open);
    if (sel.options[k]) sel.options[k].textContent = `${open.episode} (${open.steps.length} steps)`;
    if (open === ep) live.dirty = true;
  } else if (j.closed) {
    $("title").textContent += ` (room closed: ${j.reason})`;
  }
}

async function listRooms() {
  const r = await fetch("rooms");
  if (!r.ok) return;
  const { rooms } = await r.json();
  const sel = $("room");
  sel.innerHTML = "<option value=''>-</option>";
  for (const room of rooms) {
    const o = document.createElement("option");
    o.value = room.name;
    o.textContent = `${room.name}: ${room.map}, ${room.drones} drones${room.running ? `, step ${room.step}` : ""}${room.closed ? " (closed)" : ""}`;
    sel.appendChild(o);
  }
  $("live").hidden = false;
  statusEl.dataset.rooms = String(rooms.length);
  if (live) sel.value = live.room;
}

// ?bench=N: the page's own timing (tools/viewer/bench_viewer.py reads it): the time from
// navigation to the first drawn frame, then N frames drawn at evenly spaced times of the episode.
function bench(n) {
  playing = false;
  statusEl.dataset.benchLoadMs = performance.now().toFixed(1);
  const times = [];
  const T = endOf();
  for (let i = 0; i < n; ++i) {
    t = (T * i) / Math.max(1, n - 1);
    const t0 = performance.now();
    draw();
    times.push(performance.now() - t0);
  }
  times.sort((a, b) => a - b);
  statusEl.dataset.benchFrames = String(n);
  statusEl.dataset.benchMedianMs = times[Math.floor(n / 2)].toFixed(2);
  statusEl.dataset.benchP95Ms = times[Math.min(n - 1, Math.floor(n * 0.95))].toFixed(2);
}

const params = new URLSearchParams(location.search);
if (params.get("replay") && params.get("bench")) {
  // Synchronous load so that the page's load event (when headless Chromium dumps the DOM) comes
  // after the measurement, and the clocks are real, not a virtual time budget's.
  const x = new XMLHttpRequest();
  x.open("GET", params.get("replay"), false);
  x.send();
  load(x.responseText, params.get("replay"));
  bench(Number(params.get("bench")));
} else if (params.get("replay")) {
  fetch(params.get("replay")).then((r) => { if (!r.ok) throw new Error(`${r.status} ${r.statusText}`); return r.text(); })
    .then(async (txt) => {
      if (params.get("compare")) {
        const r2 = await fetch(params.get("compare"));
        if (!r2.ok) throw new Error(`${params.get("compare")}: ${r2.status} ${r2.statusText}`);
        const text2 = await r2.text();
        load(txt, params.get("replay"));
        loadCompared(text2, params.get("compare"));
      } else {
        load(txt, params.get("replay"));
      }
      if (params.get("episode")) { $("episode").value = params.get("episode"); showEpisode(Number(params.get("episode"))); } if (params.get("play") !== "0") { playing = true; $("play").textContent = "pause"; } if (params.get("speed")) $("speed").value = params.get("speed");
      if (params.get("t")) { t = Math.min(endOf(), Number(params.get("t"))); draw(); }
      if (params.get("heat") === "1") { $("heat").checked = true; draw(); } })
    .catch((err) => { statusEl.dataset.errors = String(Number(statusEl.dataset.errors) + 1); statusEl.dataset.lastError = String(err); $("drop").textContent = "could not load " + params.get("replay") + ": " + err; });
}
if (location.protocol.startsWith("http") && !params.get("replay")) {
  // Served by skylane-server --http-port: offer its rooms, and follow ?room=NAME at once.
  listRooms().catch(() => {});
  setInterval(() => listRooms().catch(() => {}), 5000);
  if (params.get("room")) { goLive(params.get("room")); $("play").textContent = "pause"; }
}
tick();
