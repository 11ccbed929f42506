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
