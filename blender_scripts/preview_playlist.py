"""Renders a playlist (`sbmpd compose -o`) to a low-resolution H.264 MP4, so a person can judge the cuts.

    blender -b --factory-startup --python-exit-code 1 -P blender_scripts/preview_playlist.py -- \
        --playlist PLAYLIST.json --clips CLIPS.json --out preview.mp4
        [--mode auto|mesh|skeleton] [--size 480x270] [--avatar rigs/avatar.json] [--config FILE]

What is drawn: every output frame of the playlist, each clip's frames moved so that the motion
continues where the previous entry left off (at a cut A[i] -> B[j], B is turned about the up axis
and shifted on the floor so that its skeleton at frame j best matches A's at frame i: the core's
weighted closed form of method.md section 4, with the study config's similarity.joint_weights and
min_common_joints, sbmpd_alignment.py), and each cut crossfaded over its blend margins (the
blend_in frames before B's first frame and the blend_out frames after A's last frame, linearly,
vertex by vertex).
- mesh: the avatar's mesh (faces from rigs/avatar.json, the topology every export shares) with each
  clip's vertices.npy (the export folder is the folder of the clip's skeleton CSV);
- skeleton: a stick figure of the clip's BODY_25 skeleton CSV (when an export has no vertices.npy,
  e.g. a triangulated skeleton).
`auto` uses the mesh when every clip the playlist uses has a vertices.npy matching the avatar.
The animated points are written as a PC2 point cache driven by a Mesh Cache modifier, rendered with
Workbench to FFMPEG/H.264 (Debian's Blender has it). Output written under a temporary name and
renamed at the end; on failure the process exits 1 with one line "preview_playlist: error: ...".

Conventions: world metres, Z up (Blender's and the skeleton CSV's); the Blender camera looks down
its local -Z with +Y up, aimed here with a track-to constraint, so no OpenCV conversion is needed.
The plain functions (CSV reading, alignment, timeline, blending, PC2) do not need Blender and are
tested with the system Python (tests/matching/test_preview.py).
"""

import argparse
import json
import math
import os
import struct
import sys
import tempfile
from pathlib import Path

import numpy as np

SCRIPT_DIR = Path(__file__).resolve().parent
REPO = SCRIPT_DIR.parent
if str(SCRIPT_DIR) not in sys.path:
    sys.path.insert(0, str(SCRIPT_DIR))

import sbmpd_alignment  # noqa: E402  (plain numpy: the core's weighted yaw alignment)
import sbmpd_skeleton  # noqa: E402  (plain numpy: the skeleton CSV reader)

# BODY_25 bones of the stick figure (joint index pairs, OpenPose order).
BODY25_BONES = [(1, 0), (1, 2), (2, 3), (3, 4), (1, 5), (5, 6), (6, 7), (1, 8), (8, 9), (9, 10), (10, 11),
                (8, 12), (12, 13), (13, 14), (0, 15), (15, 17), (0, 16), (16, 18), (14, 19), (19, 20),
                (14, 21), (11, 22), (22, 23), (11, 24)]
BODY25_PARENT = {child: parent for parent, child in BODY25_BONES}


class PreviewError(Exception):
    pass


# ---------------------------------------------------------------------------------------------
# Plain functions (no Blender)

def read_skeleton_csv(path):
    """Skeleton CSV (docs/formats.md; sbmpd_skeleton.read_skeleton, the reader the harness uses)
    -> (F, 25, 3) float array, NaN where a joint is missing. PreviewError naming the file when it
    has no frames (a wrong header or a bad row: sbmpd_skeleton.SkeletonError, naming file and line)."""
    joints = sbmpd_skeleton.read_skeleton(path).joints
    if not len(joints):
        raise PreviewError(f"{path}: no frames")
    return joints


