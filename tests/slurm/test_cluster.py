#!/usr/bin/python3
"""harness/export_batch --backend slurm on a real one-node cluster (harness/slurm-cluster, its own
folder and ports): the outputs equal the local backend's byte for byte (the sidecar's timing
aside), a clip that keeps failing is retried and then named with its log, SIGINT scancels the
jobs and leaves nothing behind, and `slurm-cluster stop` leaves no daemon running. No Blender:
the fake exporter of tests/motions. With SBMPD (the executable) also harness/library_add: the
library it builds through Slurm job arrays equals the local backend's. Skipped (77) when not root
or Slurm / munge are missing.

Usage: test_cluster.py SOURCE_DIR WORK_DIR [SBMPD]"""

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

from sbmpd_harness import testing

SOURCE = os.path.abspath(sys.argv[1])
CLUSTER = os.path.join(SOURCE, "harness", "slurm-cluster")
BATCH = os.path.join(SOURCE, "harness", "export_batch")
FAKE = os.path.join(SOURCE, "tests", "motions", "fake_exporter.py")
PY = sys.executable
LIBRARY_ADD = os.path.join(SOURCE, "harness", "library_add")
SBMPD = os.path.abspath(sys.argv[3]) if len(sys.argv) > 3 else None

if os.geteuid() != 0:
    print("not root: the one-node Slurm cluster needs root: skipped")
    sys.exit(77)
for tool in ("slurmctld", "slurmd", "sbatch", "munged", "mungekey"):
    if shutil.which(tool) is None and not os.path.exists("/usr/sbin/" + tool):
        print("%s not installed (harness/install-deps adds slurm-wlm and munge): skipped" % tool)
        sys.exit(77)

WORK = testing.run_folder(os.path.abspath(sys.argv[2]))
os.chmod(WORK, 0o755)  # the munge user must reach the cluster folder inside it
# The cluster's folder: inside WORK when the munge user can reach it, else (a checkout under a
# private folder such as /root or a `mktemp -d`) a fresh folder under the system's temporary one.
if subprocess.run(["runuser", "-u", "munge", "--", "test", "-x", WORK]).returncode == 0:
    CLUSTER_HOME = None
    CLUSTER_DIR = os.path.join(WORK, "cluster")
else:
    CLUSTER_HOME = tempfile.mkdtemp(prefix="sbmpd-slurm-test-")
    os.chmod(CLUSTER_HOME, 0o755)
    CLUSTER_DIR = os.path.join(CLUSTER_HOME, "cluster")
# Its own folder and ports: a cluster a developer started (harness/slurm-cluster) is left alone.
ENV = dict(os.environ, SBMPD_SLURM_DIR=CLUSTER_DIR, SBMPD_SLURMCTLD_PORT="6917",
           SBMPD_SLURMD_PORT="6918", SLURM_CONF=os.path.join(CLUSTER_DIR, "slurm.conf"))
BVH = ("HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation "
       "Yrotation Xrotation\n\tEnd Site\n\t{\n\t\tOFFSET 0 1 0\n\t}\n}\nMOTION\nFrames: %d\nFrame Time: .0333333\n")


def tree(d):
    """{relative path: bytes} of every file under d except the logs, the lock and the sidecar's
    timing (its "seconds" field)."""
    out = {}
    for root, dirs, files in os.walk(d):
        dirs[:] = sorted(x for x in dirs if x != ".batch-logs")
        for f in files:
            p = os.path.join(root, f)
            rel = os.path.relpath(p, d)
            if rel == ".batch.lock":
                continue
            with open(p, "rb") as fh:
                data = fh.read()
            if f == ".batch_inputs.json":
                j = json.loads(data)
                j.pop("seconds")
                data = json.dumps(j, sort_keys=True).encode()
            out[rel] = data
    return out


def squeue():
    return subprocess.run(["squeue", "-h", "-o", "%i %T"], env=ENV, capture_output=True, text=True).stdout.split()


