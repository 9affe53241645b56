"""The benchmark's detector mode (issue 13; docs/detector.md "The benchmark's detector mode"):
`harness/benchmark --detector` runs the same protocols on three kinds of 2D joints of the same
clips, frames and cameras, side by side:

  openpose_like   projected landmarks + the `openpose-like` noise profile (the default export);
  detector_fit    projected landmarks + the `detector-fit` profile (fitted to the real detector);
  real_detector   the real 2D detector (harness/detect) on Workbench renders of the avatar.

Stages added to the benchmark's (each through the benchmark's backend, --backend local|slurm,
with its command cache in RUN/.tasks/: a rerun skips what is done):
  export   per protocol, the detector-fit export (all cameras, like the default's) and a render
           export: `export_clip.py --noise perfect --cameras N --render all:all`, every exported
           frame of the N cameras the rig's --cameras rule keeps (rendering is in the export, one
           Blender process per clip, harness/export_batch's cache);
  detect   one `harness/detect --workers 1` per protocol and clip (--jobs at a time), into
           RUN/detected/<protocol>_detector/<clip>/keypoints/ beside a copy of the render export's
           calibration.toml (an export-like folder the skeleton stage triangulates);
  evaluate the three columns under both protocols with N cameras, and again with each of the
           benchmark's smaller camera counts (stages.CAMERA_COUNTS below N; the rule's subsets are
           nested), and the 3D error of each column's triangulated joints against landmarks.csv.
"""

import json
import os
import re
import shutil
import threading
import time

import numpy as np

from . import REPO, batch
from .atomic import write_text_atomic
from .hashing import sha256_file
from .stages import CAMERA_COUNTS, PROTOCOLS, StageError, log, run_all

COLUMNS = (("openpose_like", "openpose", "projected + openpose-like"),
           ("detector_fit", "detfit", "projected + detector-fit"),
           ("real_detector", "detector", "real detector on renders"))
FIT_PROFILE = "detector-fit"
DETECT = os.path.join(REPO, "harness", "detect")
MAP_FILE = os.path.join(REPO, "rigs", "detector_body25.json")
DETECTOR_DIR = os.path.join(REPO, "harness", "detector")


def detector_code_files():
    """The files a detection depends on besides its arguments: the detector's scripts
    (harness/detector/*.js), its package.json and package-lock.json (which pin the models), and the
    BODY_25 map; part of the detection tasks' cache key."""
    js = sorted(os.path.join(DETECTOR_DIR, f) for f in os.listdir(DETECTOR_DIR) if f.endswith(".js"))
    return js + [os.path.join(DETECTOR_DIR, "package.json"), os.path.join(DETECTOR_DIR, "package-lock.json"), MAP_FILE]


CODE_STAMP = "detector_code.json"


def prepare_detection_dir(d, kp):
    """Before a detection into KP (in folder D): when D/detector_code.json is missing or names other
    detector code (detector_code_files' sha256) than now, KP's files come from other code and are
    removed, since harness/detect would keep them (it skips finished images); then records the
    current code. A run interrupted with the same code resumes. True when KP was removed."""
    code = {os.path.relpath(p, REPO): sha256_file(p) for p in detector_code_files()}
    text = json.dumps({"detector_code_sha256": code}, indent=1, sort_keys=True) + "\n"
    stamp = os.path.join(d, CODE_STAMP)
    same = os.path.isfile(stamp) and read_text(stamp) == text
    stale = os.path.isdir(kp) and not same
    if stale:
        shutil.rmtree(kp)
    if not same:
        write_text_atomic(stamp, text)
    return stale
DEFAULT_CAMERAS = 12
STATS = "detect_stats.json"  # the timing of the detect run that made a folder (not deterministic)


def add_arguments(ap):
    """--detector, --cameras (the benchmark's own flags are untouched)."""
    ap.add_argument("--detector", action="store_true",
                    help="detector mode: also render the clips, run the real 2D detector on the renders and "
                         "score three columns (projected + openpose-like, projected + detector-fit, real "
                         "detector) with --cameras views; docs/detector.md")
    ap.add_argument("--cameras", type=int, default=None,
                    help="detector mode: the N cameras rendered and triangulated (the rig's --cameras rule; "
                         "default %d); the summary also shows the benchmark's smaller camera counts" % DEFAULT_CAMERAS)


