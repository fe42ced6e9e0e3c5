'use strict';
// The Node.js client (client/js) against a real skylane-server on loopback: it flies seeded rooms
// with its port of the search module and must produce the very transcript of the in-process C++
// World flown by the C++ SearchPolicy (skylane-eval --policy search --search-rule improved
// --record): the same tasks, joint actions, drone states, events and rewards step by step, and
// the same FNV-1a transcript hash three ways (recomputed by the Node client from the StepResults,
// the server's EpisodeEnd, and recomputed here from the in-process recording) -- the check
// tests/net_transcript_test.cpp makes of the C++ client. Also: the framing bytes of
// docs/PROTOCOL.md, collision hashes, the README's agent loop, and server errors surfacing as
// SkylaneError. Environment: SKYLANE_BIN_DIR (skylane-server, skylane-eval), SKYLANE_SOURCE_DIR,
// SKYLANE_TEST_WORK_DIR (scratch files), all set by tests/js/CMakeLists.txt.

const fs = require('node:fs');
const path = require('node:path');
const { spawn, execFileSync } = require('node:child_process');

const SOURCE = process.env.SKYLANE_SOURCE_DIR || path.join(__dirname, '..', '..');
const BIN = process.env.SKYLANE_BIN_DIR || path.join(SOURCE, 'build', 'bin');
const WORK = process.env.SKYLANE_TEST_WORK_DIR || fs.mkdtempSync('/tmp/skylane-js-');
const CLIENT = path.join(SOURCE, 'client', 'js');

// node_modules must be what package-lock.json pins (scripts/setup.sh runs npm ci): a clear
// failure otherwise, before anything requires protobufjs.
function checkInstalled() {
  if (Number(process.versions.node.split('.')[0]) < 18) {
    console.error(`transcript_test.js: Node.js ${process.versions.node} is too old (>= 18 needed: ` +
                  'node:test); install a newer one, then run scripts/setup.sh');
    process.exit(1);
  }
  const lock = JSON.parse(fs.readFileSync(path.join(CLIENT, 'package-lock.json'), 'utf8'));
  for (const [where, entry] of Object.entries(lock.packages)) {
    if (where === '') continue;
    const manifest = path.join(CLIENT, where, 'package.json');
    const installed = fs.existsSync(manifest) && JSON.parse(fs.readFileSync(manifest, 'utf8')).version;
    if (installed !== entry.version) {
      console.error(`transcript_test.js: ${path.join(CLIENT, where)} is ` +
        (installed ? `version ${installed}, package-lock.json pins ${entry.version}` : 'missing') +
        ': run scripts/setup.sh (it runs npm ci --prefix client/js)');
      process.exit(1);
    }
  }
}
checkInstalled();

const test = require('node:test');
const assert = require('node:assert/strict');
const { Client, SkylaneError, Envelope } = require(path.join(CLIENT, 'skylane_client'));
const { encodeFrame, FrameDecoder } = require(path.join(CLIENT, 'frame_codec'));
const { TranscriptHash } = require(path.join(CLIENT, 'transcript_hash'));
const flyModule = require(path.join(CLIENT, 'fly'));
const fly = (options) => flyModule.fly({ keepSteps: true, ...options });

// ------------------------------------------------------------------ the server
let server = null;
let port = 0;

function startServer() {
  return new Promise((resolve, reject) => {
    server = spawn(path.join(BIN, 'skylane-server'), ['--port', '0', '--log-level', 'warn'],
                   { stdio: ['ignore', 'pipe', 'inherit'] });
    const timer = setTimeout(() => reject(new Error('skylane-server did not listen within 10 s')),
                             10000);
    let out = '';
    server.stdout.on('data', (d) => {
      out += d;
      const m = /listening on [^\s:]+:(\d+)/.exec(out);
      if (m && !port) {
        port = Number(m[1]);
        clearTimeout(timer);
        resolve();
      }
    });
    server.once('error', (e) => { clearTimeout(timer); reject(e); });
    server.once('exit', (code) => {
      if (!port) { clearTimeout(timer); reject(new Error(`skylane-server exited ${code}`)); }
    });
  });
}

function stopServer() {
  if (!server || server.exitCode !== null || server.signalCode !== null) return Promise.resolve();
  return new Promise((resolve) => {
    const kill = setTimeout(() => server.kill('SIGKILL'), 5000);
    server.once('exit', () => { clearTimeout(kill); resolve(); });
    server.kill('SIGINT');
  });
}
process.on('exit', () => { if (server && server.exitCode === null) server.kill('SIGKILL'); });
for (const signal of ['SIGINT', 'SIGTERM']) {
  process.on(signal, () => {
    if (server && server.exitCode === null) server.kill('SIGKILL');
    process.exit(1);
  });
}

