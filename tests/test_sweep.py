"""`scbw sweep`: the settings it tries, and that its runs are the runs of `scbw run --headless`."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from scbw_bringup.run import run_headless
from scbw_bringup import gait_features as gf
from scbw_bringup.sweep import (SUMMARY_KEYS, draws_summary, features_met, format_row, free_specs, parse_spec,
                                random_settings, settings, settings_per_job, sweep)
from scbw_core.params import ParamError, load_scenario

from conftest import ROOT, run_cli


def test_specs_and_settings():
    specs = [parse_spec("muscles.act_length[5]=0.2,0.25"), parse_spec("ground.mu_k = 0.5, 0.6, 0.7")]
    assert specs == [("muscles.act_length[5]", [0.2, 0.25]), ("ground.mu_k", [0.5, 0.6, 0.7])]
    alone = settings(specs, grid=False)
    assert alone[0] == {} and len(alone) == 1 + 2 + 3
    assert {"ground.mu_k": 0.6} in alone
    grid = settings(specs, grid=True)
    assert grid[0] == {} and len(grid) == 1 + 2 * 3
    assert {"muscles.act_length[5]": 0.25, "ground.mu_k": 0.7} in grid
    assert parse_spec("muscles.act_length[*]=0.1") == ("muscles.act_length[*]", [0.1])
    with pytest.raises(ParamError, match="not finite|expected finite"):
        parse_spec("ground.mu_k=nan")


def test_a_sweep_runs_what_scbw_run_runs_and_tells_a_fall(normal_walking):
    """The unchanged row is exactly the headless run's summary; a knee equilibrium far from the
    fit's (Theta_eq[1] = -0.6 rad, default -0.245) makes the walk collapse within 3 s."""
    rows = sweep(normal_walking, [parse_spec("muscles.Theta_eq[1]=-0.6")], duration=3.0, start_perturbation=0.0,
                 workers=1)
    assert [r["changes"] for r in rows] == [{}, {"muscles.Theta_eq[1]": -0.6}]
    assert all(len(r["runs"]) == 1 for r in rows)
    direct = run_headless(normal_walking, 3.0, progress=False)
    assert {k: rows[0]["runs"][0][k] for k in SUMMARY_KEYS} == {k: direct[k] for k in SUMMARY_KEYS}
    assert not rows[0]["runs"][0]["fell"]
    # and the gait features of its last right strides, as the report measures them
    feats = rows[0]["runs"][0]["gait_features"]
    assert feats["strides"] == 3 and feats["fraction_of_strides_with"]["swing_knee"] == 1.0
    assert feats["means"]["swing_knee_flexion_rad"] > gf.SWING_KNEE_MIN and feats["means"]["vgrf_peaks"] >= 1
    met = features_met(rows[0]["runs"][0])
    assert met == sum(v == 1.0 for v in feats["fraction_of_strides_with"].values()) >= 1
    trunk = rows[0]["runs"][0]["trunk_pitch_deg"]
    assert format_row(rows[0]).endswith(f"m/s {met}/5 trunk {trunk:.1f} deg") and 0.0 < trunk < 20.0
    assert "/5" not in format_row(rows[1])                                                      # the fall has none
    changed = rows[1]["runs"][0]
    assert changed["fell"] and changed["fall_time_s"] < 3.0


def test_every_setting_runs_from_every_start(normal_walking):
    rows = sweep(normal_walking, [parse_spec("ground.mu_k=0.5")], duration=0.3, start_perturbation=0.03, workers=2)
    assert len(rows) == 2 and all(len(r["runs"]) == 4 for r in rows)
    distances = [s["distance_m"] for s in rows[0]["runs"]]
    assert len(set(distances)) == 4          # four different starts, not one run four times


