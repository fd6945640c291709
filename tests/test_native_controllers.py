"""The native controller FMUs against the Python ones: the same model description, the same
outputs on the same inputs in every mode and configuration, the same failure behaviour and
fmi2Error texts, and the same closed loops.

Tolerance of u. Native and Python differ only where they solve the algebraic Riccati
equation (our sign-function/Newton solver, SLICOT's SB02MD) and in round-off elsewhere. Two
solutions differ by at most eps_P = 2 (||Res(P_1)|| + ||Res(P_2)||) / sep(A_cl) in norm
(tests/test_native_controllers_riccati.py). The test computes, at the states of its run,
eps_k = 2 ||Res(P_k)|| / (sep_k ||P_k||) for SLICOT's P_k: u = -B^T (P x - z) / R is linear
in P and z, P x carries P's relative error eps_k, and z = -(A_cl^T)^-1 C^T Q r carries it
amplified by the closed loop's condition number (a solve with A_cl = A - G P perturbed by
G dP). So the test allows |u_native - u_python| <= 2 max_k (1 + cond(A_cl,k)) eps_k max|u|
+ 1e-12 max|u| (round-off of everything else). The online mode's P(0) is that solution,
then both integrate the same flow with the same operations.
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

from fmus.models import pendubot as pb
from fmus.models import sdc
from fmus.models.control.catalog import LAWS, PENDUBOT_SDC
from fmus.models.control import riccati
from fmus.models.control.configuration import Configuration
from tests.fmi_harness import instance
from tests.native_host.fixtures import native_dir

STEP, N_STEPS = 1e-3, 400
CASES = [(c, m, u) for c in (0, 1) for m in (0, 1, 2, 3) for u in ((0, 1) if m == 0 else (None,))]


@pytest.fixture(scope="module")
def native() -> Path:
    return native_dir()


def _inputs(t: float) -> dict[str, float]:
    """A Pendubot motion near upright and a reference (deterministic, moving every state)."""
    return dict(q1=math.pi / 2 - 0.1 * math.cos(3 * t), q2=0.1 * math.cos(3 * t) + 0.05 * math.sin(7 * t),
                dq1=0.3 * math.sin(3 * t), dq2=-0.3 * math.sin(3 * t) + 0.35 * math.cos(7 * t),
                r=0.2 * math.sin(0.2 * t), dr=0.04 * math.cos(0.2 * t))


def _run(path: Path, params: dict, outputs=("tau", "e", "controllability", "J")):
    with instance(path) as inst:
        inst.slave.enterInitializationMode()
        inst.set(**params)
        inst.slave.exitInitializationMode()
        rows = []
        for k in range(N_STEPS):
            inst.set(**_inputs(k * STEP))
            rows.append(inst.get(*outputs))
            inst.slave.doStep(k * STEP, STEP)
        return np.array(rows), list(inst.sink.errors())


def _relative_riccati_bound(configuration: int) -> float:
    """max over the run's states of (1 + cond(A_cl)) 2 ||Res(P)|| / (sep(A_cl) ||P||) for
    SLICOT's P: the relative error bound of u (module docstring)."""
    entry = LAWS["pendubot_sdre"]
    design = entry.design(configuration)
    model = pb.PendubotParameters.appendix_f()
    worst = 0.0
    for k in range(0, N_STEPS, 10):
        q = _inputs(k * STEP)
        x = sdc.pendubot_to_sdc_state((q["q1"], q["q2"], q["dq1"], q["dq2"]))
        a, b = PENDUBOT_SDC[Configuration(configuration)](model, x)
        p = riccati.algebraic_riccati(a, b, design)
        g, w = design.brb(b), design.ctqc
        acl = a - g @ p
        residual = np.linalg.norm(a.T @ p + p @ a - p @ g @ p + w)
        eye = np.eye(4)
        sep = np.linalg.svd(np.kron(eye, acl.T) + np.kron(acl.T, eye), compute_uv=False)[-1]
        eps = 2.0 * residual / (sep * np.linalg.norm(p))
        worst = max(worst, (1.0 + np.linalg.cond(acl)) * eps)
    return worst


