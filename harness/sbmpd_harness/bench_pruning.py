"""Benchmark of the pruned cut search (issue 24, docs/streaming.md "Benchmark of the pruned search"):
the pruned streaming search (the default) against the dense one (`--no-prune`) on realistic shoot
days, on the worst cases, and on a take library.

Sources: the built-in motions (harness/make_motions) and, with --mocap DIR, that folder's BVH clips,
exported with Blender by harness/export_batch (its content-hash cache under --work, so a rerun
exports nothing); each export's landmarks.csv (the avatar's true 3D joints) is a source skeleton.
--sources FILE... uses the given skeleton files (CSV or .npy) instead and needs no Blender. The days
are jittered by make_shoot_day (--jitter-mm, passed as its --jitter-m; 5 mm by default): the exports
hold still for whole stretches, and exact ties across takes are plateau seeds by the million.

Runs (each timed: wall time, CPU time of the child (user + sys, os.wait4) and its peak resident
size (ru_maxrss); the cut count and the "streaming" stats of `matchpoints --json`):
  day      `harness/make_shoot_day --hours H SOURCE... --seed S` for every H of --hours (cached under
           --work), then `sbmpd matchpoints shoot_day.npy --json`, pruned; at the hours of
           --dense-hours also with --no-prune, and the two compared: the cut list (text output)
           byte for byte, and the JSON with its "streaming" object and timing fields removed;
  walk     bench_scaling's repeated walk (one `sbmpd synth` walk laid end to end, sbmpd_harness/walks.py)
           at --walk-frames, pruned and --no-prune, compared (goal: pruned at most 15 % slower);
  periodic a 30-frame cycle of `sbmpd synth --frames 30 --stand-frames 0` tiled to --periodic-frames
           frames, SBMPD_THREADS=1, pruned and --no-prune, compared (goal: pruned under 1 s);
  sweep    with --sweep-hours H, the H-hour day pruned at every --sweep-tiles side (sbmpd --tile): the
           tiles the bound skipped beside the tiles that hold a cut (from the cut list);
  library  `sbmpd library init`, then `sbmpd library add` of every take of the --library-hours day
           in order (one add a take: the fastest local way, docs/slurm.md), then one extra 30 s take
           (the shoot_day.npy of a 30 s make_shoot_day from another seed) added to a copy of it,
           timed (goal: under 2 s); with --no-prune on another copy too, the two adds' JSON
           compared.
A sbmpd that does not accept --no-prune yet (`sbmpd matchpoints --help`) runs both modes without
the flag; the results then say so (prune_flag false: "pruned" is the only path there is).

Writes to --out (not under results/): pruning.csv (one row a run), pruning.json (every run with its
stats, the checks, the goals, the sources, revision, machine and load), summary.md (the goals with
the measured values, pass or fail, and every run) and time_vs_hours.png. With --publish DIR (e.g.
results/pruning) also copies them there, only from a committed clean revision.

Usage: harness/bench_pruning --out DIR [--sbmpd build/sbmpd] [--work results/cache/bench_pruning]
                             [--mocap DIR | --sources FILE...] [--hours 1,2,5,10] [--dense-hours 1]
                             [--walk-frames 20000,50000] [--periodic-frames 6000]
                             [--library-hours H (default: the largest --hours; 0 = skip)]
                             [--extra-take-seconds 30] [--take-seconds 20,120] [--jitter-mm 5] [--seed 1]
                             [--memory 2G] [--threads N] [--repeat 3] [--day-repeat 1]
                             [--sweep-hours H] [--sweep-tiles 32,64,128,512] [--publish DIR]
A shoot day that fails (sbmpd's one-line error: memory, disk) or that is predicted not to fit
(its cuts grow at least as n^2 from the largest day run: their JSON against the free disk under
--work, 16 bytes a cut against half of --memory) is recorded and the others still run; the outputs
are written and the exit status is then 1.
Exit status 0 (also when a goal fails: summary.md says which), 1 on a failed step or bad input (one
line naming the file or the command), 2 on bad arguments.
"""

import argparse
import csv
import hashlib
import io
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from . import REPO, plots, shoot_day, skeleton_io
from .atomic import copy_file_atomic, write_text_atomic
from .hashing import sha256_file
from .provenance import git_revision, repo_relative_command
from .walks import machine, read_walk, write_long

PROG = "bench_pruning"
FPS = 30.0
OUTPUTS = ("pruning.csv", "pruning.json", "summary.md", "time_vs_hours.png")
STATS = ("pruned", "tiles_total", "tiles_skipped", "tiles_for_max", "pairs_computed", "pairs_share", "tile",
         "tiles", "recomputed_tiles", "plateau_seeds", "ambiguous", "memory_bytes")
# Top-level JSON keys that may differ between pruned and --no-prune besides "streaming": timings.
TIMING_KEY = re.compile(r"(^|_)(seconds|secs|time|times|timing|timings|elapsed|wall|cpu|ms)(_|$)")
WALK_SLOWER_MAX = 1.15
PERIODIC_MAX_S = 1.0
LIBRARY_ADD_MAX_S = 2.0
T0 = time.monotonic()


class BenchError(Exception):
    """A failed step or bad input; the message names the file or command."""


