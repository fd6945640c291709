"""Bounded work on any input, continued (issue #22): TOML files within bytes, nesting and
items (cosim.safe_input), FMUs hashed and shipped without reading a huge file whole, and
variable names holding `` [`` that read back as the columns they are.

Each refusal is one ``cosim: error:`` line naming the file, the figure, the limit and its
environment variable; memory is measured (a subprocess's peak, or tracemalloc), never time.
"""
from __future__ import annotations

import hashlib
import os
import tomllib
import tracemalloc
import zipfile
from pathlib import Path
from types import SimpleNamespace

import pytest

from cosim import results, sweep
from cosim.errors import InputError
from cosim.master import run
from cosim.safe_input import InputLimits, scan_toml
from cosim.scenario import from_dict
from tests.closed_loop import cosim
from tests.foreign_fmus import build
from tests.hostile import bystanders, one_error_line
from tests.test_hostile_bounds import REFUSAL_MEMORY, peak_of_refusal

MiB = 1 << 20
SCENARIO = '[experiment]\nstop_time = 0.1\n[instances.plant]\nfmu = "x.fmu"\n'

# (id, file content, environment, words of the error line besides the file)
TOML_CASES = [
    ("over the byte limit", SCENARIO + "# " + "x" * 200 + "\n", {"COSIM_MAX_INPUT_BYTES": "100"},
     ["is 2", "more than the limit of 100 bytes", "COSIM_MAX_INPUT_BYTES"]),
    ("arrays nested 100000 deep", "a = " + "[" * 100_000 + "]" * 100_000 + "\n", {},
     ["line 1 nests a value 65 levels deep", "limit of 64 levels", "COSIM_MAX_INPUT_DEPTH"]),
    ("inline tables nested 100000 deep", "a = " + "{b = " * 100_000 + "1" + "}" * 100_000, {},
     ["65 levels deep", "COSIM_MAX_INPUT_DEPTH"]),
    ("a dotted key of 20000 parts", SCENARIO + "a" + ".a" * 19_999 + " = 1\n", {},
     ["line 5 nests a value 65 levels deep", "COSIM_MAX_INPUT_DEPTH"]),
    ("a table header of 100000 parts", "[" + ".".join(["t"] * 100_000) + "]\n", {},
     ["65 levels deep", "COSIM_MAX_INPUT_DEPTH"]),
    ("arrays nested 9 deep over a limit of 8", "a = " + "[" * 9 + "]" * 9, {"COSIM_MAX_INPUT_DEPTH": "8"},
     ["9 levels deep", "limit of 8 levels", "COSIM_MAX_INPUT_DEPTH"]),
    ("more items than the limit", SCENARIO + "v = [" + "1, " * 200 + "]\n", {"COSIM_MAX_INPUT_ITEMS": "100"},
     ["item number 101", "limit of 100 items", "COSIM_MAX_INPUT_ITEMS"]),
    ("a bad limit", SCENARIO, {"COSIM_MAX_INPUT_DEPTH": "deep"},
     ["COSIM_MAX_INPUT_DEPTH", "expected a whole number > 0"]),
]


@pytest.mark.parametrize("case,text,env,words", TOML_CASES, ids=[c[0] for c in TOML_CASES])
def test_scenario_file_over_a_limit_is_one_line(case, text, env, words, tmp_path):
    outside = bystanders(tmp_path)
    path = tmp_path / "hostile.toml"
    path.write_text(text)
    done = cosim("run", str(path), "--out", str(tmp_path / "out"), env=env)
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, *([] if case == "a bad limit" else [str(path)]), *words)
    assert not (tmp_path / "out").exists()
    outside.assert_unchanged()


@pytest.mark.parametrize("case,text,env,words", TOML_CASES[:5], ids=[c[0] for c in TOML_CASES[:5]])
def test_sweep_file_over_a_limit_is_one_line(case, text, env, words, tmp_path):
    outside = bystanders(tmp_path)
    path = tmp_path / "hostile.toml"
    path.write_text(text.replace(SCENARIO, f'scenario = "rip_state_feedback"\nout = "{tmp_path / "out"}"\n'))
    done = cosim("sweep", str(path), env=env)
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, str(path), *[w for w in words if not w.startswith(("line", "is 2"))])
    assert not (tmp_path / "out").exists()
    outside.assert_unchanged()


