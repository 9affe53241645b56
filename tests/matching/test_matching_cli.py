#!/usr/bin/env python3
"""End-to-end tests of the match-point subcommands.

Usage: test_matching_cli.py SBMPD WORKDIR CASE   (CASE: matchpoints, graph, loops, compose, cost)
"""

import json
import os
import re
import shutil
import subprocess
import sys

from sbmpd_harness import skeleton_io
from sbmpd_harness.testing import check


def run(args, expect_rc=0):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != expect_rc:
        sys.exit(f"FAIL: {' '.join(args)} -> rc {p.returncode} (expected {expect_rc})\n{p.stdout}\n{p.stderr}")
    return p


def synth(sbmpd, work, name, frames, stand, yaw=0.0):
    out = os.path.join(work, name)
    run([sbmpd, "synth", "-o", out, "--frames", str(frames), "--stand-frames", str(stand),
         "--cameras", "4", "--yaw-deg", str(yaw)])
    csv = os.path.join(work, name + ".csv")  # clip names are file stems
    shutil.copyfile(os.path.join(out, "landmarks.csv"), csv)
    return csv


def concatenate(paths, out):
    skeleton_io.concatenate(paths, out)
    return out


# A progress line of the cut search (core/io/progress.h): "compose: 44100/44100 pairs (100%), 9.2M pairs/s, done".
PROGRESS = re.compile(r"^[a-z]+: \d+/\d+ pairs \(\d+%\), [\d.]+M? pairs/s(, ETA \d+ s|, done)$")


