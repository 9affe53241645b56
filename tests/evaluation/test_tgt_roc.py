"""End-to-end test of `sbmpd tgt` and `sbmpd roc` on a synthetic capture (no Blender).

  test_tgt_roc.py SBMPD_EXE SOURCE_DIR WORK_DIR

The capture comes from `sbmpd synth`; stand-in "vertices" are the true landmarks with a fixed
cloud of offsets around each joint (so they move like a body). Clip B is clip A turned about the
up axis and moved on the floor: its TGT against A must be zero frame for frame. The ROC's AUC is
checked against an independent O(P*N) Mann-Whitney computed here with numpy, and bad inputs must
fail with one line naming the file and leave no outputs.
"""
import csv
import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np

from sbmpd_harness import skeleton_io, testing

exe, source, work_base = sys.argv[1], sys.argv[2], sys.argv[3]
# A work folder of its own per run (several ctest runs may share one build tree); removed on success.
work = os.path.join(work_base, "run-%d" % os.getpid())
shutil.rmtree(work, ignore_errors=True)
os.makedirs(work)
check = testing.Checks()


def sbmpd(*args, ok=True):
    p = subprocess.run([exe] + list(args), capture_output=True, text=True, cwd=work)
    if ok and p.returncode != 0:
        print(p.stdout, p.stderr)
        sys.exit("sbmpd %s failed: %s" % (args[0], p.stderr.strip()))
    return p


def w(*parts):
    return os.path.join(work, *parts)


sbmpd("synth", "-o", w("cap"), "--frames", "70", "--stand-frames", "10", "--noise-px", "2", "--seed", "3")
sbmpd("triangulate", "--calib", w("cap", "calibration.toml"), "--keypoints", w("cap", "keypoints"),
      "-o", w("skel.csv"), "-q")
sbmpd("similarity", w("skel.csv"), "--window", "2", "-o", w("S.npy"))

L = skeleton_io.read_skeleton(w("cap", "landmarks.csv")).joints
assert np.isfinite(L).all()
rng = np.random.default_rng(0)
cloud = rng.normal(0, 0.04, (30, 3))
verts_a = (L[:, :, None, :] + cloud[None, None]).reshape(len(L), -1, 3).astype(np.float32)
yaw = math.radians(137.0)
R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
verts_b = (verts_a.astype(np.float64) @ R.T + np.array([1.2, -0.4, 0.0])).astype(np.float32)
np.save(w("a.npy"), verts_a)
os.makedirs(w("clipb"))
np.save(w("clipb", "vertices.npy"), verts_b)  # a clip folder

# --- tgt over two clips (a file and a folder)
p = sbmpd("tgt", w("a.npy"), w("clipb"), "--window", "2", "-o", w("T.npy"), "--metres", w("Tm.npy"),
          "--clips", w("clips.json"), "--json")
info = json.loads(p.stdout)
n = len(L)
T, Tm = np.load(w("T.npy")), np.load(w("Tm.npy"))
check(T.shape == (2 * n, 2 * n), "tgt shape %s" % (T.shape,))
check(info["frames"] == 2 * n and info["vertices"] == 25 * 30, "tgt json counts")
check(abs(np.nanmax(T) - 1.0) < 1e-12, "normalised maximum is 1")
check(np.allclose(T * info["max_filtered_metres"], Tm, rtol=1e-12, atol=1e-15), "normalised = metres / max")
cross = Tm[:n, n:]
check(np.abs(np.diag(cross)).max() < 1e-4, "TGT of a clip against itself turned about Z is zero (max %g)"
      % np.abs(np.diag(cross)).max())
check(np.allclose(cross, Tm[:n, :n], atol=1e-4), "turned clip block equals the self block")
check(Tm[0, n - 1] > 0.05, "distant frames differ")
blocks = json.load(open(w("clips.json")))["clips"]
check([b["name"] for b in blocks] == ["a", "clipb"] and [b["frames"] for b in blocks] == [n, n]
      and all("begin" not in b and "end" not in b for b in blocks), "clips.json is a clip set: %s" % blocks)

# --- tgt of one clip for the ROC against the detector
sbmpd("tgt", w("a.npy"), "--window", "2", "-o", w("Ta.npy"), "--metres", w("Tam.npy"))
S, Ta, Tam = np.load(w("S.npy")), np.load(w("Ta.npy")), np.load(w("Tam.npy"))


def mann_whitney(score, truth, threshold, band=-1):
    i, j = np.triu_indices(len(score), 1)
    keep = np.isfinite(score[i, j]) & np.isfinite(truth[i, j])
    if band >= 0:
        keep &= (j - i) > band
    s = score[i, j][keep] / np.nanmax(score)
    pos = truth[i, j][keep] < threshold
    sp, sn = s[pos], s[~pos]
    less = (sp[:, None] < sn[None, :]).sum()
    ties = (sp[:, None] == sn[None, :]).sum()
    return (less + 0.5 * ties) / (len(sp) * len(sn))