def test_free_sweeps_every_free_value_alone(tmp_path):
    """--free: a value with a range in x >= 0 is scaled by each factor, a signed one moved by -/+
    each offset; the rows are those of the same KEY=V specs written out, run for 0.3 s."""
    scenario = tmp_path / "tune_small.toml"
    scenario.write_text(
        'name = "tune_small"\nduration_s = 0.3\n[muscles]\nTheta_eq = [0.0, -0.2, 0.0]\n'
        '[cerebrocerebellum]\noutput_scale = 10.0\n'
        '[free]\n"muscles.Theta_eq[1]" = [-0.4, 0.0]\n"cerebrocerebellum.output_scale" = [1.0, 100.0]\n')
    p = load_scenario(scenario)
    specs = free_specs(p, [0.5, 2.0], [0.1])
    assert [k for k, _ in specs] == ["muscles.Theta_eq[1]", "cerebrocerebellum.output_scale"]
    assert specs[0][1] == pytest.approx([-0.3, -0.1]) and specs[1][1] == pytest.approx([5.0, 20.0])
    r = run_cli("sweep", str(scenario), "--free", "--factors", "0.5,2", "--offsets", "0.1", "--duration", "0.3",
                "--start-perturbation", "0", "--workers", "1", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if l.startswith("  ")]
    assert len(lines) == 1 + 2 + 2 and "cerebrocerebellum.output_scale=20:" in r.stdout
    assert "muscles.Theta_eq[1]=-0.3:" in r.stdout
    for bad, expected in ((["--free", "--factors", "0.5,-1"], "--factors"), ([], "KEY=V1,V2"),
                          (["--free", "--offsets", "a"], "--offsets"), (["--free", "--grid"], "one or the other")):
        b = run_cli("sweep", str(scenario), *bad, cwd=ROOT)
        assert b.returncode == 2 and expected in b.stderr and "Traceback" not in b.stderr, b.stderr
    b = run_cli("sweep", "normal_walking", "--free", cwd=ROOT)
    assert b.returncode == 2 and "no [free] table" in b.stderr
    tied = tmp_path / "tune_tied.toml"
    tied.write_text('name = "tune_tied"\n[free]\n"muscles.act_length[*]" = [0.02, 1.2]\n')
    with pytest.raises(ParamError, match="tied vector"):
        free_specs(load_scenario(tied), [0.5], [0.1])


TABLE = ('name = "tune_table"\n[free]\n"muscles.Theta_eq[1]" = [-0.4, 0.0]\n'
         '"cerebrocerebellum.output_scale" = [1.0, 100.0]\n')


def test_random_draws_move_every_free_value_at_once_within_its_range(normal_walking):
    """random_settings: each draw sets every [free] value, moved by sigma z in scbw tune's coordinates
    (a range in [0, 1], in log scale where it spans a factor of 20 or more) and clipped to its range;
    the same seed gives the same draws, another seed others; a scenario without a table is refused."""
    free = {"muscles.Theta_eq[1]": (-0.4, 0.0), "cerebrocerebellum.output_scale": (1.0, 100.0)}
    p = dataclasses.replace(normal_walking, free=free)
    theta0 = p.values["muscles"]["Theta_eq"][1]              # -0.168 rad in [-0.4, 0]: linear
    scale0 = p.values["cerebrocerebellum"]["output_scale"]     # 10.68 in [1, 100]: log scale
    draws = random_settings(p, 400, 0.2, 7)
    assert len(draws) == 400 and all(set(d) == set(free) for d in draws)
    for k, (lo, hi) in free.items():
        x = np.array([d[k] for d in draws])
        assert lo <= x.min() and x.max() <= hi and len(set(x)) > 200
    # Theta_eq[1]'s bounds lie 2.1 and 2.9 spreads away: its draws spread by sigma x the range, 0.08 rad
    theta = np.array([d["muscles.Theta_eq[1]"] for d in draws])
    assert np.std(theta - theta0) / 0.4 == pytest.approx(0.2, rel=0.15)
    assert abs(np.mean(theta) - theta0) < 0.02
    # output_scale's spread by sigma of its log range (a factor 100^0.2 = 2.5), about the value it has
    scale = np.log(np.array([d["cerebrocerebellum.output_scale"] for d in draws])) / np.log(100.0)
    assert np.std(scale) == pytest.approx(0.2, rel=0.15)
    assert abs(np.median(scale) - np.log(scale0) / np.log(100.0)) < 0.03
    assert random_settings(p, 3, 0.2, 7) == draws[:3] and random_settings(p, 3, 0.2, 8) != draws[:3]
    with pytest.raises(ParamError, match="no \\[free\\] table.*--free-table"):
        random_settings(normal_walking, 3, 0.2, 7)


