"""Markers → joints (STEP 1): rig joints defined as formulas over source points.

The paper placed joint centres by hand; here a name map (``wasou_ik/data/maps/*.toml``) defines
every rig joint as an *expression* over the source's points (BVH joints or C3D markers), all in
millimetres, evaluated frame by frame. An expression is one of

``"NAME"``
    the source point ``NAME``; ``"@joint"`` is a rig joint defined elsewhere in the same map.
``{ centroid = [e1, e2, ...] }``
    ``(1/n) Σ e_i`` (missing when any ``e_i`` is missing).
``{ first_of = [e1, e2, ...] }``
    per frame the first ``e_i`` that is present (fallbacks for a marker that is absent or
    occluded: the centroid of four head markers equals the midpoint of either diagonal when
    they form a parallelogram).
``{ along = [a, b], t = 0.5 }``
    ``a + t (b − a)``.
``{ shift = e, along = [a, b], mm = d }``
    ``e + d (b − a)/‖b − a‖``: ``e`` moved by ``d`` millimetres parallel to the segment a→b.
``{ chord = [a, w, m], mm = δ }``
    the Plug-in-Gait *chord function*: the point ``J`` in the plane of ``a`` (proximal joint
    centre), ``w`` (wand / plane marker) and ``m`` (the joint's lateral marker) with
    ``‖m − J‖ = δ`` and ``(a − J) ⟂ (m − J)``. With ``d = ‖a − m‖``, ``ê = (a − m)/d`` and
    ``n̂`` the unit vector in the plane, perpendicular to ``ê``, pointing away from ``w``::

        J = m + (δ²/d) ê + (δ √(d² − δ²)/d) n̂

``{ orthogonal = [a, b], to = [c, d] }``
    ``a + û`` with ``û`` the unit part of ``b − a`` perpendicular to ``ẑ = (d − c)/‖·‖``:
    ``û = (v − (v·ẑ) ẑ)/‖·‖``, ``v = b − a`` (a segment axis made orthogonal to another, as
    Plug-in-Gait builds the thorax's forward axis from its long axis).
``{ rigid_fill = e, from = [a, b, c] }``
    ``e`` where present; where missing, rebuilt from three markers on the same rigid segment
    (a head band, a cluster): with the frame ``R = [x̂ ŷ ẑ]``, ``x̂ = (b − a)/‖·‖``,
    ``ẑ = x̂ × (c − a)/‖·‖``, ``ŷ = ẑ × x̂``, the local position ``ℓ = median_n Rᵀ(e − a)`` over
    the frames where all four exist gives ``e = a + R ℓ`` (Vicon's "rigid body fill").
``{ normal = [m, a, b], mm = δ }``
    ``m + δ n̂`` with ``n̂ = ((a − m) × (b − m))/‖·‖``: ``m`` moved by ``δ`` along the normal of the
    plane (m, a, b). The elbow marker sits on the flexion axis, which is normal to the arm's
    plane (shoulder, elbow, wrist), so the elbow centre is ``ELB`` moved medially along it.
``{ davis_hjc = "left" | "right", asis = [LASI, RASI], sacrum = e, ankles = [LANK, RANK] }``
    the hip joint centre of Davis et al. (1991) used by Plug-in-Gait. Pelvis frame: origin
    ``O = (LASI + RASI)/2``, ``ŷ = (LASI − RASI)/‖·‖``, ``x̂`` = ``O − sacrum`` made orthogonal to
    ``ŷ``, ``ẑ = x̂ × ŷ``. With ``C = 0.115 L − 15.3`` (``L`` mean leg length), ``θ = 0.5``,
    ``β = 0.314`` rad, ``a = InterAsisDistance/2``, ``T`` the ASIS–trochanter distance
    (``0.1288 L − 48.56`` when not measured) and ``r`` the marker radius::

        X = C cosθ sinβ − (T + r) cosβ
        Y = ±(a − C sinθ)            (+ left, − right)
        Z = −C cosθ cosβ − (T + r) sinβ
        HJC = O + X x̂ + Y ŷ + Z ẑ

Distances (``mm``, ``t``) are numbers or small sums of subject parameters such as
``"0.5*LKneeWidth + MarkerRadius"``; parameter values come from the file (C3D
``PROCESSING`` group) and fall back to the map's ``[parameters]`` table.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .errors import InputError

Expr = Any  # str | dict: see the module docstring

_OPS = ("centroid", "first_of", "along", "shift", "chord", "normal", "orthogonal", "rigid_fill", "davis_hjc")


@dataclass
class Context:
    """What expressions are evaluated against.

    Attributes
    ----------
    points:
        Source point trajectories ``(F, 3)`` in millimetres, keyed by name.
    parameters:
        Subject parameters in millimetres (file values over map defaults).
    definitions:
        Rig joint name → expression, for ``"@joint"`` references.
    source:
        Name used in error messages (the map file).
    """

    points: Mapping[str, np.ndarray]
    parameters: Mapping[str, float]
    definitions: Mapping[str, Expr]
    source: str = "map"
    cache: dict = field(default_factory=dict)


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(n > 0, v / n, np.nan)


_NUM = r"(?:\d+(?:\.\d*)?|\.\d+)"
_TERM = re.compile(rf"\s*([+-])?\s*(?:({_NUM})\s*\*\s*)?([A-Za-z_]\w*|{_NUM})\s*")


def parameter_value(value: float | int | str, ctx: Context) -> float:
    """A distance given as a number or as ``"k*Name + Name2 - 3"`` over subject parameters."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value)
    if not isinstance(value, str) or not value.strip():
        raise InputError(ctx.source, "parameters", f"{value!r} is neither a number nor a parameter expression")
    total, pos = 0.0, 0
    while pos < len(value):
        m = _TERM.match(value, pos)
        if not m or m.end() == pos or (pos > 0 and not m.group(1)):
            raise InputError(ctx.source, "parameters", f"cannot read {value!r} (use terms like 0.5*LKneeWidth + MarkerRadius)")
        sign = -1.0 if m.group(1) == "-" else 1.0
        k = float(m.group(2)) if m.group(2) else 1.0
        name = m.group(3)
        if name[0].isalpha() or name[0] == "_":
            if name not in ctx.parameters:
                raise InputError(ctx.source, "parameters",
                                 f"parameter {name!r} is neither in the file nor in the map's [parameters]")
            v = float(ctx.parameters[name])
        else:
            v = float(name)
        total += sign * k * v
        pos = m.end()
    return total


