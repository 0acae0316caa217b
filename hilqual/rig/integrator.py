"""The plant's integrator: :func:`advance` steps :func:`hilqual.rig.plant.plant_rhs` over one
controller step in fixed sub-steps (one per millisecond in the bundled rig).

What each state needs at a sub-step as long as the controller's (docs/ENGINE.md):

- each port's shaft speed, hose pressure and compensator chamber: one linearly implicit
  block, the L-stable second-order Rosenbrock step on its Jacobian (the stiff hose-and-chamber
  pair the metering compensator forms has time constants near the sub-step; the motor-hose
  oscillator keeps its energy);
- the linear lags of a held input (current loop, turbine) and the Moog spool's second order:
  their exact steps; the RC filters with their input ramping over the sub-step;
- Karnopp friction's events (a stop, a break-away) placed within the sub-step;
- the angles on the mean speed, so the encoder's speed word is not biased by half a
  sub-step of acceleration.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from hilqual.rig.plant import (
    COMP_A, COMP_B, J_PC_A, J_CP_A, J_PW_A, J_VW_A, J_VW_B, J_WP_A, J_WT_A, MOOG_V, MOOG_X, P_A,
    P_B, P_GAL, P_UP, Q_TURB, RC_A, RC_B, RC_GAL, RC_UP, SPOOL, TEMP, TH_A, TH_B, TQ_A, TQ_B,
    U_MOOG, VOID_A, VOID_B, W_A, W_B, X_DRIVE_A, X_STATIC_A, _stiffness, plant_rhs,
)

__all__ = ["SubStep", "substep_constants", "advance", "ROS_GAMMA"]

#: states stepped by explicit Euler (the PVES spool is rate-limited, the temperature slow, the
#: voids are refilled in :func:`_refill`)
_EXPLICIT = (SPOOL, TEMP, VOID_A, VOID_B)


@njit(cache=True, error_model="numpy")
def _lag_factor(h, time_constant):
    """Exact step of a first-order lag ``x' = (target - x)/T`` over ``h`` with its rate held:
    ``x += factor * x'``, ``factor = T (1 - exp(-h/T))`` [s] (``h`` for T -> infinity)."""
    return -time_constant * math.expm1(-h / time_constant)


@njit(cache=True, error_model="numpy")
def _oscillator_step(wn, zeta, h):
    """Transition of ``e'' + 2 zeta wn e' + wn^2 e = 0`` over ``h`` [s] (exact, any zeta >= 0).

    Returns (f00, f01, f10, f11) with ``(e, v)_new = F (e, v)``: the Moog spool's second order
    toward its held command, ``e = x - cmd``.
    """
    s = -zeta * wn  # e^{A h} = e^{s h} (c I + g (A - s I)), q^2 = s^2 - wn^2
    q2 = s * s - wn * wn
    if q2 > 0.0:
        q = math.sqrt(q2)
        c, g = math.cosh(q * h), math.sinh(q * h) / q
    elif q2 < 0.0:
        q = math.sqrt(-q2)
        c, g = math.cos(q * h), math.sin(q * h) / q
    else:
        c, g = 1.0, h
    e = math.exp(s * h)
    # A - s I = [[-s, 1], [-wn^2, -2 zeta wn - s]]
    return e * (c - g * s), e * g, -e * g * wn * wn, e * (c + g * (-2.0 * zeta * wn - s))


class SubStep(NamedTuple):
    """Constants of one plant sub-step of ``h`` [s] for :func:`advance` (built once per run)."""

    h: float  # [s]
    torque: float  # [s] exact-step factor of the current loop's lag (see _lag_factor)
    torque_mean: float  # [s^2] its rate's weight in the torque's integral over the sub-step
    rc: float  # [s] the sensors' RC filters
    rc_ramp: float  # [-] their input's change's weight (first-order hold: 1 - rc/h)
    turbine: float  # [s] the turbine meter
    moog: tuple  # (f00, f01, f10, f11) the Moog spool's transition (see _oscillator_step)


