"""The shared real take pairs the IK scripts measure on (``../shared/data``, see its README).

Each pair is (suit take, second take with every joint, first frame to keep). The second take plays
the kimono take: its hidden joints are kept only as ground truth.
"""

from __future__ import annotations

from pathlib import Path

from wasou_ik.io import load_take
from wasou_ik.rig import Rig, load_rig
from wasou_ik.take import Take

#: The five shared pairs (suit take, second take), as in ``../shared/data/README.md``: the one list
#: every benchmark measures on.
FILES: dict[str, tuple[str, str]] = {
    "walk": ("cmu_131/131_01.bvh", "cmu_131/131_02.bvh"),
    "sword": ("cmu_sword/002_08.bvh", "cmu_sword/002_09.bvh"),
    "dance": ("cmu_dance/005_19.bvh", "cmu_dance/005_20.bvh"),
    "dribble": ("cmu_dribble/006_02.bvh", "cmu_dribble/006_03.bvh"),
    "slowwalk": ("cmu_slowwalk/007_04.bvh", "cmu_slowwalk/007_05.bvh"),
}

#: The pairs the IK scripts (bench_ik, diagnose_matching_ik) measure on, with the first frame kept.
PAIRS: dict[str, tuple[str, str, int]] = {
    "walk": (*FILES["walk"], 0),
    "sword": (*FILES["sword"], 1),
    "dance": (*FILES["dance"], 0),
    "dribble": (*FILES["dribble"], 0),
    "slowwalk": (*FILES["slowwalk"], 0),
}


def load_pair(name: str, data: str | Path) -> tuple[Rig, Take, Take]:
    """The default rig and the pair ``name``'s two takes from the folder ``data``, cropped."""
    s_path, k_path, first = PAIRS[name]
    rig = load_rig()
    data = Path(data)
    suit = load_take(data / s_path, rig=rig)
    second = load_take(data / k_path, rig=rig)
    return rig, suit.crop(suit.first_frame + first, None), second.crop(second.first_frame + first, None)
