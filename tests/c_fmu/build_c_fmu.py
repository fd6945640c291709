"""Compile and package the plain C FMU ``FirstOrderLagC`` (tests' "FMU made by another tool").

The model file and modelDescription.xml live next to this file; the binary is compiled at test
time, with the tests' shared fmi2 frame (``tests/c_frame``), by
:func:`tests.native_fmu.pack_c_fmu`.
"""
from __future__ import annotations

from pathlib import Path

from tests.native_fmu import pack_c_fmu

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "first_order_lag.c"
MODEL_DESCRIPTION = HERE / "modelDescription.xml"
MODEL_IDENTIFIER = "FirstOrderLagC"


def build_first_order_lag(out_dir: Path) -> Path:
    """Compile ``first_order_lag.c`` (with the frame) into ``out_dir/FirstOrderLagC.fmu``.

    Parameters
    ----------
    out_dir
        Folder of the FMU, created if missing.

    Returns
    -------
    Path
        ``out_dir/FirstOrderLagC.fmu``.

    Raises
    ------
    RuntimeError
        From :func:`tests.native_fmu.pack_c_fmu`: no C compiler, or compiling failed.
    """
    return pack_c_fmu(MODEL_IDENTIFIER, SOURCE, MODEL_DESCRIPTION, out_dir)
