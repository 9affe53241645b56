#!/usr/bin/env python3
"""End-to-end tests of `sbmpd library`.

Usage: test_library_cli.py SBMPD WORKDIR CASE   (CASE: agree, errors, onset, concurrent)
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "harness"))
from sbmpd_harness.testing import check  # noqa: E402


def run(args, expect_rc=0):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != expect_rc:
        sys.exit(f"FAIL: {' '.join(args)} -> rc {p.returncode} (expected {expect_rc})\n{p.stdout}\n{p.stderr}")
    return p


def one_line_error(p, what, *needles):
    err = p.stderr.strip()
    check(err and "\n" not in err and "error" in err, f"{what}: expected a one-line error, got {err!r}")
    for n in needles:
        check(n in err, f"{what}: {n!r} not in {err!r}")
    check(p.stdout == "", f"{what}: no partial output, got {p.stdout!r}")


def synth(sbmpd, work, name, frames, stand, yaw=0.0, seed=1):
    out = os.path.join(work, "synth_" + name)
    run([sbmpd, "synth", "-o", out, "--frames", str(frames), "--stand-frames", str(stand), "--cameras", "4",
         "--yaw-deg", str(yaw), "--seed", str(seed)])
    csv = os.path.join(work, name + ".csv")  # take names are file stems
    shutil.copyfile(os.path.join(out, "landmarks.csv"), csv)
    return csv


def takes(sbmpd, work):
    return (synth(sbmpd, work, "sw", 150, 20), synth(sbmpd, work, "turn", 90, 0, yaw=40, seed=2),
            synth(sbmpd, work, "walk2", 120, 10, yaw=100, seed=3))


def lib_json(sbmpd, *args):
    return json.loads(run([sbmpd, "library", *args, "--json"]).stdout)


def case_agree(sbmpd, work):
    """The library's cuts, graph and playlists are those of the clip-set commands on the same takes."""
    sw, turn, walk2 = takes(sbmpd, work)
    lib = os.path.join(work, "takes.sbmpdlib")
    run([sbmpd, "library", "init", lib])
    # Labels before the CSV: each --label takes one value.
    add = lib_json(sbmpd, "add", lib, "--label", "start=0:40", "--label", "walk=41:149", sw)
    check(add["take"]["name"] == "sw" and add["blocks_computed"] == 1 and add["index"] == 0, f"first add {add}")
    check(os.path.isabs(add["take"]["skeleton"]) and len(add["take"]["sha256"]) == 64, "path and checksum recorded")
    add = lib_json(sbmpd, "add", lib, turn)
    check(add["blocks_computed"] == 3 and add["takes"] == 2, "second add: its row, column and self")
    add = lib_json(sbmpd, "add", lib, walk2)
    check(add["blocks_computed"] == 5 and add["takes"] == 3, "third add: 2 x 2 + 1 blocks")
    listed = lib_json(sbmpd, "list", lib)
    check([t["name"] for t in listed["takes"]] == ["sw", "turn", "walk2"], "library order")
    check(all(t["status"] == "ok" for t in listed["takes"]), "checksums ok")
    check(listed["takes"][0]["labels"] == {"start": [[0, 40]], "walk": [[41, 149]]}, "labels kept")
    # The motion graph: byte-identical JSON to `sbmpd graph` over the same CSVs.
    for extra in ([], ["--threshold", "0.1"], ["--max-joint-m", "0"]):
        g_lib = run([sbmpd, "library", "graph", lib, "--json", *extra]).stdout
        g_set = run([sbmpd, "graph", sw, turn, walk2, "--json", *extra]).stdout
        check(g_lib == g_set, f"library graph == sbmpd graph {extra}")
        check(json.loads(g_lib)["candidate_cuts"] > 0, "some cuts")
    # The cut list: the same count as the clip-set search, costs S'/max over the whole library.
    cuts = lib_json(sbmpd, "cuts", lib)
    check(cuts["format"] == "sbmpd-library-cuts" and cuts["version"] == 1, "format tag")
    check(len(cuts["cuts"]) == json.loads(g_set)["candidate_cuts"], "cut count = graph candidates")
    for c in cuts["cuts"]:
        check(abs(c["cost"] * cuts["max_filtered_distance_m"] - c["distance_m"]) < 1e-9, "cost = S'/max")
        check(c["cost"] < 0.3 and c["distance_m"] / 25 < 0.05, "thresholds applied")
    pairs = {(c["from_take"], c["to_take"]) for c in cuts["cuts"]}
    check(("sw", "turn") in pairs and ("turn", "sw") in pairs and ("walk2", "walk2") in pairs, f"pairs {pairs}")
    key = [(c["from_take"], c["from_frame"], c["to_take"], c["to_frame"]) for c in cuts["cuts"]]
    order = {"sw": 0, "turn": 1, "walk2": 2}
    check(key == sorted(key, key=lambda k: (order[k[0]], k[1], order[k[2]], k[3])), "sorted in library order")
    out = os.path.join(work, "cuts.json")
    run([sbmpd, "library", "cuts", lib, "-o", out])
    with open(out) as f:
        check(json.load(f)["cuts"] == cuts["cuts"], "-o writes the same cuts")
    # Compose: the same playlist as `sbmpd compose` over a clip set with the same labels.
    cs = os.path.join(work, "set.json")
    with open(cs, "w") as f:
        json.dump({"fps": 30, "clips": [
            {"name": "sw", "skeleton": sw, "labels": {"start": [0, 40], "walk": [41, 149]}},
            {"name": "turn", "skeleton": turn}, {"name": "walk2", "skeleton": walk2}]}, f)
    script = "start -> walk(>=10s) -> turn"
    p_lib = lib_json(sbmpd, "compose", lib, "--script", script)
    p_set = json.loads(run([sbmpd, "compose", "--clips", cs, "--script", script, "--json"]).stdout)
    check(p_lib["playlist"] == p_set["playlist"], "library compose == sbmpd compose")
    check(p_lib["meshing_cost"] == p_set["meshing_cost"], "same meshing cost")
    # Replacing a take keeps its place and recomputes its row and column only.
    os.makedirs(os.path.join(work, "b"))
    turn_b = synth(sbmpd, os.path.join(work, "b"), "turn", 100, 5, yaw=70, seed=4)
    add = lib_json(sbmpd, "add", lib, turn_b, "--replace")
    check(add["replaced"] and add["index"] == 1 and add["blocks_computed"] == 5, f"replace {add}")
    g_lib = run([sbmpd, "library", "graph", lib, "--json"]).stdout
    check(g_lib == run([sbmpd, "graph", sw, turn_b, walk2, "--json"]).stdout, "graph after replace")


