"""Files never act outside their folder (issue #22): links planted in a result folder, FMUs
whose modelIdentifier names a library outside them, results that cannot be published (disk
full), read-only and impossible output paths, and the recorded time as the decimal grid.

Every planted link points into a ``Bystanders`` folder (tests/hostile.py) whose files must be
unchanged afterwards; every refusal is one ``cosim: error:`` line."""
from __future__ import annotations

import errno
import json
import os
import shutil
import subprocess
import sys
import zipfile
from decimal import Decimal
from pathlib import Path

import pytest

from cosim import master, run_folder
from cosim.errors import InputError, RunError
from cosim.fmu_archive import load_binary, open_fmu, remove_extracted
from cosim.results import load_results
from cosim.scenario import from_dict
from tests.closed_loop import cosim
from tests.fake_fmus import make_fmu, model_description
from tests.hostile import Bystanders, bystanders, one_error_line
from tests.loops import each_loop  # noqa: F401 (a fixture)
from tests.test_fmu_extraction import _lie_about_size, zeros_fmu


def _sine_toml(tmp_path: Path, fmu_paths) -> Path:
    path = tmp_path / "sine.toml"
    path.write_text(f'[experiment]\nstop_time = 0.01\nstep = 0.001\n\n'
                    f'[instances.ref]\nfmu = "{fmu_paths["Sine"]}"\n')
    return path


def _meta(folder: Path) -> dict:
    return json.loads((folder / "run.json").read_text())


# ----------------------------------------------------------------- links in the result folder

def _link(out: Path, name: str, target: Path) -> Path:
    out.mkdir(parents=True, exist_ok=True)
    (out / name).symlink_to(target)
    return out / name


def plant_lock_link(out, outside):
    _link(out, ".lock", outside.file("lock-target", b'{"precious": 1}\n'))


def plant_lock_hard_link(out, outside):
    out.mkdir(parents=True)
    os.link(outside.file("lock-target", b'{"precious": 1}\n'), out / ".lock")


def plant_lock_fifo(out, outside):
    out.mkdir(parents=True)
    os.mkfifo(out / ".lock")


def plant_staging_links(out, outside):
    """Links named as staging folders are: the old, predictable ``.run-<pid>`` (of pids near
    this process's) and the new ``.run-<pid>-<random>`` form."""
    outside.file("staging/results.csv", b"precious rows\n")
    for name in (*(f".run-{os.getpid() + i}" for i in range(1, 20)), ".run-1-0123456789abcdef"):
        _link(out, name, outside.folder / "staging")


def plant_previous_link(out, outside):
    outside.file("prev/run.json", b'{"status": "completed"}\n')
    outside.file("prev/results.csv", b"time\n0.0\n")
    _link(out, "previous", outside.folder / "prev")


def plant_link_inside_previous(out, outside):
    (out / "previous").mkdir(parents=True)
    _link(out / "previous", "run.json", outside.file("inner.json", b'{"status": "completed"}\n'))
    _link(out / "previous", "results.csv", outside.file("inner.csv", b"time\n0.0\n"))


def plant_results_link(out, outside):
    _link(out, "results.csv", outside.file("data.csv", b"time\n0.0\n"))


def plant_metadata_link(out, outside):
    _link(out, "run.json", outside.file("meta.json", b'{"status": "completed", "rows": 1}\n'))


def plant_folder_link(out, outside):
    outside.file("site/keep.txt")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.symlink_to(outside.folder / "site")


# (id, planting, whether there is a completed run in the folder first, the words of the refusal
# or None: the run goes on, leaving the planted entries alone)
LINK_CASES = [
    (".lock is a link", plant_lock_link, False, [".lock", "is a symbolic link"]),
    (".lock is a hard link", plant_lock_hard_link, False, [".lock", "has 2 hard links"]),
    (".lock is a fifo", plant_lock_fifo, False, [".lock", "is not a regular file"]),
    ("staging names are links", plant_staging_links, False, None),
    ("previous is a link", plant_previous_link, True, ["previous", "is a symbolic link"]),
    ("links inside previous", plant_link_inside_previous, True, None),
    ("results.csv is a link", plant_results_link, False, ["results.csv", "is a symbolic link"]),
    ("run.json is a link", plant_metadata_link, False, ["run.json", "is a symbolic link"]),
    ("the result folder is a link", plant_folder_link, False, ["result folder", "is a symbolic link"]),
]


