"""SSP 1.0 import and export of scenarios (running an .ssp in libcosim: cosim.libcosim_run).

An exported ``.ssp`` is a zip holding ``SystemStructure.ssd`` and the FMUs under
``resources/``. What SSP 1.0 standardises is written in its own terms:

* each instance is an ``ssd:Component`` (``application/x-fmu-sharedlibrary``) whose connectors
  are the variables used in connections or given start values (kind from the FMU's causality,
  ``ssc:Real`` with the FMU's unit, ``ssc:Integer`` or ``ssc:Boolean``); the units used are
  defined in ``ssd:Units`` from the FMUs' ``UnitDefinitions``;
* start values ("parameters" of an instance: parameters and inputs alike) are an inline
  ``ssv:ParameterSet`` in the component's ``ssd:ParameterBindings``;
* connections are ``ssd:Connection``, start = the output, end = the input; a declared
  conversion is an ``ssc:LinearTransformation`` (end = factor * start + offset);
* ``ssd:DefaultExperiment`` has the start and stop times.

What SSP 1.0 leaves open goes into two annotations (``ssc:Annotation`` in ``ssd:Annotations``):

* ``org.uams-cosim.scenario`` (in ``ssd:DefaultExperiment``): base step, algorithm, every
  instance's own step, record interval and variables, so that import restores the scenario;
* ``com.opensimulationplatform``, as libcosim reads it (libcosim's ``ssp_parser.cpp``):
  ``osp:Algorithm/osp:FixedStepAlgorithm baseStepSize`` in ``ssd:DefaultExperiment`` and,
  in each component with its own step, ``osp:StepSizeHint value`` (seconds). libcosim turns
  the hint into a decimation factor ``floor(hint / base step)`` on integer nanoseconds
  converted with truncation, so the values are written as the smallest double that truncates
  to the intended whole number of nanoseconds (``0.067103`` would otherwise become
  67102999 ns and a factor one too small).

:func:`import_ssp` reads such files or any SSP 1.0 system of FMU components (a ``.ssp`` zip
or a bare ``.ssd`` whose sources are relative to it). An ``.ssp`` is extracted into a folder
next to it, ``<name>.extracted/`` (or ``extract_dir``), which is kept: the Scenario is plain
picklable data that names FMU files, so the files must outlive the call and any process the
scenario is sent to -- a temporary folder tied to a Python object would not. The folder holds a
marker file; re-importing replaces a folder with the marker and refuses any other non-empty one.

All bad input raises InputError naming the file and what was expected.
"""
from __future__ import annotations

import math
import shutil
import zipfile
from pathlib import Path
from urllib.parse import quote, unquote, urlparse
from urllib.request import url2pathname
from xml.etree import ElementTree as ET

