"""wasou-ik: 3D positions of the joints a kimono hides, and 2D labels from them.

Kajiwara & Nobuhara, "Occluded part 3D position estimation for single-view pose estimation of
people in Japanese clothing": STEP 1 takes (:mod:`wasou_ik.take`, :mod:`wasou_ik.io`), STEP 2
matching (the separate :mod:`matching` package), STEP 3 inverse kinematics on a Pinocchio actor
model, STEP 4 camera projection.
"""

from .errors import InputError, WasouError
from .rig import Rig, load_rig
from .take import Take
from .api import evaluate, load_take, match_takes, project, reconstruct, run_take  # the library API (api.py)

__all__ = ["InputError", "WasouError", "Rig", "Take", "load_rig",
           "load_take", "match_takes", "reconstruct", "project", "evaluate", "run_take"]
__version__ = "0.1.0"
