"""matching: time correspondence between two performances of the same act (the paper's STEP 2).

Works on plain arrays of visible-joint trajectories (millimetres, NaN for missing samples) and
returns a :class:`~matching.correspondence.Correspondence`. Knows nothing about inverse
kinematics, actors or cameras::

    from matching import match, MatchParams, Anchor
    corr = match(suit, kimono, joints=("head", "right_wrist"), fps=59.94)
    corr.suit_time(kimono_frame)        # fractional suit frame of a kimono frame
"""

from __future__ import annotations

import importlib

#: Public name -> the submodule that defines it, imported on first use (PEP 562), so that
#: ``import matching.rate`` (numpy only; :meth:`wasou_ik.take.Take.resample` uses it) does not
#: import the solvers and SciPy.
_HOMES = {"match": "api", "MatchParams": "params", "Anchor": "anchors", "Correspondence": "correspondence",
          "Energy": "correspondence", "FlagSummary": "correspondence", "MatchRecord": "correspondence",
          "MatchingInputError": "errors", "Handedness": "handedness"}

__all__ = ["match", "MatchParams", "Anchor", "Correspondence", "Energy", "FlagSummary", "MatchRecord", "MatchingInputError",
           "Handedness"]


def __getattr__(name: str) -> object:
    if name in _HOMES:
        value = getattr(importlib.import_module(f".{_HOMES[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