from .fmu_archive import check_entries
from .errors import InputError
from .fmu_info import FmuInfo, read_fmu
from .scenario import ALGORITHMS, Connection, Instance, Scenario, check_experiment

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
UAMS_NS = "urn:uams-cosim:ssp-scenario:1"
PREFIXES = {"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS, "osp": OSP_NS, "uams": UAMS_NS}

SSD_NAME = "SystemStructure.ssd"
FMU_TYPE = "application/x-fmu-sharedlibrary"
UAMS_TYPE = "org.uams-cosim.scenario"
OSP_TYPE = "com.opensimulationplatform"
EXTRACT_MARKER = ".uams-ssp-extracted"
DEFAULT_STEP = 1e-3
DEFAULT_ALGORITHM = "jacobi"  # libcosim's fixed-step algorithm is a Jacobi scheme

_KINDS = ("input", "output", "parameter", "calculatedParameter")  # connector kind = causality
_TYPES = ("Real", "Integer", "Boolean", "String")
_BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")


def _q(prefix: str, tag: str) -> str:
    return f"{{{PREFIXES[prefix]}}}{tag}"


for _prefix, _uri in PREFIXES.items():  # the prefixes libcosim's parser matches literally
    ET.register_namespace(_prefix, _uri)


# ---------------------------------------------------------------------------------------- export

def _xs_double(value: float) -> str:
    value = float(value)
    if math.isnan(value):
        return "NaN"
    if math.isinf(value):
        return "INF" if value > 0 else "-INF"
    return repr(value)


def _osp_seconds(seconds: float) -> str:
    """``seconds`` as text that libcosim's truncating conversion reads as the nearest whole ns."""
    target = round(seconds * 1e9)
    value = target / 1e9
    for _ in range(64):
        if int(value * 1e9) >= target:
            break
        value = math.nextafter(value, math.inf)
    return repr(value)


def _file_stem(name: str) -> str:
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip(".")
    return safe or "fmu"


def _connector_kind(scenario: Scenario, inst: Instance, info: FmuInfo, var) -> str:
    if var.causality not in _KINDS:
        raise InputError(f"{scenario.source}: instance {inst.name}: {info.path}: variable "
                            f"{var.name} has causality {var.causality}; an SSP connector needs "
                            "input, output, parameter or calculatedParameter")
    return var.causality


def _type_element(parent: ET.Element, var, info: FmuInfo, units: dict) -> None:
    if var.type not in _TYPES:
        raise InputError(f"{info.path}: variable {var.name} is of type {var.type}; export "
                            f"supports {', '.join(_TYPES)}")
    elem = ET.SubElement(parent, _q("ssc", var.type))
    if var.type == "Real" and var.unit:
        definition = next((u for u in info.description.unitDefinitions if u.name == var.unit), None)
        if definition is not None:  # SSP requires every unit used to be defined in ssd:Units
            elem.set("unit", var.unit)
            units.setdefault(var.unit, definition.baseUnit)


def _parameter_element(parent: ET.Element, scenario: Scenario, inst: Instance, info: FmuInfo,
                       name: str, value: float | bool) -> None:
    var = info.variable(name)
    where = f"{scenario.source}: instance {inst.name}: start value {name} = {value!r}"
    param = ET.SubElement(parent, _q("ssv", "Parameter"), name=name)
    if var.type == "Boolean":
        if not isinstance(value, bool):
            raise InputError(f"{where}: {name} is Boolean; expected true or false")
        ET.SubElement(param, _q("ssv", "Boolean"), value="true" if value else "false")
    elif var.type == "Real":
        if isinstance(value, bool):
            raise InputError(f"{where}: {name} is Real; expected a number")
        ET.SubElement(param, _q("ssv", "Real"), value=_xs_double(value))
    elif var.type == "Integer":
        if isinstance(value, bool) or float(value) != int(value):
            raise InputError(f"{where}: {name} is Integer; expected a whole number")
        ET.SubElement(param, _q("ssv", "Integer"), value=str(int(value)))
    else:
        raise InputError(f"{where}: {name} is {var.type}; expected Real, Integer or Boolean")


def _annotation(parent: ET.Element, kind: str) -> ET.Element:
    annotations = parent.find(_q("ssd", "Annotations"))
    if annotations is None:
        annotations = ET.SubElement(parent, _q("ssd", "Annotations"))
    return ET.SubElement(annotations, _q("ssc", "Annotation"), type=kind)


def _ssd_tree(scenario: Scenario, name: str, infos: dict[str, FmuInfo],
              sources: dict[str, str]) -> ET.ElementTree:
    root = ET.Element(_q("ssd", "SystemStructureDescription"), name=name, version="1.0",
                      generationTool="uams-cosim")
    system = ET.SubElement(root, _q("ssd", "System"), name=name)
    elements = ET.SubElement(system, _q("ssd", "Elements"))
    units: dict[str, object] = {}
    for inst in scenario.instances:
        info = infos[inst.name]
        comp = ET.SubElement(elements, _q("ssd", "Component"), name=inst.name, type=FMU_TYPE,
                             source=sources[inst.name])
        used = []
        for conn in scenario.connections:
            for end in (conn.source, conn.target):
                if end[0] == inst.name and end[1] not in used:
                    used.append(end[1])
        used += [n for n in inst.parameters if n not in used]
        if used:
            connectors = ET.SubElement(comp, _q("ssd", "Connectors"))
            for var_name in used:
                var = info.variable(var_name)
                conn_elem = ET.SubElement(connectors, _q("ssd", "Connector"), name=var_name,
                                          kind=_connector_kind(scenario, inst, info, var))
                _type_element(conn_elem, var, info, units)
        if inst.parameters:
            binding = ET.SubElement(ET.SubElement(comp, _q("ssd", "ParameterBindings")),
                                    _q("ssd", "ParameterBinding"))
            pset = ET.SubElement(ET.SubElement(binding, _q("ssd", "ParameterValues")),
                                 _q("ssv", "ParameterSet"), version="1.0", name=f"{inst.name}-start-values")
            params = ET.SubElement(pset, _q("ssv", "Parameters"))
            for var_name, value in inst.parameters.items():
                _parameter_element(params, scenario, inst, info, var_name, value)
        if inst.step is not None:
            ET.SubElement(_annotation(comp, OSP_TYPE), _q("osp", "StepSizeHint"),
                          value=_osp_seconds(inst.step))
    if scenario.connections:
        connections = ET.SubElement(system, _q("ssd", "Connections"))
        for conn in scenario.connections:
            elem = ET.SubElement(connections, _q("ssd", "Connection"),
                                 startElement=conn.source[0], startConnector=conn.source[1],
                                 endElement=conn.target[0], endConnector=conn.target[1])
            if conn.converts or conn.factor != 1.0 or conn.offset != 0.0:
                ET.SubElement(elem, _q("ssc", "LinearTransformation"),
                              factor=_xs_double(conn.factor), offset=_xs_double(conn.offset))
    if units:
        units_elem = ET.SubElement(root, _q("ssd", "Units"))
        for unit_name, base in units.items():
            unit = ET.SubElement(units_elem, _q("ssc", "Unit"), name=unit_name)
            attrs = {k: str(getattr(base, k)) for k in _BASE_UNITS if getattr(base, k, 0)}
            if getattr(base, "factor", 1.0) != 1.0:
                attrs["factor"] = _xs_double(base.factor)
            if getattr(base, "offset", 0.0) != 0.0:
                attrs["offset"] = _xs_double(base.offset)
            ET.SubElement(unit, _q("ssc", "BaseUnit"), attrs)
    experiment = ET.SubElement(root, _q("ssd", "DefaultExperiment"),
                               startTime=_xs_double(scenario.start_time),
                               stopTime=_xs_double(scenario.stop_time))
    ours = ET.SubElement(_annotation(experiment, UAMS_TYPE), _q("uams", "Scenario"),
                         step=_xs_double(scenario.step), algorithm=scenario.algorithm)
    if scenario.record_interval is not None:
        ours.set("recordInterval", _xs_double(scenario.record_interval))
    for inst in scenario.instances:
        if inst.step is not None:
            ET.SubElement(ours, _q("uams", "Instance"), name=inst.name, step=_xs_double(inst.step))
    for text in scenario.record:
        ET.SubElement(ours, _q("uams", "Record"), variable=text)
    algorithm = ET.SubElement(_annotation(experiment, OSP_TYPE), _q("osp", "Algorithm"))
    ET.SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), baseStepSize=_osp_seconds(scenario.step))
    ET.indent(root)
    return ET.ElementTree(root)


