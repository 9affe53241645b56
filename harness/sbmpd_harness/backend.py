"""Where fan-out work runs (issue 14): on this machine (LocalBackend, --jobs processes at a time) or
on a Slurm cluster (SlurmBackend, one job array per batch, one array task per item, and a merge job
that depends on it). harness/export_batch and harness/benchmark choose with --backend local|slurm.

A Task is one command (argv) with its log file (stdout and stderr; or stdout to its own file), the
folders it needs, and optionally the files it writes (for the command cache). A backend's
run(tasks, finished, ...) runs them and calls finished(task, rc) in the driver as each one ends;
the caller decides there whether the task is done (task.state = "done") or failed.

Slurm: the driver writes RUN/manifest.json (one entry per task), submits
  sbatch --array=I,J,... task.sh         (each task: `python3 -m sbmpd_harness.backend task
                                          RUN/manifest.json`, which runs the item
                                          SLURM_ARRAY_TASK_ID names and records its exit code
                                          in RUN/status/I.json)
  sbatch --dependency=afterok:ARRAY --kill-on-invalid-dep=yes merge.sh
                                         (`... backend merge RUN`: checks every task's status
                                          and outputs, writes RUN/merged.json)
with --partition / --account / --time / --cpus-per-task passed through, and polls `scontrol show
job` itself (never `sbatch --wait`, which reports success for a cancelled job): each task's
JobState and ExitCode, or the jobcomp/filetxt line once scontrol has forgotten the job, or sacct
where a cluster has accounting. A failed task is resubmitted (its index only) up to --retries
times; SIGINT/SIGTERM scancel every job the driver submitted. docs/slurm.md has the details.
"""

import hashlib
import json
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time

from .atomic import write_text_atomic
from .hashing import sha256_file

HARNESS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TERMINAL = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL",
            "DEADLINE", "PREEMPTED", "SPECIAL_EXIT", "REVOKED"}


class BackendError(Exception):
    """Work that could not be run or finished; the message is one line naming the item."""


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived while tasks were running."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


class InterruptedRun(BackendError):
    """run_commands was interrupted by `signum` and cancelled its jobs: the driver should end with
    exit status 128 + signum, as if the signal had ended it."""

    def __init__(self, message, signum):
        super().__init__(message)
        self.signum = signum


class Task:
    """One command of a fan-out: argv, log file, and what the command needs and writes.

    stdout: a file for the command's stdout (else it goes to the log with stderr); mkdirs: folders
    made before it starts; env: variables to set (str) or unset (None) over the driver's
    environment; outputs: files it writes (the command cache checks them); key_files: more files
    the command reads without naming them (its code), part of the cache key; data: the caller's."""

    def __init__(self, name, cmd, log, stdout=None, mkdirs=(), env=None, cwd=None, outputs=(), data=None,
                 key_files=()):
        self.name, self.cmd, self.log, self.stdout = name, [str(c) for c in cmd], log, stdout
        self.mkdirs, self.env, self.cwd, self.outputs, self.data = list(mkdirs), env or {}, cwd, list(outputs), data
        self.key_files = list(key_files)
        self.state = "pending"   # pending, running, done, failed, cancelled, cached
        self.rc = None
        self.message = ""
        self.attempts = 0
        self.started = 0.0
        self.seconds = None
        self.proc = None
        self.log_file = None

    def as_json(self):
        """The manifest entry of this task (what an array task needs to run it)."""
        return {"name": self.name, "cmd": self.cmd, "log": self.log, "stdout": self.stdout,
                "mkdirs": self.mkdirs, "env": self.env, "cwd": self.cwd, "outputs": self.outputs}


def environment_overrides(env):
    """{name: value or None} that turns this process's environment into `env`."""
    out = {k: v for k, v in env.items() if os.environ.get(k) != v}
    out.update({k: None for k in os.environ if k not in env})
    return out


def apply_environment(overrides, base=None):
    """A copy of `base` (default: this process's environment) with `overrides` applied."""
    env = dict(os.environ if base is None else base)
    for k, v in overrides.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return env


def last_error_line(log_path):
    """The last log line mentioning an error (else the last line; '' without a log)."""
    try:
        with open(log_path, errors="replace") as f:
            lines = [l.strip() for l in f if l.strip()]
    except OSError:
        return ""
    for l in reversed(lines):
        if "error" in l.lower():
            return l
    return lines[-1] if lines else ""


