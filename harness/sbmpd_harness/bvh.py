"""BVH clips for the harness and its tests (numpy only, no Blender).

Parsing and forward kinematics are blender_scripts/sbmpd_bvh.py's, and the skeleton families
(detection rule, metres per unit, dropped leading frames) are rigs/family_*.json read by
blender_scripts/sbmpd_retarget.py: the code and data the Blender export uses, so the harness checks
what the export reads. Conventions (stated once, in sbmpd_bvh.py): a joint's rotation channels,
read left to right, compose as R = R_first * R_second * R_third; a child's world position is
p_joint + R_world(joint) * offset_child; End Sites are joints named '<parent>_end'; positions are
in the file's units and axes (`units_to_metres(bvh)` gives the family's scale).
"""

from .units import RIGS

import sbmpd_bvh  # noqa: E402  (blender_scripts/)
import sbmpd_retarget  # noqa: E402

Bvh = sbmpd_bvh.Bvh
Joint = sbmpd_bvh.Joint
BvhError = sbmpd_bvh.BvhError  # a ValueError
axis_rotation = sbmpd_bvh.axis_rotations
forward_kinematics = sbmpd_bvh.forward_kinematics
FAMILIES = sbmpd_retarget.load_families(RIGS)
FAMILY_A = "cmu_hahne_3dsmax"  # Hahne's 3dsMax-friendly CMU conversion, mocap units (make_motions too)
FAMILY_B = "cmu_daz"           # the DAZ-friendly CMU conversion, centimetres


def parse_bvh(path_or_text):
    """Parses a BVH file (a path, or the text itself when it contains a newline).
    Raises BvhError (a ValueError) naming the line on malformed input."""
    if "\n" in path_or_text:
        return sbmpd_bvh.parse_bvh(path_or_text)
    return sbmpd_bvh.read_bvh(path_or_text)


def family(bvh):
    """The skeleton family (a rigs/family_*.json dict) the export would detect, or None."""
    try:
        return sbmpd_retarget.detect_family(bvh, FAMILIES)
    except sbmpd_retarget.RetargetError:
        return None


def family_name(bvh):
    """The family's name (FAMILY_A, FAMILY_B, ...) or None."""
    fam = family(bvh)
    return fam["name"] if fam else None


def units_to_metres(bvh):
    """Metres per file unit of the clip's family; ValueError for an unknown family."""
    fam = family(bvh)
    if fam is None:
        raise ValueError("unknown BVH skeleton family (root %r, %d joints)"
                         % (bvh.joints[0].name, len(bvh.joint_names())))
    return fam["units_m"]


def positions_m(bvh, frames=None):
    """World joint positions in metres (F x J x 3), Y up as in the file."""
    pos, _ = forward_kinematics(bvh, frames)
    return pos * units_to_metres(bvh)
