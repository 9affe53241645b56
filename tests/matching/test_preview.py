#!/usr/bin/env python3
"""Tests of blender_scripts/preview_playlist.py.

Usage: test_preview.py SOURCE_DIR plain
       test_preview.py SOURCE_DIR twin WORKDIR            (the sbmpd module on PYTHONPATH)
       test_preview.py SOURCE_DIR blender SBMPD WORKDIR   (exit 77 when Blender is missing)

plain: the Blender-free functions (alignment, timeline and blending, transforms, PC2) with the
system Python. twin: the preview's alignment against the core's (`import sbmpd`). blender: a synthetic clip composed with `sbmpd compose` and rendered as a stick
figure to a small MP4.
"""

import json
import math
import os
import shutil
import struct
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "harness"))
from sbmpd_harness.testing import check  # noqa: E402


def rot(theta):
    m = np.eye(4)
    c, s = math.cos(theta), math.sin(theta)
    m[:2, :2] = [[c, -s], [s, c]]
    return m


def plain(pp):
    rng = np.random.default_rng(7)
    # Alignment recovers a known yaw and floor shift, and beats a brute-force search over theta.
    b = rng.normal(size=(25, 3))
    truth = rot(0.8)
    truth[:2, 3] = [1.5, -0.25]
    a = pp.apply(truth, b)
    m = pp.yaw_alignment(a, b)
    check(np.abs(pp.apply(m, b) - a).max() < 1e-9, "alignment maps b onto a")
    a_noisy = a + rng.normal(scale=0.02, size=a.shape)
    m = pp.yaw_alignment(a_noisy, b)
    best = m
    # The fit is the core's weighted one (the study's joint weights, weighted centroids).
    w, _ = pp.study_alignment()
    check(not np.all(w == w[0]), "the study's joint weights are not uniform (sbmpd.toml body-surface)")
    cost = lambda mm: np.sum(w * np.sum((pp.apply(mm, b)[:, :2] - a_noisy[:, :2]) ** 2, axis=1))
    ca, cb = (w @ a_noisy[:, :2]) / w.sum(), (w @ b[:, :2]) / w.sum()
    beaten = []
    for th in np.linspace(-math.pi, math.pi, 3601):
        r = rot(th)
        r[:2, 3] = ca - r[:2, :2] @ cb
        if cost(r) < cost(best) - 1e-9:
            beaten.append(th)
    check(not beaten, f"no theta of a brute-force search beats the closed form ({beaten[:3]})")
    ma, mb = a_noisy[:, :2].mean(0), b[:, :2].mean(0)
    (x, y), (xp, yp) = (a_noisy[:, :2] - ma).T, (b[:, :2] - mb).T
    unweighted = rot(math.atan2(np.sum(y * xp - x * yp), np.sum(x * xp + y * yp)))
    unweighted[:2, 3] = ma - unweighted[:2, :2] @ mb
    check(cost(unweighted) > cost(best), "the unweighted fit is worse under the study's weights")
    b_missing = b.copy()
    b_missing[3] = np.nan
    check(np.abs(pp.apply(pp.yaw_alignment(a, b_missing), b) - a).max() < 1e-9, "NaN joints ignored")
    # The core's minimum of joints shared (sbmpd.toml similarity.min_common_joints = 10): identity below it.
    _, min_common = pp.study_alignment()
    check(min_common == 10, f"min_common_joints {min_common} from sbmpd.toml")
    few = b.copy()
    few[min_common:] = np.nan
    check(np.abs(pp.apply(pp.yaw_alignment(a, few), b) - a).max() < 1e-9, f"{min_common} shared joints align")
    few[min_common - 1] = np.nan
    check(np.array_equal(pp.yaw_alignment(a, few), np.eye(4)), f"{min_common - 1} shared joints: identity")

    # Timeline: two entries joined by a cut with margins 2 (in) and 3 (out).
    playlist = {"entries": [
        {"clip": "A", "first": 10, "last": 19, "transition": "start", "blend_in": 0, "blend_out": 3},
        {"clip": "B", "first": 5, "last": 14, "transition": "cut", "cut": {"from_frame": 19, "to_frame": 4, "cost": 0.1},
         "blend_in": 2, "blend_out": 0}]}
    tl = pp.build_timeline(playlist)
    check(len(tl) == 20, "one output frame per played frame")
    for t, sources in enumerate(tl):
        check(abs(sum(w for w, *_ in sources) - 1) < 1e-12, "weights sum to 1")
    check(tl[7] == [(1.0, 0, "A", 17)] and tl[13] == [(1.0, 1, "B", 8)], "outside the window: one source")
    window = tl[8:13]  # cut at output frame 10: 2 frames before, 3 after
    check(all(len(s) == 2 for s in window), "crossfade window of 5 frames")
    check([s[0][3] for s in window] == [18, 19, 20, 21, 22], "A continues past its last frame")
    check([s[1][3] for s in window] == [3, 4, 5, 6, 7], "B starts before its first frame")
    wb = [s[1][0] for s in window]
    check(all(x < y for x, y in zip(wb, wb[1:])) and 0 < wb[0] and wb[-1] < 1, "B's weight rises")
    for e in playlist["entries"]:
        e["blend_in"] = e["blend_out"] = 0
    check(all(len(s) == 1 for s in pp.build_timeline(playlist)), "no margins, no blend")

    # Transforms: B is A turned by 30 deg and moved; after the cut the output continues in A's frame.
    frames = 30
    a_clip = rng.normal(size=(frames, 25, 3)) + np.linspace(0, 3, frames)[:, None, None] * np.array([1, 0, 0])
    move = rot(math.radians(30))
    move[:2, 3] = [4.0, 2.0]
    b_clip = pp.apply(move, a_clip)
    playlist = {"entries": [
        {"clip": "A", "first": 0, "last": 12, "transition": "start"},
        {"clip": "B", "first": 13, "last": 29, "transition": "cut", "cut": {"from_frame": 12, "to_frame": 12, "cost": 0}}]}
    tr = pp.entry_transforms(playlist, {"A": a_clip, "B": b_clip})
    out = pp.compose_points(pp.build_timeline(playlist), {"A": a_clip, "B": b_clip}, tr)
    check(np.abs(out - a_clip).max() < 1e-9, "the composed output is A itself, seamless")

    # PC2 header and data.
    path = os.path.join(os.environ.get("TMPDIR", "/tmp"), f"preview_test_{os.getpid()}.pc2")
    pts = rng.normal(size=(4, 6, 3))
    pp.write_pc2(path, pts)
    with open(path, "rb") as f:
        data = f.read()
    os.remove(path)
    check(data[:12] == b"POINTCACHE2\0", "PC2 signature")
    check(struct.unpack("<iiffi", data[12:32]) == (1, 6, 0.0, 1.0, 4), "PC2 header")
    check(np.allclose(np.frombuffer(data[32:], "<f4").reshape(4, 6, 3), pts, atol=1e-6), "PC2 points")
    filled = pp.fill_missing_joints(np.where(np.arange(25)[None, :, None] == 4, np.nan, a_clip))
    check(np.isfinite(filled).all() and np.allclose(filled[:, 4], a_clip[:, 3]), "missing wrist takes the elbow")


