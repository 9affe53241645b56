#!/usr/bin/python3
"""Determinism, --yaw/--offset, --cameras and --noise-scale of the Blender export.

Usage: test_determinism.py SOURCE_DIR WORK_DIR
Exports a built-in clip (harness/make_motions, no ../shared needed) with openpose-like noise:
twice with one seed (keypoint JSON, landmarks, vertices byte-identical), once with another seed
(keypoints differ), and once turned by --yaw 90 and moved by --offset -0.5,0.3 (landmarks and
vertices are the first export turned about Z and moved; clip.json records yaw and offset).
Exits 77 when Blender is missing."""

import filecmp
import json
import os
import shutil
import subprocess
import sys

import numpy as np

from sbmpd_harness import skeleton_io, testing

SOURCE, WORK = sys.argv[1], os.path.abspath(sys.argv[2])
RUN = os.path.join(os.path.dirname(os.path.abspath(__file__)), "run_export.py")
if not shutil.which("blender"):
    print("skipped: blender is not installed")
    sys.exit(77)
os.makedirs(WORK, exist_ok=True)
BASE = ["--frames", "8", "--cameras", "12", "--noise", "openpose-like"]
check = testing.Checks()


def export(name, *extra):
    out = os.path.join(WORK, name)
    p = subprocess.run([sys.executable, RUN, SOURCE, "builtin:builtin_walk", out] + BASE + list(extra),
                       capture_output=True, text=True)
    print(p.stdout.strip())
    if p.returncode != 0:
        print(p.stderr)
        sys.exit(1)
    return out


a = export("seed11_a", "--seed", "11")
b = export("seed11_b", "--seed", "11")
c = export("seed12", "--seed", "12")
r = export("seed11_yaw", "--seed", "11", "--yaw", "90", "--offset", "-0.5,0.3")

cams = sorted(os.listdir(os.path.join(a, "keypoints")))
check(len(cams) == 12, f"--cameras 12 keeps 12 cameras ({len(cams)})")
cmp = filecmp.dircmp(os.path.join(a, "keypoints"), os.path.join(b, "keypoints"))
same = all(filecmp.cmpfiles(os.path.join(a, "keypoints", cam), os.path.join(b, "keypoints", cam),
                            sorted(os.listdir(os.path.join(a, "keypoints", cam))), shallow=False)[1] == []
           for cam in cams)
check(same and not cmp.left_only and not cmp.right_only, "same seed: every keypoint JSON byte-identical")
for f in ("landmarks.csv", "vertices.npy", "calibration.toml"):
    check(filecmp.cmp(os.path.join(a, f), os.path.join(b, f), shallow=False), f"same seed: {f} byte-identical")
diff = sum(not filecmp.cmp(os.path.join(a, "keypoints", cam, fn), os.path.join(c, "keypoints", cam, fn), shallow=False)
           for cam in cams for fn in os.listdir(os.path.join(a, "keypoints", cam)))
check(diff > 0.9 * 12 * 8, f"another seed: {diff} of {12 * 8} keypoint files differ")
check(filecmp.cmp(os.path.join(a, "landmarks.csv"), os.path.join(c, "landmarks.csv"), shallow=False),
      "another seed: same landmarks")

ca, cr = json.load(open(os.path.join(a, "clip.json"))), json.load(open(os.path.join(r, "clip.json")))
check(cr["yaw_deg"] == 90.0 and cr["offset_xy"] == [-0.5, 0.3] and cr["seed"] == 11 and cr["noise_scale"] == 1.0
      and cr["camera_count"] == 12, "clip.json records yaw, offset, seed, noise scale, camera count")
la = skeleton_io.read_skeleton(os.path.join(a, "landmarks.csv")).joints
lr = skeleton_io.read_skeleton(os.path.join(r, "landmarks.csv")).joints
Rz = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])
want = la @ Rz.T + [-0.5, 0.3, 0]
err = np.abs(lr - want).max()
check(err < 1e-5, f"--yaw 90 --offset -0.5,0.3 turns and moves the landmarks (max deviation {err:.2e} m)")
va, vr = np.load(os.path.join(a, "vertices.npy")), np.load(os.path.join(r, "vertices.npy"))
err_v = np.abs(vr - (va @ Rz.T + [-0.5, 0.3, 0])).max()
check(err_v < 1e-4, f"... and the vertices (max deviation {err_v:.2e} m)")
# Noise: residuals of visible joints against the true projections, relative to the person's
# height in that image, are 0.5% (robust sigma); --noise-scale 0 removes them.
z0 = export("scale0", "--seed", "11", "--noise-scale", "0")
sys.path.insert(0, os.path.join(SOURCE, "blender_scripts"))
import sbmpd_detections as det  # noqa: E402
import sbmpd_rig  # noqa: E402


def residuals(d):
    cams = sbmpd_rig.parse_calibration_toml(open(os.path.join(d, "calibration.toml")).read())
    rel, absolute = [], []
    for c in cams:
        px, z = det.project_points(la, c["R"], c["t"], c["K"], c["dist"])
        h = np.nanmax(px[..., 1], axis=1) - np.nanmin(px[..., 1], axis=1)
        for f in range(la.shape[0]):
            people = json.load(open(os.path.join(d, "keypoints", c["name"], f"{c['name']}_{f:012d}_keypoints.json")))["people"]
            if not people:
                continue
            kp = np.array(people[0]["pose_keypoints_2d"]).reshape(25, 3)
            vis = kp[:, 2] >= 0.5
            r = kp[vis, :2] - px[f, vis]
            rel.append(r / h[f])
            absolute.append(np.abs(r))
    return np.concatenate(rel), np.concatenate(absolute)


rel, _ = residuals(a)
sigma = np.median(np.abs(rel)) / 0.6745
check(abs(sigma - 0.005) < 0.0006, f"openpose-like visible joints: robust sigma {100 * sigma:.3f}% of the person's image height (0.5%)")
_, ab0 = residuals(z0)
share_exact = np.mean(ab0.max(axis=1) < 1e-3)
check(share_exact > 0.97, f"--noise-scale 0: {100 * share_exact:.1f}% of visible detections exactly at the true projection (rest: swapped labels)")
check(json.load(open(os.path.join(z0, "clip.json")))["noise_scale"] == 0.0, "clip.json records noise_scale 0")
sys.exit(check.done())
