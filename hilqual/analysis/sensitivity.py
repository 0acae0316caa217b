"""Which parameters move the motor-hose mode: d(ζ)/d(ln p) and d(f)/d(ln p), ranked.

For each numeric rig parameter (and environment parameter when the scenario has one) the
closed loop is linearised with ``p·e^{±δ}`` at the instants of the nominal window
(:mod:`hilqual.analysis.ensemble`); each port's motor-hose mode is tracked from the nominal
model of each instant to the perturbed one by eigenvector similarity
(:func:`hilqual.analysis.modes.match_mode`), and the median over the instants of the central
differences gives ``d(ζ)/d(ln p)`` [1] and ``d(f)/d(ln p)`` [Hz] (one-sided when ``p·e^{+δ}``
or ``p·e^{−δ}`` leaves the parameter's range).

**Frozen operating point (default).**  The perturbed models are taken at the nominal run's
states, the parameter changed in the step function only: the local effect of the parameter
on the loop's dynamics.  Re-running the scenario with the perturbed rig (``rerun=True``)
adds the shift of the operating point, but the twin's trajectory is not a smooth function of
its parameters (sensor noise, quantisers, stick-slip and the gear ripple move the instants'
shaft positions, and the window's damping ratios spread over 0.1-0.6 at P3): at P3 that
noise floor was about ±0.4 in d(ζ)/d(ln p) — the shock-valve gain, which cannot act at
300 psi, came out +0.43.  Parameters that only shape the trajectory (initial temperature and
angle, the supply flow reference, the noise levels) have no frozen-point effect.

The perturbed runs use the controller tables calibrated on the **nominal** rig: what a lab
has (tables made once), and what separates a parameter's effect on the loop from the
recalibration it would prompt.  Left out, with the reason in :data:`EXCLUDED`: the step
counts of the amplifier (a small change rounds to the same delay), whole numbers, zeros (no
logarithm), temperatures (not a scale: 5 % of an absolute temperature is 15 K; their effect
is the viscosity ratio, which the viscous coefficients' own entries carry).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from hilqual.analysis.ensemble import SAMPLES, WINDOW_S, window_models
from hilqual.analysis.linearize import OperatingPoint, model_at
from hilqual.analysis.modes import match_mode, modes, motor_hose_mode
from hilqual.errors import InputError
from hilqual.rig.params import RIG_SCHEMA, RigParameters
from hilqual.rig.scenario import loop_with

__all__ = ["Sensitivity", "sensitivities", "rig_parameter_keys", "EXCLUDED", "LOG_STEP"]

#: δ of the perturbation p·e^{±δ} [1]
LOG_STEP = 0.05
_STEP_COUNT = "a whole number of controller steps: a 5 % change rounds to the same delay"
_TEMPERATURE = "a temperature, not a scale (its effect is the viscosity ratio: see the viscous coefficients)"
#: parameters not perturbed, and why
EXCLUDED = {
    "timing.controller_step": "the controller step itself (every filter and clock is counted in it)",
    "timing.plant_substep": "numerical: the integration converges to 0.1 % when it is halved",
    "amplifier.clock_period": _STEP_COUNT, "amplifier.command_latency": _STEP_COUNT,
    "amplifier.speed_latency": _STEP_COUNT, "amplifier.speed_sample_offset": _STEP_COUNT,
    "gear_motor.tooth_count": "a whole number of teeth",
    "environment.differentiator_window": "a whole number of samples",
    "oil.reference_temperature": _TEMPERATURE, "thermal.ambient_temperature": _TEMPERATURE,
    "thermal.initial_temperature": _TEMPERATURE,
}


@dataclass(frozen=True)
class Sensitivity:
    """Effect of one parameter on one port's motor-hose mode.

    Attributes
    ----------
    parameter : str  dotted key (``hose.bulk_modulus``, ``environment.inertia``)
    port : str  ``a`` or ``b``
    d_damping_d_log : float  d(ζ)/d(ln p) [1]
    d_frequency_hz_d_log : float  d(f)/d(ln p) [Hz]
    nominal_damping, nominal_frequency_hz : float  the window's medians [1], [Hz]
    similarity : float  least eigenvector similarity of the tracked modes [1] (1: the same mode)
    one_sided : bool
    """

    parameter: str
    port: str
    d_damping_d_log: float
    d_frequency_hz_d_log: float
    nominal_damping: float
    nominal_frequency_hz: float
    similarity: float
    one_sided: bool

    def as_dict(self) -> dict:
        return {k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                for k, v in dataclasses.asdict(self).items()}


def rig_parameter_keys(rig: RigParameters) -> list[str]:
    """Dotted keys of the rig's numeric, non-zero parameters not in :data:`EXCLUDED`."""
    return [f"{section}.{key}" for section, specs in RIG_SCHEMA.items() for key in specs
            if f"{section}.{key}" not in EXCLUDED and rig[f"{section}.{key}"] != 0.0]