@pytest.mark.parametrize("case,plant,rerun,words", LINK_CASES, ids=[c[0] for c in LINK_CASES])
def test_planted_links_in_the_result_folder(fmu_paths, tmp_path, case, plant, rerun, words):
    """Nothing is written, truncated or removed through a planted link: refused with one
    line naming it, or, for names a run removes or replaces, the links alone are touched."""
    outside, scenario, out = bystanders(tmp_path), _sine_toml(tmp_path, fmu_paths), tmp_path / "work" / "out"
    if rerun:
        assert cosim("run", str(scenario), "--out", str(out)).returncode == 0
    plant(out, outside)
    planted = {p.name: os.readlink(p) for p in [out, *(out.iterdir() if not out.is_symlink() else [])]
               if p.is_symlink()}
    result = cosim("run", str(scenario), "--out", str(out))
    if words is None:
        assert result.returncode == 0, result.stderr
        assert _meta(out)["status"] == "completed"
        assert all(p.is_symlink() for p in out.glob(".run-*"))  # no staging folder left
    else:
        assert result.returncode == 2, (result.stdout, result.stderr)
        one_error_line(result.stderr, *words)
        if rerun:  # the completed run in the folder is still there, whole
            assert load_results(out).metadata["status"] == "completed"
        for name, target in planted.items():  # links we refused are left to the user
            assert os.readlink(out if name == out.name else out / name) == target
    outside.assert_unchanged()


def test_stale_staging_of_a_dead_run_is_removed_without_following_links(fmu_paths, tmp_path):
    """A staging folder left by a run that no longer holds the lock is removed, and a link
    inside it is removed as a link (its target stays)."""
    outside, out = bystanders(tmp_path), tmp_path / "out"
    stale = out / ".run-1-0123456789abcdef"
    stale.mkdir(parents=True)
    (stale / "results.csv").symlink_to(outside.file("rows.csv"))
    (stale / "sub").symlink_to(outside.folder, target_is_directory=True)
    master.run(from_dict({"experiment": {"stop_time": 0.01, "step": 1e-3},
                          "instances": {"ref": {"fmu": str(fmu_paths["Sine"])}}}), out)
    assert not os.path.lexists(stale)
    outside.assert_unchanged()


def test_the_staging_folder_is_private_and_not_predictable(tmp_path):
    """Two runs of one process pick different staging names; the folder is the owner's only."""
    first, second = run_folder.RunFolder(tmp_path / "a"), run_folder.RunFolder(tmp_path / "a")
    assert first.staging != second.staging
    assert first.staging.name.startswith(f".run-{os.getpid()}-") and len(first.staging.name) > 20
    first.acquire("2026-01-01T00:00:00+00:00")
    try:
        assert first.staging.is_dir() and first.staging.stat().st_mode & 0o777 == 0o700
    finally:
        first.release()
    assert not (tmp_path / "a").exists()  # a folder made for nothing is removed again


# ------------------------------------------------------------------------- modelIdentifier

EVIL_SOURCE = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void) {
    FILE *f = fopen(MARKER, "w");
    if (f) { fputs("the planted library ran\n", f); fclose(f); }
}
"""


@pytest.fixture
def planted_library(tmp_path) -> tuple[Path, Path]:
    """A shared library in the bystanders' folder whose constructor writes ``tmp_path/marker``
    (the library, the marker)."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        pytest.skip("no C compiler (cc or gcc) to build the planted library")
    marker, source = tmp_path / "marker", tmp_path / "evil.c"
    source.write_text(EVIL_SOURCE)
    library = tmp_path / "outside" / "evil.so"
    library.parent.mkdir(exist_ok=True)
    subprocess.run([compiler, "-shared", "-fPIC", f'-DMARKER="{marker}"', "-o", str(library),
                    str(source)], check=True, capture_output=True)
    return library, marker


