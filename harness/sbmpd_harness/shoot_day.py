"""A realistic long take library for the scaling benchmarks (issue 24): a shoot day of takes that
differ, built from source skeletons (any skeleton CSV or .npy array: the built-in motions' or
../shared/mocap's exported landmarks, `sbmpd synth` walks). Unlike one walk laid end to end (the
worst case, harness/bench_scaling), every take is made of 1 to 4 segments, each a random stretch of
a random source with its own

- speed (a time warp: the stretch resampled by linear interpolation, 0.8x to 1.25x),
- start angle (a turn about the vertical through the segment's first centroid),
- floor offset (within 1.5 m of the volume's centre),
- body scale (0.9 to 1.1, about the point under the centroid: heights scale from the floor),
- mirroring (with probability 0.3: reflected in a vertical plane, left and right joints swapped, as
  the keypoint model's mirror pairs say),

and every coordinate jittered (Gaussian, --jitter-m, 5 mm by default, as harness/bench_scaling's
walk): a capture is never still to the bit, while exported landmarks hold poses exactly (the
built-in motions' standing phases), which would make every held frame a tie of the cut search.

Seeded: the same sources and arguments give the same bytes. Writes to --out:
  takes/take_NNNN.npy   each take, a skeleton array (docs/formats.md) or .csv with --csv
  shoot_day.npy         every take laid end to end (a self-match of the day), unless --no-day
  clips.json            the clip set of the takes (names, skeleton paths, frames, fps 30)
  manifest.json         the seed, the arguments, the sources' hashes and every segment's parameters

Usage: harness/make_shoot_day --out DIR --hours H SOURCE... [--seed 1] [--take-seconds 20,120]
                              [--jitter-m 0.005] [--csv] [--no-day]
"""

import argparse
import json
import math
import os
import random
import sys

import numpy as np

from .atomic import write_text_atomic
from .hashing import sha256_file
from . import skeleton_io
from sbmpd_skeleton import BODY25_NAMES, KEYPOINT_MODELS_FILE  # blender_scripts/, on sys.path

FPS = 30.0
SPEED = (0.8, 1.25)
SCALE = (0.9, 1.1)
OFFSET_M = 1.5
MIRROR_P = 0.3
JITTER_M = 0.005


class ShootDayError(ValueError):
    """Arguments or sources that cannot make a shoot day; the message names the file."""


def mirror_permutation():
    """The BODY_25 index each joint takes its mirror image from (keypoint model body25's pairs)."""
    with open(KEYPOINT_MODELS_FILE) as f:
        pairs = json.load(f)["models"]["body25"]["mirror"]
    perm = list(range(len(BODY25_NAMES)))
    for a, b in pairs:
        i, j = BODY25_NAMES.index(a), BODY25_NAMES.index(b)
        perm[i], perm[j] = j, i
    return perm


def read_source(path):
    """F x 25 x 3 float64 joints of a skeleton CSV or .npy array."""
    try:
        if path.endswith(".npy"):
            a = np.load(path, allow_pickle=False)
            if a.ndim != 3 or a.shape[1:] != (25, 3):
                raise ShootDayError("%s: shape %s, expected (frames, 25, 3)" % (path, a.shape))
            return a.astype(np.float64)
        return skeleton_io.read_skeleton(path).joints
    except (OSError, ValueError) as e:
        raise ShootDayError("%s: %s" % (path, e)) from None


def warp(stretch, speed):
    """The stretch played at `speed` (frames resampled by linear interpolation; NaN stays NaN)."""
    n = len(stretch)
    out_n = max(2, int(round((n - 1) / speed)) + 1)
    t = np.linspace(0.0, n - 1.0, out_n)
    lo = np.floor(t).astype(int)
    hi = np.minimum(lo + 1, n - 1)
    f = (t - lo)[:, None, None]
    return stretch[lo] * (1 - f) + stretch[hi] * f


def place(joints, rng, perm):
    """One segment's yaw, floor offset, scale and mirroring applied; (joints, parameters)."""
    centre = np.nanmean(joints[0, :, :2], axis=0)
    if not np.all(np.isfinite(centre)):
        centre = np.zeros(2)
    mirrored = rng.random() < MIRROR_P
    yaw = rng.uniform(-math.pi, math.pi)
    scale = rng.uniform(*SCALE)
    r, a = OFFSET_M * math.sqrt(rng.random()), rng.uniform(-math.pi, math.pi)
    offset = np.array([r * math.cos(a), r * math.sin(a)])
    x = joints.copy()
    x[:, :, :2] -= centre
    if mirrored:
        x[:, :, 1] = -x[:, :, 1]
        x = x[:, perm, :]
    c, s = math.cos(yaw), math.sin(yaw)
    xy = x[:, :, :2] @ np.array([[c, s], [-s, c]])
    x[:, :, :2] = xy * scale + offset
    x[:, :, 2] *= scale
    return x, {"yaw_deg": round(math.degrees(yaw), 6), "scale": round(scale, 6),
               "offset_m": [round(float(v), 6) for v in offset], "mirrored": mirrored}


