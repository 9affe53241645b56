"""End-to-end tests of harness/benchmark (needs Blender; exit 77 = skipped).

  test_benchmark.py builtin SBMPD_EXE SOURCE_DIR WORK_DIR
      three built-in motions (harness/make_motions), 30 frames each, every ablation: checks the
      outputs the issue lists, and that a second run (exports reused) gives identical numbers.
  test_benchmark.py gate SBMPD_EXE SOURCE_DIR WORK_DIR SHARED_DIR
      the CI gate: --quick on SHARED_DIR/mocap; fails when the default all-pairs AUC < 0.95.
"""
import json
import os
import shutil
import subprocess
import sys

import numpy as np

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
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


run1 = os.path.join(work, "run1")
rc = run_bench(motions, run1, "--frames", "30", "--gate", "0")
check(rc == 0, "benchmark exit %d" % rc)
s = json.load(open(os.path.join(run1, "summary.json")))
for k in ("self_similarity", "self_similarity_off_band", "all_pairs"):
    check(s["auc"][k] is not None and 0 <= s["auc"][k] <= 1, "auc.%s = %r" % (k, s["auc"][k]))
for k in ("self_similarity_off_band", "all_pairs"):
    check(k in s["auc_strict"], "auc_strict.%s present" % k)
check(set(s["auc"]["per_clip"]) == {"builtin_walk", "builtin_jump", "builtin_idle"}, "per clip names")
check("cut_precision_strict" in s, "cut_precision_strict key")
for name in ("perfect_noise", "plain_least_squares", "no_alignment", "no_temporal_filter", "ground_truth_landmarks",
             "noise_scale_0", "noise_scale_4", "cameras_8", "cameras_4"):
    check(name in s["ablations"], "ablation %s" % name)
check(s["curves_strict"]["cameras"]["x"] == [53, 24, 12, 8, 4], "camera curve x")
check(s["curves_strict"]["noise"]["x"] == [0.0, 0.5, 1.0, 2.0, 4.0], "noise curve x")
m = s["metadata"]
check(m["seed"] == 1 and m["strict_seed"] == 1 and len(m["clips"]) == 3, "metadata seeds and clips")
check(all(len(c["bvh_sha256"]) == 64 for c in m["clips"]), "clip hashes")
check("git_revision" in m and m["parameters"]["window_m"] == 2, "metadata revision and parameters")
clips = json.load(open(os.path.join(run1, "clips.json")))["clips"]
n = clips[-1]["end"]
check(n == 90, "90 frames in all (%d)" % n)
for rel in ("all_pairs/score.npy", "all_pairs/truth.npy", "strict/score.npy", "strict/truth_m.npy"):
    a = np.load(os.path.join(run1, rel))
    check(a.shape == (n, n), "%s shape %s" % (rel, a.shape))
score = np.load(os.path.join(run1, "all_pairs", "score.npy"))
check(abs(np.nanmax(score) - 1) < 1e-12, "all-pairs score is normalised")
check(np.allclose(score, score.T, equal_nan=True), "all-pairs score is symmetric")
truth_m = np.load(os.path.join(run1, "strict", "truth_m.npy"))
check(np.nanmax(truth_m) > 0.05 and np.nanmin(truth_m) >= 0, "strict truth in metres")
for png in ("plots/roc_poster_pooled.png", "plots/roc_poster_per_clip.png", "plots/roc_strict_ablations.png",
            "plots/auc_vs_noise.png", "plots/auc_vs_cameras.png", "heatmaps/builtin_jump__builtin_walk.png"):
    p = os.path.join(run1, png)
    check(os.path.exists(p) and open(p, "rb").read(4) == b"\x89PNG", "%s written" % png)
md = open(os.path.join(run1, "summary.md")).read()
check("0.988" in md and "0.972" in md, "summary.md shows the poster's numbers")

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

if failures:
    sys.exit("%d check(s) failed (outputs kept in %s)" % (len(failures), work))
shutil.rmtree(work, ignore_errors=True)
print("ok")
