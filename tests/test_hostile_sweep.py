"""`cosim sweep` and its store under hostile input and interruption.

* SIGINT, SIGTERM and SIGHUP on a running sweep, and at start-up: one line, exit code
  128 + the signal's number, the finished rows in results.parquet, no temporary folder and
  no cluster process left.
* A dead worker's FMU copy is removed by the next sweep, with the care of
  cosim.private_temp (no link followed, no live process's folder).
* --scheduler and --dashboard-address values that are not addresses: one error line; the
  dashboard listens on 127.0.0.1 unless asked otherwise.
* Links planted in the sweep folder (row files, the table, the temporary names of the old
  store, the folders, the lock) never make the sweep write outside it.
* An unreadable row file is set aside with one line and the resume completes.
* sweep.run from Python shows its progress and how many recorded runs it reuses.

No test waits a fixed time: each waits for a sign of progress (a row file, the process's
signal handlers) with a generous deadline only as a safety net. A sweep that must still be
running when it is signalled has runs that cannot finish within the test: its first run
fails at once (a negative mass, refused by the FMU), the others simulate 10^4 s.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from cosim import sweep
from cosim.cli import main
from cosim.sweep_file import load
from tests.hostile import bystanders, one_error_line

#: The safety net of every wait [s]: far beyond any normal duration, only against a hang.
SAFETY_S = 300.0

METRICS = """
[metrics]
track = { kind = "rms_error", signal = "plant.theta", reference = "reference.r" }
"""


def sweep_file(folder: Path, factors: str, top: str = "", stop_time: float = 0.1) -> Path:
    path = folder / "s.toml"
    path.write_text(f'scenario = "rip_state_feedback"\n{top}\n[experiment]\nstop_time = {stop_time}\n'
                    f"[factors]\n{factors}\n{METRICS}")
    return path


def long_sweep(folder: Path) -> Path:
    """Run 0 fails at once (mp < 0 is refused); runs 1 and 2 simulate 10^4 s (hours)."""
    return sweep_file(folder, '"plant.mp" = { values = [-1.0, 0.127, 0.127] }\n'
                              '"reference.A" = { values = [0.5, 0.6, 0.7] }',
                      top='combine = "zip"\ntime_limit = 36000', stop_time=1e4)


def short_sweep(folder: Path, runs: int = 2, top: str = "") -> Path:
    values = ", ".join(str(0.3 + 0.1 * k) for k in range(runs))
    return sweep_file(folder, f'"reference.A" = {{ values = [{values}] }}', top=top)


def wait_for(condition, proc: subprocess.Popen | None, what: str) -> None:
    """Poll ``condition`` until true; fail if ``proc`` ends first or after SAFETY_S."""
    deadline = time.monotonic() + SAFETY_S
    while not condition():
        if proc is not None and proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the process ended (code {proc.returncode}) before {what}:\n{err}")
        if time.monotonic() > deadline:
            pytest.fail(f"no {what} within {SAFETY_S:g} s")
        time.sleep(0.005)


def row_files(out: Path) -> list[Path]:
    return sorted((out / "runs").glob("*.parquet"))


def start_cosim(args: list[str], tmp_path: Path) -> subprocess.Popen:
    """``python -m cosim.cli ARGS`` with TMPDIR ``tmp_path/tmp`` and the working folder
    ``tmp_path/work`` (inherited by the cluster's processes: how :func:`assert_nothing_left`
    finds them)."""
    for name in ("tmp", "work"):
        (tmp_path / name).mkdir(exist_ok=True)
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", *args], cwd=tmp_path / "work",
                            env={**os.environ, "TMPDIR": str(tmp_path / "tmp")},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def handles_sigterm(pid: int) -> bool:
    """True once the process catches SIGTERM (cosim.interrupts.Raising is installed)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = next(line for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(int(caught.split()[1], 16) & (1 << (signal.SIGTERM - 1)))


def cosim_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("cosim:")]