def export_ssp(scenario: Scenario, path: Path) -> Path:
    """Write ``scenario`` as an SSP 1.0 archive at ``path`` (``.ssp``); returns the path.

    Every distinct FMU file is stored once, as ``resources/<first instance using it>.fmu``.
    The archive is written beside ``path`` and renamed into place, so a failure leaves no
    half-written file. InputError for a bad scenario, a missing FMU or an unknown variable.
    """
    path = Path(path)
    if path.suffix.lower() != ".ssp":
        raise InputError(f"{path}: expected a file name ending in .ssp")
    check_experiment(scenario)
    infos: dict[str, FmuInfo] = {}
    sources: dict[str, str] = {}
    files: dict[Path, str] = {}  # resolved FMU file -> archive name
    taken: set[str] = set()
    for inst in scenario.instances:
        infos[inst.name] = read_fmu(inst.fmu)
        key = Path(inst.fmu).resolve()
        if key not in files:
            stem, n = _file_stem(inst.name), 1
            arcname = f"resources/{stem}.fmu"
            while arcname.lower() in taken:
                n += 1
                arcname = f"resources/{stem}_{n}.fmu"
            taken.add(arcname.lower())
            files[key] = arcname
        sources[inst.name] = quote(files[key])
    for conn in scenario.connections:
        for end in (conn.source, conn.target):
            if end[0] not in infos:
                raise InputError(f"{scenario.source}: connection {conn}: unknown instance "
                                    f"{end[0]!r}; instances are {', '.join(infos)}")
    tree = _ssd_tree(scenario, path.stem or "system", infos, sources)
    partial = path.with_name(path.name + ".partial")
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(SSD_NAME, ET.tostring(tree.getroot(), encoding="UTF-8", xml_declaration=True))
            for fmu, arcname in files.items():
                z.write(fmu, arcname)
        partial.replace(path)
    finally:
        partial.unlink(missing_ok=True)
    return path


