"""The avatar: built from rigs/avatar.json, in one of its named body shapes.

`load_avatar` (plain numpy, no Blender) returns the armature (bone rest frames), the mesh
(vertices, faces, <= 4 skin weights per vertex) and the BODY_25 landmarks as bone-fixed points
(or blended over several bones, "blend", or the mean of other landmarks, "mean_of":
`pose_landmarks`; docs/avatars.md "Landmarks").
`build_blender_avatar` turns that data into a Blender armature and a skinned mesh object.

Shapes (the description's "shapes", parameters defined in its "shape_parameters"; docs/avatars.md):
a shape rewrites the base description before the mesh is built, so every shape has the same
bones, vertex count, vertex order and faces. Each parameter multiplies the bone-local scale
s_b = (sx, sy, sz) of the bones it names (y along the bone, x and z across it); bone b's attached
points p (its tail and children's heads, its segments' ends and centres, its landmarks) move to
head'_b + M_b @ (p - head_b) with M_b = B_b diag(s_b) B_b^T, where head'_b is where the parent's
map puts head_b (the root keeps its place), so bone directions and rest frames are unchanged.
Segment radii scale by |M e| along their cross-section axes e (averaged with the blend bone's at a
blended end, so neighbouring segments still meet), landmark occlusion tolerances by the bone's
mean cross scale (sx + sz) / 2. Then the body is moved so its lowest vertex is on z = 0 and, with
`height_m`, scaled uniformly about the origin to that stature. The "default" shape has no
parameters and is the base description itself.

Rest frames: a bone's rest matrix B (3x3, armature space = world at rest) has its Y axis along
head -> tail and its Z axis as close as possible to the description's z_axis, as Blender's
EditBone.align_roll produces. Posed armature-space rotation of bone b is O_b; a point p fixed to
bone b maps to head_b(pose) + O_b @ B_b^T @ (p_rest - head_b(rest)).
"""

import json

import numpy as np

from sbmpd_skeleton import BODY25_NAMES

MAX_WEIGHTS = 4


def _mirror_name(name):
    if name is None:
        return None
    if name.endswith(".L"):
        return name[:-2] + ".R"
    if len(name) > 1 and name[0] == "L" and name[1].isupper():
        return "R" + name[1:]
    return name


def _is_left(name):
    return name.endswith(".L") or (len(name) > 1 and name[0] == "L" and name[1].isupper())


def _mirror_vec(v):
    return [-v[0], v[1], v[2]]


def _expand_mirror(entries, vec_keys, name_keys):
    out = []
    for e in entries:
        out.append(e)
        if _is_left(e["name"]):
            m = dict(e)
            for k in vec_keys:
                if k in m:
                    m[k] = _mirror_vec(m[k])
            for k in name_keys:
                if k in m:
                    v = m[k]
                    m[k] = {_mirror_name(b): w for b, w in v.items()} if isinstance(v, dict) else _mirror_name(v)
            out.append(m)
    return out


def bone_rest_matrix(head, tail, z_axis):
    """3x3 rest frame: Y along the bone, Z towards z_axis (orthogonalised), X = Y x Z."""
    y = np.asarray(tail, float) - np.asarray(head, float)
    y /= np.linalg.norm(y)
    z = np.asarray(z_axis, float)
    z = z - np.dot(z, y) * y
    z /= np.linalg.norm(z)
    x = np.cross(y, z)
    return np.stack([x, y, z], axis=1)


class Avatar:
    pass


def _capsule_axes(seg):
    """A capsule's start a, end b, length L, unit axis u and cross-section axes e1 (the side axis
    made perpendicular to u; radius component 0) and e2 = u x e1 (component 1)."""
    a = np.asarray(seg["start"], float)
    b = np.asarray(seg["end"], float)
    L = np.linalg.norm(b - a)
    u = (b - a) / L
    side = np.asarray(seg.get("side_axis", [0, 0, 1] if abs(u[2]) < 0.9 else [1, 0, 0]), float)
    e1 = side - np.dot(side, u) * u
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    return a, b, L, u, e1, e2