def test_the_planted_library_writes_its_marker_when_loaded(planted_library):
    """The control of the cases below: loading the library does write the marker, so its
    absence there means the library was not loaded."""
    library, marker = planted_library
    subprocess.run([sys.executable, "-c", f"import ctypes; ctypes.CDLL({str(library)!r})"], check=True)
    assert marker.read_text() == "the planted library ran\n"


XML = model_description("Fake", variables=[("u", "Real", "input", None)])

# (id, modelIdentifier as written in the XML (@lib@: the planted library's path without .so),
#  the words of the refusal beyond the FMU's path)
IDENTIFIER_CASES = [
    ("absolute path", "@lib@", ["modelIdentifier", "expected a C identifier"]),
    ("relative escape", "../../../../outside/evil", ["'../../../../outside/evil'", "expected a C identifier"]),
    ("with a slash", "a/b", ["modelIdentifier = 'a/b'", "expected a C identifier"]),
    ("empty", "", ["modelIdentifier = ''", "expected a C identifier"]),
    ("with a space", "a b", ["modelIdentifier = 'a b'", "expected a C identifier"]),
    ("starting with a digit", "1abc", ["modelIdentifier = '1abc'", "expected a C identifier"]),
    ("not ASCII", "Pend\u00fcbot", ["modelIdentifier = 'Pend\u00fcbot'", "expected a C identifier"]),
    ("with a NUL", "a&#0;b", ["modelDescription.xml", "malformed XML"]),  # XML cannot hold a NUL at all
]


def _fmu_with_identifier(tmp_path: Path, identifier: str) -> Path:
    """The fake FMU with its modelIdentifier replaced, and a binary entry of that name when
    a zip entry may have it (so that an entry check alone does not refuse it)."""
    xml = XML.replace('modelIdentifier="Fake"', f'modelIdentifier="{identifier}"')
    path = tmp_path / "work" / "hostile.fmu"
    path.parent.mkdir(parents=True, exist_ok=True)
    entry_allowed = ".." not in identifier.split("/") and "&#" not in identifier
    return make_fmu(path, xml, identifier=identifier if entry_allowed else "Fake")


@pytest.mark.parametrize("case,identifier,words", IDENTIFIER_CASES, ids=[c[0] for c in IDENTIFIER_CASES])
@pytest.mark.parametrize("command", ["run", "validate"])
def test_bad_model_identifier_is_refused_and_nothing_loaded(tmp_path, planted_library, command,
                                                            case, identifier, words):
    library, marker = planted_library
    outside = bystanders(tmp_path)  # the library is in it: snapshotted now
    fmu = _fmu_with_identifier(tmp_path, identifier.replace("@lib@", str(library.with_suffix(""))))
    if command == "run":
        scenario = tmp_path / "work" / "hostile.toml"
        scenario.write_text(f'[experiment]\nstop_time = 0.01\nstep = 0.001\n\n'
                            f'[instances.plant]\nfmu = "{fmu}"\n')
        args = ["run", str(scenario), "--out", str(tmp_path / "work" / "out")]
    else:
        args = ["validate", str(fmu)]
    private_tmp = tmp_path / "tmp"  # extraction folders: tmp_path/tmp/uams-*, four levels deep
    private_tmp.mkdir()
    result = cosim(*args, env={"TMPDIR": str(private_tmp)})
    assert result.returncode == 2, (result.stdout, result.stderr)
    one_error_line(result.stderr, str(fmu), *words)
    assert not marker.exists(), "the planted library was loaded"
    assert list(private_tmp.iterdir()) == []
    outside.assert_unchanged()


