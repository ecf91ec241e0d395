"""Shared CLI argument helpers and the leading T-pose crop, against hand-worked answers."""

import numpy as np
import pytest

from wasou_ik.cli._common import existing_file, parse_frame_range
from wasou_ik.errors import InputError
from wasou_ik.io.plausibility import drop_leading_tpose
from wasou_ik.take import Take, TakeMeta


@pytest.mark.parametrize("text, want", [("3:9", (3, 9)), (":9", (None, 9)), ("3:", (3, None)), (" 3 : 9 ", (3, 9)),
                                        (None, None), ("", None)])
def test_parse_frame_range(text, want):
    assert parse_frame_range(text, "--frames") == want


@pytest.mark.parametrize("text", ["ten:20", "1:2:3", "5", "1.5:3"])
def test_parse_frame_range_bad(text):
    with pytest.raises(InputError) as exc:
        parse_frame_range(text, "--suit-frames", "suit_frames")
    assert str(exc.value).startswith("--suit-frames: suit_frames: expected A:B") and repr(text) in str(exc.value)


def test_existing_file(tmp_path):
    f = tmp_path / "a.npz"
    f.write_bytes(b"")
    assert existing_file(str(f)) == f
    with pytest.raises(InputError, match="no such file"):
        existing_file(tmp_path / "missing.npz")


def _take(n: int, tpose: list[int], first: int = 10) -> Take:
    pos = np.arange(n * 3, dtype=float).reshape(n, 1, 3)
    return Take(joints=("head",), positions=pos, fps=30.0, first_frame=first, meta=TakeMeta(tpose_frames=tuple(tpose)))


@pytest.mark.parametrize("tpose, first_kept", [([], 10), ([10], 11), ([10, 11, 12], 13), ([11], 10), ([10, 12], 11)])
def test_drop_leading_tpose(tpose, first_kept):
    out = drop_leading_tpose(_take(5, tpose))
    assert out.first_frame == first_kept and out.n_frames == 15 - first_kept
    assert out.positions[0, 0, 0] == 3.0 * (first_kept - 10)


def test_drop_leading_tpose_keeps_an_all_tpose_take():
    take = _take(2, [10, 11])
    assert drop_leading_tpose(take) is take


def test_library_hints_become_this_command_lines_flags(shared_data, tmp_path, capsys):
    """The library says ``unit=cmu`` / ``force=True``; the CLI prints ``--unit cmu`` / ``--force``."""
    from wasou_ik.cli import cli_message, main

    assert cli_message("already exists; pass force=True to replace it") == "already exists; pass --force to replace it"
    assert main(["inspect", str(shared_data / "cmu_131/131_01.bvh"), "--unit", "mm"]) == 2
    err = capsys.readouterr().err
    assert "(pass --unit cmu)" in err and "unit=" not in err


def test_helps_are_plain_text_and_version(capsys):
    """No reST markup in any subcommand's --help; --version prints the package version."""
    import pytest

    import wasou_ik
    from wasou_ik.cli import COMMANDS, main

    for name in COMMANDS:
        with pytest.raises(SystemExit):
            main([name, "--help"])
        out = capsys.readouterr().out
        assert "``" not in out and ":mod:" not in out and ":func:" not in out and ":class:" not in out, name
        assert not any(line.strip() in (":", "::") for line in out.splitlines()), name  # no orphan "::"
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.strip() == f"wasou-ik {wasou_ik.__version__}"
