"""The one reader and writer of skeleton CSVs (docs/formats.md "3D skeletons") in the harness
and its tests: header `frame,Nose_x,...,RHeel_z` (BODY_25 in OpenPose order) and optional extra
columns; an empty cell is a missing value. The reader is blender_scripts/sbmpd_skeleton.py's,
which the Blender scripts (preview_playlist.py) use too."""

import numpy as np

from .atomic import write_text_atomic
# blender_scripts/ is on sys.path through the package.
from sbmpd_skeleton import HEADER, JOINT_COLUMNS, Skeleton, SkeletonError, read_skeleton  # noqa: E402,F401


def format_value(x):
    """A cell: empty for NaN, else the shortest text that reads back as the same double."""
    return "" if np.isnan(x) else repr(float(x))


def write_skeleton(path, joints, frame=None):
    """Writes F x 25 x 3 joints (NaN = missing) as a skeleton CSV (frame column `frame`, default
    0..F-1), through a temporary file renamed into place."""
    joints = np.asarray(joints, dtype=float).reshape(len(joints), -1)
    if joints.shape[1] != len(JOINT_COLUMNS):
        raise ValueError("%s: %d joint values per frame, expected %d" % (path, joints.shape[1], len(JOINT_COLUMNS)))
    frame = np.arange(len(joints)) if frame is None else frame
    lines = [",".join(HEADER)]
    for f, row in zip(frame, joints):
        lines.append(",".join([str(int(f))] + [format_value(v) for v in row]))
    write_text_atomic(path, "\n".join(lines) + "\n")


def concatenate(paths, out):
    """One skeleton CSV of the joints of every file in order, frames renumbered 0..n-1 (extra
    columns dropped, so triangulated and true-landmark CSVs concatenate alike). Returns n."""
    joints = np.concatenate([read_skeleton(p).joints for p in paths])
    write_skeleton(out, joints)
    return len(joints)