# ---------------------------------------------------------------------------------------- import

def _extract(path: Path, extract_dir: Path | None) -> Path:
    if not zipfile.is_zipfile(path):
        raise InputError(f"{path}: not an SSP archive: expected a zip file")
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        check_entries(path, names)
        if SSD_NAME not in names:
            raise InputError(f"{path}: no {SSD_NAME} at the archive's root; an .ssp must "
                                f"contain one")
        dest = Path(extract_dir) if extract_dir is not None else path.with_suffix(".extracted")
        if dest.exists():
            if (dest / EXTRACT_MARKER).is_file():
                shutil.rmtree(dest)
            elif not dest.is_dir() or any(dest.iterdir()):
                raise InputError(f"{path}: extraction folder {dest} exists and was not made "
                                    "by import_ssp; expected it absent or empty (or pass extract_dir)")
        dest.mkdir(parents=True, exist_ok=True)
        (dest / EXTRACT_MARKER).write_text(f"extracted from {path.resolve()}\n")
        z.extractall(dest)
    return dest


def _parse_xml(file: Path, label: str) -> ET.Element:
    try:
        return ET.parse(file).getroot()
    except ET.ParseError as err:
        raise InputError(f"{label}: malformed XML: {err}") from None
    except OSError as err:
        raise InputError(f"{label}: cannot be read: {err}") from None


