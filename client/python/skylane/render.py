"""A small rasteriser: the map's edges and nodes, each drone's goal (a hollow square) and the
drone itself (a filled disc in its colour, on its edge while it flies), as an RGB uint8 array."""

import numpy as np

_COLOURS = np.array([[230, 25, 75], [60, 180, 75], [0, 130, 200], [245, 130, 48],
                     [145, 30, 180], [70, 240, 240], [240, 50, 230], [128, 128, 0],
                     [0, 128, 128], [170, 110, 40]], dtype=np.uint8)
_BACKGROUND = 255
_EDGE = np.array([170, 170, 170], dtype=np.uint8)
_NODE = np.array([90, 90, 90], dtype=np.uint8)


def _pixels(map_, size, margin):
    xy = map_.node_xy
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = np.maximum(hi - lo, 1e-9)
    scale = (size - 2 * margin) / span.max()
    px = margin + (xy - lo) * scale
    px[:, 1] = size - 1 - px[:, 1]  # y grows upwards on the map, downwards in the picture
    return px


def _disc(img, cx, cy, r, colour, hollow=False):
    h, w = img.shape[:2]
    y0, y1 = max(0, int(cy - r)), min(h, int(cy + r) + 1)
    x0, x1 = max(0, int(cx - r)), min(w, int(cx + r) + 1)
    if y0 >= y1 or x0 >= x1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    if hollow:  # a square outline
        inside = (np.abs(xx - cx) <= r) & (np.abs(yy - cy) <= r)
        inner = (np.abs(xx - cx) <= r - 2) & (np.abs(yy - cy) <= r - 2)
        img[y0:y1, x0:x1][inside & ~inner] = colour
    else:
        img[y0:y1, x0:x1][(xx - cx) ** 2 + (yy - cy) ** 2 <= r * r] = colour


def render_rgb(map_, states, size=480):
    """map_: a skylane Map; states: [drones, 7] (node, next, progress, edge_steps, goal, status, start)
    as ParallelEnv.state() returns. Arrived and crashed drones are not drawn."""
    margin = max(8, size // 24)
    img = np.full((size, size, 3), _BACKGROUND, dtype=np.uint8)
    px = _pixels(map_, size, margin)
    for u, v, _ in map_.edges:
        n = int(np.hypot(*(px[v] - px[u]))) + 2
        t = np.linspace(0.0, 1.0, n)[:, None]
        pts = np.rint(px[u] + t * (px[v] - px[u])).astype(int)
        ok = (pts[:, 0] >= 0) & (pts[:, 0] < size) & (pts[:, 1] >= 0) & (pts[:, 1] < size)
        img[pts[ok, 1], pts[ok, 0]] = _EDGE
    r_node = max(2, size // 160)
    for x, y in px:
        _disc(img, x, y, r_node, _NODE)
    r_drone = max(4, size // 60)
    states = np.asarray(states)
    for d, (node, nxt, progress, steps, goal, status) in enumerate(states[:, :6]):
        colour = _COLOURS[d % len(_COLOURS)]
        if status != 0:
            continue
        gx, gy = px[goal]
        _disc(img, gx, gy, r_drone + 1, colour, hollow=True)
        x, y = px[node]
        if nxt >= 0 and steps > 0:
            f = progress / steps
            x, y = px[node] + f * (px[nxt] - px[node])
        _disc(img, x, y, r_drone, colour)
    return img