def _capsule(seg):
    a, b, L, u, e1, e2 = _capsule_axes(seg)
    ra = np.asarray(seg["radius_start"], float)
    rb = np.asarray(seg["radius_end"], float)
    ca = seg.get("cap_start", float(ra.mean()))
    cb = seg.get("cap_end", float(rb.mean()))
    S, NR, NC = seg["sectors"], seg["rings"], seg["cap_rings"]
    ang = 2 * np.pi * np.arange(S) / S
    cs, sn = np.cos(ang), np.sin(ang)
    rings = []  # (axial offset from a, radius pair)
    if ca > 0:
        for k in range(1, NC):
            th = 0.5 * np.pi * k / NC
            rings.append((-ca * np.cos(th), ra * np.sin(th)))
    for j in range(NR + 1):
        t = j / NR
        rings.append((t * L, (1 - t) * ra + t * rb))
    if cb > 0:
        for k in range(NC - 1, 0, -1):
            th = 0.5 * np.pi * k / NC
            rings.append((L + cb * np.cos(th), rb * np.sin(th)))
    verts = []
    for s, r in rings:
        ring = a + s * u + np.outer(cs * r[0], e1) + np.outer(sn * r[1], e2)
        verts.append(ring)
    verts = np.concatenate(verts)
    faces = []
    n_r = len(rings)
    for i in range(n_r - 1):
        for k in range(S):
            k2 = (k + 1) % S
            faces.append([i * S + k, i * S + k2, (i + 1) * S + k2, (i + 1) * S + k])
    # Close the ends: a pole vertex (caps) or a centre vertex (flat ends).
    start_pole = a - ca * u
    end_pole = b + cb * u
    ns = len(verts)
    verts = np.vstack([verts, start_pole, end_pole])
    for k in range(S):
        k2 = (k + 1) % S
        faces.append([ns, k2, k])
        last = (n_r - 1) * S
        faces.append([ns + 1, last + k, last + k2])
    t_axial = ((verts - a) @ u) / L
    return verts, faces, t_axial


def _ellipsoid(seg):
    c = np.asarray(seg["centre"], float)
    rx, ry, rz = seg["radii"]
    S, NR = seg["sectors"], seg["rings"]
    verts = [c + [0, 0, -rz]]
    for i in range(1, NR):
        phi = np.pi * i / NR - np.pi / 2
        for k in range(S):
            th = 2 * np.pi * k / S
            verts.append(c + [rx * np.cos(phi) * np.cos(th), ry * np.cos(phi) * np.sin(th), rz * np.sin(phi)])
    verts.append(c + [0, 0, rz])
    verts = np.array(verts)
    faces = []
    for k in range(S):
        faces.append([0, 1 + (k + 1) % S, 1 + k])
    for i in range(NR - 2):
        for k in range(S):
            k2 = (k + 1) % S
            r0, r1 = 1 + i * S, 1 + (i + 1) * S
            faces.append([r0 + k, r0 + k2, r1 + k2, r1 + k])
    top = len(verts) - 1
    last = 1 + (NR - 2) * S
    for k in range(S):
        faces.append([top, last + k, last + (k + 1) % S])
    return verts, faces, None


class AvatarError(ValueError):
    """A bad avatar description or an unknown shape; the message names the file."""


def read_description(path):
    """The avatar description (rigs/avatar.json) as a dict."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise AvatarError(f"{path}: cannot read avatar description: {e}")


def shape_names(desc):
    """The names of the description's shapes, in file order ("default" first)."""
    return list(desc.get("shapes", {"default": {}}))


def shape_parameters(desc, shape, path):
    """The parameters of shape `shape` (a dict, empty for the base description); AvatarError
    listing the known shapes when there is no such shape, or naming a bad parameter."""
    shapes = desc.get("shapes", {"default": {}})
    if shape not in shapes:
        raise AvatarError(f"{path}: unknown avatar shape '{shape}' (known: {', '.join(shapes)})")
    params = {k: v for k, v in shapes[shape].items() if k != "doc"}
    known = [k for k in desc.get("shape_parameters", {}) if k != "doc"]
    for k, v in params.items():
        if k != "height_m" and k not in known:
            raise AvatarError(f"{path}: shape '{shape}': unknown parameter '{k}' "
                              f"(known: height_m, {', '.join(known)})")
        if not isinstance(v, (int, float)) or isinstance(v, bool) or not 0 < v < 10:
            raise AvatarError(f"{path}: shape '{shape}': parameter '{k}' must be a number in (0, 10), got {v!r}")
    return params


