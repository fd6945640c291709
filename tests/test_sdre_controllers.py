"""SDRE tracking controllers (Theorem 3) and the LQR baseline, in closed loop through the
master with the real FMUs, and their behaviour at uncontrollable configurations."""
from __future__ import annotations

import ctypes
import math
import tomllib

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from cosim import scenario as scenarios
from cosim.errors import RunError
from cosim.master import run
from cosim.scenario import from_dict
from fmus.models import designs, metrics, sdc
from fmus.models import pendubot as pb
from fmus.models.control.catalog import LAWS
from fmus.models.control.modes import Mode
from fmus.models.control.riccati import algebraic_riccati, augmented_design, with_integrator
from tests.closed_loop import rms_after, upright_after, with_fmu
from tests.fmi_harness import ERROR, WARNING, instance

SCENARIOS = scenarios.SHIPPED
ONLINE, ALGEBRAIC, LQR, PREVIEW = Mode.ONLINE, Mode.ALGEBRAIC, Mode.LQR, Mode.PREVIEW


def _pendubot(fmu_dir, mode, stop_time=16.0, amplitude=1.2):
    s = scenarios.load(SCENARIOS / "pendubot_sdre.toml", fmu_dir)
    return run(s.with_overrides(stop_time=stop_time, parameters={
        "controller.mode": mode, "reference.A": amplitude})).data


@pytest.fixture(scope="module")
def pendubot_online(fmu_dir):
    return _pendubot(fmu_dir, ONLINE)


def test_pendubot_online_keeps_link_2_upright_and_tracks(pendubot_online):
    d = pendubot_online
    m = metrics.after(d["time"], 5.0)
    assert upright_after(d, 5.0) < 0.05  # the bound
    # tracking: the error stays a small fraction of the 1.2 rad amplitude (the thesis shows a
    # "constant error", Fig. 4.2); 0.2 rad rms is 1/6 of the amplitude
    assert rms_after(d, 5.0) < 0.2
    # and q2 follows the reference's shape: strongly correlated with it
    assert np.corrcoef(d["reference.r"][m], d["plant.q2"][m])[0, 1] > 0.95
    assert np.all(np.isfinite(d["controller.tau"]))
    assert d["controller.J"][-1] > 0 and np.all(np.diff(d["controller.J"]) >= 0)
    assert np.min(d["controller.controllability"]) > 1e-3


@pytest.mark.slow
def test_pendubot_algebraic_tracks_closer_than_online(fmu_dir, pendubot_online):
    d = _pendubot(fmu_dir, ALGEBRAIC)
    assert rms_after(d, 5.0) < rms_after(pendubot_online, 5.0)


def test_pendubot_lqr_baseline_tracks_small_references(fmu_dir):
    d = _pendubot(fmu_dir, LQR, stop_time=10.0, amplitude=0.2)
    assert upright_after(d, 5.0) < 0.05
    assert rms_after(d, 5.0) < 0.1


def test_pendubot_lqr_baseline_loses_the_pendubot_at_the_thesis_amplitude(fmu_dir):
    """The linear design's tracking range is smaller than 1.2 rad: the run fails, and says so."""
    with pytest.raises(RunError, match="overflows|became nan|became inf"):
        _pendubot(fmu_dir, LQR, stop_time=10.0)


@pytest.fixture(scope="module")
def rip_schedule(fmu_dir):
    """The 120 s eq. 4.29 run of cosim/scenarios/rip_sdre.toml in a given mode (each run once)."""
    runs = {}

    def data(mode):
        if mode not in runs:
            s = scenarios.load(SCENARIOS / "rip_sdre.toml", fmu_dir)
            runs[mode] = run(s.with_overrides(parameters={"controller.mode": mode})).data
        return runs[mode]
    return data


