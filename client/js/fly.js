#!/usr/bin/env node
'use strict';
// Flies drones of a skylane-server room with the search module (or the plain shortest path) and
// records every episode: its task, each step's joint action, drone states and world events, the
// transcript hash recomputed from the step results and the server's. `fly(options)` is the
// library entry; run as a program it prints one JSON summary (see --help).

const { Client, SkylaneError, toBigInt } = require('./skylane_client');
const { SearchPolicy, ShortestPathPolicy } = require('./search_policy');
const { TranscriptHash, WORLD_EVENT_TYPES } = require('./transcript_hash');

const hex = (b) => b.toString(16).padStart(16, '0');

// options: host, port, name, room (joined, or created when `create` is a RoomConfig object),
// drones (a count or a list of indices), episodes (leave after this many ended; 0 = until the
// room closes), policy ('search' | 'shortest-path'), timeoutMs (longest silence of the server),
// keepSteps (record every step's joint action, states and events; otherwise only the hashes).
// Resolves with {welcome, room, claimed, episodes: [record], steps, seconds, warnings}.
async function fly(options) {
  const client = new Client({ name: options.name || 'skylane-js' });
  const records = [];
  let current = null;
  let steps = 0;
  client.on('episode_start', (s) => {
    current = { episode: Number(toBigInt(s.episode)), starts: s.starts.slice(),
                goals: s.goals.slice(), max_steps: s.max_steps, steps: [],
                hash: new TranscriptHash() };
    records.push(current);
  });
  client.on('step_result', (r) => {
    if (!current) return;
    ++steps;
    current.hash.add(r);
    if (!options.keepSteps) return;
    current.steps.push({
      t: r.step, actions: r.actions.slice(),
      drones: r.drones.map((v) => (v.kind === 1 ? [v.node, v.next, v.progress, v.edge_steps, v.status]
        : [v.node, -1, 0, 0, v.status])),
      events: r.events.filter((e) => WORLD_EVENT_TYPES.has(e.type))
        .map((e) => [e.type, e.drone, e.other, e.node, e.node2]),
      team_reward: r.team_reward, collisions: r.collisions,
      terminated: r.terminated, truncated: r.truncated,
    });
  });
  client.on('episode_end', (e) => {
    if (!current) return;
    Object.assign(current, {
      ended: true, wire_hash: hex(current.hash.value), server_hash: hex(toBigInt(e.transcript_hash)),
      num_steps: e.steps, arrived: e.arrived, team_cost: e.team_cost, collisions: e.collisions,
      terminated: e.terminated, truncated: e.truncated, aborted: e.aborted,
    });
    delete current.hash;
    current = null;
  });
  const started = process.hrtime.bigint();
  try {
    const welcome = await client.connect(options.host || '127.0.0.1', options.port || 7415);
    const room = options.create ? await client.createRoom(options.create)
      : await client.joinRoom(options.room || 'default');
    const vanishAtGoal = room.config.vanish_at_goal;
    const policy = (options.policy || 'search') === 'search'
      ? new SearchPolicy(room.paths, { vanishAtGoal }) : new ShortestPathPolicy(room.paths);
    const claimed = await client.claim(options.drones ?? 1);
    const wanted = options.episodes || 0;
    const ended = () => records.filter((r) => r.ended).length;
    for (;;) {
      if (wanted > 0 && ended() >= wanted) break;
      const obs = await client.nextObservation(options.timeoutMs ?? 30000);
      if (obs === null) break;
      client.act(obs, policy.act(obs));
    }
    const seconds = Number(process.hrtime.bigint() - started) / 1e9;
    await client.goodbye();
    for (const r of records) delete r.hash;
    return { welcome, room: room.config.name, policy: policy.name, claimed,
             episodes: wanted > 0 ? records.filter((r) => r.ended).slice(0, wanted) : records,
             steps, seconds, warnings: client.warnings.map((w) => w.message),
             closed: client.closedReason };
  } finally {
    client.close();
  }
}

function parseArgs(argv) {
  const o = { create: null };
  const cfg = {};
  const need = (i) => {
    if (i + 1 >= argv.length) throw new RangeError(`fly.js: ${argv[i]} needs a value`);
    return argv[i + 1];
  };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    switch (a) {
      case '--host': o.host = need(i); ++i; break;
      case '--port': o.port = Number(need(i)); ++i; break;
      case '--room': o.room = need(i); ++i; break;
      case '--drones': o.drones = Number(need(i)); ++i; break;
      case '--drone-ids': o.drones = need(i).split(',').map(Number); ++i; break;
      case '--episodes': o.episodes = Number(need(i)); ++i; break;
      case '--policy': o.policy = need(i); ++i; break;
      case '--name': o.name = need(i); ++i; break;
      case '--transcript': o.transcript = need(i); ++i; break;
      case '--create': o.create = cfg; break;
      case '--map': cfg.map = need(i); ++i; break;
      case '--seed': cfg.seed = Number(need(i)); ++i; break;
      case '--max-steps': cfg.max_steps = Number(need(i)); ++i; break;
      case '--max-episodes': cfg.max_episodes = Number(need(i)); ++i; break;
      case '--stay-at-goal': cfg.vanish_at_goal = false; break;
      case '--on-collision': cfg.on_collision = need(i); ++i; break;
      case '-h': case '--help':
        console.log('usage: node fly.js [--host H] [--port P] [--room NAME] [--drones N | ' +
          '--drone-ids 0,2] [--episodes N] [--policy search|shortest-path] [--transcript FILE]\n' +
          '       [--create --map NAME --seed S --max-steps N --max-episodes N --stay-at-goal ' +
          '--on-collision end_episode|remove_drones]\n' +
          'Joins (or creates) the room, claims the drones, flies until N episodes ended or the ' +
          'room closes, and prints a JSON summary (steps per second, per-episode hashes).');
        process.exit(0);
        break;
      default: throw new RangeError(`fly.js: unknown option '${a}' (see --help)`);
    }
  }
  if (o.create) {
    cfg.name = o.room || 'js';
    cfg.num_drones = typeof o.drones === 'number' ? o.drones : (o.drones || [0]).length;
    if (cfg.vanish_at_goal === undefined) cfg.vanish_at_goal = true;
  }
  return o;
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  const out = await fly({ ...o, keepSteps: !!o.transcript });
  if (o.transcript) {
    require('node:fs').writeFileSync(o.transcript,
      out.episodes.map((r) => JSON.stringify(r)).join('\n') + '\n');
  }
  const mismatched = out.episodes.filter((r) => r.wire_hash !== r.server_hash).length;
  console.log(JSON.stringify({
    room: out.room, policy: out.policy, drones: out.claimed, episodes: out.episodes.length,
    steps: out.steps, seconds: +out.seconds.toFixed(3), steps_per_s: Math.round(out.steps / out.seconds),
    hash_mismatches: mismatched, warnings: out.warnings.length, closed: out.closed,
  }));
  if (mismatched > 0) process.exitCode = 1;
}

if (require.main === module) {
  main().catch((e) => {
    console.error(e instanceof SkylaneError ? `skylane: ${e.kind} error: ${e.message}` : e.stack);
    process.exit(1);
  });
}

module.exports = { fly, parseArgs };
