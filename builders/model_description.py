"""Complete the modelDescription.xml that pythonfmu writes, so FMI validation passes.

pythonfmu 0.7 leaves out what FMI 2.0 asks of a co-simulation FMU: units and their
definitions, ModelStructure/InitialUnknowns and the output dependencies (direct
feedthrough). It also marks the FMU as needing an external tool. This module adds or fixes
those from the slave's own declarations (units, output_dependencies), nothing else.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET

from .units import base_unit_attributes

CAPABILITIES = dict(
    needsExecutionTool="false",
    canHandleVariableCommunicationStepSize="true",
    canInterpolateInputs="false",
    canBeInstantiatedOnlyOncePerProcess="false",
    canGetAndSetFMUstate="false",
    canSerializeFMUstate="false",
    canNotUseMemoryManagementFunctions="true",
)


def complete(xml_text: bytes, units: dict[str, str],
             output_dependencies: dict[str, tuple[str, ...]], description: str) -> bytes:
    """Return the completed modelDescription.xml for a slave's declarations."""
    root = ET.fromstring(xml_text)
    root.set("description", " ".join(description.split()))
    cs = root.find("CoSimulation")
    for key, value in CAPABILITIES.items():
        cs.set(key, value)

    variables = root.find("ModelVariables").findall("ScalarVariable")
    index = {v.get("name"): i + 1 for i, v in enumerate(variables)}
    for var in variables:
        unit = units.get(var.get("name"))
        if unit is not None:
            var.find("Real").set("unit", unit)
    _add_unit_definitions(root, sorted(set(units.values())))
    _write_structure(root, variables, index, output_dependencies)
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def _add_unit_definitions(root: ET.Element, unit_names: list[str]) -> None:
    if not unit_names:
        return
    definitions = ET.Element("UnitDefinitions")
    for name in unit_names:
        unit = ET.SubElement(definitions, "Unit", name=name)
        ET.SubElement(unit, "BaseUnit", base_unit_attributes(name))
    # UnitDefinitions precede TypeDefinitions/LogCategories/DefaultExperiment/ModelVariables
    position = list(root).index(root.find("CoSimulation")) + 1
    root.insert(position, definitions)


def _write_structure(root, variables, index, output_dependencies) -> None:
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    inputs = {v.get("name") for v in variables if v.get("causality") == "input"}
    exact_parameters = [index[v.get("name")] for v in variables
                        if v.get("causality") == "parameter"]
    outputs = [v for v in variables if v.get("causality") == "output"]
    for name, deps in output_dependencies.items():
        unknown = set(deps) - inputs
        if name not in index or unknown:
            raise ValueError(f"output_dependencies of {name!r} name no such output/inputs: "
                             f"{sorted(unknown) or name}")
    if not outputs:
        return
    out_node = ET.SubElement(structure, "Outputs")
    init_node = ET.SubElement(structure, "InitialUnknowns")
    for var in outputs:
        name = var.get("name")
        feedthrough = sorted(index[d] for d in output_dependencies.get(name, ()))
        ET.SubElement(out_node, "Unknown", index=str(index[name]),
                      dependencies=" ".join(map(str, feedthrough)))
        initial = sorted(set(feedthrough) | set(exact_parameters))
        ET.SubElement(init_node, "Unknown", index=str(index[name]),
                      dependencies=" ".join(map(str, initial)))
