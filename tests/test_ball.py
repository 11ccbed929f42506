"""Section 3.2.1's ball (choice C29): the kick's reaction on the right toe, once, for 50 ms, from
the first step at which the toe, in swing, has reached the ball; and what it does to the
walk with and without the kick pulse."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import ROOT
from scbw_body.anthropometry import from_params
from scbw_body.ball import RIGHT_TOE, Ball, kick_step_of
from scbw_body.kinematics import PlanarKinematics
from scbw_bringup.run import run_headless
from scbw_core.params import ParamError, load_scenario


def test_the_ball_pushes_the_right_toe_once_for_its_duration(params):
    b = params.with_values({"ball.enabled": True, "ball.x": 0.5})
    kin = PlanarKinematics(from_params(b))
    assert b.ball.force.tolist() == pytest.approx([-90 * np.cos(np.radians(30)), -90 * np.sin(np.radians(30))])

    def toe_at(x, z):
        """A configuration whose right toe is at (x, z) m: the body upright, shifted."""
        q = np.zeros(9)
        toe = kin.contact_points(q, np.zeros(9))[0][RIGHT_TOE]
        q[0], q[1] = x - toe[0], z - toe[1]
        return q

    flat = lambda x: 0.0
    ball = Ball(b, kin, toe_at(0.40, 0.0))
    assert ball.waiting and not ball.reached(10, toe_at(0.49, 0.10), flat)         # not there yet
    assert ball.reached(11, toe_at(0.51, 0.10), flat) and ball.kick_step == 11     # moved past its back
    assert not ball.waiting and not ball.reached(12, toe_at(0.40, 0.1), flat)      # once kicked, gone
    f = ball.forces(0, 30)
    assert np.all(f[11:, RIGHT_TOE] == b.ball.force) and np.all(f[:11] == 0) and np.all(f[:, [0, 2, 3]] == 0)
    steps = int(round(b.ball.duration / b.simulation.dt))
    active = sum(np.count_nonzero(ball.forces(k, 30)[:, RIGHT_TOE, 0]) for k in (0, 30, 60, 90))
    assert active == steps == 100 and ball.forces(120, 30) is None                # 50 ms of 0.5-ms steps
    # the toe must meet the ball: moving past it (not already beyond), above the ground and below its top
    for start, end, floor in ((0.52, 0.53, 0.0), (0.40, 0.51, 0.15)):
        other = Ball(b, kin, toe_at(start, 0.0))
        assert not other.reached(1, toe_at(end, 0.10), lambda x, h=floor: h)
    over = Ball(b, kin, toe_at(0.40, 0.0))
    assert not over.reached(1, toe_at(0.51, b.ball.diameter + 0.01), flat)        # the toe passes over it
    assert Ball(params, kin, toe_at(0.40, 0.0)).reached(1, toe_at(0.51, 0.1), flat) is False   # no ball
    with pytest.raises(ParamError, match="ball.duration"):
        params.with_values({"ball.enabled": True, "ball.duration": 0.0})


def test_the_kick_instant_does_not_depend_on_where_a_run_is_cut():
    """The toe is checked step by step: a run cut at 10 s or at 10.2345 s kicks at the same step and
    gives the same body as one run (tests/scenarios/ball.toml's graph test compares it with the graph)."""
    from scbw_bringup.headless import Simulation
    kick = load_scenario("kick")
    out = []
    for cut in (None, 10.0, 10.2345):
        sim = Simulation(kick, keep_muscles=False)
        for seconds in ((11.0,) if cut is None else (cut, 11.0 - cut)):
            sim.run(seconds)
        out.append((sim.body.ball.kick_step, sim.rec.arrays()["q"]))
        sim.close()
    assert out[0][0] is not None and all(k == out[0][0] for k, _ in out)
    assert all(np.array_equal(out[0][1], q) for _, q in out)


def toe_at_the_kick(scenario, pulse: bool, until: float = 11.0):
    """(kick time s, right toe height m, right toe speed m/s) where the toe meets the ball of `scenario`,
    with or without the kick preset from 10 s."""
    from scbw_bringup.headless import Simulation
    from scbw_bringup.run import add_preset_pulse
    sim = Simulation(scenario, keep_muscles=False)
    sim.run(10.0)
    if pulse:
        add_preset_pulse(sim, "kick")
    sim.run(until - 10.0)
    a, k = sim.rec.arrays(), sim.body.ball.kick_step
    assert k is not None, f"the right toe did not meet the ball before {until} s"
    pos, vel, _ = sim.body.kin.contact_points(a["q"][k], a["qd"][k])
    sim.close()
    return k * scenario.simulation.dt, pos[RIGHT_TOE, 1], float(np.linalg.norm(vel[RIGHT_TOE]))


def test_a_kick_pulse_meets_the_ball_higher_and_faster_and_the_walk_goes_on():
    """scenarios/kick.toml, the ball where the right toe swings at 10.5 s: with the kick pulse from
    10 s the toe reaches it faster and higher than the ordinary swing does, and the walk takes the
    90-N reaction and comes back to its limit cycle. The default walk also takes the reaction when
    its ordinary swing meets the ball, lower and slower (docs/MODEL.md, C29)."""
    kick = load_scenario("kick")
    with_pulse = run_headless(kick, 20.0, progress=False, pulses=[(10.0, "kick")])
    assert 10.4 < with_pulse["ball_kick_s"] < 10.7
    assert not with_pulse["fell"] and with_pulse["limit_cycle_rms_deg"] < 2.0
    assert abs(with_pulse["mean_speed_mps"] - 1.2) < 0.15
    t_kick, high, fast = toe_at_the_kick(kick, True)
    t_swing, low, slow = toe_at_the_kick(kick, False)
    assert t_kick == pytest.approx(with_pulse["ball_kick_s"], abs=1e-9) and t_kick < t_swing < 10.7
    assert high > low + 0.05 and fast > slow + 2.0, (high, low, fast, slow)   # m, m/s
    without = run_headless(kick, 20.0, progress=False)
    assert without["ball_kick_s"] == pytest.approx(t_swing, abs=1e-9) and not without["fell"]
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
    assert none is None and k is not None and 1.2 < k * load_scenario("normal_walking").simulation.dt < 1.4
    assert np.array_equal(q_plain[:k + 1], q_ball[:k + 1])
    assert np.abs(q_plain[k + 200] - q_ball[k + 200]).max() > 1e-4


def test_the_kick_is_read_back_from_a_recorded_run(params):
    """kick_step_of applies Ball.reached to recorded samples (the graph's summary): the toe, 5 cm up,
    moving 1 cm a step from x = 0.405 m at step 1, passes a ball at 0.5 m at step 11 (0.505 m); samples
    with a gap are refused."""
    from scbw_body.body_model import initial_state

    b = params.with_values({"ball.enabled": True, "ball.x": 0.5})
    kin = PlanarKinematics(from_params(b))
    q0 = initial_state(b, kin)[0]
    toe0 = kin.contact_points(np.zeros(9), np.zeros(9))[0][RIGHT_TOE]
    q = [q0]
    for k in range(1, 21):
        qk = np.zeros(9)
        qk[0], qk[1] = 0.405 + 0.01 * (k - 1) - toe0[0], 0.05 - toe0[1]
        q.append(qk)
    q = np.array(q)
    assert kick_step_of(b, q, np.arange(21)) == 11
    assert kick_step_of(params, q, np.arange(21)) is None                   # no ball in the scenario
    with pytest.raises(ValueError, match="without a gap"):
        kick_step_of(b, np.delete(q, 5, axis=0), np.delete(np.arange(21), 5))
