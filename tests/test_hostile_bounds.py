"""Bounded work on any input (issue #22): every limit is refused with one ``cosim: error:``
line naming the file, what exceeded which limit and the environment variable that sets it;
the refusals come before the costly work (FMPy's or ElementTree's tree, the sweep's runs), so
that their memory stays bounded (measured in a subprocess: memory, not time).

Tables: XML files over each limit (an FMU's modelDescription.xml, an SSP's SystemStructure.ssd
and a parameter set it names), archives with deep entry paths or many implied folders, SSD
nesting, sweep designs too large to build, and instance names the results cannot carry.
"""
from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from cosim import fmu_info
from cosim.errors import InputError
from cosim.interop import ssp_import
from tests.closed_loop import cosim
from tests.hostile import bystanders, one_error_line

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
MiB = 1 << 20
#: The most a refusal below may raise a process's peak memory [bytes]. Building the trees
#: refused here would take 600 MB to several GB (benchmarks/xml_memory.py: 13 to 33 bytes per
#: byte of XML; 8 GB for 10^9 sampled values; 880 MB for the deep entry path of issue #22).
REFUSAL_MEMORY = 32 * MiB


# --- XML files ------------------------------------------------------------------------------

def fmi_description(inner: str, prolog: str = "") -> str:
    """A model description with ``inner`` inside its root (and ``prolog`` before the root)."""
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n{prolog}<fmiModelDescription '
            f'fmiVersion="2.0" modelName="m" guid="{{0}}"><CoSimulation modelIdentifier="m"/>'
            f'{inner}</fmiModelDescription>\n')


def variables(n: int) -> str:
    return ("<ModelVariables>" + "".join(
        f'<ScalarVariable name="v{k}" valueReference="{k}" causality="output"><Real/>'
        f'</ScalarVariable>' for k in range(n)) + "</ModelVariables>")


def nested(depth: int) -> str:
    return "<VendorAnnotations>" + "<a>" * depth + "</a>" * depth + "</VendorAnnotations>"


LAUGHS = ('<!DOCTYPE fmiModelDescription [<!ENTITY a "hahahahaha">'
          + "".join(f'<!ENTITY {chr(98 + k)} "{("&" + chr(97 + k) + ";") * 10}">' for k in range(9))
          + ']>\n')

# (id, model description, environment, words the error line must hold besides the file)
XML_CASES = [
    ("bytes", fmi_description(variables(100)), {"COSIM_MAX_XML_BYTES": "4096"},
     ["larger than the limit of 4096 bytes", "COSIM_MAX_XML_BYTES"]),
    ("elements", fmi_description(variables(100)), {"COSIM_MAX_XML_ELEMENTS": "50"},
     ["element number 51", "limit of 50 elements", "COSIM_MAX_XML_ELEMENTS"]),
    ("depth", fmi_description(nested(300)), {},
     ["nested 257 levels deep", "limit of 256 levels", "COSIM_MAX_XML_DEPTH"]),
    ("doctype with entities", fmi_description("<ModelVariables/>", LAUGHS), {},
     ["<!DOCTYPE fmiModelDescription", "expected none"]),
]


