#!/usr/bin/python3
"""The left/right swap model by viewing direction (docs/detector.md "Left/right swaps by viewing
direction"): the facing angle, the noise path, its fit, and that older profiles are unchanged.
Plain numpy, no Blender, no Node; a few seconds.

Usage: test_swaps.py SOURCE_DIR WORK_DIR."""

import copy
import hashlib
import json
import os
import sys
import tempfile

import numpy as np

SOURCE, WORK = sys.argv[1], os.path.abspath(sys.argv[2])
sys.path.insert(0, os.path.join(SOURCE, "harness"))
from sbmpd_harness import detector  # noqa: E402
from sbmpd_harness.testing import check  # noqa: E402
import sbmpd_detections as det  # noqa: E402

os.makedirs(WORK, exist_ok=True)
work = tempfile.mkdtemp(prefix="run-", dir=WORK)
PROFILES = os.path.join(SOURCE, "rigs", "noise_profiles.json")
N = det.BODY25_NAMES.index


# facing_to_camera: a body facing +y (its left at -x), cameras in front, on its left, behind, above.
lm = np.zeros((1, 25, 3))
for name, x in (("LHip", -0.1), ("RHip", 0.1), ("LShoulder", -0.2), ("RShoulder", 0.2)):
    lm[0, N(name)] = [x, 0.0, 1.0 if "Hip" in name else 1.5]
lm[0, N("MidHip")] = [0.0, 0.0, 1.0]
for centre, want_angle, want_elev in (([0, 5, 1], 0.0, 0.0), ([-5, 0, 1], 90.0, 0.0), ([5, 0, 1], -90.0, 0.0),
                                      ([0, -5, 1], 180.0, 0.0), ([0, 3, 4], 0.0, 45.0)):
    a, e = det.facing_to_camera(lm, centre)
    check(abs(abs(a[0]) - abs(want_angle)) < 1e-6 and (want_angle in (0.0, 180.0) or np.sign(a[0]) == np.sign(want_angle))
          and abs(e[0] - want_elev) < 1e-6, "camera at %s: angle %.1f elevation %.1f" % (centre, a[0], e[0]))

# swap_probability follows the bins of |angle|; overhead cameras get their own probability.
model = {"angle_bins": [0, 30, 90, 180], "probability": [0.8, 0.1, 0.0], "overhead_elevation": 40.0,
         "overhead_probability": 0.5, "frame_correlation": 0.0}
p = det.swap_probability(model, [0, -29.9, 30, 89, -170, 180, 10], [0, 0, 0, 0, 0, 0, 60])
check(np.allclose(p, [0.8, 0.8, 0.1, 0.1, 0.0, 0.0, 0.5]), "swap probability by angle bin: %s" % p.tolist())


def swapped_views(kp, px):
    """Which frames of one camera's synthesized keypoints carry mirrored labels."""
    return np.abs(kp[:, N("RWrist"), 0] - px[:, N("LWrist"), 0]) < np.abs(kp[:, N("RWrist"), 0] - px[:, N("RWrist"), 0])


