#!/usr/bin/python3
"""Plain-Python tests of the Blender harness modules (no Blender, no ../shared):
BVH reader and FK, rig layout and --cameras subsets, calibration TOML, projection and noise
profiles, avatar description, retargeting math.

Usage: test_plain.py SOURCE_DIR"""

import math
import os
import re
import sys
import tomllib
import unittest

import numpy as np

SOURCE = os.path.abspath(sys.argv.pop(1))
sys.path.insert(0, os.path.join(SOURCE, "blender_scripts"))
import sbmpd_avatar  # noqa: E402
import sbmpd_bvh  # noqa: E402
import sbmpd_detections as det  # noqa: E402
import sbmpd_retarget  # noqa: E402
import sbmpd_rig  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_plain_data import SMALL_BVH  # noqa: E402

RIGS = os.path.join(SOURCE, "rigs")



class Bvh(unittest.TestCase):
    def test_parse_and_fk(self):
        b = sbmpd_bvh.parse_bvh(SMALL_BVH, "small.bvh")
        self.assertEqual(b.joint_names(True), ["Hips", "Arm", "Arm_end"])
        self.assertAlmostEqual(b.fps, 120.0, places=2)
        pos, rot = sbmpd_bvh.forward_kinematics(b)
        np.testing.assert_allclose(pos[0], [[0, 10, 0], [1, 10, 0], [3, 10, 0]], atol=1e-12)
        # Frame 1: root turned 90 deg about Z, so the arm points along +Y; the arm's own
        # Xrotation 90 (order Z X Y) spins about its own X axis, the bone direction stays.
        np.testing.assert_allclose(pos[1], [[1, 10, 0], [1, 11, 0], [1, 13, 0]], atol=1e-12)

    def test_channel_order_is_listed_product(self):
        text = SMALL_BVH.replace("1 10 0 90 0 0 0 90 0", "0 0 0 0 0 0 30 40 50")
        self.assertNotEqual(text, SMALL_BVH)
        b = sbmpd_bvh.parse_bvh(text)
        _, rot = sbmpd_bvh.forward_kinematics(b)
        R = sbmpd_bvh.axis_rotations
        want = R("Z", np.array([30.0]))[0] @ R("X", np.array([40.0]))[0] @ R("Y", np.array([50.0]))[0]
        np.testing.assert_allclose(rot[1, 1], want, atol=1e-12)

    def test_errors_name_file_and_line(self):
        cases = {
            "truncated": SMALL_BVH.rsplit("\n", 2)[0] + "\n",
            "bad number": SMALL_BVH.replace("OFFSET 1 0 0", "OFFSET 1 x 0"),
            "no motion": SMALL_BVH.split("MOTION")[0],
            "row length": SMALL_BVH.replace("0 10 0 0 0 0 0 0 0", "0 10 0 0 0 0 0 0"),
            "not bvh": "hello\n",
        }
        for what, text in cases.items():
            with self.assertRaises(sbmpd_bvh.BvhError, msg=what) as cm:
                sbmpd_bvh.parse_bvh(text, "clip.bvh")
            self.assertTrue(str(cm.exception).startswith("clip.bvh: line "), str(cm.exception))
            self.assertNotIn("\n", str(cm.exception))

    def test_z_up_conversion(self):
        C = sbmpd_bvh.y_up_to_z_up("Y")
        np.testing.assert_allclose(C @ [0, 1, 0], [0, 0, 1])
        np.testing.assert_allclose(C @ [0, 0, 1], [0, -1, 0])
        self.assertAlmostEqual(np.linalg.det(C), 1.0)


