"""Why the sliding variable's band is wider in the FMU loop than in a plain loop, and that the
fix removes it: the numbers of reports/sliding_band.md.

Every case is the sliding mode (configuration improved: the redesign, online mode) on the
appendix F Pendubot tracking chi = 1.2 sin(0.2 t) from x(0) of section 4.1.3, 1 ms control
step, 10 s; the band is max |sigma| [rad/s] over t > 0.5 s, sigma of the evaluation whose u
goes to the plant (the FMU's ``sigma`` output). One thing changes at a time:

* FMI-free (:func:`fmus.models.closed_loops.run_pendubot_law`): the sampled-data loop
  (``held="start"``), the state of the step's end in the law's advance (``held="end"``, what
  a controller FMU stepped after the plant in a Gauss-Seidel run receives), the measurement
  delayed by one step (what a Jacobi run gives), sigma sampled every 10 ms instead of 1 ms;
* with the FMUs (the master, built FMUs): Gauss-Seidel, Jacobi, the plant's RK4 on 0.25 ms
  sub-steps, the record interval 10 ms.

Run: ``python reports/sliding_band.py [--fmu-dir DIR]`` (FMUs from ``cosim build``; without
``--fmu-dir`` the default FMU folder). Prints a Markdown table.
"""
from __future__ import annotations

import argparse
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from tempfile import TemporaryDirectory

import numpy as np

from cosim import master
from cosim.locations import default_fmu_dir
from cosim.scenario import SHIPPED, from_dict
from fmus.models import closed_loops
from fmus.models.control.catalog import LAWS
from fmus.models.control.configuration import Configuration
from fmus.models.control.law import Evaluation, Law
from fmus.models.control.modes import Mode

AMPLITUDE, STOP_TIME, STEP, AFTER = 1.2, 10.0, 1e-3, 0.5


def sliding_law(configuration: Configuration = Configuration.IMPROVED) -> Law:
    """The law every case runs (online mode)."""
    return LAWS["pendubot_sliding_mode"].build(Mode.ONLINE, configuration=configuration)


@dataclass
class Recorder:
    """A law that records, per step, the sigma of the evaluation whose u the plant receives
    (the first evaluation after an advance, or the first of all) and the sigma of the
    evaluation the law is advanced with; ``delayed`` evaluates the law at the previous call's
    state and reference (a one-step measurement delay, as a Jacobi run)."""

    law: Law
    delayed: bool = False
    applied: list[float] = field(default_factory=list)
    advanced: list[float] = field(default_factory=list)
    _fresh: bool = True
    _previous: tuple | None = None

    @property
    def cost(self) -> float:
        return self.law.cost

    def evaluate(self, x: np.ndarray, ref: np.ndarray, ref_rate: np.ndarray | None = None) -> Evaluation:
        if self.delayed:
            current, (x, ref, ref_rate) = (x, ref, ref_rate), self._previous or (x, ref, ref_rate)
            self._previous = current
        evaluation = self.law.evaluate(x, ref, ref_rate)
        if self._fresh:
            self.applied.append(evaluation.sigma)
            self._fresh = False
        return evaluation

    def advance(self, evaluation: Evaluation, h: float) -> None:
        self.advanced.append(evaluation.sigma)
        self.law.advance(evaluation, h)
        self._fresh = True


def band(t: np.ndarray, sigma: np.ndarray, every: int = 1) -> float:
    """max |sigma| over t > AFTER, of every ``every``-th sample."""
    t, sigma = t[::every], sigma[::every]
    return float(np.max(np.abs(sigma[t > AFTER])))


def fmi_free(held: str = "start", delayed: bool = False,
             configuration: Configuration = Configuration.IMPROVED) -> tuple[np.ndarray, Recorder]:
    """The FMI-free loop's rows (t, chi, q1, q2, u) and its recorder."""
    recorder = Recorder(sliding_law(configuration), delayed=delayed)
    rows = closed_loops.run_pendubot_law(recorder, AMPLITUDE, STOP_TIME, STEP, held=held)
    return rows, recorder


