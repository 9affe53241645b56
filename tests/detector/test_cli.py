#!/usr/bin/python3
"""harness/detect's errors: one line naming the problem, a non-zero exit, no output files.

Usage: test_cli.py SOURCE_DIR WORK_DIR. Needs the npm packages (harness/install-deps); the
missing-package case runs a copy of the scripts beside an empty node_modules."""

import os
import shutil
import subprocess
import sys
import tempfile

SOURCE, WORK = sys.argv[1], os.path.abspath(sys.argv[2])
DETECT = os.path.join(SOURCE, "harness", "detect")
os.makedirs(WORK, exist_ok=True)
work = tempfile.mkdtemp(prefix="run-", dir=WORK)
failures = []


def run(args, script=None):
    cmd = ["node", script, *args] if script else [DETECT, *args]
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=120)


def expect(name, p, code, needle, out=None):
    lines = p.stderr.strip().splitlines()
    errors = [l for l in lines if "error" in l]
    # progress lines may come first; the error is one line, the last
    ok = (p.returncode == code and len(errors) == 1 and lines[-1] == errors[0] and needle in errors[0]
          and errors[0].startswith("detect: error: "))
    if out is not None:
        ok = ok and not any(f.endswith(".json") for _, _, fs in os.walk(out) for f in fs)
    print("%s: %s (exit %d: %s)" % ("ok" if ok else "FAIL", name, p.returncode, lines[-1] if lines else ""))
    if not ok:
        failures.append(name)


# The packages are installed (CI runs harness/install-deps first): not having them is a failure.
nm = os.path.join(SOURCE, "harness", "detector", "node_modules")
if not os.path.isdir(os.path.join(nm, "@tensorflow", "tfjs-backend-wasm")):
    print("FAIL: %s has no packages: run harness/install-deps" % nm)
    sys.exit(1)

# Missing packages: a copy of the scripts without node_modules.
bare = os.path.join(work, "bare", "harness", "detector")
os.makedirs(bare)
for f in ("detect.js", "pipeline.js", "package.json"):
    shutil.copy(os.path.join(SOURCE, "harness", "detector", f), bare)
p = run(["--renders", work, "--out", os.path.join(work, "o1")], script=os.path.join(bare, "detect.js"))
expect("missing packages", p, 2, "run harness/install-deps", os.path.join(work, "o1"))

renders = os.path.join(work, "renders")
os.makedirs(renders)
expect("no renders", run(["--renders", renders, "--out", os.path.join(work, "o2")]), 1, "no renders")
expect("missing folder", run(["--renders", os.path.join(work, "nope"), "--out", os.path.join(work, "o3")]), 1, "nope")
expect("bad workers", run(["--renders", renders, "--out", os.path.join(work, "o4"), "--workers", "0"]), 1, "--workers")
expect("unknown option", run(["--renders", renders, "--out", os.path.join(work, "o5"), "--fast"]), 1, "--fast")
expect("no --out", run(["--renders", renders]), 1, "--out")
with open(os.path.join(renders, "cam_00_000000.png"), "wb") as f:
    f.write(b"\x89PNG\r\n\x1a\n not really")
expect("broken PNG", run(["--renders", renders, "--out", os.path.join(work, "o6"), "--workers", "1"]), 1,
       "cam_00_000000.png", os.path.join(work, "o6"))
calib = os.path.join(work, "calib.toml")
with open(calib, "w") as f:
    f.write('[cam_07]\nname = "cam_07"\nsize = [ 2048.0, 2048.0]\n')
expect("camera not in calibration", run(["--renders", renders, "--out", os.path.join(work, "o7"), "--calib", calib]),
       1, "no camera 'cam_00'", os.path.join(work, "o7"))
bad_map = os.path.join(work, "map.json")
with open(bad_map, "w") as f:
    f.write('{"format": "sbmpd-detector-map/1", "models": {}, "body25": []}')
expect("bad map", run(["--renders", renders, "--out", os.path.join(work, "o8"), "--map", bad_map]), 1, "map.json")

# Network access is refused once the detector starts (models come from files only).
probe = ("const p = require(%r); p.blockNetwork();"
         "const tries = [() => fetch('http://127.0.0.1:9/'), () => require('http').get('http://127.0.0.1:9/'),"
         " () => require('https').request('https://127.0.0.1:9/')];"
         "let refused = 0; for (const t of tries) { try { t(); } catch (e) { if (/network access refused/.test(e.message)) refused++; } }"
         "console.log('refused ' + refused);") % os.path.join(SOURCE, "harness", "detector", "pipeline.js")
p = subprocess.run(["node", "-e", probe], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
ok = p.returncode == 0 and p.stdout.strip() == "refused 3"
print("%s: fetch, http.get and https.request refused (%s)" % ("ok" if ok else "FAIL", p.stdout.strip() or p.stderr.strip()))
if not ok:
    failures.append("network refused")

shutil.rmtree(work, ignore_errors=True)
if failures:
    print("FAILED: " + ", ".join(failures))
    sys.exit(1)
print("test_cli: OK")
