"""Loop margins and the linear model's bandwidth.

**Margins** of a loop broken at its command (python-control ``stability_margins``): the loop
is linearised with its command an input (held at what the closed loop commanded) and the
controller's output an output, the other loops closed; the loop transfer function is
``L = −G`` (the loop closes by ``u = y``, python-control takes negative feedback).

- Torque loops (port A, B: pressure or speed control): the amplifier reads the command only
  on its tick, once per period, so ``G`` is exact at the period's rate: command latched at
  the tick → the controller's command at the next tick.
- Flow loop (Moog command, every step): ``G`` is the lifted system's response at the
  input's own frequency (:meth:`LinearModel.frequency_response`), the periodic system's
  aliases left out: an approximation, close where the loop gain is far below the
  period's Nyquist frequency (125 Hz).

Margins come from the frequency response on a dense grid below the period's Nyquist
frequency (``stability_margins`` on an FRD: its polynomial method is ill-conditioned for
models of 40+ states).  Delay margin = phase margin / crossover frequency.  They are the
classical margins: with open-loop poles outside the unit circle (``unstable_open_loop``
> 0) the Nyquist criterion needs those encirclements too, and the margins alone do not say
the loop is stable.

**Bandwidth**: the −90° frequency of the model's response from a reference to a measured
output, by :func:`hilqual.metrics.frequency.bandwidth_phase` (the chirp metric's own).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hilqual.analysis.linearize import LOOPS, LinearModel, OperatingPoint, model_at
from hilqual.metrics.frequency import FrequencyResponse, bandwidth_phase
from hilqual.rig.controllers import MODE_PRESSURE, MODE_SPEED

__all__ = ["LoopMargins", "loop_margins", "unstable_modes", "loop_gain", "frequency_grid_hz", "bandwidth_90deg_hz",
           "active_loops", "input_channel", "INPUT_COLUMNS"]

#: frequency grid: points, lowest frequency [Hz], top as a share of the period's Nyquist [1]
GRID_POINTS, GRID_LOW_HZ, GRID_TOP_SHARE = 2000, 0.05, 0.995
_LOOP_KIND = {MODE_PRESSURE: "pressure", MODE_SPEED: "speed"}


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one loop (nan: no crossing below the period's Nyquist frequency).

    Attributes
    ----------
    loop : str  ``pressure_a``, ``speed_b``, ``flow``, ...
    gain_margin : float  [1] (``gain_margin_db`` in dB)
    phase_margin_deg : float  [deg]
    delay_margin_s : float  [s] extra loop delay that removes the phase margin
    crossover_hz : float  gain crossover [Hz]
    phase_crossover_hz : float  [Hz]
    stability_margin : float  least distance of L to −1 [1]
    unstable_open_loop : tuple of str  the most participating state of each open-loop mode with
        |z| > 1 (``angle_*``: a shift along the gear ripple's orbit, see the module docstring)
    exact : bool  False for the flow loop (the response at the input's frequency)
    """

    loop: str
    gain_margin: float
    phase_margin_deg: float
    delay_margin_s: float
    crossover_hz: float
    phase_crossover_hz: float
    stability_margin: float
    unstable_open_loop: tuple[str, ...]
    exact: bool

    @property
    def gain_margin_db(self) -> float:
        return 20.0 * math.log10(self.gain_margin) if self.gain_margin > 0 and math.isfinite(self.gain_margin) else math.nan

    def as_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("gain_margin", "gain_margin_db", "phase_margin_deg", "delay_margin_s",
                                             "crossover_hz", "phase_crossover_hz", "stability_margin")}
        out = {k: (float(v) if math.isfinite(v) else None) for k, v in out.items()}
        return {**out, "unstable_open_loop": list(self.unstable_open_loop), "exact": self.exact}


def frequency_grid_hz(model: LinearModel, per_step: bool = True) -> np.ndarray:
    """Log grid from 0.05 Hz to just below the Nyquist frequency [Hz] of the controller step
    (``per_step``: signals that change every step) or of the period (the latched torque)."""
    sample_s = model.step_s if per_step else model.period_s
    return np.geomspace(GRID_LOW_HZ, GRID_TOP_SHARE * 0.5 / sample_s, GRID_POINTS)


