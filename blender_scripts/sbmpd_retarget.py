"""Retargeting a BVH take onto the avatar, in any of its body shapes (plain numpy, no Blender).

Per family, a mapping file in rigs/ (family_*.json) names for every avatar bone a source
segment (`from` joint -> `to` joint or End Site, or the mean of several) and a `twist` joint.
For avatar bone b with rest frame B_b, and A_b the smallest rotation taking the avatar's rest
bone direction onto the source's rest direction of its segment:

    O_b(f) = R_align(f) @ Q_twist(f) @ A_b @ B_b

where Q_twist is the twist joint's world rotation (relative to the source's rest pose) and
R_align the smallest rotation that makes the bone point exactly along the source segment at that
frame (needed where a segment spans several source joints). So every avatar bone points where
its source segment points, and the twist follows the source. That is the mapping's default rule,
`"follow": "direction"`. A bone whose source segment does not run along the avatar bone takes
`"follow": "rotation"` instead:

    O_b(f) = Q_twist(f) @ B_b

the twist joint's world rotation relative to the source's rest, applied to the avatar's own rest
frame, with no direction matched. The head of skeleton family B needs it: its segment runs from
the head joint to the eyes, about 45 degrees forward of vertical at rest, so matching the upright
avatar head to it bowed the head 45-80 degrees on every clip and frontal views saw only the hair
(docs/avatars.md "Retargeting").

Root: the avatar's pelvis head follows the source root horizontally, scaled by
avatar leg length / source leg length (less foot sliding; the shape's own thigh + shin length), after centring the take's root path
(the whole take, not only the exported frames) on the origin, then yaw about Z and the floor
offset. Vertically, the root follows the source root (scaled, above the source floor) plus a
correction: on support frames (some source foot is slow, < CONTACT_SPEED m/s, and low, less than
CONTACT_HEIGHT m above the source floor = 5th percentile of the lowest foot joint over the take)
the correction puts the avatar's lowest foot point exactly on z = 0; between support frames
(flight: running, jumps) it is interpolated linearly, so jumps keep the source's height; no
frame puts a foot below z = 0.
"""

import glob
import json
import math
import os

import numpy as np

import sbmpd_avatar
import sbmpd_bvh

TARGET_FPS = 30
CONTACT_SPEED = 0.3     # m/s
CONTACT_HEIGHT = 0.15   # m above the source floor


class RetargetError(ValueError):
    pass


def load_families(rigs_dir):
    fams = []
    for p in sorted(glob.glob(os.path.join(rigs_dir, "family_*.json"))):
        with open(p) as f:
            d = json.load(f)
        d["path"] = p
        fams.append(d)
    return fams


def detect_family(bvh, families):
    """The family whose root name and required joints all match; RetargetError otherwise."""
    names = set(bvh.joint_names(include_end_sites=True))
    for fam in families:
        det = fam["detect"]
        if bvh.root == det["root"] and all(j in names for j in det["joints"]):
            return fam
    known = ", ".join(f"{f['name']} (root {f['detect']['root']})" for f in families)
    raise RetargetError(f"{bvh.path}: unknown skeleton family (root '{bvh.root}', "
                        f"{len(bvh.joint_names())} joints); known families: {known}")


