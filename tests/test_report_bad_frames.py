"""The report finds the bad frames: per-frame error plot, worst frames as a table and pictures,
match flags shaded; no empty section. On the sword pair it is checked in headless Chromium."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from wasou_ik.ik.result import Reconstruction
from wasou_ik.pipeline import run_take
from wasou_ik.report import bad_frame_sections, build_report, worst_frames
from wasou_ik.rig import load_rig

from conftest import REPO_ROOT

RIG = load_rig("paper25")


class Sections(HTMLParser):
    """Each ``<section id>``: how many images, table rows and characters of text it holds."""

    def __init__(self) -> None:
        super().__init__()
        self.sections: dict[str, dict[str, int]] = {}
        self._cur: str | None = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section":
            self._cur = a["id"]
            self.sections[self._cur] = {"img": 0, "tr": 0, "text": 0}
        elif self._cur and tag in ("img", "tr"):
            self.sections[self._cur][tag] += 1

    def handle_endtag(self, tag):
        if tag == "section":
            self._cur = None

    def handle_data(self, data):
        if self._cur:
            self.sections[self._cur]["text"] += len(data.strip())


def sections_of(html: str) -> dict[str, dict[str, int]]:
    p = Sections()
    p.feed(html)
    return p.sections


def toy_reconstruction(n: int = 120) -> tuple[Reconstruction, np.ndarray]:
    rng = np.random.default_rng(0)
    base = rng.normal(0, 300, (25, 3))
    pos = base + rng.normal(0, 5, (n, 25, 3))
    truth = pos + rng.normal(0, 10, (n, 25, 3))
    truth[70] += 200.0  # one bad frame
    rec = Reconstruction(joints=RIG.joints, positions=pos, frames=np.arange(100, 100 + n), fps=60.0,
                         q=np.zeros((n, 1)), status=np.zeros(n, np.int64), visible_joints=RIG.visible,
                         visible_error_mm=np.full((n, 5), 1.0), d_mm=5.0)
    return rec, truth


def test_worst_frames_are_one_per_moment() -> None:
    score = np.array([0, 5, 9, 8, 0, 0, 0, 7, 0, np.nan])
    assert worst_frames(score, 3, 3) == [2, 7]
    assert worst_frames(score, 2, 1) == [2, 3]


def test_bad_frames_sections_with_truth_and_match_flags() -> None:
    rec, truth = toy_reconstruction()
    flags = {"jump": np.arange(120) == 40, "plateau": (np.arange(120) > 90) & (np.arange(120) < 100)}
    secs = bad_frame_sections(rec, RIG.edges, RIG.hidden, truth_mm=truth, suit_mm=truth + 30.0, match_flags=flags)
    plot, worst = secs
    assert "match: jump (1 frames)" in plot.text and "match: plateau (9 frames)" in plot.text
    assert plot.png is not None and len(plot.png) > 10000
    header, first, *_ = worst.table
    assert first[0] == "170" and "copy baseline (mm)" in header   # frame 70 -> kimono frame 170, the worst
    flagged_rows = [r for r in worst.table[1:] if r[-1] != "none"]
    assert all(r[-1].startswith("match:") for r in flagged_rows)
    assert len(worst.images) == 3


def test_no_empty_boxes_without_truth_sigma_or_flags() -> None:
    rec, _truth = toy_reconstruction()
    summary = {"name": "toy", "suit": {"source": "s", "frames": [0, 1]}, "kimono": {"source": "k", "frames": [0, 1]},
               "fps": 60.0, "ik": {}, "matching": {}}
    html = build_report(rec, summary, edges=RIG.edges, hidden=RIG.hidden)
    secs = sections_of(html)
    assert "where-the-take-is-bad" in secs and secs["flagged-frames"]["img"] == 0
    assert "None of the 120 frames was flagged" in html
    for name, s in secs.items():
        assert s["img"] or s["tr"] or s["text"] > 40, name


# ---------------------------------------------------------------------------------------- the sword pair
@pytest.fixture(scope="module")
def sword_report(shared_data: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return run_take(REPO_ROOT / "examples" / "cmu_sword.toml", output=tmp_path_factory.mktemp("sword") / "out").report


def test_sword_report_sections(sword_report: Path) -> None:
    html = sword_report.read_text(encoding="utf-8")
    secs = sections_of(html)
    bad, worst = secs["where-the-take-is-bad"], next(v for k, v in secs.items() if k.startswith("worst-"))
    assert bad["img"] == 1 and "against the second take" in html
    assert worst["tr"] >= 4 and worst["img"] == 3
    for name, s in secs.items():
        assert s["img"] or s["tr"] or s["text"] > 40, name
    corr = np.load(sword_report.parent / "correspondence.npz", allow_pickle=False)
    if any(k.startswith("flag") for k in corr.files):
        assert "match: " in html   # the correspondence's flags are shaded and listed


_PROBE = """<script>
window.addEventListener('load', () => {
  const out = [];
  for (const s of document.querySelectorAll('section')) {
    const imgs = [...s.querySelectorAll('img')];
    out.push({id: s.id, h: s.getBoundingClientRect().height,
              imgs: imgs.length, decoded: imgs.filter(i => i.complete && i.naturalWidth > 50).length,
              rows: s.querySelectorAll('tr').length});
  }
  document.body.setAttribute('data-probe', JSON.stringify(out));
});
</script>"""


def test_sword_report_in_headless_chromium(sword_report: Path, tmp_path: Path) -> None:
    exe = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if exe is None:
        pytest.skip("no chromium on PATH (apt-get install chromium): the HTML structure is checked without a browser")
    probe = tmp_path / "probe.html"
    probe.write_text(sword_report.read_text(encoding="utf-8").replace("</body>", _PROBE + "</body>"), encoding="utf-8")
    flags = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--virtual-time-budget=10000"]
    dom = subprocess.run(flags + ["--dump-dom", probe.as_uri()], capture_output=True, text=True, timeout=120).stdout
    data = json.loads(re.search(r'data-probe="([^"]*)"', dom).group(1).replace("&quot;", '"'))
    rendered = {d["id"]: d for d in data}
    bad = rendered["where-the-take-is-bad"]
    worst = next(v for k, v in rendered.items() if k.startswith("worst-"))
    assert bad["decoded"] == 1 and bad["h"] > 300
    assert worst["decoded"] == 3 and worst["rows"] >= 4 and worst["h"] > 600
    for d in data:
        assert d["h"] > 40 and d["decoded"] == d["imgs"], d
    shot = tmp_path / "report.png"
    subprocess.run(flags + ["--window-size=1280,3000", f"--screenshot={shot}", sword_report.as_uri()],
                   capture_output=True, timeout=120)
    import cv2

    img = cv2.imread(str(shot))
    assert img is not None and img.shape[:2] == (3000, 1280)
    assert float(np.mean(img < 200)) > 0.05   # figures and text, not a blank page


def test_match_flag_masks_from_a_bit_set_on_the_reconstruction_frames() -> None:
    from types import SimpleNamespace

    from wasou_ik.report import match_flag_masks

    kf = np.arange(10, 30)
    bits = np.zeros(20, np.uint8)
    bits[3] = 1          # kimono frame 13: first kind
    bits[[5, 6]] = 2     # frames 15, 16: second kind
    masks = match_flag_masks(SimpleNamespace(kimono_frames=kf, flags=bits), np.arange(12, 20))
    assert len(masks) == 2
    first, second = masks.values()
    assert np.flatnonzero(first).tolist() == [1] and np.flatnonzero(second).tolist() == [3, 4]
    assert match_flag_masks(SimpleNamespace(kimono_frames=kf, flags=np.zeros(20, np.uint8)), kf) == {}
    assert list(match_flag_masks(SimpleNamespace(kimono_frames=kf, flags={"jump": kf == 11}), kf)) == ["jump"]


def test_without_truth_the_plot_is_per_frame_sigma() -> None:
    import dataclasses

    rec, _truth = toy_reconstruction()
    sigma = np.full((120, 25), 30.0)
    sigma[55] = 90.0
    secs = bad_frame_sections(dataclasses.replace(rec, sigma_mm=sigma), RIG.edges, RIG.hidden)
    assert "predictive σ" in secs[0].text and secs[0].png is not None
    assert secs[1].table[1][0] == "155" and secs[1].table[1][1] == "90.0"
    assert len(secs[1].images) == 3