class Rig(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.rig, cls.cams = sbmpd_rig.load_rig(os.path.join(RIGS, "studio53.json"))

    def test_layout(self):
        self.assertEqual(len(self.cams), 53)
        self.assertEqual(len({c.name for c in self.cams}), 53)
        self.assertEqual(sum(c.group != "overhead" for c in self.cams), 48)
        for c in self.cams:
            self.assertEqual((c.width, c.height), (2048, 2048))
            self.assertTrue(c.name.isidentifier())
            np.testing.assert_allclose(c.R @ c.R.T, np.eye(3), atol=1e-12)
            self.assertAlmostEqual(np.linalg.det(c.R), 1.0, places=12)
            o = c.centre
            if c.group == "overhead":
                self.assertGreater(o[2], 3.0)
                self.assertLess(c.R[2] @ [0, 0, 1], -0.7)  # looks down
            else:
                self.assertGreater(math.hypot(o[0], o[1]), 1.4)  # outside the volume
                self.assertTrue(0.3 - 1e-9 <= o[2] <= 2.4 + 1e-9)
                # Aimed at the volume axis: the axis point projects to the image centre.
                px, _ = det.project_points(np.array([0, 0, 1.1]), c.R, c.t, c.K, c.dist)
                np.testing.assert_allclose(px, [1023.5, 1023.5], atol=1e-9)
            # The volume centre and the floor centre are in view of every camera.
            for p in ([0, 0, 1.0], [0, 0, 0.05]):
                px, z = det.project_points(np.array(p), c.R, c.t, c.K, c.dist)
                self.assertTrue(z > 0 and det.inside_image(px, 2048, 2048), (c.name, p))

    def test_straight_down_is_handled(self):
        R = sbmpd_rig.look_at_cam_from_world([0, 0, 4], [0, 0, 0])
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(R[2], [0, 0, -1], atol=1e-12)

    def test_subsets(self):
        for n in (53, 24, 12, 8, 4, 1):
            sub = sbmpd_rig.select_cameras(self.rig, self.cams, n)
            self.assertEqual(len(sub), n)
            self.assertEqual(len({c.name for c in sub}), n)
            self.assertEqual(sub, sbmpd_rig.select_cameras(self.rig, self.cams, n))
        four = sbmpd_rig.select_cameras(self.rig, self.cams, 4)
        self.assertEqual(sorted({c.group for c in four}), ["tower0", "tower2", "tower4", "tower6"])
        eight = sbmpd_rig.select_cameras(self.rig, self.cams, 8)
        self.assertEqual(len({c.group for c in eight if c.group != "overhead"}), 7)
        self.assertEqual(sum(c.group == "overhead" for c in eight), 1)
        self.assertGreater(len({c.level for c in eight if c.group != "overhead"}), 4)
        t24 = [c for c in sbmpd_rig.select_cameras(self.rig, self.cams, 24) if c.group != "overhead"]
        counts = {g: sum(c.group == g for c in t24) for g in {c.group for c in t24}}
        self.assertEqual(len(counts), 8)
        self.assertLessEqual(max(counts.values()) - min(counts.values()), 1)

    def test_calibration_toml_round_trip(self):
        text = sbmpd_rig.calibration_toml(self.cams)
        data = tomllib.loads(text)
        self.assertEqual(list(data), [c.name for c in self.cams])
        for c in self.cams:
            t = data[c.name]
            self.assertEqual(t["name"], c.name)
            self.assertEqual(t["size"], [2048.0, 2048.0])
            self.assertFalse(t["fisheye"])
            np.testing.assert_array_equal(np.array(t["matrix"]), c.K)
            np.testing.assert_array_equal(np.array(t["translation"]), c.t)
            np.testing.assert_allclose(sbmpd_rig.rotation_from_rodrigues(t["rotation"]), c.R, atol=1e-14)

    def test_rodrigues_near_pi_and_zero(self):
        for axis in ([1, 0, 0], [0, 1, 1], [1, -2, 3]):
            a = np.array(axis, float) / np.linalg.norm(axis)
            for ang in (0.0, 1e-9, 0.5, math.pi - 1e-7, math.pi):
                R = sbmpd_rig.rotation_from_rodrigues(a * ang)
                np.testing.assert_allclose(sbmpd_rig.rotation_from_rodrigues(sbmpd_rig.rodrigues_from_rotation(R)), R, atol=1e-8)

    def test_blender_conversion(self):
        # A Blender camera looks down its -Z with +Y up: the OpenCV viewing axis is -Z_blender.
        for c in self.cams[:: 7]:
            M = sbmpd_rig.blender_matrix_world(c)
            np.testing.assert_allclose(-M[:3, 2], c.R[2], atol=1e-12)
            np.testing.assert_allclose(M[:3, 1], -c.R[1], atol=1e-12)
            np.testing.assert_allclose(M[:3, 3], c.centre, atol=1e-12)


class Detections(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.profiles = det.load_profiles(os.path.join(RIGS, "noise_profiles.json"))

    def scene(self, F=4000):
        rng = np.random.default_rng(5)
        px = np.stack([rng.uniform(800, 1200, (F, 25)), np.tile(np.linspace(600, 1400, 25), (F, 1))], -1)
        in_front = np.ones((F, 25), bool)
        inside = np.ones((F, 25), bool)
        inside[:, 0] = False
        occ = np.zeros((F, 25), bool)
        occ[:, 1] = True
        return px, in_front, inside, occ

    def test_profiles_are_method_md(self):
        op = self.profiles["openpose-like"]
        self.assertEqual(op["visible"], {"sigma_frac_of_height": 0.005, "confidence": [0.5, 0.95]})
        self.assertEqual(op["occluded"]["sigma_frac_of_height"], 0.03)
        self.assertEqual(op["occluded"]["confidence"], [0.05, 0.45])
        self.assertEqual(op["miss_visible_fraction"], 0.02)
        self.assertEqual(op["swap_left_right_frame_fraction"], 0.01)
        self.assertTrue(self.profiles["perfect"]["occluded"]["drop"])

    def test_perfect(self):
        px, f, i, o = self.scene(50)
        kp = det.synthesize(px, f, i, o, self.profiles["perfect"], det.make_rng(1, 2))
        np.testing.assert_array_equal(kp[:, 2:, :2], px[:, 2:])
        np.testing.assert_array_equal(kp[:, 2:, 2], 1.0)
        np.testing.assert_array_equal(kp[:, :2], 0.0)  # outside, occluded

    def test_openpose_like_statistics(self):
        px, f, i, o = self.scene()
        kp = det.synthesize(px, f, i, o, self.profiles["openpose-like"], det.make_rng(1, 2))
        height = 800.0
        vis = kp[:, 2:, 2]
        det_mask = vis > 0
        self.assertAlmostEqual(1 - det_mask.mean(), 0.02, delta=0.004)
        # Frames with swapped labels: compare to the true position of the partner joint.
        err_same = np.linalg.norm(kp[:, 3, :2] - px[:, 3], axis=1)
        err_swap = np.linalg.norm(kp[:, 3, :2] - px[:, 6], axis=1)
        ok = (kp[:, 3, 2] > 0)
        share_swap = np.mean((err_swap < err_same)[ok])
        self.assertAlmostEqual(share_swap, 0.01, delta=0.006)
        c = vis[det_mask]
        self.assertGreaterEqual(c.min(), 0.5)
        self.assertLessEqual(c.max(), 0.95)
        e = (kp[:, 10, :2] - px[:, 10])[kp[:, 10, 2] > 0]
        robust_sigma = np.median(np.abs(e)) / 0.6745  # swapped frames are outliers
        self.assertAlmostEqual(robust_sigma, 0.005 * height, delta=0.005 * height * 0.05)
        eo = (kp[:, 1, :2] - px[:, 1])[kp[:, 1, 2] > 0]
        self.assertAlmostEqual(np.median(np.abs(eo)) / 0.6745, 0.03 * height, delta=0.03 * height * 0.05)
        occ_c = kp[:, 1, 2][kp[:, 1, 2] > 0]
        self.assertGreaterEqual(occ_c.min(), 0.05)
        self.assertLessEqual(occ_c.max(), 0.45)
        self.assertTrue(np.all(kp[:, 0] == 0))  # outside

    def test_noise_scale_and_determinism(self):
        px, f, i, o = self.scene(200)
        prof = self.profiles["openpose-like"]
        a = det.synthesize(px, f, i, o, prof, det.make_rng(3, 7))
        b = det.synthesize(px, f, i, o, prof, det.make_rng(3, 7))
        c = det.synthesize(px, f, i, o, prof, det.make_rng(3, 8))
        np.testing.assert_array_equal(a, b)
        self.assertFalse(np.array_equal(a, c))
        z = det.synthesize(px, f, i, o, prof, det.make_rng(3, 7), noise_scale=0.0)
        keep = z[..., 2] > 0
        same = np.all(z[:, 2:, :2] == px[:, 2:], axis=-1) | ~keep[:, 2:]
        self.assertGreater(same.mean(), 0.97)  # all but the swapped frames
        self.assertEqual(det.openpose_json_frames(a), det.openpose_json_frames(b))

    def test_json_format(self):
        kp = np.zeros((25, 3))
        kp[3] = [1.23456, 7.0, 0.5]
        s = det.openpose_json(kp)
        self.assertTrue(s.startswith('{"version":1.3,"people":[{"person_id":[-1],"pose_keypoints_2d":['))
        self.assertIn("1.2346,7.0000,0.5000", s)
        import json
        self.assertEqual(len(json.loads(s)["people"][0]["pose_keypoints_2d"]), 75)
        self.assertEqual(json.loads(det.openpose_json(np.zeros((25, 3))))["people"], [])

    def test_projection_with_distortion_and_behind(self):
        R, t = np.eye(3), np.zeros(3)
        K = np.array([[1000.0, 0, 500], [0, 1000, 400], [0, 0, 1]])
        px, z = det.project_points(np.array([[0.1, -0.2, 2.0], [0, 0, -1.0]]), R, t, K, [0.1, -0.01, 0.001, 0.002, 0.0])
        x, y = 0.05, -0.1
        r2 = x * x + y * y
        rad = 1 + 0.1 * r2 - 0.01 * r2 * r2
        xd = x * rad + 2 * 0.001 * x * y + 0.002 * (r2 + 2 * x * x)
        yd = y * rad + 0.001 * (r2 + 2 * y * y) + 2 * 0.002 * x * y
        np.testing.assert_allclose(px[0], [1000 * xd + 500, 1000 * yd + 400], atol=1e-12)
        self.assertTrue(np.all(np.isnan(px[1])))
        self.assertLess(z[1], 0)

    def test_lr_swap_table(self):
        names = det.BODY25_NAMES
        for i, j in enumerate(det.LR_SWAP):
            self.assertEqual(det.LR_SWAP[j], i)
            if names[i][0] in "LR" and names[i] not in ("Neck",):
                self.assertEqual(names[i][1:], names[j][1:])
                self.assertNotEqual(names[i][0], names[j][0])


class Avatar(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.av = sbmpd_avatar.load_avatar(os.path.join(RIGS, "avatar.json"))

    def test_mesh(self):
        av = self.av
        self.assertGreaterEqual(len(av.vertices), 3000)
        h = av.vertices[:, 2].max() - av.vertices[:, 2].min()
        self.assertTrue(1.6 <= h <= 1.9, h)
        self.assertAlmostEqual(av.vertices[:, 2].min(), 0.0, delta=0.002)
        self.assertEqual(av.weight_values.shape[1], 4)
        np.testing.assert_allclose(av.weight_values.sum(axis=1), 1.0, atol=1e-12)
        self.assertTrue(np.all(av.weight_values >= 0))
        for fc in av.faces:
            self.assertTrue(3 <= len(fc) <= 4 and len(set(fc)) == len(fc))
        self.assertLess(max(max(fc) for fc in av.faces), len(av.vertices))

    def test_landmarks_and_bones(self):
        av = self.av
        self.assertEqual(len(av.landmark_rest), 25)
        # Left landmarks at +x, right ones mirrored.
        i, j = det.BODY25_NAMES.index("LWrist"), det.BODY25_NAMES.index("RWrist")
        self.assertGreater(av.landmark_rest[i, 0], 0.5)
        np.testing.assert_allclose(av.landmark_rest[j], av.landmark_rest[i] * [-1, 1, 1])
        for b in range(len(av.bone_names)):
            np.testing.assert_allclose(av.rest[b] @ av.rest[b].T, np.eye(3), atol=1e-12)
            self.assertAlmostEqual(np.linalg.det(av.rest[b]), 1.0)
        # Rest pose FK reproduces the rest heads.
        rots = av.rest[None].copy()
        heads = sbmpd_avatar.forward_kinematics(av, av.head[None, 0], rots)
        np.testing.assert_allclose(heads[0], av.head, atol=1e-12)
        pts = sbmpd_avatar.pose_points(av, av.landmark_bone, av.landmark_rest, heads, rots)
        np.testing.assert_allclose(pts[0], av.landmark_rest, atol=1e-12)
        allv = np.arange(len(av.vertices))
        np.testing.assert_allclose(sbmpd_avatar.skin_points(av, allv, heads, rots)[0], av.vertices, atol=1e-12)
        self.assertGreater(len(av.foot_vertices), 100)


def rest_fingerprint(av, landmarks=True):
    """sha256 of the rest avatar (vertices, bones, landmarks and tolerances unless landmarks=False,
    skin weights rounded to 1e-9, faces, weight bones)."""
    import hashlib
    h = hashlib.sha256()
    arrays = (av.vertices, av.head, av.tail) + ((av.landmark_rest, av.landmark_tolerance) if landmarks else ()) \
        + (av.weight_values,)
    for a in arrays:
        h.update((np.round(a, 9) + 0.0).tobytes())
    h.update(str(av.faces).encode())
    h.update(av.weight_bones.astype(np.int64).tobytes())
    return h.hexdigest()


class AvatarShapes(unittest.TestCase):
    """rigs/avatar.json "shapes" (docs/avatars.md): one topology, feet on the floor, the stature
    each asks for, the default unchanged."""

    @classmethod
    def setUpClass(cls):
        cls.path = os.path.join(RIGS, "avatar.json")
        cls.desc = sbmpd_avatar.read_description(cls.path)
        cls.shapes = {n: sbmpd_avatar.load_avatar(cls.path, n) for n in sbmpd_avatar.shape_names(cls.desc)}

    def test_default_is_the_avatar_of_commit_6ac013d(self):
        # The mesh, bones and skin weights of the one avatar before shapes existed (load_avatar at
        # 6ac013d; the whole avatar, landmarks included, was 828b75a5... until the landmarks moved
        # to the OpenPose convention, docs/avatars.md "Landmarks").
        self.assertEqual(rest_fingerprint(self.shapes["default"], landmarks=False),
                         "96484240c5c63916c7965ad4bbf9edea103e89f9758daf245bf3fcc0f7753804")
        self.assertEqual(rest_fingerprint(sbmpd_avatar.load_avatar(self.path)), rest_fingerprint(self.shapes["default"]))

    def test_landmarks_in_the_openpose_convention(self):
        # Neck and MidHip are the midpoints of the shoulders and hips (OpenPose BODY_25), at rest,
        # posed and on every shape; the shoulders and hips are fixed to the clavicle and pelvis.
        N = det.BODY25_NAMES
        rng = np.random.default_rng(3)
        for name, av in self.shapes.items():
            with self.subTest(shape=name):
                q = rng.normal(size=(2, len(av.bone_names), 4))
                rots = sbmpd_retarget._matrices_from_quaternions(q / np.linalg.norm(q, axis=2, keepdims=True)) @ av.rest
                heads = sbmpd_avatar.forward_kinematics(av, np.zeros((2, 3)), rots)
                posed = sbmpd_avatar.pose_landmarks(av, heads, rots)
                for pts in (av.landmark_rest[None], posed):
                    for mid, a, b in (("Neck", "LShoulder", "RShoulder"), ("MidHip", "LHip", "RHip")):
                        np.testing.assert_allclose(pts[:, N.index(mid)], 0.5 * (pts[:, N.index(a)] + pts[:, N.index(b)]),
                                                   atol=1e-12)
                # The shoulders: skinned 0.7 to the clavicle, 0.3 to the chest.
                for side in "LR":
                    i = N.index(side + "Shoulder")
                    self.assertEqual(av.bone_names[av.landmark_bone[i]], "shoulder." + side)
                    by = lambda bone: sbmpd_avatar.pose_points(av, np.array([av.bone_index[bone]]),  # noqa: E731
                                                               av.landmark_rest[i:i + 1], heads, rots)[:, 0]
                    np.testing.assert_allclose(posed[:, i], 0.7 * by("shoulder." + side) + 0.3 * by("chest"), atol=1e-12)
                self.assertEqual(av.bone_names[av.landmark_bone[N.index("RHip")]], "pelvis")
        av = self.shapes["default"]
        # Inside the shoulder joint, above the hip joint, above and before the heel's back.
        self.assertLess(av.landmark_rest[N.index("LShoulder"), 0], av.head[av.bone_index["upper_arm.L"], 0] - 0.01)
        self.assertGreater(av.landmark_rest[N.index("LHip"), 2], av.head[av.bone_index["thigh.L"], 2] + 0.02)
        self.assertGreater(av.landmark_rest[N.index("LHeel"), 2], 0.05)

    def test_bad_derived_landmark(self):
        import json
        import tempfile
        cases = [("Neck", dict(mean_of=["LShoulder", "Neck"]), "mean_of needs bone-fixed landmarks, not Neck"),
                 ("Neck", dict(mean_of=["LShoulder", "Shoulder"]), "not Shoulder"),
                 ("Neck", dict(mean_of=[]), "(empty)"),
                 ("LShoulder", dict(blend={"chest": 1.0}), "blend needs known bones"),
                 ("LShoulder", dict(blend={"ribs": 0.3}), "blend needs known bones"),
                 ("LShoulder", dict(blend={"chest": 0.6, "neck": 0.5}), "summing below 1")]
        for name, change, msg in cases:
            lms = [dict(l, **change) if l["name"] == name else l for l in self.desc["landmarks"]]
            with tempfile.TemporaryDirectory() as tmp:
                with open(os.path.join(tmp, "a.json"), "w") as f:
                    json.dump(dict(self.desc, landmarks=lms), f)
                with self.assertRaisesRegex(sbmpd_avatar.AvatarError, "landmark '%s'.*%s" % (name.replace("L", "[LR]", 1) if name.startswith("L") else name, re.escape(msg))):
                    sbmpd_avatar.load_avatar(os.path.join(tmp, "a.json"))
        self.assertEqual(self.shapes["default"].shape_parameters, {})

    def test_at_least_four_shapes_besides_default(self):
        self.assertEqual(list(self.shapes)[0], "default")
        self.assertGreaterEqual(len(self.shapes), 5)
        for n in ("tall-slim", "short-heavy", "broad-shoulders", "child"):
            self.assertIn(n, self.shapes)

    def test_one_topology_feet_on_floor_stature(self):
        base = self.shapes["default"]
        for name, av in self.shapes.items():
            with self.subTest(shape=name):
                self.assertEqual(av.vertices.shape, base.vertices.shape)
                self.assertEqual(av.faces, base.faces)
                self.assertEqual(av.bone_names, base.bone_names)
                self.assertEqual(av.parent, base.parent)
                np.testing.assert_array_equal(av.landmark_bone, base.landmark_bone)
                np.testing.assert_array_equal(av.foot_vertices, base.foot_vertices)
                np.testing.assert_allclose(av.rest, base.rest, atol=1e-12)  # bone directions kept
                np.testing.assert_allclose(av.weight_values.sum(axis=1), 1.0, atol=1e-12)
                z = av.vertices[:, 2]
                self.assertAlmostEqual(z.min(), 0.0, delta=1e-5)
                want = av.shape_parameters.get("height_m", 1.75)
                self.assertAlmostEqual(z.max() - z.min(), want, delta=1e-5)
                # Rest FK, landmarks and skinning still agree (the shaped bones are consistent).
                heads = sbmpd_avatar.forward_kinematics(av, av.head[None, 0], av.rest[None].copy())
                np.testing.assert_allclose(heads[0], av.head, atol=1e-12)
                np.testing.assert_allclose(sbmpd_avatar.skin_points(av, np.arange(len(av.vertices)), heads,
                                                                    av.rest[None])[0], av.vertices, atol=1e-12)
                # Landmarks stay symmetric and on their body part: each within its (scaled)
                # occlusion tolerance of the rest mesh.
                i, j = det.BODY25_NAMES.index("LWrist"), det.BODY25_NAMES.index("RWrist")
                np.testing.assert_allclose(av.landmark_rest[j], av.landmark_rest[i] * [-1, 1, 1], atol=1e-12)
                near = np.linalg.norm(av.vertices[None] - av.landmark_rest[:, None], axis=2).min(axis=1)
                self.assertTrue(np.all(near <= av.landmark_tolerance), (near / av.landmark_tolerance).max())

    def test_parameters_act_as_documented(self):
        m = {n: sbmpd_avatar.rest_measurements(av) for n, av in self.shapes.items()}
        d = m["default"]
        per = lambda n, k: (m[n][k] / m[n]["height_m"]) / (d[k] / d["height_m"])
        self.assertGreater(per("broad-shoulders", "shoulder_width_m"), 1.2)
        self.assertGreater(per("short-heavy", "hip_width_m"), 1.2)
        self.assertGreater(per("child", "head_height_m"), 1.25)
        self.assertLess(per("child", "leg_length_m"), 0.95)
        # girth: a shape with only girth_scale g keeps the skeleton and scales the tolerances of
        # landmarks on girth bones by g, of the head not at all.
        import json
        import tempfile
        with tempfile.TemporaryDirectory() as tmp:
            with open(os.path.join(tmp, "g.json"), "w") as f:
                json.dump(dict(self.desc, shapes={"default": {}, "g": {"girth_scale": 1.2}}), f)
            g = sbmpd_avatar.load_avatar(os.path.join(tmp, "g.json"), "g")
        base = self.shapes["default"]
        ratio = g.landmark_tolerance / base.landmark_tolerance
        names = det.BODY25_NAMES
        self.assertAlmostEqual(ratio[names.index("LElbow")], 1.2)
        self.assertAlmostEqual(ratio[names.index("Nose")], 1.0)
        self.assertAlmostEqual(ratio[names.index("LHeel")], 1.0)
        # The skeleton keeps its heights (up to the floor shift that puts the lowest vertex on
        # z = 0); across, the pelvis and chest widen, so the hip joints and the clavicles' roots
        # move out by 0.2 x their offset from the body's axis (0.09 m, 0.02 m) and the limbs with them.
        dz = g.head[:, 2] - base.head[:, 2]
        np.testing.assert_allclose(dz, dz[0], atol=1e-12)
        self.assertLess(abs(dz[0]), 1e-4)
        np.testing.assert_allclose(g.head[:, 1], base.head[:, 1], atol=1e-12)
        part = lambda names: [i for i, n in enumerate(base.bone_names) if n.split(".")[0] in names]
        dx = np.abs(g.head[:, 0]) - np.abs(base.head[:, 0])
        np.testing.assert_allclose(dx[part(("thigh", "shin", "foot"))], 0.2 * 0.09, atol=1e-12)
        np.testing.assert_allclose(dx[part(("shoulder", "upper_arm", "forearm", "hand"))], 0.2 * 0.02, atol=1e-12)
        np.testing.assert_allclose(dx[part(("pelvis", "spine", "chest", "neck", "head"))], 0.0, atol=1e-12)

    def test_errors(self):
        with self.assertRaises(sbmpd_avatar.AvatarError) as cm:
            sbmpd_avatar.load_avatar(self.path, "giant")
        msg = str(cm.exception)
        self.assertIn("avatar.json", msg)
        self.assertIn("'giant'", msg)
        for n in self.shapes:
            self.assertIn(n, msg)
        for bad in ({"nose_scale": 2.0}, {"girth_scale": -1.0}, {"girth_scale": "big"}):
            with self.assertRaises(sbmpd_avatar.AvatarError, msg=str(bad)):
                sbmpd_avatar.shape_parameters(dict(self.desc, shapes={"x": bad}), "x", "a.json")


class RetargetMath(unittest.TestCase):
    def test_smallest_rotation(self):
        rng = np.random.default_rng(1)
        a = rng.normal(size=(100, 3))
        b = rng.normal(size=(100, 3))
        a /= np.linalg.norm(a, axis=1, keepdims=True)
        b /= np.linalg.norm(b, axis=1, keepdims=True)
        a[0], b[0] = [0, 0, 1], [0, 0, -1]   # antiparallel
        a[1], b[1] = [1, 0, 0], [1, 0, 0]    # identical
        R = sbmpd_retarget.smallest_rotation(a, b)
        np.testing.assert_allclose(np.einsum("nij,nj->ni", R, a), b, atol=1e-12)
        np.testing.assert_allclose(R @ np.swapaxes(R, 1, 2), np.broadcast_to(np.eye(3), R.shape), atol=1e-12)
        np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-12)

    def test_quaternions(self):
        rng = np.random.default_rng(2)
        q = rng.normal(size=(200, 4))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        q *= np.sign(q[:, :1])
        w, x, y, z = q.T
        R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                      np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                      np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], 1)
        np.testing.assert_allclose(sbmpd_retarget.quaternions_wxyz(R), q, atol=1e-12)

    def test_resampling_to_30_fps(self):
        rows = "\n".join(f"{i} 10 0 0 0 0 0 0 {9 * i}" for i in range(11))
        text = SMALL_BVH.split("MOTION")[0] + f"MOTION\nFrames: 11\nFrame Time: 0.01\n{rows}\n"
        b = sbmpd_bvh.parse_bvh(text)
        fam = {"drop_leading_frames": 1, "units_m": 1.0, "up_axis": "Z"}
        pos, rot, r = sbmpd_retarget.sample_source(b, fam)
        np.testing.assert_allclose(r, [1, 1 + 10 / 3, 1 + 20 / 3], atol=1e-12)  # row 11 would be past the end
        np.testing.assert_allclose(pos[:, 0, 0], r, atol=1e-12)  # root x = row index
        # The arm's Y rotation is 9 deg per row: interpolated rotations turn at the same rate.
        ang = np.degrees(np.arctan2(rot[:, 1, 0, 2], rot[:, 1, 0, 0]))
        np.testing.assert_allclose(ang, 9 * r, atol=0.01)  # nlerp: not exactly constant speed
        text120 = text.replace("Frame Time: 0.01", "Frame Time: 0.0083333")
        _, _, r120 = sbmpd_retarget.sample_source(sbmpd_bvh.parse_bvh(text120), fam)
        np.testing.assert_array_equal(r120, [1, 5, 9])

    def test_families_are_complete(self):
        av = sbmpd_avatar.load_avatar(os.path.join(RIGS, "avatar.json"))
        fams = sbmpd_retarget.load_families(RIGS)
        self.assertEqual(sorted(f["name"] for f in fams), ["cmu_daz", "cmu_hahne_3dsmax"])
        for f in fams:
            self.assertEqual(sorted(f["bones"]), sorted(av.bone_names))
        unknown = sbmpd_bvh.parse_bvh(SMALL_BVH, "small.bvh")
        with self.assertRaises(sbmpd_retarget.RetargetError) as cm:
            sbmpd_retarget.detect_family(unknown, fams)
        self.assertIn("unknown skeleton family", str(cm.exception))


