"""Built FMUs: valid, self-contained, equal in two importers, and several per process."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET
import zipfile
from contextlib import ExitStack

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from builders.catalog import CATALOG

from cosim.fmu_info import read_fmu
from tests.single_runs import rows, rows_in_libcosim
from tests.fmi_harness import instance

# A run of each FMU with inputs that make every output move (the motor has no state: its
# outputs are constant under constant inputs, and must then all be non-zero).
RUNS = {
    "Pendubot": (("q1", "q2", "dq1", "dq2", "energy"), {"q1_0": -1.2, "tau": 0.05, "tau_d2": -0.01}),
    "RotaryPendulum": (("theta", "alpha", "dtheta", "dalpha", "energy"), {"alpha_0": 3.0, "tau": 0.01}),
    "MotorGearbox": (("tau", "I_m", "V_applied"), {"V": 12.0, "omega": 1.0}),
}
STATELESS = {"MotorGearbox"}


@pytest.mark.parametrize("name", list(CATALOG))
def test_fmu_passes_fmpy_validation(fmu_paths, name):
    assert validate_fmu(str(fmu_paths[name])) == []


@pytest.mark.parametrize("name", list(RUNS))
def test_model_description_carries_units_structure_and_capabilities(fmu_paths, name):
    with zipfile.ZipFile(fmu_paths[name]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        names = z.namelist()
        assert z.read("resources/requirements.txt").decode().split() == ["numpy", "slycot"]
    assert root.find("CoSimulation").get("needsExecutionTool") == "false"
    defined = {u.get("name") for u in root.find("UnitDefinitions")}
    reals = [v for v in root.iter("ScalarVariable") if v.find("Real") is not None]
    for var in reals:
        unit = var.find("Real").get("unit")
        assert unit is None or unit in defined, var.get("name")
        assert var.get("description"), var.get("name")
    for var in root.iter("ScalarVariable"):
        assert var.get("variability") is not None, var.get("name")
    outputs = [i + 1 for i, v in enumerate(root.iter("ScalarVariable")) if v.get("causality") == "output"]
    structure = root.find("ModelStructure")
    assert [int(u.get("index")) for u in structure.find("Outputs")] == outputs
    assert [int(u.get("index")) for u in structure.find("InitialUnknowns")] == outputs
    assert f"binaries/linux64/{name}.so" in names and "binaries/linux64/pythonfmu-export.so" in names


def test_feedthrough_declared_only_where_outputs_follow_inputs(fmu_paths):
    plant = read_fmu(fmu_paths["Pendubot"]).description
    motor = read_fmu(fmu_paths["MotorGearbox"]).description
    assert all(out.dependencies == [] for out in plant.outputs)
    deps = {out.variable.name: sorted(d.name for d in out.dependencies) for out in motor.outputs}
    assert deps == {"tau": ["V", "omega"], "I_m": ["V", "omega"], "V_applied": ["V"]}


@pytest.mark.parametrize("name", list(RUNS))
def test_fmpy_and_libcosim_agree_over_1000_steps(fmu_paths, name):
    outputs, start = RUNS[name]
    a, b = rows(fmu_paths[name], outputs, 1e-3, 1000, start), \
        rows_in_libcosim(fmu_paths[name], outputs, 1e-3, 1000, start)
    if name in STATELESS:  # the run is not trivial
        assert np.abs(a[:, 1:]).min() > 0
    else:
        assert np.ptp(a[:, 1:], axis=0).min() > 0
    assert np.max(np.abs(a[1:] - b)) <= 1e-12


def test_fmu_runs_from_an_empty_folder_without_this_repository(fmu_paths, tmp_path):
    """The FMU carries our code: a copy runs where `fmus`, `builders`, `cosim` cannot be imported."""
    for name in RUNS:
        shutil.copy(fmu_paths[name], tmp_path / f"{name}.fmu")
    script = textwrap.dedent(f"""
        import importlib.abc, sys
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] in ("fmus", "builders", "cosim", "tests"):
                    raise ImportError("blocked: " + name)
        sys.meta_path.insert(0, Block())
        sys.path = [p for p in sys.path if p not in ("", {os.getcwd()!r})]
        try:
            import fmus
        except ImportError:
            pass
        else:
            raise SystemExit("repository importable")
        from fmpy import simulate_fmu
        for name in {list(RUNS)!r}:
            r = simulate_fmu(name + ".fmu", stop_time=0.1, output_interval=0.01)
            assert len(r) > 5, name
            loaded = [m.__file__ for k, m in sys.modules.items() if k.startswith("uams_")]
            assert loaded, "no bundled package loaded"
        print("OK", len(loaded))
    """)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    result = subprocess.run([sys.executable, "-c", script], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout.strip().startswith("OK")


def test_all_fmus_and_a_second_instance_in_one_process(fmu_paths):
    """Two Pendubots, a rotary pendulum and a motor stepped interleaved in one process give
    the same results as each alone."""
    cases = [("Pendubot", {"q1_0": -1.2}), ("Pendubot", {"q1_0": -1.0, "tau": 0.02}),
             ("RotaryPendulum", {"alpha_0": 3.0}), ("MotorGearbox", {"V": 2.0, "omega": 1.0})]
    runs = []
    with ExitStack() as stack:
        for k, (name, start) in enumerate(cases):
            outputs = RUNS[name][0]
            alone = rows(fmu_paths[name], outputs, 1e-3, 200, start)
            inst = stack.enter_context(instance(fmu_paths[name], instance_name=f"{name}{k}"))
            inst.slave.enterInitializationMode()
            inst.set(**start)
            inst.slave.exitInitializationMode()
            runs.append((inst, outputs, alone))
        for step in range(200):
            for inst, _, _ in runs:
                inst.slave.doStep(step * 1e-3, 1e-3)
        for inst, outputs, alone in runs:
            assert np.array_equal(np.array(inst.get(*outputs)), alone[-1, 1:])
            inst.slave.terminate()


def test_outputs_in_initialisation_mode_follow_the_parameters(fmu_paths):
    """InitialUnknowns: a master reading outputs in initialisation mode sees the values the
    parameters imply (the plant's initial state, the reference at the start time)."""
    with instance(fmu_paths["Pendubot"]) as plant:
        plant.slave.enterInitializationMode()
        plant.set(q1_0=-1.0, dq2_0=0.5)
        assert plant.get("q1", "dq2") == [-1.0, 0.5]
    with instance(fmu_paths["Sine"]) as ref:
        ref.slave.enterInitializationMode()
        ref.set(A=2.0, omega=3.0)
        assert ref.get("r", "dr") == [0.0, 6.0]
