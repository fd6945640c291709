"""Compile and package the plain C FMU ``FirstOrderLagC`` (tests' "FMU made by another tool").

The C source and modelDescription.xml live next to this file; the binary is compiled at test
time by :func:`tests.native_fmu.pack_c_fmu`.
"""
from __future__ import annotations

from pathlib import Path

from tests.native_fmu import pack_c_fmu

HERE = Path(__file__).resolve().parent
SOURCE = HERE / "first_order_lag.c"
MODEL_DESCRIPTION = HERE / "modelDescription.xml"
MODEL_IDENTIFIER = "FirstOrderLagC"


def build_first_order_lag(out_dir: Path) -> Path:
    """Compile ``first_order_lag.c`` into ``out_dir/FirstOrderLagC.fmu``.

    Parameters
    ----------
    out_dir
        Folder of the FMU, created if missing.

    Returns
    -------
    Path
        The FMU written.

    Raises
    ------
    RuntimeError
        If there is no C compiler or it fails (with the compiler's stderr).
    """
    return pack_c_fmu(MODEL_IDENTIFIER, [SOURCE], MODEL_DESCRIPTION, out_dir)
