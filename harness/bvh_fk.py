"""Plain-Python BVH reader and forward kinematics (numpy only, no Blender).

Reads a BVH file of either skeleton family found in ../shared/mocap (skeleton A: Bruce Hahne's
3dsMax-friendly CMU conversion in mocap units; skeleton B: the DAZ-friendly conversion in cm) or
one written by harness/make_motions, and computes world joint positions for every frame.

Conventions (the BVH ones, stated once here):
- A joint's rotation channels, read left to right, compose as R = R_first * R_second * R_third,
  and R maps the joint's local frame to its parent's: a child's world position is
  p_child = p_joint + R_world(joint) * offset_child, with R_world(joint) = R_world(parent) * R.
- A channel `Xrotation a` is a right-handed rotation by a degrees about the local X axis.
- The root's position channels are added to the root's OFFSET.
- Positions are in the file's units; `units_to_metres(bvh)` gives the family's scale.

Usage as a script: `bvh_fk.py FILE.bvh` prints a short summary (family, frames, fps, hip and head
heights, lowest joint, root speed) in metres.
"""

import math
import re
import sys

import numpy as np

MOCAP_UNIT_M = 0.056444  # CMU "mocap unit": 1/0.45 inch in metres (skeleton A)
CM_M = 0.01              # skeleton B is in centimetres


class Joint:
    """One joint (or End Site, which has no channels) of a BVH hierarchy."""

    def __init__(self, name, parent, offset, channels, is_end=False):
        self.name = name
        self.parent = parent          # index into Bvh.joints, -1 for the root
        self.offset = np.array(offset, dtype=float)
        self.channels = list(channels)
        self.is_end = is_end
        self.channel_start = 0        # column of this joint's first channel in the motion rows


class Bvh:
    """A parsed BVH file: `joints` (file order, End Sites included, named '<parent>_End'),
    `motion` (frames x channels, float64), `frame_time` (s)."""

    def __init__(self, joints, motion, frame_time):
        self.joints = joints
        self.motion = motion
        self.frame_time = frame_time

    @property
    def frames(self):
        return self.motion.shape[0]

    @property
    def fps(self):
        return 1.0 / self.frame_time

    def joint_names(self, include_end_sites=False):
        return [j.name for j in self.joints if include_end_sites or not j.is_end]

    def index(self, name):
        for i, j in enumerate(self.joints):
            if j.name == name:
                return i
        raise KeyError(name)