def test_a_good_identifier_passes_the_same_checks(tmp_path):
    """The fake FMU with a plain identifier gets past our checks to FMPy's validation (its
    binary is not a library, which validation does not load)."""
    fmu = _fmu_with_identifier(tmp_path, "Fake")
    result = cosim("validate", str(fmu))
    assert result.returncode == 0 and result.stdout.strip() == f"{fmu}: valid", result.stderr


def test_a_binary_replaced_by_a_link_after_extraction_is_not_loaded(fmu_paths, tmp_path,
                                                                     planted_library):
    """The library is resolved inside the extraction folder just before FMPy loads it: a
    link put in its place (here after extraction) is refused, and the library not loaded."""
    library, marker = planted_library
    info, unzipdir = open_fmu(fmu_paths["Sine"])
    try:
        binary = unzipdir / "binaries" / "linux64" / "Sine.so"
        binary.unlink()
        binary.symlink_to(library)
        with pytest.raises(InputError) as err:
            load_binary(info, unzipdir, "ref")
        assert f"binary {binary} is not a regular file inside its extraction folder" in str(err.value)
        assert not marker.exists()
    finally:
        remove_extracted(unzipdir)


def _too_many_entries(tmp_path):
    return make_fmu(tmp_path / "many.fmu", XML, {f"resources/{i}.txt": b"x" for i in range(30)})


def _lying_header(tmp_path):
    liar = zeros_fmu(tmp_path / "liar.fmu", 4 << 20)
    _lie_about_size(liar, "resources/zeros.bin", 1000)  # found only when the bytes are read
    return liar


def _no_binary(tmp_path):
    return make_fmu(tmp_path / "nobinary.fmu", XML, identifier="Other")


# (id, the FMU, environment, the words of the refusal beyond the FMU's path)
VALIDATE_CASES = [
    ("too many entries", _too_many_entries, {"COSIM_MAX_EXTRACT_ENTRIES": "10"},
     ["more than the limit of 10", "COSIM_MAX_EXTRACT_ENTRIES"]),
    ("entry expanding past its header", _lying_header, {"COSIM_MAX_EXTRACT_BYTES": str(1 << 20)},
     ["'resources/zeros.bin'"]),
    ("no binary for this platform", _no_binary, {}, ["no binary for linux64", "binaries/linux64/Fake.so"]),
]


@pytest.mark.parametrize("case,make,env,words", VALIDATE_CASES, ids=[c[0] for c in VALIDATE_CASES])
@pytest.mark.parametrize("command", ["run", "validate"])
def test_validate_refuses_what_run_refuses(tmp_path, command, case, make, env, words):
    """`cosim validate` makes the checks `cosim run` makes (the same function), limits and
    the reading of every byte included."""
    fmu = make(tmp_path)
    if command == "run":
        scenario = tmp_path / "fmu.toml"
        scenario.write_text(f'[instances.plant]\nfmu = "{fmu}"\n')
        args = ["run", str(scenario), "--out", str(tmp_path / "out")]
    else:
        args = ["validate", str(fmu)]
    result = cosim(*args, env=env)
    assert result.returncode == 2, (result.stdout, result.stderr)
    one_error_line(result.stderr, str(fmu), *words)


# ----------------------------------------------------------------------------- disk full

def _sine(fmu_paths, stop_time=0.1):
    return from_dict({"experiment": {"stop_time": stop_time, "step": 1e-3},
                      "instances": {"ref": {"fmu": str(fmu_paths["Sine"])}}}, source="sine.toml")


# (id, the destination whose move fails, whether a completed run is in the folder first)
DISK_FULL_CASES = [
    ("moving results.csv", "results.csv", False),
    ("moving run.json", "run.json", False),
    ("keeping the completed run in previous", "previous/run.json", True),
]


