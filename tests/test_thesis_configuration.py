"""The thesis configuration of the controller FMUs (configuration = 0): the same u as the
FMI-free law built with configuration=THESIS (one definition), the parameters it fixes
following it unless set explicitly, and the closed loops of the thesis's cases measured."""
from __future__ import annotations

import numpy as np
import pytest

from cosim import scenario as scenarios
from cosim.master import run
from fmus.models import metrics, sdc
from fmus.models import rotary_pendulum as rp
from fmus.models.control.catalog import LAWS
from fmus.models.control.configuration import Configuration
from tests.closed_loop import rms_after, upright_after
from tests.fmi_harness import instance

THESIS = Configuration.THESIS
PENDUBOT_INPUTS = ("q1", "q2", "dq1", "dq2")
RIP_INPUTS = ("theta", "alpha", "dtheta", "dalpha")


def _integers(inst, *names) -> list[int]:
    return inst.slave.getInteger([inst.ref(n) for n in names])


def _trajectory(n: int, seed: int) -> np.ndarray:
    """n states near upright and references (x1..x4, r, dr) the controller is fed."""
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (n, 6)) * np.array([0.1, 0.3, 0.2, 0.2, 0.5, 0.1])


@pytest.mark.parametrize("fmu, law_name, mode", [
    ("SdrePendubot", "pendubot_sdre", "online"), ("SdrePendubot", "pendubot_sdre", "algebraic"),
    ("SdreIntegralPendubot", "pendubot_sdre_integral", "online"),
    ("SdreRotaryPendulum", "rip_sdre", "online"), ("SdreRotaryPendulum", "rip_sdre", "algebraic")])
def test_the_thesis_configurations_fmu_gives_the_fmi_free_laws_u(fmu_paths, fmu, law_name, mode):
    """Over 20 steps of 1 ms at changing inputs (P and z advanced by Euler in the online
    mode), the FMU's u equals that of LAWS[law].build(mode, configuration=THESIS)."""
    law = LAWS[law_name].build(mode, configuration=THESIS)
    rip = fmu == "SdreRotaryPendulum"
    names, output = (RIP_INPUTS, "V") if rip else (PENDUBOT_INPUTS, "tau")
    with instance(fmu_paths[fmu]) as inst:
        inst.slave.enterInitializationMode()
        inst.set(configuration=0, mode={"online": 0, "algebraic": 1}[mode])
        inst.slave.exitInitializationMode()
        for k, row in enumerate(_trajectory(20, seed=5)):
            q, (r, dr) = row[:4], row[4:]
            if rip:
                x, ref = q, np.array([r, 0.0, dr, 0.0])
            else:
                q = q + np.array([np.pi / 2, 0, 0, 0])
                x, ref = np.array(sdc.pendubot_to_sdc_state(tuple(q))), sdc.pendubot_reference(r, dr)
            inst.set(**dict(zip(names, map(float, q))), r=float(r), dr=float(dr))
            evaluation = law.evaluate(x, ref)
            assert inst.get(output)[0] == pytest.approx(evaluation.u, rel=1e-12, abs=1e-12), k
            inst.slave.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
            law.advance(evaluation, 1e-3)
        assert inst.sink.errors() == []


def _initialised(path, steps, reals, integers=()):
    with instance(path) as inst:
        inst.slave.enterInitializationMode()
        for values in steps:
            inst.set(**values)
        inst.slave.exitInitializationMode()
        assert inst.sink.errors() == []
        return dict(zip(reals, inst.get(*reals))) | dict(zip(integers, _integers(inst, *integers)))


def test_the_configuration_sets_the_pendubot_weights_and_update_unless_set_explicitly(fmu_paths):
    """Thesis: Q = diag(2000, 1, 1, 10), R = 1 (appendix F.1.2), Euler; improved: eq. 4.3, RK4.
    Q4 set explicitly keeps its value whether set before or after configuration."""
    weights = ("Q1", "Q2", "Q3", "Q4", "R")
    path = fmu_paths["SdrePendubot"]
    default = _initialised(path, [], weights, ("configuration", "online_update"))
    assert default == dict(Q1=2000.0, Q2=1.0, Q3=10.0, Q4=1.0, R=1.0, configuration=1, online_update=0)
    thesis = _initialised(path, [dict(configuration=0)], weights, ("online_update",))
    assert thesis == dict(Q1=2000.0, Q2=1.0, Q3=1.0, Q4=10.0, R=1.0, online_update=1)
    for steps in ([dict(Q4=3.0), dict(configuration=0)], [dict(configuration=0), dict(Q4=3.0)]):
        assert _initialised(path, steps, weights) == dict(Q1=2000.0, Q2=1.0, Q3=1.0, Q4=3.0, R=1.0)
    kept = _initialised(path, [dict(online_update=0), dict(configuration=0)], (), ("online_update",))
    assert kept == dict(online_update=0)
    back = _initialised(path, [dict(configuration=0), dict(configuration=1)], weights, ("online_update",))
    assert back == dict(Q1=2000.0, Q2=1.0, Q3=10.0, Q4=1.0, R=1.0, online_update=0)


