"""The EXO-UL7's augmented pose task straight from pinocchio, for tests that check the C++
quantities (the certifier's, the controller's) independently."""

import numpy as np
import pinocchio as pin

from exoctl import models


class PinocchioTask:
    """J = [J_1; hdot^T], hdot^T = (I - J_1^+ J_1) b (Eqs. 3-4), and M(q) (CRBA), of the
    end_effector frame."""

    def __init__(self, b):
        self.model = models.load("exo-ul7").pinocchio_model()
        self.data = self.model.createData()
        self.frame = self.model.getFrameId("end_effector")
        self.b = np.asarray(b, dtype=float)

    def jacobian(self, q):
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        J1 = pin.getFrameJacobian(self.model, self.data, self.frame, pin.LOCAL_WORLD_ALIGNED)
        return np.vstack([J1, (np.eye(7) - np.linalg.pinv(J1) @ J1) @ self.b])

    def inertia(self, q):
        M = pin.crba(self.model, self.data, q)
        return np.triu(M) + np.triu(M, 1).T  # CRBA fills the upper triangle
