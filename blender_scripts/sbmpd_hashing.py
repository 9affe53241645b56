"""The one file hash of the export and the harness (plain Python, no bpy): hex sha256 of a file."""

import hashlib


def sha256_file(path):
    """Hex sha256 of the file at `path`, read in 1 MiB chunks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
