"""The experiment schema of the catalogue: every key of an experiment file (pydantic models,
unknown keys rejected).

One TOML file = one experiment.  Every value with a unit is a string (``"300 psi"``,
``"2.1 gpm"``, ``"0.1 normalized"``) parsed once into SI floats; the original wording of each
signal is kept (``spec.wording``).  Keys (see ``experiments/README.md`` for a full example):

Top level
    ``id``        str, begins with a figure id it reproduces: ``"S1-speed-chirp"``
    ``title``     str
    ``figures``   list of figure ids of ``reference_data/thesis/figures.toml``; contains the
                  id's prefix.  Optional: a lab's own experiment (``figures`` absent or
                  ``[]``) claims no thesis figure and carries its own ``[[criteria]]``
    ``rig``       rig name in ``reference_data/rigs/`` (``"gatech-2005"``) or a path to a rig
                  file (relative to the experiment file); default ``"gatech-2005"``
    ``duration``  time > 0 and at most :data:`MAX_DURATION_S` (20 min), e.g. ``"12 s"``
    ``seed``      int 0 … 2³²−1 (noise generators), default 0
    ``notes``     free text
    ``expected_unfit``  the thesis's words and page where the 2005 rig itself failed this
                  experiment (C1, C2, B5, Z3 only, REQUIREMENTS.md): its H1 and requirements are
                  expected to fail (an expected failure does not fail the gate, a pass does)
``[setup]``
    ``pressure_controller``  ``"P1"`` (PID only, Fig. 14) | ``"P2"`` (lookup + D, Fig. 15) |
                             ``"P3"`` (final, Fig. 23; default)
    ``pulse_compensation``   bool or a 0/1 signal (on then off, Z4); default false
    ``supply``               ``"regulated"`` (Moog valve held at ``supply_flow``; default) |
                             ``"off"``
    ``supply_flow``          flow, default ``"6 gpm"``
    ``oil_temperature``      initial oil temperature, default ``"30 degC"``
``[ports.a]``, ``[ports.b]`` (a = rod side, b = cap side; both required)
    ``mode``       ``"speed"`` | ``"pressure"`` | ``"environment"``
    ``reference``  a signal (see :mod:`hilqual.catalogue.signals`) in speed or pressure units;
                   required for speed/pressure, forbidden for environment
``[valve]``
    ``command``    a signal of the PVG 32 command in volts, bare numbers allowed, 3…9 V;
                   default ``{kind = "hold", value = 6.0}`` (neutral)
``[environment]`` (required when a port is in environment mode, forbidden otherwise)
    ``kind``       ``"infinite_cylinder_flow_to_pressure"`` |
                   ``"infinite_cylinder_pressure_to_flow"`` | ``"backhoe_boom"``
    other keys     passed to the environment as written (unit strings, numbers, booleans);
                   each must parse as a quantity; the environment validates them
``[[metrics]]``
    ``name``       the metric's name, ending in its unit's suffix (:func:`hilqual.units.metric_unit`:
                   ``_hz``, ``_psi``, ``_s``, ...), unique in the experiment
    ``kind``       one of :data:`hilqual.qualify.kinds.METRIC_KINDS`
    ``input``      trace column of the reference/input (optional)
    ``output``     trace column measured
    ``window``     ``["1 s", "11 s"]``, inside [0, duration] (optional)
    ``options``    table of keyword arguments for the metric (optional, passed through)
``[[criteria]]``, a thesis figure's check
    ``figure``     a figure id of this experiment's ``figures``
    ``metric``     one of this experiment's ``metrics`` names, with a check in figures.toml
    ``band``       optional narrower band (same forms as figures.toml); never wider
``[[criteria]]``, the user's own (no ``figure``): kind ``user``, provenance ``user``, required
by the gate (a lab writes it as its acceptance test; see README)
    ``name``       the criterion's name, unique in the experiment: ``"leak-at-1500-psi"``
    ``metric``     one of this experiment's ``metrics`` names
    ``band``       required: ``{ at_most = 5.0 }`` and the other figures.toml forms
    ``reason``     optional: why the band is what it is (shown in the report)
``[sweep]``
    ``"dotted.key" = [value, ...]``: run the experiment once per combination; the key must
    exist in the file (``environment.inertia``) or address the rig (``rig.…``)
``[trace_baseline]`` (optional; :mod:`hilqual.catalogue.baseline`)
    ``signals``, ``time_tolerance``, ``relative_tolerance``, ``value_tolerance``: which
    trace columns are compared with the approved run's traces, and the tube's tolerances

The models are in their own modules, by what they hold, and are all importable from here:
:mod:`hilqual.catalogue.sections` (``[setup]``, ``[ports]``, ``[valve]``, ``[bench]``,
``[environment]``), :mod:`hilqual.catalogue.metric_specs` (``[[metrics]]``, ``[[criteria]]``),
:mod:`hilqual.catalogue.baseline` (``[trace_baseline]``), :mod:`hilqual.catalogue.experiment`
(the top-level keys, the whole file) and :mod:`hilqual.catalogue.consistency` (the checks
across keys).  This module keeps the list above and :data:`SECTION_EXAMPLES`.
"""

