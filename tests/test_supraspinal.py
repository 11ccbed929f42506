"""The vestibulospinal reflex (Eq. 24) and which legs it reaches (choice C14)."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_supraspinal.supraspinal import Supraspinal
from scbw_supraspinal.vestibulospinal import VestibulospinalReflex


def test_eq24_pd_on_trunk_pitch(params):
    v = params.vestibulospinal
    ves = VestibulospinalReflex(params)
    u = ves.command(np.array([0.1, 0.0]), np.array([0.0, 0.5]))
    # trunk 0.1 rad forward: hip extensors (negative W_ves entries) get k_p 0.1 |W_ves|
    np.testing.assert_allclose(u[0], v.output_scale * v.W_ves * (-v.k_p * 0.1))
    np.testing.assert_allclose(u[1], v.output_scale * v.W_ves * (-v.b_p * 0.5))


def supraspinal(params, legs):
    p = params.with_values({"vestibulospinal.legs": legs}, origin="test")
    return Supraspinal(p, np.zeros((2, 3)), np.zeros((2, 3)), 0.0, 0.0, np.array([1.0, 0.0]))


def test_leading_leg_gate_picks_the_last_leg_down(params):
    s = supraspinal(params, "leading")
    # right in stance; left touches down at k = 3 (double support); right lifts at k = 6
    R = np.array([[1, 0], [1, 0], [1, 0], [1, 1], [1, 1], [1, 1], [0, 1], [0, 1], [1, 1], [1, 1], [1, 0], [0, 0]],
                 dtype=float)
    gate = s.leading_leg_gate(0, R)
    expected = np.array([[1, 0], [1, 0], [1, 0], [0, 1], [0, 1], [0, 1], [0, 1], [0, 1], [1, 0], [1, 0], [1, 0],
                         [0, 0]], dtype=float)
    np.testing.assert_array_equal(gate, expected)
    # the state carries over window boundaries: double support continuing in the next window
    np.testing.assert_array_equal(s.leading_leg_gate(12, np.array([[0, 1], [1, 1]], dtype=float)),
                                  [[0, 1], [1, 0]])


@pytest.mark.parametrize("legs, expected", [("both", [1.0, 1.0]), ("stance", [1.0, 0.0]), ("leading", [1.0, 0.0])])
def test_ves_reaches_the_chosen_legs(params, legs, expected):
    s = supraspinal(params, legs)
    n = 30                                   # a window; the delays (T_ves, T_Rt) are whole windows
    for w in range(4):                       # trunk leaning back, right foot down, left foot up
        s.push_body(w * n, np.zeros((n, 2, 3)), np.zeros((n, 2, 3)), np.full(n, -0.1), np.zeros(n),
                    np.tile([1.0, 0.0], (n, 1)))
        u, parts = s.descending((w + 1) * n, n)
    reached = np.abs(parts["u_ves"][-1]).sum(axis=1) > 0
    assert parts["u_ves"][-1, 0, 0] > 0     # leaning back: the hip flexor IP is excited
    np.testing.assert_array_equal(reached, np.array(expected) > 0)


@pytest.mark.parametrize("gain", [1.0, 0.4, 0.0])
def test_u_d_reaches_the_trailing_leg_by_trailing_gain_in_double_support(params, gain):
    """Choice C26: in double support the trailing leg (down first) gets trailing_gain of its u_d
    (1: Eq. 23's R_t literally; 0: the paper's "the stance leg", one at a time), the leading leg all of it."""
    s = Supraspinal(params.with_values({"cerebrocerebellum.trailing_gain": gain}, origin="test"), np.zeros((2, 3)),
                    np.zeros((2, 3)), 0.0, 0.0, np.array([1.0, 0.0]))
    W = params.cerebrocerebellum.output_scale * params.cerebrocerebellum.W_C
    n = 30
    for w in range(12):                      # right foot down; the left touches down at window 4
        R = [1.0, 1.0] if w >= 4 else [1.0, 0.0]
        s.push_body(w * n, np.zeros((n, 2, 3)), np.zeros((n, 2, 3)), np.zeros(n), np.zeros(n), np.tile(R, (n, 1)))
        u, parts = s.descending((w + 1) * n, n)
        if w == 2:                           # single support: the right leg alone, all of it
            np.testing.assert_allclose(parts["u_d"][-1, 0], W * parts["u_cb"][-1, 0])
            assert not parts["u_d"][-1, 1].any()
    # COM behind u_ref (y = 0 < 0.25 m): u_cb > 0 on both channels, and u_d = gate W_C u_cb
    assert np.all(parts["u_cb"][-1] > 0)
    np.testing.assert_allclose(parts["u_d"][-1, 1], W * parts["u_cb"][-1, 1])            # leading: all
    np.testing.assert_allclose(parts["u_d"][-1, 0], gain * W * parts["u_cb"][-1, 0])     # trailing: the gain


def test_foot_placement_A3_sends_the_stance_legs_u_cb_to_the_swing_legs_hip_muscles(params):
    from scbw_supraspinal.cerebellum import CerebroCerebellarChannel

    u_cb = np.array([[0.3, -0.7], [0.3, -0.7], [0.3, -0.7]])      # (n, legs): right, left
    R_t = np.array([[1.0, 0.0], [1.0, 1.0], [0.0, 0.0]])         # right stance; double support; flight
    off = CerebroCerebellarChannel(params)
    assert off.foot_placement_gain == 0.0                         # the paper: Eq. 23 alone
    g = 0.5
    on = CerebroCerebellarChannel(params.with_values({"cerebrocerebellum.foot_placement_gain": g,
                                                      "cerebrocerebellum.output_scale": 2.5}, origin="test"))
    off = CerebroCerebellarChannel(params.with_values({"cerebrocerebellum.output_scale": 2.5}, origin="test"))
    added = on.descending(u_cb, R_t) - off.descending(u_cb, R_t)
    expected = np.zeros((3, 2, 9))
    expected[0, 1] = 0.3 * g * 2.5 * on.W_foot_placement               # left swings: the right leg's u_cb (C19 scale 2.5)
    np.testing.assert_allclose(added, expected, atol=1e-15)
    assert on.W_foot_placement[0] > 0 > on.W_foot_placement[1]        # IP excited, GM inhibited


def test_shank_reading_C27_is_the_shank_pitch_of_the_kinematics(params):
    """Choice C27: Eq. 18's theta_a read as the shank's pitch. Checked against the body's own
    segment pitches (PlanarKinematics) at postures with the heel raised, and against the joint
    angle with the foot flat; the rates against a finite difference."""
    from scbw_body.anthropometry import from_params
    from scbw_body.kinematics import PlanarKinematics, leg_angles, q_from_leg_angles
    from scbw_supraspinal.com_estimate import shank_pitch_reading

    kin = PlanarKinematics(from_params(params))
    rng = np.random.default_rng(27)
    for _ in range(5):
        theta = rng.uniform([-0.4, -0.6, -0.3], [0.3, 0.0, 0.5], size=(2, 3))
        phi_tr = rng.uniform(-0.2, 0.3)
        q = np.array(q_from_leg_angles(0.0, 0.9, phi_tr, theta))
        th, _ = shank_pitch_reading(leg_angles(q)[None], np.zeros((1, 2, 3)), np.array([phi_tr]), np.zeros(1))
        for leg, (_, phi_shank, phi_foot) in enumerate(kin.segment_pitches(q)):
            assert th[0, leg, 0] == pytest.approx(phi_shank, abs=1e-12)
            assert abs(phi_foot) > 1e-3                 # a pitched foot: the two readings differ
            np.testing.assert_array_equal(th[0, leg, 1:], theta[leg, 1:])
    flat = np.array([[0.2, -0.1, 0.05], [-0.1, -0.3, 0.2]])     # both feet flat: trunk pitch = sum of the angles
    th, _ = shank_pitch_reading(flat[None], np.zeros((1, 2, 3)), np.array([flat[0].sum()]), np.zeros(1))
    assert th[0, 0, 0] == pytest.approx(flat[0, 0])
    dt = 1e-6
    rate = np.array([[0.5, -1.0, 2.0], [-0.3, 0.4, 1.1]])
    th0, thd = shank_pitch_reading(flat[None], rate[None], np.array([0.1]), np.array([0.7]))
    th1, _ = shank_pitch_reading((flat + dt * rate)[None], rate[None], np.array([0.1 + 0.7 * dt]), np.zeros(1))
    np.testing.assert_allclose(thd[0], (th1[0] - th0[0]) / dt, atol=1e-6)


@pytest.mark.parametrize("reading", ["joint", "shank"])
def test_x_com_hat_reads_the_chosen_ankle_angle_T_spr_later(params, reading):
    """Eq. 19 with choice C27: a raised heel (foot pitch 0.3 rad) pushed at step 0 reaches
    x_com_hat T_spr later, through the joint angle or through the shank's pitch."""
    p = params.with_values({"cerebrocerebellum.ankle_angle": reading}, origin="test")
    theta = np.array([[0.1, -0.2, 0.15], [0.0, -0.5, 0.3]])
    phi_foot = 0.3
    phi_tr = phi_foot + theta[0].sum()
    s = Supraspinal(p, theta, np.zeros((2, 3)), phi_tr, 0.0, np.array([1.0, 0.0]))
    n = int(round(p.delays.T_spr.max() / p.simulation.dt)) + 1
    s.push_body(0, np.repeat(theta[None], n, 0), np.zeros((n, 2, 3)), np.full(n, phi_tr), np.zeros(n),
                np.tile([1.0, 0.0], (n, 1)))
    _, parts = s.descending(n - 1, 1)
    ankle = theta[0, 0] + (phi_foot if reading == "shank" else 0.0)
    assert parts["x_com_hat"][0, 0] == pytest.approx(p.cerebrocerebellum.p @ [ankle, theta[0, 1], theta[0, 2]])


