#!/usr/bin/env python3
"""The library layers of skylane, read from the build files: check them, or draw them.

  layers.py check ROOT        every #include "common/<lib>/..." / "proto/..." / "server/..." /
                              "client/..." in a library's folder names the library itself or one
                              it links (directly or through its dependencies); nothing in common/
                              includes proto/, server/ or client/; common/core includes only core
  layers.py svg ROOT OUT.svg  draws the libraries on floors (a library above all it links) with
                              an arrow per link that no other path of links implies (the
                              transitive reduction), as docs/layers.svg
Standard library only. The dependencies come from `skylane_library(NAME ... DEPS ...)` in
common/*/CMakeLists.txt and `target_link_libraries` of proto/, server/ and client/.
"""
import re
import sys
from pathlib import Path

FOLDERS = {  # library -> source folder
    "core": "common/core", "maps": "common/maps", "drp": "common/drp", "lifelong": "common/lifelong", "paths": "common/paths",
    "policy": "common/policy", "features": "common/features", "solver": "common/solver",
    "learn": "common/learn",
    "train": "common/train", "replay": "common/replay", "env": "common/env", "proto": "proto", "server": "server", "client": "client",
}
TARGET = {"skylane_" + k: k for k in FOLDERS}
TARGET["skylane_server_lib"] = "server"
WHAT = {
    "core": "types, graph, task, World facade, RuleSet, skylane rules",
    "maps": "map files, DRP import, generator, scenarios",
    "drp": "DRP episode and rules, DRP maps and solvers, MakeWorld",
    "lifelong": "orders, assignment, the lifelong mode of skylane's rules",
    "paths": "shortest paths, path checker",
    "policy": "Policy, search module, rollout, episode runner, registry",
    "features": "the encoder tau as a sparse vector (no network)",
    "solver": "CBS parts, joint A*, best response, cost ratio",
    "learn": "MLP, kernels, Adam, replay, DQN, frozen policy, weights",
    "train": "environments, MARL-SA trainer, presets, curves",
    "replay": "replay files: writer, bounded reader, check, SVG",
    "env": "N worlds on a thread pool for Python's VectorEnv",
    "proto": "skylane.proto, wire conversions, frame codec",
    "server": "sessions, dispatcher, rooms, lockstep (Asio)",
    "client": "C++ client library, skylane-drone",
}


def read_deps(root: Path):
    deps = {}
    for lib, folder in FOLDERS.items():
        text = (root / folder / "CMakeLists.txt").read_text()
        found = set()
        # Every target of the folder (its library and its executables) counts as the folder.
        for call in re.findall(r"(?:skylane_library|target_link_libraries)\s*\(([^)]*)\)", text,
                               re.S):
            found |= {TARGET[w] for w in call.split()[1:] if w in TARGET and TARGET[w] != lib}
        deps[lib] = found
    return deps


def closure(deps):
    out = {}

    def visit(lib):
        if lib not in out:
            out[lib] = set()
            for d in deps[lib]:
                out[lib] |= {d} | visit(d)
        return out[lib]

    for lib in deps:
        visit(lib)
    return out


INCLUDE = re.compile(r'^\s*#\s*include\s*"((?:common/[a-z_]+|proto|server|client)/[^"]+)"', re.M)


def owner_of(path: str):
    for lib, folder in FOLDERS.items():
        if path.startswith(folder + "/"):
            return lib
    return None


def check(root: Path) -> int:
    deps = read_deps(root)
    reach = closure(deps)
    problems = []
    for lib, folder in FOLDERS.items():
        for f in sorted((root / folder).rglob("*")):
            if f.suffix not in (".h", ".cpp") or "python" in f.parts:
                continue
            for inc in INCLUDE.findall(f.read_text(errors="replace")):
                other = owner_of(inc)
                rel = f.relative_to(root)
                if other is None or other == lib:
                    continue
                if folder.startswith("common/") and other in ("proto", "server", "client"):
                    problems.append(f"{rel}: common/ must not include {inc}")
                elif lib == "core":
                    problems.append(f"{rel}: common/core includes only the standard library and "
                                    f"itself, not {inc}")
                elif other not in reach[lib]:
                    problems.append(f"{rel}: includes {inc}, but skylane_{lib} does not link "
                                    f"skylane_{other}")
    for p in problems:
        print(p)
    print(f"layers: {len(FOLDERS)} libraries, "
          f"{sum(len(d) for d in deps.values())} direct links, {len(problems)} problem(s)")
    return 1 if problems else 0