def referenced_names(expr: Expr) -> set[str]:
    """Every source point name an expression mentions (``@`` references excluded)."""
    if isinstance(expr, str):
        return set() if expr.startswith("@") else {expr}
    if isinstance(expr, list):
        out: set[str] = set()
        for e in expr:
            out |= referenced_names(e)
        return out
    if isinstance(expr, dict):
        out = set()
        for key, val in expr.items():
            if key in ("t", "mm"):
                continue
            if key == "davis_hjc":
                continue
            out |= referenced_names(val)
        return out
    return set()


def missing_names(expr: Expr, names: set[str], definitions: Mapping[str, Expr] | None = None) -> set[str]:
    """Source names that keep ``expr`` from being computable from ``names`` (empty: computable).

    ``first_of`` needs only one computable alternative (it reports the first one's needs).
    """
    definitions = definitions or {}
    if isinstance(expr, str):
        if expr.startswith("@"):
            ref = definitions.get(expr[1:])
            return set() if ref is None else missing_names(ref, names, definitions)
        return set() if expr in names else {expr}
    if isinstance(expr, dict):
        if "first_of" in expr:
            needs = [missing_names(e, names, definitions) for e in expr["first_of"]]
            return set() if any(not n for n in needs) else needs[0]
        out: set[str] = set()
        for key, val in expr.items():
            if key in ("t", "mm", "davis_hjc"):
                continue
            vals = val if isinstance(val, list) else [val]
            for v in vals:
                out |= missing_names(v, names, definitions)
        return out
    return set()


