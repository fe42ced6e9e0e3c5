#!/usr/bin/env python3
"""Writes the seed corpora of fuzz/corpus/ (run from anywhere with Debian's python3; the wire
seeds need build/python/skylane_pb2.py, i.e. a configured build). Seeds are committed; this
script only documents how they were made and re-makes them."""
import json
import os
import shutil
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
CORPUS = os.path.join(HERE, "corpus")


def put(target, name, data):
    os.makedirs(os.path.join(CORPUS, target), exist_ok=True)
    with open(os.path.join(CORPUS, target, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


def fnv1a(data, basis=14695981039346656037):
    h = basis
    for b in data:
        h ^= b
        h = (h * 1099511628211) & 0xFFFFFFFFFFFFFFFF
    return h


def two_node_map(cost, step_length=1):
    return json.dumps({"step_length": step_length, "nodes": [{"id": 0}, {"id": 1}],
                       "edges": [{"u": 0, "v": 1, "cost": cost}]})


def maps():
    shutil.copy(os.path.join(ROOT, "maps", "near-grid9.json"),
                os.path.join(CORPUS, "map_json", "near-grid9.json"))
    put("map_json", "small.json", two_node_map(10, 5))
    put("map_json", "string-ids.json",
        '{"nodes":[{"id":"a","x":0,"y":0},{"id":"b","x":3,"y":4}],"edges":[{"u":"b","v":"a"}]}')
    put("map_json", "cost-1e300.json", two_node_map("1e300").replace('"1e300"', "1e300"))
    put("map_json", "cost-5e8.json", two_node_map(5e8))
    put("map_json", "cost-4.67e9.json", two_node_map(4.67e9))
    put("map_json", "id-0.9.json", '{"nodes":[{"id":0.9},{"id":1}],"edges":[]}')
    put("map_json", "name-5.json", '{"name":5,"nodes":[{"id":0}],"edges":[]}')
    put("map_json", "nested-metadata.json",
        '{"nodes":[{"id":0}],"edges":[],"metadata":' + "[" * 100000 + "}")
    put("map_json", "nested-id.json", '{"nodes":[{"id":' + "[" * 100000 + '}],"edges":[]}')
    tiny = os.path.join(ROOT, "tests", "data", "drp_tiny")
    nodes = open(os.path.join(tiny, "node.csv")).read()
    edges = open(os.path.join(tiny, "edge.csv")).read()
    put("map_drp", "tiny.csv", nodes + "\0" + edges)
    put("map_drp", "edge-6.9e67.csv", nodes + "\0from,to\n0,6.9e67\n")
    put("map_drp", "edge-0.9.csv", nodes + "\0from,to\n0,0.9\n")
    put("map_drp", "far-node.csv", "ID,x,y,z,s\n0,0,0,0,0\n1,3e300,0,0,0\n\0from,to\n0,1\n")


def scenarios():
    put("scenario", "near-grid9.json", json.dumps(
        {"map": "near-grid9", "episodes": [{"starts": [0, 8], "goals": [8, 0]},
                                           {"starts": [0, 2, 6], "goals": [8, 6, 2]}]}))
    put("scenario", "id-6.9e67.json", '{"map":"m","episodes":[{"starts":[6.9e67],"goals":[1]}]}')
    put("scenario", "id-0.9.json", '{"map":"m","episodes":[{"starts":[0.9],"goals":[1]}]}')
    put("scenario", "map-7.json", '{"map":7,"episodes":[]}')
    put("scenario", "nested.json", '{"episodes":[],"x":' + "[" * 100000)


def weights_file(sizes, version=2, meta=b'{"encoder":"tau-v1"}', basis=14695981039346656037):
    body = b"SKYDQN01" + struct.pack("<I", version) + struct.pack("<Q", len(meta)) + meta
    body += struct.pack("<I", len(sizes)) + b"".join(struct.pack("<i", s) for s in sizes)
    k = 0
    for i in range(1, len(sizes)):
        for _ in range(sizes[i] * sizes[i - 1] + sizes[i]):
            body += struct.pack("<f", 0.01 * (k % 7) - 0.03)
            k += 1
    return body + struct.pack("<Q", fnv1a(body, basis))


def weights():
    put("weights", "small.weights", weights_file([4, 3, 2]))
    put("weights", "version1.weights",
        weights_file([4, 3, 2], version=1, basis=1469598103934665603))
    header = b"SKYDQN01" + struct.pack("<IQ", 2, 0) + struct.pack("<Iii", 2, 40000, 25000)
    put("weights", "billion-entries.weights", header)
    header = b"SKYDQN01" + struct.pack("<IQ", 2, 0) + struct.pack("<Iii", 2, 16384, 16384)
    put("weights", "truncated-2e28.weights", header)
    flipped = bytearray(weights_file([4, 3, 2]))
    flipped[60] ^= 0x10
    put("weights", "one-bit-flipped.weights", bytes(flipped))


def sparse(pairs):
    return struct.pack("<I", len(pairs)) + b"".join(struct.pack("<I", i) for i, _ in pairs) + \
        b"".join(struct.pack("<f", v) for _, v in pairs)


def replay():
    out = struct.pack("<IIQQQ", 0x50455253, 1, 4, 2, 2)
    for a in range(2):
        out += sparse([(a, 1.0), (5, 0.5)]) + struct.pack("<iff", a, -1.0, 0.9)
        out += sparse([(a + 1, 1.0)]) + struct.pack("<I", 2) + struct.pack("<ii", 0, 1)
    put("replay", "two.replay", out)
    put("replay", "huge.replay", struct.pack("<IIQQQ", 0x50455253, 1, 1 << 28, 1 << 28, 0))


def wire():
    sys.path.insert(0, os.path.join(ROOT, "build", "python"))
    import skylane_pb2 as pb  # noqa: E402

    def frame(env):
        payload = env.SerializeToString()
        return struct.pack(">I", len(payload)) + payload

    def joined(cost, steps):
        env = pb.Envelope()
        m = env.room_joined.map
        m.name, m.step_length = "fuzz", 1.0
        for i in range(2):
            n = m.nodes.add()
            n.id, n.name = i, str(i)
        e = m.edges.add()
        e.u, e.v, e.cost, e.steps = 0, 1, cost, steps
        return env

    hello = pb.Envelope()
    hello.hello.client_name = "fuzz"
    step = pb.Envelope()
    step.step_result.step = 3
    step.step_result.rewards.extend([-1.0, -1.0])
    put("wire_messages", "hello.bin", b"\x03" + frame(hello) + frame(step))
    put("wire_messages", "room-joined.bin", b"\x00" + frame(joined(10.0, 10)))
    put("wire_messages", "room-joined-huge-cost.bin", b"\x05" + frame(joined(1e300, 1)))
    put("wire_messages", "room-joined-2e9.bin", b"\x07" + frame(joined(2e9, 2000000000)))
    put("wire_messages", "oversized.bin", b"\x01" + struct.pack(">I", 1 << 30) + b"x" * 8)


def server_configs():
    shutil.copy(os.path.join(ROOT, "docker", "demo-rooms.json"),
                os.path.join(CORPUS, "server_config", "demo-rooms.json"))
    put("server_config", "limits.json", '{"port":0,"limits":{"max_rooms":2}}')
    put("server_config", "nested.json", '{"rooms":' + "[" * 100000)
    # Closed: once parsed whole, then dumped recursively into the error text (stack overflow).
    put("server_config", "port-70000.json", '{"port":70000}')
    put("server_config", "num-drones-0.5.json", '{"rooms":[{"name":"a","num_drones":0.5}]}')
    put("server_config", "max-connections-1.json", '{"limits":{"max_connections":-1}}')
    put("server_config", "nested-closed.json", '{"name":' + "[" * 100000 + "]" * 100000 + "}")


def http_requests():
    """Requests to the viewer endpoint (fuzz/targets/http_request.cpp serves room "a" and one
    replay, small.jsonl); after a WebSocket upgrade, the rest are viewer messages split at NUL."""
    def get(target, extra=""):
        return "GET " + target + " HTTP/1.1\r\nHost: x\r\n" + extra + "\r\n"

    def ws(room, messages=()):
        upgrade = ("Upgrade: websocket\r\nConnection: Upgrade\r\n"
                   "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n")
        return get("/ws?room=" + room, upgrade) + "\0".join(messages)

    put("http_request", "index", get("/"))
    put("http_request", "viewer-js", get("/viewer.js"))
    put("http_request", "rooms", get("/rooms"))
    put("http_request", "replays", get("/replays"))
    put("http_request", "replay", get("/replay?path=small.jsonl"))
    put("http_request", "replay-traversal", get("/replay?path=..%2F..%2Fetc%2Fpasswd"))
    put("http_request", "replay-ff", get("/replay?path=%ff"))
    put("http_request", "head-rooms", "HEAD /rooms HTTP/1.1\r\nHost: x\r\n\r\n")
    put("http_request", "post-body",
        "POST /rooms HTTP/1.1\r\nHost: x\r\nContent-Length: 4\r\n\r\nabcd")
    put("http_request", "ws-a", ws("a", ['{"hello":1}']))
    put("http_request", "ws-record", ws("a", ['{"record":1}', '{"record":1}', '{"record":0}',
                                              '{"record":101}', '{"record":"x"}']))
    put("http_request", "ws-ff", ws("%ff"))
    put("http_request", "ws-c328", ws("%c3%28"))
    put("http_request", "ws-eda080", ws("%ed%a0%80"))
    put("http_request", "ws-missing", ws("nope", ['{"record":1}']))
    put("http_request", "ws-bad-utf8-message", ws("a").encode() + b'{"record":"\xff"}\0\xff')


if __name__ == "__main__":
    for t in ["map_json", "map_drp", "scenario", "weights", "replay", "wire_messages",
              "server_config", "http_request"]:
        os.makedirs(os.path.join(CORPUS, t), exist_ok=True)
    maps()
    scenarios()
    weights()
    replay()
    server_configs()
    http_requests()
    wire()
