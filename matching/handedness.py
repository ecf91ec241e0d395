"""Handedness of the second take: is it the suit take's act, or its mirror image?

A phrase is often performed to both sides (a dance's attitude on the left leg, then on the right;
a sword cut from the right, then from the left). The second take is then the first one's **mirror
image**: a reflection in a vertical plane with left and right exchanged. No turn about the vertical
(:mod:`matching.alignment`) maps one onto the other, and matching the kimono's left wrist against
the suit's left wrist pairs the wrong moments and copies the wrong side's pose: on the shared dance
pair (``cmu_dance`` 005_19 → 005_20) the copy baseline is 214 mm against 62 mm once the suit take is
mirrored, and the IK's occluded error 66.9 against 40.8 mm.

**The test** sees only the visible joints, in each frame's own body frame, so it does not depend on
where either take stands or which way it faces:

* the body frame of a frame: origin the reference joint ``r`` (the head; else the joints' mean),
  lateral axis the horizontal part of ``Σ_p (x_{l_p} − x_{r_p})`` over the left/right pairs ``p``
  (wrists, ankles), vertical axis ``up`` (:mod:`matching.body_frame`, the pose model's frame too);
  the features ``φ`` are the other joints' coordinates relative to ``r`` in that frame (3 per joint);
* the suit take's mirror image ``M(x)``: every point reflected in the vertical plane through the
  origin normal to the first horizontal axis, the columns of each pair exchanged
  (:func:`mirror_image`); its features ``φ^M`` come from the same recipe;
* the features are standardised by the mean and spread of the suit take and its mirror image
  together (neither side is favoured), and every kimono frame ``k`` gets the mean distance to its
  ``K = 5`` nearest suit frames, ``ν_s(k)``, and to its ``K`` nearest mirrored suit frames,
  ``ν_m(k)``;
* the take is nearer the mirror image when ``ρ = median_k ν_m(k) / ν_s(k) < 1``: most of its poses
  are nearer the mirror image of a suit pose than any suit pose itself; it is taken as **mirrored**
  when, besides, the doubt statistic below settles it (``t ≤ −2``). An unsure test leaves the suit
  take as recorded and says so.

**A studio that knows the side** sets it: :attr:`matching.MatchParams.mirror` ``"mirrored"`` or
``"recorded"`` (take-file key ``[matching] mirror``) decides, the test still runs and its figures
are reported beside the setting, with a warning where they disagree; ``"off"`` runs no test.

**Doubt.** The kimono take is cut into :data:`BLOCKS` contiguous blocks (neighbouring frames are
alike, blocks much less so), and the block medians ``b_i`` of ``log(ν_m / ν_s)`` give the
statistic ``t = mean(b) / (sd(b) / √B)``. When ``|t| < 2`` (the textbook two standard errors) the
blocks do not settle which image the take is nearer, and the answer is **unsure** (an act that is
nearly its own mirror image, or one that changes side halfway): :attr:`Handedness.note` says so,
and the correspondence carries it.

On the five shared pairs (``tests/test_matching_handedness.py``) ``ρ`` is 0.45 on the dance (``t``
−10: performed to the other side) and 1.21 / 1.11 / 1.65 / 1.63 on the walk / sword / dribble / slow
walk (the sword unsure, ``t`` 1.2: kept as recorded, and said so). The two halves of one walk give
``ρ`` 1.00 (a left step mirrored is a right step): a gait alone does not tell the sides.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .body_frame import heading_rotations, horizontal_axes, to_body

#: Nearest neighbours averaged in ``ν`` (the pose model's novelty uses the same count).
NEIGHBOURS = 5
#: Contiguous blocks of the kimono take for the doubt statistic ``t``.
BLOCKS = 8
#: ``|t|`` below this is unsure (two standard errors).
DOUBT_T = 2.0


@dataclass(frozen=True)
class Handedness:
    """Result of :func:`mirror_test`.

    Attributes
    ----------
    mirrored:
        The second take is taken as the suit take's mirror image (``ratio < 1`` and not unsure).
    ratio:
        ``ρ = median_k ν_m(k) / ν_s(k)`` (NaN when too few frames had every joint).
    nearer_mirror:
        Share of the kimono frames nearer the mirror image than the suit take.
    t:
        The blocks' statistic ``t`` (module docstring; negative: nearer the mirror image; NaN with
        fewer than 2 blocks).
    blocks:
        Blocks of the kimono take it was taken over.
    frames:
        Kimono frames judged (every joint present).
    setting:
        :attr:`matching.MatchParams.mirror`: ``"test"`` (the test decided :attr:`mirrored`), or
        ``"mirrored"`` / ``"recorded"`` (the take file set the side; the test's figures are kept
        beside it, :meth:`set_by`).
    """

    mirrored: bool
    ratio: float
    nearer_mirror: float
    t: float
    blocks: int
    frames: int
    setting: str = "test"

    @classmethod
    def not_tested(cls) -> "Handedness":
        """No test was run (no left/right pair, or the test turned off)."""
        return cls(False, float("nan"), float("nan"), float("nan"), 0, 0)

    def set_by(self, setting: str) -> "Handedness":
        """This test's result with the side set by ``setting`` (``"test"``: as the test decided)."""
        if setting == "test":
            return self
        return replace(self, mirrored=setting == "mirrored", setting=setting)

    @property
    def test_says_mirrored(self) -> bool:
        """What the test alone decides (``ratio < 1`` and not unsure)."""
        return bool(self.tested and self.ratio < 1.0 and self.t <= -DOUBT_T)

    @property
    def tested(self) -> bool:
        """Whether a ratio was measured."""
        return bool(np.isfinite(self.ratio))

    @property
    def unsure(self) -> bool:
        """The blocks do not settle the side: ``|t| < 2`` or too few blocks (module docstring)."""
        return self.tested and not abs(self.t) >= DOUBT_T

    @property
    def note(self) -> str:
        """One line for the correspondence's notes: ``""`` unless mirrored, unsure or set by the take file."""
        if self.setting != "test":
            side = "the suit take's mirror image" if self.mirrored else "the suit take as recorded"
            test = ("not run" if not self.tested else "unsure" if self.unsure else
                    "the mirror image" if self.test_says_mirrored else "as recorded")
            agree = "" if test in ("not run", "unsure") or (test == "the mirror image") == self.mirrored else \
                " (the test disagrees)"
            return (f"the side is set by the take file (mirror = {self.setting!r}): matched against {side}; the "
                    f"mirror test says {test}" + (f" (ratio {self.ratio:.2f}, t = {self.t:.1f})" if self.tested else "")
                    + agree)
        if not self.tested:
            return ""
        head = (f"the kimono take mirrors the suit take (left and right exchanged; nearest-pose distance "
                f"ratio {self.ratio:.2f} < 1): matched against the suit take's mirror image"
                if self.mirrored else "")
        if self.unsure:
            return (f"handedness unsure: the kimono take is about as near the suit take's mirror image as the "
                    f"suit take (nearest-pose distance ratio {self.ratio:.2f}, t = {self.t:.1f} over {self.blocks} "
                    f"blocks, |t| < 2): matched as recorded")
        return head

    @classmethod
    def from_dict(cls, d: dict) -> "Handedness":
        """Inverse of :meth:`as_dict` (``unsure`` is derived)."""
        f = lambda k: float("nan") if d.get(k) is None else float(d[k])  # noqa: E731
        return cls(bool(d.get("mirrored", False)), f("ratio"), f("nearer_mirror"), f("t"), int(d.get("blocks", 0)),
                   int(d.get("frames", 0)), str(d.get("setting", "test")))

    def as_dict(self) -> dict:
        """Plain values for JSON (NaN as ``None``)."""
        g = lambda v: float(v) if np.isfinite(v) else None  # noqa: E731
        return {"mirrored": self.mirrored, "ratio": g(self.ratio), "nearer_mirror": g(self.nearer_mirror),
                "t": g(self.t), "blocks": self.blocks, "frames": self.frames, "unsure": self.unsure,
                "setting": self.setting}


