"""Global rigid offset between the takes (beyond the paper): ``kimono ≈ suit + offset``.

Real repeated takes start at different places on the floor (``cmu_131`` 01 and 02 start 0.76 m
apart), which breaks eq. 1's position distance. Two estimates, both over the visible joints:

* :func:`centroid_offset`, before any matching: the median over joints of the difference of the
  joints' mean positions, ``median_j (mean_n c_j(n) - mean_n m_j(n))``;
* :func:`paired_offset`, once a time map ``τ`` is known: the median over all joints and suit frames
  of ``c_j(round τ(n)) - m_j(n)`` (per coordinate), robust to the few badly matched frames.

:func:`matching.match` alternates them with the first-pass time map: centroid, time map, paired
offset, and the time map again when the paired estimate moved the offset by more than
``MatchParams.realign_mm``.
"""

from __future__ import annotations

import numpy as np


def centroid_offset(suit: np.ndarray, kimono: np.ndarray) -> np.ndarray:
    """``(3,)`` mm: median over joints of the difference of mean positions."""
    d = np.nanmean(kimono, axis=0) - np.nanmean(suit, axis=0)
    return np.nanmedian(d, axis=0)


def paired_offset(suit: np.ndarray, kimono: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``(3,)`` mm: median of ``kimono[round τ(n)] - suit[n]`` over joints and frames."""
    idx = np.clip(np.rint(tau).astype(np.int64), 0, kimono.shape[0] - 1)
    d = (kimono[idx] - suit).reshape(-1, 3)
    d = d[~np.isnan(d).any(axis=1)]
    if d.size == 0:
        return np.zeros(3)
    return np.median(d, axis=0)
