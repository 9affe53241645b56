"""Where a published result comes from: the revision that made it (no numpy, so every harness
script can import it)."""

import subprocess

from . import REPO


def git_revision():
    """HEAD's hash, with '-dirty' when tracked files changed; None without git."""
    try:
        rev = subprocess.run(["git", "-C", REPO, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", REPO, "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True).stdout.strip()
        return rev + ("-dirty" if dirty else "")
    except OSError:
        return None