def open_log(task):
    """Makes the task's folders and opens its log with the command line at the top."""
    for d in task.mkdirs + [os.path.dirname(os.path.abspath(task.log))]:
        os.makedirs(d, exist_ok=True)
    f = open(task.log, "w")
    f.write("$ " + " ".join(shlex.quote(x) for x in task.cmd) + "\n")
    f.flush()
    return f


class LocalBackend:
    """Runs tasks as child processes of this one, `jobs` at a time, each in its own process group."""

    name = "local"

    def __init__(self, jobs=None):
        self.jobs = max(1, jobs or os.cpu_count() or 1)
        self.running = []

    def start(self, t):
        """Starts task t (its own session, so a cancel reaches its whole process tree)."""
        t.log_file = open_log(t)
        out = open(t.stdout, "w") if t.stdout else t.log_file
        t.started = time.time()
        t.attempts += 1
        try:
            t.proc = subprocess.Popen(t.cmd, stdout=out, stderr=t.log_file, stdin=subprocess.DEVNULL,
                                      start_new_session=True, env=apply_environment(t.env), cwd=t.cwd)
        except OSError as e:
            t.log_file.write("cannot start: %s\n" % e)
            t.log_file.close()
            t.proc = None
            t.message = "cannot start %s: %s" % (t.cmd[0], e)
            return False
        finally:
            if out is not t.log_file:
                out.close()
        t.state = "running"
        self.running.append(t)
        return True

    def run(self, tasks, finished, tick=None, signals=None, fail_fast=False, label=None):
        """Runs `tasks`; finished(task, rc) as each exits. With fail_fast, the first failed task
        cancels the others. Raises Interrupted when `signals` (a list a signal handler appends
        to) is non-empty; the caller then calls cancel()."""
        pending = list(tasks)
        while pending or self.running:
            if signals:
                raise Interrupted(signals[0])
            stop = fail_fast and any(t.state == "failed" for t in tasks)
            while pending and len(self.running) < self.jobs and not stop:
                t = pending.pop(0)
                if not self.start(t):
                    finished(t, -1)
                    stop = fail_fast and t.state == "failed"
            if stop:
                self.cancel()
                for t in pending:
                    t.state = "cancelled"
                pending.clear()
                break
            for t in list(self.running):
                rc = t.proc.poll()
                if rc is not None:
                    self.running.remove(t)
                    t.log_file.close()
                    t.rc, t.seconds = rc, time.time() - t.started
                    finished(t, rc)
            if tick:
                tick()
            if self.running:
                time.sleep(0.1)

    def cancel(self):
        """SIGTERM (then SIGKILL after 5 s) to every running task; returns them, marked cancelled."""
        for t in self.running:
            try:
                os.killpg(t.proc.pid, signal.SIGTERM)
            except (ProcessLookupError, PermissionError):
                pass
        deadline = time.time() + 5.0
        for t in self.running:
            try:
                t.proc.wait(timeout=max(0.1, deadline - time.time()))
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(t.proc.pid, signal.SIGKILL)
                except (ProcessLookupError, PermissionError):
                    pass
                t.proc.wait()
            t.log_file.close()
            t.state = "cancelled"
        out, self.running = self.running, []
        return out


# ------------------------------------------------------------------------------------------ Slurm
def parse_records(text):
    """`scontrol -o show job` output (or jobcomp/filetxt lines): one dict of KEY=VALUE per line."""
    out = []
    for line in text.splitlines():
        rec = {}
        for field in line.split():
            k, sep, v = field.partition("=")
            if sep:
                rec[k] = v
        if rec:
            out.append(rec)
    return out


def exit_code(value):
    """Slurm's ExitCode "CODE:SIGNAL" as one status: the code, or 128 + signal when killed."""
    try:
        code, _, sig = value.partition(":")
        code, sig = int(code), int(sig or 0)
    except ValueError:
        return None
    return 128 + sig if sig else code


