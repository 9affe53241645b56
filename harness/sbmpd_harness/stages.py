"""The stages of the accuracy benchmark (harness/benchmark, sbmpd_harness.benchmark): export,
skeletons, scores, ground truth, ROC and cut precision. Each stage runs the `sbmpd` commands or
the batch exporter and returns what the next one reads; a failed command raises StageError with
one line naming it."""

import itertools
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import REPO, backend, skeleton_io
from .provenance import git_revision, repo_relative_command  # noqa: F401 (report and shapes read git_revision here)
from .rig import camera_subset

NOISE_SCALES = [0.0, 0.5, 1.0, 2.0, 4.0]
CAMERA_COUNTS = [53, 24, 12, 8, 4]
PROTOCOLS = ("poster", "strict")
T0 = time.monotonic()


class StageError(Exception):
    """A benchmark stage that failed; the message names the command or file."""
    pass


def log(msg):
    """A progress line on stderr with the seconds since the benchmark started."""
    print("benchmark [%6.1f s] %s" % (time.monotonic() - T0, msg), file=sys.stderr, flush=True)


def fmt(x):
    """An AUC or share for logs and tables: 4 decimals, a dash when missing."""
    return "—" if x is None else "%.4f" % x


def run(cmd, quiet=True, capture=False):
    """Runs one command; its stdout when `capture`. StageError with its last stderr line on failure."""
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE if (quiet or capture) else None,
                           stderr=subprocess.PIPE if quiet else None, text=True)
    except OSError as e:
        raise StageError("%s: %s" % (cmd[0], e))
    if p.returncode != 0:
        err = (p.stderr or "").strip().splitlines()
        raise StageError("%s failed (exit %d): %s" % (os.path.basename(cmd[0]) + " " + cmd[1],
                                                      p.returncode, err[-1] if err else ""))
    return p.stdout


RUNNER = None  # (backend, work folder) of the fan-outs: use_backend(); None = local, no cache
CALLS = itertools.count(1)


def use_backend(args, run_dir):
    """Every later run_all() runs on the backend args.backend names (--backend local|slurm), with
    its logs, Slurm files and command cache in RUN/.tasks/ (a rerun skips commands whose inputs and
    outputs are unchanged). StageError when the backend cannot be used."""
    global RUNNER
    work = os.path.join(run_dir, ".tasks")
    try:
        RUNNER = (backend.make(args, os.path.join(work, "slurm"), "bench", args.jobs), work)
    except backend.BackendError as e:
        raise StageError(str(e)) from None


def run_all(jobs, cmds, capture=False, names=None, outputs=None, label=None, key_files=None):
    """Runs the commands on the chosen backend (local: `jobs` at a time; use_backend()); their
    stdouts in order when `capture`. names: one per command for messages; outputs: the files each
    writes (checked, and the command cache's key); label: the batch's name in logs and progress
    (default: the first command's subcommand); key_files: files every command reads without naming
    them (its code), part of the command cache's key. StageError naming the first failed command."""
    if not cmds:
        return []
    sub = label or (os.path.basename(cmds[0][1]) if len(cmds[0]) > 1 else "cmd")
    label = "%03d-%s" % (next(CALLS), sub)
    try:
        if RUNNER is None:
            with tempfile.TemporaryDirectory(prefix="sbmpd-bench-") as tmp:
                return backend.run_commands(backend.LocalBackend(jobs), cmds, tmp, label, capture, names, outputs,
                                            cache=False)
        return backend.run_commands(RUNNER[0], cmds, RUNNER[1], label, capture, names, outputs, key_files=key_files)
    except backend.InterruptedRun:
        raise  # the driver ends with 128 + signal (benchmark.main)
    except backend.BackendError as e:
        raise StageError(str(e)) from None


# ---------------------------------------------------------------- 1. export
def export_configs(args):
    """name -> (protocol, noise profile, noise scale) of every export the run needs."""
    noise = args.noise
    cfg = {"poster_openpose": ("poster", noise, 1.0), "strict_openpose": ("strict", noise, 1.0)}
    if not args.no_ablations:
        cfg["poster_perfect"] = ("poster", "perfect", 1.0)
        cfg["strict_perfect"] = ("strict", "perfect", 1.0)
        for k in NOISE_SCALES:
            if k != 1.0:
                cfg["strict_noise%g" % k] = ("strict", noise, k)
    return cfg


