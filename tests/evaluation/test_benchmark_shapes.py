"""End-to-end test of harness/benchmark_shapes (needs Blender; exit 77 = skipped).

  test_benchmark_shapes.py SBMPD_EXE SOURCE_DIR WORK_DIR

Two built-in motions, 20 frames, two body shapes (default and child): each shape's run is a
complete benchmark on exports of its own avatar (the clip.json records the shape, the TGT is on
that shape's mesh, so the two shapes' truths differ), and summary_shapes.json/.md and
plots/shapes.png report exactly the numbers of the per-shape summaries; the matrices' shapes, the
exports' avatars and statures, and the AUCs against a floor under the measured values.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

from sbmpd_harness import config, testing

exe, source, work_base = sys.argv[1:4]
if shutil.which("blender") is None:
    print("blender not installed: skipped")
    sys.exit(77)
work = testing.run_folder(work_base)
check = testing.Checks()


motions = os.path.join(work, "motions")
subprocess.run([sys.executable, os.path.join(source, "harness", "make_motions"), "--out", motions,
                "--only", "builtin_walk", "builtin_jump"], check=True)
run = os.path.join(work, "run")
cmd = [sys.executable, os.path.join(source, "harness", "benchmark_shapes"), "--mocap", motions, "--out", run,
       "--shapes", "default,child", "--frames", "20", "--sbmpd", exe, "--exports", os.path.join(work, "exports")]
p = subprocess.run(cmd + ["--shapes", "default,giant"], capture_output=True, text=True)
check(p.returncode == 2 and "unknown shape 'giant'" in p.stderr, "unknown shape is refused: %r" % p.stderr[-200:])
p = subprocess.run(cmd)
check(p.returncode == 0, "benchmark_shapes exits 0")
t = json.load(open(os.path.join(run, "summary_shapes.json")))
check(list(t["shapes"]) == ["default", "child"], "both shapes reported in order")
truth = {}
for shape in ("default", "child"):
    s = json.load(open(os.path.join(run, shape, "summary.json")))
    check(s["metadata"]["parameters"]["avatar"] == shape, "%s: the run records its avatar" % shape)
    row = t["shapes"][shape]
    check(row["poster all pairs"]["default"] == s["auc"]["all_pairs"]
          and row["strict all pairs"]["default"] == s["auc_strict"]["all_pairs"]
          and row["poster self (pooled)"]["default"] == s["auc"]["self_similarity"],
          "%s: the shape table holds the run's own AUCs" % shape)
    other = "%s_weights" % t["weights"]["other"].replace("-", "_")
    check(row["strict all pairs"]["other"] == s["ablations"][other]["auc_strict"]["all_pairs"],
          "%s: the other weights' column is the run's %s ablation" % (shape, other))
    truth[shape] = np.load(os.path.join(run, shape, "strict", "truth_m.npy"))
check(truth["default"].shape == truth["child"].shape and not np.allclose(truth["default"], truth["child"]),
      "the two shapes' ground truths differ (each on its own mesh)")
for shape in ("default", "child"):
    score = np.load(os.path.join(run, shape, "strict", "score.npy"))
    # 2 clips x 20 frames; the TGT in metres is a symmetric distance with a zero diagonal.
    check(truth[shape].shape == score.shape == (40, 40), "%s: 40 x 40 truth and score (%s, %s)"
          % (shape, truth[shape].shape, score.shape))
    check(np.array_equal(truth[shape], truth[shape].T) and not np.diagonal(truth[shape]).any()
          and np.nanmin(truth[shape]) >= 0, "%s: the truth is symmetric, >= 0, 0 on the diagonal" % shape)
# Each shape's exports are of its own avatar: rest stature 1.75 m (default) and 1.25 m (child) as
# measured (1.749991, 1.25; rigs/avatar.json), 20 frames each, under both protocols.
for shape, folder, stature in (("default", "", 1.75), ("child", "avatar-child", 1.25)):
    for protocol in ("poster_openpose", "strict_openpose"):
        for clip in ("builtin_walk", "builtin_jump"):
            c = json.load(open(os.path.join(work, "exports", folder, protocol, clip, "clip.json")))
            check(c["avatar"]["shape"] == shape and abs(c["avatar"]["rest_m"]["height_m"] - stature) < 0.01
                  and c["frames"] == 20, "%s/%s/%s: avatar %s, rest %.3f m, %d frames"
                  % (shape, protocol, clip, c["avatar"]["shape"], c["avatar"]["rest_m"]["height_m"], c["frames"]))
# The table: the study's weights against uniform; the six measures; every AUC at or above 0.98 (the
# lowest measured is 0.9969: child, poster all pairs, uniform); no cut precision without labels.
cfg = config.load()
check(t["weights"] == {"default": cfg["similarity"]["joint_weights"], "other": "uniform"},
      "weights: the study's %s against uniform (%s)" % (cfg["similarity"]["joint_weights"], t["weights"]))
measures = ["poster self (pooled)", "poster self (mean of clips)", "poster all pairs", "strict self off band",
            "strict all pairs", "cut precision"]
for shape in ("default", "child"):
    row = t["shapes"][shape]
    check(list(row) == measures, "%s: the six measures in order (%s)" % (shape, list(row)))
    aucs = [row[m][w] for m in measures[:-1] for w in ("default", "other")]
    check(all(isinstance(a, float) and 0.98 <= a <= 1.0 for a in aucs), "%s: AUCs in [0.98, 1] (lowest %s)"
          % (shape, min(aucs)))
    check(row["cut precision"] == {"default": None, "other": None}, "%s: no cut precision (no labels)" % shape)
for m in measures[:-1]:
    for w in ("default", "other"):
        vals = [t["shapes"][sh][m][w] for sh in ("default", "child")]
        check(t["over_shapes"][m][w]["worst"] == min(vals) and abs(t["over_shapes"][m][w]["mean"] - sum(vals) / 2) < 1e-15,
              "%s, %s weights: mean and worst over shapes" % (m, w))
md = open(os.path.join(run, "summary_shapes.md")).read()
for shape in ("default", "child"):
    line = [ln for ln in md.splitlines() if ln.startswith("| %s |" % shape)]
    cell = "%.4f" % t["shapes"][shape]["poster all pairs"]["default"]
    check(len(line) == 1 and cell in line[0], "summary_shapes.md row of %s shows its numbers" % shape)
png = os.path.join(run, "plots", "shapes.png")
check(os.path.exists(png) and open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n", "plots/shapes.png written")
if check.done(kept=work):
    sys.exit(1)
shutil.rmtree(work, ignore_errors=True)
