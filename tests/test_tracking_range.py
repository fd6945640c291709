"""The tracking-range criterion of reports/tracking_range.py: hand-made runs judged as the
docstring says, the failure analysis on a hand-made fall, and (slow) the thesis
configuration's online SDRE on each side of its measured range (reports/tracking_range.md)."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "reports"))

import tracking_range as tr  # noqa: E402

from fmus.models.control.configuration import Configuration  # noqa: E402
from fmus.models.control.modes import Mode  # noqa: E402

N = round(tr.PERIOD / tr.STEP)
#: The last tracking and the first failing amplitude [rad] of the thesis configuration's online
#: SDRE as bisected over [0.05, 3] (reports/tracking_range.md: 0.05 + 2.95 k / 512, k = 204, 205).
THESIS_ONLINE_RANGE, THESIS_ONLINE_FAILS = 0.05 + 2.95 * 204 / 512, 0.05 + 2.95 * 205 / 512


def _rows(amplitude: float, offset: float = 0.0, lean: float = 0.0, n: int = N) -> np.ndarray:
    """A run of q2 = chi + offset with link 2 leaning by ``lean`` [rad] after t = 10 s."""
    t = np.arange(n) * tr.STEP
    chi = amplitude * np.sin(tr.OMEGA * t)
    q2 = chi + offset
    q1 = math.pi / 2 - q2 + np.where(t > 10.0, lean, 0.0)
    return np.column_stack([t, chi, q1, q2, np.zeros(n)])


def test_a_run_tracks_when_upright_and_close():
    ok, upright, rms = tr.judge(_rows(1.0, offset=0.2, lean=0.04), 1.0)
    assert ok and upright == pytest.approx(0.04) and rms == pytest.approx(0.2)


def test_a_run_fails_by_leaning_by_error_or_by_ending_early():
    assert not tr.judge(_rows(1.0, lean=0.06), 1.0)[0]            # |q1 + q2 - pi/2| >= 0.05 rad
    assert not tr.judge(_rows(1.0, offset=0.26), 1.0)[0]          # rms error >= 25 % of A
    assert tr.judge(_rows(1.0, n=N - 1), 1.0) == (False, math.inf, math.inf)


def test_failure_finds_where_link_2_leaves_the_band():
    rows = _rows(1.0, lean=0.1)
    f = tr.failure(rows, Configuration.THESIS)
    assert f.fall_time == pytest.approx(10.0 + tr.STEP)
    assert f.chi_at_fall == pytest.approx(math.sin(tr.OMEGA * f.fall_time))
    assert f.phase_at_fall == pytest.approx(tr.OMEGA * f.fall_time)
    assert 0.0 < f.least_approach and f.least_approach_time < f.fall_time - tr.APPROACH_END


@pytest.mark.slow
@pytest.mark.parametrize("tracks", [True, False], ids=["at-the-range", "at-the-first-failure"])
def test_thesis_online_sdre_on_each_side_of_its_measured_range(tracks):
    amplitude = THESIS_ONLINE_RANGE if tracks else THESIS_ONLINE_FAILS
    assert tr.tracks("sdre", Mode.ONLINE, amplitude, configuration=Configuration.THESIS)[0] is tracks
