"""End-to-end tests of harness/benchmark (needs Blender; exit 77 = skipped).

  test_benchmark.py builtin SBMPD_EXE SOURCE_DIR WORK_DIR
      three built-in motions (harness/make_motions), 30 frames each, every ablation: checks the
      outputs the issue lists, AUC floors, summary.md against summary.json, that a second run
      (exports reused) gives identical numbers, and that a third (--config with another
      min_confidence, --window 3) changes the detector but not the ground truth.
  test_benchmark.py gate SBMPD_EXE SOURCE_DIR WORK_DIR SHARED_DIR
      the CI gate: --quick on SHARED_DIR/mocap; fails when the default all-pairs AUC < 0.95.
"""
import json
import os
import shutil
import subprocess
import sys
import tomllib

import numpy as np

from sbmpd_harness import skeleton_io, testing

mode, exe, source, work_base = sys.argv[1:5]
# A work folder of its own per run (several ctest runs may share one build tree); removed on success.
work = os.path.join(work_base, "run-%d" % os.getpid())
if shutil.which("blender") is None:
    print("blender not installed: skipped")
    sys.exit(77)
bench = os.path.join(source, "harness", "benchmark")


def run_bench(mocap, out, *extra):
    cmd = [sys.executable, bench, "--mocap", mocap, "--out", out, "--sbmpd", exe,
           "--exports", os.path.join(work, "exports")] + list(extra)
    print("+", " ".join(cmd), flush=True)
    return subprocess.run(cmd).returncode


if mode == "gate":
    shared = sys.argv[5]
    mocap = os.path.join(shared, "mocap")
    if not os.path.isdir(mocap):
        print("%s: not present (fresh clone): skipped" % mocap)
        sys.exit(77)
    os.makedirs(work, exist_ok=True)
    rc = run_bench(mocap, os.path.join(work, "run"), "--quick")
    s = json.load(open(os.path.join(work, "run", "summary.json")))
    print("all pairs AUC (poster) %.4f, strict %.4f; gate %s" % (
        s["auc"]["all_pairs"], s["auc_strict"]["all_pairs"], "passed" if s["gate"]["passed"] else "FAILED"))
    if rc == 0:
        shutil.rmtree(work, ignore_errors=True)
    sys.exit(rc)

# builtin
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
motions = os.path.join(work, "motions")
subprocess.run([sys.executable, os.path.join(source, "harness", "make_motions"), "--out", motions,
                "--only", "builtin_walk", "builtin_jump", "builtin_idle"], check=True)
check = testing.Checks()


run1 = os.path.join(work, "run1")
rc = run_bench(motions, run1, "--frames", "30", "--gate", "0")
check(rc == 0, "benchmark exit %d" % rc)
s = json.load(open(os.path.join(run1, "summary.json")))
# Floors, from measurement (this run, 3 clips x 30 frames, seeds 1/1; deterministic): default
# poster all pairs 0.9993, self 0.9981, self off band 0.9944; strict all pairs 0.9994. What they
# catch, measured in the same run: no alignment gives 0.887 (poster) / 0.719 (strict) all pairs,
# plain least squares a poster self off band of 0.953; a broken filter, truth or ROC falls further.
floors = {("auc", "all_pairs"): 0.98, ("auc", "self_similarity"): 0.98, ("auc", "self_similarity_off_band"): 0.97,
          ("auc_strict", "all_pairs"): 0.98}
for (group, k), floor in floors.items():
    v = s[group][k]
    check(v is not None and v >= floor, "%s.%s = %r >= %g" % (group, k, v, floor))
ab = s["ablations"]
check(s["auc_strict"]["all_pairs"] - ab["no_alignment"]["auc_strict"]["all_pairs"] > 0.1,
      "alignment matters under the strict protocol (%r vs %r)" % (s["auc_strict"]["all_pairs"],
                                                                   ab["no_alignment"]["auc_strict"]["all_pairs"]))
check(s["auc"]["self_similarity_off_band"] > ab["plain_least_squares"]["auc"]["self_similarity_off_band"],
      "robust triangulation beats plain least squares off band")
check(set(s["auc"]["per_clip"]) == {"builtin_walk", "builtin_jump", "builtin_idle"}, "per clip names")
check("cut_precision_strict" in s, "cut_precision_strict key")
for name in ("perfect_noise", "plain_least_squares", "no_alignment", "no_temporal_filter", "ground_truth_landmarks",
             "noise_scale_0", "noise_scale_4", "cameras_8", "cameras_4"):
    check(name in ab, "ablation %s" % name)
