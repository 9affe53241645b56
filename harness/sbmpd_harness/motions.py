"""Generates the project's built-in BVH clips, procedurally and deterministically.

A fresh clone has no ../shared/mocap, so the main job and the tests use these clips instead:

  builtin_start_walk_stop.bvh  stand ~1 s, accelerate into a walk, walk, decelerate, stand
  builtin_walk.bvh             a steady straight walk of ~3 gait cycles (4 m), walking from frame 0
  builtin_jump.bvh             stand, crouch, forward jump, land, absorb, stand
  builtin_idle.bvh             standing with weight shifts, breathing and head turns
  builtin_turn_walk.bvh        stand, walk, turn 60 deg to the left while walking, walk, stop

Usage: harness/make_motions --out DIR [--seconds S] [--only NAME ...]   (this module's main)

The files are in "skeleton A" (Bruce Hahne's 3dsMax-friendly CMU conversion, the family of
../shared/mocap/131_01.bvh): the same 31 joint names, hierarchy order, End Sites and per-joint
CHANNELS orders, CMU mocap units (1 unit = 0.056444 m), Y up, 120 fps, arms hanging down at rest.
Each clip's root path is centred on the origin. The bone offsets are our own (an adult of 1.75 m, legs vertical at rest); no data is copied from
any mocap file. The character faces +Z at heading 0, its left is +X.

How the motion is made: a planner gives the pelvis path and a list of footholds (walks) or
keyframed pelvis heights (jump, idle); planted feet stay fixed (heel strike pivots about the
heel, push-off about the toe joint); legs are solved by two-bone IK; the pelvis height is
limited by leg reach; arms swing against the legs. World-space joint frames are then turned into
local Euler angles in each joint's channel order. Only Python floats and the math module are used
(no numpy), so the output is byte-identical on every run.
"""

import argparse
import math
import os
import sys

from .atomic import write_text_atomic
from .units import MOCAP_UNIT_M as UNIT_M  # metres per CMU mocap unit (skeleton A)

FPS = 120
FRAME_TIME_TEXT = ".0083333"
G = 9.81

# ---------------------------------------------------------------------------------------------
# Skeleton (metres; converted to mocap units when written). Name, parent, offset, channels.
# Legs, spine, neck, head and collars: Zrotation Yrotation Xrotation; the arm joints from the
# shoulders down: Zrotation Xrotation Yrotation (as in skeleton A).
ZYX = ("Zrotation", "Yrotation", "Xrotation")
ZXY = ("Zrotation", "Xrotation", "Yrotation")
ROOT_CHANNELS = ("Xposition", "Yposition", "Zposition") + ZYX

THIGH, SHANK = 0.43, 0.41
HIP_OFFSET = (0.09, -0.06, 0.02)
ANKLE_TO_TOE = (0.0, -0.05, 0.13)     # foot: ankle joint -> toe (ball) joint, rest pose
TOE_TO_TIP = (0.0, -0.005, 0.06)
ANKLE_TO_HEEL = (0.0, -0.065, -0.05)  # a point under the heel (not a joint; heel-strike pivot)
ANKLE_HEIGHT = 0.075                  # ankle joint above the floor, foot flat

SKELETON = [
    # name, parent, offset (m), channels, end site offset (m) or None
    ("Hips", None, (0.0, 0.0, 0.0), ROOT_CHANNELS, None),
    ("LHipJoint", "Hips", (0.0, 0.0, 0.0), ZYX, None),
    ("LeftHip", "LHipJoint", HIP_OFFSET, ZYX, None),
    ("LeftKnee", "LeftHip", (0.0, -THIGH, 0.0), ZYX, None),
    ("LeftAnkle", "LeftKnee", (0.0, -SHANK, 0.0), ZYX, None),
    ("LeftToe", "LeftAnkle", ANKLE_TO_TOE, ZYX, TOE_TO_TIP),
    ("RHipJoint", "Hips", (0.0, 0.0, 0.0), ZYX, None),
    ("RightHip", "RHipJoint", (-HIP_OFFSET[0], HIP_OFFSET[1], HIP_OFFSET[2]), ZYX, None),
    ("RightKnee", "RightHip", (0.0, -THIGH, 0.0), ZYX, None),
    ("RightAnkle", "RightKnee", (0.0, -SHANK, 0.0), ZYX, None),
    ("RightToe", "RightAnkle", ANKLE_TO_TOE, ZYX, TOE_TO_TIP),
    ("lowerback", "Hips", (0.0, 0.0, 0.0), ZYX, None),
    ("Chest", "lowerback", (0.0, 0.15, -0.01), ZYX, None),
    ("Chest2", "Chest", (0.0, 0.15, 0.0), ZYX, None),
    ("lowerneck", "Chest2", (0.0, 0.0, 0.0), ZYX, None),
    ("Neck", "lowerneck", (0.0, 0.19, 0.0), ZYX, None),
    ("Head", "Neck", (0.0, 0.10, 0.01), ZYX, (0.0, 0.19, 0.0)),
    ("LeftCollar", "Chest2", (0.0, 0.0, 0.0), ZYX, None),
    ("LeftShoulder", "LeftCollar", (0.17, 0.15, -0.01), ZXY, None),
    ("LeftElbow", "LeftShoulder", (0.0, -0.29, 0.0), ZXY, None),
    ("LeftWrist", "LeftElbow", (0.0, -0.25, 0.0), ZXY, None),
    ("lhand", "LeftWrist", (0.0, 0.0, 0.0), ZXY, None),
    ("LFingers", "lhand", (0.0, -0.08, 0.0), ZXY, (0.0, -0.09, 0.0)),
    ("LThumb", "LeftWrist", (0.0, 0.0, 0.0), ZXY, (0.0, -0.05, 0.05)),
    ("RightCollar", "Chest2", (0.0, 0.0, 0.0), ZYX, None),
    ("RightShoulder", "RightCollar", (-0.17, 0.15, -0.01), ZXY, None),
    ("RightElbow", "RightShoulder", (0.0, -0.29, 0.0), ZXY, None),
    ("RightWrist", "RightElbow", (0.0, -0.25, 0.0), ZXY, None),
    ("rhand", "RightWrist", (0.0, 0.0, 0.0), ZXY, None),
    ("RFingers", "rhand", (0.0, -0.08, 0.0), ZXY, (0.0, -0.09, 0.0)),
    ("RThumb", "RightWrist", (0.0, 0.0, 0.0), ZXY, (0.0, -0.05, 0.05)),
]
JOINT_INDEX = {s[0]: i for i, s in enumerate(SKELETON)}
OFFSET = {s[0]: s[2] for s in SKELETON}

