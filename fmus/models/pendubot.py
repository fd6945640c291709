"""Pendubot: two-link planar arm actuated at the shoulder only (thesis section 2.4.3).

Equations of motion, thesis eq. (2.40)-(2.41) with the grouping of [Eom15]::

    D(q) q'' + C(q, q') + G(q) + F(q') = [tau + tau_d1, tau_d2]^T

    D11 = th1 + th2 + 2 th3 cos q2     D12 = D21 = th2 + th3 cos q2     D22 = th2
    C1  = -th3 sin q2 (2 q1' q2' + q2'^2)                  C2 = th3 sin q2 q1'^2
    G1  = g th4 cos q1 + g th5 cos(q1 + q2)                G2 = g th5 cos(q1 + q2)
    F1  = mu1 q1'                                          F2 = mu2 q2'

    th1 = m1 lc1^2 + m2 l1^2 + I1    th2 = m2 lc2^2 + I2    th3 = m2 l1 lc2
    th4 = m1 lc1 + m2 l1             th5 = m2 lc2

Convention: q1 [rad] is the angle of link 1 from the horizontal, q2 [rad] the elbow angle of
link 2 relative to link 1 (both counter-clockwise); upright is q1 = pi/2, q2 = 0, hanging is
q1 = -pi/2, q2 = 0. I1, I2 are the link inertias about their centres of mass [kg m^2], mu1, mu2
viscous joint friction [N m s/rad]. The thesis prints a spurious ``th6 cos(q1)`` in G1 (see
reports/errata.md); it is not part of this model.

The plant can be given by physical parameters (Table 4.1, g = 9.81) or directly by th1..th5
(appendix F code, g = 9.8): the two named sets of :data:`PARAMETER_SETS`. They disagree on
th2 by about 40 %, see :data:`APPENDIX_F_THETA`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from . import lagrangian_2dof as two_dof
from .params import Param, ParameterSet, StateVariable, initial_state, sets, table
from .validation import (GRAVITY, GROUPED_INERTIA, GROUPED_MOMENT, GROUPED_PRODUCT, INERTIA,
                         INITIAL_ANGLE, INITIAL_RATE, LENGTH, MASS, VISCOUS_FRICTION,
                         ParameterError, Rule, check_all)

#: Table 4.1 of the thesis (SI units).
TABLE_4_1: dict[str, float] = dict(
    m1=0.829, m2=0.34, l1=0.203, l2=0.384, lc1=0.155, lc2=0.164,
    I1=0.0055, I2=0.0041, mu1=0.00545, mu2=0.00047, g=9.81,
)

#: th1..th5, friction and gravity as used in the appendix F.1 Simulink code.
APPENDIX_F_THETA: dict[str, float] = dict(
    theta1=0.0399466, theta2=0.00952431, theta3=0.0113025, theta4=0.197753,
    theta5=0.0556227, mu1=0.00545, mu2=0.00047, g=9.8,
)

#: The named sets, selected as a whole; the first is the default. Each set's names say which
#: form of the model it gives (:func:`from_set`).
PARAMETER_SETS: dict[str, ParameterSet] = sets(
    ParameterSet("Table 4.1", "physical parameters m1..I2, mu1, mu2 and g = 9.81 m/s2 of "
                 "thesis Table 4.1", TABLE_4_1),
    ParameterSet("appendix F", "grouped parameters theta1..theta5, mu1, mu2 and g = 9.8 m/s2 "
                 "of the thesis's appendix F Simulink code", APPENDIX_F_THETA),
)

#: Every physical and grouped parameter, default from the set that defines it.
PARAMETERS: dict[str, Param] = table(
    Param("m1", TABLE_4_1["m1"], "kg", MASS, "mass of link 1"),
    Param("m2", TABLE_4_1["m2"], "kg", MASS, "mass of link 2"),
    Param("l1", TABLE_4_1["l1"], "m", LENGTH, "length of link 1"),
    Param("l2", TABLE_4_1["l2"], "m", LENGTH, "length of link 2"),
    Param("lc1", TABLE_4_1["lc1"], "m", LENGTH,
          "distance from the shoulder to the centre of mass of link 1"),
    Param("lc2", TABLE_4_1["lc2"], "m", LENGTH,
          "distance from the elbow to the centre of mass of link 2"),
    Param("I1", TABLE_4_1["I1"], "kg.m2", INERTIA, "inertia of link 1 about its centre of mass"),
    Param("I2", TABLE_4_1["I2"], "kg.m2", INERTIA, "inertia of link 2 about its centre of mass"),
    Param("mu1", TABLE_4_1["mu1"], "N.m.s/rad", VISCOUS_FRICTION,
          "viscous friction of the shoulder joint"),
    Param("mu2", TABLE_4_1["mu2"], "N.m.s/rad", VISCOUS_FRICTION,
          "viscous friction of the elbow joint"),
    Param("g", TABLE_4_1["g"], "m/s2", GRAVITY, "gravitational acceleration"),
    Param("theta1", APPENDIX_F_THETA["theta1"], "kg.m2", GROUPED_INERTIA,
          "grouped parameter m1 lc1^2 + m2 l1^2 + I1 (used by the appendix F set)"),
    Param("theta2", APPENDIX_F_THETA["theta2"], "kg.m2", GROUPED_INERTIA,
          "grouped parameter m2 lc2^2 + I2 (used by the appendix F set)"),
    Param("theta3", APPENDIX_F_THETA["theta3"], "kg.m2", GROUPED_PRODUCT,
          "grouped parameter m2 l1 lc2 (used by the appendix F set)"),
    Param("theta4", APPENDIX_F_THETA["theta4"], "kg.m", GROUPED_MOMENT,
          "grouped parameter m1 lc1 + m2 l1 (used by the appendix F set)"),
    Param("theta5", APPENDIX_F_THETA["theta5"], "kg.m", GROUPED_MOMENT,
          "grouped parameter m2 lc2 (used by the appendix F set)"),
)

#: The rules of the two forms of the model (views of :data:`PARAMETERS`).
PHYSICAL_RULES: dict[str, Rule] = {name: PARAMETERS[name].rule for name in TABLE_4_1}
THETA_RULES: dict[str, Rule] = {name: PARAMETERS[name].rule for name in APPENDIX_F_THETA}

UPRIGHT: tuple[float, float, float, float] = (math.pi / 2, 0.0, 0.0, 0.0)
X0_4_1_3: tuple[float, float, float, float] = (1.5607, 0.01, 0.01, 0.01)  # x(0) of section 4.1.3 (errata 9)
HANGING: tuple[float, float, float, float] = (-math.pi / 2, 0.0, 0.0, 0.0)

#: The state x = (q1, q2, q1', q2').
STATE: tuple[StateVariable, ...] = (
    StateVariable("q1", "rad", "link 1 angle from the horizontal", INITIAL_ANGLE),
    StateVariable("q2", "rad", "elbow angle, link 2 relative to link 1", INITIAL_ANGLE),
    StateVariable("dq1", "rad/s", "link 1 angular velocity", INITIAL_RATE),
    StateVariable("dq2", "rad/s", "elbow angular velocity", INITIAL_RATE),
)
#: The initial state parameters q1_0..dq2_0, defaults x(0) of section 4.1.3.
INITIAL_STATE: dict[str, Param] = initial_state(STATE, X0_4_1_3)


def grouped_parameters(m1: float, m2: float, l1: float, lc1: float, lc2: float, I1: float,
                       I2: float) -> dict[str, float]:
    """th1..th5 of eq. (2.41) from masses [kg], lengths [m] and centroidal inertias [kg m^2]:
    th1 = m1 lc1^2 + m2 l1^2 + I1, th2 = m2 lc2^2 + I2, th3 = m2 l1 lc2 [kg m^2],
    th4 = m1 lc1 + m2 l1, th5 = m2 lc2 [kg m]."""
    return dict(theta1=m1 * lc1 ** 2 + m2 * l1 ** 2 + I1, theta2=m2 * lc2 ** 2 + I2,
                theta3=m2 * l1 * lc2, theta4=m1 * lc1 + m2 * l1, theta5=m2 * lc2)


def inertia_positive_definite(theta1: float, theta2: float, theta3: float) -> bool:
    """True when D(q) of eq. (2.41) is positive definite at every q2 (th1, th2 > 0 given):
    th1 th2 > th3^2."""
    return theta1 * theta2 > theta3 ** 2


def positive_definite_expected(product: float) -> str:
    """What a valid theta3 is, given ``product`` = th1 th2 [kg^2 m^4]."""
    return (f"theta3^2 < theta1*theta2 = {product!r} "
            "(otherwise the inertia matrix D(q) is not positive definite)")


def within_link_expected(link: int, length: float) -> str:
    """What a valid lc<link> is, given the link's length [m]."""
    return f"a centre of mass within link {link} (lc{link} <= l{link} = {length!r})"


