"""Benchmark: cost of one controller step per mode (online, algebraic, lqr, preview), both plants.

A controller step is one evaluation of u (and its diagnostics) plus the advance of its state
over the 1 ms sample, measured on the FMI-free model (the FMU adds its FMI call cost, see
benchmarks/cosim_loop.py) at states along a tracking run. The thesis claims the online form
is cheaper than solving the Riccati equation at every step; the ratio below measures it.
Usage: python benchmarks/controller_step.py [--steps 2000]
"""
from __future__ import annotations

from cosim.blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy loads

import argparse  # noqa: E402
import time

import numpy as np

from fmus.models import motor_gearbox as mg
from fmus.models import pendubot as pb
from fmus.models import rotary_pendulum as rp
from fmus.models import sdc
from fmus.models.sdre import MODES, Design, Tracker

PLANTS = {
    "Pendubot": (lambda: (lambda x, p=pb.PendubotParameters.appendix_f(): sdc.pendubot(p, x)),
                 (2000.0, 1.0, 10.0, 1.0), 1.0),
    "RotaryPendulum+SRV02": (lambda: (lambda x, p=rp.RotaryPendulumParameters.table_4_3(),
                                      m=mg.MotorGearboxParameters.table_4_3(): sdc.rotary_pendulum(p, m, x)),
                             (500.0, 1000.0, 10.0, 10.0), 30.0),
}


def states(n: int) -> np.ndarray:
    t = np.arange(n) * 1e-3
    chi = 1.2 * np.sin(0.2 * t + 1.0)
    return np.column_stack([-chi + 0.01, chi, -0.24 * np.cos(0.2 * t), 0.24 * np.cos(0.2 * t)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    args = parser.parse_args()
    xs = states(args.steps)
    for plant, (make, q, r) in PLANTS.items():
        cost = {}
        for mode in MODES:
            tracker = Tracker(make(), Design(q, r, np.eye(4)), mode)
            start = time.perf_counter()
            for x in xs:
                ref = np.array([-x[1], x[1], -x[3], x[3]])
                rate = np.array([-x[3], x[3], 0.04 * x[1], -0.04 * x[1]])
                ev = tracker.evaluate(x, ref, rate)
                tracker.advance(x, ref, 1e-3, ev)
            cost[mode] = (time.perf_counter() - start) / len(xs)
        print(f"{plant}: " + ", ".join(f"{m} {1e6 * c:.0f} us/step" for m, c in cost.items())
              + f"; algebraic / online = {cost['algebraic'] / cost['online']:.2f}")


if __name__ == "__main__":
    main()