def _op_of(expr: dict, source: str) -> str:
    ops = [k for k in expr if k in _OPS]
    if "shift" in ops:  # shift = e, along = [a, b]: "along" is its direction here
        ops.remove("along")
    if len(ops) != 1:
        raise InputError(source, "joints", f"expression {expr!r} must have exactly one of {', '.join(_OPS)}")
    return ops[0]


def evaluate(expr: Expr, ctx: Context) -> np.ndarray:
    """``(F, 3)`` trajectory of ``expr`` in millimetres (``NaN`` where any input is missing)."""
    if isinstance(expr, str):
        if expr.startswith("@"):
            name = expr[1:]
            if name not in ctx.cache:
                if name not in ctx.definitions:
                    raise InputError(ctx.source, "joints", f"reference {expr!r} names no joint of the map")
                ctx.cache[name] = None  # cycle guard
                ctx.cache[name] = evaluate(ctx.definitions[name], ctx)
            elif ctx.cache[name] is None:
                raise InputError(ctx.source, "joints", f"reference {expr!r} is circular")
            return ctx.cache[name]
        if expr not in ctx.points:
            raise InputError(ctx.source, "joints", f"point {expr!r} is not in the file")
        return np.asarray(ctx.points[expr], dtype=np.float64)
    if not isinstance(expr, dict):
        raise InputError(ctx.source, "joints", f"cannot evaluate {expr!r}")
    op = _op_of(expr, ctx.source)
    if op == "centroid":
        parts = [evaluate(e, ctx) for e in expr["centroid"]]
        return np.mean(parts, axis=0)
    if op == "first_of":
        out = None
        for alt in expr["first_of"]:
            if missing_names(alt, set(ctx.points), ctx.definitions):
                continue
            val = evaluate(alt, ctx)
            if out is None:
                out = np.array(val)
            else:
                gap = np.isnan(out).any(axis=1)
                out[gap] = val[gap]
        if out is None:
            raise InputError(ctx.source, "joints", f"no alternative of {expr!r} is computable from the file")
        return out
    if op == "along":
        a, b = (evaluate(e, ctx) for e in expr["along"])
        t = parameter_value(expr.get("t", 0.5), ctx)
        return a + t * (b - a)
    if op == "shift":
        base = evaluate(expr["shift"], ctx)
        a, b = (evaluate(e, ctx) for e in expr["along"])
        return base + parameter_value(expr["mm"], ctx) * _unit(b - a)
    if op == "chord":
        a, w, m = (evaluate(e, ctx) for e in expr["chord"])
        return chord(a, w, m, parameter_value(expr["mm"], ctx))
    if op == "orthogonal":
        a, b = (evaluate(e, ctx) for e in expr["orthogonal"])
        c, d = (evaluate(e, ctx) for e in expr["to"])
        z = _unit(d - c)
        v = b - a
        return a + _unit(v - np.sum(v * z, axis=-1, keepdims=True) * z)
    if op == "rigid_fill":
        return rigid_fill(evaluate(expr["rigid_fill"], ctx), *(evaluate(e, ctx) for e in expr["from"]))
    if op == "normal":
        m, a, b = (evaluate(e, ctx) for e in expr["normal"])
        return m + parameter_value(expr["mm"], ctx) * _unit(np.cross(a - m, b - m))
    if op == "davis_hjc":
        return _davis(expr, ctx)
    raise AssertionError(op)  # pragma: no cover


def chord(a: np.ndarray, w: np.ndarray, m: np.ndarray, delta: float) -> np.ndarray:
    """Plug-in-Gait chord function (module docstring): joint centre ``J`` from ``a``, ``w``, ``m``.

    ``J`` lies in the plane (a, w, m), ``‖m − J‖ = δ``, the angle a–J–m is 90°, on the side of
    the line a–m away from the wand ``w``.
    """
    d_vec = a - m
    d = np.linalg.norm(d_vec, axis=-1, keepdims=True)
    e = _unit(d_vec)
    wv = w - m
    n = wv - np.sum(wv * e, axis=-1, keepdims=True) * e
    n = -_unit(n)
    with np.errstate(invalid="ignore"):
        h = delta * np.sqrt(np.maximum(d ** 2 - delta ** 2, 0.0)) / d
    return m + (delta ** 2 / d) * e + h * n


