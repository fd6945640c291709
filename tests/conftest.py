"""Shared fixtures: the FMUs are built once per test session, into a temporary folder."""
from __future__ import annotations

from pathlib import Path

import pytest

from builders.build import build_all
from builders.catalog import CATALOG


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fmus")
    build_all(out)
    return out


@pytest.fixture(scope="session")
def fmu_paths(fmu_dir) -> dict[str, Path]:
    return {name: fmu_dir / f"{name}.fmu" for name in CATALOG}
