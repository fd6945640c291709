"""Closed loops on native FMUs track as on the Python ones: pendubot_sdre in every mode and
rip_sdre online and preview, both algorithms' scenario as shipped (Gauss-Seidel), the same
metrics (rms tracking error, upright deviation) and trajectories.

Tolerance: the controllers agree step by step within the Riccati conditioning bound (about
1e-10 relative, tests/test_native_controllers.py) and the plants to round-off; the loops are
stable, so these differences stay of that order: trajectories within 1e-7 rad and metrics
within 1e-6 relative.
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from cosim import scenario as scenarios
from cosim.master import run
from fmus.models import metrics
from tests.closed_loop import compare_with_libcosim, rms_after, upright_after
from tests.native_host.fixtures import native_dir

# the LQR baseline loses the Pendubot at t = 4.45-4.49 s on both builds (a fall whose
# time is sensitive to round-off): compared before it
LOOPS = ([("pendubot_sdre", m, 10.0) for m in (0, 1, 3)] + [("pendubot_sdre", 2, 3.0)]
         + [("rip_sdre", m, 20.0) for m in (0, 3)])


def _data(name: str, mode: int, stop_time: float, fmu_dir):
    loaded = scenarios.load(scenarios.find(name), fmu_dir=fmu_dir)
    return run(loaded.with_overrides(stop_time=stop_time,
                                     parameters={"controller.mode": mode})).data


@pytest.mark.slow
@pytest.mark.parametrize("name, mode, stop_time", LOOPS, ids=[f"{n}-mode{m}" for n, m, _ in LOOPS])
def test_closed_loop_on_native_fmus_tracks_as_on_python_ones(fmu_dir, name, mode, stop_time):
    ours = _data(name, mode, stop_time, native_dir())
    python = _data(name, mode, stop_time, fmu_dir)
    assert ours.dtype.names == python.dtype.names
    if name == "pendubot_sdre":
        signals = ("plant.q1", "plant.q2")
        found = [(rms_after(d, 2.0), upright_after(d, 2.0)) for d in (ours, python)]
    else:
        signals = ("plant.theta", "plant.alpha")
        found = [(rms_after(d, 2.0, output="plant.theta"),
                  metrics.max_abs(d["plant.alpha"][metrics.after(d["time"], 2.0)]))
                 for d in (ours, python)]
    for signal in signals:
        np.testing.assert_allclose(ours[signal], python[signal], rtol=0, atol=1e-7)
    np.testing.assert_allclose(found[0], found[1], rtol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pendubot_sdre", "rip_sdre", "fig_4_4_to_4_9_improved"])  # the last: SmcPendubot
def test_libcosim_gives_our_masters_results_on_the_native_controllers(tmp_path, name):
    pytest.importorskip("libcosimpy")
    loaded = scenarios.load(scenarios.find(name), fmu_dir=native_dir())
    every_step = replace(loaded, record_interval=None).with_overrides(stop_time=1.0,
                                                                     algorithm="jacobi")
    ours, theirs = compare_with_libcosim(every_step, tmp_path / f"{name}.ssp")
    assert np.ptp(ours[:, 1:], axis=0).max() > 1e-3
    # libcosim's fmi2DoStep steps are double(t + h) - double(t) of its nanosecond clock (h
    # +- 1 ulp), carried by the loop's gains: the tolerance of the Python controllers' test
    # (tests/test_controllers_in_libcosim.py, online mode), scaled by each column's size
    scale = np.maximum(1.0, np.max(np.abs(ours), axis=0))
    assert np.max(np.abs(ours - theirs) / scale) < 1e-9
