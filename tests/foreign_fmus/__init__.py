"""Small plain C FMUs of our own that behave like FMUs made by other tools (test material).

They use no Python and nothing of uams-cosim: only the FMI 2.0 headers that FMPy ships.
Each is FMI 2.0 co-simulation, with a hand-written modelDescription.xml in its folder and a
model file compiled together with the tests' shared frame (``tests/c_frame/frame.c``: the
fmi2 functions, state machine, checks and logging; every bad call is answered by fmi2Error and
one message naming the FMU, the instance, the variable and the value).

``TypesC`` (``TypesC/``)
    Every FMI 2.0 type, direct feedthrough. Inputs ``u_real`` (Real), ``u_int`` (Integer),
    ``u_bool`` (Boolean); outputs ``y_real = gain * u_real + u_int``,
    ``y_int = u_int + offset_int``, ``y_bool = not u_bool`` (``u_bool`` if the parameter
    ``invert`` is false), ``count`` (fmi2DoStep calls made), ``positive = y_real > 0``;
    parameters ``gain`` (1), ``offset_int`` (0), ``invert`` (true) and the String ``label``
    ("none"). FMI 2.0 gives a variable one causality, so ``label`` is a parameter only; it is
    read back with fmi2GetString.
``StairC`` (``StairC/``)
    Integer output ``counter``: 1 at the start, +1 at every whole second after it. The step
    that reaches the Real parameter ``stop_at`` [s] (8.8) returns fmi2Discard;
    fmi2GetBooleanStatus(fmi2Terminated) is then fmi2True and
    fmi2GetRealStatus(fmi2LastSuccessfulTime) the time reached (``stop_at``), at which
    ``counter`` is still valid. As Reference-FMUs' Stair, which ends its simulation that way.
``NoDepsC`` (``NoDepsC/``)
    ``y = k * u + b`` [V] (``k`` 0.5, ``b`` 1 V), direct feedthrough, whose ModelStructure lists
    ``y`` without a ``dependencies`` attribute: dependencies unknown, as in libcosim's demo.ssp
    of 20-sim FMUs. Two of them in a ring (``ring.ssd``) are an algebraic loop for a
    Gauss-Seidel master, and run in Jacobi.

How tests use them::

    from tests.foreign_fmus import build, build_all
    paths = build_all(tmp_path)              # {"TypesC": tmp_path / "TypesC.fmu", ...}
    stair = build("StairC", tmp_path)        # one of them

``ring.ssd`` (SSP 1.0, next to this file) connects two NoDepsC instances ``a`` and ``b``
(``a.y -> b.u``, ``b.y -> a.u``) with sources ``NoDepsC.fmu`` relative to the .ssd: copy it
next to the built FMU, e.g. ``shutil.copy(RING_SSD, tmp_path)`` after ``build("NoDepsC",
tmp_path)``, then ``cosim.interop.ssp_import.import_ssp(tmp_path / "ring.ssd")``.
"""
from __future__ import annotations

from pathlib import Path

from tests.native_fmu import pack_c_fmu

HERE = Path(__file__).resolve().parent
RING_SSD = HERE / "ring.ssd"
MODEL_SOURCES = {"TypesC": "types_c.c", "StairC": "stair_c.c", "NoDepsC": "no_deps_c.c"}


def build(name: str, out_dir: Path) -> Path:
    """Compile one of the foreign test FMUs into ``out_dir/<name>.fmu``.

    Parameters
    ----------
    name
        ``"TypesC"``, ``"StairC"`` or ``"NoDepsC"``.
    out_dir
        Folder of the FMU, created if missing.

    Returns
    -------
    Path
        ``out_dir/<name>.fmu``.

    Raises
    ------
    ValueError
        If ``name`` is not one of these FMUs.
    RuntimeError
        From :func:`tests.native_fmu.pack_c_fmu`: no C compiler, or compiling failed.
    """
    if name not in MODEL_SOURCES:
        raise ValueError(f"unknown foreign test FMU {name!r}: expected one of "
                         f"{', '.join(MODEL_SOURCES)}")
    folder = HERE / name
    return pack_c_fmu(name, folder / MODEL_SOURCES[name], folder / "modelDescription.xml",
                      out_dir)


def build_all(out_dir: Path) -> dict[str, Path]:
    """Compile every foreign test FMU into ``out_dir``; their paths by name.

    Parameters
    ----------
    out_dir
        Folder of the FMUs, created if missing.

    Returns
    -------
    dict[str, Path]
        ``{"TypesC": out_dir / "TypesC.fmu", "StairC": ..., "NoDepsC": ...}``.

    Raises
    ------
    RuntimeError
        If there is no C compiler, or it fails.
    """
    return {name: build(name, out_dir) for name in MODEL_SOURCES}