def _bone_scales(desc, params, path):
    """Per base bone, the bone-local scale s_b = (sx, sy, sz): the product of the shape
    parameters whose "bones" name it, on their "axes"."""
    scales = {b["name"]: np.ones(3) for b in desc["bones"]}
    for k, v in params.items():
        if k == "height_m":
            continue
        spec = desc["shape_parameters"][k]
        for bone in spec["bones"]:
            if bone not in scales:
                raise AvatarError(f"{path}: shape parameter '{k}' names unknown bone '{bone}'")
            for axis in spec["axes"]:
                scales[bone]["xyz".index(axis)] *= v
    return scales


def _transform_description(desc, new_head, M):
    """The description with bone b's attached points p moved to new_head[b] + M[b] @ (p - head_b),
    segment radii and caps scaled by |M e| along their cross-section axes (averaged with the blend
    bone's at a blended end) and landmark tolerances by the bone's mean cross scale (module
    docstring). new_head and M are keyed by base bone name."""
    bones = {b["name"]: b for b in desc["bones"]}
    head = {n: np.asarray(b["head"], float) for n, b in bones.items()}

    def move(bone, p):
        return (new_head[bone] + M[bone] @ (np.asarray(p, float) - head[bone])).tolist()

    def stretch(bones_at_end, e):
        return float(np.mean([np.linalg.norm(M[b] @ e) for b in bones_at_end]))

    out = dict(desc)
    out["bones"] = [dict(b, head=new_head[b["name"]].tolist(), tail=move(b["name"], b["tail"])) for b in desc["bones"]]
    segs = []
    for seg in desc["segments"]:
        n = dict(seg)
        own = seg["bone"]
        if seg["shape"] == "capsule":
            _, _, _, _, e1, e2 = _capsule_axes(seg)
            for end in ("start", "end"):
                at = [own] + ([seg["blend_" + end]] if seg.get("blend_" + end) else [])
                f = np.array([stretch(at, e1), stretch(at, e2)])
                n[end] = move(own, seg[end])
                n["radius_" + end] = (np.asarray(seg["radius_" + end], float) * f).tolist()
                if "cap_" + end in seg:
                    n["cap_" + end] = float(seg["cap_" + end] * f.mean())
        elif seg["shape"] == "ellipsoid":
            n["centre"] = move(own, seg["centre"])
            n["radii"] = [float(r * stretch([own], e)) for r, e in zip(seg["radii"], np.eye(3))]
        segs.append(n)
    out["segments"] = segs
    lms = []
    for lm in desc["landmarks"]:
        b = bones[lm["bone"]]
        B = bone_rest_matrix(b["head"], b["tail"], b["z_axis"])
        cross = 0.5 * (np.linalg.norm(M[lm["bone"]] @ B[:, 0]) + np.linalg.norm(M[lm["bone"]] @ B[:, 2]))
        n = dict(lm, occlusion_tolerance_m=float(lm["occlusion_tolerance_m"] * cross))
        if "rest" in lm:  # a derived landmark ("mean_of") is rebuilt from its moved components
            n["rest"] = move(lm["bone"], lm["rest"])
        lms.append(n)
    out["landmarks"] = lms
    return out


def _shaped_description(desc, params, path):
    """The base description rewritten for a shape's parameters (module docstring): bone-local
    scales, lowest vertex onto z = 0, then the uniform scale to height_m."""
    scales = _bone_scales(desc, params, path)
    head = {b["name"]: np.asarray(b["head"], float) for b in desc["bones"]}
    M, new_head = {}, {}
    for b in desc["bones"]:
        n, p = b["name"], b["parent"]
        B = bone_rest_matrix(b["head"], b["tail"], b["z_axis"])
        M[n] = B @ np.diag(scales[n]) @ B.T
        if p is not None and p not in new_head:
            raise AvatarError(f"{path}: bone '{n}' must come after its parent")
        new_head[n] = head[n] if p is None else new_head[p] + M[p] @ (head[n] - head[p])
    warped = _transform_description(desc, new_head, M)
    verts = _build(warped, path).vertices
    low, top = verts[:, 2].min(), verts[:, 2].max()
    s = params["height_m"] / (top - low) if "height_m" in params else 1.0
    eye = {n: s * np.eye(3) for n in M}
    moved = {b["name"]: s * (np.asarray(b["head"], float) - [0.0, 0.0, low]) for b in warped["bones"]}
    return _transform_description(warped, moved, eye)