def make_take(sources, rng, frames, perm):
    """A take of about `frames` frames from 1-4 segments; (joints, [segment parameters])."""
    segments = rng.randint(1, 4)
    parts, record = [], []
    for k in range(segments):
        want = frames // segments if k < segments - 1 else frames - sum(len(p) for p in parts)
        want = max(2, want)
        si = rng.randrange(len(sources))
        src = sources[si][1]
        speed = rng.uniform(*SPEED)
        need = min(len(src), max(2, int(math.ceil(want * speed)) + 1))
        first = rng.randrange(0, len(src) - need + 1)
        seg = warp(src[first:first + need], speed)[:want]
        seg, params = place(seg, rng, perm)
        parts.append(seg)
        record.append(dict(source=sources[si][0], first=first, source_frames=need, frames=len(seg),
                           speed=round(speed, 6), **params))
    return np.concatenate(parts), record


def save_array(path, joints):
    tmp = path + ".tmp.npy"
    np.save(tmp, np.ascontiguousarray(joints, dtype="<f4"), allow_pickle=False)
    os.replace(tmp, path)


def generate(out, hours, sources, seed=1, take_seconds=(20.0, 120.0), csv=False, day=True, jitter_m=JITTER_M):
    """Writes the shoot day (module docstring) to `out`; returns the manifest."""
    if not sources:
        raise ShootDayError("give at least one source skeleton (CSV or .npy)")
    if not hours > 0:
        raise ShootDayError("--hours must be positive")
    lo, hi = take_seconds
    if not 0 < lo <= hi:
        raise ShootDayError("--take-seconds: expected 0 < MIN <= MAX")
    if not 0 <= jitter_m < 1:
        raise ShootDayError("--jitter-m must be in [0, 1) metres")
    loaded = []
    for p in sources:
        j = read_source(p)
        if len(j) < 2:
            raise ShootDayError("%s: fewer than 2 frames" % p)
        loaded.append((os.path.basename(p), j))
    rng = random.Random(seed)
    noise = np.random.default_rng(seed)  # the jitter's own stream: --jitter-m changes no segment
    perm = mirror_permutation()
    os.makedirs(os.path.join(out, "takes"), exist_ok=True)
    total = int(round(hours * 3600 * FPS))
    done, takes, clips, arrays = 0, [], [], []
    while done < total:
        frames = min(total - done, max(2, int(round(rng.uniform(lo, hi) * FPS))))
        joints, segments = make_take(loaded, rng, frames, perm)
        if jitter_m > 0:
            joints = joints + noise.normal(0.0, jitter_m, joints.shape)
        name = "take_%04d" % len(takes)
        rel = os.path.join("takes", name + (".csv" if csv else ".npy"))
        path = os.path.join(out, rel)
        if csv:
            skeleton_io.write_skeleton(path, joints.astype(np.float32).astype(np.float64))
        else:
            save_array(path, joints)
        if day:
            arrays.append(joints.astype(np.float32))
        takes.append({"name": name, "file": rel, "frames": len(joints), "segments": segments})
        clips.append({"name": name, "skeleton": rel, "frames": len(joints)})
        done += len(joints)
    if day:
        save_array(os.path.join(out, "shoot_day.npy"), np.concatenate(arrays))
    write_text_atomic(os.path.join(out, "clips.json"), json.dumps({"fps": FPS, "clips": clips}, indent=1) + "\n")
    manifest = {"format": "sbmpd-shoot-day", "version": 1, "seed": seed, "hours": hours, "frames": done, "fps": FPS,
                "take_seconds": [lo, hi], "speed": list(SPEED), "scale": list(SCALE), "offset_m": OFFSET_M,
                "mirror_probability": MIRROR_P, "jitter_m": jitter_m,
                "sources": [{"file": os.path.basename(p), "frames": len(j), "sha256": sha256_file(p)}
                            for p, (_, j) in zip(sources, loaded)],
                "takes": takes}
    write_text_atomic(os.path.join(out, "manifest.json"), json.dumps(manifest, indent=1) + "\n")
    return manifest


def main(argv):
    ap = argparse.ArgumentParser(prog="make_shoot_day", description=__doc__.split("\n\n")[0])
    ap.add_argument("sources", nargs="+", help="source skeletons (skeleton CSV or .npy array)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--hours", type=float, required=True)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--take-seconds", default="20,120", help="MIN,MAX length of a take (seconds)")
    ap.add_argument("--csv", action="store_true", help="write the takes as CSVs, not .npy arrays")
    ap.add_argument("--no-day", action="store_true", help="no shoot_day.npy of every take end to end")
    ap.add_argument("--jitter-m", type=float, default=JITTER_M, help="Gaussian jitter of every coordinate (metres)")
    args = ap.parse_args(argv)
    try:
        lo, hi = (float(v) for v in args.take_seconds.split(","))
        m = generate(args.out, args.hours, args.sources, args.seed, (lo, hi), args.csv, not args.no_day, args.jitter_m)
    except ValueError as e:
        print("make_shoot_day: error: %s" % e, file=sys.stderr)
        return 1
    print("make_shoot_day: %d takes, %d frames (%.2f h) in %s" % (len(m["takes"]), m["frames"], m["frames"] / FPS / 3600,
                                                                  args.out))
    return 0
