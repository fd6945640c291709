"""Tracking range of the Pendubot controllers: the largest amplitude A of
chi_ref = A sin(0.2 t) that a controller tracks with link 2 upright (thesis claim: +-70 deg).

"Tracks" means: the run lasts one full period of the reference (31.4 s) with finite states,
link 2 stays within 0.05 rad of upright after 5 s (|q1 + q2 - pi/2| < 0.05) and the rms of
q2 - chi after 5 s is below 25 % of A. The largest such A is found by bisection between
0.05 and 3 rad to 0.01 rad (assuming a single pass/fail boundary). The plant is the appendix F
model; the controllers (SDRE of Theorem 3, SDRE with integral action of Theorem 4, the optimal
sliding mode of section 4.1.5, each in the modes it offers) are built in a configuration
(``--configuration``): ``thesis`` (its SDC factorization eq. 2.42, the appendix F weights
Q = diag(2000, 1, 1, 10), the explicit-Euler online update, the thesis's sliding-mode design)
or ``improved`` (the project's factorization, eq. 4.3's Q = diag(2000, 1, 10, 1), RK4, the
sliding-mode redesign); see fmus/models/control/catalog.py.

``--failures`` also runs each law just above its range (the bisection's first failing
amplitude; ``--failure-at A``: at A, without bisection) and reports where the run fails: the
time link 2 leaves the upright band, the reference's phase there, and the controllability
measure of the configuration's A(x), B(x) (fmus/models/control/riccati.py: controllability)
there and on the approach to it.

Run: python reports/tracking_range.py [--configuration thesis|improved]
[--controllers sdre integral smc] [--modes online ...] [--online-speed 1] [--held start|end]
[--low 0.05] [--high 3] [--failures | --failure-at A] (a range of 0 means even --low failed; equal to
--high, that --high tracked: widen the ends)
"""
from __future__ import annotations

from cosim.blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy loads

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from functools import lru_cache  # noqa: E402

import numpy as np  # noqa: E402

from fmus.models.closed_loops import run_pendubot_law, tracking_metrics  # noqa: E402
from fmus.models.control.catalog import LAWS, PENDUBOT_SDC  # noqa: E402
from fmus.models.control.configuration import Configuration  # noqa: E402
from fmus.models.control.modes import Mode  # noqa: E402
from fmus.models.control.riccati import controllability  # noqa: E402
from fmus.models.pendubot import PendubotParameters  # noqa: E402
from fmus.models.sdc import pendubot_to_sdc_state  # noqa: E402

OMEGA = 0.2
PERIOD = 2 * math.pi / OMEGA
STEP = 1e-3
CONTROLLERS = {"sdre": LAWS["pendubot_sdre"], "integral": LAWS["pendubot_sdre_integral"],
               "smc": LAWS["pendubot_sliding_mode"]}
#: "Tracks": |q1 + q2 - pi/2| below UPRIGHT [rad] and rms(q2 - chi) below RELATIVE_RMS x A,
#: both over t > AFTER [s] (also the criterion of reports/tracking_range_sweep.py).
UPRIGHT, RELATIVE_RMS, AFTER = 0.05, 0.25, 5.0


@lru_cache(maxsize=16)  # the bisection's last runs are asked for again by main
def run(controller: str, mode: Mode, amplitude: float, speed: float = 1.0, held: str = "start",
        configuration: Configuration = Configuration.IMPROVED) -> np.ndarray:
    """The FMI-free loop's rows (t, chi, q1, q2, u) for one law and amplitude [rad]."""
    law = CONTROLLERS[controller].build(mode, configuration=configuration, online_speed=speed)
    return run_pendubot_law(law, amplitude, PERIOD, STEP, OMEGA, held=held)


