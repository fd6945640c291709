"""Reference signals r(t) and their derivatives."""
from __future__ import annotations

import bisect
import math
from typing import NamedTuple, Sequence

from .params import Param, table
from .validation import FINITE, NON_NEGATIVE, POSITIVE


#: Parameters of :func:`sine` (defaults: the thesis's Pendubot reference 1.2 sin(0.2 t)).
SINE_PARAMETERS: dict[str, Param] = table(
    Param("A", 1.2, "rad", FINITE, "amplitude"),
    Param("omega", 0.2, "rad/s", FINITE, "angular frequency"),
    Param("offset", 0.0, "rad", FINITE, "offset"),
)


def sine(t: float, amplitude: float, omega: float, offset: float = 0.0) -> tuple[float, float]:
    """r = offset + A sin(omega t), dr/dt = A omega cos(omega t) (thesis: 1.2 sin(0.2 t))."""
    return offset + amplitude * math.sin(omega * t), amplitude * omega * math.cos(omega * t)


class SchedulePiece(NamedTuple):
    """One piece of a schedule: r = level + amplitude sin(omega t) from ``start`` [s] on."""

    start: float
    level: float
    amplitude: float = 0.0
    omega: float = 0.0


#: Thesis eq. 4.29 (rotary pendulum, section 4.2.1): each piece holds from its start time to
#: the next one's. The thesis starts the sine at 62.6 s, overlapping the 0 rad piece up to
#: 63 s; the sine starts at 63 s here (reports/errata.md, item 11).
SCHEDULE_4_29: tuple[SchedulePiece, ...] = (
    SchedulePiece(-math.inf, 0.0),
    SchedulePiece(21.0, 1.0),
    SchedulePiece(43.0, 0.0),
    SchedulePiece(52.0, -1.0),
    SchedulePiece(62.6, 0.0),
    SchedulePiece(63.0, 0.0, 1.1, 0.2),
    SchedulePiece(111.67, 0.0),
)
_STARTS_4_29 = tuple(p.start for p in SCHEDULE_4_29)


#: Parameters of the eq. 4.29 source: r = scale r429(t - time_shift).
SCHEDULE_4_29_PARAMETERS: dict[str, Param] = table(
    Param("scale", 1.0, None, FINITE, "factor on r and dr"),
    Param("time_shift", 0.0, "s", FINITE, "delay: r(t) = scale r429(t - time_shift)"),
)


def _piece_value(piece: SchedulePiece, t: float) -> tuple[float, float]:
    return (piece.level + piece.amplitude * math.sin(piece.omega * t),
            piece.amplitude * piece.omega * math.cos(piece.omega * t))


def schedule_4_29(t: float) -> tuple[float, float]:
    """(r, dr/dt) of the thesis's rotary-pendulum reference, eq. 4.29 (table SCHEDULE_4_29).

    0 rad before 21 s, 1 rad on [21, 43) s, 0 on [43, 52), -1 on [52, 62.6), 0 on
    [62.6, 63), 1.1 sin(0.2 t) on [63, 111.67), 0 from 111.67 s on (the sine starts at 63 s,
    not at the printed 62.6 s: errata item 11). Each piece includes its start time. At a jump
    (t equal to a breakpoint where r is discontinuous) dr is 0: the derivative of a step is a
    Dirac impulse, which a sampled signal cannot represent.
    """
    index = bisect.bisect_right(_STARTS_4_29, t) - 1
    piece = SCHEDULE_4_29[max(index, 0)]
    r, dr = _piece_value(piece, t)
    # t >= piece.start here, so t <= piece.start means t is the breakpoint (a comparison that
    # a symbolic t can branch on, unlike ==); the jump test needs only the table
    if index > 0 and t <= piece.start and _is_jump(index):
        dr = 0.0
    return r, dr


def _is_jump(index: int) -> bool:
    """True when r429 is discontinuous at the start of piece ``index`` (> 0)."""
    start = SCHEDULE_4_29[index].start
    return _piece_value(SCHEDULE_4_29[index - 1], start)[0] != _piece_value(SCHEDULE_4_29[index], start)[0]


