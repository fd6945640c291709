"""Numbers behind reports/errata.md: run `python reports/errata_evidence.py`.

Each check evaluates an expression as the thesis prints it against our model, which the
tests verify against an independent sympy Lagrangian derivation (tests/lagrangian.py).
"""
from __future__ import annotations

import math

from fmus.models import pendubot as pb
from fmus.models import rotary_pendulum as rp


def pendubot_alpha() -> None:
    p = pb.PendubotParameters.appendix_f()
    for q2 in (0.0, 0.7, 2.0):
        c = math.cos(q2)
        printed = -1.0 / ((p.theta2 + p.theta3 * c) ** 2 + p.theta2 * (p.theta1 + p.theta2 + 2 * p.theta3 * c))
        d11, d12, d22 = pb.mass_matrix(p, q2)
        det = d11 * d22 - d12 * d12
        # d(q1'')/d(q1') = -mu1 D22/det; the thesis writes a33 = -alpha mu1 theta2
        print(f"q2={q2}: printed a33 = {-printed * p.mu1 * p.theta2:+.5f}, "
              f"model d(q1'')/d(q1') = {-p.mu1 * d22 / det:+.5f}, 1/det = {1 / det:.3f}, "
              f"printed alpha = {printed:.3f}")


def pendubot_theta2() -> None:
    table, code = pb.PendubotParameters.table_4_1(), pb.PendubotParameters.appendix_f()
    for name in ("theta1", "theta2", "theta3", "theta4", "theta5"):
        a, b = getattr(table, name), getattr(code, name)
        print(f"{name}: Table 4.1 -> {a:.7f}, appendix F {b:.7f}, ratio {a / b:.3f}")
    m2, lc2 = pb.TABLE_4_1["m2"], pb.TABLE_4_1["lc2"]
    print(f"I2 implied by appendix theta2: {code.theta2 - m2 * lc2 ** 2:.5f} kg m^2 "
          f"(Table 4.1: {pb.TABLE_4_1['I2']})")


def pendubot_equilibrium_coordinates() -> None:
    p = pb.PendubotParameters.table_4_1()
    upright = pb.derivative(p, pb.UPRIGHT, 0.0, 0.0)
    print(f"q1 = +pi/2 (upright) is an equilibrium: accelerations {upright[2]:.1e}, {upright[3]:.1e}; "
          f"x1 = q1 + pi/2 would put it at x1 = {math.pi:.4f}, not at the origin")


def rip_neglected_inertia() -> None:
    p = rp.RotaryPendulumParameters.table_4_3()
    d11, _, _ = rp.mass_matrix(p, math.pi / 2)
    print(f"RIP D11 at alpha = pi/2: {d11:.5f} kg m^2; a slender-rod Lagrangian adds Jp = {p.Jp} "
          f"({100 * p.Jp / d11:.1f} %); at alpha = 0.2 rad: "
          f"{100 * p.Jp * math.sin(0.2) ** 2 / rp.mass_matrix(p, 0.2)[0]:.2f} %")


if __name__ == "__main__":
    for check in (pendubot_alpha, pendubot_theta2, pendubot_equilibrium_coordinates,
                  rip_neglected_inertia):
        print(f"--- {check.__name__}")
        check()
