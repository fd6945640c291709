"""Hand-made FMU archives for the master's input checks (no working binary inside)."""
from __future__ import annotations

import zipfile
from pathlib import Path

VARIABLE = ('<ScalarVariable name="{name}" valueReference="{vr}" causality="{causality}" '
            'variability="{variability}"{initial}><{type}{unit}{start}/></ScalarVariable>')


def model_description(name="Fake", fmi_version="2.0", cosim=True, variables=()) -> str:
    """variables: (name, type, causality, unit or None)."""
    rows, outputs = [], []
    for vr, (var, type_, causality, unit) in enumerate(variables):
        variability = "fixed" if causality == "parameter" else (
            "continuous" if type_ == "Real" else "discrete")
        start = ' start="0"' if causality in ("input", "parameter") else ""
        rows.append(VARIABLE.format(
            name=var, vr=vr, causality=causality, variability=variability, type=type_,
            initial=' initial="exact"' if causality == "parameter" else "",
            unit=f' unit="{unit}"' if unit else "", start=start))
        if causality == "output":
            outputs.append(f'<Unknown index="{vr + 1}" dependencies=""/>')
    interface = (f'<CoSimulation modelIdentifier="{name}"/>' if cosim
                 else f'<ModelExchange modelIdentifier="{name}"/>')
    structure = f"<Outputs>{''.join(outputs)}</Outputs>" if outputs else ""
    return (f'<?xml version="1.0" encoding="UTF-8"?><fmiModelDescription fmiVersion="{fmi_version}" '
            f'modelName="{name}" guid="{{fake-{name}}}">{interface}<ModelVariables>{"".join(rows)}'
            f'</ModelVariables><ModelStructure>{structure}</ModelStructure></fmiModelDescription>')


def make_fmu(path: Path, xml: str | None, extra: dict[str, bytes] | None = None,
             identifier: str = "Fake") -> Path:
    with zipfile.ZipFile(path, "w") as z:
        if xml is not None:
            z.writestr("modelDescription.xml", xml)
        z.writestr(f"binaries/linux64/{identifier}.so", b"not a library")
        for name, data in (extra or {}).items():
            z.writestr(name, data)
    return path
