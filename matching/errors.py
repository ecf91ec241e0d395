"""Errors of the matching package (standalone: it does not import wasou_ik).

A :class:`MatchingInputError` names *where* (the argument or take), *what* (the field) and *why*
(the problem), with the message shape ``"source: field: problem"`` that wasou-ik's command line
prints as one line. It subclasses :class:`ValueError`, so callers that do not know this package
still catch it as bad input.
"""

from __future__ import annotations


class MatchingInputError(ValueError):
    """Bad input to :func:`matching.match`: shapes, joints, crops, weights, anchors."""

    def __init__(self, source: str, field: str, problem: str) -> None:
        self.source = str(source)
        self.field = field
        self.problem = problem
        super().__init__(f"{self.source}: {field}: {problem}")
