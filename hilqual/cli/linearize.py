"""``hilqual linearize ID``: modes, motor-hose modes, margins and bandwidth of an experiment.

The experiment is built as ``hilqual run`` builds it (the catalogue, ``--rig``, ``--set``
split into rig and experiment overrides by :func:`hilqual.rig.params.split_overrides`; the
rig must be a twin rig file: the analysis differentiates its compiled step), simulated to ``--at`` (default just before its
first event) and linearised over a window of ``--samples`` instants in the ``--window``
before it (:mod:`hilqual.analysis.ensemble`).  ``--json`` prints the document of
:func:`hilqual.analysis.summary.analysis_document`; ``--sensitivity`` adds the ranked
sensitivities of the motor-hose modes (one run per parameter and direction: about a minute).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from hilqual.paths import DEFAULT_CATALOGUE

__all__ = ["add_arguments", "run"]

#: hilqual.analysis.ensemble's WINDOW_S and SAMPLES (not imported: --help stays light; a test
#: checks they agree)
WINDOW_S, SAMPLES = 0.1, 8


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("id", metavar="ID", help="experiment id (hilqual list)")
    parser.add_argument("--at", help="operating time, e.g. '3.4 s' (default: just before the first event)")
    parser.add_argument("--window", default=f"{WINDOW_S} s",
                        help=f"window of instants before --at (default {WINDOW_S} s; 0: one instant)")
    parser.add_argument("--samples", type=int, default=SAMPLES, help=f"instants in the window (default {SAMPLES})")
    parser.add_argument("--rig", help="another rig file (path or name in reference_data/rigs)")
    parser.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                        help="override a rig or experiment value (as hilqual run)")
    parser.add_argument("--seed", type=int, default=0, help="added to the experiment's seed (default 0)")
    parser.add_argument("--catalogue", type=Path, default=DEFAULT_CATALOGUE,
                        help="catalogue folder (default: the bundled experiments/)")
    parser.add_argument("--json", action="store_true", help="print the analysis as JSON")
    parser.add_argument("--sensitivity", action="store_true",
                        help="add d(zeta)/d(ln p) and d(f)/d(ln p) of the motor-hose modes, ranked")


def _time(text: str | None, key: str) -> float | None:
    from hilqual.units import parse_quantity

    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        return parse_quantity(text, "s", key=key)


def _experiment_and_rig(args):
    from hilqual.catalogue.loader import load_catalogue, load_experiment
    from hilqual.errors import InputError
    from hilqual.rig import load_rig
    from hilqual.rig.params import split_overrides
    from hilqual.suite.session import parse_set_pairs

    catalogue = load_catalogue(args.catalogue)
    if args.id not in catalogue.ids():
        raise InputError(f"unknown experiment id {args.id!r}; known: {', '.join(catalogue.ids())}",
                         file=str(catalogue.directory), key="ID")
    base = catalogue.get(args.id)
    rig_path = args.rig or str(base.rig_path)
    rig_overrides, experiment_overrides = split_overrides(parse_set_pairs(args.sets))
    rig = load_rig(rig_path, rig_overrides or None)
    experiment = load_experiment(base.source, overrides=experiment_overrides) if experiment_overrides else base
    return experiment, rig


def run(args) -> int:
    from hilqual.analysis.summary import analysis_document, default_time
    from hilqual.catalogue.scenario import build_scenario
    from hilqual.errors import InputError
    from hilqual.limits import MAX_LINEAR_SAMPLES, check_count, check_seed
    from hilqual.rig import calibrated_tables

    at, window = _time(args.at, "--at"), _time(args.window, "--window")
    if window is None or not window >= 0 or not math.isfinite(window):
        raise InputError(f"must be a non-negative time, got {args.window!r}", key="--window")
    check_count(args.samples, "--samples", high=MAX_LINEAR_SAMPLES, what="instants")
    check_seed(args.seed, "--seed")
    experiment, rig = _experiment_and_rig(args)
    at = default_time(experiment) if at is None else at
    if at - window < 0 or at > experiment.duration:
        raise InputError(f"the window {at - window:g} … {at:g} s is not inside the run "
                         f"(0 … {experiment.duration:g} s)", key="--at")
    document = analysis_document(experiment, rig, build_scenario(experiment, rig), at=at,
                                 tables=calibrated_tables(rig), seed=int(experiment.seed) + args.seed,
                                 window_s=window, samples=args.samples, sensitivity=args.sensitivity)
    print(json.dumps(document, indent=1) if args.json else format_text(document))
    return 0


def _num(value, fmt: str = ".3g") -> str:
    return "—" if value is None else format(value, fmt)


def format_text(document: dict) -> str:
    """The analysis as a few readable tables."""
    lines = [f"{document['experiment']} at {document['at_s']:.3f} s (window {document['window_s']:g} s, "
             f"{document['samples']} instants; model step {document['period_s'] * 1e3:g} ms)"]
    op = document["operating_point"]
    stuck = [p for p, s in op["stuck"].items() if s]
    lines.append("  stuck shafts: " + (", ".join(stuck) if stuck else "none"))
    lines.append("motor-hose modes (window median, range; absent = stuck or no mode):")
    for port, s in document["motor_hose"].items():
        lines.append(f"  {port}: {_num(s['median_frequency_hz'], '.2f')} Hz, zeta {_num(s['median_damping_ratio'])}"
                     f"  (f {_num(s['frequency_range_hz'][0], '.2f')}…{_num(s['frequency_range_hz'][1], '.2f')} Hz,"
                     f" zeta {_num(s['damping_range'][0])}…{_num(s['damping_range'][1])}, absent {s['absent_share']:.0%})")
    lines.append("modes at the operating time (|z| >= 1e-6; slowest first):")
    lines.append(f"  {'f [Hz]':>8} {'zeta':>7} {'|z|':>7}  dominant states")
    for m in document["modes"]:
        mark = f" [motor-hose {m['motor_hose']}]" if "motor_hose" in m else ""
        states = ", ".join(f"{n} {p:.2f}" for n, p in zip(m["states"], m["participation"]))
        lines.append(f"  {m['frequency_hz']:8.2f} {_num(m['damping_ratio'], '7.3f')} {math.hypot(*m['z']):7.4f}  {states}{mark}")
    lines.append(f"  (+ {document['deadbeat_modes']} deadbeat modes: the amplifier's delay lines)")
    lines.append("margins (loop broken at its command; window medians):")
    for name, m in document["margins"].items():
        low, high = m["stable_gain_db"]
        lines.append(f"  {name:>11}: gain {_num(m['gain_margin_db'], '.1f')} dB at {_num(m['phase_crossover_hz'], '.1f')} Hz,"
                     f" phase {_num(m['phase_margin_deg'], '.0f')} deg at {_num(m['crossover_hz'], '.2f')} Hz,"
                     f" delay {_num(None if m['delay_margin_s'] is None else m['delay_margin_s'] * 1e3, '.1f')} ms;"
                     f" stable for loop gain {_num(low, '+.1f')} … {_num(high, '+.1f')} dB"
                     + (f"; open loop grows in {', '.join(m['unstable_open_loop'])}" if m["unstable_open_loop"] else ""))
    if "bandwidth_90deg_hz" in document:
        lines.append(f"-90 deg bandwidth of the linear model: {_num(document['bandwidth_90deg_hz'], '.2f')} Hz")
    if "sensitivities" in document:
        lines.append("sensitivities of the motor-hose damping (d zeta / d ln p, d f / d ln p [Hz]):")
        for s in document["sensitivities"][:25]:
            lines.append(f"  {s['port']} {s['parameter']:45} {_num(s['d_damping_d_log'], '+.4f')} "
                         f"{_num(s['d_frequency_hz_d_log'], '+.3f')}  (similarity {_num(s['similarity'], '.2f')})")
    return "\n".join(lines)
