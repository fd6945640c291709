"""Independent derivations behind reports/errata.md (used by reports/errata_evidence.py).

Everything here is derived from the geometry, the energies and the thesis's own definitions
with sympy, never from the project's model or control code (the code under test), and the
thesis's printed equations and appendix F listings are transcribed here as printed, so that
each erratum is a comparison between the printed form and a derivation made here:

* :func:`pendubot_lagrangian`, :func:`rip_lagrangian`: D(q), h(q, q') = C + G + F of both plants
  from the kinetic and potential energies (eq. 2.26-2.36), in physical parameters;
* :func:`pendubot_grouped`, :func:`rip_grouped`: the same in the thesis's grouped parameters
  (theta1..theta5 of eq. 2.40, Delta1..Delta5 of the text after eq. 2.45);
* the SDCF matrices as printed (eq. 2.42, 2.49, 4.24) and as listed in appendix F (F.1.1,
  F.1.2, F.3), as functions of the state and the parameters;
* the regular form (eq. 4.5-4.9) re-derived from condition (2.15).

Symbols: x = (x1, x2, x3, x4) the state [rad, rad, rad/s, rad/s], th1..th5 the grouped
parameters [kg m^2 or kg m], mu1, mu2 (Pendubot) and Br, Bp, Beq (rotary pendulum) viscous
friction [N m s/rad], g [m/s^2], Lam = Lambda of eq. 2.48 [N m/V].
"""
from __future__ import annotations

from functools import lru_cache

import sympy as sp

t = sp.symbols("t")
x1, x2, x3, x4 = X = sp.symbols("x1 x2 x3 x4", real=True)
th1, th2, th3, th4, th5 = TH = sp.symbols("th1:6", positive=True)
mu1, mu2, g = sp.symbols("mu1 mu2 g", positive=True)
Br, Bp, Beq, Lam = sp.symbols("B_r B_p B_eq Lambda", positive=True)

#: Table 4.1 (physical Pendubot parameters, SI), as printed.
TABLE_4_1 = dict(m1=0.829, m2=0.34, l1=0.203, l2=0.384, lc1=0.155, lc2=0.164, I1=0.0055,
                 I2=0.0041, mu1=0.00545, mu2=0.00047, g=9.81)
#: The grouped parameters of the appendix F.1 listings (both Pendubot codes), as printed.
APPENDIX_F1 = dict(th1=0.0399466, th2=0.00952431, th3=0.0113025, th4=0.197753, th5=0.0556227,
                   mu1=0.00545, mu2=0.00047, g=9.8)
#: Table 4.3 (rotary pendulum and SRV02), as printed.
TABLE_4_3 = dict(mp=0.1270, Lr=0.2159, Lp=0.3365, Jr=9.9829e-4, Jp=0.0012, Br=0.0024, Bp=0.0024,
                 eta_g=0.90, eta_m=0.69, Kg=70.0, kt=7.68e-3, km=7.68e-3, Rm=2.6)
#: The constants of the appendix F.3 listing, as printed (g is assigned 9.8, then 9.81).
APPENDIX_F3 = dict(th1=0.00692521, th2=0.00360582, th3=0.00462229, th4=0.00480772,
                   th5=0.0213995, mu2=0.0005, mu1=0.5, g=9.81, Jt=1.1883e-05, Jr=9.9829e-04,
                   Jp=0.0012, Mp=0.1270, Lp=0.3365, Lr=0.2159, Dr=0.0024, Dp=0.0024, Kg=70.0,
                   kt=0.0077, km=0.0077, Rm=2.6)


def sinc(v):
    """sin(v)/v as the thesis writes it."""
    return sp.sin(v) / v


# --- Euler-Lagrange (eq. 2.32-2.36) -------------------------------------------------------

