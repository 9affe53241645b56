#!/usr/bin/python3
"""The body shapes differ as described, measured on their exports (docs/avatars.md).

Usage: test_shapes.py SOURCE_DIR WORK_DIR SHAPE...
Reads WORK_DIR/shape_<shape, '-' as '_'>/ (exported by the blender_export_shape_* tests: the same
built-in clip in every shape) and checks, from the exported vertices.npy and landmarks.csv:
- the same vertex count in every shape (one mesh topology), recorded in clip.json;
- stature (largest head-to-lowest-vertex extent over the clip) within 3% of the shape's rest
  stature and of its height_m parameter (1.75 m for the default);
- shoulder width (LShoulder-RShoulder, median over frames), thigh girth (mean distance of the
  thigh's vertices from the hip-knee line), head length (head ellipsoid's pole to pole) and leg
  length (hip-knee + knee-ankle) relative to the default's, within 3% of the same ratios on the
  rest avatars;
- the shapes as the issue describes them: tall-slim is about 1.92 m with thinner thighs relative to
  its stature, short-heavy about 1.58 m with thicker thighs and wider hips, broad-shoulders has at
  least 20% wider shoulders relative to stature, child is about 1.25 m with a head at least 25%
  larger and legs at least 5% shorter relative to stature.
Exits 77 when a clip is missing because its export was skipped."""

import json
import os
import sys

import numpy as np

SOURCE, WORK, SHAPES = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3:]
sys.path.insert(0, os.path.join(SOURCE, "blender_scripts"))
import sbmpd_avatar  # noqa: E402
from sbmpd_detections import BODY25_NAMES  # noqa: E402

sys.path.insert(0, os.path.join(SOURCE, "harness"))
from sbmpd_harness import testing  # noqa: E402

AVATAR = os.path.join(SOURCE, "rigs", "avatar.json")
J = {n: i for i, n in enumerate(BODY25_NAMES)}
check = testing.Checks()


def measure(av, verts, lm):
    """Per frame (F,) body measurements from vertices (F,V,3) and landmarks (F,25,3); the rest
    avatar is the one-frame case."""
    h0, h1 = av.segment_ranges["head"]
    t0, t1 = av.segment_ranges["thigh.L"]
    hip, knee, ankle = lm[:, J["LHip"]], lm[:, J["LKnee"]], lm[:, J["LAnkle"]]
    axis = (knee - hip) / np.linalg.norm(knee - hip, axis=1, keepdims=True)
    rel = verts[:, t0:t1] - hip[:, None]
    radial = rel - np.sum(rel * axis[:, None], axis=2, keepdims=True) * axis[:, None]
    return {"stature": verts[:, :, 2].max(axis=1) - verts[:, :, 2].min(axis=1),
            "shoulder": np.linalg.norm(lm[:, J["LShoulder"]] - lm[:, J["RShoulder"]], axis=1),
            "hip": np.linalg.norm(lm[:, J["LHip"]] - lm[:, J["RHip"]], axis=1),
            "thigh_girth": np.linalg.norm(radial, axis=2).mean(axis=1),
            "head": np.linalg.norm(verts[:, h1 - 1] - verts[:, h0], axis=1),
            "leg": np.linalg.norm(knee - hip, axis=1) + np.linalg.norm(ankle - knee, axis=1)}


exported, rest, params, counts = {}, {}, {}, {}
for shape in SHAPES:
    clip_dir = os.path.join(WORK, "shape_" + shape.replace("-", "_"))
    if not os.path.isdir(clip_dir):
        print(f"skipped: {clip_dir} was not exported (its export test was skipped or failed)")
        sys.exit(77)
    clip = json.load(open(os.path.join(clip_dir, "clip.json")))
    check(clip["avatar"]["shape"] == shape, f"{shape}: clip.json names its shape")
    verts = np.load(os.path.join(clip_dir, "vertices.npy")).astype(float)
    lm = np.genfromtxt(os.path.join(clip_dir, "landmarks.csv"), delimiter=",", skip_header=1, ndmin=2)[:, 1:]
    lm = lm.reshape(len(lm), 25, 3)
    av = sbmpd_avatar.load_avatar(AVATAR, shape)
    m = measure(av, verts, lm)
    # Stature is the tallest frame (standing upright); the rest are bone-fixed or nearly so.
    exported[shape] = {k: (float(v.max()) if k == "stature" else float(np.median(v))) for k, v in m.items()}
    rest[shape] = {k: float(v[0]) for k, v in measure(av, av.vertices[None], av.landmark_rest[None]).items()}
    params[shape] = av.shape_parameters
    counts[shape] = (verts.shape[1], clip["vertex_count"])
    e = exported[shape]
    print(f"      {shape}: stature {e['stature']:.3f} m, shoulder width {e['shoulder']:.3f} m, hip width "
          f"{e['hip']:.3f} m, thigh girth {1000 * e['thigh_girth']:.1f} mm, head {e['head']:.3f} m, "
          f"leg {e['leg']:.3f} m, {verts.shape[1]} vertices")

check(len({c for pair in counts.values() for c in pair}) == 1,
      f"every shape has the same vertex count in vertices.npy and clip.json ({counts})")
for shape in SHAPES:
    e, r = exported[shape], rest[shape]
    nominal = params[shape].get("height_m", 1.75)
    check(abs(e["stature"] / r["stature"] - 1) < 0.03 and abs(e["stature"] / nominal - 1) < 0.03,
          f"{shape}: exported stature {e['stature']:.3f} m within 3% of its rest stature {r['stature']:.3f} m "
          f"and of {nominal} m")
    if shape == "default":
        continue
    for k in ("shoulder", "thigh_girth", "head", "leg"):
        got = e[k] / exported["default"][k]
        want = r[k] / rest["default"][k]
        check(abs(got / want - 1) < 0.03, f"{shape}: {k} / default's {got:.3f} on the export, {want:.3f} at rest")


def per_stature(shape, k):
    return exported[shape][k] / exported[shape]["stature"]


def relative(shape, k):
    return per_stature(shape, k) / per_stature("default", k)


def stature_near(shape, metres):
    return abs(exported[shape]["stature"] - metres) < 0.05


described = {
    "tall-slim": [("stature about 1.92 m", lambda: stature_near("tall-slim", 1.92)),
                  ("thigh girth / stature below 0.9 x the default's", lambda: relative("tall-slim", "thigh_girth") < 0.9)],
    "short-heavy": [("stature about 1.58 m", lambda: stature_near("short-heavy", 1.58)),
                    ("thigh girth / stature above 1.2 x the default's", lambda: relative("short-heavy", "thigh_girth") > 1.2),
                    ("hip width / stature above 1.2 x the default's", lambda: relative("short-heavy", "hip") > 1.2)],
    "broad-shoulders": [("shoulder width / stature above 1.2 x the default's",
                         lambda: relative("broad-shoulders", "shoulder") > 1.2)],
    "child": [("stature about 1.25 m", lambda: stature_near("child", 1.25)),
              ("head / stature above 1.25 x the default's", lambda: relative("child", "head") > 1.25),
              ("leg length / stature below 0.95 x the default's", lambda: relative("child", "leg") < 0.95)],
}
for shape, claims in described.items():
    if shape not in exported:
        check(False, f"shape '{shape}' was exported")
        continue
    for what, holds in claims:
        check(holds(), f"{shape}: {what}")
for shape in SHAPES:
    print(f"      {shape} relative to the default per stature: " +
          ", ".join(f"{k} {relative(shape, k):.3f}" for k in ("shoulder", "hip", "thigh_girth", "head", "leg")))
sys.exit(check.done())
