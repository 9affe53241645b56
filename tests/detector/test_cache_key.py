#!/usr/bin/python3
"""The detection tasks' cache key covers the detector's code (harness/detector/*.js, package.json,
package-lock.json) and the BODY_25 map; every other task's key is what it was. Plain Python, no
Node, well under a second.

Usage: test_cache_key.py SOURCE_DIR WORK_DIR."""

import hashlib
import json
import os
import shutil
import sys
import tempfile

SOURCE, WORK = sys.argv[1], os.path.abspath(sys.argv[2])
sys.path.insert(0, os.path.join(SOURCE, "harness"))
from sbmpd_harness import backend, detector_bench  # noqa: E402
from sbmpd_harness.testing import check  # noqa: E402

os.makedirs(WORK, exist_ok=True)
work = tempfile.mkdtemp(prefix="run-", dir=WORK)


files = detector_bench.detector_code_files()
names = [os.path.relpath(p, SOURCE) for p in files]
js = sorted(f for f in os.listdir(os.path.join(SOURCE, "harness", "detector")) if f.endswith(".js"))
check(len(js) >= 2 and all(os.path.join("harness", "detector", f) in names for f in js), "every harness/detector/*.js: %s" % js)
for need in ("harness/detector/package-lock.json", "harness/detector/package.json", "rigs/detector_body25.json"):
    check(need in names, "%s is part of the detection key" % need)
check(all(os.path.isfile(p) for p in files), "the files exist")

# A task without key_files keys exactly as before (sha256 of its arguments and input files), so
# the cached exports and renders stay valid.
inp = os.path.join(work, "input.txt")
open(inp, "w").write("x\n")
cache = backend.CommandCache(os.path.join(work, "cache"))
plain = backend.Task("t", ["tool", inp, "--flag"], os.path.join(work, "log"))
blob = json.dumps({"cmd": plain.cmd, "inputs": backend.input_fingerprint(plain.cmd, [])}, sort_keys=True)
check(os.path.basename(cache.key(plain)) == hashlib.sha256(blob.encode()).hexdigest() + ".json",
      "a task without key_files keeps its old key")

# A folder of links to folders (the benchmark's camera subsets, rig.camera_subset): changing a file
# behind a link changes the key (it did not, so a re-export with another --seed reused stale skeletons).
real = os.path.join(work, "export", "cam_00")
os.makedirs(real)
open(os.path.join(real, "kp.json"), "w").write("1\n")
subset = os.path.join(work, "subset")
os.makedirs(subset)
os.symlink(real, os.path.join(subset, "cam_00"))
linked = backend.Task("triangulate", ["sbmpd", subset], os.path.join(work, "log"))
k_link = cache.key(linked)
open(os.path.join(real, "kp.json"), "w").write("2\n")
check(cache.key(linked) != k_link, "a changed file behind a linked camera folder changes the key")

# Copies of the detector's files: changing any one changes the key; the same bytes give the same key.
copies = []
for i, p in enumerate(files):
    q = os.path.join(work, "code%d_%s" % (i, os.path.basename(p)))
    shutil.copyfile(p, q)
    copies.append(q)
task = lambda: backend.Task("detect", ["detect", inp], os.path.join(work, "log"), key_files=copies)  # noqa: E731
k0 = cache.key(task())
check(k0 != cache.key(plain) and cache.key(task()) == k0, "key_files enter the key, deterministically")
for q in copies:
    old = open(q, "rb").read()
    open(q, "ab").write(b" ")
    check(cache.key(task()) != k0, "changing %s changes the key" % os.path.basename(q).split("_", 1)[1])
    open(q, "wb").write(old)
    os.utime(q, None)
check(cache.key(task()) == k0, "restored files give the first key again")

# Stale detections: harness/detect skips finished images, so a detection folder made by other
# code is removed before the detection runs; one made by the same code is kept (resume).
d = os.path.join(work, "det")
kp = os.path.join(d, "keypoints")
os.makedirs(os.path.join(kp, "cam_00"))
open(os.path.join(kp, "cam_00", "a.json"), "w").write("{}")
check(detector_bench.prepare_detection_dir(d, kp) and not os.path.exists(kp), "detections without a code stamp are removed")
os.makedirs(os.path.join(kp, "cam_00"))
open(os.path.join(kp, "cam_00", "a.json"), "w").write("{}")
check(not detector_bench.prepare_detection_dir(d, kp) and os.path.isfile(os.path.join(kp, "cam_00", "a.json")),
      "detections of the same code are kept (resume)")
stamp = os.path.join(d, detector_bench.CODE_STAMP)
rec = json.load(open(stamp))
check(sorted(rec["detector_code_sha256"]) == sorted(names), "the stamp names every detector file")
rec["detector_code_sha256"]["harness/detector/pipeline.js"] = "0" * 64
open(stamp, "w").write(json.dumps(rec))
check(detector_bench.prepare_detection_dir(d, kp) and not os.path.exists(kp), "detections of other code are removed")

# The render progress of a re-export counts the clip's staging folder, not its old finished renders
# (a rerun over an old cache showed 4320/4320 from the start).
import argparse  # noqa: E402
from sbmpd_harness import batch  # noqa: E402
args = argparse.Namespace(frames=2, cameras=3)
root = os.path.join(work, "exports")
clips = [{"name": "a"}, {"name": "b"}]
def pngs(folder, n):  # noqa: E302
    os.makedirs(folder, exist_ok=True)
    for k in range(n):
        open(os.path.join(folder, "r%d.png" % k), "w").close()
for p in detector_bench.PROTOCOLS:  # noqa: E305
    pngs(os.path.join(root, detector_bench.render_key(p, args), "a", "renders"), 6)  # finished, old
    pngs(os.path.join(root, detector_bench.render_key(p, args), "b", "renders"), 6)
    pngs(os.path.join(root, detector_bench.render_key(p, args), batch.STAGING, "a"), 1)  # a is re-exported
progress = detector_bench.render_progress(args, clips, root)
check(progress.total == 2 * 2 * 3 * len(detector_bench.PROTOCOLS), "render total: clips x frames x cameras x protocols")
check(progress.count() == (1 + 6) * len(detector_bench.PROTOCOLS),
      "a clip being exported counts its staging renders, a finished one its own (%d)" % progress.count())
print("test_cache_key: OK")