def fmu_loop(fmu_dir: Path, algorithm: str = "gauss-seidel", plant_substep: float | None = None,
             interval: float = STEP) -> np.ndarray:
    """The shipped Pendubot scenario with SmcPendubot, as the cases vary it; its data."""
    data = tomllib.loads((SHIPPED / "pendubot_sdre.toml").read_text())
    data["instances"]["controller"]["fmu"] = "SmcPendubot"
    data["experiment"].update(stop_time=STOP_TIME, step=STEP, algorithm=algorithm)
    if plant_substep is not None:
        data["instances"]["plant"]["parameters"]["max_substep"] = plant_substep
    data["record"] = {"interval": interval,
                      "variables": ["controller.sigma", "controller.tau", "plant.q1", "plant.q2"]}
    with TemporaryDirectory() as out:
        return master.run(from_dict(data, "sliding band", SHIPPED, fmu_dir), out_dir=out).data


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fmu-dir", type=Path, default=None, help="the built FMUs (default: cosim's)")
    args = parser.parse_args()
    fmu_dir = args.fmu_dir or default_fmu_dir()

    print("| loop | what changes | band max |sigma|, t > 0.5 s [rad/s] |")
    print("|---|---|---|")
    rows, start = fmi_free("start")
    sampled = np.array(start.applied)
    t = STEP * np.arange(len(sampled))  # applied[k] at t_k, k = 0 .. steps
    print(f"| FMI-free | sampled-data loop (held = start) | {band(t, sampled):.3g} |")
    print(f"| FMI-free | same, sigma sampled every 10 ms | {band(t, sampled, 10):.3g} |")
    _, end = fmi_free("end")
    applied, advanced = np.array(end.applied), np.array(end.advanced)
    print(f"| FMI-free | the step's end state in the advance (held = end) | {band(t, applied):.3g} |")
    print(f"| FMI-free | same, sigma sampled every 10 ms | {band(t, applied, 10):.3g} |")
    # held = end: advanced[k] is sigma at x(t_k+1) with the law's state (P, z, w) of t_k,
    # applied[k + 1] the same x with the state of t_k+1: the advance integrates the sign of
    # the first, the plant receives the u of the second
    mixed = advanced[:len(applied) - 1]
    print(f"| FMI-free | held = end: the sigma the advance integrates (x(t + h), P, z of t) | "
          f"{band(t[1:], mixed):.3g} |")
    print(f"| FMI-free | held = end: applied minus integrated sigma (one step of P, z at x(t + h)) | "
          f"{band(t[1:], applied[1:] - mixed):.3g} |")
    _, delayed = fmi_free("start", delayed=True)
    print(f"| FMI-free | measurement delayed one step (held = start) | {band(t, np.array(delayed.applied)):.3g} |")

    cases = [("Gauss-Seidel (the master's default)", {}),
             ("Jacobi", {"algorithm": "jacobi"}),
             ("Gauss-Seidel, plant RK4 on 0.25 ms sub-steps", {"plant_substep": 2.5e-4}),
             ("Gauss-Seidel, recorded every 10 ms", {"interval": 10 * STEP})]
    gauss_seidel = None
    for name, change in cases:
        d = fmu_loop(fmu_dir, **change)
        print(f"| FMUs | {name} | {band(d['time'], d['controller.sigma']):.3g} |")
        gauss_seidel = d if not change else gauss_seidel
    n = len(rows)
    print()
    print("Gauss-Seidel FMU loop against the FMI-free sampled-data loop, every step:")
    print(f"max |sigma difference| = {np.max(np.abs(gauss_seidel['controller.sigma'] - sampled)):.3g} rad/s, "
          f"max |q2 difference| = {np.max(np.abs(gauss_seidel['plant.q2'][:n] - rows[:, 3])):.3g} rad, "
          f"max |tau difference| = {np.max(np.abs(gauss_seidel['controller.tau'][:n] - rows[:, 4])):.3g} N m")


if __name__ == "__main__":
    main()
