'use strict';
// A Node.js client for skylane-server (docs/PROTOCOL.md): TCP, one 4-byte big-endian length and
// one serialized Envelope per frame, with proto/skylane.proto loaded at run time by protobufjs
// (no generated code). Handshake, rooms, claims, the lockstep (observations in, actions out,
// step results and episode ends as events), goodbye; every Error from the server surfaces as a
// SkylaneError (fatal or not) or, for the lockstep's warnings, a 'warning' event.

const EventEmitter = require('node:events');
const net = require('node:net');
const path = require('node:path');
const protobuf = require('protobufjs');
const { encodeFrame, FrameDecoder, DEFAULT_MAX_FRAME_SIZE } = require('./frame_codec');
const { Graph, ShortestPaths } = require('./shortest_paths');

const PROTO_PATH = process.env.SKYLANE_PROTO ||
  path.join(__dirname, '..', '..', 'proto', 'skylane.proto');
const root = new protobuf.Root().loadSync(PROTO_PATH, { keepCase: true });
const Envelope = root.lookupType('skylane.wire.Envelope');
const ErrorCode = root.lookupEnum('skylane.wire.ErrorCode');
const Role = root.lookupEnum('skylane.wire.Role');

const PROTOCOL_MAJOR = root.lookupEnum('skylane.wire.ProtocolVersion').values.PROTOCOL_MAJOR;
// The minor this client speaks (1.3: DRP rooms, lifelong rooms); it needs nothing newer.
const PROTOCOL_MINOR = 3;
// Errors that belong to the lockstep, not to the request being answered: reported as warnings.
const ASYNC_ERRORS = new Set(['STEP_TIMEOUT', 'STALE_ACTION', 'DUPLICATE_ACTION',
                              'INVALID_NODE', 'EVICTED', 'NOT_YOUR_DRONE'].map((n) => ErrorCode.values[n]));

// kind: 'server' (an Error message: code, codeName, fatal), 'connection', 'protocol', 'timeout',
// 'closed' (the connection ended, or the server said goodbye, before the reply).
class SkylaneError extends Error {
  constructor(kind, message, { code = 0, fatal = false } = {}) {
    super(message);
    this.name = 'SkylaneError';
    this.kind = kind;
    this.code = code;
    this.codeName = ErrorCode.valuesById[code] || String(code);
    this.fatal = fatal;
  }
}

// A protobufjs uint64 (Long or number) as a BigInt.
function toBigInt(v) {
  if (typeof v === 'bigint') return v;
  if (typeof v === 'number') return BigInt(v);
  if (v && typeof v.low === 'number') {
    return BigInt.asUintN(64, (BigInt(v.high >>> 0) << 32n) | BigInt(v.low >>> 0));
  }
  return 0n;
}
// A uint64 that counts something small (episodes, seeds < 2^53) as a number.
function toNumber(v) { return typeof v === 'number' ? v : Number(toBigInt(v)); }

// A DroneView as the state the policies take (snake_case wire fields, camelCase here).
function droneState(v) {
  const onEdge = v.kind === 1;
  return {
    drone: v.drone, onEdge, node: v.node, next: onEdge ? v.next : -1,
    progress: onEdge ? v.progress : 0, edgeSteps: onEdge ? v.edge_steps : 0,
    status: v.status, start: v.start, goal: v.goal, cost: v.cost, uncontrolled: !!v.uncontrolled,
  };
}

// RoomConfig from {name, map, num_drones, seed, vanish_at_goal, on_collision, max_steps, ...}
// (wire field names). An enum field takes its number, its name ('COLLISION_REMOVE_DRONES') or the
// config file's word ('remove_drones', 'drp', 'lifelong', 'bounceback', ...).
const CONFIG_WORDS = {
  on_collision: { end_episode: 0, remove_drones: 1 },
  rules: { skylane: 0, drp: 1 },
  drp_collision: { terminated: 0, bounceback: 1 },
  mode: { one_shot: 0, 'one-shot': 0, lifelong: 1 },
};
const RoomConfigType = root.lookupType('skylane.wire.RoomConfig');
function roomConfig(c) {
  const out = { ...c };
  for (const [field, value] of Object.entries(out)) {
    const f = RoomConfigType.fields[field];
    if (!f) throw new RangeError(`skylane_client.js roomConfig: RoomConfig has no field '${field}'`);
    if (typeof value !== 'string' || !f.resolve().resolvedType ||
        !(f.resolvedType instanceof protobuf.Enum)) continue;
    const number = f.resolvedType.values[value] ?? (CONFIG_WORDS[field] || {})[value];
    if (number === undefined) {
      throw new RangeError(`skylane_client.js roomConfig: ${field} '${value}' is not one of ` +
        [...Object.keys(f.resolvedType.values), ...Object.keys(CONFIG_WORDS[field] || {})].join(', '));
    }
    out[field] = number;
  }
  return out;
}

