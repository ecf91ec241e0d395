"""The actor model: URDF, Pinocchio model, CasADi forward kinematics, suit-take joint angles.

Public API::

    load_actor(urdf_path=None, rig=None) -> ActorModel     # default: shipped actor25
    casadi_fk(actor) -> casadi.Function                    # q (nq) -> P (3, J) metres
    fit_suit(actor, take) -> SuitFit                       # θ_M(n) per frame
    generate_urdf_for_take(take, rig) -> str               # measured actor URDF
"""

from .casadi_fk import casadi_fk
from .generate import default_actor_urdf, generate_urdf_for_take
from .measure import Measurement, measure_offsets
from .model import ActorModel, default_urdf_path, load_actor
from .suit_fit import SuitFit, fit_suit

__all__ = ["ActorModel", "Measurement", "SuitFit", "casadi_fk", "fit_suit", "default_actor_urdf", "default_urdf_path", "generate_urdf_for_take",
           "load_actor", "measure_offsets"]
