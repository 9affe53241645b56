"""The progress line of a fan-out (sbmpd_harness.backend.run_commands)."""

import sys
import time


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
