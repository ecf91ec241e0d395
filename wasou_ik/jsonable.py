"""The one rule that turns results into JSON-ready data (``summary.json``, ``--json``, NPZ metadata).

:func:`jsonable` maps, recursively:

* mappings to ``dict`` with ``str`` keys, lists, tuples and numpy arrays to lists;
* numpy integers and booleans to ``int`` and ``bool``;
* floats (Python or numpy) to ``float``, with NaN and ±inf as ``None`` (JSON has neither: a
  missing or undefined value is ``null``, never ``NaN``), rounded to ``ndigits`` decimals
  when given (``summary.json`` uses 3: micrometres for millimetres);
* objects with an ``as_dict()`` method (the typed results) to their dict, then as above.

Everything else (str, int, bool, None) is kept.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np


def jsonable(obj: object, ndigits: int | None = None) -> object:
    """``obj`` as JSON-ready data (see the module docstring); ``ndigits`` rounds every float."""
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v, ndigits) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v, ndigits) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist(), ndigits)
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        if not math.isfinite(x):
            return None
        return round(x, ndigits) if ndigits is not None else x
    as_dict = getattr(obj, "as_dict", None)
    if callable(as_dict) and not isinstance(obj, type):
        return jsonable(as_dict(), ndigits)
    return obj