def _euler_lagrange(kinetic, potential, dissipation, q):
    """D(q) and h(q, q') with D q'' + h = generalised force, in plain symbols (q, q') -> x."""
    dq = [qi.diff(t) for qi in q]
    lag = kinetic - potential
    rows = [sp.diff(lag.diff(dqi), t) - lag.diff(qi) + dissipation.diff(dqi)
            for qi, dqi in zip(q, dq)]
    acc = sp.symbols("acc1 acc2")
    subs = {q[0].diff(t, 2): acc[0], q[1].diff(t, 2): acc[1]}
    subs.update({q[0].diff(t): x3, q[1].diff(t): x4})
    rows = [sp.expand(r.subs(subs).subs({q[0]: x1, q[1]: x2})) for r in rows]
    mass = sp.Matrix(rows).jacobian(acc)
    bias = sp.Matrix(rows).subs({acc[0]: 0, acc[1]: 0})
    return sp.simplify(mass), sp.expand(bias)


@lru_cache(maxsize=None)
def pendubot_lagrangian():
    """(D, h, params) of the Pendubot from its geometry, state x = (q1, q2, q1', q2').

    Link 1 of mass m1 turns by q1 from the horizontal about the shoulder, centre of mass at lc1
    and centroidal inertia I1; link 2 (m2, lc2, I2) turns by q2 relative to link 1 about the
    elbow at l1; joint friction mu1 q1', mu2 q2'; gravity g along -y.
    """
    m1, m2, l1, lc1, lc2, I1, I2 = sp.symbols("m1 m2 l1 lc1 lc2 I1 I2", positive=True)
    q1, q2 = sp.Function("q1")(t), sp.Function("q2")(t)
    p1 = sp.Matrix([lc1 * sp.cos(q1), lc1 * sp.sin(q1)])
    p2 = sp.Matrix([l1 * sp.cos(q1) + lc2 * sp.cos(q1 + q2), l1 * sp.sin(q1) + lc2 * sp.sin(q1 + q2)])
    v1, v2 = p1.diff(t), p2.diff(t)
    kinetic = (m1 * v1.dot(v1) + m2 * v2.dot(v2) + I1 * q1.diff(t) ** 2
               + I2 * (q1.diff(t) + q2.diff(t)) ** 2) / 2
    potential = g * (m1 * p1[1] + m2 * p2[1])
    dissipation = (mu1 * q1.diff(t) ** 2 + mu2 * q2.diff(t) ** 2) / 2
    mass, bias = _euler_lagrange(kinetic, potential, dissipation, (q1, q2))
    return mass, bias, dict(m1=m1, m2=m2, l1=l1, lc1=lc1, lc2=lc2, I1=I1, I2=I2)


def pendubot_grouping(s):
    """th1..th5 of the text after eq. 2.40 in terms of the physical symbols ``s``."""
    return {th1: s["m1"] * s["lc1"] ** 2 + s["m2"] * s["l1"] ** 2 + s["I1"],
            th2: s["m2"] * s["lc2"] ** 2 + s["I2"], th3: s["m2"] * s["l1"] * s["lc2"],
            th4: s["m1"] * s["lc1"] + s["m2"] * s["l1"], th5: s["m2"] * s["lc2"]}


def pendubot_grouped():
    """D, h of eq. 2.41 as printed (without G1's th6 term), x = (q1, q2, q1', q2')."""
    c2, s2 = sp.cos(x2), sp.sin(x2)
    mass = sp.Matrix([[th1 + th2 + 2 * th3 * c2, th2 + th3 * c2], [th2 + th3 * c2, th2]])
    bias = sp.Matrix([-2 * th3 * x3 * x4 * s2 - th3 * x4 ** 2 * s2 + th4 * g * sp.cos(x1)
                      + th5 * g * sp.cos(x1 + x2) + mu1 * x3,
                      th3 * s2 * x3 ** 2 + th5 * g * sp.cos(x1 + x2) + mu2 * x4])
    return mass, bias


