"""Benchmark: the four-FMU rotary-pendulum loop (reference, controller, motor, plant) at 1 ms.

Runs, in one process and one after another, the same system
  1. through our master (Gauss-Seidel and Jacobi),
  2. as one plain Python loop over the same model functions (fmus/models/closed_loops.py),
  3. through libcosim (libcosimpy) on the same FMUs,
and prints steps per second, the real-time factor and the ratios between them, plus how far
the results differ. All record every 10 ms; the wall time includes loading the FMUs. Usage (after `cosim build`):

    python benchmarks/cosim_loop.py [--stop-time 120] [--repeat 1]
"""
from __future__ import annotations

from cosim.blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy loads

import argparse  # noqa: E402
import time
from dataclasses import replace

import numpy as np

from cosim import scenario as scenarios
from cosim.interop.libcosim import run_in_libcosim
from cosim.master import run
from fmus.models.closed_loops import RipLoop, run_rip_loop

SCENARIO = scenarios.SHIPPED / "rip_state_feedback.toml"


def best_of(repeat: int, fn):
    best, value = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - t)
    return best, value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=120.0)
    parser.add_argument("--repeat", type=int, default=1, help="best of N runs for each")
    args = parser.parse_args()

    base = scenarios.load(SCENARIO)
    one_rate = replace(base, instances=tuple(replace(i, step=None) for i in base.instances),
                       stop_time=args.stop_time, record_interval=0.01,
                       record=("reference.r", "plant.theta", "plant.alpha", "controller.u", "motor.tau"))
    steps = round(args.stop_time / base.step)
    gains = tuple(base.instance("controller").parameters[f"k{i}"] for i in range(1, 5))

    timings = {}
    timings["master gauss-seidel"], gs = best_of(args.repeat, lambda: run(one_rate).data)
    timings["master jacobi"], ja = best_of(args.repeat, lambda: run(replace(one_rate, algorithm="jacobi")).data)
    timings["monolithic python loop"], mono = best_of(
        args.repeat, lambda: run_rip_loop(RipLoop(gains), base.step, steps))
    timings["libcosim (jacobi)"], lc = best_of(args.repeat, lambda: run_in_libcosim(replace(one_rate, algorithm="jacobi")))

    print(f"four-FMU loop, {steps} steps of {base.step * 1e3:g} ms ({args.stop_time:g} s simulated), "
          f"best of {args.repeat}")
    for name, wall in timings.items():
        print(f"  {name:<24} {wall:8.3f} s wall  {steps / wall:10.0f} steps/s  "
              f"{args.stop_time / wall:7.1f}x real time")
    m = timings["master gauss-seidel"]
    print(f"  master / monolithic loop        : {m / timings['monolithic python loop']:.2f}")
    print(f"  libcosim / master (jacobi)      : {timings['libcosim (jacobi)'] / timings['master jacobi']:.2f}")
    ours = np.column_stack([gs[n] for n in gs.dtype.names])
    print(f"  max |master GS - monolithic|    : {np.max(np.abs(ours - mono[::10])):.2e}")
    ja_rows = np.column_stack([ja[n] for n in ja.dtype.names])[1:]
    print(f"  max |master Jacobi - libcosim|  : {np.max(np.abs(ja_rows - lc)):.2e}")


if __name__ == "__main__":
    main()