def twin(pp, work):
    """The preview's alignment is the core's: for random pose pairs, the weighted distance after
    pp.yaw_alignment equals `sbmpd.similarity`'s S (window 0: no temporal filter) to 1e-9 relative,
    with missing joints, with each built-in weight set and a --config file, and the pairs the core
    leaves undefined (fewer than min_common_joints shared) are the ones the preview leaves unaligned."""
    import sbmpd

    rng = np.random.default_rng(11)

    def distance(a, b, alignment):
        w, min_common = alignment
        ok = np.isfinite(a[:, 0]) & np.isfinite(b[:, 0])
        if ok.sum() < min_common:
            return math.nan if np.array_equal(pp.yaw_alignment(a, b, alignment), np.eye(4)) else -1.0
        d = np.linalg.norm(a[ok] - pp.apply(pp.yaw_alignment(a, b, alignment), b[ok]), axis=1)
        return 25 * np.sum(w[ok] * d) / np.sum(w[ok])

    def compare(a, b, alignment, overrides, rtol, what, incomplete=True):
        s, _ = sbmpd.similarity(a, b, overrides={"similarity": dict(overrides, window_m=0)})
        t = np.array([[distance(x, y, alignment) for y in b] for x in a])
        check(not (t == -1.0).any(), f"{what}: the pairs below min_common_joints are left unaligned (identity)")
        check(np.array_equal(np.isnan(s), np.isnan(t)), f"{what}: undefined where the core's S is")
        defined = ~np.isnan(s)
        check(defined.sum() >= s.size // 4, f"{what}: a quarter of the pairs defined ({defined.sum()} of {s.size})")
        if incomplete:
            check(not defined.all(), f"{what}: some pairs undefined ({s.size - defined.sum()})")
        else:
            check(defined.all(), f"{what}: complete poses are all defined")
        err = np.max(np.abs(t - s)[defined] / np.abs(s)[defined])
        check(err < rtol, f"{what}: relative difference {err:.3g} < {rtol:g}")

    # Poses turned and shifted, so the alignment matters; every frame misses 1 to 16 joints (the core
    # computes such pairs with its double-precision AlignedDistance, which the preview twins).
    a = rng.normal(scale=0.5, size=(24, 25, 3))
    b = pp.apply(rot(2.0) @ np.array([[1, 0, 0, 0.7], [0, 1, 0, -1.2], [0, 0, 1, 0], [0, 0, 0, 1.0]]), a[::-1])
    b = b + rng.normal(scale=0.1, size=b.shape)
    for x in (a, b):
        for f in range(len(x)):
            x[f, rng.choice(25, size=int(rng.integers(1, 17)), replace=False)] = np.nan
    for name in ("body-surface", "uniform", "segment-mass"):
        _, min_common = pp.study_alignment()
        compare(a, b, (pp.sbmpd_alignment.relative_joint_weights(name), min_common), {"joint_weights": name}, 1e-9,
                f"missing joints, weights {name}")
    compare(a, b, pp.study_alignment(), {}, 1e-9, "the study config's alignment")
    config = os.path.join(work, "study.toml")
    with open(config, "w") as f:
        f.write('[similarity]\njoint_weights = "segment-mass"\nmin_common_joints = 14\n')
    compare(a, b, pp.study_alignment(config), {"joint_weights": "segment-mass", "min_common_joints": 14}, 1e-9,
            "--config's weights and minimum")
    # Complete poses: the core's vectorised float kernel (measured 1.3e-7 and 3.1e-7 relative on two draws; 1e-5 leaves 30x).
    full_a = rng.normal(scale=0.5, size=(8, 25, 3))
    full_b = pp.apply(rot(-1.0), full_a + rng.normal(scale=0.1, size=full_a.shape))
    compare(full_a, full_b, pp.study_alignment(), {}, 1e-5, "complete poses (float kernel)", incomplete=False)


def mp4_video(path):
    """(frames, seconds) of the first track of an MP4: the sample counts of its stts box and the
    duration / timescale of its mdhd box."""
    with open(path, "rb") as f:
        data = f.read()

    def box(path_, start=0, end=len(data)):
        while start < end:
            size, kind = struct.unpack(">I4s", data[start:start + 8])
            head = 8
            if size == 1:
                size, head = struct.unpack(">Q", data[start + 8:start + 16])[0], 16
            size = size or end - start
            if kind.decode("latin-1") == path_[0]:
                return (start + head, start + size) if len(path_) == 1 else box(path_[1:], start + head, start + size)
            start += size
        raise AssertionError(f"{path}: no {path_[0]} box")

    s, _ = box(["moov", "trak", "mdia", "minf", "stbl", "stts"])
    entries = struct.unpack(">I", data[s + 4:s + 8])[0]
    frames = sum(struct.unpack(">I", data[s + 8 + 8 * i:s + 12 + 8 * i])[0] for i in range(entries))
    s, _ = box(["moov", "trak", "mdia", "mdhd"])
    if data[s] == 1:
        timescale, duration = struct.unpack(">IQ", data[s + 20:s + 32])
    else:
        timescale, duration = struct.unpack(">II", data[s + 12:s + 20])
    return frames, duration / timescale


def blender(pp_module, source, sbmpd, work):
    exe = shutil.which("blender")
    if not exe:
        print("skipped: no blender")
        return 77
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    cap = os.path.join(work, "cap")
    # A walk without standing frames, so that the cut falls inside the motion (S of centimetres).
    subprocess.run([sbmpd, "synth", "-o", cap, "--frames", "60", "--stand-frames", "0", "--cameras", "2"], check=True,
                   capture_output=True)
    clips = os.path.join(work, "clips.json")
    with open(clips, "w") as f:
        json.dump({"fps": 30, "clips": [{"name": "walk", "skeleton": "cap/landmarks.csv"}]}, f)
    playlist = os.path.join(work, "pl.json")
    subprocess.run([sbmpd, "compose", "--clips", clips, "--script", "walk(>=3s)", "-o", playlist], check=True,
                   capture_output=True)
    with open(playlist) as f:
        pl = json.load(f)
    check(pl["cuts"] >= 1, "the 2 s clip needs a loop to last 3 s")
    out = os.path.join(work, "preview.mp4")
    p = subprocess.run([exe, "-b", "--factory-startup", "--python-exit-code", "1", "-P",
                        os.path.join(source, "blender_scripts", "preview_playlist.py"), "--",
                        "--playlist", playlist, "--clips", clips, "--out", out, "--size", "160x90"],
                       capture_output=True, text=True)
    check(p.returncode == 0, "preview exits 0" + ("" if p.returncode == 0 else f":\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}"))
    check(f"{pl['total_frames']} frames (skeleton)" in p.stdout, "stick figure mode, every frame")
    with open(out, "rb") as f:
        head = f.read(12)
    check(head[4:8] == b"ftyp" and os.path.getsize(out) > 2000, "an MP4 was written")
    frames, seconds = mp4_video(out)
    check(frames == pl["total_frames"], f"the MP4 has the playlist's {pl['total_frames']} frames ({frames})")
    check(abs(seconds - pl["total_frames"] / pl["fps"]) < 1e-9 and abs(seconds - pl["duration_s"]) < 1e-9,
          f"the MP4 lasts the playlist's {pl['duration_s']} s ({seconds} s)")
    # At every cut, the poses the preview places (A at from_frame, B at to_frame, each moved by its
    # entry's transform) are as far apart as the core's aligned distance S(from, to) says: the
    # weighted distance in the preview's world equals `sbmpd similarity --window 0` (the core's float
    # kernel on these complete poses: measured 4.9e-7 m off at S = 0.041 m, checked to 1e-5 m).
    s_path = os.path.join(work, "S.npy")
    subprocess.run([sbmpd, "similarity", os.path.join(cap, "landmarks.csv"), "--window", "0", "-o", s_path], check=True,
                   capture_output=True)
    S = np.load(s_path)
    skeletons = {"walk": pp_module.read_skeleton_csv(os.path.join(cap, "landmarks.csv"))}
    transforms = pp_module.entry_transforms(pl, skeletons)
    weights, _ = pp_module.study_alignment()
    entries = pl["entries"]
    worst, smallest = 0.0, math.inf
    for k, e in enumerate(entries[1:], start=1):
        cut = e["cut"]
        a = pp_module.apply(transforms[k - 1], skeletons[entries[k - 1]["clip"]][cut["from_frame"]])
        b = pp_module.apply(transforms[k], skeletons[e["clip"]][cut["to_frame"]])
        placed = 25 * np.sum(weights * np.linalg.norm(a - b, axis=1)) / np.sum(weights)
        core = S[cut["from_frame"], cut["to_frame"]]
        worst, smallest = max(worst, abs(placed - core)), min(smallest, core)
    check(smallest > 1e-3, f"the cuts join moving poses (S >= {smallest:.4f} m)")
    check(worst < 1e-5, f"{pl['cuts']} cut(s): the placed poses' distance is the core's S (worst {worst:.2g} m off)")
    check(not [n for n in os.listdir(work) if n.startswith(".preview-")], "no temporary folder left")
    # A bad playlist: one-line error, exit 1, no output.
    bad = os.path.join(work, "bad.json")
    with open(bad, "w") as f:
        json.dump({"format": "other"}, f)
    p = subprocess.run([exe, "-b", "--factory-startup", "--python-exit-code", "1", "-P",
                        os.path.join(source, "blender_scripts", "preview_playlist.py"), "--",
                        "--playlist", bad, "--clips", clips, "--out", os.path.join(work, "never.mp4")],
                       capture_output=True, text=True)
    check(p.returncode == 1 and "preview_playlist: error:" in p.stderr, "bad playlist reported")
    check(not os.path.exists(os.path.join(work, "never.mp4")), "no output after a failure")
    return 0


def main(argv):
    source = argv[1]
    sys.path.insert(0, os.path.join(source, "blender_scripts"))
    import preview_playlist as pp
    if argv[2] == "plain":
        plain(pp)
        print("preview plain: ok")
        return 0
    if argv[2] == "twin":
        os.makedirs(argv[3], exist_ok=True)
        twin(pp, argv[3])
        print("preview twin: ok")
        return 0
    rc = blender(pp, source, argv[3], argv[4])
    if rc == 0:
        print("preview blender: ok")
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv))
