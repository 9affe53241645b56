"""`sbmpd matchpoints` / `sbmpd similarity` on the streaming path against the dense one (`import
sbmpd`, CompareSkeletons + FindCuts): identical cuts and matrices; float32 files; a bad --memory;
a run stopped by SIGINT leaves no output and no temporary behind. `sbmpd graph` / `compose` /
`loops` on the streaming path against the bindings' pairwise search (FindCutsInClipSet)."""

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
import unittest

import numpy as np
import sbmpd

SBMPD, WORK = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])


def cli(*args, check=True):
    p = subprocess.run([SBMPD, *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"sbmpd {' '.join(map(str, args))} failed ({p.returncode}): {p.stderr}")
    return p


def w(name):
    return os.path.join(WORK, name)


def long_walk(frames, seed):
    """A long noisy skeleton: the synthetic walk turned and moved per segment, a few joints missing."""
    base = sbmpd.read_skeleton(w("base/landmarks.csv"))
    rng = np.random.default_rng(seed)
    out = []
    while sum(len(x) for x in out) < frames:
        n = int(rng.integers(len(base) // 3, len(base)))
        s = int(rng.integers(0, len(base) - n + 1))
        yaw = rng.uniform(-np.pi, np.pi)
        R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1]])
        seg = base[s:s + n] @ R.T + np.array([rng.uniform(-2, 2), rng.uniform(-2, 2), 0])
        out.append(seg + rng.normal(0, 0.005, seg.shape))
    joints = np.concatenate(out)[:frames]
    joints[3::37, 4] = np.nan
    return joints


