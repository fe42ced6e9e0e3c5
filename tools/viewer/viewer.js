// skylane viewer: reads a skylane.replay.v1 file (JSON lines: header, then per episode a start
// line, one line per step and an end line; docs/REPLAY.md) and plays it on a canvas.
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
    if ("episode" in j) { open = { episode: j.episode, starts: j.starts, goals: j.goals, steps: [], end: null }; episodes.push(open); }
    else if ("t" in j) { if (!open) throw new Error(`line ${i + 1}: step outside an episode`); open.steps.push(j); }
    else if ("end" in j) { if (open) open.end = j; open = null; }
  }
  return { header, episodes };
}

function load(text, name) {
  replay = parseReplay(text);
  const sel = $("episode");
  sel.innerHTML = "";
  replay.episodes.forEach((e, k) => {
    const o = document.createElement("option");
    o.value = String(k);
    o.textContent = `${e.episode} (${e.steps.length} steps)`;
    sel.appendChild(o);
  });
  $("drop").hidden = true;
  $("app").hidden = false;
  $("title").textContent = `${name}: ${replay.header.map}, policy ${replay.header.policy}, ${replay.episodes.length} episode(s)`;
  statusEl.dataset.episodes = String(replay.episodes.length);
  showEpisode(0);
}

function showEpisode(k) {
  ep = replay.episodes[k];
  t = 0;
  selected = -1;
  $("scrub").max = String(ep.steps.length);
  statusEl.dataset.drones = String(ep.starts.length);
  fit();
  const end = ep.end || {};
  $("summary").textContent =
    `map ${replay.header.map} (${replay.header.nodes.length} nodes)\n` +
    `policy ${replay.header.policy}, seed ${replay.header.seed}\n` +
    `${ep.starts.length} drones, ${ep.steps.length} steps\n` +
    `team cost ${end.team_cost ?? "?"}${end.truncated ? ", step limit" : ""}`;
  draw();
}

function fit() {
  const c = $("map");
  const xs = replay.header.nodes.map((n) => n[0]);
  const ys = replay.header.nodes.map((n) => n[1]);
  const minX = Math.min(...xs), maxX = Math.max(...xs), minY = Math.min(...ys), maxY = Math.max(...ys);
  const m = 30;
  const s = Math.min((c.width - 2 * m) / Math.max(maxX - minX, 1e-9), (c.height - 2 * m) / Math.max(maxY - minY, 1e-9));
  const ox = m + ((c.width - 2 * m) - (maxX - minX) * s) / 2;
  const oy = m + ((c.height - 2 * m) - (maxY - minY) * s) / 2;
  view = { X: (x) => ox + (x - minX) * s, Y: (y) => oy + (maxY - y) * s };
}

// The drone's drawn position at step k (0 = the start): at its node, or along its edge.
function placeAt(i, k) {
  const nodes = replay.header.nodes;
  if (k <= 0) { const n = nodes[ep.starts[i]]; return [view.X(n[0]), view.Y(n[1])]; }
  const d = ep.steps[Math.min(k, ep.steps.length) - 1].drones[i];
  const a = nodes[d[0]];
  if (d[1] < 0 || d[3] <= 0) return [view.X(a[0]), view.Y(a[1])];
  const b = nodes[d[1]];
  const f = d[2] / d[3];
  return [view.X(a[0] + f * (b[0] - a[0])), view.Y(a[1] + f * (b[1] - a[1]))];
}

