"""The run report: one self-contained HTML page (images embedded as base64 PNG) and its numbers.

The correspondence figures (the paper's Fig. 6/7 per visible joint, and the time map) are drawn by
:mod:`matching.figures` into the run's ``figures/`` folder and embedded here. The IK figures, each a
function of plain arrays so it can be tested and reused:

- :func:`visible_error_figure`: per kimono frame the largest distance
  ``max_{j∈J'} ‖X_j − X_j^c‖`` of the reconstruction's visible joints from their measurement,
  against the bound ``d`` of §7.2 (frames above ``d`` are flagged, never clipped).
- :func:`status_figure`: which frames the IK flagged (infeasible under the hard bound, visible
  joints missing, not solved).
- :func:`per_joint_figure`: the hidden joints' mean error against ground truth, for the
  reconstruction and for the copy baseline (the suit pose at the matched frame, §7.1 alone).
- :func:`frame_error_figure`: where the take is bad, frame by frame: the hidden joints' mean
  error against ground truth (with the copy baseline) when the run has ground truth, otherwise
  the reconstruction's mean per-joint σ; the worst frames are marked and the frames the matching
  or the IK flagged are shaded.
- :func:`stick_figure`: a worst frame drawn as stick figures (suit pose at the matched time,
  reconstruction, truth) from the front and from the side of the body. The body's lateral axis is
  the horizontal part of ``X_l − X_r`` for the first pair across the body that the frame has: the
  shoulders, else the hip sockets, found from the rig by their roles
  (:meth:`wasou_ik.roles.BodyRoles.across`), never by name; world X without one.

A technician reads the page top to bottom: the summary (each headline figure with what counts as
good), then *where the take is bad* (the per-frame plot, the worst frames as a table and
pictures), then the method's own checks. A section with nothing to show says so in a sentence
instead of drawing an empty box.

:func:`render_html` assembles them with a table of the summary numbers and a few overlay frames.
PNGs are written without timestamps so the same run gives the same bytes.
"""

from __future__ import annotations

import base64
import html
import io
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .ik.result import Reconstruction
    from .rig import Rig

_PNG_META = {"Software": None}


def _new_figure(width: float = 9.0, height: float = 3.6):  # -> (Figure, Axes)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=90)
    return fig, fig.add_subplot(1, 1, 1)


def figure_png(fig: Figure) -> bytes:
    """A matplotlib figure as PNG bytes (no timestamp metadata: deterministic)."""
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", metadata=_PNG_META)
    return buf.getvalue()


def visible_error_figure(frames: np.ndarray, visible_error_mm: np.ndarray, d_mm: float,
                         joints: Sequence[str] = ()) -> bytes:
    """Per-frame visible-joint error (each joint and the maximum) against the bound ``d``."""
    fig, ax = _new_figure()
    err = np.asarray(visible_error_mm, float)
    for j, name in enumerate(joints):
        ax.plot(frames, err[:, j], lw=0.6, alpha=0.7, label=name)
    with np.errstate(all="ignore"):
        worst = np.where(np.isfinite(err).any(axis=1), np.nanmax(np.where(np.isfinite(err), err, -np.inf), axis=1), np.nan)
    ax.plot(frames, worst, color="black", lw=1.0, label="max over J'")
    ax.axhline(d_mm, color="tab:red", ls="--", lw=1.2, label=f"d = {d_mm:g} mm")
    over = np.isfinite(worst) & (worst > d_mm + 1e-6)
    if over.any():
        ax.scatter(frames[over], worst[over], color="tab:red", s=8, zorder=3, label="above d (flagged)")
    top = np.nanmax(worst) if np.isfinite(worst).any() else d_mm
    ax.set_ylim(0, max(1.5 * d_mm, min(float(top) * 1.1, 20 * d_mm)))
    ax.set_xlabel("kimono frame")
    ax.set_ylabel("visible joint error (mm)")
    ax.legend(fontsize=7, ncol=4, loc="upper right")
    ax.grid(alpha=0.3)
    return figure_png(fig)


