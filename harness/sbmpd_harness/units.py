"""Units and frame counts shared by the harness, each defined once.

The metres per BVH unit of each skeleton family are the family files' `units_m`
(rigs/family_*.json, the files the Blender export reads); the exported frame count is the
resampling rule of blender_scripts/sbmpd_retarget.resample_indices, from the BVH header alone
(tests/motions/test_units.py checks the two agree). Standard library only, so make_motions and
export_batch run under any Python 3.11.
"""

import json
import math
import os

from . import REPO, config

RIGS = os.path.join(REPO, "rigs")
EXPORT_FPS = config.load()["export"]["fps"]  # frame rate of every export (cameras, skeletons, TGT)


def family_file_units(stem):
    """`units_m` of rigs/family_<stem>.json."""
    with open(os.path.join(RIGS, "family_%s.json" % stem)) as f:
        return float(json.load(f)["units_m"])


MOCAP_UNIT_M = family_file_units("cmu_hahne")  # skeleton A: CMU "mocap unit", 0.056444 m
CM_M = family_file_units("cmu_daz")            # skeleton B: centimetres


def exported_frames(frames, frame_time, drop_leading=0, fps=EXPORT_FPS):
    """Frames an export at `fps` has for a BVH of `frames` rows `frame_time` s apart whose first
    `drop_leading` rows are dropped: every k-th row when the BVH rate is k * fps, else rows at
    fractional positions 1/(fps * frame_time) apart (sbmpd_retarget.resample_indices)."""
    if frames <= drop_leading:
        return 0
    k = (1.0 / frame_time) / fps
    if abs(k - round(k)) <= 1e-3 and round(k) >= 1:
        return len(range(drop_leading, frames, int(round(k))))
    step = fps ** -1 / frame_time
    return int(math.floor((frames - 1 - drop_leading) / step + 1e-9)) + 1