PERFECT_SEED = 1


def export_all(args, clips, exports_root, configs=None):
    """harness/export_batch per export configuration (cached: unchanged clips are skipped); the
    configurations of export_configs(args), or `configs` (name -> (protocol, noise, scale[, extra
    export_clip.py arguments]), e.g. the detector mode's)."""
    done = {}
    for name, spec in (configs or export_configs(args)).items():
        protocol, noise, scale = spec[:3]
        extra = (["--noise-scale", "%g" % scale] if scale != 1.0 else []) + list(spec[3] if len(spec) > 3 else [])
        out = os.path.join(exports_root, name)
        # A perfect export draws no noise: one export (and its renders and detections) serves every
        # --seed, so it is always made with seed 1.
        seed = PERFECT_SEED if noise == "perfect" else args.seed
        cmd = [os.path.join(REPO, "harness", "export_batch"), "--clips"] + [c["bvh"] for c in clips] + [
            "--out", out, "--noise", noise, "--seed", str(seed), "--jobs", str(args.jobs),
            "--avatar", args.avatar]
        if args.frames:
            cmd += ["--frames", str(args.frames)]
        if args.config:
            cmd += ["--config", os.path.abspath(args.config)]
        if protocol == "strict":
            cmd += ["--strict-seed", str(args.strict_seed)]
        if getattr(args, "backend", "local") != "local":
            cmd += backend.forward_arguments(args)
        if extra:
            cmd += ["--extra-args"] + extra
        log("export %s (%s, noise %s x %g)" % (name, protocol, noise, scale))
        t = time.monotonic()
        p = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if p.returncode != 0:
            lines = [line for line in p.stderr.splitlines() if line.strip()]
            raise StageError("export %s failed: %s" % (name, lines[-1] if lines else "exit %d" % p.returncode))
        summary = [line for line in p.stderr.splitlines() if "exported" in line and "skipped" in line]
        log("  %s (%.1f s)" % (summary[-1].replace("export_batch: ", "") if summary else "done",
                               time.monotonic() - t))
        done[name] = {"dir": out, "protocol": protocol, "noise": noise, "noise_scale": scale,
                      "command": repo_relative_command(cmd)}
    return done


def read_exported_clips(clips, exports, run_dir):
    """Frame counts and export metadata of every clip (all exports must agree on the frames), the
    clips' blocks in the concatenated matrices; writes RUN/clips.json and returns its path."""
    for c in clips:
        with open(os.path.join(exports["poster_openpose"]["dir"], c["name"], "clip.json")) as f:
            cj = json.load(f)
        c["frames"] = int(cj["frames"])
        c["fps"] = cj.get("fps", 30)
        c["skeleton_family"] = cj.get("skeleton_family")
        for name, e in exports.items():
            with open(os.path.join(e["dir"], c["name"], "clip.json")) as f:
                other = json.load(f)
            if int(other["frames"]) != c["frames"]:
                raise StageError("%s/%s: %s frames, the poster export has %d" % (
                    e["dir"], c["name"], other["frames"], c["frames"]))
            c.setdefault("exports", {})[name] = {k: other.get(k) for k in (
                "yaw_deg", "offset_xy", "noise_profile", "noise_scale", "seed", "camera_count")}
    begin = 0
    for c in clips:
        c["begin"], c["end"] = begin, begin + c["frames"]
        begin = c["end"]
    blocks = os.path.join(run_dir, "clips.json")
    with open(blocks, "w") as f:
        json.dump({"clips": [{k: c[k] for k in ("name", "frames", "fps", "bvh_sha256",
                                                "skeleton_family", "exports")} for c in clips]}, f, indent=1)
    return blocks