def study_alignment(config=None):
    """(relative joint weights (25,), min_common_joints) of the study config (sbmpd.toml's
    [similarity], with --config FILE's laid over): the settings the core aligns frames with."""
    spec, min_common = sbmpd_alignment.similarity_settings(config)
    return sbmpd_alignment.relative_joint_weights(spec), min_common


def yaw_alignment(points_a, points_b, alignment=None):
    """The rotation about Z and floor translation that best map points_b onto points_a: the core's
    weighted closed form (core/similarity/alignment.cc, method.md section 4; the numpy twin
    sbmpd_alignment.align_yaw) with `alignment` = (weights, min_common) (default: the study
    config's, study_alignment()). Returns a 4x4 matrix a_from_b. Joints missing (NaN) in either are
    ignored; identity where the core's alignment is undefined (fewer than min_common joints shared)."""
    weights, min_common = alignment if alignment is not None else study_alignment()
    return sbmpd_alignment.alignment_matrix(sbmpd_alignment.align_yaw(points_a, points_b, weights, min_common))


def apply(matrix, points):
    """Applies a 4x4 transform to (..., 3) points."""
    p = np.asarray(points, float)
    return p @ matrix[:3, :3].T + matrix[:3, 3]


def entry_transforms(playlist, skeletons, alignment=None):
    """world_from_clip for every entry: identity for the first; at a cut, the previous entry's
    transform composed with the alignment (yaw_alignment) of B's skeleton at cut_to onto A's at
    cut_from."""
    alignment = alignment if alignment is not None else study_alignment()
    entries = playlist["entries"]
    out = []
    for k, e in enumerate(entries):
        if k == 0:
            out.append(np.eye(4))
        elif e["transition"] == "cut":
            prev = entries[k - 1]
            a = skeletons[prev["clip"]][e["cut"]["from_frame"]]
            b = skeletons[e["clip"]][e["cut"]["to_frame"]]
            out.append(out[-1] @ yaw_alignment(a, b, alignment))
        else:
            out.append(out[-1])
    return out


def build_timeline(playlist):
    """For every output frame, the weighted sources [(weight, entry_index, clip, frame), ...].
    Inside an entry one source of weight 1; around a cut from entry k-1 to k, the window of
    blend_in(k) frames before and blend_out(k-1) frames after the cut crossfades linearly from A
    (continuing past its last frame) to B (starting before its first frame). A later cut's window
    overrides an earlier one where they overlap (entries shorter than their margins)."""
    entries = playlist["entries"]
    timeline, record_in = [], []
    for k, e in enumerate(entries):
        record_in.append(len(timeline))
        for f in range(e["first"], e["last"] + 1):
            timeline.append([(1.0, k, e["clip"], f)])
    for k, e in enumerate(entries):
        if k == 0 or e["transition"] != "cut":
            continue
        prev = entries[k - 1]
        b_in, b_out = int(e.get("blend_in", 0)), int(prev.get("blend_out", 0))
        n = b_in + b_out
        if n == 0:
            continue
        r = record_in[k]
        for idx, t in enumerate(range(r - b_in, r + b_out)):
            if not 0 <= t < len(timeline):
                continue
            w = (idx + 1) / (n + 1)
            fa = prev["last"] + (t - r + 1)
            fb = e["first"] + (t - r)
            timeline[t] = [(1.0 - w, k - 1, prev["clip"], fa), (w, k, e["clip"], fb)]
    return timeline


def compose_points(timeline, per_clip_points, transforms):
    """(T, P, 3) world points of the output: each frame's weighted sources, each moved by its
    entry's transform."""
    first = next(iter(per_clip_points.values()))
    out = np.zeros((len(timeline), first.shape[1], 3))
    for t, sources in enumerate(timeline):
        for w, k, clip, f in sources:
            pts = per_clip_points[clip]
            f = min(max(f, 0), len(pts) - 1)
            out[t] += w * apply(transforms[k], pts[f])
    return out


