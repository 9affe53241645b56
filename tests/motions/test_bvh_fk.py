#!/usr/bin/python3
"""sbmpd_harness.bvh: channel-order semantics, parsing robustness, and the Euler decomposition
of sbmpd_harness.motions (round trip through the BVH composition). Needs harness/ on PYTHONPATH
(tests/motions/CMakeLists.txt sets it)."""

import random
import sys
import unittest

import numpy as np

from sbmpd_harness import bvh as bvh_fk
from sbmpd_harness import motions as mm


def tiny_bvh(root_channels, joint_channels, values, newline="\n"):
    lines = ["HIERARCHY", "ROOT Hips", "{", "\tOFFSET 0 0 0",
             "\tCHANNELS %d %s" % (len(root_channels), " ".join(root_channels)),
             "\tJOINT Arm", "\t{", "\t\tOFFSET 0 1 0",
             "\t\tCHANNELS %d %s" % (len(joint_channels), " ".join(joint_channels)),
             "\t\tEnd Site", "\t\t{", "\t\t\tOFFSET 0 2 0", "\t\t}", "\t}", "}",
             "MOTION", "Frames: %d" % len(values), "Frame Time:\t0.00833333"]
    lines += [" ".join("%g" % v for v in row) for row in values]
    return newline.join(lines) + newline


class ChannelOrder(unittest.TestCase):
    def test_first_listed_rotation_is_outermost(self):
        # Zrotation 90 then Xrotation 90: R = Rz(90) Rx(90), so (0,2,0) -> Rx: (0,0,2) -> Rz: (0,0,2)
        text = tiny_bvh(["Xposition", "Yposition", "Zposition", "Zrotation", "Xrotation", "Yrotation"],
                        ["Zrotation", "Xrotation", "Yrotation"],
                        [[0, 0, 0, 0, 0, 0, 90, 90, 0]])
        bvh = bvh_fk.parse_bvh(text)
        pos, _ = bvh_fk.forward_kinematics(bvh)
        np.testing.assert_allclose(pos[0, 1], [0, 1, 0], atol=1e-12)
        np.testing.assert_allclose(pos[0, 2], [0, 1, 2], atol=1e-12)  # not (-2, 1, 0)

    def test_root_rotation_moves_children_and_translation_adds(self):
        text = tiny_bvh(["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"],
                        ["Zrotation", "Yrotation", "Xrotation"],
                        [[1, 2, 3, 90, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0, 0, 0, 0]], newline="\r\n")
        bvh = bvh_fk.parse_bvh(text)
        self.assertEqual(bvh.frames, 2)
        self.assertAlmostEqual(bvh.fps, 120.0, places=3)
        pos, _ = bvh_fk.forward_kinematics(bvh)
        np.testing.assert_allclose(pos[0, 0], [1, 2, 3])
        np.testing.assert_allclose(pos[0, 1], [0, 2, 3], atol=1e-12)  # Rz(90) (0,1,0) = (-1,0,0)
        np.testing.assert_allclose(pos[1, 2], [0, 3, 0], atol=1e-12)

    def test_broken_files_raise(self):
        good = tiny_bvh(["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"],
                        ["Zrotation", "Yrotation", "Xrotation"], [[0] * 9])
        with self.assertRaises(ValueError):
            bvh_fk.parse_bvh(good.replace("0 0 0 0 0 0 0 0 0", "0 0 0 0 0 0 0 0"))
        with self.assertRaises(ValueError):
            bvh_fk.parse_bvh(good.replace("Zrotation Yrotation Xrotation\n\t\tEnd",
                                          "Wrotation Yrotation Xrotation\n\t\tEnd"))
        with self.assertRaises(ValueError):
            bvh_fk.units_to_metres(bvh_fk.parse_bvh(good))  # unknown family


class EulerRoundTrip(unittest.TestCase):
    def test_make_motions_decomposition_matches_bvh_composition(self):
        rng = random.Random(1)
        for _ in range(200):
            m = mm.mat_mul(mm.rot_y(rng.uniform(-3, 3)),
                           mm.mat_mul(mm.rot_x(rng.uniform(-1.3, 1.3)), mm.rot_z(rng.uniform(-3, 3))))
            z, y, x = mm.euler_zyx(m)
            r = (bvh_fk.axis_rotation("Z", [z]) @ bvh_fk.axis_rotation("Y", [y])
                 @ bvh_fk.axis_rotation("X", [x]))[0]
            np.testing.assert_allclose(r, np.array(m), atol=1e-9)
            z, x, y = mm.euler_zxy(m)
            r = (bvh_fk.axis_rotation("Z", [z]) @ bvh_fk.axis_rotation("X", [x])
                 @ bvh_fk.axis_rotation("Y", [y]))[0]
            np.testing.assert_allclose(r, np.array(m), atol=1e-9)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]], verbosity=2)