def case_errors(sbmpd, work):
    sw, turn, walk2 = takes(sbmpd, work)
    lib = os.path.join(work, "takes.sbmpdlib")
    one_line_error(run([sbmpd, "library", "add", lib, sw], expect_rc=1), "no library", lib, "library init")
    run([sbmpd, "library", "init", lib, "--window", "3"])
    one_line_error(run([sbmpd, "library", "init", lib], expect_rc=1), "init twice", lib, "already exists")
    run([sbmpd, "library", "add", lib, sw, "--window", "3"])
    before = run([sbmpd, "library", "cuts", lib, "--json"]).stdout
    # Another similarity section: refused, naming the library file and the key.
    one_line_error(run([sbmpd, "library", "add", lib, turn], expect_rc=1), "other window", lib,
                   "similarity.window_m = 3 but the config gives 2")
    one_line_error(run([sbmpd, "library", "add", lib, turn, "-m", "3", "--no-align"], expect_rc=1), "other align",
                   "similarity.align")
    # The same name twice without --replace.
    one_line_error(run([sbmpd, "library", "add", lib, sw, "-m", "3"], expect_rc=1), "duplicate", "take 'sw' exists",
                   "--replace")
    # Bad labels, bad scripts, missing CSVs: nothing added.
    one_line_error(run([sbmpd, "library", "add", lib, turn, "-m", "3", "--label", "walk=10:90"], expect_rc=1),
                   "label outside", "outside the take's 90 frames")
    one_line_error(run([sbmpd, "library", "add", lib, turn, "-m", "3", "--label", "walk"], expect_rc=1),
                   "label syntax", "NAME=FIRST:LAST")
    one_line_error(run([sbmpd, "library", "add", lib, turn, "-m", "3", "--script", "start -> walk(>=x)"],
                       expect_rc=1), "bad script", "step 2")
    one_line_error(run([sbmpd, "library", "add", lib, os.path.join(work, "missing.csv"), "-m", "3"], expect_rc=1),
                   "missing CSV", "missing.csv")
    # Regression (issue 12): an endless stream as the take hung `library add` (the checksum read it
    # whole); now capped, one line naming it. A folder is refused too.
    endless = subprocess.run([sbmpd, "library", "add", lib, "/dev/zero", "-m", "3"], capture_output=True, text=True,
                             timeout=60)
    check(endless.returncode == 1, "endless stream: exit 1, got %d" % endless.returncode)
    one_line_error(endless, "endless stream", "/dev/zero", "limit")
    one_line_error(run([sbmpd, "library", "add", lib, work, "-m", "3"], expect_rc=1), "folder", "is a folder")
    # Regression (issue 12): `library graph -o LIB` overwrote the library with the graph JSON. An
    # output onto the library, its WAL or a take's CSV is refused, and nothing is written.
    for sub, target in ((["graph", lib, "-o"], lib), (["cuts", lib, "-o"], sw), (["graph", lib, "--dot"], lib + "-wal"),
                        (["compose", lib, "-s", "sw", "-o", os.path.join(work, "p.json"), "--csv"], sw)):
        one_line_error(run([sbmpd, "library", *sub, target], expect_rc=1), f"{sub[0]} onto an input",
                       "would overwrite an input")
    check(not os.path.exists(os.path.join(work, "p.json")), "no playlist written when the CSV is refused")
    check(run([sbmpd, "library", "cuts", lib, "--json"]).stdout == before, "failed adds changed nothing")
    # A config file with the library's similarity is accepted.
    cfg = os.path.join(work, "study.toml")
    with open(cfg, "w") as f:
        f.write("[similarity]\nwindow_m = 3\n[matching]\nthreshold = 0.2\n")
    run([sbmpd, "library", "add", lib, turn, "--config", cfg])
    check(lib_json(sbmpd, "cuts", lib, "--config", cfg)["threshold"] == 0.2, "threshold from --config")
    # A take's CSV changed on disk: every reader names the take; no output written.
    with open(turn, "a") as f:
        f.write("\n")
    out = os.path.join(work, "never.json")
    for sub in (["cuts", lib, "-o", out], ["graph", lib, "-o", out], ["compose", lib, "-s", "sw", "-o", out]):
        one_line_error(run([sbmpd, "library", *sub], expect_rc=1), f"changed take ({sub[0]})", "take 'turn'",
                       "changed since it was added")
    check(not os.path.exists(out), "no output after a failure")
    check([t["status"] for t in lib_json(sbmpd, "list", lib)["takes"]] == ["ok", "changed"], "list shows it")
    os.remove(turn)
    one_line_error(run([sbmpd, "library", "cuts", lib], expect_rc=1), "missing take", "take 'turn': cannot read")
    # Not a library.
    bogus = os.path.join(work, "bogus.sbmpdlib")
    with open(bogus, "w") as f:
        f.write("not sqlite\n")
    one_line_error(run([sbmpd, "library", "list", bogus], expect_rc=1), "not a library", bogus,
                   "not an sbmpd take library")
    one_line_error(run([sbmpd, "library", "compose", lib], expect_rc=1), "no script", "--script")
    # `list` takes --config like every subcommand (docs/library.md), and checks it.
    good = os.path.join(work, "study.toml")
    with open(good, "w") as f:
        f.write("[matching]\nthreshold = 0.2\n")
    check(len(json.loads(run([sbmpd, "library", "list", lib, "--config", good, "--json"]).stdout)["takes"]) == 2,
          "list --config")
    bad = os.path.join(work, "bad.toml")
    with open(bad, "w") as f:
        f.write("[similarity]\nwindow_m = 1000\n")
    one_line_error(run([sbmpd, "library", "list", lib, "--config", bad], expect_rc=1), "list --config bad",
                   bad, "window_m")


