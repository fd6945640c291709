"""`cosim report` under hostile input: links planted where the report writes, cached runs
whose files were changed or are malformed, site and cache paths that cannot be folders, and
the progress a running scenario shows.

Every case builds the 2 s test section (tests/report_sections) inside ``work``, with
bystander files outside it that must stay as they were (tests/hostile.py)."""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

from cosim import cli
from cosim.report.cache_entry import RECORD, RECORD_LIMIT, RESULTS_LIMIT
from cosim.report.engine import build_report
from cosim.report.folders import open_folder
from cosim.report.runner import folder_name, run_scenario
from tests.closed_loop import cosim
from tests.hostile import bystanders, one_error_line

SECTIONS = Path(__file__).parent / "report_sections"
SCENARIO = str(SECTIONS / "short_loop.toml")
ENTRY = f"cache/{folder_name(SCENARIO)}"
SITE_FILES = ("index.html", "style.css", "errata.html", "tracking-range.html")


@pytest.fixture
def work(tmp_path, monkeypatch) -> Path:
    """The test's working folder, made the current folder (the report's paths are relative)."""
    folder = tmp_path / "work"
    folder.mkdir()
    monkeypatch.chdir(folder)
    return folder


def _report(fmu_dir: Path, capsys, *options: str) -> tuple[int, str, str]:
    """``cosim report`` of the test section in the current folder: exit code, stdout, stderr."""
    code = cli.main(["report", "--sections", str(SECTIONS), "--fmu-dir", str(fmu_dir),
                     "--out", "site", "--cache", "cache", *options])
    out, err = capsys.readouterr()
    return code, out, err


def _build(fmu_dir: Path):
    """The report in-process, without progress; its one scenario's run."""
    report = build_report(Path("site"), fmu_dir, Path("cache"), sections_dir=SECTIONS,
                          show_progress=False)
    assert not report.failed, [o.error for o in report.sections]
    return report.sections[0].runs[0]


def _link(at: str, target: Path) -> None:
    Path(at).parent.mkdir(parents=True, exist_ok=True)
    os.symlink(target, at)


def _no_partial_files(*folders: str) -> None:
    left = [p for f in folders for p in Path(f).rglob("*.partial")]
    assert not left, left


# --- links planted at each name the report writes ----------------------------------------

#: (where the link is planted, whether it points at the bystander file or folder, the words
#: of the refusal; None: the report replaces the link by its own file and succeeds).
PLANTED = [
    ("site", "folder", ["site folder site", "is a symbolic link", "--out"]),
    ("site/figures", "folder", ["figures folder site/figures", "is a symbolic link"]),
    ("cache", "folder", ["report cache cache", "is a symbolic link", "--cache"]),
    (ENTRY, "folder", [f"cache folder {ENTRY}", "is a symbolic link"]),
    *[(f"site/{name}", "file", None) for name in SITE_FILES],
    ("site/figures/test-short-loop-arm.svg", "file", None),
    (f"{ENTRY}/{RECORD}", "file", None),
    ("site/index.html", "new file", None),  # a dangling link: nothing may be made outside
]


@pytest.mark.parametrize("at,kind,refused", PLANTED, ids=[f"{c[0]}-{c[1]}" for c in PLANTED])
def test_a_link_planted_where_the_report_writes_is_refused_or_replaced(
        fmu_dir, tmp_path, work, capsys, at, kind, refused):
    outside = bystanders(tmp_path)
    target = {"folder": outside.folder / "dir", "file": outside.file("precious.txt"),
              "new file": outside.folder / "made-by-the-report"}[kind]
    outside.file("dir/index.html")
    outside.file("dir/report-cache.json")
    _link(at, target)
    code, out, err = _report(fmu_dir, capsys)
    if refused:
        assert code == 2, err
        one_error_line(err, *refused)
        assert Path(at).is_symlink()
    else:
        assert code == 0, err
        assert not Path(at).is_symlink() and Path(at).is_file()
        _no_partial_files("site", "cache")
    outside.assert_unchanged()