def sigma_figure(frames: np.ndarray, sigma_mm: np.ndarray, joints: Sequence[str], hidden: Sequence[str]) -> bytes:
    """Per-frame uncertainty σ (mm) of the hidden joints: median and maximum over them, and each
    joint's median over the take as a bar."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 3.6), dpi=90)
    ax = fig.add_subplot(1, 2, 1)
    cols = [list(joints).index(j) for j in hidden]
    sig = np.asarray(sigma_mm, float)[:, cols]
    with np.errstate(all="ignore"):
        ax.plot(frames, np.nanmedian(sig, axis=1), lw=1.0, label="median over hidden joints")
        ax.plot(frames, np.nanmax(sig, axis=1), lw=0.8, color="tab:red", label="max over hidden joints")
    ax.set_xlabel("kimono frame")
    ax.set_ylabel("σ (mm)")
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3)
    bx = fig.add_subplot(1, 2, 2)
    with np.errstate(all="ignore"):
        bx.bar(np.arange(len(cols)), np.nanmedian(sig, axis=0))
    bx.set_xticks(np.arange(len(cols)), list(hidden), rotation=70, fontsize=6)
    bx.set_ylabel("median σ (mm)")
    bx.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return figure_png(fig)


def status_figure(frames: np.ndarray, flags: dict[str, np.ndarray]) -> bytes:
    """One row per flag (e.g. infeasible, visible joint missing), a mark at every flagged frame."""
    fig, ax = _new_figure(9.0, 0.5 + 0.45 * max(1, len(flags)))
    for row, (name, mask) in enumerate(flags.items()):
        mask = np.asarray(mask, bool)
        ax.scatter(frames[mask], np.full(int(mask.sum()), row), marker="|", s=120, color="tab:red")
        ax.text(frames[0] if len(frames) else 0, row + 0.3, f"{name}: {int(mask.sum())} of {mask.size}", fontsize=7)
    ax.set_yticks(range(len(flags)))
    ax.set_yticklabels(list(flags), fontsize=8)
    ax.set_ylim(-0.6, len(flags) - 0.2)
    if len(frames):
        ax.set_xlim(frames[0] - 1, frames[-1] + 1)
    ax.set_xlabel("kimono frame")
    return figure_png(fig)


def per_joint_figure(per_joint_mm: dict[str, float], baseline_mm: dict[str, float] | None = None) -> bytes:
    """Mean 3D error per hidden joint (mm): reconstruction vs the copy baseline."""
    names = list(per_joint_mm)
    fig, ax = _new_figure(9.0, 3.8)
    x = np.arange(len(names))
    w = 0.4 if baseline_mm else 0.8
    ax.bar(x - (w / 2 if baseline_mm else 0), [per_joint_mm[n] for n in names], w, label="reconstruction (IK)",
           color="tab:red")
    if baseline_mm:
        ax.bar(x + w / 2, [baseline_mm.get(n, np.nan) for n in names], w, label="copy baseline (§7.1)",
               color="0.6")
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("mean error (mm)")
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return figure_png(fig)


#: Shading colours of flag kinds on the per-frame plots.
_FLAG_COLOURS = ("tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def frame_error_figure(frames: np.ndarray, value: np.ndarray, ylabel: str, *, baseline: np.ndarray | None = None,
                       baseline_label: str = "", value_label: str = "reconstruction",
                       worst: Sequence[int] = (), flags: dict[str, np.ndarray] | None = None) -> bytes:
    """A per-frame line (``value``), an optional baseline, the ``worst`` frame indices marked, and
    every flag kind shaded as spans of frames (legend names each kind and its frame count)."""
    from matching.diagnostics import flag_ranges

    fig, ax = _new_figure(9.5, 3.8)
    frames = np.asarray(frames)
    for k, (name, mask) in enumerate((flags or {}).items()):
        mask = np.asarray(mask, bool)
        for n, (a, b) in enumerate(flag_ranges(mask)):
            lo, hi = frames[a] - 0.5, frames[b - 1] + 0.5
            ax.axvspan(lo, hi, color=_FLAG_COLOURS[k % len(_FLAG_COLOURS)], alpha=0.25, lw=0,
                       label=f"{name} ({int(mask.sum())} frames)" if n == 0 else None)
    if baseline is not None:
        ax.plot(frames, baseline, color="0.55", lw=1.0, label=baseline_label)
    ax.plot(frames, value, color="tab:red", lw=1.2, label=value_label)
    w = [int(i) for i in worst]
    if w:
        ax.scatter(frames[w], np.asarray(value)[w], color="black", s=28, zorder=4, label="worst frames (pictured)")
        for i in w:
            ax.annotate(str(int(frames[i])), (frames[i], value[i]), textcoords="offset points", xytext=(0, 6),
                        ha="center", fontsize=8)
    ax.set_xlabel("kimono frame", fontsize=9)
    ax.set_ylabel(ylabel, fontsize=9)
    shown = np.concatenate([np.asarray(value, float).ravel()] + ([np.asarray(baseline, float).ravel()]
                                                                  if baseline is not None else []))
    finite = shown[np.isfinite(shown)]
    if finite.size:
        ax.set_ylim(0, float(np.max(finite)) * 1.15 + 1e-9)
    ax.legend(fontsize=8, loc="upper left", framealpha=0.9)
    ax.grid(alpha=0.3)
    return figure_png(fig)


def worst_frames(score: np.ndarray, count: int, min_gap: int) -> list[int]:
    """Indices of the ``count`` highest finite scores, at least ``min_gap`` indices apart (one
    frame per bad moment, not ten neighbours of the same one), highest first."""
    s = np.asarray(score, float)
    order = [int(i) for i in np.argsort(-np.where(np.isfinite(s), s, -np.inf)) if np.isfinite(s[i])]
    out: list[int] = []
    for i in order:
        if all(abs(i - j) >= min_gap for j in out):
            out.append(i)
        if len(out) == count:
            break
    return out


def _body_axes(x: np.ndarray, joints: Sequence[str],
               across: Sequence[tuple[str, str]]) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal lateral (to the body's left) and forward unit vectors of a pose (Z up).

    The lateral vector is ``(X_l − X_r)`` with its Z part removed, normalised, for the first
    ``(left, right)`` pair of ``across`` present and finite in ``x`` (``(J, 3)`` mm named
    ``joints``), else world X; forward is ``lateral × e_z``.
    """
    idx = {j: i for i, j in enumerate(joints)}
    lat = np.array([1.0, 0.0, 0.0])
    for a, b in across:
        if a in idx and b in idx:
            v = x[idx[a]] - x[idx[b]]
            v[2] = 0.0
            if np.all(np.isfinite(v)) and np.linalg.norm(v) > 1e-6:
                lat = v / np.linalg.norm(v)
                break
    fwd = np.cross(lat, [0.0, 0.0, 1.0])
    return lat, fwd


