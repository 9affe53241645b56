#!/usr/bin/python3
"""CI smoke test of the benchmark's detector mode (harness/benchmark --detector, docs/detector.md).

Usage: test_bench.py SOURCE_DIR WORK_DIR SBMPD_EXE. Two built-in clips (walk, jump), the first
FRAMES frames, CAMERAS cameras rendered and detected under both protocols, no ablations. Checks:
the three columns exist under both protocols with all-pairs AUCs above floors set from measured
values, and the report's fields agree with each other (sweep, differences, summary.md); the camera
sweep and the 3D joint errors are there (the real detector's 3D error is centimetres, the projected openpose-like
one millimetres: renders and projections are not mixed up); summary.md shows the section; a
second run reuses every export and detection (command cache) and gives byte-identical summary
numbers and detections."""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import time

from sbmpd_harness import testing  # (harness/ on PYTHONPATH)

SOURCE, WORK, SBMPD = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
FRAMES, CAMERAS = 6, 3
check = testing.Checks()


def bench(out):
    cmd = [sys.executable, os.path.join(SOURCE, "harness", "benchmark"), "--mocap", motions, "--out", out,
           "--sbmpd", SBMPD, "--exports", os.path.join(WORK, "exports"), "--frames", str(FRAMES), "--detector",
           "--cameras", str(CAMERAS), "--no-ablations", "--gate", "0", "--jobs", "2"]
    t = time.time()
    p = subprocess.run(cmd, stderr=subprocess.PIPE, text=True)
    sys.stderr.write(p.stderr[-3000:])
    check(p.returncode == 0, "benchmark --detector exit %d (%.0f s)" % (p.returncode, time.time() - t))
    if p.returncode != 0:
        sys.exit(1)
    return p.stderr


def detections_digest(run):
    h = hashlib.sha256()
    base = os.path.join(run, "detected")
    for root, dirs, files in os.walk(base):
        dirs.sort()
        for f in sorted(files):
            if f.endswith("_keypoints.json"):
                h.update(os.path.relpath(os.path.join(root, f), base).encode())
                h.update(open(os.path.join(root, f), "rb").read())
    return h.hexdigest()


def watched(run):
    """The render exports' clip.json and every detect run's stats file (rewritten by a new run)."""
    out = []
    for root, _, files in os.walk(os.path.join(WORK, "exports")):
        if "_render_" in root and "clip.json" in files:
            out.append(os.path.join(root, "clip.json"))
    for root, _, files in os.walk(os.path.join(run, "detected")):
        out += [os.path.join(root, f) for f in files if f == "detect_stats.json"]
    return sorted(out)


shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
motions = os.path.join(WORK, "motions")
subprocess.run([sys.executable, os.path.join(SOURCE, "harness", "make_motions"), "--out", motions,
                "--only", "builtin_walk", "builtin_jump"], check=True, stdout=subprocess.DEVNULL)
run1 = os.path.join(WORK, "run1")
# Argument errors: one line, exit 2, nothing written.
for extra, want in ((["--cameras", "3"], "--cameras needs --detector"),
                    (["--detector"], "give --frames N"),
                    (["--detector", "--frames", "4", "--cameras", "99"], "--cameras must be in 1..53"),
                    (["--detector", "--frames", "4", "--only", "nosuch"], "no clip nosuch (--only)")):
    out = os.path.join(WORK, "bad")
    p = subprocess.run([sys.executable, os.path.join(SOURCE, "harness", "benchmark"), "--mocap", motions, "--out", out,
                        "--sbmpd", SBMPD] + extra, capture_output=True, text=True)
    last = p.stderr.strip().splitlines()[-1] if p.stderr.strip() else ""
    check(p.returncode == 2 and want in last and not os.path.exists(os.path.join(out, "summary.json")),
          "%s: exit %d, '%s'" % (" ".join(extra), p.returncode, last))
bench(run1)
s = json.load(open(os.path.join(run1, "summary.json")))
d = s.get("detector")
check(d is not None, "summary.json has a detector section")
if d is None:
    sys.exit(1)
