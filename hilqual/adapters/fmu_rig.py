"""What an FMU rig is: its FMU checked against the contract of docs/FMU.md, and the
FMU-rig file (a TOML file with an ``[fmu]`` table) that maps other names and units.

An FMU-rig file::

    [meta]
    name = "my-emulator"
    description = "Simulink model of the Ramden rig, exported as FMI 3.0 co-simulation"

    [fmu]
    file = "emulator.fmu"            # relative to this file
    parameters = "gatech-2005"       # rig file (path relative to this file, or a bundled name)
                                     # whose values the harness side uses; default the thesis rig
    start = { seed_offset = 3 }      # FMU parameters set before initialisation (numbers)
    sensor_full_scale = { pressure_a_pa = "3000 psi", pressure_b_pa = "3000 psi" }

    [fmu.inputs]                     # harness input -> FMU variable (and unit)
    valve_cmd_v = "u_valve"
    ref_a = { variable = "refA", units = { speed = "rpm", pressure = "bar" } }

    [fmu.outputs]                    # trace column -> FMU variable (and unit)
    pressure_a_pa = { variable = "pA", unit = "bar" }
    speed_meas_a_rad_s = { variable = "wA", unit = "rpm" }

Every problem -- a file that is not a zip or not an FMU, an FMI version other than 2.0 or
3.0, a model-exchange-only FMU, no binary for this platform, a missing input, an unknown
key, a unit pint cannot read -- is an :class:`FmuError` naming the file and the problem.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from pydantic import BaseModel, ConfigDict, ValidationError

from hilqual._toml import read_toml
from hilqual.adapters.base import column_unit
from hilqual.errors import InputError, RigFileError
from hilqual.rig import TRACE_COLUMNS, load_rig
from hilqual.units import registry

__all__ = ["FmuError", "FmuRig", "FmuVariable", "Conversion", "REQUIRED_INPUTS",
           "OPTIONAL_INPUTS", "OPTIONAL_PARAMETERS", "load_fmu_rig", "fmu_rig_from_fmu",
           "is_fmu_rig_file", "HARNESS_COLUMNS"]

#: Inputs every FMU rig must have (docs/FMU.md).
REQUIRED_INPUTS = ("valve_cmd_v", "mode_a", "mode_b", "ref_a", "ref_b")
#: Inputs set each step when the FMU has them: name -> unit.
OPTIONAL_INPUTS = {"pulse_compensation": "dimensionless", "supply_flow_m3_s": "m^3/s"}
#: Parameters (or inputs) set once before initialisation when the FMU has them: name -> unit.
OPTIONAL_PARAMETERS = {
    "pressure_design": "dimensionless", "supply_on": "dimensionless", "seed": "dimensionless",
    "initial_pressure_a_pa": "Pa", "initial_pressure_b_pa": "Pa",
    "initial_speed_a_rad_s": "rad/s", "initial_speed_b_rad_s": "rad/s",
    "initial_temperature_c": "degC",
}
#: Trace columns the harness writes itself (what it commanded), never read from the FMU.
HARNESS_COLUMNS = ("time_s", "valve_cmd_v", "ref_pressure_a_pa", "ref_pressure_b_pa",
                   "ref_speed_a_rad_s", "ref_speed_b_rad_s")
_REFERENCE_UNITS = {"torque": "N*m", "speed": "rad/s", "pressure": "Pa", "off": "dimensionless"}


class FmuError(InputError):
    """An FMU or FMU-rig file that cannot be used (names the file and the problem)."""


@dataclass(frozen=True)
class Conversion:
    """``si = scale * value + offset``: a linear unit conversion (pint; offsets for degC/degF)."""

    scale: float = 1.0
    offset: float = 0.0

    @classmethod
    def between(cls, from_unit: str, to_unit: str) -> "Conversion":
        """The conversion of values in ``from_unit`` to ``to_unit`` (same dimension)."""
        ureg = registry()
        zero = ureg.Quantity(0.0, from_unit).m_as(to_unit)
        one = ureg.Quantity(1.0, from_unit).m_as(to_unit)
        return cls(float(one - zero), float(zero))

    def inverse(self) -> "Conversion":
        return Conversion(1.0 / self.scale, -self.offset / self.scale)

    def apply(self, value):
        return self.scale * value + self.offset


@dataclass(frozen=True)
class FmuVariable:
    """One FMU variable the harness sets or reads.

    Attributes
    ----------
    role : str  the contract name (``ref_a``, ``pressure_a_pa`` ...)
    name : str  the FMU's variable name
    value_reference : int
    type : str  FMI type name (``Real``, ``Float64``, ``Integer``, ``Int32``, ``Boolean`` ...)
    to_si : Conversion  FMU unit -> SI (outputs); for inputs SI -> FMU is ``to_si.inverse()``
    mode_units : dict  ``ref_x`` only: mode -> Conversion FMU unit -> SI
    """

    role: str
    name: str
    value_reference: int
    type: str
    to_si: Conversion = Conversion()
    mode_units: Mapping[str, Conversion] = field(default_factory=dict)


class _Mapped(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    variable: str
    unit: str | None = None
    units: dict[str, str] | None = None


class _FmuTable(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    file: str
    parameters: str | None = None
    start: dict[str, float | int | bool] = {}
    sensor_full_scale: dict[str, str] = {}
    inputs: dict[str, str | _Mapped] = {}
    outputs: dict[str, str | _Mapped] = {}


class _Meta(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    name: str | None = None
    description: str = ""
    citation: str = ""


class _FmuRigFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    meta: _Meta = _Meta()
    fmu: _FmuTable


@dataclass(frozen=True)
class FmuRig:
    """An FMU checked against the contract, with its variables resolved.

    Attributes
    ----------
    fmu_path : Path
    rig_file : Path or None  the FMU-rig file, when there is one
    name, description : str
    fmi_version : str  ``2.0`` or ``3.0``
    guid : str  GUID (2.0) or instantiation token (3.0)
    model_identifier : str  of the co-simulation interface
    inputs : dict  role -> FmuVariable (required and optional inputs present)
    parameters_in_fmu : dict  role -> FmuVariable (optional parameters present)
    outputs : dict  trace column -> FmuVariable
    start : dict  FMU variable name -> (FmuVariable, value) set before initialisation
    sensor_full_scale : dict  column -> full scale [Pa]
    parameters_file : str or None  the rig file for the harness side (None: thesis rig)
    """

    fmu_path: Path
    rig_file: Path | None
    name: str
    description: str
    fmi_version: str
    guid: str
    model_identifier: str
    inputs: Mapping[str, FmuVariable]
    parameters_in_fmu: Mapping[str, FmuVariable]
    outputs: Mapping[str, FmuVariable]
    start: Mapping[str, tuple]
    sensor_full_scale: Mapping[str, float]
    parameters_file: str | None

    def load_parameters(self):
        """The rig file of the harness side (:func:`hilqual.rig.load_rig`)."""
        return load_rig(self.parameters_file)


def is_fmu_rig_file(path: str | Path) -> bool:
    """True when ``path`` is a TOML file with an ``[fmu]`` table (an FMU-rig file)."""
    path = Path(path)
    if path.suffix.lower() != ".toml" or not path.is_file():
        return False
    return "fmu" in read_toml(path, what="rig file", error=RigFileError)


def load_fmu_rig(path: str | Path) -> FmuRig:
    """Read an FMU-rig file and check its FMU (see the module docstring).

    Raises
    ------
    FmuError
        Unknown key, missing ``fmu.file``, bad unit, or any problem of the FMU itself.
    """
    path = Path(path)
    raw = read_toml(path, what="FMU rig file", error=FmuError)
    try:
        spec = _FmuRigFile.model_validate(raw)
    except ValidationError as exc:
        error = exc.errors()[0]
        key = ".".join(str(p) for p in error["loc"] if not str(p).startswith(("str", "_Mapped")))
        raise FmuError(error["msg"], file=str(path), key=key or None) from None
    fmu_path = (path.parent / spec.fmu.file).resolve()
    parameters = spec.fmu.parameters
    if parameters is not None and (path.parent / parameters).is_file():
        parameters = str((path.parent / parameters).resolve())
    full_scale = {}
    for column, text in spec.fmu.sensor_full_scale.items():
        if column not in TRACE_COLUMNS or column_unit(column) != "Pa":
            raise FmuError("sensor_full_scale names a pressure column of docs/CONTRACTS.md "
                           "(pressure_a_pa, ...)", file=str(path), key=f"fmu.sensor_full_scale.{column}")
        full_scale[column] = _quantity(text, "Pa", path, f"fmu.sensor_full_scale.{column}")
    return _resolve(fmu_path, rig_file=path, name=spec.meta.name, description=spec.meta.description,
                    inputs=spec.fmu.inputs, outputs=spec.fmu.outputs, start=spec.fmu.start,
                    full_scale=full_scale, parameters_file=parameters)


def fmu_rig_from_fmu(path: str | Path) -> FmuRig:
    """An FMU used as it is (``--rig model.fmu``): contract names, SI or declared units."""
    return _resolve(Path(path).resolve(), rig_file=None, name=None, description="", inputs={},
                    outputs={}, start={}, full_scale={}, parameters_file=None)


def _quantity(text: str, unit: str, file: Path, key: str) -> float:
    from hilqual.units import parse_quantity

    return parse_quantity(text, unit, file=str(file), key=key)


def _model_description(fmu_path: Path):
    """The FMU's model description, or FmuError saying why it is not a usable FMU."""
    import fmpy
    from fmpy.model_description import ValidationError as FmpyValidationError

    where = str(fmu_path)
    if not fmu_path.is_file():
        raise FmuError("no such FMU file", file=where)
    if not zipfile.is_zipfile(fmu_path):
        raise FmuError("not an FMU: the file is not a zip archive", file=where)
    with zipfile.ZipFile(fmu_path) as archive:
        names = set(archive.namelist())
    if "modelDescription.xml" not in names:
        raise FmuError("not an FMU: no modelDescription.xml in the archive", file=where)
    version = _fmi_version(fmu_path)
    if version not in ("2.0", "3.0"):
        raise FmuError(f"FMI version {version} is not supported: export FMI 2.0 or 3.0 "
                       "co-simulation", file=where)
    try:
        md = fmpy.read_model_description(str(fmu_path), validate=True)
    except FmpyValidationError as exc:
        raise FmuError(f"invalid modelDescription.xml: {'; '.join(exc.problems)}", file=where) from None
    except Exception as exc:  # noqa: BLE001 - fmpy raises plain exceptions for bad XML
        raise FmuError(f"invalid modelDescription.xml ({type(exc).__name__}: {exc})", file=where) from None
    if md.fmiVersion not in ("2.0", "3.0"):
        raise FmuError(f"FMI version {md.fmiVersion} is not supported: export FMI 2.0 or 3.0 "
                       "co-simulation", file=where)
    if md.coSimulation is None:
        raise FmuError("the FMU has no co-simulation interface (model exchange only): export it "
                       "for co-simulation (it brings its own solver)", file=where)
    platform = fmpy.platform if md.fmiVersion == "2.0" else fmpy.platform_tuple
    library = f"binaries/{platform}/{md.coSimulation.modelIdentifier}{fmpy.sharedLibraryExtension}"
    if library not in names:
        raise FmuError(f"no binary for this platform ({library} missing from the archive)", file=where)
    return md


