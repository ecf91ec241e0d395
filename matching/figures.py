"""Figures like the paper's Fig. 6/7: trajectories and the correspondence lines (matplotlib, Agg).

Suit trajectory in black, kimono trajectory in white with a grey edge, one line per suit frame
from the suit sample to the kimono sample its node maps to, coloured by suit frame (with a colour
bar), pinned pairs in grey. The view is the plane of the two coordinates with the largest extent.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .correspondence import Correspondence


def plot_joint(suit: np.ndarray, kimono: np.ndarray, corr: Correspondence, joint: str, path: str | Path,
               pinned: Sequence[int] = (), offset_mm: np.ndarray | None = None) -> Path:
    """Write one PNG for ``joint``; ``suit`` ``(Nm, 3)`` and ``kimono`` ``(Nc, 3)`` mm (crop rows).

    ``pinned`` are suit frame numbers of anchors of this joint. The kimono trajectory is drawn in
    the suit's frame (the result's turn and offset undone, :meth:`Correspondence.to_suit_space`;
    or shifted by ``-offset_mm`` when that is given) so aligned takes overlap.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    j = corr.joints.index(joint)
    kim = corr.to_suit_space(kimono) if offset_mm is None else kimono - np.asarray(offset_mm)[None, :]
    both = np.concatenate([suit, kim])
    ext = np.nanmax(both, axis=0) - np.nanmin(both, axis=0)
    ax_i = np.argsort(np.nan_to_num(ext, nan=0.0))[::-1][:2]
    ax_i.sort()
    names = np.array(["x", "y", "z"])[ax_i]
    lab = corr.labels[j] - corr.kimono_frames[0]
    ok = (lab >= 0) & (lab < kim.shape[0])
    n = np.flatnonzero(ok)
    a = suit[n][:, ax_i]
    b = kim[lab[n]][:, ax_i]
    good = ~(np.isnan(a).any(axis=1) | np.isnan(b).any(axis=1))
    pins = np.isin(corr.suit_frames[n], np.asarray(pinned, dtype=int))
    fig, ax = plt.subplots(figsize=(7, 5.5), dpi=110)
    segs = np.stack([a, b], axis=1)
    lc = LineCollection(segs[good & ~pins], cmap="viridis", linewidths=0.8, alpha=0.9, zorder=3)
    lc.set_array(corr.suit_frames[n][good & ~pins].astype(float))
    ax.add_collection(lc)
    if (good & pins).any():
        ax.add_collection(LineCollection(segs[good & pins], colors="0.55", linewidths=2.0, zorder=4))
    ax.plot(kim[:, ax_i[0]], kim[:, ax_i[1]], "o", ms=2.5, mfc="white", mec="0.45", mew=0.5, label="kimono")
    ax.plot(suit[:, ax_i[0]], suit[:, ax_i[1]], "o", ms=2.0, color="black", label="suit")
    fig.colorbar(lc, ax=ax, label="suit frame")
    ax.set_xlabel(f"{names[0]} (mm)")
    ax.set_ylabel(f"{names[1]} (mm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title(f"{joint}: {corr.solver}, crossings {int((np.diff(corr.labels[j]) < 0).sum())}")
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_time_map(corr: Correspondence, path: str | Path, truth: np.ndarray | None = None) -> Path:
    """Kimono frame -> suit frame: the dense map, every joint's labels, and the true map if given.

    Kimono frames whose map is flagged (:mod:`matching.diagnostics`: plateau, jump, low
    confidence, disagree) are shaded: their reference pose is doubtful.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5), dpi=110)
    first = True
    for a, b in corr.flag_summary().ranges:
        ax.axvspan(a - 0.5, b - 0.5, color="tab:red", alpha=0.15, lw=0,
                   label="flagged (doubtful map)" if first else None)
        first = False
    for j, name in enumerate(corr.joints):
        ax.plot(corr.labels[j], corr.suit_frames, ".", ms=1.5, alpha=0.5, label=f"labels {name}")
    ax.plot(corr.kimono_frames, corr.kimono_to_suit, "-", color="black", lw=1.2, label="dense map")
    if truth is not None:
        ax.plot(corr.kimono_frames, truth, "--", color="red", lw=1.0, label="truth")
    ax.set_xlabel("kimono frame")
    ax.set_title(f"yaw {corr.yaw_deg:.1f} deg, flagged {corr.flag_summary().count} of {len(corr.kimono_frames)} frames",
                 fontsize=9)
    ax.set_ylabel("suit frame")
    ax.legend(fontsize=7, markerscale=4)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