@dataclass(frozen=True)
class PendubotParameters:
    """Grouped parameters th1..th5 [kg m^2, kg m^2, kg m^2, kg m, kg m], friction, gravity.

    Construction validates: th1, th2 > 0 and th1 th2 > th3^2, which is exactly the condition
    for D(q) to be positive definite at every q2.
    """

    theta1: float
    theta2: float
    theta3: float
    theta4: float
    theta5: float
    mu1: float
    mu2: float
    g: float

    def __post_init__(self) -> None:
        check_all(THETA_RULES, self.__dict__)
        if not inertia_positive_definite(self.theta1, self.theta2, self.theta3):
            raise ParameterError("theta3", self.theta3,
                                 positive_definite_expected(self.theta1 * self.theta2))

    @classmethod
    def from_physical(cls, m1: float, m2: float, l1: float, l2: float, lc1: float,
                      lc2: float, I1: float, I2: float, mu1: float, mu2: float,
                      g: float) -> "PendubotParameters":
        """Group masses [kg], lengths [m] and centroidal inertias [kg m^2] into th1..th5."""
        values = dict(m1=m1, m2=m2, l1=l1, l2=l2, lc1=lc1, lc2=lc2, I1=I1, I2=I2,
                      mu1=mu1, mu2=mu2, g=g)
        check_all(PHYSICAL_RULES, values)
        if lc1 > l1:
            raise ParameterError("lc1", lc1, within_link_expected(1, l1))
        if lc2 > l2:
            raise ParameterError("lc2", lc2, within_link_expected(2, l2))
        return cls(**grouped_parameters(m1, m2, l1, lc1, lc2, I1, I2), mu1=mu1, mu2=mu2, g=g)

    @classmethod
    def table_4_1(cls) -> "PendubotParameters":
        """The physical parameters of thesis Table 4.1."""
        return cls.from_physical(**TABLE_4_1)

    @classmethod
    def appendix_f(cls) -> "PendubotParameters":
        """The th1..th5, friction and g = 9.8 of the thesis's appendix F code."""
        return cls(**APPENDIX_F_THETA)