def load_avatar(path, shape="default"):
    """Builds the avatar data from its description file in body shape `shape` (see module
    docstring); av.shape_name and av.shape_parameters record the shape."""
    desc = read_description(path)
    params = shape_parameters(desc, shape, path)
    av = _build(_shaped_description(desc, params, path) if params else desc, path)
    av.shape_name = shape
    av.shape_parameters = params
    return av


def _build(desc, path):
    """The avatar data (bones, skinned mesh, landmarks) of one description dict."""
    av = Avatar()
    av.path = str(path)
    av.description = desc
    bones = _expand_mirror(desc["bones"], ["head", "tail"], ["name", "parent"])
    av.bone_names = [b["name"] for b in bones]
    av.bone_index = {n: i for i, n in enumerate(av.bone_names)}
    av.parent = [av.bone_index[b["parent"]] if b["parent"] else -1 for b in bones]
    for i, p in enumerate(av.parent):
        if p >= i:
            raise AvatarError(f"{path}: bone '{av.bone_names[i]}' must come after its parent")
    av.head = np.array([b["head"] for b in bones], float)
    av.tail = np.array([b["tail"] for b in bones], float)
    av.z_axis = np.array([b["z_axis"] for b in bones], float)
    av.rest = np.array([bone_rest_matrix(b["head"], b["tail"], b["z_axis"]) for b in bones])
    av.length = np.linalg.norm(av.tail - av.head, axis=1)

    segs = _expand_mirror(desc["segments"], ["start", "end", "centre", "side_axis"],
                          ["name", "bone", "blend_start", "blend_end"])
    all_v, all_f, all_w = [], [], []
    base = 0
    av.segment_ranges = {}
    for seg in segs:
        if seg["shape"] == "capsule":
            v, fcs, t = _capsule(seg)
        elif seg["shape"] == "ellipsoid":
            v, fcs, t = _ellipsoid(seg)
        else:
            raise AvatarError(f"{path}: segment '{seg['name']}': unknown shape '{seg['shape']}'")
        w = np.zeros((len(v), len(av.bone_names)))
        own = av.bone_index[seg["bone"]]
        w[:, own] = 1.0
        if t is not None:
            bf = seg.get("blend_fraction", 0.2)
            if seg.get("blend_start"):
                ws = 0.5 * np.clip(1.0 - t / bf, 0.0, 1.0)
                w[:, av.bone_index[seg["blend_start"]]] += ws
                w[:, own] -= ws
            if seg.get("blend_end"):
                we = 0.5 * np.clip(1.0 - (1.0 - t) / bf, 0.0, 1.0)
                w[:, av.bone_index[seg["blend_end"]]] += we
                w[:, own] -= we
        av.segment_ranges[seg["name"]] = (base, base + len(v))
        all_v.append(v)
        all_f.extend([[i + base for i in fc] for fc in fcs])
        all_w.append(w)
        base += len(v)
    av.vertices = np.concatenate(all_v)
    av.faces = all_f
    W = np.concatenate(all_w)
    # Keep the MAX_WEIGHTS largest weights, renormalised (Blender and glTF then agree).
    order = np.argsort(-W, axis=1)[:, :MAX_WEIGHTS]
    vals = np.take_along_axis(W, order, axis=1)
    vals[vals < 1e-6] = 0.0
    vals /= vals.sum(axis=1, keepdims=True)
    av.weight_bones, av.weight_values = order, vals

    lms = _expand_mirror(desc["landmarks"], ["rest"], ["name", "bone", "blend"])
    by_name = {l["name"]: l for l in lms}
    missing = [n for n in BODY25_NAMES if n not in by_name]
    if missing:
        raise AvatarError(f"{path}: landmarks missing: {', '.join(missing)}")
    av.landmark_bone = np.array([av.bone_index[by_name[n]["bone"]] for n in BODY25_NAMES])
    # Derived landmarks ("mean_of": the mean of other, bone-fixed landmarks, as OpenPose's Neck and
    # MidHip are the midpoints of the shoulders and hips): (index, component indices) pairs.
    av.landmark_derived = []
    for i, n in enumerate(BODY25_NAMES):
        parts = by_name[n].get("mean_of")
        if parts is None:
            if "rest" not in by_name[n]:
                raise AvatarError(f"{path}: landmark '{n}' has neither 'rest' nor 'mean_of'")
            continue
        bad = [q for q in parts if q not in by_name or "mean_of" in by_name[q]] if parts else ["(empty)"]
        if bad:
            raise AvatarError(f"{path}: landmark '{n}': mean_of needs bone-fixed landmarks, not {', '.join(bad)}")
        av.landmark_derived.append((i, [BODY25_NAMES.index(q) for q in parts]))
    # Blended landmarks ("blend": {bone: weight}): skinned like a vertex, the rest point carried by
    # its own bone with weight 1 - sum(weights) and by each named bone with its weight.
    av.landmark_blend = []
    for i, n in enumerate(BODY25_NAMES):
        blend = by_name[n].get("blend")
        if blend is None:
            continue
        bad = [b for b in blend if b not in av.bone_index]
        ws = list(blend.values())
        if bad or "mean_of" in by_name[n] or not all(isinstance(w, (int, float)) and 0 < w < 1 for w in ws) \
                or sum(ws) >= 1:
            raise AvatarError(f"{path}: landmark '{n}': blend needs known bones with weights in (0, 1) summing "
                              f"below 1, and a rest point (got {blend})")
        av.landmark_blend.append((i, [(av.bone_index[b], float(w)) for b, w in blend.items()]))
    rest = np.array([by_name[n].get("rest", [0.0, 0.0, 0.0]) for n in BODY25_NAMES], float)
    av.landmark_rest = derive_landmarks(av, rest)
    av.landmark_tolerance = np.array([by_name[n]["occlusion_tolerance_m"] for n in BODY25_NAMES])
    # Vertices skinned to a foot bone at all (for placing the feet on the floor).
    foot = [av.bone_index[fb] for fb in desc["foot_bones"]]
    av.foot_vertices = np.where((np.isin(av.weight_bones, foot) & (av.weight_values > 0)).any(axis=1))[0]
    return av