SHARED_MOCAP = os.path.join(SOURCE, "..", "shared", "mocap")


def head_pitch_deg(lm):
    """The avatar head's pitch per frame of landmarks (F,25,3): the elevation of nose - mid-ear
    (degrees, + = up)."""
    n, le, re_ = (det.BODY25_NAMES.index(j) for j in ("Nose", "LEar", "REar"))
    v = lm[:, n] - 0.5 * (lm[:, le] + lm[:, re_])
    return np.degrees(np.arctan2(v[:, 2], np.linalg.norm(v[:, :2], axis=1)))


def family_bvhs(fams):
    """One BVH per skeleton family: family A from harness/make_motions' hierarchy, the others from
    ../shared/mocap when it is there. Returns {family name: (Bvh, family)}."""
    sys.path.insert(0, os.path.join(SOURCE, "harness"))
    from sbmpd_harness import motions
    text = "\n".join(motions.hierarchy_text()) + "\nMOTION\nFrames: 1\nFrame Time: 0.0083333\n"
    nch = sum(int(line.split()[1]) for line in text.splitlines() if line.strip().startswith("CHANNELS"))
    found = {}
    b = sbmpd_bvh.parse_bvh(text + " ".join(["0"] * nch) + "\n", "make_motions")
    found[sbmpd_retarget.detect_family(b, fams)["name"]] = b
    if os.path.isdir(SHARED_MOCAP):
        for f in sorted(os.listdir(SHARED_MOCAP)):
            if f.endswith(".bvh"):
                b = sbmpd_bvh.read_bvh(os.path.join(SHARED_MOCAP, f))
                found.setdefault(sbmpd_retarget.detect_family(b, fams)["name"], b)
    return found


