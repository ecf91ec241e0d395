"""Length units and the single place where millimetres become metres.

Positions are millimetres at every API and file boundary of wasou-ik (the mocap convention);
URDF and Pinocchio work in metres (the URDF convention). :func:`mm_to_m` and :func:`m_to_mm`
are the only conversion between the two; everything else calls them.

Length units a reader may declare (value = millimetres per unit):

=========  ==============================================================
``mm``     1
``cm``     10
``m``      1000
``in``     25.4
``cmu``    56.444 (CMU/cgspeed BVH files: 1 unit = 0.056444 m)
=========  ==============================================================
"""

from __future__ import annotations

import numpy as np

from .errors import UnitError

MM_PER_UNIT: dict[str, float] = {
    "mm": 1.0,
    "millimeter": 1.0,
    "millimetre": 1.0,
    "cm": 10.0,
    "centimeter": 10.0,
    "centimetre": 10.0,
    "m": 1000.0,
    "meter": 1000.0,
    "metre": 1000.0,
    "in": 25.4,
    "inch": 25.4,
    "cmu": 56.444,
}

#: Plausible adult femur (hip to knee) length range in millimetres, used to sanity-check units.
FEMUR_RANGE_MM: tuple[float, float] = (250.0, 650.0)


def mm_per_unit(unit: str, source: str = "unit") -> float:
    """Millimetres in one ``unit``; raises :class:`UnitError` naming ``source`` when unknown."""
    key = unit.strip().lower()
    if key not in MM_PER_UNIT:
        raise UnitError(source, "unit", f"unknown length unit {unit!r}; known: {', '.join(sorted(set(MM_PER_UNIT)))}")
    return MM_PER_UNIT[key]


def to_mm(values: np.ndarray, unit: str, source: str = "unit") -> np.ndarray:
    """``values`` given in ``unit`` converted to millimetres (a new float64 array)."""
    return np.asarray(values, dtype=np.float64) * mm_per_unit(unit, source)


def mm_to_m(values_mm: np.ndarray | float) -> np.ndarray | float:
    """Millimetres to metres: the one mm→m conversion of the project (URDF/Pinocchio side)."""
    if np.isscalar(values_mm):
        return float(values_mm) / 1000.0
    return np.asarray(values_mm, dtype=np.float64) / 1000.0


def m_to_mm(values_m: np.ndarray | float) -> np.ndarray | float:
    """Metres to millimetres: the one m→mm conversion of the project."""
    if np.isscalar(values_m):
        return float(values_m) * 1000.0
    return np.asarray(values_m, dtype=np.float64) * 1000.0


def suggest_unit(length_in_declared_unit: float, declared_mm_per_unit: float,
                 expected_mm: tuple[float, float] = FEMUR_RANGE_MM) -> str | None:
    """The unit under which a measured length falls in ``expected_mm``, or ``None``.

    Used for the error "a femur of 0.4 mm is implausible; the file is probably in m".
    """
    raw = length_in_declared_unit / declared_mm_per_unit if declared_mm_per_unit else length_in_declared_unit
    for name in ("mm", "cm", "m", "in", "cmu"):
        mm = raw * MM_PER_UNIT[name]
        if expected_mm[0] <= mm <= expected_mm[1]:
            return name
    return None
