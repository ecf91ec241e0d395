"""The ``wasou-ik`` command line.

Each subcommand lives in its own module of this package and exposes
``register(subparsers) -> None``, which adds its parser and sets ``handler`` to a function
``(args) -> int`` returning the exit status. Exit statuses: 0 success, 1 failure of the work
itself (a take that failed, a solver error), 2 bad usage or bad input (one line on stderr naming
the file, the field and the problem; nothing written).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import re
import signal
import sys

from ..errors import InputError, WasouError
from ..interrupts import InterruptWatch, Terminated  # noqa: F401 (Terminated: re-exported)

#: Subcommand modules, in the order ``wasou-ik --help`` lists them.
COMMANDS: tuple[str, ...] = (
    "demo", "run", "batch", "inspect", "convert", "urdf", "match", "evaluate", "calibrate", "pnp", "project", "view",
)

log = logging.getLogger("wasou_ik")

#: Third-party loggers kept at WARNING under ``-v`` (matplotlib's font manager floods DEBUG).
QUIET_LOGGERS: tuple[str, ...] = ("matplotlib", "PIL", "distributed", "numba", "h5py")

#: Library hints name keyword arguments (``force=True``, ``unit=cmu``); on the command line they are
#: flags. The only place that knows both spellings.
HINTS: tuple[tuple[str, str], ...] = (
    (r"\bforce=True\b", "--force"), (r"\bunit=", "--unit "), (r"\bname_map=", "--map "), (r"\bfps=", "--fps "),
    (r"\brig=", "--rig "), (r"\bwrite-map option\b", "--write-map option"),
)


def cli_message(text: str) -> str:
    """A library message with its keyword hints spelled as this command line's flags."""
    for pattern, flag in HINTS:
        text = re.sub(pattern, flag, text)
    return text


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every available subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="wasou-ik",
        description="Occluded-joint 3D labels for people in kimono: takes, matching, IK, cameras.",
    )
    from .. import __version__

    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    parser.add_argument("--version", action="version", version=f"wasou-ik {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{name}":
                continue
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``wasou-ik`` console script.

    Ctrl-C and SIGTERM are handled from the first line on (also while the subcommands are
    imported); only the interpreter's own start-up, before this function runs, is Python's.
    """
    with InterruptWatch() as watch:
        try:
            return _dispatch(argv)
        except KeyboardInterrupt:
            return _interrupted_exit(watch.terminated)
        except SystemError as exc:
            if _interrupted(exc):  # Ctrl-C inside a CasADi callback surfaces as SystemError
                return _interrupted_exit(watch.terminated)
            raise


def _dispatch(argv: list[str] | None) -> int:
    """Parse ``argv`` and run the subcommand; errors become one line and an exit status."""
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO,
                            format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)
        for noisy in QUIET_LOGGERS:  # -v is for this project's debug lines, not third-party ones
            logging.getLogger(noisy).setLevel(logging.WARNING)
        if not getattr(args, "handler", None):
            parser.print_help(sys.stderr)
            return 2
        return int(args.handler(args))
    except InputError as exc:
        print(f"wasou-ik: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except WasouError as exc:
        print(f"wasou-ik: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except MemoryError:
        print("wasou-ik: error: out of memory (an input is too large or corrupt); no output was written",
              file=sys.stderr)
        return 2
    except OSError as exc:  # a write that failed outside the checked paths (disk full, permissions)
        where = exc.filename or "output"
        print(f"wasou-ik: error: {where}: {(exc.strerror or str(exc)).lower()}; no output was written",
              file=sys.stderr)
        return 2


def console() -> None:
    """The ``wasou-ik`` console script: :func:`main`, then exit with its status.

    After an interrupt (130, 143) the process ends with ``os._exit`` once stdout and stderr are
    flushed (every temporary output is already gone): CPython otherwise re-raises SIGINT at exit
    when an interrupt passed through code a C extension ran with ``PyRun_*``, even though it
    was handled, and the status would be −2 instead of 130 (seen once in 15 signal cases).
    """
    code = main()
    if code in (130, 128 + signal.SIGTERM):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


def _interrupted_exit(terminated: bool) -> int:
    """The one line and the exit status of an interrupted run: 143 after SIGTERM, else 130 (Ctrl-C)."""
    if terminated:
        print("wasou-ik: terminated; no output was written", file=sys.stderr)
        return 128 + signal.SIGTERM
    print("wasou-ik: interrupted; no output was written", file=sys.stderr)
    return 130


def _interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` (or an exception it wraps) is a KeyboardInterrupt."""
    seen = set()
    e: BaseException | None = exc
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            return True
        seen.add(id(e))
        e = e.__cause__ or e.__context__
    return "KeyboardInterrupt" in str(exc)


def _one_line(exc: BaseException) -> str:
    return cli_message(" ".join(str(exc).split()))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
