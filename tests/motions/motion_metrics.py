"""Physical-plausibility measurements of a BVH clip, by forward kinematics (sbmpd_harness.bvh).

All lengths in metres, Y up (the BVH's own axes)."""

import os
import sys

import numpy as np

from sbmpd_harness import bvh as bvh_fk

CONTACT_HEIGHT = 0.03  # a foot point this close to the floor is in contact


def contact_intervals(heights, threshold=CONTACT_HEIGHT, min_frames=3):
    """[start, end) frame intervals where heights < threshold, at least min_frames long."""
    low = heights < threshold
    out = []
    i = 0
    n = len(low)
    while i < n:
        if low[i]:
            j = i
            while j < n and low[j]:
                j += 1
            if j - i >= min_frames:
                out.append((i, j))
            i = j
        else:
            i += 1
    return out


def foot_sliding(pos, idx, threshold=CONTACT_HEIGHT):
    """Largest horizontal drift (m) of joint idx within any of its floor-contact intervals, as the
    largest distance from its position at the interval's first frame."""
    worst = 0.0
    for a, b in contact_intervals(pos[:, idx, 1], threshold):
        xz = pos[a:b, idx][:, [0, 2]]
        worst = max(worst, float(np.linalg.norm(xz - xz[0], axis=1).max()))
    return worst


def floor_level(heights):
    """The height a foot point has when planted: a low percentile of its heights."""
    return float(np.percentile(heights, 2))


def measure(path):
    bvh = bvh_fk.parse_bvh(path)
    fam = bvh_fk.family_name(bvh)
    pos = bvh_fk.positions_m(bvh)
    names = [j.name for j in bvh.joints]
    if fam == bvh_fk.FAMILY_A:
        toes = [names.index(n) for n in ("LeftToe", "RightToe", "LeftToe_end", "RightToe_end")]
        ankles = [names.index("LeftAnkle"), names.index("RightAnkle")]
    else:
        toes = [names.index(n) for n in ("lFoot_end", "rFoot_end")]
        ankles = [names.index("lFoot"), names.index("rFoot")]
    root = pos[:, 0]
    dt = bvh.frame_time
    speed = np.linalg.norm(np.diff(root[:, [0, 2]], axis=0), axis=1) / dt
    # speed over 1 s windows (a gait cycle), robust to the in-cycle sway
    w = int(round(1.0 / dt))
    if len(root) > w:
        win = np.linalg.norm(root[w:, [0, 2]] - root[:-w, [0, 2]], axis=1) / (w * dt)
    else:
        win = np.zeros(0)
    rot_cols = [j.channel_index + k for j in bvh.joints for k, c in enumerate(j.channels)
                if c.endswith("rotation")]
    flips = float(np.abs(np.diff(bvh.motion[:, rot_cols], axis=0)).max()) if bvh.frames > 1 else 0.0
    lowest = pos[:, :, 1].min(axis=1)
    toe_low = pos[:, toes, 1].min(axis=1)
    return {
        "family": fam,
        "frames": bvh.frames,
        "fps": bvh.fps,
        "pos": pos,
        "root_height": root[:, 1],
        "speed": speed,
        "speed_1s": win,
        "toe_sliding": max(foot_sliding(pos, i, threshold=floor_level(pos[:, i, 1]) + 0.005)
                           for i in toes),
        "ankle_sliding": max(foot_sliding(pos, i, threshold=floor_level(pos[:, i, 1]) + 0.004)
                             for i in ankles),
        "max_channel_step_deg": flips,
        "lowest": lowest,
        "toe_lowest": toe_low,
        "toe_airborne_frames": int(np.sum(toe_low > CONTACT_HEIGHT)),
    }


if __name__ == "__main__":
    for p in sys.argv[1:]:
        m = measure(p)
        print("%s: toe slide %.4f m, ankle slide %.4f m, max channel step %.2f deg, root %.3f..%.3f, "
              "speed(1s) max %.2f, lowest %.3f..%.3f, toe-lowest %.3f..%.3f"
              % (os.path.basename(p), m["toe_sliding"], m["ankle_sliding"], m["max_channel_step_deg"],
                 m["root_height"].min(), m["root_height"].max(),
                 m["speed_1s"].max() if len(m["speed_1s"]) else 0, m["lowest"].min(), m["lowest"].max(),
                 m["toe_lowest"].min(), m["toe_lowest"].max()))
