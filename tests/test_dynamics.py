"""PyBullet's mass matrix and gravity forces against an independent Lagrangian computation of
the planar chain, straight from Appendix A, at several postures; contact-point kinematics
against PyBullet's own."""
from __future__ import annotations

import math

import numpy as np
import pytest

from scbw_body.body_model import BodyModel


def segments(params):
    """(mass, inertia, pitch row, com(q)) of the seven segments, written from Appendix A alone."""
    a = params.anthropometry
    h, m = a.h_t, a.m_t
    mf, jf, lf, cf = a.mass_fraction, a.inertia_fraction, a.length_fraction, a.com_from_lower_end_fraction
    L_th, L_sh = lf[1] * h, lf[2] * h
    foot_com = np.array([(a.foot_com_from_heel_fraction - a.ankle_from_heel_fraction) * h,
                         (a.foot_com_height_fraction - a.foot_height_fraction) * h])
    up = lambda phi: np.array([math.sin(phi), math.cos(phi)])       # unit vector along a segment, upwards

    def chain(q, leg):
        b = 3 + 3 * leg
        hip = np.array(q[:2])
        ph = q[2] - q[b]
        ps = ph - q[b + 1]
        pf = ps - q[b + 2]
        knee = hip - L_th * up(ph)
        ankle = knee - L_sh * up(ps)
        rot = np.array([[math.cos(pf), math.sin(pf)], [-math.sin(pf), math.cos(pf)]])
        return {"thigh": hip - (L_th - cf[1] * h) * up(ph), "shank": knee - (L_sh - cf[2] * h) * up(ps),
                "foot": ankle + rot @ foot_com}

    segs = [(mf[0] * m, jf[0] * m * h * h, np.eye(9)[2], lambda q: np.array(q[:2]) + cf[0] * h * up(q[2]))]
    for leg in range(2):
        b = 3 + 3 * leg
        rows = {"thigh": np.eye(9)[2] - np.eye(9)[b],
                "shank": np.eye(9)[2] - np.eye(9)[b] - np.eye(9)[b + 1],
                "foot": np.eye(9)[2] - np.eye(9)[b] - np.eye(9)[b + 1] - np.eye(9)[b + 2]}
        for i, name in enumerate(("thigh", "shank", "foot")):
            segs.append((mf[i + 1] * m, jf[i + 1] * m * h * h, rows[name],
                         lambda q, leg=leg, name=name: chain(q, leg)[name]))
    return segs


def independent_M_and_G(params, q):
    g = params.simulation.gravity
    M = np.zeros((9, 9))
    G = np.zeros(9)
    eps = 1e-6
    for mass, inertia, row, com in segments(params):
        J = np.zeros((2, 9))
        for k in range(9):
            dq = np.zeros(9)
            dq[k] = eps
            J[:, k] = (com(np.array(q) + dq) - com(np.array(q) - dq)) / (2 * eps)
        M += mass * J.T @ J + inertia * np.outer(row, row)
        G += mass * g * J[1]           # generalised force that holds the segment up against gravity
    return M, G


POSTURES = [
    [0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.3, 0.9, 0.1, 0.4, -0.6, 0.2, -0.3, -0.1, -0.2],
    [-1.0, 0.8, -0.3, 1.1, -1.5, 0.5, -0.2, -0.8, 0.3],
    [2.0, 1.2, 0.7, 1.3, -0.1, 0.2, 0.7, -1.2, -0.4],
]


@pytest.mark.parametrize("q", POSTURES)
def test_mass_matrix_and_gravity_agree_with_planar_lagrangian(params, q):
    body = BodyModel(params)
    M_pb = np.array(body.body.mass_matrix(q))
    G_pb = np.array(body.body.gravity_forces(q))
    M, G = independent_M_and_G(params, q)
    assert np.max(np.abs(M_pb - M)) < 1e-6 * np.max(np.abs(M)), np.abs(M_pb - M).max()
    assert np.max(np.abs(G_pb - G)) < 1e-6 * np.max(np.abs(G)), np.abs(G_pb - G).max()
    assert M[0, 0] == pytest.approx(params.anthropometry.m_t * sum([0.678, 0.2, 0.094, 0.03]), rel=1e-9)
    body.close()


