"""What ``hilqual size`` computes and prints (the command line is :mod:`hilqual.cli.size`).

::

    hilqual size --q-max "7.5 gpm" --p-max "1700 psi" --qdot-max "20 gpm/s"
                 [--natural-frequency "4.7 Hz"]
    hilqual size --experiment B6-boom-stop-inertia [--set environment.inertia="250 kg*m^2"]
                 [--window 2 7] [--catalogue DIR]
    common: [--rig PATH] [--servo-motors FILE] [--gear-motors FILE]
            [--coupling-inertia J] [--viscous-friction B] [--loop-bandwidth F]
            [--json] [--plot PATH.png|PATH.svg]

The environment's q_max, p_max and q̇_max are given, or taken from the experiment's
environment under its valve command with an ideal actuator (:mod:`hilqual.sizing.ideal`;
its natural frequency is then the oil-column frequency of
:func:`hilqual.environments.feasibility.emulation_figures`).  Every servo motor × gear motor
of ``reference_data/actuators/`` is checked (:mod:`hilqual.sizing.check`); the optimal
displacement per servo motor is given in closed form.  Prints a table, or ``--json``;
``--plot`` writes required torque against displacement.

Exit codes: 0 at least one combination passes every check; 1 none does; 2 bad or missing
input (the message names the option or the file and key, and nothing is written).
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from hilqual.errors import InputError
from hilqual.sizing.catalogue import load_gear_motors, load_servo_motors
from hilqual.sizing.check import SizingInputs, SizingResult, size
from hilqual.sizing.plot import PLOT_SUFFIXES, plot_sizing
from hilqual.units import convert, quantity_problem

__all__ = ["run", "sizing_document", "format_table"]

_DIRECT = ("q_max", "p_max", "qdot_max")
_OPTION = {"q_max": "--q-max", "p_max": "--p-max", "qdot_max": "--qdot-max"}
#: option -> (SI unit, lower bound, inclusive, example)
_QUANTITIES = {
    "q_max": ("m^3/s", 0.0, False, '"7.5 gpm"'),
    "p_max": ("Pa", 0.0, False, '"1700 psi"'),
    "qdot_max": ("m^3/s^2", 0.0, True, '"20 gpm/s"'),
    "natural_frequency": ("Hz", 0.0, False, '"4.7 Hz"'),
    "coupling_inertia": ("kg*m^2", 0.0, True, '"0.0181 lbf*in*s^2"'),
    "viscous_friction": ("N*m*s/rad", 0.0, True, '"5e-4 N*m*s/rad"'),
    "loop_bandwidth": ("Hz", 0.0, False, '"11 Hz"'),
}
_RPM, _IN3_REV, _GPM = "rpm", "in^3/rev", "gpm"


def _quantity(args, name: str) -> float | None:
    """The option's value in SI, or None when not given; InputError naming the option."""
    text = getattr(args, name)
    if text is None:
        return None
    unit, low, inclusive, example = _QUANTITIES[name]
    option = "--" + name.replace("_", "-")
    value, problem = quantity_problem(text, unit)
    if problem is not None:
        raise InputError(problem, key=option)
    if value < low or (value == low and not inclusive):
        rule = "must not be negative" if inclusive else "must be positive"
        raise InputError(f"{rule}, got {text!r}; write e.g. {example}", key=option)
    return value


def _mode(args) -> str:
    given = [n for n in _DIRECT if getattr(args, n) is not None]
    if args.experiment is not None:
        if given:
            raise InputError(f"give either --experiment or {_OPTION[given[0]]} (with the other "
                             "two), not both", key="--experiment")
        return "experiment"
    if not given:
        raise InputError("no environment to size: give --q-max, --p-max and --qdot-max, "
                         'or --experiment ID (e.g. --q-max "7.5 gpm" --p-max "1700 psi" '
                         '--qdot-max "20 gpm/s")', key="--q-max")
    missing = [n for n in _DIRECT if getattr(args, n) is None]
    if missing:
        raise InputError(f"missing: {', '.join(_OPTION[n] for n in missing)} (all three of "
                         "--q-max, --p-max, --qdot-max are needed)", key=_OPTION[missing[0]])
    for option in ("window", "set"):
        if getattr(args, option):
            raise InputError("only with --experiment", key=f"--{option}")
    return "given"