commands = [e["command"] for e in s["metadata"]["exports"].values()]
check(commands and not any(" /" in c or c.startswith("/") for c in commands),
      "no machine path in the exports' commands (published results are committed)")
columns = ("openpose_like", "detector_fit", "real_detector")
check(sorted(d["columns"]) == sorted(columns), "three columns: %s" % sorted(d["columns"]))
# All-pairs AUC floors from the measured values (2 clips x 6 frames x 3 cameras, seeded noise, a
# deterministic detector): openpose-like 1.0 / 1.0 (poster / strict), detector-fit 0.8894 / 0.8677,
# real detector 1.0 / 1.0; the floors leave 0.05 below 1 and about 0.07 below detector-fit.
FLOORS = {"openpose_like": 0.95, "detector_fit": 0.80, "real_detector": 0.95}
for c in columns:
    for p in ("poster", "strict"):
        a = d["columns"][c][p]["all_pairs"]
        check(a is not None and FLOORS[c] <= a <= 1.0, "%s %s all-pairs AUC %s in [%.2f, 1]" % (c, p, a, FLOORS[c]))
# The report's fields agree: the sweep at N cameras is the column, the difference is the columns',
# summary.md's table shows summary.json's numbers.
md = open(os.path.join(run1, "summary.md")).read()
for p, k, label in (("poster", "all_pairs", "poster all pairs"), ("strict", "all_pairs", "strict all pairs"),
                    ("poster", "self_similarity", "poster self-similarity")):
    fit, real = d["columns"]["detector_fit"][p][k], d["columns"]["real_detector"][p][k]
    check(d["detector_fit_minus_real"][p][k] == fit - real, "detector-fit - real (%s %s) = %r" % (p, k, fit - real))
    row = "| %s | %s | %+.4f |" % (label, " | ".join("%.4f" % d["columns"][c][p][k] for c in columns), fit - real)
    check(row in md.splitlines(), "summary.md row %r" % row)
for c in columns:
    check(all(d["cameras_sweep"][c][str(CAMERAS)][p] == d["columns"][c][p]["all_pairs"] for p in ("poster", "strict")),
          "%s: the camera sweep at %d cameras is the column's AUC" % (c, CAMERAS))
check(all(list(d["cameras_sweep"][c]) == [str(CAMERAS)] for c in columns),
      "camera sweep: the %d rendered cameras (no smaller count of the benchmark's)" % CAMERAS)
e = d["joint_error_3d"]
real, proj = e["real_detector"]["strict"]["median_m"], e["openpose_like"]["strict"]["median_m"]
# Measured: the real detector on renders 3-4 cm (docs/detector.md), openpose-like with 3 views a few mm.
check(real is not None and 0.01 < real < 0.08, "real detector 3D median %.4f m in (0.01, 0.08)" % (real or -1))
check(proj is not None and proj < real, "projected openpose-like 3D median %.4f m below the real detector's" % (proj or -1))
for c in columns:
    for p in ("poster", "strict"):
        x = e[c][p]
        check(sorted(x["per_clip"]) == ["builtin_jump", "builtin_walk"]
              and sum(v["frames"] for v in x["per_clip"].values()) == x["frames"] == 2 * FRAMES
              and 0 <= x["mirrored_frames"] <= x["frames"] and 0 <= x["frames_above_10cm"] <= x["frames"]
              and x["p95_m"] >= x["median_m"],
              "%s %s: 3D error per clip and pooled (%d frames, %d above 10 cm, %d mirrored)"
              % (c, p, x["frames"], x["frames_above_10cm"], x["mirrored_frames"]))
sw = d["swaps"]
binned = sum(b["views"] for b in sw["by_angle"]["angle_bins"]) + sw["by_angle"]["overhead"]["views"]
lb = sw["labelling"]
check(binned == sw["views_judged"] <= 2 * 2 * FRAMES * CAMERAS and sw["views_swapped"] <= sw["views_judged"],
      "swaps by viewing angle cover the %d judged views (%d swapped)" % (sw["views_judged"], sw["views_swapped"]))
check(lb["flagged_swapped"] + lb["false_flags"] <= lb["flagged"] and lb["missed"] <= sw["views_swapped"]
      and lb["flagged_swapped"] + lb["missed"] == sw["views_swapped"],
      "view labelling counts: %s" % lb)