class Client extends EventEmitter {
  // options: name, role ('ROLE_DRONE' | 'ROLE_LEARNER' | 'ROLE_OBSERVER'), protocolMajor,
  // protocolMinor, replyTimeoutMs (a request's answer), maxFrameSize (accepted from the server).
  constructor(options = {}) {
    super();
    this.name = options.name || 'skylane-js';
    this.role = Role.values[options.role || 'ROLE_DRONE'];
    if (this.role === undefined) {
      throw new RangeError(`skylane_client.js Client: unknown role '${options.role}'`);
    }
    this.protocolMajor = options.protocolMajor ?? PROTOCOL_MAJOR;
    this.protocolMinor = options.protocolMinor ?? PROTOCOL_MINOR;
    this.replyTimeoutMs = options.replyTimeoutMs ?? 10000;
    this.decoder = new FrameDecoder(options.maxFrameSize || DEFAULT_MAX_FRAME_SIZE);
    this.queue = [];        // decoded envelopes not yet consumed
    this.waiter = null;     // {resolve, reject, timer} of the one pending wait for more
    this.failure = null;    // the SkylaneError that ended the connection
    this.outbox = [];       // action frames held until this step's observations are answered
    this.socket = null;
    this.welcome = null;
    this.room = null;       // {info, map, graph, paths} after createRoom/joinRoom
    this.drones = [];       // the drones this client controls
    this.warnings = [];     // non-fatal Errors received during the lockstep
    this.ended = false;     // the room closed or the server said goodbye
    this.closedReason = '';
  }

  // Connects and says Hello; resolves with the Welcome.
  async connect(host = '127.0.0.1', port = 7415) {
    const socket = await new Promise((resolve, reject) => {
      const s = net.connect({ host, port });
      const fail = (e) => reject(new SkylaneError('connection',
        `cannot connect to ${host}:${port}: ${e.message}`));
      s.once('error', fail);
      s.once('connect', () => { s.off('error', fail); resolve(s); });
    });
    this.peer = `${host}:${port}`;
    this.socket = socket;
    socket.setNoDelay(true);
    socket.on('data', (chunk) => this._onData(chunk));
    socket.on('error', (e) => this._fail(new SkylaneError('connection',
      `connection to ${this.peer} failed: ${e.message}`)));
    socket.on('close', () => this._fail(new SkylaneError('closed',
      `the server ${this.peer} closed the connection` +
      (this.closedReason ? ` (${this.closedReason})` : ''))));
    this.send({ hello: { protocol_major: this.protocolMajor, protocol_minor: this.protocolMinor,
                         client_name: this.name, role: this.role } });
    this.welcome = (await this._reply('welcome')).welcome;
    return this.welcome;
  }

  async listRooms() {
    this.send({ list_rooms: {} });
    return (await this._reply('room_list')).room_list.rooms;
  }

  // Creates a room (the creator joins it); resolves with the room (see _joined).
  async createRoom(config) {
    this.send({ create_room: { config: roomConfig(config) } });
    return this._joined((await this._reply('room_joined')).room_joined);
  }

  async joinRoom(name) {
    this.send({ join_room: { room: name } });
    return this._joined((await this._reply('room_joined')).room_joined);
  }

  async leaveRoom() {
    this.send({ leave_room: {} });
    await this._reply('room_left');
    this.room = null;
    this.drones = [];
  }

