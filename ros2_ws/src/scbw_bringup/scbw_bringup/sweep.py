"""`scbw sweep SCENARIO KEY=V1,V2,... [...]`: what changing one value (or a grid of values) does
to the walk, run headless from several starts.

Each KEY names a parameter as a scenario's [free] table does ("section.key", "section.key[i]",
"section.key[*]" for every entry of a vector, tied). Without `--grid` each KEY's values are
tried one at a time, the others left as the scenario has them; with `--grid` every combination
is tried. Every setting runs from the starts of `tune.perturbed_starts` (Appendix C's initial
state and three with one hip angle changed by --start-perturbation; 0: Appendix C's only), so
that a fall that only one start meets is told apart from a value that cannot walk (docs/MODEL.md,
Findings: a fall time measures how finely a fit is tuned to its start). The scenario itself,
unchanged, is the first row. Each run goes through the same objects as `scbw run --headless`,
and also reports Section 3.1's gait features as `scbw report` measures them (gait_features).

`--free` moves each value of the scenario's [free] table alone; `--random N` moves all of them at
once, N times, each by a normal draw (random_settings): how far a fit's neighbourhood walks, where a
one-at-a-time sweep only looks along its axes. `--free-table FILE` takes the table (the keys and
their ranges) from another scenario file, so that a scenario without one, such as the default, can
be swept around its own values.

`--at T` applies each setting's changes at T s of the run instead of from its start (the scenario as it is
until then, then `Simulation.changed`, as `scbw run --change T`): what a change does to the formed gait,
apart from what it does to the gait's formation from Appendix C's start. Each start's run up to T is made
once for a job of up to MAX_SETTINGS_PER_JOB settings, which go on from forks of it. Values of the sections that
cannot change during a run (headless.frozen_during_a_run) are refused in KEY=V1,..., and left out of
--free's and --random's settings, which say so (a draw keeps its other values, the same as without --at).
"""
from __future__ import annotations

import copy
import itertools
import json
import math
import multiprocessing as mp
import sys
import time

import numpy as np

from scbw_core.params import ParamError, Params, parse_path

from scbw_body.kinematics import PlanarKinematics, leg_angles

from . import gait_features as gf
from .headless import Simulation, check_changeable, frozen_keys
from .run import summary_of
from .tune import _current, perturbed_starts, unit_coordinates

SUMMARY_KEYS = ("fell", "fall_time_s", "distance_m", "mean_speed_mps", "trunk_pitch_deg", "stride_period_s",
                "limit_cycle_rms_deg", "strikes_alternate")
MAX_SETTINGS_PER_JOB = 8     # settings one job of `sweep --at` runs after one shared run up to --at (settings_per_job)


def parse_spec(text: str, origin: str = "sweep") -> tuple[str, list[float]]:
    """'section.key[i]=v1,v2,...' -> (path, [v1, v2, ...]); a ParamError names `origin` and what is wrong."""
    key, sep, values = text.partition("=")
    key = key.strip()
    if not sep or not key or not values.strip():
        raise ParamError(f"{origin}: '{text}': expected KEY=V1,V2,... (e.g. muscles.act_length[5]=0.2,0.25)")
    parse_path(key.replace("[*]", ""), origin)                 # an unknown section or key stops here
    return key, parse_numbers(values, f"'{key}'", origin=origin)


def parse_numbers(text: str, what: str, positive: bool = False, origin: str = "sweep") -> list[float]:
    """'0.8,0.9,1.1' -> [0.8, 0.9, 1.1]; a ParamError names `origin`, `what` and the bad entry."""
    out = []
    for v in text.split(","):
        try:
            x = float(v)
        except ValueError:
            hint = (" (switches and choices are set in a scenario file: sweeps and changes take numbers)"
                    if v.strip().lower() in ("true", "false") or v.strip().startswith('"') else "")
            raise ParamError(f"{origin}: {what}: '{v.strip()}' is not a number{hint}") from None
        if not math.isfinite(x) or (positive and x <= 0.0):
            raise ParamError(f"{origin}: {what}: expected finite numbers{' > 0' if positive else ''}, got '{v.strip()}'")
        out.append(x)
    return out