def active_loops(op: OperatingPoint) -> dict[str, str]:
    """Loops in use at the operating point: {loop name: LOOPS key} (pressure_a, speed_b, flow)."""
    out = {}
    for port, letter in ((0, "a"), (1, "b")):
        kind = _LOOP_KIND.get(int(op.loop.setup.modes[port]))
        if kind:
            out[f"{kind}_{letter}"] = letter
    if op.loop.setup.supply_on:
        out["flow"] = "flow"
    return out


def loop_gain(model: LinearModel, loop: str, frequency_hz: np.ndarray) -> np.ndarray:
    """``L = −G`` of the opened loop ``loop`` (a LOOPS key) on ``frequency_hz`` [1]."""
    _, channel, column = LOOPS[loop]
    if loop == "flow":
        return -model.frequency_response(channel, column, frequency_hz)
    g = model.lifted_response([model.input_index(channel, 0)], [model.output_index(column, 0)], frequency_hz)
    return -g[:, 0, 0]


def unstable_modes(models: list[LinearModel]) -> tuple[str, ...]:
    """The most participating state of each mode with |z| > 1, over the models (distinct, sorted)."""
    from hilqual.analysis.modes import modes

    names = set()
    for model in models:
        for mode in modes(model)[0]:
            if abs(mode.z) > 1.0:
                names.add(mode.dominant_states(top=1, min_share=0.0)[0][0])
    return tuple(sorted(names))


def _margins(name: str, frequency_hz: np.ndarray, loop_response: np.ndarray, unstable: tuple[str, ...],
             exact: bool) -> LoopMargins:
    import control

    gm, pm, sm, wpc, wgc, _ = control.stability_margins(control.frd(loop_response, 2 * np.pi * frequency_hz))
    f_gc, f_pc = wgc / (2 * np.pi), wpc / (2 * np.pi)
    delay = math.radians(pm) / wgc if math.isfinite(pm) and pm > 0 and wgc > 0 else math.nan
    return LoopMargins(name, float(gm), float(pm), float(delay), float(f_gc) if f_gc > 0 else math.nan,
                       float(f_pc) if f_pc > 0 else math.nan, float(sm), unstable, exact)


def loop_margins(op: OperatingPoint) -> dict[str, LoopMargins]:
    """Margins of every loop in use at the operating point, each broken at its command."""
    result = {}
    for name, key in active_loops(op).items():
        model = model_at(op, (key,))
        f = frequency_grid_hz(model, per_step=key == "flow")
        result[name] = _margins(name, f, loop_gain(model, key, f), unstable_modes([model]), exact=key != "flow")
    return result


#: trace column of an input -> the model's input channel
INPUT_COLUMNS = {"ref_pressure_a_pa": "ref_a", "ref_speed_a_rad_s": "ref_a", "ref_pressure_b_pa": "ref_b",
                 "ref_speed_b_rad_s": "ref_b", "valve_cmd_v": "valve"}


def input_channel(column: str) -> str:
    """The model input a trace column is the reference of (``ref_speed_a_rad_s`` → ``ref_a``)."""
    if column not in INPUT_COLUMNS:
        raise ValueError(f"{column!r} is not a reference or command column ({', '.join(INPUT_COLUMNS)})")
    return INPUT_COLUMNS[column]


def bandwidth_90deg_hz(model: LinearModel, input_column: str, output_column: str) -> float:
    """The model's −90° bandwidth from a reference column to an output column [Hz] (nan: none)."""
    f = frequency_grid_hz(model)
    response = model.frequency_response(input_channel(input_column), output_column, f)
    fr = FrequencyResponse(frequency_hz=f, response=response, coherence=np.ones(f.size),
                           valid=np.ones(f.size, dtype=bool), sample_rate_hz=1.0 / model.step_s,
                           segment_s=math.nan)
    return bandwidth_phase(fr)
