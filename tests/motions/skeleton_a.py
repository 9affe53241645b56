"""The skeleton-A layout (Bruce Hahne's 3dsMax-friendly CMU conversion), as described in
../shared/mocap/README.md: joint names in file order, each joint's parent, CHANNELS orders."""

EXPECTED_JOINTS = [
    "Hips", "LHipJoint", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe", "RHipJoint", "RightHip",
    "RightKnee", "RightAnkle", "RightToe", "lowerback", "Chest", "Chest2", "lowerneck", "Neck",
    "Head", "LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist", "lhand", "LFingers", "LThumb",
    "RightCollar", "RightShoulder", "RightElbow", "RightWrist", "rhand", "RFingers", "RThumb"]

EXPECTED_PARENTS = [
    None, "Hips", "LHipJoint", "LeftHip", "LeftKnee", "LeftAnkle", "Hips", "RHipJoint",
    "RightHip", "RightKnee", "RightAnkle", "Hips", "lowerback", "Chest", "Chest2", "lowerneck",
    "Neck", "Chest2", "LeftCollar", "LeftShoulder", "LeftElbow", "LeftWrist", "lhand",
    "LeftWrist", "Chest2", "RightCollar", "RightShoulder", "RightElbow", "RightWrist", "rhand",
    "RightWrist"]

ARM_JOINTS = {"LeftShoulder", "LeftElbow", "LeftWrist", "lhand", "LFingers", "LThumb",
              "RightShoulder", "RightElbow", "RightWrist", "rhand", "RFingers", "RThumb"}


def expected_channels(name):
    if name == "Hips":
        return ("Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation")
    if name in ARM_JOINTS:
        return ("Zrotation", "Xrotation", "Yrotation")
    return ("Zrotation", "Yrotation", "Xrotation")