def movable_free_keys(params: Params, origin: str) -> list[str]:
    """The keys of the scenario's [free] table, each one value that a sweep or a neighbour can move;
    ParamError (naming `origin`) without a table, or for a tied vector ("section.key[*]")."""
    if not params.free:
        raise ParamError(f"{origin}: {params.scenario_name} has no [free] table (give one with --free-table)")
    for key in params.free:
        if "[*]" in key:
            raise ParamError(f"{origin}: '{key}': a tied vector has no one value to move")
    return list(params.free)


def free_specs(params: Params, factors: list[float], offsets: list[float]) -> list[tuple[str, list[float]]]:
    """A one-at-a-time sensitivity sweep of the scenario's [free] values (`scbw sweep --free`):
    a value whose [free] range lies in x >= 0 (scales, gains, weights) is multiplied by each of
    `factors`; one whose range reaches below 0 (angles, signed gains, phases) is moved by -d and
    +d for each d of `offsets`. Values are not held to the [free] bounds."""
    specs = []
    for key in movable_free_keys(params, "sweep --free"):
        lo = params.free[key][0]
        x = _current(params, key)
        values = [x * f for f in factors] if lo >= 0.0 else sorted(x + sign * d for d in offsets for sign in (-1, 1))
        specs.append((key, values))
    return specs


def random_settings(params: Params, n: int, sigma: float, seed: int | list[int]) -> list[dict]:
    """`scbw sweep --random N`: N settings, each moving every value of the scenario's [free] table at
    once by sigma z in the search coordinates of `scbw tune` (tune.unit_coordinates: each range
    mapped to [0, 1], in log scale where it spans a factor of 20 or more), z drawn from N(0, 1) and
    the coordinate clipped to [0, 1]: sigma is in the units of `scbw tune --sigma`. The draws depend
    on seed alone; the scenario unchanged is not among them (sweep puts it first)."""
    keys = movable_free_keys(params, "sweep --random")
    to_x, z0 = unit_coordinates(params)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        x = to_x(np.clip(z0 + sigma * rng.standard_normal(len(keys)), 0.0, 1.0))
        out.append({k: float(v) for k, v in zip(keys, x)})
    return out


def settings(specs: list[tuple[str, list[float]]], grid: bool) -> list[dict]:
    """The changes to try: the scenario unchanged ({}), then each value alone or, with grid, each combination."""
    keys = [k for k, _ in specs]
    if len(set(keys)) != len(keys):
        raise ParamError(f"sweep: a key is given twice: {', '.join(sorted(k for k in set(keys) if keys.count(k) > 1))}")
    if grid:
        return [{}] + [dict(zip(keys, combo)) for combo in itertools.product(*(v for _, v in specs))]
    return [{}] + [{k: v} for k, values in specs for v in values]


def run_setting(params: Params, duration: float, changes: dict | None = None, at: float | None = None) -> dict:
    """One headless run of one setting from one start (the objects and summary of run.run_headless):
    the keys of SUMMARY_KEYS and gait_features, Section 3.1's features of its last three right
    strides as `scbw report` gives them (gait_features.features_summary; None without a stride).
    With `at` (s, 0 < at < duration), params runs until then and `changes` from then on (run_settings_at).
    Without it the setting is params as given. Also what tune.neighbour_terms runs for each neighbour."""
    if at is not None:
        return run_settings_at(params, duration, [changes or {}], at)[0]
    sim = Simulation(params, keep_muscles=False)
    try:
        sim.run(duration)
        return _result(sim)
    finally:
        sim.close()


def run_settings_at(params: Params, duration: float, changes_list: list[dict], at: float) -> list[dict]:
    """run_setting's result for each setting of changes_list, from one start, the changes applied at
    `at` s: params runs until then once, and each setting goes on from a fork of that run
    (Simulation.forked), as its own run changed there would (Simulation.changed), to the bit. Each
    result also says fell_before_change: a run that has fallen by then is not changed, and its fall
    is the scenario's, not the setting's."""
    base = Simulation(params, keep_muscles=False)
    try:
        base.run(at)
        if base.fell:               # every setting's run is the scenario's fall, measured once
            base.run(duration - base.t)
            fallen = _result(base, fell_before_change=True)
            return [copy.deepcopy(fallen) for _ in changes_list]
        results = []
        for changes in changes_list:
            sim = base.forked(changes, origin=f"sweep --at {at:g}")
            try:
                sim.run(duration - sim.t)
                results.append(_result(sim, fell_before_change=False))
            finally:
                sim.close()
        return results
    finally:
        base.close()


