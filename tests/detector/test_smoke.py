#!/usr/bin/python3
"""CI smoke test of the real detector: renders -> harness/detect -> sbmpd triangulate.

Usage: test_smoke.py SOURCE_DIR WORK_DIR SBMPD_EXE. Exports the built-in walk (16 frames) with
renders of 4 tower cameras (one per tower 90 degrees apart, different heights) at frames 0 and 15,
detects, triangulates and compares with the true landmarks. The bounds are measured values
(docs/detector.md "Smoke test") with a margin; failing any raises."""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

SOURCE, WORK, SBMPD = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
sys.path.insert(0, os.path.join(SOURCE, "harness"))
from sbmpd_harness import detector  # noqa: E402
from sbmpd_harness.testing import check  # noqa: E402

CAMERAS = "cam_01,cam_14,cam_27,cam_38"
FRAMES = "0,15"
# Measured on this render look and map (docs/detector.md "Tests"): median 0.0171, p90 0.0401,
# detected 0.993, no swaps, 3D median 0.0325 m; bound = measured + margin.
MAX_MEDIAN_2D = 0.03     # visible joints, fraction of person height
MAX_P90_2D = 0.07
MIN_DETECTED = 0.9       # visible joints (of those the map can give) with confidence >= 0.3
MAX_MEDIAN_3D_M = 0.05
MAX_SWAP_RATE = 0.25     # at most 2 of the 8 views


t0 = time.time()
os.makedirs(WORK, exist_ok=True)
work = tempfile.mkdtemp(prefix="run-", dir=WORK)
bvh_dir = os.path.join(work, "motions")
subprocess.run([sys.executable, os.path.join(SOURCE, "harness", "make_motions"), "--out", bvh_dir,
                "--only", "builtin_walk"], check=True, stdout=subprocess.DEVNULL)
clip = os.path.join(work, "clip")
timing = detector.export_with_renders(os.path.join(bvh_dir, "builtin_walk.bvh"), clip, 16, CAMERAS + ":" + FRAMES)
check(timing["images"] == 8, "8 renders (%.1f renders/s per core)" % timing["renders_per_s_per_core"])
t1 = time.time()

out = os.path.join(work, "detected")
calib = os.path.join(clip, "calibration.toml")
stats = os.path.join(work, "stats.json")
detector.detect(os.path.join(clip, "renders"), out, calib, workers=2, stats=stats, quiet=True)
st = json.load(open(stats))
check(st["images"] == 8 and st["persons"] == 8, "detector found the person in all 8 views (%.2f images/s per core)"
      % st["images_per_s_per_core"])
files = sorted(os.path.join(c, f) for c in os.listdir(out) if os.path.isdir(os.path.join(out, c))
               for f in os.listdir(os.path.join(out, c)))
check(len(files) == 8 and all(f.endswith("_keypoints.json") for f in files), "one JSON per image, keypoints layout")

# Resumable: a second run detects nothing; a removed file is detected again, identically.
detector.detect(os.path.join(clip, "renders"), out, calib, workers=2, stats=stats, quiet=True)
check(json.load(open(stats))["images"] == 0, "rerun skips the 8 complete files")
victim = os.path.join(out, files[3])
before = open(victim, "rb").read()
os.unlink(victim)
with open(os.path.join(out, files[5]), "w") as f:
    f.write('{"version":1.3,"people":[{"pose_keypoints_2d":[1,2')   # a truncated file is redone
detector.detect(os.path.join(clip, "renders"), out, calib, workers=1, stats=stats, quiet=True)
check(json.load(open(stats))["images"] == 2, "rerun redoes the removed and the truncated file")
check(open(victim, "rb").read() == before, "same bytes with 1 worker as with 2 (deterministic)")

ev = detector.evaluate(clip, out)
v = ev["visible"]
print("measured: views %d, person %.3f, detected %.3f, median %.4f, p90 %.4f, swap %.3f"
      % (ev["views"], ev["person_found_rate"], v["detected_rate"], v["median"], v["p90"], ev["swap_rate_per_view"]))
check(v["detected_rate"] >= MIN_DETECTED, "visible joints detected %.3f >= %.2f" % (v["detected_rate"], MIN_DETECTED))
check(v["median"] <= MAX_MEDIAN_2D, "median 2D error %.4f <= %.3f of height" % (v["median"], MAX_MEDIAN_2D))
check(v["p90"] <= MAX_P90_2D, "p90 2D error %.4f <= %.3f of height" % (v["p90"], MAX_P90_2D))
check(ev["swap_rate_per_view"] <= MAX_SWAP_RATE, "left/right swapped views %.3f <= %.2f" % (ev["swap_rate_per_view"], MAX_SWAP_RATE))
check(ev["joints_never_detected"] == ["LSmallToe", "RSmallToe"], "only the small toes are never given")

skel = os.path.join(work, "detected.csv")
p = subprocess.run([SBMPD, "triangulate", "--calib", calib, "--keypoints", out, "-o", skel],
                   stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
check(p.returncode == 0, "sbmpd triangulate reads the detector's JSON (%s)" % (p.stderr.strip().splitlines() or [""])[-1])
d3 = detector.compare_3d(clip, skel)
print("measured: 3D median %.4f m, p90 %.4f m, max %.4f m over %d joints" % (d3["median_m"], d3["p90_m"], d3["max_m"], d3["joints"]))
check(d3["frames"] == [0, 15], "triangulated frames 0 and 15")
check(d3["joints"] >= 2 * 19, "at least 19 joints per frame triangulated (%d)" % d3["joints"])
check(d3["median_m"] <= MAX_MEDIAN_3D_M, "3D median error %.4f <= %.2f m" % (d3["median_m"], MAX_MEDIAN_3D_M))
shutil.rmtree(work, ignore_errors=True)
print("test_smoke: OK (export+render %.1f s, detect and checks %.1f s)" % (t1 - t0, time.time() - t1))
