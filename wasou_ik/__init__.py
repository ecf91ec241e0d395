"""wasou-ik: 3D positions of the joints a kimono hides, and 2D labels from them.

Kajiwara & Nobuhara, "Occluded part 3D position estimation for single-view pose estimation of
people in Japanese clothing": STEP 1 takes (:mod:`wasou_ik.take`, :mod:`wasou_ik.io`), STEP 2
matching (the separate :mod:`matching` package), STEP 3 inverse kinematics on a Pinocchio actor
model, STEP 4 camera projection.
"""

from importlib import import_module

from .errors import InputError, WasouError

#: The public names and the module each comes from; imported on first use (PEP 562), so that
#: ``python -m wasou_ik`` reaches its Ctrl-C handling (:mod:`wasou_ik.interrupts`) before numpy,
#: CasADi and Pinocchio load: an interrupt during those imports was swallowed by one of them.
_LAZY = {"Rig": "rig", "load_rig": "rig", "Take": "take", "evaluate": "api", "load_take": "api",
         "match_takes": "api", "project": "api", "reconstruct": "api", "run_take": "api"}


def __getattr__(name: str) -> object:
    if name in _LAZY:
        value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

__all__ = ["InputError", "WasouError", "Rig", "Take", "load_rig",
           "load_take", "match_takes", "reconstruct", "project", "evaluate", "run_take"]
__version__ = "0.1.0"
