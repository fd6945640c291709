"""Every controller and reference FMU gives the numbers of our master in a second importer,
libcosim, in closed loop: the shipped scenarios exported to SSP and run by libcosim against
our Jacobi master (the algorithm libcosim uses), for every mode each controller offers."""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cosim import scenario as scenarios
from tests.closed_loop import compare_with_libcosim, pendubot_loop, with_fmu

SCENARIOS = scenarios.SHIPPED
STOP = 1.0

CASES = ([("pendubot_sdre", "SdrePendubot", "Sine", m) for m in range(4)]
         + [("pendubot_sdre", "SdreIntegralPendubot", "Exosystem", m) for m in range(4)]
         + [("pendubot_sdre", "SmcPendubot", "StepsAndRamps", m) for m in range(3)]
         + [("rip_sdre", "SdreRotaryPendulum", "Schedule429", m) for m in range(4)])


def _scenario(fmu_dir, name, controller, reference, mode):
    s = with_fmu(scenarios.load(SCENARIOS / f"{name}.toml", fmu_dir), "controller", controller)
    if s.instance("reference").fmu.stem != reference:
        s = with_fmu(s, "reference", reference, parameters={})  # that source's defaults
    s = replace(s, record_interval=None)
    return s.with_overrides(stop_time=STOP, algorithm="jacobi", parameters={"controller.mode": mode})


@pytest.mark.parametrize("name, controller, reference, mode", CASES,
                         ids=[f"{c}-mode{m}-{r}" for _, c, r, m in CASES])
def test_libcosim_gives_our_masters_numbers(fmu_dir, tmp_path, name, controller, reference, mode):
    s = _scenario(fmu_dir, name, controller, reference, mode)
    ours, theirs = compare_with_libcosim(s, tmp_path / "system.ssp")
    assert ours.shape == (round(STOP / s.step), 1 + len(s.record))
    control = 1 + s.record.index(f"controller.{'V' if controller == 'SdreRotaryPendulum' else 'tau'}")
    assert np.ptp(ours[:, control]) > 1e-3  # the loop is doing something
    # libcosim passes fmi2DoStep the step double(t + h) - double(t) of its nanosecond clock
    # (h +- 1 ulp from 8 ms on, see cosim/interop/libcosim.py), so the runs agree to rounding as
    # the loop carries it: relative 1e-16 per step over 1000 steps, amplified by the feedback
    # gains (|P| ~ 1e4 on the Pendubot) and, where the Riccati equation is solved at every step
    # (modes 1 and 3), by its conditioning: a 1e-15 relative change of x moves P by up to
    # 1e-7 relative (tests/test_sdre_maths.py checks that bound), 1e-8 per step for rounding-
    # size differences, at most 1000 times over the run. Scaled by each column's size.
    tolerance = 1e-5 if mode in (1, 3) else 1e-9
    scale = np.maximum(1.0, np.max(np.abs(ours), axis=0))
    assert np.max(np.abs(ours - theirs) / scale) < tolerance


def test_libcosim_runs_the_main_job_and_a_loop_with_a_lag_like_our_master(fmu_dir, fmu_paths, tmp_path):
    """The other FMUs: the README's main scenario (StateFeedback, Sine, MotorGearbox,
    RotaryPendulum) and a Pendubot + StateFeedback loop through a FirstOrderLag."""
    main = scenarios.load(SCENARIOS / "rip_state_feedback.toml", fmu_dir)
    loops = [replace(main, record_interval=None).with_overrides(stop_time=STOP, algorithm="jacobi"),
             replace(pendubot_loop(fmu_paths, algorithm="jacobi", stop_time=STOP, lag=fmu_paths["FirstOrderLag"]),
                     record_interval=None)]
    for k, s in enumerate(loops):
        ours, theirs = compare_with_libcosim(s, tmp_path / f"system{k}.ssp")
        assert np.ptp(ours[:, -1]) > 1e-3
        assert np.max(np.abs(ours - theirs) / np.maximum(1.0, np.max(np.abs(ours), axis=0))) < 1e-12