@pytest.mark.slow
@pytest.mark.parametrize("mode", [ONLINE, LQR, PREVIEW], ids=["online", "lqr", "preview"])
def test_rip_follows_the_4_29_schedule_with_the_motor_fmu(rip_schedule, mode):
    d = rip_schedule(mode)
    e = d["reference.r"] - d["plant.theta"]
    assert np.max(np.abs(d["plant.alpha"])) < 0.2
    assert np.max(np.abs(d["motor.V_applied"])) <= 10.0
    # the steps (0, +1, 0, -1 rad) are reached: error below 0.01 rad before each next step
    for t_end in (21.0, 43.0, 52.0, 62.6):
        k = np.searchsorted(d["time"], t_end) - 1
        assert abs(e[k]) < 0.01, (t_end, e[k])
    sine = (d["time"] > 70.0) & (d["time"] < 111.0)
    assert np.corrcoef(d["reference.r"][sine], d["plant.theta"][sine])[0, 1] > 0.9


@pytest.mark.slow
def test_rip_preview_removes_the_lag_on_the_sine_piece(rip_schedule):
    """On the 1.1 sin(0.2 t) piece of eq. 4.29 the online form lags (its forward z); the
    preview mode's z uses the known reference: at least ten times smaller rms error."""
    rms = {}
    for mode in (ONLINE, PREVIEW):
        d = rip_schedule(mode)
        sine = (d["time"] > 70.0) & (d["time"] < 111.0)
        rms[mode] = metrics.rms_error(d["reference.r"][sine], d["plant.theta"][sine])
    assert rms[PREVIEW] * 10 < rms[ONLINE]


# -- configurations where (A(x), B(x)) loses controllability ---------------------------
# x1 = q1 - pi/2 = pi/2 and x2 = pi/2: one of the configurations of thesis eq. 4.1
UNCONTROLLABLE = dict(q1=math.pi, q2=math.pi / 2, dq1=0.0, dq2=0.0)


def test_uncontrollable_configuration_is_an_error_by_default(fmu_paths):
    with instance(fmu_paths["SdrePendubot"]) as c:
        c.slave.enterInitializationMode()
        c.slave.exitInitializationMode()
        c.set(**UNCONTROLLABLE)
        with pytest.raises(FMICallException) as err:
            c.get("tau")
        assert err.value.status == ERROR
        assert "not controllable" in " ".join(c.sink.errors())


@pytest.mark.parametrize("mode", [1, 2])
def test_safe_modes_hold_or_zero_and_warn(fmu_paths, mode):
    with instance(fmu_paths["SdrePendubot"]) as c:
        c.slave.enterInitializationMode()
        c.set(on_failure=mode)
        c.slave.exitInitializationMode()
        c.set(q1=math.pi / 2 + 0.1, q2=-0.05)
        before = c.get("tau")[0]
        assert before != 0.0
        c.set(**UNCONTROLLABLE)
        refs, values = (ctypes.c_uint * 1)(c.ref("tau")), (ctypes.c_double * 1)()
        status = c.slave.fmi2GetReal(c.slave.component, refs, 1, values)
        assert status == WARNING  # the call that logged the safe mode says so
        u = values[0]
        assert math.isfinite(u) and u == (before if mode == 1 else 0.0)
        assert any(s == "WARNING" and "safe mode" in m for _, s, m in c.sink.messages)
        c.slave.doStep(0.0, 1e-3)  # stepping in safe mode is not an error
        c.set(q1=math.pi / 2 + 0.1, q2=-0.05)  # controllable again: the safe mode holds
        assert c.get("tau")[0] == (before if mode == 1 else 0.0)
        assert c.get("controllability")[0] == 0.0


def test_diverging_riccati_state_is_an_error(fmu_paths):
    with instance(fmu_paths["SdrePendubot"]) as c:
        c.slave.enterInitializationMode()
        c.set(P_max=1.0)  # the initial P already has larger entries: the first step exceeds it
        c.slave.exitInitializationMode()
        c.set(q1=math.pi / 2 + 0.1)
        with pytest.raises(FMICallException):
            c.slave.doStep(0.0, 1e-3)
        assert "Riccati state diverged" in " ".join(c.sink.errors())


def _p0_parameters(p: np.ndarray) -> dict:
    n = p.shape[0]
    return {f"P0_{i + 1}{j + 1}": float(p[i, j]) for i in range(n) for j in range(i, n)}