def rest_measurements(av):
    """The rest (T-pose) body in metres: stature (lowest to highest vertex), shoulder and hip
    width (distance between the left and right shoulder / hip joints: the heads of upper_arm.L/R
    and thigh.L/R), leg length (hip joint to ankle joint, the head of foot.L) and head height (the
    head segment's vertical extent). Joints, not landmarks: the shoulder and hip landmarks sit
    where a detector puts them, off the joints (docs/avatars.md "Landmarks")."""
    j = {n: av.head[av.bone_index[n]] for n in ("upper_arm.L", "upper_arm.R", "thigh.L", "thigh.R", "foot.L")}
    z = av.vertices[:, 2]
    head = av.vertices[slice(*av.segment_ranges["head"]), 2]
    return {"height_m": round(float(z.max() - z.min()), 6),
            "shoulder_width_m": round(float(np.linalg.norm(j["upper_arm.L"] - j["upper_arm.R"])), 6),
            "hip_width_m": round(float(np.linalg.norm(j["thigh.L"] - j["thigh.R"])), 6),
            "leg_length_m": round(float(np.linalg.norm(j["thigh.L"] - j["foot.L"])), 6),
            "head_height_m": round(float(head.max() - head.min()), 6)}


def skin_points(av, vertex_index, heads, rots):
    """Linear blend skinning (what Blender's armature modifier computes, no envelopes, no volume
    preservation) of the avatar's rest vertices `vertex_index`, for posed bone heads (F,B,3) and
    rotations (F,B,3,3). Returns (F,n,3)."""
    v = av.vertices[vertex_index]
    out = np.zeros((heads.shape[0], len(vertex_index), 3))
    for k in range(MAX_WEIGHTS):
        b = av.weight_bones[vertex_index, k]
        w = av.weight_values[vertex_index, k]
        local = np.einsum("nji,nj->ni", av.rest[b], v - av.head[b])
        out += w[None, :, None] * (heads[:, b] + np.einsum("fnij,nj->fni", rots[:, b], local))
    return out


def derive_landmarks(av, points):
    """`points` (..., 25, 3) with the derived landmarks (av.landmark_derived) set to the mean of
    their components; the others unchanged (a new array)."""
    out = np.array(points, float)
    for i, parts in av.landmark_derived:
        out[..., i, :] = out[..., parts, :].mean(axis=-2)
    return out