# ---------------------------------------------------------------- 4. truth
def truth_stage(args, sbmpd, exports, clips, run_dir):
    """`sbmpd tgt` per protocol over the clips' vertices.npy (the vertices do not depend on the
    noise), filtered with the method's m (the config's [evaluation] tgt_window_m; never the swept
    detector window). Returns {protocol: {"normalized", "metres", "info"}}."""
    truth, cmds, outs = {}, [], []
    for protocol in PROTOCOLS:
        e = exports["%s_openpose" % protocol]
        d = os.path.join(run_dir, "truth", protocol)
        os.makedirs(d, exist_ok=True)
        outs.append([os.path.join(d, "truth.npy"), os.path.join(d, "truth_m.npy")])
        cmds.append([sbmpd, "tgt"] + [os.path.join(e["dir"], c["name"]) for c in clips] + [
            "--window", str(args.truth_window), "-o", outs[-1][0], "--metres", outs[-1][1], "--json"])
    infos = run_all(args.jobs, cmds, capture=True, names=["tgt %s" % p for p in PROTOCOLS], outputs=outs)
    for protocol, (norm, metres), out in zip(PROTOCOLS, outs, infos):
        info = json.loads(out)
        truth[protocol] = {"normalized": norm, "metres": metres, "info": info}
        log("tgt %s: %d frames x %d vertices, max %.3f m, %.3g vertex-pair distances/s (%s)" % (
            protocol, info["frames"], info["vertices"], info["max_filtered_metres"],
            info["vertex_pair_distances_per_second"], info["kernel"]))
    return truth


def glb_truth_check(args, sbmpd, exports, clips, run_dir, truth):
    """The poster truth again from avatar.glb (its skin evaluated by sbmpd): the largest absolute
    difference to the vertices.npy truth, metres (None, with a warning, when it cannot be made)."""
    glb_m = os.path.join(run_dir, "truth", "poster", "truth_from_glb_m.npy")
    try:
        run([sbmpd, "tgt"] + [os.path.join(exports["poster_openpose"]["dir"], c["name"]) for c in clips] + [
            "--from-glb", "--window", str(args.truth_window), "-o", os.path.join(run_dir, "truth", "poster", "glb.npy"),
            "--metres", glb_m, "-q"])
        diff = float(np.nanmax(np.abs(np.load(glb_m) - np.load(truth["poster"]["metres"]))))
        log("tgt from avatar.glb: max difference to vertices.npy %.2g m" % diff)
    except (StageError, ValueError) as e:
        diff = None
        log("warning: TGT from avatar.glb not compared: %s" % e)
    return diff


# ---------------------------------------------------------------- 2. skeletons
def triangulate_command(args, sbmpd, calib, keypoints, out, robust):
    """`sbmpd triangulate` with every [triangulation] setting of the study config given explicitly
    (so the run's metadata is what triangulate used); plain least squares when not `robust`."""
    cmd = [sbmpd, "triangulate", "--calib", calib, "--keypoints", keypoints, "-o", out, "-q",
           "--max-reprojection-px", str(args.max_reprojection_px if robust else 0),
           "--min-confidence", repr(args.min_confidence), "--min-views", str(args.min_views),
           "--max-gap", str(args.triangulation["max_gap"]),
           "--association-px", repr(float(args.triangulation["association_px"])),
           "--model", args.triangulation["model"]]
    if args.triangulation["weight_by_confidence"]:
        cmd.append("--weight-by-confidence")
    if not args.triangulation["view_labelling"]:
        cmd.append("--no-view-labelling")
    if not args.triangulation["consensus"]:
        cmd.append("--no-consensus")
    return cmd


def skeletons(args, sbmpd, export, clips, source, robust, cameras, run_dir, cache):
    """Per-clip skeleton CSVs of one detector input (triangulated, or the true landmarks.csv);
    cached by (export, source, robust, cameras)."""
    key = (export["dir"], source, robust, cameras)
    if key in cache:
        return cache[key]
    tag = "%s_%s%s%s" % (os.path.basename(export["dir"]), source, "" if robust else "_plain",
                         "" if cameras == CAMERA_COUNTS[0] else "_cams%d" % cameras)
    out_dir = os.path.join(run_dir, "skeletons", tag)
    os.makedirs(out_dir, exist_ok=True)
    jobs, paths, names = [], [], []
    for c in clips:
        d = os.path.join(export["dir"], c["name"])
        path = os.path.join(out_dir, c["name"] + ".csv")
        paths.append(path)
        if source == "landmarks":
            shutil.copyfile(os.path.join(d, "landmarks.csv"), path)
            continue
        calib, kp = os.path.join(d, "calibration.toml"), os.path.join(d, "keypoints")
        if cameras != CAMERA_COUNTS[0]:
            calib, kp, _ = camera_subset(cameras, calib, kp, os.path.join(out_dir, "cams", c["name"]), args.rig)
        jobs.append(triangulate_command(args, sbmpd, calib, kp, path, robust))
        names.append("triangulate %s/%s" % (tag, c["name"]))
    run_all(args.jobs, jobs, names=names, outputs=[[j[j.index("-o") + 1]] for j in jobs])
    cache[key] = paths
    return paths


