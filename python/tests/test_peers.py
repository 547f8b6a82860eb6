"""armlab.Model against Pinocchio on example-robot-data's arms (both from the venv; skipped
when absent): the same URDF, two independent implementations."""

import glob
import sys
import warnings

import numpy as np
import pytest

import armlab

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pin) is not installed in this venv")

ROBOTS = [
    "panda_description/urdf/panda.urdf",
    "ur_description/urdf/ur5_robot.urdf",
]
# Different algorithms and summation orders on O(1) masses and lengths: the differences seen
# are ~1e-15; 1e-9 leaves room without hiding a wrong term (the smallest, Panda's finger
# damping times q̇, is ~1e-1).
TOL = 1e-9


def urdf(rel):
    found = glob.glob(
        f"{sys.prefix}/lib/python3*/site-packages/cmeel.prefix/share/example-robot-data/robots/{rel}"
    )
    if not found:
        pytest.skip(f"example-robot-data's {rel} is not installed in this venv")
    return found[0]


@pytest.mark.parametrize("rel", ROBOTS)
def test_model_equals_pinocchio(rel):
    path = urdf(rel)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the tool-link fallback note
        arm = armlab.Model(path)
    model = pin.buildModelFromUrdf(path)
    data = model.createData()
    assert [model.names[i] for i in range(1, model.njoints)] == arm.joints
    rng = np.random.default_rng(7)
    for _ in range(5):
        q, qd, qdd = (rng.uniform(-1.5, 1.5, arm.dof) for _ in range(3))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T  # Pinocchio fills the upper triangle
        np.testing.assert_allclose(arm.mass_matrix(q), M, rtol=0, atol=TOL)
        np.testing.assert_allclose(
            arm.gravity(q), pin.computeGeneralizedGravity(model, data, q), rtol=0, atol=TOL
        )
        C = pin.computeCoriolisMatrix(model, data, q, qd)
        np.testing.assert_allclose(arm.coriolis_matrix(q, qd), C, rtol=0, atol=TOL)
        np.testing.assert_allclose(arm.coriolis(q, qd), C @ qd, rtol=0, atol=TOL)
        # armlab's inverse dynamics includes the URDF's viscous damping; Pinocchio's RNEA not.
        tau = pin.rnea(model, data, q, qd, qdd) + model.damping * qd
        np.testing.assert_allclose(arm.rnea(q, qd, qdd), tau, rtol=0, atol=TOL)