class HeadRetarget(unittest.TestCase):
    """Issue 22: the avatar's head is level in every family's rest pose and follows the source's
    head pitch over real clips (the DAZ family's head -> eyes segment used to bow it 45-80 deg)."""

    @classmethod
    def setUpClass(cls):
        cls.av = sbmpd_avatar.load_avatar(os.path.join(RIGS, "avatar.json"))
        cls.fams = sbmpd_retarget.load_families(RIGS)
        cls.by_name = {f["name"]: f for f in cls.fams}

    def test_rest_pose_head_is_level(self):
        found = family_bvhs(self.fams)
        if len(found) < len(self.fams):
            print(f"note: only {sorted(found)} of {len(self.fams)} families have a BVH here (../shared/mocap missing)")
        self.assertIn("cmu_hahne_3dsmax", found)
        for name, b in found.items():
            fam = self.by_name[name]
            rows = int(fam.get("drop_leading_frames", 0)) + 2
            rest = sbmpd_bvh.Bvh(b.path, b.joints, np.zeros((rows, b.motion.shape[1])), 1 / 120)
            rt = sbmpd_retarget.retarget(rest, fam, self.av)
            pitch = head_pitch_deg(sbmpd_avatar.pose_landmarks(self.av, rt["heads"], rt["rots"]))
            self.assertLess(np.abs(pitch).max(), 10.0, f"{name}: rest-pose head pitch {pitch.max():.1f} deg")

    def test_head_pitch_follows_the_source(self):
        """The source's head pitch: the elevation of the figure's rest facing ("rest_facing", in the
        BVH's axes) turned by the head joint's world rotation. The avatar's: its nose - mid-ear
        elevation minus that at rest (the avatar's face points 9.5 deg down at rest)."""
        if not os.path.isdir(SHARED_MOCAP):
            self.skipTest("../shared/mocap missing")
        rest_pitch = head_pitch_deg(self.av.landmark_rest[None])[0]
        for f in sorted(os.listdir(SHARED_MOCAP)):
            if not f.endswith(".bvh"):
                continue
            b = sbmpd_bvh.read_bvh(os.path.join(SHARED_MOCAP, f))
            fam = sbmpd_retarget.detect_family(b, self.fams)
            rt = sbmpd_retarget.retarget(b, fam, self.av)
            _, rot, _ = sbmpd_retarget.sample_source(b, fam)
            C = sbmpd_bvh.y_up_to_z_up(fam["up_axis"])
            fwd = rot[: len(rt["rots"]), b.index[fam["bones"]["head"]["twist"]]] @ (C @ np.array(fam["rest_facing"], float))
            src = np.degrees(np.arctan2(fwd[:, 2], np.linalg.norm(fwd[:, :2], axis=1)))
            avp = head_pitch_deg(sbmpd_avatar.pose_landmarks(self.av, rt["heads"], rt["rots"])) - rest_pitch
            err = np.abs(avp - src)
            print(f"      {f} ({fam['name']}): head pitch error median {np.median(err):.1f} deg, p99 {np.percentile(err, 99):.1f} deg")
            self.assertLess(np.percentile(err, 99), 15.0, f"{f} ({fam['name']}): avatar head pitch - source's: "
                            f"p99 {np.percentile(err, 99):.1f} deg, median {np.median(err):.1f} deg")


if __name__ == "__main__":
    unittest.main(verbosity=1)
