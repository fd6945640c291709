"""The cosim command line: every command has --help; run, info and validate work end to end."""
from __future__ import annotations

import json

import pytest

from tests.closed_loop import cosim

COMMANDS = ["build", "validate", "info", "run", "export-ssp", "simulate"]


@pytest.mark.parametrize("command", COMMANDS)
def test_help(command):
    result = cosim(command, "--help")
    assert result.returncode == 0 and "usage: cosim " + command in result.stdout


def test_run_shipped_scenario_with_overrides(fmu_dir, tmp_path):
    result = cosim("run", "rip_state_feedback", "--fmu-dir", str(fmu_dir), "--stop-time", "1",
                   "--algorithm", "jacobi", "--set", "reference.A=0.5", "--out", str(tmp_path / "r"))
    assert result.returncode == 0, result.stderr
    meta = json.loads((tmp_path / "r" / "run.json").read_text())
    assert meta["status"] == "completed" and meta["algorithm"] == "jacobi"
    assert meta["scenario"]["instances"][0]["parameters"]["A"] == 0.5
    rows = (tmp_path / "r" / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 101  # header, t = 0 .. 1 s every 10 ms


def test_info_and_validate(fmu_paths):
    info = cosim("info", str(fmu_paths["MotorGearbox"]))
    assert info.returncode == 0 and "input" in info.stdout and "V [V]" in info.stdout
    assert cosim("validate", str(fmu_paths["MotorGearbox"])).returncode == 0


def test_validate_reports_an_invalid_fmu(tmp_path):
    from tests.fake_fmus import make_fmu, model_description
    bad = make_fmu(tmp_path / "bad.fmu", model_description(variables=[("y", "Real", "output", "furlong")]))
    result = cosim("validate", str(bad))
    assert result.returncode != 0 and "bad.fmu" in result.stdout


def test_export_ssp_then_run_it(fmu_dir, tmp_path):
    ssp = tmp_path / "rip.ssp"
    result = cosim("export-ssp", "rip_state_feedback", "--fmu-dir", str(fmu_dir), "--out", str(ssp))
    assert result.returncode == 0, result.stderr
    result = cosim("run", str(ssp), "--stop-time", "0.5", "--out", str(tmp_path / "r"))
    assert result.returncode == 0, result.stderr
    assert len((tmp_path / "r" / "results.csv").read_text().splitlines()) == 1 + 51
