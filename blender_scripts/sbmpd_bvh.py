"""Plain-Python BVH reader and forward kinematics (no Blender needed).

Reads the HIERARCHY (joint names, OFFSETs, per-joint CHANNELS order) and the MOTION block of a
BVH file, and computes world joint positions and rotations for every frame with numpy.

Conventions: BVH local rotation for channels listed as `Zrotation Xrotation Yrotation` is
R = Rz(z) @ Rx(x) @ Ry(y) (the product in the listed order, angles in degrees); a child's
position is parent_position + parent_world_rotation @ child_offset. End Sites become joints
named `<parent>_end` with no channels. Coordinates stay in the file's axes and units; convert
with `to_z_up_metres`.
"""

import re

import numpy as np


class BvhError(ValueError):
    """A malformed BVH file; the message names the file and the line."""


class Joint:
    __slots__ = ("name", "parent", "offset", "channels", "channel_index", "is_end")

    def __init__(self, name, parent, offset, channels, channel_index, is_end):
        self.name = name
        self.parent = parent            # index of the parent joint, -1 for the root
        self.offset = offset            # np.array(3), file units
        self.channels = channels        # e.g. ["Zrotation", "Xrotation", "Yrotation"]
        self.channel_index = channel_index  # first column of this joint's channels in a motion row
        self.is_end = is_end


class Bvh:
    """A parsed BVH file: joints in file order, motion as an (frames x channels) array."""

    def __init__(self, path, joints, motion, frame_time):
        self.path = path
        self.joints = joints
        self.motion = motion
        self.frame_time = frame_time
        self.index = {j.name: i for i, j in enumerate(joints)}

    @property
    def frames(self):
        return self.motion.shape[0]

    @property
    def fps(self):
        return 1.0 / self.frame_time

    @property
    def root(self):
        return self.joints[0].name

    def joint_names(self, include_end_sites=False):
        return [j.name for j in self.joints if include_end_sites or not j.is_end]


_VALID_CHANNELS = {"Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"}


