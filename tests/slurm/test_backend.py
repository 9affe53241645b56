#!/usr/bin/python3
"""sbmpd_harness.backend without a cluster: the Slurm driver against a scripted stand-in for the
Slurm commands (retries only the failed indices, falls back to jobcomp/filetxt once scontrol has
forgotten a job, treats CANCELLED as a failure whatever its exit code, scancels on interrupt), the
command cache (a rerun skips what is done, a changed input or output runs again), and the local
fan-out's failure message.

Usage: test_backend.py WORK_DIR"""

import json
import os
import signal
import shutil
import subprocess
import sys
import time
import unittest

from sbmpd_harness import backend, testing

WORK = testing.run_folder(os.path.abspath(sys.argv[1]) if len(sys.argv) > 1 else "/tmp/sbmpd_test_backend")
PY = sys.executable


class FakeSlurm(backend.Slurm):
    """Runs each array task at once, in-process order, when scontrol is first asked about it (via
    the real task wrapper), and answers like scontrol; `forget` job ids answer [] (jobcomp only)."""

    def __init__(self, run_dir_of, fail_states=None, forget=()):
        super().__init__()
        self.run_dir_of = run_dir_of
        self.next_id = 100
        self.arrays, self.merges, self.records, self.cancelled = {}, {}, {}, []
        self.fail_states = fail_states or {}   # (attempt, index) -> JobState forced
        self.forget = set(forget)
        self.jobcomp = os.path.join(WORK, "jobcomp-%d.txt" % id(self))
        open(self.jobcomp, "w").close()
        self.attempt = 0
        self.offsets = {}

    def jobcomp_file(self):
        return self.jobcomp

    def max_array_size(self):
        return 1001

    def submit(self, flags, script):
        self.next_id += 1
        jid = str(self.next_id)
        f = dict(x.split("=", 1) for x in flags if "=" in x)
        if "--array" in f:
            self.attempt += 1
            self.offsets[jid] = int(f["--export"].split("SBMPD_TASK_OFFSET=")[1])
            idx = []
            for part in f["--array"].split(","):
                a, _, b = part.partition("-")
                idx += list(range(int(a), int(b or a) + 1))
            self.arrays[jid] = (idx, script, self.attempt, flags)
            self.run_array(jid)
        else:
            deps = f["--dependency"].split(":")[1:]
            dep = ",".join(deps)
            ok = all(r["JobState"] == "COMPLETED" for d in deps for r in self.records[d])
            rc = subprocess.call(["/bin/sh", script]) if ok else 0
            state = ("COMPLETED" if rc == 0 else "FAILED") if ok else "CANCELLED"
            self.records[jid] = [{"JobId": jid, "JobState": state, "ExitCode": "%d:0" % rc}]
            self.merges[jid] = (dep, flags)
        return jid

    def run_array(self, jid):
        idx, script, attempt, _ = self.arrays[jid]
        recs = []
        for i in idx:
            env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(i), SLURM_JOB_ID=jid,
                       SBMPD_TASK_OFFSET=str(self.offsets[jid]))
            rc = subprocess.call(["/bin/sh", script], env=env)
            state = self.fail_states.get((attempt, i)) or ("COMPLETED" if rc == 0 else "FAILED")
            recs.append({"JobId": str(1000 + i), "ArrayJobId": jid, "ArrayTaskId": str(i), "JobState": state,
                         "ExitCode": "%d:0" % rc})
        self.records[jid] = recs
        with open(self.jobcomp, "a") as f:
            for r in recs:
                f.write(" ".join("%s=%s" % kv for kv in r.items()) + "\n")

    def jobs(self, job_id):
        return [] if job_id in self.forget else self.records.get(job_id, [])

    def finished_records(self, job_id):
        with open(self.jobcomp) as f:
            return [r for r in backend.parse_records(f.read()) if r.get("ArrayJobId") == job_id]

    def cancel(self, job_ids):
        self.cancelled += list(job_ids)


