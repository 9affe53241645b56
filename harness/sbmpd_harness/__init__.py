"""The sbmpd harness as a Python package: built-in motions, batch export, the accuracy benchmark
and its plots. The scripts in harness/ (make_motions, export_batch, benchmark, plot_roc,
plot_auc_curve) are thin entry points over these modules.

Importing the package puts blender_scripts/ on sys.path once, so the harness shares the Blender
export's plain-Python modules (sbmpd_bvh, sbmpd_retarget, sbmpd_rig) instead of copying them.
"""

import os
import sys

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BLENDER_SCRIPTS = os.path.join(REPO, "blender_scripts")
if BLENDER_SCRIPTS not in sys.path:
    sys.path.insert(0, BLENDER_SCRIPTS)
