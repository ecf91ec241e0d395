"""Typed results: the public API returns frozen dataclasses (``as_dict()`` for JSON), never ``Any``."""

from __future__ import annotations

import dataclasses
import inspect
import re
import typing

import matching
import wasou_ik.api as api
from wasou_ik import batch
from wasou_ik.io.npz_format import NpzMotion
from wasou_ik.run_summary import CameraFigures, IKFigures, OutcomeFigures, RunSummary, TruthFigures
from wasou_ik.take import Take, TakeMeta

#: Dict-typed fields still left in the public results (each owned by another piece of work).
LEFT: set[tuple[str, str]] = set()


UNTYPED = re.compile(r"\b(?:typing\.)?Any\b|\b(?:dict|list|Dict|List)\b(?!\[)")


def _untyped(tp: object) -> bool:
    """``Any``, or a bare ``dict``/``list`` (no element types), anywhere in the annotation ``tp``
    (read as written: the modules use ``from __future__ import annotations``)."""
    return bool(UNTYPED.search(tp if isinstance(tp, str) else inspect.formatannotation(tp)))


def _public() -> list[tuple[str, object]]:
    names = [(n, getattr(api, n)) for n in api.__all__]
    names += [(n, getattr(batch, n)) for n in ("run_one", "run_batch", "TakeOutcome")]
    names += [(n, getattr(matching, n)) for n in matching.__all__]
    return names + [(c.__name__, c) for c in (RunSummary, IKFigures, TruthFigures, CameraFigures, OutcomeFigures,
                                              Take, TakeMeta, NpzMotion)]


def test_no_any_and_no_bare_dict_in_the_public_api():
    bad = []
    for name, obj in _public():
        if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
            assert obj.__dataclass_params__.frozen, name
            for f in dataclasses.fields(obj):
                if _untyped(f.type) and (name, f.name) not in LEFT:
                    bad.append(f"{name}.{f.name}: {f.type}")
        elif callable(obj):
            for p, tp in inspect.get_annotations(obj).items():
                if _untyped(tp):
                    bad.append(f"{name}({p}): {tp}")
    assert bad == []
    fields = {(n, f.name): f.type for n, o in _public() if inspect.isclass(o) and dataclasses.is_dataclass(o)
              for f in dataclasses.fields(o)}
    assert all(_untyped(fields[k]) for k in LEFT)  # typed since? then drop it from LEFT


def test_the_checker_fails_on_an_untyped_result():
    @dataclasses.dataclass(frozen=True)
    class Loose:
        summary: dict
        extra: typing.Any = None

    types = {f.name: f.type for f in dataclasses.fields(Loose)}
    assert _untyped(types["summary"]) and _untyped(types["extra"])
    assert not any(_untyped(f.type) for f in dataclasses.fields(RunSummary))
    assert not _untyped("Mapping[str, int] | None") and _untyped("list") and _untyped("dict[str, Any]")


def test_evaluation_parts_are_typed_and_keep_their_json():
    import math

    from wasou_ik.evaluation.baselines import CobylaComparison
    from wasou_ik.evaluation.metrics import Figures

    def fig(mpjpe: float, s: float) -> Figures:
        return Figures(occluded_mpjpe_mm=mpjpe, per_joint_mm={}, visible_max_mm=4.9, within_d_fraction=1.0, frames=2,
                       seconds_per_frame_median=s)

    c = CobylaComparison((3, 9), fig(27.5, 20.0), fig(14.0, math.nan))
    assert c.as_dict() == {"frames": [3, 9], "cobyla_s_per_frame_median": 20.0, "ipopt_s_per_frame_median": None,
                           "cobyla_within_d_fraction": 1.0, "ipopt_within_d_fraction": 1.0,
                           "cobyla_occluded_mpjpe_mm": 27.5, "ipopt_occluded_mpjpe_mm": 14.0,
                           "cobyla_visible_max_mm": 4.9, "ipopt_visible_max_mm": 4.9}
