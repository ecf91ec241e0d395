"""The shape of the code, from its syntax trees.

``cli`` → ``pipeline`` / ``evaluation`` / ``batch`` / ``api`` → ``steps`` → (``io``, ``actor``,
``ik``, ``camera``, ``matching``) → ground (``take``, ``rig``, ``units``, ``errors``, ...):

1. ``matching`` imports nothing from ``wasou_ik``;
2. no step package (nor ``steps`` or the ground) imports the orchestration layer or ``cli``;
3. no library module names a CLI flag (only ``cli/`` knows flag names);
4. no import cycles (every import counts, also those inside functions).

Each rule is checked on the repository and, to show the checker can fail, on a synthetic module
that breaks it.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ORCHESTRATION = ("wasou_ik.pipeline", "wasou_ik.evaluation", "wasou_ik.batch", "wasou_ik.api", "wasou_ik.cli")
#: Entry points above everything: the package's public surface and ``python -m wasou_ik``.
ENTRY = ("wasou_ik", "wasou_ik.__main__")
#: Flag-like text ``--name`` in a string that is not a docstring.
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9]*(?:-[a-z0-9]+)*")


def sources() -> dict[str, str]:
    """Module name -> source of every module of ``wasou_ik`` and ``matching``."""
    out = {}
    for pkg in ("wasou_ik", "matching"):
        for p in sorted((ROOT / pkg).rglob("*.py")):
            rel = p.relative_to(ROOT).with_suffix("")
            parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
            out[".".join(parts)] = p.read_text(encoding="utf-8")
    return out


def imports(name: str, source: str) -> set[str]:
    """Absolute names of every module ``name`` imports (anywhere in the file)."""
    is_pkg = False
    pkg = name if is_pkg else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
    return found


def _is_package(name: str, mods: dict[str, str]) -> bool:
    return any(m.startswith(name + ".") for m in mods)


def resolved_imports(mods: dict[str, str]) -> dict[str, set[str]]:
    """Module -> the project modules it imports (``from pkg import name`` resolves to the submodule)."""
    out = {}
    for name, src in mods.items():
        pkg_name = name if _is_package(name, mods) else None
        raw = imports(pkg_name + ".__init__" if pkg_name else name, src)
        out[name] = {m for m in raw if m in mods and m != name}
    return out


def layering_violations(mods: dict[str, str]) -> list[str]:
    """Rules 1 and 2 on ``mods`` (module name -> source)."""
    bad = []
    for name, deps in resolved_imports(mods).items():
        top = name.split(".")[:2]
        if name.split(".")[0] == "matching":
            bad += [f"{name} imports {d}" for d in deps if d.split(".")[0] == "wasou_ik"]
        elif (name not in ENTRY and top[0] == "wasou_ik"
              and not any(name == o or name.startswith(o + ".") for o in ORCHESTRATION)):
            bad += [f"{name} imports {d}" for d in deps if any(d == o or d.startswith(o + ".") for o in ORCHESTRATION)]
    return bad


def cli_flags() -> set[str]:
    """Every option string of ``wasou-ik`` and its subcommands (``--force``, ``--unit``, ...)."""
    import argparse

    from wasou_ik.cli import build_parser

    parser = build_parser()
    flags = {o for a in parser._actions for o in a.option_strings}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                flags |= {o for a in sub._actions for o in a.option_strings}
    return {f for f in flags if f.startswith("--")} - {"--help"}


def flag_violations(mods: dict[str, str]) -> list[str]:
    """Rule 3: string constants (docstrings aside) that name a ``wasou-ik`` flag, outside ``wasou_ik.cli``
    (other programs' flags, e.g. a benchmark script's, may be quoted)."""
    flags = cli_flags()
    bad = []
    for name, src in mods.items():
        if name == "wasou_ik.cli" or name.startswith("wasou_ik.cli.") or name.startswith("matching"):
            continue
        tree = ast.parse(src)
        docs = {id(n.body[0].value) for n in ast.walk(tree)
                if isinstance(n, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))
                and n.body and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
                for flag in FLAG.findall(node.value):
                    if flag in flags:
                        bad.append(f"{name}:{node.lineno} names {flag}")
    return bad


def cycles(mods: dict[str, str]) -> list[list[str]]:
    """Rule 4: import cycles between modules (a package's ``__init__`` re-exporting its own
    submodules is not a cycle of its own)."""
    graph = resolved_imports(mods)
    for name in graph:  # a package importing its submodules is how re-exports work
        graph[name] = {d for d in graph[name] if not d.startswith(name + ".")}
    found, state = [], {}

    def visit(n: str, path: list[str]) -> None:
        state[n] = 1
        for d in sorted(graph.get(n, ())):
            if state.get(d) == 1:
                found.append(path[path.index(d):] + [d] if d in path else [n, d])
            elif d not in state:
                visit(d, path + [d])
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n, [n])
    return found


@pytest.fixture(scope="module")
def repo() -> dict[str, str]:
    return sources()


def test_the_repository_keeps_the_layering(repo):
    assert layering_violations(repo) == []


def test_no_library_module_names_a_cli_flag(repo):
    assert flag_violations(repo) == []


def test_no_import_cycles(repo):
    assert cycles(repo) == []


def test_the_checker_fails_when_a_rule_is_broken(repo):
    """The same checks on the repository plus one synthetic module per broken rule."""
    broken = dict(repo)
    broken["matching.leak"] = "from wasou_ik.take import Take\n"
    broken["wasou_ik.ik.leak"] = "def f():\n    from ..evaluation.metrics import occluded_mpjpe\n"
    broken["wasou_ik.io.leak"] = ('"""Docstrings may say --force."""\n'
                                  'from ..errors import InputError\n'
                                  'def f(p):\n    raise InputError(p, "output", "exists; pass --force")\n')
    broken["wasou_ik.ground_a"] = "from . import ground_b\n"
    broken["wasou_ik.ground_b"] = "def g():\n    from .ground_a import x\n"
    assert layering_violations(broken) == ["matching.leak imports wasou_ik.take",
                                           "wasou_ik.ik.leak imports wasou_ik.evaluation.metrics"]
    assert flag_violations(broken) == ["wasou_ik.io.leak:4 names --force"]
    assert ["wasou_ik.ground_a", "wasou_ik.ground_b", "wasou_ik.ground_a"] in cycles(broken)