def mirror_permutation(n_joints: int, pairs: Sequence[tuple[int, int]]) -> np.ndarray:
    """``(J,)`` column order of the mirror image: every ``(left, right)`` pair exchanged, the rest in place."""
    perm = np.arange(n_joints)
    for a, b in pairs:
        perm[a], perm[b] = b, a
    return perm


def mirror_image(positions: np.ndarray, pairs: Sequence[tuple[int, int]], up: int = 2) -> np.ndarray:
    """``(N, J, 3)`` positions reflected in the vertical plane through the origin normal to the first
    horizontal axis (``x`` for ``up`` = z), with the columns of every ``(left, right)`` pair exchanged:
    the same act performed to the other side."""
    out = np.array(positions, dtype=float, copy=True)[:, mirror_permutation(np.shape(positions)[1], pairs)]
    out[..., horizontal_axes(up)[0]] *= -1.0
    return out


def body_features(positions: np.ndarray, pairs: Sequence[tuple[int, int]], up: int = 2,
                  reference: int | None = None) -> np.ndarray:
    """``(N, 3 (J − 1))`` features ``φ`` of the module docstring: the joints other than ``reference`` in
    each frame's body frame (:mod:`matching.body_frame`, origin the reference joint), NaN rows where a
    joint is missing or the lateral axis has no horizontal length; ``J`` features of 3, the origin the
    frame's mean joint, when ``reference`` is ``None``."""
    x = np.asarray(positions, dtype=float)
    origin = x[:, reference] if reference is not None else x.mean(axis=1)
    rot = heading_rotations(origin, x[:, [l for l, _ in pairs]], x[:, [r for _, r in pairs]], up)
    keep = [j for j in range(x.shape[1]) if j != reference]
    return to_body(x[:, keep], origin, rot).reshape(x.shape[0], -1)


