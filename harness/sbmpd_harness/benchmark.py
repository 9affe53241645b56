"""The accuracy benchmark of issue 4: the poster's table (AUC 0.988 / 0.972) and the strict
protocol, with ablations, on a folder of BVH clips.

  harness/benchmark --mocap DIR --out RUN [--quick] [--frames N] [--seed S] [--strict-seed S]
                    [--window M] [--jobs J] [--exports DIR] [--gate AUC] [--no-ablations]
                    [--publish DIR] [--config FILE] [--backend local|slurm [--partition P]
                    [--account A] [--time T] [--cpus-per-task C] [--retries R]]
                    [--only CLIP ...] [--detector [--cameras N]]

Defaults come from the study config (sbmpd.toml, with --config FILE merged over it): the
detector's window m ([similarity] window_m), the ground truth's m ([evaluation] tgt_window_m,
which --window never moves), the protocols' thresholds, the cut rule ([matching]), every
[triangulation] setting (passed to `sbmpd triangulate` explicitly), the noise profile and rig.

Stages (each reads what the previous one wrote; exports are cached and skipped when unchanged):
  1. export  harness/export_batch per export configuration (poster: no yaw/offset; strict:
             --strict-seed per-clip yaw and floor offset; noise profile, --noise-scale);
  2. skeletons  sbmpd triangulate per clip (robust, or plain least squares; camera subsets as the
             export's --cameras rule would pick them), or the true landmarks.csv;
  3. score   sbmpd similarity over all clips concatenated, filtered within each clip pair's block
             (the temporal filter never crosses clips; order: RUN/clips.json);
  4. truth   sbmpd tgt over the clips' vertices.npy (the method's m);
  5. roc     sbmpd roc per variant and protocol (numbers only); plots (matplotlib, plots.py);
             RUN/summary.json and RUN/summary.md.
--detector (detector mode, docs/detector.md; module detector_bench.py) adds, on the same clips and
frames: exports with the detector-fit profile and with renders of --cameras N views (default 12),
the real 2D detector on the renders (harness/detect per clip, through the backend and its cache),
and a three-column summary (projected + openpose-like, projected + detector-fit, real detector)
under both protocols, with the AUC at the benchmark's smaller camera counts.
--backend slurm runs every fan-out (exports, triangulation per clip, TGT per protocol, similarity
and matchpoints per clip pair) as Slurm job arrays (docs/slurm.md); --backend local (default)
runs them here, --jobs at a time. Both keep logs and a command cache in RUN/.tasks/ (a rerun skips
commands whose inputs and outputs are unchanged) and give the same outputs.
Exit status: 0; 1 when the default all-pairs AUC (poster protocol) is below --gate (0.95),
the CI gate; 2 on bad arguments or a failed stage (one line naming it).
"""

import argparse
import os
import sys
import time

from . import REPO, backend, config, detector_bench, report, stages
from .hashing import sha256_file
from .stages import Evaluation, StageError, export_all, glb_truth_check, log, read_exported_clips, truth_stage


