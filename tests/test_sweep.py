"""`scbw sweep`: the settings it tries, and that its runs are the runs of `scbw run --headless`."""
from __future__ import annotations

import pytest

from scbw_bringup.run import run_headless
from scbw_bringup.sweep import SUMMARY_KEYS, parse_spec, settings, sweep
from scbw_core.params import ParamError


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
    assert rows[0]["runs"][0] == {k: direct[k] for k in SUMMARY_KEYS}
    assert not rows[0]["runs"][0]["fell"]
    changed = rows[1]["runs"][0]
    assert changed["fell"] and changed["fall_time_s"] < 3.0


def test_every_setting_runs_from_every_start(normal_walking):
    rows = sweep(normal_walking, [parse_spec("ground.mu_k=0.5")], duration=0.3, start_perturbation=0.03, workers=2)
    assert len(rows) == 2 and all(len(r["runs"]) == 4 for r in rows)
    distances = [s["distance_m"] for s in rows[0]["runs"]]
    assert len(set(distances)) == 4          # four different starts, not one run four times