def check_arguments(ap, args):
    """Argument errors of the detector mode (argparse's one-line error, exit 2)."""
    if args.cameras is not None and not args.detector:
        ap.error("--cameras needs --detector")
    if args.detector:
        args.cameras = DEFAULT_CAMERAS if args.cameras is None else args.cameras
        if not 1 <= args.cameras <= CAMERA_COUNTS[0]:
            ap.error("--cameras must be in 1..%d, got %d" % (CAMERA_COUNTS[0], args.cameras))
        if not args.frames:
            ap.error("--detector renders every exported frame: give --frames N (or --quick)")


def render_key(protocol, args):
    """The name (and export folder) of one protocol's render export."""
    return "%s_render_cams%d" % (protocol, args.cameras)


def export_configs(args):
    """name -> (protocol, noise profile, noise scale, export_clip.py extra arguments) of the exports
    the detector mode adds."""
    out = {}
    for protocol in PROTOCOLS:
        out["%s_detfit" % protocol] = (protocol, FIT_PROFILE, 1.0, [])
        out[render_key(protocol, args)] = (protocol, "perfect", 1.0,
                                           ["--cameras", str(args.cameras), "--render", "all:all"])
    return out


def expected_keypoints(keypoints_dir, cameras, frames):
    """The OpenPose JSON files harness/detect writes for these cameras and frames."""
    return [os.path.join(keypoints_dir, cam, "%s_%012d_keypoints.json" % (cam, f)) for cam in cameras for f in frames]


class Progress:
    """A progress line every `every` seconds while a stage runs (done / total, rate, ETA): `count()`
    is polled in a thread, so it works whatever backend runs the tasks. A context manager."""

    def __init__(self, label, total, count, every=10.0):
        self.label, self.total, self.count, self.every = label, total, count, every
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)

    def run(self):
        t0 = time.monotonic()
        first = self.count()
        while not self.stop.wait(self.every):
            done = self.count()
            rate = (done - first) / (time.monotonic() - t0)
            eta = "%.0f s" % ((self.total - done) / rate) if rate > 0 else "?"
            log("%s: %d/%d, %.2f/s, ETA %s" % (self.label, done, self.total, rate, eta))

    def __enter__(self):
        self.thread.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        self.thread.join()


def count_files(root, suffix):
    """Files under `root` whose names end with `suffix` (0 when it is missing)."""
    n = 0
    for _, _, files in os.walk(root):
        n += sum(1 for f in files if f.endswith(suffix))
    return n


def render_progress(args, clips, exports_root):
    """Progress of the render exports: renders written (in export_batch's staging folders and the
    finished clips) out of clips x frames x cameras x protocols."""
    total = len(clips) * args.frames * args.cameras * len(PROTOCOLS)
    roots = [os.path.join(exports_root, render_key(p, args)) for p in PROTOCOLS]

    def pngs(folder):
        return sum(1 for _, _, files in os.walk(folder)
                   for f in files if f.endswith(".png") and not f.startswith("contact_sheet"))

    def count():  # a clip being exported counts its staging folder, not its old finished one
        done = 0
        for r in roots:
            for c in clips:
                staging = os.path.join(r, batch.STAGING, c["name"])
                done += pngs(staging if os.path.isdir(staging) else os.path.join(r, c["name"]))
        return min(total, done)
    return Progress("render", total, count)


def read_text(path):
    with open(path) as f:
        return f.read()