def assert_nothing_left(tmp_path: Path) -> None:
    """No folder of ours or of a Dask worker in ``tmp_path/tmp`` (Dask's empty lock files may
    stay), and no process left working in ``tmp_path/work`` (a worker or nanny of the
    sweep's cluster)."""
    tmp, work = tmp_path / "tmp", str(tmp_path / "work")
    entries = sorted(p.name for p in tmp.iterdir())
    assert [name for name in entries if name != "dask-scratch-space"] == [], entries
    scratch = tmp / "dask-scratch-space"
    if scratch.exists():
        assert [p.name for p in scratch.iterdir() if p.is_dir()] == []
    left = []
    for proc in psutil.process_iter(["pid"]):
        try:
            if proc.cwd() == work and proc.status() != psutil.STATUS_ZOMBIE:
                left.append((proc.pid, proc.cmdline()[:3]))
        except (psutil.Error, OSError):
            continue
    assert left == [], f"processes of the sweep still alive: {left}"


# ---------------------------------------------------------------- signals on a running sweep

SIGNALS = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_a_signal_on_a_running_sweep_writes_the_table_and_cleans_up(signum, tmp_path, fmu_dir):
    out = tmp_path / "out"
    proc = start_cosim(["sweep", str(long_sweep(tmp_path)), "--workers", "1", "--out", str(out),
                        "--fmu-dir", str(fmu_dir)], tmp_path)
    wait_for(lambda: row_files(out), proc, "row file")
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=SAFETY_S)
    name = signal.Signals(signum).name
    assert proc.returncode == 128 + signum, err
    assert "Traceback" not in err, err
    (line,) = cosim_lines(err)
    assert f"interrupted by {name}" in line and "1 of 3 runs recorded" in line, line
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert [(r["index"], r["status"]) for r in rows] == [(0, "failed")]
    assert [f"{r['key']}.parquet" for r in rows] == [p.name for p in row_files(out)]
    assert_nothing_left(tmp_path)


@pytest.mark.parametrize("signum", SIGNALS, ids=lambda s: signal.Signals(s).name)
def test_a_signal_at_start_up_is_one_line(signum, tmp_path, fmu_dir):
    """The signal is sent as soon as the command catches signals: while it imports, loads
    the sweep or starts the cluster (the sweep's runs cannot all finish before it)."""
    out = tmp_path / "out"
    proc = start_cosim(["sweep", str(long_sweep(tmp_path)), "--workers", "1", "--out", str(out),
                        "--fmu-dir", str(fmu_dir)], tmp_path)
    wait_for(lambda: handles_sigterm(proc.pid), proc, "signal handler")
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=SAFETY_S)
    assert "Traceback" not in err, err
    assert proc.returncode == 128 + signum, err
    (line,) = cosim_lines(err)
    assert f"interrupted by {signal.Signals(signum).name}" in line, line
    assert_nothing_left(tmp_path)


# ---------------------------------------------------------------- a dead worker's FMU copy

DIES_HOLDING_THE_COPY = """
import os, pickle, signal, sys
from cosim.sweep_worker import FmuFiles
plugin = FmuFiles(pickle.loads(open(sys.argv[1], "rb").read()))
plugin.setup()  # what a Dask worker does for a sweep ...
os.kill(os.getpid(), signal.SIGKILL)  # ... then it is killed: no teardown
"""


def test_a_dead_workers_fmu_copy_is_removed_by_the_next_sweep(tmp_path, fmu_dir, monkeypatch):
    """A worker process that set up a sweep's FMU files and was SIGKILLed leaves their
    folder; the next sweep removes it, but neither a live process's folder nor a link of
    the same form (nor what the link points to)."""
    import pickle

    from cosim.sweep_worker import FOLDER_LABEL

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))  # the workers' temporary folder ...
    monkeypatch.setattr(tempfile, "tempdir", None)  # ... and this process's, read again
    path = short_sweep(tmp_path)
    (tmp_path / "blobs").write_bytes(pickle.dumps(sweep.plan(load(path, fmu_dir))[1]))
    worker = subprocess.run([sys.executable, "-c", DIES_HOLDING_THE_COPY, str(tmp_path / "blobs")],
                            capture_output=True, text=True, timeout=SAFETY_S)
    assert worker.returncode == -signal.SIGKILL, worker.stderr
    prefix = f"uams-{FOLDER_LABEL}-"
    (copy,) = tmp.glob(f"{prefix}*")
    dead = int(copy.name.removeprefix(prefix).split("-")[0])
    assert list(copy.rglob("*.fmu")) and not psutil.pid_exists(dead)
    outside = bystanders(tmp_path)
    target = outside.file("precious.fmu")
    planted = {"link of a dead pid": tmp / f"{prefix}{dead}-planted",
               "folder of a live pid": tmp / f"{prefix}{os.getppid()}-alive"}
    planted["link of a dead pid"].symlink_to(target)
    planted["folder of a live pid"].mkdir()
    table = sweep.run(path, out=tmp_path / "out", workers=1, progress=False, fmu_dir=fmu_dir)
    assert [r["status"] for r in table.to_pylist()] == ["completed", "completed"]
    assert not copy.exists()
    for what, kept in planted.items():
        assert os.path.lexists(kept), what
    outside.assert_unchanged()