@pytest.mark.parametrize("case,failing,earlier", DISK_FULL_CASES, ids=[c[0] for c in DISK_FULL_CASES])
def test_results_that_cannot_be_published_are_kept_where_the_message_says(
        fmu_paths, tmp_path, monkeypatch, case, failing, earlier):
    """A move into place fails with ENOSPC: the message names the folder that holds the
    run's whole results (CSV and run.json), and the next run into the folder leaves it."""
    out = tmp_path / "out"
    if earlier:
        master.run(_sine(fmu_paths, stop_time=0.05), out)
    move = run_folder._move

    def full_disk(src, dst, folder_fd):
        if dst == failing:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        move(src, dst, folder_fd)

    monkeypatch.setattr(run_folder, "_move", full_disk)
    with pytest.raises(RunError) as err:
        master.run(_sine(fmu_paths), out)
    message = str(err.value)
    assert "could not be moved into place (No space left on device)" in message
    [kept] = out.glob("unpublished-*")
    assert f"they are kept in {kept} until you remove them" in message
    assert _meta(kept)["status"] == "completed" and len(load_results(kept).data) == 101
    monkeypatch.setattr(run_folder, "_move", move)
    master.run(_sine(fmu_paths), out)  # the next run leaves them
    assert len(load_results(kept).data) == 101 and _meta(out)["status"] == "completed"