def detect_stage(args, exports, clips, run_dir):
    """harness/detect per protocol and clip on the render export's renders (through the backend,
    cached); adds the export-like folders `<protocol>_detector` to `exports`."""
    cmds, names, outputs = [], [], []
    for protocol in PROTOCOLS:
        e = exports[render_key(protocol, args)]
        base = os.path.join(run_dir, "detected", "%s_detector" % protocol)  # skeletons/<protocol>_detector_...
        for c in clips:
            src = os.path.join(e["dir"], c["name"])
            with open(os.path.join(src, "clip.json")) as f:
                render = json.load(f).get("render")
            if not render:
                raise StageError("%s: the render export has no renders (clip.json has no \"render\")" % src)
            d = os.path.join(base, c["name"])
            os.makedirs(d, exist_ok=True)
            calib = os.path.join(d, "calibration.toml")
            with open(os.path.join(src, "calibration.toml")) as f:
                text = f.read()
            if not os.path.isfile(calib) or read_text(calib) != text:  # unchanged: the cache key holds
                write_text_atomic(calib, text)
            kp = os.path.join(d, "keypoints")
            if prepare_detection_dir(d, kp):
                log("detect %s/%s: the detector's code changed: its old detections removed" % (protocol, c["name"]))
            stats = os.path.join(d, STATS)
            cmds.append([DETECT, "--renders", os.path.join(src, "renders"), "--out", kp, "--calib", calib,
                         "--workers", "1", "--map", MAP_FILE, "--stats", stats])
            names.append("detect %s/%s" % (protocol, c["name"]))
            outputs.append(expected_keypoints(kp, render["cameras"], render["frames"]) + [stats])
        exports["%s_detector" % protocol] = {
            "dir": base, "protocol": protocol, "noise": "real detector (harness/detect)", "noise_scale": 1.0,
            "command": "harness/detect --workers 1 --map %s on %s/<clip>/renders" % (
                os.path.relpath(MAP_FILE, REPO), os.path.relpath(e["dir"], REPO))}  # no machine path in results
    n = sum(len(o) - 1 for o in outputs)
    log("detect: %d clips x %d protocols, %d images (harness/detect, 1 worker per task, --jobs %d tasks at a time)"
        % (len(clips), len(PROTOCOLS), n, args.jobs))
    roots = [exports["%s_detector" % p]["dir"] for p in PROTOCOLS]
    with Progress("detect", n, lambda: sum(count_files(r, "_keypoints.json") for r in roots)):
        run_all(args.jobs, cmds, names=names, outputs=outputs, label="detect", key_files=detector_code_files())
    return detect_rates(args, exports, clips, outputs)


RENDER_LINE = re.compile(r"export_clip: render: (\d+) images \S+ in [0-9.]+ s wall, ([0-9.]+) s CPU")


def detect_rates(args, exports, clips, outputs):
    """Renders and detections per second per core of the runs that made the files: the render
    line of each render export's log (harness/export_batch's .batch-logs/CLIP.log) and each detect
    task's --stats file (a cached rerun reports the same numbers)."""
    render_cpu = det_cpu = 0.0
    renders = detections = 0
    for protocol in PROTOCOLS:
        for c in clips:
            try:
                with open(os.path.join(exports[render_key(protocol, args)]["dir"], ".batch-logs", c["name"] + ".log")) as f:
                    m = RENDER_LINE.findall(f.read())
                if m:
                    renders += int(m[-1][0])
                    render_cpu += float(m[-1][1])
            except OSError:
                pass
            try:
                with open(os.path.join(exports["%s_detector" % protocol]["dir"], c["name"], STATS)) as f:
                    st = json.load(f)
                detections += int(st["images"])
                det_cpu += float(st["worker_cpu_s"])
            except (OSError, ValueError, KeyError):
                pass
    return {"renders": renders, "render_cpu_s": render_cpu or None,
            "renders_per_s_per_core": renders / render_cpu if render_cpu else None,
            "detections": detections, "detect_cpu_s": det_cpu or None,
            "detections_per_s_per_core": detections / det_cpu if det_cpu else None,
            "images": sum(len(o) - 1 for o in outputs)}  # each task's outputs end with its stats file


def camera_counts(args):
    """The camera counts of the columns: N, then the benchmark's smaller counts."""
    return [args.cameras] + [n for n in CAMERA_COUNTS if n < args.cameras]


def variant_name(column, cameras, args):
    """The Evaluation result name of one column at one camera count."""
    return "detector_%s" % column + ("" if cameras == args.cameras else "_cams%d" % cameras)


def evaluate(ev, args):
    """The three columns under both protocols at every camera count (Evaluation.evaluate: skeletons,
    similarity, roc); then each column's 3D joint error at N cameras, the real detector's
    left/right swaps by viewing direction and what the view labelling made of them."""
    for n in camera_counts(args):
        for column, key, _ in COLUMNS:
            for protocol in PROTOCOLS:
                ev.evaluate(variant_name(column, n, args), protocol, key, "triangulated", True, n, True,
                            args.window, args.joint_weights)
    errors = {}
    for column, key, _ in COLUMNS:
        errors[column] = {}
        for protocol in PROTOCOLS:
            e = ev.exports["%s_%s" % (protocol, key)]
            csvs = ev.cache[(e["dir"], "triangulated", True, args.cameras)]
            truth_dir = ev.exports[render_key(protocol, args)]["dir"]
            errors[column][protocol] = joint_error(ev.clips, csvs, truth_dir)
    return errors, swaps(ev, args)


FAR_M = 0.10  # a frame whose mean joint error is above this is counted (issue 22: "above 10 cm")