def test_initial_riccati_state_is_a_parameter_of_the_online_mode(fmu_paths):
    """P0_given + P0_ij set P(0); the output is the FMI-free tracker's with that P(0)."""
    law = LAWS["pendubot_sdre"]  # the FMU's defaults: appendix F model, eq. 4.3 weights
    p0 = 2.0 * law.build(ONLINE).p0
    q = dict(q1=math.pi / 2 + 0.1, q2=-0.05, dq1=0.2, dq2=0.0, r=0.1, dr=0.02)
    x = np.array(sdc.pendubot_to_sdc_state((q["q1"], q["q2"], q["dq1"], q["dq2"])))
    ref = sdc.pendubot_reference(q["r"], q["dr"])
    taus = []
    for given in (False, True):
        with instance(fmu_paths["SdrePendubot"]) as c:
            c.slave.enterInitializationMode()
            c.set(P0_given=given, **_p0_parameters(p0))
            c.slave.exitInitializationMode()
            c.set(**q)
            taus.append(c.get("tau")[0])
    expected = law.build(ONLINE, p_initial=p0).evaluate(x, ref).u
    assert taus[1] == pytest.approx(expected, rel=1e-12)
    assert abs(taus[1] - taus[0]) > 1e-3 * abs(taus[0])  # the parameter matters


def test_initial_riccati_state_must_be_positive_semi_definite(fmu_paths):
    with instance(fmu_paths["SdreIntegralPendubot"]) as c:
        c.slave.enterInitializationMode()
        c.set(P0_given=True, P0_11=1.0, P0_22=-1.0)
        with pytest.raises(FMICallException):
            c.slave.exitInitializationMode()
        assert "P0_11..P0_55 refused: P(0) must be positive semi-definite" in " ".join(c.sink.errors())


def test_initial_riccati_state_is_ignored_outside_the_online_mode_with_a_warning(fmu_paths):
    with instance(fmu_paths["SdrePendubot"]) as c:
        c.slave.enterInitializationMode()
        c.set(mode=ALGEBRAIC, P0_given=True, P0_11=-1.0)  # would be refused in the online mode
        c.slave.exitInitializationMode()
        assert any(s == "WARNING" and "P0_given ignored" in m for _, s, m in c.sink.messages)


@pytest.mark.parametrize("name", ["SdrePendubot", "SdreIntegralPendubot", "SmcPendubot", "SdreRotaryPendulum"])
def test_outputs_in_initialisation_mode_are_those_at_t0(fmu_paths, name):
    """Importers that propagate initial values through a chain (libcosim: controller -> motor
    -> plant) read the controller's outputs in initialisation mode: they must already be the
    t = 0 values, and follow a parameter set there."""
    inputs = (dict(q1=math.pi / 2 + 0.1, q2=-0.05, dq1=0.2, r=0.1) if "Pendubot" in name
              else dict(theta=0.2, alpha=0.05, dtheta=0.1, r=0.5))
    output = "V" if name == "SdreRotaryPendulum" else "tau"
    with instance(fmu_paths[name]) as c:
        c.slave.enterInitializationMode()
        c.set(**inputs)
        before = c.get(output, "controllability")
        c.set(R=4.0)
        during = c.get(output, "controllability")
        c.slave.exitInitializationMode()
        after = c.get(output, "controllability")
    assert before[0] != 0.0 and during[0] != before[0]  # computed, and from the current parameters
    assert during == after


def test_rip_controller_reports_the_horizontal_pendulum(fmu_paths):
    """alpha = pi/2: the pendulum's motion is not coupled to the input (b4 = 0)."""
    with instance(fmu_paths["SdreRotaryPendulum"]) as c:
        c.slave.enterInitializationMode()
        c.slave.exitInitializationMode()
        c.set(alpha=math.pi / 2)
        with pytest.raises(FMICallException):
            c.get("V")
        assert "not controllable" in " ".join(c.sink.errors())


@pytest.mark.slow
@pytest.mark.parametrize("mode, amplitude, speed", [(ALGEBRAIC, 1.2, 1.0), (PREVIEW, 1.2, 1.0),
                                                    (ONLINE, 0.9, 1.0), (ONLINE, 1.2, 3.0)],
                         ids=["algebraic", "preview", "online-0.9rad", "online-speed3"])
