#!/usr/bin/python3
"""harness/make_motions: skeleton A layout, determinism and physical plausibility.

Usage: test_make_motions.py SOURCE_DIR WORK_DIR"""

import os
import shutil
import subprocess
import sys
import unittest

import numpy as np

from sbmpd_harness import bvh as bvh_fk, testing
import motion_metrics  # tests/motions/
from skeleton_a import EXPECTED_JOINTS, EXPECTED_PARENTS, expected_channels  # tests/motions/

SOURCE = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else \
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
WORK = os.path.abspath(sys.argv[2]) if len(sys.argv) > 2 else "/tmp/sbmpd_test_make_motions"
WORK = testing.run_folder(WORK)

CLIPS = ["builtin_start_walk_stop", "builtin_walk", "builtin_jump", "builtin_idle",
         "builtin_turn_walk"]
MAKE = os.path.join(SOURCE, "harness", "make_motions")


def generate(out):
    shutil.rmtree(out, ignore_errors=True)
    subprocess.run([sys.executable, MAKE, "--out", out], check=True, stderr=subprocess.DEVNULL)


class MakeMotions(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.a = os.path.join(WORK, "a")
        cls.b = os.path.join(WORK, "b")
        generate(cls.a)
        generate(cls.b)
        cls.m = {c: motion_metrics.measure(os.path.join(cls.a, c + ".bvh")) for c in CLIPS}

    def test_files_and_determinism(self):
        self.assertEqual(sorted(os.listdir(self.a)), sorted(c + ".bvh" for c in CLIPS))
        for c in CLIPS:
            with open(os.path.join(self.a, c + ".bvh"), "rb") as f1, \
                    open(os.path.join(self.b, c + ".bvh"), "rb") as f2:
                self.assertEqual(f1.read(), f2.read(), c + " differs between two runs")

    def test_skeleton_a_layout(self):
        for c in CLIPS:
            path = os.path.join(self.a, c + ".bvh")
            bvh = bvh_fk.parse_bvh(path)
            joints = [j for j in bvh.joints if not j.is_end]
            self.assertEqual([j.name for j in joints], EXPECTED_JOINTS, c)
            names = [j.name for j in bvh.joints]
            parents = [names[j.parent] if j.parent >= 0 else None for j in joints]
            self.assertEqual(parents, EXPECTED_PARENTS, c)
            self.assertEqual([tuple(j.channels) for j in joints],
                             [expected_channels(n) for n in EXPECTED_JOINTS], c)
            ends = [bvh.joints[j.parent].name for j in bvh.joints if j.is_end]
            self.assertEqual(sorted(ends), sorted(["LeftToe", "RightToe", "Head", "LFingers",
                                                   "LThumb", "RFingers", "RThumb"]), c)
            self.assertEqual(bvh.motion.shape[1], 96)
            self.assertEqual(bvh_fk.family_name(bvh), bvh_fk.FAMILY_A)
            with open(path) as f:
                text = f.read()
            self.assertIn("\nFrame Time: .0083333\n", text)
            # rest pose: arms hang down (fingers well below the shoulders, near the shoulder's x)
            rest = bvh_fk.Bvh(bvh.path, bvh.joints, np.zeros((1, 96)), bvh.frame_time)
            pos = bvh_fk.positions_m(rest)[0]
            sh, fi = pos[names.index("LeftShoulder")], pos[names.index("LFingers_end")]
            self.assertLess(fi[1], sh[1] - 0.6)
            self.assertLess(abs(fi[0] - sh[0]), 0.05)
            # height of an adult: top of head 1.65-1.85 m above the feet at rest
            self.assertTrue(1.65 < pos[:, 1].max() - pos[:, 1].min() < 1.85)

    def test_standing_height_and_floor(self):
        for c in CLIPS:
            m = self.m[c]
            # standing (first 0.5 s of every clip but the steady walk)
            if c != "builtin_walk":
                n = 60
                self.assertTrue(np.all((m["root_height"][:n] > 0.9) & (m["root_height"][:n] < 1.0)),
                                c)
                self.assertLess(m["toe_lowest"][:n].max(), 0.03, c)
                self.assertLess(m["speed_1s"][:1].max(), 0.05, c)
            # never through the floor
            self.assertGreater(m["lowest"].min(), -0.01, c)
            if c != "builtin_jump":  # always one foot on the floor
                self.assertLess(m["toe_lowest"].max(), 0.03, c)

    def test_no_foot_sliding(self):
        for c in CLIPS:
            self.assertLess(self.m[c]["toe_sliding"], 0.02, c)
            self.assertLess(self.m[c]["ankle_sliding"], 0.02, c)

    def test_no_joint_flips(self):
        for c in CLIPS:
            # 15 deg per frame at 120 fps is 1800 deg/s: only a flip would exceed it
            self.assertLess(self.m[c]["max_channel_step_deg"], 15.0, c)

    def test_walking_speed(self):
        w = self.m["builtin_walk"]["speed_1s"]
        self.assertTrue(np.all((w > 1.1) & (w < 1.35)), (w.min(), w.max()))
        self.assertTrue(np.all(self.m["builtin_walk"]["root_height"] > 0.85))
        s = self.m["builtin_start_walk_stop"]["speed_1s"]
        self.assertTrue(1.1 < s.max() < 1.35)
        self.assertLess(s[-1], 0.05)  # standing at the end

    def test_jump(self):
        m = self.m["builtin_jump"]
        rh = m["root_height"]
        self.assertGreater(rh.max(), rh[0] + 0.15)          # flight above standing height
        self.assertLess(rh.min(), rh[0] - 0.2)              # a crouch
        self.assertGreater(m["toe_airborne_frames"], int(0.2 * 120))  # both feet off >= 0.2 s
        self.assertLess(abs(rh[-1] - rh[0]), 0.02)          # stands again at the end

    def test_seconds_option(self):
        out = os.path.join(WORK, "long")
        shutil.rmtree(out, ignore_errors=True)
        subprocess.run([sys.executable, MAKE, "--out", out, "--seconds", "12", "--only",
                        "builtin_start_walk_stop", "builtin_idle"], check=True,
                       stderr=subprocess.DEVNULL)
        self.assertEqual(sorted(os.listdir(out)), ["builtin_idle.bvh", "builtin_start_walk_stop.bvh"])
        long_ = bvh_fk.parse_bvh(os.path.join(out, "builtin_start_walk_stop.bvh"))
        short = bvh_fk.parse_bvh(os.path.join(self.a, "builtin_start_walk_stop.bvh"))
        self.assertGreater(long_.frames, short.frames + 3 * 120)
        self.assertEqual(bvh_fk.parse_bvh(os.path.join(out, "builtin_idle.bvh")).frames, 12 * 120)
        m = motion_metrics.measure(os.path.join(out, "builtin_start_walk_stop.bvh"))
        self.assertLess(m["toe_sliding"], 0.02)
        r = subprocess.run([sys.executable, MAKE, "--out", out, "--seconds", "1"],
                           capture_output=True, text=True)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("--seconds", r.stderr)

    def test_turn(self):
        bvh = bvh_fk.parse_bvh(os.path.join(self.a, "builtin_turn_walk.bvh"))
        pos = bvh_fk.positions_m(bvh)
        names = [j.name for j in bvh.joints]
        lt, rt = pos[:, names.index("LeftToe")], pos[:, names.index("RightToe")]
        la, ra = pos[:, names.index("LeftAnkle")], pos[:, names.index("RightAnkle")]
        fwd = 0.5 * ((lt - la) + (rt - ra))
        heading = np.degrees(np.arctan2(fwd[:, 0], fwd[:, 2]))
        self.assertLess(abs(heading[0]), 3.0)
        self.assertLess(abs(heading[-1] - 60.0), 3.0)


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
