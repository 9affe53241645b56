"""LocalBackend (sbmpd_harness.backend): a fan-out's tasks as child processes of this one, --jobs at
a time, each in a process group of its own."""

import os
import signal
import subprocess
import time

from .tasks import Interrupted, apply_environment, open_log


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
