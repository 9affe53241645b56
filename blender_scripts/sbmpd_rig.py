"""The capture rig as plain data and math (no Blender needed): camera poses from the rig file,
the --cameras subset rule, the calibration TOML writer, and the Blender camera conversion.

Conventions, stated once here:
- World: metres, right-handed, Z up; floor z = 0.
- OpenCV camera (what calibration.toml holds): x_cam = R @ X_world + t (`cam_from_world`),
  looks down +Z, +Y down; pixel origin top-left, pixel centres at integers, so an unshifted
  lens has cx = W/2 - 0.5.
- Blender camera: looks down -Z, +Y up. R_blendercam_from_world = diag(1,-1,-1) @ R_cv.
"""

import json
import math
import os

import numpy as np

FLIP_CV_BLENDER = np.diag([1.0, -1.0, -1.0])


class RigCamera:
    """One camera: name, index in the rig, image size, intrinsics and the OpenCV pose."""

    def __init__(self, name, index, width, height, K, dist, R, t, group, level):
        self.name = name
        self.index = index
        self.width = width
        self.height = height
        self.K = K              # 3x3
        self.dist = dist        # [k1, k2, p1, p2] (+ optional k3)
        self.R = R              # cam_from_world rotation (OpenCV)
        self.t = t              # cam_from_world translation
        self.group = group      # "tower<k>" or "overhead"
        self.level = level      # height level on the tower, or overhead position index

    @property
    def centre(self):
        """Camera centre in world coordinates, o = -R^T t."""
        return -self.R.T @ self.t