def stick_figure(title: str, layers: Sequence[tuple[np.ndarray, str, str, str]], joints: Sequence[str],
                 edges: Sequence[tuple[int, int]], across: Sequence[tuple[str, str]] = ()) -> bytes:
    """One frame as stick figures, front and side views of the body (the first layer's facing).

    ``layers`` are ``(positions (J, 3) mm, colour, line style, label)``; all views share the
    first layer's root as origin and one scale (mm). ``across``: ``(left, right)`` joint pairs
    giving the body's lateral axis, tried in order (:func:`_body_axes`; the rig's
    :meth:`wasou_ik.roles.BodyRoles.across`).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 3.9), dpi=90)
    axes = [fig.add_subplot(1, 2, k + 1) for k in range(2)]
    ref = np.asarray(layers[0][0], float)
    lat, fwd = _body_axes(ref, joints, across)
    origin = np.nanmean(ref, axis=0)
    for ax, (axis, name) in zip(axes, ((-lat, "front view (body's right to the left)"), (fwd, "side view (facing right)"))):
        for pos, colour, style, label in layers:
            p = np.asarray(pos, float) - origin
            u, v = p @ axis, p[:, 2]
            for n, (a, b) in enumerate(edges):
                ax.plot([u[a], u[b]], [v[a], v[b]], style, color=colour, lw=1.6, label=label if n == 0 else None)
            ax.plot(u, v, "o", color=colour, ms=2.5)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(name, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("height about the body centre (mm)", fontsize=8)
    axes[1].legend(fontsize=7, loc="lower right", framealpha=0.9)
    fig.suptitle(title, fontsize=9)
    return figure_png(fig)


@dataclass(frozen=True)
class ReportSection:
    """A titled block of the page: a paragraph and/or a figure."""

    title: str
    text: str = ""
    png: bytes | None = None
    images: tuple[tuple[str, bytes], ...] = ()
    table: tuple[tuple[str, ...], ...] = ()

    @property
    def slug(self) -> str:
        """The section's HTML ``id`` (lower case, words joined by ``-``)."""
        return "-".join("".join(c if c.isalnum() else " " for c in self.title.lower()).split())


