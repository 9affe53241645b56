"""BODY_25 joint names and the one skeleton CSV reader (docs/formats.md "3D skeletons") of the
Blender scripts, the harness and its tests (plain Python + numpy, no bpy).

The joint names are read from the data file the C++ library compiles in,
core/keypoints/models/keypoint_models.json (model "body25": sbmpd's internal BODY_25 order), so
no Python file holds a list of its own. A skeleton CSV has the header `frame,Nose_x,...,RHeel_z`
(BODY_25 in that order) and optional extra columns; an empty cell is a missing value.
"""

import json
import os

import numpy as np

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KEYPOINT_MODELS_FILE = os.path.join(REPO, "core", "keypoints", "models", "keypoint_models.json")


def body25_names(path=KEYPOINT_MODELS_FILE):
    """The 25 BODY_25 joint names in sbmpd's order: the keypoints of the model "body25" in
    keypoint_models.json."""
    with open(path) as f:
        names = json.load(f)["models"]["body25"]["keypoints"]
    if len(names) != 25 or len(set(names)) != 25:
        raise ValueError("%s: model body25 must list 25 distinct keypoints" % path)
    return list(names)


BODY25_NAMES = body25_names()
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