def look_at_cam_from_world(position, aim_point, up_hint_straight_down=(0.0, 1.0, 0.0)):
    """OpenCV rotation R (cam_from_world) of a camera at `position` looking at `aim_point`
    with the world's +Z up in the image. When the view is (nearly) parallel to Z, where 'up' is
    undefined, `up_hint_straight_down` (a world direction) takes the place of world Z.
    Rows of R are the camera's x (image right), y (image down) and z (viewing) axes in world."""
    z = np.asarray(aim_point, float) - np.asarray(position, float)
    n = np.linalg.norm(z)
    if n < 1e-12:
        raise ValueError("camera aim point equals its position")
    z /= n
    up = np.array([0.0, 0.0, 1.0])
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-6:
        x = np.cross(z, np.asarray(up_hint_straight_down, float))
        if np.linalg.norm(x) < 1e-6:
            raise ValueError("up hint is parallel to the viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z])


def load_rig(path):
    """Reads a rig file and returns (rig dict, [RigCamera]). Either a layout file
    (rigs/studio53.json) or any calibration TOML of the core's format (cameras taken as they are,
    in file order)."""
    if str(path).endswith(".toml"):
        return load_calibration_rig(path)
    with open(path) as f:
        rig = json.load(f)
    W, H = (int(v) for v in rig["image_size"])
    fx = (W / 2.0) / math.tan(math.radians(rig["horizontal_fov_deg"]) / 2.0)
    K = np.array([[fx, 0.0, W / 2.0 - 0.5], [0.0, fx, H / 2.0 - 0.5], [0.0, 0.0, 1.0]])
    dist = [float(v) for v in rig.get("distortions", [0, 0, 0, 0])]
    hint = rig.get("up_hint_when_looking_straight_down", [0.0, 1.0, 0.0])
    fmt = rig.get("name_format", "cam_{index:02d}")
    cams = []

    def add(position, aim, group, level):
        R = look_at_cam_from_world(position, aim, hint)
        t = -R @ np.asarray(position, float)
        i = len(cams)
        cams.append(RigCamera(fmt.format(index=i), i, W, H, K.copy(), list(dist), R, t, group, level))

    tw = rig["towers"]
    for k in range(tw["count"]):
        a = math.radians(tw["first_angle_deg"] + 360.0 * k / tw["count"])
        for lvl, h in enumerate(tw["heights_m"]):
            pos = [tw["radius_m"] * math.cos(a), tw["radius_m"] * math.sin(a), h]
            add(pos, tw["aim_point"], f"tower{k}", lvl)
    for k, oh in enumerate(rig.get("overhead", [])):
        add(oh["position"], oh["aim_point"], "overhead", k)
    return rig, cams


def load_calibration_rig(path):
    """A rig from a calibration TOML: every camera as written (intrinsics, distortion, pose)."""
    with open(path) as f:
        text = f.read()
    cams = []
    for i, c in enumerate(parse_calibration_toml(text)):
        w, h = (int(round(v)) for v in c["size"])
        cams.append(RigCamera(c["name"], i, w, h, c["K"], [float(v) for v in c["dist"]], c["R"], c["t"],
                              "calibration", i))
    if not cams:
        raise ValueError("no cameras")
    rig = {"name": os.path.splitext(os.path.basename(str(path)))[0], "sensor_width_mm": 36.0,
           "subset": {"rule": "--cameras N keeps the cameras at file positions round(k * M / N), k = 0..N-1"}}
    return rig, cams


def select_cameras(rig, cams, n):
    """The --cameras N subset (rule in the rig file's "subset" section); returns cameras in rig
    order. n = None or n >= len(cams) keeps all."""
    if n is None or n >= len(cams):
        return list(cams)
    if n <= 0:
        raise ValueError("--cameras must be positive")
    if "towers" not in rig:
        M = len(cams)
        return [cams[int(math.floor(k * M / n + 0.5)) % M] for k in range(n)]
    sub = rig["subset"]
    towers = [c for c in cams if c.group != "overhead"]
    overhead = [c for c in cams if c.group == "overhead"]
    n_over = min(len(overhead), int(math.floor(n * len(overhead) / len(cams) + 0.5)))
    n_tower = n - n_over
    by_tower_level = {(c.group, c.level): c for c in towers}
    n_towers, n_levels = rig["towers"]["count"], len(rig["towers"]["heights_m"])
    seq = []
    for r in range(n_levels):
        for i, tw in enumerate(sub["tower_order"]):
            seq.append(by_tower_level[(f"tower{tw}", sub["level_order"][(r + i) % n_levels])])
    assert len({c.index for c in seq}) == n_towers * n_levels
    chosen = seq[:n_tower] + [overhead[k] for k in sub["overhead_order"][:n_over]]
    return sorted(chosen, key=lambda c: c.index)


def rodrigues_from_rotation(R):
    """Rodrigues vector (axis * angle) of a rotation matrix, accurate near 0 and near pi:
    angle = atan2(|w| / 2, (trace - 1) / 2) with w the skew part; near pi the axis comes from
    the symmetric part (R + R^T) / 2 - cos(angle) I = (1 - cos(angle)) a a^T."""
    R = np.asarray(R, float)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    s = np.linalg.norm(w) / 2.0
    c = (np.trace(R) - 1.0) / 2.0
    angle = math.atan2(s, c)
    if angle < 1e-8:
        return w / 2.0
    if c > -0.5:
        return w / (2.0 * s) * angle
    B = (R + R.T) / 2.0 - c * np.eye(3)
    k = int(np.argmax(np.diag(B)))
    axis = B[:, k] / math.sqrt(B[k, k] * (1.0 - c))
    if np.dot(axis, w) < 0:
        axis = -axis
    return axis * angle


def rotation_from_rodrigues(r):
    r = np.asarray(r, float)
    angle = np.linalg.norm(r)
    if angle < 1e-15:
        return np.eye(3)
    k = r / angle
    Kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * Kx + (1 - math.cos(angle)) * Kx @ Kx


def calibration_toml(cams):
    """The core's calibration TOML (core/camera/calibration.cc) for these cameras; floats are
    written with repr() so they round-trip exactly."""
    f = lambda v: repr(float(v))
    out = []
    for c in cams:
        r = rodrigues_from_rotation(c.R)
        out.append(f"[{c.name}]")
        out.append(f'name = "{c.name}"')
        out.append(f"size = [ {f(c.width)}, {f(c.height)}]")
        m = ", ".join("[ " + ", ".join(f(v) for v in row) + "]" for row in c.K)
        out.append(f"matrix = [ {m}]")
        out.append("distortions = [ " + ", ".join(f(v) for v in c.dist) + "]")
        out.append("rotation = [ " + ", ".join(f(v) for v in r) + "]")
        out.append("translation = [ " + ", ".join(f(v) for v in c.t) + "]")
        out.append("fisheye = false")
        out.append("")
    return "\n".join(out) + "\n"


def parse_calibration_toml(text):
    """Minimal reader of the calibration TOML written above (tests, no tomllib needed on 3.10)."""
    try:
        import tomllib
        data = tomllib.loads(text)
    except ImportError:  # pragma: no cover
        raise
    cams = []
    for key, t in data.items():
        if key == "metadata":
            continue
        R = rotation_from_rodrigues(t["rotation"])
        cams.append(dict(name=t.get("name", key), size=t["size"], K=np.array(t["matrix"], float),
                         dist=list(t["distortions"]), R=R, t=np.array(t["translation"], float)))
    return cams


def blender_matrix_world(cam):
    """4x4 world_from_blendercam matrix of a rig camera (Blender looks down -Z, +Y up)."""
    R_b = FLIP_CV_BLENDER @ cam.R          # blendercam_from_world
    M = np.eye(4)
    M[:3, :3] = R_b.T
    M[:3, 3] = cam.centre
    return M


def blender_lens_mm(cam, sensor_width_mm):
    """Focal length in mm for Blender with sensor_fit HORIZONTAL: fx = lens / sensor_w * W."""
    return cam.K[0, 0] * sensor_width_mm / cam.width
