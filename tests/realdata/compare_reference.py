#!/usr/bin/env python3
"""End-to-end check of `sbmpd triangulate` on Pose2Sim's demo trial against its reference TRC.

Usage: compare_reference.py SBMPD_EXE SHARED_DIR WORK_DIR FOLDER [--bound-mm B] [--inject-bystanders]
                            [--frac-bound-mm F]

Triangulates <trial>/<FOLDER> (BODY_25B, camera folders cam01_json.. matched by order to cam_01..),
writes TRC, reads it back and the reference pose-3d/S00_P00_T00_StaticTrial_0-12.trc, both through
plain text parsing here (independent of sbmpd's TRC reader), and compares the markers both have by
name. Both TRCs are Y-up in the same (Pose2Sim) axis order, so positions compare directly.
Prints per-marker median distances (mm) and fails when the median over markers of the per-marker
median exceeds --bound-mm, or when any marker's median exceeds --max-marker-mm.
--inject-bystanders copies the folder, adding to every file two bystanders (the performer shifted
by +-350 px in x, all keypoint confidences raised to 1.0 so they are "more confident"), and
checks the result is the same as without them. Exit 77 when the shared data is absent.
"""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys

TRIAL = "pose2sim_demo/S00_Demo_Session/S00_P00_SingleParticipant/S00_P00_T00_StaticTrial"
CALIB = "pose2sim_demo/S00_Demo_Session/S00_Calibration/Calib_qualisys.toml"
REFERENCE = "pose-3d/S00_P00_T00_StaticTrial_0-12.trc"


def read_trc(path):
    with open(path) as f:
        lines = f.read().split("\n")
    keys, values = lines[1].split("\t"), lines[2].split("\t")
    header = dict(zip(keys, values))
    scale = {"m": 1.0, "mm": 1e-3}[header["Units"].strip()]
    names = [n.strip() for n in lines[3].split("\t")[2:] if n.strip()]
    rows = {}
    for line in lines[5:]:
        if not line.strip():
            continue
        cells = line.split("\t")
        frame = int(float(cells[0]))
        pts = {}
        for k, n in enumerate(names):
            xyz = cells[2 + 3 * k: 5 + 3 * k]
            if all(c.strip() for c in xyz):
                pts[n] = [float(c) * scale for c in xyz]
        rows[frame] = pts
    return names, rows, header


def triangulate(exe, calib, folder, out_trc, extra=()):
    cmd = [exe, "triangulate", "--calib", calib, "--keypoints", folder, "--model", "body25b",
           "-o", out_trc, "--fps", "60", "--json"] + list(extra)
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit("sbmpd failed: %s\n%s" % (" ".join(cmd), res.stderr))
    return json.loads(res.stdout), res.stderr


def inject_bystanders(src, dst):
    for cam in sorted(os.listdir(src)):
        os.makedirs(os.path.join(dst, cam))
        for name in sorted(os.listdir(os.path.join(src, cam))):
            with open(os.path.join(src, cam, name)) as f:
                doc = json.load(f)
            people = [p for p in doc["people"] if p and p.get("pose_keypoints_2d")]
            performer = people[0]["pose_keypoints_2d"]
            extra = []
            for shift in (-350.0, 350.0):
                kp = list(performer)
                for i in range(0, len(kp), 3):
                    if kp[i + 2] > 0:
                        kp[i] += shift
                        kp[i + 2] = 1.0
                extra.append({"person_id": [-1], "pose_keypoints_2d": kp})
            # bystanders first, plus the Pose2Sim traps: an empty entry and an empty keypoint list
            doc["people"] = extra[:1] + [{}] + doc["people"] + [{"person_id": [-1], "pose_keypoints_2d": []}] + extra[1:]
            with open(os.path.join(dst, cam, name), "w") as f:
                json.dump(doc, f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("exe")
    ap.add_argument("shared")
    ap.add_argument("work")
    ap.add_argument("folder")
    ap.add_argument("--bound-mm", type=float, required=True)
    ap.add_argument("--max-marker-mm", type=float, required=True)
    ap.add_argument("--inject-bystanders", action="store_true")
    args = ap.parse_args()
    real = os.path.join(args.shared, "realdata")
    trial = os.path.join(real, TRIAL)
    if not os.path.isdir(trial):
        print("SKIP: %s not found" % trial)
        return 77
    calib = os.path.join(real, CALIB)
    if os.path.isdir(args.work):
        shutil.rmtree(args.work)
    os.makedirs(args.work)
    folder = os.path.join(trial, args.folder)
    ours = os.path.join(args.work, "ours.trc")
    summary, stderr = triangulate(args.exe, calib, folder, ours)
    # Camera folders cam01_json.. are matched by order to cam_01..; the assignment is reported.
    assert summary["camera_matching"] == "order", summary["camera_matching"]
    assert [(a["camera"], a["folder"]) for a in summary["camera_folders"]] == \
        [("cam_0%d" % i, "cam0%d_json" % i) for i in range(1, 5)], summary["camera_folders"]
    assert "cam_01 <- folder cam01_json" in stderr, stderr
    ref_names, ref, ref_header = read_trc(os.path.join(trial, REFERENCE))
    names, rows, header = read_trc(ours)
    assert header["Units"] == ref_header["Units"] == "m"
    assert sorted(rows) == sorted(ref), (sorted(rows), sorted(ref))  # same Frame# numbering
    common = [n for n in ref_names if n in names]
    assert len(common) == 20, common  # all but Pose2Sim's Head
    medians = {}
    for n in common:
        d = sorted(math.dist(rows[f][n], ref[f][n]) * 1000 for f in ref if n in rows[f] and n in ref[f])
        assert len(d) == len(ref), "marker %s missing in %d frames" % (n, len(ref) - len(d))
        medians[n] = d[len(d) // 2] if len(d) % 2 else 0.5 * (d[len(d) // 2 - 1] + d[len(d) // 2])
    overall = sorted(medians.values())[len(medians) // 2]
    print("per-marker median distance to the reference (mm), %s:" % args.folder)
    for n in common:
        print("  %-10s %7.2f" % (n, medians[n]))
    print("median over markers: %.2f mm (bound %.1f), worst marker %s %.2f mm (bound %.1f)" %
          (overall, args.bound_mm, max(medians, key=medians.get), max(medians.values()), args.max_marker_mm))
    ok = overall <= args.bound_mm and max(medians.values()) <= args.max_marker_mm
    if args.inject_bystanders:
        crowd = os.path.join(args.work, "crowd")
        inject_bystanders(folder, crowd)
        crowd_trc = os.path.join(args.work, "crowd.trc")
        s2, _ = triangulate(args.exe, calib, crowd, crowd_trc)
        assert s2["frames_multi_person"] == len(ref), s2["frames_multi_person"]
        assert s2["frames_performer_lost"] == 0, s2["frames_performer_lost"]
        _, rows2, _ = read_trc(crowd_trc)
        worst = max(math.dist(rows2[f][n], rows[f][n]) for f in rows for n in rows[f])
        print("with injected bystanders: largest change %.3g mm" % (worst * 1000))
        if worst > 1e-6:
            print("FAIL: bystanders moved the skeleton")
            ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
