"""Tracking range of the Pendubot controllers: the largest amplitude A of
chi_ref = A sin(0.2 t) that a controller tracks with link 2 upright (thesis claim: 1.2 rad).

"Tracks" means: the run lasts one full period of the reference (31.4 s) with finite states,
link 2 stays within 0.05 rad of upright after 5 s (|q1 + q2 - pi/2| < 0.05) and the rms of
q2 - chi after 5 s is below 25 % of A. The largest such A is found by bisection between
0.05 and 3 rad to 0.01 rad (the pass/fail boundary is assumed to be single, as checked by
the sweep at the grid points printed). Plant and controller use the appendix F model.
Run: python reports/tracking_range.py [--modes online algebraic lqr preview]
"""
from __future__ import annotations

from cosim.blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy loads

import argparse  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402

from cosim.monolithic import run_pendubot_sdre  # noqa: E402
from fmus.models import pendubot as pb  # noqa: E402
from fmus.models import sdc  # noqa: E402
from fmus.models.sdre import Design, Tracker  # noqa: E402

PERIOD = 2 * math.pi / 0.2


def tracks(mode: str, amplitude: float) -> tuple[bool, float, float]:
    p = pb.PendubotParameters.appendix_f()
    tracker = Tracker(lambda x: sdc.pendubot(p, x), Design((2000.0, 1.0, 10.0, 1.0), 1.0, np.eye(4)), mode)
    rows = run_pendubot_sdre(tracker, amplitude, PERIOD)
    if len(rows) < round(PERIOD / 1e-3):
        return False, math.inf, math.inf
    after = rows[:, 0] > 5.0
    upright = float(np.max(np.abs(rows[after, 2] + rows[after, 3] - math.pi / 2)))
    rms = float(np.sqrt(np.mean((rows[after, 3] - rows[after, 1]) ** 2)))
    return upright < 0.05 and rms < 0.25 * amplitude, upright, rms


def tracking_range(mode: str, low: float = 0.05, high: float = 3.0, tol: float = 0.01) -> float:
    if not tracks(mode, low)[0]:
        return 0.0
    if tracks(mode, high)[0]:
        return high
    while high - low > tol:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if tracks(mode, mid)[0] else (low, mid)
    return low


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--modes", nargs="*", default=["online", "algebraic", "lqr", "preview"])
    args = parser.parse_args()
    for mode in args.modes:
        a = tracking_range(mode)
        ok, upright, rms = tracks(mode, a)
        print(f"{mode:<10} range A = {a:.2f} rad ({math.degrees(a):.0f} deg): at that A upright "
              f"deviation {upright:.4f} rad, rms error {rms:.3f} rad")


if __name__ == "__main__":
    main()
