"""Benchmark: cost of one controller step per mode (online, algebraic, lqr, preview), every law.

A controller step is one evaluation of u (and its diagnostics) plus the advance of its state
over the 1 ms sample, measured on the FMI-free model (the FMU adds its FMI call cost, see
benchmarks/cosim_loop.py) at states along a tracking run. The thesis claims the online form
is cheaper than solving the Riccati equation at every step; the ratio below measures it, and
the last line the Riccati solver alone (SLICOT, which we use, against scipy's).
Usage: python benchmarks/controller_step.py [--steps 2000] [--fmus build/fmus]
(needs scipy: pip install -e ".[test]"; --fmus also times the controller FMUs in FMPy)
"""
from __future__ import annotations

from cosim.blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy loads

import argparse  # noqa: E402
import shutil
import time
from pathlib import Path

import numpy as np

from fmus.models import pendubot as pb
from fmus.models import sdc
from fmus.models import designs
from fmus.models.control.catalog import LAWS
from fmus.models.control.modes import Mode
from fmus.models.control.riccati import algebraic_riccati

_PENDUBOT = pb.PendubotParameters.appendix_f()


def states(n: int) -> np.ndarray:
    t = np.arange(n) * 1e-3
    chi = 1.2 * np.sin(0.2 * t + 1.0)
    return np.column_stack([-chi + 0.01, chi, -0.24 * np.cos(0.2 * t), 0.24 * np.cos(0.2 * t)])


def riccati_solvers(xs: np.ndarray) -> str:
    """The Riccati solve alone on the Pendubot's A(x), B(x): SLICOT (ours) against scipy's."""
    import scipy.linalg as sl
    pairs = [sdc.pendubot(_PENDUBOT, x) for x in xs]
    r = np.array([[designs.PENDUBOT.r]])
    start = time.perf_counter()
    for a, b in pairs:
        algebraic_riccati(a, b, designs.PENDUBOT)
    ours = (time.perf_counter() - start) / len(pairs)
    start = time.perf_counter()
    for a, b in pairs:
        sl.solve_continuous_are(a, b, designs.PENDUBOT.ctqc, r)
    scipys = (time.perf_counter() - start) / len(pairs)
    return (f"Riccati solve (Pendubot, 4x4): SLICOT SB02MD {1e6 * ours:.0f} us, scipy "
            f"solve_continuous_are {1e6 * scipys:.0f} us; scipy / SLICOT = {scipys / ours:.1f}")


_PENDUBOT_INPUTS = (("q1", "q2", "dq1", "dq2", "r", "dr"),
                    lambda x: (*sdc.sdc_state_to_pendubot(x), x[1], x[3]))
FMU_LAWS = {  # FMU: (its law, (input names, their values at a benchmark state x), output)
    "SdrePendubot": ("pendubot_sdre", _PENDUBOT_INPUTS, "tau"),
    "SdreIntegralPendubot": ("pendubot_sdre_integral", _PENDUBOT_INPUTS, "tau"),
    "SmcPendubot": ("pendubot_sliding_mode", _PENDUBOT_INPUTS, "tau"),
    "SdreRotaryPendulum": ("rip_sdre", (("theta", "alpha", "dtheta", "dalpha", "r", "dr"),
                                        lambda x: (x[1], 0.01, x[3], 0.0, x[1], x[3])), "V"),
}


def fmu_steps(fmu_dir: Path, xs: np.ndarray) -> None:
    """The same steps through the controller FMUs in FMPy: set the six inputs, get the
    output, fmi2DoStep; the cost an importer sees at each 1 ms sample."""
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    from cosim.fmu_info import read_fmu
    for name, (law, (inputs, values), output) in FMU_LAWS.items():
        info = read_fmu(fmu_dir / f"{name}.fmu")
        md = info.description
        refs = [info.variable(n).valueReference for n in inputs]
        out, mode_ref = [info.variable(output).valueReference], info.variable("mode").valueReference
        cost = {}
        for mode in LAWS[law].modes:
            unzipped = extract(str(info.path))
            slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                              modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
            slave.instantiate()
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
            slave.setInteger([mode_ref], [int(mode)])
            slave.exitInitializationMode()
            start = time.perf_counter()
            for k, x in enumerate(xs):
                slave.setReal(refs, list(values(x)))
                slave.getReal(out)
                slave.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
            cost[mode] = (time.perf_counter() - start) / len(xs)
            slave.terminate()
            slave.freeInstance()
            shutil.rmtree(unzipped, ignore_errors=True)
        print(f"{name}.fmu: " + ", ".join(f"{m.label} {1e6 * c:.0f} us/step" for m, c in cost.items()), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--fmus", type=Path, default=None,
                        help="folder of built FMUs (cosim build): also time the controller FMUs")
    args = parser.parse_args()
    xs = states(args.steps)
    for name, entry in LAWS.items():
        cost = {}
        for mode in entry.modes:
            law = entry.build(mode)
            start = time.perf_counter()
            for x in xs:
                ref = sdc.pendubot_reference(x[1], x[3])
                rate = sdc.pendubot_reference_rate(x[1], x[3], 0.2)
                law.advance(law.evaluate(x, ref, rate), 1e-3)
            cost[mode] = (time.perf_counter() - start) / len(xs)
        print(f"{name} ({entry.plant}): " + ", ".join(f"{m.label} {1e6 * c:.0f} us/step" for m, c in cost.items())
              + f"; algebraic / online = {cost[Mode.ALGEBRAIC] / cost[Mode.ONLINE]:.2f}", flush=True)
    print(riccati_solvers(xs))
    if args.fmus is not None:
        fmu_steps(args.fmus, xs)


if __name__ == "__main__":
    main()