def _loop_bandwidth_default() -> tuple[float, str]:
    from hilqual.qualify.figures import load_figures

    row = load_figures()["S1"]
    value, problem = quantity_problem(row.values["bandwidth"], "Hz")
    if problem is not None:  # pragma: no cover - figures.toml is validated data
        raise InputError(problem, key="S1.values.bandwidth")
    return value, f"thesis {row.figure}, p. {row.page}, S1"


def _experiment_environment(args):
    """(rig, environment, valve command [V], experiment) of ``--experiment`` with ``--set``."""
    from hilqual.catalogue.loader import load_catalogue, load_experiment
    from hilqual.rig import load_rig
    from hilqual.sizing.ideal import physical_environment
    from hilqual.rig.params import split_overrides
    from hilqual.suite.session import DEFAULT_CATALOGUE, parse_set_pairs

    catalogue = load_catalogue(args.catalogue or DEFAULT_CATALOGUE)
    try:
        experiment = catalogue.get(args.experiment)
    except KeyError:
        raise InputError(f"unknown experiment {args.experiment!r}; known: "
                         f"{', '.join(catalogue.ids())}", file=str(catalogue.directory),
                         key="--experiment") from None
    if experiment.environment is None:
        with_env = [e.id for e in catalogue if e.environment is not None]
        raise InputError(f"experiment {experiment.id!r} has no [environment], nothing to size; "
                         f"experiments with one: {', '.join(with_env)}", key="--experiment")
    pairs = parse_set_pairs(args.set)
    rig_path = args.rig or experiment.rig_path
    rig = load_rig(rig_path)
    rig_overrides, experiment_overrides = split_overrides(pairs)
    if experiment_overrides:
        experiment = load_experiment(experiment.source, overrides=experiment_overrides)
    if rig_overrides:
        rig = load_rig(rig_path, rig_overrides)
    environment = physical_environment(experiment.environment.kind,
                                       experiment.environment.parameters, rig,
                                       file=experiment.source)
    dt = rig["timing.controller_step"]
    command = experiment.valve.command.sample(np.arange(int(round(experiment.duration / dt))) * dt)
    return rig, environment, np.asarray(command, dtype=float), experiment


def _natural_frequency_hz(environment, rig, trace, window) -> float | None:
    """The oil-column frequency of :func:`~hilqual.environments.feasibility.emulation_figures`;
    for the boom at the largest moment arm of the window (the highest frequency it meets)."""
    from hilqual.environments.feasibility import emulation_figures

    arm = None
    if "env_moment_arm_m" in trace:
        in_window = trace if window is None else trace[trace["time_s"].between(*window)]
        arm = float(in_window["env_moment_arm_m"].max())
    return emulation_figures(environment, rig, moment_arm_m=arm).get("oil_column_frequency_hz")


def _from_experiment(args) -> tuple:
    """(rig, q_max, p_max, q̇_max, natural frequency, source description, trace, window)."""
    from hilqual.sizing.ideal import requirements_of, simulate_ideal

    rig, environment, command, experiment = _experiment_environment(args)
    window = tuple(args.window) if args.window else None
    if window is not None and not 0.0 <= window[0] < window[1] <= experiment.duration:
        raise InputError(f"needs 0 <= START < STOP <= {experiment.duration:g} s (the "
                         f"experiment's duration), got {list(window)}", key="--window")
    supply = 0.0 if experiment.setup.supply == "off" else experiment.setup.supply_flow
    trace = simulate_ideal(environment, command, rig, supply_flow_m3_s=supply,
                           oil_temperature_c=experiment.setup.oil_temperature)
    found = requirements_of(trace, window)
    natural = _natural_frequency_hz(environment, rig, trace, window)
    source = {
        "kind": "experiment", "experiment": experiment.id, "environment": environment.name,
        "duration_s": experiment.duration, "window_s": list(window) if window else None,
        "natural_frequency_from": "oil column on the rig's hoses, hilqual.environments.feasibility",
        "peaks": {name: {"port": peak.port, "time_s": peak.time_s}
                  for name, peak in (("q_max", found.flow_max), ("p_max", found.pressure_max),
                                     ("qdot_max", found.flow_rate_max))},
    }
    return (rig, found.flow_max.value, found.pressure_max.value, found.flow_rate_max.value,
            natural, source, trace, window)


