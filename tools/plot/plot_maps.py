#!/usr/bin/python3
# Draws skylane map files (nodes, edges labelled with their step counts) into one PNG.
# Needs Debian's python3-matplotlib: run with /usr/bin/python3, not the python3 first on PATH.
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path) as f:
        doc = json.load(f)
    ids = {str(n["id"]): i for i, n in enumerate(doc["nodes"])}
    xy = [(n.get("x", 0.0), n.get("y", 0.0)) for n in doc["nodes"]]
    sl = doc.get("step_length", 1.0)
    edges = []
    for e in doc["edges"]:
        u, v = ids[str(e["u"])], ids[str(e["v"])]
        w = e.get("cost", math.dist(xy[u], xy[v]))
        edges.append((u, v, max(1, math.ceil(w / sl - 1e-9))))
    return doc.get("name", os.path.basename(path)), xy, edges


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("maps", nargs="+", help="map files")
    ap.add_argument("-o", "--output", required=True, help="PNG file to write")
    args = ap.parse_args()
    n = len(args.maps)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 4.2 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, path in zip(axes.flat, args.maps):
        name, xy, edges = load(path)
        for u, v, k in edges:
            (x1, y1), (x2, y2) = xy[u], xy[v]
            ax.plot([x1, x2], [y1, y2], color="#8aa", lw=1.2, zorder=1)
            ax.text((x1 + x2) / 2, (y1 + y2) / 2, str(k), fontsize=6, color="#a55",
                    ha="center", va="center", zorder=3)
        ax.scatter([p[0] for p in xy], [p[1] for p in xy], s=70, color="#246", zorder=2)
        for i, (x, y) in enumerate(xy):
            ax.text(x, y, str(i), fontsize=6, color="white", ha="center", va="center", zorder=4)
        ax.set_title(f"{name}: {len(xy)} nodes, {len(edges)} edges\n(red: steps per edge)", fontsize=9)
        ax.set_aspect("equal")
        ax.invert_yaxis()
    fig.tight_layout()
    fig.savefig(args.output, dpi=110)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    sys.exit(main())