check(s["curves_strict"]["cameras"]["x"] == [53, 24, 12, 8, 4], "camera curve x")
check(s["curves_strict"]["noise"]["x"] == [0.0, 0.5, 1.0, 2.0, 4.0], "noise curve x")
check(s["curves_strict"]["noise"]["auc_strict"]["all_pairs"][2] == s["auc_strict"]["all_pairs"],
      "the noise curve's x = 1 point is the default")
m = s["metadata"]
check(m["seed"] == 1 and m["strict_seed"] == 1 and len(m["clips"]) == 3, "metadata seeds and clips")
check(all(len(c["bvh_sha256"]) == 64 for c in m["clips"]), "clip hashes")
cfg = tomllib.load(open(os.path.join(source, "sbmpd.toml"), "rb"))
check("git_revision" in m and m["parameters"]["window_m"] == cfg["similarity"]["window_m"]
      and m["parameters"]["truth_window_m"] == cfg["evaluation"]["tgt_window_m"]
      and m["parameters"]["min_confidence"] == cfg["triangulation"]["min_confidence"], "metadata parameters = sbmpd.toml")
# The joint weights: the default set is the config's, the other of uniform / body-surface is an
# ablation with its own cut precision (a different detector: its AUCs differ).
weights = cfg["similarity"]["joint_weights"]
other = "body_surface" if weights == "uniform" else "uniform"
check(m["parameters"]["joint_weights"] == weights, "metadata joint weights = sbmpd.toml")
for name in ("%s_weights" % other, "ground_truth_landmarks_%s_weights" % other):
    check(name in ab, "ablation %s" % name)
w = ab.get("%s_weights" % other, {})
check(w.get("auc_strict", {}).get("all_pairs") not in (None, s["auc_strict"]["all_pairs"])
      and isinstance(w.get("cuts_strict", {}).get("cuts"), int) and "cut_precision_strict" in w,
      "the %s weights are scored as their own detector, with their own cuts (%r)" % (other, w))
clips = json.load(open(os.path.join(run1, "clips.json")))["clips"]
n = sum(c["frames"] for c in clips)
check(n == 90, "90 frames in all (%d)" % n)
for rel in ("all_pairs/score.npy", "all_pairs/truth.npy", "strict/score.npy", "strict/truth_m.npy"):
    a = np.load(os.path.join(run1, rel))
    check(a.shape == (n, n), "%s shape %s" % (rel, a.shape))