def _check_simulated(q_max: float, p_max: float, experiment: str) -> None:
    if not q_max > 0.0:
        raise InputError(f"the environment of {experiment!r} never moves under its valve "
                         "command (q_max = 0): nothing to size", key="--experiment")
    if not p_max > 0.0:
        raise InputError(f"the environment of {experiment!r} never pressurises (p_max <= 0): "
                         "nothing to size", key="--experiment")


def run(args: argparse.Namespace) -> int:
    """Run ``hilqual size``; 0 a combination passes, 1 none does."""
    from hilqual.rig import load_rig

    mode = _mode(args)
    given = {name: _quantity(args, name) for name in _QUANTITIES}
    if args.plot is not None and args.plot.suffix.lower() not in PLOT_SUFFIXES:
        raise InputError(f"plot file must end in {' or '.join(PLOT_SUFFIXES)}, got "
                         f"{args.plot.name!r}", key="--plot")
    servos = load_servo_motors(args.servo_motors)
    gears = load_gear_motors(args.gear_motors)
    trace = window = None
    if mode == "experiment":
        rig, q_max, p_max, qdot_max, natural, source, trace, window = _from_experiment(args)
        _check_simulated(q_max, p_max, args.experiment)
    else:
        rig = load_rig(args.rig)
        q_max, p_max, qdot_max, natural = (given["q_max"], given["p_max"], given["qdot_max"],
                                           None)
        source = {"kind": "given"}
    if given["natural_frequency"] is not None:
        natural = given["natural_frequency"]
        source["natural_frequency_from"] = "--natural-frequency"
    loop, loop_from = ((given["loop_bandwidth"], "--loop-bandwidth")
                       if given["loop_bandwidth"] is not None else _loop_bandwidth_default())
    inputs = SizingInputs(
        flow_max_m3_s=q_max, pressure_max_pa=p_max, flow_rate_max_m3_s2=qdot_max,
        natural_frequency_hz=natural,
        coupling_inertia_kg_m2=_or(given["coupling_inertia"], rig["motor.coupling_inertia"]),
        viscous_friction_n_m_s_rad=_or(given["viscous_friction"], rig["gear_motor.viscous_friction"]),
        loop_bandwidth_hz=loop,
        gear_inertia_per_displacement=rig["gear_motor.inertia"] / rig["gear_motor.displacement"])
    source.update(rig=rig.name, loop_bandwidth_from=loop_from)
    result = size(inputs, servos, gears)
    along = {} if trace is None else _trace_peaks(result, trace, window)
    if args.plot is not None:
        plot_sizing(result, servos, gears, args.plot)
    document = sizing_document(result, source, along)
    print(json.dumps(document, indent=2) if args.json else format_table(document))
    return 0 if result.any_passes else 1


def _trace_peaks(result: SizingResult, trace, window) -> dict:
    """(servo, gear) -> the largest torque along the trace (:func:`~hilqual.sizing.ideal.
    peak_shaft_torque_nm`): how much of ch. VI's worst case the run asks at once."""
    from hilqual.sizing.ideal import peak_shaft_torque_nm

    return {(c.servo_motor, c.gear_motor): peak_shaft_torque_nm(
        trace, c.inertia_kg_m2, result.inputs.viscous_friction_n_m_s_rad, c.displacement_m3_rad,
        window) for c in result.combinations}