@dataclass(frozen=True)
class ReportPage:
    """Everything the HTML page shows; a summary row is ``(label, value)`` or ``(label, value,
    what counts as good)``."""

    title: str
    summary_rows: tuple[tuple[str, ...], ...]
    sections: tuple[ReportSection, ...] = field(default_factory=tuple)


def _img(png: bytes, alt: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def render_html(page: ReportPage) -> str:
    """The page as one self-contained HTML document (no external resources)."""
    rows = "\n".join("<tr><th>" + html.escape(r[0]) + "</th>" + "".join(f"<td>{html.escape(c)}</td>" for c in r[1:2])
                     + "".join(f'<td class="good">{html.escape(c)}</td>' for c in r[2:3])
                     + "<td></td>" * (3 - len(r[:3])) + "</tr>" for r in page.summary_rows)
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(page.title)}</title>",
        "<style>body{font-family:sans-serif;max-width:1180px;margin:1em auto;padding:0 1em;color:#222}"
        "h1{font-size:1.5em}h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}"
        "table{border-collapse:collapse}th,td{padding:2px 10px;text-align:left;border-bottom:1px solid #eee;"
        "font-size:.9em;vertical-align:top}th{color:#555;font-weight:normal}td.good{color:#2a6b2a}"
        "img{max-width:100%}"
        ".overlays{display:flex;flex-wrap:wrap;gap:8px}.overlays figure{margin:0;width:48%}"
        "figcaption{font-size:.8em;color:#555}</style></head><body>",
        f"<h1>{html.escape(page.title)}</h1>",
        f'<section id="summary"><table><tr><th>figure</th><th>value</th><th>what counts as good</th></tr>{rows}'
        "</table></section>",
    ]
    for sec in page.sections:
        parts.append(f'<section id="{sec.slug}"><h2>{html.escape(sec.title)}</h2>')
        if sec.text:
            parts.append(f"<p>{html.escape(sec.text)}</p>")
        if sec.png is not None:
            parts.append(_img(sec.png, sec.title))
        if sec.table:
            head, *body = sec.table
            parts.append("<table><tr>" + "".join(f"<th>{html.escape(c)}</th>" for c in head) + "</tr>"
                         + "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in body)
                         + "</table>")
        if sec.images:
            parts.append('<div class="overlays">')
            for caption, png in sec.images:
                parts.append(f"<figure>{_img(png, caption)}<figcaption>{html.escape(caption)}</figcaption></figure>")
            parts.append("</div>")
        parts.append("</section>")
    parts.append("</body></html>")
    return "\n".join(parts)


# ---------------------------------------------------------------------------------------- the run page
def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.0f}"
    if v is None:
        return "n/a"
    return str(v)


def _flag_text(flags: dict) -> str:
    """The matching's flagged kimono frames (count, kinds, first ranges), shaded in the time map."""
    if not flags.get("count"):
        return "none flagged"
    kinds = ", ".join(f"{n} {k}" for k, n in flags.get("by_kind", {}).items() if n)
    ranges = " ".join(f"{a}–{b}" for a, b in flags.get("ranges", [])[:6])
    return f"{flags['count']} kimono frames ({kinds}): {ranges}" + (" …" if len(flags.get("ranges", [])) > 6 else "")