def parse_args(argv):
    """The command line, its defaults from the study config; args.config_data is the resolved config."""
    cfg = config.from_argv(argv, "benchmark")
    tri, sim, match, ev, exp = (cfg[k] for k in ("triangulation", "similarity", "matching", "evaluation", "export"))
    ap = argparse.ArgumentParser(prog="benchmark", description=__doc__.split("\n\n")[0],
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mocap", required=True, help="folder of BVH clips (e.g. ../shared/mocap)")
    ap.add_argument("--out", required=True, help="run folder (summary.json, summary.md, plots, matrices)")
    ap.add_argument("--quick", action="store_true", help="CI mode: the first 60 frames of each clip (all cameras)")
    ap.add_argument("--frames", type=int, help="keep the first N frames of each clip (default: all; --quick: 60)")
    ap.add_argument("--seed", type=int, default=1, help="detection noise seed (default 1)")
    ap.add_argument("--strict-seed", type=int, default=1, help="strict protocol's per-clip yaw/offset seed (default 1)")
    ap.add_argument("--window", type=int, default=sim["window_m"],
                    help="the detector's temporal filter m (default %(default)s); the ground truth keeps the "
                         "config's [evaluation] tgt_window_m")
    ap.add_argument("--avatar", default=exp["avatar"],
                    help="body shape of the avatar every clip is exported with (rigs/avatar.json; default "
                         "%(default)s); harness/benchmark_shapes runs several")
    ap.add_argument("--joint-weights", default=sim["joint_weights"],
                    help="per-joint weights of the detector's alignment and distance (default %(default)s); the "
                         "ablation table also shows the other of uniform / body-surface")
    ap.add_argument("--threshold", type=float, default=ev["tgt_threshold"],
                    help="poster protocol: similar when normalised TGT < this (default %(default)s)")
    ap.add_argument("--strict-m", type=float, default=ev["strict_m"],
                    help="strict protocol: similar when TGT < this, metres (default %(default)s)")
    ap.add_argument("--cut-threshold", type=float, default=match["threshold"],
                    help="cuts: local minima of S'/max(S') below this (default %(default)s)")
    ap.add_argument("--cut-max-joint-m", type=float, default=match["max_mean_joint_m"],
                    help="cuts also need a mean joint distance S'/25 below this, metres (default %(default)s; 0 = "
                         "the normalised threshold alone)")
    ap.add_argument("--max-reprojection-px", type=float, default=tri["max_reprojection_px"],
                    help="robust triangulation bound (default %(default)s)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel exports/processes")
    ap.add_argument("--exports", help="export cache folder (default: results/cache/exports/<frames>)")
    ap.add_argument("--sbmpd", default=os.path.join(REPO, "build", "sbmpd"), help="the sbmpd executable")
    ap.add_argument("--gate", type=float, default=0.95, help="fail when the default all-pairs AUC is below (default 0.95)")
    ap.add_argument("--no-ablations", action="store_true", help="only the default configuration and the joint-weights comparison (no extra exports)")
    ap.add_argument("--publish", help="also copy the small outputs (summary.json, summary.md, plots/) to this "
                                      "folder, e.g. results/benchmark/mocap (large arrays stay in --out)")
    ap.add_argument("--only", nargs="+", metavar="CLIP",
                    help="only these clips of --mocap (file names without .bvh)")
    detector_bench.add_arguments(ap)
    config.add_argument(ap)
    backend.add_arguments(ap)
    args = ap.parse_args(argv)
    backend.check_arguments(ap, args)
    if args.quick and args.frames is None:
        args.frames = 60
    detector_bench.check_arguments(ap, args)
    args.config_data = cfg
    args.truth_window = ev["tgt_window_m"]
    args.min_confidence, args.min_views = tri["min_confidence"], tri["min_views"]
    args.triangulation = tri
    args.noise, args.rig = exp["noise"], exp["rig"]
    return args


def input_clips(args):
    """The clips of --mocap (sorted file names) with their hashes; StageError on a bad folder or
    a missing build."""
    if not os.path.isdir(args.mocap):
        raise StageError("%s: no such folder" % args.mocap)
    if not os.access(args.sbmpd, os.X_OK):
        raise StageError("%s: not built (run harness/build)" % args.sbmpd)
    bvhs = sorted(f for f in os.listdir(args.mocap) if f.lower().endswith(".bvh"))
    if not bvhs:
        raise StageError("%s: no .bvh files" % args.mocap)
    if args.only:
        missing = [n for n in args.only if n + ".bvh" not in bvhs and n not in bvhs]
        if missing:
            raise StageError("%s: no clip %s (--only)" % (args.mocap, ", ".join(missing)))
        bvhs = [f for f in bvhs if os.path.splitext(f)[0] in args.only or f in args.only]
    return [{"name": os.path.splitext(f)[0], "bvh": os.path.abspath(os.path.join(args.mocap, f)),
             "bvh_sha256": sha256_file(os.path.join(args.mocap, f))} for f in bvhs]


def main(argv):
    """The whole benchmark (stages in module stages.py, outputs in report.py)."""
    args = parse_args(argv)
    try:
        clips = input_clips(args)
    except StageError as e:
        print("benchmark: error: %s" % e, file=sys.stderr)
        return 2
    exports_root = args.exports or os.path.join(REPO, "results", "cache", "exports",
                                                "frames%d" % args.frames if args.frames else "all")
    if args.avatar != "default":
        exports_root = os.path.join(exports_root, "avatar-" + args.avatar)
    run_dir = os.path.abspath(args.out)
    os.makedirs(run_dir, exist_ok=True)
    sbmpd = os.path.abspath(args.sbmpd)
    stage_seconds = {}
    try:
        stages.use_backend(args, run_dir)
        t = time.monotonic()
        exports = export_all(args, clips, exports_root)
        if args.detector:
            with detector_bench.render_progress(args, clips, exports_root):
                exports.update(export_all(args, clips, exports_root, detector_bench.export_configs(args)))
        stage_seconds["export"] = time.monotonic() - t
        t = time.monotonic()
        blocks = read_exported_clips(clips, exports, run_dir)
        truth = truth_stage(args, sbmpd, exports, clips, run_dir)
        glb_diff = glb_truth_check(args, sbmpd, exports, clips, run_dir, truth)
        stage_seconds["truth"] = time.monotonic() - t
        if args.detector:
            t = time.monotonic()
            rates = detector_bench.detect_stage(args, exports, clips, run_dir)
            stage_seconds["detect"] = time.monotonic() - t
        t = time.monotonic()
        ev = Evaluation(args, sbmpd, exports, clips, truth, blocks, run_dir, glb_diff)
        ev.run()
        if args.detector:
            joint_errors = detector_bench.evaluate(ev, args)
        stage_seconds["skeletons_scores_roc"] = time.monotonic() - t
    except StageError as e:
        print("benchmark: error: %s" % e, file=sys.stderr)
        return 2
    except backend.InterruptedRun as e:  # Ctrl-C under Slurm: the jobs are cancelled
        print("benchmark: %s" % e, file=sys.stderr)
        return 128 + e.signum
    t = time.monotonic()
    curves = report.draw_plots(args, run_dir, clips, ev.results)
    stage_seconds["plots"] = time.monotonic() - t
    s = report.summary(args, argv, sbmpd, clips, exports, truth, ev, curves, stage_seconds)
    if args.detector:
        s["detector"] = detector_bench.summary(args, ev, rates, joint_errors)
        detector_bench.plot(run_dir, s)
    report.write(run_dir, s)
    log("wrote %s (wall %.1f s)" % (os.path.join(run_dir, "summary.json"), s["metadata"]["wall_seconds"]))
    if args.publish:
        report.publish(run_dir, args.publish)
    if not s["gate"]["passed"]:
        print("benchmark: gate failed: default all-pairs AUC %.4f < %.2f" % (s["auc"]["all_pairs"], args.gate),
              file=sys.stderr)
        return 1
    return 0
