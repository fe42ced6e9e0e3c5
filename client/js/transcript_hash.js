'use strict';
// EpisodeEnd.transcript_hash recomputed from StepResults (docs/PROTOCOL.md "Transcript hash";
// proto/wire.h TranscriptHash): FNV-1a 64 over, per step, step, the number of world events, per
// world event type, drone, other, node, node2, then collisions, terminated, truncated, each as
// the 8 little-endian bytes of a signed 64-bit integer. Server events (timeouts, uncontrolled)
// are not hashed.

const FNV_OFFSET = 14695981039346656037n;
const FNV_PRIME = 1099511628211n;
const MASK64 = (1n << 64n) - 1n;
const WORLD_EVENT_TYPES = new Set([0, 1, 2, 3]); // arrived, vertex, edge collision, invalid action

class TranscriptHash {
  constructor() { this.value = FNV_OFFSET; }

  mix(v) {
    let u = BigInt.asUintN(64, BigInt(v));
    let h = this.value;
    for (let i = 0; i < 8; ++i) {
      h ^= u & 0xffn;
      h = (h * FNV_PRIME) & MASK64;
      u >>= 8n;
    }
    this.value = h;
  }

  // One step: {step, events: [{type, drone, other, node, node2}], collisions, terminated,
  // truncated} (a decoded StepResult works as it is).
  add(result) {
    const events = (result.events || []).filter((e) => WORLD_EVENT_TYPES.has(e.type | 0));
    this.mix(result.step | 0);
    this.mix(events.length);
    for (const e of events) {
      this.mix(e.type | 0);
      this.mix(e.drone | 0);
      this.mix(e.other | 0);
      this.mix(e.node | 0);
      this.mix(e.node2 | 0);
    }
    this.mix(result.collisions | 0);
    this.mix(result.terminated ? 1 : 0);
    this.mix(result.truncated ? 1 : 0);
  }
}

module.exports = { TranscriptHash, WORLD_EVENT_TYPES };