def _handedness_text(h: dict) -> str:
    """The matching's mirror test (:mod:`matching.handedness`): the side and how sure."""
    if h.get("ratio") is None:
        return "not tested"
    side = "mirror image of the suit take" if h.get("mirrored") else "as recorded"
    how = "" if h.get("setting", "test") == "test" else f" (set by the take file, mirror = {h['setting']!r})"
    return (f"{side}{how}: nearest-pose distance ratio {_fmt(h['ratio'])}, t = {_fmt(h.get('t'))}"
            + (" (unsure)" if h.get("unsure") else ""))


def summary_rows(summary: dict) -> tuple[tuple[str, ...], ...]:
    """The headline numbers of a run's ``summary.json`` as ``(label, value, what counts as good)``."""
    ik = summary.get("ik", {})
    m = summary.get("matching", {})
    d = _fmt(ik.get("d_mm"))
    energy, bound = m.get("energy", {}).get("total"), m.get("lower_bound")
    gap = ""
    if isinstance(energy, (int, float)) and isinstance(bound, (int, float)) and energy:
        gap = f" (gap {_fmt(100 * (energy - bound) / abs(energy))} %)"
    rows = [
        ("suit take", f"{summary['suit']['source']} frames {summary['suit']['frames'][0]}–{summary['suit']['frames'][1]}", ""),
        ("kimono take", f"{summary['kimono']['source']} frames {summary['kimono']['frames'][0]}–"
                        f"{summary['kimono']['frames'][1]}", ""),
        ("rate", f"{summary['fps']:.5g} fps", ""),
        ("actor", str(summary.get("actor", {}).get("urdf", "")), ""),
        ("matching", f"{m.get('solver', '')}: energy {_fmt(energy)}, lower bound {_fmt(bound)}{gap}, "
                     f"{m.get('crossings')} crossings, {m.get('iterations')} iterations",
         "0 crossings; a gap under ~15 % is where the paper's 10 TRW-S sweeps leave the shared pairs (a smaller "
         "gap is not by itself a better match)"),
        ("rigid alignment", f"turn {_fmt(m.get('yaw_deg', 0.0))} deg, offset "
                            + ", ".join(f"{v:.1f}" for v in m.get("offset_mm", [])) + " mm",
         "where the two takes stand and which way the actor faces; it should be stable, not the size of a step"),
        ("handedness", _handedness_text(m.get("handedness", {})),
         "as recorded, or the mirror image (the act to the other side) with a ratio well below 1; unsure is a "
         "warning"),
        ("doubtful time map", _flag_text(m.get("flags", {})),
         "few frames; flagged ranges are shaded in the time map and their IK status is doubtful_ref"),
        ("IK", f"d = {d} mm, {ik.get('frames')} frames, "
               f"{_fmt(100 * (ik.get('visible_within_d_fraction') or 0))} % within d, "
               f"{ik.get('infeasible_frames')} infeasible, {ik.get('ik_flagged_frames')} flagged by the IK, "
               f"{ik.get('match_doubtful_frames')} with a doubtful reference",
         "100 % within d and 0 infeasible: d is a hard bound, a frame outside it was re-solved without it"),
        ("visible joints", f"median {_fmt(ik.get('visible_median_mm'))} mm, max {_fmt(ik.get('visible_max_mm'))} mm",
         f"max at most d = {d} mm; the median well below it"),
    ]
    if "time_map_error_frames" in m:
        t = m["time_map_error_frames"]
        rows.append(("time map vs truth", f"median {_fmt(t['median'])} frames, max {_fmt(t['max'])}, "
                                          f"{_fmt(100 * t['within_2'])} % within 2 frames",
                     "median under 0.5 frame and 100 % within 2 frames (the README's warp test: 0.08–0.22 frame)"))
    for w in summary.get("warnings", []):
        rows.append(("WARNING", str(w), "no warnings: each one names an assumption the run had to make"))
    gt = summary.get("ground_truth")
    if gt:
        rows.append(("occluded MPJPE", f"{_fmt(gt['occluded_mpjpe_mm'])} mm (copy baseline "
                                       f"{_fmt(gt['copy_baseline']['occluded_mpjpe_mm'])} mm, ratio "
                                       f"{_fmt(gt['ratio_to_copy'])})",
                     "a ratio to the copy baseline well under 1 (0.46 on the shared walk and sword pairs); the mm "
                     "depend on the act (49 mm walk, 92 mm sword)"))
    for name, c in summary.get("cameras", {}).items():
        rows.append((f"camera {name}", f"{c['video_frames']} video frames at {_fmt(c['video_fps'])} fps, "
                                       f"{c['labelled_keypoints']} labelled keypoints ({c['visible_keypoints']} visible)",
                     "nearly every keypoint labelled while the actor is in view; visible (v = 2) only the kimono's "
                     "visible joints not behind the body"))
    return tuple(rows)


