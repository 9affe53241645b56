#!/usr/bin/python3
"""harness/plot_roc and harness/plot_auc_curve (thin CLIs over sbmpd_harness.plots) on a made-up
roc.csv / auc.json: PNGs written, legend AUCs read from auc.json, bad input refused.

Usage: test_plots.py SOURCE_DIR WORK_DIR"""

import json
import os
import subprocess
import sys
import unittest

from sbmpd_harness import plots, testing

SOURCE, WORK = (os.path.abspath(a) for a in sys.argv[1:3])
WORK = testing.run_folder(WORK)
PNG = b"\x89PNG\r\n\x1a\n"


def tool(name, *args):
    return subprocess.run([sys.executable, os.path.join(SOURCE, "harness", name)] + list(args),
                          capture_output=True, text=True)


class Plots(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.csv = os.path.join(WORK, "roc.csv")
        with open(cls.csv, "w") as f:
            f.write("curve,threshold,fpr,tpr\n")
            for curve in ("all_pairs", "clip:walk"):
                for fpr, tpr in ((0, 0), (0.1, 0.8), (1, 1)):
                    f.write("%s,0.5,%g,%g\n" % (curve, fpr, tpr))
        with open(os.path.join(WORK, "auc.json"), "w") as f:
            json.dump({"curves": {"all_pairs": 0.875, "clip:walk": 0.5}}, f)

    def test_roc(self):
        self.assertEqual(plots.auc_of(self.csv, "all_pairs"), 0.875)  # auc.json beside the CSV
        self.assertIsNone(plots.auc_of(self.csv, "clip:run"))
        out = os.path.join(WORK, "roc.png")
        r = tool("plot_roc", "--out", out, "--curve", self.csv, "all_pairs", "all", "--curve", self.csv,
                 "clip:run", "run")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("no curve 'clip:run'", r.stderr)
        with open(out, "rb") as f:
            self.assertEqual(f.read(8), PNG)
        none = os.path.join(WORK, "none.png")
        r = tool("plot_roc", "--out", none, "--curve", self.csv, "clip:run", "run")
        self.assertEqual(r.returncode, 1)
        self.assertFalse(os.path.exists(none))

    def test_auc_curve(self):
        out = os.path.join(WORK, "auc.png")
        r = tool("plot_auc_curve", "--out", out, "--x", "4", "8", "53", "--series", "all_pairs", "0.9", "nan",
                 "0.99", "--log-x")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out, "rb") as f:
            self.assertEqual(f.read(8), PNG)
        bad = os.path.join(WORK, "bad.png")
        r = tool("plot_auc_curve", "--out", bad, "--x", "1", "2", "--series", "a", "0.5")
        self.assertEqual(r.returncode, 2)
        self.assertIn("1 values for 2 x values", r.stderr)
        self.assertFalse(os.path.exists(bad))
        self.assertEqual([f for f in os.listdir(WORK) if ".part" in f], [])  # no temporaries left


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
