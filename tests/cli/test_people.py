#!/usr/bin/python3
"""`sbmpd triangulate --people N` (issue 26) end to end on `sbmpd synth --people N` captures: two and
three performers passing 0.45 m apart, 53 and 12 cameras. Each output follows one performer for
the whole take (no id switch) within 1.5x the single-performer error on the same walk; more
people asked for than the views show is a one-line error and writes nothing; --people 1 is the
single-performer path to the byte.

Usage: test_people.py SBMPD WORK_DIR"""

import json
import os
import subprocess
import sys
import unittest

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "harness"))
from sbmpd_harness import skeleton_io, testing  # noqa: E402

SBMPD, WORK = os.path.abspath(sys.argv[1]), testing.run_folder(os.path.abspath(sys.argv[2]))
FRAMES = "150"  # 5 s: each neighbouring pair passes once


def sbmpd(*args, check=True):
    p = subprocess.run([SBMPD, *map(str, args)], capture_output=True, text=True, timeout=300)
    if check and p.returncode != 0:
        raise AssertionError("sbmpd %s failed (%d): %s" % (" ".join(map(str, args)), p.returncode, p.stderr))
    return p


def capture(people, cameras):
    d = os.path.join(WORK, "cap_%d_%d" % (people, cameras))
    if not os.path.isdir(d):
        sbmpd("synth", "-o", d, "--frames", FRAMES, "--stand-frames", "0", "--people", people, "--cameras", cameras,
              "--noise-px", "4")
    return d


def joints(path):
    return skeleton_io.read_skeleton(path).joints


class People(unittest.TestCase):
    def single_error(self, cameras):
        """The median joint error of the one-performer capture of performer 1's walk."""
        d = capture(1, cameras)
        out = os.path.join(d, "tri.csv")
        sbmpd("triangulate", "--calib", os.path.join(d, "calibration.toml"), "--keypoints",
              os.path.join(d, "keypoints"), "-o", out, "-q")
        return float(np.nanmedian(np.linalg.norm(joints(out) - joints(os.path.join(d, "landmarks.csv")), axis=2)))

    def test_each_performer_is_followed_with_no_switch(self):
        for cameras in (53, 12):
            single = self.single_error(cameras)
            for n in (2, 3):
                d = capture(n, cameras)
                out = os.path.join(d, "tri.csv")
                p = sbmpd("triangulate", "--calib", os.path.join(d, "calibration.toml"), "--keypoints",
                          os.path.join(d, "keypoints"), "-o", out, "--people", n, "--json")
                doc = json.loads(p.stdout)
                self.assertEqual(doc["people"], n)
                self.assertEqual([q["person"] for q in doc["performers"]], list(range(1, n + 1)))
                truth = [joints(os.path.join(d, "landmarks_%d.csv" % k)) for k in range(1, n + 1)]
                followed = []
                for k, q in enumerate(doc["performers"], start=1):
                    self.assertEqual(q["output"], os.path.join(d, "tri_%d.csv" % k))
                    self.assertEqual(q["frames_found"], int(FRAMES))
                    self.assertEqual(q["lost_frames"], [])
                    self.assertEqual(q["acquired_at_frames"], [0])
                    got = joints(q["output"])
                    err = np.stack([np.nanmean(np.linalg.norm(got - t, axis=2), axis=1) for t in truth])  # n x F
                    nearest = np.argmin(err, axis=0)
                    self.assertTrue((nearest == nearest[0]).all(),
                                    "%d cameras, %d people: output %d switches at frames %s" % (
                                        cameras, n, k, np.nonzero(nearest != nearest[0])[0][:10]))
                    followed.append(int(nearest[0]))
                    median = float(np.nanmedian(np.linalg.norm(got - truth[nearest[0]], axis=2)))
                    self.assertLess(median, 1.5 * single, "%d cameras, %d people, output %d: %.4f m against %.4f m" % (
                        cameras, n, k, median, single))
                self.assertEqual(sorted(followed), list(range(n)), "every performer followed once")
        # The crossings the captures stage: neighbours' hips 0.45 m apart at their nearest.
        t = [joints(os.path.join(capture(3, 53), "landmarks_%d.csv" % k))[:, 8, :2] for k in (1, 2, 3)]
        for a, b in ((0, 1), (1, 2)):
            self.assertLess(np.linalg.norm(t[a] - t[b], axis=1).min(), 0.5)

    def test_more_people_than_seen_is_a_one_line_error(self):
        d = capture(2, 12)
        out = os.path.join(WORK, "three.csv")
        p = sbmpd("triangulate", "--calib", os.path.join(d, "calibration.toml"), "--keypoints",
                  os.path.join(d, "keypoints"), "-o", out, "--people", 3, "-q", check=False)
        self.assertEqual(p.returncode, 1, p.stderr)
        lines = p.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, p.stderr)
        self.assertIn(os.path.join(d, "keypoints"), lines[0])
        self.assertIn("3 performers asked for (--people), but 2 found", lines[0])
        self.assertFalse([f for f in os.listdir(WORK) if f.startswith("three")], "nothing written")
        p = sbmpd("triangulate", "--calib", os.path.join(d, "calibration.toml"), "--keypoints",
                  os.path.join(d, "keypoints"), "-o", out, "--people", 2, "--performer-at", "0,0", check=False)
        self.assertEqual(p.returncode, 1)
        self.assertIn("--performer-at", p.stderr)

    def test_one_person_is_the_single_performer_path(self):
        d = capture(1, 12)
        a, b = os.path.join(WORK, "one_a.csv"), os.path.join(WORK, "one_b.csv")
        base = ["triangulate", "--calib", os.path.join(d, "calibration.toml"), "--keypoints",
                os.path.join(d, "keypoints"), "-q"]
        sbmpd(*base, "-o", a)
        sbmpd(*base, "-o", b, "--people", 1)
        with open(a, "rb") as x, open(b, "rb") as y:
            self.assertEqual(x.read(), y.read())


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
