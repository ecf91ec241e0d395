"""The shared real take pairs the IK scripts measure on (``../shared/data``, see its README).

Each pair is (suit take, second take with every joint, first frame to keep). The second take plays
the kimono take: its hidden joints are kept only as ground truth.
"""

from __future__ import annotations

from pathlib import Path

from wasou_ik.io import load_take
from wasou_ik.rig import Rig, load_rig
from wasou_ik.take import Take

PAIRS: dict[str, tuple[str, str, int]] = {
    "walk": ("cmu_131/131_01.bvh", "cmu_131/131_02.bvh", 0),
    "sword": ("cmu_sword/002_08.bvh", "cmu_sword/002_09.bvh", 1),
}


def load_pair(name: str, data: str | Path) -> tuple[Rig, Take, Take]:
    """The default rig and the pair ``name``'s two takes from the folder ``data``, cropped."""
    s_path, k_path, first = PAIRS[name]
    rig = load_rig()
    data = Path(data)
    suit = load_take(data / s_path, rig=rig)
    second = load_take(data / k_path, rig=rig)
    return rig, suit.crop(suit.first_frame + first, None), second.crop(second.first_frame + first, None)
