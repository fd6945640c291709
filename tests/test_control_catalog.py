"""The control package's shared definitions: the modes, the catalog of laws, the law
interface, and the tracking metrics (fmus.models.control, fmus.models.metrics), FMI-free."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmus.models import metrics, sdc
from fmus.models.control.catalog import LAWS
from fmus.models.control.law import Evaluation
from fmus.models.control.modes import Mode
from fmus.models.control.sliding_mode import OptimalSlidingMode


def test_modes_are_the_fmu_integers_of_the_thesis_order():
    assert [(m.value, m.label) for m in Mode] == [(0, "online"), (1, "algebraic"), (2, "lqr"), (3, "preview")]
    assert Mode.parse(2) is Mode.LQR and Mode.parse("preview") is Mode.PREVIEW
    for bad in (4, -1, "Online", True, 1.0):
        with pytest.raises(ValueError, match=r"expected one of 0 \(online\), 1 \(algebraic\)"):
            Mode.parse(bad)


def test_the_catalog_builds_every_law_in_every_mode_it_offers():
    x = np.array([0.05, 0.2, 0.1, -0.1])
    ref, rate = sdc.pendubot_reference(0.3, 0.02), sdc.pendubot_reference_rate(0.3, 0.02, 0.2)
    for entry in LAWS.values():
        for mode in entry.modes:
            law = entry.build(mode)
            evaluation = law.evaluate(x, ref, rate)
            assert isinstance(evaluation, Evaluation) and math.isfinite(evaluation.u)
            assert law.cost == 0.0
            law.advance(evaluation, 1e-3)
            assert law.cost == pytest.approx(1e-3 * evaluation.stage_cost, rel=1e-15)


def test_only_the_sliding_mode_lacks_the_preview_mode():
    assert {name for name, entry in LAWS.items() if Mode.PREVIEW not in entry.modes} == {"pendubot_sliding_mode"}
    with pytest.raises(ValueError, match=r"'pendubot_sliding_mode': mode 3 \(preview\) refused"):
        LAWS["pendubot_sliding_mode"].build(Mode.PREVIEW)
    with pytest.raises(ValueError, match="no preview"):
        OptimalSlidingMode(LAWS["pendubot_sliding_mode"].default_model(), mode=Mode.PREVIEW)


def test_the_sliding_mode_reads_chi_from_the_reference_vector():
    """The sliding mode's reference is the Pendubot's (-chi, chi, -chi', chi'): entries 0 and 2
    are implied by 1 and 3, so changing them leaves u unchanged, changing chi does not."""
    law = LAWS["pendubot_sliding_mode"].build(Mode.ALGEBRAIC)
    x = np.array([0.05, 0.2, 0.1, -0.1])
    ref = sdc.pendubot_reference(0.3, 0.02)
    u = law.evaluate(x, ref).u
    assert law.evaluate(x, ref + np.array([1.0, 0.0, 1.0, 0.0])).u == u
    assert law.evaluate(x, sdc.pendubot_reference(0.4, 0.02)).u != u


def test_metrics_on_signals_with_known_values():
    t = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    assert list(metrics.after(t, 2.0)) == [False, False, False, True, True]
    assert metrics.rms_error(np.array([1.0, 1.0]), np.array([0.0, 3.0])) == pytest.approx(math.sqrt(2.5))
    assert metrics.max_error(np.array([1.0, 1.0]), np.array([0.5, 3.0])) == 2.0
    q1 = np.array([math.pi / 2 - 0.3, math.pi / 2 + 0.1])
    assert metrics.upright_deviation(q1, np.array([0.2, 0.0])) == pytest.approx(0.1, abs=1e-15)
    for metric in (metrics.rms_error, metrics.max_error, metrics.upright_deviation):
        with pytest.raises(ValueError, match="empty window"):
            metric(np.array([]), np.array([]))
