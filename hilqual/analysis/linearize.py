"""Linearisation of the running twin: a numerical Jacobian of the compiled closed-loop step.

The operating point is the state of a simulation at a chosen time (:func:`operating_point`);
the linear model is the Jacobian, by scaled central differences, of the very function the
engine runs, :func:`hilqual.rig.engine.closed_loop_step` (through ``run_steps``), with
respect to the whole closed-loop state (plant, port and flow controllers, sensor filters,
the amplifier's ring buffers, the encoder, the environment) and the inputs (port
references, valve command, supply flow reference; and the command of an opened loop).
There is no second, hand-written model.  Choices, and why:

- **One amplifier period, not one step.**  The amplifier latches the torque command on its
  4 ms tick and samples the encoder once per tick (thesis p. 57), so the 1 ms step map
  changes with the clock phase: it is periodic, not time-invariant.  The model is the map
  over one period (``clock`` steps, from a tick), a time-invariant discrete system with
  ``dt`` = the period (4 ms); its eigenvalues are the loop's Floquet multipliers, the same
  whichever phase the period starts at.  The inputs and outputs of every step of the period
  are kept (the *lifted* system), so a reference that changes every 1 ms is represented
  exactly; :meth:`LinearModel.frequency_response` gives the response at the input's own
  frequency (what a chirp's H1 estimate measures), the periodic system's aliases left out.
- **Quantisers are the identity.**  The A/D, speed-word and temperature quantisers have zero
  derivative almost everywhere; the Jacobian is taken with a quantum of 0.  The transducer's
  0..full-scale clip is kept (a gauge transducer reading 0 psi is saturated).
- **Noise held.**  The operating point may come from the noisy run; the differences are
  taken with the noise of those steps held, so the Jacobian is deterministic.
- **Discrete states held.**  The pulse-compensation countdown and the differentiator's write
  index (:mod:`hilqual.analysis.states`).
- **Karnopp stick.**  A shaft stuck in the stick band (|w| < stick speed, drive below the
  breakaway torque) stays stuck under the small perturbations: its speed relaxes in 1 ms
  and the pressure no longer moves it, so its motor-hose mode is absent from the model and
  a torque command changes nothing (a loop gain of 0).  :attr:`LinearModel.stuck` says when.
- States that influence no output and no kept state (ring slots overwritten before they are
  read, unused controller slots) are removed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hilqual.errors import InputError, SimulationError
from hilqual.analysis.states import StateLayout, pack, state_layout, unpack
from hilqual.rig.controllers import MODE_PRESSURE, MODE_SPEED, MODE_TORQUE
from hilqual.rig.engine import (
    CMD_A,
    CMD_B,
    CMD_MOOG,
    MAX_SIGNALS,
    TRACE_COLUMNS,
    Loop,
    LoopState,
    StepInputs,
    copy_state,
    run_steps,
)
from hilqual.rig.params import RigParameters
from hilqual.rig.physics import displacement_factor, friction_levels, viscosity_ratio
from hilqual.rig.plant import P_A, P_B, TEMP, TH_A, TH_B, TQ_A, TQ_B, W_A, W_B
from hilqual.rig.scenario import PreparedRun, Scenario, prepare_run

__all__ = ["OperatingPoint", "LinearModel", "operating_point", "operating_points", "linearize", "model_at",
           "LOOPS", "DELTA"]

#: finite-difference step as a share of each state's and input's scale (states.SCALE_BY_SUFFIX)
DELTA = 1e-4
#: opened loops: name -> (command override index, input channel, controller-output column)
LOOPS = {
    "a": (CMD_A, "command_a", "torque_cmd_a_nm"),
    "b": (CMD_B, "command_b", "torque_cmd_b_nm"),
    "flow": (CMD_MOOG, "command_moog", "moog_cmd"),
}
_REFERENCE_SCALE = {MODE_PRESSURE: 1e5, MODE_SPEED: 1.0, MODE_TORQUE: 1.0}  # [Pa], [rad/s], [N*m]
_INPUT_SCALE = {"valve": 1.0, "flow_ref": 1e-5, "command_a": 1.0, "command_b": 1.0, "command_moog": 1e-2}
_OUTPUT_COLUMNS = TRACE_COLUMNS[1:]  # every trace column but time
_SOLVE_BATCH = 256  # frequencies per batched solve


@dataclass(frozen=True, eq=False)
class OperatingPoint:
    """A simulation stopped at the start of an amplifier period.

    Attributes
    ----------
    prepared : PreparedRun  the run's constants, per-step inputs and environment
    k0 : int  step at which the period starts (a multiple of the amplifier clock)
    state : LoopState  the closed-loop state before step k0
    """

    prepared: PreparedRun
    k0: int
    state: LoopState

    @property
    def loop(self) -> Loop:
        """The closed loop the run was prepared with."""
        return self.prepared.loop

    @property
    def period_steps(self) -> int:
        """Controller steps per amplifier period."""
        return int(self.loop.timing.clock)

    @property
    def at_s(self) -> float:
        """Time of the operating point [s]."""
        return self.k0 * self.loop.timing.dt


@dataclass(frozen=True, eq=False)
class LinearModel:
    """The closed loop linearised over one amplifier period (the lifted system, SI).

    With ``N`` steps per period, state ``x`` at the period's start and the inputs ``u_l``
    and outputs ``y_j`` of its steps l, j = 0 … N−1:
    ``x⁺ = A x + Σ_l B_l u_l``, ``y_j = C_j x + Σ_{l ≤ j} D_jl u_l`` (deviations from the
    operating point).  ``b`` and ``d`` columns are ordered step-major (step l, then input
    channel); ``c`` and ``d`` rows step-major (step j, then output).

    Attributes
    ----------
    a, b, c, d : ndarray  [SI output or state unit per SI state or input unit]
    state_names, input_names, output_names : tuple of str
    state_scales : ndarray  typical change of each state [its unit] (for a well-scaled eig)
    steps : int  N, controller steps per period
    step_s : float  controller step [s]
    at_s : float  time of the operating point [s]
    state_values : ndarray  the operating point [SI]
    output_values : ndarray  outputs over the period at the operating point (rows as ``c``)
    stuck : tuple of bool  shaft A, B stuck in the Karnopp band at the operating point
    opened : tuple of str  loops opened (keys of :data:`LOOPS`)
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    state_scales: np.ndarray
    steps: int
    step_s: float
    at_s: float
    state_values: np.ndarray
    output_values: np.ndarray
    stuck: tuple[bool, bool] = (False, False)
    opened: tuple[str, ...] = field(default_factory=tuple)

    @property
    def period_s(self) -> float:
        """The model's sample time: one amplifier period [s]."""
        return self.steps * self.step_s

    @property
    def scaled_a(self) -> np.ndarray:
        """``S⁻¹ A S`` with S the state scales: the same eigenvalues, better conditioned."""
        s = self.state_scales
        return self.a * s[None, :] / s[:, None]

    def input_index(self, name: str, step: int = 0) -> int:
        return step * len(self.input_names) + self.input_names.index(name)

    def output_index(self, name: str, step: int = 0) -> int:
        return step * len(self.output_names) + self.output_names.index(name)

    def state_space(self):
        """The exact lifted system as a discrete ``control.StateSpace`` (dt = the period).

        Inputs ``<channel>@<step>`` and outputs ``<column>@<step>``, step 0 … N−1.
        """
        import control

        return control.ss(self.a, self.b, self.c, self.d, dt=self.period_s, states=list(self.state_names),
                          inputs=[f"{n}@{j}" for j in range(self.steps) for n in self.input_names],
                          outputs=[f"{n}@{j}" for j in range(self.steps) for n in self.output_names])

    def lifted_response(self, inputs: list[int], outputs: list[int], frequency_hz) -> np.ndarray:
        """``G(Z)`` of the lifted system at ``Z = exp(i 2π f N dt)``: shape (len(f), outputs, inputs)."""
        s = self.state_scales
        a = self.scaled_a
        b = self.b[:, inputs] / s[:, None]
        c = self.c[outputs, :] * s[None, :]
        d = self.d[np.ix_(outputs, inputs)]
        z = np.exp(2j * np.pi * np.asarray(frequency_hz, float) * self.period_s)
        eye = np.eye(a.shape[0])
        result = np.empty((z.size, len(outputs), len(inputs)), dtype=complex)
        for start in range(0, z.size, _SOLVE_BATCH):  # batched LAPACK solves, bounded memory
            zs = z[start:start + _SOLVE_BATCH]
            x = np.linalg.solve(zs[:, None, None] * eye - a, np.broadcast_to(b, (zs.size, *b.shape)))
            result[start:start + zs.size] = c @ x + d
        return result

    def frequency_response(self, input_name: str, output_name: str, frequency_hz) -> np.ndarray:
        """Response of ``output_name`` at the frequency of a sine on ``input_name`` [SI ratio].

        The fundamental of the periodic system: ``(1/N) Σ_j Σ_l e^{−iω j dt} G_jl(Z) e^{iω l dt}``
        (a sine ``e^{iωk dt}`` on the input, the output's component at the same frequency).
        """
        f = np.asarray(frequency_hz, float)
        n = self.steps
        g = self.lifted_response([self.input_index(input_name, l) for l in range(n)],
                                 [self.output_index(output_name, j) for j in range(n)], f)
        phase = np.exp(2j * np.pi * np.outer(f, np.arange(n)) * self.step_s)  # e^{iω j dt}
        return np.einsum("qj,qjl,ql->q", phase.conj(), g, phase) / n