# Standing: root height with the knees bent ~6 degrees.
STAND_KNEE_FLEX = math.radians(6.0)


# ---------------------------------------------------------------------------------------------
# Small vector / matrix helpers on tuples (row-major 3x3 as a tuple of 3 row tuples).

def add(a, b):
    """a + b."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    """a - b."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a, s):
    """a * s."""
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    """a . b."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    """a x b."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(a):
    """|a|."""
    return math.sqrt(dot(a, a))


def normalise(a):
    """a / |a|."""
    n = norm(a)
    return (a[0] / n, a[1] / n, a[2] / n)


def lerp(a, b, u):
    """a + (b - a) u."""
    return (a[0] + (b[0] - a[0]) * u, a[1] + (b[1] - a[1]) * u, a[2] + (b[2] - a[2]) * u)


def mat_mul(a, b):
    """The 3x3 product a b."""
    return tuple(tuple(a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j]
                       for j in range(3)) for i in range(3))


def mat_vec(m, v):
    """The 3x3 matrix m times v."""
    return (m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2])


def transpose(m):
    """m transposed."""
    return tuple(tuple(m[j][i] for j in range(3)) for i in range(3))


def from_columns(c0, c1, c2):
    """The 3x3 matrix with these columns."""
    return tuple((c0[i], c1[i], c2[i]) for i in range(3))


IDENTITY = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def rot_x(a):
    """Rotation by a radians about +X."""
    c, s = math.cos(a), math.sin(a)
    return ((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c))


def rot_y(a):
    """Rotation by a radians about +Y."""
    c, s = math.cos(a), math.sin(a)
    return ((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c))


def rot_z(a):
    """Rotation by a radians about +Z."""
    c, s = math.cos(a), math.sin(a)
    return ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))


def heading_vec(psi):
    """Forward direction on the floor for heading psi (0 = +Z, positive turns toward +X)."""
    return (math.sin(psi), 0.0, math.cos(psi))


def left_vec(psi):
    """The character's left on the floor for heading psi (+X at heading 0)."""
    return (math.cos(psi), 0.0, -math.sin(psi))


def smoothstep(u):
    """C2 ramp 0 -> 1 on [0, 1] (quintic)."""
    u = min(1.0, max(0.0, u))
    return u * u * u * (u * (u * 6.0 - 15.0) + 10.0)


def ramp(t, t0, t1):
    """smoothstep from 0 at t0 to 1 at t1 (a step at t1 when t1 <= t0)."""
    if t1 <= t0:
        return 1.0 if t >= t1 else 0.0
    return smoothstep((t - t0) / (t1 - t0))


def hermite(t, keys):
    """Cubic Hermite through keys [(t, value, slope), ...]; constant outside."""
    if t <= keys[0][0]:
        return keys[0][1]
    if t >= keys[-1][0]:
        return keys[-1][1]
    for (t0, p0, m0), (t1, p1, m1) in zip(keys, keys[1:]):
        if t0 <= t <= t1:
            h = t1 - t0
            u = (t - t0) / h
            h00 = 2 * u ** 3 - 3 * u ** 2 + 1
            h10 = u ** 3 - 2 * u ** 2 + u
            h01 = -2 * u ** 3 + 3 * u ** 2
            h11 = u ** 3 - u ** 2
            return h00 * p0 + h10 * h * m0 + h01 * p1 + h11 * h * m1
    return keys[-1][1]


def gaussian_smooth(values, sigma_frames):
    """Gaussian smoothing with edge values held (plain Python)."""
    if sigma_frames <= 0:
        return list(values)
    r = int(math.ceil(3 * sigma_frames))
    w = [math.exp(-0.5 * (k / sigma_frames) ** 2) for k in range(-r, r + 1)]
    sw = sum(w)
    n = len(values)
    out = []
    for i in range(n):
        acc = 0.0
        for k in range(-r, r + 1):
            j = min(n - 1, max(0, i + k))
            acc += w[k + r] * values[j]
        out.append(acc / sw)
    return out


# ---------------------------------------------------------------------------------------------
# Feet and legs.

LEG_REACH = THIGH + SHANK
# hip-ankle distance limit: the knee never straightens beyond 4 degrees of flexion
MAX_REACH = math.sqrt(THIGH ** 2 + SHANK ** 2 + 2 * THIGH * SHANK * math.cos(math.radians(4.0)))


def stand_root_height():
    """Root height when standing with the knees bent STAND_KNEE_FLEX, feet flat under the hips."""
    a, b = THIGH, SHANK
    d = math.sqrt(a * a + b * b + 2 * a * b * math.cos(STAND_KNEE_FLEX))
    return ANKLE_HEIGHT + d - HIP_OFFSET[1]


class FootPose:
    """A foot on or above the floor: toe (ball) joint position, heading, pitch (+ = toe up)."""

    __slots__ = ("ankle", "psi", "pitch")

    def __init__(self, ankle, psi, pitch):
        self.ankle = ankle
        self.psi = psi
        self.pitch = pitch

    def rotation(self):
        return mat_mul(rot_y(self.psi), rot_x(-self.pitch))


def foot_flat(ground_point, psi):
    """Flat foot whose ankle is above `ground_point` (on the floor)."""
    return FootPose((ground_point[0], ANKLE_HEIGHT, ground_point[2]), psi, 0.0)


