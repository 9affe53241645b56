"""BVH forward kinematics for the harness and its tests (numpy only, no Blender).

Parsing and forward kinematics are blender_scripts/sbmpd_bvh.py's (the same code the Blender
export uses, so the harness checks what the export reads); this module adds the skeleton-family
rules, unit scales and a summary. Conventions (stated once, in sbmpd_bvh.py): a joint's rotation
channels, read left to right, compose as R = R_first * R_second * R_third; a child's world position
is p_joint + R_world(joint) * offset_child; End Sites are joints named '<parent>_end'; positions
are in the file's units and axes (`units_to_metres(bvh)` gives the family's scale).

Usage as a script: `bvh_fk.py FILE.bvh` prints a short summary (family, frames, fps, hip and head
heights, lowest joint, root speed) in metres.
"""

import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "blender_scripts"))
import sbmpd_bvh  # noqa: E402

MOCAP_UNIT_M = 0.056444  # CMU "mocap unit": 1/0.45 inch in metres (skeleton A)
CM_M = 0.01              # skeleton B is in centimetres

Bvh = sbmpd_bvh.Bvh
Joint = sbmpd_bvh.Joint
BvhError = sbmpd_bvh.BvhError  # a ValueError
axis_rotation = sbmpd_bvh.axis_rotations
forward_kinematics = sbmpd_bvh.forward_kinematics


def parse_bvh(path_or_text):
    """Parses a BVH file (a path, or the text itself when it contains a newline).
    Raises BvhError (a ValueError) naming the line on malformed input."""
    if "\n" in path_or_text:
        return sbmpd_bvh.parse_bvh(path_or_text)
    return sbmpd_bvh.read_bvh(path_or_text)


def family(bvh):
    """'A' (31-joint CMU 3dsMax-friendly, mocap units; also harness/make_motions output),
    'B' (43-joint DAZ-friendly, cm) or None."""
    names = bvh.joint_names()
    if names and names[0] == "Hips" and len(names) == 31 and "LHipJoint" in names:
        return "A"
    if names and names[0] == "hip" and len(names) == 43 and "rButtock" in names:
        return "B"
    return None


def units_to_metres(bvh):
    """Metres per file unit for the known families; raises ValueError otherwise."""
    fam = family(bvh)
    if fam == "A":
        return MOCAP_UNIT_M
    if fam == "B":
        return CM_M
    raise ValueError("unknown BVH skeleton family (root %r, %d joints)"
                     % (bvh.joints[0].name, len(bvh.joint_names())))


def positions_m(bvh, frames=None):
    """World joint positions in metres (F x J x 3), Y up as in the file."""
    pos, _ = forward_kinematics(bvh, frames)
    return pos * units_to_metres(bvh)


def summary(path):
    bvh = parse_bvh(path)
    fam = family(bvh)
    scale = units_to_metres(bvh)
    pos = positions_m(bvh)
    root = pos[:, 0]
    head = bvh.index["Head" if fam == "A" else "head"]
    speed = np.linalg.norm(np.diff(root[:, [0, 2]], axis=0), axis=1) / bvh.frame_time
    lines = [
        "%s: family %s, %d joints, %d frames at %.3f fps (%.2f s), %.6f m/unit"
        % (path, fam, len(bvh.joint_names()), bvh.frames, bvh.fps, bvh.frames * bvh.frame_time, scale),
        "  root height %.3f..%.3f m, head joint %.3f m (median)"
        % (root[:, 1].min(), root[:, 1].max(), float(np.median(pos[:, head, 1]))),
        "  lowest joint %.3f..%.3f m per frame (min..max over frames)"
        % (pos[:, :, 1].min(axis=1).min(), pos[:, :, 1].min(axis=1).max()),
        "  root horizontal speed median %.2f m/s, max %.2f m/s (1-frame differences)"
        % (float(np.median(speed)) if len(speed) else 0.0, float(speed.max()) if len(speed) else 0.0),
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    for p in sys.argv[1:]:
        print(summary(p))