class Slurm:
    """The Slurm commands the backend calls (a class so tests can count or fake them)."""

    def __init__(self):
        self._jobcomp = False
        self._config = None

    def call(self, args, check=True):
        """Runs one Slurm command; its stdout. BackendError with its last stderr line on failure."""
        try:
            p = subprocess.run(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               stdin=subprocess.DEVNULL, timeout=60)
        except FileNotFoundError:
            raise BackendError("%s not found (install Slurm's client commands, or use --backend local)"
                               % args[0]) from None
        except subprocess.TimeoutExpired:
            raise BackendError("%s did not answer in 60 s (is slurmctld up? SLURM_CONF=%s)"
                               % (" ".join(args[:2]), os.environ.get("SLURM_CONF", "default"))) from None
        if check and p.returncode != 0:
            err = [l for l in p.stderr.splitlines() if l.strip()]
            raise BackendError("%s failed: %s" % (" ".join(a for a in args[:3] if not a.startswith("-")),
                                                  err[-1] if err else "exit %d" % p.returncode))
        return p.stdout if p.returncode == 0 else None

    def submit(self, flags, script):
        """sbatch --parsable FLAGS SCRIPT; the job id."""
        out = self.call(["sbatch", "--parsable"] + flags + [script])
        return out.strip().split(";")[0]

    def jobs(self, job_id):
        """Records of a job (every task of an array) from scontrol; [] once scontrol forgot it."""
        out = self.call(["scontrol", "-o", "show", "job", job_id], check=False)
        return parse_records(out or "")

    def config(self):
        """`scontrol show config` as {name: value} ({} when it does not answer)."""
        if self._config is None:
            try:
                text = self.call(["scontrol", "show", "config"], check=False) or ""
            except BackendError:
                text = ""
            conf = parse_records("\n".join(l.replace(" = ", "=").replace(" ", "") for l in text.splitlines()))
            self._config = {k: v for r in conf for k, v in r.items()}
        return self._config

    def max_array_size(self):
        """The cluster's MaxArraySize: array indices must be below it (Slurm's default 1001)."""
        v = self.config().get("MaxArraySize", "")
        return int(v) if v.isdigit() and int(v) > 0 else 1001

    def jobcomp_file(self):
        """The jobcomp/filetxt file of the cluster, when it has one this machine can read."""
        if self._jobcomp is False:
            self._jobcomp = None
            kv = self.config()
            if kv.get("JobCompType") == "jobcomp/filetxt" and os.path.isfile(kv.get("JobCompLoc", "")):
                self._jobcomp = kv["JobCompLoc"]
        return self._jobcomp

    def finished_records(self, job_id):
        """Records of a finished job that scontrol no longer knows: the jobcomp/filetxt lines, else
        sacct's (clusters with accounting)."""
        path = self.jobcomp_file()
        if path:
            with open(path, errors="replace") as f:
                recs = [r for r in parse_records(f.read())
                        if r.get("ArrayJobId") == job_id or (r.get("JobId") == job_id and "ArrayJobId" not in r)]
            if recs:
                return recs
        out = self.call(["sacct", "-n", "-P", "-X", "-j", job_id, "-o", "JobID,State,ExitCode"], check=False)
        recs = []
        for line in (out or "").splitlines():
            parts = line.split("|")
            if len(parts) == 3:
                jid, state, code = parts
                base, _, idx = jid.partition("_")
                r = {"JobId": jid, "JobState": state.split()[0], "ExitCode": code}
                if idx:
                    r.update({"ArrayJobId": base, "ArrayTaskId": idx})
                recs.append(r)
        return recs

    def cancel(self, job_ids):
        """scancel the jobs (errors ignored: a job may have ended meanwhile)."""
        if job_ids:
            self.call(["scancel"] + list(job_ids), check=False)


def index_ranges(indices):
    """Sorted indices as Slurm's --array list: 0-3,7,9-10."""
    out, run = [], []
    for i in sorted(indices):
        if run and i == run[-1] + 1:
            run.append(i)
        else:
            if run:
                out.append(run)
            run = [i]
    if run:
        out.append(run)
    return ",".join("%d" % r[0] if len(r) == 1 else "%d-%d" % (r[0], r[-1]) for r in out)


