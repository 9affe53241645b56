#!/usr/bin/env python3
"""End-to-end tests of `sbmpd triangulate` and `sbmpd similarity`: contracts, errors, atomic outputs."""
import argparse
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import numpy as np

SBMPD = None
# Every subcommand sbmpd must offer (a command that fails to register drops out of `sbmpd --help`).
COMMANDS = ["compose", "config", "cost", "graph", "library", "loops", "matchpoints", "roc", "similarity", "synth", "tgt",
            "triangulate"]
SOURCE = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(SOURCE, "harness"))
from sbmpd_harness import skeleton_io  # noqa: E402


def run(*args, check=True):
    p = subprocess.run([SBMPD, *map(str, args)], capture_output=True, text=True, timeout=300)
    if check and p.returncode != 0:
        raise AssertionError(f"sbmpd {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
    return p


def read_skeleton(path):
    """(header, joints F x 25 x 3) of a skeleton CSV, read by the harness's reader (skeleton_io)."""
    skel = skeleton_io.read_skeleton(path)
    return skel.columns, skel.joints


class Cli(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="sbmpd_cli_")
        cls.perfect = os.path.join(cls.tmp, "perfect")
        run("synth", "-o", cls.perfect, "--frames", 40, "--noise-px", 0, "--distorted")
        cls.noisy = os.path.join(cls.tmp, "noisy")
        run("synth", "-o", cls.noisy, "--frames", 40, "--noise-px", 2, "--seed", 3)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def copy_capture(self, name):
        dst = os.path.join(self.tmp, name)
        shutil.copytree(self.noisy, dst)
        return dst

    def assert_clean_failure(self, proc, needle, outputs):
        self.assertNotEqual(proc.returncode, 0)
        err = proc.stderr.strip()
        self.assertEqual(len(err.splitlines()), 1, err)
        self.assertIn(needle, err)
        for o in outputs:
            self.assertFalse(os.path.exists(o), o)
            folder = os.path.dirname(o) or "."
            self.assertFalse([f for f in os.listdir(folder) if ".tmp-" in f], "temporary file left behind")

    def test_help_for_every_command(self):
        """Every subcommand `sbmpd --help` lists answers --help with exit 0, its description, its
        usage line and its options; a command of COMMANDS missing from the list fails."""
        p = run("--help")
        listed = {}
        section = None
        for line in p.stdout.splitlines():
            if line and not line[0].isspace():
                section = line.strip()
            elif section == "Subcommands:" and line.strip():
                name, _, description = line.strip().partition(" ")
                listed[name] = description.strip()
        missing = sorted(set(COMMANDS) - set(listed))
        self.assertEqual(missing, [], f"commands missing from `sbmpd --help`: {missing}\n{p.stdout}")
        for cmd, description in sorted(listed.items()):
            with self.subTest(command=cmd):
                h = run(cmd, "--help")
                self.assertEqual(h.stderr, "")
                lines = h.stdout.splitlines()
                self.assertEqual(lines[0], description)
                self.assertTrue(any(l.startswith("Usage:") and f"sbmpd {cmd}" in l for l in lines), h.stdout)
                self.assertIn("Options:", lines)
                options = [l.split()[0] for l in lines[lines.index("Options:") + 1:] if l.lstrip().startswith("-")]
                self.assertIn("-h,--help", options)
                if "Subcommands:" in lines:  # a command group (sbmpd library): its subcommands answer too
                    subs = [l.split()[0] for l in lines[lines.index("Subcommands:") + 1:] if l.startswith("  ")]
                    self.assertGreater(len(subs), 0, h.stdout)
                    for sub in subs:
                        hs = run(cmd, sub, "--help")
                        self.assertEqual(hs.stderr, "", f"{cmd} {sub} --help")
                        self.assertIn("Options:", hs.stdout.splitlines(), f"{cmd} {sub} --help")
                else:
                    self.assertGreater(len(options), 1, f"{cmd} --help lists no option of its own:\n{h.stdout}")

    def test_perfect_detections_triangulate_exactly(self):
        out = os.path.join(self.tmp, "perfect.csv")
        p = run("triangulate", "--calib", f"{self.perfect}/calibration.toml", "--keypoints",
                f"{self.perfect}/keypoints", "-o", out, "--json")
        summary = json.loads(p.stdout)
        self.assertEqual(summary["frames"], 40)
        self.assertEqual(summary["share_triangulated"], 1.0)
        self.assertEqual(len(summary["cameras"]), 53)
        header, tri = read_skeleton(out)
        self.assertEqual(header[:4], ["frame", "Nose_x", "Nose_y", "Nose_z"])
        self.assertEqual(header[75], "RHeel_z")
        _, truth = read_skeleton(f"{self.perfect}/landmarks.csv")
        # OpenPose JSON keeps 6 decimals of a pixel: ~1e-6 px, far below a micrometre here.
        self.assertLess(np.nanmax(np.linalg.norm(tri - truth, axis=2)), 1e-5)

    def test_noisy_summary_and_similarity_contract(self):
        out = os.path.join(self.tmp, "noisy.csv")
        p = run("triangulate", "--calib", f"{self.noisy}/calibration.toml", "--keypoints",
                f"{self.noisy}/keypoints", "-o", out)
        self.assertIn("median reprojection error", p.stdout)
        self.assertIn("cam_52", p.stdout)
        s_path, n_path, png = (os.path.join(self.tmp, x) for x in ("S.npy", "N.npy", "S.png"))
        p = run("similarity", out, "--window", 2, "-o", s_path, "--normalized", n_path, "--heatmap", png, "--json")
        info = json.loads(p.stdout)
        S, N = np.load(s_path), np.load(n_path)
        self.assertEqual(S.shape, (40, 40))
        self.assertEqual(info["rows"], 40)
        np.testing.assert_array_equal(S, S.T)
        self.assertAlmostEqual(float(np.nanmax(N)), 1.0)
        self.assertAlmostEqual(info["max_filtered_distance_m"], float(np.nanmax(S)))
        np.testing.assert_allclose(N, S / np.nanmax(S))
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        # A against B: rows of A, columns of B.
        b_csv = os.path.join(self.tmp, "b.csv")
        with open(out) as f:
            lines = f.read().splitlines()
        with open(b_csv, "w") as f:
            f.write("\n".join(lines[:26]) + "\n")
        run("similarity", out, b_csv, "--window", 1, "-o", s_path)
        self.assertEqual(np.load(s_path).shape, (40, 25))

    def test_synth_rig_is_the_blender_rig(self):
        """`sbmpd synth` writes the cameras blender_scripts/sbmpd_rig.py makes of rigs/studio53.json:
        same names, intrinsics and poses, and the same --cameras subset."""
        sys.path.insert(0, os.path.join(SOURCE, "blender_scripts"))
        import sbmpd_rig
        rig, cams = sbmpd_rig.load_rig(os.path.join(SOURCE, "rigs", "studio53.json"))
        sixteen = os.path.join(self.tmp, "sixteen")
        run("synth", "-o", sixteen, "--frames", 1, "--cameras", 16)
        for folder, expected in ((self.noisy, cams), (sixteen, sbmpd_rig.select_cameras(rig, cams, 16))):
            with open(os.path.join(folder, "calibration.toml")) as f:
                written = sbmpd_rig.parse_calibration_toml(f.read())
            self.assertEqual([c["name"] for c in written], [c.name for c in expected])
            for w, e in zip(written, expected):
                np.testing.assert_allclose(w["K"], e.K, atol=1e-9, err_msg=e.name)
                np.testing.assert_allclose(w["R"], e.R, atol=1e-9, err_msg=e.name)
                np.testing.assert_allclose(w["t"], e.t, atol=1e-9, err_msg=e.name)
                np.testing.assert_allclose(-w["R"].T @ w["t"], e.centre, atol=1e-9, err_msg=e.name)
                self.assertEqual([float(v) for v in w["size"]], [2048.0, 2048.0])
                self.assertFalse(any(w["dist"]), e.name)

    def test_deterministic_outputs(self):
        a, b = os.path.join(self.tmp, "d1"), os.path.join(self.tmp, "d2")
        run("synth", "-o", a, "--frames", 5, "--seed", 9)
        run("synth", "-o", b, "--frames", 5, "--seed", 9)
        for rel in ["calibration.toml", "landmarks.csv", "keypoints/cam_07/cam_07_000000000003_keypoints.json"]:
            with open(os.path.join(a, rel), "rb") as fa, open(os.path.join(b, rel), "rb") as fb:
                self.assertEqual(fa.read(), fb.read(), rel)

    def test_truncated_json_fails_cleanly(self):
        cap = self.copy_capture("trunc")
        f = f"{cap}/keypoints/cam_05/cam_05_000000000007_keypoints.json"
        with open(f) as fh:
            text = fh.read()
        with open(f, "w") as fh:
            fh.write(text[: len(text) // 2])
        out = os.path.join(cap, "out.csv")
        p = run("triangulate", "--calib", f"{cap}/calibration.toml", "--keypoints", f"{cap}/keypoints", "-o", out, check=False)
        self.assert_clean_failure(p, "cam_05_000000000007_keypoints.json: invalid JSON", [out])

    def test_wrong_keypoint_count_fails_cleanly(self):
        cap = self.copy_capture("count")
        f = f"{cap}/keypoints/cam_01/cam_01_000000000002_keypoints.json"
        with open(f, "w") as fh:
            json.dump({"version": 1.3, "people": [{"pose_keypoints_2d": [1.0] * 54}]}, fh)
        out = os.path.join(cap, "out.csv")
        p = run("triangulate", "--calib", f"{cap}/calibration.toml", "--keypoints", f"{cap}/keypoints", "-o", out, check=False)
        self.assert_clean_failure(p, "54 keypoint values, expected 75", [out])

    def test_nan_in_json_fails_cleanly(self):
        cap = self.copy_capture("nan")
        f = f"{cap}/keypoints/cam_02/cam_02_000000000004_keypoints.json"
        with open(f) as fh:
            text = fh.read()
        with open(f, "w") as fh:
            fh.write(text.replace("[", "[NaN,", 2).replace("[NaN,", "[", 1))
        out = os.path.join(cap, "out.csv")
        p = run("triangulate", "--calib", f"{cap}/calibration.toml", "--keypoints", f"{cap}/keypoints", "-o", out, check=False)
        self.assert_clean_failure(p, "cam_02_000000000004_keypoints.json", [out])

    def test_folder_without_calibration_and_empty_folder(self):
        cap = self.copy_capture("stray")
        os.rename(f"{cap}/keypoints/cam_10", f"{cap}/keypoints/cam_99")
        out = os.path.join(cap, "out.csv")
        p = run("triangulate", "--calib", f"{cap}/calibration.toml", "--keypoints", f"{cap}/keypoints", "-o", out, check=False)
        self.assert_clean_failure(p, "cam_99: camera folder has no camera named 'cam_99'", [out])
        shutil.rmtree(f"{cap}/keypoints/cam_99")
        os.makedirs(f"{cap}/keypoints/cam_10")
        p = run("triangulate", "--calib", f"{cap}/calibration.toml", "--keypoints", f"{cap}/keypoints", "-o", out, check=False)
        self.assert_clean_failure(p, "cam_10: camera folder holds no .json", [out])
        empty = os.path.join(cap, "empty")
        os.makedirs(empty)
        p = run("triangulate", "--calib", f"{cap}/calibration.toml", "--keypoints", empty, "-o", out, check=False)
        self.assert_clean_failure(p, "no camera subfolders", [out])

    def test_calibrated_camera_without_folder_is_reported_and_skipped(self):
        cap = self.copy_capture("skip")
        shutil.rmtree(f"{cap}/keypoints/cam_20")
        out = os.path.join(cap, "out.csv")
        p = run("triangulate", "--calib", f"{cap}/calibration.toml", "--keypoints", f"{cap}/keypoints", "-o", out, "--json")
        self.assertIn("cam_20", p.stderr)
        self.assertEqual(json.loads(p.stdout)["cameras_without_folder"], ["cam_20"])
        self.assertTrue(os.path.exists(out))

    def test_bad_calibration_and_bad_csv(self):
        cap = self.copy_capture("badcal")
        with open(f"{cap}/calibration.toml", "a") as fh:
            fh.write("\n[broken]\nname = \"broken\"\nsize = [1]\n")
        out = os.path.join(cap, "out.csv")
        p = run("triangulate", "--calib", f"{cap}/calibration.toml", "--keypoints", f"{cap}/keypoints", "-o", out, check=False)
        self.assert_clean_failure(p, "camera 'broken'", [out])
        bad = os.path.join(cap, "bad.csv")
        with open(bad, "w") as fh:
            fh.write("frame,x\n1,2\n")
        s = os.path.join(cap, "S.npy")
        p = run("similarity", bad, "-o", s, check=False)
        self.assert_clean_failure(p, "bad.csv: line 1: header", [s])

    def test_missing_output_folder(self):
        out = os.path.join(self.tmp, "no_such_dir", "x.csv")
        p = run("triangulate", "--calib", f"{self.noisy}/calibration.toml", "--keypoints", f"{self.noisy}/keypoints", "-o", out, check=False)
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("does not exist", p.stderr)

    def test_interrupt_leaves_neither_output_nor_temporary(self):
        """Ctrl-C (SIGINT) and SIGTERM while `sbmpd similarity` writes its matrix: the process dies by
        that signal, the output does not appear, no `.tmp-` file stays, and an earlier output at that
        path survives untouched (core/io/interrupt.h)."""
        import signal
        import time
        d = os.path.join(self.tmp, "interrupt")
        os.makedirs(d, exist_ok=True)
        rng = np.random.default_rng(5)
        frames = 3000
        base = rng.normal(0, 0.3, (25, 3)) + [0, 0, 1]
        walk = np.cumsum(rng.normal(0, 0.01, (frames, 25, 3)), axis=0)
        csv_path = os.path.join(d, "long.csv")
        header = open(f"{self.perfect}/landmarks.csv").readline()
        with open(csv_path, "w") as f:
            f.write(header)
            for i in range(frames):
                f.write("%d," % i + ",".join("%.5f" % v for v in (base + walk[i]).ravel()) + "\n")
        for sig in (signal.SIGINT, signal.SIGTERM):
            with self.subTest(signal=sig):
                out = os.path.join(d, "S.npy")
                with open(out, "w") as f:
                    f.write("earlier output\n")
                p = subprocess.Popen([SBMPD, "similarity", csv_path, "-o", out, "--normalized",
                                      os.path.join(d, "N.npy")], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                deadline = time.time() + 120
                while time.time() < deadline and p.poll() is None:
                    if any(".tmp-" in f for f in os.listdir(d)):
                        break
                    time.sleep(0.001)
                self.assertIsNone(p.poll(), "similarity ended before it wrote: make the input longer")
                p.send_signal(sig)
                self.assertEqual(p.wait(timeout=60), -sig)
                self.assertEqual(sorted(os.listdir(d)), ["S.npy", "long.csv"])
                with open(out) as f:
                    self.assertEqual(f.read(), "earlier output\n")

    def test_failed_writes_to_stdout_are_errors(self):
        """Output to a full device (/dev/full) is an error: one line naming standard output, exit 1,
        for a JSON summary and a table alike (issue 25: exit 0 with the output cut)."""
        if not os.path.exists("/dev/full"):
            self.skipTest("no /dev/full")
        for args in (["config", "--json"], ["config"]):
            with self.subTest(args=args):
                with open("/dev/full", "w") as full:
                    p = subprocess.run([SBMPD, *args], stdout=full, stderr=subprocess.PIPE, text=True, timeout=60)
                err = p.stderr.strip()
                self.assertEqual(p.returncode, 1, err)
                self.assertEqual(len(err.splitlines()), 1, err)
                self.assertIn("standard output: write failed", err)
        self.assertEqual(run("config", "--json").returncode, 0)  # a working stdout still exits 0

    def test_parse_errors_are_one_line_naming_the_command(self):
        """A bad flag value, an unknown flag or a missing argument: a non-zero exit and one line that
        names the command and its --help (CLI11's default message is two lines)."""
        for args, needle in ((["similarity", "x.csv", "--window", "nan"], "--window"),
                             (["synth", "-o", os.path.join(self.tmp, "never"), "--frames", "0"], "--frames"),
                             (["roc", "--score", "s.npy", "--truth", "t.npy", "-o", "d", "--bogus"], "--bogus"), (["similarity"], "required")):
            with self.subTest(args=args):
                p = run(*args, check=False)
                self.assertNotEqual(p.returncode, 0)
                err = p.stderr.strip()
                self.assertEqual(len(err.splitlines()), 1, err)
                self.assertTrue(err.startswith("sbmpd %s: error: " % args[0]), err)
                self.assertIn(needle, err)
                self.assertTrue(err.endswith("(sbmpd %s --help)" % args[0]), err)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--sbmpd", required=True)
    args, rest = ap.parse_known_args()
    SBMPD = os.path.abspath(args.sbmpd)
    unittest.main(argv=[sys.argv[0], *rest], verbosity=2)
