#!/usr/bin/env python3
"""End-to-end tests of the real-data features of `sbmpd triangulate` on synthetic captures
(`sbmpd synth`): bystanders, suspect cameras, "nothing triangulated" diagnostics, gap policy,
TRC output, keypoint-model errors. Needs no shared data."""
import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

from sbmpd_harness import skeleton_io

SBMPD = None


def run(*args, check=True):
    p = subprocess.run([SBMPD, *map(str, args)], capture_output=True, text=True, timeout=120)
    if check and p.returncode != 0:
        raise AssertionError("sbmpd %s failed (%d): %s" % (" ".join(map(str, args)), p.returncode, p.stderr))
    return p


def read_csv(path):
    """The skeleton CSV (skeleton_io) and its joints as lists, None where a joint is missing."""
    skel = skeleton_io.read_skeleton(path)
    poses = [[None if np.isnan(j).any() else [float(v) for v in j] for j in frame] for frame in skel.joints]
    return skel, poses


def slurp(path):
    with open(path) as f:
        return f.read()


def edit_people(folder, fn):
    """Rewrites every JSON file: doc["people"] = fn(camera_index, frame_index, people)."""
    cams = sorted(os.listdir(folder))
    for ci, cam in enumerate(cams):
        for fi, name in enumerate(sorted(os.listdir(os.path.join(folder, cam)))):
            path = os.path.join(folder, cam, name)
            with open(path) as f:
                doc = json.load(f)
            doc["people"] = fn(ci, fi, doc["people"])
            with open(path, "w") as f:
                json.dump(doc, f)


