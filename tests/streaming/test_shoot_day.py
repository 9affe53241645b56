#!/usr/bin/python3
"""harness/make_shoot_day (issue 24): the same sources and seed give the same bytes, another seed
other takes; the takes differ (segments of their own speed, angle, offset, scale, some mirrored);
the frames add up; what it writes is what sbmpd reads (the day as a skeleton array, the takes as a
clip set); a mirrored segment has its left and right joints swapped.

Usage: test_shoot_day.py SBMPD WORK_DIR"""

import filecmp
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "harness"))
from sbmpd_harness import shoot_day, testing  # noqa: E402
from sbmpd_harness.testing import check  # noqa: E402

SBMPD, WORK = os.path.abspath(sys.argv[1]), testing.run_folder(os.path.abspath(sys.argv[2]))
MAKE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "harness", "make_shoot_day")

subprocess.run([SBMPD, "synth", "-o", os.path.join(WORK, "cap"), "--frames", "300", "--stand-frames", "20",
                "--seed", "1"], check=True, capture_output=True)
source = os.path.join(WORK, "cap", "landmarks.csv")


def make(name, *extra):
    out = os.path.join(WORK, name)
    p = subprocess.run(["/usr/bin/python3", MAKE, "--out", out, "--hours", "0.05", source, *extra],
                       capture_output=True, text=True)
    check(p.returncode == 0, "make_shoot_day %s: %s" % (name, p.stderr))
    return out


a, b, c = make("a"), make("b"), make("c", "--seed", "2")
clean = make("clean", "--jitter-m", "0")
for rel in ["shoot_day.npy", "clips.json", "manifest.json"] + ["takes/" + n for n in sorted(os.listdir(os.path.join(a, "takes")))]:
    check(filecmp.cmp(os.path.join(a, rel), os.path.join(b, rel), shallow=False), "same seed, same bytes: " + rel)
check(not filecmp.cmp(os.path.join(a, "shoot_day.npy"), os.path.join(c, "shoot_day.npy"), shallow=False),
      "another seed, another day")
m = json.load(open(os.path.join(a, "manifest.json")))
m_clean = json.load(open(os.path.join(clean, "manifest.json")))
check(m_clean["takes"] == m["takes"], "the jitter changes no take or segment")
day_clean = np.load(os.path.join(clean, "shoot_day.npy"))
check(m["frames"] == 5400 and sum(t["frames"] for t in m["takes"]) == 5400, "0.05 h = 5400 frames: %d" % m["frames"])
day = np.load(os.path.join(a, "shoot_day.npy"))
check(day.dtype == np.dtype("<f4") and day.shape == (5400, 25, 3), "the day is a skeleton array: %s %s" % (day.dtype, day.shape))
segments = [s for t in m["takes"] for s in t["segments"]]
check(len({s["yaw_deg"] for s in segments}) == len(segments) and len({s["speed"] for s in segments}) == len(segments),
      "every segment its own angle and speed")
check(any(s["mirrored"] for s in segments) and not all(s["mirrored"] for s in segments), "some segments mirrored")
check(all(0.8 <= s["speed"] <= 1.25 and 0.9 <= s["scale"] <= 1.1 and np.hypot(*s["offset_m"]) <= 1.5 for s in segments),
      "parameters within their ranges")
# A mirrored segment performs the source's motion with the other side: the heights of its right
# joints are the source's left ones (the body stays a body: the labels follow the reflection).
names = shoot_day.BODY25_NAMES
right = [names.index(x) for x in names if x.startswith("R")]
left = [names.index("L" + names[i][1:]) for i in right]
src = shoot_day.read_source(source)
start, compared = 0, 0
for t in m["takes"]:
    at = start
    for s in t["segments"]:
        d_src = src[s["first"], right, 2] - src[s["first"], left, 2]
        d_seg = day_clean[at, right, 2] - day_clean[at, left, 2]
        if np.abs(d_src).max() > 0.01:
            want = (-1 if s["mirrored"] else 1) * s["scale"] * d_src
            check(np.allclose(d_seg, want, atol=1e-4), "%s: the sides %s" % (
                t["name"], "swapped (mirrored)" if s["mirrored"] else "kept"))
            compared += 1
        at += s["frames"]
    start += t["frames"]
check(compared >= 5, "sides compared on %d segments" % compared)
jitter = (day - day_clean).ravel()
check(abs(jitter.std() - 0.005) < 0.0002 and abs(jitter.mean()) < 0.0002,
      "5 mm of jitter by default: std %.5f mean %.5f" % (jitter.std(), jitter.mean()))
# sbmpd reads both: the day self-matched, the takes as a clip set.
out = json.loads(subprocess.run([SBMPD, "matchpoints", os.path.join(a, "shoot_day.npy"), "--json"], check=True,
                                capture_output=True, text=True).stdout)
check(out["rows"] == 5400 and len(out["cuts"]) > 0, "matchpoints on the day: %d cuts" % len(out["cuts"]))
g = json.loads(subprocess.run([SBMPD, "graph", "--clips", os.path.join(a, "clips.json"), "--json"], check=True,
                              capture_output=True, text=True).stdout)
check(len(g["clips"]) == len(m["takes"]), "graph over the takes' clip set")
bad = subprocess.run(["/usr/bin/python3", MAKE, "--out", os.path.join(WORK, "bad"), "--hours", "0.01",
                      os.path.join(WORK, "missing.csv")], capture_output=True, text=True)
check(bad.returncode == 1 and "missing.csv" in bad.stderr and bad.stderr.count("\n") == 1, bad.stderr)
print("shoot_day: ok")