def case_onset(sbmpd, work):
    sw, turn, walk2 = takes(sbmpd, work)
    lib = os.path.join(work, "takes.sbmpdlib")
    run([sbmpd, "library", "init", lib])
    run([sbmpd, "library", "add", lib, sw, "--label", "start=0:40", "--label", "walk=41:149"])
    script = "start -> walk(>=10s) -> stop"
    # No take labelled 'stop' yet: the check says which step fails; the take is still added.
    p = run([sbmpd, "library", "add", lib, turn, "--script", script])
    check("NOT composable" in p.stdout and "step 3 'stop'" in p.stdout, p.stdout)
    check("cuts into it" in p.stdout and "cuts out of it" in p.stdout, p.stdout)
    check(len(lib_json(sbmpd, "list", lib)["takes"]) == 2, "added despite the failed check")
    # The take that brings a 'stop': now composable; the JSON lists the cuts into and out of it.
    j = lib_json(sbmpd, "add", lib, walk2, "--label", "stop=100:119", "--script", script)
    c = j["check"]
    check(c["composable"] is True and c["failure"] is None, f"composable: {c['failure']}")
    check(len(c["cuts_into"]) > 0 and len(c["cuts_out_of"]) > 0, "cuts into and out of the new take")
    check(all(x["to_take"] == "walk2" and x["from_take"] != "walk2" for x in c["cuts_into"]), "into")
    check(all(x["from_take"] == "walk2" and x["to_take"] != "walk2" for x in c["cuts_out_of"]), "out of")
    check(all(x["from_take"] == x["to_take"] == "walk2" for x in c["cuts_within"]), "within")
    every = lib_json(sbmpd, "cuts", lib)["cuts"]
    touching = [x for x in every if "walk2" in (x["from_take"], x["to_take"])]
    check(sorted(map(json.dumps, touching)) == sorted(map(json.dumps, c["cuts_into"] + c["cuts_out_of"] +
                                                                    c["cuts_within"])), "the library's cuts")
    entries = c["playlist"]["entries"]
    check(entries[0]["clip"] == "sw" and entries[-1]["clip"] == "walk2" and entries[-1]["last"] == 119, "playlist")
    check(c["playlist"] == lib_json(sbmpd, "compose", lib, "--script", script)["playlist"], "= library compose")


