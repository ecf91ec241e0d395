"""Exceptions of wasou-ik.

Every error that reaches a user names *where* (a file, or the argument), *what* (the field) and
*why* (the problem), so that the command-line front end can print it as one line::

    wasou-ik: error: takes/131_01.bvh: Frames: header says 994 frames, data has 990 rows

Library code raises these; it never prints. The CLI maps :class:`InputError` (bad input, detected
before any output is written) to exit status 2 and every other :class:`WasouError` to 1.
"""

from __future__ import annotations

from pathlib import Path


class WasouError(Exception):
    """Base class of every error raised on purpose by wasou-ik (and by ``matching``)."""


class InputError(WasouError, ValueError):
    """Bad input: a file, a field in it, or an argument that cannot be used.

    Parameters
    ----------
    source:
        The file (or the argument / object name) the problem is in.
    field:
        The field, key, column or parameter that is wrong.
    problem:
        What is wrong with it, and where possible what would be right.
    """

    def __init__(self, source: str | Path, field: str, problem: str) -> None:
        self.source = str(source)
        self.field = field
        self.problem = problem
        super().__init__(f"{self.source}: {field}: {problem}")


class RigMismatchError(InputError):
    """A take, map or URDF does not cover the joints a rig needs."""


class UnitError(InputError):
    """Lengths are implausible for the declared unit, or the unit is unknown."""


class SolverError(WasouError):
    """A numerical solver failed in a way that cannot be flagged per frame."""
