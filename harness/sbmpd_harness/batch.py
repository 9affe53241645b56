"""Exports a folder of BVH clips with one headless Blender process per clip, in parallel.

Usage:
  harness/export_batch --clips DIR_OR_FILES... --out OUTDIR [--frames N] [--noise P] [--seed S]
                       [--jobs J] [--strict-seed S] [--offset-radius R] [--force] [--fail-fast]
                       [--dry-run] [--backend local|slurm [--partition P] [--account A] [--time T]
                       [--cpus-per-task C] [--retries R]] [--extra-args ARGS...]

Each clip CLIP.bvh becomes OUTDIR/CLIP/ (the export contract of blender_scripts/export_clip.py:
calibration.toml, keypoints/, landmarks.csv, vertices.npy, avatar.glb, clip.json), made by
  blender -b --factory-startup --python-exit-code 1 -P blender_scripts/export_clip.py -- \
      --bvh CLIP.bvh --out ... [--frames N] [--noise P] [--seed S] [--yaw DEG --offset X,Y] [extra]

- Skips a clip whose OUTDIR/CLIP/ is complete and whose inputs are unchanged: the BVH file, every
  file in blender_scripts/ and rigs/, and the export arguments, as recorded by this command in
  OUTDIR/CLIP/.batch_inputs.json after a successful export; and, where clip.json records them,
  its source sha256 and the sha256 of every file it lists (files_sha256). --force re-exports.
- Runs up to --jobs exports at once (default: os.cpu_count()); progress on stderr: clips
  done/total, frames done, frames/s, ETA.
- A clip is exported into OUTDIR/.batch-staging/ and moved into place only when complete, so a
  failure or an interrupt (SIGINT/SIGTERM: the Blender children are killed and their temporary
  folders removed) never leaves a half-written OUTDIR/CLIP/. An existing OUTDIR/CLIP/ is replaced
  only by a complete new one.
- --strict-seed S (alias --yaw-seed): the strict protocol's per-clip pose in the volume: yaw
  uniform in [0, 360) deg and a floor offset uniform over a disc of --offset-radius (default
  1.0 m) around the volume centre, both drawn from sha256("sbmpd-strict:S:<clip stem>"), passed
  to export_clip.py as --yaw=DEG --offset=X,Y (metres, the rig's world X and Y).
- Exits 1 with one line per failed clip naming it (after the others finished; --fail-fast
  cancels them instead), 130/143 when interrupted, 2 on bad arguments.
Each export's output goes to OUTDIR/.batch-logs/CLIP.log.
- --backend slurm: one Slurm job array with a task per clip to export and a dependent merge job
  (sbatch; --partition/--account/--time/--cpus-per-task passed through), Slurm's own files in
  OUTDIR/.batch-logs/slurm/export-N/; the driver polls the scheduler, retries a failed clip up to
  --retries times, and scancels its jobs on SIGINT/SIGTERM. The outputs are the local backend's
  (docs/slurm.md). OUTDIR must be on a filesystem the nodes share.
"""

import argparse
import fcntl
import hashlib
import json
import math
import os
import shlex
import shutil
import signal
import sys
import time

from . import REPO, backend, config
from .backend import Interrupted, Task, environment_overrides, last_error_line  # noqa: F401 (batch.Interrupted)
from .hashing import sha256_file
from .units import exported_frames

REQUIRED_OUTPUTS = ("calibration.toml", "landmarks.csv", "vertices.npy", "avatar.glb", "clip.json")
SIDECAR = ".batch_inputs.json"
STAGING = ".batch-staging"
LOGS = ".batch-logs"
HASHED_DIRS = ("blender_scripts", "rigs")


def scripts_fingerprint(repo):
    """sha256 of every file under blender_scripts/ and rigs/ (relative path -> hex), skipping
    __pycache__ folders and compiled Python files."""
    out = {}
    for top in HASHED_DIRS:
        base = os.path.join(repo, top)
        for root, dirs, files in os.walk(base):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for f in sorted(files):
                if f.endswith((".pyc", ".pyo")):
                    continue
                p = os.path.join(root, f)
                out[os.path.relpath(p, repo)] = sha256_file(p)
    return out


def strict_pose(seed, stem, radius):
    """(yaw_deg, (x, y)) for one clip under the strict protocol, from sha256 of seed and stem."""
    h = hashlib.sha256(("sbmpd-strict:%s:%s" % (seed, stem)).encode("utf-8")).digest()
    u = [int.from_bytes(h[8 * i:8 * i + 8], "big") / 2.0 ** 64 for i in range(3)]
    yaw = 360.0 * u[0]
    r = radius * math.sqrt(u[1])
    a = 2.0 * math.pi * u[2]
    return yaw, (r * math.cos(a), r * math.sin(a))


