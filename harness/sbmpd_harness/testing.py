"""Helpers of the Python tests under tests/ (registered with CTest, harness/ on PYTHONPATH)."""

import os
import shutil
import sys
import tempfile
import unittest


def run_folder(base):
    """A new empty folder of its own under `base` (created if missing): several ctest runs may
    share one build tree."""
    os.makedirs(base, exist_ok=True)
    return tempfile.mkdtemp(prefix="run-", dir=base)


def unittest_main(work):
    """Runs the calling script's unittest cases (verbose); removes `work` when all pass (kept for
    a look when one failed). Returns the exit status."""
    result = unittest.main(argv=[sys.argv[0]], verbosity=2, exit=False).result
    if result.wasSuccessful():
        shutil.rmtree(work, ignore_errors=True)
    return 0 if result.wasSuccessful() else 1


def check(cond, msg):
    """A script test's assertion: prints ok or FAIL with `msg`, and exits 1 on FAIL."""
    if not cond:
        print("FAIL: " + msg, flush=True)
        sys.exit(1)
    print("ok: " + msg, flush=True)


class Checks:
    """A script test's assertions that go on after a failure: `check = Checks()`, then
    `check(cond, msg)` prints ok or FAIL with `msg` (and records the FAIL in `failures`);
    `check.done()` prints how many failed and returns the exit status (1 when any did)."""

    def __init__(self):
        self.failures = []

    def __call__(self, cond, msg):
        print(("ok: " if cond else "FAIL: ") + msg, flush=True)
        if not cond:
            self.failures.append(msg)
        return bool(cond)

    def done(self, kept=None):
        """Prints the failure count (and `kept`, the folder left for a look, when any failed);
        returns the exit status."""
        print("%d failure(s)%s" % (len(self.failures), " (outputs kept in %s)" % kept if kept and self.failures else ""))
        return 1 if self.failures else 0
