#!/usr/bin/env python3
"""Fails when a file of core/ includes a folder its library does not declare (core/CMakeLists.txt,
`sbmpd_folder(NAME DEPS ... TEST_DEPS ...)`): an upward include, or a test in the wrong folder.

The build runs it (a failed check fails `cmake --build`), and CTest runs its self-test.

- A library file of core/<folder>/ (not *_test.cc, not *_bench.cc) may include its own folder and
  the folders in DEPS, and those folders' DEPS in turn (what it links).
- A test or benchmark of core/<folder>/ may include, besides those, the folders in TEST_DEPS
  (fixtures such as core/synthetic) and their dependencies.
- Every folder of core/ that holds a .h or .cc must be declared.

Usage: check_layering.py SOURCE_DIR LAYERS_FILE [STAMP]   LAYERS_FILE: one line per folder,
       "name|dep dep ...|test_dep ..." (written by core/CMakeLists.txt); STAMP, when given, is
       touched on success (the build's output).
       check_layering.py --self-test
"""
import os
import re
import sys

from check_include_cycles import write_tree  # the self-tests' temporary trees

INCLUDE = re.compile(r'^\s*#\s*include\s+"core/([^/"]+)/[^"]+"')


def read_layers(path):
    """{folder: (set of deps, set of test deps)}"""
    layers = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            name, deps, test_deps = (line.split("|") + ["", ""])[:3]
            layers[name] = (set(deps.split()), set(test_deps.split()))
    return layers


def closure(layers, roots):
    """The folders `roots` and everything they depend on (their DEPS, transitively)."""
    seen, stack = set(), list(roots)
    while stack:
        f = stack.pop()
        if f in seen:
            continue
        seen.add(f)
        stack.extend(layers.get(f, (set(), set()))[0])
    return seen


def check(source_dir, layers):
    """A list of problems, one line each (empty: the tree keeps its layers)."""
    problems = []
    core = os.path.join(source_dir, "core")
    for name in sorted(layers):
        for d in layers[name][0] | layers[name][1]:
            if d not in layers:
                problems.append("core/CMakeLists.txt: folder '%s' declares '%s', which is not a declared folder" % (name, d))
    for folder in sorted(os.listdir(core)):
        path = os.path.join(core, folder)
        if not os.path.isdir(path):
            continue
        files = sorted(n for n in os.listdir(path) if n.endswith((".h", ".cc")))
        if not files:
            continue
        if folder not in layers:
            problems.append("core/%s/: not declared in core/CMakeLists.txt (sbmpd_folder)" % folder)
            continue
        deps, test_deps = layers[folder]
        library = closure(layers, {folder} | deps)
        tests = library | closure(layers, test_deps)
        for name in files:
            is_test = re.search(r"_(test|bench)\.cc$", name) is not None
            allowed = tests if is_test else library
            with open(os.path.join(path, name), encoding="utf-8", errors="replace") as f:
                for number, line in enumerate(f, 1):
                    m = INCLUDE.match(line)
                    if m and m.group(1) not in allowed:
                        kind = "test" if is_test else "library file"
                        problems.append("core/%s/%s:%d: includes core/%s/, which this %s of '%s' may not use "
                                        "(declare it in core/CMakeLists.txt or move the code)"
                                        % (folder, name, number, m.group(1), kind, folder))
    return problems


def self_test():
    def tree(files, layers_text):
        root = write_tree(dict(files, **{"layers.txt": layers_text}), "sbmpd_layering_")
        return root, read_layers(os.path.join(root, "layers.txt"))

    base = {"core/io/a.h": "", "core/sim/b.h": '#include "core/io/a.h"\n', "core/pipe/c.cc": '#include "core/sim/b.h"\n'}
    layers = "io||\nsim|io|\npipe|sim|\n"
    ok, l = tree(base, layers)
    assert check(ok, l) == [], check(ok, l)
    up, l = tree(dict(base, **{"core/sim/d.cc": '#include "core/pipe/c.h"\n'}), layers)
    p = check(up, l)
    assert len(p) == 1 and "core/sim/d.cc:1" in p[0] and "core/pipe/" in p[0], p
    wrong_test, l = tree(dict(base, **{"core/io/x_test.cc": '#include "core/pipe/c.h"\n'}), layers)
    assert len(check(wrong_test, l)) == 1
    fixture, l = tree(dict(base, **{"core/io/x_test.cc": '#include "core/sim/b.h"\n'}), "io||sim\nsim|io|\npipe|sim|\n")
    assert check(fixture, l) == [], check(fixture, l)
    transitive, l = tree(dict(base, **{"core/pipe/e.cc": '#include "core/io/a.h"\n'}), layers)
    assert check(transitive, l) == []
    undeclared, l = tree(dict(base, **{"core/new/f.h": ""}), layers)
    assert any("core/new/" in x for x in check(undeclared, l))
    print("check_layering self-test: ok")


def main(argv):
    if argv[1:] == ["--self-test"]:
        self_test()
        return 0
    if len(argv) not in (3, 4):
        print(__doc__, file=sys.stderr)
        return 2
    problems = check(argv[1], read_layers(argv[2]))
    for p in problems:
        print(p, file=sys.stderr)
    if problems:
        return 1
    if len(argv) == 4:
        with open(argv[3], "w") as f:
            f.write("ok\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
