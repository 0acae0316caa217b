"""The plant's integrator: one controller step of :func:`hilqual.rig.plant.plant_rhs`.

Each sub-step of h is the linearly implicit Euler step extrapolated once (the first column of
LIMEX: Deuflhard, *Numer. Math.* 41, 1983; Hairer & Wanner, *Solving ODEs II*, 2nd ed.,
§IV.9, eqs. 9.4-9.5).  One Euler step of h gives Y1, two steps of h/2 give Y2 -- the first of
them from the same evaluation of ``plant_rhs`` as Y1 -- and ``x = 2 Y2 - Y1`` is second order:
two evaluations per sub-step.  The Euler step itself (:func:`_euler_step`):

- stiff pressure nodes: ``p + g p' / (1 - g J_pp)`` with ``plant_rhs``'s diagonal Jacobian
  (A-stable: sub-ms time constants of hose volumes behind orifices), floored at vapour;
- the fast linear lags (current loops, RC filters, compensators): the exponential gain
  ``g = (1 - exp(-r h)) / r`` (exponential Euler, Hochbruck & Ostermann, *Acta Numerica* 19,
  2010, eq. 2.9), exact for a lag whose target is held -- the amplifier torque is;
- the Moog spool (position, rate) as a block with its linear part ``[[0, 1], [-wn^2,
  -2 zeta wn]]`` (A-stable on its 100 Hz mode);
- the rest (shafts, spool, turbine meter, temperature) explicit.

The shaft angles are the trapezoid of the speeds over the sub-step instead of their
extrapolated Euler value: also second order, and it moves with a shaft that breaks away
within the step (the extrapolation would see only the speed at its middle, still zero: the
encoder would miss the first millisecond of motion, and the 9 ms of Fig. 37 would read 13).

With a 1 ms sub-step (one per controller step) it needs half the evaluations of the
first-order scheme it replaced at 0.25 ms, for about the same error in the motor speeds and
port pressures of the catalogue's runs (the supply side's startup transients are up to 3x
rougher); the lightly damped motor-hose mode it keeps within 0.1 % of the analytic pole
(tests/analysis/test_linearize.py), and the trace moves by < 0.1 % RMS when the sub-step is
divided by 8 (tests/rig/test_rig_numerics.py).  No array is allocated: the step runs without numba's
reference counting, as :func:`hilqual.rig.engine.closed_loop_step` does.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hilqual.rig.plant import (
    COMP_A,
    COMP_B,
    MOOG_V,
    MOOG_X,
    NX,
    PRESSURE_STATES,
    RC_A,
    RC_B,
    RC_GAL,
    RC_UP,
    SPOOL,
    TH_A,
    TH_B,
    TQ_A,
    TQ_B,
    VOID_STATES,
    W_A,
    W_B,
    plant_rhs,
)

__all__ = ["advance", "step_gains", "new_stages", "N_STAGES"]

#: rows of the ``stages`` scratch: the sub-step's start state, the full-step predictor Y1,
#: and each state's step gain over the full sub-step and over half of it [s]
STAGE_X0, STAGE_FULL, STAGE_GAIN_FULL, STAGE_GAIN_HALF = 0, 1, 2, 3
N_STAGES = 4
#: the fast linear lags ``x' = r (target - x)`` of ``plant_rhs`` (rates: :func:`_lag_rate`)
LAG_STATES = (TQ_A, TQ_B, RC_A, RC_B, RC_UP, RC_GAL, COMP_A, COMP_B)
#: below this a shaft speed [rad/s] is flushed to zero (the stuck shaft's decaying residue
#: would become a denormal number, a hundred times slower to compute with)
SPEED_FLUSH = 1e-30


@njit(cache=True, inline="always", error_model="numpy")
def _lag_rate(P, i):
    """Rate [1/s] of the linear lag ``i`` (one of LAG_STATES) of ``plant_rhs``."""
    if i == TQ_A or i == TQ_B:
        return 1.0 / P.torque_time_constant  # current loop
    if i == COMP_A or i == COMP_B:
        return 1.0 / P.compensator_time_constant
    return P.rc_omega  # RC filter before the A/D card


@njit(cache=True, error_model="numpy")
def step_gains(P, h, stages):
    """Fill the gain rows of ``stages`` for sub-steps of ``h`` [s] (once per run).

    Each state's gain ``g`` of the Euler step over h and over h/2 [s]: ``h`` (and ``h/2``)
    but for the linear lags, whose exponential gain ``(1 - exp(-r h)) / r`` makes the step
    exact when the lag's target is held.
    """
    gain_full, gain_half = stages[STAGE_GAIN_FULL], stages[STAGE_GAIN_HALF]
    for i in range(NX):
        gain_full[i] = h
        gain_half[i] = 0.5 * h
    for i in LAG_STATES:
        rate = _lag_rate(P, i)
        decay_half = math.exp(-0.5 * rate * h)
        gain_half[i] = (1.0 - decay_half) / rate
        gain_full[i] = (1.0 - decay_half * decay_half) / rate


def new_stages(P, h: float) -> np.ndarray:
    """Scratch for :func:`advance` with sub-steps of ``h`` [s]: float64[N_STAGES, NX]."""
    stages = np.zeros((N_STAGES, NX))
    step_gains(P, h, stages)
    return stages


@njit(cache=True, inline="always", error_model="numpy")
def _euler_step(x_start, dx, jac, gain, P, out):
    """One linearly implicit Euler step from ``x_start`` into ``out`` (may be ``x_start``).

    ``dx`` and ``jac`` are ``plant_rhs``'s derivatives and diagonal Jacobian at the stage,
    ``gain`` the states' gains [s] (:func:`step_gains`).  The Moog spool's pair is solved
    with its 2x2 linear part ``(I - g L) d = g f``.
    """
    moog_x, moog_v = dx[MOOG_X], dx[MOOG_V]
    start_x, start_v = x_start[MOOG_X], x_start[MOOG_V]
    for i in range(NX):
        g, rate = gain[i], dx[i]
        if jac[i] != 0.0:
            rate /= 1.0 - g * jac[i]
        out[i] = x_start[i] + g * rate
    g = gain[MOOG_X]
    stiffness, damping = P.moog_wn * P.moog_wn, 2.0 * P.moog_zeta * P.moog_wn
    det = 1.0 + g * damping + g * g * stiffness
    out[MOOG_X] = start_x + g * (moog_x * (1.0 + g * damping) + g * moog_v) / det
    out[MOOG_V] = start_v + g * (moog_v - g * stiffness * moog_x) / det


@njit(cache=True, inline="always", error_model="numpy")
def _constrain(x, P):
    """Hold the state in its limits: vapour floor, no negative void, the spools' end stops, no denormal speed."""
    for i in PRESSURE_STATES:
        x[i] = max(x[i], P.vapour_gauge)
    for i in VOID_STATES:
        x[i] = max(x[i], 0.0)  # a void refilled within the step: the rest of the flow is lost
    for iw in (W_A, W_B):
        if abs(x[iw]) < SPEED_FLUSH:
            x[iw] = 0.0
    if x[MOOG_X] > 1.0:
        x[MOOG_X], x[MOOG_V] = 1.0, 0.0
    elif x[MOOG_X] < -1.0:
        x[MOOG_X], x[MOOG_V] = -1.0, 0.0
    if abs(x[SPOOL]) > 1.0:
        x[SPOOL] = math.copysign(1.0, x[SPOOL])


