"""BODY_25 joint names of the Blender scripts, the harness and its tests (plain Python, no bpy).

The names are read from the data file the C++ library compiles in,
core/keypoints/models/keypoint_models.json (model "body25": sbmpd's internal BODY_25 order), so
no Python file holds a list of its own.
"""

import json
import os

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
KEYPOINT_MODELS_FILE = os.path.join(REPO, "core", "keypoints", "models", "keypoint_models.json")


def body25_names(path=KEYPOINT_MODELS_FILE):
    """The 25 BODY_25 joint names in sbmpd's order: the keypoints of the model "body25" in
    keypoint_models.json."""
    with open(path) as f:
        names = json.load(f)["models"]["body25"]["keypoints"]
    if len(names) != 25 or len(set(names)) != 25:
        raise ValueError("%s: model body25 must list 25 distinct keypoints" % path)
    return list(names)


BODY25_NAMES = body25_names()