def match_flag_masks(corr: object, frames: np.ndarray) -> dict[str, np.ndarray]:
    """The correspondence's per-frame match flags as ``{kind: (F,) bool}`` on ``frames`` (kimono
    frame numbers). ``corr.flags`` is a bit set per kimono frame (``matching.diagnostics.FLAG_NAMES``
    names the bits) or a ``{kind: mask}`` dict; none, or all clear, gives ``{}``."""
    flags = getattr(corr, "flags", None)
    kf = np.asarray(getattr(corr, "kimono_frames", []), np.int64)
    if flags is None or kf.size == 0:
        return {}
    if isinstance(flags, dict):
        items = [(str(k), np.asarray(v, bool)) for k, v in flags.items()]
    else:
        bits = np.asarray(flags).astype(np.int64)
        from matching.diagnostics import FLAG_NAMES

        items = [(str(name), (bits & int(bit)) != 0) for bit, name in FLAG_NAMES.items()]
    row = {int(f): i for i, f in enumerate(kf)}
    idx = np.array([row.get(int(f), -1) for f in np.asarray(frames)], np.int64)
    out = {}
    for name, mask in items:
        if mask.shape != kf.shape:
            continue
        m = np.where(idx >= 0, mask[np.clip(idx, 0, None)], False)
        if m.any():
            out[name] = m
    return out


def _hidden_sigma(rec: Reconstruction, hidden: Sequence[int]) -> np.ndarray | None:
    """``(F,)`` mean σ (mm) of the hidden joints when the reconstruction carries ``sigma_mm``."""
    sigma = getattr(rec, "sigma_mm", None)
    if sigma is None:
        return None
    sig = np.asarray(sigma, float)
    if sig.ndim != 2 or sig.shape[0] != rec.n_frames:
        return None
    cols = list(hidden) if sig.shape[1] == len(rec.joints) else list(range(sig.shape[1]))
    with np.errstate(all="ignore"):
        out = np.nanmean(sig[:, cols], axis=1)
    return out if np.isfinite(out).any() else None


def _mean_joint_error(a: np.ndarray, b: np.ndarray, cols: Sequence[int]) -> np.ndarray:
    """``(F,)`` mean distance (mm) over joints ``cols`` present in both (NaN when none)."""
    d = np.linalg.norm(np.asarray(a, float)[:, cols] - np.asarray(b, float)[:, cols], axis=-1)
    with np.errstate(all="ignore"):
        return np.nanmean(d, axis=1)


