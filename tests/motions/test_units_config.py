#!/usr/bin/python3
"""sbmpd_harness.units (frame counts agree with the Blender export's resampling), .config
(sbmpd.toml with a --config FILE merged over it, bad files rejected with one line naming them)
and .skeleton_io (the skeleton CSV reader and writer round-trip every value).

Usage: test_units_config.py WORK_DIR"""

import os
import subprocess
import sys
import types
import unittest

import numpy as np

from sbmpd_harness import REPO, config, skeleton_io, testing, units

import sbmpd_retarget  # blender_scripts/, on sys.path through the package

WORK = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else "/tmp/sbmpd_test_units_config"
WORK = testing.run_folder(WORK)


def write(name, text):
    path = os.path.join(WORK, name)
    with open(path, "w") as f:
        f.write(text)
    return path


class Units(unittest.TestCase):
    def test_exported_frames_match_the_export_resampling(self):
        cases = 0
        for frame_time in (1 / 120.0, 0.0083333, 1 / 60.0, 1 / 30.0, 1 / 100.0, 1 / 24.0, 1 / 119.88):
            for frames in (1, 2, 3, 4, 5, 97, 120, 961, 994):
                for drop in (0, 1, 8):
                    if drop >= frames:
                        continue
                    fake = types.SimpleNamespace(fps=1.0 / frame_time, frames=frames, frame_time=frame_time,
                                                 path="fake.bvh")
                    rows = sbmpd_retarget.resample_indices(fake, {"drop_leading_frames": drop})
                    self.assertEqual(units.exported_frames(frames, frame_time, drop), len(rows),
                                     (frames, frame_time, drop))
                    cases += 1
        self.assertGreater(cases, 140)

    def test_family_units_are_the_family_files(self):
        families = {f["name"]: f["units_m"] for f in sbmpd_retarget.load_families(units.RIGS)}
        self.assertEqual(units.MOCAP_UNIT_M, families["cmu_hahne_3dsmax"])
        self.assertEqual(units.CM_M, families["cmu_daz"])


class Config(unittest.TestCase):
    def test_defaults_are_sbmpd_toml(self):
        cfg = config.load()
        self.assertEqual(cfg["similarity"]["window_m"], 2)
        self.assertEqual(cfg["evaluation"]["tgt_window_m"], 2)
        self.assertEqual(cfg["triangulation"]["min_confidence"], 0.3)
        self.assertEqual(config.DEFAULT_FILE, os.path.join(REPO, "sbmpd.toml"))

    def test_file_merged_over_defaults(self):
        path = write("study.toml", "[similarity]\nwindow_m = 3\n[triangulation]\nmin_confidence = 1\n")
        cfg = config.load(path)
        self.assertEqual(cfg["similarity"]["window_m"], 3)
        self.assertEqual(cfg["triangulation"]["min_confidence"], 1.0)  # an int stands for a float
        self.assertIsInstance(cfg["triangulation"]["min_confidence"], float)
        self.assertEqual(cfg["similarity"]["min_common_joints"], config.load()["similarity"]["min_common_joints"])
        self.assertEqual(cfg["evaluation"], config.load()["evaluation"])

    def test_bad_files_name_the_file(self):
        for name, text, words in (("unknown_key.toml", "[similarity]\nwindw_m = 3\n", "windw_m"),
                                  ("unknown_section.toml", "[similarty]\nwindow_m = 3\n", "similarty"),
                                  ("wrong_type.toml", "[similarity]\nwindow_m = \"two\"\n", "window_m"),
                                  ("not_toml.toml", "[similarity\nwindow_m = 3\n", "TOML")):
            path = write(name, text)
            with self.assertRaises(config.ConfigError) as e:
                config.load(path)
            self.assertIn(path, str(e.exception))
            self.assertIn(words, str(e.exception))
        with self.assertRaises(config.ConfigError):
            config.load(os.path.join(WORK, "missing.toml"))

    def test_entry_point_rejects_a_bad_config(self):
        path = write("bad.toml", "[export]\nnoise = 3\n")
        p = subprocess.run([sys.executable, os.path.join(REPO, "harness", "export_batch"), "--config", path,
                            "--clips", WORK, "--out", os.path.join(WORK, "out"), "--dry-run"],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 2)
        self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
        self.assertIn(path, p.stderr)
        self.assertFalse(os.path.exists(os.path.join(WORK, "out")))


class SkeletonIo(unittest.TestCase):
    def test_round_trip_keeps_every_value(self):
        rng = np.random.default_rng(4)
        joints = rng.normal(0, 1, (7, 25, 3)) * 10.0 ** rng.integers(-12, 3, (7, 25, 3))
        joints[2, 5] = np.nan
        joints[6, :] = np.nan
        path = os.path.join(WORK, "a.csv")
        skeleton_io.write_skeleton(path, joints, frame=np.arange(10, 17))
        s = skeleton_io.read_skeleton(path)
        self.assertTrue(np.array_equal(s.joints, joints, equal_nan=True))
        self.assertEqual(list(s.frame), list(range(10, 17)))
        with open(path) as f:
            self.assertEqual(f.readline().strip().split(","), skeleton_io.HEADER)
        n = skeleton_io.concatenate([path, path], os.path.join(WORK, "ab.csv"))
        ab = skeleton_io.read_skeleton(os.path.join(WORK, "ab.csv"))
        self.assertEqual(n, 14)
        self.assertEqual(list(ab.frame), list(range(14)))
        self.assertTrue(np.array_equal(ab.joints[7:], joints, equal_nan=True))

    def test_extra_columns_and_errors(self):
        header = skeleton_io.HEADER + ["Nose_views"]
        row = ["0"] + ["0.5"] * 75 + ["3"]
        path = write("extra.csv", ",".join(header) + "\n" + ",".join(row) + "\n")
        s = skeleton_io.read_skeleton(path)
        self.assertEqual(s.column("Nose_views")[0], 3.0)
        self.assertEqual(s.joints.shape, (1, 25, 3))
        for name, text in (("bad_header.csv", "frame,x\n0,1\n"),
                           ("short_row.csv", ",".join(header) + "\n0,1,2\n"),
                           ("not_number.csv", ",".join(header) + "\n" + ",".join(row[:-1] + ["x"]) + "\n")):
            with self.assertRaises(skeleton_io.SkeletonError) as e:
                skeleton_io.read_skeleton(write(name, text))
            self.assertIn(name, str(e.exception))


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