def operating_points(rig: RigParameters, scenario: Scenario, times, *, tables=None, seed: int = 0,
                     noise: bool = True) -> list[OperatingPoint]:
    """One simulation of ``scenario``, stopped at the amplifier tick at or before each time [s].

    ``noise=False`` runs without sensor noise.  Times are taken in increasing order; two
    times in the same period give the same operating point.

    Raises
    ------
    InputError
        A time that is not inside the run (at least one amplifier period from either end).
    """
    if tables is None:
        from hilqual.rig.calibration import calibrated_tables

        tables = calibrated_tables(rig)
    prepared = prepare_run(rig, scenario, seed, tables)
    if not noise:
        prepared.inputs.noise[:] = 0.0
    ticks = [_tick(prepared, scenario, at) for at in sorted(times)]
    state, k, result = copy_state(prepared.state), 0, []
    for k0 in ticks:
        if k0 > k:
            _run(prepared.loop, _rows(prepared.inputs, k, k0), k, state, k0 - k)
            k = k0
        result.append(OperatingPoint(prepared, k0, copy_state(state)))
    return result


def operating_point(rig: RigParameters, scenario: Scenario, at: float, *, tables=None, seed: int = 0,
                    noise: bool = True) -> OperatingPoint:
    """Simulate ``scenario`` up to the amplifier tick at or before ``at`` [s] (see :func:`operating_points`)."""
    return operating_points(rig, scenario, [at], tables=tables, seed=seed, noise=noise)[0]


