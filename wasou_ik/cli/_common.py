"""Argument helpers shared by the ``wasou-ik`` subcommands (not a subcommand itself)."""

from __future__ import annotations

from pathlib import Path

from ..errors import InputError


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
