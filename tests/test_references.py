"""Reference-signal models (thesis eq. 4.29, steps and ramps, exosystem eqs. 4.11-4.12) and
their FMUs: values, derivatives, validation, and an FMPy run equal to the FMI-free model."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

import builders.build
import builders.catalog
from cosim.fmu_info import read_fmu
from cosim.errors import RunError
from tests.single_runs import rows as single_rows
from fmus.models.references import SCHEDULE_4_29, exosystem, schedule_4_29, steps_and_ramps
from tests.fmi_harness import expect_error, instance

BREAKS = (21.0, 43.0, 52.0, 62.6, 63.0, 111.67)


def _sine_piece(t):
    return 1.1 * math.sin(0.2 * t)


def _central_difference(f, t, h=1e-5):
    return (f(t + h)[0] - f(t - h)[0]) / (2 * h)


# -- eq. 4.29 ----------------------------------------------------------------------------

def test_schedule_table_is_eq_4_29_with_the_sine_from_63_s():
    assert [p.start for p in SCHEDULE_4_29] == [-math.inf, *BREAKS]
    assert [p.level for p in SCHEDULE_4_29] == [0.0, 1.0, 0.0, -1.0, 0.0, 0.0, 0.0]
    assert [(p.amplitude, p.omega) for p in SCHEDULE_4_29] == [(0.0, 0.0)] * 5 + [(1.1, 0.2),
                                                                                (0.0, 0.0)]


@pytest.mark.parametrize("t,expected", [
    (-3.0, 0.0), (0.0, 0.0), (10.0, 0.0), (20.999, 0.0),
    (21.0, 1.0), (30.0, 1.0), (42.999, 1.0),
    (43.0, 0.0), (47.0, 0.0), (51.999, 0.0),
    (52.0, -1.0), (57.0, -1.0), (62.599, -1.0),
    (62.6, 0.0), (62.8, 0.0), (62.999, 0.0),
    (111.67, 0.0), (115.0, 0.0), (1e4, 0.0),
])
def test_schedule_constant_pieces(t, expected):
    assert schedule_4_29(t) == (expected, 0.0)


@pytest.mark.parametrize("t", [63.0, 63.001, 70.0, 80.0, 95.5, 111.0, 111.669])
def test_schedule_sine_piece(t):
    r, dr = schedule_4_29(t)
    assert r == pytest.approx(_sine_piece(t), abs=1e-15)
    if t != 63.0:  # 63 s is a jump (0 -> 1.1 sin 12.6): dr = 0 there
        assert dr == pytest.approx(0.22 * math.cos(0.2 * t), abs=1e-15)


def test_schedule_dr_is_zero_at_every_jump():
    for t in BREAKS:
        assert schedule_4_29(t)[1] == 0.0
        assert schedule_4_29(t - 1e-9)[0] != schedule_4_29(t)[0]  # every breakpoint jumps


def test_schedule_dr_is_the_derivative_of_r_away_from_jumps():
    ts = np.linspace(-5.0, 130.0, 27001)
    ts = [t for t in ts if min(abs(t - b) for b in BREAKS) > 1e-3]
    worst = max(abs(schedule_4_29(t)[1] - _central_difference(schedule_4_29, t)) for t in ts)
    assert worst <= 1e-6


# -- steps and ramps ---------------------------------------------------------------------

TIMES, VALUES = (0.0, 1.0, 3.0, 3.2, 6.0), (0.5, 1.5, -1.0, 2.0, 2.0)


def test_steps_hold_each_level_from_its_time():
    f = lambda t: steps_and_ramps(t, TIMES, VALUES, 0.0)  # noqa: E731
    assert f(-1.0) == (0.5, 0.0) and f(0.99) == (0.5, 0.0)
    for t, v in zip(TIMES, VALUES):
        assert f(t) == (v, 0.0)
        assert f(t + 0.1) == (v, 0.0)
    assert f(100.0) == (2.0, 0.0)


def test_ramps_are_continuous_reach_their_levels_and_have_the_right_slope():
    ramp = 0.5  # the change at 3.2 s starts before the one at 3.0 s has ended
    f = lambda t: steps_and_ramps(t, TIMES, VALUES, ramp)  # noqa: E731
    ts = np.arange(-1.0, 8.0, 1e-4)
    r = np.array([f(t)[0] for t in ts])
    slopes = np.array([abs(f(t)[1]) for t in ts])
    assert np.max(np.abs(np.diff(r))) <= slopes.max() * 1e-4 * (1 + 1e-9)
    for t in TIMES[1:]:  # no jump at a change
        assert f(t)[0] == pytest.approx(f(t - 1e-12)[0], abs=1e-9)
    assert f(1.0 + ramp) == (1.5, 0.0) and f(1.25) == (1.0, 2.0)
    start = f(3.2)[0]  # the ramp to -1 reached 1.5 - 2.5 * 0.2 / 0.5 = 0.5
    assert start == pytest.approx(0.5, abs=1e-12)
    assert f(3.2)[1] == pytest.approx((2.0 - 0.5) / ramp, abs=1e-12)
    assert f(3.2 + ramp) == (2.0, 0.0) and f(7.0) == (2.0, 0.0)
    corners = [c for t in TIMES for c in (t, t + ramp)]
    for t in ts[::10]:
        if min(abs(t - c) for c in corners) > 1e-3:
            assert f(t)[1] == pytest.approx(_central_difference(f, t), abs=1e-6)


def test_steps_and_ramps_refuse_bad_arguments():
    with pytest.raises(ValueError, match="ramp"):
        steps_and_ramps(0.0, TIMES, VALUES, -0.1)
    with pytest.raises(ValueError, match="non-decreasing"):
        steps_and_ramps(0.0, (0.0, 2.0, 1.0), (0.0, 1.0, 2.0), 0.0)
    with pytest.raises(ValueError, match="equal length"):
        steps_and_ramps(0.0, (0.0, 1.0), (0.0,), 0.0)


# -- exosystem ---------------------------------------------------------------------------

@pytest.mark.parametrize("w0,alpha", [((-1.2, 0.0), 0.2), ((0.3, -0.7), 1.5), ((2.0, 1.0), 0.05)])
def test_exosystem_solves_its_ode_with_its_amplitude(w0, alpha):
    ts = np.linspace(0.0, 60.0, 601)
    sol = solve_ivp(lambda t, w: [alpha * w[1], -alpha * w[0]], (0.0, 60.0), w0, t_eval=ts,
                    rtol=1e-10, atol=1e-12, method="DOP853")
    ours = np.array([exosystem(t, *w0, alpha) for t in ts])
    assert np.max(np.abs(ours[:, 0] - sol.y[1])) <= 1e-8
    assert np.max(np.abs(ours[:, 1] - (-alpha * sol.y[0]))) <= 1e-8
    amplitude = math.hypot(*w0)
    # r^2 + (dr / alpha)^2 = w2^2 + w1^2 is invariant; r reaches +-amplitude
    assert np.max(np.abs(np.hypot(ours[:, 0], ours[:, 1] / alpha) - amplitude)) <= 1e-12
    fine = np.linspace(0.0, 2 * math.pi / alpha, 20001)
    assert max(exosystem(t, *w0, alpha)[0] for t in fine) == pytest.approx(amplitude, rel=1e-6)
    assert exosystem(0.0, *w0, alpha) == (w0[1], -alpha * w0[0])


# -- FMUs --------------------------------------------------------------------------------

NEW_FMUS = {
    "Schedule429": "fmus.slaves.schedule_reference:Schedule429",
    "StepsAndRamps": "fmus.slaves.step_reference:StepsAndRamps",
    "Exosystem": "fmus.slaves.exosystem_reference:Exosystem",
}


@pytest.fixture(scope="module")
def reference_fmus(tmp_path_factory):
    """Build the three FMUs with the catalog extended for this module only."""
    out = tmp_path_factory.mktemp("reference_fmus")
    with pytest.MonkeyPatch.context() as mp:
        # builders.build imported CATALOG by name: patch both (undone in reverse order)
        for catalog in (builders.catalog.CATALOG, builders.build.CATALOG):
            for name, target in NEW_FMUS.items():
                mp.setitem(catalog, name, target)
        yield {name: builders.build.build_fmu(name, out) for name in NEW_FMUS}


def _steps_and_ramps_model(p):
    times = (-math.inf, p["t1"], p["t2"], p["t3"], p["t4"])
    values = tuple(p[f"v{i}"] for i in range(5))
    return lambda t: steps_and_ramps(t, times, values, p["ramp"])


# FMU -> (step [s], steps, start values, FMI-free model of those start values)
FMU_RUNS = {
    "Schedule429": (0.05, 2500, {},
                    lambda p: schedule_4_29),
    "Schedule429-scaled": (0.05, 2500, {"scale": -0.5, "time_shift": 2.5},
                           lambda p: lambda t: tuple(-0.5 * v for v in schedule_4_29(t - 2.5))),
    "StepsAndRamps": (0.01, 1000, {"v0": 0.0, "t1": 1.0, "v1": 1.0, "t2": 3.0, "v2": 0.0,
                                   "t3": 5.0, "v3": -1.0, "t4": 7.0, "v4": 0.0, "ramp": 0.5},
                      _steps_and_ramps_model),
    "StepsAndRamps-steps": (0.01, 500, {"v0": 0.2, "t1": 0.5, "v1": 1.0, "t2": 0.5, "v2": -2.0,
                                        "t3": 2.0, "v3": 3.0, "t4": 4.0, "v4": 0.0, "ramp": 0.0},
                            _steps_and_ramps_model),
    "Exosystem": (0.01, 1000, {}, lambda p: lambda t: exosystem(t, -1.2, 0.0, 0.2)),
    "Exosystem-set": (0.01, 1000, {"w1_0": 0.3, "w2_0": -0.7, "alpha": 1.5},
                      lambda p: lambda t: exosystem(t, 0.3, -0.7, 1.5)),
}


@pytest.mark.parametrize("name", list(NEW_FMUS))
def test_reference_fmu_passes_fmpy_validation(reference_fmus, name):
    path = reference_fmus[name]
    assert validate_fmu(str(path)) == []
    info = read_fmu(path)
    assert (info.unit("r"), info.unit("dr")) == ("rad", "rad/s")
    assert [o.dependencies for o in info.description.outputs] == [[], []]


@pytest.mark.parametrize("case", list(FMU_RUNS))
def test_reference_fmu_run_equals_the_model(reference_fmus, case):
    name = case.split("-")[0]
    step, steps, start, model = FMU_RUNS[case]
    rows = single_rows(reference_fmus[name], ("r", "dr"), step, steps, start)
    # the FMU's time after step k is k h + h (what FMPy passes plus the step), not (k+1) h
    times = [0.0] + [k * step + step for k in range(steps)]
    assert np.allclose(rows[:, 0], times, rtol=0, atol=1e-9)
    f = model(start)
    expected = np.array([f(t) for t in times])
    assert np.ptp(expected[:, 0]) > 0.5  # the run is not trivial
    assert np.max(np.abs(rows[:, 1:] - expected)) <= 1e-12


def test_outputs_are_right_in_initialisation_mode(reference_fmus):
    with instance(reference_fmus["Exosystem"]) as inst:
        inst.slave.enterInitializationMode()
        inst.set(w1_0=0.3, w2_0=-0.7, alpha=1.5)
        assert inst.get("r", "dr") == [-0.7, -1.5 * 0.3]
    with instance(reference_fmus["Schedule429"]) as inst:
        inst.slave.enterInitializationMode()
        inst.set(time_shift=-30.0, scale=2.0)
        assert inst.get("r", "dr") == [2.0, 0.0]


@pytest.mark.parametrize("name,start,words", [
    ("Exosystem", {"alpha": -1.0}, ["alpha", "-1.0", "> 0"]),
    ("Exosystem", {"alpha": 0.0}, ["alpha", "0.0", "> 0"]),
    ("StepsAndRamps", {"ramp": -0.1}, ["ramp", "-0.1", ">= 0"]),
    ("StepsAndRamps", {"t2": 0.5}, ["t2", "0.5", "t1 = 1.0"]),
])
def test_invalid_parameter_fails_the_run_naming_it(reference_fmus, capfd, name, start, words):
    with pytest.raises(RunError) as err:
        single_rows(reference_fmus[name], ("r", "dr"), 0.01, 10, start)
    message = str(err.value)
    for word in [name, *words]:
        assert word in message, (word, message)
    assert "Traceback" not in capfd.readouterr().err


@pytest.mark.parametrize("name,start,words", [
    ("StepsAndRamps", {"v3": math.nan}, ["v3", "nan"]),
    ("Schedule429", {"time_shift": math.inf}, ["time_shift", "inf"]),
])
def test_non_finite_parameter_refused_by_the_fmu(reference_fmus, capfd, name, start, words):
    """The master refuses these before they reach an FMU; another importer may not, so the
    FMU refuses them itself at fmi2SetReal."""
    with instance(reference_fmus[name]) as inst:
        expect_error(inst, lambda: inst.set(**start), name, *words)
    assert "Traceback" not in capfd.readouterr().err