def test_draws_summary_counts_walks_repeating_walks_and_features():
    feats = lambda **has: {"fraction_of_strides_with": {f: has.get(f, 0.0) for f in gf.FEATURES}}
    run = lambda fell, rms, f: {"fell": fell, "limit_cycle_rms_deg": rms, "gait_features": f}
    rows = [{"runs": [run(False, 0.1, feats(swing_knee=1.0))]},                          # the scenario: not counted
            {"runs": [run(False, 0.5, feats(swing_knee=1.0)), run(False, 1.5, feats(swing_knee=1.0))]},
            {"runs": [run(False, 0.5, feats(swing_knee=1.0)), run(False, 9.0, feats(swing_knee=0.5))]},
            {"runs": [run(False, 0.5, feats(swing_knee=1.0)), run(True, None, None)]}]
    lines = draws_summary(rows)
    assert lines[0] == "3 draws: 2 walk from every start, 1 of them with strides repeating to < 2 deg"
    assert "  swing_knee: 1 of the walks, 1 of the repeating" in lines
    assert "  vgrf_two_peaks: 0 of the walks, 0 of the repeating" in lines


def test_at_applies_the_change_mid_run_as_scbw_run_change_does(normal_walking):
    """--at T: the unchanged row is the plain run; a changed row is `scbw run --change T KEY=V`'s run, the
    same to the bit, which is the scenario's own until T and not the run changed from the start; a run that
    falls before T is not changed and says so; a T that is not a step inside the run is refused."""
    key = "muscles.Theta_eq[1]"
    rows = sweep(normal_walking, [parse_spec(f"{key}=-0.6")], duration=3.0, start_perturbation=0.0, workers=1,
                 at=1.5)
    plain = run_headless(normal_walking, 3.0, progress=False)
    changed = run_headless(normal_walking, 3.0, progress=False, changes=[(1.5, {key: -0.6})])
    assert {k: rows[0]["runs"][0][k] for k in SUMMARY_KEYS} == {k: plain[k] for k in SUMMARY_KEYS}
    assert {k: rows[1]["runs"][0][k] for k in SUMMARY_KEYS} == {k: changed[k] for k in SUMMARY_KEYS}
    from_start = sweep(normal_walking, [parse_spec(f"{key}=-0.6")], duration=3.0, start_perturbation=0.0,
                       workers=1)[1]["runs"][0]
    assert rows[1]["runs"][0]["distance_m"] != from_start["distance_m"]
    with pytest.raises(ParamError, match=r"sweep --at 1\.5: delays\.T_Rt: cannot change during a run"):
        sweep(normal_walking, [parse_spec("delays.T_Rt=0.05")], duration=3.0, start_perturbation=0.0, at=1.5)
    for at in (3.0, 3.0 - 0.4 * normal_walking.simulation.dt, 0.2 * normal_walking.simulation.dt):
        with pytest.raises(ParamError, match="not within the run"):
            sweep(normal_walking, [parse_spec(f"{key}=-0.6")], duration=3.0, at=at)
    collapsing = normal_walking.with_values({key: -0.6}, origin="test: a knee that collapses within 3 s")
    early = sweep(collapsing, [parse_spec("ground.mu_k=0.5")], duration=3.5, start_perturbation=0.0, workers=1,
                  at=3.2)
    assert [r["runs"][0]["fell_before_change"] for r in early] == [True, True]
    assert early[1]["runs"][0]["fall_time_s"] == early[0]["runs"][0]["fall_time_s"] < 3.2
    assert "before the change" in format_row(early[1])


def test_at_runs_each_start_up_to_t_once_and_each_setting_from_there_as_its_own_changed_run(normal_walking):
    """With --at the run up to T is shared by the settings of one job (Simulation.forked): each row is, to the bit,
    `scbw run --change T`'s run of its setting, in the order given, however the settings are cut into jobs; the
    shared run itself goes on unchanged (the unchanged row is the plain run)."""
    specs = [parse_spec("muscles.Theta_eq[1]=-0.6,-0.3"), parse_spec("cerebrocerebellum.output_scale=0,5")]
    assert settings_per_job(5, 1) == 2 and settings_per_job(5, 2) == 1 and settings_per_job(1000, 2) == 8
    rows = sweep(normal_walking, specs, duration=3.0, start_perturbation=0.0, workers=1, at=1.5)
    assert [r["changes"] for r in rows] == settings(specs, grid=False)
    for row in rows:
        own = run_headless(normal_walking, 3.0, progress=False,
                           changes=[(1.5, row["changes"])] if row["changes"] else [])
        assert {k: row["runs"][0][k] for k in SUMMARY_KEYS} == {k: own[k] for k in SUMMARY_KEYS}, row["changes"]
        assert row["runs"][0]["fell_before_change"] is False
    assert len({r["runs"][0]["distance_m"] for r in rows}) == len(rows)     # each setting its own run


