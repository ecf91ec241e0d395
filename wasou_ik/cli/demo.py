"""``wasou-ik demo [OUT]``: the whole pipeline on take data the project generates itself.

A procedural performance of the default actor, the same act retimed, in another style, turned
and shifted, with the kimono's joints hidden, and a synthetic camera (:mod:`wasou_ik.synthetic`): offline, no files
needed, under a minute. Writes ``OUT/report.html`` and ``OUT/summary.json`` (and every other
output of ``wasou-ik run``), prints where the report is and opens nothing.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ._common import help_text
from ..config import TakeConfig, parse_config
from ..pipeline import run_take
from ..progress import Progress
from .run import format_result


def demo_config(out: str | Path = "demo_out", seed: int = 0, seconds: float = 4.0) -> TakeConfig:
    """The demo's take file, in memory: ``[synthetic]`` data and one synthetic camera."""
    data = {
        "name": "demo (synthetic walk and kata)",
        "output": str(Path(out).resolve()),
        "synthetic": {"seed": seed, "seconds": seconds},
        "camera": [{"name": "cam0", "synthetic": True}],
    }
    return parse_config(data, source="wasou-ik demo", base=Path.cwd())


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``demo`` subcommand."""
    p = subparsers.add_parser("demo", help="run the pipeline on built-in generated data (offline, < 1 min)",
                              description=help_text(__doc__, 1))
    p.add_argument("out", nargs="?", default="demo_out", metavar="OUT", help="output folder (default: demo_out)")
    p.add_argument("--force", action="store_true", help="replace an existing output folder")
    p.add_argument("--seed", type=int, default=0, help="seed of the generated takes (default 0)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bars or progress logs")
    p.set_defaults(handler=handle)


def handle(args: argparse.Namespace) -> int:
    """Run the demo; print where the report is."""
    result = run_take(demo_config(args.out, args.seed), force=args.force, progress=Progress(quiet=args.quiet))
    print(format_result(result.summary, result.report))
    return 0