def _perturbed(rig: RigParameters, scenario, key: str, factor: float):
    """(rig, scenario) with the parameter ``key`` scaled by ``factor``; None when out of range."""
    if key.startswith("environment."):
        env = scenario.environment
        name = key.partition(".")[2]
        values = dict(env.values)
        values[name] = values[name] * factor
        new_env = dataclasses.replace(env, values=MappingProxyType(values))
        return rig, dataclasses.replace(scenario, environment=new_env)
    section, _, name = key.partition(".")
    unit = RIG_SCHEMA[section][name].unit
    try:
        return rig.with_overrides({key: f"{rig[key] * factor!r} {unit}"}), scenario
    except InputError:
        return None


def _environment_keys(scenario) -> list[str]:
    env = scenario.environment
    if env is None:
        return []
    return [f"environment.{k}" for k, v in env.values.items()
            if f"environment.{k}" not in EXCLUDED and isinstance(v, float) and v != 0.0 and math.isfinite(v)]


def _mode_pairs(reference_modes, models):
    """(reference, tracked, similarity) per instant with a reference mode."""
    for reference, model in zip(reference_modes, models):
        if reference is not None:
            mode, similarity = match_mode(reference, modes(model)[0])
            if mode is not None:
                yield reference, mode, similarity


def _frozen(points, rig: RigParameters, scenario) -> list:
    """The nominal instants with the loop constants of ``rig`` and ``scenario``'s environment."""
    loop = loop_with(points[0].loop, rig, scenario.environment)
    return [model_at(OperatingPoint(p.prepared._replace(loop=loop), p.k0, p.state)) for p in points]


def _models(nominal, rig, scenario, at, rerun: bool, **window):
    if rerun:
        return window_models(rig, scenario, at, **window).models
    return _frozen(nominal.points, rig, scenario)


def _derivatives(found, runs, log_step):
    """Median over instants of the central (or one-sided) differences of ζ and f; least similarity."""
    ends = {sign: {id(r): (m, sim) for r, m, sim in _mode_pairs(found, models)} for sign, models in runs.items()}
    d_zeta, d_freq, similarity = [], [], []
    for reference in (f for f in found if f is not None):
        up = ends.get(1, {}).get(id(reference), (reference, 1.0)) if 1 in runs else (reference, 1.0)
        down = ends.get(-1, {}).get(id(reference), (reference, 1.0)) if -1 in runs else (reference, 1.0)
        if (1 in runs and id(reference) not in ends[1]) or (-1 in runs and id(reference) not in ends[-1]):
            continue
        span = log_step * len(runs)
        d_zeta.append((up[0].damping_ratio - down[0].damping_ratio) / span)
        d_freq.append((up[0].frequency_hz - down[0].frequency_hz) / span)
        similarity.append(min(up[1], down[1]))
    if not d_zeta:
        return math.nan, math.nan, 0.0
    return float(np.median(d_zeta)), float(np.median(d_freq)), float(min(similarity))


def sensitivities(rig: RigParameters, scenario, at: float, *, tables, seed: int = 0, window_s: float = WINDOW_S,
                  samples: int = SAMPLES, log_step: float = LOG_STEP, keys=None,
                  rerun: bool = False) -> list[Sensitivity]:
    """Ranked sensitivities of each port's motor-hose mode (largest |d(ζ)/d(ln p)| first).

    Parameters
    ----------
    rig, scenario : the nominal rig and scenario
    at : float  operating time [s]; window_s [s], samples: the window of instants
    tables : Tables  calibrated on the nominal rig, used for every perturbed model
    keys : list of str, optional  parameters to perturb (default every rig and environment one)
    rerun : bool  re-run the scenario with each perturbed rig (see the module docstring)
    """
    window = {"window_s": window_s, "samples": samples, "tables": tables, "seed": seed}
    nominal = window_models(rig, scenario, at, **window)
    ports = {}
    for port in ("a", "b"):
        found = [motor_hose_mode(modes(m)[0], port) for m in nominal.models]
        if any(f is not None for f in found):
            ports[port] = found
    keys = rig_parameter_keys(rig) + _environment_keys(scenario) if keys is None else list(keys)
    result = []
    for key in keys:
        runs = {}
        for sign in (1, -1):
            changed = _perturbed(rig, scenario, key, math.exp(sign * log_step))
            if changed is not None:
                runs[sign] = _models(nominal, changed[0], changed[1], at, rerun, **window)
        if not runs:
            continue
        for port, found in ports.items():
            present = [f for f in found if f is not None]
            d_zeta, d_freq, similarity = _derivatives(found, runs, log_step)
            result.append(Sensitivity(
                key, port, d_zeta, d_freq, float(np.median([f.damping_ratio for f in present])),
                float(np.median([f.frequency_hz for f in present])), similarity, len(runs) == 1))
    return sorted(result, key=lambda s: -abs(s.d_damping_d_log) if math.isfinite(s.d_damping_d_log) else 0.0)
