"""harness/bench_pruning end to end at a tiny size (--sources: a `sbmpd synth` walk as a CSV and as
a .npy array, no Blender): the four outputs exist and are well formed, the pruned and --no-prune
outputs were compared and found identical, the CSV and the JSON agree, the goals are there; bad
input is a one-line error naming the file. Usage: test_bench_pruning.py SBMPD WORK"""

import csv
import io
import json
import os
import shutil
import subprocess
import sys
import unittest

SBMPD, WORK = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, "harness"))
import numpy as np  # noqa: E402

from sbmpd_harness import skeleton_io  # noqa: E402
from sbmpd_harness.provenance import git_revision  # noqa: E402
from sbmpd_harness.testing import run_folder  # noqa: E402

TINY = ["--hours", "0.01,0.02", "--dense-hours", "0.01", "--walk-frames", "600", "--walk-base-frames", "200",
        "--sweep-hours", "0.01", "--sweep-tiles", "16,64",
        "--periodic-frames", "300", "--library-hours", "0.01", "--take-seconds", "4,8", "--extra-take-seconds", "4"]


def read(path):
    with open(path) as f:
        return f.read()


def bench(work, *args):
    return subprocess.run([sys.executable, os.path.join(REPO, "harness", "bench_pruning"), "--sbmpd", SBMPD,
                           "--work", os.path.join(work, "work"), *args], capture_output=True, text=True)