def error_stats(d, d_mirrored):
    """Joint errors d (frames x 25, metres; NaN = missing) and the same against the left/right
    mirrored truth: joint median / p90 / p95; per frame the mean joint error, its p95, the frames
    above FAR_M and the mirrored frames (mean error against the mirrored truth below that against
    the truth)."""
    ok = np.isfinite(d)
    rows = ok.any(axis=1)
    with np.errstate(invalid="ignore"):
        frame = np.nanmean(np.where(ok, d, np.nan)[rows], axis=1)
        frame_m = np.nanmean(np.where(ok, d_mirrored, np.nan)[rows], axis=1)
    q = (lambda v, p: float(np.percentile(v, p)) if v.size else None)
    return {"joints": int(ok.sum()), "median_m": q(d[ok], 50), "p90_m": q(d[ok], 90), "p95_m": q(d[ok], 95),
            "frames": int(rows.sum()), "frame_mean_p95_m": q(frame, 95),
            "frames_above_10cm": int((frame > FAR_M).sum()),
            "share_frames_above_10cm": float((frame > FAR_M).mean()) if frame.size else None,
            "mirrored_frames": int((frame_m < frame).sum())}


def joint_error(clips, csvs, truth_dir):
    """error_stats of triangulated skeletons against the clips' landmarks.csv, pooled and per clip
    ("per_clip"), over every frame and joint the skeletons have."""
    import sbmpd_detections  # blender_scripts/, on the path through the package
    from .skeleton_io import read_skeleton

    mirror = sbmpd_detections.LR_SWAP  # BODY_25 index -> its mirror image
    d, dm, per_clip = [], [], {}
    for c, path in zip(clips, csvs):
        lm = read_skeleton(os.path.join(truth_dir, c["name"], "landmarks.csv")).joints  # rows = frames 0..F-1
        sk = read_skeleton(path)
        truth = lm[sk.frame.astype(int)]
        d.append(np.linalg.norm(sk.joints - truth, axis=2))
        dm.append(np.linalg.norm(sk.joints - truth[:, mirror], axis=2))
        per_clip[c["name"]] = error_stats(d[-1], dm[-1])
    out = error_stats(np.concatenate(d), np.concatenate(dm))
    out["per_clip"] = per_clip
    return out


def swaps(ev, args):
    """The real detector's left/right swapped views (detector.evaluate against the render export's
    projected landmarks) by viewing direction, and the view labelling's flipped views
    (`sbmpd triangulate --json` with the benchmark's settings) against them: flagged views that are
    swapped, flagged views that are not, swapped views not flagged (views the swap test cannot
    judge, under 4 side joints comparable, are left out of the last two)."""
    from . import detector as detmod
    from .stages import run, triangulate_command

    rows, judged = [], {}
    flagged_total = hits = false_flags = missed = swapped_total = 0
    per_clip = {}
    for protocol in PROTOCOLS:
        renders = ev.exports[render_key(protocol, args)]["dir"]
        detected = ev.exports["%s_detector" % protocol]["dir"]
        for c in ev.clips:
            kp = os.path.join(detected, c["name"], "keypoints")
            r = detmod.evaluate(os.path.join(renders, c["name"]), kp)
            rows += r["view_swaps"]
            truth = {(cam, f): s for cam, f, s, _, _ in r["view_swaps"] if s is not None}
            out_csv = os.path.join(ev.run_dir, "labelling", protocol, c["name"] + ".csv")
            os.makedirs(os.path.dirname(out_csv), exist_ok=True)
            cmd = triangulate_command(args, ev.sbmpd, os.path.join(detected, c["name"], "calibration.toml"), kp,
                                      out_csv, True)
            summary = json.loads(run([a for a in cmd if a != "-q"] + ["--json"], capture=True))
            flagged = {(cam, fr["frame"]) for fr in summary["view_labelling"]["flipped"] for cam in fr["cameras"]}
            sw = {k for k, s in truth.items() if s}
            h, ff, mi = len(flagged & sw), len({k for k in flagged if truth.get(k) == 0}), len(sw - flagged)
            pc = per_clip.setdefault(c["name"], {"swapped": 0, "flagged": 0, "flagged_swapped": 0, "false_flags": 0,
                                                 "missed": 0, "judged": 0})
            for k, v in (("swapped", len(sw)), ("flagged", len(flagged)), ("flagged_swapped", h),
                         ("false_flags", ff), ("missed", mi), ("judged", len(truth))):
                pc[k] += v
            flagged_total += len(flagged)
            hits, false_flags, missed, swapped_total = hits + h, false_flags + ff, missed + mi, swapped_total + len(sw)
            judged[protocol] = judged.get(protocol, 0) + len(truth)
    return {"by_angle": detmod.swap_table(rows), "views_judged": sum(judged.values()),
            "views_swapped": swapped_total, "labelling": {
                "flagged": flagged_total, "flagged_swapped": hits, "false_flags": false_flags, "missed": missed},
            "per_clip": per_clip}


