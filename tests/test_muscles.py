"""Muscles (Eqs. 5-11): the PCA scaling of K_p and each muscle's anatomical action."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_body.muscles import MUSCLES, MuscleModel

from conftest import locked_body

# MODEL-NOTES: IP flexes the hip, GM extends it, BFS flexes the knee, VA extends it, TA
# dorsiflexes, SO plantarflexes, RF flexes the hip and extends the knee, BFL extends the hip
# and flexes the knee, GC flexes the knee and plantarflexes. In the joint convention of
# Eq. 18 hip flexion, knee extension and dorsiflexion are positive.
ANATOMY = {  # muscle -> {joint: sign of the motion it causes}
    "IP": {"hip": +1}, "GM": {"hip": -1}, "BFS": {"knee": -1}, "VA": {"knee": +1},
    "TA": {"ankle": +1}, "SO": {"ankle": -1}, "RF": {"hip": +1, "knee": +1},
    "BFL": {"hip": -1, "knee": -1}, "GC": {"knee": -1, "ankle": -1},
}
Q_INDEX = {"hip": 3, "knee": 4, "ankle": 5}   # right leg joints in q


def test_passive_stiffness_follows_pca_and_90_Nm_per_rad_at_the_ankle(params):
    m = MuscleModel(params)
    K_r_ankle = float(np.sum(m.A_T[0] ** 2 * m.K_p))        # K_r = A^T K_p A, ankle entry
    assert K_r_ankle == pytest.approx(params.muscles.ankle_stiffness, rel=1e-12)
    assert np.allclose(m.K_p / params.muscles.PCA, m.K_p[0] / params.muscles.PCA[0])
    assert m.K_p[5] == pytest.approx(40.8e3, rel=0.01)      # soleus, MODEL-NOTES: ~40.8 kN/m
    assert np.allclose(m.B_p, 0.1 * m.K_p) and np.allclose(m.K_ACT, 2.5 * m.K_p)


@pytest.mark.parametrize("muscle", MUSCLES)
def test_each_muscle_alone_moves_its_joints_in_the_anatomical_direction(params, muscle):
    """Body hanging in the air without gravity, every joint but one held still: activating
    the muscle alone turns the free joint in its anatomical direction."""
    p = params.with_values({"simulation.gravity": 0.0})
    m = MUSCLES.index(muscle)
    for joint, sign in ANATOMY[muscle].items():
        j = Q_INDEX[joint]
        q = [0.0, 3.0, 0.0, 0.3, -0.4, 0.1, 0.3, -0.4, 0.1]   # mid-range posture, high above the ground
        moved = []
        for level in (0.0, 0.8):
            body = locked_body(p, j, q)
            u = np.zeros((400, 2, 9))
            u[:, 0, m] = level
            s = body.advance(u)
            moved.append(s.q[-1, j] - q[j])
            body.close()
        delta = moved[1] - moved[0]                            # beyond what the passive forces do
        assert np.sign(delta) == sign and abs(delta) > 0.01, (muscle, joint, delta)


def test_forces_stay_physiological_at_full_activation(params):
    """Peak active force at act = 1, isometric at the equilibrium posture, per unit PCA."""
    m = MuscleModel(params)
    F, _ = m.step(np.tile(params.muscles.Theta_eq, (1, 1)), np.zeros((1, 3)), np.ones((1, 9)))
    stress = F[0] / params.muscles.PCA                          # N/cm^2
    assert np.all(stress > 0)
    assert np.all(stress < 150.0), dict(zip(MUSCLES, stress.round(1)))


def test_a_slack_muscle_pulls_while_it_lengthens_fast_unless_deviation_D5(params):
    """Eq. 7, F_p = [K_p (l_eq - l) - B_p dl/dt]_+, with no activation: GC 1 cm short of its rest
    length (ankle plantarflexed 0.25 rad) while the knee extends at 20 rad/s lengthens at 1 m/s, so the
    viscous term outweighs the slack and it pulls with 0.09 K_p (the late-swing foot drop, docs/MODEL.md).
    With muscles.slack_viscosity = false (deviation D5) a slack muscle has no passive force; a
    stretched one pulls the same either way."""
    gc = MUSCLES.index("GC")
    slack, fast = np.array([[-0.25, 0.0, 0.0]]), np.array([[0.0, 20.0, 0.0]])
    stretched = np.array([[0.25, 0.0, 0.0]])
    paper = MuscleModel(params)
    d5 = MuscleModel(params.with_values({"muscles.slack_viscosity": False}, origin="test"))
    K_p = paper.K_p[gc]
    assert paper.A_T[0, gc] * (slack[0, 0] - paper.Theta_eq[0]) == pytest.approx(0.01)       # l - l_eq: 1 cm short
    F, _ = paper.step(slack, fast, np.zeros((1, 9)))
    assert F[0, gc] == pytest.approx(K_p * (-0.01 + 0.1 * 1.0), rel=1e-9) and F[0, gc] > 0.0
    F, _ = d5.step(slack, fast, np.zeros((1, 9)))
    assert F[0, gc] == 0.0
    F_still, _ = paper.step(slack, np.zeros((1, 3)), np.zeros((1, 9)))
    assert F_still[0, gc] == 0.0                                                             # slack and still: none
    F_paper, _ = paper.step(stretched, fast, np.zeros((1, 9)))
    F_d5, _ = d5.step(stretched, fast, np.zeros((1, 9)))
    assert F_d5[0, gc] == F_paper[0, gc] == pytest.approx(K_p * (0.01 + 0.1 * 1.0), rel=1e-9)