score = np.load(os.path.join(run1, "all_pairs", "score.npy"))
check(abs(np.nanmax(score) - 1) < 1e-12, "all-pairs score is normalised")
check(np.allclose(score, score.T, equal_nan=True), "all-pairs score is symmetric")
truth_m = np.load(os.path.join(run1, "strict", "truth_m.npy"))
check(np.nanmax(truth_m) > 0.05 and np.nanmin(truth_m) >= 0, "strict truth in metres")
for protocol in ("poster", "strict"):
    for kind in ("pooled", "per_clip", "ablations"):
        pngs = "plots/roc_%s_%s.png" % (protocol, kind)
        p = os.path.join(run1, pngs)
        check(os.path.exists(p) and open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n", "%s written" % pngs)
    check(not os.path.exists(os.path.join(run1, "roc", "default_%s" % protocol, "roc.png")),
          "sbmpd roc writes numbers only (the benchmark draws the plots)")
for png in ("plots/auc_vs_noise.png", "plots/auc_vs_cameras.png", "heatmaps/builtin_jump__builtin_walk.png"):
    p = os.path.join(run1, png)
    check(os.path.exists(p) and open(p, "rb").read(8) == b"\x89PNG\r\n\x1a\n", "%s written" % png)


def table_rows(md, first_cell):
    """The cells of summary.md table rows whose first cell is `first_cell`."""
    return [[c.strip() for c in line.strip().strip("|").split("|")] for line in md.splitlines()
            if line.startswith("| %s |" % first_cell)]


def same(cell, value):
    return cell == ("—" if value is None else "%.4f" % value)


md = open(os.path.join(run1, "summary.md")).read()
poster_rows = table_rows(md, "all pairs")
check(len(poster_rows) == 2 and poster_rows[0][1] == "0.972" and same(poster_rows[0][2], s["auc"]["all_pairs"])
      and same(poster_rows[1][1], s["auc_strict"]["all_pairs"]), "summary.md all-pairs rows = summary.json")
row = table_rows(md, "self-similarity (pooled)")
check(len(row) == 1 and row[0][1] == "0.988" and same(row[0][2], s["auc"]["self_similarity"]),
      "summary.md self-similarity row = summary.json")
for c in m["clips"]:
    row = table_rows(md, c["name"])
    want = [str(c["frames"]), s["auc"]["per_clip"].get(c["name"]), s["auc"]["per_clip_off_band"].get(c["name"]),
            s["auc_strict"]["per_clip_off_band"].get(c["name"])]
    check(len(row) == 1 and row[0][1] == want[0] and all(same(a, b) for a, b in zip(row[0][2:], want[1:])),
          "summary.md row of %s = summary.json (%s)" % (c["name"], row))
for name, a in ab.items():
    row = table_rows(md, name)
    want = [a.get("auc", {}).get("self_similarity"), a.get("auc", {}).get("all_pairs"),
            a["auc_strict"]["self_similarity_off_band"], a["auc_strict"]["all_pairs"]]
    check(len(row) == 1 and all(same(x, y) for x, y in zip(row[0][1:], want)),
          "summary.md ablation row %s = summary.json (%s)" % (name, row))

# The skin of avatar.glb, evaluated by `sbmpd tgt --from-glb`, gives the same TGT as vertices.npy
# (its vertex order and seam duplicates differ, which the mean over vertices barely notices).
clip_dir = os.path.join(work, "exports", "poster_openpose", "builtin_walk")
tg = {}
for label, extra in (("npy", []), ("glb", ["--from-glb"])):
    out = os.path.join(work, "tgt_%s_m.npy" % label)
    p = subprocess.run([exe, "tgt", clip_dir, "--window", "2", "-o", os.path.join(work, "tgt_%s.npy" % label),
                        "--metres", out, "-q"] + extra, capture_output=True, text=True)
    check(p.returncode == 0, "tgt %s: %s" % (label, p.stderr.strip()))
    tg[label] = np.load(out) if p.returncode == 0 else None
if tg["npy"] is not None and tg["glb"] is not None:
    d = np.abs(tg["npy"] - tg["glb"]).max()
    print("TGT from avatar.glb vs vertices.npy: max difference %.4f m (max TGT %.3f m)" % (d, tg["npy"].max()))
    check(tg["npy"].shape == tg["glb"].shape and d < 0.003, "glb TGT within 3 mm of the npy TGT (%g)" % d)

# Determinism: same inputs and seeds, exports reused, the same numbers.
run2 = os.path.join(work, "run2")
rc = run_bench(motions, run2, "--frames", "30", "--gate", "0", "--no-ablations")
s2 = json.load(open(os.path.join(run2, "summary.json")))
check(rc == 0 and s2["auc"] == s["auc"] and s2["auc_strict"] == s["auc_strict"],
      "second run gives identical AUCs")
check(np.array_equal(np.load(os.path.join(run2, "all_pairs", "score.npy")), score, equal_nan=True),
      "second run gives an identical score matrix")

# A study config and a swept detector window: the config's triangulation setting reaches
# `sbmpd triangulate` (and the metadata), the detector's m moves, the ground truth's m does not.
study = os.path.join(work, "study.toml")
with open(study, "w") as f:
    f.write("[triangulation]\nmin_confidence = 0.6\n")
run3 = os.path.join(work, "run3")
rc = run_bench(motions, run3, "--frames", "30", "--gate", "0", "--no-ablations", "--window", "3", "--config", study)
s3 = json.load(open(os.path.join(run3, "summary.json")))
p3 = s3["metadata"]["parameters"]
check(rc == 0 and p3["min_confidence"] == 0.6 and p3["window_m"] == 3 and p3["truth_window_m"] == 2,
      "run 3 metadata: %r" % {k: p3.get(k) for k in ("min_confidence", "window_m", "truth_window_m")})
check(np.array_equal(np.load(os.path.join(run3, "all_pairs", "truth.npy")),
                     np.load(os.path.join(run1, "all_pairs", "truth.npy")), equal_nan=True),
      "the ground truth keeps the method's m when the detector's window is swept")
check(not np.array_equal(np.load(os.path.join(run3, "all_pairs", "score.npy")), score, equal_nan=True),
      "the detector's score moves with --window 3")
skel = "skeletons/poster_openpose_triangulated/builtin_walk.csv"
views = {}
for label, r in (("0.3", run1), ("0.6", run3)):
    t = skeleton_io.read_skeleton(os.path.join(r, skel))
    views[label] = np.nansum([t.column(c) for c in t.columns if c.endswith("_views")])
check(views["0.6"] < 0.9 * views["0.3"], "min_confidence 0.6 drops views (%s)" % views)

if check.done(kept=work):
    sys.exit(1)
shutil.rmtree(work, ignore_errors=True)
print("ok")
