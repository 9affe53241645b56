"""The one file hash: blender_scripts/sbmpd_hashing.py (the export records the same hashes)."""

from sbmpd_hashing import sha256_file  # (blender_scripts/ is on sys.path: __init__.py)

__all__ = ["sha256_file"]