@pytest.mark.parametrize("linked,options,words", [
    ("reports", ("--out", "reports/site"), ["site folder reports/site", "reports is a symbolic link"]),
    ("build", ("--cache", "build/report/runs"), ["report cache build/report/runs",
                                                 "build is a symbolic link"]),
])
def test_a_link_on_the_way_to_the_site_or_cache_inside_the_current_folder_is_refused(
        fmu_dir, tmp_path, work, capsys, linked, options, words):
    outside = bystanders(tmp_path)
    outside.file("dir/keep.txt")
    os.symlink(outside.folder / "dir", linked)
    code, _, err = _report(fmu_dir, capsys, *options)
    assert code == 2
    one_error_line(err, *words)
    outside.assert_unchanged()


# --- cached runs whose files were changed: run again, in one line ------------------------

def _csv_digit_changed(p: Path) -> None:
    lines = p.read_text().splitlines(keepends=True)
    row = lines[50].split(",")
    row[1] = row[1][:-1] + ("1" if row[1][-1] != "1" else "2")
    lines[50] = ",".join(row)
    p.write_text("".join(lines))


def _meta_with(**changes):
    def edit(p: Path) -> None:
        p.write_text(json.dumps(json.loads(p.read_text()) | changes, indent=2))
    return edit


def _meta_without(key: str):
    def edit(p: Path) -> None:
        meta = json.loads(p.read_text())
        del meta[key]
        p.write_text(json.dumps(meta))
    return edit


def _cut(fraction: float, at_line: bool = False):
    def edit(p: Path) -> None:
        data = p.read_bytes()
        end = int(len(data) * fraction)
        if at_line:
            end = data.rindex(b"\n", 0, end) + 1
        else:  # within a row: its time and the first digit of its second value
            end = data.index(b",", data.rindex(b"\n", 0, end)) + 2
        p.write_bytes(data[:end])
    return edit


def _write(text: str | bytes):
    return lambda p: p.write_bytes(text if isinstance(text, bytes) else text.encode())


def _record_with(**changes):
    def edit(p: Path) -> None:
        p.write_text(json.dumps(json.loads(p.read_text()) | changes))
    return edit


def _record_without_sha(p: Path) -> None:
    record = json.loads(p.read_text())
    del record["files"]["results.csv"]["sha256"]
    p.write_text(json.dumps(record))


def _sparse(size: int):
    def edit(p: Path) -> None:
        with p.open("r+b") as file:
            file.truncate(size)  # a hole: no disk, and the size is known before any read
    return edit


def _fifo(p: Path) -> None:
    p.unlink()
    os.mkfifo(p)


#: (file of the cache entry, the change, words of the line saying why it runs again).
CHANGED = [
    ("results.csv", _csv_digit_changed, ["results.csv changed since the run was recorded"]),
    ("results.csv", _cut(0.5), ["results.csv changed"]),
    ("results.csv", _write(""), ["results.csv changed"]),
    ("results.csv", Path.unlink, ["results.csv is missing"]),
    ("results.csv", _sparse(RESULTS_LIMIT + 1),
     ["results.csv cannot be read", f"larger than {RESULTS_LIMIT} bytes"]),
    ("run.json", _meta_with(wall_time_s="fast"), ["run.json changed since the run was recorded"]),
    ("run.json", _write("{not json"), ["run.json changed"]),
    ("run.json", Path.unlink, ["run.json is missing"]),
    ("run.json", _fifo, ["run.json cannot be read", "not a regular file"]),
    (RECORD, Path.unlink, [f"no {RECORD}"]),
    (RECORD, _write("{"), [f"{RECORD} is not valid JSON"]),
    (RECORD, _write("[" * 60_000), [f"{RECORD} is not valid JSON"]),
    (RECORD, _write("[1]"), [f"{RECORD} is malformed"]),
    (RECORD, _record_with(key=7), [f"{RECORD} is malformed"]),
    (RECORD, _record_with(key="0" * 64), ["its key differs"]),
    (RECORD, _record_without_sha, [f"{RECORD} is malformed"]),
    (RECORD, _write(" " * (RECORD_LIMIT + 1)), [f"{RECORD} cannot be read", "larger than"]),
]


def _check_reran(fmu_dir, capsys, words) -> None:
    """The next build runs the scenario again, says why in one line, and leaves a cache
    entry whose record agrees with its files (hashed here)."""
    run = _build(fmu_dir)
    err = capsys.readouterr().err
    assert not run.reused and "Traceback" not in err
    lines = [line for line in err.splitlines() if line.startswith("cosim report: cached run")]
    assert len(lines) == 1, err
    assert lines[0].startswith(f"cosim report: cached run {ENTRY}: ") and lines[0].endswith(
        "; running short_loop again")
    for word in words:
        assert word in lines[0], (word, lines[0])
    record = json.loads((Path(ENTRY) / RECORD).read_text())
    for name in ("results.csv", "run.json"):
        data = (Path(ENTRY) / name).read_bytes()
        assert record["files"][name] == {"bytes": len(data),
                                         "sha256": hashlib.sha256(data).hexdigest()}
    assert json.loads((Path(ENTRY) / "run.json").read_text())["status"] == "completed"