# ---------------------------------------------------------------- 3. scores
def detector_flags(args, window, align, weights):
    """The `sbmpd similarity` / `matchpoints` flags of one detector variant (the rest of the method
    comes from the study config, passed on with --config)."""
    flags = ["--window", str(window), "--joint-weights", weights]
    if not align:
        flags.append("--no-align")
    if args.config:
        flags += ["--config", os.path.abspath(args.config)]
    return flags


def score_matrix(args, sbmpd, csvs, frames, window, align, weights, heatmap_dir=None):
    """The filtered distance over all clips concatenated, one `sbmpd similarity` per clip pair
    (with a heatmap per pair in `heatmap_dir`)."""
    starts = np.concatenate([[0], np.cumsum(frames)])
    n = int(starts[-1])
    S = np.full((n, n), np.nan)
    with tempfile.TemporaryDirectory(prefix="sbmpd-bench-") as tmp:
        jobs = []
        for a in range(len(csvs)):
            for b in range(a, len(csvs)):
                out = os.path.join(tmp, "%d_%d.npy" % (a, b))
                cmd = [sbmpd, "similarity", csvs[a]] + ([] if a == b else [csvs[b]]) + [
                    "-o", out] + detector_flags(args, window, align, weights)
                if heatmap_dir:
                    stems = [os.path.splitext(os.path.basename(p))[0] for p in (csvs[a], csvs[b])]
                    cmd += ["--heatmap", os.path.join(heatmap_dir, "%s__%s.png" % tuple(stems)),
                            "--threshold", str(args.cut_threshold)]
                jobs.append((a, b, out, cmd))
        run_all(args.jobs, [j[3] for j in jobs], names=["similarity %s x %s" % (
            os.path.basename(csvs[a]), os.path.basename(csvs[b])) for a, b, _, _ in jobs],
            outputs=[[out] + cmd[cmd.index("--heatmap") + 1:cmd.index("--heatmap") + 2] if "--heatmap" in cmd
                     else [out] for _, _, out, cmd in jobs])
        for a, b, out, _ in jobs:
            block = np.load(out)
            if block.shape != (frames[a], frames[b]):
                raise StageError("similarity of %s x %s: shape %s, expected %s" % (
                    csvs[a], csvs[b], block.shape, (frames[a], frames[b])))
            S[starts[a]:starts[a + 1], starts[b]:starts[b + 1]] = block
            S[starts[b]:starts[b + 1], starts[a]:starts[a + 1]] = block.T
    return S


def roc(args, sbmpd, score_path, truth_path, blocks, out_dir, strict):
    """`sbmpd roc` of one score against one truth (numbers only: roc.csv and auc.json; the
    benchmark draws every plot itself, plots.py); its JSON summary."""
    cmd = [sbmpd, "roc", "--score", score_path, "--truth", truth_path, "--blocks", blocks, "-o", out_dir,
           "--window", str(args.window), "--max-points", "1500", "--json"]  # the band: sbmpd's 2m
    if strict:
        cmd += ["--truth-is-metres", "--strict-m", str(args.strict_m)]
    else:
        cmd += ["--threshold", str(args.threshold)]
    return json.loads(run(cmd, capture=True))


