"""`scbw sweep`: the settings it tries, and that its runs are the runs of `scbw run --headless`."""
from __future__ import annotations

import pytest

from scbw_bringup.run import run_headless
from scbw_bringup import gait_features as gf
from scbw_bringup.sweep import SUMMARY_KEYS, features_met, format_row, free_specs, parse_spec, settings, sweep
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
    assert format_row(rows[0]).endswith(f"m/s {met}/5") and "/5" not in format_row(rows[1])   # the fall has none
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
