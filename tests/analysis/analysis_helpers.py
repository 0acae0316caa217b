"""Helpers of the analysis tests: a purely linear rig, its analytic poles, catalogue scenarios."""

from pathlib import Path

from hilqual.catalogue.loader import load_experiment
from hilqual.rig import PortSetup, Scenario
from hilqual.catalogue.scenario import build_scenario

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"

#: rig values that make the motor unit and its hose linear: no friction but viscous, no ripple,
#: viscosity independent of temperature, a bulk modulus independent of pressure (entrained air
#: negligible above 1 Pa absolute), no shock-valve flow
LINEAR_OVERRIDES = {
    "gear_motor.coulomb_torque": "0 N*m", "gear_motor.pressure_friction": "0",
    "gear_motor.displacement_ripple": "0", "gear_motor.once_per_rev_leakage": "0",
    "gear_motor.leakage_ripple": "0", "oil.viscosity_temperature_coefficient": "0 1/K",
    "hose.air_pressure": "1 Pa", "valve.relief_gain": "1e-20 m^3/(s*Pa)",
}
TORQUE_NM = 10.0  # [N*m] open-loop torque on port A


def linear_scenario(rig, duration=0.5):
    """Port A on an open-loop torque at valve neutral, started at its equilibrium (the motor
    pumps the leakage back: w = -c p / k_d with k_d p = torque)."""
    kd = rig["gear_motor.displacement"]
    p0 = TORQUE_NM / kd
    w0 = -rig["gear_motor.leakage_coefficient"] * p0 / kd
    return Scenario(duration, port_a=PortSetup("torque", TORQUE_NM, initial_pressure=p0, initial_speed=w0),
                    valve_command=6.0, supply="off")


def catalogue_scenario(experiment_id, rig):
    """(experiment, scenario) of a catalogue experiment, as ``hilqual run`` builds it."""
    path = next(EXPERIMENTS.glob(f"{experiment_id}*.toml"))
    experiment = load_experiment(path)
    return experiment, build_scenario(experiment, rig)


def analytic_motor_hose_poles(rig):
    """Roots of the motor-hose pair J w' = k_d p - b w - tau, (V/beta) p' = q - k_d w - c p [1/s]."""
    j = rig["motor.rotor_inertia"] + rig["motor.coupling_inertia"] + rig["gear_motor.inertia"]
    kd, b = rig["gear_motor.displacement"], rig["gear_motor.viscous_friction"]
    v, beta, c = rig["hose.volume"], rig["hose.bulk_modulus"], rig["gear_motor.leakage_coefficient"]
    trace = -(b / j + beta * c / v)
    det = (b / j) * (beta * c / v) + kd * kd * beta / (v * j)
    root = complex(trace * trace / 4 - det) ** 0.5
    return trace / 2 + root, trace / 2 - root


def relative(a, b):
    return abs(a - b) / abs(b)