def cut_precision(args, sbmpd, csvs, clips, truth_m, truth_norm, max_joint_m=0.0, weights=None):
    """The cuts `sbmpd matchpoints` chooses for every clip pair (a <= b; the score is symmetric)
    and the share whose filtered TGT is below strict_m (and below the normalised threshold).
    max_joint_m > 0 adds matchpoints' absolute criterion (mean joint distance S'/25 below it)."""
    Tm, Tn = np.load(truth_m), np.load(truth_norm)
    jobs = []
    for a in range(len(csvs)):
        for b in range(a, len(csvs)):
            cmd = [sbmpd, "matchpoints", csvs[a]] + ([] if a == b else [csvs[b]]) + [
                "--threshold", str(args.cut_threshold), "--max-joint-m", str(max_joint_m), "--json"] + (
                detector_flags(args, args.window, True, weights or args.joint_weights))
            jobs.append((a, b, cmd))
    outs = [json.loads(o) for o in run_all(args.jobs, [j[2] for j in jobs], capture=True, names=[
        "matchpoints %s x %s" % (os.path.basename(csvs[a]), os.path.basename(csvs[b])) for a, b, _ in jobs])]
    values, values_norm, per_pair = [], [], {}
    for (a, b, _), out in zip(jobs, outs):
        for c in out.get("cuts", []):
            r, q = clips[a]["begin"] + int(c["from"]), clips[b]["begin"] + int(c["to"])
            values.append(float(Tm[r, q]))
            values_norm.append(float(Tn[r, q]))
        per_pair["%s->%s" % (clips[a]["name"], clips[b]["name"])] = len(out.get("cuts", []))
    v = np.array(values)
    vn = np.array(values_norm)
    return {"cuts": len(v), "max_joint_m": max_joint_m,
            "precision_strict": float((v < args.strict_m).mean()) if len(v) else None,
            "precision_poster": float((vn < args.threshold).mean()) if len(v) else None,
            "median_tgt_m": float(np.median(v)) if len(v) else None,
            "cuts_per_clip_pair": per_pair}


# ---------------------------------------------------------------- 2-3, 5: variants
def other_weights(args):
    """The joint weights the ablation table sets beside the default: uniform (the poster's) when
    the default is another set, else body-surface."""
    return "body-surface" if args.joint_weights == "uniform" else "uniform"


def variants(args):
    """(name, export key, skeleton source, robust, cameras, align, detector window, joint weights)
    of the default and, unless --no-ablations, every ablation; both protocols each."""
    full, w = CAMERA_COUNTS[0], args.joint_weights
    out = [("default", "openpose", "triangulated", True, full, True, args.window, w)]
    # The joint-weights comparison needs no extra export: it is run even with --no-ablations.
    other = other_weights(args)
    out += [("%s_weights" % other.replace("-", "_"), "openpose", "triangulated", True, full, True, args.window, other)]
    if not args.no_ablations:
        out += [("perfect_noise", "perfect", "triangulated", True, full, True, args.window, w),
                ("plain_least_squares", "openpose", "triangulated", False, full, True, args.window, w),
                ("no_alignment", "openpose", "triangulated", True, full, False, args.window, w),
                ("no_temporal_filter", "openpose", "triangulated", True, full, True, 0, w),
                ("ground_truth_landmarks", "openpose", "landmarks", True, full, True, args.window, w),
                ("ground_truth_landmarks_%s_weights" % other.replace("-", "_"), "openpose", "landmarks", True,
                 full, True, args.window, other)]
    return out


def curve_variants(args):
    """(name, export key, cameras, noise scale) of the strict-protocol sweeps (noise, cameras)."""
    out = []
    if not args.no_ablations:
        for k in NOISE_SCALES:
            if k != 1.0:
                out.append(("noise_scale_%g" % k, "noise%g" % k, CAMERA_COUNTS[0], k))
        for n in CAMERA_COUNTS:
            if n != CAMERA_COUNTS[0]:
                out.append(("cameras_%d" % n, "openpose", n, 1.0))
    return out


