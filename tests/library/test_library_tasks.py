#!/usr/bin/env python3
"""Tests of an add in pieces: `sbmpd library match` / `merge` (core/cli/library_tasks.cc) and
harness/library_add (local backend), against `sbmpd library add` on the same takes.

Usage: test_library_tasks.py SBMPD WORKDIR CASE   (CASE: pieces, refused, harness)
"""

import json
import os
import shutil
import sqlite3
import subprocess
import signal
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_library_cli import check, lib_json, one_line_error, run, synth, takes  # noqa: E402

HARNESS = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                       "harness", "library_add")


def content(lib):
    """Every row of every table of a library (SQLite), sorted: its whole content."""
    db = sqlite3.connect("file:%s?mode=ro" % lib, uri=True)
    try:
        tables = [r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table' ORDER BY name")]
        return {t: sorted(db.execute("SELECT * FROM %s" % t).fetchall(), key=repr) for t in tables}
    finally:
        db.close()


def cuts_text(sbmpd, lib):
    """`library cuts --json` with the library's own path taken out (the one field that differs)."""
    j = json.loads(run([sbmpd, "library", "cuts", lib, "--json"]).stdout)
    check(j.pop("library") == lib, "cuts JSON names its library")
    return json.dumps(j, sort_keys=True)


def add_by_pieces(sbmpd, work, lib, csv, *merge_flags):
    """match against every take in the library and itself, then merge; the piece paths."""
    names = [t["name"] for t in lib_json(sbmpd, "list", lib)["takes"]]
    stem = os.path.splitext(os.path.basename(csv))[0]
    pieces = []
    for k, other in enumerate(names + [None]):
        piece = os.path.join(work, "pieces", "%s-%d.json" % (stem, k))
        os.makedirs(os.path.dirname(piece), exist_ok=True)
        p = run([sbmpd, "library", "match", lib, csv, *(["--self"] if other is None else ["--against", other]),
                 "-o", piece])
        check(p.stdout.startswith("library match:") and os.path.isfile(piece), "match wrote its piece")
        pieces.append(piece)
    return pieces, run([sbmpd, "library", "merge", lib, csv, *pieces, *merge_flags, "--json"])


def case_pieces(sbmpd, work):
    """match + merge gives the library `library add` gives: every table equal, the cuts JSON too."""
    sw, turn, walk2 = takes(sbmpd, work)
    lib_add, lib_pieces = os.path.join(work, "add.sbmpdlib"), os.path.join(work, "pieces.sbmpdlib")
    for lib in (lib_add, lib_pieces):
        run([sbmpd, "library", "init", lib, "--window", "4"])
    run([sbmpd, "library", "add", lib_add, "--label", "walk=41:149", sw, "--window", "4"])
    run([sbmpd, "library", "add", lib_add, turn, "--name", "the_turn", "--window", "4"])
    run([sbmpd, "library", "add", lib_add, walk2, "--window", "4"])
    # match reads the library's similarity (window 4) itself: no similarity flags needed.
    pieces, p = add_by_pieces(sbmpd, work, lib_pieces, sw, "--label", "walk=41:149")
    m = json.loads(p.stdout)
    check(len(pieces) == 1 and m["blocks"] == 1 and m["takes"] == 1, f"first take: one piece, one block {m}")
    pieces, p = add_by_pieces(sbmpd, work, lib_pieces, turn, "--name", "the_turn")
    check(len(pieces) == 2 and json.loads(p.stdout)["blocks"] == 3, "second take: 2 pieces, 3 blocks")
    pieces, p = add_by_pieces(sbmpd, work, lib_pieces, walk2)
    m = json.loads(p.stdout)
    check(len(pieces) == 3 and m["blocks"] == 5 and m["index"] == 2 and m["raw_minima"] > 0, f"third take {m}")
    a, b = content(lib_add), content(lib_pieces)
    check(set(a) == {"meta", "takes", "skeletons", "blocks"}, f"tables {sorted(a)}")
    for table in a:
        check(a[table] == b[table], f"table {table}: match + merge == add")
    check(cuts_text(sbmpd, lib_add) == cuts_text(sbmpd, lib_pieces), "library cuts --json: match + merge == add")
    for extra in ([], ["--threshold", "0.1"]):
        check(run([sbmpd, "library", "graph", lib_add, "--json", *extra]).stdout ==
              run([sbmpd, "library", "graph", lib_pieces, "--json", *extra]).stdout, f"graph equal {extra}")
    # The text line of a merge names the take, its place and the pieces.
    lib3 = os.path.join(work, "three.sbmpdlib")
    run([sbmpd, "library", "init", lib3, "--window", "4"])
    piece = os.path.join(work, "sw-self.json")
    run([sbmpd, "library", "match", lib3, sw, "--self", "-o", piece])
    line = run([sbmpd, "library", "merge", lib3, sw, piece]).stdout
    check(line.startswith("library merge: take 'sw'") and "take 1 of 1 from 1 pieces" in line, line)
    # A piece may hold several pairs (a tile): turn against sw and itself in one piece, walk2 in two.
    run([sbmpd, "library", "match", lib3, turn, "--against", "sw", "--self", "-o", piece])
    run([sbmpd, "library", "merge", lib3, turn, piece, "--name", "the_turn"])
    tile_a, tile_b = os.path.join(work, "tile_a.json"), os.path.join(work, "tile_b.json")
    run([sbmpd, "library", "match", lib3, walk2, "--against", "the_turn", "--against", "sw", "-o", tile_a])
    run([sbmpd, "library", "match", lib3, walk2, "--self", "-o", tile_b])
    run([sbmpd, "library", "merge", lib3, walk2, tile_b, tile_a])
    # (sw was added without its label here: compare everything but the takes' labels.)
    c3 = content(lib3)
    check(c3["blocks"] == a["blocks"] and c3["skeletons"] == a["skeletons"], "tiles: the blocks of add")


def case_refused(sbmpd, work):
    """A missing, duplicate, stale or damaged piece is refused with a one-line error naming it, and
    the library is unchanged."""
    sw, turn, walk2 = takes(sbmpd, work)
    lib = os.path.join(work, "takes.sbmpdlib")
    run([sbmpd, "library", "init", lib])
    run([sbmpd, "library", "add", lib, sw])
    run([sbmpd, "library", "add", lib, turn])
    piece = {}
    for key, flags in (("sw", ["--against", "sw"]), ("turn", ["--against", "turn"]), ("self", ["--self"]),
                       ("tile", ["--against", "turn", "--self"])):
        piece[key] = os.path.join(work, "walk2-%s.json" % key)
        run([sbmpd, "library", "match", lib, walk2, *flags, "-o", piece[key]])
    before = content(lib)

    def refused(what, args, *needles):
        one_line_error(run([sbmpd, "library", "merge", lib, *args], expect_rc=1), what, *needles)
        check(content(lib) == before, f"{what}: library unchanged")

    refused("missing piece", [walk2, piece["sw"], piece["self"]], "no piece against take 'turn'")
    refused("missing self", [walk2, piece["sw"], piece["turn"]], "no piece against itself")
    refused("duplicate", [walk2, piece["sw"], piece["turn"], piece["self"], piece["sw"]], "duplicate piece",
            piece["sw"])
    refused("duplicate in a tile", [walk2, piece["sw"], piece["turn"], piece["tile"]], "duplicate piece",
            piece["tile"], "against take 'turn'", "also in " + piece["turn"])
    # The pieces of another take's CSV (same stem, other content).
    os.makedirs(os.path.join(work, "other"))
    walk2_b = synth(sbmpd, os.path.join(work, "other"), "walk2", 100, 5, yaw=70, seed=9)
    refused("stale new take", [walk2_b, piece["sw"], piece["turn"], piece["self"]], "stale piece", "SHA-256")
    # A piece against a take since replaced.
    lib2 = os.path.join(work, "replaced.sbmpdlib")
    shutil.copyfile(lib, lib2)
    run([sbmpd, "library", "add", lib2, walk2_b, "--name", "turn", "--replace"])
    before2 = content(lib2)
    one_line_error(run([sbmpd, "library", "merge", lib2, walk2, piece["sw"], piece["turn"], piece["self"]],
                       expect_rc=1), "stale against", piece["turn"], "stale piece", "'turn'")
    check(content(lib2) == before2, "stale against: library unchanged")
    # A piece of another similarity section (a library with another window).
    lib3 = os.path.join(work, "window3.sbmpdlib")
    run([sbmpd, "library", "init", lib3, "--window", "3"])
    run([sbmpd, "library", "add", lib3, sw, "--window", "3"])
    run([sbmpd, "library", "add", lib3, turn, "--window", "3"])
    w3 = os.path.join(work, "walk2-self-w3.json")
    run([sbmpd, "library", "match", lib3, walk2, "--self", "-o", w3])
    refused("other similarity", [walk2, piece["sw"], piece["turn"], w3], "stale piece", "similarity")
    # A take added between the match and the merge: its piece is missing.
    lib4 = os.path.join(work, "grown.sbmpdlib")
    run([sbmpd, "library", "init", lib4])
    run([sbmpd, "library", "add", lib4, sw])
    p_sw, p_self = os.path.join(work, "g-sw.json"), os.path.join(work, "g-self.json")
    run([sbmpd, "library", "match", lib4, walk2, "--against", "sw", "-o", p_sw])
    run([sbmpd, "library", "match", lib4, walk2, "--self", "-o", p_self])
    run([sbmpd, "library", "add", lib4, turn])
    before4 = content(lib4)
    one_line_error(run([sbmpd, "library", "merge", lib4, walk2, p_sw, p_self], expect_rc=1), "grown",
                   "no piece against take 'turn'")
    check(content(lib4) == before4, "grown: library unchanged")
    # Damaged pieces: truncated, not a piece, a frame outside the take.
    bad = os.path.join(work, "bad.json")
    with open(piece["sw"]) as f:
        text = f.read()
    with open(bad, "w") as f:
        f.write(text[: len(text) // 2])
    refused("truncated", [walk2, bad, piece["turn"], piece["self"]], bad, "JSON")
    with open(bad, "w") as f:
        json.dump({"format": "something else"}, f)
    refused("not a piece", [walk2, bad, piece["turn"], piece["self"]], bad, "not an sbmpd library piece")
    j = json.loads(text)
    block = next(b for b in j["pairs"][0]["blocks"] if b["minima"])
    block["minima"][0][0] = 10 ** 6
    with open(bad, "w") as f:
        json.dump(j, f)
    refused("frame outside", [walk2, bad, piece["turn"], piece["self"]], bad, "frame")
    # Issue 25: a duplicated minimum gave a duplicate cut.
    j = json.loads(text)
    block = next(b for b in j["pairs"][0]["blocks"] if b["minima"])
    block["minima"].insert(1, list(block["minima"][0]))
    with open(bad, "w") as f:
        json.dump(j, f)
    refused("duplicated minimum", [walk2, bad, piece["turn"], piece["self"]], bad, "is repeated or out of (from, to) order")
    # match: its own errors, and no piece left behind.
    out = os.path.join(work, "none.json")
    for args, needle in (([lib, walk2, "-o", out], "--against"),
                         ([lib, walk2, "--against", "sw", "--against", "sw", "-o", out], "given twice"),
                         ([lib, walk2, "--against", "nobody", "-o", out], "no take 'nobody'"),
                         ([lib, walk2, "--self", "-o", lib], "")):
        one_line_error(run([sbmpd, "library", "match", *args], expect_rc=1), f"match {args}", needle)
        check(not os.path.exists(out), "match: no piece after an error")
    check(content(lib) == before, "match -o LIB refused: library unchanged")
    # After every refusal the right pieces still merge.
    run([sbmpd, "library", "merge", lib, walk2, piece["turn"], piece["self"], piece["sw"]])
    check(len(content(lib)["takes"]) == 3, "the complete pieces merge")


def case_harness(sbmpd, work):
    """harness/library_add (local backend) == `library add` one by one; a rerun skips what is done;
    a failing piece is named in one line."""
    sw, turn, walk2 = takes(sbmpd, work)
    lib_add, lib_h = os.path.join(work, "add.sbmpdlib"), os.path.join(work, "harness.sbmpdlib")
    for lib in (lib_add, lib_h):
        run([sbmpd, "library", "init", lib])
    for csv in (sw, turn, walk2):
        run([sbmpd, "library", "add", lib_add, csv])
    py = "/usr/bin/python3"
    p = run([py, HARNESS, lib_h, sw, turn, "--sbmpd", sbmpd, "--jobs", "2", "--tile", "1"])
    check("take 2/2 'turn': 2 pieces (0 cached)" in p.stdout and "2/2 takes done" in p.stdout, p.stdout)
    # A rerun with one more take: the first two are skipped, only walk2's 3 pieces are computed.
    p = run([py, HARNESS, lib_h, sw, turn, walk2, "--sbmpd", sbmpd, "--tile", "1"])
    check(p.stdout.count("already in the library") == 2 and "take 3/3 'walk2': 3 pieces (0 cached)" in p.stdout,
          p.stdout)
    a, b = content(lib_add), content(lib_h)
    for table in a:
        check(a[table] == b[table], f"table {table}: library_add == add")
    check(cuts_text(sbmpd, lib_add) == cuts_text(sbmpd, lib_h), "cuts JSON: library_add == add")
    work_dir = lib_h + ".work"
    records = len(os.listdir(os.path.join(work_dir, "cache")))
    check(records == 1 + 2 + 3, f"one cache record per piece ({records})")
    # A piece that fails (the CSV of take 'turn' is away: match checks it) is named in one line; the
    # library is unchanged; the rerun computes only that piece (the other two come from the cache).
    lib2 = os.path.join(work, "again.sbmpdlib")
    run([sbmpd, "library", "init", lib2])
    run([sbmpd, "library", "add", lib2, sw])
    run([sbmpd, "library", "add", lib2, turn])
    before = content(lib2)
    os.rename(turn, turn + ".away")
    p = run([py, HARNESS, lib2, walk2, "--sbmpd", sbmpd, "--tile", "1"], expect_rc=1)
    err = p.stderr.strip()
    check("\n" not in err and "take 'walk2' against 'turn' failed" in err and "cannot read" in err, err)
    check(content(lib2) == before, "failed piece: library unchanged")
    os.rename(turn + ".away", turn)
    p = run([py, HARNESS, lib2, walk2, "--sbmpd", sbmpd, "--tile", "1"])
    check("take 1/1 'walk2': 3 pieces (2 cached)" in p.stdout, f"rerun computes only the failed piece: {p.stdout}")
    check(content(lib2)["blocks"] == content(lib_add)["blocks"], "after the rerun: the blocks of add")
    # The default tiles (8 earlier takes per task): one piece per take here, the same library.
    lib_t = os.path.join(work, "tiles.sbmpdlib")
    run([sbmpd, "library", "init", lib_t])
    p = run([py, HARNESS, lib_t, sw, turn, walk2, "--sbmpd", sbmpd])
    check("take 3/3 'walk2': 1 pieces (0 cached)" in p.stdout, p.stdout)
    t = content(lib_t)
    for table in a:
        check(a[table] == t[table], f"table {table}: library_add --tile 8 == add")
    work_dir = lib2 + ".work"
    # A piece that cannot be computed is named with its take, in one line.
    bad = os.path.join(work, "empty.csv")
    with open(bad, "w") as f:
        f.write("")
    p = run([py, HARNESS, lib2, bad, "--sbmpd", sbmpd, "--work", work_dir], expect_rc=1)
    err = p.stderr.strip()
    check("\n" not in err and "error" in err and "take 'empty'" in err, f"one-line error naming the piece: {err!r}")
    check(len(content(lib2)["takes"]) == 3, "failed take not added")
    # A take of the same name and another checksum is refused.
    os.makedirs(os.path.join(work, "b"))
    sw_b = synth(sbmpd, os.path.join(work, "b"), "sw", 100, 5, yaw=70, seed=4)
    p = run([py, HARNESS, lib2, sw_b, "--sbmpd", sbmpd, "--work", work_dir], expect_rc=1)
    check("another checksum" in p.stderr and "\n" not in p.stderr.strip(), p.stderr)
    # Slurm flags need --backend slurm.
    p = subprocess.run([py, HARNESS, lib2, sw, "--partition", "x"], capture_output=True, text=True)
    check(p.returncode == 2 and "--backend slurm" in p.stderr, p.stderr)


def case_interrupt(sbmpd, work):
    """Ctrl-C during the pieces of the second take (issue 25: it exited 1 without the line saying
    how many takes were added): exit 130, that line, the pieces ended, the library holding the
    first take only; a rerun then adds the rest."""
    sw, turn, _ = takes(sbmpd, work)
    lib = os.path.join(work, "takes.sbmpdlib")
    run([sbmpd, "library", "init", lib])
    started = os.path.join(work, "started")
    slow = os.path.join(work, "slow_sbmpd")
    with open(slow, "w") as f:  # `library match` for the take 'turn' waits, as a long piece would
        f.write("#!/bin/sh\ncase \"$*\" in *'match'*turn.csv*) touch %s.$$; sleep 60;; esac\nexec %s \"$@\"\n"
                % (started, sbmpd))
    os.chmod(slow, 0o755)
    p = subprocess.Popen(["/usr/bin/python3", HARNESS, lib, sw, turn, "--sbmpd", slow], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 60
    while not any(n.startswith("started.") for n in os.listdir(work)) and time.time() < deadline:
        time.sleep(0.1)
    check(any(n.startswith("started.") for n in os.listdir(work)), "the second take's piece started")
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    check(p.returncode == 130, f"exit 130 after Ctrl-C during the pieces: {p.returncode} {err!r}")
    check("interrupted; 1 of 2 takes added (a rerun goes on from here)" in err, f"how many were added: {err!r}")
    pids = [int(n.split(".")[1]) for n in os.listdir(work) if n.startswith("started.")]
    for pid in pids:
        try:
            os.kill(pid, 0)
            alive = True
        except ProcessLookupError:
            alive = False
        check(not alive, f"the interrupted piece {pid} was ended")
    check([t[1] for t in content(lib)["takes"]] == ["sw"], "the library holds the first take only")
    run(["/usr/bin/python3", HARNESS, lib, sw, turn, "--sbmpd", sbmpd])
    check(len(content(lib)["takes"]) == 2, "the rerun adds the second take")


CASES = {"pieces": case_pieces, "refused": case_refused, "harness": case_harness, "interrupt": case_interrupt}


def main(argv):
    sbmpd, work, case = argv[1], argv[2], argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    CASES[case](os.path.abspath(sbmpd), os.path.abspath(work))
    print(f"{case}: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
