"""The public library API: what ``wasou-ik run`` does, as a handful of typed functions.

::

    from wasou_ik import load_take, load_rig, match_takes, reconstruct, project, run_take
    rig = load_rig("paper25")
    suit = load_take("131_01.bvh", rig=rig).resample(60)                 # STEP 1 (mm, Z up)
    kimono = load_take("131_02.bvh", rig=rig).resample(60).masked(rig.hidden)
    corr = match_takes(suit, kimono, rig)                                # STEP 2: MRF, TRW-S + ICM
    rec = reconstruct(suit, kimono, corr, rig, d_mm=5.0)                 # STEP 3: IK, |X_j - X_j^c| <= d
    labels = project(rec, camera, rig, video_fps=59.94)                  # STEP 4: 2D keypoints
    result = run_take("take.toml")                                       # all of it, with outputs

This module only re-exports: the steps live in :mod:`wasou_ik.steps`, the take-file run in
:mod:`wasou_ik.pipeline`, the evaluation against a hidden truth in :mod:`wasou_ik.evaluation`,
the batch in :mod:`wasou_ik.batch`. Every function takes and returns millimetres and frame
numbers at a stated rate; bad input raises :class:`~wasou_ik.errors.InputError` naming the
source, the field and the problem.
"""

from __future__ import annotations

from .evaluation import Evaluation, evaluate
from .io import load_take
from .pipeline import RunResult, run_take
from .steps import Labels2D, match_takes, project, reconstruct

__all__ = ["Evaluation", "Labels2D", "RunResult", "evaluate", "load_take", "match_takes", "project",
           "reconstruct", "run_take"]