def fill_missing_joints(skeleton):
    """Stick-figure points without NaN: a missing joint takes its parent's position (the neck's
    for the root chain), then the previous frame's; fully missing frames repeat the last one."""
    s = np.array(skeleton, float)
    order = [1, 0, 2, 5, 8, 15, 16, 3, 6, 9, 12, 17, 18, 4, 7, 10, 13, 11, 14, 19, 20, 21, 22, 23, 24]
    for f in range(len(s)):
        for j in order:
            if not np.isfinite(s[f, j]).all():
                p = BODY25_PARENT.get(j)
                if p is not None and np.isfinite(s[f, p]).all():
                    s[f, j] = s[f, p]
                elif f > 0:
                    s[f, j] = s[f - 1, j]
        if not np.isfinite(s[f]).all():
            good = np.isfinite(s[f]).all(axis=1)
            s[f, ~good] = s[f, good].mean(axis=0) if good.any() else (s[f - 1, ~good] if f > 0 else 0.0)
    return np.nan_to_num(s)


def write_pc2(path, points):
    """A PC2 point cache (Blender's Mesh Cache modifier): header 'POINTCACHE2\\0', version 1,
    point count, start frame 0, sample rate 1, sample count; then float32 x y z per point."""
    pts = np.asarray(points, np.float32)
    with open(path, "wb") as f:
        f.write(b"POINTCACHE2\0")
        f.write(struct.pack("<iiffi", 1, pts.shape[1], 0.0, 1.0, pts.shape[0]))
        f.write(pts.astype("<f4").tobytes())


def clip_sources(clips_json_path):
    """Clip set JSON -> {name: {"skeleton": path, "folder": path}} (paths relative to the JSON)."""
    with open(clips_json_path) as f:
        j = json.load(f)
    base = Path(clips_json_path).resolve().parent
    out = {}
    for c in j.get("clips", []):
        if "skeleton" not in c:
            raise PreviewError(f"{clips_json_path}: clip '{c.get('name')}' has no skeleton CSV")
        sk = Path(c["skeleton"])
        sk = sk if sk.is_absolute() else base / sk
        out[c["name"]] = {"skeleton": sk, "folder": sk.parent}
    return out


def prepare(playlist, sources, mode, avatar_path, config=None):
    """Loads what the playlist uses and returns (mode, points (T, P, 3), faces or edges)."""
    used = sorted({e["clip"] for e in playlist["entries"]})
    missing = [c for c in used if c not in sources]
    if missing:
        raise PreviewError(f"the clip set has no clip named {', '.join(missing)}")
    skeletons = {c: read_skeleton_csv(sources[c]["skeleton"]) for c in used}
    faces = None
    if mode in ("auto", "mesh"):
        have = all((sources[c]["folder"] / "vertices.npy").exists() for c in used)
        if have:
            import sbmpd_avatar  # plain numpy: faces of the shared topology
            av = sbmpd_avatar.load_avatar(avatar_path)
            verts = {c: np.load(sources[c]["folder"] / "vertices.npy", mmap_mode="r") for c in used}
            if all(v.ndim == 3 and v.shape[1] == len(av.vertices) for v in verts.values()):
                faces = av.faces
        if faces is None and mode == "mesh":
            raise PreviewError("mesh mode: a clip lacks vertices.npy matching the avatar (" + str(avatar_path) + ")")
    transforms = entry_transforms(playlist, skeletons, study_alignment(config))
    timeline = build_timeline(playlist)
    if faces is not None:
        for c in used:
            if len(verts[c]) != len(skeletons[c]):
                raise PreviewError(f"clip '{c}': vertices.npy has {len(verts[c])} frames, the skeleton {len(skeletons[c])}")
        return "mesh", compose_points(timeline, verts, transforms), faces
    filled = {c: fill_missing_joints(s) for c, s in skeletons.items()}
    return "skeleton", compose_points(timeline, filled, transforms), BODY25_BONES


# ---------------------------------------------------------------------------------------------
# Blender scene