def _result(sim: Simulation, **extra) -> dict:
    """A finished run's SUMMARY_KEYS and gait_features (run_setting), and `extra`."""
    a = sim.rec.arrays()
    s = summary_of(sim, a)
    features = gf.features_summary(leg_angles(a["q"]), a["grf_x"], a["grf_y"], sim.weight, sim.dt,
                                   kinematics=PlanarKinematics(sim.body.anth), q=a["q"], qd=a["qd"])
    return {**{k: s[k] for k in SUMMARY_KEYS}, "gait_features": features, **extra}


def changeable_only(settings_: list[dict]) -> tuple[list[dict], list[str]]:
    """The settings without the keys of the sections that cannot change during a run
    (headless.frozen_keys; for --random with --at), those left empty dropped, and the keys
    left out (sorted)."""
    frozen = frozen_keys({k for s in settings_ for k in s})
    kept = [{k: v for k, v in s.items() if k not in frozen} for s in settings_]
    return [s for s in kept if s], frozen


def _run_one(args) -> dict:
    """run_setting of one (params, duration) job of sweep's pool."""
    return run_setting(*args)


def _run_chunk(args) -> list[dict]:
    """run_settings_at of one (params, duration, changes_list, at) job of sweep's pool."""
    return run_settings_at(*args)