@njit(cache=True, _nrt=False, error_model="numpy")
def advance(x, u, P, h, n_sub, dx, jac, aux, aux_scratch, stages):
    """Integrate the plant over ``n_sub`` sub-steps of ``h`` [s] with the inputs ``u`` held.

    Parameters
    ----------
    x : float64[NX]  plant state (SI), updated in place
    u : float64[NU]  held inputs (:func:`hilqual.rig.plant.plant_rhs`)
    P : PlantParams
    h : float  sub-step [s]
    n_sub : int  sub-steps
    dx, jac : float64[NX]  scratch
    aux : float64[NAUX]  left holding the algebraic outputs at the start of the step
    aux_scratch : float64[NAUX]  scratch
    stages : float64[N_STAGES, NX]  scratch, its gain rows filled by :func:`step_gains` for h

    Returns
    -------
    bool : False if the state became non-finite (divergence).
    """
    x0, full = stages[STAGE_X0], stages[STAGE_FULL]
    gain_full, gain_half = stages[STAGE_GAIN_FULL], stages[STAGE_GAIN_HALF]
    for j in range(n_sub):
        plant_rhs(x, u, P, dx, jac, aux if j == 0 else aux_scratch)
        for i in range(NX):
            x0[i] = x[i]
        _euler_step(x0, dx, jac, gain_full, P, full)  # Y1: one step of h
        _euler_step(x0, dx, jac, gain_half, P, x)  # the first of two steps of h/2
        _constrain(full, P)
        _constrain(x, P)
        plant_rhs(x, u, P, dx, jac, aux_scratch)
        _euler_step(x, dx, jac, gain_half, P, x)  # Y2
        for i in range(NX):
            x[i] = 2.0 * x[i] - full[i]  # extrapolated: x = 2 Y2 - Y1
        _constrain(x, P)
        for ith, iw in ((TH_A, W_A), (TH_B, W_B)):
            x[ith] = x0[ith] + 0.5 * h * (x0[iw] + x[iw])  # the angle: trapezoid of the speed
    return math.isfinite(np.sum(x))
