"""Run catalogue experiments against an FMU in a fresh process and print the measured
metrics as JSON: ``python fmu_subprocess.py MODEL.fmu ID [ID ...]``.

The FMI 3.0 test FMU is built with pythonfmu3, whose runtime and pythonfmu's (FMI 2.0)
crash when both run FMUs in one process (seen with pythonfmu 0.7 / pythonfmu3 0.3.4: a
segfault in fmi3InstantiateCoSimulation after an FMI 2.0 instance, and the reverse); a
compiled FMU has no such runtime.  The FMI 3.0 checks therefore run here.
"""

import json
import sys
from pathlib import Path

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"


def main(argv: list[str]) -> None:
    from hilqual.adapters import FmuAdapter, rig_view
    from hilqual.catalogue.loader import load_experiment
    from hilqual.qualify.measure import measure
    from hilqual.catalogue.scenario import build_scenario

    adapter = FmuAdapter(argv[0])
    out = {"describe": adapter.describe(), "runs": {}}
    for experiment_id in argv[1:]:
        spec = load_experiment(EXPERIMENTS / f"{experiment_id}.toml")
        trace = adapter.run(experiment_id, build_scenario(spec, adapter.parameters), seed=0)
        out["runs"][experiment_id] = {
            "columns": list(trace.columns), "samples": len(trace),
            "metrics": {name: m.value for name, m in measure(spec, trace, rig_view(adapter)).items()}}
    print(json.dumps(out))


if __name__ == "__main__":
    main(sys.argv[1:])