class Evaluation:
    """Skeletons -> scores -> ROC for every variant and protocol of one run; collects `results`
    (name -> protocol -> `sbmpd roc` JSON), `cuts` and `consistency` checks."""

    def __init__(self, args, sbmpd, exports, clips, truth, blocks, run_dir, glb_diff):
        self.args, self.sbmpd, self.exports, self.clips = args, sbmpd, exports, clips
        self.truth, self.blocks, self.run_dir = truth, blocks, run_dir
        self.frames = [c["frames"] for c in clips]
        self.cache, self.results, self.cuts = {}, {}, {}
        self.consistency = {"tgt_from_glb_vs_npy_max_abs_m": glb_diff}

    def evaluate(self, name, protocol, export_key, source, robust, cameras, align, window, weights):
        """One variant under one protocol."""
        args, sbmpd, run_dir = self.args, self.sbmpd, self.run_dir
        e = self.exports["%s_%s" % (protocol, export_key)]
        csvs = skeletons(args, sbmpd, e, self.clips, source, robust, cameras, run_dir, self.cache)
        d = os.path.join(run_dir, "roc", "%s_%s" % (name, protocol))
        os.makedirs(d, exist_ok=True)
        # The path a user runs: one `sbmpd similarity ALL.csv --clips clips.json` over all clips
        # concatenated (the temporal filter within each clip pair's block), normalised by its
        # maximum, scored by `sbmpd roc`.
        all_csv = os.path.join(d, "all_clips.csv")
        skeleton_io.concatenate(csvs, all_csv)
        filtered = os.path.join(d, "filtered.npy")
        score_path = os.path.join(d, "score.npy")
        run([sbmpd, "similarity", all_csv, "--clips", self.blocks, "-o", filtered, "--normalized", score_path]
            + detector_flags(args, window, align, weights))
        strict = protocol == "strict"
        truth = self.truth[protocol]
        r = roc(args, sbmpd, score_path, truth["metres" if strict else "normalized"], self.blocks, d, strict)
        os.remove(filtered)
        os.remove(all_csv)
        if name == "default" and protocol == "poster":
            self.check_per_pair_route(csvs, window, align, weights, score_path)
        self.results.setdefault(name, {})[protocol] = r
        a = r["auc"]
        log("%-24s %-6s all pairs %s  self %s  self off-band %s" % (
            name, protocol, fmt(a["all_pairs"]), fmt(a["self_similarity"]), fmt(a["self_similarity_off_band"])))
        if name == "default":
            target = os.path.join(run_dir, "all_pairs" if protocol == "poster" else "strict")
            os.makedirs(target, exist_ok=True)
            shutil.copyfile(score_path, os.path.join(target, "score.npy"))
            shutil.copyfile(truth["normalized" if protocol == "poster" else "metres"],
                            os.path.join(target, "truth.npy" if protocol == "poster" else "truth_m.npy"))
            if strict:
                self.measure_cuts(csvs)
        elif strict and name == "%s_weights" % other_weights(args).replace("-", "_"):
            truth_s = self.truth["strict"]
            try:
                self.cuts["strict_" + name] = cut_precision(args, sbmpd, csvs, self.clips, truth_s["metres"],
                                                            truth_s["normalized"], args.cut_max_joint_m, weights)
            except StageError as e:
                log("warning: cut precision (%s) not measured: %s" % (name, e))
            os.remove(score_path)
        else:
            os.remove(score_path)  # ablation matrices are not kept (roc.csv and auc.json are)

    def check_per_pair_route(self, csvs, window, align, weights, score_path):
        """Heatmaps per clip pair, and a check that the per-pair route gives the same matrix as the
        concatenated one."""
        heat = os.path.join(self.run_dir, "heatmaps")
        os.makedirs(heat, exist_ok=True)
        S = score_matrix(self.args, self.sbmpd, csvs, self.frames, window, align, weights, heat)
        diff = np.nanmax(np.abs(S / np.nanmax(S) - np.load(score_path)))
        self.consistency["per_pair_vs_concatenated_max_abs_diff"] = float(diff)
        if not diff < 1e-9:
            raise StageError("per-pair similarity and the concatenated route differ by %g" % diff)

    def measure_cuts(self, csvs):
        """Cut precision on the strict exports, with and without the absolute criterion."""
        args, truth = self.args, self.truth["strict"]
        try:
            self.cuts["strict"] = cut_precision(args, self.sbmpd, csvs, self.clips, truth["metres"],
                                                truth["normalized"], args.cut_max_joint_m)
            self.cuts["threshold_only"] = cut_precision(args, self.sbmpd, csvs, self.clips, truth["metres"],
                                                        truth["normalized"])
            for key in ("strict", "threshold_only"):
                c = self.cuts[key]
                log("cuts (strict exports, max joint %g m): %d chosen, %s below %g m, %s below normalised %g" % (
                    c["max_joint_m"], c["cuts"], fmt(c["precision_strict"]), args.strict_m,
                    fmt(c["precision_poster"]), args.threshold))
        except StageError as e:
            log("warning: cut precision not measured: %s" % e)

    def run(self):
        """Every variant under both protocols, then the strict sweeps."""
        for name, export_key, source, robust, cameras, align, window, weights in variants(self.args):
            for protocol in PROTOCOLS:
                self.evaluate(name, protocol, export_key, source, robust, cameras, align, window, weights)
        for name, export_key, cameras, _ in curve_variants(self.args):
            self.evaluate(name, "strict", export_key, "triangulated", True, cameras, True, self.args.window,
                          self.args.joint_weights)