def floors(deps):
    level = {}

    def lv(lib):
        if lib not in level:
            level[lib] = 1 + max((lv(d) for d in deps[lib]), default=0)
        return level[lib]

    for lib in deps:
        lv(lib)
    return level


def svg(root: Path, out: Path) -> int:
    deps = read_deps(root)
    level = floors(deps)
    top = max(level.values())
    rows = {f: sorted([l for l in deps if level[l] == f], key=list(FOLDERS).index)
            for f in range(1, top + 1)}
    bw, bh, gx, gy, pad = 300, 54, 30, 46, 20
    width = pad * 2 + max(len(r) for r in rows.values()) * (bw + gx) - gx
    height = pad * 2 + 30 + top * (bh + gy) - gy + 24
    pos = {}
    for f, libs in rows.items():
        row_w = len(libs) * (bw + gx) - gx
        x0 = (width - row_w) / 2
        y = pad + 30 + (top - f) * (bh + gy)
        for i, lib in enumerate(libs):
            pos[lib] = (x0 + i * (bw + gx), y)
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
             f'viewBox="0 0 {width:.0f} {height:.0f}" font-family="DejaVu Sans, Arial, sans-serif">',
             '<defs><marker id="h" markerWidth="8" markerHeight="8" refX="7" refY="3" '
             'orient="auto"><path d="M0,0 L7,3 L0,6 z" fill="#567"/></marker></defs>',
             f'<rect width="{width:.0f}" height="{height:.0f}" fill="#fbfcfd"/>',
             f'<text x="{pad}" y="{pad + 12}" font-size="14" font-weight="bold">skylane\'s '
             'libraries: an arrow = links (and may include); a library stands above all it '
             'links</text>']
    reach = closure(deps)
    for lib in deps:  # arrows first, boxes over them
        x, y = pos[lib]
        implied = set().union(*(reach[d] for d in deps[lib])) if deps[lib] else set()
        for d in sorted(deps[lib] - implied):
            dx, dy = pos[d]
            parts.append(f'<line x1="{x + bw / 2:.0f}" y1="{y + bh:.0f}" x2="{dx + bw / 2:.0f}" '
                         f'y2="{dy:.0f}" stroke="#567" stroke-width="1.2" '
                         'marker-end="url(#h)" opacity="0.75"/>')
    for lib, (x, y) in pos.items():
        common = FOLDERS[lib].startswith("common/")
        fill, stroke = ("#eaf1f8", "#369") if common else ("#f4efe6", "#a73")
        parts.append(f'<rect x="{x:.0f}" y="{y:.0f}" width="{bw}" height="{bh}" rx="6" '
                     f'fill="{fill}" stroke="{stroke}"/>')
        parts.append(f'<text x="{x + 10:.0f}" y="{y + 21:.0f}" font-size="13" '
                     f'font-weight="bold">{FOLDERS[lib]}/</text>')
        parts.append(f'<text x="{x + 10:.0f}" y="{y + 40:.0f}" font-size="10">{WHAT[lib]}</text>')
    parts.append(f'<text x="{pad}" y="{height - pad / 2:.0f}" font-size="10" fill="#555">blue: '
                 'the pure core (common/, no sockets, one library per concept); brown: the '
                 'contract and the adapters. Drawn by tools/layers/layers.py from the CMake files.'
                 '</text>')
    parts.append("</svg>\n")
    out.write_text("\n".join(parts))
    return 0


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "check":
        sys.exit(check(Path(sys.argv[2])))
    if len(sys.argv) >= 4 and sys.argv[1] == "svg":
        sys.exit(svg(Path(sys.argv[2]), Path(sys.argv[3])))
    print(__doc__)
    sys.exit(2)