# The noise path: one camera's views at three angles; swap rates follow the bins.
F = 3000
rng = np.random.default_rng(7)
px = rng.uniform(100, 1900, (F, 25, 2))
px[:, N("RWrist"), 0], px[:, N("LWrist"), 0] = 400.0, 1600.0
ones = np.ones((F, 25), bool)
none = np.zeros((F, 25), bool)
prof = copy.deepcopy(json.load(open(PROFILES))["profiles"]["perfect"])
prof["swap_by_view"] = model
angle = np.repeat([10.0, 60.0, 150.0], F // 3)
view = {"angle": angle, "elevation": np.zeros(F), "frame_normal": np.zeros(F)}
kp = det.synthesize(px, ones, ones, none, prof, det.make_rng(3, 1), 1.0, view)
s = swapped_views(kp, px)
rates = [s[angle == a].mean() for a in (10.0, 60.0, 150.0)]
check(abs(rates[0] - 0.8) < 0.04 and abs(rates[1] - 0.1) < 0.03 and rates[2] == 0.0,
      "synthesized swap rates per bin %.3f %.3f %.3f (0.8, 0.1, 0 asked)" % tuple(rates))
try:
    det.synthesize(px, ones, ones, none, prof, det.make_rng(3, 1))
    check(False, "swap_by_view without viewing directions is refused")
except ValueError as e:
    check("swap_by_view" in str(e), "swap_by_view without viewing directions is refused: %s" % e)

# Frame correlation: two cameras sharing the frame term swap together far more often than
# independent ones would, with the same marginal rate.
m2 = dict(model, probability=[0.3, 0.3, 0.3])
z = det.frame_swap_normals(det.make_frame_rng(3, "clip"), F, 0.0)
both = {}
for rho in (0.0, 0.9):
    m2["frame_correlation"] = rho
    s1 = det.swap_views(m2, det.make_rng(3, 1).random(F), np.zeros(F), np.zeros(F), z)
    s2 = det.swap_views(m2, det.make_rng(3, 2).random(F), np.zeros(F), np.zeros(F), z)
    both[rho] = (s1 & s2).mean()
    check(abs(s1.mean() - 0.3) < 0.03 and abs(s2.mean() - 0.3) < 0.03, "rho %.1f: marginal %.3f / %.3f" % (rho, s1.mean(), s2.mean()))
check(abs(both[0.0] - 0.09) < 0.02 and both[0.9] > 0.2, "co-swaps: %.3f independent (0.09), %.3f at rho 0.9" % (both[0.0], both[0.9]))
check(abs(both[0.9] - detector.both_swap([0.3], [0.3], 0.9)[0]) < 0.02,
      "co-swap rate at rho 0.9 %.3f matches both_swap %.3f" % (both[0.9], detector.both_swap([0.3], [0.3], 0.9)[0]))
zt = det.frame_swap_normals(det.make_frame_rng(4, "clip"), 20000, 0.7)
check(abs(np.corrcoef(zt[1:], zt[:-1])[0, 1] - 0.7) < 0.03 and abs(zt.std() - 1) < 0.03, "frame term AR(1) 0.7")

# A profile without swap_by_view draws what it drew before, with or without viewing directions.
op = json.load(open(PROFILES))["profiles"]["openpose-like"]
a = det.synthesize(px, ones, ones, none, op, det.make_rng(3, 1))
b = det.synthesize(px, ones, ones, none, op, det.make_rng(3, 1), 1.0, view)
check(hashlib.sha256(a.tobytes()).digest() == hashlib.sha256(b.tobytes()).digest(), "openpose-like ignores the viewing directions")

# The fit: views drawn from a known model come back with its bin rates and frame correlation.
truth = {"angle_bins": detector.SWAP_ANGLE_BINS, "probability": [0.6, 0.3, 0.1, 0.05, 0.0, 0.0, 0.0],
         "overhead_elevation": detector.OVERHEAD_ELEVATION, "overhead_probability": 0.2,
         "frame_correlation": 0.6, "time_correlation": 0.0, "camera_time_correlation": 0.0}
C, Fr = 24, 150
gen = np.random.default_rng(11)
z = det.frame_swap_normals(det.make_frame_rng(5, "clip"), Fr, 0.0)
rows = []
for c in range(C):
    ang = gen.uniform(-180, 180, Fr)
    el = np.full(Fr, 60.0 if c == 0 else 5.0)
    sw = det.swap_views(truth, det.make_rng(5, c).random(Fr), ang, el, z)
    rows += [["cam_%02d" % c, f, int(sw[f]), float(ang[f]), float(el[f])] for f in range(Fr)]
rows[3][2] = None  # a view that could not be judged is left out
fit = detector.fit_swap_model([rows])
tab = detector.swap_table(rows)
check(sum(b["views"] for b in tab["angle_bins"]) + tab["overhead"]["views"] == C * Fr - 1, "swap_table counts the judged views")
check(all(abs(f - t) < 0.07 for f, t in zip(fit["probability"], truth["probability"])),
      "fitted bin rates %s (truth %s)" % (fit["probability"], truth["probability"]))
check(abs(fit["overhead_probability"] - 0.2) < 0.08, "fitted overhead rate %.3f (0.2)" % fit["overhead_probability"])
check(0.45 < fit["frame_correlation"] < 0.75, "fitted frame correlation %.3f (0.6)" % fit["frame_correlation"])
check(fit["time_correlation"] < 0.35, "no time correlation fitted where there is none: %.3f" % fit["time_correlation"])
indep = [[r[0], r[1], r[2], r[3], r[4]] for r in rows]
perm = np.random.default_rng(2).permutation(len(indep))
shuffled = [[indep[i][0], indep[j][1]] + indep[i][2:] for i, j in zip(range(len(indep)), perm)]
check(detector.fit_swap_model([shuffled])["frame_correlation"] < 0.2, "views shuffled over frames: no frame correlation")

# Per skeleton family: two families with different rates come back with their own rates; a
# family the model does not list gets the pooled ones. Clips get their own frame terms.
famA = dict(truth, probability=[0.9, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0], frame_correlation=0.3)
famB = dict(truth, probability=[0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], frame_correlation=0.3)
sets = []
for k, (fam, m) in enumerate((("famA", famA), ("famB", famB))):
    zf = det.frame_swap_normals(det.make_frame_rng(9, fam), Fr, 0.0)
    rs = []
    for c in range(C):
        ang = gen.uniform(-180, 180, Fr)
        sw = det.swap_views(m, det.make_rng(9, c).random(Fr), ang, np.zeros(Fr), zf)
        rs += [["cam_%02d" % c, f, int(sw[f]), float(ang[f]), 0.0] for f in range(Fr)]
    sets.append(rs)
fm = detector.fit_swap_model(sets, ["famA", "famB"])
pa, pb = fm["by_skeleton_family"]["famA"]["probability"], fm["by_skeleton_family"]["famB"]["probability"]
check(abs(pa[0] - 0.9) < 0.08 and abs(pa[1] - 0.5) < 0.1 and pb[0] < 0.12 and pb[1] < 0.03,
      "per-family rates: famA %s, famB %s" % (pa[:2], pb[:2]))
check(np.allclose(det.swap_probability(fm, [5.0], [0.0], "famA"), pa[0])
      and np.allclose(det.swap_probability(fm, [5.0], [0.0], "other"), fm["probability"][0]),
      "a listed family uses its rates, another the pooled ones")
check(0.1 < fm["frame_correlation"] < 0.5, "frame correlation given the families %.3f (0.3)" % fm["frame_correlation"])
check(fm["frame_correlation"] < detector.fit_swap_model(sets)["frame_correlation"],
      "pooling the families leaves more correlation to explain")
check(not np.array_equal(det.make_frame_rng(1, "05_01").random(4), det.make_frame_rng(1, "12_02").random(4))
      and np.array_equal(det.make_frame_rng(1, "05_01").random(4), det.make_frame_rng(1, "05_01").random(4)),
      "frame terms differ by clip, same clip same draws")

# --write-profile --swap-from: the swap model comes from those evaluations; other profiles untouched.
text = open(PROFILES).read()
ev = {"format": "sbmpd-detector-eval/1", "views": 8, "clip": "x", "swap_rate_per_view": 0.125,
      "cameras": ["cam_00"], "frames": [0], "clip_source": "walk.bvh",
      "occluded": {"median": 0.03}, "confidence": {"visible_quantiles": list(np.linspace(0.2, 0.95, 11)),
                                                  "occluded_quantiles": list(np.linspace(0.1, 0.9, 11))},
      "per_joint": {n: {"detected_rate": 0.0} for n in det.BODY25_NAMES}}
base, sw_ev, old_ev = (os.path.join(work, n) for n in ("base.json", "swaps.json", "old.json"))
json.dump(ev, open(base, "w"))
json.dump(dict(ev, view_swaps=rows, views=len(rows)), open(sw_ev, "w"))
json.dump(ev, open(old_ev, "w"))
prof_copy = os.path.join(work, "noise_profiles.json")
open(prof_copy, "w").write(text)
check(detector.main(["--write-profile", base, "--swap-from", sw_ev, "--profiles", prof_copy]) == 0, "--write-profile --swap-from runs")
new = json.load(open(prof_copy))
old = json.loads(text)
check(all(new["profiles"][n] == old["profiles"][n] for n in old["profiles"] if n != "detector-fit"), "other profiles unchanged")
got = new["profiles"]["detector-fit"]["swap_by_view"]
check(got["probability"] == fit["probability"] and got["frame_correlation"] == fit["frame_correlation"],
      "the written swap model is the fit of the --swap-from views")
before = open(prof_copy).read()
check(detector.main(["--write-profile", base, "--swap-from", old_ev, "--profiles", prof_copy]) == 1
      and open(prof_copy).read() == before, "an evaluation without view_swaps is refused, the file unchanged")
print("test_swaps: OK")