def pendubot_eq_2_40():
    """The two rows of eq. 2.40 as printed, as 'right side - left side' (zero on a motion),
    with the input torque tau and accelerations acc1, acc2."""
    tau, a1, a2 = sp.symbols("tau acc1 acc2")
    c2, s2 = sp.cos(x2), sp.sin(x2)
    row1 = (g * th4 * sp.cos(x1) + a2 * (th2 + th3 * c2) + a1 * (th1 + th2 + 2 * th3 * c2)
            + g * th5 * sp.cos(x1 + x2) - 2 * x3 * x4 * th3 * s2 - x4 ** 2 * th3 * s2) - (tau - x3 * mu1)
    row2 = (a2 * th2 + a1 * (th2 + th3 * c2) + g * th5 * sp.cos(x1 + x2) + x3 ** 2 * th3 * s2) - (-x4 * mu2)
    return sp.Matrix([row1, row2]), (tau, a1, a2)


def pendubot_shifted_dynamics(shift):
    """f(x), g(x) of the Pendubot in x = (q1 + shift, q2, q1', q2') from eq. 2.41 (u = tau)."""
    mass, bias = pendubot_grouped()
    bias = bias.subs(x1, x1 - shift)
    inv = mass.inv()
    acc = -inv * bias
    return (sp.Matrix([x3, x4, acc[0], acc[1]]),
            sp.Matrix([0, 0, inv[0, 0], inv[1, 0]]))


def pendubot_sdcf_eq_2_42(alpha_as_printed: bool):
    """A(x), B(x) of eq. 2.42 as printed; alpha as printed or as 1/det D."""
    c2 = sp.cos(x2)
    if alpha_as_printed:
        alpha = -1 / ((th2 + th3 * c2) ** 2 + th2 * (th1 + th2 + 2 * th3 * c2))
    else:
        alpha = 1 / (th2 * (th1 + th2 + 2 * th3 * c2) - (th2 + th3 * c2) ** 2)
    a31 = alpha * sinc(x1) * (g * th2 * th4 - g * th3 * th5 * c2 ** 2)
    a32 = alpha * sinc(x2) * (th2 * th3 * x3 ** 2 + 2 * th2 * th3 * x3 * x4 + th2 * th3 * x4 ** 2
                              + th3 ** 2 * x3 ** 2 * c2 - g * th3 * th5 * sp.cos(x1) * c2)
    a33 = -alpha * mu1 * th2
    a34 = alpha * (mu2 * th2 + mu2 * th3 * c2)
    a41 = alpha * sinc(x1) * (-g * th2 * th4 - g * th3 * th4 * c2 + g * th1 * th5 * c2
                              + g * th3 * th5 * c2 ** 2)
    a42 = alpha * sinc(x2) * (-th1 * th3 * x3 ** 2 - th2 * th3 * x3 ** 2 - 2 * th2 * th3 * x3 * x4
                              - th2 * th3 * x4 ** 2 + g * th1 * th5 * sp.cos(x1)
                              - 2 * th3 ** 2 * x3 ** 2 * c2 - 2 * th3 ** 2 * x3 * x4 * c2
                              - th3 ** 2 * x4 ** 2 * c2 + g * th3 * th5 * sp.cos(x1) * c2)
    a43 = alpha * (mu1 * th2 + mu1 * th3 * c2)
    a44 = alpha * (-mu2 * th1 - mu2 * th2 - 2 * mu2 * th3 * c2)
    b3 = th2 / (th1 * th2 - th3 ** 2 * c2 ** 2)
    b4 = -(th2 + th3 * c2) / (th1 * th2 - th3 ** 2 * c2 ** 2)
    a = sp.Matrix([[0, 0, 1, 0], [0, 0, 0, 1], [a31, a32, a33, a34], [a41, a42, a43, a44]])
    return a, sp.Matrix([0, 0, b3, b4])