class BenchPruning(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = run_folder(WORK)
        src = os.path.join(cls.dir, "src")
        subprocess.run([SBMPD, "synth", "-o", src, "--frames", "150", "--cameras", "2", "--seed", "3"], check=True,
                       capture_output=True)
        cls.csv = os.path.join(src, "landmarks.csv")
        cls.npy = os.path.join(cls.dir, "walk.npy")
        np.save(cls.npy, skeleton_io.read_skeleton(cls.csv).joints.astype("<f4"))
        cls.out = os.path.join(cls.dir, "out")
        cls.p = bench(cls.dir, "--out", cls.out, "--sources", cls.csv, cls.npy, *TINY)

    def test_outputs(self):
        p = self.p
        self.assertEqual(p.returncode, 0, p.stderr)
        for name in ("pruning.csv", "pruning.json", "summary.md", "time_vs_hours.png"):
            self.assertTrue(os.path.isfile(os.path.join(self.out, name)), name)
        with open(os.path.join(self.out, "time_vs_hours.png"), "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        doc = json.loads(read(os.path.join(self.out, "pruning.json")))
        self.assertEqual(doc["format"], "sbmpd-bench-pruning")
        self.assertEqual(doc["jitter_mm"], 5.0)
        self.assertEqual(len(doc["sources"]), 2)
        self.assertEqual(doc["git_revision"], git_revision())
        self.assertFalse([w for w in doc["command"].split() if os.path.isabs(w)], doc["command"])
        names = [(r["name"], r["mode"]) for r in doc["runs"]]
        self.assertEqual(names, [("day_0.01h", "pruned"), ("day_0.01h", "dense"), ("day_0.02h", "pruned"),
                                 ("walk_600", "pruned"), ("walk_600", "dense"), ("periodic_300", "pruned"),
                                 ("periodic_300", "dense")] +
                         [("library_add_0.01h", m) for m in (["pruned", "dense"] if doc["library_prune_flag"]
                                                             else ["pruned"])])
        self.assertEqual([d["hours"] for d in doc["days"]], [0.01, 0.02])
        # The tile sweep on the 0.01 h day: the same cuts at every tile side, the tiles counted as
        # the streaming search lays them, and at least the tiles holding a cut computed.
        day_cuts = next(r["cuts"] for r in doc["runs"] if r["name"] == "day_0.01h")
        self.assertEqual([r["tile"] for r in doc["tile_sweep"]], [16, 64])
        for r in doc["tile_sweep"]:
            self.assertEqual(r["cuts"], day_cuts)
            self.assertEqual(r["tiles_counted"], r["tiles_total"])
            self.assertGreater(r["tiles_holding_cuts"], 0)
            self.assertLessEqual(r["tiles_holding_cuts"], r["tiles_total"] - r["tiles_skipped"])
        self.assertIn("## Tile side", read(os.path.join(self.out, "summary.md")))
        self.assertEqual(doc["days"][0]["frames"], 1080)
        for r in doc["runs"]:
            self.assertGreater(r["wall_s"], 0)
            self.assertGreaterEqual(r["cpu_s"], 0)
            self.assertGreater(r["peak_rss_bytes"], 1 << 20)
            self.assertIsInstance(r["stats"], dict)
            if r["kind"] != "library_add":
                self.assertGreaterEqual(r["cuts"], 0)
                self.assertEqual(r["cuts"], r.get("text_cuts", r["cuts"]))
                self.assertIn("tiles", r["stats"])
        self.assertEqual(doc["runs"][5]["threads"], 1)  # the periodic case: SBMPD_THREADS=1
        # --repeat 3 (default) rounds of the goals' timings, the fastest kept; --day-repeat 1 of the days.
        self.assertEqual([len(r["walls_s"]) for r in doc["runs"]][:7], [1, 1, 1, 3, 3, 3, 3])
        self.assertEqual(doc["runs"][3]["wall_s"], min(doc["runs"][3]["walls_s"]))
        self.assertEqual(doc["runs"][3]["cpu_s"], min(doc["runs"][3]["cpus_s"]))
        lib = [r for r in doc["runs"] if r["kind"] == "library_add"]
        self.assertEqual(lib[0]["frames"], 120)  # the extra take: 4 s at 30 fps
        self.assertEqual(lib[0]["library_takes"], doc["days"][0]["takes"])
        # Every comparison ran and found the outputs identical.
        self.assertEqual([c["name"] for c in doc["checks"]][:3], ["day_0.01h", "walk_600", "periodic_300"])
        for c in doc["checks"]:
            self.assertTrue(c["identical"], c)
            self.assertGreater(c["speedup"], 0)
        statuses = {g["status"].split(" ")[0] for g in doc["goals"]}
        self.assertTrue(statuses <= {"pass", "FAIL", "n/a", "recorded"}, statuses)
        self.assertTrue(any("same outputs" in g["goal"] for g in doc["goals"]))
        self.assertTrue(any("library" in g["goal"] for g in doc["goals"]))
        # The CSV holds the JSON's runs.
        rows = list(csv.DictReader(io.StringIO(read(os.path.join(self.out, "pruning.csv")))))
        self.assertEqual(len(rows), len(doc["runs"]))
        for row, r in zip(rows, doc["runs"]):
            self.assertEqual((row["name"], row["mode"]), (r["name"], r["mode"]))
            self.assertEqual(int(row["frames"]), r["frames"])
            self.assertEqual(row["hours"], "" if r["hours"] is None else str(r["hours"]))
            self.assertEqual(float(row["wall_s"]), r["wall_s"])
            self.assertEqual(int(row["peak_rss_bytes"]), r["peak_rss_bytes"])
            self.assertEqual(row["cuts"], "" if r["cuts"] is None else str(r["cuts"]))
            self.assertEqual(row["tiles"], str(r["stats"].get("tiles", "")))
        md = read(os.path.join(self.out, "summary.md"))
        self.assertIn("## Goals", md)
        for r in doc["runs"]:
            self.assertIn("| %s | %d | %s |" % (r["name"], r["frames"], r["mode"]), md)
        # Progress on stderr names the runs.
        self.assertIn("walk_600", p.stderr)
        self.assertIn("periodic_300", p.stderr)

    def test_rerun_uses_the_cached_days_and_library(self):
        self.assertEqual(self.p.returncode, 0, self.p.stderr)
        out = os.path.join(self.dir, "out2")
        p = bench(self.dir, "--out", out, "--sources", self.csv, self.npy, *TINY[:4], "--walk-frames", "",
                  "--periodic-frames", "0", "--library-hours", "0.01", "--take-seconds", "4,8",
                  "--extra-take-seconds", "4")
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertNotIn("shoot day 0.01 h:", p.stderr)  # made by the first run, not again
        self.assertIn("cached", p.stderr)
        doc = json.loads(read(os.path.join(out, "pruning.json")))
        self.assertTrue(doc["library_build"]["cached"])
        self.assertEqual(doc["days"], json.loads(read(os.path.join(self.out, "pruning.json")))["days"])

    def test_both_modes_and_their_stats(self):
        # sbmpd's --no-prune: every timed run has its mode's path ("streaming.pruned"), the tiles add
        # up, the pruned and dense outputs are identical, and the goals that read them pass.
        doc = json.loads(read(os.path.join(self.out, "pruning.json")))
        self.assertTrue(doc["prune_flag"])
        for r in doc["runs"]:
            if r["kind"] == "library_add":
                continue
            st = r["stats"]
            self.assertEqual(st["pruned"], r["mode"] == "pruned", r["name"])
            self.assertEqual(st["tiles"] + st["tiles_skipped"], st["tiles_total"], r["name"])
            self.assertTrue(0 < st["pairs_share"] <= 1, r["name"])
            if r["mode"] == "dense":
                self.assertEqual((st["tiles_skipped"], st["pairs_share"]), (0, 1.0), r["name"])
        self.assertTrue(doc["checks"])
        for c in doc["checks"]:
            self.assertTrue(c["identical"], c)
        goals = {g["goal"].split(" (")[0].split(":")[0]: g["status"] for g in doc["goals"]}
        self.assertEqual(goals["pruned and --no-prune give the same outputs"], "pass")
        self.assertEqual(goals["the JSON's streaming.pruned says the path that ran"], "pass")
        self.assertNotIn("no --no-prune", read(os.path.join(self.out, "summary.md")))

    def test_a_failed_day_is_reported_and_the_rest_written(self):
        # 64 KiB of --memory: sbmpd refuses the days' frames; both days are recorded, outputs written, exit 1.
        out = os.path.join(self.dir, "out_fail")
        p = bench(self.dir, "--out", out, "--sources", self.csv, "--hours", "0.01,0.02", "--dense-hours", "",
                  "--walk-frames", "", "--periodic-frames", "0", "--library-hours", "0", "--take-seconds", "4,8",
                  "--memory", "64K")
        self.assertEqual(p.returncode, 1, p.stderr)
        self.assertIn("2 run(s) failed or skipped", p.stderr.strip().splitlines()[-1])
        doc = json.loads(read(os.path.join(out, "pruning.json")))
        self.assertEqual([f["name"] for f in doc["failures"]], ["day_0.01h", "day_0.02h"])
        self.assertIn("--memory", doc["failures"][0]["error"])
        self.assertIn("| day_0.01h | ", read(os.path.join(out, "summary.md")))

    def test_preflight_predicts_cuts_as_n_squared(self):
        from sbmpd_harness.bench_pruning import preflight
        runs = [{"kind": "day", "name": "day_1h", "frames": 1000, "cuts": 1000, "json_bytes": 100000}]
        self.assertIsNone(preflight(runs, 2000, self.dir, "2G"))
        why = preflight(runs, 1000000, self.dir, "2G")  # 1e9 cuts: 100 TB of JSON
        self.assertIn("GB of JSON", why)
        runs[0]["json_bytes"] = 1
        self.assertIn("over half of --memory 2G", preflight(runs, 1000000, self.dir, "2G"))

    def test_json_comparison_ignores_streaming_and_timings_only(self):
        from sbmpd_harness.bench_pruning import json_digest
        def doc(cuts, streaming, seconds=1.0, max_m=2.0):
            lines = ['{', '  "a": "x.npy",', '  "cuts": [' if cuts else '  "cuts": [],']
            lines += ['    %s%s' % (json.dumps(c, separators=(",", ":")), "," if k + 1 < len(cuts) else "")
                      for k, c in enumerate(cuts)]
            lines += ['  ],'] if cuts else []
            lines += ['  "max_filtered_distance_m": %r,' % max_m, '  "seconds": %r,' % seconds,
                      '  "streaming": %s' % json.dumps(streaming), '}']
            path = os.path.join(self.dir, "doc%d.json" % len(os.listdir(self.dir)))
            with open(path, "w") as f:
                f.write("\n".join(lines) + "\n")
            return json_digest(path)
        cuts = [{"from": 1, "to": 9, "cost": 0.1}, {"from": 2, "to": 7, "cost": 0.2}]
        a = doc(cuts, {"pruned": True, "tiles_skipped": 5})
        self.assertEqual(a["cuts"], 2)
        self.assertEqual(a["streaming"]["tiles_skipped"], 5)
        self.assertEqual(a["sha256"], doc(cuts, {"pruned": False, "tiles_skipped": 0}, seconds=7.5)["sha256"])
        self.assertNotEqual(a["sha256"], doc(cuts[:1], {})["sha256"])
        self.assertNotEqual(a["sha256"], doc([cuts[0], dict(cuts[1], cost=0.2000001)], {})["sha256"])
        self.assertNotEqual(a["sha256"], doc(cuts, {}, max_m=2.5)["sha256"])
        empty = doc([], {"tiles": 1})
        self.assertEqual(empty["cuts"], 0)
        self.assertEqual(empty["sha256"], doc([], {})["sha256"])
        self.assertNotEqual(empty["sha256"], a["sha256"])

    def test_bad_sources_are_one_line_errors_naming_the_file(self):
        missing = os.path.join(self.dir, "missing.csv")
        p = bench(self.dir, "--out", os.path.join(self.dir, "bad"), "--sources", missing, *TINY)
        self.assertEqual(p.returncode, 1)
        self.assertIn(missing, p.stderr)
        self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
        garbage = os.path.join(self.dir, "garbage.csv")
        with open(garbage, "w") as f:
            f.write("not,a,skeleton\n1,2,3\n")
        p = bench(self.dir, "--out", os.path.join(self.dir, "bad"), "--sources", garbage, *TINY)
        self.assertEqual(p.returncode, 1)
        self.assertIn(garbage, p.stderr)
        self.assertTrue(p.stderr.startswith("bench_pruning: error: "), p.stderr)
        p = bench(self.dir, "--out", os.path.join(self.dir, "bad"), "--sources", self.csv, "--hours", "one")
        self.assertEqual(p.returncode, 1)
        self.assertIn("--hours", p.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.dir, "bad", "pruning.json")))

    def test_out_under_results_and_publish_from_a_dirty_tree_are_refused(self):
        p = bench(self.dir, "--out", os.path.join(self.dir, "results", "x"), "--sources", self.csv, *TINY)
        self.assertEqual(p.returncode, 1)
        self.assertIn("must not be under results/", p.stderr)
        rev = git_revision()
        if not rev or rev.endswith("-dirty"):
            target = os.path.join(self.dir, "published")
            p = bench(self.dir, "--out", os.path.join(self.dir, "o3"), "--publish", target, "--sources", self.csv,
                      *TINY)
            self.assertEqual(p.returncode, 1)
            self.assertIn("--publish needs a committed revision", p.stderr)
            self.assertFalse(os.path.exists(target))


if __name__ == "__main__":
    result = unittest.main(argv=[sys.argv[0]], verbosity=2, exit=False).result
    if result.wasSuccessful():
        shutil.rmtree(WORK, ignore_errors=True)
    sys.exit(0 if result.wasSuccessful() else 1)