# ---------------------------------------------------------------- addresses

BAD_ADDRESSES = [
    (["--scheduler", "localhost:8786"], ["--scheduler 'localhost:8786'", "tcp://HOST:PORT"]),
    (["--scheduler", "tcp://"], ["--scheduler 'tcp://'", "tcp://HOST:PORT"]),
    (["--scheduler", "tcp://host:port"], ["'tcp://host:port'", "PORT 1-65535"]),
    (["--scheduler", "http://127.0.0.1:8786"], ["'http://127.0.0.1:8786'", "scheme tcp"]),
    (["--scheduler", "tcp://127.0.0.1:0"], ["'tcp://127.0.0.1:0'", "PORT 1-65535"]),
    (["--scheduler", "tcp://h:1/status"], ["'tcp://h:1/status'", "tcp://HOST:PORT"]),
    (["--scheduler", ""], ["--scheduler ''", "tcp://HOST:PORT"]),
    (["--dashboard-address", "8787"], ["--dashboard-address '8787'", "expected HOST:PORT"]),
    (["--dashboard-address", "h:99999"], ["'h:99999'", "PORT 0-65535"]),
    (["--dashboard-address", "127.0.0.1:0", "--scheduler", "tcp://h:1"],
     ["--dashboard-address 127.0.0.1:0 and --scheduler tcp://h:1: give one"]),
    (["--dashboard-address", "192.0.2.1:0"],  # TEST-NET-1: no interface of this machine
     ["--dashboard-address 192.0.2.1:0: the local cluster could not start", "interface of this machine"]),
]


@pytest.mark.parametrize("args, words", BAD_ADDRESSES, ids=[" ".join(args) for args, _ in BAD_ADDRESSES])
def test_an_address_that_is_not_one_is_one_error_line(args, words, tmp_path, fmu_dir, capsys):
    out = tmp_path / "out"
    code = main(["sweep", str(short_sweep(tmp_path)), "--out", str(out), "--fmu-dir", str(fmu_dir), *args])
    assert code == 2
    one_error_line(capsys.readouterr().err, *words)
    assert not row_files(out)


def listening(processes: list[psutil.Process]) -> set[tuple[int, str, int]]:
    """(pid, address, port) of every socket the processes listen on."""
    return {(proc.pid, c.laddr.ip, c.laddr.port) for proc in processes
            for c in proc.net_connections("inet") if c.status == psutil.CONN_LISTEN}


@pytest.mark.parametrize("asked, expected", [(None, {"127.0.0.1"}), (":0", {"0.0.0.0", "::"})],
                         ids=["default", "every interface"])
def test_the_dashboard_listens_on_loopback_unless_asked(asked, expected):
    """The local cluster's dashboard listens on 127.0.0.1 by default, and so does every
    socket the cluster opens (scheduler, nannies, workers); ``:0`` really listens on every
    interface, so the check can fail."""
    from urllib.parse import urlsplit

    from cosim.sweep_cluster import connect, dashboard

    before = listening([psutil.Process()])
    with connect(workers=1, dashboard_address=asked) as client:
        port = urlsplit(dashboard(client)).port
        opened = listening([psutil.Process(), *psutil.Process().children(recursive=True)]) - before
    assert {ip for _, ip, p in opened if p == port} <= expected
    assert {ip for _, ip, p in opened if p == port}, opened
    if asked is None:
        assert {ip for _, ip, _ in opened} == {"127.0.0.1"}, opened


# ---------------------------------------------------------------- links planted in the store

def _keys(path: Path, fmu_dir: Path) -> list[str]:
    return [spec.key for spec in sweep.plan(load(path, fmu_dir))[0]]


