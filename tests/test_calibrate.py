"""The equilibrium-point calibration tool (scbw_bringup/calibrate.py)."""
from __future__ import annotations

import numpy as np
import pytest

from scbw_bringup.calibrate import equilibrium, normative_angles
from scbw_body.muscles import MuscleModel


def test_normative_angles_in_the_model_convention():
    a = normative_angles("Free")
    assert a.shape == (51, 3)
    knee = np.degrees(a[:, 1])
    assert knee.max() < 0 and knee.min() < -50            # knee flexion is negative, ~60 deg in swing
    assert np.degrees(a[:, 0]).max() > 10                  # dorsiflexion late in stance


def test_unloaded_leg_rests_at_Theta_eq_and_an_agonist_moves_it(params):
    p = params.with_values({"muscles.Theta_eq": [0.1, -0.3, 0.2]})
    m = MuscleModel(p)
    k = p.knee_lock
    lock = (k.K_k, k.B_k, k.theta_min, k.theta_max)
    rest = equilibrium(m, np.zeros(9), lock, np.zeros(3))
    assert rest == pytest.approx([0.1, -0.3, 0.2], abs=1e-6)
    act = np.zeros(9)
    act[0] = 0.5                                           # iliopsoas: the hip flexes
    moved = equilibrium(m, act, lock, rest)
    assert moved[2] > rest[2] + 0.01