def _fmi_version(fmu_path: Path) -> str:
    """The ``fmiVersion`` attribute of the archive's modelDescription.xml (read before the
    schema check, so an FMI 1.0 FMU is told so rather than shown schema errors)."""
    from lxml import etree

    parser = etree.XMLParser(resolve_entities=False, no_network=True, huge_tree=False)
    try:
        with zipfile.ZipFile(fmu_path) as archive, archive.open("modelDescription.xml") as handle:
            root = etree.parse(handle, parser).getroot()
    except (etree.XMLSyntaxError, OSError, zipfile.BadZipFile) as exc:
        raise FmuError(f"modelDescription.xml is not readable XML ({exc})", file=str(fmu_path)) from None
    return str(root.get("fmiVersion", "(none)"))


def _declared_conversion(variable, column: str, where: str) -> Conversion:
    """FMU unit -> SI from the variable's declared unit (Modelica ``N.m`` spelling accepted)."""
    unit = getattr(variable, "unit", None) or getattr(getattr(variable, "declaredType", None), "unit", None)
    target = column_unit(column)
    if not unit:
        return Conversion()
    try:
        return Conversion.between(unit.replace(".", "*"), target)
    except Exception:  # noqa: BLE001 - pint raises several kinds
        raise FmuError(f"variable {variable.name!r} declares unit {unit!r}, which is not "
                       f"convertible to {target}: give the unit in [fmu.outputs]", file=where) from None


