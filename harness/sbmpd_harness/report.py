"""The benchmark's outputs after the stages: plots (plots.py), RUN/summary.json, RUN/summary.md
and the published copy."""

import datetime
import json
import os
import shutil
import time

from . import REPO, detector_bench, plots
from .hashing import sha256_file
from .stages import CAMERA_COUNTS, NOISE_SCALES, PROTOCOLS, T0, fmt, git_revision, log, run

POSTER = {"self_similarity": 0.988, "all_pairs": 0.972}
ABLATION_AUCS = ("self_similarity", "self_similarity_off_band", "all_pairs")


def protocol_title(args, protocol):
    """The pooled ROC's title, as `sbmpd roc` titles it."""
    if protocol == "strict":
        return "ROC, strict protocol: similar when TGT < %g m" % args.strict_m
    return "ROC, poster protocol: similar when normalised TGT < %g" % args.threshold


def curve_values(results, kind):
    """x values and the strict AUCs (all pairs, self-similarity off band) of one sweep."""
    xs, ys = [], {"all_pairs": [], "self_similarity_off_band": []}
    for x in (NOISE_SCALES if kind == "noise" else CAMERA_COUNTS):
        default = x == 1.0 if kind == "noise" else x == CAMERA_COUNTS[0]
        name = "default" if default else ("noise_scale_%g" % x if kind == "noise" else "cameras_%d" % x)
        if name in results and "strict" in results[name]:
            xs.append(x)
            for k in ys:
                ys[k].append(results[name]["strict"]["auc"][k])
    return xs, ys


def draw_plots(args, run_dir, clips, results):
    """RUN/plots/: pooled, per-clip and ablation ROCs per protocol, AUC vs noise and vs cameras.
    Returns the sweeps' values (summary "curves_strict"). A plot that fails is a warning."""
    out = os.path.join(run_dir, "plots")
    os.makedirs(out, exist_ok=True)

    def draw(fn, path, *a, **kw):
        """Draws one plot; a failure is logged as a warning."""
        try:
            fn(path, *a, **kw)
        except (OSError, ValueError) as e:
            log("warning: %s not drawn: %s" % (os.path.basename(path), e))

    for protocol in PROTOCOLS:
        csv = os.path.join(run_dir, "roc", "default_%s" % protocol, "roc.csv")
        pooled = [(csv, c, c) for c in ("all_pairs", "self_similarity", "self_similarity_off_band")]
        draw(plots.plot_roc, os.path.join(out, "roc_%s_pooled.png" % protocol), pooled,
             protocol_title(args, protocol))
        per = [(csv, "clip:" + c["name"], c["name"]) for c in clips] + [(csv, "self_similarity", "pooled")]
        draw(plots.plot_roc, os.path.join(out, "roc_%s_per_clip.png" % protocol), per,
             "Self-similarity per clip (%s protocol)" % protocol)
        ab = [(os.path.join(run_dir, "roc", "%s_%s" % (name, protocol), "roc.csv"), "all_pairs", name)
              for name in results if protocol in results[name] and not name.startswith(("noise_scale", "cameras_"))]
        draw(plots.plot_roc, os.path.join(out, "roc_%s_ablations.png" % protocol), ab,
             "All pairs, %s protocol: default and ablations" % protocol)
    curves = {}
    if not args.no_ablations:
        for kind, label in (("noise", "pixel noise scale (x the profile's sigma)"), ("cameras", "RGB cameras")):
            xs, ys = curve_values(results, kind)
            curves[kind] = {"x": xs, "auc_strict": ys}
            draw(plots.plot_auc_curve, os.path.join(out, "auc_vs_%s.png" % kind), xs, list(ys.items()),
                 xlabel=label, title="Strict protocol: AUC vs %s" % kind, log_x=kind == "cameras")
    return curves


def positives_share(counts):
    """Share of the all-pairs samples labelled similar."""
    c = counts["all_pairs"]
    return c["positives"] / max(1, c["positives"] + c["negatives"])