def from_set(name: str, values: dict[str, float]) -> PendubotParameters:
    """The model in the form of parameter set ``name``, with the values of that set's
    parameters taken from ``values`` (physical for "Table 4.1", grouped for "appendix F").

    Raises
    ------
    ParameterError
        If a value breaks its rule or the cross-checks of the form.
    KeyError
        If ``name`` is not in :data:`PARAMETER_SETS` or ``values`` lacks one of its names.
    """
    build = _FORMS[name]
    return build(**{n: values[n] for n in PARAMETER_SETS[name].values})


_FORMS = {"Table 4.1": PendubotParameters.from_physical, "appendix F": PendubotParameters}


def mass_matrix(p: PendubotParameters, q2: float) -> tuple[float, float, float]:
    """Entries (D11, D12, D22) of the inertia matrix D(q), eq. (2.41) [kg m^2]."""
    c2 = math.cos(q2)
    return p.theta1 + p.theta2 + 2.0 * p.theta3 * c2, p.theta2 + p.theta3 * c2, p.theta2


def bias_torques(p: PendubotParameters, x: Sequence[float]) -> tuple[float, float]:
    """C(q, q') + G(q) + F(q') of eq. (2.41) at state x = (q1, q2, q1', q2') [N m]."""
    q1, q2, dq1, dq2 = x
    s2 = math.sin(q2)
    g12 = p.g * p.theta5 * math.cos(q1 + q2)
    h1 = (-p.theta3 * s2 * (2.0 * dq1 * dq2 + dq2 * dq2)
          + p.g * p.theta4 * math.cos(q1) + g12 + p.mu1 * dq1)
    h2 = p.theta3 * s2 * dq1 * dq1 + g12 + p.mu2 * dq2
    return h1, h2


def derivative(p: PendubotParameters, x: Sequence[float], tau1: float,
               tau2: float) -> tuple[float, float, float, float]:
    """State derivative (q1', q2', q1'', q2'') for generalised torques (tau1, tau2) [N m].

    tau1 = tau + tau_d1 acts at the shoulder, tau2 = tau_d2 at the elbow.
    """
    d11, d12, d22 = mass_matrix(p, x[1])
    h1, h2 = bias_torques(p, x)
    return (x[2], x[3], *two_dof.accelerations(d11, d12, d22, tau1 - h1, tau2 - h2))


def kinetic_energy(p: PendubotParameters, x: Sequence[float]) -> float:
    """0.5 q'^T D(q) q' [J]."""
    return two_dof.kinetic_energy(*mass_matrix(p, x[1]), x[2], x[3])


def potential_energy(p: PendubotParameters, x: Sequence[float]) -> float:
    """g (th4 sin q1 + th5 sin(q1 + q2)) [J], zero with both links horizontal."""
    return p.g * (p.theta4 * math.sin(x[0]) + p.theta5 * math.sin(x[0] + x[1]))


def energy(p: PendubotParameters, x: Sequence[float]) -> float:
    """Total mechanical energy [J]."""
    return kinetic_energy(p, x) + potential_energy(p, x)
