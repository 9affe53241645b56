"""What every backend of sbmpd_harness.backend shares: a Task (one command of a fan-out), the
errors and the interruption of a run, the environment a task runs with, and its log."""

import os
import shlex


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