def log(msg):
    e = int(time.monotonic() - T0)
    print("%s: [%d:%02d:%02d] %s" % (PROG, e // 3600, e // 60 % 60, e % 60, msg), file=sys.stderr, flush=True)


def last_line(text):
    lines = [line for line in (text or "").splitlines() if line.strip()]
    return lines[-1].strip() if lines else ""


def run_quiet(cmd, env=None, what=None):
    """Runs a helper command (not timed); BenchError with its last stderr line on failure."""
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                       stdin=subprocess.DEVNULL)
    if p.returncode != 0:
        raise BenchError("%s failed (exit %d): %s" % (what or os.path.basename(cmd[0]) + " " + " ".join(cmd[1:2]),
                                                      p.returncode, last_line(p.stderr) or last_line(p.stdout)))
    return p


def timed(cmd, env, stdout_path):
    """Runs cmd with stdout to a file: {wall_s, cpu_s (user + sys of the child), peak_rss_bytes}.
    BenchError naming the command and its last stderr line when it fails."""
    with open(stdout_path, "wb") as out, tempfile.TemporaryFile() as err:
        t = time.perf_counter()
        p = subprocess.Popen(cmd, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=env)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t
        p.returncode = os.waitstatus_to_exitcode(status)
        if p.returncode != 0:
            err.seek(0)
            raise BenchError("%s failed (exit %d): %s" % (" ".join(os.path.basename(c) if k == 0 else c
                                                                   for k, c in enumerate(cmd)),
                                                          p.returncode, last_line(err.read().decode(errors="replace"))))
    return {"wall_s": wall, "cpu_s": ru.ru_utime + ru.ru_stime, "peak_rss_bytes": ru.ru_maxrss * 1024}


# ------------------------------------------------------------------ comparing outputs
def sha256_of(path):
    return sha256_file(path)


def strip_volatile(doc):
    """The document without what may differ between pruned and --no-prune: "streaming", timings."""
    if isinstance(doc, dict):
        return {k: v for k, v in doc.items() if k != "streaming" and not TIMING_KEY.search(k)}
    return doc


def json_digest(path):
    """(canonical sha256 of the JSON without its volatile fields, the cuts, the "streaming" object).
    The cut arrays that sbmpd streams one cut a line are hashed line by line, never held; any other
    document is read whole."""
    cut_hash, cuts, head = hashlib.sha256(), 0, []
    in_cuts = False
    streamed = False
    with open(path, "rb") as f:
        for line in f:
            s = line.strip()
            if in_cuts:
                if s in (b"]", b"],"):
                    in_cuts = False
                    head.append(b"[]" + (b"," if s.endswith(b",") else b"") + b"\n")
                else:
                    cut_hash.update(s.rstrip(b","))
                    cut_hash.update(b"\n")
                    cuts += 1
                continue
            if s.startswith(b'"cuts": [') and s.rstrip(b",") == b'"cuts": [' and not streamed:
                in_cuts, streamed = True, True
                head.append(line.rstrip().rstrip(b"[") + b" ")
                continue
            head.append(line)
    try:
        doc = json.loads(b"".join(head))
    except ValueError as e:
        raise BenchError("%s: not JSON (%s)" % (path, e)) from None
    if not isinstance(doc, dict):
        raise BenchError("%s: not a JSON object" % path)
    if not streamed and isinstance(doc.get("cuts"), list):
        cuts = len(doc["cuts"])
        for c in doc["cuts"]:
            cut_hash.update(json.dumps(c, sort_keys=True).encode())
            cut_hash.update(b"\n")
        doc["cuts"] = []
    canon = json.dumps(strip_volatile(doc), sort_keys=True, separators=(",", ":")).encode()
    return {"sha256": hashlib.sha256(canon + b"\0" + cut_hash.digest()).hexdigest(), "cuts": cuts,
            "streaming": doc.get("streaming") if isinstance(doc.get("streaming"), dict) else {}, "doc": doc}


def cut_pairs(path):
    """The (from, to) rows of a `matchpoints --json` self-comparison's cuts, read line by line."""
    pat = re.compile(rb'"from": ?(\d+),.*"to": ?(\d+),')
    out = []
    with open(path, "rb") as f:
        for line in f:
            m = pat.search(line)
            if m:
                out.append((int(m.group(1)), int(m.group(2))))
    return out


def tiles_holding_cuts(cuts, frames, tile):
    """Of the tiles on and above the diagonal of a self-comparison (those the streaming search
    computes), how many hold a cut (in either orientation): what any search that skips whole tiles
    of this side must still compute, whatever its bound. (holding, total)."""
    t = (frames + tile - 1) // tile
    held = {(min(i, j) // tile, max(i, j) // tile) for i, j in cuts}
    return len(held), t * (t + 1) // 2


def tile_sweep(b, path, frames, tiles):
    """Pruned `matchpoints --json --tile T` once for each T: the tiles the bound skipped against the
    tiles that hold a cut, and the run's time."""
    rows = []
    out = os.path.join(b.scratch, "sweep.json")
    for tile in tiles:
        t = timed([b.sbmpd, "matchpoints", path, "--memory", b.a.memory, "--tile", str(tile), "--json"], b.env, out)
        dig = json_digest(out)
        holding, total = tiles_holding_cuts(cut_pairs(out), frames, tile)
        os.remove(out)
        st = dig["streaming"]
        row = {"tile": tile, "frames": frames, "wall_s": t["wall_s"], "cpu_s": t["cpu_s"],
               "peak_rss_bytes": t["peak_rss_bytes"], "cuts": dig["cuts"], "tiles_total": st.get("tiles_total"),
               "tiles_skipped": st.get("tiles_skipped"), "tiles_for_max": st.get("tiles_for_max"),
               "pairs_share": st.get("pairs_share"), "tiles_holding_cuts": holding, "tiles_counted": total}
        log("sweep tile %-4d %8.2f s wall, %8.2f s CPU: %s of %s tiles skipped; %d of %d hold a cut" % (
            tile, t["wall_s"], t["cpu_s"], row["tiles_skipped"], row["tiles_total"], holding, total))
        rows.append(row)
    return rows


# ------------------------------------------------------------------ sources
def check_executable(path):
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise BenchError("%s: not built (run harness/build)" % path)


def check_sources(paths):
    """The skeleton files of --sources, each read once (a bad one: an error naming it)."""
    out = []
    for p in paths:
        if not os.path.isfile(p):
            raise BenchError("%s: no such skeleton file (--sources)" % p)
        if not p.lower().endswith((".csv", ".npy")):
            raise BenchError("%s: not a skeleton CSV or .npy array (--sources)" % p)
        try:
            j = shoot_day.read_source(p)
        except shoot_day.ShootDayError as e:
            raise BenchError(str(e)) from None
        if len(j) < 2:
            raise BenchError("%s: fewer than 2 frames (--sources)" % p)
        out.append(os.path.abspath(p))
    return out


def export_sources(a, work):
    """Blender exports of the built-in motions (and --mocap's clips): their landmarks.csv files."""
    motions = os.path.join(work, "motions")
    run_quiet([sys.executable, os.path.join(REPO, "harness", "make_motions"), "--out", motions], what="make_motions")
    sets = [("builtin", sorted(os.path.join(motions, f) for f in os.listdir(motions) if f.endswith(".bvh")))]
    if a.mocap:
        if not os.path.isdir(a.mocap):
            raise BenchError("%s: no such folder (--mocap)" % a.mocap)
        bvhs = sorted(os.path.join(a.mocap, f) for f in os.listdir(a.mocap) if f.lower().endswith(".bvh"))
        if not bvhs:
            raise BenchError("%s: no .bvh files (--mocap)" % a.mocap)
        name = os.path.basename(os.path.abspath(a.mocap))
        sets.append((name if name != "builtin" else "builtin-mocap", [os.path.abspath(b) for b in bvhs]))
    sources = []
    for name, bvhs in sets:
        out = os.path.join(work, "exports", name)
        t = time.monotonic()
        # Only the true 3D joints are used: a noise-free export (its landmarks do not depend on the
        # noise profile); the cache skips clips whose inputs are unchanged.
        p = run_quiet([sys.executable, os.path.join(REPO, "harness", "export_batch"), "--clips"] + bvhs +
                      ["--out", out, "--noise", "perfect", "--seed", "1", "--jobs", str(os.cpu_count() or 1)],
                      what="export_batch (%s)" % name)
        log("exports %s: %s (%.1f s)" % (name, last_line(p.stderr).replace("export_batch: ", ""), time.monotonic() - t))
        for b in bvhs:
            lm = os.path.join(out, os.path.splitext(os.path.basename(b))[0], "landmarks.csv")
            if not os.path.isfile(lm):
                raise BenchError("%s: missing after export_batch" % lm)
            sources.append(lm)
    return sources


def make_day(a, work, hours, seed, sources, extra_args=(), tag="day", take_seconds=None):
    """A shoot day (harness/make_shoot_day), cached under WORK/days/ while its inputs are unchanged."""
    args = ["--hours", repr(hours), "--seed", str(seed), "--take-seconds", take_seconds or a.take_seconds,
            "--jitter-m", repr(a.jitter_mm / 1000.0)] + list(extra_args)
    key = {"args": args, "sources": [sha256_file(s) for s in sources], "generator": sha256_file(shoot_day.__file__)}
    # One folder per inputs (days of other sources, e.g. with and without --mocap, are kept side by side).
    tag_hash = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:10]
    d = os.path.join(work, "days", "%s_%gh_seed%d_%s" % (tag, hours, seed, tag_hash))
    cmd = [sys.executable, os.path.join(REPO, "harness", "make_shoot_day"), "--out", d] + args + sources
    stamp = os.path.join(d, ".bench_inputs.json")
    manifest = os.path.join(d, "manifest.json")
    try:
        with open(stamp) as f:
            if json.load(f) == key and os.path.isfile(manifest):
                with open(manifest) as m:
                    return d, json.load(m), True
    except (OSError, ValueError):
        pass
    shutil.rmtree(d, ignore_errors=True)
    t = time.monotonic()
    run_quiet(cmd, what="make_shoot_day --hours %g" % hours)
    with open(manifest) as m:
        man = json.load(m)
    write_text_atomic(stamp, json.dumps(key, indent=1) + "\n")
    log("shoot day %g h: %d takes, %d frames (%.1f s)" % (hours, len(man["takes"]), man["frames"],
                                                         time.monotonic() - t))
    return d, man, False


# ------------------------------------------------------------------ runs
class Bench:
    def __init__(self, a, work):
        self.a, self.work = a, work
        self.sbmpd = os.path.abspath(a.sbmpd)
        self.env = dict(os.environ)
        if a.threads > 0:
            self.env["SBMPD_THREADS"] = str(a.threads)
        self.prune_flag = "--no-prune" in run_quiet([self.sbmpd, "matchpoints", "--help"], self.env).stdout
        self.library_prune_flag = "--no-prune" in run_quiet([self.sbmpd, "library", "add", "--help"],
                                                            self.env).stdout
        self.scratch = os.path.join(work, "scratch")
        shutil.rmtree(self.scratch, ignore_errors=True)
        os.makedirs(self.scratch)
        self.runs, self.checks = [], []

    def mode_flags(self, mode, library=False):
        supported = self.library_prune_flag if library else self.prune_flag
        return ["--no-prune"] if mode == "dense" and supported else []

    def matchpoints(self, name, kind, path, frames, modes, env, text, repeat):
        """Timed `matchpoints --json` runs of each mode, `repeat` rounds with the modes alternating
        (the fastest wall and CPU time of each kept), and with `text` the text output once a mode:
        {mode: row}."""
        timings = {m: [] for m in modes}
        out = os.path.join(self.scratch, "out.json")
        digests = {}
        for r in range(repeat):
            for mode in (modes if r % 2 == 0 else modes[::-1]):  # each mode first in every other round
                base = [self.sbmpd, "matchpoints", path, "--memory", self.a.memory] + self.mode_flags(mode)
                timings[mode].append(timed(base + ["--json"], env, out))
                if r == 0:
                    digests[mode] = dict(json_digest(out), bytes=os.path.getsize(out))
                os.remove(out)
        rows = {}
        for mode in modes:
            ts, dig = timings[mode], digests[mode]
            row = {"name": name, "kind": kind, "hours": frames / FPS / 3600 if kind == "day" else None,
                   "frames": frames, "mode": mode,
                   "prune_flag": self.prune_flag, "threads": int(env.get("SBMPD_THREADS") or 0) or os.cpu_count(),
                   "wall_s": min(t["wall_s"] for t in ts), "cpu_s": min(t["cpu_s"] for t in ts),
                   "peak_rss_bytes": max(t["peak_rss_bytes"] for t in ts),
                   "walls_s": [t["wall_s"] for t in ts], "cpus_s": [t["cpu_s"] for t in ts],
                   "cuts": dig["cuts"], "stats": dig["streaming"],
                   "max_filtered_distance_m": dig["doc"].get("max_filtered_distance_m"),
                   "json_sha256": dig["sha256"], "json_bytes": dig["bytes"],
                   "load_average_1min": os.getloadavg()[0]}
            if text:
                base = [self.sbmpd, "matchpoints", path, "--memory", self.a.memory] + self.mode_flags(mode)
                txt = os.path.join(self.scratch, "out.txt")
                t = timed(base + ["-q"], env, txt)
                row["text_wall_s"] = t["wall_s"]
                row["text_sha256"] = sha256_of(txt)
                with open(txt, errors="replace") as f:
                    m = re.match(r"matchpoints: (\d+) cuts", f.readline())
                os.remove(txt)
                if not m:
                    raise BenchError("%s: no 'matchpoints: N cuts' summary line in the text output" % path)
                row["text_cuts"] = int(m.group(1))
            s = row["stats"]
            log("%-22s %-6s %8.2f s wall, %8.2f s CPU, %6.0f MiB, %d cuts%s%s" % (
                name, mode, row["wall_s"], row["cpu_s"], row["peak_rss_bytes"] / 2**20, row["cuts"],
                (", %.1f %% of the pairs computed" % (100 * s["pairs_share"]))
                if isinstance(s.get("pairs_share"), (int, float)) else "",
                " (fastest of %d)" % repeat if repeat > 1 else ""))
            self.runs.append(row)
            rows[mode] = row
        return rows

    def pair(self, name, kind, path, frames, env, dense=True, repeat=1):
        """pruned (and dense, compared): the check's dict, or None."""
        modes = ["pruned", "dense"] if dense else ["pruned"]
        rows = self.matchpoints(name, kind, path, frames, modes, env, dense, repeat)
        if not dense:
            return None
        p, d = rows["pruned"], rows["dense"]
        check = {"name": name, "kind": kind, "frames": frames, "prune_flag": self.prune_flag,
                 "text_identical": p["text_sha256"] == d["text_sha256"],
                 "json_identical": p["json_sha256"] == d["json_sha256"],
                 "cuts_pruned": p["cuts"], "cuts_dense": d["cuts"],
                 "speedup": d["wall_s"] / p["wall_s"] if p["wall_s"] > 0 else None,
                 "cpu_speedup": d["cpu_s"] / p["cpu_s"] if p["cpu_s"] > 0 else None,
                 "pruned_over_dense_wall": p["wall_s"] / d["wall_s"] if d["wall_s"] > 0 else None}
        check["identical"] = check["text_identical"] and check["json_identical"]
        # The stats say which path ran: "pruned" true, and false with --no-prune (which skips no tile).
        if self.prune_flag and "pruned" in p["stats"] and "pruned" in d["stats"]:
            check["stats_consistent"] = (p["stats"]["pruned"] is True and d["stats"]["pruned"] is False
                                         and not d["stats"].get("tiles_skipped"))
        else:
            check["stats_consistent"] = None
        for r in (p, d):
            r["identical"] = check["identical"]
        p["speedup"] = check["speedup"]
        self.checks.append(check)
        log("%-22s %s, speed-up x%.2f (CPU x%.2f)%s" % (
            name, "IDENTICAL" if check["identical"] else "DIFFERENT (text %s, JSON %s)" % (
                check["text_identical"], check["json_identical"]), check["speedup"], check["cpu_speedup"],
            "" if self.prune_flag else " [no --no-prune in this sbmpd: both runs the same path]"))
        return check

    # -------------------------------------------------------------- the take library
    def library(self, day_dir, manifest, extra):
        """Library of the day's takes (cached), then the extra take added to a copy of it, timed."""
        a = self.a
        libdir = os.path.join(self.work, "library")
        os.makedirs(libdir, exist_ok=True)
        lib = os.path.join(libdir, os.path.basename(day_dir) + ".sbmpdlib")
        takes = [os.path.join(day_dir, t["file"]) for t in manifest["takes"]]
        key = {"manifest": sha256_file(os.path.join(day_dir, "manifest.json")), "sbmpd": sha256_file(self.sbmpd),
               "takes": len(takes)}
        stamp = lib + ".bench_inputs.json"
        build = None
        try:
            with open(stamp) as f:
                cached = json.load(f)
            if cached.get("key") == key and os.path.isfile(lib):
                build = dict(cached["build"], cached=True)
                log("library %g h: cached (%d takes, %s)" % (a.library_hours, len(takes), lib))
        except (OSError, ValueError, KeyError):
            pass
        if build is None:
            for suffix in ("", "-wal", "-shm", ".bench_inputs.json"):
                if os.path.exists(lib + suffix):
                    os.remove(lib + suffix)
            run_quiet([self.sbmpd, "library", "init", lib], self.env, "sbmpd library init")
            t0, cpu = time.monotonic(), 0.0
            scratch = os.path.join(self.scratch, "add.txt")
            for k, take in enumerate(takes):
                t = timed([self.sbmpd, "library", "add", lib, take], self.env, scratch)
                cpu += t["cpu_s"]
                if k % 25 == 24 or k + 1 == len(takes):
                    el = time.monotonic() - t0
                    log("library %g h: %d/%d takes added, %.0f s, last add %.2f s, ETA %.0f s" % (
                        a.library_hours, k + 1, len(takes), el, t["wall_s"], el / (k + 1) * (len(takes) - k - 1)))
            build = {"takes": len(takes), "wall_s": time.monotonic() - t0, "cpu_s": cpu,
                     "last_add_wall_s": t["wall_s"], "library_bytes": os.path.getsize(lib)}
            write_text_atomic(stamp, json.dumps({"key": key, "build": build}, indent=1) + "\n")
            build["cached"] = False
        modes = ["pruned", "dense"] if self.library_prune_flag else ["pruned"]
        timings, digests = {m: [] for m in modes}, {}
        # One path for every copy: the add's JSON names its library.
        copy = os.path.join(self.scratch, "extra.sbmpdlib")
        out = os.path.join(self.scratch, "extra.json")
        for r in range(a.repeat):
            for mode in (modes if r % 2 == 0 else modes[::-1]):
                for suffix in ("", "-wal"):
                    if os.path.exists(lib + suffix):
                        shutil.copyfile(lib + suffix, copy + suffix)
                timings[mode].append(timed([self.sbmpd, "library", "add", copy, extra["path"], "--name", "extra_take",
                                            "--json"] + self.mode_flags(mode, library=True), self.env, out))
                if r == 0:
                    digests[mode] = json_digest(out)
                for suffix in ("", "-wal", "-shm"):
                    if os.path.exists(copy + suffix):
                        os.remove(copy + suffix)
                os.remove(out)
        rows = {}
        for mode in modes:
            ts, dig = timings[mode], digests[mode]
            row = {"name": "library_add_%gh" % a.library_hours, "kind": "library_add", "hours": a.library_hours,
                   "frames": extra["frames"], "mode": mode, "prune_flag": self.library_prune_flag,
                   "threads": int(self.env.get("SBMPD_THREADS") or 0) or os.cpu_count(),
                   "wall_s": min(t["wall_s"] for t in ts), "cpu_s": min(t["cpu_s"] for t in ts),
                   "peak_rss_bytes": max(t["peak_rss_bytes"] for t in ts),
                   "walls_s": [t["wall_s"] for t in ts], "cpus_s": [t["cpu_s"] for t in ts],
                   "cuts": None, "stats": dig["streaming"], "json_sha256": dig["sha256"],
                   "library_takes": len(takes), "library_frames": manifest["frames"],
                   "blocks": dig["doc"].get("blocks", dig["doc"].get("blocks_computed")),
                   "raw_minima": dig["doc"].get("raw_minima"), "load_average_1min": os.getloadavg()[0]}
            log("%-22s %-6s %8.2f s wall, %8.2f s CPU, %6.0f MiB (a %d-frame take to %d takes, %.2f h)%s" % (
                row["name"], mode, row["wall_s"], row["cpu_s"], row["peak_rss_bytes"] / 2**20, extra["frames"],
                len(takes), manifest["frames"] / FPS / 3600, " (fastest of %d)" % a.repeat if a.repeat > 1 else ""))
            self.runs.append(row)
            rows[mode] = row
        if "dense" in rows:
            same = rows["pruned"]["json_sha256"] == rows["dense"]["json_sha256"]
            for r in rows.values():
                r["identical"] = same
            rows["pruned"]["speedup"] = rows["dense"]["wall_s"] / rows["pruned"]["wall_s"]
            self.checks.append({"name": rows["pruned"]["name"], "kind": "library_add", "frames": extra["frames"],
                                "prune_flag": True, "identical": same, "json_identical": same,
                                "text_identical": None, "speedup": rows["pruned"]["speedup"],
                                "cpu_speedup": rows["dense"]["cpu_s"] / rows["pruned"]["cpu_s"],
                                "pruned_over_dense_wall": 1.0 / rows["pruned"]["speedup"]})
        return build


# ------------------------------------------------------------------ inputs of the worst cases
def synth(sbmpd, out, env, *args):
    shutil.rmtree(out, ignore_errors=True)
    run_quiet([sbmpd, "synth", "-o", out, "--cameras", "2"] + list(args), env, "sbmpd synth")
    return os.path.join(out, "landmarks.csv")


def periodic_input(sbmpd, work, env, frames, seed):
    """A 30-frame cycle of a synthetic walk tiled to `frames` frames (a float64 skeleton array)."""
    lm = synth(sbmpd, os.path.join(work, "periodic_base"), env, "--frames", "30", "--stand-frames", "0",
               "--seed", str(seed))
    j = skeleton_io.read_skeleton(lm).joints[:30]
    if len(j) < 2:
        raise BenchError("%s: fewer than 2 frames" % lm)
    path = os.path.join(work, "periodic_%d.npy" % frames)
    tiled = np.ascontiguousarray(np.tile(j, (int(math.ceil(frames / len(j))), 1, 1))[:frames], dtype="<f8")
    np.save(path + ".tmp.npy", tiled, allow_pickle=False)
    os.replace(path + ".tmp.npy", path)
    return path


def memory_bytes(text):
    m = re.fullmatch(r"\s*([0-9.]+)\s*([KMGT]?)i?B?\s*", text or "", re.I)
    if not m:
        return None
    return float(m.group(1)) * 1024 ** " KMGT".index((m.group(2) or " ").upper())


def preflight(runs, frames, work, memory):
    """Why a day of `frames` frames cannot run, predicted from the largest day run so far (its cuts
    grow at least as n^2 on these days: a day reuses its sources' frames), or None: its JSON
    would not fit the free disk under --work, or its cuts (16 bytes each while held) not half of
    --memory, where sbmpd refuses the run."""
    done = [r for r in runs if r["kind"] == "day" and r.get("json_bytes")]
    if not done:
        return None
    last = max(done, key=lambda r: r["frames"])
    grow = (frames / last["frames"]) ** 2
    cuts, size = last["cuts"] * grow, last["json_bytes"] * grow
    free = shutil.disk_usage(work).free
    if size > 0.9 * free:
        return ("predicted %.3g cuts, %.1f GB of JSON (n^2 from %s) > the %.1f GB free under --work" % (
            cuts, size / 1e9, last["name"], free / 1e9))
    budget = memory_bytes(memory)
    if budget and 16 * cuts > budget / 2:
        return ("predicted %.3g cuts (n^2 from %s): %.1f GB held, over half of --memory %s (raise --memory)" % (
            cuts, last["name"], 16 * cuts / 1e9, memory))
    return None


# ------------------------------------------------------------------ outputs
CSV_FIELDS = ["name", "kind", "hours", "frames", "mode", "prune_flag", "threads", "wall_s", "cpu_s", "peak_rss_bytes",
              "cuts", "identical", "speedup", "pruned", "tiles_total", "tiles_skipped", "tiles_for_max",
              "pairs_computed", "pairs_share", "tile", "tiles", "recomputed_tiles", "plateau_seeds", "ambiguous",
              "load_average_1min"]


def csv_text(runs):
    table = io.StringIO()
    w = csv.DictWriter(table, fieldnames=CSV_FIELDS, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    for r in runs:
        row = dict(r)
        for k in STATS:
            if k in CSV_FIELDS and k not in ("tile",):
                row[k] = r["stats"].get(k, "")
        row["tile"] = r["stats"].get("tile", "")
        for k in ("identical", "speedup", "cuts", "hours"):
            row[k] = "" if r.get(k) is None else r[k]
        w.writerow(row)
    return table.getvalue()


def fmt_s(x):
    return "-" if x is None else ("%.3g s" % x if x < 10 else "%.1f s" % x)


def goals(doc):
    """[{goal, measured, status}] of the issue's goals (status: pass, FAIL, n/a, recorded)."""
    out = []
    checks = doc["checks"]
    runs = doc["runs"]
    flag = doc["prune_flag"]
    if checks:
        same = [c for c in checks if c["identical"]]
        out.append({"goal": "pruned and --no-prune give the same outputs (cut list text byte for byte; JSON "
                            "without \"streaming\" and timings)",
                    "measured": "%d of %d comparisons identical (%s)" % (
                        len(same), len(checks), ", ".join(c["name"] for c in checks)),
                    "status": ("pass" if len(same) == len(checks) else "FAIL") if flag else
                    "n/a (this sbmpd has no --no-prune: both runs took the same path)"})
    told = [c for c in checks if c.get("stats_consistent") is not None]
    if told:
        bad = [c["name"] for c in told if not c["stats_consistent"]]
        out.append({"goal": "the JSON's streaming.pruned says the path that ran (true; false with --no-prune, "
                            "which skips no tile)",
                    "measured": "%d of %d comparisons%s" % (len(told) - len(bad), len(told),
                                                           " (not: %s)" % ", ".join(bad) if bad else ""),
                    "status": "FAIL" if bad else "pass"})
    for c in checks:
        if c["kind"] == "day":
            out.append({"goal": "%s: speed-up of the pruned search over --no-prune" % c["name"],
                        "measured": "x%.2f wall, x%.2f CPU" % (c["speedup"], c["cpu_speedup"]),
                        "status": "recorded" if flag else "n/a (no --no-prune)"})
        elif c["kind"] == "walk":
            r, rc = c["pruned_over_dense_wall"], 1.0 / c["cpu_speedup"]
            out.append({"goal": "%s (repeated walk, worst case): pruned at most 15 %% slower than --no-prune "
                                "(wall and CPU time)" % c["name"],
                        "measured": "pruned / dense: wall %.3f (%+.1f %%), CPU %.3f (%+.1f %%)" % (
                            r, 100 * (r - 1), rc, 100 * (rc - 1)),
                        "status": ("pass" if max(r, rc) <= WALK_SLOWER_MAX else "FAIL") if flag else
                        "n/a (no --no-prune)"})
    for r in runs:
        if r["kind"] == "periodic" and r["mode"] == "pruned":
            out.append({"goal": "%s (30-frame cycle, %d frames, 1 thread): pruned under %g s" % (
                r["name"], r["frames"], PERIODIC_MAX_S), "measured": fmt_s(r["wall_s"]),
                "status": "pass" if r["wall_s"] < PERIODIC_MAX_S else "FAIL"})
        if r["kind"] == "library_add" and r["mode"] == "pruned":
            out.append({"goal": "library: adding one %.0f s take to the %g h library (%d takes) under %g s" % (
                r["frames"] / FPS, r["hours"], r["library_takes"], LIBRARY_ADD_MAX_S),
                "measured": "%s wall, %s CPU, %.0f MiB" % (fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]),
                                                           r["peak_rss_bytes"] / 2**20),
                "status": "pass" if r["wall_s"] < LIBRARY_ADD_MAX_S else "FAIL"})
    return out


def summary_md(doc):
    m = doc["machine"]
    lines = ["# Benchmark of the pruned cut search (harness/bench_pruning)", "",
             "Revision %s, %s, %s CPUs (%s), load average %.1f at the start. Command: `%s`." % (
                 doc["git_revision"], doc["date_utc"], m["cpus"], m["cpu_model"], doc["load_average_start"],
                 doc["command"]), ""]
    if not doc["prune_flag"]:
        lines += ["**This sbmpd has no `--no-prune`**: the \"pruned\" and \"dense\" runs below are the same path "
                  "(whatever the build does by default); the comparisons and ratios say nothing about pruning.", ""]
    lines += ["Sources: %d skeletons (%s), %s; shoot days: %s." % (
        len(doc["sources"]), doc["sources_kind"],
        "with %g mm of Gaussian jitter on every coordinate" % doc["jitter_mm"] if doc["jitter_mm"] else "exact",
        ", ".join("%g h (%d takes, %d frames)" % (d["hours"], d["takes"], d["frames"]) for d in doc["days"])), "",
        "## Goals", "", "| goal | measured | status |", "|---|---|---|"]
    for g in doc["goals"]:
        lines.append("| %s | %s | %s |" % (g["goal"], g["measured"], g["status"]))
    for f in doc.get("failures", []):
        lines.append("| %s | %s | FAIL |" % (f["name"], f["error"].replace("|", "/")))
    lines += ["", "## Runs", "",
              "Wall and CPU time (user + sys) and peak resident size of the sbmpd process; of repeated runs "
              "(%d rounds of the walk, periodic and library timings, %d of the days, the modes alternating) the "
              "fastest wall and CPU time. \"share\": the share of the matrix's entries whose tiles were computed "
              "(pairs_share)." % (doc["repeat"], doc["day_repeat"]),
              "", "| run | frames | mode | wall | CPU | peak MiB | cuts | share | tiles skipped / total | identical | "
              "speed-up |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in doc["runs"]:
        s = r["stats"]
        share = "%.1f %%" % (100 * s["pairs_share"]) if isinstance(s.get("pairs_share"), (int, float)) else "-"
        tiles = ("%s / %s" % (s["tiles_skipped"], s["tiles_total"])) if "tiles_skipped" in s else "-"
        lines.append("| %s | %d | %s | %s | %s | %.0f | %s | %s | %s | %s | %s |" % (
            r["name"], r["frames"], r["mode"], fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]), r["peak_rss_bytes"] / 2**20,
            "-" if r["cuts"] is None else r["cuts"], share, tiles,
            {True: "yes", False: "NO", None: "-"}[r.get("identical")],
            "x%.2f" % r["speedup"] if r.get("speedup") else "-"))
    if doc.get("library_build"):
        b = doc["library_build"]
        lines += ["", "The library (built with `sbmpd library add` once a take%s): %d takes in %s wall (%s CPU), "
                  "%.0f MiB on disk." % (" in an earlier run, cached" if b.get("cached") else "", b["takes"],
                                         fmt_s(b["wall_s"]), fmt_s(b["cpu_s"]), b["library_bytes"] / 2**20)]
    if doc.get("tile_sweep"):
        lines += ["", "## Tile side (pruned, the %g h day)" % doc["sweep_hours"], "",
                  "The tiles the bound skipped, against the tiles that hold a cut: a search that skips whole "
                  "tiles of that side must compute at least those, whatever its bound.", "",
                  "| tile | wall | CPU | tiles skipped / total | tiles holding a cut | share of pairs computed |",
                  "|---|---|---|---|---|---|"]
        for r in doc["tile_sweep"]:
            lines.append("| %d | %s | %s | %s / %s (%.1f %%) | %d / %d (%.1f %%) | %.1f %% |" % (
                r["tile"], fmt_s(r["wall_s"]), fmt_s(r["cpu_s"]), r["tiles_skipped"], r["tiles_total"],
                100.0 * r["tiles_skipped"] / max(1, r["tiles_total"]), r["tiles_holding_cuts"], r["tiles_counted"],
                100.0 * r["tiles_holding_cuts"] / max(1, r["tiles_counted"]), 100 * r["pairs_share"]))
    lines += ["", "docs/streaming.md \"Benchmark of the pruned search\" describes the runs.", ""]

    return "\n".join(lines)


