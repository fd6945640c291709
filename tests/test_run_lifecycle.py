"""How a run owns its result folder and how it ends (issue #9): one run per folder, results
replaced whole, earlier completed results kept, SIGTERM/SIGINT recorded as ``interrupted``
with everything cleaned up, rows streamed to disk with flat memory."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cosim import master
from cosim.errors import InputError, RunError
from cosim.results import load_results
from cosim.scenario import from_dict
from tests.closed_loop import overflowing_loop
from tests.loops import each_loop  # noqa: F401 (a fixture)

pytestmark = pytest.mark.usefixtures("each_loop")  # every test with both stepping loops


def _sine(fmu_paths, stop_time=0.1, **parameters):
    return from_dict({"experiment": {"stop_time": stop_time, "step": 1e-3},
                      "instances": {"ref": {"fmu": str(fmu_paths["Sine"]), "parameters": parameters}}},
                     source="sine.toml")


def _meta(folder: Path) -> dict:
    return json.loads((folder / "run.json").read_text())


def _csv_rows(folder: Path) -> list[str]:
    return (folder / "results.csv").read_text().splitlines()[1:]


def test_completed_run_metadata_and_streamed_result(fmu_paths, tmp_path):
    r = master.run(_sine(fmu_paths), tmp_path / "out")
    meta = _meta(tmp_path / "out")
    assert meta["status"] == "completed" and meta["pid"] == os.getpid() and meta["rows"] == 101
    assert meta["started"] <= meta["finished"] and "reason" not in meta
    assert r.data["time"][-1] == pytest.approx(0.1) and len(r.data) == 101
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [".lock", "results.csv", "run.json"]


def test_failing_rerun_keeps_the_completed_results_in_previous(fmu_paths, tmp_path):
    out = tmp_path / "out"
    master.run(_sine(fmu_paths, A=0.5), out)
    good_csv = (out / "results.csv").read_text()
    with pytest.raises(RunError):
        master.run(overflowing_loop(fmu_paths), out)
    assert _meta(out)["status"] == "failed" and "instance plant" in _meta(out)["reason"]
    assert len(_csv_rows(out)) == _meta(out)["rows"] > 5  # the failed run's rows, whole
    assert (out / "previous" / "results.csv").read_text() == good_csv
    assert _meta(out / "previous")["status"] == "completed"
    master.run(_sine(fmu_paths), out)  # a completed run replaces the failed one
    assert _meta(out)["status"] == "completed" and _meta(out / "previous")["status"] == "completed"
    assert (out / "previous" / "results.csv").read_text() == good_csv  # the failed run is gone


def test_a_completed_run_replaced_by_a_rerun_is_kept_in_previous(fmu_paths, tmp_path):
    """A rerun of any outcome moves the finished run before it to previous/ and says so
    (Result.previous), replacing what previous/ held."""
    out = tmp_path / "out"
    first = master.run(_sine(fmu_paths, A=0.5), out)
    assert first.previous is None
    first_csv = (out / "results.csv").read_text()
    second = master.run(_sine(fmu_paths, A=2.0), out)
    assert second.previous == out / "previous"
    assert (out / "previous" / "results.csv").read_text() == first_csv
    assert _meta(out / "previous")["scenario"]["instances"][0]["parameters"] == {"A": 0.5}
    second_csv = (out / "results.csv").read_text()
    assert second_csv != first_csv
    master.run(_sine(fmu_paths), out)
    assert (out / "previous" / "results.csv").read_text() == second_csv


def test_input_error_before_the_folder_leaves_it_as_it_was(fmu_paths, tmp_path):
    out = tmp_path / "out"
    master.run(_sine(fmu_paths), out)
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}
    with pytest.raises(InputError):
        master.run(_sine(fmu_paths).with_overrides(parameters={"ref.A": "loud"}), out)
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before


def test_input_error_into_a_new_folder_leaves_no_folder(fmu_paths, tmp_path):
    out = tmp_path / "new" / "out"
    with pytest.raises(InputError):
        master.run(_sine(fmu_paths).with_overrides(parameters={"ref.A": "loud"}), out)
    assert not out.exists()
    master.run(_sine(fmu_paths), out)  # a completed run keeps its folder and lock
    assert sorted(p.name for p in out.iterdir()) == [".lock", "results.csv", "run.json"]


def test_staging_of_a_run_that_no_longer_holds_the_lock_is_removed(fmu_paths, tmp_path):
    """Another run's .run-<pid>-<random> is removed by the run that holds the lock, even when
    that pid is alive now (a reused pid: here our parent's); set-aside results stay."""
    out = tmp_path / "out"
    stale = out / f".run-{os.getppid()}-0123456789abcdef"
    stale.mkdir(parents=True)
    (stale / "results.csv").write_text("time\n0\n")
    kept = out / "unpublished-0123456789abcdef"
    kept.mkdir()
    (kept / "results.csv").write_text("time\n0\n")
    master.run(_sine(fmu_paths), out)
    assert not stale.exists() and _meta(out)["status"] == "completed"
    assert (kept / "results.csv").read_text() == "time\n0\n"


def test_mixed_folder_is_detected_on_load(fmu_paths, tmp_path):
    out = tmp_path / "out"
    master.run(_sine(fmu_paths), out)
    with (out / "results.csv").open("a") as f:
        f.write("0.2,0.0,0.0\n")
    with pytest.raises(InputError, match="101"):
        load_results(out)


def _start(args: list[str], env_tmp: Path) -> subprocess.Popen:
    env = dict(os.environ, TMPDIR=str(env_tmp))
    return subprocess.Popen([sys.executable, "-m", "cosim.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)


def _wait_for_rows(folder: Path, proc: subprocess.Popen, rows: int, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()
        for staging in folder.glob(f".run-{proc.pid}-*/results.csv"):
            if len(staging.read_text().splitlines()) > rows:
                return
        time.sleep(0.05)
    raise AssertionError(f"no {rows} rows in {folder}/.run-{proc.pid}-*/results.csv after {timeout} s")


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_long_run_interrupted_by_a_signal(fmu_dir, tmp_path, signum):
    """A 600 s closed loop (four FMUs) stopped by SIGTERM, SIGINT or SIGHUP: exit 128 + signal,
    run.json says interrupted (not an FMU fault), the CSV holds every row run.json counts,
    nothing is left in the temporary folder; a second run meanwhile is refused."""
    out, private_tmp = tmp_path / "out", tmp_path / "tmp"
    private_tmp.mkdir()
    proc = _start(["run", "rip_state_feedback", "--fmu-dir", str(fmu_dir), "--stop-time", "600",
                   "--out", str(out)], private_tmp)
    _wait_for_rows(out, proc, 20)
    second = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "rip_state_feedback",
                             "--fmu-dir", str(fmu_dir), "--out", str(out)],
                            capture_output=True, text=True, timeout=120)
    assert second.returncode == 2 and f"in use by another run (pid {proc.pid}" in second.stderr
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signum, stderr
    assert stderr.strip().splitlines()[-1].startswith(f"cosim: interrupted by {signum.name} at t = ")
    meta = _meta(out)
    assert meta["status"] == "interrupted" and meta["reason"].startswith(f"interrupted by {signum.name}")
    assert "FMU" not in meta["reason"] and "Traceback" not in stderr
    rows = _csv_rows(out)
    assert len(rows) == meta["rows"] > 20
    assert all(len(r.split(",")) == len(rows[0].split(",")) for r in rows)  # no torn last row
    assert list(private_tmp.iterdir()) == [], "extracted FMU folders left behind"
    assert not list(out.glob(".run-*"))


@pytest.mark.slow
def test_memory_stays_flat_over_600000_rows(fmu_paths, tmp_path):
    """Rows go to disk, not to memory: the peak RSS of a 600 000-row run exceeds that of a
    60 000-row run by less than what keeping the rows (>= 24 bytes a value) would take."""
    code = ("import resource, sys\nfrom cosim import master\nfrom tests.test_run_lifecycle import _sine\n"
            "from pathlib import Path\n"
            f"paths = {{'Sine': Path({str(fmu_paths['Sine'])!r})}}\n"
            "master.run(_sine(paths, stop_time=float(sys.argv[1])), sys.argv[2])\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)\n")
    peaks = {}
    for stop in (60.0, 600.0):
        done = subprocess.run([sys.executable, "-c", code, str(stop), str(tmp_path / str(stop))],
                              capture_output=True, text=True, timeout=600,
                              cwd=Path(__file__).parent.parent)
        assert done.returncode == 0, done.stderr
        peaks[stop] = int(done.stdout.split()[-1]) * 1024  # ru_maxrss is in KiB on Linux
        assert _meta(tmp_path / str(stop))["rows"] == int(stop * 1000) + 1
    kept = (600_000 - 60_000) * 3 * 24  # the extra rows' values as Python floats alone
    assert peaks[600.0] - peaks[60.0] < kept / 4, peaks


def test_second_run_into_a_held_folder_is_refused_naming_the_holder(fmu_paths, tmp_path):
    """The lock is an flock on the folder's .lock: held here by another RunFolder (another
    open file, as another process would hold it), a run into that folder is refused."""
    from cosim.run_folder import RunFolder

    holder = RunFolder(tmp_path / "out")
    holder.acquire("2026-01-01T00:00:00+00:00")
    try:
        with pytest.raises(InputError) as err:
            master.run(_sine(fmu_paths), tmp_path / "out")
        assert (f"result folder {tmp_path / 'out'}: in use by another run (pid {os.getpid()}, "
                "started 2026-01-01T00:00:00+00:00)") in str(err.value)
    finally:
        holder.release()
    master.run(_sine(fmu_paths), tmp_path / "out")  # free again once released
    assert _meta(tmp_path / "out")["status"] == "completed"


def test_a_run_leaves_the_import_path_as_it_was(fmu_paths):
    """pythonfmu puts each instance's resources folder on sys.path; the master takes it off
    when it frees the instance (a long-lived process would otherwise import ever slower)."""
    import sys
    before = list(sys.path)
    master.run(_sine(fmu_paths))
    assert sys.path == before


def test_deadline_ends_the_run_as_time_limit(fmu_paths, tmp_path):
    import time
    from cosim.errors import TimeLimit
    with pytest.raises(TimeLimit, match="wall-clock deadline passed at t = 0 s"):
        master.run(_sine(fmu_paths, stop_time=10.0), tmp_path / "out", deadline=time.perf_counter())
    meta = _meta(tmp_path / "out")
    assert meta["status"] == "time limit" and meta["rows"] == len(_csv_rows(tmp_path / "out")) == 1


def test_a_folder_in_the_place_of_run_json_is_refused_before_the_run(fmu_paths, tmp_path):
    """A folder named run.json where the run must put its metadata is not ours: refused
    before the run, naming it, and left as it was (the disk-full case, where results cannot
    be moved into place, is in tests/test_hostile_files.py)."""
    out = tmp_path / "out"
    (out / "run.json").mkdir(parents=True)
    (out / "run.json" / "x").write_text("in the way")
    with pytest.raises(InputError) as err:
        master.run(_sine(fmu_paths), out)
    assert f"{out / 'run.json'}: is not a regular file" in str(err.value)
    assert (out / "run.json" / "x").read_text() == "in the way"
    assert sorted(p.name for p in out.iterdir()) == [".lock", "run.json"]


def test_a_second_signal_has_its_usual_effect():
    """The guard notes the first SIGINT and gives the signal its action back: a second one
    raises KeyboardInterrupt at once (a run stuck inside an FMU call can still be stopped)."""
    from cosim.interrupts import Guard

    with Guard() as guard:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)  # let the handler run
        assert guard.signal == "SIGINT"
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