def _conversion(unit: str, target: str, where: str, key: str) -> Conversion:
    try:
        return Conversion.between(unit, target)
    except Exception:  # noqa: BLE001 - pint raises several kinds
        raise FmuError(f"unit {unit!r} is not a unit of {target}", file=where, key=key) from None


def _mapped(entry) -> tuple[str, str | None, dict | None]:
    if isinstance(entry, str):
        return entry, None, None
    return entry.variable, entry.unit, entry.units


@dataclass(frozen=True)
class _Lookup:
    """The FMU's variables by name, the mapping tables, and where errors point."""

    by_name: Mapping[str, Any]
    inputs: Mapping[str, Any]
    outputs: Mapping[str, Any]
    where: str
    has_rig_file: bool

    def find(self, role: str, table: Mapping, causalities: tuple[str, ...]):
        """(variable or None, unit, units, the FMU name looked for)."""
        variable_name, unit, units = _mapped(table.get(role, role))
        variable = self.by_name.get(variable_name)
        if variable is None or variable.causality not in causalities:
            variable = None
        return variable, unit, units, variable_name


def _check_tables(look: _Lookup) -> None:
    known = set(REQUIRED_INPUTS) | set(OPTIONAL_INPUTS) | set(OPTIONAL_PARAMETERS)
    for role in look.inputs:
        if role not in known:
            raise FmuError(f"unknown harness input (known: {', '.join(sorted(known))})",
                           file=look.where, key=f"fmu.inputs.{role}")
    for column in look.outputs:
        if column not in TRACE_COLUMNS or column in HARNESS_COLUMNS:
            raise FmuError("not a trace column the FMU can provide (docs/CONTRACTS.md; the "
                           "harness writes time_s, valve_cmd_v and the ref_ columns itself)",
                           file=look.where, key=f"fmu.outputs.{column}")


