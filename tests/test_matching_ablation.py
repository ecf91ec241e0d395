"""The paper's ablation (§8.2.2) on a real take pair (cmu_131 01 -> 02, joint head).

With the data cost D_m only, labels cross (and bunch up); adding C_m1 (eq. 11) and C_m2 (eq. 12)
removes every crossing. The paper's weights, with global alignment on (the takes start 0.76 m
apart).
"""

import pytest

from matching import MatchParams, match
from matching_data import RATE, VISIBLE, real_visible


@pytest.fixture(scope="module")
def pair(shared_data):
    a = real_visible(str(shared_data / "cmu_131" / "131_01.bvh"), 130, 400)[:, :1]
    b = real_visible(str(shared_data / "cmu_131" / "131_02.bvh"), 150, 500)[:, :1]
    return a, b


def test_data_cost_only_crosses(pair):
    a, b = pair
    p = MatchParams.paper().with_(global_alignment=True, w_c1=0.0, w_c2=0.0, w_o=0.0)
    corr = match(a, b, joints=VISIBLE[:1], fps=RATE, params=p)
    assert corr.crossings > 0
    assert corr.energy.continuity == 0.0 and corr.energy.crossing == 0.0
    assert corr.energy.total == pytest.approx(corr.lower_bound)  # no pairwise terms: TRW-S is exact


def test_continuity_and_crossing_penalty_remove_crossings(pair):
    a, b = pair
    p = MatchParams.paper().with_(global_alignment=True, w_o=0.0)
    corr = match(a, b, joints=VISIBLE[:1], fps=RATE, params=p)
    assert corr.crossings == 0
    assert corr.lower_bound <= corr.energy.total * (1 + 1e-12)