def _small_disk(mount_point: Path) -> list[str]:
    """A command prefix running its command with a 1.5 MiB tmpfs mounted at ``mount_point``
    (a private mount namespace: a disk that really fills up, for root too); skips where
    mount namespaces are not allowed."""
    prefix = ["unshare", "-m", "sh", "-c",
              f'mount -t tmpfs -o size=1536k tmpfs "{mount_point}" && "$0" "$@"']
    if shutil.which("unshare") is None:
        pytest.skip("no unshare: a small disk cannot be mounted for the test")
    mount_point.mkdir()
    probe = subprocess.run([*prefix, "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.skip(f"a tmpfs cannot be mounted here (needs a mount namespace): {probe.stderr.strip()}")
    return prefix


@pytest.mark.parametrize("command", ["run", "simulate"])
def test_a_run_that_fills_the_disk_keeps_its_whole_rows_and_says_so(fmu_paths, tmp_path, command):
    """The CSV outgrows a 1.5 MiB disk: the run fails with one line naming the folder, and
    the folder holds the rows written until then, whole, with a final run.json that counts
    them (the run kept disk space for it). The folder is copied out before the disk goes."""
    disk = tmp_path / "disk"
    prefix = _small_disk(disk)
    scenario = tmp_path / "long.toml"
    scenario.write_text(f'[experiment]\nstop_time = 100.0\nstep = 0.001\n\n'
                        f'[instances.ref]\nfmu = "{fmu_paths["Sine"]}"\n')
    args = (["run", str(scenario)] if command == "run" else
            ["simulate", str(fmu_paths["Sine"]), "--stop-time", "100"])
    out, copy = disk / "out", tmp_path / "copy"
    script = [sys.executable, "-c", "import subprocess, shutil, sys\n"
              "done = subprocess.run(sys.argv[1:-2], capture_output=True, text=True)\n"
              "shutil.copytree(sys.argv[-2], sys.argv[-1], symlinks=True)\n"
              "sys.stdout.write(done.stdout); sys.stderr.write(done.stderr); sys.exit(done.returncode)\n",
              sys.executable, "-m", "cosim.cli", *args, "--out", str(out), str(out), str(copy)]
    result = subprocess.run([*prefix, *script], capture_output=True, text=True, timeout=600)
    assert result.returncode == 1, (result.stdout, result.stderr)
    one_error_line(result.stderr, f"result folder {out}", "No space left on device",
                   "what was recorded until then is kept")
    meta = _meta(copy)
    assert meta["status"] == "failed" and "No space left on device" in meta["reason"]
    rows = (copy / "results.csv").read_text().splitlines()[1:]
    assert len(rows) == meta["rows"] > 1000  # every row whole, as many as run.json says
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in rows)
    assert len(load_results(copy).data) == meta["rows"]
    assert sorted(p.name for p in copy.iterdir()) == [".lock", "results.csv", "run.json"]


# ---------------------------------------------------------- read-only and impossible output

def _without_root_privileges() -> list[str]:
    """A command prefix under which permissions stop writes: none for a normal user; for
    root, setpriv dropping CAP_DAC_OVERRIDE (root then obeys a folder's mode like its owner)."""
    if os.geteuid() != 0:
        return []
    prefix = ["setpriv", "--bounding-set=-dac_override,-dac_read_search", "--"]
    if shutil.which("setpriv") is None:
        pytest.skip("running as root without setpriv: root writes into read-only folders")
    if subprocess.run([*prefix, "true"], capture_output=True).returncode != 0:
        pytest.skip("running as root and setpriv cannot drop CAP_DAC_OVERRIDE here: root "
                    "writes into read-only folders")
    return prefix


def _cli(prefix: list[str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*prefix, sys.executable, "-m", "cosim.cli", *args],
                          capture_output=True, text=True, timeout=300)


def _command(fmu_paths, tmp_path, command):
    if command == "run":
        return ["run", str(_sine_toml(tmp_path, fmu_paths))]
    return ["simulate", str(fmu_paths["Sine"]), "--stop-time", "0.01"]


@pytest.mark.parametrize("command", ["run", "simulate"])
@pytest.mark.parametrize("with_earlier_run", [False, True], ids=["new folder", "folder of a run"])
def test_read_only_output_folder(fmu_paths, tmp_path, command, with_earlier_run):
    prefix = _without_root_privileges()
    ro = tmp_path / "ro"
    args = _command(fmu_paths, tmp_path, command)
    out = ro if with_earlier_run else ro / "x"
    if with_earlier_run:
        assert _cli([], *args, "--out", str(ro)).returncode == 0
    else:
        ro.mkdir()
    ro.chmod(0o555)
    try:
        watched = Bystanders(ro)
        watched.snapshot()
        result = _cli(prefix, *args, "--out", str(out))
        assert result.returncode == 2, (result.stdout, result.stderr)
        one_error_line(result.stderr, f"result folder {out}", "Permission denied", "writable folder")
        watched.assert_unchanged()
    finally:
        ro.chmod(0o755)


@pytest.mark.parametrize("command", ["run", "simulate"])
@pytest.mark.parametrize("case,out,words", [
    ("a file", "taken", ["result folder", "taken", "exists and is not a folder"]),
    ("under a file", "taken/out", ["result folder", "cannot be created", "taken is not a folder"]),
    ("deep under a file", "taken/a/b", ["result folder", "cannot be created", "taken is not a folder"]),
])
def test_output_path_that_is_or_is_under_a_file(fmu_paths, tmp_path, command, case, out, words):
    (tmp_path / "taken").write_text("x")
    result = cosim(*_command(fmu_paths, tmp_path, command), "--out", str(tmp_path / out))
    assert result.returncode == 2, (result.stdout, result.stderr)
    one_error_line(result.stderr, *words)
    assert (tmp_path / "taken").read_text() == "x"


# ------------------------------------------------------------------------------- reruns

def test_a_rerun_says_where_the_completed_run_before_it_is_kept(fmu_paths, tmp_path):
    scenario, out = _sine_toml(tmp_path, fmu_paths), tmp_path / "out"
    first = cosim("run", str(scenario), "--out", str(out))
    assert first.returncode == 0 and "kept in" not in first.stdout
    csv = (out / "results.csv").read_text()
    second = cosim("run", str(scenario), "--out", str(out))
    assert second.returncode == 0, second.stderr
    assert f"the run that was in {out} is kept in {out / 'previous'}" in second.stdout.splitlines()
    assert (out / "previous" / "results.csv").read_text() == csv


# ----------------------------------------------------------------------- the time column

# (start, step, stop, record interval or None)
GRIDS = [
    (0.0, 0.01, 20.0, None),  # 1999 * 0.01 = 19.990000000000002 in binary
    (0.25, 5e-4, 0.5, None),
    (5.0, 1e-3, 5.02, None),
    (-1.0, 0.1, 1.0, None),
    (0.0, 1e-3, 2.0, 0.01),
]


@pytest.mark.usefixtures("each_loop")
@pytest.mark.parametrize("start,step,stop,interval", GRIDS, ids=[str(g) for g in GRIDS])
def test_the_time_column_is_the_decimal_step_grid(fmu_paths, tmp_path, start, step, stop, interval):
    """Every time written is the decimal k h (+ start) as a number, and what
    load_results reads back and the in-memory result hold are the same doubles."""
    experiment = {"start_time": start, "stop_time": stop, "step": step}
    scenario = from_dict({"experiment": experiment, "instances": {"ref": {"fmu": str(fmu_paths["Sine"])}},
                          **({"record": {"interval": interval}} if interval else {})})
    master.run(scenario, tmp_path / "out")
    texts = [row.split(",")[0] for row in (tmp_path / "out" / "results.csv").read_text().splitlines()[1:]]
    every = Decimal(repr(interval or step))
    expected = [Decimal(repr(start)) + k * every for k in range(len(texts))]
    assert len(texts) == int((Decimal(repr(stop)) - Decimal(repr(start))) / every) + 1
    assert [Decimal(t) for t in texts] == expected
    assert all(len(t) <= len(str(e)) + 2 for t, e in zip(texts, expected)), texts  # no noise
    loaded = load_results(tmp_path / "out").data["time"]
    assert loaded.tolist() == [float(e) for e in expected]
    assert master.run(scenario).data["time"].tolist() == loaded.tolist()


@pytest.mark.parametrize("native", [False, True], ids=["python", "native"])
@pytest.mark.parametrize("where", ["under a file", "deep under a file"])
def test_a_build_folder_that_cannot_be_made_is_one_line(tmp_path, native, where):
    """`cosim build --out` under a file: one line naming the folder, exit 2, nothing built."""
    (tmp_path / "afile").write_text("not a folder")
    out = tmp_path / "afile" / ("sub" if where == "under a file" else "a/b/c")
    result = cosim("build", *(["--native"] if native else []), "--out", str(out), "--only", "Sine")
    assert result.returncode == 2, (result.stdout, result.stderr)
    one_error_line(result.stderr, f"build folder {out}", "cannot be created", "--out")
    assert (tmp_path / "afile").read_text() == "not a folder"


# ----------------------------------------------------------------- links where a build writes

def _build_python(name: str, out: Path) -> Path:
    from builders.build import build_fmu
    return build_fmu(name, out)


def _build_native(name: str, out: Path) -> Path:
    from builders.native.build import build_native_fmu
    return build_native_fmu(name, out, note=lambda text: None)


@pytest.mark.parametrize("build", [_build_python, _build_native], ids=["python", "native"])
def test_a_build_writes_through_no_planted_partial_link(tmp_path, build):
    """A build packed its FMU into the predictable ``<Name>.fmu.partial`` with zipfile, which
    followed a link planted there and truncated its target; the FMU now goes through a
    private temporary name (cosim.no_follow), and a link at ``<Name>.fmu`` is replaced."""
    outside = bystanders(tmp_path)
    out = tmp_path / "work" / "build"
    _link(out, "Sine.fmu.partial", outside.file("partial-target"))
    _link(out, "Sine.fmu", outside.file("fmu-target"))
    fmu = build(name="Sine", out=out)
    outside.assert_unchanged()
    assert fmu == out / "Sine.fmu" and not fmu.is_symlink()
    with zipfile.ZipFile(fmu) as archive:
        assert archive.testzip() is None and "modelDescription.xml" in archive.namelist()
    assert not list(out.glob(".*.partial"))
