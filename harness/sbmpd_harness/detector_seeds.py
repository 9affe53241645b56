"""`harness/detector_seeds`: the benchmark's detector mode over several noise seeds
(docs/detector.md "detector-fit over seeds").

  harness/detector_seeds --seeds 1 2 3 [--publish DIR] -- BENCHMARK_ARGS... --detector --out RUN

Runs `harness/benchmark BENCHMARK_ARGS --seed S` for each seed, one after the other in the same
RUN folder: the render exports are perfect (made with seed 1 whatever the seed, stages.PERFECT_SEED)
and their detections are cached in RUN, so only the projected exports (openpose-like, detector-fit)
and the evaluation are made again. Each seed's summary.json is kept as RUN/seeds/seed_S.json; then
RUN/seeds/summary.json and summary.md give, per column, protocol and AUC, the mean, min and max over
the seeds, and detector-fit - real detector averaged over them. --publish DIR copies those two files
to DIR/seeds.json and DIR/seeds.md.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys

from . import REPO
from .atomic import write_text_atomic
from .stages import PROTOCOLS

KEYS = (("poster", "self_similarity", "poster self-similarity"), ("poster", "all_pairs", "poster all pairs"),
        ("strict", "self_similarity_off_band", "strict self-similarity off band"),
        ("strict", "all_pairs", "strict all pairs"))


def stats(values):
    """mean, min, max of the defined values (an AUC is None when a protocol has no positive pair)."""
    v = [x for x in values if x is not None]
    return {"mean": sum(v) / len(v) if v else None, "min": min(v) if v else None, "max": max(v) if v else None,
            "per_seed": list(values)}


def aggregate(per_seed):
    """{seed: summary} -> the seeds summary (means, ranges, detector-fit - real per seed and mean)."""
    seeds = sorted(per_seed)
    first = per_seed[seeds[0]]["detector"]
    cols = list(first["columns"])
    out = {"seeds": seeds, "clips": first["clips"], "cameras": first["cameras"], "frames_per_clip": first["frames_per_clip"],
           "labels": first["labels"], "columns": {}, "detector_fit_minus_real": {}}
    for c in cols:
        out["columns"][c] = {}
        for p in PROTOCOLS:
            out["columns"][c][p] = {}
            for _, k, _ in KEYS:
                out["columns"][c][p][k] = stats([per_seed[s]["detector"]["columns"][c][p][k] for s in seeds])
    for p in PROTOCOLS:
        out["detector_fit_minus_real"][p] = {}
        for _, k, _ in KEYS:
            cols = [per_seed[s]["detector"]["columns"] for s in seeds]
            d = [None if None in (x["detector_fit"][p][k], x["real_detector"][p][k])
                 else x["detector_fit"][p][k] - x["real_detector"][p][k] for x in cols]
            out["detector_fit_minus_real"][p][k] = stats(d)
    out["provenance"] = {s: {k: per_seed[s]["metadata"][k] for k in ("git_revision", "date_utc", "command")} for s in seeds}
    return out


def markdown(a):
    cols = list(a["columns"])
    lines = ["# Detector mode over noise seeds", "",
             "%d clips (%s), the first %d frames each, %d cameras; seeds %s (the projected columns' noise; the real "
             "detector's renders and detections are the same for every seed). Cells: mean over the seeds [min, max]."
             % (len(a["clips"]), ", ".join(a["clips"]), a["frames_per_clip"], a["cameras"],
                ", ".join(str(s) for s in a["seeds"])), "",
             "| measure | " + " | ".join(a["labels"][c] for c in cols) + " | detector-fit - real (mean) |",
             "|---|" + "---|" * (len(cols) + 1)]
    for p, k, label in KEYS:
        cells = []
        for c in cols:
            x = a["columns"][c][p][k]
            cells.append("—" if x["mean"] is None else "%.4f [%.4f, %.4f]" % (x["mean"], x["min"], x["max"]))
        diff = a["detector_fit_minus_real"][p][k]["mean"]
        lines.append("| %s | %s | %s |" % (label, " | ".join(cells), "—" if diff is None else "%+.4f" % diff))
    revs = sorted({v["git_revision"] for v in a["provenance"].values()})
    lines += ["", "Made by `harness/detector_seeds` at %s; per seed: seeds/seed_S.json beside it." % ", ".join(revs)]
    return lines


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" not in argv:
        print("detector_seeds: error: give the benchmark's arguments after --", file=sys.stderr)
        return 2
    i = argv.index("--")
    ap = argparse.ArgumentParser(prog="detector_seeds", description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, nargs="+", required=True)
    ap.add_argument("--publish", help="copy the seeds summary to DIR/seeds.json and DIR/seeds.md")
    args = ap.parse_args(argv[:i])
    bench = argv[i + 1:]
    if "--out" not in bench or "--detector" not in bench or "--seed" in bench or "--publish" in bench:
        ap.error("the benchmark's arguments need --detector and --out RUN, and no --seed or --publish")
    run = bench[bench.index("--out") + 1]
    os.makedirs(os.path.join(run, "seeds"), exist_ok=True)
    per_seed = {}
    for s in args.seeds:
        cmd = [sys.executable, os.path.join(REPO, "harness", "benchmark")] + bench + ["--seed", str(s)]
        print("detector_seeds: seed %d: %s" % (s, " ".join(cmd)), file=sys.stderr, flush=True)
        if subprocess.run(cmd).returncode != 0:
            print("detector_seeds: error: the benchmark failed for seed %d" % s, file=sys.stderr)
            return 1
        dst = os.path.join(run, "seeds", "seed_%d.json" % s)
        shutil.copyfile(os.path.join(run, "summary.json"), dst + ".tmp")
        os.replace(dst + ".tmp", dst)
        with open(dst) as f:
            per_seed[s] = json.load(f)
    a = aggregate(per_seed)
    js = json.dumps(a, indent=1, sort_keys=True) + "\n"
    md = "\n".join(markdown(a)) + "\n"
    write_text_atomic(os.path.join(run, "seeds", "summary.json"), js)
    write_text_atomic(os.path.join(run, "seeds", "summary.md"), md)
    if args.publish:
        os.makedirs(args.publish, exist_ok=True)
        write_text_atomic(os.path.join(args.publish, "seeds.json"), js)
        write_text_atomic(os.path.join(args.publish, "seeds.md"), md)
    sys.stdout.write(md)
    return 0