#: The default level changes of the steps-and-ramps source, each (time [s], level [rad]); their
#: count is the number of changes the source has.
STEPS_AND_RAMPS_CHANGES: tuple[tuple[float, float], ...] = ((1.0, 1.0), (3.0, 0.0), (5.0, -1.0),
                                                            (7.0, 0.0))

#: Parameters of the steps-and-ramps source: v0, then t_i, v_i for each change, then ramp.
STEPS_AND_RAMPS_PARAMETERS: dict[str, Param] = table(
    Param("v0", 0.0, "rad", FINITE, "initial level, held until t1"),
    *(p for i, (time, value) in enumerate(STEPS_AND_RAMPS_CHANGES, start=1) for p in (
        Param(f"t{i}", time, "s", FINITE,
              f"start of change {i} (t{i} >= t{i - 1})" if i > 1 else "start of change 1"),
        Param(f"v{i}", value, "rad", FINITE, f"level reached after change {i}"))),
    Param("ramp", 0.5, "s", NON_NEGATIVE, "duration of each change (0: steps)"),
)


def steps_and_ramps(t: float, times: Sequence[float], values: Sequence[float],
                    ramp: float) -> tuple[float, float]:
    """(r, dr/dt) of piecewise-constant levels joined by linear ramps (a test signal for the
    set-point changes of thesis section 4.2.1, eq. 4.29).

    ``values[i]`` is the level from ``times[i]`` on (``times`` non-decreasing); before
    ``times[0]`` the level is ``values[0]``. Each change starts at ``times[i]`` and reaches
    ``values[i]`` linearly after ``ramp`` seconds; ``ramp = 0`` gives steps (dr = 0 at the
    jump: a step's derivative cannot be represented). A change that starts before the
    previous ramp ends starts from the value reached then, so r stays continuous for
    ramp > 0. At a ramp's corners dr is the right derivative.
    """
    if len(times) != len(values) or not times:
        raise ValueError(f"times and values must be non-empty and of equal length, got "
                         f"{len(times)} and {len(values)}")
    if not ramp >= 0.0:
        raise ValueError(f"ramp = {ramp!r} s: expected a number >= 0")
    if any(b < a for a, b in zip(times, times[1:])):
        raise ValueError(f"times must be non-decreasing, got {list(times)}")

    def ramped(start_time: float, start: float, target: float, at: float) -> tuple[float, float]:
        if ramp > 0.0 and at < start_time + ramp:
            slope = (target - start) / ramp
            return start + slope * (at - start_time), slope
        return float(target), 0.0

    start_time, start, target = times[0], float(values[0]), float(values[0])
    for i in range(1, len(times)):
        if t < times[i]:
            break
        start = ramped(start_time, start, target, times[i])[0]
        start_time, target = times[i], float(values[i])
    return ramped(start_time, start, target, t)


#: Parameters of :func:`exosystem` (defaults: 1.2 sin(0.2 t), the Pendubot reference).
EXOSYSTEM_PARAMETERS: dict[str, Param] = table(
    Param("w1_0", -1.2, "rad", FINITE, "exosystem state w1 at t = 0"),
    Param("w2_0", 0.0, "rad", FINITE, "exosystem state w2 (= r) at t = 0"),
    Param("alpha", 0.2, "rad/s", POSITIVE, "angular frequency (> 0)"),
)


def exosystem(t: float, omega1_0: float, omega2_0: float, alpha: float) -> tuple[float, float]:
    """(r, dr/dt) of the linear exosystem of thesis eqs. 4.11-4.12: w1' = alpha w2,
    w2' = -alpha w1, w(0) = (omega1_0, omega2_0), r = w2 (eq. 4.10).

    Closed form: w1 = omega1_0 cos(alpha t) + omega2_0 sin(alpha t),
    w2 = omega2_0 cos(alpha t) - omega1_0 sin(alpha t); dr = w2' = -alpha w1. The amplitude
    is sqrt(omega1_0^2 + omega2_0^2), the frequency alpha [rad/s] (alpha > 0 in the thesis).
    """
    c, s = math.cos(alpha * t), math.sin(alpha * t)
    w1 = omega1_0 * c + omega2_0 * s
    w2 = omega2_0 * c - omega1_0 * s
    return w2, -alpha * w1
