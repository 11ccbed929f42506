"""How a walk's first seconds converge with the physics step (numerical soundness; docs/MODEL.md,
choice C17): the same scenario is run at dt, dt/2, dt/4, ... from Appendix C's start, and the
hip's position (x, z) is compared between consecutive steps at a few instants. An integration that
converges moves the hip less at each halving, by half or less for a first-order scheme; what is left
at dt comes mostly from the ground contacts' onsets, which move by up to a step.

Read with care past the first second: the walk's limit cycle is unstable (scbw stability: a small
change grows by about 1.5 per cycle), so a difference of one step's size, once made, grows with the
walk, and later differences read how much the walk amplifies it as well as the step's own error.
tests/test_gait.py's integration test is `hip_differences(params)` with its defaults.
Usage: scripts/scbw convergence SCENARIO [--duration S] [--halvings N] [--json FILE].
"""
from __future__ import annotations

import numpy as np

LAST_SAMPLE_BEFORE_END_S = 1e-3   # s: the last instant compared lies this far before the end of the runs
SAMPLES = 4                       # instants compared, at quarters of the duration
FIRST_MAX_M = 2e-3                # m: tests/test_gait.py's bound on the first halving's difference over 1 s
RATIO_MAX = 0.5                   # ... and on the second halving's, as a fraction of the first's


def sample_times(duration: float) -> list[float]:
    """The instants compared (s): quarters of `duration`, the last LAST_SAMPLE_BEFORE_END_S early
    (for 1 s: 0.25, 0.5, 0.75, 0.999)."""
    t = [duration * k / SAMPLES for k in range(1, SAMPLES + 1)]
    t[-1] -= LAST_SAMPLE_BEFORE_END_S
    return t


def converges(r: dict) -> bool:
    """tests/test_gait.py's criterion on a hip_differences result: the first halving moves the hip by
    less than FIRST_MAX_M and the second by less than RATIO_MAX times as much."""
    first, second = r["max_m"][0], r["max_m"][1]
    return bool(first < FIRST_MAX_M and second < RATIO_MAX * first)


def hip_differences(params, duration: float = 1.0, halvings: int = 2) -> dict:
    """Run `params` for `duration` s at dt / 2^k, k = 0 .. halvings, and compare the hip's (x, z).

    Returns {"dt_s": [dt, dt/2, ...], "times_s": sample_times(duration), "fall_s": [per run],
    "max_m": [per halving, the largest |difference| of x or z over the instants (m)],
    "by_time_m": [per halving, per instant, the larger of |dx| and |dz| (m)]}. A run that falls
    before an instant leaves NaN there."""
    from .headless import Simulation

    if duration <= 0 or halvings < 1:
        raise ValueError("duration must be > 0 and halvings >= 1")
    dt0 = params.simulation.dt
    dts = [dt0 / 2 ** k for k in range(halvings + 1)]
    times = sample_times(duration)
    hips, falls = [], []
    for dt in dts:
        sim = Simulation(params.with_values({"simulation.dt": dt}, origin="convergence: the step halved"),
                         keep_muscles=False)
        try:
            sim.run(duration)
            q = sim.rec.arrays()["q"]
            falls.append(sim.fall_time)
        finally:
            sim.close()
        rows = [int(round(t / dt)) for t in times]
        hips.append(np.array([q[r, :2] if r < len(q) else (np.nan, np.nan) for r in rows]))
    by_time = [np.max(np.abs(a - b), axis=1) for a, b in zip(hips, hips[1:])]
    return {"dt_s": dts, "times_s": times, "fall_s": falls,
            "max_m": [float(np.max(d)) for d in by_time],
            "by_time_m": [[float(v) for v in d] for d in by_time]}
