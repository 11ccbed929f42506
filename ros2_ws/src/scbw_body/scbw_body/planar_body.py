"""The planar 7-segment body as a PyBullet multibody (sagittal plane only).

Fixed base -> slider x -> slider z -> trunk pitch (the trunk link, frame at the hip) ->
for each leg: hip -> thigh -> knee -> shank -> ankle -> foot. Joint coordinates are the
generalised coordinates q of scbw_body.kinematics (Eq. 18 convention: the leg joints turn
about -y, so a joint angle is parent pitch minus child pitch). PyBullet's own contacts are
off (no collision shapes): the ground acts through Appendix B's heel and toe forces.
"""
from __future__ import annotations

import os
import sys


class _quiet_stdout:
    """PyBullet's C code prints its build time to stdout when it connects; keep stdout clean
    (it carries JSON summaries) by pointing fd 1 elsewhere meanwhile."""

    def __enter__(self):
        sys.stdout.flush()
        self.saved, self.devnull = os.dup(1), os.open(os.devnull, os.O_WRONLY)
        os.dup2(self.devnull, 1)

    def __exit__(self, *exc):
        import ctypes
        ctypes.CDLL(None).fflush(None)          # the C stdio buffer, while fd 1 still points nowhere
        os.dup2(self.saved, 1)
        os.close(self.saved)
        os.close(self.devnull)


with _quiet_stdout():
    import pybullet as pb

from .anthropometry import Anthropometry
from .kinematics import N_Q


class PlanarBody:
    def __init__(self, anth: Anthropometry, dt: float, gravity: float):
        with _quiet_stdout():
            self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.setGravity(0.0, 0.0, -gravity, physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=0, physicsClientId=c)
        t, th, sh, ft = anth.trunk, anth.thigh, anth.shank, anth.foot
        masses = [0.0, 0.0, t.mass]
        inertias = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (t.inertia,) * 3]
        coms = [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, t.com_from_lower)]
        types = [pb.JOINT_PRISMATIC, pb.JOINT_PRISMATIC, pb.JOINT_REVOLUTE]
        axes = [(1, 0, 0), (0, 0, 1), (0, 1, 0)]
        parents = [0, 1, 2]
        positions = [(0.0, 0.0, 0.0)] * 3
        for _leg in range(2):
            first = len(masses) + 1  # PyBullet parent index of this leg's thigh link (1-based)
            masses += [th.mass, sh.mass, ft.mass]
            inertias += [(th.inertia,) * 3, (sh.inertia,) * 3, (ft.inertia,) * 3]
            coms += [(0.0, 0.0, -(th.length - th.com_from_lower)),
                     (0.0, 0.0, -(sh.length - sh.com_from_lower)),
                     (ft.com[0], 0.0, ft.com[1])]
            types += [pb.JOINT_REVOLUTE] * 3
            axes += [(0, -1, 0)] * 3
            parents += [3, first, first + 1]
            positions += [(0.0, 0.0, 0.0), (0.0, 0.0, -th.length), (0.0, 0.0, -sh.length)]
        n = len(masses)
        self.body = pb.createMultiBody(
            baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=-1,
            basePosition=(0.0, 0.0, 0.0),
            linkMasses=masses, linkCollisionShapeIndices=[-1] * n, linkVisualShapeIndices=[-1] * n,
            linkPositions=positions, linkOrientations=[(0.0, 0.0, 0.0, 1.0)] * n,
            linkInertialFramePositions=coms, linkInertialFrameOrientations=[(0.0, 0.0, 0.0, 1.0)] * n,
            linkParentIndices=parents, linkJointTypes=types, linkJointAxis=axes,
            physicsClientId=c)
        for j in range(n):
            # createMultiBody takes no inertia (it would come from collision shapes): set it here,
            # in a call of its own (PyBullet 3.2.7 ignores localInertiaDiagonal given together
            # with the damping keywords). maxJointVelocity: PyBullet clamps at 100 rad/s by default.
            pb.changeDynamics(self.body, j, localInertiaDiagonal=inertias[j], physicsClientId=c)
            pb.changeDynamics(self.body, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                              maxJointVelocity=1e4, physicsClientId=c)
        self.joints = list(range(N_Q))
        # release PyBullet's default velocity motors so that only our torques act
        pb.setJointMotorControlArray(self.body, self.joints, pb.VELOCITY_CONTROL, forces=[0.0] * N_Q,
                                     physicsClientId=c)
        self._zeros = [0.0] * N_Q

    def reset(self, q, qd) -> None:
        for j in self.joints:
            pb.resetJointState(self.body, j, q[j], qd[j], physicsClientId=self.client)

    def read(self):
        """(q, qdot) as lists of 9 floats."""
        st = pb.getJointStates(self.body, self.joints, physicsClientId=self.client)
        return [s[0] for s in st], [s[1] for s in st]

    def read_flat(self):
        """[q, qdot] as one list of 18 floats (the hot path)."""
        st = pb.getJointStates(self.body, self.joints, physicsClientId=self.client)
        return [s[0] for s in st] + [s[1] for s in st]

    def apply_and_step(self, generalized_forces) -> None:
        """Apply the 9 generalised forces (N on the sliders, Nm on the joints) for one step."""
        pb.setJointMotorControlArray(self.body, self.joints, pb.TORQUE_CONTROL, forces=generalized_forces,
                                     physicsClientId=self.client)
        pb.stepSimulation(physicsClientId=self.client)

    def mass_matrix(self, q):
        return pb.calculateMassMatrix(self.body, list(q), physicsClientId=self.client)

    def gravity_forces(self, q):
        """Generalised forces that hold the body still at q against gravity (inverse dynamics)."""
        return pb.calculateInverseDynamics(self.body, list(q), self._zeros, self._zeros,
                                           physicsClientId=self.client)

    def close(self) -> None:
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None