class SlurmBackend:
    """Runs tasks as one Slurm job array per attempt plus a dependent merge job (module docstring).

    run_root: a folder on the filesystem every node sees; each run gets RUN_ROOT/<label>-N/ with the
    manifest, the task and merge scripts, Slurm's own output per task and the status files."""

    name = "slurm"

    def __init__(self, run_root, partition=None, account=None, time_limit=None, cpus_per_task=None,
                 retries=2, poll=0.5, python=None, slurm=None, label="tasks", max_array=None):
        self.run_root, self.label = os.path.abspath(run_root), label
        self.partition, self.account, self.time_limit, self.cpus_per_task = partition, account, time_limit, cpus_per_task
        self.retries, self.poll, self.max_array = retries, poll, max_array
        self.python = python or sys.executable
        self.slurm = slurm or Slurm()
        self.submitted = []     # every job id this driver submitted (scancel on interrupt)
        self.running = []
        self.run_dir = None
        self.timing = {}

    def flags(self):
        """The pass-through sbatch flags."""
        f = []
        for opt, v in (("--partition", self.partition), ("--account", self.account),
                       ("--time", self.time_limit), ("--cpus-per-task", self.cpus_per_task)):
            if v is not None:
                f.append("%s=%s" % (opt, v))
        return f

    def new_run_dir(self):
        """RUN_ROOT/<label>-N/, N one more than the last (never reused: a rerun's logs stay apart)."""
        os.makedirs(self.run_root, exist_ok=True)
        n = 1 + max([int(d.rsplit("-", 1)[1]) for d in os.listdir(self.run_root)
                     if d.startswith(self.label + "-") and d.rsplit("-", 1)[1].isdigit()] or [0])
        while True:
            d = os.path.join(self.run_root, "%s-%d" % (self.label, n))
            try:
                os.makedirs(d)
                return d
            except FileExistsError:
                n += 1

    def write_scripts(self, tasks):
        """The manifest and the two batch scripts of this run."""
        d = self.run_dir
        os.makedirs(os.path.join(d, "status"), exist_ok=True)
        os.makedirs(os.path.join(d, "slurm"), exist_ok=True)
        manifest = os.path.join(d, "manifest.json")
        write_text_atomic(manifest, json.dumps({"label": self.label, "tasks": [t.as_json() for t in tasks]},
                                               indent=1) + "\n")
        pre = "#!/bin/sh\nexport PYTHONPATH=%s${PYTHONPATH:+:$PYTHONPATH}\n" % shlex.quote(HARNESS)
        for kind, arg in (("task", manifest), ("merge", d)):
            write_text_atomic(os.path.join(d, kind + ".sh"), pre + "exec %s -m sbmpd_harness.backend %s %s\n" % (
                shlex.quote(self.python), kind, shlex.quote(arg)), mode=0o755)

    def states(self, job_id):
        """{array index: (JobState, exit status or None)} of one array job (pending ranges left out)."""
        recs = self.slurm.jobs(job_id) or self.slurm.finished_records(job_id)
        out = {}
        for r in recs:
            idx = r.get("ArrayTaskId", "")
            if idx.isdigit():
                out[int(idx)] = (r.get("JobState", "UNKNOWN"), exit_code(r.get("ExitCode", "")))
        return out

    def job_state(self, job_id):
        """JobState and exit status of a plain (non-array) job."""
        recs = [r for r in (self.slurm.jobs(job_id) or self.slurm.finished_records(job_id))
                if r.get("JobId") == job_id]
        if not recs:
            return "UNKNOWN", None
        return recs[0].get("JobState", "UNKNOWN"), exit_code(recs[0].get("ExitCode", ""))

    def submit_attempt(self, indices):
        """Submits the manifest `indices` as job arrays and their merge job; ([(array id, offset)],
        merge id). Array indices must stay below the cluster's MaxArraySize, so a long manifest is
        one array per slice of MaxArraySize entries, each told its offset (SBMPD_TASK_OFFSET)."""
        d, tag = self.run_dir, "sbmpd-%s" % self.label
        size = self.max_array or self.slurm.max_array_size()
        groups = {}
        for i in indices:
            groups.setdefault(i - i % size, []).append(i % size)
        arrays = []
        for offset in sorted(groups):
            jid = self.slurm.submit(self.flags() + [
                "--job-name=" + tag, "--array=" + index_ranges(groups[offset]), "--export=ALL,SBMPD_TASK_OFFSET=%d" % offset,
                "--output=" + os.path.join(d, "slurm", "%A_%a.out")], os.path.join(d, "task.sh"))
            self.submitted.append(jid)
            arrays.append((jid, offset))
        merge = self.slurm.submit([f for f in self.flags() if not f.startswith("--cpus-per-task")] + [
            "--job-name=" + tag + "-merge", "--dependency=afterok:" + ":".join(j for j, _ in arrays),
            "--kill-on-invalid-dep=yes", "--output=" + os.path.join(d, "slurm", "merge_%j.out")],
            os.path.join(d, "merge.sh"))
        self.submitted.append(merge)
        return arrays, merge

    def run(self, tasks, finished, tick=None, signals=None, fail_fast=False, label=None):
        """Runs `tasks` on the cluster (see the class docstring); finished(task, rc) in the driver as
        each array task ends. A failed task (finished() left it "failed") is resubmitted up to
        `retries` times; then it stays failed. Raises Interrupted on a signal (caller: cancel()).
        `label` names the run folder and the jobs (default: the backend's)."""
        if label:
            self.label = label
        if not tasks:
            return
        self.submitted = []  # this run's jobs only (the backend serves one fan-out after another)
        self.run_dir = self.new_run_dir()
        self.write_scripts(tasks)
        todo = list(range(len(tasks)))
        t0 = time.time()
        self.timing = {"submitted": t0, "attempts": 0}
        while todo:
            self.timing["attempts"] += 1
            for i in todo:
                tasks[i].state, tasks[i].message = "pending", ""
                tasks[i].attempts += 1
            arrays, merge = self.submit_attempt(todo)
            self.wait(tasks, todo, arrays, merge, finished, tick, signals, fail_fast)
            failed = [i for i in todo if tasks[i].state == "failed"]
            if fail_fast and failed:
                return
            if failed and tasks[failed[0]].attempts <= self.retries:
                print("slurm: %s: %d task(s) failed (%s), resubmitting them (retry %d of %d)" % (
                    self.label, len(failed), ", ".join(tasks[i].name for i in failed[:5]),
                    tasks[failed[0]].attempts, self.retries), file=sys.stderr, flush=True)
                todo = failed
            else:
                todo = []
        self.timing["wall"] = time.time() - t0
        merged = os.path.join(self.run_dir, "merged.json")
        if os.path.isfile(merged):
            with open(merged) as f:
                self.timing["merged"] = json.load(f)

    def wait(self, tasks, todo, arrays, merge, finished, tick, signals, fail_fast):
        """Polls one attempt until every task of it and its merge job have ended."""
        left = set(todo)
        merge_done = False
        job_of = {}
        while left or not merge_done:
            if signals:
                raise Interrupted(signals[0])
            st = {}
            for jid, offset in (arrays if left else []):
                for k, v in self.states(jid).items():
                    st[k + offset] = v
                    job_of[k + offset] = "%s_%d" % (jid, k)
            self.running = [tasks[i] for i in left if st.get(i, ("PENDING",))[0] in ("RUNNING", "COMPLETING")]
            for t in self.running:
                if t.state == "pending":
                    t.state, t.started = "running", time.time()
            for i in sorted(left):
                state, rc = st.get(i, ("PENDING", None))
                if state.split()[0] not in TERMINAL:
                    continue
                left.discard(i)
                t = tasks[i]
                t.seconds = self.task_seconds(i)
                if state == "COMPLETED":
                    t.rc = rc if rc is not None else 0
                else:
                    t.rc = rc if rc else -1
                    t.message = "slurm job %s %s (exit %s): %s" % (
                        job_of.get(i, "?"), state, rc, last_error_line(t.log) or "no output")
                finished(t, t.rc if state == "COMPLETED" else (t.rc or -1))
                if state != "COMPLETED" and t.state != "failed":
                    t.state = "failed"
                if fail_fast and t.state == "failed":
                    self.cancel()
                    for j in left:
                        tasks[j].state = "cancelled"
                    return
            if not left and not merge_done:
                state, _ = self.job_state(merge)
                merge_done = state.split()[0] in TERMINAL or state == "UNKNOWN"
                if merge_done:
                    self.timing["merge_state"] = state
            self.running = [t for t in self.running if t.state == "running"]
            if tick:
                tick()
            if left or not merge_done:
                time.sleep(self.poll)

    def task_seconds(self, i):
        """The command's own seconds, from the status file the array task wrote (None without)."""
        try:
            with open(os.path.join(self.run_dir, "status", "%d.json" % i)) as f:
                return json.load(f).get("seconds")
        except (OSError, ValueError):
            return None

    def cancel(self):
        """scancel every job this driver submitted and wait (10 s at most) until none runs; returns
        the tasks that were running, marked cancelled."""
        self.slurm.cancel(self.submitted)
        deadline = time.time() + 10.0
        while time.time() < deadline:
            live = [r for j in self.submitted for r in self.slurm.jobs(j)
                    if r.get("JobState", "") in ("RUNNING", "COMPLETING", "PENDING", "CONFIGURING")]
            if not live:
                break
            time.sleep(0.3)
        out, self.running = self.running, []
        for t in out:
            t.state = "cancelled"
        return out


