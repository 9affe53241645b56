"""End-to-end test of harness/benchmark_shapes (needs Blender; exit 77 = skipped).

  test_benchmark_shapes.py SBMPD_EXE SOURCE_DIR WORK_DIR

Two built-in motions, 20 frames, two body shapes (default and child): each shape's run is a
complete benchmark on exports of its own avatar (the clip.json records the shape, the TGT is on
that shape's mesh, so the two shapes' truths differ), and summary_shapes.json/.md and
plots/shapes.png report exactly the numbers of the per-shape summaries.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

from sbmpd_harness import testing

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
vals = [t["shapes"][sh]["strict all pairs"]["default"] for sh in ("default", "child")]
check(t["over_shapes"]["strict all pairs"]["default"]["worst"] == min(vals)
      and abs(t["over_shapes"]["strict all pairs"]["default"]["mean"] - sum(vals) / 2) < 1e-15,
      "mean and worst over shapes")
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