def test_the_stance_leg_channel_C21_integrates_eq22_and_steps_with_the_jump(params):
    """Choice C21, "stance_leg": between switches the one channel is Eq. 22 integrated exactly on the
    read leg's y (here held, so x_cb relaxes to i_a (u_ref - y) / i_r); where the leg read changes, x_cb
    moves at once by -f times the jump in y (the step response of -s f y)."""
    from scbw_supraspinal.cerebellum import CerebroCerebellarChannel

    c = params.cerebrocerebellum
    ch = CerebroCerebellarChannel(params)
    y = np.tile([0.2, -0.25], (400, 1))                           # m: right leg's estimate, left leg's
    legs = np.array([0] * 200 + [1] * 200)
    u = ch.run_stance_leg(y, np.zeros_like(y), legs, 0) / c.g_k   # x_cb before each step
    decay = np.exp(-c.i_r * params.simulation.dt)
    steady_right = c.i_a * (c.u_ref - 0.2) / c.i_r
    assert u[0] == 0.0 and u[199] == pytest.approx(steady_right * (1 - decay ** 199), rel=1e-12)
    assert u[200] - u[199] == pytest.approx(-c.f * (-0.25 - 0.2) + (1 - decay) * (steady_right - u[199]), rel=1e-9)
    assert u[200] > 100 * u[199] > 0                              # the jump dwarfs the position term
    steady_left = c.i_a * (c.u_ref + 0.25) / c.i_r
    assert u[-1] == pytest.approx(steady_left + (u[200] - steady_left) * decay ** 199, rel=1e-9)
    # the per-leg channel (the default) fed the same right leg integrates alike, with no jump
    per_leg = CerebroCerebellarChannel(params).run(y, np.zeros_like(y))[:, 0] / c.g_k
    np.testing.assert_allclose(u[:200], per_leg[:200], rtol=1e-12)


