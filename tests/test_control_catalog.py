"""The control package's shared definitions: the modes, the catalog of laws, the law
interface, and the tracking metrics (fmus.models.control, fmus.models.metrics), FMI-free."""
from __future__ import annotations

import math

import numpy as np
import pytest

from fmus.models import metrics, sdc
from fmus.models import pendubot as pb
from fmus.models.control.catalog import LAWS
from fmus.models.control.configuration import Configuration
from fmus.models.control.law import Evaluation
from fmus.models.control.modes import Mode
from fmus.models.control.riccati import OnlineUpdate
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


SDRE_LAWS = ("pendubot_sdre", "pendubot_sdre_integral", "rip_sdre")


@pytest.mark.parametrize("configuration", list(Configuration))
@pytest.mark.parametrize("name", SDRE_LAWS)
def test_the_sdre_laws_build_in_both_configurations_and_every_mode(name, configuration):
    x = np.array([0.05, 0.2, 0.1, -0.1])
    ref, rate = sdc.pendubot_reference(0.3, 0.02), sdc.pendubot_reference_rate(0.3, 0.02, 0.2)
    for mode in LAWS[name].modes:
        law = LAWS[name].build(mode, configuration=configuration)
        evaluation = law.evaluate(x, ref, rate)
        assert math.isfinite(evaluation.u)
        law.advance(evaluation, 1e-3)


def test_the_configuration_chooses_the_factorization_the_weights_the_model_and_the_update():
    """The thesis's: A(x) of eq. 2.42 / 2.49, the appendix F weights (typed from F.1.2 and
    F.3), the F.3 constants, one Euler step; the improved: ours, eq. 4.3 / 4.28, RK4."""
    x = np.array([-1.0, 1.1, 0.3, -0.2])
    for configuration, factorize, q, update in (
            (Configuration.THESIS, sdc.pendubot_thesis, (2000.0, 1.0, 1.0, 10.0), OnlineUpdate.EULER),
            (Configuration.IMPROVED, sdc.pendubot, (2000.0, 1.0, 10.0, 1.0), OnlineUpdate.RK4)):
        law = LAWS["pendubot_sdre"].build(configuration=configuration)
        a, b = factorize(pb.PendubotParameters.appendix_f(), x)
        got_a, got_b = law.factorize(x)
        assert np.array_equal(got_a, a) and np.array_equal(got_b, b)
        assert law.design.q == q and law.design.r == 1.0 and law.online_update is update
    rip = LAWS["rip_sdre"].build(configuration="thesis")
    assert rip.design.q == (500.0, 1000.0, 10.0, 10.0) and rip.design.r == 30.0
    assert np.array_equal(rip.design.c, np.diag([1.0, 1.0, 0.0, 0.0]))
    plant, motor = LAWS["rip_sdre"].default_model(Configuration.THESIS)
    got_a, _ = rip.factorize(x)
    assert np.array_equal(got_a, sdc.rotary_pendulum_thesis(plant, motor, x)[0])
    assert plant.Br == 0.5 and plant.Bp == 0.0005 and motor.eta_g == motor.eta_m == 1.0
    assert LAWS["rip_sdre"].build(configuration="improved").design.c.tolist() == np.eye(4).tolist()
    # an explicit choice wins over the configuration's
    assert LAWS["pendubot_sdre"].build(configuration=0, online_update="rk4").online_update is OnlineUpdate.RK4


def test_a_bad_configuration_is_refused_by_name():
    with pytest.raises(ValueError, match=r"configuration 2: expected one of 0 \(thesis\), 1 \(improved\)"):
        LAWS["pendubot_sdre"].build(configuration=2)
