"""The native controller FMUs are portable as the other native FMUs are: binaries that need
only the C library and libm (linux64) or the C runtime and KERNEL32 (win64), their sources
declared and compiling alone, and a Python-free C host (linux64, and win64 under wine) giving
FMPy's numbers."""
from __future__ import annotations

import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from builders.native.compiler import FMI_HEADERS
from builders.native.controllers import CONTROLLER_MODELS
from tests.closed_loop import cosim
from tests.native_host.fixtures import linux_host, native_dir, windows_host
from tests.test_native_fmus import _binary, _host_arguments, _parse, _run_fmpy

NAMES = list(CONTROLLER_MODELS)
#: Start values of each controller's run (away from its reference, the online P and z and
#: the cost J moving)
RUNS = {
    "SdrePendubot": dict(q1=1.5, q2=0.1, dq1=0.2, r=0.3, dr=0.05),
    "SdreRotaryPendulum": dict(theta=0.2, alpha=0.05, dalpha=-0.1, r=1.0),
    "SdreIntegralPendubot": dict(q1=1.5, q2=0.1, dq2=-0.2, r=0.3, Phi_0=0.01),
}


@pytest.fixture(scope="module")
def native() -> Path:
    return native_dir()


@pytest.mark.parametrize("name", NAMES)
def test_linux_binary_needs_only_libc_and_libm(native, tmp_path, name):
    library = _binary(native / f"{name}.fmu", f"binaries/linux64/{name}.so", tmp_path)
    dynamic = subprocess.run(["readelf", "-d", str(library)], capture_output=True, text=True,
                             check=True).stdout
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[(.+?)\]", dynamic))
    assert needed and needed <= {"libc.so.6", "libm.so.6"}, needed
    ldd = subprocess.run(["ldd", str(library)], capture_output=True, text=True).stdout
    assert not re.search(r"python|stdc\+\+|numpy|slycot|lapack|blas", ldd), ldd


@pytest.mark.parametrize("name", NAMES)
def test_windows_binary_imports_only_the_c_runtime_and_kernel32(native, tmp_path, name):
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if objdump is None:
        pytest.skip("x86_64-w64-mingw32-objdump is not installed (Debian: gcc-mingw-w64-x86-64 "
                    "with binutils-mingw-w64-x86-64): the win64 binary was not built")
    library = _binary(native / f"{name}.fmu", f"binaries/win64/{name}.dll", tmp_path)
    headers = subprocess.run([objdump, "-p", str(library)], capture_output=True, text=True,
                             check=True).stdout
    imports = {d.lower() for d in re.findall(r"DLL Name: (\S+)", headers)}
    allowed = re.compile(r"^(kernel32\.dll|msvcrt\.dll|ucrtbase\.dll|api-ms-win-crt-[a-z-]+-l1-1-0\.dll)$")
    assert imports and all(allowed.match(d) for d in imports), imports


@pytest.mark.parametrize("name", NAMES)
def test_shipped_sources_compile_alone(native, tmp_path, name):
    with zipfile.ZipFile(native / f"{name}.fmu") as fmu:
        sources = [n for n in fmu.namelist() if n.startswith("sources/")]
        fmu.extractall(tmp_path, members=sources)
    assert {"sources/uams_control.c", "sources/uams_linalg.c"} <= set(sources)
    result = subprocess.run([shutil.which("cc") or "gcc", "-std=c99", "-shared", "-fPIC", "-O2",
                             f"-I{FMI_HEADERS}", f"-I{tmp_path / 'sources'}", "-o",
                             str(tmp_path / f"{name}.so"),
                             *(str(tmp_path / n) for n in sources if n.endswith(".c")), "-lm"],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


@pytest.mark.parametrize("name", NAMES)
def test_c_host_gives_fmpys_numbers(native, tmp_path, name):
    path = native / f"{name}.fmu"
    library = _binary(path, f"binaries/linux64/{name}.so", tmp_path)
    result = subprocess.run([str(linux_host()), *_host_arguments(path, library, RUNS[name])],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    host, fmpy = _parse(result.stdout), _run_fmpy(path, RUNS[name])
    assert np.abs(fmpy[:, 1:]).max() > 0.0  # outputs that say something
    np.testing.assert_array_equal(host, fmpy)


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_win64_binary_under_wine_gives_fmpys_numbers(native, tmp_path, name):
    wine = shutil.which("wine") or shutil.which("wine64")
    if wine is None:
        pytest.skip("wine is not installed (Debian: apt-get install wine64): the win64 binary "
                    "cannot be run here")
    host = windows_host()
    if host is None:
        pytest.skip("x86_64-w64-mingw32-gcc is not installed: no win64 binary or host")
    path = native / f"{name}.fmu"
    library = _binary(path, f"binaries/win64/{name}.dll", tmp_path)
    env = {"WINEDEBUG": "-all", "PATH": "/usr/bin:/bin", "HOME": str(Path.home()),
           "WINEPREFIX": str(Path.home() / ".wine-uams-tests")}
    result = subprocess.run([wine, str(host), *_host_arguments(path, library, RUNS[name])],
                            capture_output=True, text=True, timeout=300, env=env)
    assert result.returncode == 0, result.stderr[-2000:]
    # mingw's libm may round sin/cos differently from glibc's in the last bit; the Riccati
    # solve amplifies that by its conditioning (tests/test_native_controllers.py)
    np.testing.assert_allclose(_parse(result.stdout.replace("\r", "")),
                               _run_fmpy(path, RUNS[name]), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validation_passes(native, name):
    result = cosim("validate", str(native / f"{name}.fmu"))
    assert result.returncode == 0, result.stdout + result.stderr