r = d["rates"]
check(r["images"] == 2 * 2 * FRAMES * CAMERAS and r["detections"] == r["images"],
      "%d images detected (2 clips x 2 protocols x %d frames x %d cameras)" % (r["detections"], FRAMES, CAMERAS))
check("## Real detector on renders" in md and "real detector on renders" in md, "summary.md has the detector table")
check("The view labelling of `sbmpd triangulate`" in md and "| angle | views | swapped | rate |" in md
      and "frames with a mean joint error > 10 cm" in md, "summary.md has the swaps, the labelling and the 3D error rows")
check(os.path.isfile(os.path.join(run1, "plots", "auc_vs_cameras_detector.png")), "AUC vs cameras plot")

# Rerun in the same folder: the exports (export_batch's cache) and the detections (the command
# cache in RUN/.tasks/) are not made again, and the numbers are the same.
digest1 = detections_digest(run1)
stamps = {p: os.stat(p).st_mtime_ns for p in watched(run1)}
bench(run1)
s2 = json.load(open(os.path.join(run1, "summary.json")))
check(s2["detector"]["columns"] == d["columns"] and s2["detector"]["cameras_sweep"] == d["cameras_sweep"]
      and s2["detector"]["joint_error_3d"] == d["joint_error_3d"] and s2["detector"]["swaps"] == d["swaps"],
      "rerun: identical detector numbers")
check(detections_digest(run1) == digest1, "rerun: identical detections")
check(stamps == {p: os.stat(p).st_mtime_ns for p in watched(run1)},
      "rerun: no render export or detection made again (%d files unchanged)" % len(stamps))

# Over seeds (harness/detector_seeds) in the same folder: the renders and detections are made once
# (perfect exports always take seed 1), the real detector's AUCs are the same for every seed, and
# the seeds summary is written and published.
cmd = [sys.executable, os.path.join(SOURCE, "harness", "detector_seeds"), "--seeds", "1", "2", "--publish",
       os.path.join(WORK, "pub"), "--", "--mocap", motions, "--out", run1, "--sbmpd", SBMPD, "--exports",
       os.path.join(WORK, "exports"), "--frames", str(FRAMES), "--detector", "--cameras", str(CAMERAS),
       "--no-ablations", "--gate", "0", "--jobs", "2"]
p = subprocess.run(cmd, capture_output=True, text=True)
check(p.returncode == 0, "detector_seeds --seeds 1 2: exit %d %s" % (p.returncode, p.stderr.strip().splitlines()[-1:]))
if p.returncode == 0:
    a = json.load(open(os.path.join(WORK, "pub", "seeds.json")))
    real = a["columns"]["real_detector"]["strict"]["all_pairs"]
    check(a["seeds"] == [1, 2] and real["min"] == real["max"] and len(real["per_seed"]) == 2,
          "seeds summary: real detector the same for both seeds (%s)" % real["per_seed"])
    fit = a["detector_fit_minus_real"]["poster"]["all_pairs"]
    check(abs(fit["mean"] - sum(fit["per_seed"]) / 2) < 1e-12, "detector-fit - real averaged over the seeds")
    check(os.path.isfile(os.path.join(run1, "seeds", "seed_2.json")) and "| strict all pairs |" in
          open(os.path.join(WORK, "pub", "seeds.md")).read(), "per-seed summaries and seeds.md")
    check(detections_digest(run1) == digest1 and stamps == {q: os.stat(q).st_mtime_ns for q in watched(run1)},
          "seeds: no render export or detection made again")
bad = subprocess.run([sys.executable, os.path.join(SOURCE, "harness", "detector_seeds"), "--seeds", "1", "--",
                      "--mocap", motions, "--out", run1, "--detector", "--seed", "3"], capture_output=True, text=True)
check(bad.returncode == 2 and "no --seed" in bad.stderr, "detector_seeds refuses --seed among the benchmark's arguments")
status = check.done(kept=WORK)
if status == 0:
    shutil.rmtree(WORK, ignore_errors=True)
sys.exit(status)
