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


def read_table(name_or_path: str | Path, kind: TableKind) -> tuple[dict, str]:
    """The parsed TOML of a shipped table by name or of a file by path, and its source label."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise InputError(path, kind.field, "file not found")
        text, source = path.read_text(encoding="utf-8"), str(path)
    else:
        name = str(name_or_path)
        res = resources.files("wasou_ik") / "data" / kind.folder / f"{name}.toml"
        if not res.is_file():
            raise InputError(kind.unknown_source, kind.unknown_field,
                             f"unknown {kind.what} {name!r}; shipped: {', '.join(shipped(kind))}, or give a .toml path")
        text, source = res.read_text(encoding="utf-8"), f"{kind.prefix}:{name}"
    try:
        return tomllib.loads(text), source
    except tomllib.TOMLDecodeError as exc:
        raise InputError(source, "toml", str(exc)) from None
