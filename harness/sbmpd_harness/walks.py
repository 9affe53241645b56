"""The repeated-walk worst case of the streaming benchmarks (harness/bench_scaling,
harness/bench_pruning): one synthetic walk (`sbmpd synth`'s clean landmarks.csv) laid end to end
into a long skeleton CSV, each segment a random stretch of the walk turned by a random yaw about
the vertical, moved on the floor, with 5 mm of Gaussian jitter on every coordinate. Seeded: the
same walk, length and seed give the same bytes. Standard library only."""

import csv
import math
import os
import random

JOINTS = 25


def read_walk(path):
    """(header: frame and the 75 joint columns, rows: 75 floats a frame) of a skeleton CSV."""
    rows = []
    with open(path) as f:
        r = csv.reader(f)
        header = next(r)
        for line in r:
            rows.append([float(x) for x in line[1:1 + 3 * JOINTS]])
    return header[:1 + 3 * JOINTS], rows


def write_long(path, header, walk, frames, seed):
    """`frames` rows: segments of the walk, each turned, moved and jittered."""
    rng = random.Random(seed)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(",".join(header) + "\n")
        n = 0
        while n < frames:
            length = min(frames - n, rng.randint(len(walk) // 3, len(walk)))
            start = rng.randint(0, len(walk) - length)
            yaw = rng.uniform(-math.pi, math.pi)
            c, s = math.cos(yaw), math.sin(yaw)
            dx, dy = rng.uniform(-2, 2), rng.uniform(-2, 2)
            for k in range(length):
                p = walk[start + k]
                out = [str(n)]
                for j in range(JOINTS):
                    x, y, z = p[3 * j], p[3 * j + 1], p[3 * j + 2]
                    out.append("%.10g" % (c * x - s * y + dx + rng.gauss(0, 0.005)))
                    out.append("%.10g" % (s * x + c * y + dy + rng.gauss(0, 0.005)))
                    out.append("%.10g" % (z + rng.gauss(0, 0.005)))
                f.write(",".join(out) + "\n")
                n += 1
    os.replace(tmp, path)


def machine():
    """The cores and CPU model the numbers were measured on."""
    model = None
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpus": os.cpu_count(), "cpu_model": model}
