"""Shared fixtures: the project's parameters and small helpers for building simulations."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from scbw_core.params import load_params, load_scenario

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def params():
    return load_params()


# The walking tests (tests/test_gait.py and others that take `normal_walking`) run on the default
# scenario; SCBW_WALK_SCENARIO=NAME_OR_FILE runs them on another one, e.g. a tuning result:
#   SCBW_WALK_SCENARIO=scenarios/tuning/X.toml scripts/scbw test tests/test_gait.py --runxfail
WALK_SCENARIO_ENV = "SCBW_WALK_SCENARIO"


@pytest.fixture(scope="session")
def normal_walking():
    return load_scenario(os.environ.get(WALK_SCENARIO_ENV) or "normal_walking")


def run_cli(*args, timeout=600, cwd=None):
    """Run `python -m scbw_bringup.cli ARGS` and return the CompletedProcess."""
    env = dict(os.environ)
    return subprocess.run([sys.executable, "-m", "scbw_bringup.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd or ROOT, env=env)


def locked_body(params, free_joints, q, boxes=None):
    """A BodyModel whose joints other than `free_joints` (an index or a list) are held still by
    PyBullet velocity motors (a test rig, not part of the model)."""
    import pybullet as pb
    from scbw_body.body_model import BodyModel

    free = [free_joints] if isinstance(free_joints, int) else list(free_joints)
    b = BodyModel(params, boxes=boxes)
    b.body.reset(q, [0.0] * 9)
    others = [j for j in range(9) if j not in free]
    pb.setJointMotorControlArray(b.body.body, others, pb.VELOCITY_CONTROL, targetVelocities=[0.0] * len(others),
                                 forces=[1e7] * len(others), physicsClientId=b.body.client)
    return b
