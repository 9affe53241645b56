"""Where a published result comes from: the revision that made it (no numpy, so every harness
script can import it)."""

import os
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


def repo_relative_command(words):
    """A command line as results record it: every absolute path (a word, or the value of a
    --option=PATH word) relative to the repository, so that no path of this machine is published."""
    def rel(word):
        if os.path.isabs(word):
            return os.path.relpath(word, REPO)
        if word.startswith("--") and "=" in word:
            opt, value = word.split("=", 1)
            if os.path.isabs(value):
                return opt + "=" + os.path.relpath(value, REPO)
        return word
    return " ".join(rel(w) for w in words)