def smallest_rotation(a, b):
    """Rotation matrices (...,3,3) taking unit vectors a onto b (...,3) by the shortest arc."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    v = np.cross(a, b)
    c = np.sum(a * b, axis=-1)
    s = np.linalg.norm(v, axis=-1)
    # Antiparallel: rotate by pi about any axis perpendicular to a.
    anti = c < -1 + 1e-12
    if np.any(anti):
        perp = np.cross(a, np.array([1.0, 0, 0]))
        small = np.linalg.norm(perp, axis=-1) < 1e-6
        perp = np.where(small[..., None], np.cross(a, np.array([0, 1.0, 0])), perp)
        perp /= np.linalg.norm(perp, axis=-1, keepdims=True)
        v = np.where(anti[..., None], perp, v)
    K = np.zeros(a.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2] = -v[..., 2], v[..., 1]
    K[..., 1, 0], K[..., 1, 2] = v[..., 2], -v[..., 0]
    K[..., 2, 0], K[..., 2, 1] = -v[..., 1], v[..., 0]
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where(s > 1e-12, (1 - c) / np.where(s > 1e-12, s * s, 1.0), 0.5)
    f = np.where(anti, 2.0, f)  # pi rotation about a unit axis: R = I + 2 K^2
    R = np.eye(3) + K * np.where(anti, 0.0, 1.0)[..., None, None] + K @ K * f[..., None, None]
    return R


def yaw_matrix(yaw_deg):
    a = math.radians(yaw_deg)
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1.0]])


def _segment_end(pos, index, to):
    if isinstance(to, list):
        return np.mean([pos[..., index[t], :] for t in to], axis=0)
    return pos[..., index[to], :]


def resample_indices(bvh, family):
    """Source motion rows sampled at 30 fps after the leading frames the family drops: every k-th
    row when fps = k * 30, else fractional row positions (linear interpolation)."""
    k = bvh.fps / TARGET_FPS
    first = int(family.get("drop_leading_frames", 0))
    if first >= bvh.frames:
        raise RetargetError(f"{bvh.path}: no frames left after dropping {first} leading frame(s)")
    if abs(k - round(k)) <= 1e-3 and round(k) >= 1:
        return np.arange(first, bvh.frames, int(round(k))).astype(float)
    step = TARGET_FPS ** -1 / bvh.frame_time
    n = int(np.floor((bvh.frames - 1 - first) / step + 1e-9)) + 1
    return first + step * np.arange(n)


def _matrices_from_quaternions(q):
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def sample_source(bvh, family):
    """The source take at 30 fps in world metres, Z up: joint positions (F,J,3), world rotations
    (F,J,3,3) and the (possibly fractional) motion rows sampled. Fractional rows interpolate
    positions linearly and rotations by normalised quaternion interpolation."""
    rows = resample_indices(bvh, family)
    if np.all(rows == np.round(rows)):
        pos, rot = sbmpd_bvh.forward_kinematics(bvh, rows.astype(int))
    else:
        i0 = np.floor(rows).astype(int)
        i1 = np.minimum(i0 + 1, bvh.frames - 1)
        a = (rows - i0)[:, None, None]
        p0, r0 = sbmpd_bvh.forward_kinematics(bvh, i0)
        p1, r1 = sbmpd_bvh.forward_kinematics(bvh, i1)
        pos = (1 - a) * p0 + a * p1
        q0, q1 = quaternions_wxyz(r0), quaternions_wxyz(r1)
        q1 = np.where(np.sum(q0 * q1, axis=-1, keepdims=True) < 0, -q1, q1)
        q = (1 - a) * q0 + a * q1
        rot = _matrices_from_quaternions(q / np.linalg.norm(q, axis=-1, keepdims=True))
    pos, rot = sbmpd_bvh.to_z_up_metres(pos, rot, family["units_m"], family["up_axis"])
    return pos, rot, rows


def retarget(bvh, family, av, n_frames=None, yaw_deg=0.0, offset_xy=(0.0, 0.0)):
    """Returns a dict with, per exported frame f (0..N-1, 30 fps):
    rots (N,B,3,3) armature-space bone rotations O_b, heads (N,B,3), root (N,3),
    source_dirs (N,B,3) unit source segment directions (world, after yaw), source_rows (N,)
    the BVH motion rows, source_foot_height (N,) h_src - floor_src, contact (N,) bool support frames, and
    scalars scale, floor_src, centre."""
    pos, rot, rows_all = sample_source(bvh, family)
    rest_f, _ = sbmpd_bvh.forward_kinematics(
        sbmpd_bvh.Bvh(bvh.path, bvh.joints, np.zeros((1, bvh.motion.shape[1])), bvh.frame_time))
    rest, _ = sbmpd_bvh.to_z_up_metres(rest_f, np.eye(3)[None, None].repeat(len(bvh.joints), 1),
                                       family["units_m"], family["up_axis"])
    rest = rest[0]
    idx = bvh.index
    for name, m in family["bones"].items():
        for j in [m["from"], m["twist"]] + (m["to"] if isinstance(m["to"], list) else [m["to"]]):
            if j not in idx:
                raise RetargetError(f"{family['path']}: bone '{name}' names joint '{j}' not in {bvh.path}")
    if not np.all(np.isfinite(pos)) or np.abs(pos).max() > 1e4:
        raise RetargetError(f"{bvh.path}: forward kinematics gives non-finite or huge positions")

    # Source floor and foot contact over the whole take.
    dt = 1.0 / TARGET_FPS
    contact_all = np.zeros(len(rows_all), bool)
    lowest = []
    for side in ("L", "R"):
        fj = [idx[j] for j in family["foot_joints"][side]]
        lowest.append(pos[:, fj, 2].min(axis=1))
    floor_src = float(np.percentile(np.minimum(*lowest), 5))
    for side, low_side in zip(("L", "R"), lowest):
        fj = [idx[j] for j in family["foot_joints"][side]]
        p = pos[:, fj]
        v = np.gradient(p, dt, axis=0) if len(p) > 1 else np.zeros_like(p)
        speed = np.linalg.norm(v, axis=2).min(axis=1)
        contact_all |= (speed < CONTACT_SPEED) & (low_side - floor_src < CONTACT_HEIGHT)
    h_src_all = np.minimum(*lowest)
    root_j = idx[family["root_joint"]]
    root_xy = pos[:, root_j, :2]
    centre = 0.5 * (root_xy.min(axis=0) + root_xy.max(axis=0))

    N = len(rows_all) if n_frames is None else min(int(n_frames), len(rows_all))
    if N <= 0:
        raise RetargetError("--frames must be positive")
    pos, rot, h_src = pos[:N], rot[:N], h_src_all[:N]
    Ry = yaw_matrix(yaw_deg)
    off = np.array([offset_xy[0], offset_xy[1], 0.0])
    cen = np.array([centre[0], centre[1], 0.0])
    pos_w = (pos - cen) @ Ry.T + off
    rot_w = np.einsum("ij,fkjl->fkil", Ry, rot)

    B = len(av.bone_names)
    rots = np.zeros((N, B, 3, 3))
    src_dirs = np.zeros((N, B, 3))
    for b, bname in enumerate(av.bone_names):
        if bname not in family["bones"]:
            raise RetargetError(f"{family['path']}: no mapping for avatar bone '{bname}'")
        m = family["bones"][bname]
        rule = m.get("follow", "direction")
        if rule == "rotation":  # the twist joint's rotation relative to its rest, nothing matched
            rots[:, b] = rot_w[:, idx[m["twist"]]] @ av.rest[b]
            src_dirs[:, b] = rots[:, b, :, 1]  # the rule's own target: the report measures Blender vs plan
            continue
        if rule != "direction":
            raise RetargetError(f"{family['path']}: bone '{bname}': unknown follow rule '{rule}' "
                                f"(known: direction, rotation)")
        a_rest = av.rest[b][:, 1]
        d_rest = _segment_end(rest, idx, m["to"]) - rest[idx[m["from"]]]
        d_rest /= np.linalg.norm(d_rest)
        A = smallest_rotation(a_rest, d_rest)
        O0 = rot_w[:, idx[m["twist"]]] @ (A @ av.rest[b])
        d = _segment_end(pos_w, idx, m["to"]) - pos_w[:, idx[m["from"]]]
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        R_align = smallest_rotation(O0[:, :, 1], d)
        rots[:, b] = R_align @ O0
        src_dirs[:, b] = d

    # Leg-length scale and the root.
    def chain_len(points, chains):
        return np.mean([sum(np.linalg.norm(points[idx[c[i + 1]]] - points[idx[c[i]]])
                            for i in range(len(c) - 1)) for c in chains])
    src_leg = chain_len(rest, family["leg_chains"])
    av_leg = np.mean([av.length[av.bone_index[f"thigh.{s}"]] + av.length[av.bone_index[f"shin.{s}"]] for s in "LR"])
    scale = float(av_leg / src_leg)
    root = np.zeros((N, 3))
    root[:, :2] = off[:2] + scale * (pos_w[:, root_j, :2] - off[:2])
    root[:, 2] = scale * (pos[:, root_j, 2] - floor_src)
    heads = sbmpd_avatar.forward_kinematics(av, root, rots)
    low = sbmpd_avatar.skin_points(av, av.foot_vertices, heads, rots)[..., 2].min(axis=1)
    contact = contact_all[:N]
    corr = -low
    if contact.any():
        fr = np.arange(N)
        corr = np.interp(fr, fr[contact], corr[contact])
    else:
        corr = np.full(N, -np.percentile(low, 5))
    corr = np.maximum(corr, -low)  # never through the floor
    root[:, 2] += corr
    heads = sbmpd_avatar.forward_kinematics(av, root, rots)
    return dict(rots=rots, heads=heads, root=root, source_dirs=src_dirs, source_rows=rows_all[:N],
                source_foot_height=h_src - floor_src, contact=contact,
                scale=scale, floor_src=floor_src, centre=centre.tolist(), total_frames=len(rows_all),
                source_positions=pos_w)


def local_rotations(av, rots):
    """Blender pose-bone rotations (matrix_basis) from armature-space rotations O_b:
    L_b = B_b^T @ B_p @ O_p^T @ O_b (root: B_root^T @ O_root)."""
    L = np.zeros_like(rots)
    for b in range(rots.shape[1]):
        p = av.parent[b]
        if p < 0:
            L[:, b] = av.rest[b].T @ rots[:, b]
        else:
            L[:, b] = (av.rest[b].T @ av.rest[p]) @ np.swapaxes(rots[:, p], 1, 2) @ rots[:, b]
    return L


def quaternions_wxyz(R):
    """Unit quaternions (...,4) w,x,y,z of rotation matrices (...,3,3), w >= 0."""
    R = np.asarray(R, float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    q = np.zeros(R.shape[:-2] + (4,))
    t = m00 + m11 + m22
    cands = [
        np.stack([1 + t, R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1),
        np.stack([R[..., 2, 1] - R[..., 1, 2], 1 + m00 - m11 - m22, R[..., 0, 1] + R[..., 1, 0], R[..., 0, 2] + R[..., 2, 0]], -1),
        np.stack([R[..., 0, 2] - R[..., 2, 0], R[..., 0, 1] + R[..., 1, 0], 1 - m00 + m11 - m22, R[..., 1, 2] + R[..., 2, 1]], -1),
        np.stack([R[..., 1, 0] - R[..., 0, 1], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1], 1 - m00 - m11 + m22], -1),
    ]
    choice = np.argmax(np.stack([t, m00, m11, m22], -1), axis=-1)
    for k in range(4):
        sel = choice == k
        q[sel] = cands[k][sel]
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    q *= np.where(q[..., :1] < 0, -1.0, 1.0)
    return q
