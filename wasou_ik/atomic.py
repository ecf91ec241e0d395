"""Outputs that appear whole or not at all, and never at the cost of the user's data.

Every file and folder wasou-ik writes goes through :func:`atomic_file` or :func:`atomic_dir`: the
content is written to a temporary sibling and moved into place only when writing finished, so a
crash, an exception or Ctrl-C leaves no half-written result behind.

Safety rules (:func:`check_output`, applied before any work and again at the final rename):

* an output may never equal or contain an input (a take, the take file, a map, a URDF, a folder
  of images), the current folder, a ``.git`` folder, or a parent of any of those, with ``force``
  or without; an output may not lie inside a ``.git`` folder either;
* an existing output is replaced only with ``force``; without it, an output that appears while
  the run works (another run finished first) is left alone and the run fails with exit 2;
* a folder output is claimed (:func:`claim_output`) for the whole run by an advisory lock on a
  hidden ``.NAME.wasou-lock`` beside it, so of two runs to one output exactly one proceeds;
* the replacement is one ``renameat2(RENAME_EXCHANGE)`` where the kernel has it, so a kill at any
  instant leaves the old output or the new one in place, never neither;
* hidden ``.NAME.wasou-PID-*`` temporaries are removed when the run ends (also on Ctrl-C and
  SIGTERM); those of a process that no longer exists are removed by the next claim;
* a read-only target, a file name or path longer than the file system allows, or less than
  :data:`MIN_FREE_BYTES` free are refused up front, and a write error during the run (disk full)
  becomes one :class:`InputError` naming the output.
"""

from __future__ import annotations

import ctypes
import errno
import fcntl
import os
import re
import shutil
import tempfile
import weakref
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator

from . import interrupts
from .errors import InputError

#: Free space the output's file system must have before a run starts (bytes).
MIN_FREE_BYTES = 16 * 2**20

#: ``errno`` values of a write that fails because of the target, not because of a bug.
_TARGET_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.ENAMETOOLONG,
                  errno.EFBIG}

_TMP_TAG = "wasou"
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100


def _umask() -> int:
    """The process umask (read without changing it for good)."""
    mask = os.umask(0)
    os.umask(mask)
    return mask


# ---------------------------------------------------------------------------------------- checks
def _real(path: str | Path) -> Path:
    """``path`` absolute with symlinks resolved (as far as it exists)."""
    return Path(os.path.realpath(os.path.abspath(os.fspath(path))))


def _is_within(inner: Path, outer: Path) -> bool:
    """Whether ``inner`` equals ``outer`` or lies below it (both resolved)."""
    return inner == outer or outer in inner.parents


def _exists(path: Path) -> bool:
    """``os.path.exists`` that says ``False`` for a name too long to look up (instead of raising)."""
    try:
        os.stat(path)
    except (OSError, ValueError):
        return False
    return True


def _existing_ancestor(path: Path) -> Path:
    p = path
    while not _exists(p) and p != p.parent:
        p = p.parent
    return p


def _find_git(root: Path, limit: int = 200_000) -> Path | None:
    """A ``.git`` entry at or below ``root`` (``root`` itself counts), or ``None``.

    Walks at most ``limit`` entries; a larger tree is reported as its root (too large to be a
    wasou-ik output, so it is refused as if it held a repository).
    """
    if root.name == ".git":
        return root
    seen = 0
    for dirpath, dirnames, filenames in os.walk(root):
        if ".git" in dirnames or ".git" in filenames:
            return Path(dirpath) / ".git"
        seen += len(dirnames) + len(filenames)
        if seen > limit:
            return root
    return None


def check_output(path: str | Path, *, inputs: Iterable[str | Path] = (), force: bool = False,
                 folder: bool = True) -> Path:
    """Refuse an output that could cost the user data or cannot be written; return it resolved.

    ``inputs`` are every file or folder the run reads (missing ones are ignored). Raises
    :class:`InputError` (source = the output) when the output equals or contains an input, the
    current folder, a ``.git`` or a parent of those; when it lies inside a ``.git``; when it
    exists and ``force`` is false; when it exists as the wrong kind (a file for a ``folder``
    output or a folder for a file); when its nearest existing parent is not a writable folder;
    when a name or the path is longer than the file system allows; or when the file system has
    less than :data:`MIN_FREE_BYTES` free. Module docstring: the rules.
    """
    shown = Path(path)
    out = _real(path)
    _check_lengths(shown, out)
    what = "output folder" if folder else "output file"
    protected = [(_real(p), str(p)) for p in inputs if p is not None and str(p) != "" and os.path.lexists(p)]
    protected.append((_real(os.getcwd()), "the current folder"))
    for real, name in protected:
        if _is_within(real, out):
            rel = "is" if real == out else "contains"
            raise InputError(shown, "output", f"{what} {rel} the input {name}; pick an output that holds no input "
                                              f"(refused with or without force=True)")
    for parent in (out, *out.parents):
        if parent.name == ".git":
            raise InputError(shown, "output", f"{what} lies inside the git folder {parent}; refused")
    if out.exists() or out.is_symlink():
        if not force:
            raise InputError(shown, "output", "already exists; pass force=True to replace it")
        if folder and not out.is_dir():
            raise InputError(shown, "output", "exists and is not a folder; refused")
        if not folder and out.is_dir():
            raise InputError(shown, "output", "exists and is a folder; refused")
        if folder:
            git = _find_git(out)
            if git is not None:
                raise InputError(shown, "output", f"{what} contains a git repository ({git}); refused even with force=True")
    _check_writable(shown, out)
    return out