def judge(rows: np.ndarray, amplitude: float) -> tuple[bool, float, float]:
    """(tracks, largest upright deviation [rad], rms error [rad]) of a run (module docstring)."""
    if len(rows) < round(PERIOD / STEP):
        return False, math.inf, math.inf
    rms, upright = tracking_metrics(rows, AFTER)
    return upright < UPRIGHT and rms < RELATIVE_RMS * amplitude, upright, rms


def tracks(controller: str, mode: Mode, amplitude: float, speed: float = 1.0, held: str = "start",
           configuration: Configuration = Configuration.IMPROVED) -> tuple[bool, float, float]:
    """:func:`judge` of :func:`run`."""
    return judge(run(controller, mode, amplitude, speed, held, configuration), amplitude)


def tracking_range(controller: str, mode: Mode, speed: float = 1.0, low: float = 0.05, high: float = 3.0,
                   tol: float = 0.01, held: str = "start",
                   configuration: Configuration = Configuration.IMPROVED) -> tuple[float, float]:
    """(largest amplitude that tracks, smallest that fails) [rad], bisected to ``tol``; (0, low)
    if even ``low`` fails, (high, inf) if ``high`` tracks."""
    def ok(a: float) -> bool:
        return tracks(controller, mode, a, speed, held, configuration)[0]

    if not ok(low):
        return 0.0, low
    if ok(high):
        return high, math.inf
    while high - low > tol:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if ok(mid) else (low, mid)
    return low, high


#: The approach to a fall ends this long before it [s]: from then on the run diverges (its
#: velocities oscillate with growing amplitude) and the measure follows the divergence.
APPROACH_END = 0.5


@dataclass(frozen=True)
class Failure:
    """Where a failing run leaves the upright band (:func:`failure`)."""

    fall_time: float           # first t > AFTER with |q1 + q2 - pi/2| >= UPRIGHT [s] (nan: never;
    #                            the run ended first, and "at fall" below means at its end)
    end_time: float            # the run's last row [s]
    chi_at_fall: float         # the reference there [rad]
    phase_at_fall: float       # omega t modulo 2 pi there [rad] (pi/2, 3 pi/2: the sine's peaks)
    measure_at_fall: float     # controllability of (A(x), B(x)) there [-]
    least_approach: float      # its smallest value for AFTER < t < fall_time - APPROACH_END [-]
    least_approach_time: float  # where [s]


def measures(rows: np.ndarray, configuration: Configuration,
             model: PendubotParameters | None = None) -> np.ndarray:
    """controllability(A(x), B(x)) [-] of the configuration's factorization (controller model
    ``model``, default appendix F) at every row of :func:`run`, the velocities from central
    differences of the recorded angles."""
    model = model or PendubotParameters.appendix_f()
    t, q1, q2 = rows[:, 0], rows[:, 2], rows[:, 3]
    dq1, dq2 = np.gradient(q1, t), np.gradient(q2, t)
    factorize = PENDUBOT_SDC[configuration]
    return np.array([controllability(*factorize(model, np.array(pendubot_to_sdc_state(
        (q1[i], q2[i], dq1[i], dq2[i]))))) for i in range(len(t))])


def failure(rows: np.ndarray, configuration: Configuration,
            model: PendubotParameters | None = None) -> Failure:
    """Where the run ``rows`` of :func:`run` leaves the upright band, and the controllability
    measure (:func:`measures`) there and on the approach to it."""
    t, chi, q1, q2 = rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
    out = np.nonzero((t > AFTER) & (np.abs(q1 + q2 - math.pi / 2) >= UPRIGHT))[0]
    k = int(out[0]) if out.size else len(t) - 1
    measure = measures(rows[:k + 1], configuration, model)
    approach = np.nonzero((t[:k + 1] > AFTER) & (t[:k + 1] < t[k] - APPROACH_END))[0]
    least = int(approach[np.argmin(measure[approach])]) if approach.size else k
    return Failure(float(t[k]) if out.size else math.nan, float(t[-1]), float(chi[k]),
                   float((OMEGA * t[k]) % (2 * math.pi)), float(measure[k]), float(measure[least]),
                   float(t[least]))


