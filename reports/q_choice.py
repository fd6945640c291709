"""Eq. 4.3 vs the appendix F code: which Q the Pendubot SDRE uses (reports/errata.md item 10).

Fig. 4.2 case, online mode, 20 s at 1 ms, appendix F model for plant and controller; prints
the rms of q2 - chi after 5 s and the largest deviation of link 2 from upright.
Run: python reports/q_choice.py
"""
from __future__ import annotations

from fmus.models.closed_loops import run_pendubot_law, tracking_metrics
from fmus.models import designs
from fmus.models.control.catalog import LAWS
from fmus.models.control.modes import Mode
from fmus.models.control.riccati import Design

for q in [designs.PENDUBOT.q, (2000.0, 1.0, 1.0, 10.0)]:  # eq. 4.3, the appendix F code's
    design = Design(q, designs.PENDUBOT.r, designs.PENDUBOT.c)
    law = LAWS["pendubot_sdre"].build(Mode.ONLINE, design=design)
    rms, upright = tracking_metrics(run_pendubot_law(law, 1.2, 20.0))
    print(q, f"online rms e {rms:.4f} max|up| {upright:.5f}")