def test_contact_points_and_force_jacobian_match_pybullet(params):
    import pybullet as pb

    body = BodyModel(params)
    c, b = body.body.client, body.body.body
    q = POSTURES[1]
    qd = [0.5, -0.2, 0.3, 1.0, -2.0, 0.5, 0.7, 0.4, -1.2]
    body.body.reset(q, qd)
    pos, vel, lev = body.kin.contact_points(q, qd)
    for i, link in enumerate([5, 5, 8, 8]):
        local = body.anth.foot.heel if i % 2 == 0 else body.anth.foot.toe
        ls = pb.getLinkState(b, link, computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=c)
        R = np.array(pb.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
        p_world = np.array(ls[4]) + R @ np.array([local[0], 0.0, local[1]])
        v_world = np.array(ls[6]) + np.cross(ls[7], p_world - np.array(ls[0]))
        assert np.allclose(pos[i], p_world[[0, 2]], atol=1e-9)
        assert np.allclose(vel[i], v_world[[0, 2]], atol=1e-9)
        J_lin, _ = pb.calculateJacobian(b, link, [local[0], 0.0, local[1]], q, [0.0] * 9, [0.0] * 9,
                                        physicsClientId=c)
        for F in ((1.0, 0.0), (0.0, 1.0)):
            f = np.zeros((4, 2))
            f[i] = F
            Q = np.zeros(9)
            from scbw_body.kinematics import add_point_forces
            add_point_forces(lev, f, Q)
            assert np.allclose(Q, np.array(J_lin).T @ np.array([F[0], 0.0, F[1]]), atol=1e-9)
    body.close()


def test_eq18_weights_from_appendix_A_differ_from_appendix_C(params):
    """MODEL-NOTES: Eq. 18 with Appendix A gives p ~ [1.17 0.39 0.35], not C.1's [0.97 0.53 0.14];
    the model uses C.1's (the values the author simulated)."""
    from scbw_body.anthropometry import com_weights_eq18, from_params

    p18 = com_weights_eq18(from_params(params))
    assert p18 == pytest.approx([1.17, 0.39, 0.35], abs=0.01)
    assert list(params.cerebrocerebellum.p) == [0.97, 0.53, 0.14]


def test_the_fall_criterion_finds_the_first_low_trunk_or_wild_sample(params):
    """fall_index: the first sample whose trunk COM (hip height + r cos(trunk pitch)) is below
    simulation.fall_height (choice C18), or whose generalised velocities exceed DIVERGED_RATE or are
    not finite (diverged); a divergence wins at the same sample; None for a body still up."""
    from scbw_body.body_model import DIVERGED_RATE, fall_index, fall_limits

    r, h = fall_limits(params)
    n = 50
    q = np.zeros((n, 9))
    q[:, 1] = h - r + 0.05 + np.linspace(0.0, -0.1, n)        # upright trunk: COM at q_1 + r, sinking
    qd = np.zeros((n, 9))
    below = np.flatnonzero(q[:, 1] + r < h)[0]
    assert 0 < below < n and fall_index(q, qd, params) == (below, False)
    q_lean = q.copy()
    q_lean[:, 1] = h - r + 0.05
    q_lean[7:, 2] = math.acos(-0.06 / r + 1.0) + 0.01       # a lean from sample 7 puts the COM 6 cm lower
    assert fall_index(q_lean, qd, params) == (7, False)
    up = q_lean.copy()
    up[:, 2] = 0.0
    assert fall_index(up, qd, params) == (None, False)
    wild = qd.copy()
    wild[below, 4] = 1.01 * DIVERGED_RATE
    assert fall_index(q, wild, params) == (below, True)     # both at one sample: diverged
    wild[3, 8] = np.nan
    assert fall_index(q, wild, params) == (3, True)
    q_nan = up.copy()
    q_nan[5, 1] = np.nan
    assert fall_index(q_nan, qd, params) == (5, False)


def test_the_signals_the_step_records_are_those_of_its_state_and_ground_reaction(normal_walking):
    """BodyModel.advance hands the controllers theta, theta_dot and R_t as its numba step wrote
    them; they must be leg_angles of q and qd and Eq. 12 of the vertical reactions, sample by
    sample, through stance, swing and double support (a walk's first 0.6 s)."""
    from scbw_body.body_model import BodySamples
    from scbw_bringup.headless import Simulation

    sim = Simulation(normal_walking, keep_muscles=False)
    try:
        windows = [sim.step_window() for _ in range(40)]
    finally:
        sim.close()
    R = np.concatenate([s.R_t for s in windows])
    assert R.min() == 0.0 and R.max() == 1.0 and (R.sum(axis=1) == 2).any() and (R.sum(axis=1) == 1).any()
    for s in windows:
        lazy = BodySamples(s.step0, s.q, s.qd, s.grf_x, s.grf_y, s.act, s.force)     # computed when read
        assert lazy._theta is None and s._theta is not None
        for name in ("theta", "theta_dot", "R_t"):
            assert np.array_equal(getattr(s, name), getattr(lazy, name)), name


def test_a_window_keeps_nothing_alive_once_its_samples_are_dropped(normal_walking):
    """BodyModel.advance steps a numba generator (step_forces), which holds the window's arrays; numba
    frees them only when the generator has run to its end. A window left unfinished leaked 20 kB (a
    tuner's worker grew to 12 GB in half an hour); once its samples are dropped, a window's arrays must go."""
    import gc
    import weakref

    body = BodyModel(normal_walking)
    try:
        s = body.advance(np.zeros((30, 2, 9)))
        arrays = [weakref.ref(a.base if a.base is not None else a) for a in (s.q, s.act, s.theta)]
        assert all(r() is not None for r in arrays)
        del s
        gc.collect()
        assert all(r() is None for r in arrays)
    finally:
        body.close()
