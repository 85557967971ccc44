#!/usr/bin/env python3
"""The module layering of docs/ARCHITECTURE.md, checked against the build itself.

Reads the target graph CMake writes with --graphviz (every target, every library it links,
PUBLIC, PRIVATE and INTERFACE alike) and the `#include "vagus/..."` lines of every module's
sources, then fails when
  - a module links something its layer forbids (the realizer GL, EGL or sockets, the renderer
    the BML realizer, HTTP the renderer...), directly or through another library, or
  - a source file includes a Vagus header of a module it does not link.

  check_layers.py SOURCE_DIR GRAPH.dot             check; exit 1 and name each broken rule
  check_layers.py SOURCE_DIR GRAPH.dot --graph     print the module graph (docs/ARCHITECTURE.md)
"""
import os
import re
import sys
from collections import defaultdict

# Libraries of a kind, as the graph names them.
GL = {"OpenGL::OpenGL", "OpenGL::GL", "OpenGL::EGL", "OpenGL::GLX", "glfw"}
SOCKETS = {"Boost::headers", "PkgConfig::LIBLO"}  # Boost.Asio and Beast (header only), liblo (OSC)
CODECS = {"PNG::PNG", "PkgConfig::TURBOJPEG"}

# What each module must never reach (its own links and everything they link).
FORBIDDEN = {
    "vagus_core": None,  # None: links nothing at all
    "vagus_cli": {"vagus_core", "vagus_realizer", "vagus_renderer", "vagus_server"} | GL | SOCKETS,
    "vagus_image": {"vagus_realizer", "vagus_renderer", "vagus_media", "vagus_server", "vagus_http"}
    | GL | SOCKETS,
    "vagus_realizer": {"vagus_renderer", "vagus_image", "vagus_media", "vagus_server", "vagus_http",
                       "vagus_cli"} | GL | SOCKETS | CODECS,
    "vagus_renderer": {"vagus_realizer", "vagus_media", "vagus_server", "vagus_http",
                       "pugixml::pugixml", "PkgConfig::ESPEAK"} | SOCKETS,
    "vagus_media": {"vagus_renderer", "vagus_server", "vagus_http"} | GL | SOCKETS,
    "vagus_server": {"vagus_renderer", "vagus_image", "vagus_media", "vagus_http"} | GL,
    "vagus_http": {"vagus_realizer", "vagus_renderer", "vagus_media", "vagus_server"} | GL,
    # The face outputs map states through the renderer's channel layer, and draw nothing.
    "vagus_outputs": {"vagus_http", "vagus_media", "vagus_server_render"},
    # BML over a broker: a client of the daemon, drawing nothing.
    "vagus_stomp": {"vagus_http", "vagus_media", "vagus_renderer", "vagus_server_render"} | GL,
}

# Where each module's headers and sources live (relative to the source tree), most specific
# first. Headers are owned by the module whose folder holds them.
MODULES = [
    ("core", "vagus_core"),
    ("cli", "vagus_cli"),
    ("image", "vagus_image"),
    ("realizer", "vagus_realizer"),
    ("renderer", "vagus_renderer"),
    ("media", "vagus_media"),
    ("server/render", "vagus_server_render"),
    ("server/outputs", "vagus_outputs"),
    ("server/stomp", "vagus_stomp"),
    ("server/asio", "vagus_asio"),
    ("server/http", "vagus_http"),
    ("server/main.cpp", "vagusd"),
    ("server", "vagus_server"),
    ("tools/vagus_render/grid", "vagus_grid"),
    ("tools/vagus_render", "vagus_render"),
    ("clients/cpp", "vagus-send"),
]


def read_graph(path):
    """{target: set of direct link dependencies}, from CMake's --graphviz output."""
    names, edges = {}, defaultdict(set)
    node = re.compile(r'^\s*"(node\d+)"\s*\[\s*label\s*=\s*"([^"]+)"')
    edge = re.compile(r'^\s*"(node\d+)"\s*->\s*"(node\d+)"')
    with open(path, encoding="utf-8") as f:
        lines = f.readlines()
    for line in lines:
        m = node.match(line)
        if m:
            names[m.group(1)] = m.group(2)
    for line in lines:
        m = edge.match(line)
        if m and m.group(1) in names and m.group(2) in names:
            edges[names[m.group(1)]].add(names[m.group(2)])
    for n in names.values():
        edges.setdefault(n, set())
    return edges


def closure(edges, start):
    seen, todo = set(), list(edges.get(start, ()))
    while todo:
        n = todo.pop()
        if n in seen:
            continue
        seen.add(n)
        todo.extend(edges.get(n, ()))
    return seen


def owner(relpath):
    for prefix, target in MODULES:
        if relpath == prefix or relpath.startswith(prefix + "/") or relpath.startswith(prefix + "."):
            return target
    return None


def vagus_headers(src):
    """{"vagus/x.h": owning target} for every header under an include folder."""
    headers = {}
    for prefix, target in MODULES:
        base = os.path.join(src, prefix)
        if not os.path.isdir(base):
            continue
        for root, _, files in os.walk(base):
            for f in files:
                if not f.endswith(".h"):
                    continue
                full = os.path.join(root, f)
                rel = os.path.relpath(full, src)
                m = re.search(r"(?:^|/)include/(vagus/.+)$", rel)
                if m and owner(rel) == target:
                    headers.setdefault(m.group(1), target)
    return headers


def check(src, edges):
    problems = []
    for target, banned in FORBIDDEN.items():
        if target not in edges:
            problems.append(f"{target}: not in the build graph")
            continue
        reach = closure(edges, target)
        if banned is None:
            if reach:
                problems.append(f"{target} must link nothing, links {', '.join(sorted(reach))}")
            continue
        for bad in sorted(reach & banned):
            direct = "directly" if bad in edges[target] else "through " + ", ".join(
                sorted(d for d in edges[target] if bad in closure(edges, d) or d == bad))
            problems.append(f"{target} reaches {bad} ({direct}): forbidden by its layer")
    headers = vagus_headers(src)
    include = re.compile(r'^\s*#\s*include\s+"(vagus/[^"]+)"')
    for prefix, target in MODULES:
        base = os.path.join(src, prefix)
        paths = [base] if os.path.isfile(base) else []
        if os.path.isdir(base):
            paths = [os.path.join(r, f) for r, _, fs in os.walk(base) for f in fs
                     if f.endswith((".cpp", ".h"))]
        for path in sorted(paths):
            rel = os.path.relpath(path, src)
            if owner(rel) != target:
                continue
            allowed = {target} | closure(edges, target)
            with open(path, encoding="utf-8", errors="replace") as f:
                for number, line in enumerate(f, 1):
                    m = include.match(line)
                    if not m or m.group(1) not in headers:
                        continue
                    home = headers[m.group(1)]
                    if home not in allowed:
                        problems.append(f"{rel}:{number}: includes {m.group(1)} of {home}, "
                                        f"which {target} does not link")
    return problems


def print_graph(edges):
    ours = [t for _, t in MODULES]
    seen = []
    for t in ours:
        if t in edges and t not in seen:
            seen.append(t)
    for t in seen:
        deps = sorted(d for d in edges[t] if d in seen)
        print(f"{t:22} -> {', '.join(deps) if deps else '(nothing)'}")


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 2
    src, graph = argv[1], argv[2]
    edges = read_graph(graph)
    if "--graph" in argv[3:]:
        print_graph(edges)
        return 0
    problems = check(src, edges)
    for p in problems:
        print("layering: " + p)
    if not problems:
        print(f"layering: {len(FORBIDDEN)} module rules and every Vagus include hold")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
