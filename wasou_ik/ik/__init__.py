"""STEP 3: occluded-joint reconstruction by constrained inverse kinematics (paper §7).

For every kimono frame the suit pose at the matched suit time, head-aligned (:mod:`.reference`,
the copy baseline) and rotated about the head onto the kimono's visible joints
(:mod:`.orientation`), is the reference; the joint angles and the root are then changed, bone lengths fixed, until every visible joint
j ∈ J' lies within ``d`` of its measured position (:mod:`.problem`, a CasADi NLP solved by IPOPT
with the bound as a hard constraint), while a posture term (:mod:`.posture`) keeps the hidden
joints near the reference. :mod:`.per_frame` solves frame by frame, :mod:`.trajectory` over
windows with temporal smoothness; :mod:`.baselines` holds the copy and COBYLA baselines and
:mod:`.evaluate` measures everything against a hidden ground truth.
"""

from .result import Reconstruction, STATUS_LEGEND

__all__ = ["Reconstruction", "STATUS_LEGEND"]
