"""The README's STEP 4 commands run as written on the shipped example (in a copy of the example,
with the shared data where a fresh clone finds it: ``../shared/data``)."""

from __future__ import annotations

import json
import re
import shlex
import shutil
from pathlib import Path

import numpy as np
import pytest

from wasou_ik.cli import main

from conftest import REPO_ROOT


def step4_commands() -> list[list[str]]:
    text = (REPO_ROOT / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## Cameras (STEP 4)"):]
    block = re.search(r"```\n(.*?)```", section, re.S).group(1)
    lines, cur = [], ""
    for raw in block.splitlines():
        line = raw.split("#", 1)[0].rstrip() if not raw.lstrip().startswith("#") else ""
        if not line and not cur:
            continue
        cur += line.rstrip("\\").strip() + " "
        if not line.endswith("\\"):
            lines.append(shlex.split(cur))
            cur = ""
    return lines


def test_readme_step4_runs_as_written(tmp_path: Path, shared_data: Path, monkeypatch, capsys) -> None:
    cmds = step4_commands()
    assert [c[:2] for c in cmds] == [["wasou-ik", "calibrate"], ["wasou-ik", "pnp"], ["wasou-ik", "project"]]
    clone = tmp_path / "repo"
    shutil.copytree(REPO_ROOT / "examples" / "step4", clone / "examples" / "step4")
    (tmp_path / "shared").mkdir()
    (tmp_path / "shared" / "data").symlink_to(shared_data)
    monkeypatch.chdir(clone)
    outputs = []
    for argv in cmds:
        code = main(argv[1:])
        out, err = capsys.readouterr()
        assert code == 0, (argv, err)
        outputs.append(out)
    assert "overall RMS 0.196" in outputs[0]
    flagged = [ln for ln in outputs[1].splitlines() if "wrong click?" in ln]
    assert len(flagged) == 1 and "180" in flagged[0] and "left_wrist" in flagged[0]
    rms = float(re.search(r"inlier RMS ([0-9.]+) px", outputs[1]).group(1))
    assert rms < 1.0
    coco = json.loads((clone / "out" / "labels" / "keypoints.json").read_text())
    frames = sorted((clone / "examples" / "step4" / "frames").iterdir())
    assert [im["file_name"] for im in coco["images"]] == [p.name for p in frames]
    assert len(coco["annotations"]) == len(frames)
    assert sorted((clone / "out" / "labels" / "overlays").iterdir())
    z = np.load(clone / "out" / "labels" / "labels_3d.npz")
    assert z["keypoints_3d_cam"].shape == (len(frames), 25, 3)