def _variable(role: str, variable, conversion: Conversion = Conversion(), modes=None) -> FmuVariable:
    return FmuVariable(role, variable.name, variable.valueReference, variable.type, conversion,
                       modes or {})


def _resolve_inputs(look: _Lookup) -> dict[str, FmuVariable]:
    """Required and optional inputs; ``ref_x`` gets one conversion per port mode."""
    resolved = {}
    for role in (*REQUIRED_INPUTS, *OPTIONAL_INPUTS):
        variable, unit, units, variable_name = look.find(role, look.inputs, ("input",))
        key = f"fmu.inputs.{role}"
        if variable is None:
            if role in REQUIRED_INPUTS:
                raise FmuError(f"missing required input variable {variable_name!r} ({role}; "
                               "docs/FMU.md)", file=look.where, key=key if look.has_rig_file else role)
            continue
        if role in ("ref_a", "ref_b"):
            modes = {mode: _conversion((units or {}).get(mode, si), si, look.where, f"{key}.units.{mode}")
                     for mode, si in _REFERENCE_UNITS.items()}
            resolved[role] = _variable(role, variable, modes=modes)
            continue
        si = "V" if role == "valve_cmd_v" else OPTIONAL_INPUTS.get(role, "dimensionless")
        resolved[role] = _variable(role, variable,
                                   _conversion(unit, si, look.where, key) if unit else Conversion())
    return resolved


