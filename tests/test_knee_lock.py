"""The knee lock (Eq. 1)."""
from __future__ import annotations

import numpy as np

from scbw_body.knee_lock import KneeLock

from conftest import locked_body


def test_lock_torque_form(params):
    lock = KneeLock(params)
    assert lock.torque(-0.5, 3.0) == 0.0                       # inside the range: free
    assert lock.torque(0.01, 0.0) < 0.0                        # hyperextended: pushed back
    assert lock.torque(0.01, -100.0) == 0.0                    # ... but never pulled (Eq. 1's min(., 0))
    assert lock.torque(np.radians(-161), 0.0) > 0.0


def test_lock_stops_hyperextension(params):
    """The vastus at full activation drives the free knee into the lock, which holds it."""
    p = params.with_values({"simulation.gravity": 0.0})
    q = [0.0, 3.0, 0.0, 0.3, -0.3, 0.0, 0.3, -0.3, 0.0]
    body = locked_body(p, 4, q)
    u = np.zeros((2000, 2, 9))
    u[:, 0, 3] = 1.0                                           # VA, right leg
    s = body.advance(u)
    knee = s.q[:, 4]
    assert knee.max() < np.radians(3.0), np.degrees(knee.max())
    assert abs(knee[-1]) < np.radians(1.0)                      # resting against the lock
    free = p.with_values({"knee_lock.K_k": 0.0, "knee_lock.B_k": 0.0})
    body2 = locked_body(free, 4, q)
    assert body2.advance(u).q[:, 4].max() > np.radians(10.0)   # without the lock it hyperextends