def pendubot_sdcf_f_1_2():
    """A(x), B(x) of the appendix F.1.2 listing (its ``det`` is 1/det D; b4's extra closing
    parenthesis removed so that the line parses)."""
    c2 = sp.cos(x2)
    det = 1 / (-(th2 + th3 * c2) ** 2 + th2 * (th1 + th2 + 2 * th3 * c2))
    a31 = det * sinc(x1) * (g * th2 * th4 - g * th3 * th5 * c2 ** 2)
    a32 = det * sinc(x2) * (th2 * th3 * x3 ** 2 + 2 * th2 * th3 * x3 * x4 + th2 * th3 * x4 ** 2
                            + th3 ** 2 * x3 ** 2 * c2 - g * th3 * th5 * sp.cos(x1) * c2)
    a33 = det * (-mu1 * th2)
    a34 = det * (mu2 * th2 + mu2 * th3 * c2)
    a41 = sinc(x1) * det * (-g * th2 * th4 - g * th3 * th4 * c2 + g * th1 * th5 * c2
                            + g * th3 * th5 * c2 ** 2)
    a42 = sinc(x2) * det * (-th1 * th3 * x3 ** 2 - th2 * th3 * x3 ** 2 - 2 * th2 * th3 * x3 * x4
                            - th2 * th3 * x4 ** 2 + g * th1 * th5 * sp.cos(x1)
                            - 2 * th3 ** 2 * x3 ** 2 * c2 - 2 * th3 ** 2 * x3 * x4 * c2
                            - th3 ** 2 * x4 ** 2 * c2 + g * th3 * th5 * sp.cos(x1) * c2)
    a43 = det * (mu1 * th2 + mu1 * th3 * c2)
    a44 = det * (-mu2 * th1 - mu2 * th2 - 2 * mu2 * th3 * c2)
    b3 = th2 / (th1 * th2 - th3 ** 2 * c2 ** 2)
    b4 = -(th2 + th3 * c2) / (th1 * th2 - th3 ** 2 * c2 ** 2)
    a = sp.Matrix([[0, 0, 1, 0], [0, 0, 0, 1], [a31, a32, a33, a34], [a41, a42, a43, a44]])
    return a, sp.Matrix([0, 0, b3, b4])


# --- rotary pendulum -------------------------------------------------------------------------

@lru_cache(maxsize=None)
def rip_lagrangian(with_pendulum_inertia_about_vertical: bool):
    """(D, h, params) of the rotary pendulum from its geometry, x = (theta, alpha, theta', alpha').

    The arm (inertia Jr about the motor axis) turns by theta; the pendulum, a link of mass mp
    with its centre of mass at Lp/2 from the hinge at the arm's tip (radius Lr), turns by alpha
    from upright in the plane normal to the arm, positive against the arm's direction of
    travel (the sign that gives eq. 2.44's -cos alpha coupling); Jp is its centroidal inertia,
    about the arm axis and (a slender rod) about every axis normal to it. The rod's rotation
    about the vertical (theta' sin alpha normal to the rod) is kept or dropped by the flag.
    Friction Br theta', Bp alpha'.
    """
    mp, Lr, Lp, Jr, Jp = sp.symbols("mp Lr Lp Jr Jp", positive=True)
    th, al = sp.Function("theta")(t), sp.Function("alpha")(t)
    radial = sp.Matrix([sp.cos(th), sp.sin(th), 0])
    tangent = sp.Matrix([-sp.sin(th), sp.cos(th), 0])
    up = sp.Matrix([0, 0, 1])
    centre = Lr * radial + Lp / 2 * (-sp.sin(al) * tangent + sp.cos(al) * up)
    v = centre.diff(t)
    kinetic = (Jr * th.diff(t) ** 2 + mp * v.dot(v) + Jp * al.diff(t) ** 2) / 2
    if with_pendulum_inertia_about_vertical:
        kinetic += Jp * (th.diff(t) * sp.sin(al)) ** 2 / 2
    potential = mp * g * centre[2]
    dissipation = (Br * th.diff(t) ** 2 + Bp * al.diff(t) ** 2) / 2
    mass, bias = _euler_lagrange(kinetic, potential, dissipation, (th, al))
    return mass, bias, dict(mp=mp, Lr=Lr, Lp=Lp, Jr=Jr, Jp=Jp)


