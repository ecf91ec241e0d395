"""Argument helpers shared by the ``wasou-ik`` subcommands (not a subcommand itself)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from ..errors import InputError

if TYPE_CHECKING:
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


def existing_file(path: str | Path) -> Path:
    """``path`` as a :class:`Path`; an :class:`InputError` when it is not a file."""
    p = Path(path)
    if not p.is_file():
        raise InputError(p, "path", "no such file")
    return p


def add_take_arguments(parser: argparse.ArgumentParser) -> None:
    """Options shared by ``inspect``, ``convert`` and ``urdf`` for reading a take (see :func:`read_take`)."""
    parser.add_argument("--rig", default=None, help="rig name or TOML path (default paper25)")
    parser.add_argument("--map", dest="name_map", default=None,
                        help="name map: shipped name (cmu, iclone, plug-in-gait), TOML path, or 'none' for "
                             "the file's own names (default: recognised from the file)")
    parser.add_argument("--unit", default=None, help="length unit when the file does not state it (mm, cm, m, in, cmu)")
    parser.add_argument("--up-axis", default=None, choices=("x", "y", "z"), help="the file's up axis (override)")


def read_take(args: argparse.Namespace, fps: float | None = None) -> Take:
    """The take named by ``args.file`` with the options of :func:`add_take_arguments`."""
    from ..io import load_take

    return load_take(args.file, rig=args.rig, name_map=args.name_map, unit=args.unit, fps=fps, up_axis=args.up_axis)