def plot(doc, path):
    days = [r for r in doc["runs"] if r["kind"] == "day"]
    share = [r for r in days if r["mode"] == "pruned" and isinstance(r["stats"].get("pairs_share"), (int, float))]
    fig, axes = plots.plt.subplots(1, 2 if share else 1, figsize=(12 if share else 6.5, 4.5), dpi=110, squeeze=False)
    ax = axes[0][0]
    for mode, style in (("pruned", "o-"), ("dense", "s-")):
        pts = sorted((r["hours"], r["wall_s"]) for r in days if r["mode"] == mode)
        if pts:
            label = mode if mode == "pruned" else "dense (--no-prune)"
            if not doc["prune_flag"]:
                label += ", no --no-prune in this build"
            ax.plot([p[0] for p in pts], [p[1] for p in pts], style, label=label)
    dense = sorted((r["hours"], r["wall_s"]) for r in days if r["mode"] == "dense")
    hmax = max((r["hours"] for r in days), default=0)
    if dense and hmax > dense[-1][0]:
        h0, w0 = dense[-1]
        ax.plot([h0, hmax], [w0, w0 * (hmax / h0) ** 2], "--", color="grey", label="dense, extrapolated (n^2)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("shoot day, hours (30 fps, self-matched)")
    ax.set_ylabel("wall time, s")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    if share:
        ax2 = axes[0][1]
        pts = sorted((r["hours"], 100 * r["stats"]["pairs_share"]) for r in share)
        ax2.plot([p[0] for p in pts], [p[1] for p in pts], "o-")
        ax2.set_xscale("log")
        ax2.set_xlabel("shoot day, hours")
        ax2.set_ylabel("matrix entries in computed tiles, %")
        ax2.set_ylim(bottom=0)
        ax2.grid(True, which="both", alpha=0.3)
    fig.suptitle("sbmpd matchpoints on a shoot day: pruned vs --no-prune (%s)" % (doc["git_revision"] or "?")[:12])
    fig.tight_layout()
    plots.save(fig, path)


# ------------------------------------------------------------------ main
def float_list(text, what):
    try:
        vals = sorted({float(x) for x in text.split(",") if x.strip()})
    except ValueError:
        raise BenchError("%s: expected numbers separated by commas, got %r" % (what, text)) from None
    if any(not v > 0 for v in vals):
        raise BenchError("%s: every value must be positive (%r)" % (what, text))
    return vals


def parse_args(argv):
    ap = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True, help="output folder (pruning.csv/json, summary.md, time_vs_hours.png)")
    ap.add_argument("--sbmpd", default=os.path.join(REPO, "build", "sbmpd"))
    ap.add_argument("--work", default=os.path.join(REPO, "results", "cache", "bench_pruning"),
                    help="exports, shoot days and the library, kept for reruns (default %(default)s)")
    src = ap.add_mutually_exclusive_group()
    src.add_argument("--mocap", help="also export this folder's BVH clips (e.g. ../shared/mocap)")
    src.add_argument("--sources", nargs="+", metavar="FILE",
                     help="source skeletons (CSV or .npy) instead of the Blender exports")
    ap.add_argument("--hours", default="1,2,5,10", help="shoot-day lengths, pruned (default %(default)s)")
    ap.add_argument("--dense-hours", default="1", help="of those, also run with --no-prune and compare "
                                                        "(default %(default)s; dense is n^2: ~30 min at 10 h)")
    ap.add_argument("--walk-frames", default="20000,50000",
                    help="repeated-walk lengths, pruned and --no-prune (default %(default)s; '' = none)")
    ap.add_argument("--walk-base-frames", type=int, default=600, help="frames of the walk laid end to end")
    ap.add_argument("--periodic-frames", type=int, default=6000, help="periodic worst case length (0 = skip)")
    ap.add_argument("--library-hours", type=float, help="the library's day (default: the largest --hours; 0 = skip)")
    ap.add_argument("--extra-take-seconds", type=float, default=30.0, help="the take added to the library")
    ap.add_argument("--jitter-mm", type=float, default=5.0,
                    help="make_shoot_day's seeded Gaussian jitter of every coordinate, mm (default %(default)s, as "
                         "bench_scaling's walk; 0 = the exact exports, whose still stretches tie exactly)")
    ap.add_argument("--take-seconds", default="20,120", help="make_shoot_day's MIN,MAX take length")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--memory", default="2G", help="sbmpd --memory (default %(default)s)")
    ap.add_argument("--threads", type=int, default=0, help="SBMPD_THREADS (0: all cores; periodic: always 1)")
    ap.add_argument("--repeat", type=int, default=3,
                    help="rounds of the walk, periodic and library-add timings (the modes alternating), the "
                         "fastest kept (default %(default)s: the goals' ratios and limits, cheap runs)")
    ap.add_argument("--day-repeat", type=int, default=1, help="rounds of the shoot days' timings (default 1)")
    ap.add_argument("--sweep-hours", type=float, default=0.0,
                    help="a day of this length run pruned at every --sweep-tiles side (default 0: skip)")
    ap.add_argument("--sweep-tiles", default="32,64,128,512", help="tile sides of the sweep (sbmpd --tile)")
    ap.add_argument("--publish", help="also copy the outputs here (a committed clean revision only)")
    a = ap.parse_args(argv)
    if a.repeat < 1 or a.day_repeat < 1:
        ap.error("--repeat and --day-repeat must be >= 1")
    if a.periodic_frames < 0 or a.extra_take_seconds <= 0 or a.walk_base_frames < 3 or a.jitter_mm < 0:
        ap.error("--periodic-frames >= 0, --extra-take-seconds > 0, --walk-base-frames >= 3, --jitter-mm >= 0")
    return a


