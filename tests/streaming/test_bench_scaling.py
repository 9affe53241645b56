"""harness/bench_scaling end to end on small lengths: the table, the plot, the JSON's provenance,
and --publish's rule (a committed revision only). Usage: test_bench_scaling.py SBMPD WORK"""

import json
import os
import shutil
import subprocess
import sys
import unittest

SBMPD, WORK = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, "harness"))
from sbmpd_harness.provenance import git_revision  # noqa: E402


def bench(*args):
    return subprocess.run([sys.executable, os.path.join(REPO, "harness", "bench_scaling"), "--sbmpd", SBMPD,
                           "--frames", "300,600", "--no-kernel", "--extrapolate", "0", *args],
                          capture_output=True, text=True)


class BenchScaling(unittest.TestCase):
    def setUp(self):
        shutil.rmtree(WORK, ignore_errors=True)
        os.makedirs(WORK)

    def test_table_plot_and_provenance(self):
        out = os.path.join(WORK, "out")
        p = bench("--out", out)
        self.assertEqual(p.returncode, 0, p.stderr)
        doc = json.load(open(os.path.join(out, "scaling.json")))
        self.assertEqual([r["frames"] for r in doc["runs"]], [300, 600])
        for r in doc["runs"]:
            self.assertGreater(r["cuts"], 0)
            self.assertGreater(r["peak_rss_bytes"], 0)
        self.assertEqual(doc["git_revision"], git_revision())
        # The recorded command names no path of this machine (--out, --sbmpd were given absolute).
        self.assertFalse([w for w in doc["command"].split() if os.path.isabs(w.split("=")[-1])], doc["command"])
        self.assertIn("--out " + os.path.relpath(out, os.path.join(os.path.dirname(__file__), "..", "..")),
                      doc["command"])
        self.assertEqual(doc["machine"]["cpus"], os.cpu_count())
        with open(os.path.join(out, "scaling.png"), "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertEqual(len(open(os.path.join(out, "scaling.csv")).read().splitlines()), 3)

    def test_out_under_results_is_refused(self):
        p = bench("--out", os.path.join(WORK, "results", "x"))
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("must not be under results/", p.stderr)

    def test_publish_only_from_a_committed_revision(self):
        target = os.path.join(WORK, "published")
        p = bench("--out", os.path.join(WORK, "out"), "--publish", target)
        rev = git_revision()
        if not rev or rev.endswith("-dirty"):
            self.assertNotEqual(p.returncode, 0)
            self.assertIn("--publish needs a committed revision", p.stderr)
            self.assertFalse(os.path.exists(target))
        else:
            self.assertEqual(p.returncode, 0, p.stderr)
            summary = open(os.path.join(target, "summary.md")).read()
            self.assertIn(rev, summary)
            self.assertIn("| 600 |", summary)
            self.assertEqual(sorted(os.listdir(target)), ["scaling.csv", "scaling.json", "scaling.png", "summary.md"])


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]])
