"""The benchmark per body shape (issue: weights not tuned to one mesh).

  harness/benchmark_shapes --mocap DIR --out RUN [--shapes default,tall-slim,...] [--quick]
                           [--frames N] [--jobs J] [--exports DIR] [--sbmpd EXE] [--publish DIR]
                           [--config FILE] [--joint-weights W]

Runs harness/benchmark once per avatar shape of rigs/avatar.json (each clip exported with that
shape, its TGT on that shape's own mesh; the default configuration plus the joint-weights
comparison, no other ablations) into RUN/<shape>/, then writes RUN/summary_shapes.json,
RUN/summary_shapes.md and RUN/plots/shapes.png: every protocol's AUCs and the cut precision per
shape, for the default weights and the other of uniform / body-surface side by side, and over
the shapes their mean and their worst ("pooled over shapes": each shape is its own study, since a
cut between two performers is no cut).
"""
import argparse
import json
import os
import shutil
import sys

from . import REPO, benchmark, config, plots
from .stages import log, other_weights

MEASURES = [  # (label, getter of a summary's default detector, getter of an ablation entry)
    ("poster self (pooled)", lambda s: s["auc"]["self_similarity"], lambda a: a["auc"]["self_similarity"]),
    ("poster self (mean of clips)", lambda s: s["auc"]["self_similarity_mean_of_clips"],
     lambda a: a["auc"]["self_similarity_mean_of_clips"]),
    ("poster all pairs", lambda s: s["auc"]["all_pairs"], lambda a: a["auc"]["all_pairs"]),
    ("strict self off band", lambda s: s["auc_strict"]["self_similarity_off_band"],
     lambda a: a["auc_strict"]["self_similarity_off_band"]),
    ("strict all pairs", lambda s: s["auc_strict"]["all_pairs"], lambda a: a["auc_strict"]["all_pairs"]),
    ("cut precision", lambda s: s["cut_precision_strict"], lambda a: a.get("cut_precision_strict")),
]


def shape_names():
    with open(os.path.join(REPO, "rigs", "avatar.json")) as f:
        return list(json.load(f)["shapes"])


