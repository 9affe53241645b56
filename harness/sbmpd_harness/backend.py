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

The code is split by concern: tasks.py (Task, the errors, environments, logs), local_backend.py,
slurm_backend.py (the Slurm commands, SlurmBackend, and the task and merge entry points),
command_cache.py and progress.py; this module runs a fan-out over them (run_commands), holds the
--backend flags, and re-exports their names (backend.Task, backend.SlurmBackend, ...).
"""

import os
import shutil
import signal
import sys

from .command_cache import CommandCache, file_hash, input_fingerprint  # noqa: F401
from .local_backend import LocalBackend
from .progress import Progress
from .slurm_backend import (TERMINAL, Slurm, SlurmBackend, exit_code, index_ranges, merge_main,  # noqa: F401
                            parse_records, task_main)
from .tasks import (BackendError, Interrupted, InterruptedRun, Task, apply_environment,  # noqa: F401
                    environment_overrides, last_error_line, open_log)


# ------------------------------------------------------------------- command fan-out with a cache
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