def summary(args, ev, rates, evaluated):
    """summary.json's "detector" section: per column and protocol the AUCs at N cameras (and per
    clip, with the strict protocol's positive pairs), the camera sweep, the 3D joint errors, the
    swaps and the view labelling, the detector-fit minus real-detector differences and the render /
    detection rates."""
    errors, swap_report = evaluated
    out = {"cameras": args.cameras, "frames_per_clip": args.frames, "clips": [c["name"] for c in ev.clips],
           "columns": {}, "cameras_sweep": {}, "joint_error_3d": errors, "swaps": swap_report, "rates": rates,
           "labels": {c: label for c, _, label in COLUMNS}, "per_clip": {}, "strict_positives": {}}
    keys = ("self_similarity", "self_similarity_off_band", "all_pairs")
    for column, _, _ in COLUMNS:
        r = ev.results[variant_name(column, args.cameras, args)]
        out["columns"][column] = {p: {k: r[p]["auc"][k] for k in keys} for p in PROTOCOLS}
        out["per_clip"][column] = {p: {name: v.get("auc_off_band") for name, v in r[p]["auc"].get("per_clip", {}).items()}
                                   for p in PROTOCOLS}
        out["strict_positives"][column] = {k: r["strict"]["counts"][k]["positives"]
                                           for k in ("all_pairs", "self_similarity_off_band")}
        out["cameras_sweep"][column] = {str(n): {p: ev.results[variant_name(column, n, args)][p]["auc"]["all_pairs"]
                                                 for p in PROTOCOLS} for n in camera_counts(args)}
    fit, real = out["columns"]["detector_fit"], out["columns"]["real_detector"]
    out["detector_fit_minus_real"] = {p: {k: (fit[p][k] - real[p][k]) if None not in (fit[p][k], real[p][k]) else None
                                          for k in keys} for p in PROTOCOLS}
    return out