def _segment_frame(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``(F, 3, 3)`` rotation with columns x̂, ŷ, ẑ built from three markers."""
    x = _unit(b - a)
    z = _unit(np.cross(x, c - a))
    y = np.cross(z, x)
    return np.stack([x, y, z], axis=-1)


def rigid_fill(target: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """``target`` with its gaps filled from markers ``a, b, c`` of the same rigid segment."""
    out = np.array(target, dtype=np.float64)
    gap = np.isnan(out).any(axis=1)
    if not gap.any():
        return out
    rot = _segment_frame(a, b, c)
    local = np.einsum("fji,fj->fi", rot, out - a)  # Rᵀ (e − a)
    seen = np.isfinite(local).all(axis=1)
    if not seen.any():
        return out
    ell = np.median(local[seen], axis=0)
    out[gap] = a[gap] + np.einsum("fij,j->fi", rot[gap], ell)
    return out


_THETA = 0.5
_BETA = 0.314


def _davis(expr: dict, ctx: Context) -> np.ndarray:
    side = str(expr["davis_hjc"]).lower()
    if side not in ("left", "right"):
        raise InputError(ctx.source, "joints", f"davis_hjc must be 'left' or 'right', got {side!r}")
    lasi, rasi = (evaluate(e, ctx) for e in expr["asis"])
    sacrum = evaluate(expr["sacrum"], ctx)
    params = ctx.parameters
    prefix = "L" if side == "left" else "R"
    leg = params.get("LegLength")
    if not leg:
        legs = [params.get("LLegLength"), params.get("RLegLength")]
        legs = [v for v in legs if v]
        leg = float(np.mean(legs)) if legs else None
    if not leg and "ankles" in expr:
        lank, rank = (evaluate(e, ctx) for e in expr["ankles"])
        est = np.nanmedian(np.concatenate([np.linalg.norm(lasi - lank, axis=1), np.linalg.norm(rasi - rank, axis=1)]))
        leg = float(est) if np.isfinite(est) else None
    if not leg:
        raise InputError(ctx.source, "parameters", "davis_hjc needs LegLength (file PROCESSING or map [parameters])")
    inter_asis = params.get("InterAsisDistance") or float(np.nanmedian(np.linalg.norm(lasi - rasi, axis=1)))
    troc = params.get(f"{prefix}AsisTrocanterDistance") or (0.1288 * leg - 48.56)
    radius = float(params.get("MarkerRadius", 7.0))
    c = 0.115 * leg - 15.3
    x = c * np.cos(_THETA) * np.sin(_BETA) - (troc + radius) * np.cos(_BETA)
    y = (inter_asis / 2.0 - c * np.sin(_THETA)) * (1.0 if side == "left" else -1.0)
    z = -c * np.cos(_THETA) * np.cos(_BETA) - (troc + radius) * np.sin(_BETA)
    origin = 0.5 * (lasi + rasi)
    yhat = _unit(lasi - rasi)
    fwd = origin - sacrum
    xhat = _unit(fwd - np.sum(fwd * yhat, axis=-1, keepdims=True) * yhat)
    zhat = np.cross(xhat, yhat)
    return origin + x * xhat + y * yhat + z * zhat


def joints_from_points(definitions: Mapping[str, Expr], points: Mapping[str, np.ndarray],
                       parameters: Mapping[str, float], source: str = "map") -> dict[str, np.ndarray]:
    """Evaluate every definition: rig joint name → ``(F, 3)`` trajectory in millimetres."""
    ctx = Context(points=points, parameters=dict(parameters), definitions=definitions, source=source)
    out: dict[str, np.ndarray] = {}
    for name in definitions:
        out[name] = evaluate(f"@{name}", ctx)
    return out
