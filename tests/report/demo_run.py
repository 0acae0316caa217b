"""A SYNTHETIC run folder in the layout of results.json schema 2, for the report's tests and
benchmark (it plays the runner: the report must render what a run wrote, nothing more).

Nothing here simulates the rig: the traces are analytic signals (first-order step responses,
a second-order system driven by a chirp, decaying oscillations) with seeded noise, and the
metrics, verdicts, health checks and gate are written as the runner writes them
(/work/notes/results_schema.md).  The frequency response of the chirp is estimated with
:func:`hilqual.metrics.frequency_response` and written as the runner's ``.frf.json`` file;
the real-backhoe features and reference comparisons are the records of
:mod:`hilqual.qualify.features` and :mod:`hilqual.qualify.comparison`.  The run is marked
synthetic in its ``run_id`` and in every title.

``write_demo_run(dir)`` gives a failing gate (Q2 fails, B3 is unstable, one regression), with
health problems, three seeds, every provenance, an ``expected_unfit`` experiment (C1, xfail)
and a frequency-response file; ``hostile=True`` puts HTML and script into every user text;
``minimal=True`` leaves out the optional keys (the report shows "—" / "not recorded");
``scale="full"`` repeats the experiments with traces of the catalogue's lengths (benchmark).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.signal

from hilqual import citations
from hilqual.metrics import frequency_response
from hilqual.qualify.comparison import reference_comparisons
from hilqual.qualify.features import evaluate_features
from hilqual.units import psi_to_pa

__all__ = ["write_demo_run", "HOSTILE", "SEEDS"]

RATE_HZ = 1000.0
SEEDS = [0, 1, 2]
PSI_PA = psi_to_pa(1.0)
#: text that must show as text in the HTML report
HOSTILE = '<script>alert("x")</script><img src=x onerror=alert(2)> & "quotes" $5 {{ 7*7 }}'


# ------------------------------------------------------------------------------ traces
def _base_frame(duration_s: float) -> pd.DataFrame:
    t = np.arange(0.0, duration_s, 1.0 / RATE_HZ)
    nan = np.full(t.size, np.nan)
    return pd.DataFrame({
        "time_s": t, "pressure_a_pa": np.zeros(t.size), "pressure_b_pa": np.zeros(t.size),
        "ref_pressure_a_pa": nan, "ref_pressure_b_pa": nan.copy(),
        "ref_speed_a_rad_s": nan.copy(), "ref_speed_b_rad_s": nan.copy(),
        "speed_meas_a_rad_s": np.zeros(t.size), "speed_meas_b_rad_s": np.zeros(t.size),
        "torque_cmd_a_nm": np.zeros(t.size), "torque_cmd_b_nm": np.zeros(t.size),
        "valve_cmd_v": np.full(t.size, 6.0), "oil_temp_c": np.full(t.size, 30.0)})


def _first_order(t, ref, tau_s, rng, noise):
    pole = np.exp(-1e-3 / tau_s)
    y = scipy.signal.lfilter([1 - pole], [1, -pole], ref - ref[0])
    return y + ref[0] + rng.normal(0, noise, t.size)


def _step_trace(duration_s, rng) -> pd.DataFrame:
    f = _base_frame(duration_s)
    t = f["time_s"].to_numpy()
    levels = np.where(((t // 1.0) % 2) == 1, 500.0, 300.0) * PSI_PA
    f["ref_pressure_b_pa"] = levels
    f["pressure_b_pa"] = _first_order(t, levels, 0.06, rng, 8 * PSI_PA)
    f["torque_cmd_b_nm"] = np.gradient(f["pressure_b_pa"]) * 2e-4 + 3.0
    f["speed_meas_a_rad_s"] = 30.0 + rng.normal(0, 0.3, t.size)
    f["valve_cmd_v"] = np.where(t < 0.5, 6.0, 5.2)
    return f


def _chirp_trace(duration_s, rng) -> pd.DataFrame:
    f = _base_frame(duration_s)
    t = f["time_s"].to_numpy()
    on = (t >= 1.0) & (t < duration_s - 1.0)
    ref = 31.4 + np.where(on, 9.4 * scipy.signal.chirp(t - 1.0, 0.5, duration_s - 2.0, 30.0,
                                                       phi=-90), 0.0)
    wn, zeta, delay = 2 * np.pi * 14.0, 0.5, 0.009
    b, a = scipy.signal.bilinear([wn**2], [1, 2 * zeta * wn, wn**2], fs=RATE_HZ)
    y = scipy.signal.lfilter(b, a, ref - 31.4)
    y = np.concatenate([np.zeros(int(delay * RATE_HZ)), y])[: t.size] + 31.4
    f["ref_speed_a_rad_s"] = ref
    f["speed_meas_a_rad_s"] = y + rng.normal(0, 0.2, t.size)
    f["torque_cmd_a_nm"] = np.gradient(y, t) * 0.012 + 2.0
    f["ref_pressure_b_pa"] = 100 * PSI_PA
    f["pressure_b_pa"] = 100 * PSI_PA + rng.normal(0, 6 * PSI_PA, t.size)
    return f


def _backhoe_trace(duration_s, rng) -> pd.DataFrame:
    """Raise then lower, and a limit cycle after 12 s (the health problem of this run)."""
    f = _base_frame(duration_s)
    t = f["time_s"].to_numpy()
    raising, lowering = (t >= 2.0) & (t < 6.0), (t >= 8.0) & (t < 12.0)
    f["valve_cmd_v"] = np.where(raising, 4.8, np.where(lowering, 7.2, 6.0))
    rod = np.where(raising, 690 - 22 * (t - 2), np.where(lowering, 590 + 16 * (t - 8), 600.0))
    cap = np.where(raising, 360.0, np.where(lowering, 15.0, 55.0))
    k = np.ones(200) / 200
    rod = np.convolve(np.pad(rod, 100, mode="edge"), k, "same")[100:-100]
    cap = np.convolve(np.pad(cap, 100, mode="edge"), k, "same")[100:-100]
    rod, cap = np.roll(rod, 120), np.roll(cap, 120)  # 0.12 s behind the synthetic reference
    cycle = np.where(t >= 12.0, 250 * np.sin(2 * np.pi * 4.0 * (t - 12.0)), 0.0)
    f["pressure_a_pa"] = (rod + cycle + rng.normal(0, 6, t.size)) * PSI_PA
    f["pressure_b_pa"] = (cap - 0.7 * cycle + rng.normal(0, 6, t.size)) * PSI_PA
    speed = np.where(raising, -40.0, np.where(lowering, 30.0, 0.0))
    f["ref_speed_a_rad_s"] = speed
    f["speed_meas_a_rad_s"] = _first_order(t, speed, 0.02, rng, 0.3)
    f["ref_speed_b_rad_s"] = -1.37 * speed
    f["speed_meas_b_rad_s"] = _first_order(t, -1.37 * speed, 0.02, rng, 0.3)
    f["torque_cmd_a_nm"] = np.clip(cycle * 0.05, -9.0, 9.0) + 1.0
    return f


def _stop_trace(duration_s, inertia, rng) -> tuple[pd.DataFrame, float]:
    f = _base_frame(duration_s)
    t = f["time_s"].to_numpy()
    freq = 4.7 * np.sqrt(250.0 / inertia)
    after = t >= 2.0
    osc = np.where(after, 250 * np.exp(-1.2 * (t - 2.0)) * np.sin(2 * np.pi * freq * (t - 2.0)),
                   0.0)
    f["valve_cmd_v"] = np.where(after, 6.0, 4.8)
    f["pressure_b_pa"] = (np.where(after, 300.0, 380.0) + osc + rng.normal(0, 5, t.size)) * PSI_PA
    f["pressure_a_pa"] = (np.where(after, 640.0, 600.0) - 0.7 * osc
                          + rng.normal(0, 5, t.size)) * PSI_PA
    speed = np.where(after, 0.0, -40.0) + np.where(after, osc * 0.05, 0.0)
    f["ref_speed_b_rad_s"] = speed
    f["speed_meas_b_rad_s"] = _first_order(t, speed, 0.015, rng, 0.3)
    return f, float(freq)


# ------------------------------------------------------------------------------ records
def _margin(expected: dict, measured: float) -> float:
    if "between" in expected:
        lo, hi = expected["between"]
        return min(measured - lo, hi - measured) / ((hi - lo) / 2)
    if "at_least" in expected:
        return (measured - expected["at_least"]) / (abs(expected["at_least"]) or 1.0)
    return (expected["at_most"] - measured) / (abs(expected["at_most"]) or 1.0)


def _inside(expected: dict, measured: float) -> bool:
    return _margin(expected, measured) >= 0


def _criterion(figure, metric, kind, expected, measured, *, provenance="predicted",
               fitted_by=(), spread=0.0, required=None, outcome=None, tag=""):
    """A criterion at three seeds (measured * (1 + spread * k) at seed k)."""
    seeds = []
    for k, seed in enumerate(SEEDS):
        value = measured * (1 + spread * k)
        ok = _inside(expected, value)
        seeds.append({"seed": seed, "measured": value, "verdict": "pass" if ok else "fail",
                      "reason": f"{value:.4g} {'within' if ok else 'outside'} the band",
                      "margin": _margin(expected, value)})
    passed = sum(s["verdict"] == "pass" for s in seeds)
    verdict = "pass" if passed == len(seeds) else "fail"
    required = kind == "requirement" if required is None else required
    outcome = outcome or verdict
    return {"figure": figure, "metric": metric, "kind": kind, "provenance": provenance,
            "fitted_by": list(fitted_by), "required": required,
            "counted": required and outcome in ("fail", "error", "xpass"), "outcome": outcome,
            "expected": expected, "measured": measured, "verdict": verdict,
            "reason": seeds[0]["reason"] + tag, "margin": seeds[0]["margin"], "seeds": seeds,
            "passed_seeds": f"{passed}/{len(seeds)}"}


def _metric(value, unit, kind="mean", options=None, window=None, spread=0.01, **extra):
    per_seed = ([value * (1 + spread * k) for k in range(len(SEEDS))]
                if isinstance(value, float) else [value] * len(SEEDS))
    return {"value": value, "unit": unit, "kind": kind, "window": window,
            "options": options or {}, "per_seed": per_seed, **extra}


def _health(problems=(), outcome=None, reason="every check holds", tag=""):
    verdict = "fail" if problems else "pass"
    return {"verdict": verdict, "outcome": outcome or verdict, "reason": reason + tag,
            "problems": list(problems),
            "seeds": [{"seed": s, "point": 0, "verdict": verdict} for s in SEEDS]}


def _experiment(exp_id, title, figures, metrics, criteria, trace, *, wall_s=0.5, health=None,
                error=None, **extra):
    status = ("error" if error or any(c["verdict"] == "error" for c in criteria) else
              "fail" if any(c["verdict"] == "fail" for c in criteria) else "pass")
    return {"id": exp_id, "title": title, "figures": figures, "status": status, "error": error,
            "wall_s": wall_s, "expected_unfit": extra.pop("expected_unfit", None),
            "health": health or _health(), "metrics": metrics, "criteria": criteria,
            "trace": trace, "frequency_responses": extra.pop("frequency_responses", []),
            **extra}


def _write_frf(run_dir: Path, exp_id: str, frame: pd.DataFrame) -> dict:
    """The frequency response the runner would write for the chirp (Welch H1)."""
    t = frame["time_s"].to_numpy()
    sel = (t >= 1.0) & (t < t[-1] - 1.0)
    fr = frequency_response(t[sel], frame["ref_speed_a_rad_s"].to_numpy()[sel],
                            frame["speed_meas_a_rad_s"].to_numpy()[sel])
    keep = fr.frequency_hz <= 60.0
    response = fr.response[keep]
    phase = np.degrees(np.unwrap(np.angle(response)))
    rel = f"traces/{exp_id}.frf.json"
    document = {"frequency_hz": fr.frequency_hz[keep].tolist(),
                "magnitude_db": (20 * np.log10(np.abs(response))).tolist(),
                "phase_deg": phase.tolist(), "coherence": fr.coherence[keep].tolist(),
                "coherent": fr.valid[keep].tolist(), "bandwidth_90deg_hz": 11.6,
                "bandwidth_3db_hz": 17.0}
    (run_dir / rel).write_text(json.dumps(document), encoding="utf-8")
    return {"metric": "bandwidth_90deg_hz", "input": "ref_speed_a_rad_s",
            "output": "speed_meas_a_rad_s", "file": rel}


# ------------------------------------------------------------------------------ experiments
def _steps(run_dir, save, rng, sfx, tag, long):
    rel = save(f"P3-pressure-steps{sfx}", _step_trace(12.0 if long else 6.0, rng))
    step = {"t_step": "1 s", "band": 0.05, "smooth": "25 ms"}
    metrics = {"settling_time_up_s": _metric(0.29, "s", "step", step, output="pressure_b_pa"),
               "settling_time_down_s": _metric(0.21, "s", "step", {**step, "t_step": "2 s"},
                                               output="pressure_b_pa"),
               "stair_error_worst_pct": _metric(1.9, "%", "steady_state")}
    crits = [_criterion("P3", "settling_time_up_s", "fidelity", {"between": [0.25, 0.35]},
                        0.29, tag=tag),
             _criterion("P3", "settling_time_down_s", "fidelity", {"between": [0.08, 0.18]},
                        0.21, provenance="fitted", fitted_by=["pressure_controller.kd"]),
             _criterion("Q1", "stair_error_worst_pct", "requirement", {"at_most": 5.0}, 1.9)]
    return _experiment(f"P3-pressure-steps{sfx}", f"SYNTHETIC pressure steps 300/500 psi{tag}",
                       ["P3", "Q1"], metrics, crits, rel,
                       notes=f"synthetic first-order response{tag}")


def _chirp(run_dir, save, rng, sfx, tag):
    frame = _chirp_trace(12.0, rng)
    rel = save(f"S1-speed-chirp{sfx}", frame)
    metrics = {"bandwidth_90deg_hz": _metric(11.6, "Hz", "chirp"),
               "bandwidth_3db_hz": _metric(17.0, "Hz", "chirp")}
    crits = [_criterion("S1", "bandwidth_90deg_hz", "fidelity",
                        {"approx": 11.0, "between": [8.25, 13.75], "tolerance": 0.25}, 11.6,
                        provenance="fitted", fitted_by=["speed_controller.kp",
                                                        "speed_controller.ki"]),
             _criterion("K3", "bandwidth_90deg_hz", "requirement", {"at_least": 10.0}, 11.6)]
    return _experiment(f"S1-speed-chirp{sfx}", f"SYNTHETIC speed chirp 0.03 about 0.1 "
                       f"normalized{tag}", ["S1", "K3"], metrics, crits, rel,
                       frequency_responses=[_write_frf(run_dir, f"S1-speed-chirp{sfx}", frame)])


def _backhoe(save, rng, sfx, tag):
    rel = save(f"B3-backhoe-raise-lower{sfx}", _backhoe_trace(16.0, rng))
    problem = {"check": "oscillation", "signal": "pressure_a_pa",
               "reason": f"limit cycle after the last command change: the envelope of the last "
                         f"1 s is 100 % of the 1 s before{tag}", "t_start_s": 12.0,
               "t_end_s": 16.0, "seed": 0, "point": 0}
    crit = _criterion("B3", "mean_pressure_cap_lowering_psi", "fidelity", {"at_most": 100.0},
                      15.2)
    crit.update(verdict="error", outcome="error", reason="error: unstable (12 … 16 s)")
    for s in crit["seeds"]:
        s.update(verdict="error", reason="error: unstable")
    crit["passed_seeds"] = "0/3"
    return _experiment(
        f"B3-backhoe-raise-lower{sfx}", "SYNTHETIC backhoe raise then lower", ["B3", "B1"],
        {"mean_pressure_cap_lowering_psi": _metric(15.2, "psi"),
         "peak_pressure_cap_psi": _metric(372.0, "psi", "peak")}, [crit], rel,
        health=_health([problem], reason="unstable: oscillation of pressure_a_pa", tag=tag))


def _cycles(sfx):
    return _experiment(
        f"B4-backhoe-cycles{sfx}", "SYNTHETIC raise/lower cycles", ["B4"],
        {"peak_pressure_psi": _metric(1180.0, "psi", "peak"),
         "peak_pressure_cap_psi": _metric(610.0, "psi", "peak")},
        [_criterion("B4", "peak_pressure_psi", "fidelity", {"at_most": 1500.0}, 1180.0),
         _criterion("B4", "peak_pressure_cap_psi", "fidelity", {"at_most": 500.0}, 610.0,
                    spread=-0.1)], None)


def _tracking(sfx, tag):
    return _experiment(
        f"C3-infinite-cylinder{sfx}", "SYNTHETIC pressure-to-flow, 30,000 lb", ["C3", "Q2"],
        {"speed_nrmse_worst_pct": _metric(7.4, "%", "tracking")},
        [_criterion("Q2", "speed_nrmse_worst_pct", "requirement", {"at_most": 5.0}, 7.4,
                    tag=tag)], None)


def _stop(save, rng):
    freqs, traces = [], []
    inertias = (1000, 250, 200, 100)
    for n, inertia in enumerate(inertias):
        frame, freq = _stop_trace(5.0, inertia, rng)
        freqs.append(freq)
        traces.append(save(f"B6-boom-stop-inertia_p{n}", frame))
    crit = _criterion("B6", "frequency_hz", "fidelity",
                      {"approx": 4.7, "between": [4.0, 5.4], "tolerance": 0.15, "at": 250.0},
                      freqs[1])
    exp = _experiment(
        "B6-boom-stop-inertia", "SYNTHETIC stop after raising", ["B6"],
        {"frequency_hz": _metric(freqs, "Hz", "oscillation"),
         "damping_ratio": _metric([0.05, 0.045, 0.04, 0.035], "1", "oscillation")},
        [crit], traces[0], sweep={"environment.inertia": [f"{j} kg*m^2" for j in inertias]},
        traces=traces)
    return exp


def _facts():
    return _experiment(
        "R1-motor-facts", "SYNTHETIC rig facts", ["R1"],
        {"motor_nominal_torque_nm": _metric(19.5, "N*m", "rig_parameter", spread=0.0)},
        [_criterion("R1", "motor_nominal_torque_nm", "fidelity", {"between": [19.3, 19.7]},
                    19.5, provenance="configuration")], None, wall_s=0.01)


def _unfit(tag):
    quote = "the flow-to-pressure approach proved to be problematic (p. 66)"
    problem = {"check": "saturation", "signal": "torque_cmd_a_nm", "reason": "torque at its "
               "limit for 64 % of the record", "t_start_s": 0.5, "t_end_s": 3.0, "seed": 0,
               "point": 0}
    return _experiment("C1-flow-to-pressure", "SYNTHETIC flow-to-pressure", ["C1"], {}, [],
                       "traces/C1-flow-to-pressure.csv", expected_unfit=quote,
                       error=f"SimulationError: diverged at t = 1.2 s{tag}",
                       health=_health([problem], outcome="xfail",
                                      reason="saturated: torque at its limit", tag=tag))


# ------------------------------------------------------------------------------ the run
def _gate(exps, regressions, baseline) -> dict:
    required, counted = [], []
    for e in exps:
        for c in e["criteria"]:
            if c["required"]:
                row = {"experiment": e["id"], "figure": c["figure"], "metric": c["metric"],
                       "outcome": c["outcome"], "measured": c["measured"],
                       "expected": c["expected"], "reason": c["reason"]}
                required.append(row)
                if c["counted"]:
                    counted.append(row)
        h = e["health"]
        row = {"experiment": e["id"], "figure": "H1", "metric": "health",
               "outcome": h["outcome"], "measured": None, "expected": {}, "reason": h["reason"]}
        required.append(row)
        if h["outcome"] in ("fail", "error", "xpass"):
            counted.append(row)
    fail = bool(counted or regressions)
    return {"verdict": "fail" if fail else "pass", "exit_code": int(fail), "strict": False,
            "required": required, "counted": counted, "regressions": regressions,
            "baseline": baseline}


def _fidelity(exps) -> dict:
    out = {p: {"pass": 0, "fail": 0, "error": 0, "total": 0}
           for p in ("predicted", "fitted", "configuration", "user")}
    for e in exps:
        for c in e["criteria"]:
            if c["kind"] in ("fidelity", "user"):
                out[c["provenance"]][c["verdict"]] += 1
                out[c["provenance"]]["total"] += 1
    return out


def _rig(tag) -> dict:
    params = [("motor.rotor_inertia", 0.0099, "kg*m^2", "9.9e-3 kg*m^2", "Kollmorgen data, "
               "thesis p. 101", []),
              ("speed_controller.kp", 0.35, "N*m*s/rad", "0.35 N*m*s/rad", "tuned on S1/S3",
               ["S1", "S3"]),
              ("amplifier.torque_limit", 19.5, "N*m", "19.5 N*m", "thesis p. 101", []),
              ("hose.bulk_modulus", 1.2e9, "Pa", "1.2 GPa", f"Fig. 45 fit{tag}", ["Q1"])]
    return {"name": "gatech-2005", "sha256": f"0000synthetic{tag}", "file":
            "reference_data/rigs/gatech-2005.toml", "file_sha256": "1111synthetic",
            "overrides": {}, "adapter": "twin", "description": f"the thesis rig, simulated{tag}",
            "parameters": [{"key": k, "value": v, "unit": u, "text": t, "source": s,
                            "fitted_to": f} for k, v, u, t, s, f in params]}


def _experiments(run_dir, save, rng, scale, tag) -> list[dict]:
    exps = []
    for n in range(1 if scale == "small" else 4):
        sfx = "" if n == 0 else f"-r{n}"
        exps += [_steps(run_dir, save, rng, sfx, tag, scale != "small"),
                 _chirp(run_dir, save, rng, sfx, tag), _backhoe(save, rng, sfx, tag),
                 _cycles(sfx), _tracking(sfx, tag)]
    return exps + [_stop(save, rng), _facts(), _unfit(tag)]


def _drop_optional(results: dict) -> None:
    """Leave out what a reader must tolerate missing (schema: optional keys)."""
    for key in ("finished_at", "catalogue", "fidelity", "citations", "reference_features",
                "reference_comparisons"):
        results.pop(key, None)
    results["rig"].pop("parameters")
    results["gate"]["baseline"] = None
    results["gate"]["regressions"] = []
    del results["experiments"][0]["health"]


def write_demo_run(run_dir, *, scale: str = "small", hostile: bool = False,
                   minimal: bool = False, seed: int = 0) -> Path:
    """Write a synthetic schema 2 run folder (results.json, traces/) and return it."""
    run_dir = Path(run_dir)
    (run_dir / "traces").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    tag = HOSTILE if hostile else ""
    frames = {}

    def save(exp_id, frame):
        rel = f"traces/{exp_id}.csv"
        frame.to_csv(run_dir / rel, index=False, float_format="%.6g")
        frames[exp_id] = frame
        return rel

    exps = _experiments(run_dir, save, rng, scale, tag)
    regressions = [{"experiment": "S1-speed-chirp", "point": 0, "seed": 0,
                    "metric": "bandwidth_90deg_hz", "baseline": 12.4, "current": 11.6,
                    "allowed": "5 % (floor 0.1 Hz)", "direction": "higher_is_better",
                    "reason": f"fell by 6.5 %, more than 5 %{tag}"}]
    baseline = {"run_id": "synthetic-baseline-0001", "started_at": "2026-12-13T05:00:00+00:00",
                "source": "history"}
    gate = _gate(exps, regressions, baseline)
    results = {
        "schema": 2, "hilqual_version": f"0.1.0{tag}", "run_id": f"synthetic-demo{tag}",
        "started_at": "2026-12-14T05:00:00+00:00", "finished_at": "2026-12-14T05:00:41+00:00",
        "seeds": SEEDS, "seed": SEEDS[0], "rig": _rig(tag),
        "catalogue": {"directory": "experiments", "sha256": "2222synthetic", "partial": False,
                      "selection": None},
        "gate": gate, "fidelity": _fidelity(exps),
        "summary": {"gate": gate["verdict"], "baseline": baseline["run_id"],
                    "regressions": regressions},
        "citations": citations.entries(["Driscoll2005", "Manring2002", "Welch1967",
                                        "Kontz2005", "LBNLFunnel"]),
        "reference_features": evaluate_features(exps),
        "reference_comparisons": reference_comparisons(exps, frames.get),
        "experiments": exps}
    if hostile:
        results["citations"].append({"key": "user", "text": f"a user's source{tag}"})
    if minimal:
        _drop_optional(results)
    text = json.dumps(_clean(results), indent=1, allow_nan=False, default=_json_default)
    (run_dir / "results.json").write_text(text, encoding="utf-8")
    return run_dir


def _clean(value):
    """NaN -> None, recursively (as the runner writes results.json)."""
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(f"not JSON: {type(value)}")