def toe_of(foot):
    """The toe (ball) joint position of a foot pose."""
    return add(foot.ankle, mat_vec(foot.rotation(), ANKLE_TO_TOE))


def heel_of(foot):
    """The heel point under a foot pose."""
    return add(foot.ankle, mat_vec(foot.rotation(), ANKLE_TO_HEEL))


def pivot_about_toe(flat, pitch):
    """The flat foot `flat` with its heel raised (pitch < 0) about its fixed toe joint."""
    toe = toe_of(flat)
    f = FootPose(flat.ankle, flat.psi, pitch)
    return FootPose(sub(toe, mat_vec(f.rotation(), ANKLE_TO_TOE)), flat.psi, pitch)


def pivot_about_heel(flat, pitch):
    """The flat foot `flat` with its toe raised (pitch > 0) about its fixed heel point."""
    heel = heel_of(flat)
    f = FootPose(flat.ankle, flat.psi, pitch)
    return FootPose(sub(heel, mat_vec(f.rotation(), ANKLE_TO_HEEL)), flat.psi, pitch)


def heel_raise_for_reach(flat, hip, max_pitch=math.radians(55.0), scheduled=0.0):
    """The planted foot (toe fixed) with the smallest heel raise (at least -`scheduled`) that
    brings its ankle within MAX_REACH of `hip`."""
    f = pivot_about_toe(flat, scheduled)
    if norm(sub(hip, f.ankle)) <= MAX_REACH or scheduled <= -max_pitch:
        return f
    lo, hi = scheduled, -max_pitch  # pitch values; lo reaches too little
    if norm(sub(hip, pivot_about_toe(flat, hi).ankle)) > MAX_REACH:
        return pivot_about_toe(flat, hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if norm(sub(hip, pivot_about_toe(flat, mid).ankle)) > MAX_REACH:
            lo = mid
        else:
            hi = mid
    return pivot_about_toe(flat, hi)


def leg_frames(hip, foot, knee_axis_hint):
    """Two-bone IK. Returns (thigh world rotation, shank world rotation, knee position).

    The rest leg points down -Y with the knee hinge along +X; the knee bends forward, in the
    plane normal to `knee_axis_hint` (orthogonalised against the hip->ankle line)."""
    a, b = THIGH, SHANK
    v = sub(foot.ankle, hip)
    d = norm(v)
    dhat = scale(v, 1.0 / d)
    d = min(d, (a + b) * 0.99999)
    h = sub(knee_axis_hint, scale(dhat, dot(knee_axis_hint, dhat)))
    h = normalise(h)
    fwd = cross(dhat, h)
    x = (a * a - b * b + d * d) / (2 * d)
    y = math.sqrt(max(0.0, a * a - x * x))
    knee = add(hip, add(scale(dhat, x), scale(fwd, y)))
    ankle = add(hip, scale(dhat, d))

    def frame(top, bottom):
        down = normalise(sub(bottom, top))
        up = scale(down, -1.0)
        hh = normalise(sub(h, scale(up, dot(h, up))))
        return from_columns(hh, up, cross(hh, up))

    return frame(hip, knee), frame(knee, ankle), knee


# ---------------------------------------------------------------------------------------------
# Pose -> channels.

def euler_zyx(m):
    """Angles (z, y, x) in degrees with m = Rz(z) Ry(y) Rx(x)."""
    y = math.asin(max(-1.0, min(1.0, -m[2][0])))
    z = math.atan2(m[1][0], m[0][0])
    x = math.atan2(m[2][1], m[2][2])
    return (math.degrees(z), math.degrees(y), math.degrees(x))


def euler_zxy(m):
    """Angles (z, x, y) in degrees with m = Rz(z) Rx(x) Ry(y)."""
    x = math.asin(max(-1.0, min(1.0, m[2][1])))
    z = math.atan2(-m[0][1], m[1][1])
    y = math.atan2(-m[2][0], m[2][2])
    return (math.degrees(z), math.degrees(x), math.degrees(y))


class Pose:
    """One frame: root position (m) and the world rotation of every joint with channels."""

    def __init__(self):
        self.root = (0.0, 0.0, 0.0)
        self.world = {}


def pose_to_channels(pose, previous=None):
    """Channel values (mocap units, degrees) for one frame, angles unwrapped against the
    previous frame's so no channel jumps by 360 degrees."""
    values = []
    for name, parent, _off, chans, _end in SKELETON:
        r = pose.world[name]
        local = r if parent is None else mat_mul(transpose(pose.world[parent]), r)
        if chans[-1] == "Xrotation":
            angles = euler_zyx(local)
        else:
            angles = euler_zxy(local)
        if parent is None:
            values.extend(c / UNIT_M for c in pose.root)
        values.extend(angles)
    if previous is not None:
        for i, v in enumerate(values):
            p = previous[i]
            while v - p > 180.0:
                v -= 360.0
            while v - p < -180.0:
                v += 360.0
            values[i] = v
    return values


def build_pose(root, pelvis_rot, trunk_rot, head_rot, feet, knee_hints, arms):
    """World rotations of every joint from the body parts' targets.

    feet: {'Left': FootPose, 'Right': FootPose}; knee_hints: the knee hinge axis per side;
    arms: {'Left': (swing, abduction, elbow flex), ...} in radians, relative to the trunk
    (swing > 0 forward)."""
    pose = Pose()
    pose.root = root
    w = pose.world
    w["Hips"] = pelvis_rot
    for side, short in (("Left", "L"), ("Right", "R")):
        w[short + "HipJoint"] = pelvis_rot
        hip = add(root, mat_vec(pelvis_rot, OFFSET[side + "Hip"]))
        foot = feet[side]
        thigh, shank, _knee = leg_frames(hip, foot, knee_hints[side])
        w[side + "Hip"] = thigh
        w[side + "Knee"] = shank
        frot = foot.rotation()
        w[side + "Ankle"] = frot
        toe_pitch = max(0.0, -foot.pitch)  # the toes stay level while the heel is raised
        w[side + "Toe"] = mat_mul(frot, rot_x(-toe_pitch))
    w["lowerback"] = trunk_rot
    w["Chest"] = trunk_rot
    w["Chest2"] = trunk_rot
    w["lowerneck"] = trunk_rot
    w["Neck"] = head_rot
    w["Head"] = head_rot
    for side, short in (("Left", "l"), ("Right", "r")):
        swing, abd, elbow = arms[side]
        sgn = 1.0 if side == "Left" else -1.0
        w[side + "Collar"] = trunk_rot
        upper = mat_mul(trunk_rot, mat_mul(rot_z(sgn * abd), rot_x(-swing)))
        w[side + "Shoulder"] = upper
        fore = mat_mul(upper, rot_x(-elbow))
        w[side + "Elbow"] = fore
        w[side + "Wrist"] = fore
        w[short + "hand"] = fore
        w[short.upper() + "Fingers"] = fore
        w[short.upper() + "Thumb"] = fore
    return pose


# ---------------------------------------------------------------------------------------------
# Walking.

def cadence(v):
    """Steps per second at walking speed v (m/s)."""
    return 1.45 + 0.32 * v


class Step:
    """One footstep: the side, lift and strike times, the foothold and heading, and the previous
    foothold."""

    __slots__ = ("side", "lift", "strike", "foothold", "psi", "prev")

    def __init__(self, side, lift, strike, foothold, psi, prev):
        self.side, self.lift, self.strike = side, lift, strike
        self.foothold, self.psi, self.prev = foothold, psi, prev


class Path:
    """Pelvis path on the floor from a speed profile and a heading profile (sampled)."""

    def __init__(self, speed, heading, t_end, dt=1.0 / FPS / 4):
        self.dt = dt
        self.speed_fn = speed
        self.heading_fn = heading
        self.points = [(0.0, 0.0, 0.0)]
        p = (0.0, 0.0, 0.0)
        n = int(math.ceil(t_end / dt)) + 2
        for i in range(n):
            t = (i + 0.5) * dt
            p = add(p, scale(heading_vec(heading(t)), speed(t) * dt))
            self.points.append(p)

    def at(self, t):
        u = t / self.dt
        i = int(math.floor(u))
        if i < 0:
            return self.points[0]
        if i >= len(self.points) - 1:
            return self.points[-1]
        return lerp(self.points[i], self.points[i + 1], u - i)


def plan_steps(path, t_go, t_stop, half_width):
    """Footsteps for a walk that starts (right foot first) at t_go and whose path stops moving
    at t_stop. Footholds are the path position at mid-stance, +/- half_width to the side."""
    stand_l = add(path.at(0.0), scale(left_vec(path.heading_fn(0.0)), half_width))
    stand_r = add(path.at(0.0), scale(left_vec(path.heading_fn(0.0)), -half_width))
    current = {"Left": (stand_l, path.heading_fn(0.0)), "Right": (stand_r, path.heading_fn(0.0))}
    steps = []
    side = "Right"
    t = t_go
    final_done = {"Left": False, "Right": False}
    while not (final_done["Left"] and final_done["Right"]):
        v = path.speed_fn(t)
        period = 1.0 / cadence(v)
        swing = 0.8 * period
        strike = t + swing
        t_mid = strike + 0.6 * period
        final = t_mid >= t_stop
        tm = min(t_mid, t_stop + 1.0)
        psi = path.heading_fn(tm)
        sgn = 1.0 if side == "Left" else -1.0
        hold = add(path.at(tm), scale(left_vec(psi), sgn * half_width))
        prev_hold, prev_psi = current[side]
        if final and norm(sub(hold, prev_hold)) < 0.03:
            final_done[side] = True  # a tiny closing step is not worth taking
        else:
            steps.append(Step(side, t, strike, hold, psi, (prev_hold, prev_psi)))
            current[side] = (hold, psi)
            if final:
                final_done[side] = True
        t = strike + 0.2 * period
        side = "Left" if side == "Right" else "Right"
    return steps


HEEL_STRIKE_PITCH = math.radians(14.0)
TOE_OFF_PITCH = math.radians(-38.0)


def foot_state(steps, side, t, initial):
    """(FootPose before heel-raise-for-reach, planted flag, phase info) of one foot at t.

    Swing: the ankle follows a minimum-jerk path from its lift pose to its strike pose with a
    clearance bump; stance: heel-strike roll about the heel, flat, scheduled heel rise about the
    toe before the next lift."""
    mine = [s for s in steps if s.side == side]
    hold, psi = initial
    prev_strike = -1e9
    for k, s in enumerate(mine):
        if t < s.lift:
            # planted at `hold` since prev_strike; heel rise before this lift
            flat = foot_flat(hold, psi)
            period = s.strike - s.lift
            pitch = TOE_OFF_PITCH * ramp(t, s.lift - 0.55 * period, s.lift)
            if prev_strike > -1e8:
                roll = 1.0 - ramp(t, prev_strike, prev_strike + 0.12)
                if roll > 0:
                    return pivot_about_heel(flat, HEEL_STRIKE_PITCH * roll), True, pitch
            return flat, True, pitch
        if t < s.strike:
            u = (t - s.lift) / (s.strike - s.lift)
            start = pivot_about_toe(foot_flat(s.prev[0], s.prev[1]), TOE_OFF_PITCH)
            end = pivot_about_heel(foot_flat(s.foothold, s.psi), HEEL_STRIKE_PITCH)
            m = smoothstep(u)
            ankle = lerp(start.ankle, end.ankle, m)
            step_len = norm(sub(s.foothold, s.prev[0]))
            clearance = min(0.07, 0.02 + 0.12 * step_len) * math.sin(math.pi * u) ** 2
            ankle = (ankle[0], ankle[1] + clearance, ankle[2])
            pitch = TOE_OFF_PITCH + (HEEL_STRIKE_PITCH - TOE_OFF_PITCH) * smoothstep(u * 1.4)
            return FootPose(ankle, s.psi * m + s.prev[1] * (1 - m), pitch), False, u
        hold, psi = s.foothold, s.psi
        prev_strike = s.strike
    flat = foot_flat(hold, psi)
    if prev_strike > -1e8:
        roll = 1.0 - ramp(t, prev_strike, prev_strike + 0.12)
        if roll > 0:
            return pivot_about_heel(flat, HEEL_STRIKE_PITCH * roll), True, 0.0
    return flat, True, 0.0


def walk_clip(duration, speed_fn, heading_fn, t_go, t_stop, lean_per_speed=math.radians(4.0)):
    """Poses for a walk along `speed_fn`/`heading_fn` (functions of time, s)."""
    n = int(round(duration * FPS))
    path = Path(speed_fn, heading_fn, duration + 2.0)
    half_width = HIP_OFFSET[0] + 0.005
    steps = plan_steps(path, t_go, t_stop, half_width)
    init = {"Left": (add(path.at(0), scale(left_vec(heading_fn(0)), half_width)), heading_fn(0)),
            "Right": (add(path.at(0), scale(left_vec(heading_fn(0)), -half_width)), heading_fn(0))}
    h_stand = stand_root_height()
    times = [i / FPS for i in range(n)]

    # pass 1: feet, support centre, pelvis height limit from the feet that cannot raise a heel
    states, sway_raw, h_limit = [], [], []
    for t in times:
        st = {side: foot_state(steps, side, t, init[side]) for side in ("Left", "Right")}
        states.append(st)
        p = path.at(t)
        psi = heading_fn(t)
        planted = [side for side in st if st[side][1]]
        centre = p
        if planted:
            c = (0.0, 0.0, 0.0)
            for side in planted:
                c = add(c, foot_flat_point(st[side][0]))
            centre = scale(c, 1.0 / len(planted))
        sway_raw.append(dot(sub(centre, p), left_vec(psi)))
        lim = 10.0
        for side in ("Left", "Right"):
            foot, is_planted, _ = st[side]
            sgn = 1.0 if side == "Left" else -1.0
            hip_xz = add(p, mat_vec(rot_y(psi), (sgn * HIP_OFFSET[0], 0.0, HIP_OFFSET[2])))
            # a planted foot with its heel down, or one about to land, limits the pelvis height
            anchor = None
            if is_planted and foot.pitch >= 0.0 and st[side][2] > -1e-3:
                anchor = foot.ankle
            else:
                # a foot about to land: the limit it will set at its strike, held from 0.15 s
                # before, so the pelvis lowers in time instead of dropping at the strike
                nxt = next_strike(steps, side, t)
                if nxt is not None and nxt.strike - t < 0.15:
                    anchor = pivot_about_heel(foot_flat(nxt.foothold, nxt.psi),
                                              HEEL_STRIKE_PITCH).ankle
                    ps = path.at(nxt.strike)
                    hip_xz = add(ps, mat_vec(rot_y(heading_fn(nxt.strike)),
                                             (sgn * HIP_OFFSET[0], 0.0, HIP_OFFSET[2])))
            if anchor is not None:
                dx = anchor[0] - hip_xz[0]
                dz = anchor[2] - hip_xz[2]
                reach = MAX_REACH - (0.015 if not is_planted else 0.0)
                r2 = reach ** 2 - dx * dx - dz * dz
                if r2 > 0:
                    lim = min(lim, anchor[1] + math.sqrt(r2) - HIP_OFFSET[1])
                else:
                    lim = min(lim, anchor[1] - HIP_OFFSET[1])
        h_limit.append(lim)

    sway = [0.35 * s for s in gaussian_smooth(sway_raw, 0.08 * FPS)]
    h_nom = [h_stand - 0.02 * min(1.0, speed_fn(t) / 1.2) for t in times]
    h_raw = [min(a, b) for a, b in zip(h_nom, h_limit)]
    h = gaussian_smooth(h_raw, 0.035 * FPS)
    h = [min(x - 0.004, lim) if lim < x else x for x, lim in zip(h, h_limit)]
    h = gaussian_smooth(h, 0.01 * FPS)

    poses = []
    for i, t in enumerate(times):
        p = path.at(t)
        psi = heading_fn(t)
        v = speed_fn(t)
        st = states[i]
        # pelvis yaw follows the leg that is forward; the trunk counter-rotates
        fwd = heading_vec(psi)
        lead = dot(sub(foot_flat_point(st["Left"][0]), foot_flat_point(st["Right"][0])), fwd)
        pelvis_yaw = psi - math.radians(8.0) * lead  # left foot ahead -> pelvis turns right
        trunk_yaw = psi + math.radians(6.0) * lead
        pelvis_rot = mat_mul(rot_y(pelvis_yaw), rot_x(math.radians(3.0) * min(1.0, v / 1.2)))
        trunk_rot = mat_mul(rot_y(trunk_yaw), rot_x(lean_per_speed * v))
        head_rot = mat_mul(rot_y(psi), rot_x(math.radians(-2.0)))
        root = add(p, scale(left_vec(psi), sway[i]))
        root = (root[0], h[i], root[2])
        feet, hints = {}, {}
        for side in ("Left", "Right"):
            foot, is_planted, sched = st[side]
            sgn = 1.0 if side == "Left" else -1.0
            hip = add(root, mat_vec(pelvis_rot, OFFSET[side + "Hip"]))
            if is_planted and foot.pitch <= 0.0:
                foot = heel_raise_for_reach(foot_flat(foot_flat_point(foot), foot.psi), hip,
                                            scheduled=sched)
            elif not is_planted:
                foot = keep_in_reach(foot, hip, blend_off=ramp(sched, 0.85, 1.0))
            feet[side] = foot
            hints[side] = left_vec(0.5 * (foot.psi + pelvis_yaw))
        # arms swing against the legs: the left arm forward when the right foot is ahead
        arm_amp = math.radians(28.0)
        arms = {"Left": (-arm_amp * lead + math.radians(2), math.radians(7), math.radians(14)),
                "Right": (arm_amp * lead + math.radians(2), math.radians(7), math.radians(14))}
        arms["Left"] = (arms["Left"][0], arms["Left"][1],
                        math.radians(12) + max(0.0, arms["Left"][0]) * 0.8)
        arms["Right"] = (arms["Right"][0], arms["Right"][1],
                         math.radians(12) + max(0.0, arms["Right"][0]) * 0.8)
        poses.append(build_pose(root, pelvis_rot, trunk_rot, head_rot, feet, hints, arms))
    return poses


def foot_flat_point(foot):
    """The floor point under the ankle of this foot when it is put down flat."""
    if foot.pitch < 0:  # heel raised about the toe
        flat = FootPose(foot.ankle, foot.psi, 0.0)
        toe = toe_of(foot)
        ankle = sub(toe, mat_vec(flat.rotation(), ANKLE_TO_TOE))
    elif foot.pitch > 0:
        heel = heel_of(foot)
        flat = FootPose(foot.ankle, foot.psi, 0.0)
        ankle = sub(heel, mat_vec(flat.rotation(), ANKLE_TO_HEEL))
    else:
        ankle = foot.ankle
    return (ankle[0], 0.0, ankle[2])


def next_strike(steps, side, t):
    """The next step of `side` striking after t, if it lifts within 0.2 s of t (else None)."""
    for s in steps:
        if s.side == side and s.strike > t:
            return s if s.lift <= t + 0.2 else None
    return None


def keep_in_reach(foot, hip, blend_off=0.0):
    """Raises a swinging foot so that its ankle stays within reach of the hip. The hip-ankle
    distance d is compressed smoothly (d0 + w tanh((d - d0) / w), w = SOFT_REACH) above
    d0 = MAX_REACH - SOFT_REACH, so the knee never snaps straight; `blend_off` in [0, 1] fades
    the compression out (1: the target as given, used just before a foot lands)."""
    v = sub(foot.ankle, hip)
    d = norm(v)
    d0 = MAX_REACH - SOFT_REACH
    if d <= d0:
        return foot
    want = d0 + SOFT_REACH * math.tanh((d - d0) / SOFT_REACH)
    want = want + (d - want) * blend_off
    horiz2 = v[0] * v[0] + v[2] * v[2]
    y = -math.sqrt(max(0.0, want * want - horiz2))
    return FootPose((foot.ankle[0], hip[1] + y, foot.ankle[2]), foot.psi, foot.pitch)


SOFT_REACH = 0.05


# ---------------------------------------------------------------------------------------------
# Standing, jumping.

def standing_feet(centre, psi):
    """Both feet flat, hip width apart, about floor point `centre` facing heading psi."""
    hw = HIP_OFFSET[0] + 0.005
    return {"Left": foot_flat(add(centre, scale(left_vec(psi), hw)), psi),
            "Right": foot_flat(add(centre, scale(left_vec(psi), -hw)), psi)}


def max_root_height(feet, root_xz, pelvis_rot, max_pitch):
    """Highest root height at which both planted feet reach with heels raised <= max_pitch."""
    lo, hi = 0.3, 1.6
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        ok = True
        root = (root_xz[0], mid, root_xz[2])
        for side in ("Left", "Right"):
            hip = add(root, mat_vec(pelvis_rot, OFFSET[side + "Hip"]))
            f = pivot_about_toe(feet[side], -max_pitch)
            if norm(sub(hip, f.ankle)) > MAX_REACH:
                ok = False
        if ok:
            lo = mid
        else:
            hi = mid
    return lo


def jump_clip(duration):
    """Stand, crouch with arms back, forward jump (ballistic flight), land, absorb, stand."""
    n = int(round(duration * FPS))
    h_stand = stand_root_height()
    dist = 0.45                      # jump length (m), +Z
    t_crouch0, t_bottom, t_off = 1.0, 1.6, 1.92
    feet0 = standing_feet((0.0, 0.0, 0.0), 0.0)
    feet1 = standing_feet((0.0, 0.0, dist), 0.0)
    lean_off = math.radians(12.0)
    pelvis_off = rot_x(lean_off)
    z_off = 0.10
    y_off = max_root_height(feet0, (0.0, 0.0, z_off), pelvis_off, math.radians(45.0)) - 0.01
    vy_off = 2.0
    flight = None
    # landing: the same height above the landing feet, moving forward
    z_land_rel = -0.06
    y_land = max_root_height(feet1, (0.0, 0.0, dist + z_land_rel), pelvis_off,
                             math.radians(35.0)) - 0.01
    # solve flight time from y_off + vy t - g t^2 / 2 = y_land
    disc = vy_off ** 2 + 2 * G * (y_off - y_land)
    flight = (vy_off + math.sqrt(disc)) / G
    t_land = t_off + flight
    vz = (dist + z_land_rel - z_off) / flight
    vy_land = vy_off - G * flight
    t_absorb = t_land + 0.28
    t_stand = t_absorb + 0.7
    y_keys = [(0.0, h_stand, 0.0), (t_crouch0, h_stand, 0.0), (t_bottom, 0.70, 0.0),
              (t_off, y_off, vy_off)]
    y_keys2 = [(t_land, y_land, vy_land), (t_absorb, 0.76, 0.0), (t_stand, h_stand, 0.0)]
    z_keys = [(0.0, 0.0, 0.0), (t_crouch0, 0.0, 0.0), (t_bottom, -0.04, 0.0), (t_off, z_off, vz)]
    z_keys2 = [(t_land, dist + z_land_rel, vz), (t_absorb, dist - 0.03, 0.0), (t_stand, dist, 0.0)]
    # pelvis / trunk lean: forward in the crouch, upright in flight
    lean_keys = [(0.0, 0.0, 0.0), (t_crouch0, 0.0, 0.0), (t_bottom, math.radians(40), 0.0),
                 (t_off, lean_off, 0.0), (t_off + 0.5 * flight, math.radians(4), 0.0),
                 (t_land, lean_off, 0.0), (t_absorb, math.radians(35), 0.0),
                 (t_stand, 0.0, 0.0)]
    # arms: back in the crouch, forward-up at take-off, forward on landing
    swing_keys = [(0.0, math.radians(2), 0.0), (t_crouch0, math.radians(2), 0.0),
                  (t_bottom, math.radians(-45), 0.0), (t_off, math.radians(55), 0.0),
                  (t_land, math.radians(30), 0.0), (t_absorb, math.radians(35), 0.0),
                  (t_stand, math.radians(2), 0.0)]

    # foot relative to the hip in flight: from the take-off pose to the landing pose
    def pelvis_at(t):
        if t < t_off:
            return hermite(t, z_keys), hermite(t, y_keys)
        if t < t_land:
            s = t - t_off
            return z_off + vz * s, y_off + vy_off * s - 0.5 * G * s * s
        return hermite(t, z_keys2), hermite(t, y_keys2)

    def planted(feet, root, pelvis_rot, scheduled=0.0):
        out = {}
        for side in ("Left", "Right"):
            hip = add(root, mat_vec(pelvis_rot, OFFSET[side + "Hip"]))
            out[side] = heel_raise_for_reach(feet[side], hip, scheduled=scheduled)
        return out

    def pose_parts(t):
        z, y = pelvis_at(t)
        lean = hermite(t, lean_keys)
        pelvis_rot = rot_x(lean * 0.6)
        trunk_rot = rot_x(lean)
        return (0.0, y, z), pelvis_rot, trunk_rot

    # the heels rise through the last part of the push-off and come down after the landing,
    # so the knees extend and flex smoothly instead of snapping at full reach
    def sched_off(t):
        return -math.radians(40.0) * ramp(t, t_off - 0.2, t_off)

    def sched_land(t):
        return -math.radians(30.0) * (1.0 - ramp(t, t_land, t_land + 0.15))

    root_off, prot_off, _ = pose_parts(t_off)
    feet_off = planted(feet0, root_off, prot_off, sched_off(t_off))
    root_land, prot_land, _ = pose_parts(t_land)
    feet_land = planted(feet1, root_land, prot_land, sched_land(t_land))

    poses = []
    for i in range(n):
        t = i / FPS
        root, pelvis_rot, trunk_rot = pose_parts(t)
        if t < t_off:
            feet = planted(feet0, root, pelvis_rot, sched_off(t))
        elif t >= t_land:
            feet = planted(feet1, root, pelvis_rot, sched_land(t))
        else:
            u = (t - t_off) / (t_land - t_off)
            m = smoothstep(u)
            feet = {}
            for side in ("Left", "Right"):
                hip = add(root, mat_vec(pelvis_rot, OFFSET[side + "Hip"]))
                hip_off = add(root_off, mat_vec(prot_off, OFFSET[side + "Hip"]))
                hip_land = add(root_land, mat_vec(prot_land, OFFSET[side + "Hip"]))
                rel = lerp(sub(feet_off[side].ankle, hip_off), sub(feet_land[side].ankle, hip_land),
                           m)
                tuck = 1.0 - 0.18 * math.sin(math.pi * u)
                rel = (rel[0], rel[1] * tuck, rel[2] + 0.08 * math.sin(math.pi * u))
                pitch = feet_off[side].pitch + (feet_land[side].pitch - feet_off[side].pitch) * m
                feet[side] = keep_in_reach(FootPose(add(hip, rel), 0.0, pitch), hip)
        hints = {"Left": (1.0, 0.0, 0.0), "Right": (1.0, 0.0, 0.0)}
        swing = hermite(t, swing_keys)
        elbow = math.radians(12) + 0.5 * max(0.0, swing)
        arms = {"Left": (swing, math.radians(8), elbow), "Right": (swing, math.radians(8), elbow)}
        head_rot = rot_x(-0.6 * hermite(t, lean_keys))
        head_rot = mat_mul(trunk_rot, head_rot)
        poses.append(build_pose(root, pelvis_rot, trunk_rot, head_rot, feet, hints, arms))
    return poses


def idle_clip(duration):
    """Standing: slow weight shifts side to side, breathing, head turns, small arm motion."""
    n = int(round(duration * FPS))
    h_stand = stand_root_height()
    feet0 = standing_feet((0.0, 0.0, 0.0), 0.0)
    poses = []
    for i in range(n):
        t = i / FPS
        fade = ramp(t, 0.0, 1.0)
        sway = 0.025 * math.sin(2 * math.pi * 0.22 * t) * fade
        fore = 0.008 * math.sin(2 * math.pi * 0.13 * t + 1.0) * fade
        breath = math.sin(2 * math.pi * 0.25 * t)
        root = (sway, h_stand - 0.004 - 0.004 * abs(math.sin(2 * math.pi * 0.22 * t)) * fade, fore)
        pelvis_rot = mat_mul(rot_z(math.radians(-3.0) * sway / 0.025),
                             rot_y(math.radians(2.0) * math.sin(2 * math.pi * 0.11 * t) * fade))
        trunk_rot = mat_mul(rot_z(math.radians(2.0) * sway / 0.025),
                            rot_x(math.radians(1.5) + math.radians(1.0) * breath))
        head_rot = mat_mul(rot_y(math.radians(15.0) * math.sin(2 * math.pi * 0.09 * t) * fade),
                           rot_x(math.radians(3.0) * math.sin(2 * math.pi * 0.17 * t)))
        feet = {}
        for side in ("Left", "Right"):
            hip = add(root, mat_vec(pelvis_rot, OFFSET[side + "Hip"]))
            feet[side] = heel_raise_for_reach(feet0[side], hip)
        hints = {"Left": (1.0, 0.0, 0.0), "Right": (1.0, 0.0, 0.0)}
        arm = math.radians(3.0) * math.sin(2 * math.pi * 0.22 * t + 0.5)
        arms = {"Left": (arm, math.radians(6), math.radians(10)),
                "Right": (-arm, math.radians(6), math.radians(10))}
        poses.append(build_pose(root, pelvis_rot, trunk_rot, head_rot, feet, hints, arms))
    return poses


# ---------------------------------------------------------------------------------------------
# Clip definitions.

WALK_SPEED = 1.25


T_ACCELERATE = (1.0, 2.3)  # stand still, then reach walking speed over this interval (s)


def start_stop_walk(walk, heading, go_delay=0.1):
    """Stand, accelerate over T_ACCELERATE, walk `walk` s at WALK_SPEED, decelerate over 1.3 s,
    stand 1.6 s, along `heading` (a function of time); the first step `go_delay` s after the
    acceleration starts."""
    t_acc0, t_acc1 = T_ACCELERATE
    t_dec0 = t_acc1 + walk
    t_dec1 = t_dec0 + 1.3
    duration = t_dec1 + 1.6

    def speed(t):
        return WALK_SPEED * (ramp(t, t_acc0, t_acc1) - ramp(t, t_dec0, t_dec1))

    return walk_clip(duration, speed, heading, t_acc0 + go_delay, t_dec1)


def start_walk_stop(seconds):
    """Stand, walk straight ahead, stop: about `seconds` long (at least 1.5 s of walking)."""
    return start_stop_walk(max(1.5, seconds - 6.2), lambda t: 0.0)


def steady_walk(seconds):
    """A steady walk of max(3, 0.4 * seconds) s, already at speed in frame 0 (the lead-in is
    cut)."""
    seconds = max(3.0, 0.4 * seconds)
    lead_in = 4.0
    duration = seconds + lead_in + 3.0

    def speed(t):
        return WALK_SPEED * (ramp(t, 0.5, 1.8) - ramp(t, duration - 2.5, duration - 1.2))

    poses = walk_clip(lead_in + seconds, speed, lambda t: 0.0, 0.6, duration - 1.2)
    first = int(round(lead_in * FPS))
    poses = poses[first:]
    return poses


def turn_walk(seconds):
    """Stand, walk, turn 60 degrees to the left over 1.6 s while walking, walk on, stop."""
    walk = max(2.5, seconds - 5.7)
    t_turn0 = T_ACCELERATE[1] + 0.3 * walk
    t_turn1 = t_turn0 + 1.6

    def heading(t):
        return math.radians(60.0) * ramp(t, t_turn0, t_turn1)

    return start_stop_walk(walk, heading)


def centred(poses):
    """Shifts the clip on the floor so that its root path's bounding box is centred on the
    origin (the capture volume's axis)."""
    xs = [p.root[0] for p in poses]
    zs = [p.root[2] for p in poses]
    cx = 0.5 * (min(xs) + max(xs))
    cz = 0.5 * (min(zs) + max(zs))
    for p in poses:
        p.root = (p.root[0] - cx, p.root[1], p.root[2] - cz)
    return poses


CLIPS = {
    "builtin_start_walk_stop": start_walk_stop,
    "builtin_walk": steady_walk,
    "builtin_jump": lambda seconds: jump_clip(max(3.8, seconds * 0.5)),
    "builtin_idle": idle_clip,
    "builtin_turn_walk": turn_walk,
}


# ---------------------------------------------------------------------------------------------
# Writing.

def fmt(x):
    """A channel value as written (4 decimals, no negative zero)."""
    s = "%.4f" % x
    return "0.0000" if s == "-0.0000" else s


def hierarchy_text():
    """The HIERARCHY block of SKELETON (offsets in mocap units), as lines."""
    lines = ["HIERARCHY"]
    children = {}
    for name, parent, *_ in SKELETON:
        children.setdefault(parent, []).append(name)
    by_name = {s[0]: s for s in SKELETON}

    def emit(name, depth):
        _, parent, off, chans, end = by_name[name]
        tab = "\t" * depth
        lines.append(tab + ("ROOT " if parent is None else "JOINT ") + name)
        lines.append(tab + "{")
        lines.append(tab + "\tOFFSET " + " ".join("%.5f" % (c / UNIT_M) for c in off).replace(
            "-0.00000", "0.00000"))
        lines.append(tab + "\tCHANNELS %d %s" % (len(chans), " ".join(chans)))
        for child in children.get(name, []):
            emit(child, depth + 1)
        if end is not None:
            lines.append(tab + "\tEnd Site")
            lines.append(tab + "\t{")
            lines.append(tab + "\t\tOFFSET " + " ".join("%.5f" % (c / UNIT_M) for c in end).replace(
                "-0.00000", "0.00000"))
            lines.append(tab + "\t}")
        lines.append(tab + "}")

    emit("Hips", 0)
    return lines


def bvh_text(poses):
    """The BVH file of a clip's poses (angles unwrapped frame to frame)."""
    lines = hierarchy_text()
    lines.append("MOTION")
    lines.append("Frames: %d" % len(poses))
    lines.append("Frame Time: " + FRAME_TIME_TEXT)
    prev = None
    for p in poses:
        vals = pose_to_channels(p, prev)
        prev = vals
        lines.append(" ".join(fmt(v) for v in vals))
    return "\n".join(lines) + "\n"


def main(argv):
    """make_motions' command line: writes the clips to --out."""
    ap = argparse.ArgumentParser(prog="make_motions", description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output folder (created if missing)")
    ap.add_argument("--seconds", type=float, default=8.0,
                    help="approximate length of the start-walk-stop, turn-walk and idle clips in "
                         "seconds (default 8); the steady walk is 0.4 and the jump 0.5 times as long "
                         "(at least 3 s and 3.8 s)")
    ap.add_argument("--only", nargs="+", choices=sorted(CLIPS), help="write only these clips")
    args = ap.parse_args(argv)
    if args.seconds < 3.0 or args.seconds > 120.0:
        ap.error("--seconds must be within [3, 120]")
    os.makedirs(args.out, exist_ok=True)
    for name in (args.only or list(CLIPS)):
        poses = centred(CLIPS[name](args.seconds))
        path = os.path.join(args.out, name + ".bvh")
        write_text_atomic(path, bvh_text(poses))
        print("make_motions: wrote %s (%d frames, %.2f s)" % (path, len(poses), len(poses) / FPS),
              file=sys.stderr)
    return 0