def write_fmu(path: Path, description: str | None = None, chunks=None) -> Path:
    """An FMU-like zip holding a model description (given whole, or as chunks of text)."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("modelDescription.xml", "w", force_zip64=True) as out:
            for chunk in [description] if chunks is None else chunks:
                out.write(chunk.encode())
    return path


@pytest.mark.parametrize("case,xml,env,words", XML_CASES, ids=[c[0] for c in XML_CASES])
def test_fmu_description_over_a_limit_is_refused_before_fmpy(case, xml, env, words, tmp_path,
                                                             monkeypatch):
    fmu = write_fmu(tmp_path / "big.fmu", xml)
    parsed = []
    monkeypatch.setattr(fmu_info, "read_model_description", lambda *a, **k: parsed.append(a))
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    with pytest.raises(InputError) as refused:
        fmu_info.read_fmu(fmu)
    assert parsed == [], "FMPy parsed the description"
    for word in [f"{fmu}: modelDescription.xml", *words]:
        assert word in str(refused.value), (word, str(refused.value))


@pytest.mark.parametrize("command", ["info", "validate"])
@pytest.mark.parametrize("case,xml,env,words", XML_CASES, ids=[c[0] for c in XML_CASES])
def test_fmu_description_over_a_limit_is_one_line(command, case, xml, env, words, tmp_path):
    fmu = write_fmu(tmp_path / "big.fmu", xml)
    done = cosim(command, str(fmu), env=env)
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, f"{fmu}: modelDescription.xml", *words)


def test_defaults_admit_a_description_of_100000_variables(tmp_path):
    """A tool's description of 100,000 variables (names, descriptions, units, starts; 27 MB)
    passes the default limits and is read."""
    rows = (f'<ScalarVariable name="system.part{k // 100}.signal_{k}" valueReference="{k}" '
            f'description="Signal {k} of the component, as the tool describes it" '
            f'causality="output" variability="continuous"><Real unit="rad/s" start="0.0"/>'
            f'</ScalarVariable>' for k in range(100_000))
    fmu = write_fmu(tmp_path / "large.fmu", chunks=[
        fmi_description("@").split("@")[0], "<ModelVariables>", *rows, "</ModelVariables>",
        fmi_description("@").split("@")[1]])
    assert len(fmu_info.read_fmu(fmu).variables) == 100_000


# --- SSP files ------------------------------------------------------------------------------

def ssd(inner_system: str = "", prolog: str = "", component: str = "", extra: str = "") -> str:
    """A SystemStructure.ssd with one component ``c`` of resources/x.fmu."""
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n{prolog}<ssd:SystemStructureDescription '
            f'xmlns:ssd="{SSD_NS}" xmlns:ssv="{SSV_NS}" name="s" version="1.0">'
            f'<ssd:System name="s">{inner_system}<ssd:Elements><ssd:Component name="c" '
            f'source="resources/x.fmu">{component}</ssd:Component></ssd:Elements></ssd:System>'
            f'{extra}</ssd:SystemStructureDescription>\n')


def annotations(depth: int) -> str:
    return "<ssd:Annotations>" + "<a>" * depth + "</a>" * depth + "</ssd:Annotations>"


BINDING = ('<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/>'
           '</ssd:ParameterBindings>')
SSV = (f'<?xml version="1.0"?>\n{LAUGHS.replace("fmiModelDescription", "ssv:ParameterSet")}'
       f'<ssv:ParameterSet xmlns:ssv="{SSV_NS}" version="1.0" name="p"/>')

# (id, SystemStructure.ssd, resources/p.ssv or None, environment, entry named, words)
SSP_CASES = [
    ("bytes", ssd(extra=annotations(100)), None, {"COSIM_MAX_XML_BYTES": "1024"},
     "SystemStructure.ssd", ["larger than the limit of 1024 bytes", "COSIM_MAX_XML_BYTES"]),
    ("elements", ssd(extra=annotations(100)), None, {"COSIM_MAX_XML_ELEMENTS": "20"},
     "SystemStructure.ssd", ["element number 21", "limit of 20 elements", "COSIM_MAX_XML_ELEMENTS"]),
    ("depth", ssd(extra=annotations(300)), None, {},
     "SystemStructure.ssd", ["nested 257 levels deep", "limit of 256 levels", "COSIM_MAX_XML_DEPTH"]),
    ("doctype with entities", ssd(prolog=LAUGHS.replace("fmiModelDescription",
                                                        "ssd:SystemStructureDescription")),
     None, {}, "SystemStructure.ssd", ["<!DOCTYPE ssd:SystemStructureDescription", "expected none"]),
    ("parameter set with entities", ssd(component=BINDING), SSV, {},
     "p.ssv", ["<!DOCTYPE ssv:ParameterSet", "expected none"]),
]


def write_ssp(path: Path, system: str | None = None, ssv: str | None = None,
              chunks=None) -> Path:
    """An .ssp holding ``system`` (or chunks of it), an empty resources/x.fmu and ``ssv``."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        with z.open("SystemStructure.ssd", "w", force_zip64=True) as out:
            for chunk in [system] if chunks is None else chunks:
                out.write(chunk.encode())
        z.writestr("resources/x.fmu", b"")
        if ssv is not None:
            z.writestr("resources/p.ssv", ssv)
    return path


