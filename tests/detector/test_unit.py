#!/usr/bin/python3
"""Plain-Python tests of the detector's data and noise model (no Blender, no Node).

Usage: test_unit.py SOURCE_DIR WORK_DIR."""

import copy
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


# The profile file's layout is what format_profiles writes (so --write-profile changes one entry).
text = open(PROFILES).read()
data = json.loads(text)
check(detector.format_profiles(data) == text, "format_profiles reproduces rigs/noise_profiles.json byte for byte")
check("openpose-like" in data["profiles"] and "perfect" in data["profiles"], "openpose-like and perfect are kept")

# The BODY_25 map: 25 joints in sbmpd's order, small toes missing, the rest from a model keypoint.
mp = json.load(open(os.path.join(SOURCE, "rigs", "detector_body25.json")))
check([e["joint"] for e in mp["body25"]] == det.BODY25_NAMES, "detector map lists BODY_25 in order")
missing = [e["joint"] for e in mp["body25"] if e.get("missing")]
check(missing == ["LSmallToe", "RSmallToe"], "only the small toes are missing in the map")
for e in mp["body25"]:
    if not e.get("missing"):
        kps = mp["models"][e["model"]]["keypoints"]
        assert all(k in kps for k in e["keypoints"]), e

# The profiles that existed before the detector-fit fields give the bytes they gave before
# (sha256 of synthesize's output computed with the module as it was on main before issue 13).
import hashlib  # noqa: E402
r = np.random.default_rng(5)
px0 = r.uniform(0, 2048, (40, 25, 2))
inf0, ins0, occ0 = r.random((40, 25)) > 0.05, r.random((40, 25)) > 0.1, r.random((40, 25)) > 0.7
for name, digest in (("openpose-like", "d656ad763915ca4efda457c2629e7f1a2161dbec8c3a5845392b6cb9aae420b4"),
                     ("perfect", "72c22ec01766fb5b6e50f589de2677f6a687ca8831529d8b045d9c0ba47347da")):
    a = det.synthesize(px0, inf0, ins0, occ0, data["profiles"][name], np.random.default_rng([3, 4]), 1.5)
    check(hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest() == digest, "profile %s: same noise as before" % name)

# A per-joint profile: bias moves the joint, sigma 0 means exactly bias, miss 1 drops it, quantile
# confidences stay in the given distribution; draws are the same as for the old profiles.
F = 200
rng = np.random.default_rng(1)
px = rng.uniform(100, 1900, (F, 25, 2))
px[:, 0, 1], px[:, 24, 1] = 100.0, 1100.0           # height 1000 px per frame
in_front = np.ones((F, 25), bool)
inside = np.ones((F, 25), bool)
occ = np.zeros((F, 25), bool)
occ[:, 5] = True
pj = {n: {"bias": [0.0, 0.0], "sigma": [0.0, 0.0], "miss": 0.0} for n in det.BODY25_NAMES}
pj["Neck"] = {"bias": [0.01, -0.03], "sigma": [0.0, 0.0], "miss": 0.0}
pj["LSmallToe"] = {"miss": 1.0}
pj["RKnee"] = {"bias": [0.0, 0.0], "sigma": [0.02, 0.01], "miss": 0.25}
pj["LWrist"] = {"bias": [0.0, 0.0], "sigma": [0.001, 0.001], "miss": 0.0, "outlier": [0.2, 0.1]}
prof = {"visible": {"sigma_frac_of_height": 0.0, "confidence": [0.0, 1.0],
                    "confidence_quantiles": [0.3, 0.5, 0.6, 0.7, 0.8, 0.9]},
        "occluded": {"sigma_frac_of_height": 0.0, "confidence": [0.0, 1.0], "drop": False,
                     "confidence_quantiles": [0.1, 0.2]},
        "miss_visible_fraction": 0.0, "swap_left_right_frame_fraction": 0.0, "per_joint": pj}
h = px[..., 1].max(axis=1) - px[..., 1].min(axis=1)
out = det.synthesize(px, in_front, inside, occ, prof, np.random.default_rng([0, 1]))
neck = det.BODY25_NAMES.index("Neck")
check(np.allclose(out[:, neck, :2] - px[:, neck], np.stack([0.01 * h, -0.03 * h], 1)), "per-joint bias in fractions of height")
check((out[:, det.BODY25_NAMES.index("LSmallToe")] == 0).all(), "miss 1.0 never writes the joint")
rk = det.BODY25_NAMES.index("RKnee")
got = out[:, rk, 2] > 0
check(0.15 < 1 - got.mean() < 0.35, "RKnee missed in %.2f of frames (0.25 asked)" % (1 - got.mean()))
dx = (out[got, rk, 0] - px[got, rk, 0]) / h[got]
dy = (out[got, rk, 1] - px[got, rk, 1]) / h[got]
check(0.016 < dx.std() < 0.024 and 0.008 < dy.std() < 0.012, "RKnee sigma x %.4f, y %.4f (0.02, 0.01 asked)" % (dx.std(), dy.std()))
lw = det.BODY25_NAMES.index("LWrist")
far = np.linalg.norm(out[:, lw, :2] - px[:, lw], axis=1) / h > 0.02
check(0.12 < far.mean() < 0.28, "LWrist outliers in %.2f of frames (0.2 asked)" % far.mean())
c = out[:, neck, 2]
check(c.min() >= 0.3 and c.max() <= 0.9 and abs(np.median(c) - 0.6) < 0.05, "visible confidences follow the quantiles")
c5 = out[:, 5, 2]
check(((c5 >= 0.1) & (c5 <= 0.2)).all(), "occluded confidences follow their quantiles")