# ------------------------------------------------------------------- command fan-out with a cache
_HASHES = {}


def file_hash(path):
    """sha256_file, remembered per (path, size, mtime) for this process (an executable or a
    keypoints folder is an input of many commands)."""
    st = os.stat(path)
    key = (path, st.st_size, st.st_mtime_ns)
    if key not in _HASHES:
        _HASHES[key] = sha256_file(path)
    return _HASHES[key]


def input_fingerprint(cmd, outputs):
    """sha256 of every argument that names an existing file (folders: every file below, through
    linked folders too: the benchmark's camera subsets are folders of links to an export's camera
    folders), leaving out the task's own outputs; with the arguments themselves, the task's cache key."""
    skip = {os.path.abspath(p) for p in outputs}
    files = {}
    for a in cmd:
        p = os.path.abspath(a) if a and not a.startswith("-") else None
        if not p or p in skip:
            continue
        if os.path.isfile(p):
            files[p] = file_hash(p)
        elif os.path.isdir(p):
            for root, dirs, names in os.walk(p, followlinks=True):
                dirs.sort()
                for n in sorted(names):
                    q = os.path.join(root, n)
                    files[q] = file_hash(q)
    return files


class CommandCache:
    """Records of finished commands in DIR/<sha>.json: a task whose arguments, input files and
    recorded outputs are unchanged is not run again (a rerun after a failure skips what is done)."""

    def __init__(self, folder):
        self.folder = folder

    def key(self, task):
        """The task's record path (named by the sha256 of its arguments and input files)."""
        inputs = input_fingerprint(task.cmd, task.outputs + ([task.stdout] if task.stdout else []))
        key = {"cmd": task.cmd, "inputs": inputs}
        if task.key_files:  # only then: the keys of every other task stay what they were
            key["key_files"] = {os.path.abspath(p): (file_hash(p) if os.path.isfile(p) else None) for p in task.key_files}
        blob = json.dumps(key, sort_keys=True)
        return os.path.join(self.folder, hashlib.sha256(blob.encode()).hexdigest() + ".json")

    def outputs(self, task):
        """Every file the task leaves behind that the cache checks."""
        return task.outputs + ([task.stdout] if task.stdout else [])

    def hit(self, task):
        """True when the task's record exists and its outputs are still the recorded ones."""
        try:
            with open(self.key(task)) as f:
                rec = json.load(f)
        except (OSError, ValueError):
            return False
        for p in self.outputs(task):
            if not os.path.isfile(p) or rec.get("outputs", {}).get(p) != sha256_file(p):
                return False
        return True

    def store(self, task):
        """Records a task that succeeded."""
        os.makedirs(self.folder, exist_ok=True)
        write_text_atomic(self.key(task), json.dumps(
            {"name": task.name, "cmd": task.cmd, "outputs": {p: sha256_file(p) for p in self.outputs(task)}},
            indent=1, sort_keys=True) + "\n")


