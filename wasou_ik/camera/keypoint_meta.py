"""Keypoint metadata for the training and evaluation tools: OKS sigmas, flip pairs, links.

For each :class:`~wasou_ik.camera.joint_sets.JointSet` one JSON-ready block with

* ``keypoints``, ``sigmas`` (OKS: ``pycocotools`` ``COCOeval.params.kpt_oks_sigmas``),
  ``flip_pairs`` (0-based index pairs), ``skeleton`` (0-based links), ``mask`` (joints the rig
  can give), ``approximated`` (the note of every joint that is not a rig joint itself), ``mapped``
  (how the set's names were carried onto another rig by body role, :meth:`JointSet.on_rig`; ``""``: not) and
  ``sigma_source``;
* ``dataset_info``: MMPose's ``dataset_info`` dict (``dataset_name``, ``paper_info``,
  ``keypoint_info`` ``{id: {name, id, color, type, swap}}``, ``skeleton_info`` ``{id: {link,
  id, color}}``, ``joint_weights``, ``sigmas``; keys are strings in JSON: ``int()`` them back);
* ``detectron2``: ``MetadataCatalog`` fields ``keypoint_names``, ``keypoint_flip_map`` (name
  pairs) and ``keypoint_connection_rules`` (``[name, name, [r, g, b]]``).

OKS for a keypoint at distance ``d`` from its label in an object of area ``s`` is
``exp(−d² / (2 s² κ²))`` with ``κ = 2 σ`` (pycocotools), so σ is the spread of human
annotators' clicks in units of the object's scale.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..atomic import atomic_file
from ..rig import Rig
from ..sides import LEFT, MIDLINE, RIGHT, name_side
from .joint_sets import JointSet

_LEFT, _RIGHT, _MID = [0, 255, 0], [255, 128, 0], [51, 153, 255]
_LOWER = ("hip", "pelvis", "knee", "ankle", "foot", "toe", "root")


def _color(name: str) -> list[int]:
    return list({LEFT: _LEFT, RIGHT: _RIGHT}.get(name_side(name), _MID))


def _link_color(a: str, b: str) -> list[int]:
    sides = {name_side(n) for n in (a, b)} - {MIDLINE}
    return list({LEFT: _LEFT, RIGHT: _RIGHT}[sides.pop()]) if len(sides) == 1 else list(_MID)


def keypoint_meta(js: JointSet, rig: Rig) -> dict:
    """The metadata block of ``js`` on ``rig`` (see the module docstring)."""
    names = list(js.names)
    links = js.links_for(rig)
    mask = js.mask(rig.joints)
    info = {
        "dataset_name": f"wasou_ik_{js.name}",
        "paper_info": {"author": "Kajiwara, Nobuhara", "title": "Occluded part 3D position estimation for "
                       "single-view pose estimation of people in Japanese clothing", "container": "", "year": "",
                       "homepage": ""},
        "keypoint_info": {str(i): {"name": n, "id": i, "color": _color(n),
                                   "type": "lower" if any(k in n for k in _LOWER) else "upper", "swap": js.swap(n)}
                          for i, n in enumerate(names)},
        "skeleton_info": {str(i): {"link": [names[a], names[b]], "id": i, "color": _link_color(names[a], names[b])}
                          for i, (a, b) in enumerate(links)},
        "joint_weights": [1.0] * len(names),
        "sigmas": [float(s) for s in js.sigmas],
    }
    d2 = {"keypoint_names": names,
          "keypoint_flip_map": [[names[a], names[b]] for a, b in js.flip_pairs],
          "keypoint_connection_rules": [[names[a], names[b], _link_color(names[a], names[b])] for a, b in links]}
    return {"name": js.name, "title": js.title, "keypoints": names, "sigmas": [float(s) for s in js.sigmas],
            "sigma_source": js.sigma_source, "flip_pairs": [list(p) for p in js.flip_pairs],
            "skeleton": [list(p) for p in links], "mask": [bool(m) for m in mask],
            "approximated": {j.name: j.approximated for j in js.joints if j.approximated},
            "mapped": js.mapped,
            "dataset_info": info, "detectron2": d2}


def save_keypoint_meta(sets: list[JointSet], rig: Rig, path: str | Path) -> Path:
    """Write ``{set name: keypoint_meta(set)}`` as JSON atomically."""
    p = Path(path)
    with atomic_file(p) as tmp:
        tmp.write_text(json.dumps({js.name: keypoint_meta(js, rig) for js in sets}, indent=1), encoding="utf-8")
    return p