# fit_profile of a measured evaluation round-trips through write_profile into a copy of the file.
ev = {"format": "sbmpd-detector-eval/1", "views": 8, "clip": "x", "swap_rate_per_view": 0.125,
      "cameras": ["cam_00", "cam_01", "cam_02", "cam_03"], "frames": [0, 15], "clip_source": "walk.bvh",
      "occluded": {"median": 0.03}, "confidence": {"visible_quantiles": list(np.linspace(0.2, 0.95, 11)),
                                                  "occluded_quantiles": list(np.linspace(0.1, 0.9, 11))},
      "per_joint": {n: ({"detected_rate": 0.0} if "SmallToe" in n else
                        {"detected_rate": 0.95, "median": 0.02, "bias_x": 0.001, "bias_y": 0.02, "sigma_x": 0.01, "sigma_y": 0.012})
                    for n in det.BODY25_NAMES}}
evf = os.path.join(work, "eval", "detector_eval.json")
os.makedirs(os.path.dirname(evf))
json.dump(ev, open(evf, "w"))
copy_file = os.path.join(work, "noise_profiles.json")
open(copy_file, "w").write(text)
check(detector.main(["--write-profile", evf, "--profiles", copy_file]) == 0, "--write-profile runs")
new = json.load(open(copy_file))
for name in data["profiles"]:
    if name != "detector-fit":
        check(new["profiles"][name] == data["profiles"][name], "profile %s unchanged by --write-profile" % name)
fit = new["profiles"]["detector-fit"]
check(fit["swap_left_right_frame_fraction"] == 0.125 and fit["per_joint"]["LSmallToe"]["miss"] == 1.0
      and abs(fit["per_joint"]["Neck"]["miss"] - 0.05) < 1e-9, "detector-fit carries swaps and misses")
kp = det.synthesize(px, in_front, inside, occ, fit, np.random.default_rng([0, 1]))
check(np.isfinite(kp).all(), "detector-fit profile synthesizes finite keypoints")
second = detector.format_profiles(new)
check(detector.main(["--write-profile", evf, "--profiles", copy_file]) == 0 and open(copy_file).read() == second,
      "writing the same profile twice gives the same file")
# The render look: cues centred on their landmarks (shape-scaled), hair not over the face.
import sbmpd_avatar  # noqa: E402
import sbmpd_render  # noqa: E402
look = sbmpd_render.load_look(os.path.join(SOURCE, "rigs", "render_look.json"))
check(look["resolution"] == [512, 512], "render look at 512 px")
for shape in ("default", "child"):
    av = sbmpd_avatar.load_avatar(os.path.join(SOURCE, "rigs", "avatar.json"), shape)
    parts = sbmpd_render.look_geometry(av, look)
    cues = [p for p in parts if p[0] != "hair"]
    check(len(cues) == 5, "%s: five face cues" % shape)
    for cue, (colour, v, f) in zip(look["face_cues"], cues):
        lm = av.landmark_rest[det.BODY25_NAMES.index(cue["landmark"])]
        centre = 0.5 * (v.min(axis=0) + v.max(axis=0))
        assert np.linalg.norm(centre[[0, 2]] - lm[[0, 2]]) < 1e-6, (shape, cue, centre, lm)
    hair_v, hair_f = parts[-1][1], parts[-1][2]
    nose = av.landmark_rest[det.BODY25_NAMES.index("Nose")]
    eyes = [av.landmark_rest[det.BODY25_NAMES.index(n)] for n in ("LEye", "REye")]
    centroids = np.array([hair_v[fc].mean(axis=0) for fc in hair_f])
    near = min(np.linalg.norm(centroids - p, axis=1).min() for p in [nose] + eyes)
    check(near > 0.02, "%s: no hair within 2 cm of the nose and eyes (nearest %.3f m)" % (shape, near))
bad = os.path.join(work, "look.json")
for text, needle in (('{"format": "x"}', "not a render look"),
                     ('{"format": "sbmpd-render-look/1", "resolution": [512]}', "resolution"),
                     ('{"format": "sbmpd-render-look/1", "resolution": [512, 512], "parts": {"head": "skin"}}', "colour 'skin'")):
    open(bad, "w").write(text)
    try:
        sbmpd_render.load_look(bad)
        check(False, "bad look %s rejected" % text)
    except ValueError as e:
        check(needle in str(e) and bad in str(e), "bad look rejected: %s" % e)
print("test_unit: OK")