def test_a_fifo_as_scenario_file_is_one_line_without_waiting(tmp_path):
    path = tmp_path / "pipe.toml"
    os.mkfifo(path)  # no writer: a blocking open would wait for ever
    done = cosim("run", str(path), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    one_error_line(done.stderr, str(path), "not a regular file")


def test_refusing_a_dotted_key_of_20000_parts_stays_under_the_memory_bound(tmp_path):
    """tomllib would take about 1.5 GB for this 40 KB key (quadratic in its parts)."""
    path = tmp_path / "dotted.toml"
    path.write_text(SCENARIO + "a" + ".a" * 19_999 + " = 1\n")
    increase, error = peak_of_refusal("cosim.scenario", "load", str(path))
    assert "COSIM_MAX_INPUT_DEPTH" in error, error
    assert increase < REFUSAL_MEMORY, increase


def depth(value) -> int:
    """Levels of keys and indices to the deepest value of parsed TOML (independent of the scan)."""
    if isinstance(value, dict):
        return 1 + max((depth(v) for v in value.values()), default=0)
    if isinstance(value, list):
        return 1 + max((depth(v) for v in value), default=0)
    return 0


DEPTH_CASES = ["a = 1", "[a.b]\nc = [1]", "[[a]]\nb = {c = [[1]]}", "a.b.c = {d.e = [1, [2, {f = 1}]]}",
               "[a]\n[a.b.c]\nd = [1,\n [2,\n [3]]] # ]]]\n", "x = '''[[[{'''\n[[y.z]]\nw = 1",
               'x."q.r".s = "[[{"\ny = 1979-05-27T07:32:00.999\nz = [1.5, {a = 2}]',
               'p = """\n[[[\n"""\n[instances.plant.parameters]\nk = [[1.0, 2.0], [3.0]]']


@pytest.mark.parametrize("text", DEPTH_CASES)
def test_the_depth_scan_counts_the_levels_tomllib_builds(text):
    levels = depth(tomllib.loads(text))
    scan_toml("t", text, InputLimits(1 << 20, levels, 1000))  # passes at its depth
    with pytest.raises(InputError, match=f"{levels} levels deep"):
        scan_toml("t", text, InputLimits(1 << 20, levels - 1, 1000))


# --- FMUs hashed and shipped in bounded memory -------------------------------------------------

def test_a_large_file_is_hashed_in_chunks(tmp_path):
    path = tmp_path / "sparse.fmu"
    with open(path, "wb") as f:
        f.truncate(512 * MiB)  # sparse: cheap on disk
    tracemalloc.start()
    try:
        digest = results.sha256(path)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    zeros = hashlib.sha256()
    block = bytes(MiB)
    for _ in range(512):
        zeros.update(block)
    assert digest == zeros.hexdigest()
    assert peak < 8 * MiB, peak


def test_a_large_archive_entry_is_hashed_as_a_stream(tmp_path):
    ssp = tmp_path / "big.ssp"
    block = bytes(MiB)
    expected = hashlib.sha256()
    with zipfile.ZipFile(ssp, "w", zipfile.ZIP_DEFLATED) as z, z.open("resources/x.fmu", "w") as out:
        for _ in range(200):
            out.write(block)
            expected.update(block)
    tracemalloc.start()
    try:
        digest = results.sha256(ssp, "resources/x.fmu")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert digest == expected.hexdigest()
    assert peak < 16 * MiB, peak


def test_an_archive_entry_over_the_extraction_limit_is_not_hashed(tmp_path, monkeypatch):
    ssp = tmp_path / "big.ssp"
    with zipfile.ZipFile(ssp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("resources/x.fmu", bytes(2 * MiB))
    monkeypatch.setenv("COSIM_MAX_EXTRACT_BYTES", str(MiB))
    with pytest.raises(InputError, match="COSIM_MAX_EXTRACT_BYTES"):
        results.sha256(ssp, "resources/x.fmu")


def _sweep_of(*fmus: Path) -> SimpleNamespace:
    """What sweep.plan reads first: the base scenario's instances."""
    return SimpleNamespace(base=SimpleNamespace(instances=[
        SimpleNamespace(name=f"i{k}", fmu=fmu) for k, fmu in enumerate(fmus)]))


# (id, file size [bytes], environment, words)
SHIP_CASES = [
    ("a 10 GB file", 10 << 30, {}, ["is 10737418240 bytes", "limit of 1073741824 bytes",
                                    "COSIM_MAX_EXTRACT_BYTES", "instance i0"]),
    ("2 KB over a limit of 1 KB", 2048, {"COSIM_MAX_EXTRACT_BYTES": "1024"},
     ["is 2048 bytes", "limit of 1024 bytes", "COSIM_MAX_EXTRACT_BYTES"]),
]


@pytest.mark.parametrize("case,size,env,words", SHIP_CASES, ids=[c[0] for c in SHIP_CASES])
def test_an_fmu_too_large_to_ship_is_refused_before_it_is_read(case, size, env, words, tmp_path,
                                                               monkeypatch):
    path = tmp_path / "huge.fmu"
    with open(path, "wb") as f:
        f.truncate(size)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    tracemalloc.start()
    try:
        with pytest.raises(InputError) as refused:
            sweep.plan(_sweep_of(path))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    for word in [str(path), *words]:
        assert word in str(refused.value), (word, str(refused.value))
    assert peak < MiB, peak


def test_an_fmu_named_by_two_instances_is_read_once(tmp_path, monkeypatch):
    path = tmp_path / "small.fmu"
    path.write_bytes(b"fmu bytes")
    opened = []
    real_open = os.open
    monkeypatch.setattr(os, "open", lambda p, *a, **k: opened.append(p) or real_open(p, *a, **k))
    files = sweep._fmu_files(_sweep_of(path, path))
    assert files == {"i0": ("small.fmu", b"fmu bytes"), "i1": ("small.fmu", b"fmu bytes")}
    assert opened.count(path) == 1


# --- variable names holding ' [' ----------------------------------------------------------------

#: TypesC's outputs renamed to names FMI 2.0 allows (a normalizedString), and their laws
#: (inputs u_real 1.5, u_int 3, u_bool true; gain 2, offset_int 4; 5 steps).
RENAMED = {"y_real": ("der(x)", [6.0] * 6), "y_int": ("a[1].b", [7.0] * 6),
           "y_bool": ('say "hi", twice', [0.0] * 6), "count": ("x [weird]", [0.0, 1, 2, 3, 4, 5]),
           "positive": ("p [deg] [m]", [1.0] * 6)}


@pytest.fixture(scope="module")
def renamed_fmu(tmp_path_factory) -> Path:
    """TypesC with its outputs renamed (the C code knows them by value reference only)."""
    folder = tmp_path_factory.mktemp("renamed")
    original = build("TypesC", folder)
    renamed = folder / "Renamed.fmu"
    with zipfile.ZipFile(original) as src, zipfile.ZipFile(renamed, "w") as out:
        for info in src.infolist():
            data = src.read(info)
            if info.filename == "modelDescription.xml":
                text = data.decode()
                for old, (new, _) in RENAMED.items():
                    escaped = new.replace("&", "&amp;").replace('"', "&quot;")
                    text = text.replace(f'name="{old}"', f'name="{escaped}"')
                data = text.encode()
            out.writestr(info, data)
    return renamed


def _scenario(fmu: Path) -> dict:
    return {"experiment": {"stop_time": 0.005, "step": 1e-3},
            "instances": {"t": {"fmu": str(fmu), "parameters": {
                "u_real": 1.5, "u_int": 3, "u_bool": True, "gain": 2.0, "offset_int": 4}}}}


def _check_columns(data) -> None:
    assert set(data.dtype.names) == {"time"} | {f"t.{new}" for new, _ in RENAMED.values()}
    for new, values in RENAMED.values():
        assert list(data[f"t.{new}"]) == values, new


def test_variable_names_with_brackets_round_trip_through_cosim_run(renamed_fmu, tmp_path):
    scenario = tmp_path / "renamed.toml"
    scenario.write_text(f'[experiment]\nstop_time = 0.005\nstep = 1e-3\n[instances.t]\n'
                        f'fmu = "{renamed_fmu}"\n[instances.t.parameters]\nu_real = 1.5\n'
                        f'u_int = 3\nu_bool = true\ngain = 2.0\noffset_int = 4\n')
    out = tmp_path / "out"
    done = cosim("run", str(scenario), "--out", str(out))
    assert done.returncode == 0, done.stderr
    loaded = results.load_results(out)
    _check_columns(loaded.data)
    assert loaded.metadata["columns"][0] == "time"


def test_variable_names_with_brackets_in_memory_and_lazily_read(renamed_fmu, tmp_path):
    _check_columns(run(from_dict(_scenario(renamed_fmu), source="renamed.toml")).data)
    _check_columns(run(from_dict(_scenario(renamed_fmu), source="renamed.toml"), tmp_path / "o").data)


def test_a_header_that_is_not_the_recorded_columns_is_one_line(renamed_fmu, tmp_path):
    out = tmp_path / "out"
    run(from_dict(_scenario(renamed_fmu), source="renamed.toml"), out)
    csv_path = out / "results.csv"
    lines = csv_path.read_text().splitlines(keepends=True)
    csv_path.write_text(lines[0].replace("t.der(x)", "t.other") + "".join(lines[1:]))
    with pytest.raises(InputError) as refused:
        results.load_results(out)
    for word in [str(csv_path), "header column 2 is 't.other'", "the run recorded 't.der(x)'"]:
        assert word in str(refused.value), (word, str(refused.value))
