"""The thesis text for the tests that quote it: skipped without it, unless required (CI)."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from reports import errata_evidence as evidence

REQUIRE = "COSIM_REQUIRE_THESIS"


def needs_thesis_text() -> Path:
    """The thesis text's path; skips the test without it, or fails it when ``$COSIM_REQUIRE_THESIS``
    is ``1`` (CI sets it, so there these tests always run)."""
    path = evidence.thesis_path()
    if path.is_file():
        return path
    problem = f"the thesis text is not at {path} (set THESIS_TEXT)"
    if os.environ.get(REQUIRE) == "1":
        pytest.fail(f"{REQUIRE}=1 but {problem}")
    pytest.skip(problem)
