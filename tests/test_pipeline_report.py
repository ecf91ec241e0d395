"""The report: self-contained HTML with embedded PNG figures drawn from the run's arrays."""

from __future__ import annotations

import base64
import re

import numpy as np

from wasou_ik.report import (ReportPage, ReportSection, per_joint_figure, render_html, status_figure,
                             visible_error_figure)

PNG = b"\x89PNG\r\n\x1a\n"


def test_figures_are_png_and_deterministic():
    t = np.linspace(0, 2 * np.pi, 60)
    frames = np.arange(60)
    err = np.abs(np.sin(t))[:, None] * np.array([[3.0, 6.0]])
    a = visible_error_figure(frames, err, 5.0, ("head", "left_wrist"))
    assert a == visible_error_figure(frames, err, 5.0, ("head", "left_wrist"))
    for png in (a,
                status_figure(frames, {"infeasible": err[:, 1] > 5, "no_targets": np.zeros(60, bool)}),
                per_joint_figure({"left_knee": 20.0, "left_elbow": 30.0}, {"left_knee": 40.0, "left_elbow": 45.0})):
        assert png.startswith(PNG) and len(png) > 2000


def test_html_is_self_contained_and_escapes_text():
    png = per_joint_figure({"a": 1.0})
    page = ReportPage("run <1>", (("occluded MPJPE", "12.5 mm"),),
                      (ReportSection("Errors", "x < d & y", png), ReportSection("Overlays", images=(("f 1", png),))))
    html = render_html(page)
    assert html.startswith("<!DOCTYPE html>") and "run &lt;1&gt;" in html and "x &lt; d &amp; y" in html
    srcs = re.findall(r'src="([^"]+)"', html)
    assert len(srcs) == 2 and all(s.startswith("data:image/png;base64,") for s in srcs)
    assert base64.b64decode(srcs[0].split(",", 1)[1]) == png
    assert "http://" not in html and "https://" not in html and "<script" not in html