class Progress:
    """A progress line of a fan-out: tasks done / total, failed, running, rate and ETA (in place on a
    terminal, every 10 s otherwise)."""

    def __init__(self, label, tasks, backend, stream=sys.stderr):
        self.label, self.tasks, self.backend, self.stream = label, tasks, backend, stream
        self.t0 = time.time()
        self.last = 0.0
        self.tty = stream.isatty()

    def __call__(self, final=False):
        now = time.time()
        if not final and now - self.last < (0.5 if self.tty else 10.0):
            return
        self.last = now
        n = len(self.tasks)
        done = sum(1 for t in self.tasks if t.state in ("done", "cached"))
        failed = sum(1 for t in self.tasks if t.state == "failed")
        rate = done / (now - self.t0) if now > self.t0 else 0.0
        eta = "%.0f s" % ((n - done - failed) / rate) if rate > 0 else "?"
        line = "%s: %s tasks %d/%d done, %d failed, %d running, ETA %s" % (
            self.backend.name, self.label, done, n, failed, len(self.backend.running), eta)
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and final:
            self.stream.write("\n")
        self.stream.flush()


def run_commands(backend, cmds, workdir, label, capture=False, names=None, outputs=None, cache=True, env=None,
                 key_files=None):
    """Runs argv lists on `backend` (stdout captured when `capture`; `env` set for each, as Task's),
    logs in WORKDIR/LABEL/; their
    stdouts in order (or Nones). A command whose record in WORKDIR/cache/ matches is skipped.
    BackendError naming the first task that failed, with its last error line and log."""
    folder = os.path.join(workdir, label)
    names = names or ["%s %s #%d" % (os.path.basename(c[0]), os.path.basename(c[1]) if len(c) > 1 else "", i)
                      for i, c in enumerate(cmds)]
    tasks = []
    for i, cmd in enumerate(cmds):
        tasks.append(Task(names[i], cmd, os.path.join(folder, "logs", "%d.log" % i),
                          stdout=os.path.join(folder, "stdout", "%d.txt" % i) if capture else None,
                          mkdirs=[os.path.join(folder, "stdout")] if capture else [],
                          outputs=(outputs[i] if outputs else []), env=env, key_files=key_files or ()))
    store = CommandCache(os.path.join(workdir, "cache")) if cache else None
    todo = []
    for t in tasks:
        if store and store.hit(t):
            t.state = "cached"
        else:
            todo.append(t)

    def finished(t, rc):
        missing = [p for p in t.outputs if not os.path.isfile(p)]
        if rc == 0 and not missing:
            t.state = "done"
            if store:
                store.store(t)
        else:
            t.state = "failed"
            if not t.message:
                t.message = ("exit %d: %s" % (rc, last_error_line(t.log) or "no output")) if rc != 0 else \
                    "exit 0 but %s missing" % ", ".join(missing)

    progress = Progress(label, tasks, backend) if backend.name != "local" else None
    signals = []

    def on_signal(signum, _frame):
        signals.append(signum)

    # Ctrl-C or SIGTERM must stop the jobs: scancel them, or kill the local tasks, which run in
    # sessions of their own (so a terminal's Ctrl-C does not reach them by itself).
    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        backend.run(todo, finished, tick=progress, signals=signals, label=label)
    except Interrupted as e:
        backend.cancel()
        raise InterruptedRun("%s: interrupted (%s): cancelled its jobs" % (label, signal.Signals(e.signum).name),
                             e.signum) from None
    except BackendError:
        backend.cancel()  # an array already submitted must not run on after the driver gave up
        raise
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    if progress:
        progress(final=True)
    bad = [t for t in tasks if t.state != "done" and t.state != "cached"]
    if bad:
        t = bad[0]
        raise BackendError("%s failed%s: %s (log: %s)" % (
            t.name, " after %d attempts" % t.attempts if t.attempts > 1 else "", t.message, t.log))
    if not capture:
        return [None] * len(tasks)
    out = []
    for t in tasks:
        with open(t.stdout) as f:
            out.append(f.read())
    return out


