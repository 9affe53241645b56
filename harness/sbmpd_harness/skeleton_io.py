"""The one reader and writer of skeleton CSVs (docs/formats.md "3D skeletons") in the harness
and its tests: header `frame,Nose_x,...,RHeel_z` (BODY_25 in OpenPose order) and optional extra
columns; an empty cell is a missing value."""

import numpy as np

from .atomic import write_text_atomic
from sbmpd_skeleton import BODY25_NAMES  # noqa: E402  (blender_scripts/, via the package)

JOINT_COLUMNS = ["%s_%s" % (name, axis) for name in BODY25_NAMES for axis in "xyz"]
HEADER = ["frame"] + JOINT_COLUMNS


class SkeletonError(ValueError):
    """A file that is not a skeleton CSV; the message names the file (and the line)."""


class Skeleton:
    """A skeleton CSV: `frame` (F ints), `joints` (F x 25 x 3 metres, NaN where missing),
    `columns` (every header name) and `table` (F x len(columns) floats, NaN for empty cells)."""

    def __init__(self, path, columns, table):
        self.path = path
        self.columns = columns
        self.table = table
        self.frame = table[:, 0].astype(int)
        self.joints = table[:, 1:1 + len(JOINT_COLUMNS)].reshape(-1, len(BODY25_NAMES), 3)

    def column(self, name):
        """The values of the extra column `name` (e.g. 'Nose_views'), NaN where empty."""
        return self.table[:, self.columns.index(name)]


def read_skeleton(path):
    """Parses the skeleton CSV at `path`; SkeletonError on a wrong header or a bad row."""
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise SkeletonError("%s: cannot read: %s" % (path, e.strerror)) from None
    if not lines:
        raise SkeletonError("%s: empty file (skeleton CSV expected)" % path)
    columns = lines[0].split(",")
    if columns[:len(HEADER)] != HEADER:
        raise SkeletonError("%s: not a skeleton CSV (header must start frame,Nose_x,...,RHeel_z)" % path)
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        cells = line.split(",")
        if len(cells) != len(columns):
            raise SkeletonError("%s: line %d: %d cells, the header has %d" % (path, n, len(cells), len(columns)))
        try:
            rows.append([float(c) if c.strip() else np.nan for c in cells])
        except ValueError:
            raise SkeletonError("%s: line %d: not a number" % (path, n)) from None
    table = np.array(rows, dtype=float).reshape(-1, len(columns))
    if np.isnan(table[:, 0]).any():
        raise SkeletonError("%s: empty frame cell" % path)
    return Skeleton(path, columns, table)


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
