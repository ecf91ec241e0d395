"""Resource limits on NPZ archives, checked from the array headers before anything is loaded.

An ``.npz`` is a zip of ``.npy`` members; each member's header states its dtype and shape, and
``numpy.load`` allocates ``prod(shape) · itemsize`` bytes before it reads a byte of data. A
crafted or corrupt archive of a few kilobytes can so ask for tens of gigabytes (an 18 GB case
was found). :func:`check_npz_limits` reads only the headers and raises :class:`InputError`
when one array exceeds :data:`MAX_ARRAY_BYTES`, all together exceed :data:`MAX_TOTAL_BYTES`,
a member holds Python objects (pickles are never loaded), or the archive has more than
:data:`MAX_MEMBERS` members.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from ..errors import InputError

#: Largest single array an NPZ input may unpack to (bytes).
MAX_ARRAY_BYTES = 2 * 2**30
#: Largest total an NPZ input may unpack to (bytes).
MAX_TOTAL_BYTES = 4 * 2**30
#: Most members an NPZ input may have.
MAX_MEMBERS = 1000


def check_npz_limits(path: str | Path) -> int:
    """Total bytes the arrays of ``path`` unpack to, or :class:`InputError` (module docstring).

    An archive that cannot be opened at all gives 0: the loader called next reports it.
    """
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as zf:
            members = [m for m in zf.infolist() if m.filename.endswith(".npy")]
            if len(members) > MAX_MEMBERS:
                raise InputError(path, "npz", f"{len(members)} arrays; at most {MAX_MEMBERS} are read")
            total = 0
            for m in members:
                with zf.open(m) as fh:
                    version = np.lib.format.read_magic(fh)
                    read = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
                        np.lib.format.read_array_header_2_0
                    shape, _, dtype = read(fh)
                key = m.filename[:-4]
                if dtype.hasobject:
                    raise InputError(path, key, "holds Python objects (pickles are never loaded)")
                n = int(np.prod(shape, dtype=object)) * dtype.itemsize
                if n > MAX_ARRAY_BYTES:
                    raise InputError(path, key, f"shape {tuple(shape)} of {dtype} unpacks to {n / 2**30:.3g} GiB; "
                                                f"at most {MAX_ARRAY_BYTES / 2**30:g} GiB per array is read")
                total += n
            if total > MAX_TOTAL_BYTES:
                raise InputError(path, "npz", f"arrays unpack to {total / 2**30:.3g} GiB; at most "
                                              f"{MAX_TOTAL_BYTES / 2**30:g} GiB is read")
            return total
    except InputError:
        raise
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, ValueError, EOFError):
        return 0  # not a readable archive: the loader that follows says so in its own words
