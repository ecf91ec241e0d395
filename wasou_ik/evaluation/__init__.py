"""Evaluation against a hidden ground truth: the only home of MPJPE, within-d figures and the baselines.

Nothing in production imports this package (``tests/test_layering.py``): the steps
(:mod:`wasou_ik.steps`) produce takes, correspondences and reconstructions; this package measures
them. :func:`evaluate` is ``wasou-ik evaluate``; :mod:`.metrics` the figures; :mod:`.baselines`
the copy and COBYLA baselines.
"""

from .evaluate import Evaluation, PairContext, check_bones, evaluate, evaluate_pair, prepare_pair
from .metrics import Figures, figures, jitter_mm, occluded_mpjpe, per_joint_mm, within_d_fraction

__all__ = ["Evaluation", "PairContext", "check_bones", "evaluate", "evaluate_pair", "prepare_pair", "Figures",
           "figures", "jitter_mm", "occluded_mpjpe", "per_joint_mm", "within_d_fraction"]
