"""Every Python source of the project compiles with warnings as errors.

A docstring with LaTeX in a plain string (``"\\overline"`` written with one backslash) is an
invalid escape sequence: Python 3.11 warns once at import and a later Python refuses it; with
warnings as errors (as a test may set them) the import itself fails. Session 15 landed one such
docstring in ``wasou_ik/ik/prior_term.py``; this check would have caught it."""

import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = sorted(p for d in ("wasou_ik", "matching", "scripts", "tests") for p in (ROOT / d).rglob("*.py"))


def test_every_source_compiles_without_warnings():
    assert len(SOURCES) > 100
    bad = []
    for path in SOURCES:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            try:
                compile(path.read_text(encoding="utf-8"), str(path), "exec")
            except (SyntaxError, SyntaxWarning, DeprecationWarning) as exc:
                bad.append(f"{path.relative_to(ROOT)}: {exc}")
    assert not bad, "\n".join(bad)