test.before(startServer);
test.after(stopServer);

// ------------------------------------------------------------------ the in-process reference
const EVENT_TYPES = { arrived: 0, vertex_collision: 1, edge_collision: 2, invalid_action: 3 };

// skylane-eval's replay of `episodes` seeded episodes as [{starts, goals, steps: [...], end}].
function reference(spec, episodes, file) {
  const args = ['--map', spec.map, '--policy', 'search', '--search-rule', 'improved', '--drones', String(spec.num_drones),
                '--episodes', String(episodes), '--seed', String(spec.seed),
                '--max-steps', String(spec.max_steps), '--record', file, '-q'];
  if (!spec.vanish_at_goal) args.push('--stay-at-goal');
  if (spec.on_collision) args.push('--on-collision', spec.on_collision);
  execFileSync(path.join(BIN, 'skylane-eval'), args, { stdio: ['ignore', 'ignore', 'inherit'],
                                                      timeout: 60000 });
  const lines = fs.readFileSync(file, 'utf8').trim().split('\n').map((l) => JSON.parse(l));
  assert.equal(lines[0].format, 'skylane.replay.v1');
  const out = [];
  for (const line of lines.slice(1)) {
    if ('starts' in line) out.push({ episode: line.episode, starts: line.starts, goals: line.goals, steps: [] });
    else if (line.end) out[out.length - 1].end = line;
    else out[out.length - 1].steps.push(line);
  }
  return out;
}

// The transcript hash of a recorded episode (collisions = its collision events; only the last
// step can be terminated or truncated).
function referenceHash(ep) {
  const h = new TranscriptHash();
  ep.steps.forEach((s, i) => {
    const events = s.events.map(([type, drone, other, node, node2]) => ({
      type: EVENT_TYPES[type], drone, other, node, node2 }));
    const last = i === ep.steps.length - 1;
    h.add({ step: s.t, events, collisions: events.filter((e) => e.type === 1 || e.type === 2).length,
            terminated: last && ep.end.terminated, truncated: last && ep.end.truncated });
  });
  return h.value.toString(16).padStart(16, '0');
}

function expectSameAsInProcess(flown, ref, what) {
  assert.equal(flown.length, ref.length, `${what}: episodes flown`);
  for (let k = 0; k < ref.length; ++k) {
    const net = flown[k];
    const loc = ref[k];
    const at = `${what} episode ${k}`;
    assert.equal(net.episode, loc.episode, `${at}: number`);
    assert.equal(net.aborted, false, `${at}: aborted`);
    assert.deepEqual(net.starts, loc.starts, `${at}: starts`);
    assert.deepEqual(net.goals, loc.goals, `${at}: goals`);
    assert.equal(net.steps.length, loc.steps.length, `${at}: steps`);
    assert.equal(net.num_steps, loc.steps.length, `${at}: EpisodeEnd.steps`);
    for (let t = 0; t < loc.steps.length; ++t) {
      const a = net.steps[t];
      const b = loc.steps[t];
      const st = `${at} step ${t + 1}`;
      assert.equal(a.t, b.t, `${st}: t`);
      assert.deepEqual(a.actions, b.actions, `${st}: joint action`);
      assert.deepEqual(a.drones, b.drones, `${st}: drone states`);
      assert.deepEqual(a.events, b.events.map(([type, ...rest]) => [EVENT_TYPES[type], ...rest]),
                       `${st}: events`);
      assert.equal(a.team_reward, b.team_reward, `${st}: team reward`);
    }
    assert.equal(net.terminated, loc.end.terminated, `${at}: terminated`);
    assert.equal(net.truncated, loc.end.truncated, `${at}: truncated`);
    assert.equal(net.team_cost, loc.end.team_cost, `${at}: team cost`);
    assert.equal(net.wire_hash, net.server_hash, `${at}: hash from the step results vs EpisodeEnd`);
    assert.equal(referenceHash(loc), net.server_hash, `${at}: in-process hash vs EpisodeEnd`);
  }
}

let rooms = 0;
function roomSpec(overrides) {
  return { name: `js${rooms++}`, map: 'near-grid9', num_drones: 3, seed: 11, max_steps: 60,
           vanish_at_goal: true, step_timeout_ms: 3000, ...overrides };
}

// ------------------------------------------------------------------ the tests
test('frames are the bytes of the worked example in docs/PROTOCOL.md', () => {
  const hello = encodeFrame(Envelope.encode(Envelope.fromObject(
    { hello: { protocol_major: 1, client_name: 'py', role: 1 } })).finish());
  assert.equal(hello.toString('hex'), '0000000a' + '0a08' + '0801' + '1a027079' + '2001');
  const action = encodeFrame(Envelope.encode(Envelope.fromObject(
    { action: { episode: 0, step: 3, drone: 1, target: 4 } })).finish());
  assert.equal(action.toString('hex'), '00000008' + '7a06' + '1003' + '1801' + '2004');
});

