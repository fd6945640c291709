"""Shared fixtures: the FMUs are built once per test session, into a temporary folder."""
from __future__ import annotations

from cosim.blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy loads

import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

from builders.build import build_all  # noqa: E402
from builders.catalog import CATALOG  # noqa: E402


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out


@pytest.fixture(scope="session")
def fmu_paths(fmu_dir) -> dict[str, Path]:
    return {name: fmu_dir / f"{name}.fmu" for name in CATALOG}


@pytest.fixture
def temp_dir(tmp_path, monkeypatch) -> Path:
    """The system temporary folder, private to the test (so it can be checked for leftovers)."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder
