"""Sweeps at scale: Monte Carlo wall time, Dask scaling, memory of 1000 vs 100 samples.

Prints ``name: value`` lines:

- ``monte_carlo_1000_wall_s``: ``hilqual sweep experiments/sweeps/mc-c3-rig-uncertainty.toml
  --samples 1000 --jobs 2`` (C3: a 14 s experiment, six uncertain rig values), the whole
  command as a user waits for it — start-up, 1000 simulations and metrics, SQLite, summary,
  plots.  Goal on the 2-core machine: ≤ 60 s.
- ``engine_only_1000_s``: what the engine alone needs for the same simulated seconds on the
  same cores: 1000 x the wall time of one sample's two C3 runs through the twin's
  ``simulate`` -- the record and H1's quiet re-run (:func:`hilqual.rig.twin.quiet_rig`, the
  nominal tables), each with the scenario made ready, the sensor noise, the compiled steps
  and the trace; median of 5 after a warm-up, in this process, its malloc set as the sweep
  sets its workers' (:func:`hilqual.sweep.memory.keep_freed_memory`) -- / 2 workers; each
  engine figure is the mean of one measured just before the sweep and one just after it
  (both printed: a shared machine's speed drifts while a sweep runs).
  ``monte_carlo_1000_vs_engine_ratio`` is the sweep's wall time over it (goal: <= 1.5): what a
  sweep adds -- start-up, the metrics and health of every sample, SQLite, summary, plots.
  ``engine_only_1000_2_processes_s`` is the same engine work timed on both cores at once (two
  forked processes of 40 samples each, first start to last end, scaled to 1000 samples): the
  one-process figure halved assumes the two cores run the engine each as fast as one alone
  does; ``monte_carlo_1000_vs_engine_2_processes_ratio`` is the sweep's wall time over it.
  ``monte_carlo_1000_cpu_s`` is the CPU time of the sweep process and its workers and
  ``engine_only_1000_cpu_s`` 1000 x the CPU time of one sample's two runs; their ratio
  (``monte_carlo_1000_vs_engine_cpu_ratio``) moves less with the other work of a shared
  machine than the wall times do.
- ``sample_engine_cpu_ms`` and ``sample_in_process_cpu_ms``: one sample's CPU time in this
  process, its two runs through ``simulate`` and the whole sample (the same runs, then its
  metrics, H1 and criteria), medians over ``--split-samples`` samples timed alternately;
  ``sample_in_process_vs_engine_cpu_ratio`` is what the Monte Carlo's ratio would be with no
  start-up, no pool and no end stage: the part of it that is the samples' own work.
- ``dask_scaling_2_vs_1``: samples per second with a 2-worker ``LocalCluster`` over a
  1-worker one (same sweep, after a warm-up sweep on each cluster, cluster start-up
  excluded).  ≤ 2 by construction; near 2 when the two cores are free.
- ``peak_memory_ratio_1000_vs_100``: peak RSS of a 1000-sample sweep over that of a
  100-sample one, each in its own subprocess; the peak of a run = the sweep process's own
  peak + its largest pool worker's (``resource.getrusage`` SELF and CHILDREN
  ``ru_maxrss``).  Must be ≤ 1.5: samples stream to SQLite, nothing grows with their number.

``--samples N`` scales the Monte Carlo and memory runs down for a quick look (the names then
say so).  The calibrated tables and the compiled code come from the disk cache (a warm-up
sweep fills it first).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SPEC = ROOT / "experiments" / "sweeps" / "mc-c3-rig-uncertainty.toml"
#: samples each of the two engine-only processes runs at once
ENGINE_PER_PROCESS = 40

#: runs one sweep through the command line as the console script does (``console``: main,
#: then the quick exit) and prints its peak RSS [kB] as JSON
_CHILD = """
import json, resource, sys
from hilqual.cli import console
code = console()
own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
workers = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
print("RSS " + json.dumps({"code": code, "self_kb": own, "worker_kb": workers}))
"""


def _sweep(out: Path, samples: int, jobs: int = 2, plots: bool = True) -> tuple[float, dict]:
    argv = ["sweep", str(SPEC), "--samples", str(samples), "--jobs", str(jobs), "--out", str(out)]
    if not plots:
        argv.append("--no-plots")
    start, before = time.perf_counter(), os.times()
    result = subprocess.run([sys.executable, "-c", _CHILD, *argv], capture_output=True,
                            text=True, cwd=ROOT)
    wall, after = time.perf_counter() - start, os.times()
    lines = [line for line in result.stdout.splitlines() if line.startswith("RSS ")]
    if result.returncode != 0 or not lines:
        raise SystemExit(f"sweep failed ({result.returncode}): {result.stderr[-2000:]}")
    rss = json.loads(lines[-1][4:])
    if rss["code"] != 0:
        raise SystemExit(f"sweep exited {rss['code']}: {result.stderr[-2000:]}")
    rss["cpu_s"] = (after.children_user - before.children_user
                    + after.children_system - before.children_system)
    return wall, rss


def _dask_throughput(workers: int, samples: int, tmp: Path) -> float:
    from distributed import LocalCluster

    from hilqual.sweep import load_sweep_spec, run_sweep

    spec = load_sweep_spec(SPEC, samples=samples)
    with LocalCluster(n_workers=workers, processes=True, threads_per_worker=1,
                      dashboard_address=None) as cluster:
        warm = load_sweep_spec(SPEC, samples=8 * workers, seed=1)  # every worker warm
        run_sweep(warm, tmp / f"warm{workers}", scheduler=cluster.scheduler_address, plots=False)
        start = time.perf_counter()
        run = run_sweep(spec, tmp / f"dask{workers}", scheduler=cluster.scheduler_address,
                        plots=False)
        wall = time.perf_counter() - start
    assert run.computed == samples
    return samples / wall


def _engine_pair():
    """A function running one sample's two C3 runs through the twin's simulate -- the record
    and its quiet re-run -- at a noise seed (everything else made ready here)."""
    from hilqual.catalogue.loader import load_experiment
    from hilqual.catalogue.scenario import build_scenario
    from hilqual.rig import calibrated_tables, load_rig, simulate
    from hilqual.rig.twin import quiet_rig
    from hilqual.sweep.memory import keep_freed_memory
    from hilqual.sweep.runner import resolve_experiment

    keep_freed_memory()  # as in the sweep's workers: the engine's time under the same malloc
    experiment = load_experiment(resolve_experiment("C3-pressure-to-flow-30000lb", None))
    rig = load_rig(experiment.rig_path)
    quiet = quiet_rig(rig)
    tables = calibrated_tables(rig)
    scenario, quiet_scenario = build_scenario(experiment, rig), build_scenario(experiment, quiet)

    def sample(seed: int) -> None:
        simulate(rig, scenario, seed=seed, tables=tables)
        simulate(quiet, quiet_scenario, seed=seed, tables=tables)

    return sample


def _engine_sample_s(sample) -> tuple[float, float]:
    """(wall, CPU) [s] of one ``sample`` (medians of 5, after a warm-up)."""
    import statistics

    sample(0)
    walls, cpus = [], []
    for seed in range(1, 6):
        start, cpu = time.perf_counter(), time.process_time()
        sample(seed)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus)


def _engine_concurrent_s(sample, per_process: int, processes: int = 2) -> float:
    """Wall time [s] of ``processes`` forked processes running ``per_process`` samples each
    at once (after a warm-up sample each): from the first one's start to the last one's end."""
    import multiprocessing

    context = multiprocessing.get_context("fork")
    barrier, queue = context.Barrier(processes), context.Queue()

    def run(offset: int) -> None:
        sample(offset)
        barrier.wait()
        start = time.perf_counter()  # CLOCK_MONOTONIC: comparable between processes
        for seed in range(offset + 1, offset + 1 + per_process):
            sample(seed)
        queue.put((start, time.perf_counter()))

    children = [context.Process(target=run, args=(k * (per_process + 1),))
                for k in range(processes)]
    for child in children:
        child.start()
    spans = [queue.get() for _ in children]
    for child in children:
        child.join()
    return max(end for _, end in spans) - min(start for start, _ in spans)


def _sample_split(pair, samples: int) -> tuple[float, float]:
    """(engine, whole sample) CPU time [s] of one sample in this process, the medians over
    ``samples`` Monte Carlo samples, each timed as the twin's two runs (``pair``, at its noise
    seed) and then as a whole :func:`~hilqual.sweep.task.run_sample` -- the same two runs,
    then the metrics, H1 and the criteria -- one after the other: what a sample costs with no
    start-up, no pool and no end stage around it."""
    import statistics

    from hilqual._units_pint import unremembered
    from hilqual.sweep import load_sweep_spec
    from hilqual.sweep.runner import prepare_sweep
    from hilqual.sweep.sampling import draw_sample
    from hilqual.sweep.task import run_sample

    spec = load_sweep_spec(SPEC, samples=samples + 5)
    prepared = prepare_sweep(spec)
    drawn = [draw_sample(spec, i, prepared.base_seed) for i in range(samples + 5)]
    engine, whole = [], []
    with unremembered():   # as the sweep asks its samples' values
        for sample in drawn[:5]:  # warm-up
            pair(sample.noise_seed)
            run_sample(prepared.context, sample)
        for sample in drawn[5:]:
            cpu = time.process_time()
            pair(sample.noise_seed)
            engine.append(time.process_time() - cpu)
            cpu = time.process_time()
            run_sample(prepared.context, sample)
            whole.append(time.process_time() - cpu)
    return statistics.median(engine), statistics.median(whole)


def _engine_times(pair, samples: int) -> tuple[float, float, float]:
    """The engine's time for ``samples`` samples: (one process's wall time halved, two
    processes' wall time, one sample's CPU time) [s]."""
    sample_wall, sample_cpu = _engine_sample_s(pair)
    both = samples / (2 * ENGINE_PER_PROCESS) * _engine_concurrent_s(pair, ENGINE_PER_PROCESS)
    return samples * sample_wall / 2, both, sample_cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=1000, help="Monte Carlo size (1000)")
    parser.add_argument("--dask-samples", type=int, default=200,
                        help="samples per Dask throughput run (200)")
    parser.add_argument("--split-samples", type=int, default=100,
                        help="samples timed in process, engine and whole sample (100)")
    parser.add_argument("--no-dask", action="store_true", help="skip the Dask throughput runs")
    args = parser.parse_args()
    large, small = args.samples, max(1, args.samples // 10)
    # the machine is shared: the load average says how much of the 2 cores the figures had
    print(f"load_average_1min_at_start: {os.getloadavg()[0]:.2f}")
    if args.no_dask:
        args.dask_samples = 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _sweep(tmp / "warm", 4, plots=False)  # fills the calibration and numba caches
        _, rss_small = _sweep(tmp / "small", small)
        pair = _engine_pair()
        # the engine's time is measured just before and just after the sweep, and their mean
        # taken: the speed of a shared machine drifts while a sweep runs
        before = _engine_times(pair, large)
        wall, rss_large = _sweep(tmp / "large", large)
        after = _engine_times(pair, large)
        print(f"monte_carlo_{large}_wall_s: {wall:.2f}")
        engine, both, sample_cpu = (0.5 * (b + a) for b, a in zip(before, after))
        print(f"engine_only_{large}_s: {engine:.2f} (before {before[0]:.2f}, after "
              f"{after[0]:.2f})")
        print(f"monte_carlo_{large}_vs_engine_ratio: {wall / engine:.2f}")
        print(f"engine_only_{large}_2_processes_s: {both:.2f} (before {before[1]:.2f}, after "
              f"{after[1]:.2f})")
        print(f"monte_carlo_{large}_vs_engine_2_processes_ratio: {wall / both:.2f}")
        print(f"monte_carlo_{large}_cpu_s: {rss_large['cpu_s']:.2f}")
        print(f"engine_only_{large}_cpu_s: {large * sample_cpu:.2f}")
        print(f"monte_carlo_{large}_vs_engine_cpu_ratio: "
              f"{rss_large['cpu_s'] / (large * sample_cpu):.2f}")
        engine_ms, whole_ms = (1e3 * x for x in _sample_split(pair, args.split_samples))
        print(f"sample_engine_cpu_ms: {engine_ms:.2f}")
        print(f"sample_in_process_cpu_ms: {whole_ms:.2f}")
        print(f"sample_in_process_vs_engine_cpu_ratio: {whole_ms / engine_ms:.3f}")
        peak_small = rss_small["self_kb"] + rss_small["worker_kb"]
        peak_large = rss_large["self_kb"] + rss_large["worker_kb"]
        print(f"peak_rss_{small}_mb: {peak_small / 1024:.1f}")
        print(f"peak_rss_{large}_mb: {peak_large / 1024:.1f}")
        print(f"peak_memory_ratio_{large}_vs_{small}: {peak_large / peak_small:.3f}")
        if args.dask_samples:
            one = _dask_throughput(1, args.dask_samples, tmp)
            two = _dask_throughput(2, args.dask_samples, tmp)
            print(f"dask_throughput_1_worker_per_s: {one:.2f}")
            print(f"dask_throughput_2_workers_per_s: {two:.2f}")
            print(f"dask_scaling_2_vs_1: {two / one:.3f}")
    print(f"load_average_1min_at_end: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