def bad_frame_sections(rec: Reconstruction, edges: Sequence[tuple[int, int]], hidden: Sequence[str], *,
                       truth_mm: np.ndarray | None = None, suit_mm: np.ndarray | None = None,
                       match_flags: dict[str, np.ndarray] | None = None, pictures: int = 3,
                       listed: int = 8, rig: Rig | None = None) -> list[ReportSection]:
    """*Where the take is bad*: the per-frame plot, the worst frames as a table and as pictures.

    ``rig`` (default :data:`wasou_ik.rig.DEFAULT_RIG`) is the reconstruction's rig: the pictures
    face the body by its shoulders or hip sockets (:meth:`wasou_ik.roles.BodyRoles.across`).

    The score of a frame is its hidden joints' mean error against ``truth_mm`` (the reconstruction's
    frames, ``(F, J, 3)``) when given, otherwise the hidden joints' mean σ (``rec.sigma_mm``), otherwise the
    largest visible-joint distance from its measurement. Frames the IK flagged and the
    ``match_flags`` (kind → ``(F,)`` bool) are shaded on the plot and listed in the table.
    """
    frames = np.asarray(rec.frames)
    cols = [rec.joints.index(j) for j in hidden if j in rec.joints]
    pos = np.asarray(rec.positions, float)
    flags: dict[str, np.ndarray] = {}
    for name, mask in (match_flags or {}).items():
        mask = np.asarray(mask, bool)
        if mask.shape == frames.shape and mask.any():
            flags[f"match: {name}"] = mask
    if np.asarray(rec.ik_flagged).any():
        flags["IK flagged"] = np.asarray(rec.ik_flagged, bool)
    baseline = None
    sigma = _hidden_sigma(rec, cols)
    if truth_mm is not None:
        score = _mean_joint_error(pos, truth_mm, cols)
        if suit_mm is not None:
            baseline = _mean_joint_error(suit_mm, truth_mm, cols)
        what, ylabel = "hidden-joint error against ground truth", "hidden joints, mean error (mm)"
        text = ("Mean 3D error of the joints the kimono hides, per kimono frame, against the second take's own "
                "(hidden) measurement; grey: the copy baseline (the matched suit pose, §7.1). Good: the red line "
                "under the grey one nearly everywhere and no isolated peaks; a peak is a frame to look at (or to "
                "drop from the training data).")
    elif sigma is not None:
        score = sigma
        what, ylabel = "hidden joints' mean σ (no ground truth)", "hidden joints, mean σ (mm)"
        text = ("No ground truth: the pose model's predictive σ of the hidden joints, per kimono frame. Good: flat "
                "and low; a rise marks poses the suit take did not show, where the reconstruction is least sure.")
    else:
        err = np.asarray(rec.visible_error_mm, float)
        with np.errstate(all="ignore"):
            score = np.nanmax(np.where(np.isfinite(err), err, -np.inf), axis=1)
        score = np.where(np.isfinite(score), score, np.nan)
        what, ylabel = "largest visible-joint distance (no ground truth, no σ)", "visible joints, max distance (mm)"
        text = (f"No ground truth and no σ: the only per-frame evidence is how far the visible joints are from "
                f"their measurement. Good: under d = {rec.d_mm:g} mm everywhere.")
    gap = max(1, int(round(0.5 * float(rec.fps))))  # one frame per half second
    worst = worst_frames(score, listed, gap)
    shaded = " Shaded: " + ", ".join(f"{k} ({int(v.sum())} frames)" for k, v in flags.items()) + "." if flags else \
        " No frame was flagged by the matching or the IK."
    sections = [ReportSection("Where the take is bad", text + shaded,
                              frame_error_figure(frames, score, ylabel, baseline=baseline,
                                                 baseline_label="copy baseline (§7.1)", worst=worst[:pictures],
                                                 flags=flags))]
    if not worst:
        return sections
    status_names = rec.status_names()
    head = ("kimono frame", what) + (("copy baseline (mm)",) if baseline is not None else ()) + ("IK status", "flags")
    rows: list[tuple[str, ...]] = [head]
    for i in worst:
        f = [k for k, v in flags.items() if v[i]]
        rows.append((str(int(frames[i])), f"{score[i]:.1f}") + ((f"{baseline[i]:.1f}",) if baseline is not None else ())
                    + (status_names[i], ", ".join(f) or "none"))
    from .rig import load_rig
    from .roles import body_roles

    across = body_roles(rig or load_rig()).across()
    pics = []
    for i in worst[:pictures]:
        layers = [(pos[i], "tab:red", "-", "reconstruction")]
        if suit_mm is not None:
            layers.append((np.asarray(suit_mm)[i], "tab:green", "-", "suit (matched time)"))
        if truth_mm is not None:
            layers.append((np.asarray(truth_mm)[i], "black", "--", "truth"))
        caption = f"kimono frame {int(frames[i])}: {what} {score[i]:.1f} mm"
        pics.append((caption, stick_figure(caption, layers, rec.joints, edges, across)))
    sections.append(ReportSection(f"Worst {len(worst)} frames",
                                  f"The frames with the highest {what}, at least half a second apart, worst first; "
                                  f"the first {len(pics)} drawn below (red reconstruction, green the suit pose at the "
                                  "matched time" + (", black dashed the truth" if truth_mm is not None else "") + ").",
                                  table=tuple(rows), images=tuple(pics)))
    return sections