def _or(value, default):
    return default if value is None else value


def _finite(value):
    """JSON has no inf or nan: null."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return None
    return value


def sizing_document(result: SizingResult, source: dict, along: dict | None = None) -> dict:
    """The JSON document of a sizing (SI, names with unit suffixes; inf/nan → null).

    ``along``: (servo, gear) -> Peak of the torque along the trace (experiment runs only);
    each combination then has ``torque_peak_along_run_nm`` and its time, else null.
    """
    i, along = result.inputs, along or {}

    def peak_of(c):
        peak = along.get((c.servo_motor, c.gear_motor))
        return {"torque_peak_along_run_nm": None if peak is None else peak.value,
                "torque_peak_along_run_at": None if peak is None else
                {"port": peak.port, "time_s": peak.time_s}}

    return {
        "schema": 1,
        "source": source,
        "inputs": {
            "q_max_m3_s": i.flow_max_m3_s, "p_max_pa": i.pressure_max_pa,
            "qdot_max_m3_s2": i.flow_rate_max_m3_s2,
            "natural_frequency_hz": _finite(i.natural_frequency_hz),
            "coupling_inertia_kg_m2": i.coupling_inertia_kg_m2,
            "viscous_friction_n_m_s_rad": i.viscous_friction_n_m_s_rad,
            "loop_bandwidth_hz": i.loop_bandwidth_hz,
            "gear_inertia_per_displacement_kg_rad_m": i.gear_inertia_per_displacement,
        },
        "required_bandwidth_hz": i.required_bandwidth_hz,
        "optima": [{
            "servo_motor": o.servo_motor, "displacement_m3_rad": _finite(o.displacement_m3_rad),
            "torque_required_nm": o.torque_required_nm, "torque_available_nm": o.torque_available_nm,
            "speed_required_rad_s": _finite(o.speed_required_rad_s),
            "speed_available_rad_s": o.speed_available_rad_s,
        } for o in result.optima],
        "combinations": [{
            "servo_motor": c.servo_motor, "gear_motor": c.gear_motor,
            "displacement_m3_rad": c.displacement_m3_rad, "inertia_kg_m2": c.inertia_kg_m2,
            "gear_inertia_from": c.gear_inertia_from,
            "torque_from_pressure_nm": c.torque_from_pressure_nm,
            "torque_from_flow_rate_nm": c.torque_from_flow_rate_nm,
            "torque_required_nm": c.torque_required_nm, "torque_available_nm": c.torque_available_nm,
            **peak_of(c),
            "speed_required_rad_s": c.speed_required_rad_s,
            "speed_available_rad_s": c.speed_available_rad_s,
            "pressure_required_pa": c.pressure_required_pa,
            "pressure_available_pa": c.pressure_available_pa,
            "bandwidth_required_hz": c.bandwidth_required_hz,
            "bandwidth_available_hz": _finite(c.bandwidth_available_hz),
            "bandwidth_torque_limited_hz": _finite(c.bandwidth_torque_limited_hz),
            "checks": dict(c.checks), "verdict": "pass" if c.passes else "fail",
            "reasons": list(c.reasons),
        } for c in result.combinations],
        "verdict": "pass" if result.any_passes else "fail",
    }


def _fmt(value, unit_from: str | None = None, unit_to: str | None = None, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "inf" if value is not None and value > 0 else "-"
    if unit_from is not None:
        value = convert(value, unit_from, unit_to)
    return f"{value:.{digits}g}"


def _align(rows: list[tuple[str, ...]]) -> list[str]:
    widths = [max(len(r[n]) for r in rows) for n in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return lines


def format_table(document: dict) -> str:
    """The sizing as text: inputs in the thesis's units, the optima, one row per combination."""
    i, source = document["inputs"], document["source"]
    peaks = source.get("peaks", {})

    def at(name):
        peak = peaks.get(name)
        return f"   (port {peak['port']}, t = {peak['time_s']:.3f} s)" if peak else ""

    what = (f"experiment {source['experiment']} ({source['environment']}, ideal actuator)"
            if source["kind"] == "experiment" else "given values")
    natural = i["natural_frequency_hz"]
    lines = [
        f"hilqual size: {what}, rig {source['rig']}",
        f"  q_max     {_fmt(i['q_max_m3_s'], 'm^3/s', _GPM)} GPM{at('q_max')}",
        f"  p_max     {_fmt(i['p_max_pa'], 'Pa', 'psi')} psi{at('p_max')}",
        f"  qdot_max  {_fmt(i['qdot_max_m3_s2'], 'm^3/s^2', 'gpm/s')} GPM/s{at('qdot_max')}",
        (f"  natural frequency {_fmt(natural, digits=3)} Hz ({source['natural_frequency_from']})"
         if natural is not None else "  natural frequency not known (--natural-frequency)"),
        f"  required bandwidth {_fmt(document['required_bandwidth_hz'], digits=3)} Hz; "
        f"loop bandwidth {_fmt(i['loop_bandwidth_hz'], digits=3)} Hz ({source['loop_bandwidth_from']})",
        f"  J = rotor + coupling {_fmt(i['coupling_inertia_kg_m2'], digits=3)} kg·m² + gear motor; "
        f"b = {_fmt(i['viscous_friction_n_m_s_rad'], digits=3)} N·m·s/rad",
        "",
        "optimal displacement (ch. VI: minimum of p_max·k_d + (J·qdot_max + b·q_max)/k_d):",
    ]
    rows = [("servo motor", "k_d* [in³/rev]", "torque [N·m] req / rated", "speed [rpm] req / rated")]
    for o in document["optima"]:
        rows.append((o["servo_motor"], _fmt(o["displacement_m3_rad"], "m^3/rad", _IN3_REV, 3),
                     f"{_fmt(o['torque_required_nm'], digits=3)} / {_fmt(o['torque_available_nm'], digits=3)}",
                     f"{_fmt(o['speed_required_rad_s'], 'rad/s', _RPM)} / "
                     f"{_fmt(o['speed_available_rad_s'], 'rad/s', _RPM)}"))
    lines += ["  " + line for line in _align(rows)] + [""]
    rows = [("servo motor", "gear motor", "k_d [in³/rev]", "torque [N·m] req / avail",
             "speed [rpm] req / avail", "bandwidth [Hz] req / avail", "verdict")]
    notes = []
    for c in document["combinations"]:
        rows.append((c["servo_motor"], c["gear_motor"],
                     _fmt(c["displacement_m3_rad"], "m^3/rad", _IN3_REV, 3),
                     f"{_fmt(c['torque_required_nm'], digits=3)} / {_fmt(c['torque_available_nm'], digits=3)}",
                     f"{_fmt(c['speed_required_rad_s'], 'rad/s', _RPM)} / "
                     f"{_fmt(c['speed_available_rad_s'], 'rad/s', _RPM)}",
                     f"{_fmt(c['bandwidth_required_hz'], digits=3)} / "
                     f"{_fmt(c['bandwidth_available_hz'], digits=3)}",
                     c["verdict"]))
        name = f"  {c['servo_motor']} + {c['gear_motor']}: "
        if c["torque_peak_along_run_nm"] is not None:
            at_peak = c["torque_peak_along_run_at"]
            notes.append(f"{name}the run asks at most {_fmt(c['torque_peak_along_run_nm'], digits=3)} "
                         f"N·m at once (port {at_peak['port']}, t = {at_peak['time_s']:.3f} s) of "
                         f"the {_fmt(c['torque_required_nm'], digits=3)} N·m worst case")
        notes += [name + r for r in c["reasons"]]
    lines += _align(rows)
    if notes:
        lines += ["", "notes:", *notes]
    return "\n".join(lines)
