"""The master's two stepping loops as a test parameter (test helper): a test using the
``each_loop`` fixture runs once with the pure-Python loop and once with the compiled one,
chosen through ``COSIM_LOOP`` so that runs in subprocesses (the command line) follow it."""
from __future__ import annotations

import pytest

from cosim import compiled_loop


@pytest.fixture(params=compiled_loop.LOOPS)
def each_loop(request, monkeypatch) -> str:
    if request.param == "compiled" and not compiled_loop.available():
        pytest.fail(f"the compiled loop is not built ({compiled_loop.IMPORT_ERROR}): pip install -e .")
    monkeypatch.setenv("COSIM_LOOP", request.param)
    return request.param