def one_line_error(p, what, after_search=False):
    """The error is one line. `after_search`: an error found once the cut search ran, whose progress
    lines come first; the error is then the one other line, and the last."""
    lines = p.stderr.strip().splitlines()
    rest = [l for l in lines if not (after_search and PROGRESS.match(l))]
    check(len(rest) == 1 and lines[-1] == rest[0] and "error" in rest[0],
          f"{what}: expected a one-line error, got {p.stderr.strip()!r}")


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
    # The absolute criterion keeps the cuts whose mean joint distance S'/25 is below it.
    per_joint = sorted(c["distance_m"] / 25 for c in cuts)
    limit = per_joint[len(per_joint) // 2]
    strict = json.loads(run([sbmpd, "matchpoints", a, "--max-joint-m", str(limit), "--json"]).stdout)
    check(strict["max_mean_joint_distance_m"] == limit, "criterion recorded")
    check(0 < len(strict["cuts"]) < len(cuts), "--max-joint-m keeps a strict subset")
    check(all(c in cuts and c["distance_m"] / 25 < limit for c in strict["cuts"]), "below the limit")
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


def clip_set(work, a, b):
    path = os.path.join(work, "set.json")
    with open(path, "w") as f:
        json.dump({"fps": 30, "clips": [
            {"name": "sw", "skeleton": os.path.relpath(a, work), "labels": {"start": [0, 40], "walk": [41, 149]}},
            {"name": "turn", "skeleton": os.path.relpath(b, work)}]}, f)
    return path


def case_graph(sbmpd, work):
    a = synth(sbmpd, work, "a", 150, 20)
    b = synth(sbmpd, work, "b", 90, 0, yaw=40)
    cs = clip_set(work, a, b)
    out, dot, png = (os.path.join(work, n) for n in ("g.json", "g.dot", "g.png"))
    p = run([sbmpd, "graph", "--clips", cs, "-o", out, "--dot", dot, "--png", png])
    check("largest strongly connected component" in p.stdout, "summary printed")
    with open(out) as f:
        g = json.load(f)
    check(g["format"] == "sbmpd-motion-graph", "format tag")
    kept = {c["name"]: c["kept"] for c in g["clips"]}
    check(sum(c["kept_frames"] for c in g["clips"]) == g["nodes_kept"] > 0, "kept frames add up")
    check(g["nodes_total"] == 240, "all frames are nodes")

    def inside(clip, frame):
        return any(lo <= frame <= hi for lo, hi in kept[clip])

    for c in g["cuts"]:
        check(inside(c["from_clip"], c["from_frame"]) and inside(c["to_clip"], c["to_frame"] + 1),
              f"kept cut {c} joins kept frames")
        check(c["cost"] < 0.3, "cut below threshold")
    # Every kept frame can go on: a successor in its run or a kept cut leaving it.
    leaving = {(c["from_clip"], c["from_frame"]) for c in g["cuts"]}
    for clip, runs in kept.items():
        for lo, hi in runs:
            check((clip, hi) in leaving, f"the end of kept run {clip}[{lo}, {hi}] has a cut out")
    with open(dot) as f:
        d = f.read()
    check(d.lstrip("/ ").find("digraph") >= 0 and '"sw"' in d and d.rstrip().endswith("}"), "DOT written")
    with open(png, "rb") as f:
        check(f.read(4) == b"\x89PNG", "PNG written")
    # The same graph from CSVs on the command line, printed as JSON, deterministic.
    p1 = run([sbmpd, "graph", a, b, "--json"])
    p2 = run([sbmpd, "graph", a, b, "--json"])
    check(p1.stdout == p2.stdout, "deterministic")
    check(json.loads(p1.stdout)["nodes_kept"] == g["nodes_kept"], "CSVs and clip set agree")
    one_line_error(run([sbmpd, "graph", a, "--clips", cs], expect_rc=1), "CSVs and --clips together")


def case_loops(sbmpd, work):
    a = synth(sbmpd, work, "a", 150, 20)
    p = run([sbmpd, "loops", a, "--min-length", "0.5", "--max-length", "2", "--top", "0", "--json"])
    j = json.loads(p.stdout)
    loops = j["clips"][0]["loops"]
    check(len(loops) > 0, "loops found")
    mp = json.loads(run([sbmpd, "matchpoints", a, "--json"]).stdout)["cuts"]
    by_pair = {(c["from"], c["to"]): c["cost"] for c in mp}
    for l in loops:
        check(15 <= l["frames"] <= 60, f"loop length within [0.5 s, 2 s]: {l}")
        check(l["frames"] == l["last"] - l["first"] + 1, "length")
        check(by_pair.get((l["last"], l["first"] - 1)) == l["cost"], f"loop {l} is a matchpoints cut")
    costs = [l["cost"] for l in loops]
    check(costs == sorted(costs), "cheapest first")
    top = json.loads(run([sbmpd, "loops", a, "--max-length", "2", "--top", "2", "--json"]).stdout)["clips"][0]["loops"]
    check(top == loops[:2], "--top keeps the best")


def case_compose(sbmpd, work):
    a = synth(sbmpd, work, "a", 150, 20)
    b = synth(sbmpd, work, "b", 90, 0, yaw=40)
    cs = clip_set(work, a, b)
    out, csv = os.path.join(work, "pl.json"), os.path.join(work, "pl.csv")
    p = run([sbmpd, "compose", "--clips", cs, "--script", "start -> walk(>=10s) -> turn", "-o", out, "--csv", csv,
             "--blend-margin", "3"])
    check("meshing:" in p.stdout, "meshing summary printed")
    with open(out) as f:
        pl = json.load(f)
    check(pl["format"] == "sbmpd-playlist" and pl["blend_margin_frames"] == 3, "format")
    per_step = {}
    for e in pl["entries"]:
        per_step[e["step"]] = per_step.get(e["step"], 0) + e["frames"]
    check(per_step["walk"] >= 300, f"walk lasts >= 10 s at 30 fps: {per_step}")
    check(pl["entries"][0]["first"] == 0 and pl["entries"][0]["clip"] == "sw", "starts at the start")
    check(pl["entries"][-1]["clip"] == "turn" and pl["entries"][-1]["last"] == 89, "ends at the end of turn")
    check(pl["total_frames"] == sum(e["frames"] for e in pl["entries"]), "total frames")
    for prev, e in zip(pl["entries"], pl["entries"][1:]):
        if e["transition"] == "cut":
            check(e["cut"]["from_frame"] == prev["last"] and e["cut"]["to_frame"] + 1 == e["first"], "cut joins")
            check(e["cut"]["cost"] < 0.3 and e["blend_in"] <= 3 and prev["blend_out"] <= 3, "cost and margins")
        else:
            check(e["first"] == prev["last"] + 1 and e["clip"] == prev["clip"], "continue is natural")
    with open(csv) as f:
        rows = f.read().splitlines()
    check(len(rows) == len(pl["entries"]) + 1 and rows[0].startswith("event,step,clip"), "CSV rows")
    # Impossible scripts: a one-line error naming the step, no playlist written.
    never = os.path.join(work, "never.json")
    p = run([sbmpd, "compose", "--clips", cs, "--script", "start -> walk(>=10s) -> stop", "-o", never], expect_rc=1)
    one_line_error(p, "unknown step")
    check("step 3 'stop'" in p.stderr, p.stderr)
    # Threshold 0 leaves no cut, so no loop can stretch the walk.
    p = run([sbmpd, "compose", "--clips", cs, "--script", "start -> walk(>=10s)", "--threshold", "0", "-o", never],
            expect_rc=1)
    one_line_error(p, "walk too long without loops", after_search=True)
    check("step 2 'walk(>=10s)'" in p.stderr and "cannot play" in p.stderr, p.stderr)
    check(not os.path.exists(never), "no playlist after a failure")


def case_cost(sbmpd, work):
    a = synth(sbmpd, work, "a", 150, 20)
    b = synth(sbmpd, work, "b", 90, 0, yaw=40)
    cs = clip_set(work, a, b)
    out = os.path.join(work, "pl.json")
    run([sbmpd, "compose", "--clips", cs, "--script", "start -> walk(<=2s)", "-o", out])
    with open(out) as f:
        pl = json.load(f)
    c = json.loads(run([sbmpd, "cost", out, "--cost-per-frame", "2.5", "--json"]).stdout)
    # Independent arithmetic: union of [first - blend_in, last + blend_out] per clip.
    frames = {cl["name"]: cl["frames"] for cl in pl["clips"]}
    used = {n: set() for n in frames}
    for e in pl["entries"]:
        lo = max(0, e["first"] - e["blend_in"])
        hi = min(frames[e["clip"]] - 1, e["last"] + e["blend_out"])
        used[e["clip"]].update(range(lo, hi + 1))
    meshed = sum(len(u) for u in used.values())
    check(c["captured_frames"] == 240 and c["meshed_frames"] == meshed, f"meshed {c['meshed_frames']} vs {meshed}")
    check(abs(c["ratio"] - 240 / meshed) < 1e-12, "ratio")
    check(abs(c["meshed_cost"] - 2.5 * meshed) < 1e-9 and abs(c["captured_cost"] - 600) < 1e-9, "costs")
    check(meshed < 240, "the turn clip is never meshed")
    text = run([sbmpd, "cost", out]).stdout
    check("ratio:" in text, "text output")
    one_line_error(run([sbmpd, "cost", os.path.join(work, "missing.json")], expect_rc=1), "missing playlist")


CASES = {"matchpoints": case_matchpoints, "graph": case_graph, "loops": case_loops, "compose": case_compose,
         "cost": case_cost}


def main(argv):
    sbmpd, work, case = argv[1], argv[2], argv[3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    CASES[case](sbmpd, work)
    print(f"{case}: ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