def test_the_configuration_sets_the_rip_controllers_model_unless_set_explicitly(fmu_paths):
    """Thesis: the F.3 constants (parameter_set = 1, Br = 0.5, eta_g = 1, kt = 0.0077); an
    explicit parameter_set = 0 keeps Table 4.3's under the thesis configuration; an explicit
    Br keeps its value."""
    names = ("Br", "Bp", "Lp", "eta_g", "kt", "R")
    path = fmu_paths["SdreRotaryPendulum"]
    thesis = _initialised(path, [dict(configuration=0)], names, ("parameter_set",))
    assert thesis == pytest.approx(dict(Br=0.5, Bp=0.0005, Lp=rp.APPENDIX_F3["Lp"], eta_g=1.0, kt=0.0077,
                                        R=30.0, parameter_set=1), rel=1e-15)
    table = _initialised(path, [dict(parameter_set=0), dict(configuration=0)], names, ("parameter_set",))
    assert table == dict(Br=0.0024, Bp=0.0024, Lp=0.3365, eta_g=0.90, kt=7.68e-3, R=30.0, parameter_set=0)
    br = _initialised(path, [dict(configuration=0), dict(Br=0.1)], names)
    assert br["Br"] == 0.1 and br["Bp"] == 0.0005


def test_the_thesis_rip_controller_ignores_the_reference_rate(fmu_paths):
    """C = diag(1, 1, 0, 0) (F.3): z's forcing C^T Q r = (Q1 r, 0, 0, 0) has no velocity
    entry, so in the online mode u after 50 steps at dr = 0.5 equals u at dr = 0; with the
    improved configuration (C = I, forcing Q3 dr) it does not."""
    us = {}
    for configuration in (0, 1):
        for dr in (0.0, 0.5):
            with instance(fmu_paths["SdreRotaryPendulum"]) as inst:
                inst.slave.enterInitializationMode()
                inst.set(configuration=configuration, mode=0)
                inst.slave.exitInitializationMode()
                inst.set(theta=0.1, alpha=0.01, dtheta=0.0, dalpha=0.0, r=0.2, dr=dr)
                for k in range(50):
                    inst.slave.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
                us[configuration, dr] = inst.get("V")[0]
    assert us[0, 0.0] == us[0, 0.5]
    assert abs(us[1, 0.0] - us[1, 0.5]) > 1e-3 * abs(us[1, 0.0])


# -- the closed loops of the thesis's cases ------------------------------------------------
@pytest.mark.slow
def test_the_thesis_sdre_pendubot_on_the_fig_4_2_case(fmu_dir):
    """Fig. 4.2: chi = 1.2 sin(0.2 t), x(0) of section 4.1.3, appendix F model for plant and
    controller, online mode, the thesis configuration. The thesis shows q2 tracking chi with
    a constant error and link 2 upright; measured (30 s): reproduced in kind, the bounds are
    the existing improved test's (reports/benchmarks.md has no figure of this)."""
    s = scenarios.load(scenarios.SHIPPED / "pendubot_sdre.toml", fmu_dir)
    d = run(s.with_overrides(parameters={"controller.configuration": 0})).data
    m = metrics.after(d["time"], 5.0)
    assert upright_after(d, 5.0) < 0.05
    assert rms_after(d, 5.0) < 0.2
    assert np.corrcoef(d["reference.r"][m], d["plant.q2"][m])[0, 1] > 0.95
    assert np.min(d["controller.controllability"]) > 1e-3


@pytest.mark.slow
def test_the_thesis_sdre_rip_on_the_eq_4_29_schedule(fmu_dir):
    """Figs. 4.12-4.14: the eq. 4.29 schedule, Table 4.3 plant and motor (as the text says),
    the thesis configuration (F.3 constants, C = diag(1, 1, 0, 0), Euler). The thesis claims
    tracking; measured: the pendulum stays upright and the steps are tracked (reproduced),
    the 1.1 sin(0.2 t) part lags (rms error about a third of the amplitude: not reproduced;
    C has no velocity weight, so z has no feed-forward of the reference's rate). Asserted:
    what is reproduced, and that the lagging part stays bounded."""
    s = scenarios.load(scenarios.SHIPPED / "rip_sdre.toml", fmu_dir)
    d = run(s.with_overrides(parameters={"controller.configuration": 0})).data
    t, theta, r = d["time"], d["plant.theta"], d["reference.r"]
    assert np.max(np.abs(d["plant.alpha"][t > 5.0])) < 0.05
    steps = (t > 25.0) & (t < 43.0)  # 4 s after the 1 rad step at 21 s
    assert metrics.rms_error(r[steps], theta[steps]) < 0.1
    sine = (t > 70.0) & (t < 111.67)
    assert np.max(np.abs(theta[sine])) < 2.0 and np.max(np.abs(d["motor.V_applied"])) <= 10.0