class _Reader:
    """Reads one SSD: ``label`` names it in messages, sources are relative to ``ssd_dir`` and,
    for an .ssp, must stay inside ``confine`` (the extraction folder)."""

    def __init__(self, label: str, ssd_dir: Path, confine: Path | None):
        self.label, self.ssd_dir, self.confine = label, ssd_dir, confine

    def error(self, what: str) -> InputError:
        return InputError(f"{self.label}: {what}")

    def number(self, elem: ET.Element, attr: str, where: str, default: float | None = None) -> float | None:
        text = elem.get(attr)
        if text is None:
            return default
        try:
            return float(text.strip())
        except ValueError:
            raise self.error(f"{where}: {attr}={text!r}: expected a number") from None

    def boolean(self, elem: ET.Element, where: str) -> bool:
        text = (elem.get("value") or "").strip()
        if text in ("true", "1"):
            return True
        if text in ("false", "0"):
            return False
        raise self.error(f"{where}: value={text!r}: expected true or false")

    def local_file(self, reference: str, where: str) -> Path:
        """A source URI as a file path, confined to the extraction folder for an .ssp."""
        uri = urlparse(reference)
        if uri.scheme == "file":
            path = Path(url2pathname(uri.path))
        elif uri.scheme and len(uri.scheme) > 1:
            raise self.error(f"{where}: source {reference!r}: expected a relative path or file: URI")
        else:
            path = self.ssd_dir / unquote(reference)
        if self.confine is not None:
            resolved = path.resolve()
            if not resolved.is_relative_to(self.confine.resolve()):
                raise self.error(f"{where}: source {reference!r} points outside the archive; "
                                 "expected a file inside the .ssp")
        if not path.is_file():
            raise self.error(f"{where}: source {reference!r}: file {path} not found")
        return path

    def parameters(self, comp: ET.Element, where: str) -> dict[str, float | bool]:
        values: dict[str, float | bool] = {}
        bindings = comp.find(_q("ssd", "ParameterBindings"))
        for k, binding in enumerate([] if bindings is None else bindings.findall(_q("ssd", "ParameterBinding"))):
            at = f"{where}: parameter binding {k + 1}"
            if binding.find(_q("ssd", "ParameterMapping")) is not None:
                raise self.error(f"{at}: ssd:ParameterMapping is not supported; expected names "
                                 "that are the FMU's variable names")
            btype = binding.get("type", "application/x-ssp-parameter-set")
            if btype != "application/x-ssp-parameter-set":
                raise self.error(f"{at}: type {btype!r}: expected application/x-ssp-parameter-set")
            prefix = binding.get("prefix", "")
            if binding.get("source") is not None:
                if binding.get("sourceBase", "SSD") != "SSD":
                    raise self.error(f"{at}: sourceBase={binding.get('sourceBase')!r}: expected SSD")
                file = self.local_file(binding.get("source"), at)
                pset, set_label = _parse_xml(file, f"{self.label}: {file.name}"), f"{at} ({file.name})"
            else:
                holder = binding.find(_q("ssd", "ParameterValues"))
                pset = None if holder is None else holder.find(_q("ssv", "ParameterSet"))
                set_label = at
                if pset is None:
                    raise self.error(f"{at}: expected a source attribute or an inline "
                                     "ssd:ParameterValues/ssv:ParameterSet")
            if pset.tag != _q("ssv", "ParameterSet"):
                raise self.error(f"{set_label}: expected an ssv:ParameterSet, found {pset.tag}")
            params = pset.find(_q("ssv", "Parameters"))
            for param in [] if params is None else params.findall(_q("ssv", "Parameter")):
                name = param.get("name")
                if not name:
                    raise self.error(f"{set_label}: an ssv:Parameter without a name")
                at_p = f"{set_label}: parameter {name}"
                real, integer = param.find(_q("ssv", "Real")), param.find(_q("ssv", "Integer"))
                boolean = param.find(_q("ssv", "Boolean"))
                if real is not None:
                    values[prefix + name] = self.number(real, "value", at_p)
                elif integer is not None:
                    text = integer.get("value", "")
                    try:
                        values[prefix + name] = float(int(text))
                    except ValueError:
                        raise self.error(f"{at_p}: value={text!r}: expected an integer") from None
                elif boolean is not None:
                    values[prefix + name] = self.boolean(boolean, at_p)
                else:
                    raise self.error(f"{at_p}: expected an ssv:Real, ssv:Integer or ssv:Boolean "
                                     "value (String, Enumeration and Binary are not supported)")
        return values


def _annotations(elem: ET.Element | None, kind: str) -> list[ET.Element]:
    if elem is None:
        return []
    holder = elem.find(_q("ssd", "Annotations"))
    if holder is None:
        return []
    return [a for a in holder.findall(_q("ssc", "Annotation")) if a.get("type") == kind]


