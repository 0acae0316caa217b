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

__all__ = ["LoopMargins", "loop_margins", "margins_of", "stable_gain_range", "closed_with_gain", "unstable_modes", "loop_gain", "frequency_grid_hz", "bandwidth_90deg_hz",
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
    stable_gain : (float, float)  loop-gain factors between which the closed loop is stable [1]
        (:func:`stable_gain_range`; meaningful with unstable open-loop poles too)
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
    stable_gain: tuple[float, float]
    unstable_open_loop: tuple[str, ...]
    exact: bool

    @property
    def gain_margin_db(self) -> float:
        return 20.0 * math.log10(self.gain_margin) if self.gain_margin > 0 and math.isfinite(self.gain_margin) else math.nan

    def as_dict(self) -> dict:
        out = {k: getattr(self, k) for k in ("gain_margin", "gain_margin_db", "phase_margin_deg", "delay_margin_s",
                                             "crossover_hz", "phase_crossover_hz", "stability_margin")}
        out = {k: (float(v) if math.isfinite(v) else None) for k, v in out.items()}
        gain = [float(v) if math.isfinite(v) else None for v in self.stable_gain]
        gain_db = [None if v is None else 20.0 * math.log10(v) for v in gain]
        return {**out, "stable_gain": gain, "stable_gain_db": gain_db,
                "unstable_open_loop": list(self.unstable_open_loop), "exact": self.exact}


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
    """The most participating state of each growing mode (|z| > GROWING_Z), over the models (distinct, sorted)."""
    from hilqual.analysis.modes import modes

    names = set()
    for model in models:
        for mode in modes(model)[0]:
            if abs(mode.z) > GROWING_Z:
                names.add(mode.dominant_states(top=1, min_share=0.0)[0][0])
    return tuple(sorted(names))


#: states whose modes are left out of the stability test (see the module docstring)
ANGLE_STATES = ("angle_a_rad", "angle_b_rad", "encoder_angle_previous_a_rad", "encoder_angle_previous_b_rad")
#: |z| above which a mode grows [1]: integrators (z = 1: an integral, the oil temperature) do not
GROWING_Z = 1.0 + 1e-6
#: loop-gain factors scanned for the stable range, and the bisection steps refining its ends
GAIN_SCAN, GAIN_BISECTIONS = np.geomspace(1e-2, 1e2, 81), 20


def _growth(a: np.ndarray, names: tuple[str, ...]) -> float:
    """Largest |z| of the modes not dominated by a shaft or encoder angle [1]."""
    import scipy.linalg

    from hilqual.analysis.modes import _participation

    values, left, right = scipy.linalg.eig(a, left=True, right=True)
    p = _participation(left, right)
    angle = np.array([n in ANGLE_STATES for n in names])
    keep = p[angle, :].sum(axis=0) < 0.5
    return float(np.max(np.abs(values[keep]))) if keep.any() else 0.0


def closed_with_gain(model: LinearModel, loop: str, gain: float) -> np.ndarray:
    """Scaled period map of the loop closed as ``u = gain·y`` over every step of the period."""
    _, channel, column = LOOPS[loop]
    inputs = [model.input_index(channel, j) for j in range(model.steps)]
    outputs = [model.output_index(column, j) for j in range(model.steps)]
    s = model.state_scales
    b = model.b[:, inputs] / s[:, None]
    c = model.c[outputs, :] * s[None, :]
    d = model.d[np.ix_(outputs, inputs)]
    feedback = gain * np.linalg.solve(np.eye(len(inputs)) - gain * d, c)  # u = g (I - g D)^-1 C x
    return model.scaled_a + b @ feedback


def stable_gain_range(model: LinearModel, loop: str) -> tuple[float, float]:
    """Loop-gain factors (low, high) around 1 within which the closed loop is stable [1].

    From the closed loop's eigenvalues (exact for the model, open-loop poles outside the
    unit circle included); nan when it is unstable at 1, the scan's end (0.01, 100) when no
    end was found.  Modes dominated by an angle are left out (module docstring).
    """
    def stable(g: float) -> bool:
        return _growth(closed_with_gain(model, loop, g), model.state_names) < GROWING_Z

    if not stable(1.0):
        return math.nan, math.nan
    ends = []
    for side in (GAIN_SCAN[GAIN_SCAN < 1.0][::-1], GAIN_SCAN[GAIN_SCAN > 1.0]):
        inside = 1.0
        for g in side:
            if not stable(g):
                good, bad = inside, g
                for _ in range(GAIN_BISECTIONS):  # geometric bisection of the crossing
                    mid = math.sqrt(good * bad)
                    good, bad = (mid, bad) if stable(mid) else (good, mid)
                ends.append(math.sqrt(good * bad))
                break
            inside = g
        else:
            ends.append(float(side[-1]))
    return ends[0], ends[1]


def _margins(name: str, frequency_hz: np.ndarray, loop_response: np.ndarray, unstable: tuple[str, ...],
             exact: bool, stable_gain: tuple[float, float]) -> LoopMargins:
    import control

    gm, pm, sm, wpc, wgc, _ = control.stability_margins(control.frd(loop_response, 2 * np.pi * frequency_hz))
    f_gc, f_pc = wgc / (2 * np.pi), wpc / (2 * np.pi)
    delay = math.radians(pm) / wgc if math.isfinite(pm) and pm > 0 and wgc > 0 else math.nan
    return LoopMargins(name, float(gm), float(pm), float(delay), float(f_gc) if f_gc > 0 else math.nan,
                       float(f_pc) if f_pc > 0 else math.nan, float(sm), stable_gain, unstable, exact)


def margins_of(model: LinearModel, loop: str, name: str | None = None) -> LoopMargins:
    """Margins of ``loop`` (a LOOPS key) from a model linearised with it opened."""
    f = frequency_grid_hz(model, per_step=loop == "flow")
    return _margins(name or loop, f, loop_gain(model, loop, f), unstable_modes([model]), loop != "flow",
                    stable_gain_range(model, loop))


def loop_margins(op: OperatingPoint) -> dict[str, LoopMargins]:
    """Margins of every loop in use at the operating point, each broken at its command."""
    return {name: margins_of(model_at(op, (key,)), key, name) for name, key in active_loops(op).items()}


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
