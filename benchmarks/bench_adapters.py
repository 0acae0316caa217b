"""Speed of the rig adapters: an FMU co-simulated at 1 ms, recorded runs read.

Prints ``name: value`` lines::

    python benchmarks/bench_adapters.py

``fmu_step_us``: harness cost per 1 ms step of the FMI 2.0 known-answer FMU of
tests/adapters/fmu_models.py (read outputs, set inputs, doStep), S1's 15 s chirp;
its model is Python inside (pythonfmu), so most of it is the model, not the harness.
``fmu_environment_step_us``: the same with the backhoe boom stepped on the harness side.
``fmu_real_time_factor``: simulated / wall time of the S1 run.
``recorded_read_ms``: RecordedAdapter.run on a 15 s, 4-column CSV recording.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "adapters"))

from fmu_models import build_fmu  # noqa: E402

from hilqual.adapters import FmuAdapter, RecordedAdapter, export_stimuli  # noqa: E402
from hilqual.catalogue.loader import load_experiment  # noqa: E402
from hilqual.environments.dispatch import make_environment_on_rig  # noqa: E402
from hilqual.rig import PortSetup, Scenario  # noqa: E402
from hilqual.catalogue.scenario import build_scenario  # noqa: E402

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


def _best(run, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        adapter = FmuAdapter(build_fmu(folder / "fmu", version="2.0", class_name="BenchRig"))
        spec = load_experiment(EXPERIMENTS / "S1-speed-chirp.toml")
        scenario = build_scenario(spec, adapter.parameters)
        adapter.run("warm-up", Scenario(0.01, port_a=PortSetup("speed", 1.0)), 0)
        seconds = _best(lambda: adapter.run("S1", scenario, 0))
        steps = round(scenario.duration_s / 1e-3)
        print(f"fmu_step_us: {1e6 * seconds / steps:.1f}")
        print(f"fmu_real_time_factor: {scenario.duration_s / seconds:.1f}")
        env = make_environment_on_rig("backhoe_boom", None, adapter.parameters)
        boom = Scenario(5.0, port_a=PortSetup("environment"), port_b=PortSetup("environment"),
                        environment=env)
        adapter.run("warm-up", Scenario(0.01, port_a=PortSetup("environment"),
                                        port_b=PortSetup("environment"), environment=env), 0)
        print(f"fmu_environment_step_us: {1e6 * _best(lambda: adapter.run('boom', boom, 0)) / 5000:.1f}")
        export_stimuli(folder / "traces", catalogue_dir=EXPERIMENTS, pattern="S1*")
        trace = adapter.run("S1", scenario, 0)
        trace[["time_s", "ref_speed_a_rad_s", "speed_meas_a_rad_s", "torque_cmd_a_nm"]].to_csv(
            folder / "traces" / "S1-speed-chirp.csv", index=False)
        recorded = RecordedAdapter(folder / "traces")
        print(f"recorded_read_ms: {1e3 * _best(lambda: recorded.run('S1-speed-chirp', scenario, 0)):.1f}")


if __name__ == "__main__":
    main()
