"""`import sbmpd` against the sbmpd commands on one synthetic capture (no Blender).

  test_bindings.py SBMPD_EXE WORK_DIR

Each binding must give exactly what its command gives (same config, same numbers), take the same
study config (a file and overrides), and raise sbmpd.Error with the command's one-line message.
"""
import json
import os
import subprocess
import sys
import unittest

import numpy as np

import sbmpd
from sbmpd_harness import testing

exe, work_base = sys.argv[1:3]
work = testing.run_folder(work_base)


def cli(*args):
    p = subprocess.run([exe] + [str(a) for a in args], capture_output=True, text=True)
    if p.returncode != 0:
        raise AssertionError("sbmpd %s: %s" % (" ".join(map(str, args)), p.stderr))
    return p.stdout


def w(*parts):
    return os.path.join(work, *parts)


cli("synth", "-o", w("cap_a"), "--frames", "90", "--cameras", "12", "--seed", "1")
cli("synth", "-o", w("cap_b"), "--frames", "70", "--cameras", "12", "--seed", "2", "--yaw-deg", "50")
for name in ("a", "b"):
    cli("triangulate", "--calib", w("cap_%s" % name, "calibration.toml"), "--keypoints", w("cap_%s" % name, "keypoints"),
        "-o", w("%s.csv" % name), "-q")


