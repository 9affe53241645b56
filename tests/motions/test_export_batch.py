#!/usr/bin/python3
"""harness/export_batch with a fake exporter (no Blender): exports, skips unchanged clips,
re-exports on any input change, never leaves a half-written clip on failure or interrupt,
and derives the strict protocol's per-clip yaw / offset deterministically.

Usage: test_export_batch.py SOURCE_DIR WORK_DIR"""

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import unittest

from sbmpd_harness import batch, testing

SOURCE = os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else \
    os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
WORK = os.path.abspath(sys.argv[2]) if len(sys.argv) > 2 else "/tmp/sbmpd_test_export_batch"
WORK = testing.run_folder(WORK)
HERE = os.path.dirname(os.path.abspath(__file__))
BATCH = os.path.join(SOURCE, "harness", "export_batch")
FAKE = os.path.join(HERE, "fake_exporter.py")
PY = sys.executable

BVH = """HIERARCHY
ROOT Hips
{
\tOFFSET 0 0 0
\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
\tEnd Site
\t{
\t\tOFFSET 0 1 0
\t}
}
MOTION
Frames: %d
Frame Time: .0083333
""" 


class ExportBatch(unittest.TestCase):
    def setUp(self):
        self.dir = os.path.join(WORK, self._testMethodName)
        shutil.rmtree(self.dir, ignore_errors=True)
        self.clips = os.path.join(self.dir, "clips")
        self.repo = os.path.join(self.dir, "repo")
        self.out = os.path.join(self.dir, "out")
        self.calls = os.path.join(self.dir, "calls.jsonl")
        self.pids = os.path.join(self.dir, "pids")
        for d in (self.clips, os.path.join(self.repo, "blender_scripts"),
                  os.path.join(self.repo, "rigs"), self.pids):
            os.makedirs(d)
        with open(os.path.join(self.repo, "blender_scripts", "export_clip.py"), "w") as f:
            f.write("# fake\n")
        with open(os.path.join(self.repo, "rigs", "studio.json"), "w") as f:
            f.write("{}\n")
        for stem, n in (("walk", 120), ("jump", 240), ("idle", 60)):
            self.write_clip(stem, n)

    def write_clip(self, stem, frames, extra=""):
        with open(os.path.join(self.clips, stem + ".bvh"), "w") as f:
            f.write(BVH % frames + "".join("0 0 0 0 0 0\n" for _ in range(frames)) + extra)

    def env(self, **kw):
        e = dict(os.environ)
        e.update({"FAKE_CALLS": self.calls, "FAKE_PIDS": self.pids, "FAKE_REPO": self.repo})
        e.update({k: str(v) for k, v in kw.items()})
        return e

    def batch_cmd(self, *extra):
        return [PY, BATCH, "--clips", self.clips, "--out", self.out, "--repo", self.repo,
                "--exporter-cmd", "%s %s" % (PY, FAKE), "--jobs", "2"] + list(extra)

    def run_batch(self, *extra, **env):
        return subprocess.run(self.batch_cmd(*extra), env=self.env(**env), capture_output=True,
                              text=True, timeout=60)

    def calls_made(self):
        if not os.path.exists(self.calls):
            return []
        with open(self.calls) as f:
            out = [json.loads(l) for l in f]
        os.unlink(self.calls)
        return sorted(c["stem"] for c in out)

    def assert_clean(self):
        """No staging leftovers, no temporary folders, only complete clip folders."""
        self.assertFalse(os.path.exists(os.path.join(self.out, ".batch-staging")),
                         os.listdir(self.out))
        for name in os.listdir(self.out):
            if name in (".batch-logs", ".batch.lock"):
                continue
            self.assertFalse(name.startswith("."), name)
            d = os.path.join(self.out, name)
            for f in ("calibration.toml", "landmarks.csv", "vertices.npy", "avatar.glb",
                      "clip.json", ".batch_inputs.json"):
                self.assertTrue(os.path.isfile(os.path.join(d, f)), (name, f))

    def test_export_then_skip_then_reexport_on_change(self):
        r = self.run_batch()
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(self.calls_made(), ["idle", "jump", "walk"])
        self.assertIn("3 exported, 0 skipped, 0 failed", r.stderr)
        self.assertIn("frames/s", r.stderr)
        self.assert_clean()

        r = self.run_batch()
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(self.calls_made(), [])
        self.assertIn("0 exported, 3 skipped, 0 failed", r.stderr)

        self.write_clip("walk", 121)  # input changed
        r = self.run_batch()
        self.assertEqual(self.calls_made(), ["walk"], r.stderr)

        with open(os.path.join(self.repo, "rigs", "new_profile.json"), "w") as f:
            f.write("{}\n")  # any file in rigs/
        self.run_batch()
        self.assertEqual(self.calls_made(), ["idle", "jump", "walk"])

        with open(os.path.join(self.repo, "blender_scripts", "export_clip.py"), "a") as f:
            f.write("# changed\n")
        self.run_batch()
        self.assertEqual(self.calls_made(), ["idle", "jump", "walk"])

        self.run_batch("--seed", "3")  # arguments changed
        self.assertEqual(self.calls_made(), ["idle", "jump", "walk"])
        self.run_batch("--seed", "3")
        self.assertEqual(self.calls_made(), [])

        os.unlink(os.path.join(self.out, "jump", "vertices.npy"))  # incomplete output
        self.run_batch("--seed", "3")
        self.assertEqual(self.calls_made(), ["jump"])

        # clip.json disagreeing with the current source (sidecar untouched)
        p = os.path.join(self.out, "idle", "clip.json")
        with open(p) as f:
            meta = json.load(f)
        meta["source"]["sha256"] = "0" * 64
        with open(p, "w") as f:
            json.dump(meta, f)
        self.run_batch("--seed", "3")
        self.assertEqual(self.calls_made(), ["idle"])

        self.run_batch("--seed", "3", "--force")
        self.assertEqual(self.calls_made(), ["idle", "jump", "walk"])
        self.assert_clean()

    def test_failure_names_the_clip_and_keeps_old_output(self):
        r = self.run_batch()
        self.assertEqual(r.returncode, 0, r.stderr)
        self.calls_made()
        with open(os.path.join(self.out, "jump", "clip.json")) as f:
            before = f.read()
        self.write_clip("jump", 200)
        self.write_clip("broken", 10)
        r = self.run_batch(FAKE_FAIL="jump")
        self.assertEqual(r.returncode, 1)
        errors = [l for l in r.stderr.splitlines() if "error" in l]
        self.assertEqual(len(errors), 1, r.stderr)
        self.assertIn("clip jump failed", errors[0])
        self.assertIn("broken on purpose", errors[0])
        self.assertEqual(self.calls_made(), ["broken", "jump"])  # the other clip still exported
        with open(os.path.join(self.out, "jump", "clip.json")) as f:
            self.assertEqual(f.read(), before)  # the old, complete export is kept
        self.assert_clean()
        # a new clip that fails leaves no folder at all
        self.write_clip("newbad", 10)
        r = self.run_batch(FAKE_FAIL="newbad")
        self.assertEqual(r.returncode, 1)
        self.assertFalse(os.path.exists(os.path.join(self.out, "newbad")))
        self.assert_clean()

    def interrupt(self, sig):
        p = subprocess.Popen(self.batch_cmd("--frames", "1000"), env=self.env(FAKE_SLEEP=0.05),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 20
        while len(os.listdir(self.pids)) < 2 and time.time() < deadline:
            time.sleep(0.05)
        children = [int(x) for x in os.listdir(self.pids)]
        self.assertEqual(len(children), 2)
        time.sleep(0.3)
        t = time.time()
        p.send_signal(sig)
        _, err = p.communicate(timeout=20)
        self.assertLess(time.time() - t, 15.0)
        self.assertEqual(p.returncode, 128 + sig, err)
        self.assertIn("interrupted", err)
        for pid in children:
            with self.assertRaises(ProcessLookupError):
                os.kill(pid, 0)
        self.assertEqual([n for n in os.listdir(self.out) if n not in (".batch-logs", ".batch.lock")], [])

    def test_sigint_kills_children_and_leaves_nothing(self):
        self.interrupt(signal.SIGINT)

    def test_sigterm_kills_children_and_leaves_nothing(self):
        self.interrupt(signal.SIGTERM)

    def test_one_batch_per_output_folder_and_stale_staging(self):
        os.makedirs(os.path.join(self.out, ".batch-staging", "walk", ".out.tmp-1"))
        p = subprocess.Popen(self.batch_cmd("--frames", "150"), env=self.env(FAKE_SLEEP=0.02),
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 20
        while not os.listdir(self.pids) and time.time() < deadline:
            time.sleep(0.05)
        r = self.run_batch("--frames", "150")
        self.assertEqual(r.returncode, 2)
        self.assertIn("another export_batch", r.stderr)
        _, err = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 0, err)
        self.assert_clean()

    def test_strict_seed_yaw_and_offset(self):
        poses = {s: batch.strict_pose(5, s, 1.0) for s in ("walk", "jump", "idle", "131_01")}
        self.assertEqual(poses, {s: batch.strict_pose(5, s, 1.0) for s in poses})
        self.assertEqual(len(set(poses.values())), len(poses))
        for yaw, (x, y) in poses.values():
            self.assertTrue(0.0 <= yaw < 360.0)
            self.assertLessEqual(math.hypot(x, y), 1.0)
        self.assertNotEqual(batch.strict_pose(6, "walk", 1.0), poses["walk"])
        # uniform over the disc: mean radius 2/3, mean yaw 180 (10000 stems)
        rs, ys = [], []
        for i in range(10000):
            yaw, (x, y) = batch.strict_pose(1, "clip%d" % i, 1.0)
            rs.append(math.hypot(x, y))
            ys.append(yaw)
        self.assertAlmostEqual(sum(rs) / len(rs), 2.0 / 3.0, delta=0.01)
        self.assertAlmostEqual(sum(ys) / len(ys), 180.0, delta=4.0)
        r = self.run_batch("--strict-seed", "5")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(self.calls) as f:
            calls = {c["stem"]: c["argv"] for c in map(json.loads, f)}
        for stem, argv in calls.items():
            yaw, (x, y) = poses[stem]
            self.assertIn("--yaw=%.6f" % yaw, argv)
            self.assertIn("--offset=%.6f,%.6f" % (x, y), argv)
        # --yaw-seed is the same option
        r = self.run_batch("--yaw-seed", "5", "--dry-run")
        self.assertEqual(r.stdout.count("skip"), 3, r.stdout)

    def test_config_export_section(self):
        cfg = os.path.join(self.dir, "study.toml")
        with open(cfg, "w") as f:
            f.write("[export]\ncameras = 3\nnoise = \"perfect\"\n")
        r = self.run_batch("--config", cfg)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(os.listdir(os.path.join(self.out, "walk", "keypoints"))), 3)
        with open(self.calls) as f:
            argv = [json.loads(line)["argv"] for line in f]
        self.assertTrue(all("--cameras" in a and a[a.index("--noise") + 1] == "perfect" for a in argv), argv)
        with open(cfg, "w") as f:
            f.write("[export]\navatar = \"child\"\n")  # the default of --avatar
        r = self.run_batch("--config", cfg, "--force")
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(self.calls) as f:
            argv = [json.loads(line)["argv"] for line in f][-1]
        self.assertEqual(argv[argv.index("--avatar") + 1], "child", argv)
        with open(cfg, "w") as f:
            f.write("[export]\nfps = 60.0\n")  # export_clip.py has no option for it
        r = self.run_batch("--config", cfg)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertIn(cfg, r.stderr)

    def test_extra_args_and_bad_arguments(self):
        r = self.run_batch("--extra-args", "--cameras", "3")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(len(os.listdir(os.path.join(self.out, "walk", "keypoints"))), 3)
        r = self.run_batch("--extra-args", "--out", "x")
        self.assertEqual(r.returncode, 2)
        r = subprocess.run([PY, BATCH, "--clips", os.path.join(self.dir, "nope"), "--out", self.out],
                           capture_output=True, text=True)
        self.assertEqual(r.returncode, 2)
        self.assertIn("no such clip", r.stderr)


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