@njit(cache=True, error_model="numpy")
def substep_constants(P, h):
    """The :class:`SubStep` of plant ``P`` for sub-steps of ``h`` [s]."""
    g_tq = _lag_factor(h, P.torque_time_constant)
    # int_0^h (tq - tq_0) dt = torque_mean * tq'_0 for the lag toward a held command
    g_rc = _lag_factor(h, 1.0 / P.rc_omega)
    return SubStep(h, g_tq, (h - g_tq) * P.torque_time_constant, g_rc, 1.0 - g_rc / h,
                   _lag_factor(h, P.turbine_time_constant),
                   _oscillator_step(P.moog_wn, P.moog_zeta, h))


@njit(cache=True, inline="always", error_model="numpy")
def _implicit_pressure(x, i, dx, jac, h, floor):
    """Linearly implicit Euler step of pressure state ``i``, floored; returns its change [Pa]."""
    old = x[i]
    x[i] = max(old + h * dx[i] / (1.0 - h * jac[i]), floor)
    return x[i] - old


#: the L-stable second-order Rosenbrock constant (gamma = 1 - 1/sqrt(2)) of _motor_hose_step
ROS_GAMMA = 1.0 - 1.0 / math.sqrt(2.0)


@njit(cache=True, inline="always", error_model="numpy")
def _block_solve(c_wp, c_pw, c_pp, c_pc, c_cp, c_cc, rw, rp, rc):
    """Solve ``(I - C) d = r`` for the (w, p, c) block whose C has the sparsity of the motor
    unit's Jacobian (w couples to p only); returns (dw, dp, dc)."""
    m11 = 1.0 - c_pp - c_pw * c_wp
    m22 = 1.0 - c_cc
    det = m11 * m22 - c_pc * c_cp
    rp2 = rp + c_pw * rw
    dp = (m22 * rp2 + c_pc * rc) / det
    dc = (m11 * rc + c_cp * rp2) / det
    return rw + c_wp * dp, dp, dc


@njit(cache=True, inline="always", error_model="numpy")
def _motor_hose_step(x, port, dx, jac, S, floor):
    """One sub-step of a port's shaft speed, hose pressure and compensator chamber together.

    Linearised on the block (w, p, p_comp) with J's entries from :func:`plant_rhs`, the step
    is ``d = (I - g hJ)^-2 (I - g^2 hJ) h f``: the stability function
    ``R(z) = (1 + (1 - 2g) z) / (1 - g z)^2`` of the L-stable, second-order two-stage
    Rosenbrock method with g = 1 - 1/sqrt(2) (Hairer & Wanner, *Solving ODEs II*, 1996,
    §IV.7), two solves of one 3x3 system and no second evaluation of the plant.  Second order
    keeps the motor-hose oscillator's energy (|R(i y)| = 1 - O(y^4)) and the phase of the
    stiff hose-and-chamber pair the compensator forms while it meters (time constants near the
    sub-step); L-stability damps what is stiffer still.  The electric torque enters with its
    exact mean over the sub-step.  The hose is floored at vapour pressure.  Returns the hose
    pressure's change [Pa].
    """
    h = S.h
    iw, ip, itq, ic = (W_A, P_A, TQ_A, COMP_A) if port == 0 else (W_B, P_B, TQ_B, COMP_B)
    a_wp, a_pw, a_pp = jac[J_WP_A + port], jac[J_PW_A + port], jac[ip]
    a_pc, a_cp, a_cc = jac[J_PC_A + port], jac[J_CP_A + port], jac[ic]
    fw = h * dx[iw] + S.torque_mean * dx[itq] * jac[J_WT_A + port]
    fp, fc = h * dx[ip], h * dx[ic]
    # (I - g^2 hJ) h f
    g2h = ROS_GAMMA * ROS_GAMMA * h
    rw = fw - g2h * a_wp * fp
    rp = fp - g2h * (a_pw * fw + a_pp * fp + a_pc * fc)
    rc = fc - g2h * (a_cp * fp + a_cc * fc)
    gh = ROS_GAMMA * h
    c = (gh * a_wp, gh * a_pw, gh * a_pp, gh * a_pc, gh * a_cp, gh * a_cc)
    rw, rp, rc = _block_solve(c[0], c[1], c[2], c[3], c[4], c[5], rw, rp, rc)
    dw, dp, dc = _block_solve(c[0], c[1], c[2], c[3], c[4], c[5], rw, rp, rc)
    old = x[ip]
    x[ip] = max(old + dp, floor)
    x[ic] += dc
    x[iw] += dw
    return x[ip] - old


