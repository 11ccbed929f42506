"""The segmental reflex (Eq. 15) and the alpha-motor summation (Eq. 28, choice C15)."""
from __future__ import annotations

import numpy as np

from scbw_spinal.reflex import SegmentalReflex


def test_eq15_inhibits_by_the_rows_of_the_joints_past_their_thresholds(params):
    r = params.reflex
    reflex = SegmentalReflex(params)
    W = r.W_reflex_rho * np.asarray(r.W_reflex)
    th = np.asarray(r.theta_th)
    sign = np.asarray(r.exceed_sign)
    theta = np.tile(th - 0.01 * sign, (4, 2, 1))       # every joint 0.01 rad short of its threshold
    theta[1, 0, 0] = th[0] + 0.01 * sign[0]             # sample 1, right ankle past it
    theta[2, 1, 1] = th[1] + 0.01 * sign[1]             # sample 2, left knee past it (flexion: negative)
    theta[3, 0, :] = th + 0.01 * sign                   # sample 3, all three right joints past theirs
    u = reflex.command(theta)
    assert np.all(u[0] == 0.0) and np.all(u[:, 1][[0, 1, 3]] == 0.0) and np.all(u[:, 0][[0, 2]] == 0.0)
    np.testing.assert_array_equal(u[1, 0], -W[0])
    np.testing.assert_array_equal(u[2, 1], -W[1])
    np.testing.assert_allclose(u[3, 0], -W.sum(axis=0), rtol=0, atol=1e-15)
    # a knee extended past its threshold is no flexion: nothing
    theta[0, 0, 1] = th[1] - 0.5 * sign[1]
    assert np.all(reflex.command(theta)[0] == 0.0)
    # thresholds given per sample (a voluntary override, Section 3.2.2) replace the file's where given
    per_sample = np.broadcast_to(th, theta.shape).copy()
    per_sample[1, 0, 0] = th[0] + 0.02 * sign[0]        # the right ankle's threshold moved past its angle
    u2 = reflex.command(theta, per_sample)
    assert np.all(u2[1, 0] == 0.0)
    np.testing.assert_array_equal(np.delete(u2, 1, axis=0), np.delete(reflex.command(theta), 1, axis=0))
    np.testing.assert_array_equal(reflex.command(theta, th), reflex.command(theta))     # one set for all samples


def test_eq28_sums_the_commands_and_the_motoneuron_rectifies_and_saturates(params):
    from scbw_spinal.spinal_cord import alpha_motor

    rng = np.random.default_rng(3)
    parts = [rng.normal(scale=0.8, size=(30, 2, 9)) for _ in range(4)]
    u_max = params.motoneuron.u_max
    out = np.empty((30, 2, 9))
    alpha_motor(*parts, 0.0, u_max, out)
    total = parts[0] + parts[1] + parts[2] + parts[3]
    np.testing.assert_array_equal(out, np.clip(total, 0.0, u_max))
    assert (total < 0).any() and (total > u_max).any()                 # both bounds were exercised
    alpha_motor(*parts, -u_max, u_max, out)
    np.testing.assert_array_equal(out, np.clip(total, -u_max, u_max))
