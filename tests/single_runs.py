"""One FMU on its own through our master or libcosim, as rows (t, outputs...) (test helper)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.interop.libcosim import run_in_libcosim
from cosim.master import run
from cosim.scenario import Value, single


def rows(fmu: Path, outputs: tuple[str, ...], step: float, steps: int,
         start: dict[str, Value] | None = None) -> np.ndarray:
    """Rows at t = 0, h, ..., steps h of ``outputs`` with inputs held at ``start``, in our
    master (cosim.errors.RunError if the run fails)."""
    data = run(single(fmu, start, steps * step, step, outputs)).data
    return np.column_stack([data[n] for n in data.dtype.names])


def rows_in_libcosim(fmu: Path, outputs: tuple[str, ...], step: float, steps: int,
                     start: dict[str, Value] | None = None) -> np.ndarray:
    """The same rows computed by libcosim, without the one at t = 0 (libcosim shows no
    values before its first step)."""
    return run_in_libcosim(single(fmu, start, steps * step, step, outputs))
