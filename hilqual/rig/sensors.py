"""Sensor noise and read-out (thesis p. 24 and Figs. 16-17).

The pressure transducers (0-3000 psi) are read through a ~220 Hz RC filter by a 16-bit A/D
card at the controller rate.  What is left of the motor amplifiers' electrical noise after
the fixes of p. 24 is < 1 % of full scale: broadband noise (band-limited by the RC filter),
spectral lines at 24 and 75 Hz (Fig. 16) and low-frequency content rising toward 0 Hz
(Fig. 17).  The noise is generated up front from the experiment's seed (numpy PCG64), so the
same seed gives the same numbers bit for bit and another seed changes only the noise.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hilqual.rig.params import RigParameters

__all__ = ["pressure_noise", "quantize", "N_PRESSURE_SENSORS", "has_read_out_noise"]

#: rod port, cap port, orifice-meter upstream, orifice-meter downstream (P gallery)
N_PRESSURE_SENSORS = 4
DRIFT_CUTOFF_HZ = 2.0  # [Hz] corner of the low-frequency noise (Fig. 17)


#: the sensor values whose product with the full scale makes the read-out noise
#: (:func:`pressure_noise`: broadband, drift, the 24 Hz and 75 Hz lines)
NOISE_TERMS = ("pressure_noise", "drift_noise", "line_24hz", "line_75hz")


def has_read_out_noise(rig: RigParameters) -> bool:
    """Whether :func:`pressure_noise` draws any noise for ``rig`` (False: every term is 0,
    each reading's noise is ±0)."""
    sensors = rig.section("sensors")
    return any(sensors[key] for key in NOISE_TERMS)


def pressure_noise(rig: RigParameters, n_samples: int, dt: float, seed: int) -> np.ndarray:
    """Additive noise of each pressure read-out [Pa], shape (4, n_samples).

    The array is the transpose of a C-ordered (n_samples, 4) one: a step's four readings lie
    together, as the engine reads them.

    Parameters
    ----------
    rig : RigParameters
    n_samples : int
    dt : float  [s] sampling step
    seed : int  experiment seed
    """
    s = rig.section("sensors")
    full_scale = s["pressure_full_scale"]
    rng = np.random.Generator(np.random.PCG64(seed))
    t = np.arange(n_samples) * dt
    # broadband noise through the RC filter, as sampled (discrete first-order equivalent)
    pole = math.exp(-2.0 * math.pi * s["rc_cutoff"] * dt)
    white = rng.standard_normal((N_PRESSURE_SENSORS, n_samples))
    drift_pole = math.exp(-2.0 * math.pi * DRIFT_CUTOFF_HZ * dt)
    drift_white = rng.standard_normal((N_PRESSURE_SENSORS, n_samples))
    phases = rng.uniform(0.0, 2.0 * math.pi, size=(N_PRESSURE_SENSORS, 2))
    lines = np.empty((4, n_samples))  # sin and cos of the 24 Hz and the 75 Hz line
    amplitudes = np.empty(2)
    for column, (frequency, key) in enumerate(((24.0, "line_24hz"), (75.0, "line_75hz"))):
        # sin(wt + phi) = sin(wt) cos(phi) + cos(wt) sin(phi): two sine evaluations per line
        arg = 2.0 * math.pi * frequency * t
        lines[2 * column], lines[2 * column + 1] = np.sin(arg), np.cos(arg)
        amplitudes[column] = s[key] * full_scale
    noise = np.empty((n_samples, N_PRESSURE_SENSORS))
    _shape_noise(white, pole, s["pressure_noise"] * full_scale / math.sqrt((1.0 - pole) / (1.0 + pole)),
                 drift_white, drift_pole, s["drift_noise"] * full_scale / math.sqrt((1.0 - drift_pole) / (1.0 + drift_pole)),
                 lines, amplitudes, np.cos(phases), np.sin(phases), noise)
    return noise.T


@njit(cache=True, error_model="numpy")
def _shape_noise(white, pole, gain, drift_white, drift_pole, drift_gain, lines, amplitudes, cos_phi, sin_phi, out):
    """The read-out noise from its white sources [Pa] into ``out`` (n, 4): each sensor's white
    noise through the RC filter's discrete first-order equivalent (``y_k = pole y_(k-1) +
    (1 - pole) x_k``, as ``scipy.signal.lfilter`` computes it) times ``gain``, the same for
    the drift, and the two spectral lines at their phases (Figs. 16-17)."""
    for sensor in range(white.shape[0]):
        y = 0.0
        yd = 0.0
        a24 = amplitudes[0]
        a75 = amplitudes[1]
        c24, s24 = cos_phi[sensor, 0], sin_phi[sensor, 0]
        c75, s75 = cos_phi[sensor, 1], sin_phi[sensor, 1]
        for k in range(white.shape[1]):
            y = pole * y + (1.0 - pole) * white[sensor, k]
            yd = drift_pole * yd + (1.0 - drift_pole) * drift_white[sensor, k]
            v = y * gain + yd * drift_gain
            v += a24 * (c24 * lines[0, k] + s24 * lines[1, k])
            v += a75 * (c75 * lines[2, k] + s75 * lines[3, k])
            out[k, sensor] = v


@njit(cache=True, error_model="numpy")
def quantize(value, quantum):
    """Round ``value`` to the nearest multiple of ``quantum`` (A/D or digital word)."""
    return math.floor(value / quantum + 0.5) * quantum
