#!/usr/bin/python3
"""sbmpd_render's PNG I/O and contact sheet outside Blender (numpy + Pillow).

Usage: test_contact_sheet.py SOURCE_DIR WORK_DIR"""

import os
import shutil
import sys
import unittest

import numpy as np

from sbmpd_harness import testing

SOURCE = os.path.abspath(sys.argv[1])
WORK = os.path.abspath(sys.argv[2])
WORK = testing.run_folder(WORK)
sys.path.insert(0, os.path.join(SOURCE, "blender_scripts"))
import sbmpd_render  # noqa: E402


class ContactSheet(unittest.TestCase):
    def setUp(self):
        shutil.rmtree(WORK, ignore_errors=True)
        os.makedirs(WORK)
        self.rng = np.random.default_rng(3)

    def test_png_round_trip_and_errors(self):
        for c in (1, 2, 3, 4):
            img = self.rng.integers(0, 256, (17, 23, c), dtype=np.uint8)
            p = sbmpd_render.write_png(os.path.join(WORK, "a%d.png" % c), img)
            with open(p, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
            self.assertTrue(np.array_equal(sbmpd_render.read_png(p), img))
        self.assertEqual(sorted(os.listdir(WORK)), ["a%d.png" % c for c in (1, 2, 3, 4)])  # no temporaries
        bad = os.path.join(WORK, "bad.png")
        with open(bad, "wb") as f:
            f.write(b"not a png")
        with self.assertRaises(ValueError) as e:
            sbmpd_render.read_png(bad)
        self.assertIn(bad, str(e.exception))

    def test_grid_labels_and_determinism(self):
        paths = []
        for i in range(53):
            img = np.full((40, 30, 3), (i * 4) % 256, np.uint8)
            paths.append(sbmpd_render.write_png(os.path.join(WORK, "cam_%02d_000007.png" % i), img))
        self.assertEqual(sbmpd_render.paths_for_frame(paths + ["x_000008.png"], 7), paths)
        out = sbmpd_render.contact_sheet(paths, os.path.join(WORK, "sheet.png"), columns=8)
        s = sbmpd_render.read_png(out)
        self.assertEqual(s.shape, (7 * 40 + 8 * 2, 8 * 30 + 9 * 2, 3))
        # tile 9 (row 1, col 1) holds image 9's grey below its label strip
        y0, x0 = 2 + 42, 2 + 32
        self.assertTrue((s[y0 + 30, x0 + 15] == 36).all())
        # labels: white pixels in the top strip of every tile; none without labels
        self.assertTrue((s[y0:y0 + 7, x0:x0 + 30] == 255).all(axis=2).any())
        with open(out, "rb") as f:
            first = f.read()
        out2 = sbmpd_render.contact_sheet(paths, os.path.join(WORK, "sheet2.png"), columns=8)
        with open(out2, "rb") as f:
            self.assertEqual(f.read(), first)
        plain = sbmpd_render.read_png(sbmpd_render.contact_sheet(
            paths[:3], os.path.join(WORK, "plain.png"), columns=8, labels=False))
        self.assertEqual(plain.shape, (40 + 4, 3 * 30 + 8, 3))
        self.assertFalse((plain == 255).all(axis=2).any())
        self.assertEqual(sbmpd_render.label_for("/x/cam_05_000012.png"), "cam_05")
        with self.assertRaises(ValueError):
            sbmpd_render.contact_sheet([], os.path.join(WORK, "none.png"))

    def test_tiles_shrunk_by_a_box_filter(self):
        """tile_px: 80 x 60 images shrunk by 2 (the factor keeping the shorter side >= 25) with
        2 x 2 averages: a checkerboard of 0 and 200 becomes a flat 100."""
        img = np.zeros((80, 60, 3), np.uint8)
        img[0::2, 0::2] = 200
        img[1::2, 1::2] = 200
        paths = [sbmpd_render.write_png(os.path.join(WORK, "cam_%02d_000001.png" % i), img) for i in range(3)]
        s = sbmpd_render.read_png(sbmpd_render.contact_sheet(paths, os.path.join(WORK, "small.png"), columns=3,
                                                             labels=False, tile_px=25))
        self.assertEqual(s.shape, (40 + 4, 3 * 30 + 8, 3))
        self.assertTrue((s[2:42, 2:32] == 100).all())
        same = sbmpd_render.read_png(sbmpd_render.contact_sheet(paths, os.path.join(WORK, "same.png"), columns=3,
                                                                labels=False, tile_px=60))
        self.assertEqual(same.shape, (80 + 4, 3 * 60 + 8, 3))

    def test_command_line(self):
        import subprocess
        d = os.path.join(WORK, "renders")
        for cam in ("cam_00", "cam_01", "cam_02"):
            for f in (3, 4):
                sbmpd_render.write_png(os.path.join(d, "%s_%06d.png" % (cam, f)),
                                       np.full((20, 10, 3), 99, np.uint8))
        sbmpd_render.write_png(os.path.join(d, "contact_sheet_000003.png"), np.zeros((5, 5, 3), np.uint8))
        out = os.path.join(WORK, "cli.png")
        r = subprocess.run([sys.executable, os.path.join(SOURCE, "blender_scripts", "sbmpd_render.py"),
                            "--out", out, "--frame", "3", "--columns", "2", d],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sbmpd_render.read_png(out).shape, (2 * 20 + 3 * 2, 2 * 10 + 3 * 2, 3))
        r = subprocess.run([sys.executable, os.path.join(SOURCE, "blender_scripts", "sbmpd_render.py"),
                            "--out", out, os.path.join(WORK, "missing")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("no such file", r.stderr)


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
