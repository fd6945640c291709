"""Processes that ran our FMUs end cleanly: no heap corruption at unload or exit (issue #9).

pythonfmu 0.7 released its interpreter-state block twice when the process exited (see the
teardown note in builders/status_shim.c): the second release wrote into freed heap memory,
which glibc noticed only now and then (``corrupted double-linked list``, after the results
were written). The loop repeats the command line of the report; it fails only when glibc
happens to unlink the damaged free chunk before the process ends, which depends on the heap's
history and is rare on some machines. Valgrind sees the write into freed memory in every run:
the valgrind checks fail on every run of a broken build.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from builders.build import build_fmu
from tests.closed_loop import cosim

RUNS = 200
STOP_TIME, STEP = 10.0, 0.016  # the command line of the report: 625 communication steps
HEAP_ERRORS = ("corrupted", "double free", "free()", "Aborted")

VALGRIND = shutil.which("valgrind")
VALGRIND_STOP_TIME = 1.6  # 100 steps: valgrind slows Python down many times over
# how valgrind describes an access to a heap block after it was freed
FREED_ACCESS = re.compile(r"Address 0x[0-9A-Fa-f]+ is .* free'd")

# An importer that frees its instance but never unloads the binary: only exit tears it down.
KEPT_LOADED = """
import sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
fmu, unzipdir, steps, step = sys.argv[1], sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
md = read_model_description(fmu)
slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, unzipdir),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="plant")
slave.instantiate()
slave.setupExperiment(startTime=0.0)
slave.enterInitializationMode()
slave.exitInitializationMode()
for k in range(steps):
    slave.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
slave.terminate()
slave.fmi2FreeInstance(slave.component)
print("freed, binary still loaded")
"""

# The co-simulation master on a one-instance scenario.
MASTER = """
import sys
from cosim import master, scenario
s = scenario.from_dict({"experiment": {"stop_time": float(sys.argv[3]), "step": float(sys.argv[4])},
                        "instances": {"plant": {"fmu": sys.argv[1]}},
                        "record": {"variables": ["plant.q1", "plant.q2"]}})
print(len(master.run(s, out_dir=sys.argv[2]).data), "rows")
"""


@pytest.fixture(scope="module")
def pendubot_dir(tmp_path_factory) -> Path:
    """A folder holding a freshly built Pendubot.fmu."""
    out = tmp_path_factory.mktemp("teardown_fmus")
    build_fmu("Pendubot", out)
    return out


def _exit_description(code: int) -> str:
    return f"killed by {signal.Signals(-code).name}" if code < 0 else f"exit code {code}"


@pytest.mark.slow
def test_command_line_runs_end_cleanly(pendubot_dir, tmp_path):
    rows = round(STOP_TIME / STEP) + 1
    failures = []
    for k in range(RUNS):
        result = cosim("simulate", "Pendubot", "--fmu-dir", str(pendubot_dir),
                       "--stop-time", str(STOP_TIME), "--step", str(STEP),
                       "--out", str(tmp_path / "pendubot.csv"))
        output = result.stdout + result.stderr
        found = [text for text in HEAP_ERRORS if text in output]
        if result.returncode != 0 or found or f"{rows} rows" not in result.stdout:
            failures.append(f"run {k + 1}: {_exit_description(result.returncode)}, heap messages "
                            f"{found}, stderr: {result.stderr.strip()[-300:]!r}")
    assert not failures, f"{len(failures)} of {RUNS} runs failed:\n" + "\n".join(failures)


def _importer_command(importer: str, fmu_dir: Path, tmp_path: Path) -> tuple[list[str], str]:
    """Python's arguments for one importer's run, and what it prints when the run completed."""
    fmu = str(fmu_dir / "Pendubot.fmu")
    steps = round(VALGRIND_STOP_TIME / STEP)
    if importer == "cosim simulate":
        return (["-m", "cosim.cli", "simulate", "Pendubot", "--fmu-dir", str(fmu_dir),
                 "--stop-time", str(VALGRIND_STOP_TIME), "--step", str(STEP),
                 "--out", str(tmp_path / "pendubot.csv")], f"{steps + 1} rows")
    if importer == "binary kept loaded until exit":
        return (["-c", KEPT_LOADED, fmu, str(tmp_path / "unzipped"), str(steps), str(STEP)],
                "freed, binary still loaded")
    return (["-c", MASTER, fmu, str(tmp_path / "run"), str(VALGRIND_STOP_TIME), str(STEP)],
            f"{steps + 1} rows")


@pytest.mark.slow
@pytest.mark.skipif(VALGRIND is None, reason="valgrind is not installed")
@pytest.mark.parametrize("importer", ["cosim simulate", "binary kept loaded until exit",
                                      "master, one instance"])
def test_no_access_to_freed_memory_under_valgrind(importer, pendubot_dir, tmp_path):
    args, completed = _importer_command(importer, pendubot_dir, tmp_path)
    result = subprocess.run([VALGRIND, "--error-limit=no", "--num-callers=12", sys.executable,
                             *args], capture_output=True, text=True, timeout=300,
                            env={**os.environ, "PYTHONMALLOC": "malloc"})
    assert result.returncode == 0 and completed in result.stdout, result.stderr[-2000:]
    lines = result.stderr.splitlines()
    freed = [i for i, line in enumerate(lines) if FREED_ACCESS.search(line)]
    assert not freed, "access to freed heap memory:\n" + "\n".join(
        "\n".join(lines[max(0, i - 8):i + 4]) for i in freed)