def main(argv):
    a = parse_args(argv)
    try:
        return bench(a, argv)
    except BenchError as e:
        print("%s: error: %s" % (PROG, e), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("%s: interrupted" % PROG, file=sys.stderr)
        return 130


def bench(a, argv):
    revision = git_revision()
    if a.publish and (not revision or revision.endswith("-dirty")):
        raise BenchError("--publish needs a committed revision (git says %s): commit first" % (revision or "none"))
    if "/results/" in os.path.abspath(a.out) + "/":
        raise BenchError("--out must not be under results/ (publish with --publish from a clean revision)")
    hours = float_list(a.hours, "--hours")
    dense_hours = float_list(a.dense_hours, "--dense-hours") if a.dense_hours.strip() else []
    for x in dense_hours:
        if not any(abs(x - h) < 1e-9 for h in hours):
            raise BenchError("--dense-hours %g: not one of --hours (%s)" % (x, a.hours))
    walk_frames = [int(v) for v in float_list(a.walk_frames, "--walk-frames")] if a.walk_frames.strip() else []
    lib_hours = max(hours) if a.library_hours is None else a.library_hours
    if lib_hours < 0:
        raise BenchError("--library-hours must be >= 0")
    a.library_hours = lib_hours
    lo_hi = a.take_seconds.split(",")
    if len(lo_hi) != 2:
        raise BenchError("--take-seconds: expected MIN,MAX")
    sbmpd = os.path.abspath(a.sbmpd)
    check_executable(sbmpd)
    work = os.path.abspath(a.work)
    os.makedirs(work, exist_ok=True)
    os.makedirs(a.out, exist_ok=True)
    load0 = os.getloadavg()[0]
    if a.sources:
        sources, kind = check_sources(a.sources), "--sources"
    else:
        sources = export_sources(a, work)
        # The folder as the command records it (repository-relative): no path of this machine published.
        kind = "Blender exports' landmarks.csv: built-in motions" + (
            " and %s" % repo_relative_command([os.path.abspath(a.mocap)]) if a.mocap else "")
    b = Bench(a, work)
    log("sbmpd %s --no-prune (matchpoints: %s, library add: %s); %d sources" % (
        "accepts" if b.prune_flag else "does not accept", b.prune_flag, b.library_prune_flag, len(sources)))
    days = []
    extra_hours = {lib_hours} if lib_hours > 0 else set()
    if a.sweep_hours > 0:
        extra_hours.add(a.sweep_hours)
    for h in sorted(set(hours) | extra_hours):
        d, man, cached = make_day(a, work, h, a.seed, sources)
        days.append({"hours": h, "dir": d, "manifest": man, "cached": cached})
    failures = []
    for day in days:
        h = day["hours"]
        if h not in hours:
            continue
        path = os.path.join(day["dir"], "shoot_day.npy")
        dense = any(abs(h - x) < 1e-9 for x in dense_hours)
        name, frames = "day_%gh" % h, day["manifest"]["frames"]
        why = preflight(b.runs, frames, work, a.memory)
        if why:
            log("%s: skipped: %s" % (name, why))
            failures.append({"name": name, "error": "skipped: " + why})
            continue
        try:
            b.pair(name, "day", path, frames, b.env, dense, a.day_repeat)
        except BenchError as e:  # a long day that fails (memory, disk) ends neither the others nor the report
            log("%s: failed: %s" % (name, e))
            failures.append({"name": name, "error": str(e)})
    if walk_frames:
        base = synth(sbmpd, os.path.join(b.scratch, "walk_base"), b.env, "--frames", str(a.walk_base_frames),
                     "--seed", str(a.seed))
        header, walk = read_walk(base)
        for n in walk_frames:
            path = os.path.join(b.scratch, "walk_%d.csv" % n)
            log("walk %d frames: writing %s" % (n, path))
            write_long(path, header, walk, n, a.seed + n)
            b.pair("walk_%d" % n, "walk", path, n, b.env, repeat=a.repeat)
            os.remove(path)
    if a.periodic_frames:
        path = periodic_input(sbmpd, b.scratch, b.env, a.periodic_frames, a.seed)
        b.pair("periodic_%d" % a.periodic_frames, "periodic", path, a.periodic_frames,
               dict(b.env, SBMPD_THREADS="1"), repeat=a.repeat)
    sweep = []
    if a.sweep_hours > 0:
        day = next(d for d in days if d["hours"] == a.sweep_hours)
        sweep = tile_sweep(b, os.path.join(day["dir"], "shoot_day.npy"), day["manifest"]["frames"],
                           [int(v) for v in float_list(a.sweep_tiles, "--sweep-tiles")])
    build = None
    if lib_hours > 0:
        day = next(d for d in days if d["hours"] == lib_hours)
        # The extra take: a day of --extra-take-seconds from another seed (none of the library's
        # takes), its shoot_day.npy (exactly that many frames; make_shoot_day's takes are shorter
        # where the sources are, 1-4 segments of at most a source each).
        x = "%r,%r" % (a.extra_take_seconds, a.extra_take_seconds)
        xd, xman, _ = make_day(a, work, a.extra_take_seconds / 3600.0, a.seed + 1000, sources, tag="extra",
                               take_seconds=x)
        extra = {"path": os.path.join(xd, "shoot_day.npy"), "frames": xman["frames"]}
        build = b.library(day["dir"], day["manifest"], extra)
    doc = {"format": "sbmpd-bench-pruning", "version": 1,
           "command": repo_relative_command(["harness/bench_pruning"] + argv), "git_revision": revision,
           "date_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "machine": machine(),
           "load_average_start": load0, "load_average_end": os.getloadavg()[0],
           "sbmpd": os.path.relpath(sbmpd, REPO) if sbmpd.startswith(REPO + os.sep) else os.path.basename(sbmpd),
           "sbmpd_sha256": sha256_file(sbmpd),
           "prune_flag": b.prune_flag, "library_prune_flag": b.library_prune_flag,
           "memory": a.memory, "threads": a.threads or os.cpu_count(), "repeat": a.repeat,
           "day_repeat": a.day_repeat, "seed": a.seed,
           "sources_kind": kind, "jitter_mm": a.jitter_mm,
           "sources": [{"file": os.path.relpath(s, work) if s.startswith(work + os.sep) else os.path.basename(s),
                        "sha256": sha256_file(s)} for s in sources],
           "days": [{"hours": d["hours"], "frames": d["manifest"]["frames"], "takes": len(d["manifest"]["takes"]),
                     "seed": d["manifest"]["seed"]} for d in days],
           "runs": b.runs, "checks": b.checks, "failures": failures, "library_build": build,
           "sweep_hours": a.sweep_hours, "tile_sweep": sweep,
           "goals_thresholds": {"walk_pruned_over_dense_max": WALK_SLOWER_MAX, "periodic_max_s": PERIODIC_MAX_S,
                                "library_add_max_s": LIBRARY_ADD_MAX_S}}
    doc["goals"] = goals(doc)
    write_text_atomic(os.path.join(a.out, "pruning.csv"), csv_text(b.runs))
    write_text_atomic(os.path.join(a.out, "pruning.json"), json.dumps(doc, indent=1) + "\n")
    write_text_atomic(os.path.join(a.out, "summary.md"), summary_md(doc))
    plot(doc, os.path.join(a.out, "time_vs_hours.png"))
    shutil.rmtree(b.scratch, ignore_errors=True)
    for g in doc["goals"]:
        log("goal: %s: %s [%s]" % (g["goal"], g["measured"], g["status"]))
    log("wrote %s" % ", ".join(os.path.join(a.out, n) for n in OUTPUTS))
    if a.publish:
        os.makedirs(a.publish, exist_ok=True)
        for n in OUTPUTS:
            copy_file_atomic(os.path.join(a.out, n), os.path.join(a.publish, n))
        log("published to %s" % a.publish)
    if failures:
        raise BenchError("%d run(s) failed or skipped (outputs written%s, summary.md lists them): %s" % (
            len(failures), " and published" if a.publish else "",
            "; ".join("%s: %s" % (f["name"], f["error"]) for f in failures)))
    return 0