  // claim(3): three free drones; claim([0, 2]): those. Resolves with every drone controlled.
  async claim(what) {
    this.send({ claim_drones: Array.isArray(what) ? { drones: what } : { count: what } });
    this.drones = (await this._reply('claimed')).claimed.drones.slice();
    return this.drones;
  }

  async release(drones) {
    this.send({ release_drones: { drones } });
    this.drones = (await this._reply('claimed')).claimed.drones.slice();
    return this.drones;
  }

  // The next observation of one of this client's drones:
  //   {room, episode, step, drone, drones: [state], actionMask: [bool], uncontrolled: [id]}
  // Other messages are emitted on the way: 'episode_start', 'step_result', 'episode_end',
  // 'policy_update', 'policy_report', 'warning' (a non-fatal Error), 'room_closed', 'goodbye',
  // 'message' (any other envelope, e.g. from a newer protocol minor). Resolves with null when the
  // room closes or the server says goodbye; rejects with SkylaneError on a fatal Error, a broken
  // connection or no message within timeoutMs (default: wait for ever).
  async nextObservation(timeoutMs = 0) {
    while (!this.ended) {
      if (this.queue.length === 0) await this._more(timeoutMs);
      const env = this.queue.shift();
      if (env.body === 'observation') return this._observation(env.observation);
      this._dispatch(env);
    }
    return null;
  }

  // Answers an observation. Actions are held while more observations of this step are already
  // received, then sent in one write.
  act(obs, target) {
    const a = { episode: obs.raw.episode, step: obs.step, drone: obs.drone, target };
    this.outbox.push(encodeFrame(Envelope.encode({ body: 'action', action: a }).finish()));
    if (!this.queue.some((e) => e.body === 'observation')) this.flush();
  }

  flush() {
    if (this.outbox.length === 0 || !this.socket || this.socket.destroyed) return;
    this.socket.write(this.outbox.length === 1 ? this.outbox[0] : Buffer.concat(this.outbox));
    this.outbox = [];
  }

  // Any message; `message` is {hello: {...}} or {action: {...}}, etc.
  send(message) {
    if (!this.socket || this.socket.destroyed) {
      throw this.failure || new SkylaneError('closed', 'skylane_client.js: not connected');
    }
    const body = Object.keys(message)[0];
    const err = Envelope.verify(message);
    if (err) throw new SkylaneError('protocol', `skylane_client.js send ${body}: ${err}`);
    this.flush();
    this.socket.write(encodeFrame(Envelope.encode(Envelope.fromObject(message)).finish()));
  }

  // Says Goodbye and closes; resolves once the socket is closed.
  async goodbye(reason = 'js client done') {
    if (!this.socket || this.socket.destroyed) return;
    this.flush();
    const closed = new Promise((resolve) => this.socket.once('close', resolve));
    this.socket.end(encodeFrame(Envelope.encode(Envelope.fromObject(
      { goodbye: { reason } })).finish()));
    const timer = setTimeout(() => this.socket.destroy(), 2000);
    await closed;
    clearTimeout(timer);
  }

  close() { if (this.socket) this.socket.destroy(); }

  // ------------------------------------------------------------------ internals
  _joined(joined) {
    const graph = Graph.fromMapInfo(joined.map);
    this.room = { info: joined.room, config: joined.room.config, map: joined.map, graph,
                  paths: new ShortestPaths(graph) };
    return this.room;
  }

  _observation(o) {
    const drones = o.drones.map(droneState);
    if (!(o.drone >= 0 && o.drone < drones.length)) {
      throw new SkylaneError('protocol', `observation for drone ${o.drone} among ` +
                             `${drones.length} drones`);
    }
    // A drone nobody controls waits where it is: shown with its goal at the node it holds, so
    // policies plan around it as an obstacle (as the C++ client does).
    const uncontrolled = [];
    for (const d of drones) {
      if (!d.uncontrolled) continue;
      if (d.status === 0 && !d.onEdge) d.goal = d.node;
      uncontrolled.push(d.drone);
    }
    return { room: o.room, episode: toNumber(o.episode), step: o.step, drone: o.drone, drones,
             actionMask: o.action_mask, uncontrolled, raw: o };
  }

