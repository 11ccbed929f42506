"""Section 3.2.1's ball (choice C29): the kick's reaction on the right toe, once, for 50 ms, from
the first window start at which the toe, in swing, has reached the ball; and what it does to the
walk with and without the kick pulse."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from scbw_body.anthropometry import from_params
from scbw_body.ball import RIGHT_TOE, Ball
from scbw_body.kinematics import PlanarKinematics
from scbw_bringup.run import run_headless
from scbw_core.params import ParamError, load_scenario


def test_the_ball_pushes_the_right_toe_once_for_its_duration(params):
    b = params.with_values({"ball.enabled": True, "ball.x": 0.5})
    kin = PlanarKinematics(from_params(b))
    ball = Ball(b, kin)
    assert b.ball.force.tolist() == pytest.approx([-90 * np.cos(np.radians(30)), -90 * np.sin(np.radians(30))])
    q = np.zeros(9)
    q[1] = 1.0                                        # the hip 1 m up: every foot point in the air
    toe_x = kin.contact_points(q, np.zeros(9))[0][RIGHT_TOE, 0]
    flat = lambda x: 0.0
    q_before, q_at = q.copy(), q.copy()
    q_before[0], q_at[0] = 0.5 - toe_x - 0.01, 0.5 - toe_x + 0.001   # the toe 1 cm short of the ball, then at it
    assert ball.forces(0, 30, q_before, flat) is None and ball.kick_step is None
    f = ball.forces(30, 30, q_at, flat)
    assert ball.kick_step == 30 and f.shape == (30, 4, 2)
    assert np.all(f[:, RIGHT_TOE] == b.ball.force) and np.all(f[:, [0, 2, 3]] == 0)
    later = [ball.forces(k, 30, q_before, flat) for k in (60, 90, 120, 150)]   # the toe has gone on: it acts on
    active = 30 + sum(0 if w is None else np.count_nonzero(w[:, RIGHT_TOE, 0]) for w in later)
    assert active == int(round(b.ball.duration / b.simulation.dt)) == 100      # 50 ms of 0.5-ms steps
    assert later[-1] is None and ball.forces(180, 30, q_at, flat) is None       # once kicked, gone
    on_ground = Ball(b, kin)
    q_low = q_at.copy()
    q_low[1] = 0.0                                    # the toe at the ground's level: a foot in stance does not kick
    assert on_ground.forces(0, 30, q_low, lambda x: 1.0) is None and on_ground.kick_step is None
    assert Ball(params, kin).forces(0, 30, q_at, flat) is None          # the paper's walk has no ball
    with pytest.raises(ParamError, match="ball.duration"):
        params.with_values({"ball.enabled": True, "ball.duration": 0.0})


def test_a_kick_pulse_lets_the_walk_kick_the_ball_and_go_on_while_walking_into_it_falls():
    """scenarios/kick.toml, the ball where the right toe swings at 10.5 s: with the kick pulse from
    10 s the toe reaches it fast and high and the walk takes the 90-N reaction and comes back to its
    limit cycle; without the pulse the ordinary swing meets it, and the body falls."""
    kick = load_scenario("kick")
    with_pulse = run_headless(kick, 20.0, progress=False, pulses=[(10.0, "kick")])
    assert 10.4 < with_pulse["ball_kick_s"] < 10.7
    assert not with_pulse["fell"] and with_pulse["limit_cycle_rms_deg"] < 2.0
    assert abs(with_pulse["mean_speed_mps"] - 1.2) < 0.15
    without = run_headless(kick, 20.0, progress=False)
    assert without["ball_kick_s"] is not None and without["fell"] and without["fall_time_s"] > without["ball_kick_s"]
    plain = run_headless(load_scenario("normal_walking"), 20.0, progress=False)
    assert "ball_kick_s" not in plain and not plain["fell"]


def test_the_walk_is_the_same_until_the_kick_and_differs_after():
    """tests/scenarios/ball.toml (the graph test runs it too): the ball changes nothing before the
    right toe reaches it, and the body from then on."""
    from scbw_bringup.headless import Simulation
    runs = []
    for scenario in ("normal_walking", str(ROOT / "tests" / "scenarios" / "ball.toml")):
        sim = Simulation(load_scenario(scenario), keep_muscles=False)
        sim.run(2.0)
        runs.append((sim.rec.arrays()["q"], sim.body.ball.kick_step))
        sim.close()
    (q_plain, none), (q_ball, k) = runs
    assert none is None and k is not None and 1.2 < k * 0.0005 < 1.4
    assert np.array_equal(q_plain[:k + 1], q_ball[:k + 1])
    assert np.abs(q_plain[k + 200] - q_ball[k + 200]).max() > 1e-4