@pytest.mark.parametrize("configuration, mode, update", CASES,
                         ids=[f"cfg{c}-mode{m}" + ("" if u is None else f"-update{u}") for c, m, u in CASES])
def test_sdre_pendubot_outputs_equal_the_python_fmus(native, fmu_paths, configuration, mode, update):
    params = dict(configuration=configuration, mode=mode)
    if update is not None:
        params["online_update"] = update
    ours, our_errors = _run(native / "SdrePendubot.fmu", params)
    python, python_errors = _run(fmu_paths["SdrePendubot"], params)
    assert our_errors == python_errors == []
    u_scale = np.max(np.abs(python[:, 0]))
    tolerance = (2.0 * _relative_riccati_bound(configuration) + 1e-12) * u_scale
    assert np.max(np.abs(ours[:, 0] - python[:, 0])) <= tolerance
    np.testing.assert_array_equal(ours[:, 1], python[:, 1])  # e = r - q2
    np.testing.assert_allclose(ours[:, 2], python[:, 2], rtol=1e-9)  # controllability
    np.testing.assert_allclose(ours[:, 3], python[:, 3], rtol=tolerance / u_scale * 10)  # J


def _variables(path: Path) -> list[dict]:
    with zipfile.ZipFile(path) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    found = []
    for var in root.iter("ScalarVariable"):
        entry = dict(var.attrib)
        entry.pop("description", None)
        for child in var:
            entry[child.tag] = dict(child.attrib)
        found.append(entry)
    return found


def test_sdre_pendubot_model_description_is_the_python_fmus(native, fmu_paths):
    assert _variables(native / "SdrePendubot.fmu") == _variables(fmu_paths["SdrePendubot"])


# (start values, what happens): failures and refusals compared message for message
FAILURES = {
    "uncontrollable, fmi2Error": dict(min_controllability=0.5),
    "uncontrollable, hold the last input": dict(min_controllability=0.5, on_failure=1),
    "uncontrollable, output zero": dict(min_controllability=0.5, on_failure=2, u_max=3.0),
    "diverged Riccati state": dict(P_max=1.0, on_failure=1),
    "diverged Euler flow": dict(online_update=1, online_speed=300.0, on_failure=2),
    "too many sub-steps": dict(max_substep=1e-7, _step=0.02),
    "sub-step refused": dict(max_substep=1e-8),
    "P0 not positive semi-definite": dict(P0_given=True, P0_11=-1.0),
    "P0 given outside the online mode": dict(P0_given=True, mode=1),
    "P0 given": dict(P0_given=True, P0_11=2.0, P0_22=1.0, P0_33=0.5, P0_44=0.1),
    "bad weight": dict(R=0.0),
    "bad mode": dict(mode=4),
    "bad configuration": dict(configuration=2),
    "model refused at design": dict(g=0.0, theta4=0.0, theta5=0.0),
    "model not positive definite": dict(theta3=1.0),
    "model parameter refused": dict(theta1=-1.0),
}


def _failing_run(path: Path, params: dict):
    params = dict(params)
    step = params.pop("_step", STEP)
    with instance(path) as inst:
        inst.slave.enterInitializationMode()
        rows, failed = [], ""
        try:
            inst.set(**params)
            inst.slave.exitInitializationMode()
            for k in range(20):
                inst.set(**_inputs(k * step))
                rows.append(inst.get("tau", "controllability", "J"))
                inst.slave.doStep(k * step, step)
        except Exception as err:  # noqa: BLE001  the FMU's refusal, compared by message
            failed = type(err).__name__
        messages = [(status, text) for _, status, text in inst.sink.messages
                    if status in ("WARNING", "ERROR", "FATAL")]
        return np.array(rows), failed, messages


@pytest.mark.parametrize("case", list(FAILURES))
def test_sdre_pendubot_failures_equal_the_python_fmus(native, fmu_paths, case):
    ours = _failing_run(native / "SdrePendubot.fmu", FAILURES[case])
    python = _failing_run(fmu_paths["SdrePendubot"], FAILURES[case])
    assert ours[1] == python[1]
    assert ours[2] == python[2]
    assert ours[0].shape == python[0].shape
    if ours[0].size:
        np.testing.assert_allclose(ours[0], python[0], rtol=1e-8, atol=1e-12)