# --------------------------------------------------------------------------- inside a Slurm job
def task_main(manifest_path):
    """One array task: runs the manifest's item SLURM_ARRAY_TASK_ID, records RUN/status/I.json."""
    i = int(os.environ["SLURM_ARRAY_TASK_ID"]) + int(os.environ.get("SBMPD_TASK_OFFSET", "0"))
    with open(manifest_path) as f:
        item = json.load(f)["tasks"][i]
    t = Task(item["name"], item["cmd"], item["log"], stdout=item.get("stdout"), mkdirs=item.get("mkdirs", ()),
             env=item.get("env"), cwd=item.get("cwd"), outputs=item.get("outputs", ()))
    log = open_log(t)
    out = open(t.stdout, "w") if t.stdout else log
    start = time.time()
    # scancel's SIGTERM is passed on to the command's process group and the task waits for it, so the
    # job leaves COMPLETING only once the command is gone (the driver's cancel waits for that).
    try:
        child = subprocess.Popen(t.cmd, stdout=out, stderr=log, stdin=subprocess.DEVNULL, start_new_session=True,
                                 env=apply_environment(t.env), cwd=t.cwd)
    except OSError as e:
        log.write("cannot start: %s\n" % e)
        child = None
        rc = 127

    def forward(signum, _frame):
        try:
            os.killpg(child.pid, signum)
        except (ProcessLookupError, PermissionError):
            pass

    if child is not None:
        for s in (signal.SIGTERM, signal.SIGINT, signal.SIGCONT):
            signal.signal(s, forward)
        while True:
            try:
                rc = child.wait()
                break
            except InterruptedError:
                continue
    end = time.time()
    log.close()
    if out is not log:
        out.close()
    status = os.path.join(os.path.dirname(manifest_path), "status", "%d.json" % i)
    write_text_atomic(status, json.dumps({"index": i, "name": t.name, "rc": rc, "start": start, "end": end,
                                          "seconds": round(end - start, 3), "host": socket.gethostname(),
                                          "job": os.environ.get("SLURM_JOB_ID")}, sort_keys=True) + "\n")
    return 0 if rc == 0 else (rc if 0 < rc < 256 else 1)