def bvh_output_frames(path, frames_cap):
    """Frames the export will have (units.exported_frames from the BVH header; the family's
    dropped leading frames are not known here, so this is an estimate for the progress line)."""
    n, ft = None, None
    with open(path, "r", errors="replace") as f:
        for line in f:
            s = line.strip()
            if s.startswith("Frames:"):
                n = int(s.split(":", 1)[1])
            elif s.startswith("Frame Time:"):
                ft = float(s.split(":", 1)[1])
                break
    if not n or not ft:
        return frames_cap or 0
    out = exported_frames(n, ft)
    return min(out, frames_cap) if frames_cap else out


class Clip:
    """One clip of the batch: its BVH, export arguments and inputs, and the state of its export."""

    def __init__(self, stem, bvh):
        self.stem = stem
        self.bvh = bvh
        self.args = []
        self.inputs = None
        self.expected_frames = 0
        self.frames = 0
        self.state = "pending"   # pending, skipped, running, done, failed, cancelled
        self.message = ""


def collect_clips(items):
    """Clips from BVH files and folders of them (sorted), one per file stem; ValueError on a
    missing path or two clips of one name."""
    clips, seen = [], {}
    for item in items:
        if os.path.isdir(item):
            files = sorted(os.path.join(item, f) for f in os.listdir(item)
                           if f.lower().endswith(".bvh") and not f.startswith("."))
            if not files:
                raise ValueError("no .bvh files in %s" % item)
        elif os.path.isfile(item):
            files = [item]
        else:
            raise ValueError("no such clip file or folder: %s" % item)
        for f in files:
            stem = os.path.splitext(os.path.basename(f))[0]
            if stem in seen:
                if os.path.abspath(seen[stem]) == os.path.abspath(f):
                    continue
                raise ValueError("two clips named %s: %s and %s" % (stem, seen[stem], f))
            seen[stem] = f
            clips.append(Clip(stem, os.path.abspath(f)))
    return clips


def missing_outputs(d, args=()):
    """The contract's outputs missing from folder d (renders/ too when args ask for --render)."""
    miss = [f for f in REQUIRED_OUTPUTS if not os.path.isfile(os.path.join(d, f))]
    folders = ["keypoints"] + (["renders"] if any(a == "--render" or a.startswith("--render=")
                                                  for a in args) else [])
    for sub in folders:
        p = os.path.join(d, sub)
        if not (os.path.isdir(p) and any(True for _ in os.scandir(p))):
            miss.append(sub + "/")
    return miss


def output_complete(d, args=()):
    """True when folder d holds every output of the export contract."""
    return not missing_outputs(d, args)


def clip_json_consistent(d, bvh_sha, repo):
    """False when clip.json records a source sha256 or file hashes that no longer match."""
    try:
        with open(os.path.join(d, "clip.json")) as f:
            meta = json.load(f)
    except (OSError, ValueError):
        return False
    if not isinstance(meta, dict):
        return False
    src = meta.get("source")
    if isinstance(src, dict) and "sha256" in src and src["sha256"] != bvh_sha:
        return False
    files = meta.get("files_sha256")
    if isinstance(files, dict):
        for rel, sha in files.items():
            p = rel if os.path.isabs(rel) else os.path.join(repo, rel)
            if not os.path.isfile(p) or sha256_file(p) != sha:
                return False
    return True


def up_to_date(clip, out_dir, repo):
    """(True, why) when OUTDIR/CLIP/ is complete and was made from the clip's current inputs, else
    (False, why)."""
    d = os.path.join(out_dir, clip.stem)
    if not output_complete(d, clip.args):
        return False, "outputs incomplete or missing"
    try:
        with open(os.path.join(d, SIDECAR)) as f:
            recorded = json.load(f)
    except (OSError, ValueError):
        return False, "no %s" % SIDECAR
    if recorded.get("inputs") != clip.inputs:
        return False, "inputs changed"
    if not clip_json_consistent(d, clip.inputs["bvh_sha256"], repo):
        return False, "clip.json hashes differ"
    return True, "up to date"


def read_frames(d, fallback):
    """The frame count clip.json records in folder d, else `fallback`."""
    try:
        with open(os.path.join(d, "clip.json")) as f:
            n = json.load(f).get("frames")
        if isinstance(n, int):
            return n
    except (OSError, ValueError, AttributeError):
        pass
    return fallback


