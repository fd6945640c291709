"""Where the built FMUs are: the one default of ``cosim build --out`` and ``--fmu-dir``.

It does not depend on the working folder: ``$COSIM_FMU_DIR`` if set; else ``build/fmus`` in the
source checkout this package runs from (the folder with ``pyproject.toml`` beside the ``cosim``
package, as after ``pip install -e .``); else ``$XDG_DATA_HOME/uams-cosim/fmus`` (by default
``~/.local/share/uams-cosim/fmus``) for an installed package.
"""
from __future__ import annotations

import os
from pathlib import Path

CHECKOUT = Path(__file__).resolve().parent.parent


def default_fmu_dir() -> Path:
    """The folder of the built FMUs (see the module docstring), read when called."""
    if os.environ.get("COSIM_FMU_DIR"):
        return Path(os.environ["COSIM_FMU_DIR"])
    if (CHECKOUT / "pyproject.toml").is_file():
        return CHECKOUT / "build" / "fmus"
    data = os.environ.get("XDG_DATA_HOME") or Path.home() / ".local" / "share"
    return Path(data) / "uams-cosim" / "fmus"