class Cluster(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        r = subprocess.run([CLUSTER, "start"], env=ENV, capture_output=True, text=True, timeout=120)
        if r.returncode != 0:
            subprocess.run([CLUSTER, "stop"], env=ENV)
            raise RuntimeError("slurm-cluster start failed: " + r.stderr.strip())
        cls.clips = os.path.join(WORK, "clips")
        os.makedirs(cls.clips)
        for stem, n in (("walk", 12), ("jump", 9), ("idle", 6)):
            with open(os.path.join(cls.clips, stem + ".bvh"), "w") as f:
                f.write(BVH % n + "0 0 0 0 0 0\n" * n)

    @classmethod
    def tearDownClass(cls):
        r = subprocess.run([CLUSTER, "stop"], env=ENV, capture_output=True, text=True, timeout=120)
        pids = [os.path.join(CLUSTER_DIR, n + ".pid") for n in ("munged", "slurmctld", "slurmd")]
        assert r.returncode == 0, r.stderr
        assert not any(os.path.exists(p) for p in pids), "pid files left after stop"
        st = subprocess.run([CLUSTER, "status"], env=ENV, capture_output=True, text=True)
        assert st.returncode == 3, st.stdout
        if CLUSTER_HOME:
            shutil.rmtree(CLUSTER_HOME, ignore_errors=True)

    def export(self, out, *extra, **env):
        e = dict(ENV, FAKE_REPO=SOURCE)
        e.update({k: str(v) for k, v in env.items()})
        return subprocess.run([PY, BATCH, "--clips", self.clips, "--out", out, "--exporter-cmd",
                               "%s %s" % (PY, FAKE), "--strict-seed", "3"] + list(extra),
                              env=e, capture_output=True, text=True, timeout=180)

    def test_slurm_outputs_equal_local_and_rerun_skips(self):
        local, slurm = os.path.join(WORK, "local"), os.path.join(WORK, "slurm")
        r = self.export(local, "--jobs", "2")
        self.assertEqual(r.returncode, 0, r.stderr)
        r = self.export(slurm, "--backend", "slurm", "--time", "5:00", "--cpus-per-task", "1")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("3 exported, 0 skipped, 0 failed", r.stderr)
        a, b = tree(local), tree(slurm)
        self.assertEqual(sorted(a), sorted(b))
        self.assertGreater(len(a), 10)
        for k in a:
            self.assertEqual(a[k], b[k], k)
        runs = os.listdir(os.path.join(slurm, ".batch-logs", "slurm"))
        self.assertEqual(runs, ["export-1"])
        with open(os.path.join(slurm, ".batch-logs", "slurm", "export-1", "merged.json")) as f:
            self.assertEqual(json.load(f)["tasks"], 3)
        r = self.export(slurm, "--backend", "slurm")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("0 exported, 3 skipped", r.stderr)
        self.assertEqual(len(os.listdir(os.path.join(slurm, ".batch-logs", "slurm"))), 1)  # nothing submitted

    def test_failing_clip_is_retried_then_named(self):
        out = os.path.join(WORK, "failing")
        r = self.export(out, "--backend", "slurm", "--retries", "1", FAKE_FAIL="jump")
        self.assertEqual(r.returncode, 1, r.stderr)
        errors = [l for l in r.stderr.splitlines() if "error" in l]
        self.assertEqual(len(errors), 1, r.stderr)
        self.assertIn("clip jump failed after 2 attempts", errors[0])
        self.assertIn("broken on purpose", errors[0])
        self.assertIn("(log: %s)" % os.path.join(out, ".batch-logs", "jump.log"), errors[0])
        self.assertIn("resubmitting", r.stderr)
        self.assertTrue(os.path.isfile(os.path.join(out, "walk", "clip.json")))
        self.assertFalse(os.path.exists(os.path.join(out, "jump")))
        self.assertFalse(os.path.exists(os.path.join(out, ".batch-staging")))
        r = self.export(out, "--backend", "slurm")  # the rerun exports only the failed clip
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("1 exported, 2 skipped", r.stderr)

    def test_accounting_disabled_and_forgotten_jobs_end_by_their_status_files(self):
        # Issue 25: on a cluster without accounting (no jobcomp, sacct answering nothing: this one's
        # accounting_storage/none) a task whose end scontrol had forgotten (MinJobAge) kept the
        # driver polling for ever. Real sbatch, scontrol and sacct; scontrol's finished records
        # hidden as MinJobAge would: the status files decide within the bounded wait.
        from sbmpd_harness import backend

        class NoAccounting(backend.Slurm):
            def jobcomp_file(self):
                return None

            def jobs(self, job_id):
                return [r for r in super().jobs(job_id) if r.get("JobState", "").split()[0] not in backend.TERMINAL]

        saved = dict(os.environ)
        os.environ.update(ENV)
        try:
            d = os.path.join(WORK, "no_accounting")
            b = backend.SlurmBackend(os.path.join(d, "runs"), retries=0, poll=0.2, slurm=NoAccounting(),
                                     lost_after=2.0, label="noacct")
            cmds = [[PY, "-c", "print('task %d')" % i] for i in range(3)]
            t0 = time.time()
            out = backend.run_commands(b, cmds, os.path.join(d, "w"), "items", capture=True)
            self.assertEqual(out, ["task %d\n" % i for i in range(3)])
            self.assertLess(time.time() - t0, 90)
            self.assertEqual(NoAccounting().finished_records(b.submitted[0]), [])  # sacct knows nothing here
        finally:
            os.environ.clear()
            os.environ.update(saved)
        self.assertEqual(squeue(), [])

    def test_sigint_cancels_jobs(self):
        out = os.path.join(WORK, "interrupted")
        pids = os.path.join(WORK, "pids")
        os.makedirs(pids)
        e = dict(ENV, FAKE_REPO=SOURCE, FAKE_SLEEP="0.2", FAKE_PIDS=pids)
        p = subprocess.Popen([PY, BATCH, "--clips", self.clips, "--out", out, "--exporter-cmd", "%s %s" % (PY, FAKE),
                              "--frames", "500", "--backend", "slurm"], env=e, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 60
        while len(os.listdir(pids)) < 2 and time.time() < deadline:
            time.sleep(0.1)
        children = [int(x) for x in os.listdir(pids)]
        self.assertEqual(len(children), 2, "two array tasks should run on 2 cores")
        self.assertTrue(any("RUNNING" in s for s in squeue()))
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 130, err)
        self.assertIn("interrupted", err)
        self.assertEqual(squeue(), [])
        for pid in children:
            with self.assertRaises(ProcessLookupError):
                os.kill(pid, 0)
        self.assertEqual(sorted(n for n in os.listdir(out) if n not in (".batch-logs", ".batch.lock")), [])

    @unittest.skipIf(SBMPD is None, "no sbmpd executable given")
    def test_library_add_slurm_equals_local(self):
        import sqlite3
        d = os.path.join(WORK, "library")
        os.makedirs(d)
        csvs = []
        for name, frames, yaw, seed in (("sw", 120, 0, 1), ("turn", 90, 40, 2), ("walk2", 100, 100, 3)):
            out = os.path.join(d, "synth_" + name)
            subprocess.run([SBMPD, "synth", "-o", out, "--frames", str(frames), "--stand-frames", "10", "--cameras",
                            "4", "--yaw-deg", str(yaw), "--seed", str(seed)], check=True, capture_output=True)
            csvs.append(os.path.join(d, name + ".csv"))
            shutil.copyfile(os.path.join(out, "landmarks.csv"), csvs[-1])

        def content(lib):
            db = sqlite3.connect("file:%s?mode=ro" % lib, uri=True)
            try:
                return {t: sorted(db.execute("SELECT * FROM %s" % t).fetchall(), key=repr)
                        for (t,) in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            finally:
                db.close()

        libs = {}
        for how in ("local", "slurm"):
            libs[how] = os.path.join(d, how + ".sbmpdlib")
            subprocess.run([SBMPD, "library", "init", libs[how]], check=True, capture_output=True)
            r = subprocess.run([PY, LIBRARY_ADD, libs[how], *csvs, "--sbmpd", SBMPD, "--backend", how, "--tile", "1"]
                               + (["--time", "5:00", "--cpus-per-task", "1"] if how == "slurm" else []),
                               env=ENV, capture_output=True, text=True, timeout=180)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("take 3/3 'walk2': 3 pieces (0 cached)", r.stdout)
        a, b = content(libs["local"]), content(libs["slurm"])
        self.assertEqual(sorted(a), ["blocks", "meta", "skeletons", "takes"])
        for table in a:
            self.assertEqual(a[table], b[table], table)
        # One job array per take: 1, 2 and 3 match tasks (--tile 1: one earlier take per task).
        runs = os.path.join(libs["slurm"] + ".work", "slurm")
        for label, tasks in (("match-sw-1", 1), ("match-turn-1", 2), ("match-walk2-1", 3)):
            with open(os.path.join(runs, label, "merged.json")) as f:
                self.assertEqual(json.load(f)["tasks"], tasks, label)
        # A rerun submits nothing: every take is already in the library.
        before = sorted(os.listdir(runs))
        r = subprocess.run([PY, LIBRARY_ADD, libs["slurm"], *csvs, "--sbmpd", SBMPD, "--backend", "slurm"],
                           env=ENV, capture_output=True, text=True, timeout=60)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(r.stdout.count("already in the library"), 3, r.stdout)
        self.assertEqual(sorted(os.listdir(runs)), before)
        self.assertEqual(squeue(), [])


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