@njit(cache=True, inline="always", error_model="numpy")
def _stick_or_slip(x, port, w_old, dp, dx, jac, out, S, P):
    """Karnopp friction's events within a sub-step, for a shaft of speed ``w_old`` at its start
    whose hose pressure moved by ``dp`` [Pa].

    - A slipping shaft whose speed crosses zero stops there if static friction can hold it (the
      stick band alone misses a crossing faster than the band per sub-step, and friction would
      chatter the speed across zero); a drive that exceeds it at the crossing turns the shaft,
      and friction turns with it for the rest of the sub-step.
    - A stuck shaft whose drive passes the static level within the sub-step (the electric
      torque moving along its lag) breaks away at that instant, found on the torque's
      exponential path; from then the excess drive accelerates it (kinetic equals static
      friction at zero speed).
    """
    iw, itq = (W_A, TQ_A) if port == 0 else (W_B, TQ_B)
    drive, static = out[X_DRIVE_A + port], out[X_STATIC_A + port]
    if abs(w_old) < P.stick_speed and abs(drive) <= static:
        tau = P.torque_time_constant
        final = drive - tau * dx[itq]  # the drive once the torque has reached its command
        if abs(drive - S.torque * dx[itq]) > static:  # past the static level at the end
            side = math.copysign(static, final)
            # drive(t) = final + (drive - final) exp(-t/tau) reaches the static level at t0
            decay0 = (side - final) / (drive - final)
            t0 = -tau * math.log(decay0)
            excess = (final - side) * (S.h - t0) + (drive - final) * tau * (decay0 - math.exp(-S.h / tau))
            x[iw] += excess / P.inertia
    elif x[iw] * w_old < 0.0:
        # the instant of the crossing and the drive then (the hose pressure and the torque
        # move over the sub-step, taken linear)
        at = w_old / (w_old - x[iw])
        end = drive + P.inertia * jac[J_WP_A + port] * dp - S.torque * dx[itq]
        cross = drive + at * (end - drive)
        if abs(cross) <= static:
            x[iw] = 0.0
        else:  # through zero: friction (at its static level at zero speed) turns with the speed
            x[iw] += math.copysign(2.0 * static * (1.0 - at) * S.h / P.inertia, w_old)


@njit(cache=True, inline="always", error_model="numpy")
def _refill(x, ip, ivoid, P):
    """A void that refilled within the sub-step: the rest of its inflow compresses the hose
    (mass kept: ``dp = dV / (V/beta_eff)`` at the floor's bulk modulus)."""
    if x[ivoid] < 0.0:
        x[ip] += -x[ivoid] * _stiffness(x[ip], P)[0] / P.hose_volume
        x[ivoid] = 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _moog_step(x, cmd, transition):
    """The Moog spool's exact step toward its held command ``cmd``, stopped at its ends."""
    f00, f01, f10, f11 = transition
    e, v = x[MOOG_X] - cmd, x[MOOG_V]
    x[MOOG_X], x[MOOG_V] = cmd + f00 * e + f01 * v, f10 * e + f11 * v
    if x[MOOG_X] > 1.0:
        x[MOOG_X], x[MOOG_V] = 1.0, 0.0
    elif x[MOOG_X] < -1.0:
        x[MOOG_X], x[MOOG_V] = -1.0, 0.0


