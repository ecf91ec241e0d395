"""The one rule for the project's data tables: a shipped TOML by name, or a TOML file by path.

Rigs (``data/rigs``), name maps (``data/maps``) and joint sets (``data/joint_sets``) are all read
the same way: a name with no ``.toml`` suffix that is not an existing file is looked up among the
shipped tables of that kind; anything else is a file. Parse errors name the file (or
``kind:name``), the field ``toml`` and the parser's message.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .errors import InputError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


@dataclass(frozen=True)
class TableKind:
    """One kind of data table: its package folder and how errors name it.

    ``folder``: the folder under ``wasou_ik/data``; ``prefix``: the source of a shipped table
    (``prefix:name``); ``field``: the field a missing file is reported under; ``what``: the words
    for an unknown name (``unknown <what> 'x'``); ``unknown_source`` / ``unknown_field``: where an
    unknown name is reported."""

    folder: str
    prefix: str
    field: str
    what: str
    unknown_source: str
    unknown_field: str


def shipped(kind: TableKind) -> tuple[str, ...]:
    """Names of the tables of ``kind`` shipped with wasou-ik (sorted)."""
    folder = resources.files("wasou_ik") / "data" / kind.folder
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def parse_toml(text: str, source: str) -> dict:
    """``text`` parsed as TOML; a :class:`InputError` on ``source``'s ``toml`` field when it is not TOML."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "toml", str(exc)) from None


def read_toml_file(path: str | Path, field: str) -> dict:
    """The parsed TOML file at ``path`` (the one rule of every TOML file wasou-ik reads): a
    :class:`InputError` ``path: field: file not found`` when it is not a file, ``path: toml: …``
    when it is not UTF-8 TOML."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, field, "file not found")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(path, "toml", str(exc)) from None
    return parse_toml(text, str(path))


def read_table(name_or_path: str | Path, kind: TableKind) -> tuple[dict, str]:
    """The parsed TOML of a shipped table by name or of a file by path, and its source label."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return read_toml_file(path, kind.field), str(path)
    name = str(name_or_path)
    res = resources.files("wasou_ik") / "data" / kind.folder / f"{name}.toml"
    if not res.is_file():
        raise InputError(kind.unknown_source, kind.unknown_field,
                         f"unknown {kind.what} {name!r}; shipped: {', '.join(shipped(kind))}, or give a .toml path")
    source = f"{kind.prefix}:{name}"
    return parse_toml(res.read_text(encoding="utf-8"), source), source
