"""The one JSON sanitiser (wasou_ik.jsonable) and the results that use it."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from wasou_ik.evaluation.metrics import Figures
from wasou_ik.jsonable import jsonable


@dataclass(frozen=True)
class _Result:
    x: float

    def as_dict(self) -> dict:
        return {"x": self.x}


def test_jsonable_hand_cases():
    data = {1: np.float64(1.23456), "b": [np.int64(3), np.bool_(True), (math.nan, -math.inf)],
            "arr": np.array([[0.5, np.nan]]), "r": _Result(2.0004), "s": "kept", "n": None}
    assert jsonable(data) == {"1": 1.23456, "b": [3, True, [None, None]], "arr": [[0.5, None]],
                              "r": {"x": 2.0004}, "s": "kept", "n": None}
    assert jsonable(data, 3) == {"1": 1.235, "b": [3, True, [None, None]], "arr": [[0.5, None]],
                                 "r": {"x": 2.0}, "s": "kept", "n": None}
    out = jsonable(data)
    assert type(out["b"][0]) is int and type(out["b"][1]) is bool and type(out["1"]) is float
    json.dumps(out, allow_nan=False)  # strict JSON: no NaN/Infinity left


def test_figures_to_dict_is_strict_json():
    f = Figures(occluded_mpjpe_mm=12.0, visible_max_mm=math.inf, per_joint_mm={"head": math.nan},
                within_d_fraction=1.0, frames=3)
    d = f.to_dict()
    assert d["visible_max_mm"] is None and d["per_joint_mm"] == {"head": None} and d["occluded_mpjpe_mm"] == 12.0
    json.dumps(d, allow_nan=False)