from __future__ import annotations

from hilqual.catalogue.baseline import EXAMPLE as _BASELINE_EXAMPLE
from hilqual.catalogue.baseline import TraceBaseline
from hilqual.catalogue.consistency import consistency_problems, trace_columns
from hilqual.catalogue.experiment import MAX_DURATION_S, Experiment
from hilqual.catalogue.index import EXAMPLES
from hilqual.catalogue.metric_specs import CriterionSpec, MetricSpec, finite_band
from hilqual.catalogue.sections import (
    ABSOLUTE_ZERO_C,
    ENVIRONMENT_KINDS,
    PORT_MODES,
    Bench,
    Environment,
    EnvironmentPort,
    Port,
    Ports,
    PressurePort,
    PressureSignal,
    Setup,
    SpeedPort,
    SpeedSignal,
    Switch,
    SwitchSignal,
    Valve,
    ValveSignal,
)

__all__ = [
    "Bench",
    "PORT_MODES",
    "ENVIRONMENT_KINDS",
    "ABSOLUTE_ZERO_C",
    "SECTION_EXAMPLES",
    "MAX_DURATION_S",
    "finite_band",
    "Setup",
    "SpeedPort",
    "PressurePort",
    "EnvironmentPort",
    "Port",
    "Ports",
    "Valve",
    "Environment",
    "SpeedSignal",
    "PressureSignal",
    "ValveSignal",
    "SwitchSignal",
    "Switch",
    "MetricSpec",
    "CriterionSpec",
    "Experiment",
    "TraceBaseline",
    "consistency_problems",
    "trace_columns",
]

#: One valid entry per top-level key, shown in parse errors.
SECTION_EXAMPLES = {
    **EXAMPLES,
    "rig": 'rig = "gatech-2005"',
    "duration": 'duration = "12 s"',
    "seed": "seed = 0",
    "expected_unfit": 'expected_unfit = "the pressure control scheme was largely ineffective (p. 71)"',
    "notes": 'notes = "free text"',
    "setup": '[setup] pressure_controller = "P3", pulse_compensation = false, '
             'supply = "regulated", supply_flow = "6 gpm", oil_temperature = "30 degC"',
    "ports": '[ports.a] mode = "speed", reference = {kind = "hold", value = "0.1 normalized"}'
             ' / [ports.b] mode = "pressure", reference = {kind = "hold", value = "100 psi"}',
    "valve": '[valve] command = {kind = "sequence", points = [["0 s", 6.0], ["2 s", 5.25]]}',
    "bench": '[bench] port = "a", flow = "3.5 gpm", supply_pressure = "1000 psi"',
    "environment": '[environment] kind = "infinite_cylinder_pressure_to_flow", '
                   'mass = "30000 lb", viscous_friction = "600 lbf/normalized"',
    "metrics": '[[metrics]] name = "bandwidth_90deg_hz", kind = "chirp", '
               'input = "ref_speed_a_rad_s", output = "speed_meas_a_rad_s", '
               'window = ["1 s", "11 s"]',
    "criteria": '[[criteria]] figure = "S1", metric = "bandwidth_90deg_hz"  or, your own: '
                '[[criteria]] name = "leak-at-1500-psi", metric = "leak_speed_normalized", '
                'band = { at_most = 0.005 }',
    "sweep": '[sweep] "environment.inertia" = ["1000 kg*m^2", "250 kg*m^2"]',
    "trace_baseline": _BASELINE_EXAMPLE,
}