def test_integral_action_tracks_closer_than_plain_sdre_in_the_same_mode(fmu_dir, mode, amplitude, speed):
    """Theorem 4 against Theorem 3, same mode, same case. The thesis's own form (online, Qi =
    80, online_speed 1) loses the Pendubot at the 1.2 rad amplitude in our reproduction (its
    forward z lags the integrator's slow mode; its tracking range is in
    reports/tracking_range.md), so it is compared at 0.9 rad, inside that range; with the
    flow run 3 times faster (online_speed = 3) the online form tracks the 1.2 rad case."""
    s = scenarios.load(SCENARIOS / "pendubot_sdre.toml", fmu_dir).with_overrides(
        stop_time=16.0, parameters={"controller.mode": mode, "reference.A": amplitude,
                                    "controller.online_speed": speed})
    rms = {}
    for name in ("SdrePendubot", "SdreIntegralPendubot"):
        d = run(with_fmu(s, "controller", name)).data
        rms[name] = rms_after(d, 5.0)
        assert upright_after(d, 5.0) < 0.05
    assert rms["SdreIntegralPendubot"] < rms["SdrePendubot"]


def _slowest_closed_loop_rate(qi: float, q2: float) -> float:
    """Real part of the slowest eigenvalue of A_a - B_a R^-1 B_a^T P at the equilibrium with
    q2 = r, link 2 upright (appendix F model, eq. 4.3 weights): the integrator's mode."""
    a, b = with_integrator(*sdc.pendubot(pb.PendubotParameters.appendix_f(), np.array([-q2, q2, 0, 0])), 1)
    design = augmented_design(designs.PENDUBOT, qi)
    eig = np.linalg.eigvals(a - design.brb(b) @ algebraic_riccati(a, b, design))
    return float(eig[np.argmin(np.abs(eig.real))].real)


@pytest.mark.slow
def test_integral_action_removes_the_steady_error_of_a_constant_disturbance(fmu_dir):
    """Constant reference 0.3 rad, constant 0.05 N.m disturbance at the shoulder, online mode:
    plain SDRE keeps a constant error; with the integrator the error goes to zero
    exponentially, at the rate of the integrator's closed-loop mode predicted by the linear
    theory at that equilibrium (-0.2 1/s: a factor 7.4 every 10 s)."""
    s = scenarios.load(SCENARIOS / "pendubot_sdre.toml", fmu_dir).with_overrides(
        stop_time=40.0, parameters={"controller.mode": ONLINE, "reference.A": 0.0,
                                    "reference.offset": 0.3, "plant.tau_d1": 0.05})
    errors = {}
    for name in ("SdrePendubot", "SdreIntegralPendubot"):
        d = run(with_fmu(s, "controller", name)).data
        e = d["reference.r"] - d["plant.q2"]
        errors[name] = np.abs(e[np.searchsorted(d["time"], [20.0, 30.0, 39.9])])
    plain, integral = errors["SdrePendubot"], errors["SdreIntegralPendubot"]
    assert plain[-1] > 1e-4 and np.ptp(plain) < 1e-2 * plain[-1]  # a steady error without the integrator
    assert integral[-1] < 0.1 * plain[-1]
    measured = math.log(integral[2] / integral[1]) / 9.9
    predicted = _slowest_closed_loop_rate(designs.PENDUBOT_QI, 0.3)
    assert measured == pytest.approx(predicted, rel=0.05)
    assert math.log(integral[1] / integral[0]) / 10.0 == pytest.approx(predicted, rel=0.05)


