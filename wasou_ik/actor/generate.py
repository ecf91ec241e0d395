"""URDF text of the default actor and of an actor measured on a suit take."""

from __future__ import annotations

from ..rig import Rig
from ..take import Take
from .measure import measure_offsets
from .template import typical_offsets_mm
from .urdf_writer import urdf_text


def default_actor_urdf(rig: Rig, name: str = "actor25") -> str:
    """URDF of the default actor: the T-pose template with typical adult lengths."""
    return urdf_text(rig, typical_offsets_mm(rig), name=name,
                     comment="default actor: typical adult proportions (wasou_ik.actor.template)")


def generate_urdf_for_take(take: Take, rig: Rig, name: str = "actor", **measure_kw) -> str:
    """URDF of the actor measured on the suit ``take`` ("measure from the suit take").

    Bones are measured by :func:`wasou_ik.actor.measure.measure_offsets` (median length, spread
    checked); ``measure_kw`` is passed on to it.
    """
    m = measure_offsets(take, rig, **measure_kw)
    return urdf_text(rig, m.offsets_mm, name=name, comment=m.summary_comment())