def report_failure(controller: str, mode: Mode, amplitude: float, speed: float, held: str,
                   configuration: Configuration) -> str:
    """One line on :func:`failure` of the run at ``amplitude``."""
    f = failure(run(controller, mode, amplitude, speed, held, configuration), configuration)
    if math.isfinite(f.fall_time):
        where = f"link 2 leaves the band at t = {f.fall_time:.2f} s (run ends {f.end_time:.2f} s)"
    elif f.end_time >= PERIOD - 1.5 * STEP:
        where = "the run completes with link 2 inside the band"
    else:
        where = (f"the run ends at t = {f.end_time:.2f} s (the law failed or the state overflowed) with "
                 "link 2 inside the band")
    return (f"    at A = {amplitude!r} rad: {where}, chi = {f.chi_at_fall:.3f} rad, phase "
            f"{math.degrees(f.phase_at_fall):.0f} deg; measure there {f.measure_at_fall:.3g}, least on the "
            f"approach (t < {'fall' if math.isfinite(f.fall_time) else 'end'} - {APPROACH_END:g} s) "
            f"{f.least_approach:.3g} at t = {f.least_approach_time:.2f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configuration", choices=[c.label for c in Configuration],
                        default=Configuration.IMPROVED.label,
                        help="whose controller design (default improved, the project's)")
    parser.add_argument("--controllers", nargs="*", default=list(CONTROLLERS), choices=list(CONTROLLERS))
    parser.add_argument("--modes", nargs="*", default=[m.label for m in Mode], choices=[m.label for m in Mode])
    parser.add_argument("--online-speed", type=float, default=1.0,
                        help="online mode's flow speed gamma (1: the thesis's form)")
    parser.add_argument("--held", choices=("start", "end"), default="start",
                        help="what the law's advance over a step holds: the state at its start "
                             "(the sampled-data loop) or at its end (as a Gauss-Seidel "
                             "co-simulation hands it to the controller FMU)")
    parser.add_argument("--low", type=float, default=0.05,
                        help="the bisection's lower end [rad] (checked to track)")
    parser.add_argument("--high", type=float, default=3.0,
                        help="the bisection's upper end [rad] (checked to fail)")
    parser.add_argument("--failures", action="store_true",
                        help="also analyse the first failing amplitude of each range")
    parser.add_argument("--failure-at", type=float, metavar="A",
                        help="no bisection: analyse the run at amplitude A [rad] of each law")
    args = parser.parse_args()
    configuration = Configuration.parse(args.configuration)
    for controller in args.controllers:
        for mode in (m for m in CONTROLLERS[controller].modes if m.label in args.modes):
            if args.failure_at is not None:
                ok = tracks(controller, mode, args.failure_at, args.online_speed, args.held, configuration)[0]
                print(f"{configuration.label:<8} {controller:<9} {mode.label:<10} "
                      f"{'tracks' if ok else 'fails'} at A = {args.failure_at} rad", flush=True)
                print(report_failure(controller, mode, args.failure_at, args.online_speed, args.held,
                                     configuration), flush=True)
                continue
            start = time.perf_counter()
            a, failing = tracking_range(controller, mode, args.online_speed, args.low, args.high,
                                        held=args.held, configuration=configuration)
            ok, upright, rms = tracks(controller, mode, a, args.online_speed, args.held, configuration)
            print(f"{configuration.label:<8} {controller:<9} {mode.label:<10} range A = {a:.2f} rad "
                  f"({math.degrees(a):.0f} deg): at that A upright deviation {upright:.4f} rad, rms "
                  f"error {rms:.4f} rad ({time.perf_counter() - start:.0f} s)", flush=True)
            if args.failures and math.isfinite(failing):
                print(report_failure(controller, mode, failing, args.online_speed, args.held, configuration),
                      flush=True)


if __name__ == "__main__":
    main()
