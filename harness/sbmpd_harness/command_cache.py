"""The command cache of sbmpd_harness.backend.run_commands: a finished command's record, keyed by
its arguments and the files they name, so that a rerun skips what is done."""

import hashlib
import json
import os

from .atomic import write_text_atomic
from .hashing import sha256_file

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
