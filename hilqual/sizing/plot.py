"""The sizing plot: required torque against displacement (ch. VI, pp. 96-97).

One curve per servo motor, ``p_max·k_d + (J(k_d)·q̇_max + b·q_max)/k_d`` with
``J(k_d) = rotor + coupling + j·k_d``; the pressure term alone (dashed, the same for every
motor); each motor's rated torque (dotted); the optimum of each curve (a dot); the gear
motors of the catalogue (vertical lines).  Log-log axes: the two terms are straight lines
of slope +1 and −1, the optimum their crossing.  Displacement in in³/rev (the thesis's unit),
torque in N·m.  PNG or SVG by the file's suffix.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hilqual.errors import InputError
from hilqual.fileio import atomic_file
from hilqual.sizing import equations as eq
from hilqual.sizing.check import SizingResult
from hilqual.units import convert

__all__ = ["plot_sizing", "PLOT_SUFFIXES"]

PLOT_SUFFIXES = (".png", ".svg")
_IN3_REV = "in^3/rev"


def _displacement_grid(result: SizingResult, gear_displacements) -> np.ndarray:
    """Log-spaced k_d [m³/rad] spanning the optima and the gear motors, a decade around."""
    points = [o.displacement_m3_rad for o in result.optima if o.displacement_m3_rad > 0]
    points += list(gear_displacements)
    low, high = min(points), max(points)
    return np.geomspace(low / 10.0, high * 10.0, 400)


def plot_sizing(result: SizingResult, servo_motors, gear_motors, path: str | Path) -> Path:
    """Write the plot of the module docstring to ``path`` (.png or .svg); returns the path.

    Raises
    ------
    InputError
        ``path`` with another suffix, or a folder that cannot be written (key ``--plot``).
    """
    path = Path(path)
    if path.suffix.lower() not in PLOT_SUFFIXES:
        raise InputError(f"plot file must end in {' or '.join(PLOT_SUFFIXES)}, got {path.name!r}",
                         key="--plot")
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    inputs = result.inputs
    k = _displacement_grid(result, [g.displacement.si for g in gear_motors])
    x = convert(k, "m^3/rad", _IN3_REV)
    fig, ax = plt.subplots(figsize=(10.0, 5.0))
    ax.loglog(x, eq.torque_from_pressure_nm(inputs.pressure_max_pa, k), "k--", lw=1,
              label="p_max·k_d (pressure)")
    for n, (servo, optimum) in enumerate(zip(servo_motors, result.optima, strict=True)):
        color = f"C{n}"
        inertia = eq.shaft_inertia_kg_m2(servo.rotor_inertia.si, inputs.coupling_inertia_kg_m2,
                                         inputs.gear_inertia_per_displacement * k)
        torque = eq.required_torque_nm(inputs.pressure_max_pa, inputs.flow_max_m3_s,
                                       inputs.flow_rate_max_m3_s2, inertia,
                                       inputs.viscous_friction_n_m_s_rad, k)
        ax.loglog(x, torque, color=color, lw=1.8, label=f"required, {servo.id}")
        ax.axhline(servo.rated_torque.si, color=color, ls=":", lw=1.2,
                   label=f"rated {servo.rated_torque.si:.3g} N·m, {servo.id}")
        if optimum.displacement_m3_rad > 0:
            ax.plot(convert(optimum.displacement_m3_rad, "m^3/rad", _IN3_REV),
                    optimum.torque_required_nm, "o", color=color, ms=7,
                    label=f"optimum {convert(optimum.displacement_m3_rad, 'm^3/rad', _IN3_REV):.3g}"
                          f" in³/rev, {optimum.torque_required_nm:.3g} N·m")
    for gear in gear_motors:
        gx = convert(gear.displacement.si, "m^3/rad", _IN3_REV)
        ax.axvline(gx, color="0.4", lw=1.0)
        ax.annotate(f"{gear.id}\n{gx:.3g} in³/rev", (gx, 0.97), xycoords=("data", "axes fraction"),
                    ha="left", va="top", fontsize=8, xytext=(3, 0), textcoords="offset points")
    ax.set_xlabel("gear motor displacement k_d [in³/rev]")
    ax.set_ylabel("torque [N·m]")
    ax.set_title("Required torque against displacement (thesis ch. VI)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    try:  # a unique temporary name, renamed: no half-written plot, no link followed
        with atomic_file(path, "wb") as handle:
            fig.savefig(handle, dpi=120, format=path.suffix.lower()[1:])
    except OSError as exc:
        raise InputError(f"cannot write the plot: {exc}", file=str(path), key="--plot") from None
    finally:
        plt.close(fig)
    return path
