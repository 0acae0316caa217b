"""Hand-made FMU archives for the malformed-FMU tests (no binary is ever loaded)."""

from __future__ import annotations

import zipfile
from pathlib import Path

__all__ = ["write_fake_fmu", "CONTRACT_VARIABLES"]

#: (name, causality, FMI 2.0 type) of a complete contract
CONTRACT_VARIABLES = (
    ("valve_cmd_v", "input", "Real"), ("mode_a", "input", "Integer"),
    ("mode_b", "input", "Integer"), ("ref_a", "input", "Real"), ("ref_b", "input", "Real"),
    ("pressure_a_pa", "output", "Real"), ("speed_meas_a_rad_s", "output", "Real"),
)


def _variable(index: int, name: str, causality: str, kind: str, unit: str | None) -> str:
    variability = "discrete" if kind == "Integer" else "continuous"
    start = ' start="0"' if causality == "input" else ""
    unit_text = f' unit="{unit}"' if unit else ""
    return (f'    <ScalarVariable name="{name}" valueReference="{index}" causality="{causality}" '
            f'variability="{variability}"><{kind}{start}{unit_text}/></ScalarVariable>\n')


def write_fake_fmu(path: Path, *, version: str = "2.0", co_simulation: bool = True,
                   model_exchange: bool = False, variables=CONTRACT_VARIABLES,
                   binary: bool = True, units: dict | None = None) -> Path:
    """An FMI 2.0-style archive whose modelDescription.xml says what the test needs."""
    units = units or {}
    body = "".join(_variable(i, name, causality, kind, units.get(name))
                   for i, (name, causality, kind) in enumerate(variables))
    outputs = "".join(f'      <Unknown index="{i + 1}"/>\n'
                      for i, (_, causality, _) in enumerate(variables) if causality == "output")
    interfaces = ""
    unit_definitions = "".join(f'    <Unit name="{u}"/>\n' for u in sorted(set(units.values())))
    if unit_definitions:
        unit_definitions = f"  <UnitDefinitions>\n{unit_definitions}  </UnitDefinitions>\n"
    structure = f"    <Outputs>\n{outputs}    </Outputs>\n" if outputs else ""
    if co_simulation:
        interfaces += '  <CoSimulation modelIdentifier="Fake"/>\n'
    if model_exchange:
        interfaces += '  <ModelExchange modelIdentifier="Fake"/>\n'
    xml = (f'<?xml version="1.0" encoding="UTF-8"?>\n'
           f'<fmiModelDescription fmiVersion="{version}" modelName="Fake" guid="{{00000000}}" '
           f'numberOfEventIndicators="0">\n{interfaces}{unit_definitions}'
           f'  <ModelVariables>\n{body}  </ModelVariables>\n'
           f'  <ModelStructure>\n{structure}  </ModelStructure>\n'
           f'</fmiModelDescription>\n')
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
        if binary:
            archive.writestr("binaries/linux64/Fake.so", b"not a library")
    return path