def merge_main(run_dir):
    """The merge job: every task of the manifest has a status 0 and its outputs; writes
    RUN/merged.json (tasks, hosts, the span from the first start to the last end, command seconds)."""
    with open(os.path.join(run_dir, "manifest.json")) as f:
        items = json.load(f)["tasks"]
    statuses, problems = [], []
    for i, item in enumerate(items):
        try:
            with open(os.path.join(run_dir, "status", "%d.json" % i)) as f:
                s = json.load(f)
        except (OSError, ValueError):
            problems.append("%s: no status" % item["name"])
            continue
        statuses.append(s)
        if s["rc"] != 0:
            problems.append("%s: exit %s" % (item["name"], s["rc"]))
        for p in item.get("outputs", ()):
            if not os.path.isfile(p):
                problems.append("%s: %s missing" % (item["name"], p))
    if problems:
        print("merge: error: %s" % "; ".join(problems[:5]), file=sys.stderr)
        return 1
    starts, ends = [s["start"] for s in statuses], [s["end"] for s in statuses]
    write_text_atomic(os.path.join(run_dir, "merged.json"), json.dumps({
        "tasks": len(items), "hosts": sorted({s["host"] for s in statuses}),
        "span_seconds": round(max(ends) - min(starts), 3) if statuses else 0.0,
        "command_seconds": round(sum(s["seconds"] for s in statuses), 3),
        "first_start": min(starts) if statuses else None, "last_end": max(ends) if statuses else None,
        "merged_at": time.time()}, indent=1, sort_keys=True) + "\n")
    return 0


# ------------------------------------------------------------------------------ command line flags
def add_arguments(ap):
    """--backend and the Slurm pass-through flags."""
    g = ap.add_argument_group("where the work runs (docs/slurm.md)")
    g.add_argument("--backend", choices=("local", "slurm"), default="local",
                   help="local processes (default) or a Slurm job array per fan-out")
    g.add_argument("--partition", help="Slurm partition (sbatch --partition)")
    g.add_argument("--account", help="Slurm account (sbatch --account)")
    g.add_argument("--time", dest="time_limit", help="Slurm time limit per task (sbatch --time), e.g. 30:00")
    g.add_argument("--cpus-per-task", type=int, help="Slurm CPUs per task (sbatch --cpus-per-task)")
    g.add_argument("--retries", type=int, default=2,
                   help="Slurm: resubmit a failed task up to this many times (default %(default)s)")


def forward_arguments(args):
    """The --backend flags of `args` as a command line (for a child harness command)."""
    out = ["--backend", args.backend]
    for opt, v in (("--partition", args.partition), ("--account", args.account), ("--time", args.time_limit),
                   ("--cpus-per-task", args.cpus_per_task), ("--retries", args.retries)):
        if v is not None:
            out += [opt, str(v)]
    return out


def check_arguments(ap, args):
    """argparse errors for Slurm flags without --backend slurm, or bad values."""
    if args.backend != "slurm":
        given = [o for o, v in (("--partition", args.partition), ("--account", args.account),
                                ("--time", args.time_limit), ("--cpus-per-task", args.cpus_per_task)) if v is not None]
        if given:
            ap.error("%s: only with --backend slurm" % ", ".join(given))
    if args.cpus_per_task is not None and args.cpus_per_task < 1:
        ap.error("--cpus-per-task must be >= 1")
    if args.retries < 0:
        ap.error("--retries must be >= 0")


def make(args, run_root, label, jobs=None):
    """The backend `args` ask for; SlurmBackend runs keep their files under run_root."""
    if args.backend == "slurm":
        if shutil.which("sbatch") is None:
            raise BackendError("--backend slurm: sbatch not found (install Slurm's client commands, or start "
                               "harness/slurm-cluster)")
        return SlurmBackend(run_root, partition=args.partition, account=args.account, time_limit=args.time_limit,
                            cpus_per_task=args.cpus_per_task, retries=args.retries, label=label)
    return LocalBackend(jobs)


def main(argv):
    """python3 -m sbmpd_harness.backend task MANIFEST | merge RUN_DIR (inside Slurm jobs)."""
    if len(argv) == 2 and argv[0] == "task":
        return task_main(argv[1])
    if len(argv) == 2 and argv[0] == "merge":
        return merge_main(argv[1])
    print("usage: python3 -m sbmpd_harness.backend task MANIFEST | merge RUN_DIR", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
