"""The FIB steady state of the Pendubot's regular form (fmus/models/francis_isidori.py):
the collocation against a forward integration of the same row, the derived power series
against a hand derivation of its linear terms and against the exact steady state (its error
falls as A^5, the first order it leaves out), and Table 4.2 as the thesis prints it."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fmus.models import francis_isidori as fi
from fmus.models import pendubot as pb
from fmus.models.regular_form import kappa
from tests.thesis_text import needs_thesis_text

P = pb.PendubotParameters.appendix_f()
ALPHA = 0.2


@pytest.fixture(scope="module")
def derived() -> fi.PowerSeries:
    return fi.derived_series(P, ALPHA)


def test_table_4_2_as_printed_in_the_thesis():
    text = needs_thesis_text().read_text(encoding="utf-8")
    table = text[text.index("Table 4.2: Parameters Taylor series expansion"):][:400]
    printed = re.findall(r"a_(\d)\t(\S+)", table)
    assert [int(k) for k, _ in printed] == list(range(10))
    assert [float(v) for _, v in printed] == list(fi.TABLE_4_2)


def test_collocation_solves_the_unactuated_row_as_a_forward_integration_does():
    exact = fi.exact_steady_state(P, 1.2, ALPHA)
    assert exact.residual < 1e-11 and exact.tail() < 1e-10
    q10, dq10 = exact.q1(np.array([0.0]))

    def rate(t, y):  # the elbow row solved for q1'' with q2 = chi prescribed
        chi, dchi, ddchi = 1.2 * math.sin(ALPHA * t), 1.2 * ALPHA * math.cos(ALPHA * t), \
            -1.2 * ALPHA ** 2 * math.sin(ALPHA * t)
        _, d12, d22 = pb.mass_matrix(P, chi)
        h2 = pb.bias_torques(P, (y[0], chi, y[1], dchi))[1]
        return [y[1], -(d22 * ddchi + h2) / d12]

    # link 2 upright is a saddle (growth ~ exp(5 t)): 2 s keeps the integration's own error small
    t = np.linspace(0.0, 2.0, 41)
    sol = solve_ivp(rate, (0.0, 2.0), [q10[0], dq10[0]], t_eval=t, rtol=1e-12, atol=1e-14)
    assert np.max(np.abs(sol.y[0] - exact.q1(t)[0])) < 1e-8


def test_derived_linear_terms_are_the_hand_derivation(derived):
    # linearised elbow row: D12(0) delta'' - g th5 delta = th3 chi'' - mu2 chi', delta'' = -alpha^2 delta
    den = (P.theta2 + P.theta3) * ALPHA ** 2 + P.g * P.theta5
    a = derived.coefficients
    assert a[0] == math.pi / 2
    assert a[1] == pytest.approx(-P.mu2 * ALPHA / den, rel=1e-9)
    assert a[2] == pytest.approx(-1.0 + P.theta3 * ALPHA ** 2 / den, rel=1e-12)
    assert a[3:6] == (0.0, 0.0, 0.0)  # delta is odd in w: the Pendubot's mirror symmetry


def test_derived_series_error_is_small_near_upright_and_grows_as_the_fifth_power(derived):
    errors = [fi.series_errors(P, derived, fi.exact_steady_state(P, a, ALPHA))[0]
              for a in (0.1, 0.2, 0.4)]
    assert errors[0] < 1e-9
    for small, large in zip(errors, errors[1:]):
        assert 20.0 < large / small < 45.0  # 2^5 = 32


def test_thesis_series_errs_more_than_the_derived_one_at_every_amplitude(derived):
    thesis = fi.PowerSeries(fi.TABLE_4_2)
    for a in (0.2, 0.6, 1.2):
        exact = fi.exact_steady_state(P, a, ALPHA)
        assert fi.series_errors(P, thesis, exact)[0] > 10.0 * fi.series_errors(P, derived, exact)[0]


def test_steady_state_vector_is_the_regular_form_of_the_exact_motion():
    exact = fi.exact_steady_state(P, 0.8, ALPHA)
    t = np.linspace(0.0, 30.0, 7)
    w1, w2 = fi.exosystem_state(t, 0.8, ALPHA)
    q1, dq1 = exact.q1(t)
    pi = fi.steady_state_vector(P, q1, dq1, w1, w2, ALPHA)
    chi, dchi = 0.8 * np.sin(ALPHA * t), 0.8 * ALPHA * np.cos(ALPHA * t)
    assert np.allclose(pi[1], chi) and np.allclose(pi[3], dchi)
    assert np.allclose(pi[2], dq1 - np.array([kappa(P, c) for c in chi]) * dchi)


def test_bad_input_is_refused_with_the_value():
    with pytest.raises(ValueError, match="amplitude = -1"):
        fi.exact_steady_state(P, -1.0, ALPHA)
    with pytest.raises(ValueError, match="alpha = 0"):
        fi.exact_steady_state(P, 1.0, 0.0)
    with pytest.raises(ValueError, match="got 3"):
        fi.PowerSeries((1.0, 2.0, 3.0))
