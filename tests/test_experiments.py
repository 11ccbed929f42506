"""scripts/experiments: each counterfactual does what it says on a temporary copy, and leaves the model alone."""
from __future__ import annotations

import re
import subprocess
import sys
from conftest import ROOT

SCRIPT = ROOT / "scripts" / "experiments" / "landing_knee.py"


def knee_at_strike(*args) -> float:
    r = subprocess.run([sys.executable, str(SCRIPT), "normal_walking", "--lock-from", "5.9", *args],
                       capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-3000:]
    row = next(line for line in r.stdout.splitlines() if re.match(r"\s+0\s", line))
    return float(row.split()[1])


def test_landing_knee_lands_the_right_knee_flexed_only_with_its_lock_moved():
    as_in_the_model = knee_at_strike("--lock-angle", "0")
    moved = knee_at_strike("--lock-angle", "-0.1")
    # the default's knee is still extending as the heel strikes, 2.3 deg flexed, and in Eq. 1's lock 10 ms later
    # (docs/MODEL.md, the default walk); the moved lock (-5.7 deg) holds it flexed at the strike
    assert -5.8 < moved < -2.0 and moved < as_in_the_model - 2.0, (moved, as_in_the_model)
    body = (ROOT / "ros2_ws/src/scbw_body/scbw_body/body_model.py").read_text()
    assert "if leg == 0 else 0.0" not in body            # the working tree's body keeps one lock for both knees


def test_landing_knee_refuses_a_bad_change_before_running():
    r = subprocess.run([sys.executable, str(SCRIPT), "normal_walking", "--lock-from", "5.9", "--change", "5.8",
                        "knee_lock.nope=1"], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 2
    assert "landing_knee: --change" in r.stderr and "nope" in r.stderr and "Traceback" not in r.stderr


def test_landing_knee_refuses_a_lock_time_in_stance():
    r = subprocess.run([sys.executable, str(SCRIPT), "normal_walking", "--lock-from", "5.7"],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 2
    assert "not more flexed than --lock-angle" in r.stderr and "Traceback" not in r.stderr