@njit(cache=True, error_model="numpy")
def advance(x, u, P, S, n_sub, dx, jac, aux, aux_scratch):
    """Integrate the plant over ``n_sub`` sub-steps ``S`` (:class:`SubStep`) with inputs ``u`` held.

    Per sub-step, from the rates at its start:

    - each port's shaft speed, hose pressure and compensator chamber as one linearly implicit
      block (:func:`_motor_hose_step`), the hose floored at vapour pressure;
    - supply pressures: linearly implicit Euler ``p += h p' / (1 - h J_pp)`` (A-stable on the
      stiff nodes), floored at vapour pressure;
    - the angles: the mean of the old and the new speed (exact under constant acceleration: the
      encoder's speed word is an angle difference, which an angle lagging by half a sub-step
      would bias by ``h w'/2``);
    - first-order lags of a held or slow input (current loop, turbine): their exact
      exponential step; the RC filters with their input ramping over the sub-step (first-order
      hold);
    - Moog spool: the exact transition of its second order toward the held command;
    - PVES spool (rate-limited), vapour voids, temperature: explicit Euler.

    ``aux`` is left holding the algebraic outputs at the start of the step.  Returns False if
    the state became non-finite (divergence).
    """
    h = S.h
    cmd = min(1.0, max(-1.0, u[U_MOOG]))
    for j in range(n_sub):
        out = aux if j == 0 else aux_scratch
        plant_rhs(x, u, P, dx, jac, out)
        w_a, w_b = x[W_A], x[W_B]
        dp_a = _motor_hose_step(x, 0, dx, jac, S, P.vapour_gauge)
        dp_b = _motor_hose_step(x, 1, dx, jac, S, P.vapour_gauge)
        dp_up = _implicit_pressure(x, P_UP, dx, jac, h, P.vapour_gauge)
        dp_gal = _implicit_pressure(x, P_GAL, dx, jac, h, P.vapour_gauge)
        _stick_or_slip(x, 0, w_a, dp_a, dx, jac, out, S, P)
        _stick_or_slip(x, 1, w_b, dp_b, dx, jac, out, S, P)
        for i in _EXPLICIT:
            x[i] += h * dx[i]
        # a void takes the displacement flow of the shaft's mean speed, as the angle does
        x[VOID_A] += 0.5 * h * jac[J_VW_A] * (x[W_A] - w_a)
        x[VOID_B] += 0.5 * h * jac[J_VW_B] * (x[W_B] - w_b)
        x[TQ_A] += S.torque * dx[TQ_A]
        x[TQ_B] += S.torque * dx[TQ_B]
        # the RC filters' inputs ramp with their pressures over the sub-step (first-order
        # hold: held at the start value, the filter would lag by half a sub-step more)
        x[RC_A] += S.rc * dx[RC_A] + S.rc_ramp * dp_a
        x[RC_B] += S.rc * dx[RC_B] + S.rc_ramp * dp_b
        x[RC_UP] += S.rc * dx[RC_UP] + S.rc_ramp * dp_up
        x[RC_GAL] += S.rc * dx[RC_GAL] + S.rc_ramp * dp_gal
        x[Q_TURB] += S.turbine * dx[Q_TURB]
        _moog_step(x, cmd, S.moog)
        _refill(x, P_A, VOID_A, P)
        _refill(x, P_B, VOID_B, P)
        for iw in (W_A, W_B):
            if abs(x[iw]) < 1e-30:
                x[iw] = 0.0  # flush the stuck shaft's decaying residue (no denormals)
        x[TH_A] += 0.5 * h * (w_a + x[W_A])
        x[TH_B] += 0.5 * h * (w_b + x[W_B])
        if abs(x[SPOOL]) > 1.0:
            x[SPOOL] = math.copysign(1.0, x[SPOOL])
    return math.isfinite(np.sum(x))