def _nu(tree, z: np.ndarray) -> np.ndarray:
    k = min(NEIGHBOURS, tree.n)
    d, _ = tree.query(z, k=k)
    return np.atleast_2d(d.T).T.mean(axis=1) if k > 1 else d


def mirror_test(suit: np.ndarray, kimono: np.ndarray, pairs: Sequence[tuple[int, int]], up: int = 2,
                reference: int | None = None) -> Handedness:
    """Is ``kimono`` ``(Nc, J, 3)`` the mirror image of ``suit`` ``(Nm, J, 3)`` (same joints, mm, one
    rate)? ``pairs``: the ``(left, right)`` columns; the module docstring gives the test. Without a
    pair, or with fewer than ``2 K`` complete frames in either take, nothing is tested."""
    from scipy.spatial import cKDTree  # lazily: ``import matching.correspondence`` stays numpy-only

    if not pairs:
        return Handedness.not_tested()
    ps = body_features(suit, pairs, up, reference)
    pm = body_features(mirror_image(suit, pairs, up), pairs, up, reference)
    pk = body_features(kimono, pairs, up, reference)
    ok_s = np.isfinite(ps).all(axis=1) & np.isfinite(pm).all(axis=1)
    ok_k = np.isfinite(pk).all(axis=1)
    if ok_s.sum() < 2 * NEIGHBOURS or ok_k.sum() < 2 * NEIGHBOURS:
        return Handedness.not_tested()
    pool = np.concatenate([ps[ok_s], pm[ok_s]])
    m, sd = pool.mean(axis=0), pool.std(axis=0)
    sd = np.where(sd > 1e-9, sd, 1.0)
    zs, zm, zk = (ps[ok_s] - m) / sd, (pm[ok_s] - m) / sd, (pk[ok_k] - m) / sd
    nu_s, nu_m = _nu(cKDTree(zs), zk), _nu(cKDTree(zm), zk)
    with np.errstate(invalid="ignore", divide="ignore"):
        q = nu_m / nu_s
    q = np.where(nu_s > 0, q, np.where(nu_m > 0, np.inf, 1.0))
    ratio = float(np.median(q))
    logs = np.log(np.clip(q, 1e-12, 1e12))
    med = np.array([np.median(b) for b in np.array_split(logs, min(BLOCKS, len(q) // NEIGHBOURS)) if b.size])
    t = float("nan")
    if med.size > 1:  # a standard error of 0 (identical blocks) is held at 1e-12: t stays finite
        t = float(np.mean(med) / max(float(np.std(med, ddof=1)) / np.sqrt(med.size), 1e-12))
    h = Handedness(mirrored=False, ratio=ratio, nearer_mirror=float(np.mean(q < 1.0)), t=t,
                   blocks=int(med.size), frames=int(ok_k.sum()))
    return replace(h, mirrored=h.test_says_mirrored)  # the one decision rule