def render(points, topology, mode, fps, size, out_path, still=None):
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    tmpdir = Path(tempfile.mkdtemp(prefix=".preview-", dir=str(Path(out_path).resolve().parent)))
    try:
        pc2 = tmpdir / "points.pc2"
        write_pc2(pc2, points)
        mesh = bpy.data.meshes.new("preview")
        if mode == "mesh":
            mesh.from_pydata(points[0].tolist(), [], topology)
        else:
            mesh.from_pydata(points[0].tolist(), [list(e) for e in topology], [])
        mesh.update()
        obj = bpy.data.objects.new("preview", mesh)
        scene.collection.objects.link(obj)
        cache = obj.modifiers.new("playlist", "MESH_CACHE")
        cache.cache_format = "PC2"
        cache.filepath = str(pc2)
        cache.frame_start = 0.0
        cache.forward_axis = "POS_Y"
        cache.up_axis = "POS_Z"
        if mode == "skeleton":
            obj.modifiers.new("skin", "SKIN")
            for v in mesh.skin_vertices[0].data:
                v.radius = (0.025, 0.025)
            mesh.skin_vertices[0].data[8].use_root = True
            obj.modifiers.new("smooth", "SUBSURF").levels = 1

        avatar_mat = bpy.data.materials.new("avatar")
        avatar_mat.diffuse_color = (0.85, 0.45, 0.15, 1.0)
        mesh.materials.append(avatar_mat)

        # A checker floor of 1 m tiles under the whole path, so the motion over the floor shows.
        lo, hi = points.reshape(-1, 3).min(axis=0), points.reshape(-1, 3).max(axis=0)
        x0, x1 = int(math.floor(lo[0])) - 3, int(math.ceil(hi[0])) + 3
        y0, y1 = int(math.floor(lo[1])) - 3, int(math.ceil(hi[1])) + 3
        fverts, ffaces, fmat = [], [], []
        for i in range(x0, x1):
            for j in range(y0, y1):
                n = len(fverts)
                fverts += [(i, j, 0.0), (i + 1, j, 0.0), (i + 1, j + 1, 0.0), (i, j + 1, 0.0)]
                ffaces.append((n, n + 1, n + 2, n + 3))
                fmat.append((i + j) % 2)
        floor_mesh = bpy.data.meshes.new("floor")
        floor_mesh.from_pydata(fverts, [], ffaces)
        for colour in ((0.55, 0.55, 0.55, 1.0), (0.75, 0.75, 0.75, 1.0)):
            m = bpy.data.materials.new("floor")
            m.diffuse_color = colour
            floor_mesh.materials.append(m)
        floor_mesh.polygons.foreach_set("material_index", fmat)
        floor_mesh.update()
        scene.collection.objects.link(bpy.data.objects.new("floor", floor_mesh))
        world = bpy.data.worlds.new("world")
        world.color = (0.9, 0.9, 0.92)
        scene.world = world

        # The camera follows the performer (centre of its points, smoothed over ~1 s) from a fixed
        # offset: side and above, 4.5 m away.
        centres = points.mean(axis=1)
        half = max(1, int(round(fps / 2)))
        kernel = np.ones(2 * half + 1) / (2 * half + 1)
        padded = np.pad(centres, ((half, half), (0, 0)), mode="edge")
        smooth = np.stack([np.convolve(padded[:, a], kernel, mode="valid") for a in range(3)], axis=1)
        target = bpy.data.objects.new("target", None)
        scene.collection.objects.link(target)
        cam_data = bpy.data.cameras.new("camera")
        cam_data.lens = 35
        cam = bpy.data.objects.new("camera", cam_data)
        scene.collection.objects.link(cam)
        offset = np.array([2.2, -3.8, 1.2])
        for t, c in enumerate(smooth):
            target.location = (c[0], c[1], 0.9)
            target.keyframe_insert("location", frame=t)
            cam.location = (c[0] + offset[0], c[1] + offset[1], 0.9 + offset[2])
            cam.keyframe_insert("location", frame=t)
        track = cam.constraints.new("TRACK_TO")
        track.target = target
        track.track_axis = "TRACK_NEGATIVE_Z"
        track.up_axis = "UP_Y"
        scene.camera = cam

        scene.render.engine = "BLENDER_WORKBENCH"
        scene.display.render_aa = "FXAA"  # one sample per frame: a preview, not a final render
        scene.display.shading.light = "STUDIO"
        scene.display.shading.color_type = "MATERIAL"
        w, h = size
        scene.render.resolution_x, scene.render.resolution_y = w, h
        scene.render.resolution_percentage = 100
        scene.render.fps = int(round(fps))
        scene.render.fps_base = scene.render.fps / fps
        scene.frame_start, scene.frame_end = 0, len(points) - 1
        if still is not None:  # one frame as PNG (checking the framing without a video player)
            scene.frame_set(min(max(still, 0), len(points) - 1))
            scene.render.image_settings.file_format = "PNG"
            scene.render.filepath = str(tmpdir / "still.png")
            bpy.ops.render.render(write_still=True)
            os.replace(tmpdir / "still.png", out_path)
            return
        scene.render.image_settings.file_format = "FFMPEG"
        scene.render.ffmpeg.format = "MPEG4"
        scene.render.ffmpeg.codec = "H264"
        scene.render.ffmpeg.constant_rate_factor = "MEDIUM"
        scene.render.ffmpeg.audio_codec = "NONE"
        scene.render.filepath = str(tmpdir / "render_")
        bpy.ops.render.render(animation=True)
        made = sorted(p for p in tmpdir.iterdir() if p.suffix == ".mp4")
        if not made:
            raise PreviewError("Blender wrote no MP4 (is FFMPEG/H.264 available in this Blender?)")
        os.replace(made[0], out_path)
    finally:
        for p in tmpdir.iterdir():
            p.unlink()
        tmpdir.rmdir()


