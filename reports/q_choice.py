"""Eq. 4.3 vs the appendix F code: which Q the Pendubot SDRE uses (reports/errata.md item 10).

Fig. 4.2 case, online mode, 20 s at 1 ms, appendix F model for plant and controller; prints
the rms of q2 - chi after 5 s and the largest deviation of link 2 from upright.
Run: python reports/q_choice.py
"""
import numpy as np, math
from fmus.models import pendubot as pb, sdc
from fmus.models.sdre import Design, Tracker
from fmus.models.integration import advance
p = pb.PendubotParameters.appendix_f()
for q in [(2000,1,10,1),(2000,1,1,10)]:
    tr = Tracker(lambda x: sdc.pendubot(p, x), Design(q, 1.0, np.eye(4)), "online")
    qs = (1.5607, 0.01, 0.01, 0.01); h = 1e-3; errs=[]; up=[]
    for k in range(int(20/h)):
        t = k*h; chi, dchi = 1.2*math.sin(0.2*t), 0.24*math.cos(0.2*t)
        ref = np.array([-chi, chi, -dchi, dchi]); x = np.array(sdc.pendubot_to_sdc_state(qs))
        ev = tr.evaluate(x, ref); tr.advance(x, ref, h, ev); u = ev["u"]
        qs = advance(lambda s: pb.derivative(p, s, u, 0.0), qs, h, 1e-3)
        if t > 5: errs.append(qs[1]-chi); up.append(qs[0]+qs[1]-math.pi/2)
    print(q, "online rms e %.4f max|up| %.5f" % (np.sqrt(np.mean(np.square(errs))), np.max(np.abs(up))))