p = sbmpd("roc", "--score", w("S.npy"), "--truth", w("Ta.npy"), "-o", w("roc"), "--json")
auc = json.loads(p.stdout)["auc"]
check(abs(auc["all_pairs"] - mann_whitney(S, Ta, 0.3)) < 1e-12,
      "poster AUC %r vs pair counting %r" % (auc["all_pairs"], mann_whitney(S, Ta, 0.3)))
check(abs(auc["self_similarity_off_band"] - mann_whitney(S, Ta, 0.3, 4)) < 1e-12, "off-band AUC vs pair counting")
check(auc["all_pairs"] > 0.8, "the detector is informative (AUC %r)" % auc["all_pairs"])
for f in ("roc.csv", "auc.json"):
    check(os.path.getsize(w("roc", f)) > 0, "roc wrote %s" % f)
check(not os.path.exists(w("roc", "roc.png")), "roc writes numbers only (plots: harness/plot_roc)")
pts = [r for r in csv.DictReader(open(w("roc", "roc.csv"))) if r["curve"] == "all_pairs"]
check(float(pts[0]["fpr"]) == 0 and float(pts[-1]["tpr"]) == 1, "curve runs from (0,0) to (1,1)")
fpr = np.array([float(r["fpr"]) for r in pts])
check((np.diff(fpr) >= 0).all(), "FPR is monotone")

p = sbmpd("roc", "--score", w("S.npy"), "--truth", w("Tam.npy"), "--truth-is-metres", "--strict-m", "0.05",
          "-o", w("roc_strict"), "--json")
auc_s = json.loads(p.stdout)["auc"]
i, j = np.triu_indices(n, 1)
pos = Tam[i, j] < 0.05
sp, sn = S[i, j][pos], S[i, j][~pos]
ref = ((sp[:, None] < sn[None, :]).sum() + 0.5 * (sp[:, None] == sn[None, :]).sum()) / (len(sp) * len(sn))
check(abs(auc_s["all_pairs"] - ref) < 1e-12, "strict AUC %r vs pair counting %r" % (auc_s["all_pairs"], ref))

# --- the truth as its own score is perfect; a reversed score (max - truth) is exactly wrong
np.save(w("rev.npy"), np.nanmax(Ta) - Ta)
p = sbmpd("roc", "--score", w("Ta.npy"), "--truth", w("Ta.npy"), "-o", w("roc_self"), "--json")
check(json.loads(p.stdout)["auc"]["all_pairs"] == 1.0, "truth as score: AUC 1")
p = sbmpd("roc", "--score", w("rev.npy"), "--truth", w("Ta.npy"), "-o", w("roc_rev"), "--json")
check(json.loads(p.stdout)["auc"]["all_pairs"] == 0.0, "reversed score: AUC 0")

# --- errors: one line naming the file, non-zero, no outputs
np.save(w("small.npy"), np.zeros((5, 5)))
p = sbmpd("roc", "--score", w("S.npy"), "--truth", w("small.npy"), "-o", w("bad1"), ok=False)
check(p.returncode != 0 and "small.npy" in p.stderr and len(p.stderr.strip().splitlines()) == 1,
      "shape mismatch error: %r" % p.stderr)
check(not os.path.exists(w("bad1")), "no output folder after an error")
np.save(w("zeros.npy"), np.zeros_like(S))
p = sbmpd("roc", "--score", w("S.npy"), "--truth", w("zeros.npy"), "--truth-is-metres", "-o", w("bad2"), ok=False)
check(p.returncode != 0 and "dissimilar" in p.stderr, "empty class error: %r" % p.stderr)
check(not os.path.exists(w("bad2")), "no output folder after an empty class")
np.save(w("bad_vertices.npy"), np.zeros((4, 3)))
p = sbmpd("tgt", w("bad_vertices.npy"), "-o", w("bad3.npy"), ok=False)
check(p.returncode != 0 and "bad_vertices.npy" in p.stderr and not os.path.exists(w("bad3.npy")),
      "bad vertices error: %r" % p.stderr)
np.save(w("other_mesh.npy"), verts_a[:, :100])
p = sbmpd("tgt", w("a.npy"), w("other_mesh.npy"), "-o", w("bad4.npy"), ok=False)
check(p.returncode != 0 and "other_mesh.npy" in p.stderr and not os.path.exists(w("bad4.npy")),
      "vertex count mismatch error: %r" % p.stderr)

if check.done(kept=work):
    sys.exit(1)
shutil.rmtree(work, ignore_errors=True)
print("ok")
