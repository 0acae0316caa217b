"""Modes of a linear model: frequency, damping ratio and the states that make them.

For each eigenvalue ``z`` of the period map (sample time T, one amplifier period):
``s = ln(z) / T``, frequency ``|Im s| / 2π`` [Hz], damping ratio ``−Re s / |s|``.  A
negative real ``z`` has ``Im s = π/T``: the mode alternates at the period's Nyquist
frequency.  Eigenvalues below :data:`DEADBEAT_Z` in magnitude (gone within one period: the
delay lines of the amplifier) are counted, not listed.

Participation factors (Pérez-Arriaga, Verghese & Schweppe, IEEE Trans. PAS 101(9), 1982):
``p_ki = |w_ik v_ki|`` with ``v`` the right and ``w`` the left eigenvectors (``W = V⁻¹``),
normalised to sum 1 per mode: the share of state k in mode i, independent of the states'
units.  A port's *motor-hose mode* is the oscillatory mode with the largest participation
of that port's shaft speed and hose pressure (the J ω' = k_d p − τ, (V/β) p' = q − k_d ω pair),
the pressure's RC-filtered reading counted with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hilqual.analysis.linearize import LinearModel

__all__ = ["Mode", "modes", "motor_hose_mode", "match_mode", "DEADBEAT_Z", "MOTOR_HOSE_STATES"]

#: eigenvalues smaller than this [1] decay within one period: counted, not listed
DEADBEAT_Z = 1e-6
#: how many states a mode lists, and the least share a listed state has [1]
TOP_STATES, MIN_SHARE = 6, 0.02
#: least summed share of a port's speed and hose pressure in its motor-hose mode [1]
MIN_MOTOR_HOSE_SHARE = 0.2
#: the states of each port's motor-hose pair: shaft speed, hose pressure and its reading
#: through the 220 Hz RC filter (0.7 ms behind it, the two share a mode's participation)
MOTOR_HOSE_STATES = {"a": ("speed_a_rad_s", "pressure_hose_a_pa", "rc_a_pa"),
                     "b": ("speed_b_rad_s", "pressure_hose_b_pa", "rc_b_pa")}


@dataclass(frozen=True, eq=False)
class Mode:
    """One eigenvalue of the period map (one of a complex pair).

    Attributes
    ----------
    z : complex  eigenvalue of the period map [1]
    s : complex  ``ln(z)/T`` [1/s]
    frequency_hz : float  ``|Im s|/2π`` [Hz]
    damping_ratio : float  ``−Re s/|s|`` [1]; nan for s = 0
    participation : ndarray  share of each state [1], summing to 1
    vector : ndarray  right eigenvector in scaled state coordinates (for tracking)
    state_names : tuple of str
    """

    z: complex
    s: complex
    frequency_hz: float
    damping_ratio: float
    participation: np.ndarray
    vector: np.ndarray
    state_names: tuple[str, ...]

    @property
    def oscillatory(self) -> bool:
        """A complex pair (a negative real z alternates at the Nyquist frequency: not counted)."""
        return self.z.imag > 0.0

    def share(self, names) -> float:
        """Summed participation of the named states [1] (missing names count 0)."""
        index = {n: i for i, n in enumerate(self.state_names)}
        return float(sum(self.participation[index[n]] for n in names if n in index))

    def dominant_states(self, top: int = TOP_STATES, min_share: float = MIN_SHARE) -> list[tuple[str, float]]:
        """The states with the largest participation, largest first: (name, share)."""
        order = np.argsort(-self.participation)[:top]
        return [(self.state_names[i], float(self.participation[i])) for i in order
                if self.participation[i] >= min_share]

    def as_dict(self) -> dict:
        """JSON-ready: frequency, damping, z, s and the dominant states with their shares."""
        dominant = self.dominant_states()
        return {"frequency_hz": self.frequency_hz, "damping_ratio": _finite_or_none(self.damping_ratio),
                "z": [self.z.real, self.z.imag], "s_per_s": [self.s.real, self.s.imag],
                "states": [n for n, _ in dominant], "participation": [p for _, p in dominant]}


def _finite_or_none(value: float):
    return float(value) if math.isfinite(value) else None


def _participation(left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Participation factors p[k, i] = |w_ik v_ki| / |w_i·v_i|, columns normalised to 1.

    ``left[:, i]`` satisfies ``left[:, i]^H A = z_i left[:, i]^H``.  Computed per mode, not
    by inverting the eigenvector matrix: the amplifier's delay lines make z = 0 defective.
    """
    p = np.abs(left.conj() * right)
    total = p.sum(axis=0)
    return p / np.where(total > 0, total, 1.0)


def _mode(z: complex, vector: np.ndarray, participation: np.ndarray, period_s: float, names) -> Mode:
    s = complex(np.log(complex(z))) / period_s
    frequency = abs(s.imag) / (2.0 * math.pi)
    damping = -s.real / abs(s) if abs(s) > 0 else math.nan
    return Mode(complex(z), s, frequency, damping, participation, vector, tuple(names))


def modes(model: LinearModel) -> tuple[list[Mode], int]:
    """The model's modes, slowest first (one per complex pair), and how many were deadbeat.

    Returns
    -------
    (list of Mode, int)
    """
    values, left, vectors = scipy.linalg.eig(model.scaled_a, left=True, right=True)
    participation = _participation(left, vectors)
    listed = [i for i in range(len(values)) if abs(values[i]) >= DEADBEAT_Z and values[i].imag >= 0.0]
    listed.sort(key=lambda i: -abs(values[i]))
    result = [_mode(values[i], vectors[:, i], participation[:, i], model.period_s, model.state_names)
              for i in listed]
    return result, int(np.sum(np.abs(values) < DEADBEAT_Z))


def motor_hose_mode(mode_list: list[Mode], port: str) -> Mode | None:
    """The oscillatory mode with the largest share of the port's shaft speed and hose pressure.

    None when no oscillatory mode has :data:`MIN_MOTOR_HOSE_SHARE` of them (a stuck shaft).
    """
    names = MOTOR_HOSE_STATES[port]
    candidates = [m for m in mode_list if m.oscillatory and m.share(names) >= MIN_MOTOR_HOSE_SHARE]
    return max(candidates, key=lambda m: m.share(names)) if candidates else None


def _similarity(reference: Mode, candidate: Mode) -> float:
    """|cos| of the angle between the two modes' eigenvectors on their common states [1]."""
    common = [n for n in reference.state_names if n in candidate.state_names]
    ri = {n: i for i, n in enumerate(reference.state_names)}
    ci = {n: i for i, n in enumerate(candidate.state_names)}
    u = np.array([reference.vector[ri[n]] for n in common])
    v = np.array([candidate.vector[ci[n]] for n in common])
    norm = np.linalg.norm(u) * np.linalg.norm(v)
    return float(abs(np.vdot(u, v)) / norm) if norm > 0 else 0.0


def match_mode(reference: Mode, mode_list: list[Mode]) -> tuple[Mode | None, float]:
    """The mode of ``mode_list`` that continues ``reference`` after a small change.

    Eigenvector similarity first (the same states moving the same way), the nearest
    eigenvalue (in s) breaking near-ties.  Returns (mode, similarity [1]).
    """
    candidates = [m for m in mode_list if m.oscillatory == reference.oscillatory]
    if not candidates:
        return None, 0.0
    scale = max(abs(reference.s), 1.0)

    def score(m: Mode) -> float:
        return _similarity(reference, m) - 0.1 * abs(m.s - reference.s) / scale

    best = max(candidates, key=score)
    return best, _similarity(reference, best)
