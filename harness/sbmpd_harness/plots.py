"""Every plot of the harness, drawn with matplotlib (Agg): ROC curves from `sbmpd roc`'s roc.csv
with the exact AUCs of its auc.json, and AUC against a swept parameter. Each figure is written
through a temporary file renamed into place."""

import argparse
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_curves(path):
    """roc.csv (curve,threshold,fpr,tpr) -> {curve: (fpr list, tpr list)}."""
    curves = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            c = curves.setdefault(row["curve"], ([], []))
            c[0].append(float(row["fpr"]))
            c[1].append(float(row["tpr"]))
    return curves


def auc_of(csv_path, curve, auc_path=None):
    """The exact AUC of `curve` from auc.json's "curves" map (`auc_path`, else the auc.json beside
    the CSV); None when it is not there. Never integrated from the plotted points."""
    path = auc_path or os.path.join(os.path.dirname(os.path.abspath(csv_path)), "auc.json")
    try:
        with open(path) as f:
            return json.load(f).get("curves", {}).get(curve)
    except (OSError, ValueError):
        return None


def save(fig, out):
    """Writes the figure to `out` (PNG) through a temporary name, and closes it."""
    tmp = out + ".part.png"
    try:
        fig.savefig(tmp)
        os.replace(tmp, out)
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)


def plot_roc(out, curves, title="ROC", auc_path=None, log_panel=True):
    """ROC figure of `curves` [(roc.csv, curve name, legend label)], beside it (log_panel) the same
    curves with the FPR on a log axis, where AUCs near 1 differ visibly. Returns the number of
    curves drawn (a curve missing from its CSV is skipped with a warning); writes nothing when 0."""
    if log_panel:
        fig, axes = plt.subplots(1, 2, figsize=(12.0, 5.8), dpi=100)
    else:
        fig, ax = plt.subplots(figsize=(6.4, 6.0), dpi=110)
        axes = [ax]
    ax = axes[0]
    ax.plot([0, 1], [0, 1], color="0.75", lw=1, ls="--", label="chance")
    cache, drawn = {}, 0
    for csv_path, curve, label in curves:
        if csv_path not in cache:
            cache[csv_path] = read_curves(csv_path)
        if curve not in cache[csv_path]:
            print("plot_roc: %s: no curve '%s' (skipped)" % (csv_path, curve), file=sys.stderr)
            continue
        fpr, tpr = cache[csv_path][curve]
        auc = auc_of(csv_path, curve, auc_path)
        text = "%s (AUC %.4f)" % (label, auc) if isinstance(auc, (int, float)) else label
        line, = ax.plot(fpr, tpr, lw=1.6, label=text)
        if log_panel:
            axes[1].plot([max(x, 1e-5) for x in fpr], tpr, lw=1.6, color=line.get_color())
        drawn += 1
    if drawn == 0:
        plt.close(fig)
        return 0
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1.002)
    ax.set_xlabel("false positive rate")
    ax.set_ylabel("true positive rate")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=7)
    if log_panel:
        axes[1].set_xscale("log")
        axes[1].set_xlim(1e-4, 1)
        axes[1].set_ylim(0, 1.002)
        axes[1].set_xlabel("false positive rate (log)")
        axes[1].set_ylabel("true positive rate")
        axes[1].set_title("same curves, FPR on a log axis", fontsize=10)
        axes[1].grid(alpha=0.3, which="both")
    fig.tight_layout()
    save(fig, out)
    return drawn


def plot_auc_curve(out, x, series, xlabel="", title="", log_x=False):
    """AUC against one swept parameter: one line per (name, [y per x]) in `series` (None or NaN
    for a missing value), each point labelled with its AUC."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=110)
    for name, ys in series:
        if len(ys) != len(x):
            plt.close(fig)
            raise ValueError("series %s has %d values for %d x values" % (name, len(ys), len(x)))
        pts = sorted((a, b) for a, b in zip(x, ys) if b is not None and not math.isnan(b))
        ax.plot([a for a, _ in pts], [b for _, b in pts], marker="o", label=name.replace("_", " "))
        for a, b in pts:
            ax.annotate("%.3f" % b, (a, b), textcoords="offset points", xytext=(0, 6), ha="center", fontsize=7)
    if log_x:
        ax.set_xscale("log")
        ax.set_xticks(x)
        ax.set_xticklabels(["%g" % v for v in x])
    ax.set_xlabel(xlabel)
    ax.set_ylabel("AUC")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, out)


def plot_roc_main(argv):
    """`plot_roc --out PNG [--title T] --curve CSV CURVE LABEL [...] [--auc auc.json] [--no-log-panel]`:
    ROC curves of `sbmpd roc` outputs. Exit 1 when no curve could be drawn."""
    p = argparse.ArgumentParser(prog="plot_roc", description="Plots ROC curves written by `sbmpd roc` "
                                "(roc.csv: curve,threshold,fpr,tpr) with matplotlib.",
                                epilog="Each --curve names a roc.csv, one curve in it (all_pairs, self_similarity, "
                                "self_similarity_off_band, clip:<name>, clip_off_band:<name>) and a legend label. The "
                                "legend shows each curve's exact AUC, read from --auc or else from the auc.json beside "
                                "the CSV (its \"curves\" map); it is never integrated from the plotted points.")
    p.add_argument("--out", required=True, help="PNG to write")
    p.add_argument("--title", default="ROC")
    p.add_argument("--curve", nargs=3, action="append", metavar=("CSV", "CURVE", "LABEL"), required=True)
    p.add_argument("--auc", help="auc.json holding the AUCs of every --curve")
    p.add_argument("--no-log-panel", action="store_true",
                   help="only the linear plot (default: beside it the same curves with FPR on a log axis, "
                        "where AUCs near 1 differ visibly)")
    a = p.parse_args(argv)
    try:
        drawn = plot_roc(a.out, a.curve, a.title, a.auc, not a.no_log_panel)
    except (OSError, ValueError, KeyError) as e:
        print("plot_roc: error: %s" % e, file=sys.stderr)
        return 1
    if drawn == 0:
        print("plot_roc: no curve to draw", file=sys.stderr)
        return 1
    return 0


def plot_auc_curve_main(argv):
    """`plot_auc_curve --out PNG --x X1 X2 ... --series NAME Y1 Y2 ... [--series ...] [--xlabel L]
    [--title T] [--log-x]`: AUC against one swept parameter ("nan" for a missing value)."""
    p = argparse.ArgumentParser(prog="plot_auc_curve",
                                description="Plots AUC against one swept parameter (noise scale, camera count) "
                                            "with matplotlib.")
    p.add_argument("--out", required=True)
    p.add_argument("--x", nargs="+", type=float, required=True)
    p.add_argument("--series", nargs="+", action="append", required=True, metavar="NAME Y")
    p.add_argument("--xlabel", default="")
    p.add_argument("--title", default="")
    p.add_argument("--log-x", action="store_true")
    a = p.parse_args(argv)
    try:
        series = [(s[0], [float(v) for v in s[1:]]) for s in a.series]
        plot_auc_curve(a.out, a.x, series, a.xlabel, a.title, a.log_x)
    except ValueError as e:
        print("plot_auc_curve: %s" % e, file=sys.stderr)
        return 2
    return 0