def summary(args, argv, sbmpd, clips, exports, truth, ev, curves, stage_seconds):
    """RUN/summary.json's content: the default's AUCs beside the poster's, cut precision, the
    ablations and sweeps, and the metadata that reproduces the run."""
    d = ev.results["default"]
    poster, strict = d["poster"]["auc"], d["strict"]["auc"]
    s = {
        "auc": {"self_similarity": poster["self_similarity"],
                "self_similarity_off_band": poster["self_similarity_off_band"],
                "all_pairs": poster["all_pairs"],
                "per_clip": {k: v["auc"] for k, v in poster["per_clip"].items()},
                "per_clip_off_band": {k: v["auc_off_band"] for k, v in poster["per_clip"].items()},
                "self_similarity_mean_of_clips": mean_of_clips(poster["per_clip"], "auc")},
        "auc_strict": {"self_similarity_off_band": strict["self_similarity_off_band"],
                       "all_pairs": strict["all_pairs"],
                       "self_similarity": strict["self_similarity"],
                       "per_clip_off_band": {k: v["auc_off_band"] for k, v in strict["per_clip"].items()},
                       "self_similarity_off_band_mean_of_clips": mean_of_clips(strict["per_clip"], "auc_off_band")},
        "cut_precision_strict": ev.cuts.get("strict", {}).get("precision_strict"),
        "cuts_strict": ev.cuts.get("strict"),
        "cut_precision_strict_threshold_only": ev.cuts.get("threshold_only", {}).get("precision_strict"),
        "cuts_strict_threshold_only": ev.cuts.get("threshold_only"),
        "positives_share": {p: positives_share(d[p]["counts"]) for p in PROTOCOLS},
        "ablations": {},
        "curves_strict": curves,
        "poster": POSTER,
        "gate": {"all_pairs_min": args.gate, "passed": poster["all_pairs"] >= args.gate},
    }
    for name, per in ev.results.items():
        if name == "default" or name.startswith("detector_"):  # the detector mode's columns: s["detector"]
            continue
        entry = {}
        if "poster" in per:
            entry["auc"] = {k: per["poster"]["auc"][k] for k in ABLATION_AUCS}
            entry["auc"]["self_similarity_mean_of_clips"] = mean_of_clips(per["poster"]["auc"]["per_clip"], "auc")
        entry["auc_strict"] = {k: per["strict"]["auc"][k] for k in ABLATION_AUCS}
        if "strict_" + name in ev.cuts:
            entry["cut_precision_strict"] = ev.cuts["strict_" + name]["precision_strict"]
            entry["cuts_strict"] = ev.cuts["strict_" + name]
        s["ablations"][name] = entry
    s["metadata"] = metadata(args, argv, sbmpd, clips, exports, truth, ev, stage_seconds)
    return s


def mean_of_clips(per_clip, key):
    """The mean of the clips' own AUCs (each clip's block scored alone; docs/formats.md): beside
    the pooled AUC, which also compares pairs of one clip with pairs of another."""
    values = [v[key] for v in per_clip.values() if v.get(key) is not None]
    return sum(values) / len(values) if values else None