def import_ssp(path: Path, step: float | None = None, extract_dir: Path | None = None) -> Scenario:
    """Read an ``.ssp`` archive or a bare ``.ssd`` file into a Scenario.

    Base step, algorithm, instance steps and recording come from our
    ``org.uams-cosim.scenario`` annotation when the file has one; otherwise the base step is
    OSP's ``FixedStepAlgorithm baseStepSize`` if given, else ``step`` (default 1e-3 s), the
    instance steps are OSP's ``StepSizeHint`` values, the algorithm is "jacobi" (what libcosim
    runs) and nothing is chosen for recording. ``step`` is thus the fallback for files that
    do not say; to override a file's step use :meth:`Scenario.with_overrides`.
    The stop time is ``DefaultExperiment stopTime`` (1 s when absent). A start value given in
    several parameter bindings takes the last one (libcosim applies only the first binding).
    ``extract_dir`` replaces the default extraction folder ``<name>.extracted`` of an .ssp.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: SSP file not found")
    if path.suffix.lower() == ".ssd":
        ssd_file, reader = path, _Reader(str(path), path.parent, None)
    else:
        folder = _extract(path, extract_dir)
        ssd_file, reader = folder / SSD_NAME, _Reader(f"{path}: {SSD_NAME}", folder, folder)
    root = _parse_xml(ssd_file, reader.label)
    if root.tag != _q("ssd", "SystemStructureDescription"):
        raise reader.error(f"root element {root.tag}: expected ssd:SystemStructureDescription "
                           f"in namespace {SSD_NS}")
    system = root.find(_q("ssd", "System"))
    if system is None:
        raise reader.error("no ssd:System element: expected one")
    instances, connectors = _read_components(reader, system)
    connections = _read_connections(reader, system, connectors)
    experiment = root.find(_q("ssd", "DefaultExperiment"))
    start_time = stop_time = None
    if experiment is not None:
        start_time = reader.number(experiment, "startTime", "ssd:DefaultExperiment")
        stop_time = reader.number(experiment, "stopTime", "ssd:DefaultExperiment")
    settings = dict(step=step if step is not None else DEFAULT_STEP, algorithm=DEFAULT_ALGORITHM,
                    record_interval=None, record=())
    ours = _annotations(experiment, UAMS_TYPE) or _annotations(root, UAMS_TYPE)
    if ours:
        _read_our_annotation(reader, ours[0], instances, settings)
    else:
        _read_osp_annotations(reader, experiment, system, instances, settings)
    scenario = Scenario(
        instances=tuple(instances.values()), connections=tuple(connections),
        stop_time=1.0 if stop_time is None else stop_time,
        start_time=0.0 if start_time is None else start_time, source=str(path), **settings)
    check_experiment(scenario)
    return scenario


def _read_components(reader: _Reader, system: ET.Element):
    instances: dict[str, Instance] = {}
    connectors: dict[str, dict[str, str]] = {}  # element -> connector -> kind
    elements = system.find(_q("ssd", "Elements"))
    if elements is None or len(elements) == 0:
        raise reader.error("ssd:System has no ssd:Elements: expected at least one ssd:Component")
    for elem in elements:
        if elem.tag != _q("ssd", "Component"):
            raise reader.error(f"element {elem.get('name')!r} is {elem.tag}; only ssd:Component "
                               "(FMUs) is supported, not nested systems or signal dictionaries")
        name = elem.get("name")
        if not name:
            raise reader.error("an ssd:Component without a name")
        where = f"component {name}"
        if name in instances:
            raise reader.error(f"{where}: the name is used twice; expected unique names")
        ctype = elem.get("type", FMU_TYPE)
        if ctype != FMU_TYPE:
            raise reader.error(f"{where}: type {ctype!r}: expected {FMU_TYPE}")
        source = elem.get("source")
        if not source:
            raise reader.error(f"{where}: no source attribute: expected the FMU's path")
        fmu = reader.local_file(source, where)
        kinds = {}
        holder = elem.find(_q("ssd", "Connectors"))
        for c in [] if holder is None else holder.findall(_q("ssd", "Connector")):
            if not c.get("name"):
                raise reader.error(f"{where}: an ssd:Connector without a name")
            kinds[c.get("name")] = c.get("kind", "")
        connectors[name] = kinds
        instances[name] = Instance(name, fmu, reader.parameters(elem, where))
    return instances, connectors


def _read_connections(reader: _Reader, system: ET.Element, connectors: dict[str, dict[str, str]]):
    connections = []
    holder = system.find(_q("ssd", "Connections"))
    for k, elem in enumerate([] if holder is None else holder.findall(_q("ssd", "Connection"))):
        ends = []
        for side in ("start", "end"):
            element, connector = elem.get(f"{side}Element"), elem.get(f"{side}Connector")
            where = f"connection {k + 1} ({elem.get('startElement')}.{elem.get('startConnector')} -> " \
                    f"{elem.get('endElement')}.{elem.get('endConnector')})"
            if not element:
                raise reader.error(f"{where}: no {side}Element; connections to the system's own "
                                   "connectors are not supported, expected two components")
            if element not in connectors:
                raise reader.error(f"{where}: unknown {side}Element {element!r}; expected one of "
                                   f"the components {', '.join(connectors)}")
            if connector not in connectors[element]:
                raise reader.error(f"{where}: component {element} has no connector {connector!r}; "
                                   f"its connectors are {', '.join(connectors[element]) or 'none'}")
            ends.append((element, connector))
        start_kind, end_kind = (connectors[e][c] for e, c in ends)
        if start_kind in ("input", "parameter") and end_kind in ("output", "calculatedParameter"):
            ends.reverse()  # SSP: start/end do not say the direction; the kinds do
        factor, offset, converts = 1.0, 0.0, False
        transform = elem.find(_q("ssc", "LinearTransformation"))
        if transform is not None:
            factor = reader.number(transform, "factor", where, 1.0)
            offset = reader.number(transform, "offset", where, 0.0)
            converts = True
        others = [c.tag for c in elem if c.tag.startswith(f"{{{SSC_NS}}}")
                  and c.tag.endswith("Transformation") and c is not transform]
        if others:
            raise reader.error(f"{where}: {others[0]}: only ssc:LinearTransformation is supported")
        connections.append(Connection(ends[0], ends[1], factor, offset, converts))
    return connections


def _read_our_annotation(reader: _Reader, annotation: ET.Element, instances: dict[str, Instance],
                         settings: dict) -> None:
    where = f"annotation {UAMS_TYPE}"
    body = annotation.find(_q("uams", "Scenario"))
    if body is None:
        raise reader.error(f"{where}: expected a uams:Scenario element ({UAMS_NS})")
    settings["step"] = reader.number(body, "step", where, settings["step"])
    algorithm = body.get("algorithm", DEFAULT_ALGORITHM)
    if algorithm not in ALGORITHMS:
        raise reader.error(f"{where}: algorithm {algorithm!r}: expected one of {ALGORITHMS}")
    settings["algorithm"] = algorithm
    settings["record_interval"] = reader.number(body, "recordInterval", where)
    for elem in body.findall(_q("uams", "Instance")):
        name = elem.get("name")
        if name not in instances:
            raise reader.error(f"{where}: step for unknown component {name!r}; expected one of "
                               f"{', '.join(instances)}")
        instances[name] = Instance(name, instances[name].fmu, instances[name].parameters,
                                   reader.number(elem, "step", f"{where}: instance {name}"))
    record = []
    for elem in body.findall(_q("uams", "Record")):
        text = elem.get("variable", "")
        if text.partition(".")[0] not in instances or not text.partition(".")[2]:
            raise reader.error(f"{where}: record variable {text!r}: expected "
                               "'component.variable' of a known component")
        record.append(text)
    settings["record"] = tuple(record)


def _read_osp_annotations(reader: _Reader, experiment: ET.Element | None, system: ET.Element,
                          instances: dict[str, Instance], settings: dict) -> None:
    for annotation in _annotations(experiment, OSP_TYPE):
        fixed = annotation.find(f"{_q('osp', 'Algorithm')}/{_q('osp', 'FixedStepAlgorithm')}")
        if fixed is not None:
            settings["step"] = reader.number(fixed, "baseStepSize", f"annotation {OSP_TYPE}",
                                             settings["step"])
    elements = system.find(_q("ssd", "Elements"))
    for elem in elements:
        for annotation in _annotations(elem, OSP_TYPE):
            hint = annotation.find(_q("osp", "StepSizeHint"))
            if hint is not None:
                name = elem.get("name")
                value = reader.number(hint, "value", f"component {name}: osp:StepSizeHint")
                inst = instances[name]
                instances[name] = Instance(name, inst.fmu, inst.parameters, value)