class Bindings(unittest.TestCase):
    def test_config_is_the_commands(self):
        self.assertEqual(sbmpd.config(), json.loads(cli("config", "--json")))
        with open(w("study.toml"), "w") as f:
            f.write("[similarity]\nwindow_m = 3\n")
        c = sbmpd.config(w("study.toml"), {"matching": {"threshold": 0.2}})
        self.assertEqual((c["similarity"]["window_m"], c["matching"]["threshold"]), (3, 0.2))

    def test_triangulate_and_skeleton_io(self):
        joints = sbmpd.triangulate(w("cap_a", "calibration.toml"), w("cap_a", "keypoints"))
        self.assertEqual(joints.shape, (90, 25, 3))
        from_csv = sbmpd.read_skeleton(w("a.csv"))
        # The CSV keeps 10 significant digits (docs/formats.md): below a nanometre here.
        np.testing.assert_allclose(joints, from_csv, rtol=0, atol=1e-8)
        sbmpd.write_skeleton(w("copy.csv"), from_csv)
        np.testing.assert_array_equal(sbmpd.read_skeleton(w("copy.csv")), from_csv)

    def test_several_performers_equal_the_commands(self):
        # Issue 26: triangulate_people is `triangulate --people N` (the same skeletons, to the CSV's
        # precision), auto finds the same two, and match_points_people is `matchpoints --people N`.
        cli("synth", "-o", w("duet"), "--frames", "120", "--cameras", "12", "--people", "2")
        calib, keypoints = w("duet", "calibration.toml"), w("duet", "keypoints")
        got = sbmpd.triangulate_people(calib, keypoints, 2)
        cli("triangulate", "--calib", calib, "--keypoints", keypoints, "-o", w("duet.csv"), "--people", "2", "-q")
        self.assertEqual(len(got), 2)
        for k, joints in enumerate(got, start=1):
            np.testing.assert_allclose(joints, sbmpd.read_skeleton(w("duet_%d.csv" % k)), rtol=0, atol=1e-8)
        self.assertEqual(len(sbmpd.triangulate_people(calib, keypoints, 0)), 2)
        cuts = sbmpd.match_points_people([sbmpd.read_skeleton(w("duet_%d.csv" % k)) for k in (1, 2)])
        ref = json.loads(cli("matchpoints", w("duet.csv"), "--people", "2", "--json", "-q"))["cuts"]
        self.assertGreater(len(ref), 0)
        self.assertEqual([(c["from"], c["to"], c["cost"]) for c in cuts], [(c["from"], c["to"], c["cost"]) for c in ref])

    def test_mirrored_views_are_labelled_back(self):
        """Five of cap_a's 12 views mirrored in every frame (left and right keypoints swapped, as a
        detector that reads the person from behind writes them): the module and the command give
        the clean skeleton back, name the views, and without the labelling they do not."""
        import glob
        import shutil
        with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "core", "keypoints", "models",
                               "keypoint_models.json")) as f:
            models = json.load(f)["models"]["body25"]
        names = models["keypoints"]
        swap = list(range(len(names)))
        for l, r in models["mirror"]:
            swap[names.index(l)], swap[names.index(r)] = names.index(r), names.index(l)
        src, dst = w("cap_a", "keypoints"), w("cap_mirrored", "keypoints")
        shutil.rmtree(w("cap_mirrored"), ignore_errors=True)
        shutil.copytree(src, dst)
        cams = sorted(os.listdir(dst))
        mirrored = [cams[1], cams[3], cams[5], cams[8], cams[10]]
        for cam in mirrored:
            for path in glob.glob(os.path.join(dst, cam, "*.json")):
                with open(path) as f:
                    doc = json.load(f)
                for person in doc["people"]:
                    k = person["pose_keypoints_2d"]
                    person["pose_keypoints_2d"] = [k[3 * swap[j] + i] for j in range(len(names)) for i in range(3)]
                with open(path, "w") as f:
                    json.dump(doc, f)
        calib = w("cap_a", "calibration.toml")
        clean = sbmpd.triangulate(calib, src)
        np.testing.assert_array_equal(sbmpd.triangulate(calib, dst), clean)
        off = sbmpd.triangulate(calib, dst, overrides={"triangulation": {"view_labelling": False}})
        self.assertGreater(np.nanmax(np.linalg.norm(off - clean, axis=2)), 0.05)
        summary = json.loads(cli("triangulate", "--calib", calib, "--keypoints", dst, "-o", w("mirrored.csv"), "--json"))
        vl = summary["view_labelling"]
        self.assertEqual((vl["enabled"], vl["frames_with_flipped_views"], vl["views_flipped"]), (True, 90, 450))
        self.assertTrue(all(sorted(f["cameras"]) == sorted(mirrored) for f in vl["flipped"]), vl["flipped"][:2])
        self.assertEqual({c["name"]: c["flipped"] for c in summary["cameras"] if c["flipped"]},
                         {c: 90 for c in mirrored})
        np.testing.assert_array_equal(sbmpd.read_skeleton(w("mirrored.csv")), sbmpd.read_skeleton(w("a.csv")))
        plain = json.loads(cli("triangulate", "--calib", calib, "--keypoints", dst, "-o", w("mirrored_off.csv"),
                               "--json", "--no-view-labelling"))
        self.assertEqual((plain["view_labelling"]["enabled"], plain["view_labelling"]["views_flipped"]), (False, 0))
        human = cli("triangulate", "--calib", calib, "--keypoints", dst, "-o", w("mirrored2.csv"))
        self.assertIn("mirrored views undone: 450 in 90 frames", human)

    def test_similarity_equals_the_command(self):
        a, b = sbmpd.read_skeleton(w("a.csv")), sbmpd.read_skeleton(w("b.csv"))
        for extra, kwargs in ((["-m", "3"], {"overrides": {"similarity": {"window_m": 3}}}),
                              (["--joint-weights", "body-surface"],
                               {"overrides": {"similarity": {"joint_weights": "body-surface"}}})):
            cli("similarity", w("a.csv"), w("b.csv"), "-o", w("s.npy"), *extra)
            S, mx = sbmpd.similarity(a, b, **kwargs)
            np.testing.assert_array_equal(S, np.load(w("s.npy")))
            self.assertEqual(mx, np.nanmax(S))

    def test_match_points_equal_the_command(self):
        a = sbmpd.read_skeleton(w("a.csv"))
        ref = json.loads(cli("matchpoints", w("a.csv"), "--max-joint-m", "0", "--json"))["cuts"]
        got = sbmpd.match_points(a, overrides={"matching": {"max_mean_joint_m": 0.0}})
        self.assertGreater(len(ref), 0)
        self.assertEqual([(c["from"], c["to"], c["cost"]) for c in got], [(c["from"], c["to"], c["cost"]) for c in ref])
        # Issue 24: the exact pruning changes nothing, against another clip too (prune=False is --no-prune).
        b = sbmpd.read_skeleton(w("b.csv"))
        for args in ((a,), (a, b)):
            self.assertEqual(sbmpd.match_points(*args), sbmpd.match_points(*args, prune=False))
            ref = json.loads(cli("matchpoints", *[w(n) for n in ("a.csv", "b.csv")[:len(args)]], "--no-prune",
                                 "--json"))
            self.assertFalse(ref["streaming"]["pruned"])
            self.assertEqual(ref["streaming"]["tiles"], ref["streaming"]["tiles_total"])
            small = json.loads(cli("matchpoints", *[w(n) for n in ("a.csv", "b.csv")[:len(args)]], "--tile", "16",
                                   "--json"))
            self.assertEqual(small["streaming"]["tile"], 16)
            self.assertEqual(small["cuts"], ref["cuts"])

    def test_skeleton_arrays_are_read_wherever_a_csv_is(self):
        # Issue 24: a (frames, 25, 3) float32 .npy is a skeleton file: the module writes and reads it,
        # numpy reads it, and the commands take it as they take a CSV (the same cuts as the module's
        # on the same values), triangulate writes it.
        a = sbmpd.read_skeleton(w("a.csv"))
        sbmpd.write_skeleton(w("a32.npy"), a)
        raw = np.load(w("a32.npy"))
        self.assertEqual((raw.dtype, raw.shape), (np.dtype("<f4"), a.shape))
        a32 = sbmpd.read_skeleton(w("a32.npy"))
        np.testing.assert_array_equal(a32, a.astype(np.float32).astype(np.float64))
        ref = json.loads(cli("matchpoints", w("a32.npy"), "--json"))["cuts"]
        got = sbmpd.match_points(a32)
        self.assertGreater(len(ref), 0)
        self.assertEqual([(c["from"], c["to"], c["cost"]) for c in got], [(c["from"], c["to"], c["cost"]) for c in ref])
        for out in ("tri.npy", "tri.csv"):
            cli("triangulate", "--calib", w("cap_a", "calibration.toml"), "--keypoints", w("cap_a", "keypoints"),
                "-o", w(out), "-q")
        tri, tri_csv = np.load(w("tri.npy")), sbmpd.read_skeleton(w("tri.csv"))
        self.assertEqual(tri.shape, (90, 25, 3))
        np.testing.assert_allclose(tri, tri_csv, rtol=0, atol=1e-6)  # float32 of the CSV's numbers
        bad = np.zeros((3, 25, 2), np.float32)
        np.save(w("bad.npy"), bad)
        with self.assertRaises(sbmpd.Error) as e:
            sbmpd.read_skeleton(w("bad.npy"))
        self.assertIn("expected (frames, 25, 3)", str(e.exception))

    def test_match_points_streams_beyond_the_dense_limit(self):
        # 33,000 frames: a dense matrix would be over kMaxMatrixCells (2^30 cells); the binding runs
        # on the streaming path as the command does, within its `memory`, and gives the command's cuts.
        a = sbmpd.read_skeleton(w("a.csv"))
        rng = np.random.default_rng(3)
        reps = 33000 // len(a) + 1
        long = np.concatenate([a + rng.normal(0, 0.002, a.shape) for _ in range(reps)])[:33000]
        sbmpd.write_skeleton(w("long.csv"), long)
        strict = {"matching": {"threshold": 0.02}}
        got = sbmpd.match_points(sbmpd.read_skeleton(w("long.csv")), overrides=strict, memory="1G")
        ref = json.loads(cli("matchpoints", w("long.csv"), "-t", "0.02", "--json"))["cuts"]
        self.assertGreater(len(ref), 0)
        self.assertEqual([(c["from"], c["to"], c["cost"]) for c in got], [(c["from"], c["to"], c["cost"]) for c in ref])
        with self.assertRaises(sbmpd.Error) as e:
            sbmpd.match_points(long, overrides=strict, memory="1M")
        self.assertIn("memory budget", str(e.exception))

    def test_auc_equals_the_command(self):
        a = sbmpd.read_skeleton(w("a.csv"))
        S, mx = sbmpd.similarity(a)
        score = S / mx
        truth = np.abs(np.subtract.outer(np.arange(90), np.arange(90))) / 89.0  # a truth to score against
        np.save(w("score.npy"), score)
        np.save(w("truth.npy"), truth)
        ref = json.loads(cli("roc", "--score", w("score.npy"), "--truth", w("truth.npy"), "-o", w("roc"), "--json"))
        got = sbmpd.auc(score, truth)
        for k in ("all_pairs", "self_similarity", "self_similarity_off_band"):
            self.assertEqual(got[k], ref["auc"][k], k)

    def test_graph_and_compose_equal_the_commands(self):
        g = sbmpd.graph([w("a.csv"), w("b.csv")])
        cli("graph", w("a.csv"), w("b.csv"), "-o", w("graph.json"))
        self.assertEqual(g, json.load(open(w("graph.json"))))
        script = "a -> b"
        try:
            ref = json.loads(cli("compose", w("a.csv"), w("b.csv"), "--script", script, "--json"))
        except AssertionError as e:  # no composable path: the binding must fail the same way
            with self.assertRaises(sbmpd.Error):
                sbmpd.compose(script, [w("a.csv"), w("b.csv")])
            self.assertIn("step", str(e))
            return
        got = sbmpd.compose(script, [w("a.csv"), w("b.csv")])
        self.assertEqual(got["playlist"], ref["playlist"])

    def test_errors_are_the_commands_messages(self):
        with self.assertRaises(sbmpd.Error) as e:
            sbmpd.read_skeleton(w("missing.csv"))
        self.assertIn("missing.csv", str(e.exception))
        with self.assertRaises(sbmpd.Error) as e:
            sbmpd.config(overrides={"similarity": {"window": 3}})
        self.assertIn("unknown key similarity.window", str(e.exception))
        # Issue 25: overrides took window_m=True (as 1) and align=1 (as true), and ignored an unknown
        # section when it was empty; the TOML refuses all three.
        for ov, says in (({"similarity": {"window_m": True}}, "similarity.window_m: wrong type"),
                         ({"similarity": {"align": 1}}, "similarity.align: wrong type"),
                         ({"nosuch": {}}, "unknown section 'nosuch'")):
            with self.assertRaises(sbmpd.Error) as e:
                sbmpd.config(overrides=ov)
            self.assertIn(says, str(e.exception))
        self.assertEqual(sbmpd.config(overrides={"matching": {"threshold": 1}})["matching"]["threshold"], 1.0)
        self.assertFalse(sbmpd.config(overrides={"similarity": {"align": False}})["similarity"]["align"])
        # write_skeleton wrote a header-only file that read_skeleton refuses.
        with self.assertRaises(sbmpd.Error) as e:
            sbmpd.write_skeleton(w("empty.csv"), np.zeros((0, 25, 3)))
        self.assertIn("no frames", str(e.exception))
        self.assertFalse(os.path.exists(w("empty.csv")))
        with self.assertRaises(sbmpd.Error):
            sbmpd.similarity(np.zeros((4, 24, 3)))
        with self.assertRaises(ValueError):  # sbmpd.Error is a ValueError
            sbmpd.config(overrides={"matching": {"threshold": float("nan")}})
        # Issue 25: what the CLI's reader refuses, the module refuses (an inf was taken as missing,
        # 1e154 gave all NaN with a maximum of 0).
        a = sbmpd.read_skeleton(w("a.csv"))
        for bad, says in ((a * 1e154, "beyond 1e4 m"), (np.where(np.arange(a.size).reshape(a.shape) == 7, np.inf, a),
                                                          "not a finite number")):
            with self.assertRaises(sbmpd.Error) as e:
                sbmpd.similarity(bad)
            self.assertIn(says, str(e.exception))
        partial = a.copy()
        partial[0, 0, 1] = np.nan
        with self.assertRaises(sbmpd.Error) as e:
            sbmpd.match_points(partial)
        self.assertIn("only some of x, y, z", str(e.exception))
        missing = a.copy()
        missing[0, 0, :] = np.nan  # a missing joint is still fine
        self.assertEqual(sbmpd.similarity(missing)[0].shape, (90, 90))

    def test_clip_layouts_are_checked(self):
        # Issue 25: similarity(A, clips=[-5, 125]) raised MemoryError and auc(clips=[-5, 15])
        # returned NaNs; a layout is now checked as the CLI checks it (counts >= 0 adding up to the
        # frames; for the ROC every clip has frames).
        a = sbmpd.read_skeleton(w("a.csv"))  # 90 frames
        for call in (lambda c: sbmpd.similarity(a, clips=c), lambda c: sbmpd.match_points(a, clips=c)):
            with self.assertRaises(sbmpd.Error) as e:
                call([-5, 95])
            self.assertIn("clip 0 has -5 frames", str(e.exception))
            with self.assertRaises(sbmpd.Error) as e:
                call([40, 40])
            self.assertIn("the clips hold 80 frames but the matrix has 90 rows", str(e.exception))
        s = np.abs(np.subtract.outer(np.arange(20.0), np.arange(20.0)))
        for clips, says in (([-5, 25], "clip 0 has -5 frames"), ([10, 0, 10], "clip 1 has no frames"),
                            ([10, 5], "the clips hold 15 frames")):
            with self.assertRaises(sbmpd.Error) as e:
                sbmpd.auc(s, s, clips=clips)
            self.assertIn(says, str(e.exception))
        good = sbmpd.auc(s + 0.01 * np.eye(20), s, clips=[10, 10])
        self.assertEqual(len(good["per_clip"]), 2)


if __name__ == "__main__":
    sys.exit(testing.unittest_main(work))