def plant_links(out: Path, target: Path, keys: list[str], names: str) -> None:
    """Links to ``target`` at the row files, the table, the series, or the temporary names
    the store used to write through (``.<name>.<pid>.partial``, this process's pid)."""
    (out / "runs").mkdir(parents=True)
    pid = os.getpid()
    if names == "row files":
        links = [out / "runs" / f"{k}.parquet" for k in keys]
    elif names == "results.parquet":
        links = [out / "results.parquet"]
    elif names == "series files":
        (out / "series").mkdir()
        links = [out / "series" / f"{k}.parquet" for k in keys]
    else:
        links = ([out / "runs" / f".{k}.parquet.{pid}.partial" for k in keys]
                 + [out / f".results.parquet.{pid}.partial"])
    for link in links:
        link.symlink_to(target)


@pytest.mark.parametrize("names", ["row files", "results.parquet", "series files", "old partial names"])
def test_links_planted_at_the_stores_names_are_not_written_through(names, tmp_path, fmu_dir, capsys):
    path = short_sweep(tmp_path, top="save_series = true")
    out = tmp_path / "out"
    outside = bystanders(tmp_path)
    target = outside.file("precious.parquet")
    plant_links(out, target, _keys(path, fmu_dir), names)
    assert main(["sweep", str(path), "--workers", "1", "--out", str(out), "--fmu-dir", str(fmu_dir)]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    outside.assert_unchanged()
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["status"] for r in rows] == ["completed", "completed"]
    for written in [*row_files(out), out / "results.parquet", *(out / "series").glob("*.parquet")]:
        assert written.is_file() and not written.is_symlink(), written
    assert not list(out.rglob("*.partial"))


LINKED_FOLDERS = {
    "the sweep folder": (lambda out, target: out.symlink_to(target, target_is_directory=True),
                         ["the sweep folder is a symbolic link"]),
    "runs/": (lambda out, target: (out.mkdir(), (out / "runs").symlink_to(target)),
              ["runs: the sweep's runs folder is a symbolic link"]),
    "series/": (lambda out, target: (out.mkdir(), (out / "series").symlink_to(target)),
                ["series: the sweep's series folder is a symbolic link"]),
    ".lock": (lambda out, target: (out.mkdir(), (out / ".lock").symlink_to(target / "lock")),
              [".lock: the sweep's lock file is a symbolic link"]),
}


@pytest.mark.parametrize("case", list(LINKED_FOLDERS))
def test_a_linked_sweep_folder_runs_folder_or_lock_is_refused(case, tmp_path, fmu_dir, capsys):
    plant, words = LINKED_FOLDERS[case]
    out = tmp_path / "out"
    outside = bystanders(tmp_path)
    outside.file("inside/precious")
    plant(out, outside.folder / "inside")
    outside.snapshot()
    code = main(["sweep", str(short_sweep(tmp_path)), "--workers", "1", "--out", str(out),
                 "--fmu-dir", str(fmu_dir)])
    assert code == 2
    one_error_line(capsys.readouterr().err, str(out), *words)
    outside.assert_unchanged()


# ---------------------------------------------------------------- unreadable row files