def parse_bvh(path_or_text):
    """Parses a BVH file (path, or the text itself when it contains a newline).

    Accepts CRLF/LF/mixed line endings, tabs, exponent numbers, and `Frame Time:` followed by a
    tab. Raises ValueError with the line number on malformed input."""
    if "\n" in path_or_text:
        text = path_or_text
    else:
        with open(path_or_text, "r", newline="") as f:
            text = f.read()
    tokens = []
    for line_no, line in enumerate(text.replace("\r\n", "\n").replace("\r", "\n").split("\n"), 1):
        for tok in line.split():
            tokens.append((tok, line_no))
    pos = 0

    def take(expected=None):
        nonlocal pos
        if pos >= len(tokens):
            raise ValueError("unexpected end of file")
        tok, ln = tokens[pos]
        pos += 1
        if expected is not None and tok.upper() != expected.upper():
            raise ValueError("line %d: expected %r, got %r" % (ln, expected, tok))
        return tok, ln

    take("HIERARCHY")
    joints = []
    n_channels = 0
    stack = []  # indices of open joints

    tok, ln = take()
    if tok.upper() != "ROOT":
        raise ValueError("line %d: expected ROOT, got %r" % (ln, tok))
    name, _ = take()
    joints.append(Joint(name, -1, (0, 0, 0), []))
    stack.append(0)
    take("{")
    while stack:
        tok, ln = take()
        key = tok.upper()
        cur = stack[-1]
        if key == "OFFSET":
            joints[cur].offset = np.array([float(take()[0]) for _ in range(3)])
        elif key == "CHANNELS":
            count = int(take()[0])
            chans = [take()[0] for _ in range(count)]
            for c in chans:
                if c not in ("Xposition", "Yposition", "Zposition",
                             "Xrotation", "Yrotation", "Zrotation"):
                    raise ValueError("line %d: unknown channel %r" % (ln, c))
            joints[cur].channels = chans
            joints[cur].channel_start = n_channels
            n_channels += count
        elif key == "JOINT":
            name, _ = take()
            joints.append(Joint(name, cur, (0, 0, 0), []))
            stack.append(len(joints) - 1)
            take("{")
        elif key == "END":
            take("Site")
            joints.append(Joint(joints[cur].name + "_End", cur, (0, 0, 0), [], is_end=True))
            stack.append(len(joints) - 1)
            take("{")
        elif key == "}":
            stack.pop()
        else:
            raise ValueError("line %d: unexpected %r in HIERARCHY" % (ln, tok))
    take("MOTION")
    take("Frames:")
    frames = int(take()[0])
    tok, ln = take()
    if tok.upper() != "FRAME":
        raise ValueError("line %d: expected 'Frame Time:'" % ln)
    take("Time:")
    frame_time = float(take()[0])
    values = [t for t, _ in tokens[pos:]]
    if len(values) != frames * n_channels:
        raise ValueError("motion block has %d numbers, expected %d frames x %d channels"
                         % (len(values), frames, n_channels))
    motion = np.array(values, dtype=float).reshape(frames, n_channels) if frames else \
        np.zeros((0, n_channels))
    return Bvh(joints, motion, frame_time)


def axis_rotation(axis, degrees):
    """Rotation matrices (N x 3 x 3) about the X, Y or Z axis by `degrees` (array of N)."""
    a = np.radians(np.asarray(degrees, dtype=float))
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    if axis == "X":
        rows = [[one, zero, zero], [zero, c, -s], [zero, s, c]]
    elif axis == "Y":
        rows = [[c, zero, s], [zero, one, zero], [-s, zero, c]]
    else:
        rows = [[c, -s, zero], [s, c, zero], [zero, zero, one]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def local_rotations(bvh, joint_index, frames=None):
    """Local rotation matrices (F x 3 x 3) of one joint: R = R_first * R_second * R_third."""
    j = bvh.joints[joint_index]
    motion = bvh.motion if frames is None else bvh.motion[frames]
    rot = np.broadcast_to(np.eye(3), (motion.shape[0], 3, 3)).copy()
    for k, ch in enumerate(j.channels):
        if ch.endswith("rotation"):
            rot = rot @ axis_rotation(ch[0], motion[:, j.channel_start + k])
    return rot


def forward_kinematics(bvh, frames=None):
    """World positions (F x J x 3, file units) and rotations (F x J x 3 x 3) of every joint,
    End Sites included, in `bvh.joints` order. `frames`: optional index array or slice."""
    motion = bvh.motion if frames is None else bvh.motion[frames]
    n = motion.shape[0]
    nj = len(bvh.joints)
    pos = np.zeros((n, nj, 3))
    rot = np.zeros((n, nj, 3, 3))
    for i, j in enumerate(bvh.joints):
        local = local_rotations(bvh, i, frames) if j.channels else \
            np.broadcast_to(np.eye(3), (n, 3, 3))
        if j.parent < 0:
            p = np.broadcast_to(j.offset, (n, 3)).copy()
            for k, ch in enumerate(j.channels):
                if ch.endswith("position"):
                    p[:, "XYZ".index(ch[0])] += motion[:, j.channel_start + k]
            pos[:, i] = p
            rot[:, i] = local
        else:
            pr = rot[:, j.parent]
            pos[:, i] = pos[:, j.parent] + pr @ j.offset
            rot[:, i] = pr @ local
    return pos, rot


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
    head = bvh.index("Head") if fam == "A" else bvh.index("head")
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