@pytest.mark.parametrize("case,system,ssv,env,entry,words", SSP_CASES, ids=[c[0] for c in SSP_CASES])
def test_ssp_xml_over_a_limit_is_refused_before_its_tree(case, system, ssv, env, entry, words,
                                                         tmp_path, monkeypatch):
    ssp = write_ssp(tmp_path / "big.ssp", system, ssv)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    parse = ssp_import._parse
    parsed = []
    monkeypatch.setattr(ssp_import, "_parse", lambda data, label: parsed.append(label) or parse(data, label))
    with pytest.raises(InputError) as refused:
        ssp_import.import_ssp(ssp)
    assert not any(entry in label for label in parsed), f"{entry} was parsed into a tree"
    for word in [str(ssp), entry, *words]:
        assert word in str(refused.value), (word, str(refused.value))


@pytest.mark.parametrize("case,system,ssv,env,entry,words", SSP_CASES, ids=[c[0] for c in SSP_CASES])
def test_ssp_xml_over_a_limit_is_one_line(case, system, ssv, env, entry, words, tmp_path):
    outside = bystanders(tmp_path)
    ssp = write_ssp(tmp_path / "big.ssp", system, ssv)
    done = cosim("run", str(ssp), "--out", str(tmp_path / "out"), env=env)
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, str(ssp), entry, *words)
    assert not (tmp_path / "out").exists()
    outside.assert_unchanged()


# --- peak memory of refusals ------------------------------------------------------------------

_PROBE = """
import json, sys
from cosim.errors import InputError
from {module} import {function}


def kib(field):
    for line in open("/proc/self/status"):
        if line.startswith(field):
            return int(line.split()[1])


args = json.loads(sys.argv[1])
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")  # the peak (VmHWM) starts again from the memory resident now
before = kib("VmRSS:")
try:
    {function}(*args)
    error = None
except InputError as err:
    error = str(err)
print(json.dumps({{"increase": (kib("VmHWM:") - before) * 1024, "error": error}}))
"""


def peak_of_refusal(module: str, function: str, *args: str, env: dict | None = None) -> tuple[int, str]:
    """(a fresh process's peak resident memory while ``module.function(*args)`` runs, less
    its resident memory before (Linux: VmHWM reset by /proc/self/clear_refs, VmRSS) [bytes];
    the InputError's message); fails if nothing was refused."""
    import os
    done = subprocess.run([sys.executable, "-c", _PROBE.format(module=module, function=function),
                           json.dumps(args)], capture_output=True, text=True, timeout=300,
                          env={**os.environ, **(env or {})}, cwd=Path(__file__).parent.parent)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["error"] is not None, "nothing was refused"
    return report["increase"], report["error"]


