#!/usr/bin/python3
"""bvh_fk on the real CMU clips of ../shared/mocap, and make_motions against skeleton A's
conventions as 131_01.bvh shows them. Exits 77 (skipped) when ../shared/mocap is missing.

Usage: test_shared_mocap.py SOURCE_DIR SHARED_DIR WORK_DIR"""

import os
import subprocess
import sys
import unittest

import numpy as np

from sbmpd_harness import bvh as bvh_fk, testing
from sbmpd_harness.units import MOCAP_UNIT_M
from skeleton_a import EXPECTED_JOINTS, EXPECTED_PARENTS, expected_channels  # tests/motions/

SOURCE, SHARED, WORK = (os.path.abspath(a) for a in sys.argv[1:4])
MOCAP = os.path.join(SHARED, "mocap")
if not os.path.isfile(os.path.join(MOCAP, "131_01.bvh")):
    print("skipped: %s/131_01.bvh not found" % MOCAP)
    sys.exit(77)
WORK = testing.run_folder(WORK)


def layout(bvh):
    names = [j.name for j in bvh.joints]
    return [(j.name, names[j.parent] if j.parent >= 0 else None, tuple(j.channels), j.is_end)
            for j in bvh.joints]


class SharedMocap(unittest.TestCase):
    def test_131_01_is_skeleton_a_as_documented(self):
        bvh = bvh_fk.parse_bvh(os.path.join(MOCAP, "131_01.bvh"))
        self.assertEqual(bvh_fk.family_name(bvh), bvh_fk.FAMILY_A)
        joints = [j for j in bvh.joints if not j.is_end]
        self.assertEqual([j.name for j in joints], EXPECTED_JOINTS)
        names = [j.name for j in bvh.joints]
        self.assertEqual([names[j.parent] if j.parent >= 0 else None for j in joints],
                         EXPECTED_PARENTS)
        self.assertEqual([tuple(j.channels) for j in joints],
                         [expected_channels(n) for n in EXPECTED_JOINTS])
        self.assertEqual(bvh.frames, 994)
        self.assertAlmostEqual(bvh.fps, 120.0, delta=0.01)
        pos = bvh_fk.positions_m(bvh)
        # README: hips 0.93-1.01 m while walking, head joint about 1.33 m; the deep knee bend
        # takes the hips to 0.50 m. The README gives the lowest joint as -1.0 to +0.3 units
        # (every 20th frame); this FK, like Blender's own BVH importer (checked by hand: frame
        # 877, LeftToe head at 1.76 units in both), finds -0.41 to +1.41 units: the standing
        # feet of this take are 6-10 cm above Y = 0.
        self.assertTrue(0.9 < np.median(pos[:, 0, 1]) < 1.0)
        self.assertTrue(0.45 < pos[:, 0, 1].min() < 0.55)
        self.assertTrue(1.25 < np.median(pos[:, names.index("Head"), 1]) < 1.40)
        low = pos[::20, :, 1].min(axis=1) / MOCAP_UNIT_M
        self.assertGreater(low.min(), -0.6)
        self.assertLess(low.max(), 1.5)
        # rest pose: arms hang down along -Y
        rest = bvh_fk.Bvh(bvh.path, bvh.joints, np.zeros((1, bvh.motion.shape[1])), bvh.frame_time)
        rp = bvh_fk.positions_m(rest)[0]
        self.assertLess(rp[names.index("LFingers_end"), 1], rp[names.index("LeftShoulder"), 1] - 0.4)

    def test_builtin_clips_share_131_01_layout(self):
        out = os.path.join(WORK, "builtin")
        subprocess.run([sys.executable, os.path.join(SOURCE, "harness", "make_motions"), "--out", out,
                        "--only", "builtin_walk"], check=True, stderr=subprocess.DEVNULL)
        ours = bvh_fk.parse_bvh(os.path.join(out, "builtin_walk.bvh"))
        cmu = bvh_fk.parse_bvh(os.path.join(MOCAP, "131_01.bvh"))
        self.assertEqual(layout(ours), layout(cmu))
        self.assertEqual(ours.motion.shape[1], cmu.motion.shape[1])
        self.assertAlmostEqual(ours.frame_time, cmu.frame_time, places=7)
        # same scale and floor conventions: hips and lowest joint in the same ranges
        po, pc = bvh_fk.positions_m(ours), bvh_fk.positions_m(cmu)
        self.assertLess(abs(np.median(po[:, 0, 1]) - np.median(pc[:, 0, 1])), 0.1)
        self.assertLess(abs(np.median(po[:, :, 1].min(axis=1)) - np.median(pc[:, :, 1].min(axis=1))), 0.05)

    def test_skeleton_b_clips_parse(self):
        for f in sorted(os.listdir(MOCAP)):
            if not f.endswith(".bvh") or f.startswith("131_"):
                continue
            bvh = bvh_fk.parse_bvh(os.path.join(MOCAP, f))
            self.assertEqual(bvh_fk.family_name(bvh), bvh_fk.FAMILY_B, f)
            self.assertEqual(bvh.motion.shape[1], 132, f)
            pos = bvh_fk.positions_m(bvh)
            low = pos[::20, :, 1].min(axis=1)
            self.assertTrue(np.all((low > -0.03) & (low < 0.5)), f)
            # frame 0 is a T-pose: the hands out along +/-X at shoulder height
            names = [j.name for j in bvh.joints]
            lh, rh = pos[0, names.index("lHand")], pos[0, names.index("rHand")]
            self.assertGreater(abs(lh[0] - rh[0]), 1.2, f)


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