def _check_lengths(shown: Path, out: Path) -> None:
    """File names and the path within what the file system allows (with room for the temporary name)."""
    base = _existing_ancestor(out.parent)
    try:
        name_max = os.pathconf(base, "PC_NAME_MAX")
        path_max = os.pathconf(base, "PC_PATH_MAX")
    except (OSError, ValueError):
        name_max, path_max = 255, 4096
    rel = out.relative_to(base) if _is_within(out, base) else out
    for part in rel.parts:
        if len(os.fsencode(part)) + 24 > name_max:  # + the temporary's prefix and suffix
            raise InputError(shown, "output", f"file name {part[:40]!r}... is longer than the {name_max} bytes "
                                              f"the file system allows (with room for the temporary name)")
    if len(os.fsencode(str(out))) + 64 > path_max:
        raise InputError(shown, "output", f"path is longer than the {path_max} bytes the file system allows")


def _check_writable(shown: Path, out: Path) -> None:
    """Read-only target and a full disk, checked before any work."""
    base = _existing_ancestor(out.parent)
    if not base.is_dir():
        raise InputError(shown, "output", f"{base} is not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise InputError(shown, "output", f"cannot write into {base} (read-only or no permission)")
    try:
        st = os.statvfs(base)
    except OSError:
        return
    if st.f_flag & os.ST_RDONLY:
        raise InputError(shown, "output", f"{base} is on a read-only file system")
    free = st.f_bavail * st.f_frsize
    if free < MIN_FREE_BYTES:
        raise InputError(shown, "output", f"only {free / 2**20:.1f} MiB free on the file system of {base} "
                                          f"(at least {MIN_FREE_BYTES // 2**20} MiB needed)")


def _write_error(shown: Path, exc: OSError) -> InputError:
    reason = os.strerror(exc.errno) if exc.errno else str(exc)
    return InputError(shown, "output", f"cannot write: {reason.lower()}; nothing was written")


# ---------------------------------------------------------------------------------------- claims
def _pid_alive(pid: int) -> bool:
    """Whether a process ``pid`` exists (``False`` only when that is certain)."""
    if pid <= 0:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


_TMP_RE = re.compile(rf"\.(?P<name>.+)\.{_TMP_TAG}-(?P<pid>\d+)-[^/]+$")


def remove_stale(final: Path) -> list[Path]:
    """Remove hidden temporaries of ``final`` left by processes that no longer exist; return them."""
    removed = []
    parent = final.parent
    if not parent.is_dir():
        return removed
    prefix = f".{final.name}.{_TMP_TAG}-"
    for entry in parent.iterdir():
        if not entry.name.startswith(prefix):
            continue
        m = _TMP_RE.match(entry.name)
        if m is None or m.group("name") != final.name or _pid_alive(int(m.group("pid"))):
            continue
        if entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)
        removed.append(entry)
    return removed


class OutputClaim:
    """An exclusive claim on one output path for the lifetime of a run (see :func:`claim_output`).

    Held as an ``flock`` on ``.NAME.wasou-lock`` beside the output: the kernel drops it when the
    process dies, so a claim can never go stale. :meth:`release` (also called when the claim is
    garbage-collected or used as a context manager) unlocks and removes the lock file.
    """

    def __init__(self, final: Path, fd: int, lock: Path) -> None:
        self.final = final
        self.lock = lock
        self._fd = fd
        self._finalizer = weakref.finalize(self, OutputClaim._close, fd, lock)

    @staticmethod
    def _close(fd: int, lock: Path) -> None:
        try:
            if os.path.exists(lock) and os.stat(lock).st_ino == os.fstat(fd).st_ino:
                os.unlink(lock)
        except OSError:
            pass
        finally:
            os.close(fd)

    @property
    def held(self) -> bool:
        """Whether the claim is still held."""
        return self._finalizer.alive

    def release(self) -> None:
        """Give the claim up (idempotent)."""
        self._finalizer()

    def __enter__(self) -> OutputClaim:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def _lock(shown: Path, final: Path) -> OutputClaim:
    lock = final.with_name(f".{final.name}.{_TMP_TAG}-lock")
    for _ in range(20):
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise _write_error(shown, exc) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                other = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "?"
            finally:
                os.close(fd)
            raise InputError(shown, "output", f"another wasou-ik run (pid {other}) is writing this output; "
                                              f"refused") from None
        try:  # the file may have been unlinked by its previous holder between our open and lock
            if os.stat(lock).st_ino != os.fstat(fd).st_ino:
                os.close(fd)
                continue
        except FileNotFoundError:
            os.close(fd)
            continue
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        return OutputClaim(final, fd, lock)
    raise InputError(shown, "output", "could not lock the output (lock file keeps changing)")