def test_at_from_the_command_line_leaves_out_what_cannot_change(tmp_path, normal_walking):
    """--random N --at T keeps each draw's changeable values as they are without --at, leaves the frozen ones
    out and says which; --free likewise; bad --at values stop with a message."""
    table = tmp_path / "tune_table.toml"
    table.write_text(TABLE + '"anthropometry.ankle_from_heel_fraction" = [0.01, 0.06]\n')
    out = tmp_path / "draws.json"
    r = run_cli("sweep", "normal_walking", "--random", "2", "--sigma", "0.1", "--free-table", table, "--at", "0.2",
                "--duration", "0.3", "--start-perturbation", "0", "--workers", "1", "--json", out, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "left out, as they cannot change during a run: anthropometry.ankle_from_heel_fraction" in r.stderr
    assert "each change from 0.2 s" in r.stdout
    d = json.loads(out.read_text())
    assert d["change_at_s"] == 0.2 and d["left_out_keys"] == ["anthropometry.ankle_from_heel_fraction"]
    p = dataclasses.replace(normal_walking, free=load_scenario(table).free)
    full = random_settings(p, 2, 0.1, 1)
    assert [row["changes"] for row in d["rows"]] == [{}] + [
        {k: v for k, v in s.items() if not k.startswith("anthropometry.")} for s in full]
    f = run_cli("sweep", "normal_walking", "--free", "--free-table", table, "--factors", "0.5", "--offsets", "0.1",
                "--at", "0.2", "--duration", "0.3", "--start-perturbation", "0", "--workers", "1", cwd=ROOT)
    assert f.returncode == 0 and "anthropometry" not in f.stdout and "left out" in f.stderr, f.stderr
    for bad, expected in ((["ground.mu_k=0.5", "--at", "0.3"], "not within the run"),
                          (["ground.mu_k=0.5", "--at", "-1"], "seconds > 0"),
                          (["delays.T_Rt=0.05", "--at", "0.1"], "sweep it without --at")):
        b = run_cli("sweep", "normal_walking", *bad, "--duration", "0.3", cwd=ROOT)
        assert b.returncode == 2 and expected in b.stderr and "Traceback" not in b.stderr, (bad, b.stderr)


def test_random_sweep_from_the_command_line(tmp_path, normal_walking):
    """--random N --free-table FILE: the default swept around its own values with another file's table; the
    JSON holds the draws, which are random_settings' for that table; bad combinations stop with a message."""
    table = tmp_path / "tune_table.toml"
    table.write_text(TABLE)
    out = tmp_path / "draws.json"
    r = run_cli("sweep", "normal_walking", "--random", "2", "--sigma", "0.1", "--seed", "5", "--free-table", table,
                "--duration", "0.3", "--start-perturbation", "0", "--workers", "1", "--json", out, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "  draw 2: ok" in r.stdout and "2 draws: 2 walk from every start" in r.stdout
    d = json.loads(out.read_text())
    assert d["random"] == {"n": 2, "sigma": 0.1, "seed": 5, "free_table": str(table)}
    p = dataclasses.replace(normal_walking, free=load_scenario(table).free)
    assert [row["changes"] for row in d["rows"]] == [{}] + random_settings(p, 2, 0.1, 5)
    f = run_cli("sweep", "normal_walking", "--free", "--free-table", table, "--factors", "0.5", "--offsets", "0.1",
                "--duration", "0.3", "--start-perturbation", "0", "--workers", "1", cwd=ROOT)
    half = f"cerebrocerebellum.output_scale={0.5 * normal_walking.cerebrocerebellum.output_scale:g}"   # factor 0.5
    assert f.returncode == 0 and half in f.stdout, (half, f.stderr)
    empty = tmp_path / "no_table.toml"
    empty.write_text('name = "no_table"\n')
    for bad, expected in ((["--random", "0"], "whole number > 0"), (["--random", "2", "--sigma", "1.5"], "(0, 1]"),
                          (["--sigma", "0.1", "--free"], "give --random N"),
                          (["--random", "2", "--free"], "every [free] value at once"),
                          (["ground.mu_k=0.5", "--random", "2"], "every [free] value at once"),
                          (["ground.mu_k=0.5", "--free-table", table], "--free or --random"),
                          (["--random", "2", "--free-table", empty], "has no [free] table"),
                          (["--random", "2"], "give one with --free-table")):
        b = run_cli("sweep", "normal_walking", *bad, cwd=ROOT)
        assert b.returncode == 2 and expected in b.stderr and "Traceback" not in b.stderr, (bad, b.stderr)
