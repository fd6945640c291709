"""The thesis's controller weights, one definition for the controller FMUs, the reports, the
benchmarks and the tests (state error weights Q = diag(q) with C = I, input weight R)."""
from __future__ import annotations

import numpy as np

from .control.riccati import Design, augmented_design

PENDUBOT = Design((2000.0, 1.0, 10.0, 1.0), 1.0, np.eye(4))  # eq. 4.3 (errata entry 10)
PENDUBOT_QI = 80.0  # weight of the integral of q2 - r, section 4.1.4
PENDUBOT_INTEGRAL = augmented_design(PENDUBOT, PENDUBOT_QI)  # on (Phi, x), eq. 3.42
#: The sliding mode's first block, on e = r - (x1, x2, x3') and v (reports/sliding_mode_design.md)
PENDUBOT_FIRST_BLOCK = Design((2000.0, 1.0, 10.0), 1.0, np.eye(3))
RIP = Design((500.0, 1000.0, 10.0, 10.0), 30.0, np.eye(4))  # eq. 4.28
