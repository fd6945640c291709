"""Read what a run needs from an FMU's modelDescription.xml (through FMPy)."""
from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass
from pathlib import Path

from fmpy import read_model_description
from fmpy.model_description import ModelDescription, ScalarVariable

from .errors import InputError


@dataclass(frozen=True)
class FmuInfo:
    """An FMU's path, its model description and its variables by name."""

    path: Path
    description: ModelDescription
    variables: dict[str, ScalarVariable]

    @property
    def name(self) -> str:
        return self.description.modelName

    def variable(self, name: str) -> ScalarVariable:
        """The variable ``name``, or InputError listing the variables there are."""
        try:
            return self.variables[name]
        except KeyError:
            raise InputError(
                f"{self.path}: FMU {self.name} has no variable {name!r}; it has: "
                f"{', '.join(self.variables)}") from None

    def unit(self, name: str) -> str:
        return self.variable(name).unit or ""


def _fmi_version(path: Path) -> str:
    try:
        with zipfile.ZipFile(path) as z:
            root = ET.fromstring(z.read("modelDescription.xml"))
    except (zipfile.BadZipFile, KeyError, ET.ParseError) as err:
        raise InputError(f"{path}: not a readable FMU: {err}") from None
    return root.get("fmiVersion", "unknown")


def read_fmu(path: str | Path) -> FmuInfo:
    """Read ``path``; InputError if it is missing or not an FMI 2.0 co-simulation FMU."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: FMU file not found")
    version = _fmi_version(path)
    if version != "2.0":
        raise InputError(f"{path}: the FMU is FMI {version}; expected FMI 2.0")
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as err:
        raise InputError(f"{path}: not a readable FMU: {err}") from None
    if md.coSimulation is None:
        raise InputError(f"{path}: FMU {md.modelName} has no co-simulation interface")
    return FmuInfo(path, md, {v.name: v for v in md.modelVariables})


_TYPED = {"Real": float, "Integer": int, "Boolean": bool}


def start_value(info: FmuInfo, name: str, value: float | bool,
                where: str) -> tuple[ScalarVariable, float | int | bool]:
    """The variable ``name`` and ``value`` converted to its type (float, int or bool).

    InputError, prefixed with ``where`` (e.g. "scenario.toml: instance plant"), unless the
    variable is a non-constant parameter or input of type Real, Integer or Boolean and the value
    is a bool exactly when the variable is Boolean. An Integer takes ``int(value)``.
    """
    var = info.variable(name)
    if var.causality not in ("parameter", "input") or var.variability == "constant":
        raise InputError(f"{where}: {name} is {var.causality}/{var.variability}; "
                            "only parameters and inputs take values")
    convert = _TYPED.get(var.type)
    if convert is None or (var.type == "Boolean") != isinstance(value, bool):
        raise InputError(f"{where}: {name} is {var.type}; value {value!r} does not fit")
    return var, convert(value)