def markdown(s, fmt):
    """summary.md's detector section (every number is one of summary.json's)."""
    d = s.get("detector")
    if not d:
        return []
    cols = [c for c, _, _ in COLUMNS]
    lines = ["", "## Real detector on renders (harness/benchmark --detector)", "",
             "%d clips (%s), the first %d frames each, %d cameras (the rig's --cameras rule), both protocols. "
             "Columns: the same frames and cameras with projected landmarks + noise profile, or the real 2D "
             "detector (harness/detect) on renders." % (len(d["clips"]), ", ".join(d["clips"]), d["frames_per_clip"],
                                                       d["cameras"]), "",
             "| measure | " + " | ".join(d["labels"][c] for c in cols) + " | detector-fit - real |",
             "|---|---|---|---|---|"]
    rows = (("poster", "self_similarity", "poster self-similarity"), ("poster", "all_pairs", "poster all pairs"),
            ("strict", "self_similarity_off_band", "strict self-similarity off band"),
            ("strict", "all_pairs", "strict all pairs"))
    for p, k, label in rows:
        diff = d["detector_fit_minus_real"][p][k]
        lines.append("| %s | %s | %s |" % (label, " | ".join(fmt(d["columns"][c][p][k]) for c in cols),
                                           "—" if diff is None else "%+.4f" % diff))
    def cm(v):
        return "—" if v is None else "%.1f cm" % (100 * v)

    je = d["joint_error_3d"]
    for p in PROTOCOLS:
        lines.append("| 3D joint error, median / p95 (%s) | %s | |" % (p, " | ".join(
            "%s / %s" % (cm(je[c][p]["median_m"]), cm(je[c][p].get("p95_m"))) for c in cols)))
    if "frames_above_10cm" in je[cols[0]]["strict"]:
        for p in PROTOCOLS:
            lines.append("| frames with a mean joint error > 10 cm / mirrored frames (%s) | %s | |" % (p, " | ".join(
                "%d / %d of %d" % (je[c][p]["frames_above_10cm"], je[c][p]["mirrored_frames"], je[c][p]["frames"])
                for c in cols)))
    if d.get("per_clip"):
        lines += ["", "Per clip (strict self-similarity off band; the 3D error of the real detector under both protocols, "
                  "frames above 10 cm / mirrored):", "",
                  "| clip | " + " | ".join(d["labels"][c] for c in cols) + " | real: median / p95, strict | real: > 10 cm / mirrored (poster + strict) |",
                  "|---|---|---|---|---|---|"]
        for name in d["clips"]:
            pr = [je["real_detector"][p]["per_clip"][name] for p in PROTOCOLS]
            lines.append("| %s | %s | %s / %s | %d / %d of %d |" % (
                name, " | ".join(fmt(d["per_clip"][c]["strict"].get(name)) for c in cols),
                cm(je["real_detector"]["strict"]["per_clip"][name]["median_m"]),
                cm(je["real_detector"]["strict"]["per_clip"][name]["p95_m"]),
                sum(x["frames_above_10cm"] for x in pr), sum(x["mirrored_frames"] for x in pr), sum(x["frames"] for x in pr)))
        vals = [v for v in (d["per_clip"]["real_detector"]["strict"].get(n) for n in d["clips"]) if v is not None]
        pos = d["strict_positives"]["real_detector"]
        if vals:
            lines += ["", "Real detector, strict self-similarity off band over the clips: %s to %s (spread %.4f); "
                      "the strict protocol's positive pairs: %d (all pairs), %d (self-similarity off band)."
                      % (fmt(min(vals)), fmt(max(vals)), max(vals) - min(vals), pos["all_pairs"],
                         pos["self_similarity_off_band"])]
    sw = d.get("swaps")
    if sw:
        lines += ["", "The real detector's left/right swapped views (detections closer to the mirrored projection of "
                  "the landmarks), by the angle between the performer's facing and the camera (tower cameras; 0 = "
                  "frontal), both protocols:", "", "| angle | views | swapped | rate |", "|---|---|---|---|"]
        for b in sw["by_angle"]["angle_bins"]:
            lines.append("| %d-%d deg | %d | %d | %s |" % (b["from"], b["to"], b["views"], b["swapped"],
                                                           "%.1f%%" % (100.0 * b["swapped"] / b["views"]) if b["views"] else "—"))
        ov = sw["by_angle"]["overhead"]
        lines.append("| overhead | %d | %d | %s |" % (ov["views"], ov["swapped"],
                                                        "%.1f%%" % (100.0 * ov["swapped"] / ov["views"]) if ov["views"] else "—"))
        lb = sw["labelling"]
        lines += ["", "The view labelling of `sbmpd triangulate` (docs/triangulation.md) on these detections: %d views "
                  "mirrored back, %d of them swapped, %d not (false flags); %d of the %d swapped views not flagged "
                  "(%d views judged)." % (lb["flagged"], lb["flagged_swapped"], lb["false_flags"], lb["missed"],
                                          sw["views_swapped"], sw["views_judged"])]
    lines += ["", "All-pairs AUC against the number of cameras (strict protocol):", "",
              "| cameras | " + " | ".join(d["labels"][c] for c in cols) + " |", "|---|---|---|---|"]
    for n in sorted(d["cameras_sweep"][cols[0]], key=int, reverse=True):
        lines.append("| %s | %s |" % (n, " | ".join(fmt(d["cameras_sweep"][c][n]["strict"]) for c in cols)))
    r = d["rates"]
    if r.get("renders_per_s_per_core") and r.get("detections_per_s_per_core"):
        lines += ["", "Rendering %.2f renders/s per core (%d renders), detection %.2f images/s per core (%d images), "
                  "as measured by the runs that made them." % (r["renders_per_s_per_core"], r["renders"],
                                                                r["detections_per_s_per_core"], r["detections"])]
    return lines


def plot(run_dir, s):
    """plots/auc_vs_cameras_detector.png: strict all-pairs AUC of the three columns vs cameras."""
    from . import plots

    d = s["detector"]
    xs = sorted((int(n) for n in d["cameras_sweep"]["real_detector"]))
    series = [(d["labels"][c], [d["cameras_sweep"][c][str(n)]["strict"] for n in xs]) for c, _, _ in COLUMNS]
    try:
        plots.plot_auc_curve(os.path.join(run_dir, "plots", "auc_vs_cameras_detector.png"), xs, series,
                             xlabel="RGB cameras", title="Strict protocol, all pairs: AUC vs cameras", log_x=True)
    except (OSError, ValueError) as e:
        log("warning: auc_vs_cameras_detector.png not drawn: %s" % e)

