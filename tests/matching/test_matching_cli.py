#!/usr/bin/env python3
"""End-to-end tests of the match-point subcommands.

Usage: test_matching_cli.py SBMPD WORKDIR CASE   (CASE: matchpoints, graph, loops, compose, cost)
"""

import json
import os
import shutil
import subprocess
import sys


def run(args, expect_rc=0):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != expect_rc:
        sys.exit(f"FAIL: {' '.join(args)} -> rc {p.returncode} (expected {expect_rc})\n{p.stdout}\n{p.stderr}")
    return p


def check(cond, what):
    if not cond:
        sys.exit("FAIL: " + what)


def synth(sbmpd, work, name, frames, stand, yaw=0.0):
    out = os.path.join(work, name)
    run([sbmpd, "synth", "-o", out, "--frames", str(frames), "--stand-frames", str(stand),
         "--cameras", "4", "--yaw-deg", str(yaw)])
    return os.path.join(out, "landmarks.csv")


def read_csv_rows(path):
    with open(path) as f:
        lines = f.read().splitlines()
    return lines[0], lines[1:]


def concatenate(paths, out):
    header, rows = None, []
    for p in paths:
        h, r = read_csv_rows(p)
        check(header is None or h == header, "headers differ")
        header = h
        rows += r
    with open(out, "w") as f:
        f.write("\n".join([header] + rows) + "\n")
    return out


def one_line_error(p, what):
    err = p.stderr.strip()
    check(err and "\n" not in err and "error" in err, f"{what}: expected a one-line error, got {err!r}")


def case_matchpoints(sbmpd, work):
    a = synth(sbmpd, work, "a", 150, 20)
    b = synth(sbmpd, work, "b", 90, 0, yaw=40)
    heat = os.path.join(work, "heat.png")
    p = run([sbmpd, "matchpoints", a, "--window", "2", "--threshold", "0.3", "--json", "--heatmap", heat])
    j = json.loads(p.stdout)
    check(j["format"] == "sbmpd-matchpoints" and j["version"] == 1, "format tag")
    cuts = j["cuts"]
    check(len(cuts) > 0, "self cuts found")
    check(j["same_clip"] is True and j["band"] == 4, "band reported")
    for c in cuts:
        check(abs(c["from"] - c["to"]) > 4, f"same-clip cut inside the band: {c}")
        check(0 <= c["cost"] < 0.3, f"cost below the threshold: {c}")
        check(abs(c["cost"] * j["max_filtered_distance_m"] - c["distance_m"]) < 1e-9, "cost = S'/max")
    check(cuts == sorted(cuts, key=lambda c: (c["from"], c["to"])), "cuts sorted by (from, to)")
    check(os.path.getsize(heat) > 1000, "heatmap written")
    # Deterministic.
    p2 = run([sbmpd, "matchpoints", a, "--window", "2", "--threshold", "0.3", "--json"])
    check(json.loads(p2.stdout)["cuts"] == cuts, "same cuts twice")
    # A lower threshold keeps a subset.
    p3 = run([sbmpd, "matchpoints", a, "--threshold", "0.05", "--json"])
    low = json.loads(p3.stdout)["cuts"]
    check(len(low) < len(cuts) and all(c in cuts for c in low), "threshold 0.05 gives a subset")
    # A against B (yawed 40 deg: alignment makes them comparable).
    p = run([sbmpd, "matchpoints", a, b, "--json"])
    jab = json.loads(p.stdout)
    check(jab["same_clip"] is False and jab["band"] is None, "A-B is not same-clip")
    check(len(jab["cuts"]) > 0, "A-B cuts found")
    check(all(c["from"] < 150 and c["to"] < 90 for c in jab["cuts"]), "indices of A and B")
    # Concatenated layout.
    ab = concatenate([a, b], os.path.join(work, "ab.csv"))
    layout = os.path.join(work, "layout.json")
    with open(layout, "w") as f:
        json.dump({"clips": [{"name": "a", "frames": 150}, {"name": "b", "frames": 90}]}, f)
    p = run([sbmpd, "matchpoints", ab, "--clips", layout, "--json"])
    jl = json.loads(p.stdout)
    names = {(c["from_clip"], c["to_clip"]) for c in jl["cuts"]}
    check(("a", "b") in names and ("b", "a") in names and ("a", "a") in names, f"layout clip pairs {names}")
    for c in jl["cuts"]:
        off = {"a": 0, "b": 150}
        check(c["from"] == off[c["from_clip"]] + c["from_clip_frame"], "global row = offset + clip frame")
        if c["from_clip"] == c["to_clip"]:
            check(abs(c["from_clip_frame"] - c["to_clip_frame"]) > 4, "band within each clip")
    # Errors: one line, exit 1, no output left behind.
    with open(layout, "w") as f:
        json.dump({"clips": [{"name": "a", "frames": 150}, {"name": "b", "frames": 91}]}, f)
    one_line_error(run([sbmpd, "matchpoints", ab, "--clips", layout], expect_rc=1), "bad layout")
    bad_heat = os.path.join(work, "never.png")
    one_line_error(run([sbmpd, "matchpoints", os.path.join(work, "missing.csv"), "--heatmap", bad_heat], expect_rc=1),
                   "missing file")
    check(not os.path.exists(bad_heat), "no heatmap after a failure")
    run([sbmpd, "matchpoints", "--help"])


CASES = {"matchpoints": case_matchpoints}


def main(argv):
    sbmpd, work, case = argv[1], argv[2], argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    CASES[case](sbmpd, work)
    print(f"{case}: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