def frames_in_progress(stage_dir):
    """Keypoint files of one camera written so far by a running export (0 when none yet)."""
    best = 0
    try:
        for top in os.scandir(stage_dir):
            kp = os.path.join(top.path, "keypoints")
            if os.path.isdir(kp):
                for cam in os.scandir(kp):
                    if cam.is_dir():
                        best = max(best, sum(1 for _ in os.scandir(cam.path)))
                        break
    except OSError:
        pass
    return best


def fmt_duration(s):
    """Seconds as M:SS or H:MM:SS ('?' when unknown or infinite)."""
    if s is None or s != s or s == float("inf"):
        return "?"
    s = int(round(s))
    return "%d:%02d:%02d" % (s // 3600, (s // 60) % 60, s % 60) if s >= 3600 else \
        "%d:%02d" % (s // 60, s % 60)


def parse_args(argv):
    """The command line over the study config's [export] defaults (sbmpd.toml, --config FILE)."""
    cfg = config.from_argv(argv, "export_batch")
    ap = argparse.ArgumentParser(prog="export_batch", description=__doc__.split("\n\n")[0],
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clips", nargs="+", required=True, help="BVH files and/or folders of them")
    ap.add_argument("--out", required=True, help="output folder: one sub-folder per clip")
    ap.add_argument("--frames", type=int, help="keep the first N frames (at 30 fps)")
    ap.add_argument("--noise", default=cfg["export"]["noise"],
                    help="noise profile (default: the config's [export] noise, %(default)s)")
    ap.add_argument("--avatar", default=cfg["export"]["avatar"],
                    help="body shape of the avatar (rigs/avatar.json shapes; default: the config's [export] "
                         "avatar, %(default)s)")
    ap.add_argument("--seed", type=int, help="detection noise seed")
    ap.add_argument("--jobs", "-j", type=int, default=os.cpu_count() or 1,
                    help="exports at once (default: the core count, %(default)s)")
    ap.add_argument("--strict-seed", "--yaw-seed", dest="strict_seed",
                    help="seeded per-clip yaw and floor offset (the strict protocol)")
    ap.add_argument("--offset-radius", type=float, default=1.0,
                    help="radius (m) of the disc the strict offsets are drawn from (default 1.0)")
    ap.add_argument("--force", action="store_true", help="re-export even up-to-date clips")
    ap.add_argument("--fail-fast", action="store_true",
                    help="cancel the other exports at the first failure")
    ap.add_argument("--dry-run", action="store_true", help="say what would be done, do nothing")
    # hidden: tests substitute a fake exporter and a fake repository
    ap.add_argument("--exporter-cmd", default=os.environ.get("SBMPD_EXPORTER_CMD"),
                    help=argparse.SUPPRESS)
    ap.add_argument("--repo", default=REPO, help=argparse.SUPPRESS)
    config.add_argument(ap)
    backend.add_arguments(ap)
    ap.add_argument("--extra-args", nargs=argparse.REMAINDER, default=[],
                    help="everything after this is passed to export_clip.py unchanged")
    args = ap.parse_args(argv)
    try:
        args.config_args = config_export_arguments(cfg, args.config)
    except config.ConfigError as e:
        print("export_batch: error: %s" % e, file=sys.stderr)
        raise SystemExit(2) from None
    if args.jobs < 1:
        ap.error("--jobs must be >= 1")
    backend.check_arguments(ap, args)
    if args.frames is not None and args.frames < 1:
        ap.error("--frames must be >= 1")
    if args.extra_args and args.extra_args[0] == "--":
        args.extra_args = args.extra_args[1:]
    for bad in ("--bvh", "--out", "--yaw", "--offset"):
        if args.strict_seed is None and bad in ("--yaw", "--offset"):
            continue
        if any(a == bad or a.startswith(bad + "=") for a in args.extra_args):
            ap.error("--extra-args must not contain %s (the batch sets it)" % bad)
    return args


def child_environment():
    """The environment for the exporter processes. Debian's Blender embeds the system Python and
    finds its standard library through the first `python3` on PATH, so when this script runs
    under another interpreter that put its own bin folder first (pyenv, a virtualenv), Blender
    would load that interpreter's library and lose Debian's numpy. Drop such PATH entries, and
    PYTHONHOME / PYTHONPATH."""
    env = dict(os.environ)
    env.pop("PYTHONHOME", None)
    env.pop("PYTHONPATH", None)
    own = os.path.dirname(os.path.abspath(sys.executable))
    keep = []
    for p in env.get("PATH", "").split(os.pathsep):
        if not p:
            continue
        ap = os.path.abspath(p)
        if ap != "/usr/bin" and (ap == own or "/.pyenv/versions/" in ap + "/"
                                 or os.path.isfile(os.path.join(ap, "activate"))):
            continue
        keep.append(p)
    env["PATH"] = os.pathsep.join(keep)
    return env


def exporter_prefix(args):
    """The exporter command before its arguments: --exporter-cmd, else headless Blender running
    export_clip.py."""
    if args.exporter_cmd:
        return shlex.split(args.exporter_cmd)
    blender = os.environ.get("SBMPD_BLENDER", "blender")
    script = os.path.join(args.repo, "blender_scripts", "export_clip.py")
    return [blender, "-b", "--factory-startup", "--python-exit-code", "1", "-P", script, "--"]


# [export] keys of the study config -> the export_clip.py option that sets them (None: no option yet)
EXPORT_OPTIONS = {"rig": "--rig", "cameras": "--cameras", "noise_scale": "--noise-scale", "noise": None,
                  "avatar": None, "fps": None}  # noise and avatar: the defaults of --noise and --avatar


def config_export_arguments(cfg, path):
    """export_clip.py options for the [export] values a --config file changes from sbmpd.toml (the
    defaults export_clip.py has itself); `noise` is --noise's default. ConfigError for a changed
    value export_clip.py has no option for."""
    base = config.load()["export"]
    out = []
    for key, value in cfg["export"].items():
        if value == base[key] or key in ("noise", "avatar"):
            continue
        option = EXPORT_OPTIONS.get(key)
        if option is None:
            raise config.ConfigError("%s: [export] %s cannot be passed to export_clip.py (no option for it)"
                                     % (path, key))
        if key == "cameras" and value == 0:
            continue  # 0 = every camera, export_clip.py's default
        out += [option, os.path.join(REPO, value) if key == "rig" else str(value)]
    return out


def clip_arguments(args, clip):
    """export_clip.py's arguments for one clip (all but --bvh and --out)."""
    a = []
    if args.frames is not None:
        a += ["--frames", str(args.frames)]
    if args.noise is not None:
        a += ["--noise", args.noise]
    if args.seed is not None:
        a += ["--seed", str(args.seed)]
    if args.avatar != "default":  # the default shape adds no argument (cached exports stay valid)
        a += ["--avatar", args.avatar]
    if args.strict_seed is not None:
        yaw, (x, y) = strict_pose(args.strict_seed, clip.stem, args.offset_radius)
        # "=" form: an offset such as -0.5,0.3 would otherwise read as an option
        a += ["--yaw=%.6f" % yaw, "--offset=%.6f,%.6f" % (x, y)]
    return a + args.config_args + list(args.extra_args)


def plan(args, clips, out_dir, repo):
    """Fills in every clip's arguments and input hashes and returns the clips to export (the
    others are marked skipped); with --dry-run, prints one line per clip."""
    scripts = scripts_fingerprint(repo)
    todo = []
    for c in clips:
        c.args = clip_arguments(args, c)
        c.inputs = {"bvh_sha256": sha256_file(c.bvh), "files_sha256": scripts, "args": c.args}
        c.expected_frames = bvh_output_frames(c.bvh, args.frames)
        ok, why = (False, "--force") if args.force else up_to_date(c, out_dir, repo)
        if ok:
            c.state = "skipped"
            c.frames = read_frames(os.path.join(out_dir, c.stem), c.expected_frames)
        else:
            todo.append(c)
        if args.dry_run:
            print("%s %s (%s)" % ("skip  " if ok else "export", c.stem, why))
    return todo


class Batch:
    """One run of the exports of `todo` on a backend (local: up to --jobs at once; slurm: one array
    task per clip), each staged and moved into place when complete; SIGINT/SIGTERM cancel the
    running ones (scancel on Slurm) and remove their staging folders."""

    def __init__(self, args, clips, todo, out_dir, prefix, runner):
        self.args, self.clips, self.todo, self.out_dir, self.prefix = args, clips, todo, out_dir, prefix
        self.runner = runner
        self.stage_root = os.path.join(out_dir, STAGING)
        self.log_root = os.path.join(out_dir, LOGS)
        env = environment_overrides(child_environment())
        self.tasks = [Task(c.stem, self.prefix + ["--bvh", c.bvh, "--out", os.path.join(self.stage_root, c.stem, "out")]
                           + c.args, os.path.join(self.log_root, c.stem + ".log"),
                           mkdirs=[os.path.join(self.stage_root, c.stem)], env=env, data=c) for c in todo]
        self.exported_frames = 0
        self.interrupted = []
        self.tty = sys.stderr.isatty()
        self.t0 = time.time()
        self.last_print = 0.0
        self.last_line_len = 0

    def progress(self, final=False):
        """One progress line (rewritten in place on a terminal, every 10 s otherwise)."""
        now = time.time()
        if not final and now - self.last_print < (0.5 if self.tty else 10.0):
            return
        self.last_print = now
        for t in self.tasks:
            if t.state == "running" and t.data.state == "pending":
                t.data.state = "running"
        running = [t.data for t in self.runner.running]
        done = sum(1 for c in self.clips if c.state in ("done", "skipped", "failed"))
        failed = sum(1 for c in self.clips if c.state == "failed")
        live = sum(frames_in_progress(os.path.join(self.stage_root, c.stem)) for c in running)
        frames_done = self.exported_frames + live
        frames_todo = sum(c.expected_frames for c in self.todo)
        elapsed = now - self.t0
        rate = frames_done / elapsed if elapsed > 0 else 0.0
        eta = (frames_todo - frames_done) / rate if rate > 0 else None
        line = ("export_batch: clips %d/%d (%d running%s), frames %d/%d, %.1f frames/s, ETA %s"
                % (done, len(self.clips), len(running), (", %d failed" % failed) if failed else "",
                   frames_done, frames_todo, rate, fmt_duration(max(0.0, eta)) if eta is not None else "?"))
        if self.tty:
            sys.stderr.write("\r" + line.ljust(self.last_line_len))
            self.last_line_len = len(line)
            if final:
                sys.stderr.write("\n")
        else:
            sys.stderr.write(line + "\n")
        sys.stderr.flush()

    def finish(self, t, rc):
        """Clip t.data's exporter exited with rc: a complete output replaces OUTDIR/CLIP/ (with its
        sidecar of inputs), anything else marks the clip failed and drops its staging folder."""
        c = t.data
        stage = os.path.join(self.stage_root, c.stem)
        new = os.path.join(stage, "out")
        if rc == 0 and not output_complete(new, c.args):
            rc = -1
            t.message = "exporter exited 0 but %s missing" % ", ".join(missing_outputs(new, c.args))
        if rc != 0:
            c.state = t.state = "failed"
            c.message = t.message or "exit %s: %s" % (rc, last_error_line(t.log) or "no output")
            shutil.rmtree(stage, ignore_errors=True)
            return
        seconds = t.seconds if t.seconds is not None else time.time() - t.started
        with open(os.path.join(new, SIDECAR), "w") as f:
            json.dump({"inputs": c.inputs, "bvh": c.bvh,
                       "command": self.prefix + c.args + ["--bvh", c.bvh, "--out", "<staging>"],
                       "seconds": round(seconds, 3)}, f, indent=1, sort_keys=True)
            f.write("\n")
        dest = os.path.join(self.out_dir, c.stem)
        old = os.path.join(stage, "old")
        if os.path.lexists(dest):
            os.rename(dest, old)
        os.rename(new, dest)
        shutil.rmtree(stage, ignore_errors=True)
        c.state = t.state = "done"
        c.message = ""
        c.frames = read_frames(dest, c.expected_frames)
        self.exported_frames += c.frames

    def cancel_unfinished(self):
        """Cancels what still runs; every clip not done or failed is cancelled, its staging removed.
        Returns the names of the clips that were running."""
        names = [t.name for t in self.runner.running]
        self.runner.cancel()
        for t in self.tasks:
            if t.data.state not in ("done", "failed"):
                t.data.state = "cancelled"
                shutil.rmtree(os.path.join(self.stage_root, t.name), ignore_errors=True)
        return names

    def remove_empty_staging(self):
        """Removes OUTDIR/.batch-staging/ when nothing is left in it."""
        try:
            if os.path.isdir(self.stage_root) and not os.listdir(self.stage_root):
                os.rmdir(self.stage_root)
        except OSError:
            pass

    def run(self):
        """The whole batch: exit status 0, 1 (a clip failed or was cancelled) or 128 + signal."""
        shutil.rmtree(self.stage_root, ignore_errors=True)  # leftovers of a batch that was killed hard
        if self.todo:
            os.makedirs(self.stage_root, exist_ok=True)
            os.makedirs(self.log_root, exist_ok=True)

        def on_signal(signum, _frame):  # acted on in the loop, never in the middle of a move
            self.interrupted.append(signum)

        old_handlers = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            self.runner.run(self.tasks, self.finish, tick=self.progress, signals=self.interrupted,
                            fail_fast=self.args.fail_fast)
            for t in self.tasks:
                if t.state == "cancelled":
                    t.data.state = "cancelled"
                    shutil.rmtree(os.path.join(self.stage_root, t.name), ignore_errors=True)
        except Interrupted as e:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            not_started = sum(1 for t in self.tasks if t.state == "pending")
            names = self.cancel_unfinished()
            self.remove_empty_staging()
            if self.tty:
                sys.stderr.write("\n")
            print("export_batch: interrupted (%s): cancelled %s; %d exported, %d not started"
                  % (signal.Signals(e.signum).name, ", ".join(names) or "nothing running",
                     sum(1 for c in self.clips if c.state == "done"), not_started), file=sys.stderr)
            return 128 + e.signum
        except backend.BackendError as e:  # sbatch refused or the scheduler stopped answering
            signal.signal(signal.SIGINT, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_IGN)
            self.cancel_unfinished()
            self.remove_empty_staging()
            print("export_batch: error: %s" % e, file=sys.stderr)
            return 1
        finally:
            for s, h in old_handlers.items():
                try:
                    signal.signal(s, h)
                except (TypeError, ValueError):
                    pass
        self.remove_empty_staging()
        self.progress(final=True)
        return self.report()

    def report(self):
        """The closing summary line and one error line per failed clip; the exit status."""
        elapsed = time.time() - self.t0
        n_done = sum(1 for c in self.clips if c.state == "done")
        n_skip = sum(1 for c in self.clips if c.state == "skipped")
        failed = [c for c in self.clips if c.state == "failed"]
        cancelled = [c for c in self.clips if c.state == "cancelled"]
        print("export_batch: %d clips: %d exported, %d skipped, %d failed%s; %d frames exported in "
              "%.1f s (%.1f frames/s), %d frames in all%s"
              % (len(self.clips), n_done, n_skip, len(failed),
                 (", %d cancelled" % len(cancelled)) if cancelled else "",
                 self.exported_frames, elapsed, self.exported_frames / elapsed if elapsed > 0 else 0.0,
                 sum(c.frames for c in self.clips if c.state in ("done", "skipped")),
                 " (slurm run %s)" % self.runner.run_dir if getattr(self.runner, "run_dir", None) else ""),
              file=sys.stderr)
        attempts = {t.name: t.attempts for t in self.tasks}
        for c in failed:
            print("export_batch: error: clip %s failed%s: %s (log: %s)"
                  % (c.stem, " after %d attempts" % attempts[c.stem] if attempts.get(c.stem, 1) > 1 else "",
                     c.message, os.path.join(self.log_root, c.stem + ".log")), file=sys.stderr)
        return 1 if failed or cancelled else 0


def main(argv):
    """export_batch's command line: exit 0, 1 (a clip failed), 2 (bad arguments), 128 + signal."""
    try:
        args = parse_args(argv)
    except SystemExit as e:
        return 2 if e.code else 0
    try:
        clips = collect_clips(args.clips)
    except (OSError, ValueError) as e:
        print("export_batch: error: %s" % e, file=sys.stderr)
        return 2
    out_dir = os.path.abspath(args.out)
    repo = os.path.abspath(args.repo)
    prefix = exporter_prefix(args)
    if not args.exporter_cmd and not args.dry_run and shutil.which(prefix[0]) is None:
        print("export_batch: error: %s not found (install Blender: harness/install-deps)" % prefix[0],
              file=sys.stderr)
        return 2
    try:
        runner = backend.make(args, os.path.join(out_dir, LOGS, "slurm"), "export", args.jobs)
    except backend.BackendError as e:
        print("export_batch: error: %s" % e, file=sys.stderr)
        return 2
    todo = plan(args, clips, out_dir, repo)
    if args.dry_run:
        return 0
    os.makedirs(out_dir, exist_ok=True)
    # one batch per output folder at a time
    lock = open(os.path.join(out_dir, ".batch.lock"), "w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        print("export_batch: error: another export_batch is writing to %s" % out_dir, file=sys.stderr)
        return 2
    return Batch(args, clips, todo, out_dir, prefix, runner).run()
