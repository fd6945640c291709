"""The controller weights, one definition for the controller FMUs, the reports, the benchmarks
and the tests (state error weights Q = diag(q) on e = r - C x, input weight R).

Two sets, one per :class:`~fmus.models.control.configuration.Configuration`:

* improved (the project's choice, with its own factorization): ``PENDUBOT`` (eq. 4.3),
  ``PENDUBOT_INTEGRAL``, ``PENDUBOT_FIRST_BLOCK``, ``RIP`` (eq. 4.28 with C = I);
* thesis (the appendix F code's): ``PENDUBOT_THESIS`` (F.1.2), ``RIP_THESIS`` (F.3); integral
  action augments ``PENDUBOT_THESIS`` with ``PENDUBOT_QI`` (the thesis prints no weight of Phi).
"""
from __future__ import annotations

import numpy as np

from .control.riccati import Design, augmented_design

PENDUBOT = Design((2000.0, 1.0, 10.0, 1.0), 1.0, np.eye(4))  # eq. 4.3 (errata entry 10)
PENDUBOT_QI = 80.0  # weight of the integral of q2 - r, section 4.1.4
PENDUBOT_INTEGRAL = augmented_design(PENDUBOT, PENDUBOT_QI)  # on (Phi, x), eq. 3.42
#: The sliding mode's first block, on e = r - (x1, x2, x3') and v (reports/sliding_mode_design.md)
PENDUBOT_FIRST_BLOCK = Design((2000.0, 1.0, 10.0), 1.0, np.eye(3))
#: The thesis's sliding mode (eq. 4.26 and appendix F.1.1; reports/sliding_mode_design.md):
#: Q(x) = diag(q1, 1 / (slope |chi - x2| + 1), q3) and R on the first block, q3 as F.1.1
#: (eq. 4.26 prints 10), and the super-twisting gains on the torque as F.1.1 uses them
#: (u = -0.8 |S|^(1/2) sign(S) + u1, u1' = -10 sign(S); the text's M1 = 10, M2 = 0.8 of eq.
#: 3.53 name them the other way round, erratum 31).
SMC_THESIS_Q1 = 1e5
SMC_THESIS_Q2_SLOPE = 0.5  # [1/rad]
SMC_THESIS_Q3 = 1.0
SMC_THESIS_R = 1.0
SMC_THESIS_ROOT_GAIN = 0.8  # [N m / (rad/s)^(1/2)]
SMC_THESIS_INTEGRAL_GAIN = 10.0  # [N m / s]
RIP = Design((500.0, 1000.0, 10.0, 10.0), 30.0, np.eye(4))  # eq. 4.28

#: Appendix F.1.2: q1..q4 = 2000, 1, 1, 10, r1 = 1, C = I (eq. 4.3 prints q3 = 10, q4 = 1).
PENDUBOT_THESIS = Design((2000.0, 1.0, 1.0, 10.0), 1.0, np.eye(4))
#: Appendix F.3: q1..q4 = 500, 1000, 10, 10 (eq. 4.28), r1 = 30 and C = diag(1, 1, 0, 0): the
#: velocities are not weighted (C^T Q C = diag(500, 1000, 0, 0)).
RIP_THESIS = Design((500.0, 1000.0, 10.0, 10.0), 30.0, np.diag([1.0, 1.0, 0.0, 0.0]))