def fifty_mb(element: str) -> list[str]:
    """50 MB of ``element`` repeated, in 1 MB chunks (highly compressible)."""
    block = element * (MiB // len(element))
    return [block] * 50


def test_refusing_a_50_mb_description_stays_under_the_memory_bound(tmp_path):
    head, tail = fmi_description("@").split("@")
    fmu = write_fmu(tmp_path / "big.fmu", chunks=[head, "<ModelVariables>",
                                                  *fifty_mb('<ScalarVariable name="v" valueReference="1"/>'),
                                                  "</ModelVariables>", tail])
    assert fmu.stat().st_size < MiB  # a small file
    increase, error = peak_of_refusal("cosim.fmu_info", "read_fmu", str(fmu))
    assert "COSIM_MAX_XML_ELEMENTS" in error, error
    assert increase < REFUSAL_MEMORY, increase


def test_refusing_a_50_mb_description_by_its_bytes_stays_under_the_memory_bound(tmp_path):
    head, tail = fmi_description("@").split("@")
    fmu = write_fmu(tmp_path / "big.fmu", chunks=[head, *fifty_mb(" "), tail])
    increase, error = peak_of_refusal("cosim.fmu_info", "read_fmu", str(fmu),
                                      env={"COSIM_MAX_XML_BYTES": str(16 * MiB)})
    assert "COSIM_MAX_XML_BYTES" in error, error
    assert increase < REFUSAL_MEMORY, increase


def test_refusing_a_50_mb_ssd_stays_under_the_memory_bound(tmp_path):
    head, tail = ssd(extra="@").split("@")
    ssp = write_ssp(tmp_path / "big.ssp", chunks=[head, "<ssd:Annotations>",
                                                  *fifty_mb('<ssc:Annotation type="x"/>'),
                                                  "</ssd:Annotations>", tail])
    increase, error = peak_of_refusal("cosim.interop.ssp_import", "import_ssp", str(ssp))
    assert "COSIM_MAX_XML_ELEMENTS" in error, error
    assert increase < REFUSAL_MEMORY, increase


# --- archives -----------------------------------------------------------------------------------

def archive_entries(path: Path, names: list[str]) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", fmi_description("<ModelVariables/>"))
        for name in names:
            z.writestr(name, b"")
    return path


# (id, entry names, words)
ARCHIVE_CASES = [
    ("path one level too deep", ["a/" * 64 + "f"], ["65 levels", "limit of 64", "COSIM_MAX_EXTRACT_DEPTH"]),
    ("path of 5000 levels", ["a/" * 4999 + "f"], ["5000 levels", "limit of 64", "COSIM_MAX_EXTRACT_DEPTH"]),
    ("6000 files in folders of their own", [f"d{k}/f" for k in range(6000)],
     ["the folders their paths imply", "limit of 10000", "COSIM_MAX_EXTRACT_ENTRIES"]),
    ("200 files under 60 folders each", [f"r{k}/" + "d/" * 59 + "f" for k in range(200)],
     ["the folders their paths imply", "limit of 10000", "COSIM_MAX_EXTRACT_ENTRIES"]),
    ("a central directory of 11 MB", [f"{k:05d}" + "n" * 2700 for k in range(4000)],
     ["central directory declares", "1024 bytes for each of the limit of 10000 entries",
      "COSIM_MAX_EXTRACT_ENTRIES"]),
]


@pytest.mark.parametrize("case,names,words", ARCHIVE_CASES, ids=[c[0] for c in ARCHIVE_CASES])
def test_archive_depth_and_folders_are_one_line(case, names, words, tmp_path):
    fmu = archive_entries(tmp_path / "many.fmu", names)
    done = cosim("info", str(fmu))
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, str(fmu), *words)


def test_refusing_a_deep_entry_path_stays_under_the_memory_bound(tmp_path):
    fmu = archive_entries(tmp_path / "deep.fmu", ["a/" * 20000 + "f"])
    increase, error = peak_of_refusal("cosim.fmu_archive", "check_archive", str(fmu))
    assert "20001 levels" in error and "COSIM_MAX_EXTRACT_DEPTH" in error, error
    assert increase < REFUSAL_MEMORY, increase


# --- SSD nesting ----------------------------------------------------------------------------------