def rip_deltas(s):
    """Delta1..Delta5 of the text after eq. 2.45 (as th1..th5 symbols) from physical symbols."""
    return {th1: s["mp"] * s["Lr"] ** 2 + s["Jr"], th2: s["mp"] * s["Lp"] ** 2 / 4,
            th3: s["mp"] * s["Lp"] * s["Lr"] / 2, th4: s["mp"] * s["Lp"] ** 2 / 4 + s["Jp"],
            th5: s["mp"] * s["Lp"] / 2}


def rip_eq_2_44_2_45(s):
    """The two rows of eq. 2.44-2.45 as printed, as 'right side - left side', in the physical
    symbols ``s`` of :func:`rip_lagrangian`, with torque tau and accelerations acc1, acc2."""
    tau, a1, a2 = sp.symbols("tau acc1 acc2")
    mp, Lr, Lp, Jr, Jp = (s[k] for k in ("mp", "Lr", "Lp", "Jr", "Jp"))
    c, sn = sp.cos(x2), sp.sin(x2)
    row1 = ((mp * Lr ** 2 + mp * Lp ** 2 / 4 - mp * Lp ** 2 * c ** 2 / 4 + Jr) * a1 - (mp * Lp * Lr * c / 2) * a2
            + (mp * Lp * Lr * sn / 2) * x4 ** 2 + (mp * Lp ** 2 * sn * c / 2) * x3 * x4) - (tau - Br * x3)
    row2 = (-mp * Lp * Lr * c * a1 / 2 - mp * Lp * g * sn / 2 + (Jp + mp * Lp ** 2 / 4) * a2
            - mp * Lp ** 2 * c * sn * x3 ** 2 / 4) - (-Bp * x4)
    return sp.Matrix([row1, row2]), (tau, a1, a2)


def rip_grouped(arm_friction):
    """D, h of the text after eq. 2.45 in Delta1..Delta5 (named th1..th5 here), F1 = the given
    arm friction times theta'."""
    s, c = sp.sin(x2), sp.cos(x2)
    mass = sp.Matrix([[th1 + th2 - th2 * c ** 2, -th3 * c], [-th3 * c, th4]])
    bias = sp.Matrix([2 * th2 * s * c * x3 * x4 + th3 * s * x4 ** 2 + arm_friction * x3,
                      -th2 * s * c * x3 ** 2 - th5 * g * s + Bp * x4])
    return mass, bias


def rip_voltage_dynamics():
    """f(x), g(x) of eq. 2.47 (u = V_m): D q'' + C + G + F = (Lambda V, 0), F1 = B_eq theta'."""
    mass, bias = rip_grouped(Beq)
    inv = mass.inv()
    acc = -inv * bias
    return sp.Matrix([x3, x4, acc[0], acc[1]]), sp.Matrix([0, 0, Lam * inv[0, 0], Lam * inv[1, 0]])


def rip_sdcf_eq_2_49(as_printed: bool):
    """A(x), B(x) of eq. 2.49 (th_i read as Delta_i). As printed, a42 carries the two terms
    after its bracket closes (the final parenthesis closes nothing and is dropped) and a44 has
    B_eq in its second and third terms; corrected, a42 ends with its bracket and a44 has B_p."""
    c = sp.cos(x2)
    gam = 1 / ((th1 + th2) * th4 - (th3 ** 2 + th2 * th4) * c ** 2)
    a32 = gam * sinc(x2) * (-th3 * th4 * x4 ** 2 + g * th3 * th5 * c - 2 * th2 * th4 * x3 * x4 * c
                            + th2 * th3 * x3 ** 2 * c ** 2)
    a33 = -gam * Beq * th4
    a34 = -gam * Bp * th3 * c
    a42 = gam * sinc(x2) * (g * th1 * th5 + g * th2 * th5 + th1 * th2 * x3 ** 2 * c
                            + th2 ** 2 * x3 ** 2 * c - th3 ** 2 * x4 ** 2 * c - g * th2 * th5 * c ** 2
                            - 2 * th2 * th3 * x3 * x4 * c ** 2 - th2 ** 2 * x3 ** 2 * c ** 3)
    a43 = -gam * Beq * th3 * c
    if as_printed:
        a42 = a42 - th3 ** 2 * x4 ** 2 * c + g * th3 * th5 * sp.cos(x1) * c
        a44 = gam * (-Bp * th1 - Beq * th2 + Beq * th2 * c ** 2)
    else:
        a44 = gam * (-Bp * th1 - Bp * th2 + Bp * th2 * c ** 2)
    b3 = Lam * th4 * gam
    b4 = Lam * th3 * c * gam
    a = sp.Matrix([[0, 0, 1, 0], [0, 0, 0, 1], [0, a32, a33, a34], [0, a42, a43, a44]])
    return a, sp.Matrix([0, 0, b3, b4])