def main(argv):
    ap = argparse.ArgumentParser(prog="preview_playlist", description=__doc__.split("\n")[0])
    ap.add_argument("--playlist", required=True, help="playlist JSON (sbmpd compose -o)")
    ap.add_argument("--clips", required=True, help="the clip set JSON the playlist was composed from")
    ap.add_argument("--out", required=True, help="output MP4")
    ap.add_argument("--mode", choices=["auto", "mesh", "skeleton"], default="auto")
    ap.add_argument("--size", default="480x270", help="WxH pixels")
    ap.add_argument("--still", type=int, default=None, help="render only output frame N, as a PNG, to --out")
    ap.add_argument("--avatar", default=str(REPO / "rigs" / "avatar.json"), help="avatar description (mesh faces)")
    ap.add_argument("--config", metavar="FILE", default=None,
                    help="study config whose [similarity] joint_weights and min_common_joints (over sbmpd.toml's) "
                         "align the cuts, as the playlist was composed with")
    args = ap.parse_args(argv)
    try:
        try:
            w, h = (int(v) for v in args.size.lower().split("x"))
        except ValueError:
            raise PreviewError(f"--size: expected WxH, got '{args.size}'")
        with open(args.playlist) as f:
            playlist = json.load(f)
        if playlist.get("format") != "sbmpd-playlist":
            raise PreviewError(f"{args.playlist}: not an sbmpd playlist")
        if not playlist.get("entries"):
            raise PreviewError(f"{args.playlist}: no entries")
        mode, points, topology = prepare(playlist, clip_sources(args.clips), args.mode, args.avatar, args.config)
        render(points, topology, mode, float(playlist["fps"]), (w + w % 2, h + h % 2), args.out, args.still)
        print(f"preview_playlist: {len(points)} frames ({mode}) -> {args.out}")
        return 0
    except (PreviewError, OSError, ValueError, KeyError, json.JSONDecodeError) as e:
        print(f"preview_playlist: error: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    sys.exit(main(argv))