test('the frame decoder splits any chunking into the frames sent', () => {
  const payloads = [Buffer.from('a'), Buffer.alloc(0), Buffer.alloc(70000, 7), Buffer.from('xyz')];
  const stream = Buffer.concat(payloads.map(encodeFrame));
  for (const chunk of [1, 3, 5, 4096, stream.length]) {
    const d = new FrameDecoder();
    const got = [];
    for (let i = 0; i < stream.length; i += chunk) {
      d.push(stream.subarray(i, i + chunk));
      for (let f = d.next(); f !== null; f = d.next()) got.push(Buffer.from(f));
    }
    assert.deepEqual(got, payloads, `chunks of ${chunk}`);
    assert.equal(d.buffered(), 0);
  }
  const d = new FrameDecoder(16);
  d.push(encodeFrame(Buffer.alloc(17)));
  assert.throws(() => d.next(), /announces 17 bytes, above the limit of 16/);
  assert.throws(() => d.next(), /announces 17 bytes/); // failed for good
});

test('the transcript hash differs when the transcript differs', () => {
  const a = { step: 1, events: [{ type: 0, drone: 0, other: -1, node: 3, node2: -1 }],
              collisions: 0, terminated: false, truncated: false };
  const b = { ...a, events: [{ ...a.events[0], node: 4 }] };
  const ha = new TranscriptHash(); ha.add(a);
  const hb = new TranscriptHash(); hb.add(b);
  const hc = new TranscriptHash(); hc.add(a);
  assert.notEqual(ha.value, hb.value);
  assert.equal(ha.value, hc.value);
  const server = { ...a, events: [...a.events, { type: 4, drone: 1, other: -1, node: 2, node2: -1 }] };
  const hs = new TranscriptHash(); hs.add(server); // server events (timeouts) are not hashed
  assert.equal(hs.value, ha.value);
});

test('a seeded room matches the in-process world (near-grid9, 3 drones)', { timeout: 60000 }, async () => {
  const spec = roomSpec({ seed: 2024, max_steps: 80 });
  const out = await fly({ port, create: spec, drones: 3, episodes: 12, name: 'js-recorder' });
  assert.deepEqual(out.claimed, [0, 1, 2]);
  assert.equal(out.welcome.protocol_major, 1);
  expectSameAsInProcess(out.episodes, reference(spec, 12, path.join(WORK, 'near-grid9.jsonl')),
                        'near-grid9');
  assert.deepEqual(out.warnings, []);
});

test('park at goal and remove drones on a road map (aoba18, 4 drones)', { timeout: 60000 }, async () => {
  const spec = roomSpec({ map: 'aoba18', num_drones: 4, seed: 5, max_steps: 300,
                          vanish_at_goal: false, on_collision: 'remove_drones' });
  const out = await fly({ port, create: spec, drones: 4, episodes: 6 });
  expectSameAsInProcess(out.episodes, reference(spec, 6, path.join(WORK, 'aoba18.jsonl')), 'aoba18');
});

test('a crowded room: 6 drones on 9 nodes, collisions remove drones', { timeout: 60000 }, async () => {
  const spec = roomSpec({ num_drones: 6, seed: 3, max_steps: 100, on_collision: 'remove_drones' });
  const out = await fly({ port, create: spec, drones: 6, episodes: 30 });
  expectSameAsInProcess(out.episodes, reference(spec, 30, path.join(WORK, 'crowded.jsonl')),
                        'crowded');
});

test('collisions: the hash the client recomputes equals the server\'s', { timeout: 60000 }, async () => {
  // The plain shortest path does not avoid other drones: collisions happen, and their events
  // (vertex and edge) enter the hash.
  let collisions = 0;
  for (const on_collision of ['end_episode', 'remove_drones']) {
    const spec = roomSpec({ num_drones: 6, seed: 9, max_steps: 100, on_collision });
    const out = await fly({ port, create: spec, drones: 6, episodes: 20, policy: 'shortest-path' });
    assert.equal(out.episodes.length, 20);
    for (const ep of out.episodes) {
      collisions += ep.collisions;
      assert.equal(ep.wire_hash, ep.server_hash, `${on_collision} episode ${ep.episode}`);
      assert.equal(ep.steps.reduce((n, s) => n + s.collisions, 0), ep.collisions);
    }
  }
  assert.ok(collisions > 0, 'some episode had a collision');
});

