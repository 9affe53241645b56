#!/usr/bin/python3
"""A stand-in for blender_scripts/export_clip.py in the export_batch tests (no Blender).

Takes the same arguments (--bvh, --out, ...), writes the contract's files into a temporary
sibling of --out and renames it at the end, like the real one. Environment:
  FAKE_CALLS   file to which one JSON line per call is appended (argv, pid)
  FAKE_PIDS    folder in which each run writes <pid> while it runs
  FAKE_SLEEP   seconds to sleep per frame (default 0)
  FAKE_FAIL    clip stem for which to fail with 'export_clip: error: ...'
  FAKE_REPO    repository root whose blender_scripts/export_clip.py is listed in clip.json
"""
import argparse
import hashlib
import json
import os
import sys
import time


def sha(p):
    with open(p, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


ap = argparse.ArgumentParser()
ap.add_argument("--bvh", required=True)
ap.add_argument("--out", required=True)
ap.add_argument("--frames", type=int, default=4)
ap.add_argument("--noise")
ap.add_argument("--seed", type=int, default=0)
ap.add_argument("--yaw", type=float, default=0.0)
ap.add_argument("--offset", default="0,0")
ap.add_argument("--cameras", type=int, default=2)
ap.add_argument("--avatar", default="default")
args = ap.parse_args()
stem = os.path.splitext(os.path.basename(args.bvh))[0]
if os.environ.get("FAKE_CALLS"):
    with open(os.environ["FAKE_CALLS"], "a") as f:
        f.write(json.dumps({"argv": sys.argv[1:], "pid": os.getpid(), "stem": stem}) + "\n")
pid_dir = os.environ.get("FAKE_PIDS")
if pid_dir:
    open(os.path.join(pid_dir, str(os.getpid())), "w").close()
out = os.path.abspath(args.out)
tmp = os.path.join(os.path.dirname(out), ".%s.tmp-%d" % (os.path.basename(out), os.getpid()))
os.makedirs(tmp)
if os.environ.get("FAKE_FAIL") == stem:
    print("export_clip: error: %s: broken on purpose" % stem, file=sys.stderr)
    sys.exit(1)
sleep = float(os.environ.get("FAKE_SLEEP", "0"))
for c in range(args.cameras):
    os.makedirs(os.path.join(tmp, "keypoints", "cam_%02d" % c))
for fr in range(args.frames):
    for c in range(args.cameras):
        with open(os.path.join(tmp, "keypoints", "cam_%02d" % c,
                               "cam_%02d_%012d_keypoints.json" % (c, fr)), "w") as f:
            f.write('{"version":1.3,"people":[]}\n')
    time.sleep(sleep)
for name in ("calibration.toml", "landmarks.csv", "vertices.npy", "avatar.glb"):
    with open(os.path.join(tmp, name), "w") as f:
        f.write("fake\n")
repo = os.environ.get("FAKE_REPO", "")
files = {}
script = os.path.join(repo, "blender_scripts", "export_clip.py")
if os.path.isfile(script):
    files["blender_scripts/export_clip.py"] = sha(script)
with open(os.path.join(tmp, "clip.json"), "w") as f:
    json.dump({"source": {"sha256": sha(args.bvh)}, "frames": args.frames,
               "files_sha256": files, "yaw_deg": args.yaw, "offset": args.offset}, f)
os.rename(tmp, out)
if pid_dir:
    os.unlink(os.path.join(pid_dir, str(os.getpid())))