def metadata(args, argv, sbmpd, clips, exports, truth, ev, stage_seconds):
    """What reproduces the run: revision, command, the parameters the stages were given (from the
    resolved study config and the flags), seeds, inputs' hashes, the TGT's size and speed."""
    tgt = truth["poster"]["info"]
    profiles = os.path.join(REPO, "rigs", "noise_profiles.json")
    return {
        "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "git_revision": git_revision(),
        "sbmpd_version": run([sbmpd, "--version"], capture=True).strip(),
        "command": "harness/benchmark " + " ".join(argv),
        "parameters": {"frames": args.frames, "window_m": args.window, "truth_window_m": args.truth_window,
                       "threshold": args.threshold, "strict_m": args.strict_m, "exclude_band": ev.results["default"]["poster"]["protocol"]["exclude_band"],
                       "cut_threshold": args.cut_threshold, "cut_max_joint_m": args.cut_max_joint_m,
                       "joint_weights": args.joint_weights, "avatar": args.avatar,
                       "max_reprojection_px": args.max_reprojection_px, "min_confidence": args.min_confidence,
                       "min_views": args.min_views, "noise_scales": NOISE_SCALES, "camera_counts": CAMERA_COUNTS,
                       "quick": args.quick},
        "config": args.config_data,
        "noise_profile": "%s (rigs/noise_profiles.json)" % args.noise,
        "noise_profiles_sha256": sha256_file(profiles) if os.path.exists(profiles) else None,
        "seed": args.seed, "strict_seed": args.strict_seed,
        "clips": [{k: c[k] for k in ("name", "frames", "begin", "end", "bvh_sha256", "skeleton_family")} for c in clips],
        "exports": {k: {kk: v[kk] for kk in ("protocol", "noise", "noise_scale", "command")} for k, v in exports.items()},
        "tgt": {k: tgt[k] for k in ("vertices", "frames", "kernel", "threads", "vertex_pair_distances_per_second",
                                    "max_filtered_metres")},
        "normalisation": "poster protocol: score and truth divided by their maximum over the matrix under study "
                         "(the whole matrix for all pairs, each clip's block for self-similarity and per clip); "
                         "strict protocol: truth in metres, score divided by its global maximum (one scale)",
        "truth_note": "the ground truth's filter is the method's m ([evaluation] tgt_window_m = %d) whatever the "
                      "detector's window (--window, the no-temporal-filter ablation)" % args.truth_window,
        "stage_seconds": stage_seconds,
        "consistency": ev.consistency,
        "wall_seconds": time.monotonic() - T0,
        "machine": {"cpus": os.cpu_count()},
    }


