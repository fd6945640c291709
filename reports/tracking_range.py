"""Tracking range of the Pendubot controllers: the largest amplitude A of
chi_ref = A sin(0.2 t) that a controller tracks with link 2 upright (thesis claim: 1.2 rad).

"Tracks" means: the run lasts one full period of the reference (31.4 s) with finite states,
link 2 stays within 0.05 rad of upright after 5 s (|q1 + q2 - pi/2| < 0.05) and the rms of
q2 - chi after 5 s is below 25 % of A. The largest such A is found by bisection between
0.05 and 3 rad to 0.01 rad (assuming a single pass/fail boundary). Plant and controller use the appendix F model;
controllers: SDRE (Theorem 3, eq. 4.3 weights), SDRE with integral action (Theorem 4,
Qi = 80), optimal sliding mode (section 4.1.5, first-block weights (2000, 1, 10)), each in
the modes it offers.
Run: python reports/tracking_range.py [--controllers sdre integral smc] [--modes online ...]
[--online-speed 3]
"""
from __future__ import annotations

from cosim.blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy loads

import argparse  # noqa: E402
import math  # noqa: E402


from fmus.models.closed_loops import run_pendubot_law, tracking_metrics  # noqa: E402
from fmus.models.control.catalog import LAWS  # noqa: E402
from fmus.models.control.modes import Mode  # noqa: E402

PERIOD = 2 * math.pi / 0.2
CONTROLLERS = {"sdre": LAWS["pendubot_sdre"], "integral": LAWS["pendubot_sdre_integral"],
               "smc": LAWS["pendubot_sliding_mode"]}
#: "Tracks": |q1 + q2 - pi/2| below UPRIGHT [rad] and rms(q2 - chi) below RELATIVE_RMS x A,
#: both over t > AFTER [s] (also the criterion of reports/tracking_range_sweep.py).
UPRIGHT, RELATIVE_RMS, AFTER = 0.05, 0.25, 5.0


def tracks(controller: str, mode: Mode, amplitude: float, speed: float = 1.0,
           held: str = "start") -> tuple[bool, float, float]:
    rows = run_pendubot_law(CONTROLLERS[controller].build(mode, online_speed=speed), amplitude, PERIOD,
                            held=held)
    if len(rows) < round(PERIOD / 1e-3):
        return False, math.inf, math.inf
    rms, upright = tracking_metrics(rows, AFTER)
    return upright < UPRIGHT and rms < RELATIVE_RMS * amplitude, upright, rms


def tracking_range(controller: str, mode: Mode, speed: float = 1.0, low: float = 0.05, high: float = 3.0,
                   tol: float = 0.01, held: str = "start") -> float:
    if not tracks(controller, mode, low, speed, held)[0]:
        return 0.0
    if tracks(controller, mode, high, speed, held)[0]:
        return high
    while high - low > tol:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if tracks(controller, mode, mid, speed, held)[0] else (low, mid)
    return low


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controllers", nargs="*", default=list(CONTROLLERS))
    parser.add_argument("--modes", nargs="*", default=[m.label for m in Mode], choices=[m.label for m in Mode])
    parser.add_argument("--online-speed", type=float, default=1.0,
                        help="online mode's flow speed gamma (1: the thesis's form)")
    parser.add_argument("--held", choices=("start", "end"), default="start",
                        help="what the law's advance over a step holds: the state at its start "
                             "(the sampled-data loop) or at its end (as a Gauss-Seidel "
                             "co-simulation hands it to the controller FMU)")
    args = parser.parse_args()
    for controller in args.controllers:
        for mode in (m for m in CONTROLLERS[controller].modes if m.label in args.modes):
            a = tracking_range(controller, mode, args.online_speed, held=args.held)
            ok, upright, rms = tracks(controller, mode, a, args.online_speed, args.held)
            print(f"{controller:<9} {mode.label:<10} range A = {a:.2f} rad ({math.degrees(a):.0f} deg): at that A "
                  f"upright deviation {upright:.4f} rad, rms error {rms:.4f} rad", flush=True)


if __name__ == "__main__":
    main()