def build_report(rec: Reconstruction, summary: dict, figures: Sequence[ReportSection] = (),
                 overlay_pngs: Sequence[tuple[str, bytes]] = (), *, edges: Sequence[tuple[int, int]] = (),
                 hidden: Sequence[str] = (), truth_mm: np.ndarray | None = None, suit_mm: np.ndarray | None = None,
                 match_flags: dict[str, np.ndarray] | None = None, rig: Rig | None = None) -> str:
    """The run's HTML page: the summary table, *where the take is bad* (:func:`bad_frame_sections`,
    when ``edges`` are given; ``rig`` the reconstruction's rig), the pre-drawn ``figures`` (the
    correspondence and time map sections), the IK figures drawn from ``rec`` (a
    :class:`wasou_ik.ik.Reconstruction`), the ground-truth comparison from ``summary`` and the overlays."""
    sections: list[ReportSection] = []
    if edges:
        sections += bad_frame_sections(rec, edges, hidden, truth_mm=truth_mm, suit_mm=suit_mm,
                                       match_flags=match_flags, rig=rig)
    sections += list(figures)
    frames = np.asarray(rec.frames)
    sections.append(ReportSection(
        "Visible joints against d", "Distance of each reconstructed visible joint from its kimono measurement "
        f"per frame; the hard bound d = {rec.d_mm:g} mm (§7.2). Frames above d are flagged, never clipped.",
        visible_error_figure(frames, rec.visible_error_mm, rec.d_mm, rec.visible_joints)))
    status = np.asarray(rec.status)
    from .ik.result import STATUS_LEGEND

    flags = {name: status == code for code, name in STATUS_LEGEND.items() if code != 0}
    counts = {k: int(v.sum()) for k, v in flags.items()}
    if any(counts.values()):
        sections.append(ReportSection("Flagged frames", "Frames the IK flagged, by reason (infeasible: the bound "
                                      "could not be met and the frame was re-solved without it). Good: none.",
                                      status_figure(frames, {k: v for k, v in flags.items() if counts[k]})))
    else:
        sections.append(ReportSection("Flagged frames", f"None of the {len(frames)} frames was flagged by the IK: "
                                      "every frame was solved with every present visible joint within d."))
    sigma = getattr(rec, "sigma_mm", None)
    if sigma is not None:
        hidden = [j for j in rec.joints if j not in rec.visible_joints]
        sections.append(ReportSection(
            "Uncertainty of the hidden joints", "σ (mm) of every reconstructed hidden joint: the pose model of "
            "the actor learned on the suit take fused with the matched suit pose (ik/prior_term.py); "
            "on the five shared pairs 86-100 % of the hidden-joint errors fall below 2σ (scripts/bench_accuracy.py). "
            "Also in reconstruction.npz (sigma_mm), reconstruction.csv (<joint>_sigma_mm) and the COCO keypoint_scores.",
            sigma_figure(frames, sigma, rec.joints, hidden)))
    gt = summary.get("ground_truth")
    if gt:
        sections.append(ReportSection(
            "Hidden joints against ground truth",
            "Mean 3D error of every joint the kimono hides, against the second take's own (hidden) measurement: "
            "the reconstruction and the copy baseline (the matched suit pose with the reference joints aligned). "
            "Good: every red bar well under its grey one.",
            per_joint_figure(gt["per_joint_mm"], gt["copy_baseline"]["per_joint_mm"])))
    if overlay_pngs:
        sections.append(ReportSection("Overlays (Fig. 9)", "Suit pose at the matched time (green), "
                                      "reconstruction (red), measured visible joints (blue).",
                                      images=tuple(overlay_pngs)))
    return render_html(ReportPage(f"wasou-ik report: {summary['name']}", summary_rows(summary), tuple(sections)))
