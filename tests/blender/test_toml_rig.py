#!/usr/bin/python3
"""--rig accepts any calibration TOML of the core's format: cameras with shifted principal
points and other focal lengths export, project like Blender, and triangulate back. And a BVH
whose frame rate is no multiple of 30 is resampled by interpolation.

Usage: test_toml_rig.py SOURCE_DIR WORK_DIR SBMPD_EXE      (exits 77 when Blender is missing)"""

import os
import shutil
import subprocess
import sys


SOURCE, WORK, SBMPD = sys.argv[1], os.path.abspath(sys.argv[2]), sys.argv[3]
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(SOURCE, "blender_scripts"))
import sbmpd_rig  # noqa: E402

if not shutil.which("blender"):
    print("skipped: blender is not installed")
    sys.exit(77)
shutil.rmtree(WORK, ignore_errors=True)
os.makedirs(WORK)
rig, cams = sbmpd_rig.load_rig(os.path.join(SOURCE, "rigs", "studio53.json"))
cams = sbmpd_rig.select_cameras(rig, cams, 12)
for k, c in enumerate(cams):
    c.name = f"studio_cam{k}"
    c.K = c.K.copy()
    c.K[0, 2] += 17.25 * (k % 3 - 1)
    c.K[1, 2] -= 9.5 * (k % 2)
    c.K[0, 0] = c.K[1, 1] = c.K[0, 0] * (1.0 + 0.05 * (k % 4))
toml = os.path.join(WORK, "rig12.toml")
with open(toml, "w") as f:
    f.write(sbmpd_rig.calibration_toml(cams))
out = os.path.join(WORK, "clip")
p = subprocess.run([sys.executable, os.path.join(HERE, "run_export.py"), SOURCE, "builtin:builtin_walk", out,
                    "--frames", "6", "--noise", "perfect", "--debug-projections", "--rig", toml])
if p.returncode != 0:
    sys.exit(1)
r2, c2 = sbmpd_rig.load_rig(toml)
sub = sbmpd_rig.select_cameras(r2, c2, 4)
ok = [c.index for c in sub] == [0, 3, 6, 9]
print(("ok:   " if ok else "FAIL: ") + f"--cameras 4 of a 12-camera TOML keeps file positions {[c.index for c in sub]}")
q = subprocess.run([sys.executable, os.path.join(HERE, "check_export.py"), SOURCE, out, SBMPD])

# A BVH at a frame rate that is no multiple of 30 (the built-in walk relabelled as 100 fps) is
# resampled by interpolation.
src = os.path.join(out + ".bvh", "builtin_walk.bvh")
with open(src) as f:
    text = f.read()
assert "Frame Time: .0083333" in text
bvh100 = os.path.join(WORK, "walk_100fps.bvh")
with open(bvh100, "w") as f:
    f.write(text.replace("Frame Time: .0083333", "Frame Time: 0.01"))
out100 = os.path.join(WORK, "clip100")
p = subprocess.run([sys.executable, os.path.join(HERE, "run_export.py"), SOURCE, bvh100, out100,
                    "--frames", "10", "--cameras", "12", "--noise", "perfect", "--debug-projections"])
if p.returncode != 0:
    sys.exit(1)
import json  # noqa: E402
ru = json.load(open(os.path.join(out100, "clip.json")))["source"]["rows_used"]
ok100 = ru["interpolated"] and abs(ru["step"] - 10 / 3) < 1e-9
print(("ok:   " if ok100 else "FAIL: ") + f"100 fps source: rows_used {ru}")
q100 = subprocess.run([sys.executable, os.path.join(HERE, "check_export.py"), SOURCE, out100, SBMPD])
sys.exit(0 if ok and ok100 and q.returncode == 0 and q100.returncode == 0 else 1)
