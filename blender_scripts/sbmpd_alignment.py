"""The core's weighted yaw alignment (core/similarity/alignment.{h,cc} AlignYaw, method.md
section 4, docs/joint-weights.md) in numpy, with the study config's joint weights, for the Blender
scripts that cannot import the `sbmpd` module (preview_playlist.py). tests/matching/test_preview.py
(twin) pins it to the module: the weighted distance after this alignment equals
`sbmpd.similarity`'s S (window 0) to 1e-9 relative.

The rule, as the C++: the joints J present in both poses (x finite); the relative weights
r_j = w_j / max_k w_k of the study's joint-weight set; the r-weighted centroids c_a, c_b of J in x
and y; theta = atan2(sum r_j (y_j x'_j - x_j y'_j), sum r_j (x_j x'_j + y_j y'_j)) over the
centred coordinates; T(p') = Rz(theta) (p' - c_b) + c_a (z untouched). Invalid (no alignment,
S = NaN) when |J| < similarity.min_common_joints or the weights of J sum to 0.
"""

import json
import math
import os
import tomllib

import numpy as np

from sbmpd_skeleton import BODY25_NAMES

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STUDY_CONFIG_FILE = os.path.join(REPO, "sbmpd.toml")
JOINT_WEIGHTS_FILE = os.path.join(REPO, "rigs", "joint_weights.json")


class AlignmentError(ValueError):
    """A config or joint-weights file that cannot be used; the message names the file."""


def similarity_settings(config=None):
    """(joint_weights spec, min_common_joints) of the study config: sbmpd.toml's [similarity],
    with those keys of the file `config` (a --config FILE, if any) laid over them."""
    settings = {}
    for path in [STUDY_CONFIG_FILE] + ([config] if config else []):
        try:
            with open(path, "rb") as f:
                similarity = tomllib.load(f).get("similarity", {})
        except (OSError, tomllib.TOMLDecodeError) as e:
            raise AlignmentError("%s: not a readable study config (%s)" % (path, e)) from None
        settings.update({k: v for k, v in similarity.items() if k in ("joint_weights", "min_common_joints")})
    return str(settings["joint_weights"]), int(settings["min_common_joints"])


def _weight_sets(path):
    try:
        with open(path) as f:
            sets = json.load(f)["sets"]
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise AlignmentError("%s: not a joint-weights file (%s)" % (path, e)) from None
    return sets


def _relative(path, name, weights):
    """r_j = w_j / max w of a set's [[joint, w], ...] list, checked as the C++ checks it."""
    if not isinstance(weights, list) or len(weights) != len(BODY25_NAMES):
        raise AlignmentError("%s: set '%s': needs 25 weights (one per BODY_25 joint)" % (path, name))
    w = []
    for j, pair in enumerate(weights):
        if not (isinstance(pair, list) and len(pair) == 2 and pair[0] == BODY25_NAMES[j]
                and isinstance(pair[1], (int, float)) and not isinstance(pair[1], bool)
                and math.isfinite(pair[1]) and pair[1] >= 0):
            raise AlignmentError("%s: set '%s': weight %d must be [\"%s\", a finite number >= 0]"
                                 % (path, name, j + 1, BODY25_NAMES[j]))
        w.append(float(pair[1]))
    w = np.array(w)
    if not w.sum() > 0:
        raise AlignmentError("%s: set '%s': the weights must have a positive sum" % (path, name))
    return w / w.max()


def relative_joint_weights(spec):
    """The relative weights (25,) of a joint-weights spec as the core resolves it
    (ResolveJointWeights): a set of rigs/joint_weights.json, a file with one set, or FILE#SET."""
    builtin = _weight_sets(JOINT_WEIGHTS_FILE)
    if spec in builtin:
        return _relative(JOINT_WEIGHTS_FILE, spec, builtin[spec].get("weights"))
    path, name = spec, None
    if not os.path.isfile(path) and "#" in spec and os.path.isfile(spec[:spec.rfind("#")]):
        path, name = spec[:spec.rfind("#")], spec[spec.rfind("#") + 1:]
    if not os.path.isfile(path):
        raise AlignmentError("%s: joint weights: neither a built-in set (%s) nor a file (FILE or FILE#SET)"
                             % (spec, ", ".join(builtin)))
    sets = _weight_sets(path)
    if name is None:
        if len(sets) != 1:
            raise AlignmentError("%s: holds several joint-weight sets (%s): choose one as FILE#SET" % (path, ", ".join(sets)))
        name = next(iter(sets))
    if name not in sets:
        raise AlignmentError("%s: no joint-weight set '%s' (known: %s)" % (path, name, ", ".join(sets)))
    return _relative(path, name, sets[name].get("weights"))


def align_yaw(a, b, weights, min_common):
    """The core's AlignYaw of pose b (25, 3) onto pose a: (theta, c_a, c_b), or None when invalid."""
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    r = np.asarray(weights, float)
    common = np.isfinite(a[:, 0]) & np.isfinite(b[:, 0])
    n = int(common.sum())
    wsum = float(r[common].sum())
    if n < min_common or n == 0 or not wsum > 0:
        return None
    a, b, r = a[common, :2], b[common, :2], r[common]
    ca = (r[:, None] * a).sum(axis=0) / wsum
    cb = (r[:, None] * b).sum(axis=0) / wsum
    x, y = (a - ca).T
    xp, yp = (b - cb).T
    theta = math.atan2(float(np.sum(r * (y * xp - x * yp))), float(np.sum(r * (x * xp + y * yp))))
    return theta, ca, cb


def alignment_matrix(alignment):
    """The 4x4 a_from_b of align_yaw's result (identity for None, an invalid alignment)."""
    m = np.eye(4)
    if alignment is None:
        return m
    theta, ca, cb = alignment
    c, s = math.cos(theta), math.sin(theta)
    m[:2, :2] = [[c, -s], [s, c]]
    m[:2, 3] = ca - m[:2, :2] @ cb
    return m
