"""Eq. 4.3 vs the appendix F code: which Q the Pendubot SDRE uses (reports/errata.md item 10).

Fig. 4.2 case, online mode, 20 s at 1 ms, appendix F model for plant and controller; prints
the rms of q2 - chi after 5 s and the largest deviation of link 2 from upright.
Run: python reports/q_choice.py
"""
from __future__ import annotations

import math

import numpy as np

from cosim.monolithic import run_pendubot_sdre
from fmus.models import pendubot as pb
from fmus.models import sdc
from fmus.models.sdre import Design, Tracker

p = pb.PendubotParameters.appendix_f()
for q in [(2000.0, 1.0, 10.0, 1.0), (2000.0, 1.0, 1.0, 10.0)]:
    rows = run_pendubot_sdre(Tracker(lambda x: sdc.pendubot(p, x), Design(q, 1.0, np.eye(4)), "online"), 1.2, 20.0)
    after = rows[:, 0] > 5.0
    rms = np.sqrt(np.mean((rows[after, 3] - rows[after, 1]) ** 2))
    upright = np.max(np.abs(rows[after, 2] + rows[after, 3] - math.pi / 2))
    print(q, f"online rms e {rms:.4f} max|up| {upright:.5f}")