def deep_ssd(levels: int, binding: str = "") -> str:
    """A system with ``levels`` nested sub-systems s0/s1/..., component c at the bottom."""
    opening = "".join(f'<ssd:System name="s{k}"><ssd:Elements>' for k in range(levels))
    closing = "</ssd:Elements></ssd:System>" * levels
    return (f'<?xml version="1.0"?>\n<ssd:SystemStructureDescription xmlns:ssd="{SSD_NS}" '
            f'xmlns:ssv="{SSV_NS}" name="d" version="1.0"><ssd:System name="top">{binding}'
            f'<ssd:Elements>{opening}<ssd:Component name="c" source="x.fmu"/>{closing}'
            f'</ssd:Elements></ssd:System></ssd:SystemStructureDescription>\n')


def test_2000_nesting_levels_are_one_line(tmp_path):
    (tmp_path / "x.fmu").write_bytes(b"")
    path = tmp_path / "deep.ssd"
    path.write_text(deep_ssd(2000))
    done = cosim("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    assert "RecursionError" not in done.stderr
    one_error_line(done.stderr, str(path), "nested 257 levels deep", "COSIM_MAX_XML_DEPTH")


def test_2000_nesting_levels_import_without_recursion_when_the_limit_allows(tmp_path, monkeypatch):
    """Raising the depth limit is enough: the flattening itself has no depth limit of its own
    (no recursion), and a binding at the top reaches the bottom component."""
    monkeypatch.setenv("COSIM_MAX_XML_DEPTH", "10000")
    (tmp_path / "x.fmu").write_bytes(b"")
    prefix = ".".join(f"s{k}" for k in range(2000))
    binding = (f'<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
               f'<ssv:ParameterSet version="1.0" name="p"><ssv:Parameters><ssv:Parameter '
               f'name="{prefix}.c.k"><ssv:Real value="3.5"/></ssv:Parameter></ssv:Parameters>'
               f'</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>'
               f'</ssd:ParameterBindings>')
    path = tmp_path / "deep.ssd"
    path.write_text(deep_ssd(2000, binding))
    scenario = ssp_import.import_ssp(path)
    (inst,) = scenario.instances
    assert inst.name == "__".join(f"s{k}" for k in range(2000)) + "__c"
    assert inst.parameters == {"k": 3.5}


# --- sweep designs ------------------------------------------------------------------------------------

GRID = '{{ grid = {{ start = 0.0, stop = 1.0, num = {} }} }}'
# (id, top-level keys, factors, words)
SWEEP_CASES = [
    ("10^9 samples", "seed = 1\nsamples = 1000000000\n",
     '"reference.A" = { random = { low = 0.5, high = 1.0 } }',
     ["the design has 1000000000 runs", "reference.A: 1000000000", "limit of 1000000 runs",
      "COSIM_MAX_SWEEP_RUNS"]),
    ("1000^3 product", "",
     "\n".join(f'"{n}" = {GRID.format(1000)}' for n in ("reference.A", "reference.omega", "controller.k1")),
     ["the design has 1000000000 runs", "1000 x 1000 x 1000", "reference.A: 1000",
      "reference.omega: 1000", "controller.k1: 1000", "COSIM_MAX_SWEEP_RUNS"]),
    ("a grid of 10^9 points", "", f'"reference.A" = {GRID.format(10**9)}',
     ["factor 'reference.A'", "grid num = 1000000000", "limit of 1000000 runs", "COSIM_MAX_SWEEP_RUNS"]),
    ("a 10^3 x 10^3 product over a limit of 10^5", "",
     "\n".join(f'"{n}" = {GRID.format(1000)}' for n in ("reference.A", "reference.omega")),
     ["the design has 1000000 runs", "1000 x 1000", "limit of 100000 runs", "COSIM_MAX_SWEEP_RUNS"]),
]


def sweep_file(tmp_path: Path, top: str, factors: str) -> Path:
    path = tmp_path / "huge.toml"
    path.write_text(f'scenario = "rip_state_feedback"\nout = "{tmp_path / "out"}"\n{top}'
                    f'[experiment]\nstop_time = 0.1\n[factors]\n{factors}\n')
    return path


@pytest.mark.parametrize("case,top,factors,words", SWEEP_CASES, ids=[c[0] for c in SWEEP_CASES])
def test_sweep_design_too_large_is_refused_before_it_is_built(case, top, factors, words, tmp_path,
                                                              fmu_dir):
    path = sweep_file(tmp_path, top, factors)
    env = {"COSIM_MAX_SWEEP_RUNS": "100000"} if "10^5" in case else {}
    increase, error = peak_of_refusal("cosim.sweep_file", "load", str(path), str(fmu_dir), env=env)
    for word in [str(path), *words]:
        assert word in error, (word, error)
    assert increase < REFUSAL_MEMORY, increase
    assert not (tmp_path / "out").exists()


def test_sweep_design_too_large_is_one_line(tmp_path, fmu_dir):
    top, factors, words = SWEEP_CASES[1][1:]
    path = sweep_file(tmp_path, top, factors)
    done = cosim("sweep", str(path), "--fmu-dir", str(fmu_dir))
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, str(path), *words)
    assert not (tmp_path / "out").exists()


