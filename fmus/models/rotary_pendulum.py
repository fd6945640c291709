"""Rotary inverted pendulum (Furuta), Quanser ROTPEN on the SRV02 (thesis section 2.4.4).

Equations of motion, thesis eq. (2.44)-(2.45), written as D(q) q'' + C + G + F = [tau, 0]^T
with q = (theta, alpha)::

    D11 = De1 + De2 sin^2 alpha      D12 = D21 = -De3 cos alpha      D22 = De4
    C1  = 2 De2 sin alpha cos alpha theta' alpha' + De3 sin alpha alpha'^2
    C2  = -De2 sin alpha cos alpha theta'^2
    G1  = 0                          G2  = -De5 g sin alpha
    F1  = Br theta'                  F2  = Bp alpha'

    De1 = mp Lr^2 + Jr   De2 = mp Lp^2 / 4   De3 = mp Lp Lr / 2   De4 = mp Lp^2 / 4 + Jp
    De5 = mp Lp / 2

theta [rad] is the arm angle, alpha [rad] the pendulum angle, alpha = 0 upright. The pendulum is
a uniform link of length Lp with its centre of mass at Lp/2.

Inertia convention. ``Jr`` is the moment of inertia of the arm about the motor (pivot) axis:
it enters D11 as it stands. ``Jp`` is the pendulum's moment of inertia about its own centre
of mass for rotation about the arm axis, so D22 = Jp + mp (Lp/2)^2 is its inertia about the
hinge. Like the thesis and the Quanser workbook this model neglects the pendulum's centroidal
inertia about the vertical axis, which a slender-rod Lagrangian adds to D11 as Jp sin^2 alpha
(reports/errata.md quantifies it). The thesis value Jr = 9.9829e-4 kg m^2 equals mr Lr^2 / 12
for the Quanser arm (mr = 0.257 kg), i.e. a centroidal value; it is used as the pivot inertia
here because the thesis's controllers were designed with it in this place.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

from . import lagrangian_2dof as two_dof
from .params import Param, ParameterSet, StateVariable, initial_state, sets, table
from .validation import (GRAVITY, INERTIA, INITIAL_ANGLE, INITIAL_RATE, LENGTH, MASS,
                         VISCOUS_FRICTION, ParameterError, Rule, check_all)

#: Table 4.3 of the thesis, mechanical part (SI units); g as in the appendix code.
TABLE_4_3: dict[str, float] = dict(
    mp=0.1270, Lr=0.2159, Lp=0.3365, Jr=9.9829e-4, Jp=0.0012, Br=0.0024, Bp=0.0024, g=9.81,
)

#: The constants the appendix F.3 code computes with: its grouped th1..th5 (= Delta1..Delta5
#: of section 2.4.4) [kg m^2 (th1..th4), kg m (th5)], its friction mu1 (arm, the B_r of eq.
#: 2.49's B_eq) and mu2 (pendulum, B_p) [N m s/rad], and g = 9.81 m/s^2 (its first g = 9.8 is
#: overwritten before use). The code also names Mp, Lr, Lp, Jr, Jp, Dr, Dp of Table 4.3 but
#: does not use them; its th1..th5 are 0.1 to 0.3 % above Delta1..Delta5 of those values.
APPENDIX_F3_CODE: dict[str, float] = dict(
    th1=0.00692521, th2=0.00360582, th3=0.00462229, th4=0.00480772, th5=0.0213995,
    mu1=0.5, mu2=0.0005, g=9.81,
)


def physical_from_grouped(d1: float, d2: float, d3: float, d4: float, d5: float) -> dict[str, float]:
    """mp [kg], Lr, Lp [m], Jr, Jp [kg m^2] whose Delta1..Delta5 (section 2.4.4) are d1..d5:
    the inverse of Delta2 = mp Lp^2 / 4, Delta5 = mp Lp / 2, Delta3 = Delta5 Lr,
    Delta4 = Delta2 + Jp, Delta1 = mp Lr^2 + Jr (one solution for positive values)."""
    mp, lr = d5 * d5 / d2, d3 / d5
    return dict(mp=mp, Lr=lr, Lp=2.0 * d2 / d5, Jr=d1 - mp * lr * lr, Jp=d4 - d2)


#: The appendix F.3 code's model as a set of this model's parameters: the physical values its
#: th1..th5 imply (mp = 0.1270 kg, Lr = 0.2160 m, Lp = 0.3370 m, Jr = 1.000e-3 kg m^2,
#: Jp = 1.202e-3 kg m^2, to round-off), Br = mu1, Bp = mu2 and g.
APPENDIX_F3: dict[str, float] = dict(
    **physical_from_grouped(*(APPENDIX_F3_CODE[f"th{i}"] for i in range(1, 6))),
    Br=APPENDIX_F3_CODE["mu1"], Bp=APPENDIX_F3_CODE["mu2"], g=APPENDIX_F3_CODE["g"],
)

#: The named sets, selected as a whole; the first is the default.
PARAMETER_SETS: dict[str, ParameterSet] = sets(
    ParameterSet("Table 4.3", "mechanical parameters of thesis Table 4.3 (g = 9.81 m/s2)",
                 TABLE_4_3),
    ParameterSet("appendix F.3", "the constants of the thesis's appendix F.3 code: the mp, Lr, "
                 "Lp, Jr, Jp its grouped th1..th5 imply, friction Br = 0.5 and Bp = 0.0005 "
                 "N.m.s/rad (its mu1, mu2), g = 9.81 m/s2", APPENDIX_F3),
)

PARAMETERS: dict[str, Param] = table(
    Param("mp", TABLE_4_3["mp"], "kg", MASS, "pendulum mass"),
    Param("Lr", TABLE_4_3["Lr"], "m", LENGTH, "arm length (pivot to pendulum hinge)"),
    Param("Lp", TABLE_4_3["Lp"], "m", LENGTH, "pendulum length (centre of mass at Lp/2)"),
    Param("Jr", TABLE_4_3["Jr"], "kg.m2", INERTIA, "arm inertia about the pivot (motor) axis"),
    Param("Jp", TABLE_4_3["Jp"], "kg.m2", INERTIA, "pendulum inertia about its centre of mass"),
    Param("Br", TABLE_4_3["Br"], "N.m.s/rad", VISCOUS_FRICTION,
          "viscous friction at the arm pivot"),
    Param("Bp", TABLE_4_3["Bp"], "N.m.s/rad", VISCOUS_FRICTION,
          "viscous friction at the pendulum hinge"),
    Param("g", TABLE_4_3["g"], "m/s2", GRAVITY, "gravitational acceleration"),
)

#: The rules of :data:`PARAMETERS` (a view).
RULES: dict[str, Rule] = {name: p.rule for name, p in PARAMETERS.items()}

UPRIGHT: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
HANGING: tuple[float, float, float, float] = (0.0, math.pi, 0.0, 0.0)
X0_4_2_1: tuple[float, float, float, float] = (-0.01, 0.01, -0.01, 0.01)  # x(0) of section 4.2.1

#: The state x = (theta, alpha, theta', alpha').
STATE: tuple[StateVariable, ...] = (
    StateVariable("theta", "rad", "arm angle", INITIAL_ANGLE),
    StateVariable("alpha", "rad", "pendulum angle from upright", INITIAL_ANGLE),
    StateVariable("dtheta", "rad/s", "arm angular velocity", INITIAL_RATE),
    StateVariable("dalpha", "rad/s", "pendulum angular velocity", INITIAL_RATE),
)
#: The initial state parameters theta_0..dalpha_0, defaults x(0) of section 4.2.1.
INITIAL_STATE: dict[str, Param] = initial_state(STATE, X0_4_2_1)


@dataclass(frozen=True)
class RotaryPendulumParameters:
    """Pendulum mass mp [kg], arm and pendulum lengths Lr, Lp [m], inertias Jr (arm about the
    pivot), Jp (pendulum about its centre of mass) [kg m^2], viscous friction Br, Bp
    [N m s/rad], gravity g [m/s^2].

    Construction validates the values and that D(q) is positive definite for every alpha
    (its determinant is smallest at alpha = 0, where it is De1 De4 - De3^2).
    """

    mp: float
    Lr: float
    Lp: float
    Jr: float
    Jp: float
    Br: float
    Bp: float
    g: float
    deltas: tuple[float, float, float, float, float] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        check_all(RULES, self.__dict__)
        d1 = self.mp * self.Lr ** 2 + self.Jr
        d2 = 0.25 * self.mp * self.Lp ** 2
        d3 = 0.5 * self.mp * self.Lp * self.Lr
        d4 = d2 + self.Jp
        d5 = 0.5 * self.mp * self.Lp
        if d1 * d4 - d3 * d3 <= 1e-12 * d1 * d4:
            raise ParameterError(
                "Jr", self.Jr, "Jr > 0 or Jp > 0 (with Jr = Jp = 0 the inertia matrix D(q) "
                "is singular at alpha = 0, not positive definite)")
        object.__setattr__(self, "deltas", (d1, d2, d3, d4, d5))

    @classmethod
    def table_4_3(cls) -> "RotaryPendulumParameters":
        """The mechanical parameters of thesis Table 4.3."""
        return cls(**TABLE_4_3)


def mass_matrix(p: RotaryPendulumParameters, alpha: float) -> tuple[float, float, float]:
    """Entries (D11, D12, D22) of the inertia matrix [kg m^2]."""
    d1, d2, d3, d4, _ = p.deltas
    s = math.sin(alpha)
    return d1 + d2 * s * s, -d3 * math.cos(alpha), d4


def bias_torques(p: RotaryPendulumParameters, x: Sequence[float]) -> tuple[float, float]:
    """C + G + F at state x = (theta, alpha, theta', alpha') [N m]."""
    _, d2, d3, _, d5 = p.deltas
    _, alpha, dth, dal = x
    s, c = math.sin(alpha), math.cos(alpha)
    h1 = 2.0 * d2 * s * c * dth * dal + d3 * s * dal * dal + p.Br * dth
    h2 = -d2 * s * c * dth * dth - d5 * p.g * s + p.Bp * dal
    return h1, h2


def derivative(p: RotaryPendulumParameters, x: Sequence[float], tau1: float,
               tau2: float = 0.0) -> tuple[float, float, float, float]:
    """State derivative for torques tau1 at the arm and tau2 at the pendulum hinge [N m]."""
    d11, d12, d22 = mass_matrix(p, x[1])
    h1, h2 = bias_torques(p, x)
    return (x[2], x[3], *two_dof.accelerations(d11, d12, d22, tau1 - h1, tau2 - h2))


def kinetic_energy(p: RotaryPendulumParameters, x: Sequence[float]) -> float:
    """0.5 q'^T D(q) q' [J]."""
    return two_dof.kinetic_energy(*mass_matrix(p, x[1]), x[2], x[3])


def potential_energy(p: RotaryPendulumParameters, x: Sequence[float]) -> float:
    """mp g (Lp/2) cos alpha [J], zero with the pendulum horizontal."""
    return p.deltas[4] * p.g * math.cos(x[1])


def energy(p: RotaryPendulumParameters, x: Sequence[float]) -> float:
    """Total mechanical energy [J]."""
    return kinetic_energy(p, x) + potential_energy(p, x)
