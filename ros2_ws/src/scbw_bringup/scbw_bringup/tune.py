"""Tuning of the parameters the paper leaves open, with CMA-ES (package `cma`).

The scenario file's [free] table names the parameters and their bounds. Every candidate is
a full headless run through the same objects as any other run. The objective rewards a
long walk without falling, the target speed and a periodic gait; it never adds anything
to the model. Usage: scripts/scbw tune SCENARIO [--duration S] [--generations G] ...
"""
from __future__ import annotations

import json
import math
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from scbw_core.params import Params


def evaluate(params: Params, duration: float, target_speed: float) -> tuple[float, dict]:
    """Run one candidate; return (cost, summary). Lower cost is better.

    cost = 10 x (distance short of target_speed x duration, m) + 10 x (time lost by a fall, s)
         + 100 x the fraction of time with both feet off the ground + 5 x each foot-strike
           that follows one of the same foot (a walk, not hopping)
         + for a run that does not fall: 10 x |mean speed - target| (m/s) + the limit-cycle RMS
           (deg, capped at 30) + 10 x the stride period's relative mismatch with 1/f_PG
           (the gait should be entrained by the pattern generator) + 10 if strikes do not alternate.
    """
    from .headless import Simulation
    from .run import summary_of

    sim = Simulation(params, keep_muscles=False)
    try:
        sim.run(duration)
        s = summary_of(sim)
    finally:
        sim.close()
    if s["diverged"]:
        return 1e4, s
    t_end = s["fall_time_s"] if s["fell"] else duration
    walked = min(max(s["distance_m"], 0.0), 2.0 * target_speed * t_end)   # a diverging run earns nothing
    cost = 10.0 * max(target_speed * duration - walked, 0.0) + 10.0 * (duration - t_end)
    cost += 100.0 * s["flight_fraction"] + 5.0 * s["alternation_errors"]    # walking, not hopping
    if not s["fell"]:
        cost += 10.0 * abs(s["mean_speed_mps"] - target_speed)
        rms = s["limit_cycle_rms_deg"]
        cost += 30.0 if rms is None else min(rms, 30.0)
        period = s["stride_period_s"]
        T_PG = 1.0 / params.pattern_generator.f_PG
        cost += 10.0 if period is None else 10.0 * min(abs(period - T_PG) / T_PG, 1.0)
        cost += 0.0 if s["strikes_alternate"] else 10.0
    return cost, s


def _worker(args):
    params, changes, duration, target = args
    try:
        return evaluate(params.with_values(changes, origin="tuning candidate"), duration, target)
    except Exception as exc:  # a candidate that breaks the simulation is simply a bad candidate
        return 1e6, {"error": repr(exc)}


def tune(params: Params, duration: float, generations: int, popsize: int, sigma0: float, seed: int,
         target_speed: float, out: Path, workers: int = 2, log=print) -> dict:
    import cma

    names = list(params.free)
    if not names:
        raise ValueError("the scenario has no [free] parameters to tune")
    lo = np.array([params.free[n][0] for n in names])
    hi = np.array([params.free[n][1] for n in names])
    log_scale = np.array([lo_ > 0 and hi_ / lo_ >= 20.0 for lo_, hi_ in zip(lo, hi)])   # wide ranges: log scale
    to_x = lambda z: np.where(log_scale, lo * (hi / lo) ** np.asarray(z), lo + np.asarray(z) * (hi - lo))
    x0 = np.array([_current(params, n) for n in names])
    z0 = np.where(log_scale, np.log(np.clip(x0, lo, hi) / lo) / np.log(hi / lo), (x0 - lo) / (hi - lo))
    z0 = np.clip(z0, 0.0, 1.0)
    es = cma.CMAEvolutionStrategy(z0.tolist(), sigma0, {"bounds": [0.0, 1.0], "popsize": popsize,
                                                        "seed": seed, "verbose": -9})
    best = {"cost": math.inf}
    history = []
    t0 = time.perf_counter()
    with mp.get_context("fork").Pool(workers) as pool:
        for gen in range(generations):
            zs = es.ask()
            cands = [dict(zip(names, to_x(z).tolist())) for z in zs]
            results = pool.map(_worker, [(params, c, duration, target_speed) for c in cands])
            costs = [r[0] for r in results]
            es.tell(zs, costs)
            i = int(np.argmin(costs))
            if costs[i] < best["cost"]:
                best = {"cost": costs[i], "values": cands[i], "summary": results[i][1], "generation": gen}
                out.write_text(json.dumps(best, indent=2))
            history.append({"generation": gen, "best": costs[i], "median": float(np.median(costs))})
            s = best.get("summary", {})
            log(f"gen {gen + 1}/{generations}  best {best['cost']:.2f}  this {costs[i]:.2f}  "
                f"speed {s.get('mean_speed_mps', float('nan')):.2f} m/s  fell {s.get('fell')}  "
                f"({time.perf_counter() - t0:.0f} s)")
            if es.stop():
                break
    best["history"] = history
    out.write_text(json.dumps(best, indent=2))
    return best


def _current(params: Params, path: str) -> float:
    from scbw_core.params import parse_path

    section, key, index = parse_path(path.replace("[*]", "[0]"), "free")
    v = params.values[section][key]
    for i in index:
        v = v[i]
    return float(v)