def read_bvh(path):
    """Parses the BVH file at `path`. Raises BvhError("<path>: line N: <problem>")."""
    try:
        with open(path, "rb") as f:
            raw = f.read()
    except OSError as e:
        raise BvhError(f"{path}: cannot read: {e.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise BvhError(f"{path}: not a text file (BVH expected)") from None
    return parse_bvh(text, str(path))


def parse_bvh(text, path="<bvh>"):
    """Parses BVH text; `path` is used in error messages."""
    lines = text.replace("\r\n", "\n").replace("\r", "\n").split("\n")

    def fail(line_no, msg):
        raise BvhError(f"{path}: line {line_no}: {msg}")

    # Tokenise the hierarchy with line numbers.
    tokens = []
    motion_line = None
    for n, line in enumerate(lines, start=1):
        stripped = line.strip()
        if stripped.upper() == "MOTION":
            motion_line = n
            break
        for tok in stripped.replace("{", " { ").replace("}", " } ").split():
            tokens.append((tok, n))
    if not tokens or tokens[0][0] != "HIERARCHY":
        fail(tokens[0][1] if tokens else 1, "expected 'HIERARCHY' (not a BVH file)")
    if motion_line is None:
        fail(len(lines), "no MOTION block (truncated file?)")

    joints = []
    pos = 1
    n_channels = 0

    def take(expected=None):
        nonlocal pos
        if pos >= len(tokens):
            fail(tokens[-1][1], "unexpected end of HIERARCHY")
        tok, ln = tokens[pos]
        if expected is not None and tok != expected:
            fail(ln, f"expected '{expected}', found '{tok}'")
        pos += 1
        return tok, ln

    def number(tok, ln):
        try:
            v = float(tok)
        except ValueError:
            fail(ln, f"expected a number, found '{tok}'")
        if not np.isfinite(v):
            fail(ln, f"not a finite number: '{tok}'")
        return v

    def parse_joint(parent, is_end):
        nonlocal n_channels
        if is_end:
            take("Site")
            name = joints[parent].name + "_end"
        else:
            name, ln = take()
            if name in ("{", "}"):
                fail(ln, "joint without a name")
        take("{")
        tok, ln = take("OFFSET")
        offset = np.array([number(*take()) for _ in range(3)], dtype=float)
        channels = []
        if not is_end:
            tok, ln = take("CHANNELS")
            cnt_tok, cnt_ln = take()
            try:
                cnt = int(cnt_tok)
            except ValueError:
                fail(cnt_ln, f"expected a channel count, found '{cnt_tok}'")
            for _ in range(cnt):
                ch, chl = take()
                if ch not in _VALID_CHANNELS:
                    fail(chl, f"unknown channel '{ch}'")
                channels.append(ch)
            if any(j.name == name for j in joints):
                fail(ln, f"duplicate joint name '{name}'")
        index = len(joints)
        joints.append(Joint(name, parent, offset, channels, n_channels, is_end))
        n_channels += len(channels)
        while True:
            tok, ln = take()
            if tok == "}":
                return
            if is_end:
                fail(ln, f"unexpected '{tok}' inside End Site")
            if tok == "JOINT":
                parse_joint(index, False)
            elif tok == "End":
                parse_joint(index, True)
            else:
                fail(ln, f"unexpected '{tok}' (expected JOINT, End Site or '}}')")

    take("ROOT")
    parse_joint(-1, False)
    if pos != len(tokens):
        fail(tokens[pos][1], f"unexpected '{tokens[pos][0]}' after the root joint")
    if n_channels == 0:
        fail(motion_line, "no channels in the hierarchy")

    # MOTION header.
    def header(line_no, key):
        if line_no > len(lines):
            fail(len(lines), f"missing '{key}' line (truncated file?)")
        m = re.match(r"^\s*" + key + r"\s*:?\s*(\S+)\s*$", lines[line_no - 1])
        if not m:
            fail(line_no, f"expected '{key}: <number>'")
        return m.group(1)

    frames_tok = header(motion_line + 1, "Frames")
    try:
        frames = int(frames_tok)
    except ValueError:
        fail(motion_line + 1, f"Frames is not an integer: '{frames_tok}'")
    if frames <= 0:
        fail(motion_line + 1, "Frames must be positive")
    ft_tok = header(motion_line + 2, "Frame Time")
    frame_time = number(ft_tok, motion_line + 2)
    if frame_time <= 0:
        fail(motion_line + 2, "Frame Time must be positive")

    rows = []
    first = motion_line + 2  # index into `lines` of the first motion row
    for i in range(first, len(lines)):
        s = lines[i].split()
        if not s:
            continue
        if len(s) != n_channels:
            fail(i + 1, f"motion row has {len(s)} values, the hierarchy has {n_channels} channels")
        rows.append((i + 1, s))
    if len(rows) < frames:
        fail(len(lines), f"{len(rows)} motion rows, but Frames says {frames} (truncated file?)")
    if len(rows) > frames:
        fail(rows[frames][0], f"more motion rows than Frames = {frames}")
    try:
        motion = np.array([r for _, r in rows], dtype=float)
    except ValueError:
        for ln, r in rows:
            for tok in r:
                number(tok, ln)
        raise
    if not np.all(np.isfinite(motion)):
        bad = int(np.argwhere(~np.isfinite(motion))[0][0])
        fail(rows[bad][0], "non-finite number in motion row")
    return Bvh(path, joints, motion, frame_time)


def axis_rotations(axis, degrees):
    """(F,3,3) rotation matrices about one axis ('X','Y','Z') for an array of angles."""
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    o, z = np.ones_like(a), np.zeros_like(a)
    if axis == "X":
        m = [[o, z, z], [z, c, -s], [z, s, c]]
    elif axis == "Y":
        m = [[c, z, s], [z, o, z], [-s, z, c]]
    else:
        m = [[c, -s, z], [s, c, z], [z, z, o]]
    return np.moveaxis(np.array(m), [0, 1], [-2, -1])


def forward_kinematics(bvh, frames=None):
    """World positions (F,J,3) and rotations (F,J,3,3) of every joint (End Sites included) in the
    file's axes and units. `frames` selects motion rows (default: all)."""
    motion = bvh.motion if frames is None else bvh.motion[np.asarray(frames)]
    F, J = motion.shape[0], len(bvh.joints)
    pos = np.zeros((F, J, 3))
    rot = np.zeros((F, J, 3, 3))
    eye = np.broadcast_to(np.eye(3), (F, 3, 3))
    for j, joint in enumerate(bvh.joints):
        local = eye
        translation = np.zeros((F, 3))
        for k, ch in enumerate(joint.channels):
            col = motion[:, joint.channel_index + k]
            if ch.endswith("rotation"):
                local = local @ axis_rotations(ch[0], col)
            else:
                translation[:, "XYZ".index(ch[0])] = col
        if joint.parent < 0:
            pos[:, j] = joint.offset + translation
            rot[:, j] = local
        else:
            p = joint.parent
            pos[:, j] = pos[:, p] + np.einsum("fij,j->fi", rot[:, p], joint.offset) + translation
            rot[:, j] = rot[:, p] @ local
    return pos, rot


def y_up_to_z_up(up_axis="Y"):
    """3x3 matrix C taking file axes to world axes (Z up, right-handed): for a Y-up file,
    (x, y, z) -> (x, -z, y), so a figure facing +Z in the file faces -Y in the world."""
    if up_axis == "Y":
        return np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    if up_axis == "Z":
        return np.eye(3)
    raise ValueError(f"unsupported up axis '{up_axis}'")


def to_z_up_metres(pos, rot, units_m, up_axis="Y"):
    """Converts FK output to world metres, Z up: p' = units_m * C p, R' = C R C^T."""
    C = y_up_to_z_up(up_axis)
    return units_m * np.einsum("ij,fkj->fki", C, pos), np.einsum("ij,fkjl,ml->fkim", C, rot, C)