  _dispatch(env) {
    switch (env.body) {
      case 'error': {
        const e = env.error;
        const err = new SkylaneError('server', `${ErrorCode.valuesById[e.code] || e.code}: ` +
                                     e.message, { code: e.code, fatal: e.fatal });
        if (e.fatal) throw err;
        this.warnings.push(err);
        this.emit('warning', err);
        return;
      }
      case 'claimed':
        this.drones = env.claimed.drones.slice(); // after EVICTED: the drones still held
        this.emit('claimed', this.drones);
        return;
      case 'room_closed':
        this.ended = true;
        this.closedReason = `room ${env.room_closed.room} closed: ${env.room_closed.reason}`;
        this.emit('room_closed', env.room_closed);
        return;
      case 'goodbye':
        this.ended = true;
        this.closedReason = `goodbye: ${env.goodbye.reason}`;
        this.emit('goodbye', env.goodbye);
        return;
      case 'episode_start': case 'step_result': case 'episode_end': case 'policy_update':
      case 'policy_report':
        this.emit(env.body, env[env.body]);
        return;
      default:
        this.emit('message', env);
    }
  }

  // Waits for a `kind` message and takes it out of the queue, leaving the others in order;
  // rejects on an Error that answers the request (any fatal one, or one that is not a lockstep
  // warning) and on a Goodbye.
  async _reply(kind) {
    const deadline = Date.now() + this.replyTimeoutMs;
    const answers = (e) => e.body === kind || e.body === 'goodbye' ||
      (e.body === 'error' && (e.error.fatal || !ASYNC_ERRORS.has(e.error.code)));
    for (;;) {
      const i = this.queue.findIndex(answers);
      if (i < 0) {
        const left = deadline - Date.now();
        if (left <= 0) {
          throw new SkylaneError('timeout', `no ${kind} from ${this.peer} within ` +
                                 `${this.replyTimeoutMs} ms`);
        }
        await this._more(left);
        continue;
      }
      const env = this.queue.splice(i, 1)[0];
      if (env.body === kind) return env;
      if (env.body === 'goodbye') {
        this.ended = true;
        this.closedReason = `goodbye: ${env.goodbye.reason}`;
        throw new SkylaneError('closed', `the server said goodbye (${env.goodbye.reason}) ` +
                               `before ${kind}`);
      }
      throw new SkylaneError('server', `${ErrorCode.valuesById[env.error.code] ||
        env.error.code}: ${env.error.message} (waiting for ${kind})`,
      { code: env.error.code, fatal: env.error.fatal });
    }
  }

  // Resolves when more envelopes are queued; rejects when the connection failed (after every
  // envelope received before was consumed) or after timeoutMs (0 = never).
  _more(timeoutMs) {
    if (this.failure) return Promise.reject(this.failure);
    return new Promise((resolve, reject) => {
      const timer = timeoutMs > 0 ? setTimeout(() => {
        this.waiter = null;
        reject(new SkylaneError('timeout', `no message from ${this.peer} within ${timeoutMs} ms`));
      }, timeoutMs) : null;
      this.waiter = { resolve, reject, timer };
    });
  }

  _onData(chunk) {
    this.decoder.push(chunk);
    try {
      for (let frame = this.decoder.next(); frame !== null; frame = this.decoder.next()) {
        let env;
        try {
          env = Envelope.decode(frame);
        } catch (e) {
          throw new SkylaneError('protocol', `the server sent an invalid Envelope of ` +
                                 `${frame.length} bytes: ${e.message}`);
        }
        this.queue.push(env);
      }
    } catch (e) {
      this._fail(e instanceof SkylaneError ? e : new SkylaneError('protocol', e.message));
      this.socket.destroy();
      return;
    }
    if (this.waiter && this.queue.length > 0) {
      const { resolve, timer } = this.waiter;
      this.waiter = null;
      if (timer) clearTimeout(timer);
      resolve();
    }
  }

  _fail(err) {
    if (!this.failure) this.failure = err;
    if (this.waiter) {
      const { reject, timer } = this.waiter;
      this.waiter = null;
      if (timer) clearTimeout(timer);
      reject(this.failure);
    }
  }
}

module.exports = { Client, SkylaneError, PROTOCOL_MAJOR, PROTOCOL_MINOR, Envelope, ErrorCode,
                   root, toBigInt, toNumber, droneState, roomConfig };