@pytest.mark.parametrize("channels", ["per_leg", "stance_leg"])
def test_the_stance_leg_channel_switches_when_the_other_foot_is_down_T_Rt_later(params, channels):
    """Supraspinal with choice C21: right foot down, the left touches down at window 4 (double
    support). "stance_leg" gives both legs one u_cb, which jumps T_Rt after the touch-down by
    g_k f (y_right - y_left); "per_leg" gives each leg its own and no jump."""
    p = params.with_values({"cerebrocerebellum.channels": channels}, origin="test")
    theta = np.array([[0.2, 0.0, -0.2], [0.0, -0.1, 0.4]])       # Appendix C.1's legs
    s = Supraspinal(p, theta, np.zeros((2, 3)), 0.0, 0.0, np.array([1.0, 0.0]))
    n = 30
    u_cb = []
    for w in range(10):
        R = [1.0, 1.0] if w >= 4 else [1.0, 0.0]
        s.push_body(w * n, np.repeat(theta[None], n, 0), np.zeros((n, 2, 3)), np.zeros(n), np.zeros(n),
                    np.tile(R, (n, 1)))
        u_cb.append(s.descending((w + 1) * n, n)[1]["u_cb"])
    u_cb = np.concatenate(u_cb)
    c = p.cerebrocerebellum
    y = theta @ c.p                                              # 0.166, 0.003 m
    step = np.diff(u_cb[:, 1])
    switch = 4 * n + int(round(p.delays.T_Rt / p.simulation.dt))   # the step u_cb reads the touch-down at
    if channels == "per_leg":
        assert np.abs(step).max() < 1e-3 and not np.allclose(u_cb[:, 0], u_cb[:, 1])
    else:
        np.testing.assert_array_equal(u_cb[:, 0], u_cb[:, 1])
        k = int(np.argmax(np.abs(step)))
        assert k + 1 == switch - n                               # u_cb[i] is step n + i
        assert step[k] == pytest.approx(c.g_k * c.f * (y[0] - y[1]), rel=0.02)


def test_eq21_with_a_rate_gain_is_g_k_x_cb_plus_g_b_dx_cb_dt(params):
    """Eq. 21 with g_b != 0 (Appendix C has 0): run() must give g_k x_cb + g_b (-i_r x_cb + drive), drive
    being Eq. 22's two inputs (drive_terms) and x_cb the state before each step."""
    from scbw_supraspinal.cerebellum import CerebroCerebellarChannel

    p = params.with_values({"cerebrocerebellum.g_b": 0.02})
    c = p.cerebrocerebellum
    rng = np.random.default_rng(5)
    y, y_dot = rng.normal(scale=0.1, size=(90, 2)), rng.normal(scale=0.5, size=(90, 2))
    ch = CerebroCerebellarChannel(p)
    u = ch.run(y, y_dot)
    position, rate = ch.drive_terms(y, y_dot)
    drive = position + rate
    x = np.zeros((91, 2))
    for k in range(90):                                            # Eq. 22 held over each step
        x[k + 1] = ch.decay * x[k] + ch.gain * drive[k]
    np.testing.assert_allclose(u, c.g_k * x[:90] + c.g_b * (-c.i_r * x[:90] + drive), rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(ch.x_cb, x[90])
    np.testing.assert_array_equal(ch.output(x[:90], drive), u)