function stateAt(i, k) {
  if (k <= 0) return [ep.starts[i], -1, 0, 0, 0];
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

function draw() {
  if (!ep) return;
  const c = $("map"), g = c.getContext("2d");
  const H = replay.header, nodes = H.nodes;
  g.clearRect(0, 0, c.width, c.height);
  const k0 = Math.floor(t), frac = t - k0;
  const heat = $("heat").checked ? edgeUse(k0) : null;
  const maxUse = heat ? Math.max(1, ...heat.values()) : 1;
  g.lineCap = "round";
  for (const [u, v, , steps] of H.edges) {
    const a = nodes[u], b = nodes[v];
    const use = heat ? heat.get(Math.min(u, v) + "-" + Math.max(u, v)) || 0 : 0;
    g.strokeStyle = heat && use ? `rgba(220,80,0,${0.25 + 0.75 * use / maxUse})` : "#b8c4d0";
    g.lineWidth = heat && use ? 3 + 6 * use / maxUse : 3;
    g.beginPath(); g.moveTo(view.X(a[0]), view.Y(a[1])); g.lineTo(view.X(b[0]), view.Y(b[1])); g.stroke();
    if ($("labels").checked) {
      g.fillStyle = "#789"; g.font = "10px sans-serif"; g.textAlign = "center";
      g.fillText(String(steps), view.X((a[0] + b[0]) / 2), view.Y((a[1] + b[1]) / 2) - 4);
    }
  }
  const small = nodes.length > 300;
  for (let v = 0; v < nodes.length; ++v) {
    const x = view.X(nodes[v][0]), y = view.Y(nodes[v][1]);
    g.fillStyle = "#fff"; g.strokeStyle = "#567"; g.lineWidth = 1;
    g.beginPath(); g.arc(x, y, small ? 2 : 7, 0, 2 * Math.PI); g.fill(); g.stroke();
    if (!small) { g.fillStyle = "#345"; g.font = "8px sans-serif"; g.textAlign = "center"; g.fillText(String(v), x, y + 3); }
  }
  const n = ep.starts.length;
  const r = n > 200 ? 2.5 : 6;
  for (let i = 0; i < n; ++i) {  // goals
    const gq = nodes[ep.goals[i]];
    g.strokeStyle = color(i); g.lineWidth = 2;
    g.strokeRect(view.X(gq[0]) - r - 3, view.Y(gq[1]) - r - 3, 2 * r + 6, 2 * r + 6);
  }
  // Collision and wait markers up to now.
  for (let k = 0; k < Math.min(k0, ep.steps.length); ++k) {
    for (const e of ep.steps[k].events) {
      if (e[0] !== "vertex_collision" && e[0] !== "edge_collision") continue;
      let [x, y] = [view.X(nodes[e[3]][0]), view.Y(nodes[e[3]][1])];
      if (e[0] === "edge_collision" && e[4] >= 0) { x = (x + view.X(nodes[e[4]][0])) / 2; y = (y + view.Y(nodes[e[4]][1])) / 2; }
      g.strokeStyle = "#d00"; g.lineWidth = 3; g.beginPath(); g.arc(x, y, 14, 0, 2 * Math.PI); g.stroke();
    }
  }
  const drawn = [];
  for (let i = 0; i < n; ++i) {
    const s0 = stateAt(i, k0), s1 = stateAt(i, k0 + 1);
    const gone = (s) => s[4] === 2 || (s[4] === 1 && H.vanish_at_goal);
    if (gone(s0) && k0 > 0) continue;
    const [x0, y0] = placeAt(i, k0), [x1, y1] = placeAt(i, Math.min(k0 + 1, ep.steps.length));
    const x = x0 + (k0 < ep.steps.length ? frac : 0) * (x1 - x0), y = y0 + (k0 < ep.steps.length ? frac : 0) * (y1 - y0);
    const waiting = k0 > 0 && s0[1] < 0 && s1[1] < 0 && s0[0] === s1[0] && s1[4] === 0;
    g.fillStyle = color(i); g.strokeStyle = i === selected ? "#000" : "#222"; g.lineWidth = i === selected ? 3 : 1;
    g.beginPath(); g.arc(x, y, r, 0, 2 * Math.PI); g.fill(); g.stroke();
    if (waiting && r > 3) { g.fillStyle = "#fff"; g.fillRect(x - 2, y - 3, 1.5, 6); g.fillRect(x + 0.5, y - 3, 1.5, 6); }
    drawn.push([i, x, y]);
  }
  window.__drawn = drawn;  // for tests: where each drone is on the canvas
  drawMarey(k0 + frac);
  $("scrub").value = String(t);
  $("clock").textContent = `step ${k0} / ${ep.steps.length}`;
  statusEl.dataset.step = String(k0);
  statusEl.dataset.frames = String(++frames);
  statusEl.dataset.drawn = String(drawn.length);
  statusEl.dataset.maxDrawn = String(Math.max(Number(statusEl.dataset.maxDrawn || 0), drawn.length));
  if (drawn.length > 0) statusEl.dataset.first = `${drawn[0][1].toFixed(1)},${drawn[0][2].toFixed(1)}`;
  showDrone(k0);
  showEvents(k0);
}

// Time-distance (Marey) strip: each drone's distance flown (in steps of edge length) over time.
function drawMarey(now) {
  const c = $("marey"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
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
  for (let i = 0; i < n && i < 300; ++i) {
    g.strokeStyle = color(i); g.lineWidth = i === selected ? 3 : 1.2; g.beginPath();
    flown[i].forEach((d, k) => (k ? g.lineTo(X(k), Y(d)) : g.moveTo(X(k), Y(d))));
    g.stroke();
  }
  g.strokeStyle = "#000"; g.lineWidth = 1; g.beginPath(); g.moveTo(X(now), 10); g.lineTo(X(now), c.height - 20); g.stroke();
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
  $("drone").textContent =
    `drone ${selected}: ${STATUS[s[4]]}\n` +
    (s[1] < 0 ? `at node ${s[0]}\n` : `on edge ${s[0]} -> ${s[1]}, ${s[2]}/${s[3]} steps\n`) +
    `start ${ep.starts[selected]}, goal ${ep.goals[selected]}\n` +
    `next action: ${next}\npath so far: ${path.join(" ")}`;
}

function showEvents(k) {
  const out = [];
  for (let q = 0; q < Math.min(k, ep.steps.length); ++q) {
    for (const e of ep.steps[q].events) out.push(`t${q + 1} ${e[0]} drone ${e[1]}${e[2] >= 0 ? " & " + e[2] : ""} @${e[3]}`);
  }
  $("events").textContent = out.slice(-12).join("\n") || "-";
}

// Playback runs on a timer (about 60 frames per second) rather than on animation frames, so it
// also advances in background tabs and under headless browsers' virtual time.
let last = null;
function tick() {
  const ts = performance.now();
  if (playing && ep) {
    if (last !== null) t = Math.min(ep.steps.length, t + (ts - last) / 1000 * Number($("speed").value));
    if (t >= ep.steps.length) { playing = false; $("play").textContent = "play"; }
    draw();
  }
  last = ts;
  setTimeout(tick, 16);
}

$("play").onclick = () => { if (!ep) return; if (t >= ep.steps.length) t = 0; playing = !playing; $("play").textContent = playing ? "pause" : "play"; };
$("back").onclick = () => { playing = false; t = Math.max(0, Math.ceil(t) - 1); draw(); };
$("fwd").onclick = () => { playing = false; t = Math.min(ep.steps.length, Math.floor(t) + 1); draw(); };
$("scrub").oninput = (e) => { playing = false; t = Number(e.target.value); draw(); };
$("episode").onchange = (e) => showEpisode(Number(e.target.value));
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
$("file").onchange = (e) => { const f = e.target.files[0]; if (f) f.text().then((txt) => load(txt, f.name)); };
document.body.ondragover = (e) => e.preventDefault();
document.body.ondrop = (e) => { e.preventDefault(); const f = e.dataTransfer.files[0]; if (f) f.text().then((txt) => load(txt, f.name)); };

const params = new URLSearchParams(location.search);
if (params.get("replay")) {
  fetch(params.get("replay")).then((r) => { if (!r.ok) throw new Error(`${r.status} ${r.statusText}`); return r.text(); })
    .then((txt) => { load(txt, params.get("replay")); if (params.get("play") !== "0") { playing = true; $("play").textContent = "pause"; } if (params.get("speed")) $("speed").value = params.get("speed");
      if (params.get("t")) { t = Math.min(ep.steps.length, Number(params.get("t"))); draw(); }
      if (params.get("heat") === "1") { $("heat").checked = true; draw(); } })
    .catch((err) => { statusEl.dataset.errors = String(Number(statusEl.dataset.errors) + 1); statusEl.dataset.lastError = String(err); $("drop").textContent = "could not load " + params.get("replay") + ": " + err; });
}
tick();
