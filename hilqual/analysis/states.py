"""The closed loop's state as one named vector, for a Jacobian of the compiled step.

:class:`hilqual.rig.engine.LoopState` keeps the whole closed-loop state in arrays: the plant
state, both port controllers' states, the flow controller's, the amplifier's torque and
speed ring buffers, the encoder's previous angles and the environment's state.  A
:class:`StateLayout` names the continuous entries and maps them to one vector ``z``:

- ring buffers are indexed by absolute step modulo their length; here slot ``j`` is the value
  applied (torque) or reported (speed) ``j`` steps after the current one, so the map over
  one amplifier period has the same coordinates before and after (time-invariant);
- discrete entries are held, not differentiated: the pulse-compensation countdown and the
  flow-to-pressure differentiator's write index (its buffer is re-indexed the same way as
  the rings); controller slots a mode does not use are left out;
- each entry has a scale [its unit] for the finite differences: a typical small change.

Environment state layouts are those documented in :mod:`hilqual.environments.cylinder`
and :mod:`hilqual.environments.backhoe`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from hilqual.environments import backhoe, cylinder
from hilqual.rig.controllers import (
    CS_DERIV,
    CS_ERR_FILT,
    CS_ERR_IN_PREV,
    CS_ERR_PREV,
    CS_INTEGRAL,
    CS_P_FILT,
    CS_P_IN_PREV,
    FS_CORRECTION,
    FS_INTEGRAL,
    MODE_PRESSURE,
    MODE_SPEED,
)
from hilqual.rig.engine import Loop, LoopState
from hilqual.rig.plant import STATE_NAMES

__all__ = ["StateLayout", "state_layout", "pack", "unpack", "SCALE_BY_SUFFIX"]

#: typical small change of a state by its unit suffix [that unit]: the finite-difference
#: steps are a fixed share of these (longest suffix wins)
SCALE_BY_SUFFIX = {
    "_pa": 1e5, "_pa_s": 1e3, "_rad_s": 1.0, "_rad": 1.0, "_rad_s2": 10.0,
    "_nm": 1.0, "_m3_s": 1e-5, "_m3": 1e-7, "_c": 1.0, "_1_s": 1.0, "_m_s": 1e-2,
    "_m_s2": 0.1, "_m": 1e-3, "pos": 1e-2, "spool": 1e-2,
}

#: controller slots each mode uses: (slot, name stem, unit suffix)
_CONTROLLER_SLOTS = {
    MODE_PRESSURE: ((CS_INTEGRAL, "integral", "_pa_s"), (CS_ERR_FILT, "error_filtered", "_pa"),
                    (CS_ERR_IN_PREV, "error_previous", "_pa"), (CS_P_FILT, "pressure_filtered", "_pa"),
                    (CS_P_IN_PREV, "pressure_previous", "_pa")),
    MODE_SPEED: ((CS_INTEGRAL, "integral", "_rad"), (CS_ERR_PREV, "error_previous", "_rad_s"),
                 (CS_DERIV, "error_derivative", "_rad_s2")),
}
_MODE_WORD = {MODE_PRESSURE: "pressure", MODE_SPEED: "speed"}

#: an index of a LoopState field, given the absolute step k and the state (for rotating buffers)
Locator = Callable[[int, LoopState], tuple]


@dataclass(frozen=True)
class StateLayout:
    """Names, scales and locations of the continuous closed-loop states.

    Attributes
    ----------
    names : tuple of str  (snake_case with unit suffix)
    scales : ndarray  typical small change of each state [its unit]
    fields : tuple of str  LoopState field of each state
    locators : tuple  ``locator(k, state) -> index`` into that field
    """

    names: tuple[str, ...]
    scales: np.ndarray
    fields: tuple[str, ...]
    locators: tuple[Locator, ...]

    def __len__(self) -> int:
        return len(self.names)


def _scale(name: str) -> float:
    matches = [suffix for suffix in SCALE_BY_SUFFIX if name.endswith(suffix)]
    return SCALE_BY_SUFFIX[max(matches, key=len)] if matches else 1.0


def _fixed(*index) -> Locator:
    return lambda k, state: index


def _ring(port: int, slot: int, length: int) -> Locator:
    return lambda k, state: (port, (k + slot) % length)


def _plant_entries():
    return [(name, "x", _fixed(i)) for i, name in enumerate(STATE_NAMES)]


def _controller_entries(loop: Loop):
    entries = []
    for port, letter in ((0, "a"), (1, "b")):
        mode = int(loop.setup.modes[port])
        for slot, stem, suffix in _CONTROLLER_SLOTS.get(mode, ()):
            entries.append((f"{_MODE_WORD[mode]}_ctrl_{letter}_{stem}{suffix}", "cs", _fixed(port, slot)))
    if loop.setup.supply_on:
        entries.append(("flow_ctrl_integral_m3", "fs", _fixed(FS_INTEGRAL)))
        entries.append(("flow_ctrl_orifice_correction_m3_s", "fs", _fixed(FS_CORRECTION)))
    return entries


def _amplifier_entries(loop: Loop):
    ring = loop.timing.ring
    entries = []
    for port, letter in ((0, "a"), (1, "b")):
        entries += [(f"torque_ring_{letter}_{j}_nm", "torque_ring", _ring(port, j, ring)) for j in range(ring)]
        entries += [(f"speed_ring_{letter}_{j}_rad_s", "speed_ring", _ring(port, j, ring)) for j in range(ring)]
        entries.append((f"encoder_angle_previous_{letter}_rad", "angle_prev", _fixed(port)))
    return entries


def _differentiator_slot(slot: int, window: int) -> Locator:
    """Buffer slot ``slot`` of the flow-to-pressure differentiator: v[k - W + slot]."""
    return lambda k, state: (cylinder.S_BUFFER + (int(state.env_state[cylinder.S_INDEX]) + slot) % window,)


def _environment_entries(loop: Loop):
    kind, params = loop.setup.env_kind, loop.setup.env_params
    if kind == 1:  # flow-to-pressure: [filtered acc, raw acc previous, index, v[k-W] ... v[k-1]]
        window = int(params[cylinder.P_WINDOW])
        return ([("env_acceleration_filtered_m_s2", "env_state", _fixed(cylinder.S_ACC)),
                 ("env_acceleration_raw_previous_m_s2", "env_state", _fixed(cylinder.S_ACC_IN))]
                + [(f"env_velocity_window_{j}_m_s", "env_state", _differentiator_slot(j, window))
                   for j in range(window)])
    if kind == 2:
        return [("env_velocity_m_s", "env_state", _fixed(cylinder.S_VELOCITY)),
                ("env_position_m", "env_state", _fixed(cylinder.S_POSITION))]
    if kind == 3:
        return [("env_boom_angle_rad", "env_state", _fixed(backhoe.S_ANGLE)),
                ("env_boom_velocity_rad_s", "env_state", _fixed(backhoe.S_VELOCITY))]
    return []


def state_layout(loop: Loop) -> StateLayout:
    """The named continuous states of a closed loop (see the module docstring)."""
    entries = _plant_entries() + _controller_entries(loop) + _amplifier_entries(loop) + _environment_entries(loop)
    names = tuple(e[0] for e in entries)
    return StateLayout(names=names, scales=np.array([_scale(n) for n in names]),
                       fields=tuple(e[1] for e in entries), locators=tuple(e[2] for e in entries))


def pack(layout: StateLayout, state: LoopState, k: int) -> np.ndarray:
    """The state vector z of ``state`` before step ``k`` [SI, by name]."""
    return np.array([getattr(state, f)[loc(k, state)] for f, loc in zip(layout.fields, layout.locators)])


def unpack(layout: StateLayout, z: np.ndarray, state: LoopState, k: int) -> None:
    """Write the state vector ``z`` into ``state`` (before step ``k``); other entries are kept."""
    for value, f, loc in zip(z, layout.fields, layout.locators):
        getattr(state, f)[loc(k, state)] = value