def settings_per_job(n_settings: int, workers: int) -> int:
    """How many settings one job of `sweep --at` takes from one start (run_settings_at: the run up to
    --at is made once per job): enough jobs to keep every worker busy twice over, and at most
    MAX_SETTINGS_PER_JOB, so that progress is reported as the sweep goes."""
    return max(1, min(MAX_SETTINGS_PER_JOB, n_settings // (2 * max(1, workers))))


def features_met(run: dict) -> int | None:
    """How many of Section 3.1's five features every measured stride of a sweep run has; None
    without a measured stride."""
    f = run.get("gait_features")
    return None if not f else sum(v == 1.0 for v in f["fraction_of_strides_with"].values())


def sweep(params: Params, specs: list[tuple[str, list[float]]], duration: float, start_perturbation: float = 0.03,
          grid: bool = False, workers: int = 2, log=None, draws: list[dict] | None = None,
          at: float | None = None) -> list[dict]:
    """Run every setting from every start; one row per setting: its changes and the runs' summaries.
    The settings are those of specs (settings()), or, given draws (random_settings), the scenario
    unchanged and then each draw. With `at` (s, 0 < at < duration) each setting's changes apply from
    then on, to runs from the scenario's own starts (run_setting). Every setting is checked
    (Params.with_values, and with `at` check_changeable) before anything runs."""
    dt = params.simulation.dt
    if at is not None and not 0 < round(at / dt) < round(duration / dt):
        raise ParamError(f"sweep --at: {at:g} s is not within the run: expected a time after its first step and "
                         f"before its last ({dt:g} s steps, --duration {duration:g} s)")
    starts = perturbed_starts(params, start_perturbation)
    rows = []
    for changes in (settings(specs, grid) if draws is None else [{}] + draws):
        p = params.with_values(changes, origin="sweep") if changes else params
        if at is not None:
            check_changeable(changes, f"sweep --at {at:g}", advice="sweep it without --at, from the start")
        rows.append({"changes": changes, "starts": perturbed_starts(p, start_perturbation) if at is None else starts})
    n = len(rows[0]["starts"])                                  # runs per setting
    t0 = time.perf_counter()

    def report(done: int) -> None:
        if log:
            log(f"  sweep: {done}/{len(rows)} settings, {time.perf_counter() - t0:.0f} s")
    runs: list[list] = [[None] * n for _ in rows]
    with mp.get_context("fork").Pool(workers) as pool:
        if at is None:
            jobs = [(q, duration) for r in rows for q in r["starts"]]
            for k, res in enumerate(pool.imap(_run_one, jobs)):
                runs[k // n][k % n] = res
                if (k + 1) % n == 0:
                    report((k + 1) // n)
        else:                   # each start's run up to --at made once per chunk of settings
            size = settings_per_job(len(rows), workers)
            chunks = [range(i, min(i + size, len(rows))) for i in range(0, len(rows), size)]
            jobs = [(q, duration, [rows[i]["changes"] for i in chunk], at) for chunk in chunks for q in starts]
            for k, res in enumerate(pool.imap(_run_chunk, jobs)):
                chunk, start = chunks[k // n], k % n
                for i, r in zip(chunk, res):
                    runs[i][start] = r
                if start == n - 1:
                    report(chunk[-1] + 1)
    return [{"changes": r["changes"], "runs": runs[i]} for i, r in enumerate(rows)]


def format_row(row: dict, label: str | None = None) -> str:
    """'KEY=V ...: ok 1.86 m/s 1/5 trunk 12.6 deg | fell 5.3 s (0.70 m/s) | ...'; k/5: the Section 3.1
    features that each of a walk's last three right strides has (features_met); trunk: its mean lean
    (trunk_pitch_deg). label replaces the list of changes (a random draw changes every [free] value;
    they are in the JSON)."""
    what = label or " ".join(f"{k}={v:g}" for k, v in row["changes"].items()) or "(scenario as it is)"
    runs = []
    for s in row["runs"]:
        v = s["mean_speed_mps"]
        speed = "n/a" if v is None else f"{v:.2f} m/s"
        met = features_met(s)
        rms = s["limit_cycle_rms_deg"]
        before = " before the change" if s.get("fell_before_change") else ""
        runs.append(f"fell {s['fall_time_s']:.1f} s{before} ({speed})" if s["fell"]
                    else f"ok {speed} {'-' if met is None else met}/{len(gf.FEATURES)} trunk {s['trunk_pitch_deg']:.1f} deg"
                         + ("" if label is None or rms is None else f" rms {rms:.1f} deg"))
    return f"{what}: " + " | ".join(runs)


def draws_summary(rows: list[dict], rms_max: float = 2.0) -> list[str]:
    """What the random draws (rows[1:]; rows[0] is the scenario unchanged) did, counted over
    draws: how many walk from every start, how many of those repeat their strides (every start's
    limit_cycle_rms_deg < rms_max, deg), and, for each Section 3.1 feature, how many of those
    have it in every measured stride from every start."""
    draws = rows[1:]
    up = [r for r in draws if all(not s["fell"] for s in r["runs"])]
    steady = [r for r in up if all(s["limit_cycle_rms_deg"] is not None and s["limit_cycle_rms_deg"] < rms_max
                                   for s in r["runs"])]

    def has(r, feature):
        return all(s["gait_features"] and s["gait_features"]["fraction_of_strides_with"][feature] == 1.0
                   for s in r["runs"])
    lines = [f"{len(draws)} draws: {len(up)} walk from every start, {len(steady)} of them with strides repeating "
             f"to < {rms_max:g} deg"]
    lines += [f"  {f}: {sum(has(r, f) for r in up)} of the walks, {sum(has(r, f) for r in steady)} of the repeating"
              for f in gf.FEATURES]
    return lines


def write_json(path, scenario: str, duration: float, start_perturbation: float, grid: bool, rows: list[dict],
               random: dict | None = None, at: float | None = None, left_out: list[str] = ()) -> None:
    """Every row as JSON; random: the draws' n, sigma, seed and free-table file, when they are random;
    change_at_s: --at (null: the changes from the start); left_out_keys: the values --at left out."""
    out = {"scenario": scenario, "duration_s": duration, "start_perturbation_rad": start_perturbation, "grid": grid,
           "change_at_s": at, "left_out_keys": list(left_out)}
    if random is not None:
        out["random"] = random
    path.write_text(json.dumps({**out, "rows": rows}, indent=2))


def progress(line: str) -> None:
    print(line, file=sys.stderr, flush=True)