def _tick(prepared: PreparedRun, scenario: Scenario, at) -> int:
    """The step of the amplifier tick at or before ``at`` [s]."""
    timing = prepared.loop.timing
    if isinstance(at, bool) or not isinstance(at, (int, float, np.floating)) or not math.isfinite(at):
        raise InputError(f"the operating point must be a time in seconds, got {at!r}", key="at")
    k0 = (int(round(at / timing.dt)) // timing.clock) * timing.clock
    if k0 < timing.clock or k0 + timing.clock > prepared.n_steps:
        raise InputError(f"the operating point {at:g} s is outside the run (one amplifier period "
                         f"after 0 s to one before {scenario.duration_s:g} s)", key="at")
    return k0


def linearize(rig: RigParameters, scenario: Scenario, at: float, tables=None, seed: int = 0, *,
              open_loops: tuple[str, ...] = (), noise: bool = True) -> LinearModel:
    """The closed loop of ``scenario`` linearised at time ``at`` [s] (see the module docstring).

    Parameters
    ----------
    rig : RigParameters
    scenario : Scenario
    at : float  operating point [s]; the period starts at the amplifier tick at or before it
    tables : Tables, optional  controller tables (default the rig's calibrated ones)
    seed : int  noise seed of the run to the operating point
    open_loops : keys of :data:`LOOPS`  loops opened at their command (it becomes an input
        ``command_*``; the controller's output stays an output)
    noise : bool  sensor noise in the run to the operating point
    """
    return model_at(operating_point(rig, scenario, at, tables=tables, seed=seed, noise=noise), open_loops)


def _rows(inputs: StepInputs, start: int, stop: int) -> StepInputs:
    return StepInputs(*(np.array(a[start:stop], copy=True) for a in inputs))


def _run(loop: Loop, inputs: StepInputs, k_start: int, state: LoopState, n: int):
    out = np.empty((n, len(TRACE_COLUMNS)))
    env_out = np.zeros((n, MAX_SIGNALS))
    status = run_steps(loop, inputs, k_start, state, out, env_out)
    if status >= 0:
        raise SimulationError(f"the simulation diverged at step {status} before the operating point")
    return out, env_out


def _jacobian_loop(loop: Loop) -> Loop:
    """The loop with every quantiser the identity (their derivative is zero almost everywhere)."""
    return loop._replace(sensors=loop.sensors._replace(pressure_quantum=0.0, speed_quantum=0.0,
                                                       temperature_quantum=0.0))


class _Propagator:
    """One amplifier period of the compiled loop from a state vector and perturbed inputs."""

    def __init__(self, op: OperatingPoint, open_loops: tuple[str, ...]):
        self.op = op
        self.loop = _jacobian_loop(op.loop)
        self.layout: StateLayout = state_layout(op.loop)
        self.n = op.period_steps
        self.window = _rows(op.prepared.inputs, op.k0, op.k0 + self.n)
        env = op.prepared.environment
        self.env_names = tuple(f"env_{name}" for name in env.signal_names) if env is not None else ()
        self.z0 = pack(self.layout, op.state, op.k0)
        _, y0 = self(self.z0, self.window)
        for name in open_loops:  # the command held at what the closed loop commanded
            index, _, column = LOOPS[name]
            self.window.command[:, index] = y0.reshape(self.n, -1)[:, _OUTPUT_COLUMNS.index(column)]
        self.z_next, self.y0 = self(self.z0, self.window)

    @property
    def output_names(self) -> tuple[str, ...]:
        return _OUTPUT_COLUMNS + self.env_names

    def __call__(self, z: np.ndarray, window: StepInputs) -> tuple[np.ndarray, np.ndarray]:
        state = copy_state(self.op.state)
        unpack(self.layout, z, state, self.op.k0)
        out, env_out = _run(self.loop, window, self.op.k0, state, self.n)
        n_env = len(self.env_names)
        y = np.hstack([out[:, 1:], env_out[:, 2:2 + n_env]]).ravel()
        return pack(self.layout, state, self.op.k0 + self.n), y


def _input_channels(loop: Loop, open_loops: tuple[str, ...]) -> list[tuple[str, float]]:
    """(channel, scale) of the model's inputs."""
    modes = loop.setup.modes
    channels = [("ref_a", _REFERENCE_SCALE.get(int(modes[0]), 1.0)), ("ref_b", _REFERENCE_SCALE.get(int(modes[1]), 1.0)),
                ("valve", _INPUT_SCALE["valve"]), ("flow_ref", _INPUT_SCALE["flow_ref"])]
    return channels + [(LOOPS[name][1], _INPUT_SCALE[LOOPS[name][1]]) for name in open_loops]


def _perturbed(window: StepInputs, channel: str, step: int, delta: float) -> StepInputs:
    w = StepInputs(*(np.array(a, copy=True) for a in window))
    if channel.startswith("command_"):
        w.command[step, {"command_a": CMD_A, "command_b": CMD_B, "command_moog": CMD_MOOG}[channel]] += delta
    else:
        getattr(w, channel)[step] += delta
    return w


def _differences(prop: _Propagator, channels) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Central differences of the period map: A, B (state rows) and C, D (output rows)."""
    z0, n_state = prop.z0, len(prop.z0)
    columns = []
    for i in range(n_state):
        h = DELTA * prop.layout.scales[i]
        up, down = z0.copy(), z0.copy()
        up[i] += h
        down[i] -= h
        columns.append(_central(prop(up, prop.window), prop(down, prop.window), h))
    for step in range(prop.n):
        for channel, scale in channels:
            h = DELTA * scale
            columns.append(_central(prop(z0, _perturbed(prop.window, channel, step, h)),
                                    prop(z0, _perturbed(prop.window, channel, step, -h)), h))
    dz = np.column_stack([c[0] for c in columns])
    dy = np.column_stack([c[1] for c in columns])
    return dz[:, :n_state], dz[:, n_state:], dy[:, :n_state], dy[:, n_state:]


def _central(up, down, h):
    return (up[0] - down[0]) / (2 * h), (up[1] - down[1]) / (2 * h)


def _influential(a: np.ndarray, c: np.ndarray) -> np.ndarray:
    """States that move an output, directly or through other such states."""
    keep = np.any(c != 0.0, axis=0)
    while True:
        grown = keep | np.any(a[keep, :] != 0.0, axis=0)
        if np.array_equal(grown, keep):
            return keep
        keep = grown


def _stuck(op: OperatingPoint) -> tuple[bool, bool]:
    """Whether each shaft is stuck in the Karnopp band (thesis p. 40: static friction)."""
    P, x = op.loop.plant, op.state.x
    mu = viscosity_ratio(x[TEMP], P.reference_temperature, P.viscosity_coefficient)
    result = []
    for iw, ith, ip, itq in ((W_A, TH_A, P_A, TQ_A), (W_B, TH_B, P_B, TQ_B)):
        kd = P.displacement * displacement_factor(x[ith], P.tooth_count, P.displacement_ripple)
        drive = kd * x[ip] - x[itq] - P.viscous * mu * x[iw]
        static = friction_levels(x[ip], P.displacement, P.coulomb, P.pressure_friction, P.breakaway,
                                 P.stribeck, x[iw])[1]
        result.append(bool(abs(x[iw]) < P.stick_speed and abs(drive) <= static))
    return result[0], result[1]


def model_at(op: OperatingPoint, open_loops: tuple[str, ...] = ()) -> LinearModel:
    """The linear model at an operating point, with ``open_loops`` opened (see :data:`LOOPS`)."""
    unknown = [name for name in open_loops if name not in LOOPS]
    if unknown:
        raise InputError(f"unknown loop(s) {unknown}; known: {', '.join(LOOPS)}", key="open_loops")
    prop = _Propagator(op, tuple(open_loops))
    channels = _input_channels(op.loop, tuple(open_loops))
    a, b, c, d = _differences(prop, channels)
    finite_rows = np.isfinite(prop.y0).reshape(prop.n, -1).all(axis=0)  # NaN: a reference not in use
    rows = np.tile(finite_rows, prop.n)
    c, d, y0 = c[rows], d[rows], prop.y0[rows]
    keep = _influential(a, c)
    return LinearModel(
        a=a[np.ix_(keep, keep)], b=b[keep], c=c[:, keep], d=d,
        state_names=tuple(np.array(prop.layout.names)[keep]), input_names=tuple(ch for ch, _ in channels),
        output_names=tuple(np.array(prop.output_names)[finite_rows]), state_scales=prop.layout.scales[keep],
        steps=prop.n, step_s=op.loop.timing.dt, at_s=op.at_s, state_values=prop.z0[keep],
        output_values=y0, stuck=_stuck(op), opened=tuple(open_loops))