@pytest.mark.parametrize("name,change,words", CHANGED,
                         ids=[f"{c[0]}-{i}" for i, c in enumerate(CHANGED)])
def test_a_changed_cache_entry_is_run_again_saying_why(fmu_dir, tmp_path, work, capsys,
                                                       name, change, words):
    _build(fmu_dir)
    assert _build(fmu_dir).reused  # the entry as it was made is reused
    capsys.readouterr()
    change(Path(ENTRY) / name)
    _check_reran(fmu_dir, capsys, words)


# --- malformed cache entries whose record agrees with them -------------------------------

def _rehash() -> None:
    """Make the record agree with the entry's files as they are now (a forged or stale
    record): then only the checks of the content can refuse the entry."""
    path = Path(ENTRY) / RECORD
    record = json.loads(path.read_text())
    for name in ("results.csv", "run.json"):
        data = (Path(ENTRY) / name).read_bytes()
        record["files"][name] = {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    path.write_text(json.dumps(record))


def _csv_edit(line: int, old: str, new: str):
    def edit(p: Path) -> None:
        lines = p.read_text().splitlines(keepends=True)
        assert old in lines[line]
        lines[line] = lines[line].replace(old, new, 1)
        p.write_text("".join(lines))
    return edit


def _csv_value(value: str):
    def edit(p: Path) -> None:
        lines = p.read_text().splitlines(keepends=True)
        row = lines[20].rstrip("\n").split(",")
        row[2] = value
        lines[20] = ",".join(row) + "\n"
        p.write_text("".join(lines))
    return edit


def _step_timing_of(value):
    def edit(p: Path) -> None:
        meta = json.loads(p.read_text())
        meta["step_timing"]["controller"]["do_step_s"] = value
        p.write_text(json.dumps(meta))
    return edit


#: (file, the change (then the record made to agree), words of the line).
MALFORMED = [
    ("run.json", _meta_with(wall_time_s="fast"), ["run.json: wall_time_s = \"fast\"", "finite"]),
    ("run.json", _meta_with(wall_time_s=float("nan")), ["wall_time_s = NaN", "finite"]),
    ("run.json", _meta_with(wall_time_s=True), ["wall_time_s = true"]),
    ("run.json", _meta_with(wall_time_s=-1.0), ["wall_time_s = -1.0", ">= 0"]),
    ("run.json", _meta_with(time_reached=[2.0]), ["time_reached = [2.0]"]),
    ("run.json", _meta_with(rows=1.5), ["rows = 1.5", "whole number"]),
    ("run.json", _meta_with(rows=-1), ["rows = -1"]),
    ("run.json", _meta_with(rows=3), ["results.csv has 201 rows; run.json says 3"]),
    ("run.json", _meta_without("time_reached"), ["run.json has no time_reached"]),
    ("run.json", _meta_without("wall_time_s"), ["run.json has no wall_time_s"]),
    ("run.json", _step_timing_of("x"), ["step_timing = "]),
    ("run.json", _meta_with(step_timing=[]), ["step_timing = []"]),
    ("run.json", _meta_with(scenario=[]), ["scenario = []"]),
    ("run.json", _meta_with(status="failed"), ["its run ended 'failed'"]),
    ("run.json", _meta_with(status=None), ["its run ended None"]),
    ("run.json", _meta_with(columns=5), ["run.json: columns = 5", "expected a list of names"]),
    ("run.json", _meta_with(columns=["time"]), ["results.csv cannot be read as a table",
                                               "the run recorded 1"]),
    ("run.json", _write("[]"), ["run.json is not a JSON object"]),
    ("run.json", _write("{not json"), ["run.json is not valid JSON"]),
    ("run.json", _write("[" * 100_000), ["run.json is not valid JSON"]),
    ("run.json", _write(b"{\xff}"), ["run.json is not valid JSON"]),
    ("results.csv", _cut(0.5), ["results.csv cannot be read as a table"]),
    ("results.csv", _cut(0.5, at_line=True), ["results.csv has ", "rows; run.json says 201"]),
    ("results.csv", _write(""), ["results.csv cannot be read as a table"]),
    ("results.csv", _csv_value("nan"), ["results.csv: column", "not a finite number"]),
    ("results.csv", _csv_value("-inf"), ["not a finite number"]),
    ("results.csv", _csv_value("abc"), ["results.csv cannot be read as a table"]),
    ("results.csv", _csv_edit(0, "time", "tyme"), ["header column 1 is 'tyme [s]'",
                                                    "the run recorded 'time'"]),
    ("results.csv", _csv_edit(0, "time", "ti\x00me"), ["results.csv"]),
]


@pytest.mark.parametrize("name,change,words", MALFORMED,
                         ids=[f"{c[0]}-{i}" for i, c in enumerate(MALFORMED)])
def test_a_malformed_cache_entry_is_run_again_saying_why(fmu_dir, tmp_path, work, capsys,
                                                         name, change, words):
    _build(fmu_dir)
    capsys.readouterr()
    change(Path(ENTRY) / name)
    _rehash()
    _check_reran(fmu_dir, capsys, words)


def test_the_cli_reruns_a_malformed_entry_with_one_line_and_no_traceback(fmu_dir, tmp_path):
    """The attack: a non-number in a cached run.json crashed the whole report."""
    work = tmp_path / "work"
    work.mkdir()
    common = ("report", "--sections", str(SECTIONS), "--fmu-dir", str(fmu_dir), "--out", "site",
              "--cache", "cache")
    assert cosim(*common, cwd=work).returncode == 0
    _meta_with(wall_time_s="fast")(work / ENTRY / "run.json")
    again = cosim(*common, cwd=work)
    assert again.returncode == 0 and "Traceback" not in again.stderr
    assert again.stderr.count("cosim report: cached run") == 1
    assert "run.json changed since the run was recorded" in again.stderr
    assert "1 ran, 0 reused" in again.stdout


# --- site and cache paths that cannot be written: one line, before anything runs ----------

def _file(path: str) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text("x")


#: (what is made first, the options, words of the error line, whether the scenario ran).
NOT_FOLDERS = [
    (lambda: _file("taken"), ("--out", "taken"), ["site folder taken", "exists and is not a folder"]),
    (lambda: _file("taken"), ("--out", "taken/site"),
     ["site folder taken/site", "taken exists and is not a folder"]),
    (lambda: _file("taken"), ("--out", "taken/a/site"), ["site folder taken/a/site", "taken"]),
    (lambda: _file("taken"), ("--cache", "taken"), ["report cache taken", "not a folder", "--cache"]),
    (lambda: _file("taken"), ("--cache", "taken/runs"), ["report cache taken/runs", "taken exists"]),
    (lambda: _file("site/figures"), (), ["figures folder site/figures", "not a folder"]),
    (lambda: _file(ENTRY), (), [f"cache folder {ENTRY}", "not a folder"]),
]


@pytest.mark.parametrize("make,options,words", NOT_FOLDERS,
                         ids=[" ".join(c[1]) or c[2][0] for c in NOT_FOLDERS])
def test_a_site_or_cache_that_cannot_be_a_folder_is_one_line_before_anything_runs(
        fmu_dir, tmp_path, work, capsys, make, options, words):
    outside = bystanders(tmp_path)
    make()
    code, out, err = _report(fmu_dir, capsys, *options)
    assert code == 2 and out == ""
    one_error_line(err, *words)
    assert "simulated" not in err  # refused before the scenario started
    outside.assert_unchanged()


def test_a_site_file_that_cannot_be_written_is_one_line(fmu_dir, tmp_path, work, capsys):
    """index.html is a folder (as root can have it): the rename over it fails at the end."""
    Path("site/index.html").mkdir(parents=True)
    code, _, err = _report(fmu_dir, capsys)
    assert code == 2
    one_error_line(err, "site folder site", "cannot write index.html")
    _no_partial_files("site")
    assert (Path(ENTRY) / RECORD).is_file()  # the run made is kept for the next build


def test_absolute_paths_outside_the_current_folder_and_under_a_file(fmu_dir, tmp_path, work,
                                                                    capsys):
    (tmp_path / "file").write_text("x")
    code, _, err = _report(fmu_dir, capsys, "--out", str(tmp_path / "file" / "site"))
    assert code == 2
    one_error_line(err, f"site folder {tmp_path / 'file' / 'site'}", "exists and is not a folder")
    code, _, err = _report(fmu_dir, capsys, "--out", str(tmp_path / "elsewhere" / "site"))
    assert code == 0, err
    assert (tmp_path / "elsewhere" / "site" / "index.html").is_file()


@pytest.fixture
def unwritable():
    """Make a folder that this process cannot write in: mode 0500, or for root (whom modes
    do not stop) the immutable attribute (``chattr +i``); skipped when neither can be had."""
    made = []

    def make(path: Path) -> None:
        path.mkdir()
        if os.geteuid() != 0:
            path.chmod(0o500)
            return
        done = subprocess.run(["chattr", "+i", str(path)], capture_output=True, text=True) \
            if shutil.which("chattr") else None
        if done is None or done.returncode != 0:
            pytest.skip("root writes into read-only folders, and chattr +i is not available "
                        f"here ({done.stderr.strip() if done else 'no chattr'})")
        made.append(path)

    yield make
    for path in made:
        subprocess.run(["chattr", "-i", str(path)], check=True)


@pytest.mark.parametrize("options,words", [
    (("--out", "ro"), ["site folder ro", "cannot write in it", "expected a writable folder"]),
    (("--out", "ro/site"), ["site folder ro/site", "cannot be created"]),
    (("--cache", "ro"), ["report cache ro", "cannot write in it"]),
    (("--cache", "ro/runs"), ["report cache ro/runs", "cannot be created"]),
])
def test_a_read_only_site_or_cache_is_one_line(fmu_dir, work, capsys, unwritable, options, words):
    unwritable(Path("ro"))
    code, _, err = _report(fmu_dir, capsys, *options)
    assert code == 2
    one_error_line(err, *words)
    assert "simulated" not in err  # refused before the scenario started


# --- progress while a scenario runs -------------------------------------------------------

def test_a_run_reports_its_simulated_time_every_1000_base_steps_and_at_its_end(fmu_dir, work):
    calls = []
    with open_folder(Path("cache"), "report cache", "--cache") as cache:
        run = run_scenario(SCENARIO, cache, fmu_dir, progress=lambda t, stop: calls.append((t, stop)))
        assert run.error is None and not run.reused
        assert calls == [(0.0, 2.0), (1.0, 2.0), (2.0, 2.0), (2.0, 2.0)]  # 2000 steps of 1 ms
        calls.clear()
        assert run_scenario(SCENARIO, cache, fmu_dir, progress=lambda *a: calls.append(a)).reused
        assert calls == []


def test_the_cli_shows_which_scenario_of_how_many_and_its_simulated_time(fmu_dir, tmp_path):
    """Shown on stderr when it is not a terminal too, as `cosim run` shows its bar."""
    sections = tmp_path / "sections"
    shutil.copytree(SECTIONS, sections, ignore=shutil.ignore_patterns("__pycache__"))
    (sections / "short_b.toml").write_text(
        (sections / "short_loop.toml").read_text().replace("stop_time = 2.0", "stop_time = 1.0"))
    (sections / "short_b.py").write_text(
        (sections / "short_loop.py").read_text().replace('"short_loop.toml"', '"short_b.toml"')
        .replace('"test-short-loop"', '"test-short-b"').replace("0.5, (SCENARIO,)", "0.6, (SCENARIO,)"))
    common = ("report", "--sections", str(sections), "--fmu-dir", str(fmu_dir))
    first = cosim(*common, cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    for shown in ("scenario 1/2 short_loop: t = 0.0 of 2 s simulated",
                  "scenario 1/2 short_loop: t = 2.0 of 2 s simulated",
                  "scenario 2/2 short_b: t = 0.0 of 1 s simulated",
                  "scenario 2/2 short_b: t = 1.0 of 1 s simulated"):
        assert shown in first.stderr, first.stderr
    second = cosim(*common, cwd=tmp_path)
    assert "scenario 1/2 short_loop: reused from the cache" in second.stderr
    assert "scenario 2/2 short_b: reused from the cache" in second.stderr
    assert "simulated" not in second.stderr


def test_no_progress_when_it_is_turned_off(fmu_dir, work, capsys):
    _build(fmu_dir)
    assert "simulated" not in capsys.readouterr().err