def parse_args(argv):
    cfg = config.from_argv(argv, "benchmark_shapes")
    ap = argparse.ArgumentParser(prog="benchmark_shapes", description=__doc__.split("\n\n")[0],
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mocap", required=True, help="folder of BVH clips")
    ap.add_argument("--out", required=True, help="run folder: one sub-folder per shape and the shape summaries")
    ap.add_argument("--shapes", default=",".join(shape_names()), help="comma-separated shapes (default: all)")
    ap.add_argument("--quick", action="store_true", help="60 frames per clip")
    ap.add_argument("--frames", type=int, help="keep the first N frames of each clip")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--joint-weights", default=cfg["similarity"]["joint_weights"])
    ap.add_argument("--exports", help="export cache folder (default: the benchmark's; a sub-folder per shape)")
    ap.add_argument("--sbmpd", help="the sbmpd executable (default: the benchmark's, build/sbmpd)")
    ap.add_argument("--publish", help="also copy summary_shapes.* and plots/shapes.png here")
    config.add_argument(ap)
    args = ap.parse_args(argv)
    known = shape_names()
    args.shape_list = [s for s in args.shapes.split(",") if s]
    for s in args.shape_list:
        if s not in known:
            ap.error("unknown shape %r (rigs/avatar.json has %s)" % (s, ", ".join(known)))
    return args


def summarise(args, per_shape):
    """The shape table: per shape and measure, the default weights' value and the other's."""
    other = other_weights(args)
    key = "%s_weights" % other.replace("-", "_")
    rows = {}
    for shape, s in per_shape.items():
        ab = s["ablations"].get(key, {})
        rows[shape] = {label: {"default": get(s), "other": oget(ab) if oget and ab else None}
                       for label, get, oget in MEASURES}
    over = {}
    for label, _, _ in MEASURES:
        for which in ("default", "other"):
            vals = [rows[sh][label][which] for sh in rows if rows[sh][label][which] is not None]
            over.setdefault(label, {})[which] = {"mean": sum(vals) / len(vals) if vals else None,
                                                 "worst": min(vals) if vals else None}
    return {"weights": {"default": args.joint_weights, "other": other}, "shapes": rows, "over_shapes": over,
            "runs": {sh: os.path.join(args.out, sh) for sh in per_shape},
            "metadata": {sh: {k: s["metadata"][k] for k in ("git_revision", "date_utc", "wall_seconds", "command")}
                         for sh, s in per_shape.items()}}


def fmt(x):
    return "—" if x is None else "%.4f" % x


def markdown(t):
    w = t["weights"]
    lines = ["# SBMPD benchmark per body shape", "",
             "Each shape is its own study (its clips exported with that avatar, TGT on its own mesh). "
             "Cells: %s weights / %s weights." % (w["default"], w["other"]), "",
             "| shape | " + " | ".join(label for label, _, _ in MEASURES) + " |",
             "|---|" + "---|" * len(MEASURES)]
    for shape, r in t["shapes"].items():
        lines.append("| %s | " % shape + " | ".join(
            "%s / %s" % (fmt(r[label]["default"]), fmt(r[label]["other"])) for label, _, _ in MEASURES) + " |")
    for stat in ("mean", "worst"):
        lines.append("| %s over shapes | " % stat + " | ".join(
            "%s / %s" % (fmt(t["over_shapes"][label]["default"][stat]), fmt(t["over_shapes"][label]["other"][stat]))
            for label, _, _ in MEASURES) + " |")
    revs = sorted({m["git_revision"] for m in t["metadata"].values()})
    lines += ["", "Runs: %s; git %s." % (", ".join("%s/" % s for s in t["shapes"]), ", ".join(revs)), ""]
    return "\n".join(lines)


def plot(t, out):
    """One panel per measure: the shapes' values, both weight sets side by side."""
    import numpy as np
    labels = [label for label, _, _ in MEASURES]
    shapes = list(t["shapes"])
    fig, axes = plots.plt.subplots(1, len(labels), figsize=(3.2 * len(labels), 3.6), squeeze=False)
    x = np.arange(len(shapes))
    for ax, label in zip(axes[0], labels):
        for k, which in enumerate(("default", "other")):
            vals = [t["shapes"][sh][label][which] for sh in shapes]
            ax.bar(x + (k - 0.5) * 0.38, [np.nan if v is None else v for v in vals], 0.38,
                   label="%s weights" % t["weights"][which])
        finite = [t["shapes"][sh][label][w] for sh in shapes for w in ("default", "other")
                  if t["shapes"][sh][label][w] is not None]
        if finite:
            ax.set_ylim(max(0.0, min(finite) - 0.02), 1.0005)
        ax.set_xticks(x)
        ax.set_xticklabels(shapes, rotation=40, ha="right", fontsize=8)
        ax.set_title(label, fontsize=9)
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    plots.save(fig, out)


def main(argv):
    args = parse_args(argv)
    out = os.path.abspath(args.out)
    os.makedirs(os.path.join(out, "plots"), exist_ok=True)
    per_shape = {}
    for shape in args.shape_list:
        log("== shape %s" % shape)
        # --out as the user gave it (relative stays relative): the runs record their command lines.
        bargs = ["--mocap", args.mocap, "--out", os.path.join(args.out, shape), "--avatar", shape, "--no-ablations",
                 "--jobs", str(args.jobs), "--joint-weights", args.joint_weights, "--gate", "0"]
        if args.quick:
            bargs.append("--quick")
        if args.frames:
            bargs += ["--frames", str(args.frames)]
        if args.config:
            bargs += ["--config", args.config]
        if args.exports:
            bargs += ["--exports", args.exports]
        if args.sbmpd:
            bargs += ["--sbmpd", args.sbmpd]
        rc = benchmark.main(bargs)
        if rc != 0:
            print("benchmark_shapes: error: the benchmark of shape %s failed (exit %d)" % (shape, rc),
                  file=sys.stderr)
            return rc
        with open(os.path.join(out, shape, "summary.json")) as f:
            per_shape[shape] = json.load(f)
    t = summarise(args, per_shape)
    for name, text in (("summary_shapes.json", json.dumps(t, indent=1) + "\n"), ("summary_shapes.md", markdown(t))):
        tmp = os.path.join(out, name + ".part")
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, os.path.join(out, name))
    plot(t, os.path.join(out, "plots", "shapes.png"))
    log("wrote %s" % os.path.join(out, "summary_shapes.md"))
    if args.publish:
        pub = os.path.abspath(args.publish)
        os.makedirs(os.path.join(pub, "plots"), exist_ok=True)
        for name in ("summary_shapes.json", "summary_shapes.md"):
            shutil.copyfile(os.path.join(out, name), os.path.join(pub, name))
        shutil.copyfile(os.path.join(out, "plots", "shapes.png"), os.path.join(pub, "plots", "shapes.png"))
    return 0