# --- instance names ---------------------------------------------------------------------------------

# (id, the name as a TOML basic string's content, words)
NAME_CASES = [
    ("newline", r"plant\nx", ["'plant\\nx'", "U+000A"]),
    ("carriage return", r"plant\rx", ["'plant\\rx'", "U+000D"]),
    ("tab", r"plant\tx", ["'plant\\tx'", "U+0009"]),
    ("NUL", r"plant\u0000x", ["U+0000"]),
    ("DEL", r"plant\u007fx", ["U+007F"]),
    ("line separator", r"plant\u2028x", ["U+2028"]),
    ("zero-width space", r"plant\u200bx", ["U+200B"]),
    ("unit bracket", "plant [1]", ["'plant [1]'", "contains ' ['"]),
    ("dot", "plant.x", ["'plant.x'", "contains '.'"]),
    ("empty", "", ["''", "is empty"]),
]


def name_scenario(tmp_path: Path, name: str, fmu: Path) -> Path:
    path = tmp_path / "names.toml"
    path.write_text(f'[experiment]\nstop_time = 0.01\nstep = 0.001\n[instances."{name}"]\n'
                    f'fmu = "{fmu}"\n')
    return path


@pytest.mark.parametrize("case,name,words", NAME_CASES, ids=[c[0] for c in NAME_CASES])
def test_instance_name_the_results_cannot_carry_is_one_line(case, name, words, tmp_path, fmu_paths):
    path = name_scenario(tmp_path, name, fmu_paths["Sine"])
    done = cosim("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, str(path), "instance name", "printable", *words)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("case,name,words", NAME_CASES[:3], ids=[c[0] for c in NAME_CASES[:3]])
def test_ssp_component_name_the_results_cannot_carry_is_one_line(case, name, words, tmp_path):
    (tmp_path / "x.fmu").write_bytes(b"")
    path = tmp_path / "names.ssd"
    escaped = name.replace(r"\n", "&#10;").replace(r"\r", "&#13;").replace(r"\t", "&#9;")
    path.write_text(deep_ssd(0).replace('name="c"', f'name="{escaped}"'))
    done = cosim("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, str(path), "instance name", "printable", *words)


def test_a_name_with_comma_space_and_accents_round_trips(tmp_path, fmu_paths):
    """What is allowed is carried: the CSV header and run.json give the name back."""
    from cosim.results import load_results
    name = 'Sine, "left" é'
    path = name_scenario(tmp_path, name.replace('"', '\\"'), fmu_paths["Sine"])
    done = cosim("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 0, done.stderr
    result = load_results(tmp_path / "out")
    assert len(result.data) == 11
    assert any(column.startswith(f"{name}.") for column in result.data.dtype.names)
    assert [i["name"] for i in result.metadata["scenario"]["instances"]] == [name]
