"""Argument helpers shared by the ``wasou-ik`` subcommands (not a subcommand itself)."""

from __future__ import annotations

import argparse
import re
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:
    from ..steps import TakeOptions
    from ..take import Take


def parse_frame_range(text: str | None, option: str, field: str | None = None) -> tuple[int | None, int | None] | None:
    """``"a:b"`` → ``(a, b)`` (file frame numbers, ``b`` exclusive; an empty side is ``None``).

    ``None`` or ``""`` (option not given) → ``None``. Anything else than two integers (or empty
    sides) around one colon is an :class:`InputError` naming ``option`` (and ``field``, default
    ``option``).
    """
    if not text:
        return None
    try:
        a, b = text.split(":")
        return (int(a) if a.strip() else None), (int(b) if b.strip() else None)
    except ValueError:
        raise InputError(option, field or option, f"expected A:B with integer frame numbers, got {text!r}") from None


def help_text(doc: str | None, paragraph: int | None = None) -> str | None:
    """A module docstring as plain text for ``--help``: reST markup removed (````x```` → x,
    ``:mod:`a.b``` → a.b, ``text::`` → ``text:``, a lone ``::`` line dropped); ``paragraph`` picks
    one paragraph."""
    if not doc:
        return None
    if paragraph is not None:
        parts = doc.split("\n\n")
        doc = parts[paragraph] if paragraph < len(parts) else doc
    doc = re.sub(r":[a-z]+:`~?([^`]+)`", r"\1", doc)
    doc = re.sub(r"(?m)^[ \t]*::[ \t]*\n", "", doc)  # a paragraph that is only "::" introduces a literal block
    doc = doc.replace("``", "").replace("::\n", ":\n")
    return re.sub(r"\n{3,}", "\n\n", doc)


def existing_file(path: str | Path) -> Path:
    """``path`` as a :class:`Path`; an :class:`InputError` when it is not a file."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "path", "no such file")
    return p


def add_take_arguments(parser: argparse.ArgumentParser, fps: bool = True) -> None:
    """The one set of take options, on every command that reads a take (see :func:`take_options`).

    For commands reading two takes (``match``, ``evaluate``) they apply to both; a take file
    (``wasou-ik run``) sets them per take (``[suit]`` / ``[kimono]``).
    """
    parser.add_argument("--rig", default=None, help="rig name or TOML path (default paper25)")
    parser.add_argument("--map", dest="name_map", default=None,
                        help="name map: shipped name (cmu, iclone, plug-in-gait), TOML path, or 'none' for "
                             "the file's own names (default: recognised from the file)")
    parser.add_argument("--unit", default=None, help="length unit when the file does not state it (mm, cm, m, in, cmu)")
    parser.add_argument("--up-axis", default=None, choices=("x", "y", "z"), help="the file's up axis (override)")
    if fps:
        parser.add_argument("--fps", type=float, default=None, help="frame rate of the file when it does not state it")


def add_gap_arguments(parser: argparse.ArgumentParser) -> None:
    """The take file's ``[gaps]`` settings as options (same names, same defaults: ``wasou_ik.config.GapsSection``)."""
    from ..config import GapsSection

    d = GapsSection()
    parser.add_argument("--spline-max-frames", type=int, default=d.spline_max_frames, metavar="N",
                        help="[gaps] fill gaps of the visible joints up to N frames by spline, each filled sample a "
                             "soft target with its cross-validated sigma; 0 = none (default %(default)s)")
    parser.add_argument("--pattern-max-frames", type=int, default=d.pattern_max_frames, metavar="N",
                        help="[gaps] longer gaps up to N frames from the matched suit motion; 0 = none "
                             "(default %(default)s)")


def gap_limits(args: argparse.Namespace):
    """The :class:`~wasou_ik.gap_filling.GapLimits` of :func:`add_gap_arguments` (``None`` = no filling)."""
    from ..gap_filling import GapLimits

    for opt in ("spline_max_frames", "pattern_max_frames"):
        if getattr(args, opt) < 0:
            raise InputError("--" + opt.replace("_", "-"), opt, f"must be >= 0 frames, got {getattr(args, opt)}")
    if not args.spline_max_frames and not args.pattern_max_frames:
        return None
    return GapLimits(args.spline_max_frames, args.pattern_max_frames)


def take_options(args: argparse.Namespace, frames: str | None = None, option: str = "--frames",
                 drop_tpose: bool = True) -> TakeOptions:
    """The :class:`~wasou_ik.steps.TakeOptions` of :func:`add_take_arguments` (+ a crop ``A:B``)."""
    from ..steps import TakeOptions

    fps = getattr(args, "fps", None)
    if fps is not None and not fps > 0:
        raise InputError("--fps", "fps", f"must be > 0, got {fps}")
    return TakeOptions(name_map=args.name_map, unit=args.unit, up_axis=args.up_axis, fps=fps,
                       frames=parse_frame_range(frames, option), drop_tpose=drop_tpose)


def read_take(args: argparse.Namespace, path: str | Path | None = None, frames: str | None = None,
              option: str = "--frames", drop_tpose: bool = False) -> Take:
    """The take at ``path`` (default ``args.file``) on ``args.rig`` with the take options: the one
    loading step (:func:`wasou_ik.steps.load_side`; ``drop_tpose`` drops a detected leading
    T-pose when no crop ``frames`` is given)."""
    from ..steps import load_side

    return load_side(path if path is not None else args.file, args.rig, take_options(args, frames, option, drop_tpose))
