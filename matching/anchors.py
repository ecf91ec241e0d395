"""Anchors: correspondences the user knows (the paper's manually given pairs, §8.2.1).

A pinned node (joint j, suit frame n_m) has exactly one candidate, the kimono frame given, so
every solver must use it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Anchor:
    """Joint ``joint`` at suit frame ``suit_frame`` is kimono frame ``kimono_frame``.

    Both frame numbers are the files' own numbers at the matching rate (not crop indices).
    """

    joint: str
    suit_frame: int
    kimono_frame: int