def markdown(s):
    """RUN/summary.md: the tables of summary.json (every number printed is one of its values)."""
    m = s["metadata"]
    p = m["parameters"]
    cuts, cuts_t = s["cuts_strict"] or {}, s["cuts_strict_threshold_only"] or {}
    lines = ["# SBMPD benchmark", "",
             "%s, git %s, %d clips, %s frames in all, seed %d, strict seed %d, m = %d; wall %.0f s on %d CPUs." % (
                 m["date_utc"], m["git_revision"], len(m["clips"]), m["tgt"]["frames"], m["seed"], m["strict_seed"],
                 p["window_m"], m["wall_seconds"], m["machine"]["cpus"]), "",
             "## Poster protocol (method.md 6: similar when normalised TGT < %g)" % p["threshold"], "",
             "| measure | poster | ours |", "|---|---|---|",
             "| self-similarity (pooled) | %.3f | %s |" % (s["poster"]["self_similarity"], fmt(s["auc"]["self_similarity"])),
             "| self-similarity (mean of clips) | — | %s |" % fmt(s["auc"]["self_similarity_mean_of_clips"]),
             "| self-similarity, band \\|i-j\\| <= %d excluded | — | %s |" % (p["exclude_band"],
                                                                        fmt(s["auc"]["self_similarity_off_band"])),
             "| all pairs | %.3f | %s |" % (s["poster"]["all_pairs"], fmt(s["auc"]["all_pairs"])), "",
             "Share of pairs labelled similar: %.1f%% (poster protocol), %.1f%% (strict)." % (
                 100 * s["positives_share"]["poster"], 100 * s["positives_share"]["strict"]), "",
             "## Strict protocol (method.md 6b: per-clip yaw and offset; similar when TGT < %g m)" % p["strict_m"], "",
             "| measure | AUC |", "|---|---|",
             "| self-similarity off band | %s |" % fmt(s["auc_strict"]["self_similarity_off_band"]),
             "| self-similarity off band (mean of clips) | %s |" % fmt(
                 s["auc_strict"]["self_similarity_off_band_mean_of_clips"]),
             "| all pairs | %s |" % fmt(s["auc_strict"]["all_pairs"]),
             "| cut precision (TGT < strict_m) | %s |" % fmt(s["cut_precision_strict"]), "",
             "Cuts chosen by `sbmpd matchpoints` (threshold %g, mean joint distance < %g m) on the strict "
             "exports: %s; share with normalised TGT < %g: %s; median TGT of a cut: %s m. With the "
             "normalised threshold alone (the poster's rule): %s cuts, precision %s." % (
                 p["cut_threshold"], p["cut_max_joint_m"], cuts.get("cuts", "—"), p["threshold"],
                 fmt(cuts.get("precision_poster")), fmt(cuts.get("median_tgt_m")), cuts_t.get("cuts", "—"),
                 fmt(s["cut_precision_strict_threshold_only"])), "",
             "## Per clip (self-similarity; poster full / poster off band / strict off band)", "",
             "| clip | frames | poster | poster off band | strict off band |", "|---|---|---|---|---|"]
    for c in m["clips"]:
        lines.append("| %s | %d | %s | %s | %s |" % (c["name"], c["frames"], fmt(s["auc"]["per_clip"].get(c["name"])),
                                                   fmt(s["auc"]["per_clip_off_band"].get(c["name"])),
                                                   fmt(s["auc_strict"]["per_clip_off_band"].get(c["name"]))))
    if s["ablations"]:
        lines += ["", "## Ablations", "",
                  "| variant | poster self | poster all pairs | strict self off band | strict all pairs | "
                  "cut precision |",
                  "|---|---|---|---|---|---|",
                  "| default (%s weights) | %s | %s | %s | %s | %s |" % (
                      p["joint_weights"], fmt(s["auc"]["self_similarity"]), fmt(s["auc"]["all_pairs"]),
                      fmt(s["auc_strict"]["self_similarity_off_band"]), fmt(s["auc_strict"]["all_pairs"]),
                      fmt(s["cut_precision_strict"]))]
        for name, a in s["ablations"].items():
            q = a.get("auc", {})
            lines.append("| %s | %s | %s | %s | %s | %s |" % (
                name, fmt(q.get("self_similarity")), fmt(q.get("all_pairs")),
                fmt(a["auc_strict"]["self_similarity_off_band"]), fmt(a["auc_strict"]["all_pairs"]),
                fmt(a.get("cut_precision_strict"))))
    lines += detector_bench.markdown(s, fmt)
    lines += ["", "Plots: plots/*.png (ROC pooled, per clip, ablations; AUC vs noise and vs cameras); heatmaps/ "
              "per clip pair. TGT rate: %.3g vertex-pair distances/s (%s, %d threads)." % (
                  m["tgt"]["vertex_pair_distances_per_second"], m["tgt"]["kernel"], m["tgt"]["threads"]), ""]
    return "\n".join(lines)


def write(run_dir, s):
    """RUN/summary.json and RUN/summary.md."""
    with open(os.path.join(run_dir, "summary.json"), "w") as f:
        json.dump(s, f, indent=1)
        f.write("\n")
    with open(os.path.join(run_dir, "summary.md"), "w") as f:
        f.write(markdown(s))


def publish(run_dir, target):
    """Copies the small outputs (summaries, clips.json, plots/) to `target`."""
    pub = os.path.abspath(target)
    os.makedirs(os.path.join(pub, "plots"), exist_ok=True)
    for f in ("summary.json", "summary.md", "clips.json"):
        shutil.copyfile(os.path.join(run_dir, f), os.path.join(pub, f))
    plot_dir = os.path.join(run_dir, "plots")
    for f in sorted(os.listdir(plot_dir)):
        shutil.copyfile(os.path.join(plot_dir, f), os.path.join(pub, "plots", f))
    log("published the summary and plots to %s" % pub)
