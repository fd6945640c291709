"""Hostile and careless input (issue #9): every case gives one `cosim: error:` line (exit 2)
naming the file, key or instance, the variable, the value and what was expected, and the
checks that can be made before instantiation are made there.

The table lists each case with the words its message must hold; the scenario cases run
through ``cosim run`` on a file written here, the rest through the command named."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from cosim import master
from cosim.errors import InputError
from cosim.scenario import from_dict
from tests.closed_loop import cosim

BASE = """
[experiment]
stop_time = 0.01
step = 0.001

[instances.reference]
fmu = "@sine@"
parameters = { A = 1.0 }

[instances.controller]
fmu = "@sdre@"

[instances.plant]
fmu = "@pendubot@"

[[connections]]
from = "reference.r"
to = "controller.r"

[record]
interval = 0.001
variables = ["plant.q1"]
"""

# (id, text substituted into BASE as (old, new), words the message must hold)
SCENARIO_CASES = [
    ("unknown experiment key", ("stop_time = 0.01", "stop_tme = 0.01"),
     ["[experiment]", "unknown key 'stop_tme'", "did you mean 'stop_time'"]),
    ("unknown algorithm key", ("step = 0.001\n", "step = 0.001\nalgoritm = 'jacobi'\n"),
     ["unknown key 'algoritm'", "did you mean 'algorithm'"]),
    ("unknown instance key", ("parameters = { A = 1.0 }", "paramters = { A = 1.0 }"),
     ["instance reference", "unknown key 'paramters'", "did you mean 'parameters'"]),
    ("unknown connection key", ('to = "controller.r"', 'to = "controller.r"\nfactr = 2.0'),
     ["connection 1", "unknown key 'factr'", "did you mean 'factor'"]),
    ("unknown record key", ("interval = 0.001", "intervall = 0.001"),
     ["[record]", "unknown key 'intervall'", "did you mean 'interval'"]),
    ("experiment not a table", ("[experiment]\nstop_time = 0.01\nstep = 0.001\n", "experiment = 5\n"),
     ["expected a table", "5"]),
    ("factor not a number", ('to = "controller.r"', 'to = "controller.r"\nfactor = "two"'),
     ["connection 1", "factor = 'two'", "expected a finite number"]),
    ("start time -inf", ("stop_time = 0.01", "stop_time = 0.01\nstart_time = -inf"),
     ["start_time = -inf", "expected a finite number"]),
    ("integer parameter not whole", ('[instances.controller]\nfmu = "@sdre@"',
                                     '[instances.controller]\nfmu = "@sdre@"\nparameters = { mode = 2.7 }'),
     ["instance controller", "mode is Integer", "2.7", "expected a whole number"]),
    ("integer parameter out of range", ('[instances.controller]\nfmu = "@sdre@"',
                                        '[instances.controller]\nfmu = "@sdre@"\nparameters = { mode = 4294967298 }'),
     ["instance controller", "mode is Integer", "4294967298", "-2147483648..2147483647"]),
    ("boolean parameter given a number", ('[instances.controller]\nfmu = "@sdre@"',
                                          '[instances.controller]\nfmu = "@sdre@"\nparameters = { P0_given = 1 }'),
     ["instance controller", "P0_given is Boolean", "expected true or false"]),
    ("real parameter given a string", ("parameters = { A = 1.0 }", 'parameters = { A = "big" }'),
     ["instance reference", "A is Real", "'big'", "expected a finite number"]),
    ("unknown parameter", ("parameters = { A = 1.0 }", "parameters = { omgea = 1.0 }"),
     ["instance reference", "no variable 'omgea'", "did you mean 'omega'"]),
    ("instance name with a dot", ("[instances.plant]", '[instances."plant.x"]'),
     ["instance name 'plant.x'", "without '.'"]),
    ("too many steps", ("step = 0.001", "step = 1e-12"),
     ["would take 1e+10 base steps", "at most 1e+09"]),
]


def _scenario_file(tmp_path: Path, fmu_paths, old: str, new: str) -> Path:
    assert old in BASE, old
    text = BASE.replace(old, new)
    for name, fmu in (("sine", "Sine"), ("sdre", "SdrePendubot"), ("pendubot", "Pendubot")):
        text = text.replace(f"@{name}@", str(fmu_paths[fmu]))
    path = tmp_path / "hostile.toml"
    path.write_text(text)
    return path


def _refused(result, *words: str) -> str:
    """The CLI refused its input: exit 2, one `cosim: error:` line holding ``words``."""
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cosim: error: "), result.stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


@pytest.mark.parametrize("case,edit,words", SCENARIO_CASES, ids=[c[0] for c in SCENARIO_CASES])
def test_bad_scenario_is_refused_by_the_cli(fmu_paths, tmp_path, case, edit, words):
    path = _scenario_file(tmp_path, fmu_paths, *edit)
    _refused(cosim("run", str(path), "--out", str(tmp_path / "out")), str(path), *words)
    assert not (tmp_path / "out" / "results.csv").exists()


@pytest.mark.parametrize("case,edit,words", SCENARIO_CASES, ids=[c[0] for c in SCENARIO_CASES])
def test_bad_scenario_is_refused_before_any_fmu_is_loaded(fmu_paths, tmp_path, monkeypatch,
                                                          case, edit, words):
    """Found before a binary is loaded, let alone instantiated."""
    from cosim import scenario

    def no_load(*args, **kwargs):
        raise AssertionError("an FMU binary was loaded before the input was checked")

    monkeypatch.setattr(master, "load_binary", no_load)
    with pytest.raises(InputError) as err:
        master.run(scenario.load(_scenario_file(tmp_path, fmu_paths, *edit)), tmp_path / "out")
    for word in words:
        assert word in str(err.value)


def test_non_utf8_scenario(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes("# Pendel f\xfcr Tests\n[experiment]\n".encode("latin-1"))
    _refused(cosim("run", str(path)), "latin1.toml", "not UTF-8", "0xfc")


@pytest.mark.parametrize("override,words", [
    (["--set", "controller.mode=2.7"], ["mode is Integer", "2.7", "whole number"]),
    (["--set", "controller.mode=4294967298"], ["4294967298", "-2147483648..2147483647"]),
    (["--set", "controller.P0_given=1"], ["P0_given is Boolean", "true or false"]),
    (["--set", "nobody.x=1"], ["unknown instance 'nobody'"]),
    (["--set", "controller"], ["--set 'controller'", "NAME=VALUE"]),
    (["--stop-time", "inf"], ["stop_time = inf", "finite"]),
    (["--stop-time", "nan"], ["stop_time = nan", "finite"]),
    (["--step", "1e-12"], ["would take", "base steps"]),
])
def test_bad_override(fmu_paths, tmp_path, override, words):
    path = _scenario_file(tmp_path, fmu_paths, "", "")
    _refused(cosim("run", str(path), "--out", str(tmp_path / "o"), *override), *words)


def test_validate_a_file_that_is_not_a_zip(tmp_path):
    bad = tmp_path / "text.fmu"
    bad.write_text("not an archive")
    _refused(cosim("validate", str(bad)), "text.fmu", "not a zip archive")


def test_unknown_shipped_scenario():
    _refused(cosim("run", "no_such_scenario"), "no_such_scenario", "shipped: ")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_result_folder(fmu_paths, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir(mode=0o500)
    _refused(cosim("simulate", str(fmu_paths["Sine"]), "--stop-time", "0.01",
                   "--out", str(folder / "x")), "result folder", "cannot be created or written")


def test_result_folder_not_writable_even_as_root(fmu_paths, tmp_path):
    """A result folder under a file cannot be made by anyone, root included."""
    (tmp_path / "file").write_text("x")
    _refused(cosim("simulate", str(fmu_paths["Sine"]), "--stop-time", "0.01",
                   "--out", str(tmp_path / "file" / "out")), "result folder", "cannot be created")


def test_result_folder_that_is_a_file(fmu_paths, tmp_path):
    (tmp_path / "taken").write_text("x")
    _refused(cosim("simulate", str(fmu_paths["Sine"]), "--stop-time", "0.01",
                   "--out", str(tmp_path / "taken")), "taken", "exists and is not a folder")


@pytest.mark.parametrize("stop,step,words", [
    ("inf", "0.001", ["stop_time = inf", "finite"]),
    ("5", "1e-12", ["would take 5e+12 base steps"]),
    ("1", "0", ["step = 0.0", "> 0"]),
])
def test_simulate_bad_times(fmu_paths, tmp_path, stop, step, words):
    _refused(cosim("simulate", str(fmu_paths["Sine"]), "--stop-time", stop, "--step", step,
                   "--out", str(tmp_path / "o")), *words)


def test_unknown_parameter_names_scenario_and_instance(fmu_paths):
    s = from_dict({"instances": {"plant": {"fmu": str(fmu_paths["Pendubot"]),
                                           "parameters": {"q9_0": 1.0}}}}, source="my.toml")
    with pytest.raises(InputError) as err:
        master.run(s)
    message = str(err.value)
    assert message.startswith("my.toml: instance plant: ") and "no variable 'q9_0'" in message


def test_integer_too_large_for_a_double(fmu_paths, tmp_path):
    """TOML and --set integers are arbitrary precision: one too large for a double is a bad
    value like any other, refused before the folder is touched."""
    huge = "1" + "0" * 400
    _refused(cosim("simulate", str(fmu_paths["Sine"]), "--set", f"A={huge}", "--out",
                   str(tmp_path / "s")), "A is Real", "expected a finite number")
    path = _scenario_file(tmp_path, fmu_paths, "stop_time = 0.01", f"stop_time = {huge}")
    _refused(cosim("run", str(path), "--out", str(tmp_path / "o")), "stop_time", "finite number")
    assert not (tmp_path / "s" / "run.json").exists()
