'use strict';
// Length-prefixed framing of docs/PROTOCOL.md §1: a 4-byte big-endian unsigned length, then that
// many bytes (one serialized Envelope). Pure, no I/O, like proto/frame_codec.h.

const FRAME_HEADER_SIZE = 4;
const DEFAULT_MAX_FRAME_SIZE = 64 * 1024 * 1024; // what this client accepts (C++ client: 64 MiB)

// header + payload as one Buffer.
function encodeFrame(payload) {
  if (payload.length > 0xffffffff) {
    throw new RangeError(`frame_codec.js encodeFrame: payload of ${payload.length} bytes does ` +
                         'not fit the 32-bit length');
  }
  const frame = Buffer.allocUnsafe(FRAME_HEADER_SIZE + payload.length);
  frame.writeUInt32BE(payload.length, 0);
  frame.set(payload, FRAME_HEADER_SIZE);
  return frame;
}

// Incremental decoder: push() any chunks of the stream, next() pops whole frames (a Buffer), or
// null when more bytes are needed. Once a header announces more than maxFrameSize bytes the
// decoder is failed for good (the stream cannot be resynchronised): next() throws.
class FrameDecoder {
  constructor(maxFrameSize = DEFAULT_MAX_FRAME_SIZE) {
    this.maxFrameSize = maxFrameSize;
    this.buffer = Buffer.alloc(0); // consolidated bytes, from this.pos on
    this.pos = 0;
    this.chunks = [];              // received after the buffer
    this.total = 0;                // bytes not yet returned
    this.badLength = 0;
  }

  push(chunk) {
    if (chunk.length === 0) return;
    this.chunks.push(chunk);
    this.total += chunk.length;
  }

  get failed() { return this.badLength > 0; }

  // Bytes received and not yet returned as frames.
  buffered() { return this.total; }

  next() {
    if (this.failed) throw this._oversized();
    if (this.total < FRAME_HEADER_SIZE) return null;
    if (this.buffer.length - this.pos < FRAME_HEADER_SIZE) this._consolidate();
    const n = this.buffer.readUInt32BE(this.pos);
    if (n > this.maxFrameSize) {
      this.badLength = n;
      throw this._oversized();
    }
    if (this.total < FRAME_HEADER_SIZE + n) return null; // a frame is copied once, when whole
    if (this.buffer.length - this.pos < FRAME_HEADER_SIZE + n) this._consolidate();
    const start = this.pos + FRAME_HEADER_SIZE;
    this.pos = start + n;
    this.total -= FRAME_HEADER_SIZE + n;
    return this.buffer.subarray(start, this.pos);
  }

  _consolidate() {
    const rest = this.buffer.subarray(this.pos);
    this.buffer = rest.length === 0 && this.chunks.length === 1
      ? this.chunks[0] : Buffer.concat([rest, ...this.chunks]);
    this.chunks = [];
    this.pos = 0;
  }

  _oversized() {
    return new RangeError(`frame_codec.js FrameDecoder: a frame announces ${this.badLength} ` +
                          `bytes, above the limit of ${this.maxFrameSize}`);
  }
}

module.exports = { FRAME_HEADER_SIZE, DEFAULT_MAX_FRAME_SIZE, encodeFrame, FrameDecoder };
