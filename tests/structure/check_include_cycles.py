#!/usr/bin/env python3
"""Fails when the `#include "core/..."` graph of core/ has a cycle, between files or between
concern folders (core/<folder>/).

- Files: every .h/.cc under core/; an edge a -> b for each `#include "core/b"` in a.
- Folders: an edge A -> B (A != B) when a library file of core/A includes a file of core/B.
  Library files are those compiled into sbmpd_core and their headers: *_test.cc and *_bench.cc
  are left out, since a test may use a fixture from a folder that itself depends on the folder
  under test (keypoint tests use core/synthetic, which depends on core/keypoints) without making
  the library circular.

Usage: check_include_cycles.py SOURCE_DIR   (exit 0: acyclic; 1: a cycle, printed with the
include lines that make it)
       check_include_cycles.py --self-test  (the checker on small trees with and without cycles)
"""
import os
import re
import sys
import tempfile

INCLUDE = re.compile(r'^\s*#\s*include\s+"(core/[^"]+)"')


def read_includes(source_dir):
    """{file: [(included file, line number)]} for every .h/.cc under core/, paths relative to the
    source root with '/' separators."""
    graph = {}
    core = os.path.join(source_dir, "core")
    for dirpath, _, names in os.walk(core):
        for name in sorted(names):
            if not name.endswith((".h", ".cc")):
                continue
            path = os.path.join(dirpath, name)
            rel = os.path.relpath(path, source_dir).replace(os.sep, "/")
            edges = []
            with open(path, encoding="utf-8", errors="replace") as f:
                for number, line in enumerate(f, 1):
                    m = INCLUDE.match(line)
                    if m:
                        edges.append((m.group(1), number))
            graph[rel] = edges
    return graph


def folder_of(rel):
    """core/<folder>/... -> <folder>; files directly in core/ belong to the folder ''."""
    parts = rel.split("/")
    return parts[1] if len(parts) > 2 else ""


def is_library_file(rel):
    return not re.search(r"_(test|bench)\.cc$", rel)


def find_cycle(nodes, edges):
    """A cycle [n0, n1, ..., n0] of the directed graph (edges: {node: set(nodes)}), or None.
    Iterative depth-first search with the usual white/grey/black colouring."""
    colour = {n: 0 for n in nodes}
    for start in sorted(nodes):
        if colour[start]:
            continue
        stack = [(start, iter(sorted(edges.get(start, ()))))]
        colour[start] = 1
        path = [start]
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                colour[node] = 2
                stack.pop()
                path.pop()
                continue
            if nxt not in colour:
                continue
            if colour[nxt] == 1:
                return path[path.index(nxt):] + [nxt]
            if colour[nxt] == 0:
                colour[nxt] = 1
                stack.append((nxt, iter(sorted(edges.get(nxt, ())))))
                path.append(nxt)
    return None


def check(source_dir):
    """Returns a list of error lines (empty: no cycle)."""
    graph = read_includes(source_dir)
    errors = []
    file_edges = {a: {b for b, _ in inc} for a, inc in graph.items()}
    cycle = find_cycle(set(graph), file_edges)
    if cycle:
        errors.append("include cycle between files: " + " -> ".join(cycle))
    folder_edges, why = {}, {}
    for a, inc in graph.items():
        if not is_library_file(a):
            continue
        for b, number in inc:
            fa, fb = folder_of(a), folder_of(b)
            if fa == fb:
                continue
            folder_edges.setdefault(fa, set()).add(fb)
            why.setdefault((fa, fb), f"{a}:{number} includes {b}")
    folders = set(folder_edges) | {f for s in folder_edges.values() for f in s}
    cycle = find_cycle(folders, folder_edges)
    if cycle:
        errors.append("include cycle between core folders: " + " -> ".join(cycle))
        for fa, fb in zip(cycle, cycle[1:]):
            errors.append("  " + why[(fa, fb)])
    return errors


def write_tree(files, prefix):
    """A temporary source tree holding `files` ({relative path: text}); returns its root."""
    root = tempfile.mkdtemp(prefix=prefix)
    for rel, text in files.items():
        path = os.path.join(root, rel)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            f.write(text)
    return root


def self_test():
    """The checker must pass an acyclic tree and catch a folder cycle and a file cycle."""
    def tree(files):
        return write_tree(files, "sbmpd_cycles_")

    ok = tree({"core/a/x.h": '#include "core/b/y.h"\n', "core/b/y.h": "#pragma once\n",
               "core/b/y_test.cc": '#include "core/a/x.h"\n'})  # a test closing the loop is fine
    folders = tree({"core/a/x.h": '#include "core/b/y.h"\n', "core/b/y.h": "#pragma once\n",
                    "core/b/y.cc": '#include "core/b/y.h"\n#include "core/a/z.h"\n', "core/a/z.h": ""})
    files = tree({"core/a/x.h": '#include "core/a/y.h"\n', "core/a/y.h": ' #  include "core/a/x.h"\n'})
    failures = []
    if check(ok):
        failures.append(f"acyclic tree reported: {check(ok)}")
    e = check(folders)
    if not e or "a -> b -> a" not in e[0] or not any("core/b/y.cc:2 includes core/a/z.h" in l for l in e):
        failures.append(f"folder cycle not reported as expected: {e}")
    e = check(files)
    if not e or "core/a/x.h -> core/a/y.h -> core/a/x.h" not in e[0]:
        failures.append(f"file cycle not reported as expected: {e}")
    for f in failures:
        print("self-test:", f)
    return 1 if failures else 0


def main(argv):
    if len(argv) == 2 and argv[1] == "--self-test":
        return self_test()
    if len(argv) != 2 or not os.path.isdir(os.path.join(argv[1], "core")):
        print("usage: check_include_cycles.py SOURCE_DIR (a folder holding core/) | --self-test", file=sys.stderr)
        return 2
    errors = check(argv[1])
    for e in errors:
        print(e)
    if not errors:
        print("core/: no include cycle between files or folders")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