def pose_landmarks(av, heads, rots):
    """World positions (F,25,3) of the BODY_25 landmarks given posed bone heads (F,B,3) and
    armature-space rotations (F,B,3,3): bone-fixed (pose_points), blended over several bones
    ("blend") and derived ("mean_of")."""
    pts = pose_points(av, av.landmark_bone, av.landmark_rest, heads, rots)
    for i, others in av.landmark_blend:
        p = (1.0 - sum(w for _, w in others)) * pts[:, i]
        for b, w in others:
            p = p + w * pose_points(av, np.array([b]), av.landmark_rest[i:i + 1], heads, rots)[:, 0]
        pts[:, i] = p
    return derive_landmarks(av, pts)


def pose_points(av, bone_of_point, rest_points, heads, rots):
    """World positions (F,P,3) of bone-fixed points given posed bone heads (F,B,3) and
    armature-space rotations (F,B,3,3)."""
    local = np.einsum("pji,pj->pi", av.rest[bone_of_point], rest_points - av.head[bone_of_point])
    return heads[:, bone_of_point] + np.einsum("fpij,pj->fpi", rots[:, bone_of_point], local)


def forward_kinematics(av, root_head, rots):
    """Posed bone heads (F,B,3) from the root bone's head (F,3) and every bone's armature-space
    rotation O_b (F,B,3,3): head_c = head_p + O_p @ B_p^T @ (head_c_rest - head_p_rest)."""
    F, B = rots.shape[:2]
    heads = np.zeros((F, B, 3))
    for b in range(B):
        p = av.parent[b]
        if p < 0:
            heads[:, b] = root_head
        else:
            local = av.rest[p].T @ (av.head[b] - av.head[p])
            heads[:, b] = heads[:, p] + rots[:, p] @ local
    return heads


def build_blender_avatar(av, name="avatar"):
    """Creates the armature object and the skinned mesh object (parented, armature modifier,
    linear blend skinning, no envelopes). Returns (armature_object, mesh_object)."""
    import bpy

    arm_data = bpy.data.armatures.new(name + "_rig")
    arm_obj = bpy.data.objects.new(name + "_rig", arm_data)
    bpy.context.scene.collection.objects.link(arm_obj)
    bpy.context.view_layer.objects.active = arm_obj
    bpy.ops.object.mode_set(mode="EDIT")
    ebs = []
    for i, n in enumerate(av.bone_names):
        eb = arm_data.edit_bones.new(n)
        eb.head = av.head[i].tolist()
        eb.tail = av.tail[i].tolist()
        eb.align_roll(av.z_axis[i].tolist())
        if av.parent[i] >= 0:
            eb.parent = ebs[av.parent[i]]
            eb.use_connect = False
        eb.use_deform = True
        ebs.append(eb)
    bpy.ops.object.mode_set(mode="OBJECT")
    for i, n in enumerate(av.bone_names):
        ml = np.array(arm_data.bones[n].matrix_local)[:3, :3]
        if np.abs(ml - av.rest[i]).max() > 1e-5:
            raise RuntimeError(f"bone {n}: Blender rest frame differs from the avatar's")
        arm_data.bones[n].use_inherit_rotation = True
    for pb in arm_obj.pose.bones:
        pb.rotation_mode = "QUATERNION"

    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(av.vertices.tolist(), [], av.faces)
    mesh.polygons.foreach_set("use_smooth", [True] * len(mesh.polygons))
    mesh.update()
    # The Blender vertex index travels into the .glb as attribute _VERTEX_ID (float), because
    # the glTF exporter splits and reorders vertices.
    vid = mesh.attributes.new("vertex_id", "INT", "POINT")
    vid.data.foreach_set("value", list(range(len(av.vertices))))
    mesh_obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(mesh_obj)
    groups = [mesh_obj.vertex_groups.new(name=n) for n in av.bone_names]
    for v in range(len(av.vertices)):
        for k in range(MAX_WEIGHTS):
            w = float(av.weight_values[v, k])
            if w > 0:
                groups[av.weight_bones[v, k]].add([v], w, "REPLACE")
    mesh_obj.parent = arm_obj
    mod = mesh_obj.modifiers.new("armature", "ARMATURE")
    mod.object = arm_obj
    mod.use_vertex_groups = True
    mod.use_bone_envelopes = False
    mod.use_deform_preserve_volume = False
    return arm_obj, mesh_obj