class RealDataCli(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="sbmpd_rd_cli_")
        cls.cap = os.path.join(cls.tmp, "cap")
        run("synth", "-o", cls.cap, "--frames", 24, "--cameras", 12, "--noise-px", 1, "--stand-frames", 4)
        _, cls.truth = read_csv(os.path.join(cls.cap, "landmarks.csv"))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def copy(self, name):
        dst = os.path.join(self.tmp, name)
        shutil.copytree(self.cap, dst)
        return dst

    def triangulate(self, cap, out, *extra, check=True):
        return run("triangulate", "--calib", os.path.join(cap, "calibration.toml"), "--keypoints",
                   os.path.join(cap, "keypoints"), "-o", out, *extra, check=check)

    def max_error(self, poses):
        worst = 0.0
        for f, joints in enumerate(poses):
            for j, p in enumerate(joints):
                if p is not None and self.truth[f][j] is not None:
                    worst = max(worst, math.dist(p, self.truth[f][j]))
        return worst

    def test_bystanders_do_not_pull_the_skeleton(self):
        cap = self.copy("crowd")

        def add_bystander(ci, fi, people):
            kp = list(people[0]["pose_keypoints_2d"])
            for i in range(0, len(kp), 3):
                if kp[i + 2] > 0:
                    kp[i] += 400.0  # ~1 m beside the performer at 3 m
                    kp[i + 2] = 0.99
            return [{"person_id": [-1], "pose_keypoints_2d": kp}] + people if ci % 3 != 2 else people

        edit_people(os.path.join(cap, "keypoints"), add_bystander)
        out = os.path.join(self.tmp, "crowd.csv")
        s = json.loads(self.triangulate(cap, out, "--json").stdout)
        self.assertEqual(s["frames_multi_person"], 24)
        self.assertEqual(s["frames_performer_lost"], 0)
        _, poses = read_csv(out)
        self.assertLess(self.max_error(poses), 0.02)

    def test_miscalibrated_camera_is_suspect(self):
        cap = self.copy("badcam")
        calib = os.path.join(cap, "calibration.toml")
        text = slurp(calib)
        tables = text.split("\n[")
        victim = 4  # the fifth camera table
        m = re.search(r"rotation = \[ *([-0-9.e+]+)", tables[victim])
        self.assertIsNotNone(m)
        tables[victim] = tables[victim].replace(m.group(0), m.group(0).replace(m.group(1), repr(float(m.group(1)) + 0.02)))
        name = re.search(r'name = "([^"]+)"', tables[victim]).group(1)
        with open(calib, "w") as f:
            f.write("\n[".join(tables))
        p = self.triangulate(cap, os.path.join(self.tmp, "badcam.csv"), "--json")
        s = json.loads(p.stdout)
        self.assertEqual(s["suspect_cameras"], [name])
        self.assertIn("suspect cameras", p.stderr)
        clean = json.loads(self.triangulate(self.cap, os.path.join(self.tmp, "clean.csv"), "--json").stdout)
        self.assertEqual(clean["suspect_cameras"], [])
        self.assertEqual(clean["camera_matching"], "name")

    def test_nothing_triangulated_says_why(self):
        cap = self.copy("nobody")
        edit_people(os.path.join(cap, "keypoints"), lambda ci, fi, people: [])
        p = self.triangulate(cap, os.path.join(self.tmp, "nobody.csv"))
        self.assertIn("no joint was triangulated: no camera's files hold a person", p.stderr)
        cap2 = self.copy("lowconf")

        def weak(ci, fi, people):
            kp = list(people[0]["pose_keypoints_2d"])
            for i in range(2, len(kp), 3):
                kp[i] = min(kp[i], 0.1)
            return [{"person_id": [-1], "pose_keypoints_2d": kp}]

        edit_people(os.path.join(cap2, "keypoints"), weak)
        p = self.triangulate(cap2, os.path.join(self.tmp, "lowconf.csv"))
        self.assertIn("fewer than 2 cameras have joints at confidence", p.stderr)

    def test_gap_policy(self):
        cap = self.copy("gaps")

        def drop_neck(ci, fi, people):
            if 10 <= fi <= 12:  # 3 frames without a neck in any view
                kp = list(people[0]["pose_keypoints_2d"])
                kp[3:6] = [0.0, 0.0, 0.0]
                people = [{"person_id": [-1], "pose_keypoints_2d": kp}]
            return people

        edit_people(os.path.join(cap, "keypoints"), drop_neck)
        filled, off = os.path.join(self.tmp, "filled.csv"), os.path.join(self.tmp, "off.csv")
        s = json.loads(self.triangulate(cap, filled, "--json").stdout)
        self.assertEqual(s["gaps"]["joints_filled"], 3)
        skel, poses = read_csv(filled)
        for f in (10, 11, 12):
            self.assertIsNotNone(poses[f][1])
            self.assertEqual(skel.column("Neck_views")[f], 0.0)  # interpolated: no views
            self.assertLess(math.dist(poses[f][1], self.truth[f][1]), 0.03)
        self.triangulate(cap, off, "--max-gap", 2)
        _, poses_off = read_csv(off)
        for f in (10, 11, 12):
            self.assertIsNone(poses_off[f][1])

    def test_trc_output_is_y_up(self):
        csv_out, trc_out = os.path.join(self.tmp, "both.csv"), os.path.join(self.tmp, "both.trc")
        self.triangulate(self.cap, csv_out, "--trc", trc_out, "--fps", 30)
        _, poses = read_csv(csv_out)
        lines = slurp(trc_out).split("\n")
        self.assertEqual(lines[2].split("\t")[:5], ["30", "30", "24", "25", "m"])
        row = lines[5].split("\t")
        self.assertEqual(row[0], "1")
        nose = [float(v) for v in row[2:5]]
        x, y, z = poses[0][0]
        self.assertAlmostEqual(nose[0], y, places=6)
        self.assertAlmostEqual(nose[1], z, places=6)  # up
        self.assertAlmostEqual(nose[2], x, places=6)
        only = os.path.join(self.tmp, "only.trc")
        self.triangulate(self.cap, only)
        self.assertTrue(slurp(only).startswith("PathFileType\t4\t(X/Y/Z)\tonly.trc\n"))

    def test_unknown_model_is_a_clean_error(self):
        out = os.path.join(self.tmp, "none.csv")
        p = self.triangulate(self.cap, out, "--model", "coco99", check=False)
        self.assertNotEqual(p.returncode, 0)
        err = p.stderr.strip()
        self.assertEqual(len(err.splitlines()), 1, err)
        self.assertIn("no keypoint model 'coco99' (known: body25, body25b)", err)
        self.assertFalse(os.path.exists(out))


def main():
    global SBMPD
    ap = argparse.ArgumentParser()
    ap.add_argument("--sbmpd", required=True)
    args, rest = ap.parse_known_args()
    SBMPD = args.sbmpd
    unittest.main(argv=[sys.argv[0]] + rest)


if __name__ == "__main__":
    main()