# -- optimal sliding mode (section 3.3, 4.1.5) ----------------------------------------------
def _pendubot_with_disturbance(fmu_dir, controller, disturbance, stop_time=16.0):
    data = tomllib.loads((SCENARIOS / "pendubot_sdre.toml").read_text())
    data["instances"]["controller"]["fmu"] = controller
    data["experiment"]["stop_time"] = stop_time
    if disturbance is not None:
        data["instances"]["disturbance"] = disturbance
        # the reference sources speak rad; the disturbance is a torque: declared conversion
        data["connections"].append({"from": "disturbance.r", "to": "plant.tau_d1", "factor": 1.0})
    if controller == "SmcPendubot":
        data["record"]["variables"].append("controller.sigma")
    return run(from_dict(data, "pendubot+disturbance", SCENARIOS, fmu_dir)).data


STEP = {"fmu": "StepsAndRamps", "parameters": {"ramp": 0.0, "t1": 8.0, "v1": 0.1, "t2": 100.0,
                                               "v2": 0.1, "t3": 100.0, "v3": 0.1, "t4": 100.0, "v4": 0.1}}
SINUSOID = {"fmu": "Sine", "parameters": {"A": 0.1, "omega": 1.0}}


@pytest.mark.slow
@pytest.mark.parametrize("disturbance", [None, STEP, SINUSOID], ids=["none", "step", "sinusoid"])
def test_sliding_mode_tracks_and_rejects_matched_disturbances_better_than_sdre(fmu_dir, disturbance):
    rms, worst = {}, {}
    for controller in ("SdrePendubot", "SmcPendubot"):
        d = _pendubot_with_disturbance(fmu_dir, controller, disturbance)
        m = metrics.after(d["time"], 5.0)
        rms[controller] = rms_after(d, 5.0)
        worst[controller] = metrics.max_error(d["reference.r"][m], d["plant.q2"][m])
        assert upright_after(d, 5.0) < 0.05
        if controller == "SmcPendubot":
            # sigma is held near zero once the sliding mode is reached (0.5 s here)
            assert np.max(np.abs(d["controller.sigma"][d["time"] > 0.5])) < 0.05
    assert worst["SmcPendubot"] < 0.3  # bounded: well inside the 1.2 rad amplitude
    assert rms["SmcPendubot"] < rms["SdrePendubot"]


@pytest.mark.slow
def test_preview_mode_cuts_the_tracking_error_tenfold(fmu_dir, pendubot_online):
    """z from its backward-time equation over the known (exosystem) reference instead of the
    thesis's forward integration: the lag, and so the error, nearly vanish."""
    d = _pendubot(fmu_dir, PREVIEW)
    assert rms_after(d, 5.0) * 10 < rms_after(pendubot_online, 5.0)
    assert upright_after(d, 5.0) < 0.05


def test_preview_is_not_offered_with_the_sliding_mode(fmu_paths):
    with instance(fmu_paths["SmcPendubot"]) as c:
        c.slave.enterInitializationMode()
        with pytest.raises(FMICallException):
            c.set(mode=PREVIEW)
        assert "mode = 3 refused" in " ".join(c.sink.errors())


def test_integral_output_phi_integrates_the_tracking_error(fmu_paths):
    with instance(fmu_paths["SdreIntegralPendubot"]) as c:
        c.slave.enterInitializationMode()
        c.set(Phi_0=0.25)
        c.slave.exitInitializationMode()
        c.set(q1=math.pi / 2 - 0.3, q2=0.4, r=0.3)
        for k in range(10):
            c.slave.doStep(k * 1e-3, 1e-3)
        assert c.get("Phi")[0] == pytest.approx(0.25 + 10 * 1e-3 * 0.1, rel=1e-12)


def test_divergence_in_safe_mode_holds_the_safe_output(fmu_paths):
    with instance(fmu_paths["SdrePendubot"]) as c:
        c.slave.enterInitializationMode()
        c.set(P_max=1.0, on_failure=2)
        c.slave.exitInitializationMode()
        c.set(q1=math.pi / 2 + 0.1)
        assert c.get("tau")[0] != 0.0
        c.slave.doStep(0.0, 1e-3)  # diverges: safe mode, not an error
        c.set(q1=math.pi / 2 + 0.05)
        assert c.get("tau") == [0.0]
        c.slave.doStep(1e-3, 1e-3)
        assert c.get("tau") == [0.0]
        assert any(s == "WARNING" and "diverged" in m for _, s, m in c.sink.messages)