def case_concurrent(sbmpd, work):
    sw, turn, walk2 = takes(sbmpd, work)
    big = synth(sbmpd, work, "big", 900, 30, yaw=200, seed=5)
    lib = os.path.join(work, "takes.sbmpdlib")
    run([sbmpd, "library", "init", lib])
    run([sbmpd, "library", "add", lib, sw])
    # Two adds at once: both land (one waits for the other's write lock); readers read throughout.
    adds = [subprocess.Popen([sbmpd, "library", "add", lib, t], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
            for t in (turn, walk2)]
    while any(a.poll() is None for a in adds):
        run([sbmpd, "library", "cuts", lib, "--json"])
    check(all(a.returncode == 0 for a in adds), "both concurrent adds succeed")
    check(sorted(t["name"] for t in lib_json(sbmpd, "list", lib)["takes"]) == ["sw", "turn", "walk2"], "both added")
    before = run([sbmpd, "library", "cuts", lib, "--json"]).stdout
    # Killed mid-add: the library is exactly before or exactly after the add, never in between.
    for delay in (0.05, 0.3):
        a = subprocess.Popen([sbmpd, "library", "add", lib, big, "--name", f"big{delay}"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE)
        time.sleep(delay)
        a.send_signal(signal.SIGKILL)
        a.wait()
        now = run([sbmpd, "library", "cuts", lib, "--json"]).stdout
        names = [t["name"] for t in json.loads(now)["takes"]]
        print(f"killed after {delay} s: add {'landed' if f'big{delay}' in names else 'rolled back'}")
        if f"big{delay}" not in names:
            check(now == before, "killed add left the previous state")
        else:
            before = now
    run([sbmpd, "library", "add", lib, big, "--name", "big_final"])
    takes_now = [t["name"] for t in lib_json(sbmpd, "list", lib)["takes"]]
    csvs = {"sw": sw, "turn": turn, "walk2": walk2}
    paths = [csvs.get(n, big) for n in takes_now]
    check(run([sbmpd, "library", "graph", lib, "--json"]).stdout ==
          run([sbmpd, "graph", "--clips", clip_set(work, takes_now, paths), "--json"]).stdout, "consistent after kills")


def clip_set(work, names, paths):
    path = os.path.join(work, "set.json")
    with open(path, "w") as f:
        json.dump({"fps": 30, "clips": [{"name": n, "skeleton": p} for n, p in zip(names, paths)]}, f)
    return path


CASES = {"agree": case_agree, "errors": case_errors, "onset": case_onset, "concurrent": case_concurrent}


def main(argv):
    sbmpd, work, case = argv[1], argv[2], argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    CASES[case](sbmpd, work)
    print(f"{case}: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