def _truncate(part: Path) -> None:
    data = part.read_bytes()
    part.write_bytes(data[:len(data) // 2])


def _of_another_key(part: Path) -> None:
    other = next(p for p in part.parent.glob("*.parquet") if p != part)
    part.write_bytes(other.read_bytes())


def _a_folder(part: Path) -> None:
    part.unlink()
    part.mkdir()


def _zstd_bomb(part: Path) -> None:
    """Its own row with 16 MiB more, zstd-compressed to a few KB: read, it would be accepted
    (a 1 MiB page of zstd can expand to gigabytes)."""
    row = pq.read_table(part).to_pylist()[0]
    pq.write_table(pa.Table.from_pylist([row | {"padding": "0" * (16 << 20)}]), part,
                   compression="zstd")
    assert part.stat().st_size < 1 << 20


UNREADABLE = {
    "truncated": (_truncate, "not a Parquet file"),
    "empty": (lambda part: part.write_bytes(b""), "not a Parquet file"),
    "not Parquet": (lambda part: part.write_bytes(b"PAR1 garbage " * 10), "not a Parquet file"),
    "another run's row": (_of_another_key, "expected one row of key"),
    "a folder": (_a_folder, "not a regular file"),
    "a zstd bomb": (_zstd_bomb, "compressed with ZSTD; expected one row, UNCOMPRESSED or SNAPPY"),
}


@pytest.mark.parametrize("case", list(UNREADABLE))
def test_an_unreadable_row_file_is_set_aside_and_the_resume_completes(case, tmp_path, fmu_dir, capsys):
    spoil, reason = UNREADABLE[case]
    path, out = short_sweep(tmp_path), tmp_path / "out"
    args = ["sweep", str(path), "--workers", "1", "--out", str(out), "--fmu-dir", str(fmu_dir)]
    assert main(args) == 0
    before = {r["key"]: r for r in pq.read_table(out / "results.parquet").to_pylist()}
    spoilt, kept = _keys(path, fmu_dir)
    spoil(out / "runs" / f"{spoilt}.parquet")
    capsys.readouterr()
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    (line,) = [line for line in err.splitlines() if "set aside" in line]
    assert line.startswith(f"cosim sweep: {out / 'runs' / spoilt}.parquet: not a readable row file ("), line
    assert reason in line and f"set aside as {spoilt}.parquet.corrupt, its run is run again" in line, line
    assert os.path.lexists(out / "runs" / f"{spoilt}.parquet.corrupt")
    rows = {r["key"]: r for r in pq.read_table(out / "results.parquet").to_pylist()}
    assert [r["status"] for r in rows.values()] == ["completed", "completed"]
    assert rows[kept] == before[kept]  # reused, not run again
    assert rows[spoilt]["wall_time_s"] != before[spoilt]["wall_time_s"]  # run again
    assert pq.read_table(out / "runs" / f"{spoilt}.parquet").to_pylist() == [rows[spoilt]]


# ---------------------------------------------------------------- sweep.run from Python

def test_sweep_run_shows_progress_and_the_runs_it_reuses(tmp_path, fmu_dir, capsys):
    path, out = short_sweep(tmp_path), tmp_path / "out"
    sweep.run(path, out=out, workers=1, fmu_dir=fmu_dir)
    first = capsys.readouterr().err
    assert "2/2" in first and "run/s" in first, first  # tqdm's bar
    sweep.run(path, out=out, workers=1, fmu_dir=fmu_dir)
    assert f"cosim sweep: 2 of 2 runs already recorded in {out / 'runs'}: not run again" \
        in capsys.readouterr().err
    sweep.run(path, out=out, workers=1, fmu_dir=fmu_dir, progress=False)
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------- the parts, one by one

@pytest.mark.parametrize("size, runs, expected", [(3, 10, [3, 3, 3, 1]), (1, 3, [1, 1, 1]), (8, 5, [5])])
def test_a_forced_batch_size_does_not_follow_the_run_times(size, runs, expected):
    """Batches(size=n): n runs a task whatever the runs' wall times (tests rely on it)."""
    from cosim.sweep_batches import Batches

    batches = Batches(list(range(runs)), threads=4, size=size)
    sizes, taken = [], []
    while chunk := batches.take():
        batches.finished([1e-6] * len(chunk))  # runs this short would make tasks of many runs
        sizes.append(len(chunk))
        taken += chunk
    assert sizes == expected and taken == list(range(runs))


@pytest.mark.parametrize("size", [0, -1, 1.5, True])
def test_a_batch_size_that_is_not_a_count_is_refused(size, tmp_path, fmu_dir):
    from cosim.errors import InputError
    from cosim.sweep_batches import Batches

    with pytest.raises(ValueError, match="size"):
        Batches([1, 2], threads=1, size=size)
    with pytest.raises(InputError, match=rf"runs_per_task = {size!r}: expected a whole number of runs >= 1"):
        sweep.run(short_sweep(tmp_path), out=tmp_path / "out", fmu_dir=fmu_dir, runs_per_task=size)
    assert not (tmp_path / "out").exists()


def test_a_signal_noted_by_a_run_leaves_the_second_one_its_default_action():
    """Inside Raising (the command line), a run's Guard notes the first SIGTERM; the second
    then has the default action (it kills, even inside an FMU call), not a Python exception
    that a call that never returns would never see."""
    from cosim.interrupts import Guard, Raising

    previous = signal.getsignal(signal.SIGTERM)
    with Raising():
        with Guard() as guard:
            signal.raise_signal(signal.SIGTERM)  # its handler has run when this returns
            assert guard.signal == "SIGTERM"
            assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL
    assert signal.getsignal(signal.SIGTERM) == previous
