#!/usr/bin/env python3
"""Tests of blender_scripts/preview_playlist.py.

Usage: test_preview.py SOURCE_DIR plain
       test_preview.py SOURCE_DIR blender SBMPD WORKDIR   (exit 77 when Blender is missing)

plain: the Blender-free functions (alignment, timeline and blending, transforms, PC2) with the
system Python. blender: a synthetic clip composed with `sbmpd compose` and rendered as a stick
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


def check(cond, what):
    if not cond:
        sys.exit("FAIL: " + what)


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
    cost = lambda mm: np.sum((pp.apply(mm, b)[:, :2] - a_noisy[:, :2]) ** 2)
    for th in np.linspace(-math.pi, math.pi, 3601):
        r = rot(th)
        r[:2, 3] = a_noisy[:, :2].mean(0) - r[:2, :2] @ b[:, :2].mean(0)
        check(cost(r) >= cost(best) - 1e-9, f"brute force theta {th} beats the closed form")
    b_missing = b.copy()
    b_missing[3] = np.nan
    check(np.abs(pp.apply(pp.yaw_alignment(a, b_missing), b) - a).max() < 1e-9, "NaN joints ignored")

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


def blender(source, sbmpd, work):
    exe = shutil.which("blender")
    if not exe:
        print("skipped: no blender")
        return 77
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    cap = os.path.join(work, "cap")
    subprocess.run([sbmpd, "synth", "-o", cap, "--frames", "60", "--stand-frames", "10", "--cameras", "2"], check=True,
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
    check(p.returncode == 0, f"preview failed:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    check(f"{pl['total_frames']} frames (skeleton)" in p.stdout, "stick figure mode, every frame")
    with open(out, "rb") as f:
        head = f.read(12)
    check(head[4:8] == b"ftyp" and os.path.getsize(out) > 2000, "an MP4 was written")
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
    rc = blender(source, argv[3], argv[4])
    if rc == 0:
        print("preview blender: ok")
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv))
