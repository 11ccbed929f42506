"""EC(s) = rho^2 / (s + rho)^2 (Eqs. 2-3)."""
from __future__ import annotations

import numpy as np

from scbw_body.activation import ExcitationContraction


def test_step_response_is_exact_at_the_samples():
    dt, rho = 0.0005, 30.0
    ec = ExcitationContraction(rho, dt, 3)
    n = 2000
    u = np.ones((n, 3)) * np.array([1.0, 0.5, 2.0])
    act = ec.run(u)
    t = np.arange(n) * dt
    expect = ExcitationContraction.step_response(rho, t)
    for j, amp in enumerate([1.0, 0.5, 2.0]):
        assert np.max(np.abs(act[:, j] - amp * expect)) < 1e-12
    # the response of the second-order lag: 0 at t=0 with zero slope, 26 % at 1/rho, 98 % after 0.2 s
    assert act[0, 0] == 0.0
    k = int(round(1 / rho / dt))
    assert abs(act[k, 0] - (1 - 2 / np.e)) < 2e-3
    assert act[int(0.2 / dt), 0] > 0.98


def test_filter_is_linear_and_starts_at_rest():
    ec1, ec2 = ExcitationContraction(30.0, 0.0005, 1), ExcitationContraction(30.0, 0.0005, 1)
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(500, 1)), rng.normal(size=(500, 1))
    assert np.allclose(ec1.run(a + b), ec2.run(a) + ExcitationContraction(30.0, 0.0005, 1).run(b), atol=1e-12)
