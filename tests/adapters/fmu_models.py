"""FMUs with known answers for the adapter tests, built with pythonfmu (FMI 2.0) and
pythonfmu3 (FMI 3.0) into a temporary folder.

The model: each port's speed and pressure follow their reference through a pure delay and
a second-order low pass

    G(s) = wn^2 / (s^2 + 2 zeta wn s + wn^2) * exp(-s * delay)

(one (wn, zeta, delay) for speed, one for pressure), integrated exactly over each
communication step for an input held constant over the step (zero-order hold, the
discretisation of ``control.c2d(G, dt, "zoh")``).  A port follows its speed reference in
mode 2 and its pressure reference in mode 3; in the other modes that channel's input is 0.
``torque_cmd_x_nm = inertia * d(speed)/dt``: a torque that the effort metric can read.
Parameters: ``initial_pressure_x_pa`` (the contract's optional start pressures) and
``speed_gain`` (DC gain of the speed channels, default 1; for ``[fmu.start]``).
The FMU has no ``pressure_true_*``, flow or supply outputs, so those columns are absent.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path

import control
import numpy as np

__all__ = ["Channel", "SPEED", "PRESSURE", "INERTIA", "build_fmu", "analytic_bandwidth_hz",
           "analytic_settling_time_s"]


@dataclass(frozen=True)
class Channel:
    """A second-order response with a pure delay: natural frequency [Hz], damping ratio,
    delay [s] (a whole number of 1 ms steps)."""

    natural_frequency_hz: float
    damping_ratio: float
    delay_s: float

    @property
    def wn(self) -> float:
        return 2.0 * np.pi * self.natural_frequency_hz

    def continuous(self) -> control.TransferFunction:
        """G(s) without the delay."""
        return control.tf([self.wn**2], [1.0, 2.0 * self.damping_ratio * self.wn, self.wn**2])

    def sampled(self, dt: float) -> control.TransferFunction:
        """What the harness sees at its 1 kHz samples: c2d(G, zoh) * z^-(delay/dt)."""
        delay_steps = int(round(self.delay_s / dt))
        return control.c2d(self.continuous(), dt, "zoh") * control.tf([1.0], [1.0] + [0.0] * delay_steps, dt)


SPEED = Channel(natural_frequency_hz=14.0, damping_ratio=0.6, delay_s=0.004)
PRESSURE = Channel(natural_frequency_hz=7.0, damping_ratio=0.45, delay_s=0.002)
INERTIA = 0.012  # [kg*m^2] thesis p. 101: rotor + coupling + gear motor

_BODY = '''
import math
import numpy as np
from scipy.linalg import expm

CHANNELS = {{"speed": ({s.wn!r}, {s.damping_ratio!r}, {s.delay_s!r}),
            "pressure": ({p.wn!r}, {p.damping_ratio!r}, {p.delay_s!r})}}
INERTIA = {inertia!r}


class _Channel:
    """x = [y, dy/dt]; exact zero-order-hold step of a second order with delay line."""

    def __init__(self, wn, zeta, delay, initial):
        self.wn, self.zeta, self.delay = wn, zeta, delay
        self.x = np.array([initial, 0.0])
        self.line = None
        self.dt = None

    def step(self, u, dt):
        if self.dt != dt:
            a = np.array([[0.0, 1.0], [-self.wn**2, -2.0 * self.zeta * self.wn]])
            m = np.zeros((3, 3))
            m[:2, :2], m[1, 2] = a * dt, self.wn**2 * dt
            e = expm(m)
            self.ad, self.bd, self.dt = e[:2, :2], e[:2, 2], dt
            n = int(round(self.delay / dt))
            self.line = [self.x[0]] * n
        if self.line:
            self.line.append(u)
            u = self.line.pop(0)
        self.x = self.ad @ self.x + self.bd * u


class {class_name}({base}):
    author = "hilqual tests"
    description = "second-order speed and pressure responses with a pure delay"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.valve_cmd_v = 6.0
        self.mode_a = 0
        self.mode_b = 0
        self.ref_a = 0.0
        self.ref_b = 0.0
        self.initial_pressure_a_pa = 0.0
        self.initial_pressure_b_pa = 0.0
        self.speed_gain = 1.0
        for name in ("speed_meas_a_rad_s", "speed_meas_b_rad_s", "pressure_a_pa",
                     "pressure_b_pa", "torque_cmd_a_nm", "torque_cmd_b_nm"):
            setattr(self, name, 0.0)
        self._ports = None
{independent}        self.register_variable({real}("valve_cmd_v", causality={causality}.input{start}))
        for name in ("mode_a", "mode_b"):
            self.register_variable({integer}(name, causality={causality}.input,
                                            variability={variability}.discrete{start}))
        for name in ("ref_a", "ref_b"):
            self.register_variable({real}(name, causality={causality}.input{start}))
        for name in ("initial_pressure_a_pa", "initial_pressure_b_pa", "speed_gain"):
            self.register_variable({real}(name, causality={causality}.parameter,
                                          variability={variability}.tunable{start}))
        for name in {outputs!r}:
            self.register_variable({real}(name, causality={causality}.output))

    def _make_ports(self):
        self._ports = {{}}
        for port in ("a", "b"):
            p0 = getattr(self, "initial_pressure_%s_pa" % port)
            self._ports[port] = (_Channel(*CHANNELS["speed"], 0.0), _Channel(*CHANNELS["pressure"], p0))

    def exit_initialization_mode(self):
        self._make_ports()
        self._publish()

    def _publish(self):
        for port in ("a", "b"):
            speed, pressure = self._ports[port]
            setattr(self, "speed_meas_%s_rad_s" % port, float(speed.x[0]))
            setattr(self, "pressure_%s_pa" % port, float(pressure.x[0]))
            setattr(self, "torque_cmd_%s_nm" % port, float(INERTIA * speed.x[1]))

    def do_step(self, current_time, step_size):
        if self._ports is None:
            self._make_ports()
        for port in ("a", "b"):
            mode, ref = getattr(self, "mode_" + port), getattr(self, "ref_" + port)
            speed, pressure = self._ports[port]
            speed.step(self.speed_gain * ref if mode == 2 else 0.0, step_size)
            pressure.step(ref if mode == 3 else 0.0, step_size)
        self._publish()
        self.time = current_time + step_size
        return True
'''

OUTPUTS = ("speed_meas_a_rad_s", "speed_meas_b_rad_s", "pressure_a_pa", "pressure_b_pa",
           "torque_cmd_a_nm", "torque_cmd_b_nm")


def build_fmu(folder: Path, *, version: str = "2.0", class_name: str = "SecondOrderRig",
              outputs: tuple[str, ...] = OUTPUTS, initial_pressure_a_pa: float | None = None) -> Path:
    """Write the model script and build it into ``folder/<class_name>.fmu``.

    ``outputs`` chooses which output columns the FMU declares (fewer: absent columns).
    """
    if version == "2.0":
        header = ("from pythonfmu import Fmi2Slave, Fmi2Causality, Fmi2Variability, Real, Integer\n")
        names = dict(base="Fmi2Slave", real="Real", integer="Integer", causality="Fmi2Causality",
                     variability="Fmi2Variability", start="", independent="")
    else:
        header = ("from pythonfmu3 import Fmi3Slave, Fmi3Causality, Fmi3Variability, Float64, Int32\n")
        names = dict(base="Fmi3Slave", real="Float64", integer="Int32", causality="Fmi3Causality",
                     variability="Fmi3Variability", start="",
                     independent=("        self.time = 0.0\n        self.register_variable(Float64(\"time\", "
                                  "causality=Fmi3Causality.independent, "
                                  "variability=Fmi3Variability.continuous))\n"))
    source = header + _BODY.format(s=SPEED, p=PRESSURE, inertia=INERTIA, class_name=class_name,
                                   outputs=tuple(outputs), **names)
    if initial_pressure_a_pa is not None:
        source = source.replace("self.initial_pressure_a_pa = 0.0",
                                f"self.initial_pressure_a_pa = {initial_pressure_a_pa!r}")
    folder.mkdir(parents=True, exist_ok=True)
    script = folder / f"{class_name.lower()}.py"
    script.write_text(textwrap.dedent(source), encoding="utf-8")
    if version == "2.0":
        from pythonfmu import FmuBuilder
    else:
        from pythonfmu3 import FmuBuilder
    return Path(FmuBuilder.build_FMU(script, dest=folder))


def analytic_bandwidth_hz(channel: Channel, dt: float, phase_deg: float = -90.0) -> float:
    """Frequency [Hz] where the sampled response's phase (delay included) crosses
    ``phase_deg``: a root of the phase of ``channel.sampled(dt)`` on a fine grid."""
    system = channel.sampled(dt)
    f = np.linspace(0.1, 0.45 / dt, 200_000)
    response = system(np.exp(1j * 2 * np.pi * f * dt))
    phase = np.degrees(np.unwrap(np.angle(response)))
    k = int(np.flatnonzero(phase <= phase_deg)[0])
    return float(np.interp(phase_deg, [phase[k], phase[k - 1]], [f[k], f[k - 1]]))


def analytic_settling_time_s(channel: Channel, band: float) -> float:
    """Settling time [s] of the continuous step response (control.step_info) plus the delay."""
    info = control.step_info(channel.continuous(), SettlingTimeThreshold=band)
    return float(info["SettlingTime"]) + channel.delay_s