class StreamingCli(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        shutil.rmtree(WORK, ignore_errors=True)
        os.makedirs(WORK)
        cli("synth", "-o", w("base"), "--frames", 300, "--cameras", 2)
        sbmpd.write_skeleton(w("a.csv"), long_walk(900, 1))
        sbmpd.write_skeleton(w("b.csv"), long_walk(500, 2))
        # What the command reads (the CSV keeps 10 significant digits).
        cls.a, cls.b = sbmpd.read_skeleton(w("a.csv")), sbmpd.read_skeleton(w("b.csv"))

    def test_cuts_equal_the_dense_path(self):
        for args, b, over in ((["--memory", "64M"], None, {}),
                              (["-m", "5", "--threshold", "0.6", "--max-joint-m", "0"], None,
                               {"similarity": {"window_m": 5}, "matching": {"threshold": 0.6, "max_mean_joint_m": 0.0}}),
                              (["--joint-weights", "body-surface"], "b", {"similarity": {"joint_weights": "body-surface"}})):
            extra = [w("b.csv")] if b else []
            got = json.loads(cli("matchpoints", w("a.csv"), *extra, "--json", *args).stdout)
            want = sbmpd.match_points(self.a, self.b if b else None, overrides=over)
            self.assertGreater(len(want), 10)
            self.assertEqual([(c["from"], c["to"], c["cost"], c["distance_m"]) for c in got["cuts"]],
                             [(c["from"], c["to"], c["cost"], c["distance_m"]) for c in want], args)

    def test_matrices_float64_exact_and_float32_rounded_once(self):
        S_dense, mx = sbmpd.similarity(self.a, self.b)
        p = cli("similarity", w("a.csv"), w("b.csv"), "-o", w("s64.npy"), "--normalized", w("n64.npy"), "--json")
        self.assertEqual(json.loads(p.stdout)["max_filtered_distance_m"], mx)
        np.testing.assert_array_equal(np.load(w("s64.npy")), S_dense)
        np.testing.assert_array_equal(np.load(w("n64.npy")), S_dense / mx)
        cli("similarity", w("a.csv"), w("b.csv"), "-o", w("s32.npy"), "--float32", "--heatmap", w("h.png"))
        S32 = np.load(w("s32.npy"))
        self.assertEqual(S32.dtype, np.float32)
        np.testing.assert_array_equal(S32, S_dense.astype(np.float32))
        with open(w("h.png"), "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        # Without -o nothing is written, and the summary is the same.
        p = cli("similarity", w("a.csv"), w("b.csv"), "--json", "-q")
        j = json.loads(p.stdout)
        self.assertEqual((j["max_filtered_distance_m"], j["output"], j["rows"], j["cols"]), (mx, None, 900, 500))

    def test_clip_set_commands_equal_the_pairwise_search(self):
        # Three takes (missing joints in each): graph and compose on the streaming path in a small
        # budget, against the bindings' dense clip-pair search; progress lines on stderr.
        takes = [w("a.csv"), w("b.csv"), w("c.csv")]
        if not os.path.exists(takes[2]):
            sbmpd.write_skeleton(takes[2], long_walk(700, 4))
        p = cli("graph", *takes, "--memory", "64M", "-o", w("graph.json"))
        self.assertRegex(p.stderr, r"graph: \d+/\d+ pairs \(100%\), .* pairs/s, done")
        with open(w("graph.json")) as f:
            got = json.load(f)
        want = sbmpd.graph(takes)
        self.assertGreater(want["candidate_cuts"], 100)
        self.assertEqual(got, want)
        script = "a -> b -> c"
        got = json.loads(cli("compose", *takes, "--script", script, "--json", "-q", "--memory", "64M").stdout)
        want = sbmpd.compose(script, takes)
        self.assertEqual(got["playlist"], want["playlist"])
        self.assertEqual(got["meshing_cost"], want["meshing_cost"])
        self.assertGreater(got["candidate_cuts"], 100)
        # Loops: exactly the backward cuts within each clip of the module's search over the takes laid
        # end to end (sbmpd.match_points with the clip layout: one normaliser over all pairs, as the
        # clip-set search), between the loop lengths, cheapest first (ties: shorter, then earlier);
        # with the defaults and with a --config of other lengths, every loop and --top 3; -q silences
        # the progress.
        joints = [sbmpd.read_skeleton(t) for t in takes]
        with open(w("loops.toml"), "w") as f:
            f.write("[matching]\nloop_min_s = 1.0\nloop_max_s = 4.0\n")
        for config, over in (([], {}), (["--config", w("loops.toml")], {"matching": {"loop_min_s": 1.0, "loop_max_s": 4.0}})):
            cuts = sbmpd.match_points(np.concatenate(joints), clips=[len(j) for j in joints], overrides=over)
            mc = sbmpd.config(overrides=over)["matching"]
            for top in (0, 3):
                p = cli("loops", *takes, "--top", top, "--json", "-q", *config)
                self.assertEqual(p.stderr, "")
                got = json.loads(p.stdout)["clips"]
                self.assertEqual([c["clip"] for c in got], ["a", "b", "c"])
                for k, c in enumerate(got):
                    shortest = max(1, math.ceil(mc["loop_min_s"] * c["fps"] - 1e-9))
                    longest = math.floor(mc["loop_max_s"] * c["fps"] + 1e-9) if mc["loop_max_s"] > 0 else math.inf
                    want = sorted(((x["cost"], x["from"] - x["to"], x["to"] + 1, x["from"], x["distance_m"]) for x in cuts
                                   if x["from_clip"] == x["to_clip"] == k and shortest <= x["from"] - x["to"] <= longest),
                                  key=lambda t: t[:3])
                    want = want[:top] if top > 0 else want
                    self.assertGreater(len(want), 2, (config, top, c["clip"]))
                    self.assertEqual([(l["cost"], l["frames"], l["first"], l["last"], l["distance_m"]) for l in c["loops"]],
                                     want, (config, top, c["clip"]))
        for args in (["graph", *takes], ["loops", *takes], ["compose", *takes, "--script", script]):
            p = cli(*args, "--memory", "lots", check=False)
            self.assertEqual(p.returncode, 1)
            self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
            self.assertIn("not a memory size", p.stderr)

    def test_bad_memory_is_a_one_line_error(self):
        for bad, needle in (("lots", "not a memory size"), ("2M", "raise --memory")):
            p = cli("matchpoints", w("a.csv"), "--memory", bad, check=False)
            self.assertEqual(p.returncode, 1)
            self.assertEqual(len(p.stderr.strip().splitlines()), 1, p.stderr)
            self.assertIn(needle, p.stderr)

    def test_sigint_leaves_nothing(self):
        big = w("big.csv")
        sbmpd.write_skeleton(big, long_walk(12000, 3))
        out_dir = w("interrupted")
        os.makedirs(out_dir)
        outputs = [os.path.join(out_dir, x) for x in ("S.npy", "N.npy", "S.png")]
        p = subprocess.Popen([SBMPD, "similarity", big, "-o", outputs[0], "--normalized", outputs[1],
                              "--heatmap", outputs[2], "--memory", "256M"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # Wait until the comparison runs (a staged temporary appears), then Ctrl-C.
        deadline = time.time() + 60
        while time.time() < deadline and not os.listdir(out_dir) and p.poll() is None:
            time.sleep(0.05)
        time.sleep(0.3)
        self.assertIsNone(p.poll(), "finished before it could be interrupted")
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        self.assertNotEqual(p.returncode, 0)
        self.assertIn("interrupted", err)
        self.assertEqual(os.listdir(out_dir), [], "outputs or temporaries left behind")


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