def script(path, body):
    with open(path, "w") as f:
        f.write(body)
    return path


class Backend(unittest.TestCase):
    def setUp(self):
        self.dir = os.path.join(WORK, self._testMethodName)
        shutil.rmtree(self.dir, ignore_errors=True)
        os.makedirs(self.dir)

    def flaky_cmds(self, n, fail_first=()):
        """n commands writing out/I.txt; those in fail_first fail on their first run only."""
        prog = script(os.path.join(self.dir, "item.py"), (
            "import os, sys\n"
            "i, out, mark = sys.argv[1], sys.argv[2], sys.argv[3]\n"
            "if sys.argv[4] == '1' and not os.path.exists(mark):\n"
            "    open(mark, 'w').close(); print('item: error: flaky', i, file=sys.stderr); sys.exit(3)\n"
            "open(out, 'w').write('item %s\\n' % i); print('stdout of', i)\n"))
        os.makedirs(os.path.join(self.dir, "out"), exist_ok=True)
        return [[PY, prog, str(i), os.path.join(self.dir, "out", "%d.txt" % i), os.path.join(self.dir, "mark%d" % i),
                 "1" if i in fail_first else "0"] for i in range(n)]

    def test_index_ranges_and_records(self):
        self.assertEqual(backend.index_ranges([9, 0, 1, 2, 3, 7, 10]), "0-3,7,9-10")
        self.assertEqual(backend.index_ranges([4]), "4")
        self.assertEqual(backend.exit_code("3:0"), 3)
        self.assertEqual(backend.exit_code("0:9"), 137)
        self.assertIsNone(backend.exit_code("bad"))
        r = backend.parse_records("JobId=5 ArrayJobId=4 ArrayTaskId=1 JobState=FAILED ExitCode=1:0\n\n")
        self.assertEqual(r, [{"JobId": "5", "ArrayJobId": "4", "ArrayTaskId": "1", "JobState": "FAILED",
                              "ExitCode": "1:0"}])

    def test_retry_resubmits_only_failed_indices(self):
        fake = FakeSlurm(None)
        b = backend.SlurmBackend(os.path.join(self.dir, "runs"), partition="p1", account="acc", time_limit="5:00",
                                 cpus_per_task=2, retries=2, poll=0.01, slurm=fake)
        out = backend.run_commands(b, self.flaky_cmds(5, fail_first=(1, 3)), os.path.join(self.dir, "w"), "items",
                                   capture=True)
        self.assertEqual(out, ["stdout of %d\n" % i for i in range(5)])
        arrays = sorted(fake.arrays.values(), key=lambda a: a[2])
        self.assertEqual([a[0] for a in arrays], [[0, 1, 2, 3, 4], [1, 3]])
        for flag in ("--partition=p1", "--account=acc", "--time=5:00", "--cpus-per-task=2"):
            self.assertIn(flag, arrays[0][3])
        self.assertEqual(len(fake.merges), 2)
        for dep, flags in fake.merges.values():
            self.assertIn("--kill-on-invalid-dep=yes", flags)
            self.assertIn("--dependency=afterok:" + dep, flags)
        with open(os.path.join(b.run_dir, "merged.json")) as f:
            self.assertEqual(json.load(f)["tasks"], 5)

    def test_long_manifest_is_split_below_max_array_size(self):
        fake = FakeSlurm(None)
        b = backend.SlurmBackend(os.path.join(self.dir, "runs"), retries=1, poll=0.01, slurm=fake, max_array=3)
        out = backend.run_commands(b, self.flaky_cmds(7, fail_first=(4,)), os.path.join(self.dir, "w"), "long",
                                   capture=True)
        self.assertEqual(out, ["stdout of %d\n" % i for i in range(7)])
        by_submission = sorted(((a[2], fake.offsets[j], a[0]) for j, a in fake.arrays.items()))
        # first attempt: three arrays, slices of 3 (indices below 3 each, told their offset); the
        # retry: one array holding manifest index 4 only (offset 3, index 1)
        self.assertEqual(by_submission, [(1, 0, [0, 1, 2]), (2, 3, [0, 1, 2]), (3, 6, [0]), (4, 3, [1])])
        first_merge = min(fake.merges, key=int)
        self.assertEqual(len(fake.merges[first_merge][0].split(",")), 3)  # afterok on all three arrays

    def test_gives_up_after_retries_naming_the_item_and_log(self):
        fake = FakeSlurm(None)
        b = backend.SlurmBackend(os.path.join(self.dir, "runs"), retries=1, poll=0.01, slurm=fake)
        cmds = self.flaky_cmds(3)
        cmds[2] = [PY, "-c", "import sys; print('item: error: always broken', file=sys.stderr); sys.exit(4)"]
        with self.assertRaises(backend.BackendError) as e:
            backend.run_commands(b, cmds, os.path.join(self.dir, "w"), "items", names=["a", "b", "clip_c"])
        msg = str(e.exception)
        self.assertNotIn("\n", msg)
        self.assertIn("clip_c failed after 2 attempts", msg)
        self.assertIn("always broken", msg)
        self.assertIn(os.path.join(self.dir, "w", "items", "logs", "2.log"), msg)
        self.assertEqual([a[0] for a in sorted(fake.arrays.values(), key=lambda a: a[2])], [[0, 1, 2], [2]])

    def test_cancelled_task_fails_even_with_exit_zero_and_jobcomp_fallback(self):
        # attempt 1: index 0 is CANCELLED (exit 0, as sbatch --wait would call success); scontrol has
        # forgotten every job, so the states come from the jobcomp file.
        fake = FakeSlurm(None, fail_states={(1, 0): "CANCELLED"})
        fake.forget = set(str(i) for i in range(100, 200))
        b = backend.SlurmBackend(os.path.join(self.dir, "runs"), retries=0, poll=0.01, slurm=fake)
        with self.assertRaises(backend.BackendError) as e:
            backend.run_commands(b, self.flaky_cmds(2), os.path.join(self.dir, "w"), "items")
        self.assertIn("CANCELLED", str(e.exception))

    def test_lost_jobs_are_decided_by_status_files_within_a_bounded_wait(self):
        # Issue 25: with accounting disabled (no jobcomp record, sacct answering nothing) a job whose
        # end scontrol forgot stayed PENDING for ever. Now, after `lost_after` seconds with no state
        # anywhere, the task's status file decides; without one the task fails saying why.
        class NoAccounting(FakeSlurm):
            def jobs(self, job_id):
                return []  # MinJobAge passed before the driver looked

            def finished_records(self, job_id):
                return []  # jobcomp/none and no slurmdbd

        fake = NoAccounting(None)
        b = backend.SlurmBackend(os.path.join(self.dir, "runs"), retries=0, poll=0.01, slurm=fake, lost_after=0.2)
        t0 = time.time()
        out = backend.run_commands(b, self.flaky_cmds(3), os.path.join(self.dir, "w"), "items", capture=True)
        self.assertEqual(out, ["stdout of %d\n" % i for i in range(3)])
        self.assertLess(time.time() - t0, 30)

        class Vanished(NoAccounting):
            def run_array(self, jid):
                # The node started the task (Slurm's output file exists) and died: no status file.
                idx, _, _, flags = self.arrays[jid]
                out = dict(x.split("=", 1) for x in flags if "=" in x)["--output"]
                for i in idx:
                    open(out.replace("%A", jid).replace("%a", str(i)), "w").close()
                self.records[jid] = []

        fake = Vanished(None)
        b = backend.SlurmBackend(os.path.join(self.dir, "runs2"), retries=0, poll=0.01, slurm=fake, lost_after=0.2)
        with self.assertRaises(backend.BackendError) as e:
            backend.run_commands(b, self.flaky_cmds(1), os.path.join(self.dir, "w2"), "items")
        msg = str(e.exception)
        self.assertIn("no state for", msg)
        self.assertIn("MinJobAge", msg)
        self.assertIn(os.path.join("status", "0.json"), msg)

    def test_no_sacct_is_not_a_failure(self):
        # Issue 25: with sacct missing the run failed even if its tasks succeeded.
        calls = []

        class NoSacct(backend.Slurm):
            def call(self, args, check=True):
                calls.append(args[0])
                raise backend.BackendError("%s not found (install Slurm's client commands, or use --backend local)"
                                           % args[0])

            def jobcomp_file(self):
                return None

        self.assertEqual(NoSacct().finished_records("7"), [])
        self.assertIn("sacct", calls)

    def test_a_run_folder_the_nodes_do_not_see_fails_at_once(self):
        # Issue 25: a run folder not shared with the nodes ended, after three attempts, as "FAILED
        # (exit 1): no output". The first task to end without leaving its status file or Slurm's
        # output file in the run folder stops the run, saying so.
        class Elsewhere(FakeSlurm):
            def run_array(self, jid):
                idx = self.arrays[jid][0]
                self.records[jid] = [{"JobId": str(1000 + i), "ArrayJobId": jid, "ArrayTaskId": str(i),
                                      "JobState": "FAILED", "ExitCode": "1:0"} for i in idx]

        fake = Elsewhere(None)
        b = backend.SlurmBackend(os.path.join(self.dir, "runs"), retries=2, poll=0.01, slurm=fake)
        with self.assertRaises(backend.BackendError) as e:
            backend.run_commands(b, self.flaky_cmds(2), os.path.join(self.dir, "w"), "items")
        msg = str(e.exception)
        self.assertIn("wrote nothing to the run folder", msg)
        self.assertIn("filesystem the nodes share", msg)
        self.assertEqual(len(fake.arrays), 1)  # no retries

    def test_cache_skips_done_commands_and_reruns_changed_ones(self):
        work = os.path.join(self.dir, "w")
        cmds = self.flaky_cmds(3)
        outs = [[c[3]] for c in cmds]
        inp = os.path.join(self.dir, "input.txt")
        with open(inp, "w") as f:
            f.write("one\n")
        for c in cmds:
            c.append(inp)
        local = backend.LocalBackend(2)
        backend.run_commands(local, cmds, work, "a", outputs=outs)
        fake = FakeSlurm(None)
        b = backend.SlurmBackend(os.path.join(self.dir, "runs"), poll=0.01, slurm=fake)
        backend.run_commands(b, cmds, work, "b", outputs=outs)
        self.assertEqual(fake.arrays, {})  # everything cached: nothing submitted
        with open(outs[1][0], "w") as f:
            f.write("tampered\n")
        backend.run_commands(b, cmds, work, "c", outputs=outs)
        self.assertEqual([a[0] for a in fake.arrays.values()], [[0]])  # only the changed output (manifest index 0)
        with open(outs[1][0]) as f:
            self.assertEqual(f.read(), "item 1\n")
        with open(inp, "w") as f:
            f.write("two\n")
        fake2 = FakeSlurm(None)
        b2 = backend.SlurmBackend(os.path.join(self.dir, "runs"), poll=0.01, slurm=fake2)
        backend.run_commands(b2, cmds, work, "d", outputs=outs)
        self.assertEqual([a[0] for a in fake2.arrays.values()], [[0, 1, 2]])  # an input changed: all again

    def test_local_failure_message(self):
        cmds = self.flaky_cmds(2)
        cmds[1] = [PY, "-c", "import sys; print('x: error: bad input', file=sys.stderr); sys.exit(2)"]
        with self.assertRaises(backend.BackendError) as e:
            backend.run_commands(backend.LocalBackend(2), cmds, os.path.join(self.dir, "w"), "l", names=["one", "two"])
        self.assertIn("two failed: exit 2: x: error: bad input (log: ", str(e.exception))

    def test_interrupt_cancels_submitted_jobs(self):
        fake = FakeSlurm(None)
        b = backend.SlurmBackend(os.path.join(self.dir, "runs"), poll=0.01, slurm=fake)
        tasks = [backend.Task("t%d" % i, c, os.path.join(self.dir, "l%d.log" % i)) for i, c in
                 enumerate(self.flaky_cmds(2))]
        with self.assertRaises(backend.Interrupted):
            b.run(tasks, lambda t, rc: None, signals=[2])
        b.cancel()
        self.assertEqual(sorted(fake.cancelled), sorted(b.submitted))
        self.assertEqual(len(b.submitted), 2)


    def test_interrupted_run_is_its_own_error_with_the_signal(self):
        """run_commands turns a signal under a scheduler into InterruptedRun (a BackendError carrying
        the signal, so drivers exit 128 + signal) after cancelling the jobs; the benchmark's
        run_all lets it through instead of making it a StageError (exit 2)."""
        class Stopped(backend.LocalBackend):
            name = "slurm"
            cancelled = 0

            def run(self, tasks, finished, tick=None, signals=None, label=None, **kw):
                raise backend.Interrupted(signal.SIGINT)

            def cancel(self):
                Stopped.cancelled += 1

        with self.assertRaises(backend.InterruptedRun) as e:
            backend.run_commands(Stopped(1), self.flaky_cmds(1), os.path.join(self.dir, "w"), "i", cache=False)
        self.assertEqual(e.exception.signum, signal.SIGINT)
        self.assertIsInstance(e.exception, backend.BackendError)
        self.assertIn("interrupted (SIGINT): cancelled its jobs", str(e.exception))
        self.assertEqual(Stopped.cancelled, 1)
        from sbmpd_harness import stages
        stages.RUNNER = (Stopped(1), os.path.join(self.dir, "w2"))
        try:
            with self.assertRaises(backend.InterruptedRun):
                stages.run_all(1, self.flaky_cmds(1))
        finally:
            stages.RUNNER = None

    def test_a_signal_stops_the_local_tasks(self):
        """Local tasks run in their own sessions, so SIGINT or SIGTERM to the driver alone (a
        terminal's Ctrl-C reaches only its process group) must kill them: run_commands raises
        InterruptedRun with the signal and no task is left running."""
        for signum in (signal.SIGINT, signal.SIGTERM):
            pid_file = os.path.join(self.dir, "child-%d.pid" % signum)
            cmd = [PY, "-c", "import os, time; open(%r, 'w').write(str(os.getpid())); time.sleep(60)" % pid_file]
            killer = subprocess.Popen([PY, "-c", "import os, sys, time\n"
                                       "while not os.path.exists(sys.argv[1]): time.sleep(0.05)\n"
                                       "time.sleep(0.3); os.kill(int(sys.argv[2]), int(sys.argv[3]))",
                                       pid_file, str(os.getpid()), str(int(signum))])
            try:
                with self.assertRaises(backend.InterruptedRun) as e:
                    backend.run_commands(backend.LocalBackend(1), [cmd], os.path.join(self.dir, "sig%d" % signum),
                                         "sleep", cache=False)
            finally:
                killer.wait()
            self.assertEqual(e.exception.signum, signum)
            child = int(open(pid_file).read())
            gone = False
            for _ in range(100):
                try:
                    os.kill(child, 0)
                except ProcessLookupError:
                    gone = True
                    break
                time.sleep(0.05)
            self.assertTrue(gone, "the local task outlived the interrupted run")
            self.assertEqual(signal.getsignal(signum), signal.default_int_handler if signum == signal.SIGINT
                             else signal.SIG_DFL)


if __name__ == "__main__":
    sys.exit(testing.unittest_main(WORK))