# --- Pendubot regular form (eq. 4.5-4.9, 4.24) ---------------------------------------------------

def pendubot_input_gains():
    """(g3, g4) of eq. 4.5 from D of eq. 2.41: the input column of D^-1 (depends on x2 only)."""
    mass, _ = pendubot_grouped()
    inv = mass.inv()
    return sp.simplify(inv[0, 0]), sp.simplify(inv[1, 0])


def regular_form_kappa():
    """k(x2) with x3' = x3 - k x4 solving condition (2.15), d(x3 - k x4)/dx . g(x) = 0."""
    k = sp.symbols("k")
    g3, g4 = pendubot_input_gains()
    return sp.simplify(sp.solve(sp.Eq(g3 - k * g4, 0), k)[0])


def first_block_rates(shift=-sp.pi / 2):
    """d/dt (x1, x2, x3') along the Pendubot (u = 0) in terms of the original state x, with
    x3' = x3 - k(x2) x4 and k from :func:`regular_form_kappa`; x1 = q1 + shift."""
    f, _ = pendubot_shifted_dynamics(shift)
    k = regular_form_kappa()
    x3r = x3 - k * x4
    grad = sp.Matrix([x3r]).jacobian(X)
    return sp.Matrix([f[0], f[1], (grad * f)[0]]), k


def first_block_eq_4_24():
    """A1, B1 of eq. 4.24 as printed (matrix form: B = (0, b2, b3) with the listed b1 = 1 in
    the second place and b2 = -mu2/D12 in the third), x3 the original velocity."""
    c = sp.cos(x2)
    d12 = th2 + th3 * c
    a31 = sinc(x1) * (g * th5 * c / d12)
    a32 = sinc(x2) * (-th3 * x3 ** 2 / d12 + g * th5 * sp.cos(x1) / d12)
    a = sp.Matrix([[0, 0, 1], [0, 0, 0], [a31, a32, 0]])
    return a, sp.Matrix([0, 1, -mu2 / d12])


def first_block_f_1_1():
    """A, B of the appendix F.1.1 listing (its ``det`` as listed), state X = (x1, x2, x3)."""
    c = sp.cos(x2)
    det = 1 / ((th2 + th3 * c) * (th1 * th2 - th3 ** 2 * c ** 2))
    a31 = det * sinc(x1) * (-g * th1 * th3 * th5 * c ** 2 - g * th2 * th3 * th5 * c ** 2
                            - 2 * g * th3 ** 2 * th5 * c ** 3)
    a32 = det * sinc(x2) * (-g * th1 * th3 * th5 * sp.cos(x1) * c - g * th2 * th3 * th5 * sp.cos(x1) * c
                            - 2 * g * th3 ** 2 * th5 * sp.cos(x1) * c ** 2)
    a33 = det * (th1 * th3 ** 2 * x3 * c * sp.sin(x2) + th2 * th3 ** 2 * x3 * c * sp.sin(x2)
                 + 2 * th3 ** 3 * x3 * c ** 2 * sp.sin(x2))
    b3 = det * (mu2 * th1 * th3 * c + mu2 * th2 * th3 * c + 2 * mu2 * th3 ** 2 * c ** 2)
    a = sp.Matrix([[0, 0, 1], [0, 0, 0], [a31, a32, a33]])
    return a, sp.Matrix([0, 1, b3])
