"""SlurmBackend (sbmpd_harness.backend): a fan-out as one Slurm job array per attempt and a merge
job that depends on it, the Slurm commands it calls, and the two entry points that run inside the
jobs (task_main, merge_main; `python3 -m sbmpd_harness.backend task|merge`). The protocol is in
sbmpd_harness.backend's docstring and docs/slurm.md."""

import json
import os
import shlex
import signal
import socket
import subprocess
import sys
import time

from .atomic import write_text_atomic
from .tasks import BackendError, Interrupted, Task, apply_environment, last_error_line, open_log  # noqa: F401

HARNESS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TERMINAL = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "OUT_OF_MEMORY", "BOOT_FAIL",
            "DEADLINE", "PREEMPTED", "SPECIAL_EXIT", "REVOKED"}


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
        try:
            out = self.call(["sacct", "-n", "-P", "-X", "-j", job_id, "-o", "JobID,State,ExitCode"], check=False)
        except BackendError:  # no sacct (client commands without accounting): the status files decide
            return []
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

    # How long a task may have no state anywhere (scontrol forgot it, no jobcomp or sacct record)
    # before its status file decides, or it is reported lost: a bounded wait, never a silent poll.
    LOST_AFTER_S = 120.0

    def __init__(self, run_root, partition=None, account=None, time_limit=None, cpus_per_task=None,
                 retries=2, poll=0.5, python=None, slurm=None, label="tasks", max_array=None, lost_after=None):
        self.run_root, self.label = os.path.abspath(run_root), label
        self.lost_after = self.LOST_AFTER_S if lost_after is None else lost_after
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
        """({array index: (JobState, exit status or None)}, known): the tasks of one array job with
        a state of their own (pending ranges left out); `known` is False when no command knows the
        job any more (scontrol forgot it and there is no jobcomp or sacct record)."""
        live = self.slurm.jobs(job_id)
        recs = live or self.slurm.finished_records(job_id)
        out = {}
        for r in recs:
            idx = r.get("ArrayTaskId", "")
            if idx.isdigit():
                out[int(idx)] = (r.get("JobState", "UNKNOWN"), exit_code(r.get("ExitCode", "")))
        return out, bool(live)

    def status_file(self, i):
        """RUN/status/I.json as the array task wrote it (None when it is not there)."""
        try:
            with open(os.path.join(self.run_dir, "status", "%d.json" % i)) as f:
                return json.load(f)
        except (OSError, ValueError):
            return None

    def lost_state(self, i, job, since):
        """The state of a task no command knows any more: its status file's exit, or FAILED with
        why (a bounded wait: the driver never polls a vanished job for ever)."""
        s = self.status_file(i)
        if s is not None:
            return ("COMPLETED" if s.get("rc") == 0 else "FAILED"), s.get("rc"), None
        return "FAILED", None, (
            "slurm job %s: no state for %.0f s (scontrol forgot it, and neither jobcomp/filetxt nor sacct "
            "knows it: accounting disabled, and its end missed for longer than MinJobAge?) and no status "
            "file %s" % (job, time.time() - since, os.path.join(self.run_dir, "status", "%d.json" % i)))

    def check_run_folder_shared(self, i, job):
        """A task ended but left nothing in the run folder here (neither its status file nor Slurm's
        output file): the nodes do not see the folder. Raised at once (no retries: every attempt
        would fail the same way)."""
        out = os.path.join(self.run_dir, "slurm", "%s.out" % job)
        if self.status_file(i) is None and not os.path.exists(out):
            raise BackendError(
                "slurm: task %s (job %s) ended but wrote nothing to the run folder %s as this machine sees it "
                "(no %s, no %s): the run root must be on a filesystem the nodes share (docs/slurm.md)"
                % (i, job, self.run_dir, os.path.join("status", "%d.json" % i), os.path.join("slurm", "%s.out" % job)))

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
        unknown_since = {}  # task -> when no command knew it first (a lost job's bounded wait)
        lost_message = {}
        probed = False
        while left or not merge_done:
            if signals:
                raise Interrupted(signals[0])
            st = {}
            now = time.time()
            for jid, offset in (arrays if left else []):
                states, live = self.states(jid)
                for k, v in states.items():
                    st[k + offset] = v
                    job_of[k + offset] = "%s_%d" % (jid, k)
                for i in left:
                    if i - i % (self.max_array or self.slurm.max_array_size()) != offset:
                        continue
                    job_of.setdefault(i, "%s_%d" % (jid, i - offset))
                    if live or i in st:
                        unknown_since.pop(i, None)
                        continue
                    since = unknown_since.setdefault(i, now)
                    if now - since >= self.lost_after:
                        state, rc, why = self.lost_state(i, job_of[i], since)
                        st[i] = (state, rc)
                        if why:
                            lost_message[i] = why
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
                if not probed:
                    self.check_run_folder_shared(i, job_of.get(i, "?"))
                    probed = True
                t.seconds = self.task_seconds(i)
                if state == "COMPLETED":
                    t.rc = rc if rc is not None else 0
                else:
                    t.rc = rc if rc else -1
                    t.message = lost_message.get(i) or "slurm job %s %s (exit %s): %s" % (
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
        return (self.status_file(i) or {}).get("seconds")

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
