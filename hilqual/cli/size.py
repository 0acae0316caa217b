"""``hilqual size``: which servo motor on which gear motor for this environment (thesis ch. VI).

The environment's largest flow, pressure and flow rate of change given directly (``--q-max``,
``--p-max``, ``--qdot-max``) or from a catalogue experiment run with an ideal actuator
(``--experiment``); what it computes and the exit codes: :mod:`hilqual.sizing.command`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``size`` options to ``parser``."""
    parser.epilog = ("exit codes: 0 at least one servo motor x gear motor combination passes "
                     "every check; 1 none fits (the table says which check each fails); 2 bad "
                     "or missing input (the option or the file and key named, nothing written)")
    given = parser.add_argument_group("the environment given directly")
    given.add_argument("--q-max", metavar="FLOW", help='largest flow, e.g. "7.5 gpm"')
    given.add_argument("--p-max", metavar="PRESSURE", help='largest pressure, e.g. "1700 psi"')
    given.add_argument("--qdot-max", metavar="FLOW/TIME",
                       help='largest rate of change of flow, e.g. "20 gpm/s"')
    given.add_argument("--natural-frequency", metavar="FREQ",
                       help='natural frequency of the environment (K3), e.g. "4.7 Hz"')
    sim = parser.add_argument_group("the environment of a catalogue experiment, ideal actuator")
    sim.add_argument("--experiment", metavar="ID", help="experiment id (hilqual list)")
    sim.add_argument("--catalogue", type=Path, default=None,
                     help="experiment catalogue folder (default experiments/)")
    sim.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override an experiment or rig value (as hilqual run --set)")
    sim.add_argument("--window", nargs=2, type=float, metavar=("START", "STOP"),
                     help="time window [s] of the run to take the maxima from")
    design = parser.add_argument_group("the emulator")
    design.add_argument("--rig", default=None, help="rig file (default: the experiment's, or "
                        "gatech-2005): coupling, friction, valve, hoses")
    design.add_argument("--servo-motors", type=Path, default=None, metavar="FILE",
                        help="servo motor file (default reference_data/actuators/servo_motors.toml)")
    design.add_argument("--gear-motors", type=Path, default=None, metavar="FILE",
                        help="gear motor file (default reference_data/actuators/gear_motors.toml)")
    design.add_argument("--coupling-inertia", metavar="INERTIA",
                        help="shaft coupling inertia (default the rig's motor.coupling_inertia)")
    design.add_argument("--viscous-friction", metavar="N*m*s/rad",
                        help="viscous friction of a unit (default the rig's gear_motor.viscous_friction)")
    design.add_argument("--loop-bandwidth", metavar="FREQ",
                        help="small-signal speed-loop bandwidth (default the thesis's 11 Hz, "
                             "figures.toml S1)")
    out = parser.add_argument_group("output")
    out.add_argument("--json", action="store_true", help="print JSON instead of a table")
    out.add_argument("--plot", type=Path, default=None, metavar="PATH",
                     help="write required torque against displacement (.png or .svg)")


def run(args: argparse.Namespace) -> int:
    """Run ``hilqual size``; returns the exit code."""
    from hilqual.sizing.command import run as run_size

    return run_size(args)
