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


@dataclass(frozen=True)
class ReportSection:
    """A titled block of the page: a paragraph and/or a figure."""

    title: str
    text: str = ""
    png: bytes | None = None
    images: tuple[tuple[str, bytes], ...] = ()


@dataclass(frozen=True)
class ReportPage:
    """Everything the HTML page shows."""

    title: str
    summary_rows: tuple[tuple[str, str], ...]
    sections: tuple[ReportSection, ...] = field(default_factory=tuple)


def _img(png: bytes, alt: str) -> str:
    data = base64.b64encode(png).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def render_html(page: ReportPage) -> str:
    """The page as one self-contained HTML document (no external resources)."""
    rows = "\n".join(f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in page.summary_rows)
    parts = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(page.title)}</title>",
        "<style>body{font-family:sans-serif;max-width:1180px;margin:1em auto;padding:0 1em;color:#222}"
        "h1{font-size:1.5em}h2{font-size:1.15em;margin-top:1.6em;border-bottom:1px solid #ccc}"
        "table{border-collapse:collapse}th,td{padding:2px 10px;text-align:left;border-bottom:1px solid #eee;"
        "font-size:.9em}th{color:#555;font-weight:normal}img{max-width:100%}"
        ".overlays{display:flex;flex-wrap:wrap;gap:8px}.overlays figure{margin:0;width:48%}"
        "figcaption{font-size:.8em;color:#555}</style></head><body>",
        f"<h1>{html.escape(page.title)}</h1>",
        f"<table>{rows}</table>",
    ]
    for sec in page.sections:
        parts.append(f"<h2>{html.escape(sec.title)}</h2>")
        if sec.text:
            parts.append(f"<p>{html.escape(sec.text)}</p>")
        if sec.png is not None:
            parts.append(_img(sec.png, sec.title))
        if sec.images:
            parts.append('<div class="overlays">')
            for caption, png in sec.images:
                parts.append(f"<figure>{_img(png, caption)}<figcaption>{html.escape(caption)}</figcaption></figure>")
            parts.append("</div>")
    parts.append("</body></html>")
    return "\n".join(parts)


# ---------------------------------------------------------------------------------------- the run page
def _fmt(v: object) -> str:
    if isinstance(v, float):
        return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.0f}"
    if v is None:
        return "n/a"
    return str(v)


def summary_rows(summary: dict) -> tuple[tuple[str, str], ...]:
    """The headline numbers of a run's ``summary.json`` as (label, value) rows."""
    ik = summary.get("ik", {})
    m = summary.get("matching", {})
    rows = [
        ("suit take", f"{summary['suit']['source']} frames {summary['suit']['frames'][0]}–{summary['suit']['frames'][1]}"),
        ("kimono take", f"{summary['kimono']['source']} frames {summary['kimono']['frames'][0]}–"
                        f"{summary['kimono']['frames'][1]}"),
        ("rate", f"{summary['fps']:.5g} fps"),
        ("actor", str(summary.get("actor", {}).get("urdf", ""))),
        ("matching", f"{m.get('solver', '')}: energy {_fmt(m.get('energy', {}).get('total'))}, lower bound "
                     f"{_fmt(m.get('lower_bound'))}, {m.get('crossings')} crossings, {m.get('iterations')} iterations"),
        ("rigid offset (mm)", ", ".join(f"{v:.1f}" for v in m.get("offset_mm", []))),
        ("IK", f"d = {_fmt(ik.get('d_mm'))} mm, {ik.get('frames')} frames, "
               f"{_fmt(100 * (ik.get('visible_within_d_fraction') or 0))} % within d, "
               f"{ik.get('infeasible_frames')} infeasible, {ik.get('flagged_frames')} flagged"),
        ("visible joints", f"median {_fmt(ik.get('visible_median_mm'))} mm, max {_fmt(ik.get('visible_max_mm'))} mm"),
    ]
    if "time_map_error_frames" in m:
        t = m["time_map_error_frames"]
        rows.append(("time map vs truth", f"median {_fmt(t['median'])} frames, max {_fmt(t['max'])}, "
                                          f"{_fmt(100 * t['within_2'])} % within 2 frames"))
    for w in summary.get("warnings", []):
        rows.append(("WARNING", str(w)))
    gt = summary.get("ground_truth")
    if gt:
        rows.append(("occluded MPJPE", f"{_fmt(gt['occluded_mpjpe_mm'])} mm (copy baseline "
                                       f"{_fmt(gt['copy_baseline']['occluded_mpjpe_mm'])} mm, ratio "
                                       f"{_fmt(gt['ratio_to_copy'])})"))
    for name, c in summary.get("cameras", {}).items():
        rows.append((f"camera {name}", f"{c['video_frames']} video frames at {_fmt(c['video_fps'])} fps, "
                                       f"{c['labelled_keypoints']} labelled keypoints ({c['visible_keypoints']} visible)"))
    return tuple(rows)


def build_report(rec: Reconstruction, summary: dict, figures: Sequence[ReportSection] = (),
                 overlay_pngs: Sequence[tuple[str, bytes]] = ()) -> str:
    """The run's HTML page: the summary table, the pre-drawn ``figures`` (title, text, PNG: the
    correspondence and time map sections), the IK figures drawn from ``rec`` (a
    :class:`wasou_ik.ik.Reconstruction`), the ground-truth comparison from ``summary`` and the
    overlays."""
    sections = list(figures)
    frames = np.asarray(rec.frames)
    sections.append(ReportSection(
        "Visible joints against d", "Distance of each reconstructed visible joint from its kimono measurement "
        f"per frame; the hard bound d = {rec.d_mm:g} mm (§7.2). Frames above d are flagged, never clipped.",
        visible_error_figure(frames, rec.visible_error_mm, rec.d_mm, rec.visible_joints)))
    status = np.asarray(rec.status)
    from .ik.result import STATUS_LEGEND

    flags = {name: status == code for code, name in STATUS_LEGEND.items() if code != 0}
    sections.append(ReportSection("Flagged frames", "Frames the IK flagged, by reason (infeasible: the bound "
                                  "could not be met and the frame was re-solved without it).",
                                  status_figure(frames, flags)))
    for w in summary.get("warnings", []):
        rows.append(("WARNING", str(w)))
    gt = summary.get("ground_truth")
    if gt:
        sections.append(ReportSection(
            "Hidden joints against ground truth",
            "Mean 3D error of every joint the kimono hides, against the second take's own (hidden) measurement: "
            "the reconstruction and the copy baseline (the matched suit pose with the reference joints aligned).",
            per_joint_figure(gt["per_joint_mm"], gt["copy_baseline"]["per_joint_mm"])))
    if overlay_pngs:
        sections.append(ReportSection("Overlays (Fig. 9)", "Suit pose at the matched time (green), "
                                      "reconstruction (red), measured visible joints (blue).",
                                      images=tuple(overlay_pngs)))
    return render_html(ReportPage(f"wasou-ik report: {summary['name']}", summary_rows(summary), tuple(sections)))