def claim_output(path: str | Path, *, inputs: Iterable[str | Path] = (), force: bool = False) -> OutputClaim:
    """Check a folder output (:func:`check_output`), lock it for this run and clear dead temporaries.

    Call it before any work; pass the claim to :func:`atomic_dir` at the end. A second run
    claiming the same output while this one holds it gets an :class:`InputError` (exit 2).
    """
    inputs = tuple(inputs)
    final = check_output(path, inputs=inputs, force=force)
    final.parent.mkdir(parents=True, exist_ok=True)
    claim = _lock(Path(path), final)
    try:
        remove_stale(final)
        check_output(path, inputs=inputs, force=force)  # it may have appeared before we held the lock
    except BaseException:
        claim.release()
        raise
    return claim


# ---------------------------------------------------------------------------------------- writers
@contextmanager
def atomic_file(path: str | Path, *, inputs: Iterable[str | Path] = ()) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success rename it onto ``path``.

    The temporary keeps ``path``'s suffix so that writers choosing a format by suffix
    (``numpy.savez``, ezc3d, OpenCV) behave as they would on the final name. ``path`` may not
    be one of ``inputs`` (:func:`check_output`); an existing file is replaced (files are
    replaced by design: the callers check ``force`` themselves). A write error of the target
    (disk full, read-only) becomes an :class:`InputError`.
    """
    final = Path(path)
    inputs = tuple(inputs)
    if inputs:
        check_output(final, inputs=inputs, force=True, folder=False)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{final.stem}.", suffix=final.suffix, dir=final.parent)
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; the final file gets the usual permissions
    except OSError as exc:
        if exc.errno in _TARGET_ERRNOS:
            raise _write_error(final, exc) from None
        raise
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.replace(tmp_path, final)
    except OSError as exc:
        if exc.errno in _TARGET_ERRNOS:
            raise _write_error(final, exc) from None
        raise
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def _exchange(a: Path, b: Path) -> bool:
    """Atomically swap ``a`` and ``b`` (Linux ``renameat2(RENAME_EXCHANGE)``); ``False`` if unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        fn = libc.renameat2
    except (OSError, AttributeError):
        return False
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


@contextmanager
def atomic_dir(path: str | Path, force: bool = False, *, inputs: Iterable[str | Path] = (),
               claim: OutputClaim | None = None) -> Iterator[Path]:
    """Yield a temporary folder beside ``path``; on success it becomes ``path``.

    Without ``claim`` the output is checked and claimed here (:func:`claim_output`); with one
    (taken before the work) it is re-checked. An existing ``path`` is an :class:`InputError`
    unless ``force`` is true; then it is swapped with the new content in one step and removed.
    Without ``force``, an output that appeared meanwhile is never replaced: the rename fails
    and the run raises :class:`InputError`. The claim is released on exit.
    """
    shown = Path(path)
    inputs = tuple(inputs)
    if claim is None or not claim.held:
        claim = claim_output(path, inputs=inputs, force=force)
    final = claim.final
    try:
        check_output(path, inputs=inputs, force=force)
        try:
            tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.{_TMP_TAG}-{os.getpid()}-", dir=final.parent))
            os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes 0700
        except OSError as exc:
            if exc.errno in _TARGET_ERRNOS:
                raise _write_error(shown, exc) from None
            raise
        try:
            yield tmp
            interrupts.check()  # never move an output into place after a Ctrl-C that native code swallowed
            _commit(shown, tmp, final, force)
        except OSError as exc:
            if exc.errno in _TARGET_ERRNOS:
                raise _write_error(shown, exc) from None
            raise
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
    finally:
        claim.release()


def _commit(shown: Path, tmp: Path, final: Path, force: bool) -> None:
    """Move the finished ``tmp`` onto ``final`` (module docstring: the rules)."""
    if not (final.exists() or final.is_symlink()):
        try:
            os.rename(tmp, final)  # fails on a non-empty folder that appeared meanwhile: never replaced
            return
        except OSError as exc:
            if exc.errno not in (errno.ENOTEMPTY, errno.EEXIST, errno.ENOTDIR, errno.EISDIR):
                raise
        if not force:
            raise InputError(shown, "output", "appeared while this run was working (another run?); left as it is, "
                                              "nothing of this run was written")
    elif not force:
        raise InputError(shown, "output", "already exists; pass force=True to replace it")
    if final.is_symlink() or not final.is_dir():
        raise InputError(shown, "output", "exists and is not a folder; refused")
    if _exchange(tmp, final):
        shutil.rmtree(tmp, ignore_errors=True)  # tmp now holds the old output
        return
    old = final.with_name(f".{final.name}.{_TMP_TAG}-{os.getpid()}-old")
    os.replace(final, old)
    os.replace(tmp, final)
    shutil.rmtree(old, ignore_errors=True)