test('two clients sharing a room fly the in-process transcript; the room closes after max_episodes',
     { timeout: 60000 }, async () => {
  const spec = roomSpec({ seed: 77, max_steps: 80, max_episodes: 5 });
  const creator = new Client({ name: 'js-creator' });
  await creator.connect('127.0.0.1', port);
  await creator.createRoom(spec);
  // The creator stays in the room without drones; two fliers split the drones.
  const a = fly({ port, room: spec.name, drones: [0], name: 'js-a' });
  const b = fly({ port, room: spec.name, drones: [1, 2], name: 'js-b' });
  const [ra, rb] = await Promise.all([a, b]);
  await creator.goodbye();
  assert.deepEqual(ra.claimed, [0]);
  assert.deepEqual(rb.claimed, [1, 2]);
  assert.match(ra.closed, /closed/);
  const ref = reference(spec, 5, path.join(WORK, 'shared.jsonl'));
  expectSameAsInProcess(ra.episodes, ref, 'shared room, client a');
  expectSameAsInProcess(rb.episodes, ref, 'shared room, client b');
});

test('the README\'s agent loop (example_agent.js) flies a room until it closes', { timeout: 60000 }, async () => {
  const creator = new Client({ name: 'js-owner' });
  await creator.connect('127.0.0.1', port);
  const spec = roomSpec({ num_drones: 1, max_episodes: 3 });
  await creator.createRoom(spec);
  const agent = spawn(process.execPath, [path.join(CLIENT, 'example_agent.js'), String(port), spec.name],
                      { stdio: ['ignore', 'pipe', 'inherit'] });
  let out = '';
  agent.stdout.on('data', (d) => { out += d; });
  const kill = setTimeout(() => agent.kill('SIGKILL'), 30000);
  const code = await new Promise((resolve) => agent.once('exit', resolve));
  clearTimeout(kill);
  await creator.goodbye();
  assert.equal(code, 0, out);
  // Alone on the map, the search drone always arrives.
  assert.deepEqual(out.trim().split('\n'), [0, 1, 2].map((k) => `episode ${k}: 1/1 arrived`));
});

test('server errors surface as SkylaneError; non-fatal ones leave the connection usable',
     { timeout: 30000 }, async () => {
  const c = new Client({ name: 'js-errors' });
  await c.connect('127.0.0.1', port);
  await assert.rejects(c.createRoom({ name: 'bad', map: 'no-such-map', num_drones: 1 }),
    (e) => e instanceof SkylaneError && e.kind === 'server' && e.codeName === 'BAD_ROOM_CONFIG' &&
           !e.fatal && /no-such-map/.test(e.message));
  // Refused before anything is sent: an unknown enum word, a field RoomConfig lacks, a wrong type.
  await assert.rejects(c.createRoom({ name: 'w', on_collision: 'bounce' }), /on_collision 'bounce'/);
  await assert.rejects(c.createRoom({ name: 'w', colour: 1 }), /no field 'colour'/);
  await assert.rejects(c.createRoom({ name: 'w', num_drones: 'abc' }),
    (e) => e.kind === 'protocol' && /num_drones: integer expected/.test(e.message));
  await assert.rejects(c.joinRoom('nowhere'),
    (e) => e.codeName === 'UNKNOWN_ROOM' && !e.fatal);
  await assert.rejects(c.claim(1), (e) => e.codeName === 'NOT_IN_ROOM');
  assert.ok(Array.isArray(await c.listRooms())); // still connected
  await c.createRoom(roomSpec({ num_drones: 2 }));
  await assert.rejects(c.claim([5]), (e) => e.codeName === 'DRONE_OUT_OF_RANGE');
  await c.goodbye();

  const old = new Client({ name: 'js-major-2', protocolMajor: 2 });
  await assert.rejects(old.connect('127.0.0.1', port),
    (e) => e.codeName === 'VERSION_MISMATCH' && e.fatal === true);
  old.close();

  // A fatal error while flying: a length prefix above the server's max_frame_size.
  const big = new Client({ name: 'js-oversized' });
  await big.connect('127.0.0.1', port);
  await big.createRoom(roomSpec({ num_drones: 1 }));
  await big.claim(1);
  const obs = await big.nextObservation(10000);
  assert.equal(obs.step, 0);
  const header = Buffer.alloc(4);
  header.writeUInt32BE(big.welcome.limits.max_frame_size + 1);
  big.socket.write(header);
  await assert.rejects(async () => { while (await big.nextObservation(10000)); },
    (e) => e.codeName === 'FRAME_TOO_LARGE' && e.fatal === true);
  big.close();

  await assert.rejects(new Client().connect('127.0.0.1', 1),
    (e) => e instanceof SkylaneError && e.kind === 'connection');
});
