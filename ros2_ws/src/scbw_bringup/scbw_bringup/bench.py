"""`scbw bench`: the headless real-time factor of normal walking beside the bare engine loop.

bare_engine_rtf: the same PyBullet body stepped with zero torques and no controller, the
loop reading the joint states and applying the (zero) joint torques at every step as any
controller must. headless_rtf: the full model (body, muscles, ground, spinal and
supraspinal systems) on the normal-walking scenario. Measurements alternate (bare, model,
bare, model, ...) and the medians are reported, which tames this machine's jitter.
"""
from __future__ import annotations

import statistics
import time

from scbw_body.anthropometry import from_params
from scbw_body.body_model import initial_state
from scbw_body.kinematics import PlanarKinematics
from scbw_body.planar_body import PlanarBody
from scbw_core.params import load_scenario

from .headless import Simulation
from .run import warm_up


def bare_engine_rtf(params, duration: float) -> float:
    anth = from_params(params)
    body = PlanarBody(anth, params.simulation.dt, params.simulation.gravity)
    q, qd = initial_state(params, PlanarKinematics(anth))
    body.reset(q, qd)
    n = int(round(duration / params.simulation.dt))
    zeros = [0.0] * 9
    read, apply_and_step = body.read_flat, body.apply_and_step
    t0 = time.perf_counter()
    for _ in range(n):
        read()
        apply_and_step(zeros)
    wall = time.perf_counter() - t0
    body.close()
    return duration / wall


def headless_rtf(params, duration: float) -> tuple[float, bool]:
    sim = Simulation(params, keep_muscles=False)
    sim.run(duration)
    fell = sim.fell
    rtf = sim.t / sim.wall_time
    sim.close()
    return rtf, fell


def graph_rtf(scenario: str, duration: float) -> tuple[float | None, bool]:
    """The ROS graph (four processes, recording) on the scenario: simulated time over the wall
    time the body spent stepping (start-up and discovery excluded)."""
    import tempfile
    from pathlib import Path

    from .graph import run_graph
    params = load_scenario(scenario)
    with tempfile.TemporaryDirectory() as d:
        code, s = run_graph(scenario, params, duration, Path(d) / "bench.mcap", progress=False)
    if s is None:
        return None, True
    return s["real_time_factor"], s["fell"]


def bench(duration: float, repeats: int, scenario: str = "normal_walking", graph: bool = True,
          graph_scenario: str | None = None) -> dict:
    params = load_scenario(scenario)
    warm_up(params)                      # compile (or load) the per-step functions once, as a run does
    bare, model, fell = [], [], False
    for _ in range(repeats):
        bare.append(bare_engine_rtf(params, duration))
        r, f = headless_rtf(params, duration)
        model.append(r)
        fell |= f
    h, b = statistics.median(model), statistics.median(bare)
    g, g_fell = graph_rtf(graph_scenario or scenario, duration) if graph else (None, None)
    return {
        "scenario": scenario,
        "dt_s": params.simulation.dt,
        "duration_s": duration,
        "repeats": repeats,
        "headless_rtf": h,
        "bare_engine_rtf": b,
        "headless_over_bare": h / b,
        "headless_us_per_step": 1e6 * params.simulation.dt / h,
        "bare_us_per_step": 1e6 * params.simulation.dt / b,
        "graph_rtf": g,
        "graph_scenario": graph_scenario or scenario,
        "graph_fell": g_fell,
        "fell_during_bench": fell,
        "all_headless_rtf": model,
        "all_bare_engine_rtf": bare,
    }
