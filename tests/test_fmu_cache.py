"""The cache of extracted FMUs (cosim.fmu_cache): the same results as extracting for every run,
folders reused then removed, a changed file extracted again, the same errors, and no folder
left in a sweep's workers."""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest

from cosim import master, scenario, sweep
from cosim.errors import InputError
from cosim.fmu_archive import open_fmu
from cosim.fmu_cache import ExtractedFmus
from tests.native_host.fixtures import native_dir


def closed_loop(fmu_dir: Path, amplitude: float) -> scenario.Scenario:
    base = scenario.load(scenario.SHIPPED / "rip_state_feedback.toml", fmu_dir)
    return base.with_overrides(parameters={"reference.A": amplitude}, stop_time=0.5)


def uams_folders(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("uams-"))


@pytest.mark.parametrize("build", ["python", "native"])
def test_runs_from_the_cache_equal_runs_that_extract_bit_for_bit(build, fmu_dir):
    """Python FMUs, and native ones (their shared library loaded again from the same folder)."""
    runs = [closed_loop(fmu_dir if build == "python" else native_dir(), a) for a in (0.4, 0.9, 0.4)]
    fresh = [master.run(s) for s in runs]
    with ExtractedFmus() as cache:
        cached = [master.run(s, fmus=cache) for s in runs]
    for a, b in zip(fresh, cached):
        assert a.data.dtype.names == b.data.dtype.names
        for name in a.data.dtype.names:
            assert np.array_equal(a.data[name], b.data[name]), name
        assert a.metadata["fmus"] == b.metadata["fmus"]  # paths, GUIDs and SHA-256 alike
    assert not np.array_equal(fresh[0].data["plant.theta"], fresh[1].data["plant.theta"])


def test_folders_are_reused_by_later_runs_and_removed_at_close(fmu_dir, temp_dir):
    s = closed_loop(fmu_dir, 0.5)
    with ExtractedFmus() as cache:
        master.run(s, fmus=cache)
        first = uams_folders(temp_dir)
        assert len(first) == len(s.instances)  # one per FMU, kept after the run
        master.run(s, fmus=cache)
        assert uams_folders(temp_dir) == first  # the second run extracted nothing
    assert uams_folders(temp_dir) == []
    master.run(s)  # without a cache the run removes its own folders
    assert uams_folders(temp_dir) == []


def test_a_changed_file_is_extracted_again(fmu_paths, tmp_path, temp_dir):
    path = tmp_path / "some.fmu"
    shutil.copy(fmu_paths["Sine"], path)
    with ExtractedFmus() as cache:
        info, folder = cache.open(path)
        assert cache.open(path) == (info, folder)
        sine_digest = cache.sha256(path)
        shutil.copy(fmu_paths["StateFeedback"], path)
        info2, folder2 = cache.open(path)
        assert (info.name, info2.name) == ("Sine", "StateFeedback") and folder2 != folder
        assert cache.sha256(path) != sine_digest
        assert cache.owns(folder) and cache.owns(folder2)
    assert not folder.exists() and not folder2.exists()


def test_a_bad_file_gives_the_error_open_fmu_gives(tmp_path):
    bad = tmp_path / "not.fmu"
    bad.write_text("not a zip")
    with pytest.raises(InputError) as plain:
        open_fmu(bad)
    with ExtractedFmus() as cache, pytest.raises(InputError) as cached:
        cache.open(bad)
    assert str(cached.value) == str(plain.value)


def test_open_after_close_is_refused(fmu_paths):
    cache = ExtractedFmus()
    cache.close()
    with pytest.raises(RuntimeError, match="after close"):
        cache.open(fmu_paths["Sine"])


def test_a_worker_extracts_each_fmu_once_for_all_its_runs(fmu_dir, tmp_path, temp_dir):
    """The sweep's plugin, set up in this process as Dask sets it up in a worker."""
    from cosim.sweep_file import load
    from cosim.sweep_worker import FmuFiles, run_one

    path = tmp_path / "s.toml"
    path.write_text('scenario = "rip_state_feedback"\n[experiment]\nstop_time = 0.1\n'
                    '[factors]\n"reference.A" = { values = [0.3, 0.6, 0.9] }\n')
    specs, blobs = sweep.plan(load(path, fmu_dir))
    plugin = FmuFiles(blobs)
    plugin.setup()
    try:
        assert run_one(specs[0], plugin.name)["status"] == "completed"
        extracted = uams_folders(temp_dir)
        assert len(extracted) == 1 + len(blobs)  # the plugin's FMU files, one folder per FMU
        assert [run_one(s, plugin.name)["status"] for s in specs[1:]] == ["completed"] * 2
        assert uams_folders(temp_dir) == extracted
    finally:
        plugin.teardown()
    assert uams_folders(temp_dir) == []


def test_a_sweep_leaves_no_extracted_folder_in_its_worker(fmu_dir, tmp_path):
    """The folders go when the sweep's plugin is torn down, while the worker process lives on."""
    from distributed import Client, LocalCluster

    path = tmp_path / "s.toml"
    path.write_text('scenario = "rip_state_feedback"\n[experiment]\nstop_time = 0.2\n'
                    '[factors]\n"reference.A" = { values = [0.3, 0.6, 0.9] }\n'
                    '[metrics]\nupright = { kind = "max_deviation", signal = "plant.alpha" }\n')
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster, set_as_default=False) as client:
        pid = next(iter(client.run(os.getpid).values()))
        table = sweep.run(path, out=tmp_path / "out", scheduler=cluster.scheduler_address, fmu_dir=fmu_dir)
        assert [r["status"] for r in table.to_pylist()] == ["completed"] * 3
        assert [n for n in uams_folders(Path(tempfile.gettempdir())) if f"-{pid}-" in n] == []
