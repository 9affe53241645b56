"""Camera subsets of an exported clip: the calibration and keypoint folder of the n cameras the
export's --cameras rule (blender_scripts/sbmpd_rig.select_cameras) keeps, so that fewer views of
the same detections can be triangulated without a new export."""

import json
import os
import tomllib

from . import REPO

import sbmpd_rig  # noqa: E402  (blender_scripts/, plain Python + numpy)


def toml_value(v):
    """One TOML value of a calibration file: floats as repr() (they read back as the same double),
    strings JSON-quoted, arrays nested."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[ " + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError("calibration value of type %s" % type(v).__name__)


def calibration_subset_text(calib_path, keep):
    """The calibration TOML at `calib_path` with only the camera tables named in `keep` (and any
    [metadata]), same values, in file order."""
    with open(calib_path, "rb") as f:
        tables = tomllib.load(f)
    lines = []
    for name, table in tables.items():
        if name != "metadata" and name not in keep:
            continue
        lines.append("[%s]" % name)
        lines += ["%s = %s" % (k, toml_value(v)) for k, v in table.items()]
        lines.append("")
    return "\n".join(lines) + "\n"


def camera_subset(n, calib_path, keypoints_dir, work, rig_file):
    """Writes work/calibration.toml (the n cameras of `rig_file`'s --cameras rule) and
    work/keypoints/ (links to those cameras' keypoint folders); returns (calibration, keypoints,
    camera names)."""
    rig, cams = sbmpd_rig.load_rig(os.path.join(REPO, rig_file))
    keep = [c.name for c in sbmpd_rig.select_cameras(rig, cams, n)]
    os.makedirs(os.path.join(work, "keypoints"), exist_ok=True)
    calib = os.path.join(work, "calibration.toml")
    with open(calib, "w") as f:
        f.write(calibration_subset_text(calib_path, keep))
    for cam in keep:
        link = os.path.join(work, "keypoints", cam)
        target = os.path.abspath(os.path.join(keypoints_dir, cam))
        if os.path.lexists(link) and os.readlink(link) != target:
            os.remove(link)  # a link from an earlier run whose export folder has moved
        if not os.path.lexists(link):
            os.symlink(target, link)
    return calib, os.path.join(work, "keypoints"), keep