def _resolve_parameters(look: _Lookup) -> dict[str, FmuVariable]:
    resolved = {}
    for role, si in OPTIONAL_PARAMETERS.items():
        variable, unit, _, _ = look.find(role, look.inputs, ("parameter", "input"))
        if variable is not None:
            conversion = _conversion(unit, si, look.where, f"fmu.inputs.{role}") if unit else Conversion()
            resolved[role] = _variable(role, variable, conversion)
    return resolved


def _resolve_outputs(look: _Lookup) -> dict[str, FmuVariable]:
    resolved = {}
    for column in TRACE_COLUMNS:
        if column in HARNESS_COLUMNS:
            continue
        variable, unit, _, variable_name = look.find(column, look.outputs, ("output",))
        if variable is None:
            if column in look.outputs:
                raise FmuError(f"no output variable {variable_name!r} in the FMU",
                               file=look.where, key=f"fmu.outputs.{column}")
            continue
        conversion = (_conversion(unit, column_unit(column), look.where, f"fmu.outputs.{column}")
                      if unit else _declared_conversion(variable, column, look.where))
        resolved[column] = _variable(column, variable, conversion)
    if not resolved:
        raise FmuError("the FMU has none of the trace outputs of docs/CONTRACTS.md "
                       "(speed_meas_a_rad_s, pressure_a_pa, ...): map its names in [fmu.outputs]",
                       file=look.where)
    return resolved


def _resolve_start(look: _Lookup, start: Mapping, harness: set[str]) -> dict[str, tuple]:
    resolved = {}
    for variable_name, value in start.items():
        variable = look.by_name.get(variable_name)
        key = f"fmu.start.{variable_name}"
        if variable is None or variable.causality not in ("parameter", "input"):
            raise FmuError("no parameter or input of that name in the FMU", file=look.where, key=key)
        if variable_name in harness:
            raise FmuError("set by the harness from each experiment (docs/FMU.md); it cannot "
                           "be a start value", file=look.where, key=key)
        resolved[variable_name] = (_variable(variable_name, variable), value)
    return resolved


def _resolve(fmu_path: Path, *, rig_file, name, description, inputs, outputs, start, full_scale,
             parameters_file) -> FmuRig:
    md = _model_description(fmu_path)
    look = _Lookup({v.name: v for v in md.modelVariables}, inputs, outputs,
                   str(rig_file or fmu_path), rig_file is not None)
    _check_tables(look)
    resolved_inputs, resolved_parameters = _resolve_inputs(look), _resolve_parameters(look)
    harness = {v.name for v in (*resolved_inputs.values(), *resolved_parameters.values())}
    guid = md.guid if md.fmiVersion == "2.0" else md.instantiationToken
    return FmuRig(fmu_path=fmu_path, rig_file=None if rig_file is None else Path(rig_file),
                  name=name or md.modelName, description=description or (md.description or ""),
                  fmi_version=md.fmiVersion, guid=guid,
                  model_identifier=md.coSimulation.modelIdentifier, inputs=resolved_inputs,
                  parameters_in_fmu=resolved_parameters, outputs=_resolve_outputs(look),
                  start=_resolve_start(look, start, harness), sensor_full_scale=full_scale,
                  parameters_file=parameters_file)
